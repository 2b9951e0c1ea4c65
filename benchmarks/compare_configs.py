"""Planner configurations side by side on the first episodes of a suite (the tuning runs).

    python benchmarks/compare_configs.py --suite crowdnav-circle --episodes 60 \\
        --config "" --config "p=0.9" --config "sigma_d_min=0.05,sigma_v_min=0.05"

Each ``--config`` is comma-separated ``key=value`` planner parameters (YAML values; ""
means the defaults). Every configuration runs the same episodes.
"""

from __future__ import annotations

import argparse

import numpy as np

from safezone.bench.runner import make_tasks, run_task
from safezone.cli import parse_assignments


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", default="crowdnav-circle")
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--config", action="append", default=None)
    args = ap.parse_args()
    print("| config | success | collision | at fault | timeout | time of successes (s) |")
    print("|---|---|---|---|---|---|")
    for cfg in args.config or [""]:
        kwargs = parse_assignments([c for c in cfg.split(",") if c.strip()])
        tasks = make_tasks(
            args.suite,
            [args.planner],
            args.episodes,
            args.seed,
            configs={args.planner: kwargs},
            perception="perfect",
        )
        rows = [run_task(t) for t in tasks]
        times = [r["time_s"] for r in rows if r["success"]]
        print(
            f"| {cfg or 'defaults'} | {np.mean([r['success'] for r in rows]):.3f} | "
            f"{np.mean([r['collision'] for r in rows]):.3f} | "
            f"{sum(bool(r['at_fault']) for r in rows)} | "
            f"{np.mean([r['timeout'] for r in rows]):.3f} | "
            f"{np.mean(times) if times else float('nan'):.2f} |"
        )


if __name__ == "__main__":
    main()
