"""A map grown onto the robot (lidar cells reach beyond a wall's surface) does not switch
the shield's wall test off: the walls near the robot are taken back by the depth its body
lies in them, so that no motion goes deeper, one along them or out of them passes, and the
walls beyond stay in the proof."""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shield_cases import random_motion, shield_verdicts

from safezone.control.shield import _DEPTH_STEP, _grown_onto_taken_back
from safezone.geometry.shapes import disc_vertices, rectangle_vertices
from safezone.kinematics import Kinematics
from safezone.kinematics.arcs import body_at
from safezone.mapping.occupancy import GridSnapshot, cells_to_geometry
from safezone.types import (
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)

BOUNDS = (-3.0, -3.0, 3.0, 3.0)
DT = 0.25
DISC = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0, a_max=2.0)


def _verdicts(robot: RobotSpec, obs: Observation, first: np.ndarray) -> np.ndarray:
    return shield_verdicts(robot, obs, first, DT)


def _wall_at(x0: float) -> StaticMap:
    """A wall x0 <= x <= x0 + 0.6 over -2 <= y <= 2."""
    return StaticMap(shapely.box(x0, -2.0, x0 + 0.6, 2.0), BOUNDS)


def test_deeper_fails_along_and_out_pass() -> None:
    """A disc 5 cm inside a wall (its right side at x 0.35, the wall from x 0.30): driving
    further in fails, along the wall or out of it passes, standing passes."""
    obs = Observation(0.0, RobotState(np.array([0.05, 0.0]), np.zeros(2)), (), _wall_at(0.3))
    first = np.array([[0.6, 0.0], [0.4, 0.4], [0.0, 0.8], [0.0, -0.8], [-0.6, 0.0], [0, 0]])
    got = _verdicts(DISC, obs, first)
    assert got.tolist() == [False, False, True, True, True, True]


def test_the_wall_beyond_the_depth_stays_in_the_proof() -> None:
    """The seen-only split's seed 8 in small: a cell grown 2 cm onto the robot from a
    pillar's surface. Before, every wall was then left to the planner and a command into the
    pillar passed (the evasion drove into it at 0.9 m/s); now it fails, and one away from
    the pillar passes. The depth taken back is the cell's 2 cm (to one step)."""
    pillar = shapely.box(0.32, -0.3, 0.9, 0.3)
    cell = shapely.box(0.28, -0.05, 0.32, 0.05)  # the grown cell, 2 cm into the body
    static = StaticMap(shapely.union(pillar, cell), BOUNDS)
    obs = Observation(0.0, RobotState(np.zeros(2), np.zeros(2)), (), static)
    first = np.array([[0.8, 0.0], [0.0, 0.8], [-0.8, 0.0]])
    assert _verdicts(DISC, obs, first).tolist() == [False, True, True]
    here = shapely.Polygon(DISC.shape)
    tree = shapely.STRtree(shapely.get_parts(static.obstacles))
    walls, still, depth = _grown_onto_taken_back(tree, [], here, 1.0, 0.3)
    assert not still
    assert 0.02 - 1e-9 <= depth <= 0.02 + 2 * _DEPTH_STEP
    rest = shapely.union_all(walls)
    assert not shapely.relate_pattern(rest, here, "T********")
    # Farther than the depth from the free space the solid is the map's own.
    assert shapely.buffer(pillar, -(depth + 1e-6)).within(rest)
    assert rest.within(static.obstacles)


@st.composite
def grown_scenes(draw):  # type: ignore[no-untyped-def]
    """Random cells (0.1 m) around a robot, some under its rim; a random share of them
    handed over as still objects instead of walls; a round or rectangular, holonomic or
    diff-drive robot."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    turns = draw(st.booleans())
    kin = Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0) if turns else Kinematics()
    shape = draw(st.sampled_from([rectangle_vertices(0.5, 0.3), disc_vertices(0.25, 12)]))
    robot = RobotSpec(shape=shape, v_max=1.0, a_max=2.0, kinematics=kin)
    heading = float(rng.uniform(-math.pi, math.pi))
    cell = 0.1
    n = 60
    centres = (np.indices((n, n)).reshape(2, -1).T[:, ::-1] + 0.5) * cell + BOUNDS[0]
    body = shapely.Polygon(body_at(shape, np.array([0.0, 0.0, heading])))
    depth = shapely.distance(shapely.boundary(body), shapely.points(centres))
    inside = shapely.contains_xy(body, centres[:, 0], centres[:, 1])
    mask = rng.random(len(centres)) < draw(st.sampled_from([0.1, 0.3]))
    mask &= ~(inside & (depth > 0.04))  # cells under the rim only, none deep in the body
    mask = mask.reshape(n, n)
    state, first = random_motion(rng, heading, turns, 30)
    share = draw(st.sampled_from([0.0, 0.3, 1.0]))
    return robot, state, mask, cell, rng.random(mask.shape) < share, first


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grown_scenes())
def test_the_verdicts_do_not_depend_on_how_the_solid_is_given(scene):  # type: ignore[no-untyped-def]
    """The same cells as the map's walls or, some of them, as still objects (a lidar track
    taken for a wall beside the map's cells): the same verdicts, the robot overlapping them
    or not. (Eroding each part by its own depth, tried first, failed this.)"""
    robot, state, mask, cell, as_object, first = scene
    origin = (BOUNDS[0], BOUNDS[1])
    all_walls = StaticMap(cells_to_geometry(mask, origin, cell), BOUNDS)
    objects = []
    for k, (i, j) in enumerate(zip(*np.nonzero(mask & as_object), strict=True)):
        c = np.array([origin[0] + (j + 0.5) * cell, origin[1] + (i + 0.5) * cell])
        square = rectangle_vertices(cell, cell)
        objects.append(
            TrackedObject(
                k, square, c, np.zeros(2), ObjectKind.STATIC, np.array([c, c]), speed_limit=0.0
            )
        )
    split = StaticMap(cells_to_geometry(mask & ~as_object, origin, cell), BOUNDS)
    a = _verdicts(robot, Observation(0.0, state, (), all_walls), first)
    b = _verdicts(robot, Observation(0.0, state, tuple(objects), split), first)
    assert np.array_equal(a, b)


def test_a_tracks_outline_over_space_seen_free_is_no_wall() -> None:
    """The hull of a cluster of returns from two walls beside the robot (a corridor it
    starts in, arena's first scan) covers the robot and the space between them, which the
    beams crossed: only what they did not cross stays solid, so the robot drives along the
    corridor and not into its walls (before, every motion failed, and it stood for a
    second at the start of arena's problems)."""
    occupied = np.zeros((60, 60), dtype=bool)
    occupied[10:50, 34:35] = occupied[10:50, 45:46] = True  # walls at x 0.4..0.5, 1.5..1.6
    observed = np.zeros_like(occupied)
    observed[10:50, 34:46] = True  # the walls and the corridor between them
    snap = GridSnapshot((-3.0, -3.0), 0.1, occupied, observed)
    static = StaticMap(snap.polygons(), BOUNDS, version=1, grid=snap)
    hull = rectangle_vertices(1.2, 4.0)  # x 0.4..1.6, y -2..2: the track's outline
    track = TrackedObject(
        0,
        hull,
        np.array([1.0, 0.0]),
        np.zeros(2),
        ObjectKind.STATIC,
        np.array([[1.0, 0.0], [1.0, 0.0]]),
        speed_limit=0.0,
    )
    state = RobotState(np.array([1.0, 0.0]), np.zeros(2))
    obs = Observation(0.0, state, (track,), static)
    # along the corridor both ways, into the left wall, standing
    first = np.array([[0.0, 0.8], [0.0, -0.8], [-0.8, 0.0], [0.0, 0.0]])
    assert _verdicts(DISC, obs, first).tolist() == [True, True, False, True]
