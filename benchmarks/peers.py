"""Benchmark: per-step latency beside the peers, in one process, interleaved.

One scene for all: an open 20 m × 20 m area, N discs (radius 0.3 m) walking straight at
0.5–1.3 m/s and bouncing off its edges, a robot (radius 0.3 m, 1 m/s) crossing it to a
goal; dt = 0.25 s. At every step each contestant decides once, one after the other, and the
CPU time of the thread is taken around each decision (``time.thread_time``: what deciding
costs one core; this machine's wall time also holds the time the host takes the core
away). The ratios divide medians measured in the same run.

Contestants:

- ``safezone`` and ``orca`` (ours) through the embedding API, the whole ``Navigator.step``
  (checking the input, histories, the observation, the planner, and for ``safezone`` its
  passive-safety shield);
- RVO2 through ``pyrvo``: one ORCA decision of the robot among the N discs (agents moved
  into place, one ``do_step``), as our ``orca`` planner takes it;
- IR-SIM (``ir-sim``, the ``bench`` extra): a world of the same N + 1 discs at the same
  places, with the same goals; one ``env.step()`` of its ``rvo`` behaviour (every agent
  decides by its reciprocal velocity obstacles, then moves) and of its ``orca`` group
  behaviour (one RVO2 step for the group). IR-SIM's agents decide for themselves, so its
  world drifts from ours; the work per step is the same kind (N + 1 agents, the same
  density).

    pip install '.[bench]'
    python benchmarks/peers.py [--objects 20,50] [--steps 60] [--json FILE]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MPLBACKEND", "Agg")  # IR-SIM imports pyplot

import argparse  # noqa: E402
import contextlib  # noqa: E402
import gc  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from safezone.agents.rvo import OrcaParams, OrcaStepper, preferred_velocity  # noqa: E402
from safezone.api import Navigator, Obstacle  # noqa: E402

DT, RADIUS, HALF = 0.25, 0.3, 10.0
START, GOAL = np.array([-9.0, 0.0]), np.array([9.0, 0.0])


class Scene:
    """The N walking discs and the robot, moved by the API contestant's commands."""

    def __init__(self, n: int, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.pos = rng.uniform(-8, 8, (n, 2))
        ang = rng.uniform(0, 2 * np.pi, n)
        self.vel = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0.5, 1.3, (n, 1))
        self.robot = START.copy()
        self.robot_vel = np.zeros(2)

    def obstacles(self) -> list[Obstacle]:
        return [
            Obstacle(tuple(q), velocity=tuple(u), radius=RADIUS, id=i)
            for i, (q, u) in enumerate(zip(self.pos, self.vel, strict=True))
        ]

    def advance(self, robot_velocity: np.ndarray) -> bool:
        """One step; True when the robot reached its goal (it then starts again)."""
        self.robot_vel = np.asarray(robot_velocity, dtype=float)
        self.robot = self.robot + self.robot_vel * DT
        self.pos = self.pos + self.vel * DT
        self.vel[np.abs(self.pos) > HALF - 0.5] *= -1
        if np.hypot(*(self.robot - GOAL)) < RADIUS:
            self.robot, self.robot_vel = START.copy(), np.zeros(2)
            return True
        return False


def _irsim_world(scene: Scene, behavior: str, path: Path) -> None:
    """An IR-SIM world file of the scene's N + 1 discs: omni agents with ``behavior``
    (``rvo``: each agent's own behaviour; ``orca``: the group behaviour)."""
    starts = np.vstack([scene.robot, scene.pos])
    goals = np.vstack([GOAL, np.clip(scene.pos + scene.vel * 40.0, -HALF + 1, HALF - 1)])
    agent: dict = {
        "number": len(starts),
        "distribution": {"name": "manual"},
        "kinematics": {"name": "omni"},
        "shape": {"name": "circle", "radius": RADIUS},
        "state": [[float(x), float(y), 0.0] for x, y in starts],
        "goal": [[float(x), float(y), 0.0] for x, y in goals],
        "vel_max": [1.3, 1.3],
        "vel_min": [-1.3, -1.3],
    }
    if behavior == "rvo":
        agent["behavior"] = {"name": "rvo", "vxmax": 1.3, "vymax": 1.3, "acce": 1.0}
    else:
        agent["group_behavior"] = {"name": "orca"}
    world = {
        "world": {
            "height": 2 * HALF,
            "width": 2 * HALF,
            "offset": [-HALF, -HALF],
            "step_time": DT,
            "sample_time": DT,
            "collision_mode": "unobstructed",
        },
        "robot": [agent],
    }
    path.write_text(yaml.safe_dump(world))


def _irsim_env(scene: Scene, behavior: str, workdir: Path):  # type: ignore[no-untyped-def]
    import irsim

    path = workdir / f"world_{behavior}.yaml"
    _irsim_world(scene, behavior, path)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return irsim.make(str(path), display=False, log_level="ERROR")


def _timed(f: Callable[..., Any], *args: Any) -> tuple[float, Any]:
    """CPU ms of the calling thread for ``f(*args)``, and its result."""
    c0 = time.thread_time()
    out = f(*args)
    return (time.thread_time() - c0) * 1e3, out


def run(n: int, steps: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Per-step CPU ms of each contestant on the scene with ``n`` discs."""
    scene = Scene(n, seed)
    navs = {
        name: Navigator(name, robot_radius=RADIUS, v_max=1.0, dt=DT)
        for name in ("safezone", "orca")
    }
    bounds = (-HALF, -HALF, HALF, HALF)
    for nav in navs.values():
        nav.reset(goal=tuple(GOAL), bounds=bounds)
    stepper = OrcaStepper(DT, OrcaParams())
    times: dict[str, list[float]] = {
        "safezone Navigator.step": [],
        "orca Navigator.step": [],
        "RVO2 (pyrvo), one decision": [],
        "IR-SIM rvo, env.step": [],
        "IR-SIM orca, env.step": [],
    }
    with tempfile.TemporaryDirectory() as tmp, _quiet():
        envs = {b: _irsim_env(scene, b, Path(tmp)) for b in ("rvo", "orca")}
        gc.collect()
        gc.freeze()
        for _ in range(steps):
            obstacles = scene.obstacles()
            p, v = tuple(scene.robot), tuple(scene.robot_vel)
            ms, d = _timed(navs["safezone"].step, p, v, obstacles)
            times["safezone Navigator.step"].append(ms)
            ms, _ = _timed(navs["orca"].step, p, v, obstacles)
            times["orca Navigator.step"].append(ms)
            pref = preferred_velocity(scene.robot, GOAL, 1.0, final=True)
            ms, _ = _timed(
                stepper.velocity,
                scene.robot,
                scene.robot_vel,
                RADIUS,
                1.0,
                pref,
                scene.pos,
                scene.vel,
                np.full(n, RADIUS),
            )
            times["RVO2 (pyrvo), one decision"].append(ms)
            for b, env in envs.items():
                ms, _ = _timed(env.step)
                times[f"IR-SIM {b}, env.step"].append(ms)
            if scene.advance(np.asarray(d.velocity)):
                for nav in navs.values():
                    nav.reset(goal=tuple(GOAL), bounds=bounds)
        for env in envs.values():
            env.end(0)
        gc.unfreeze()
    return {k: np.asarray(v) for k, v in times.items()}


@contextlib.contextmanager
def _quiet():  # type: ignore[no-untyped-def]
    """IR-SIM logs through loguru and prints; keep the table readable."""
    try:
        from loguru import logger

        logger.remove()
    except ImportError:
        pass
    level = logging.root.level
    logging.root.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logging.root.setLevel(level)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--objects", default="20,50")
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--json", type=Path, default=None, help="write the rows here too")
    args = ap.parse_args()
    try:
        import irsim  # noqa: F401
    except ImportError:
        raise SystemExit("peers.py needs IR-SIM: pip install '.[bench]'") from None
    rows = []
    print("CPU ms per step of the deciding thread, median / p99; ratio = median / IR-SIM rvo's")
    for n in (int(x) for x in args.objects.split(",")):
        t = run(n, args.steps)
        ref = float(np.median(t["IR-SIM rvo, env.step"]))
        print(f"\nN = {n} moving discs, {args.steps} steps\n")
        print("| contestant | median / p99 (ms) | ratio to IR-SIM rvo |")
        print("|---|---|---|")
        for name, ms in t.items():
            med, p99 = float(np.median(ms)), float(np.percentile(ms, 99))
            print(f"| {name} | {med:.2f} / {p99:.2f} | {med / ref:.2f} |")
            rows.append(
                {
                    "objects": n,
                    "contestant": name,
                    "median_ms": med,
                    "p99_ms": p99,
                    "ratio_to_irsim_rvo": med / ref,
                }
            )
    if args.json is not None:
        tmp = args.json.with_suffix(args.json.suffix + ".tmp")
        tmp.write_text(json.dumps(rows, indent=1))
        tmp.replace(args.json)


if __name__ == "__main__":
    main()
