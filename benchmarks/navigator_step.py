"""Benchmark: the whole ``Navigator.step`` as a user embedding the planner calls it.

An open 20 m × 20 m area, N disc obstacles with given velocities (people walking across),
the robot crossing it; CPU time of the calling thread per step (median and p99), of the
whole step and of the planner's ``plan()`` alone (``decision.info["plan_cpu_ms"]``); the
difference is the navigator's own overhead (checking the input, histories, building the
observation). Pinned to one BLAS thread; the garbage collector frozen (as ``Navigator``
does by default).

    python benchmarks/navigator_step.py [--objects 10,20,50] [--steps 200] [--planner safezone]
    PYTHONPATH=/path/to/other/checkout/src python benchmarks/navigator_step.py   # compare

``--scan``: the same scene with walls given at ``reset`` (a row of pillars and two wall
segments), and the navigator fed 360-beam lidar scans of walls and discs
(``Navigator.step_scan``, mapping and tracking included) instead of obstacles; the last
column is then the hash of every command, which two versions must share when a change
is a pure speed-up.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import hashlib  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import shapely  # noqa: E402

from safezone.api import Navigator, Obstacle  # noqa: E402

#: The walls of ``--scan``: two wall segments and a row of pillars, m.
WALLS = shapely.union_all(
    [
        shapely.box(-4.0, 3.0, -3.7, 9.0),
        shapely.box(3.7, -9.0, 4.0, -3.0),
        *[shapely.Point(x, 5.0).buffer(0.4, quad_segs=4) for x in (-1.0, 1.0, 3.0)],
    ]
)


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


def run_scan(n: int, steps: int, planner: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray, str]:
    """Per-step CPU ms of the whole ``step_scan`` and of ``plan()``, and the commands' hash."""
    from safezone.sensing.lidar import Lidar, geometry_edges

    rng = np.random.default_rng(seed)
    lidar = Lidar(beams=360, max_range=8.0)
    nav = Navigator(planner, robot_radius=0.3, v_max=1.0, dt=0.25)
    nav.reset(goal=(9.0, 0.0), walls=WALLS, bounds=(-10.0, -10.0, 10.0, 10.0))
    pos = rng.uniform(-8, 8, (n, 2))
    keep = ~shapely.intersects(WALLS.buffer(0.5), shapely.points(pos))
    pos = pos[keep]
    ang = rng.uniform(0, 2 * np.pi, len(pos))
    vel = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0.5, 1.3, (len(pos), 1))
    p, v = np.array([-9.0, 0.0]), np.zeros(2)
    gc.collect()
    gc.freeze()
    whole, plan, digest = [], [], hashlib.sha1()
    for _ in range(steps):
        discs = shapely.buffer(shapely.points(pos), 0.3, quad_segs=4)
        ranges = lidar.scan(p, geometry_edges([WALLS, *discs]))
        c0 = time.thread_time()
        d = nav.step_scan(tuple(p), tuple(v), lidar.angles(), ranges, lidar.max_range)
        whole.append((time.thread_time() - c0) * 1e3)
        plan.append(d.info.get("plan_cpu_ms", np.nan))
        v = np.asarray(d.velocity, dtype=float)
        digest.update(v.tobytes())
        p = p + v * 0.25
        pos = pos + vel * 0.25
        vel[np.abs(pos) > 9.5] *= -1  # bounce at the edge of the area
        vel[shapely.intersects(WALLS, shapely.points(pos))] *= -1  # and off the walls
        if np.hypot(*(p - (9.0, 0.0))) < 0.3:
            p = np.array([-9.0, 0.0])
            nav.reset(goal=(9.0, 0.0), walls=WALLS, bounds=(-10.0, -10.0, 10.0, 10.0))
    return np.array(whole), np.array(plan), digest.hexdigest()[:12]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--objects", default="10,20,50")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--scan", action="store_true", help="lidar scans and given walls")
    args = ap.parse_args()
    last = "commands' hash" if args.scan else "overhead median (ms)"
    print(f"| objects | whole step median / p99 (ms) | plan() median (ms) | {last} |")
    print("|---|---|---|---|")
    for n in (int(x) for x in args.objects.split(",")):
        if args.scan:
            whole, plan, tail = run_scan(n, args.steps, args.planner)
        else:
            whole, plan = run(n, args.steps, args.planner)
            tail = f"{np.nanmedian(whole - plan):.2f}"
        print(
            f"| {n} | {np.median(whole):.1f} / {np.percentile(whole, 99):.1f} | "
            f"{np.nanmedian(plan):.1f} | {tail} |"
        )


if __name__ == "__main__":
    main()
