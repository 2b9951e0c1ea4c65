"""The shield asks the walls part by part (an STRtree) instead of as one union: the same
verdicts, on maps of many small parts with still objects beside them."""

from __future__ import annotations

import math
from unittest import mock

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shield_cases import random_motion, shield_verdicts

from safezone.control import shield as shield_module
from safezone.control.shield import PassiveSafetyShield, braking_plans
from safezone.geometry.shapes import disc_vertices, rectangle_vertices
from safezone.kinematics import Kinematics
from safezone.mapping.occupancy import cells_to_geometry
from safezone.types import (
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)

BOUNDS = (-3.0, -3.0, 3.0, 3.0)


class _Union:
    """The walls and still objects as one union, asked as the shield asked it before the
    STRtree (its exact distance for the gap)."""

    def __init__(self, tree: shapely.STRtree, extra: list[shapely.Geometry]):
        self.geom = shapely.union_all([*tree.geometries, *extra])

    def overlaps(self, geoms):  # type: ignore[no-untyped-def]
        g = np.asarray(geoms, dtype=object).reshape(-1)
        return shapely.relate_pattern(self.geom, g, "T********")

    def closer_than(self, geoms, dist):  # type: ignore[no-untyped-def]
        g = np.asarray(geoms, dtype=object).reshape(-1)
        return shapely.distance(self.geom, g) < np.asarray(dist, dtype=float).reshape(-1)

    def gap(self, geom):  # type: ignore[no-untyped-def]
        return float(shapely.distance(self.geom, geom))


@st.composite
def scenes(draw):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    turns = draw(st.booleans())
    kin = Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0) if turns else Kinematics()
    shape = draw(st.sampled_from([rectangle_vertices(0.5, 0.3), disc_vertices(0.25, 12)]))
    robot = RobotSpec(
        shape=shape, v_max=1.0, a_max=draw(st.sampled_from([1.0, 2.0])), kinematics=kin
    )
    # Walls of many cells (0.25 m) blocked at random, none under the robot.
    cell = 0.25
    mask = rng.random((24, 24)) < draw(st.sampled_from([0.05, 0.15, 0.3]))
    mask[10:14, 10:14] = False
    walls = cells_to_geometry(mask, (BOUNDS[0], BOUNDS[1]), cell)
    heading = float(rng.uniform(-math.pi, math.pi))
    objs = []
    for i in range(int(rng.integers(0, 4))):
        pos = rng.uniform(-1.5, 1.5, 2)
        ob = disc_vertices(float(rng.uniform(0.1, 0.3)), 10)
        still = rng.random() < 0.6
        vel = np.zeros(2) if still else rng.uniform(-1, 1, 2)
        objs.append(
            TrackedObject(
                i,
                ob,
                pos,
                vel,
                ObjectKind.STATIC if still else ObjectKind.NONDETERMINISTIC,
                np.array([pos - vel * 0.25, pos]),
                speed_limit=0.0 if still else 1.0,
            )
        )
    state, first = random_motion(rng, heading, turns, 40)
    obs = Observation(0.0, state, tuple(objs), StaticMap(walls, BOUNDS))
    return robot, obs, first


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes(), st.sampled_from([5.0, 0.3]))
def test_the_walls_asked_part_by_part_give_the_unions_verdicts(scene, look):  # type: ignore[no-untyped-def]
    """``look``: how far the shield looks for walls (0.3 m: its gap is mostly the bound)."""
    robot, obs, first = scene
    dt = 0.25

    def verdicts() -> np.ndarray:
        return shield_verdicts(robot, obs, first, dt)

    with mock.patch.object(shield_module, "_WALL_LOOK", look):
        parts = verdicts()
    with mock.patch.object(shield_module, "_Solid", _Union):
        union = verdicts()
    assert np.array_equal(parts, union)


def test_a_robot_touching_a_wall_may_drive_along_it_and_not_into_it():
    """Touching is not overlapping: a robot whose side lies on a wall cell's edge is not
    "inside" the walls (which would leave them to the planner), so driving into the wall
    fails and driving along it passes; the same as the union's answers."""
    robot = RobotSpec(shape=rectangle_vertices(0.5, 0.3), v_max=1.0, a_max=2.0)
    cells = np.zeros((24, 24), dtype=bool)
    cells[12, 8:16] = True  # the row of cells y 0.0..0.25 over x -1..1; the robot's top at 0
    walls = cells_to_geometry(cells, (BOUNDS[0], BOUNDS[1]), 0.25)
    state = RobotState(np.array([0.0, -0.15]), np.zeros(2), 0.0, None)
    obs = Observation(0.0, state, (), StaticMap(walls, BOUNDS))
    first = np.array([[0.3, 0.0], [0.0, 0.3], [0.0, -0.3]])  # along, into, away
    expected = np.array([True, False, True])
    for solid in (shield_module._Solid, _Union):
        with mock.patch.object(shield_module, "_Solid", solid):
            shield = PassiveSafetyShield()
            shield.reset(robot, 0.25)
            got = shield.admissible(obs, braking_plans(first, robot.a_max, 0.25, robot.v_max))
        assert np.array_equal(got, expected), solid
