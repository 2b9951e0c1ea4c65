"""Benchmark: the whole ``Navigator.step`` as a user embedding the planner calls it.

An open 20 m × 20 m area, N disc obstacles with given velocities (people walking across),
the robot crossing it; CPU time of the calling thread per step (median and p99), of the
whole step and of the planner's ``plan()`` alone (``decision.info["plan_cpu_ms"]``); the
difference is the navigator's own overhead (checking the input, histories, building the
observation). Pinned to one BLAS thread; the garbage collector frozen (as ``Navigator``
does by default).

    python benchmarks/navigator_step.py [--objects 10,20,50] [--steps 200] [--planner safezone]
    PYTHONPATH=/path/to/other/checkout/src python benchmarks/navigator_step.py   # compare
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from safezone.api import Navigator, Obstacle  # noqa: E402


def run(n: int, steps: int, planner: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Per-step CPU ms of the whole step and of ``plan()``."""
    rng = np.random.default_rng(seed)
    nav = Navigator(planner, robot_radius=0.3, v_max=1.0, dt=0.25)
    nav.reset(goal=(9.0, 0.0), bounds=(-10.0, -10.0, 10.0, 10.0))
    pos = rng.uniform(-8, 8, (n, 2))
    ang = rng.uniform(0, 2 * np.pi, n)
    vel = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0.5, 1.3, (n, 1))
    p, v = np.array([-9.0, 0.0]), np.zeros(2)
    gc.collect()
    gc.freeze()
    whole, plan = [], []
    for _ in range(steps):
        obstacles = [
            Obstacle(tuple(q), velocity=tuple(u), radius=0.3, id=i)
            for i, (q, u) in enumerate(zip(pos, vel, strict=True))
        ]
        c0 = time.thread_time()
        d = nav.step(tuple(p), tuple(v), obstacles)
        whole.append((time.thread_time() - c0) * 1e3)
        plan.append(d.info.get("plan_cpu_ms", np.nan))
        v = np.asarray(d.velocity, dtype=float)
        p = p + v * 0.25
        pos = pos + vel * 0.25
        out = np.abs(pos) > 9.5
        vel[out] *= -1  # bounce at the edge of the area
        if np.hypot(*(p - (9.0, 0.0))) < 0.3:
            p = np.array([-9.0, 0.0])
            nav.reset(goal=(9.0, 0.0), bounds=(-10.0, -10.0, 10.0, 10.0))
    return np.array(whole), np.array(plan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--objects", default="10,20,50")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--planner", default="safezone")
    args = ap.parse_args()
    print("| objects | whole step median / p99 (ms) | plan() median (ms) | overhead median (ms) |")
    print("|---|---|---|---|")
    for n in (int(x) for x in args.objects.split(",")):
        whole, plan = run(n, args.steps, args.planner)
        over = whole - plan
        print(
            f"| {n} | {np.median(whole):.1f} / {np.percentile(whole, 99):.1f} | "
            f"{np.nanmedian(plan):.1f} | {np.nanmedian(over):.2f} |"
        )


if __name__ == "__main__":
    main()
