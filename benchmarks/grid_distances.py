"""Benchmark: grid distance fields on built maps against the exact geodesic (issue 4).

For each Moving AI map, fully known and rasterised on the grid lidar perception uses
(0.1 m up to 40 m across, else 0.25 m), prints the time to build the field's map and to
run one Dijkstra, the ratio of the field to the exact visibility-graph distance at random
free points (median, min, max), and the ratio of the pulled-tight paths to the exact
lengths. Disc robot of radius 0.3 m.

Run:  python benchmarks/grid_distances.py [--maps arena,lak303d,Berlin_0_256] [--points 300]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from safezone.missions.coverage import true_snapshot
from safezone.planning.geodesic import geodesic_map
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.scenario import load_scenario
from safezone.sensing.lidar_perception import default_cell
from safezone.tracking.estimator import EstimatorParams, LidarEstimator
from safezone.types import StaticMap


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="arena,lak303d,Berlin_0_256")
    ap.add_argument("--points", type=int, default=300)
    ap.add_argument("--paths", type=int, default=30)
    args = ap.parse_args()
    print(
        "map            cells    build s  dijkstra s  field/exact med  min    max    "
        "path/exact med  max"
    )
    for name in args.maps.split(","):
        sc = load_scenario(f"movingai/{name}")
        cell = default_cell(sc.world.bounds)  # as lidar perception uses
        like = LidarEstimator(sc.world.bounds, EstimatorParams(cell=cell)).grid.snapshot()
        snap = true_snapshot(sc, like)
        t0 = time.perf_counter()
        grid = GridGeodesicMap.build(snap, sc.world.bounds, 0.3)
        t1 = time.perf_counter()
        field = grid.to_goal(sc.goal)
        t2 = time.perf_counter()
        exact = geodesic_map(StaticMap(sc.world.static, sc.world.bounds), sc.robot.shape)
        rng = np.random.default_rng(0)
        pts = rng.uniform(sc.world.bounds[:2], sc.world.bounds[2:], (args.points, 2))
        pts = pts[grid.graph.contains(pts)]
        d_exact = exact.to_goal(sc.goal).distance(pts)
        d_grid = field.distance(pts)
        ok = np.isfinite(d_exact) & np.isfinite(d_grid)
        ratio = d_grid[ok] / d_exact[ok]
        lengths = []
        for p, de in zip(pts[ok][: args.paths], d_exact[ok][: args.paths], strict=False):
            path = field.path(p)
            lengths.append(float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) / de)
        print(
            f"{name:14s} {snap.occupied.size:7d}  {t1 - t0:7.3f}  {t2 - t1:10.3f}  "
            f"{np.median(ratio):15.4f}  {ratio.min():.4f} {ratio.max():.4f}  "
            f"{np.median(lengths):14.4f}  {max(lengths):.4f}"
        )


if __name__ == "__main__":
    main()
