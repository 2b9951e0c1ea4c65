"""The README's tables of robots with a heading, from a results database.

    python benchmarks/bench_all.py --suites crowdnav-circle,crowd-20,maps --episodes 100 \\
        --shield default --robot model=diff-drive --robot omega_max=2 --robot alpha_max=3 \\
        --robot a_max=1 --out bench-kin
    python benchmarks/bench_all.py --suites maps --shield default --robot model=car-like \\
        --robot wheelbase=0.5 --robot min_turning_radius=1.0 --robot a_max=1 --out bench-kin
    python benchmarks/bench_all.py --suites crowdnav-circle,crowd-20,maps --episodes 100 \\
        --planners safezone,orca,dwa --shield default --robot a_max=1 --out bench-kin
    python benchmarks/kinematics_tables.py bench-kin/results.sqlite

One table per suite: each planner with each robot (its kinematics and the fields the run
overrode), the first ``--episodes`` episodes (100), and for the maps the path over the
exact geodesic (mean and largest, over successes).
"""

from __future__ import annotations

import argparse

import numpy as np

from safezone.bench.report import aggregate, markdown_table, planner_label, robot_label
from safezone.bench.store import ResultStore

COLUMNS = (
    ("planner", "planner", "{}"),
    ("episodes", "episodes", "{}"),
    ("success", "success", "{:.3f}"),
    ("success_ci", "95 % CI", "{}"),
    ("at_fault", "collisions at fault", "{}"),
    ("not_at_fault", "not at fault", "{}"),
    ("timeout", "timeout", "{:.3f}"),
    ("time_s", "time of successes (s)", "{:.2f}"),
    ("path_ratio", "path / geodesic, mean (max)", "{}"),
    ("plan_cpu_ms_median", "plan CPU median (ms)", "{:.1f}"),
    ("plan_cpu_ms_p99", "plan CPU p99 (ms)", "{:.0f}"),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("db")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--suites", default="crowdnav-circle,crowd-20,maps")
    args = ap.parse_args()
    with ResultStore(args.db) as store:
        rows = store.rows()
    for suite in args.suites.split(","):
        rs = [r for r in rows if r["suite"] == suite and r["episode"] < args.episodes]
        # (markdown_table adds the robot column after the planner's)
        stats = aggregate(rs)
        for s in stats:
            ok = [
                r["path_length_m"] / r["shortest_path_m"]
                for r in rs
                if r["success"]
                and r["shortest_path_m"]
                and robot_label(r) == s["robot"]
                and planner_label(r["planner"], r["planner_config"]) == s["planner"]
            ]
            s["path_ratio"] = f"{np.mean(ok):.3f} ({max(ok):.3f})" if ok else None
        stats.sort(key=lambda s: (s["planner"], s["robot"]))
        print(f"**`{suite}`**\n")
        print(markdown_table(stats, COLUMNS))
        print()
    big = [r for r in rows if r["suite"] == "crowdnav-circle" and r["planner"] == "safezone"]
    stats = [s for s in aggregate(big) if s["episodes"] > args.episodes]
    if stats:
        print("**`crowdnav-circle`, every episode run**\n")
        print(markdown_table(stats, [c for c in COLUMNS if c[0] != "path_ratio"]))


if __name__ == "__main__":
    main()
