"""Benchmark: where an explorer's excess over the known-map route comes from.

One exploration of a Moving AI map (``--order``, the sweep by default), under lidar
perception. At each coverage level of ``--levels`` the robot's grid is kept
(:func:`safezone.missions.run.run_explore`'s ``keep_at``), and the known-map route from
that state is computed (:func:`safezone.missions.known_map_route.known_map_route` with
``start`` where the robot was and ``seen`` what its grid had observed): the shortest route
this module's heuristics find that sees what was left. Beside it, the distance the explorer
drove from there until it had seen all. Level 0 is the start (the known-map route itself).

Read the table by rows: if the route left at a level is about as long as the explorer's own
drive from there, the explorer fetches what is left in a good order, and its excess was
made before that level, by what it left behind; if the route left is as long as from the
start, what the explorer had seen so far saved nothing of the drive still needed.

Run:  python benchmarks/explore_tail.py [--map lak303d] [--order sweep]
      [--levels 0.5,0.9,0.98] [--out explore-tail.json]
(lak303d: about 13 min of CPU for the run and 1-4 min per route.)
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from safezone.io import write_json_atomic
from safezone.missions.explore import DEFAULT_ORDER, ORDERS
from safezone.missions.known_map_route import known_map_route
from safezone.missions.run import run_explore
from safezone.scenario.builtin import load_builtin_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="lak303d")
    ap.add_argument("--order", default=DEFAULT_ORDER, choices=ORDERS)
    ap.add_argument("--levels", default="0.5,0.9,0.98", help="coverage fractions in (0, 1)")
    ap.add_argument("--out", type=Path, default=Path("explore-tail.json"))
    args = ap.parse_args()
    try:
        levels = sorted({float(v) for v in args.levels.split(",") if v})
    except ValueError:
        ap.error(f"--levels must be numbers, got {args.levels!r}")
    if not levels or any(not 0 < v < 1 for v in levels):
        ap.error(f"--levels must be fractions in (0, 1), got {args.levels!r}")
    sc = load_builtin_scenario(f"movingai/{args.map}")
    t0 = time.process_time()
    res = run_explore(sc, order=args.order, keep_at=levels)
    explore_cpu = time.process_time() - t0
    s, ep = res.summary, res.episode
    legs = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(ep.robot_positions, axis=0), axis=1))]
    full = None if s["t_full_s"] is None else round(s["t_full_s"] / sc.dt)
    rows = []
    for level in [0.0, *levels]:
        if level == 0.0:
            k, at, seen = -1, np.asarray(sc.start, dtype=float), None
        elif level in res.at_levels:
            k, snap = res.at_levels[level]
            at, seen = ep.robot_positions[k + 1], snap.observed
        else:
            continue
        t1 = time.process_time()
        route = known_map_route(sc, start=at, seen=seen)
        then = None if full is None else float(legs[full] - legs[k + 1])
        rows.append(
            {
                "level": level,
                "time_s": 0.0 if k < 0 else round(float(ep.times[k + 1]), 3),
                "driven_m": round(float(legs[k + 1]), 1),
                "route_left_m": round(route.length_m, 1),
                "viewpoints": len(route.viewpoints) - 1,
                "explorer_then_m": None if then is None else round(then, 1),
                "ratio": route.summary(then)["path_at_full_over_route"],
                "route_cpu_s": round(time.process_time() - t1, 1),
            }
        )
    out = {
        "map": args.map,
        "order": args.order,
        "t_full_s": s["t_full_s"],
        "path_at_full_m": s["path_at_full_m"],
        "explore_cpu_s": round(explore_cpu, 1),
        "levels": rows,
    }
    write_json_atomic(args.out, out, indent=1)  # whole or not at all
    print(
        f"{args.map}, {args.order}: all seen at {s['t_full_s']} s after "
        f"{s['path_at_full_m']} m (the run: {explore_cpu:.0f} s of CPU)\n"
    )
    print(
        "| coverage | at (s) | driven so far (m) | known-map route from there (m) "
        "| the explorer drove from there (m) | ratio |\n|---|---|---|---|---|---|"
    )
    for r in rows:
        ratio = "–" if r["ratio"] is None else f"{r['ratio']:.2f}"
        print(
            f"| {r['level']:.0%} | {r['time_s']} | {r['driven_m']} | {r['route_left_m']} "
            f"({r['viewpoints']} viewpoints) | {r['explorer_then_m']} | {ratio} |"
        )


if __name__ == "__main__":
    main()
