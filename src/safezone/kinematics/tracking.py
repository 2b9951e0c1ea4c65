"""From a world-frame velocity to a twist the robot can execute.

Planners that think holonomically (``orca``, ``social-force``, ``shortest-path``, ``paper``)
keep doing so on a non-holonomic robot: their velocity ``u`` is *tracked* by a feedback
controller, the adaptation of NH-ORCA (Alonso-Mora et al., 2010) without its error bound
(the bound is the shield's business here, which tests the arcs actually driven):

* the heading error ``e = angle(u) − θ`` (wrapped to ``(−π, π]``) is turned away at
  ``ω = sign(e)·min(|e|/dt, sqrt(2·alpha_max·|e|))``, as fast as the robot can while still
  able to stop turning at the desired heading;
* the forward speed is the part of ``u`` along the heading, ``|u|·cos(e)``, none while
  facing more than 90° away (a differential-drive robot turns on the spot first);
* a robot that may reverse (``v_min < 0``) backs up when ``u`` points more than 120°
  behind it, turning its rear toward ``u``;
* a car-like robot cannot turn without moving: facing away, it keeps going forward at 0.3
  of ``|u|`` on its tightest circle until it faces ``u`` (or reverses, if it may).

The result goes through :func:`~safezone.kinematics.model.limit_twists`, so it is always
executable. A holonomic robot needs none of this: its velocity is its command.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from safezone.kinematics.model import Kinematics, limit_twists

FloatArray = NDArray[np.float64]

#: A car-like robot facing away from its desired velocity turns at this share of it.
CAR_TURN_SPEED = 0.3
#: Backing up once the desired velocity is this far behind (cos of 120°).
REVERSE_COS = -0.5


def wrap(angle: FloatArray) -> FloatArray:
    """Angles (rad) wrapped to ``(−π, π]``."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2 * np.pi)


def track(
    kin: Kinematics,
    velocity: FloatArray,
    heading: FloatArray,
    current: FloatArray,
    v_max: float,
    a_max: float,
    dt: float,
    align: FloatArray | None = None,
    turn_cap: FloatArray | None = None,
) -> FloatArray:
    """Executable twists ``(N, 2)`` (m/s, rad/s) tracking world velocities ``(N, 2)``
    (m/s) from headings ``(N,)`` (rad) and current twists ``(N, 2)`` (see the module).

    ``align`` ``(N,)`` (rad, optional): a robot that turns on the spot does not move
    forward (nor back) until its heading error is within this (turn first, then go: the
    way out of a corner where moving while turning would cut into a wall).
    ``turn_cap`` ``(N,)`` (rad/s, optional): the fastest turn wanted (a turn the robot
    can stop within one step: ``alpha_max·dt``)."""
    u = np.asarray(velocity, dtype=float).reshape(-1, 2)
    theta = np.broadcast_to(np.asarray(heading, dtype=float).reshape(-1), len(u))
    speed = np.hypot(u[:, 0], u[:, 1])
    e = wrap(np.arctan2(u[:, 1], u[:, 0]) - theta)
    cos_e = np.cos(e)
    back = (kin.lowest_speed(v_max) < 0) & (cos_e < REVERSE_COS)
    if kin.model == "car-like":
        forward = speed * np.maximum(cos_e, CAR_TURN_SPEED)
    else:
        forward = speed * np.maximum(cos_e, 0.0)
    v = np.where(back, speed * cos_e, forward)
    err = np.where(back, wrap(e - np.pi), e)
    if align is not None and kin.turns_in_place:
        v = np.where(np.abs(err) > align, 0.0, v)
    rate = np.abs(err) / dt
    if np.isfinite(kin.alpha_max):
        rate = np.minimum(rate, np.sqrt(2 * kin.alpha_max * np.abs(err)))
    if turn_cap is not None:
        rate = np.minimum(rate, turn_cap)
    w = np.where(speed > 0, np.sign(err) * rate, 0.0)
    return limit_twists(kin, np.column_stack([v, w]), current, v_max, a_max, dt)


def world_velocity(twist: FloatArray, heading: FloatArray) -> FloatArray:
    """World-frame velocities ``(N, 2)`` (m/s) of the reference point for twists ``(N, 2)``
    at headings ``(N,)`` (rad): ``v·(cos θ, sin θ)``."""
    twist = np.asarray(twist, dtype=float).reshape(-1, 2)
    theta = np.asarray(heading, dtype=float).reshape(-1)
    return twist[:, :1] * np.column_stack([np.cos(theta), np.sin(theta)])
