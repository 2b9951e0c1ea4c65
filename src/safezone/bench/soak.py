"""A soak run: many planning steps in a dense scene, watching memory and the slowest step.

Episodes of a suite (``crowd-20`` by default: 20 people) are run back to back with one
planner until ``steps`` planning steps have been taken. Every command is checked against
the planner invariants (finite, within ``v_max`` and ``a_max``); exceptions are counted,
not raised. Memory is the process's resident set size, read at the start (after one
warm-up episode) and at the end.
"""

from __future__ import annotations

import time
import traceback
from typing import Any

import numpy as np

from safezone.bench.suites import get_suite
from safezone.control.base import make_planner
from safezone.sim.simulator import Simulator


def rss_mb() -> float:
    """Resident set size of this process, MB (Linux ``/proc``; 0 where unavailable)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _violations(ep: Any) -> int:
    """Commands that are not finite or not executable (beyond ``v_max`` or ``a_max``)."""
    r = ep.scenario.robot
    cmd = ep.commands
    bad = ~np.all(np.isfinite(cmd), axis=1)
    bad |= np.linalg.norm(cmd, axis=1) > r.v_max * (1 + 1e-9) + 1e-12
    if np.isfinite(r.a_max):
        dv = np.linalg.norm(cmd - ep.robot_velocities[:-1], axis=1)
        bad |= dv > r.a_max * ep.scenario.dt * (1 + 1e-9) + 1e-9
    return int(bad.sum())


def soak(
    steps: int = 100_000, suite: str = "crowd-20", planner: str = "safezone", seed: int = 0
) -> dict[str, Any]:
    """Run until ``steps`` planning steps; returns the figures (see the module)."""
    s = get_suite(suite)
    t0 = time.perf_counter()
    done = crashes = violations = episodes = 0
    slowest = (0.0, -1, -1)
    outcomes: dict[str, int] = {}
    rss_start = None
    i = 0
    while done < steps:
        try:
            spec = s.episode(i, seed)
            ep = Simulator(
                spec.scenario(), make_planner(planner), seed=spec.sim_seed, perception="perfect"
            ).run()
        except Exception:  # a crash is a result here, counted and shown
            crashes += 1
            traceback.print_exc()
            i += 1
            continue
        if rss_start is None:
            rss_start = rss_mb()  # after the warm-up episode (caches, JIT, imports)
        done += ep.steps
        episodes += 1
        violations += _violations(ep)
        outcomes[str(ep.outcome)] = outcomes.get(str(ep.outcome), 0) + 1
        if len(ep.plan_ms):
            k = int(np.argmax(ep.plan_ms))
            if ep.plan_ms[k] > slowest[0]:
                slowest = (float(ep.plan_ms[k]), i, k)
        i += 1
    return {
        "suite": suite,
        "planner": planner,
        "steps": done,
        "episodes": episodes,
        "outcomes": outcomes,
        "crashes": crashes,
        "invariant_violations": violations,
        "rss_start_mb": rss_start,
        "rss_end_mb": rss_mb(),
        "slowest_step_ms": slowest[0],
        "slowest_step_at": {"episode": slowest[1], "step": slowest[2]},
        "wall_s": time.perf_counter() - t0,
    }
