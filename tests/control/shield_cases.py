"""What the shield tests share: its verdicts on first commands, and a random motion of a
robot at the origin."""

from __future__ import annotations

import math

import numpy as np

from safezone.control.shield import PassiveSafetyShield, braking_plans
from safezone.kinematics import braking_twists
from safezone.types import Observation, RobotSpec, RobotState


def shield_verdicts(robot: RobotSpec, obs: Observation, first: np.ndarray, dt: float) -> np.ndarray:
    """Whether a fresh shield passes each first command of ``first`` (velocities, m/s, or
    for a robot with a heading twists), followed by the hardest braking."""
    shield = PassiveSafetyShield()
    shield.reset(robot, dt)
    if robot.kinematics.holonomic:
        return shield.admissible(obs, braking_plans(first, robot.a_max, dt, robot.v_max))
    plans = braking_twists(robot.kinematics, first, robot.v_max, robot.a_max, dt)
    return shield.admissible_twists(obs, plans)


def random_motion(
    rng: np.random.Generator, heading: float, turns: bool, n: int
) -> tuple[RobotState, np.ndarray]:
    """A robot at the origin moving along ``heading`` (rad) at up to 1 m/s (and turning, if
    it ``turns``), and ``n`` random first commands of up to 1 m/s (2 rad/s)."""
    v0 = float(rng.uniform(0.0, 1.0))
    state = RobotState(
        np.zeros(2),
        v0 * np.array([math.cos(heading), math.sin(heading)]),
        heading,
        np.array([v0, float(rng.uniform(-1, 1))]) if turns else None,
    )
    if turns:
        first = np.column_stack([rng.uniform(0, 1, n), rng.uniform(-2, 2, n)])
    else:
        a = rng.uniform(-math.pi, math.pi, n)
        first = rng.uniform(0, 1, (n, 1)) * np.column_stack([np.cos(a), np.sin(a)])
    return state, first
