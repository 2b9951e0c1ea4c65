"""Benchmark: planning time per step against the number of moving objects.

A 20 m x 14 m hall with a few walls; N people (the paper's random movers, disc radius
0.25 m) walk at random; the robot crosses it. Every planner runs the same episodes (same
seeds); the table gives the median and 99th percentile of the time of ``plan()`` per step,
and each planner's median as a ratio to ``shortest-path`` in the same run. Pinned to one
thread (BLAS) so that it measures one core.

The first figures are the CPU time of the planning thread (``time.thread_time``): what
planning costs one core. The bracketed ones are the wall time, which also holds whatever
else the machine did meanwhile: on a shared virtual machine the host may take the core for
tens of ms ("steal", the ``st`` column of ``vmstat``), which lands on a few steps and moves
the wall-time p99 far more than the median. The objects of the imported modules are
frozen out of the garbage collector first (``--no-freeze`` leaves them in: a full
collection then costs about 40 ms on the step it falls on).

Run:  python benchmarks/planner_latency.py [--objects 0,5,10,20,50] [--episodes 3]
      [--planners shortest-path,paper,safezone-shield,safezone]

(``NAME+shield``: under the passive-safety shield; ``NAME-shield``: without it;
``NAME:KEY=VALUE;KEY=VALUE``: with those parameters, e.g. ``safezone:lookahead=16``.)
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import gc  # noqa: E402

import numpy as np  # noqa: E402

from safezone import run_episode  # noqa: E402
from safezone.cli import parse_assignments  # noqa: E402
from safezone.control.base import Planner, planner_from_spec  # noqa: E402
from safezone.scenario.loader import spec_from_mapping  # noqa: E402
from safezone.scenario.scenario import build_scenario  # noqa: E402


def hall(n_objects: int, seed: int):  # type: ignore[no-untyped-def]
    """The benchmark scene with ``n_objects`` random movers placed by ``seed``."""
    rng = np.random.default_rng(1000 + seed)
    walls = [
        [[6, 0], [6.3, 0], [6.3, 5], [6, 5]],
        [[6, 9], [6.3, 9], [6.3, 14], [6, 14]],
        [[13, 3], [16, 3], [16, 3.3], [13.3, 3.3], [13.3, 7], [13, 7]],
    ]
    objects: list[dict] = [{"shape": {"type": "polygon", "vertices": w}} for w in walls]
    placed = 0
    while placed < n_objects:
        x, y = rng.uniform([1, 1], [19, 13])
        if np.hypot(x - 1.5, y - 7) < 2.0 or any(
            a <= x <= a + 3.5 and b <= y <= b + 5 for a, b in ((5.7, 0), (5.7, 9), (12.7, 2.7))
        ):
            continue
        objects.append(
            {
                "shape": {"type": "disc", "radius": 0.25},
                "position": [float(x), float(y)],
                "motion": {
                    "type": "random",
                    "speed": float(rng.uniform(0.4, 1.2)),
                    "heading": float(rng.uniform(0, 2 * np.pi)),
                    "sigma_v": 0.1,
                    "sigma_d": 0.3,
                },
            }
        )
        placed += 1
    data = {
        "name": f"hall-{n_objects}",
        "dt": 0.25,
        "time_limit": 30,
        "bounds": [0, 0, 20, 14],
        "robot": {"start": [1.5, 7.0], "goal": [18.5, 7.0], "v_max": 1.0, "a_max": 2.0},
        "objects": objects,
    }
    return build_scenario(spec_from_mapping(data, "benchmark"), source="benchmark")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default="0,5,10,20,50")
    ap.add_argument("--planners", default="shortest-path,paper,safezone-shield,safezone")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument(
        "--no-freeze",
        action="store_true",
        help="leave the objects of the imported modules to the garbage collector",
    )
    args = ap.parse_args()
    if not args.no_freeze:
        # A full collection walks every object of the process, some 77,000 from the
        # imported modules alone (about 40 ms here), and lands on whatever step triggers
        # it. Objects that live as long as the process belong in the permanent generation
        # (gc.freeze, as CPython's documentation advises), so the collector walks only
        # what the episodes allocate; a planner's own control loop in Python should do
        # the same after its imports.
        gc.collect()
        gc.freeze()
    planners = args.planners.split(",")
    print("CPU time of plan() per step, median / p99 ms [wall time median / p99 ms]")
    print(
        f"{'objects':>7} "
        + " ".join(f"{p:>30}" for p in planners)
        + "   ratio to shortest-path (CPU median)"
    )
    for n in (int(x) for x in args.objects.split(",")):
        cpu: dict[str, list[float]] = {p: [] for p in planners}
        wall: dict[str, list[float]] = {p: [] for p in planners}
        for e in range(args.episodes):
            sc = hall(n, e)
            for p in planners:
                ep = run_episode(sc, _planner(p), seed=e, perception="perfect")
                cpu[p].extend(ep.plan_cpu_ms.tolist())
                wall[p].extend(ep.plan_ms.tolist())

        base = float(np.median(cpu["shortest-path"])) if "shortest-path" in cpu else None
        ratios = "  ".join(
            f"{p}: {float(np.median(cpu[p])) / base:.1f}x"
            for p in planners
            if base and p != "shortest-path"
        )
        cells = " ".join(f"{_cell(cpu[p], wall[p]):>30}" for p in planners)
        print(f"{n:7d} {cells}   {ratios}", flush=True)


def _planner(spec: str) -> Planner:
    """``NAME[+shield|-shield][:KEY=VALUE;...]`` (see the module docstring)."""
    name, _, params = spec.partition(":")
    items = [x for x in params.split(";") if x.strip()]
    return planner_from_spec(name, **parse_assignments(items, flag=spec))


def _cell(cpu: list[float], wall: list[float]) -> str:
    """``cpu median / p99 [wall median / p99]``, ms."""
    c, w = np.asarray(cpu), np.asarray(wall)
    return (
        f"{np.median(c):6.2f} / {np.percentile(c, 99):6.2f} "
        f"[{np.median(w):6.2f} / {np.percentile(w, 99):6.2f}]"
    )


if __name__ == "__main__":
    main()
