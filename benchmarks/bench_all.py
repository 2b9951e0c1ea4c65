"""Every suite with every planner: the README's benchmark tables, from one command.

    python benchmarks/bench_all.py --workers 2 --out bench-results

Rows go to ``OUT/results.sqlite`` as they finish (an interrupted run resumes where it
stopped); ``OUT/report.md`` holds one table per suite and the plots. ``--episodes N`` caps
every suite at N episodes (a quick look); ``--suites`` and ``--planners`` select;
``--shield`` (default ``both``) runs every planner with and without the passive-safety
shield. ``--robot KEY=VALUE`` (repeatable) overrides the robot of every episode, e.g. a
differential-drive robot: ``--robot model=diff-drive --robot omega_max=2 --robot
alpha_max=3 --robot a_max=1`` (see ``safezone bench --help``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from compare_configs import add_robot_option

from safezone.bench.report import write_report
from safezone.bench.runner import make_tasks, run_with_progress
from safezone.bench.store import ResultStore
from safezone.bench.suites import get_suite, suite_names
from safezone.cli import parse_assignments

PLANNERS = "safezone,paper,orca,dwa,social-force,shortest-path"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suites", default=",".join(suite_names()))
    ap.add_argument("--planners", default=PLANNERS)
    ap.add_argument("--episodes", type=int, default=None, help="cap per suite")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--engine", default="local", choices=["local", "dask"])
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--out", type=Path, default=Path("bench-results"))
    ap.add_argument(
        "--perception",
        default="perfect",
        choices=["perfect", "lidar"],
        help="perfect (the default here: the README's tables measure planning apart from "
        "perception) or lidar (safezone's own default)",
    )
    ap.add_argument(
        "--shield",
        default="both",
        choices=["default", "on", "off", "both"],
        help="the passive-safety shield: every planner with and without it (default both)",
    )
    add_robot_option(ap)
    args = ap.parse_args()
    robot = parse_assignments(args.robot, flag="--robot")
    planners = args.planners.split(",")
    tasks = []
    for name in args.suites.split(","):
        n = get_suite(name).default_episodes
        n = n if args.episodes is None else min(n, args.episodes)
        tasks += make_tasks(
            name,
            planners,
            n,
            seed=args.seed,
            shield=args.shield,
            perception=args.perception,
            robot=robot,
        )
    t0 = time.perf_counter()
    with ResultStore(args.out / "results.sqlite") as store:
        ran, skipped, rows = run_with_progress(
            tasks, store, workers=args.workers, engine=args.engine, scheduler=args.scheduler
        )
    path = write_report(rows, args.out, title="safezone benchmark: every suite")
    print(f"{ran} run, {skipped} already stored; {path} in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
