"""A long random run of the embedding API with careless and hostile values.

    python benchmarks/api_fuzz.py --calls 50000 --seed 0

Each round builds a ``Navigator`` (random planner and settings, some invalid: a
holonomic, differential-drive or car-like robot, a door span), resets it (random goal,
bounds or open space) and calls ``step`` a few times with random robot states and
obstacles, or ``step_scan`` with random scans (``--scans``, the share of rounds), a robot
with a heading giving its heading and now and then its twist; a share of every value is
drawn from a list of bad ones (NaN, inf, 1e300, strings, empty and ragged lists, shared
ids, ...). Prints the calls made, how many were refused with a ``SafezoneError``, how many
raised anything else (must be 0, listed by type and message) and how many commands were
not finite or not executable (must be 0): a velocity within ``v_max`` and ``a_max·dt`` of
the last for a holonomic robot, a finite twist within the robot's speed and turn-rate
limits for one with a heading.

    python benchmarks/api_fuzz.py --calls 20000 --seed 1 --scans 0.5
"""

from __future__ import annotations

import argparse
import collections
import time
from typing import Any

import numpy as np

from safezone.api import Navigator, Obstacle
from safezone.errors import SafezoneError

PLANNERS = ("safezone", "paper", "orca", "dwa", "shortest-path")
BAD: tuple[Any, ...] = (
    None,
    True,
    float("nan"),
    float("inf"),
    -float("inf"),
    1e300,
    -1.0,
    0,
    "abc",
    "",
    [],
    [1, 2, 3],
    [[0, 0], [1]],
    [(0.0, float("nan"))],
    {"x": 1},
    10**400,
    object(),
)


def _bad(rng: np.random.Generator) -> Any:
    return BAD[int(rng.integers(len(BAD)))]


def _maybe(rng: np.random.Generator, good: Any, p: float = 0.03) -> Any:
    return _bad(rng) if rng.random() < p else good


def _obstacle(rng: np.random.Generator, ids: list[int], i: int) -> Obstacle:
    pos = rng.uniform(-6, 6, 2)
    kw: dict[str, Any] = {"position": _maybe(rng, tuple(pos))}
    if rng.random() < 0.5:
        kw["velocity"] = _maybe(rng, tuple(rng.normal(0, 1, 2)))
    if rng.random() < 0.8:
        kw["radius"] = _maybe(rng, float(rng.uniform(0.1, 0.8)))
    else:
        r = rng.uniform(0.2, 0.6)
        kw["polygon"] = _maybe(rng, [(-r, -r), (r, -r), (r, r), (-r, r)])
    if rng.random() < 0.6:
        # Each obstacle its own id of the round's (tracks come and go), now and then a
        # shared one.
        kw["id"] = _maybe(rng, ids[i % len(ids)] if rng.random() > 0.03 else ids[0])
    if rng.random() < 0.1:
        kw["history"] = _maybe(rng, (pos + rng.normal(0, 0.1, (3, 2))).tolist(), 0.5)
    if rng.random() < 0.1:
        kw["kind"] = _maybe(rng, str(rng.choice(["person", "static", "deterministic"])), 0.5)
    if rng.random() < 0.1:
        kw["max_speed"] = _maybe(rng, float(rng.uniform(0, 3)), 0.5)
    return Obstacle(**kw)


def _kinematics(rng: np.random.Generator) -> dict[str, Any] | None:
    """A robot with a heading (some limits bad), or None (holonomic) half the time."""
    draw = rng.random()
    if draw < 0.3:
        return {
            "model": "diff-drive",
            "omega_max": _maybe(rng, float(rng.uniform(0.5, 3.0)), 0.1),
            "alpha_max": _maybe(rng, float(rng.uniform(1.0, 5.0)), 0.1),
            "v_min": _maybe(rng, float(rng.uniform(-1.0, 0.0)), 0.1),
        }
    if draw < 0.5:
        return {
            "model": "car-like",
            "wheelbase": _maybe(rng, float(rng.uniform(0.2, 1.0)), 0.1),
            "min_turning_radius": _maybe(rng, float(rng.uniform(0.5, 2.0)), 0.1),
        }
    return None


def _scan(rng: np.random.Generator, beams: int) -> tuple[Any, Any, Any]:
    """Angles (rad), ranges (m) and the sensor's range (m) of a random scan, some bad."""
    angles: Any = np.linspace(-np.pi, np.pi, beams, endpoint=False)
    ranges: Any = rng.uniform(0.05, 12.0, beams)
    if rng.random() < 0.1:
        ranges = ranges.tolist()
        ranges[int(rng.integers(beams))] = _bad(rng) if rng.random() < 0.5 else float("nan")
    if rng.random() < 0.03:
        ranges = _bad(rng)
    return _maybe(rng, angles), ranges, _maybe(rng, 10.0)


def _executable(d: Any, nav: Navigator, v: np.ndarray) -> bool:
    """Whether a decision's command is finite and within the robot's limits (see the
    module docstring)."""
    cmd = np.asarray(d.velocity, dtype=float)
    r = nav.robot
    ok = cmd.shape == (2,) and bool(np.all(np.isfinite(cmd)))
    ok = ok and np.hypot(*cmd) <= max(r.v_max, np.hypot(*v)) + 1e-9
    if d.twist is not None:
        tw = np.asarray(d.twist, dtype=float)
        kin = r.kinematics
        return (
            ok
            and tw.shape == (2,)
            and bool(np.all(np.isfinite(tw)))
            and (getattr(kin, "omega_max", None) is None or abs(tw[1]) <= kin.omega_max + 1e-9)
        )
    if ok and np.isfinite(r.a_max):
        ok = np.hypot(*(cmd - v)) <= r.a_max * nav.dt * (1 + 1e-9) + 1e-9
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=50_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scans", type=float, default=0.3, help="share of rounds fed scans")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    calls = refused = planned = bad_commands = 0
    other: collections.Counter[str] = collections.Counter()
    t0 = time.process_time()
    while calls < args.calls:
        ids = [int(x) for x in rng.permutation(40)[: int(rng.integers(8, 20))]]
        settings = {
            "v_max": _maybe(rng, float(rng.uniform(0.3, 2.0))),
            "a_max": _maybe(rng, float(rng.choice([np.inf, rng.uniform(0.5, 4)]))),
            "dt": _maybe(rng, float(rng.choice([0.1, 0.25, 0.4]))),
            "robot_radius": _maybe(rng, float(rng.uniform(0.1, 0.5))),
            "door_span": _maybe(rng, float(rng.choice([0.0, 1.0, 2.0]))),
        }
        kinematics = _kinematics(rng)
        if kinematics is not None:
            settings["kinematics"] = _maybe(rng, kinematics, 0.05)
        planner = str(rng.choice(PLANNERS))
        calls += 2
        try:
            nav = Navigator(planner, **settings)
            bounds = None if rng.random() < 0.3 else _maybe(rng, (-8.0, -8.0, 8.0, 8.0))
            nav.reset(_maybe(rng, tuple(rng.uniform(-6, 6, 2))), bounds=bounds)
        except SafezoneError:
            refused += 1
            continue
        except Exception as exc:
            other[f"setup {type(exc).__name__}: {str(exc)[:80]}"] += 1
            continue
        p = rng.uniform(-5, 5, 2)
        v = np.zeros(2)
        heading = float(rng.uniform(-np.pi, np.pi))
        t = 0.0
        scans = rng.random() < args.scans
        beams = int(rng.choice([8, 90, 360, 720]))
        for _ in range(int(rng.integers(1, 12))):
            t += float(rng.choice([nav.dt, nav.dt, 2 * nav.dt, 0.5 * nav.dt]))
            calls += 1
            pose: dict[str, Any] = {}
            if kinematics is not None or rng.random() < 0.05:
                pose["heading"] = _maybe(rng, heading, 0.05)
                if rng.random() < 0.5:
                    pose["twist"] = _maybe(rng, (float(np.hypot(*v)), 0.0), 0.1)
            when = _maybe(rng, t, 0.03) if rng.random() < 0.5 else None
            where, speed = _maybe(rng, tuple(p), 0.03), _maybe(rng, tuple(v), 0.03)
            try:
                if scans:
                    angles, ranges, max_range = _scan(rng, beams)
                    d = nav.step_scan(where, speed, angles, ranges, max_range, when, **pose)
                else:
                    obstacles = [_obstacle(rng, ids, i) for i in range(int(rng.integers(0, 8)))]
                    d = nav.step(where, speed, obstacles, when, **pose)
            except SafezoneError:
                refused += 1
                continue
            except Exception as exc:
                path = "step_scan" if scans else "step"
                other[f"{path} {type(exc).__name__}: {str(exc)[:80]}"] += 1
                continue
            planned += 1
            ok = _executable(d, nav, v)
            bad_commands += not ok
            if ok:
                v = np.asarray(d.velocity, dtype=float)
                p = np.clip(p + v * nav.dt, -7.5, 7.5)
                if d.twist is not None:
                    heading += float(d.twist[1]) * nav.dt
    cpu = time.process_time() - t0
    print(f"calls {calls}, refused with SafezoneError {refused}, planned steps {planned}")
    print(f"other exceptions {sum(other.values())}, bad commands {bad_commands}, CPU {cpu:.0f} s")
    for msg, n in other.most_common(20):
        print(f"  {n} × {msg}")


if __name__ == "__main__":
    main()
