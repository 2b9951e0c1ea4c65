"""Space never seen is solid to the shield: a braking path that would enter cells the
sensor has never observed fails, as if they were a wall, so that a wall's hidden side or a
corner's shadow is in the proof; once the cells are seen free the same command passes."""

from __future__ import annotations

import numpy as np
import pytest
from shield_cases import shield_verdicts

from safezone.control.shield import PassiveSafetyShield
from safezone.geometry.shapes import disc_vertices
from safezone.kinematics import Kinematics
from safezone.mapping.occupancy import GridSnapshot
from safezone.types import Observation, RobotSpec, RobotState, StaticMap

BOUNDS = (-3.0, -3.0, 3.0, 3.0)
DT = 0.25


def _map(unseen: bool, wall: bool = False) -> StaticMap:
    """A 0.1 m grid over the bounds, all observed free but for a block x 0.5..1.4,
    y -1..1 ahead of the robot: never observed (``unseen``) or observed occupied
    (``wall``)."""
    occupied = np.zeros((60, 60), dtype=bool)
    observed = np.ones_like(occupied)
    block = (slice(20, 40), slice(35, 44))
    observed[block] = not unseen
    occupied[block] = wall
    snap = GridSnapshot((-3.0, -3.0), 0.1, occupied, observed)
    return StaticMap(snap.polygons(), BOUNDS, version=1, grid=snap)


@pytest.mark.parametrize("turns", [False, True])
def test_a_braking_path_into_unseen_cells_fails_as_into_a_wall(turns: bool) -> None:
    kin = Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0) if turns else Kinematics()
    robot = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0, a_max=2.0, kinematics=kin)
    shield = PassiveSafetyShield()
    shield.reset(robot, DT)
    # East at 0.8 m/s: the body's braking path reaches x 0.575 (past the block's 0.5);
    # east at 0.2 m/s stops short of it; west and standing never come near it.
    if turns:
        first = np.array([[0.8, 0.0], [0.2, 0.0], [0.0, 0.0]])
        state = RobotState(np.zeros(2), np.zeros(2), 0.0, np.zeros(2))
    else:
        first = np.array([[0.8, 0.0], [0.2, 0.0], [-0.8, 0.0], [0.0, 0.0]])
        state = RobotState(np.zeros(2), np.zeros(2))

    def verdicts(static: StaticMap) -> list[bool]:
        obs = Observation(0.0, state, (), static)
        return shield_verdicts(robot, obs, first, DT).tolist()

    unseen, wall, seen = verdicts(_map(True)), verdicts(_map(False, True)), verdicts(_map(False))
    assert unseen == wall
    assert unseen[:2] == [False, True] and all(unseen[2:])
    assert all(seen)
