"""Benchmark: planning time per step against the number of moving objects.

A 20 m x 14 m hall with a few walls; N people (the paper's random movers, disc radius
0.25 m) walk at random; the robot crosses it. Every planner runs the same episodes (same
seeds); the table gives the median and 99th percentile of the wall time of ``plan()`` per
step, and each planner's median as a ratio to ``shortest-path`` in the same run. Pinned to
one thread (BLAS) so that it measures one core.

Run:  python benchmarks/planner_latency.py [--objects 0,5,10,20,50] [--episodes 3]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

import numpy as np  # noqa: E402

from safezone import make_planner, run_episode  # noqa: E402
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
    ap.add_argument("--planners", default="shortest-path,paper,safezone")
    ap.add_argument("--episodes", type=int, default=3)
    args = ap.parse_args()
    planners = args.planners.split(",")
    print(
        f"{'objects':>7} "
        + " ".join(f"{p + ' med/p99 ms':>24}" for p in planners)
        + "   ratio to shortest-path (median)"
    )
    for n in (int(x) for x in args.objects.split(",")):
        ms: dict[str, list[float]] = {p: [] for p in planners}
        for e in range(args.episodes):
            sc = hall(n, e)
            for p in planners:
                ep = run_episode(sc, make_planner(p), seed=e)
                ms[p].extend(ep.plan_ms.tolist())
        med = {p: float(np.median(ms[p])) for p in planners}
        p99 = {p: float(np.percentile(ms[p], 99)) for p in planners}
        base = med.get("shortest-path")
        ratios = "  ".join(
            f"{p}: {med[p] / base:.1f}x" for p in planners if base and p != "shortest-path"
        )
        print(
            f"{n:7d} "
            + " ".join(f"{med[p]:11.2f} / {p99[p]:8.2f}" for p in planners)
            + f"   {ratios}",
            flush=True,
        )


if __name__ == "__main__":
    main()
