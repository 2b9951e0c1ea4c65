"""Compare planners on the same seeds of one scenario: success, collision (at fault or not),
timeout, J, time.

Run:  python benchmarks/compare_planners.py [--scenario default] [--seeds 100]
      [--planners shortest-path,paper,paper+shield,safezone-shield,safezone]
      [--perception perfect|lidar] [--set KEY=VALUE ...]

``--set``: a planner parameter given to every planner listed (e.g. ``--planners safezone
--set annular=true``).

``NAME+shield`` runs a planner under the passive-safety shield, ``NAME-shield`` without it,
``NAME`` with its default (the shield on for safezone only).
"""

from __future__ import annotations

import argparse

import numpy as np
from compare_configs import add_set_option

from safezone import load_scenario, run_episode, summarize
from safezone.cli import parse_assignments
from safezone.control.base import planner_from_spec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument(
        "--planners", default="shortest-path,paper,paper+shield,safezone-shield,safezone"
    )
    ap.add_argument("--perception", default="perfect", choices=["perfect", "lidar"])
    add_set_option(ap)
    args = ap.parse_args()
    params = parse_assignments(args.set)
    sc = load_scenario(args.scenario)
    print(f"{args.scenario}, seeds 0..{args.seeds - 1}")
    cols = [
        "planner",
        "success",
        "collision",
        "at fault",
        "not at fault",
        "timeout",
        "mean J (successes)",
        "mean time of successes (s)",
        "plan ms median",
        "plan ms p99",
    ]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for spec in args.planners.split(","):
        rows = [
            summarize(
                run_episode(
                    sc, planner_from_spec(spec, **params), seed=s, perception=args.perception
                )
            )
            for s in range(args.seeds)
        ]
        ok = [r for r in rows if r["success"]]
        ms = [r["plan_ms_median"] for r in rows]
        p99 = [r["plan_ms_p99"] for r in rows]
        rate = {k: np.mean([r[k] for r in rows]) for k in ("success", "collision", "timeout")}
        j = np.mean([r["cost_J"] for r in ok]) if ok else float("nan")
        t = np.mean([r["time_s"] for r in ok]) if ok else float("nan")
        fault = sum(bool(r["at_fault"]) for r in rows if r["collision"])
        cells = [
            spec + "".join(f" {a}" for a in args.set),
            f"{rate['success']:.2f}",
            f"{rate['collision']:.2f}",
            str(fault),
            str(sum(r["collision"] for r in rows) - fault),
            f"{rate['timeout']:.2f}",
            f"{j:.3f}",
            f"{t:.2f}",
            f"{np.median(ms):.1f}",
            f"{np.median(p99):.1f}",
        ]
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
