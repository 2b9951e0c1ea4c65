"""Compiled kernels of the planner's hot loops (numba).

:meth:`~safezone.control.safezone_planner.SafeZonePlanner.trajectories` drives every
candidate motion (about 430 a step) through the horizon's 8 steps. In numpy each step is
some 50 array operations on ``(m, 2)`` arrays, and at that size every operation costs its
call, not its arithmetic: about 0.9 ms a step of ``planner_latency.py``'s hall with 20
people, an eighth of the planner's time. The same arithmetic row by row in a compiled loop
costs a few µs. numba is already installed with the package (PySocialForce needs it); the
kernels are compiled on first use and cached on disk.

Every operation is the numpy code's, in its order, in IEEE double precision without fast
math (no reassociation, no fused multiply-add), so the positions are the same numbers bit
for bit (tested against the numpy formulation).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def _compiled(f: Callable[..., Any]) -> Any:
    """``f`` compiled, with numba's on-disk cache where numba finds a place to write it
    (beside this module, or the user's cache directory); where it finds none (a read-only
    install and home), compiled anew in each process rather than failing at import."""
    try:
        return njit(cache=True)(f)
    except RuntimeError:
        return njit(f)


@_compiled
def _limit(
    vx: float, vy: float, cx: float, cy: float, v_max: float, a_max: float, dt: float
) -> tuple[float, float]:
    """:func:`~safezone.control.base.limit_velocities` of one row."""
    s = math.sqrt(vx * vx + vy * vy)
    if s > v_max:
        f = v_max / s
        vx, vy = vx * f, vy * f
    if math.isfinite(a_max):
        dvx, dvy = vx - cx, vy - cy
        n = math.sqrt(dvx * dvx + dvy * dvy)
        lim = a_max * dt
        if n > lim:
            f = lim / n
            vx, vy = cx + dvx * f, cy + dvy * f
        s = math.sqrt(vx * vx + vy * vy)
        if s > v_max:
            f = v_max / s
            vx, vy = vx * f, vy * f
        c = math.sqrt(cx * cx + cy * cy)
        if c - lim > v_max:
            f = (c - lim) / c
            vx, vy = cx * f, cy * f
    return vx, vy


@_compiled
def drive_to_targets(
    act: FloatArray,
    v0: FloatArray,
    targets: FloatArray,
    speeds: FloatArray,
    steps: int,
    dt: float,
    v_max: float,
    a_max: float,
) -> FloatArray:
    """Positions ``(m, steps + 1, 2)`` (m) of a holonomic robot at ``act`` (m) with velocity
    ``v0`` (m/s) driving to each target ``(m, 2)`` (m) at each speed cap ``(m,)`` (m/s): see
    :meth:`~safezone.control.safezone_planner.SafeZonePlanner.trajectories`."""
    m = targets.shape[0]
    pos = np.empty((m, steps + 1, 2))
    two_a = 2 * a_max
    finite_a = math.isfinite(a_max)
    for i in range(m):
        px, py = act[0], act[1]
        vx, vy = v0[0], v0[1]
        pos[i, 0, 0], pos[i, 0, 1] = px, py
        tx, ty = targets[i, 0], targets[i, 1]
        cap = speeds[i]
        for k in range(1, steps + 1):
            rx, ry = tx - px, ty - py
            d = math.sqrt(rx * rx + ry * ry)
            if d > 1e-12:
                ux, uy = rx / d, ry / d
            else:
                ux, uy = 0.0, 0.0
            s = min(cap, d / dt)
            if finite_a:
                s = min(s, math.sqrt(two_a * d))
            vx, vy = _limit(ux * s, uy * s, vx, vy, v_max, a_max, dt)
            px, py = px + vx * dt, py + vy * dt
            pos[i, k, 0], pos[i, k, 1] = px, py
    return pos


@_compiled
def brake_from(first: FloatArray, n_brake: int, a_max: float, dt: float) -> FloatArray:
    """Step velocities ``(M, 1 + n_brake, 2)`` (m/s): each ``first`` ``(M, 2)`` (m/s), then
    ``n_brake`` steps of braking as hard as ``a_max`` (m/s²) allows over steps ``dt`` (s):
    see :func:`~safezone.control.shield.braking_plans` (the limit of a zero command from
    the step before, as :func:`~safezone.control.base.limit_velocities` takes it)."""
    m = first.shape[0]
    out = np.zeros((m, 1 + n_brake, 2))
    for i in range(m):
        vx, vy = first[i, 0], first[i, 1]
        out[i, 0, 0], out[i, 0, 1] = vx, vy
        for j in range(1, 1 + n_brake):
            vx, vy = _limit(0.0, 0.0, vx, vy, np.inf, a_max, dt)
            out[i, j, 0], out[i, j, 1] = vx, vy
    return out
