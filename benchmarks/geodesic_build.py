"""Benchmark: exact geodesics on the shipped Moving AI maps.

For each map and robot (a point, and a disc of radius 0.3 m as a 16-gon), prints the time to
build the visibility graph, its size, the mean time of one start→goal query (Dijkstra to a new
goal included), and, for the point robot, how the geodesic compares with the ``.scen`` file's
octile optimum (it must lie between the straight line and that optimum).

Run:  python benchmarks/geodesic_build.py [--maps arena,lak303d,Berlin_0_256] [--lines 40]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from safezone.geometry.minkowski import configuration_space
from safezone.geometry.shapes import disc_vertices
from safezone.geometry.visibility import VisibilityGraph
from safezone.scenario.movingai import load_builtin

CELL = 0.5


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="arena,lak303d,Berlin_0_256")
    ap.add_argument("--lines", type=int, default=40, help="scenario lines sampled per map")
    args = ap.parse_args()
    print(
        f"{'map':14} {'robot':6} {'nodes':>6} {'edges':>6} {'build s':>8} {'query ms':>9} "
        f"{'violations':>10} {'geo/octile':>10}"
    )
    for name in args.maps.split(","):
        grid, lines = load_builtin(name)
        sample = lines[:: max(1, len(lines) // args.lines)]
        for robot in ("point", "disc"):
            if robot == "point":
                obstacles = grid.polygons(CELL)
            else:
                r = grid.rectangles(CELL)
                pieces = [np.array([[a, b], [c, b], [c, d], [a, d]]) for a, b, c, d in r]
                obstacles = configuration_space(pieces, disc_vertices(0.3, 16))
            t0 = time.perf_counter()
            g = VisibilityGraph.from_obstacles(obstacles, grid.bounds(CELL))
            build = time.perf_counter() - t0
            ratios, bad, tq = [], 0, 0.0
            for ln in sample:
                s = np.array(grid.cell_centre(*ln.start, CELL))
                b = np.array(grid.cell_centre(*ln.goal, CELL))
                t1 = time.perf_counter()
                d = g.to_goal(b).distance(s)[0]
                tq += time.perf_counter() - t1
                if robot == "point":
                    if not np.linalg.norm(s - b) - 1e-9 <= d <= ln.optimal_length * CELL + 1e-3:
                        bad += 1
                    if ln.optimal_length > 0:
                        ratios.append(d / (ln.optimal_length * CELL))
            ratio = f"{np.mean(ratios):.3f}" if ratios else "-"
            viol = str(bad) if robot == "point" else "-"
            print(
                f"{name:14} {robot:6} {len(g.nodes):6d} {len(g.edges):6d} {build:8.2f} "
                f"{tq / len(sample) * 1e3:9.1f} {viol:>10} {ratio:>10}",
                flush=True,
            )


if __name__ == "__main__":
    main()
