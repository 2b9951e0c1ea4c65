"""Planner configurations side by side on the first episodes of a suite (the tuning runs).

    python benchmarks/compare_configs.py --suite crowdnav-circle --episodes 60 \\
        --config "" --config "p=0.9" --config "sigma_d_min=0.05,sigma_v_min=0.05"

Each ``--config`` is comma-separated ``key=value`` planner parameters (YAML values, so
lists in brackets: ``speeds=[1.0,0.6]``; "" means the defaults). Every configuration runs
the same episodes, with perfect perception, in ``--workers`` processes. A suite with parts
(the pedestrian scenes, the maps) gets a row per part as well. ``--robot KEY=VALUE``
(repeatable) overrides the robot of every episode, as in ``bench_all.py``: e.g.
``--robot model=diff-drive --robot omega_max=2 --robot alpha_max=3 --robot a_max=1``.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from typing import Any

import numpy as np

from safezone.bench.report import aggregate
from safezone.bench.runner import execute_tasks, make_tasks
from safezone.bench.suites import episode_group
from safezone.cli import parse_assignments


def _assignments(cfg: str) -> list[str]:
    """``cfg`` split at the commas outside brackets (``speeds=[1.0,0.6],p=0.9``)."""
    out, depth, cur = [], 0, ""
    for ch in cfg:
        depth += (ch in "[{") - (ch in "]}")
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return [c for c in [*out, cur] if c.strip()]


def add_robot_option(ap: argparse.ArgumentParser) -> None:
    """``--robot KEY=VALUE`` (repeatable): a robot field of every episode (the benchmark
    scripts' shared option; read it with ``parse_assignments(args.robot, flag="--robot")``)."""
    ap.add_argument(
        "--robot",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a robot field of every episode (model, omega_max, alpha_max, a_max, ...)",
    )


def add_set_option(ap: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE`` (repeatable): a planner parameter (the benchmark scripts' shared
    option; read it with ``parse_assignments(args.set)``)."""
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a planner parameter (repeatable), e.g. --set lookahead=16",
    )


def _row(label: str, rows: list[dict[str, Any]]) -> str:
    """One table row of a configuration's (or a part's) episodes."""
    (agg,) = aggregate(rows)
    paths = [r["path_length_m"] / r["shortest_path_m"] for r in rows if r["success"]]
    time_s = agg["time_s"] if agg["time_s"] is not None else float("nan")
    return (
        f"| {label} | {agg['episodes']} | {agg['success']:.3f} | {agg['at_fault']} | "
        f"{agg['not_at_fault']} | {agg['timeout']:.3f} | {time_s:.2f} | "
        f"{np.mean(paths) if paths else float('nan'):.3f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", default="crowdnav-circle")
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=1, help="worker processes")
    ap.add_argument("--config", action="append", default=None)
    add_robot_option(ap)
    args = ap.parse_args()
    robot = parse_assignments(args.robot, flag="--robot")
    print(
        "| config | episodes | success | collisions at fault | not at fault | timeout | "
        "time of successes (s) | path / shortest (successes) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for cfg in args.config or [""]:
        kwargs = parse_assignments(_assignments(cfg))
        tasks = make_tasks(
            args.suite,
            [args.planner],
            args.episodes,
            args.seed,
            configs={args.planner: kwargs},
            perception="perfect",
            robot=robot or None,
        )
        rows = sorted(execute_tasks(tasks, args.workers), key=lambda r: r["episode"])
        label = cfg or "defaults"
        print(_row(label, rows))
        parts: dict[str, list[dict[str, Any]]] = defaultdict(list)
        for r in rows:
            group = episode_group(args.suite, r["episode"])
            if group is not None:
                parts[group].append(r)
        for group, part in sorted(parts.items()):
            print(_row(f"{label}: {group}", part))


if __name__ == "__main__":
    main()
