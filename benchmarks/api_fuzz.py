"""A long random run of the embedding API with careless and hostile values.

    python benchmarks/api_fuzz.py --calls 50000 --seed 0

Each round builds a ``Navigator`` (random planner and settings, some invalid), resets it
(random goal, bounds or open space) and calls ``step`` a few times with random robot states
and obstacles, a share of every value drawn from a list of bad ones (NaN, inf, 1e300,
strings, empty and ragged lists, shared ids, ...). Prints the calls made, how many were
refused with a ``SafezoneError``, how many raised anything else (must be 0, listed by
type and message) and how many commands were not finite or not executable (must be 0).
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=50_000)
    ap.add_argument("--seed", type=int, default=0)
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
        }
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
        t = 0.0
        for _ in range(int(rng.integers(1, 12))):
            obstacles = [_obstacle(rng, ids, i) for i in range(int(rng.integers(0, 8)))]
            t += float(rng.choice([nav.dt, nav.dt, 2 * nav.dt, 0.5 * nav.dt]))
            calls += 1
            try:
                d = nav.step(
                    _maybe(rng, tuple(p), 0.03),
                    _maybe(rng, tuple(v), 0.03),
                    obstacles,
                    t=_maybe(rng, t, 0.03) if rng.random() < 0.5 else None,
                )
            except SafezoneError:
                refused += 1
                continue
            except Exception as exc:
                other[f"step {type(exc).__name__}: {str(exc)[:80]}"] += 1
                continue
            planned += 1
            cmd = np.asarray(d.velocity, dtype=float)
            r = nav.robot
            ok = cmd.shape == (2,) and bool(np.all(np.isfinite(cmd)))
            ok = ok and np.hypot(*cmd) <= max(r.v_max, np.hypot(*v)) + 1e-9
            if ok and np.isfinite(r.a_max):
                ok = np.hypot(*(cmd - v)) <= r.a_max * nav.dt * (1 + 1e-9) + 1e-9
            bad_commands += not ok
            if ok:
                v = cmd
                p = np.clip(p + cmd * nav.dt, -7.5, 7.5)
    cpu = time.process_time() - t0
    print(f"calls {calls}, refused with SafezoneError {refused}, planned steps {planned}")
    print(f"other exceptions {sum(other.values())}, bad commands {bad_commands}, CPU {cpu:.0f} s")
    for msg, n in other.most_common(20):
        print(f"  {n} × {msg}")


if __name__ == "__main__":
    main()
