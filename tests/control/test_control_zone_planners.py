import dataclasses
import itertools
import types

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from safezone.control import make_planner
from safezone.geometry.shapes import disc_vertices, rectangle_vertices
from safezone.kinematics import Kinematics
from safezone.mapping.occupancy import GridSnapshot
from safezone.metrics import summarize
from safezone.planning.geodesic import geodesic_map
from safezone.scenario import load_scenario, load_scenario_text
from safezone.sim import run_episode
from safezone.types import (
    DecisionMode,
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)

ROBOT = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0)
DT = 0.25


def _scene(draw_objects):
    static = StaticMap(obstacles=shapely.box(4.0, 1.0, 5.0, 6.0), bounds=(0.0, 0.0, 10.0, 8.0))
    objs = []
    for i, (x, y, heading, speed, kind, r) in enumerate(draw_objects):
        pos = np.array([x, y])
        vel = speed * np.array([np.cos(heading), np.sin(heading)])
        hist = np.vstack([pos - vel * DT * j for j in range(5, -1, -1)])
        shape = disc_vertices(r, 12) if i % 2 else rectangle_vertices(2 * r, r)
        objs.append(TrackedObject(i, shape, pos, vel, kind, hist))
    return static, tuple(objs)


object_strategy = st.tuples(
    st.floats(0.5, 9.5),
    st.floats(0.5, 7.5),
    st.floats(0, 2 * np.pi),
    st.floats(0, 1.5),
    st.sampled_from(list(ObjectKind)),
    st.floats(0.1, 0.6),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(object_strategy, min_size=0, max_size=6), st.floats(0.5, 3.5), st.floats(0.5, 7.5))
def test_paper_q_is_admissible_by_an_exact_test(objects, rx, ry):
    static, objs = _scene(objects)
    planner = make_planner("paper", n_directions=24, samples=2)
    goal = np.array([9.0, 4.0])
    planner.reset(goal, static, ROBOT, DT)
    geo = geodesic_map(static, ROBOT.shape)
    act = np.array([rx, ry])
    if not geo.graph.contains(act)[0]:
        return
    obs = Observation(0.0, RobotState(act, np.zeros(2)), objs, static)
    dec = planner.plan(obs)
    assert np.all(np.isfinite(dec.velocity))
    assert np.linalg.norm(dec.velocity) <= ROBOT.v_max + 1e-9
    if dec.mode == DecisionMode.NORMAL:
        zone = dec.zones[0]
        seg = shapely.LineString([act, dec.target])
        assert not zone.intersects(seg)
        assert geo.graph.free.covers(seg)
    else:
        assert dec.mode in (
            DecisionMode.SKIP_ZONE,
            DecisionMode.LEAST_PROBABILITY,
            DecisionMode.BRAKE,
        )


def test_q_converges_as_the_resolution_is_refined():
    static, objs = _scene([(6.5, 4.0, np.pi, 0.8, ObjectKind.NONDETERMINISTIC, 0.3)])
    goal = np.array([9.0, 4.0])
    act = np.array([2.0, 4.0])
    obs = Observation(0.0, RobotState(act, np.zeros(2)), objs, static)
    geo = geodesic_map(static, ROBOT.shape)
    values = []
    for n in (16, 64, 256, 1024):
        p = make_planner("paper", n_directions=n, samples=4)
        p.reset(goal, static, ROBOT, DT)
        q = p.plan(obs).target
        values.append(float(geo.to_goal(goal).distance(q)[0]))
    # Refining never makes the answer worse, and the changes shrink (first order in the
    # angular step: the optimum lies on a zone boundary between two rays).
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(values))
    diffs = np.abs(np.diff(values))
    assert diffs[-1] < diffs[0] and diffs[-1] <= 0.01 * values[-1]


ROOM = """
dt: 0.25
time_limit: 60
bounds: [0, 0, 12, 8]
robot: {start: [1, 1], goal: [11, 7], v_max: 1.0}
objects:
  - shape: {type: polygon, vertices: [[4, 0], [5, 0], [5, 5], [4, 5]]}
  - shape: {type: polygon, vertices: [[7, 3], [9, 3], [9, 4], [7.8, 4], [7.8, 8], [7, 8]]}
"""


@pytest.mark.parametrize("planner", ["paper", "safezone"])
def test_static_map_progress_never_reverses_and_cost_is_near_one(planner):
    sc = load_scenario_text(ROOM)
    ep = run_episode(sc, make_planner(planner), seed=0, perception="perfect")
    s = summarize(ep)
    assert s["success"] and s["cost_J"] <= 1.05
    sp = (
        geodesic_map(sc.world.static_map(), sc.robot.shape)
        .to_goal(sc.goal)
        .distance(ep.robot_positions)
    )
    assert np.all(np.diff(sp) <= 1e-9)


@pytest.mark.parametrize("planner", ["paper", "safezone"])
@pytest.mark.parametrize("scenario", ["default", "movingai/arena"])
def test_planners_run_on_builtin_scenarios(planner, scenario):
    sc = load_scenario(scenario)
    ep = run_episode(sc, make_planner(planner), seed=0, perception="perfect")
    assert ep.steps > 0 and np.all(np.isfinite(ep.commands))
    assert np.linalg.norm(ep.robot_velocities, axis=1).max() <= sc.robot.v_max + 1e-9


@pytest.mark.parametrize("heading", [np.pi / 2, -np.pi / 2, 0.0])
def test_safezone_steps_out_of_a_wall_mapped_onto_it(heading: float) -> None:
    """A map built from lidar can grow onto the robot (cells stick out of a curved surface,
    more of them as more of it is seen): the robot, 5 cm inside the grown wall and moving
    along it, gets out of it at once instead of going deeper, though its way to the goal
    hugs that wall."""
    occupied = np.zeros((80, 100), dtype=bool)
    occupied[0:40, 40:46] = True  # a wall at 4.0 <= x <= 4.6, 0 <= y <= 4
    snap = GridSnapshot((0.0, 0.0), 0.1, occupied, np.ones_like(occupied))
    wall = snap.polygons()
    static = StaticMap(wall, (0.0, 0.0, 10.0, 8.0), version=2, grid=snap)
    robot = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0, a_max=2.0)
    planner = make_planner("safezone")
    planner.reset(np.array([4.3, 4.8]), static, robot, DT)  # round the wall's top end
    act = np.array([4.85, 3.0])  # 5 cm inside the grown wall
    vel = 0.8 * np.array([np.cos(heading), np.sin(heading)])
    dec = planner.plan(Observation(0.0, RobotState(act, vel), (), static))
    nxt = act + dec.velocity * DT
    assert wall.distance(shapely.Point(nxt)) > wall.distance(shapely.Point(act))


def test_local_walls_follow_the_map_in_use() -> None:
    """The boundary edges near the robot come from the map given now, also when an earlier
    map has been freed and the new one takes its place in memory (an ``id()`` key was
    reused that way and handed the planner an old map's walls, so that results depended
    on what the process had run before)."""
    planner = make_planner("safezone")
    box = StaticMap(shapely.box(4.0, 1.0, 5.0, 6.0), (0.0, 0.0, 10.0, 8.0), version=1)
    planner.reset(np.array([9.0, 4.0]), box, ROBOT, DT)
    at = np.array([2.0, 4.0])
    for k in range(10):
        x = 3.0 + 0.3 * k
        free = shapely.difference(shapely.box(0.0, 0.0, 10.0, 8.0), shapely.box(x, 1.0, x + 1, 6))
        geo = types.SimpleNamespace(graph=types.SimpleNamespace(free=free))
        xs = planner._local_walls(geo, at)[..., 0]  # type: ignore[arg-type]
        inner = xs[(xs > 0.5) & (xs < 9.5)]
        assert inner.min() == pytest.approx(x) and inner.max() == pytest.approx(x + 1.0)
        del geo, free


def test_person_margin_keeps_the_robot_that_much_farther_from_people_only() -> None:
    """A person 1.2 m ahead of the robot on its way, who has just stopped: with no margin
    it drives towards them, with 0.6 m the first step's end keeps 0.6 m more clearance
    from them than the zones alone ask; a wall-like static object is not grown."""
    static = StaticMap(obstacles=shapely.GeometryCollection(), bounds=(0.0, 0.0, 10.0, 6.0))
    person = disc_vertices(0.25, 12)
    hist = np.vstack([[[3.0, 3.0]], np.tile([3.5, 3.0], (5, 1))])
    objs = (
        TrackedObject(
            0, person, np.array([3.5, 3.0]), np.zeros(2), ObjectKind.NONDETERMINISTIC, hist
        ),
    )
    obs = Observation(0.0, RobotState(np.array([2.0, 3.0]), np.zeros(2)), objs, static)
    near = {}
    for margin in (0.0, 0.6):
        planner = make_planner("safezone", shield=False, person_margin=margin)
        planner.reset([9.0, 3.0], static, ROBOT, DT)
        grown = planner._with_person_margin(obs).objects[0].shape
        radius = float(np.hypot(*grown.T).max())
        assert radius == pytest.approx(0.25 + margin, abs=0.02)
        zones = planner._builder.build(planner._with_person_margin(obs).objects, [None], DT, 1)
        near[margin] = zones.contains_points(np.array([[2.75, 3.0]]), 1)[0]
    # 0.95 m from the person's centre: outside the zone without the margin, inside with it.
    assert not near[0.0] and near[0.6]
    static_obj = objs[0].__class__(
        1, person, np.array([3.5, 3.0]), np.zeros(2), ObjectKind.STATIC, hist
    )
    same = make_planner("safezone", shield=False, person_margin=0.6)
    same.reset([9.0, 3.0], static, ROBOT, DT)
    kept = same._with_person_margin(Observation(0.0, obs.robot, (static_obj,), static)).objects[0]
    assert kept.shape is person
    assert make_planner("safezone", person_margin=0.6).config()["person_margin"] == 0.6
    assert make_planner("safezone").config()["person_margin"] is None


def test_person_margin_leaves_out_people_who_stand_and_turns_on_with_a_heading() -> None:
    """The margin is for people who walk: a person whose last ``wary_steps`` observed
    steps were all still (at their destination), or who has never been seen moving, keeps
    their own zone, one who moved within them is grown; by default a differential-drive
    robot keeps 0.3 m from such people and a holonomic or car-like one none, and a margin
    given applies to any."""
    static = StaticMap(obstacles=shapely.GeometryCollection(), bounds=(0.0, 0.0, 10.0, 6.0))
    person = disc_vertices(0.25, 12)
    robot = RobotState(np.array([2.0, 3.0]), np.zeros(2), 0.0, np.zeros(2))
    diff = RobotSpec(
        shape=disc_vertices(0.3, 16),
        v_max=1.0,
        a_max=1.0,
        kinematics=Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0),
    )

    def radius(planner, still: int, walked: bool = True) -> float:
        # ``still`` observed steps at rest after walking up at 1 m/s (or never seen walking)
        came = [[3.5 - 0.25 * k, 3.0] for k in range(3, 0, -1)] if walked else np.zeros((0, 2))
        hist = np.vstack([came, np.tile([3.5, 3.0], (still + 1, 1))])
        obj = TrackedObject(0, person, hist[-1], np.zeros(2), ObjectKind.NONDETERMINISTIC, hist)
        grown = planner._with_person_margin(Observation(0.0, robot, (obj,), static))
        return float(np.hypot(*grown.objects[0].shape.T).max())

    car = dataclasses.replace(
        diff, kinematics=Kinematics("car-like", wheelbase=0.5, min_turning_radius=1.0)
    )
    cases = ((ROBOT, None, 0.0), (diff, None, 0.3), (car, None, 0.0), (ROBOT, 0.4, 0.4))
    for spec, margin, expected in cases:
        planner = make_planner("safezone", shield=False, person_margin=margin)
        planner.reset([9.0, 3.0], static, spec, DT)
        wary = planner.wary_steps
        assert radius(planner, wary - 1) == pytest.approx(0.25 + expected, abs=0.02)
        assert radius(planner, wary) == pytest.approx(0.25, abs=0.02)
        # first seen standing: no evidence of walking, however short the history
        assert radius(planner, 0, walked=False) == pytest.approx(0.25, abs=0.02)
        assert radius(planner, 2, walked=False) == pytest.approx(0.25, abs=0.02)
    # a margin given holds for any robot; the default follows the robot of each reset
    planner.reset([9.0, 3.0], static, diff, DT)
    assert radius(planner, 0) == pytest.approx(0.65, abs=0.02)
    auto = make_planner("safezone", shield=False)
    auto.reset([9.0, 3.0], static, diff, DT)
    assert radius(auto, 0) == pytest.approx(0.55, abs=0.02)
    auto.reset([9.0, 3.0], static, ROBOT, DT)
    assert radius(auto, 0) == pytest.approx(0.25, abs=0.02)


@pytest.mark.parametrize("bad", [-0.1, float("inf"), float("nan"), "1", True])
def test_person_margin_is_checked(bad: object) -> None:
    from safezone.errors import SafezoneError

    with pytest.raises(SafezoneError, match="person_margin"):
        make_planner("safezone", person_margin=bad)


def _walker_zone_area(history: np.ndarray, **config) -> float:
    """Area (m²) of the horizon's zone of one person with this position history, as
    ``safezone`` plans (no walls near)."""
    static = StaticMap(obstacles=shapely.Polygon(), bounds=(-20.0, -20.0, 20.0, 20.0))
    vel = (history[-1] - history[-2]) / DT
    person = TrackedObject(
        0, disc_vertices(0.3, 16), history[-1], vel, ObjectKind.NONDETERMINISTIC, history
    )
    planner = make_planner("safezone", shield=False, **config)
    planner.reset(np.array([10.0, 0.0]), static, ROBOT, DT)
    obs = Observation(0.0, RobotState(np.array([0.0, 0.0]), np.zeros(2)), (person,), static)
    return float(planner.plan(obs).zones[-1].area)


def test_safezone_sizes_each_persons_zone_from_their_own_residuals():
    """A person who walks straight gets a narrower zone than one who zig-zags at the same
    speed (their one-step heading residuals), a history of two points the floors' zone
    between the two; with ``spread_history=1`` (no residuals) the zig-zagger gets the
    floors' zone too."""
    n = 8
    straight = np.column_stack([np.arange(n) * 0.25, np.full(n, 3.0)])
    turns = np.where(np.arange(n - 1) % 2, 0.4, -0.4)
    zigzag = np.vstack(
        [
            [0.0, 3.0],
            [0.0, 3.0] + np.cumsum(0.25 * np.column_stack([np.cos(turns), np.sin(turns)]), axis=0),
        ]
    )
    zigzag[-1] = zigzag[-2] + (straight[-1] - straight[-2])  # the same last step
    narrow, wide = _walker_zone_area(straight), _walker_zone_area(zigzag)
    floors = _walker_zone_area(straight[-2:])
    assert narrow < 0.9 * floors and wide > 1.2 * floors
    assert _walker_zone_area(zigzag, spread_history=1) == pytest.approx(floors)


def _stand_before_a_blocked_doorway(movable: bool) -> np.ndarray:
    """Where ``safezone`` comes to stand when three people stand just beyond a doorway
    (a wall at x 3.0-3.2, the doorway y 2-4) on its way; ``movable``: the doorway was seen
    closed before, so a door may come back into it."""
    from safezone.types import MovableStructure

    wall = shapely.union(shapely.box(3.0, 0.0, 3.2, 2.0), shapely.box(3.0, 4.0, 3.2, 6.0))
    door = MovableStructure(
        source=shapely.union(shapely.box(3.0, 1.9, 3.2, 2.0), shapely.box(3.0, 4.0, 3.2, 4.1)),
        region=shapely.box(2.9, 2.0, 3.3, 4.0),
        speed_limit=0.8,
    )
    static = StaticMap(wall, (0.0, 0.0, 8.0, 6.0), movable=(door,) if movable else ())
    people = tuple(
        TrackedObject(
            i,
            disc_vertices(0.25, 12),
            np.array([3.8, y]),
            np.zeros(2),
            ObjectKind.NONDETERMINISTIC,
            np.tile([3.8, y], (6, 1)),
        )
        for i, y in enumerate((2.3, 3.0, 3.7))
    )
    planner = make_planner("safezone")
    planner.reset([6.5, 3.0], static, ROBOT, DT)
    p = np.array([1.0, 3.0])
    for k in range(40):
        dec = planner.plan(Observation(k * DT, RobotState(p, np.zeros(2)), people, static))
        p = p + np.asarray(dec.velocity) * DT
    return p


def test_safezone_does_not_wait_in_a_doorway_whose_door_may_come_back():
    # Nothing seen to move: it waits as near the people as it may, in the doorway.
    assert _stand_before_a_blocked_doorway(False)[0] > 2.6
    # The doorway seen closed before: it waits before it, out of the door's way.
    assert _stand_before_a_blocked_doorway(True)[0] <= 2.6


def test_safezone_still_arrives_at_a_goal_in_such_a_doorway():
    from safezone.types import MovableStructure

    wall = shapely.union(shapely.box(3.0, 0.0, 3.2, 2.0), shapely.box(3.0, 4.0, 3.2, 6.0))
    door = MovableStructure(shapely.box(3.0, 1.9, 3.2, 2.0), shapely.box(2.9, 2.0, 3.3, 4.0), 0.8)
    static = StaticMap(wall, (0.0, 0.0, 8.0, 6.0), movable=(door,))
    planner = make_planner("safezone")
    planner.reset([3.1, 3.0], static, ROBOT, DT)
    p = np.array([1.0, 3.0])
    for k in range(20):
        dec = planner.plan(Observation(k * DT, RobotState(p, np.zeros(2)), (), static))
        p = p + np.asarray(dec.velocity) * DT
    assert np.hypot(*(p - [3.1, 3.0])) < 0.05


def test_a_reused_planner_takes_the_walls_of_its_new_map() -> None:
    """The walls were kept by the map's version alone, so a planner reset onto another map
    of the same version (every map a scenario builds is version 0) kept the old walls for
    its wall-aware forecasts."""
    robot = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0)
    bounds = (-10.0, -10.0, 10.0, 10.0)
    first = StaticMap(shapely.box(2.0, -1.0, 3.0, 1.0), bounds)
    second = StaticMap(shapely.box(-1.0, 4.0, 1.0, 5.0), bounds)
    planner = make_planner("safezone").planner
    for smap, wall in ((first, (2.5, 0.0)), (second, (0.0, 4.5))):
        planner.reset(np.array([5.0, 5.0]), smap, robot, 0.25)
        obs = Observation(0.0, RobotState(np.zeros(2), np.zeros(2)), (), smap)
        walls = planner._walls(obs.static_map)
        assert walls.contains(shapely.Point(wall))
        other = (0.0, 4.5) if smap is first else (2.5, 0.0)
        assert not walls.contains(shapely.Point(other))


def test_annular_zones_let_the_robot_follow_a_person_who_walks_on_ahead() -> None:
    """A person walks at 1 m/s along the robot's way, 1.6 m ahead: the plain zones hold
    where they are now at every step of the horizon, so the robot turns aside; the annular
    ones leave behind where they surely are no longer, and it follows straight on (the
    shield passes both)."""
    static = StaticMap(obstacles=shapely.GeometryCollection(), bounds=(0.0, 0.0, 12.0, 6.0))
    pos, vel = np.array([3.6, 3.0]), np.array([1.0, 0.0])
    hist = np.vstack([pos - vel * DT * j for j in range(7, -1, -1)])
    person = TrackedObject(0, disc_vertices(0.3, 12), pos, vel, ObjectKind.NONDETERMINISTIC, hist)
    obs = Observation(
        0.0, RobotState(np.array([2.0, 3.0]), np.array([1.0, 0.0])), (person,), static
    )
    out = {}
    for annular in (False, True):
        planner = make_planner("safezone", annular=annular)
        planner.reset([11.0, 3.0], static, ROBOT, DT)
        out[annular] = planner.plan(obs)
    assert out[True].velocity == pytest.approx([1.0, 0.0])
    assert abs(out[False].velocity[1]) > 0.1
    assert not out[True].info["shielded"] and not out[False].info["shielded"]
    assert make_planner("safezone", annular=True).config()["annular"] is True
    assert "annular" not in make_planner("safezone").config()


def test_the_lookahead_only_ranks_and_with_nobody_about_changes_nothing() -> None:
    """With nobody about the lookahead's delay is zero everywhere (the sweep with the
    objects is the sweep without), so every decision is the plain rule's; with a crowd
    the decision is still one the shield passes (it ranks what is admissible)."""
    sc = load_scenario_text(ROOM)
    eps = [
        run_episode(sc, make_planner("safezone", lookahead=la), seed=0, perception="perfect")
        for la in (0, 16)
    ]
    assert np.array_equal(eps[0].commands, eps[1].commands)
    assert make_planner("safezone", lookahead=16).config()["lookahead"] == 16
    assert "lookahead" not in make_planner("safezone").config()


@pytest.mark.parametrize(
    "bad",
    [
        {"lookahead": -1},
        {"lookahead": True},
        {"lookahead": 2.5},
        {"lookahead": 4},  # (not beyond turn_score_step)
        {"lookahead": 16, "lookahead_margin": -0.1},
        {"lookahead": 16, "lookahead_weight": float("inf")},
        {"lookahead": 16, "lookahead_standing_margin": -0.5},
    ],
)
def test_lookahead_parameters_are_checked(bad: dict[str, object]) -> None:
    from safezone.errors import SafezoneError

    field = list(bad)[-1]  # (the one that is wrong)
    with pytest.raises(SafezoneError, match=field):
        make_planner("safezone", **bad)


def test_the_planner_gives_one_who_stands_the_wider_berth_it_is_told() -> None:
    """A person standing 2 m ahead, 0.2 m off the robot's line: with
    ``lookahead_standing_margin`` 0.6 m the robot turns away from them more steeply than
    with the 0.1 m floor."""
    static = StaticMap(obstacles=shapely.GeometryCollection(), bounds=(0.0, 0.0, 12.0, 6.0))
    pos = np.array([4.0, 3.2])
    person = TrackedObject(
        0,
        disc_vertices(0.3, 12),
        pos,
        np.zeros(2),
        ObjectKind.NONDETERMINISTIC,
        np.repeat(pos[None], 8, axis=0),
    )
    obs = Observation(
        0.0, RobotState(np.array([2.0, 3.0]), np.array([1.0, 0.0])), (person,), static
    )
    away = {}
    for margin in (0.0, 0.6):
        planner = make_planner("safezone", lookahead=16, lookahead_standing_margin=margin)
        planner.reset([11.0, 3.0], static, ROBOT, DT)
        v = planner.plan(obs).velocity
        away[margin] = -v[1] / v[0]  # (the slope away from the person)
    assert away[0.0] > 0 and away[0.6] > away[0.0] + 0.1


def test_the_crowd_planner_is_safezone_with_its_own_defaults_and_overrides() -> None:
    from safezone.control.base import shielded_by_default
    from safezone.control.safezone_planner import CROWD_DEFAULTS

    crowd = make_planner("safezone-crowd", shield=False)
    assert crowd.name == "safezone-crowd" and shielded_by_default("safezone-crowd")
    cfg = crowd.config()
    assert {k: cfg[k] for k in CROWD_DEFAULTS} == CROWD_DEFAULTS
    # Every option stays the user's: the same episode as safezone told the same options.
    sc = dataclasses.replace(load_scenario("default"), time_limit=4.0)
    same = make_planner("safezone", **{**CROWD_DEFAULTS, "lookahead": 8})
    eps = [
        run_episode(sc, pl, seed=3, perception="perfect")
        for pl in (make_planner("safezone-crowd", lookahead=8), same)
    ]
    assert make_planner("safezone-crowd", lookahead=8).planner.config()["lookahead"] == 8
    assert np.array_equal(eps[0].commands, eps[1].commands)


def _grid_map(occupied: np.ndarray) -> StaticMap:
    snap = GridSnapshot((0.0, 0.0), 0.5, occupied, np.ones_like(occupied))
    ny, nx = occupied.shape
    return StaticMap(snap.polygons(), (0.0, 0.0, 0.5 * nx, 0.5 * ny), grid=snap)


def _zigzag_cells() -> np.ndarray:
    occ = np.zeros((24, 40), dtype=bool)  # 20 m × 12 m
    for j, c in enumerate(range(6, 40, 8)):  # five walls, each open at the other end
        occ[:, c] = True
        occ[(slice(19, 24) if j % 2 == 0 else slice(0, 5)), c] = False
    return occ


def _scattered_cells() -> np.ndarray:
    occ = np.random.default_rng(0).random((24, 40)) < 0.1
    occ[0:3, 0:4] = occ[20:, 36:] = False  # (the start's and the goal's corners free)
    return occ


@pytest.mark.parametrize("cells", [_zigzag_cells, _scattered_cells])
def test_safezone_on_a_grid_map_drives_the_exact_geodesic(cells) -> None:  # type: ignore[no-untyped-def]
    """On a grid map (as from lidar, or a large map) the way is ranked through the next
    bend of the way, not by the grid field alone, which bends the path toward the grid's
    16 directions, and the bend itself is a candidate; past a near bend, through the bends
    beyond it: the time within 2 % of the exact geodesic's at full speed (46.5 and 20.5 s
    for 45.9 and 20.4 s; through the near bend alone 56.0 and 23.5 s, the robot creeping
    round each grown wall end), the path within 1.5 % of it (1.0117 and 1.0040: a step of
    0.25 m keeps outside a wall end's arc, so it is a few cm wider at each of the zigzag's
    hairpins; 1.0024 and 1.0018 creeping; with the field alone 1.023 and 1.022; without
    the bend as a candidate 1.0077 and 1.0039)."""
    static = _grid_map(cells())
    start, goal = np.array([1.3, 1.1]), np.array([18.6, 10.9])
    planner = make_planner("safezone")
    planner.reset(goal, static, ROBOT, DT)
    x, v = start.copy(), np.zeros(2)
    visited = [x]
    for k in range(400):
        dec = planner.plan(Observation(k * DT, RobotState(x, v), (), static))
        v = dec.velocity
        x = x + v * DT
        visited.append(x)
        if np.linalg.norm(x - goal) < 0.1:
            break
    assert np.linalg.norm(x - goal) < 0.1
    driven = float(np.linalg.norm(np.diff(np.array(visited), axis=0), axis=1).sum())
    shortest = geodesic_map(StaticMap(static.obstacles, static.bounds), ROBOT.shape).length(
        start, goal
    )
    assert driven <= 1.015 * shortest
    assert (k + 1) * DT <= 1.02 * shortest / ROBOT.v_max


_OPEN = StaticMap(obstacles=shapely.GeometryCollection(), bounds=(0.0, 0.0, 14.0, 8.0))
_BRAKES = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0, a_max=2.0)


def _where_k_steps_on(
    people: list[tuple[float, float, float, float]], speed: float, step: int, k: int
) -> np.ndarray | None:
    """Where the motion that ``safezone`` with ``score_step=step`` picks has taken the
    robot after ``k`` steps (None if nothing was admissible): the robot at (2, 4) m
    driving toward the goal (12, 4) m at ``speed`` m/s, people at (ahead, aside) of it
    walking at (along, across) its line."""
    act, v0 = np.array([2.0, 4.0]), np.array([speed, 0.0])
    objects = []
    for i, (ahead, aside, vx, vy) in enumerate(people):
        pos, vel = np.array([2.0 + ahead, 4.0 + aside]), np.array([vx, vy])
        hist = pos[None] - vel[None] * DT * np.arange(7, -1, -1)[:, None]
        shape = disc_vertices(0.25, 12)
        objects.append(TrackedObject(i, shape, pos, vel, ObjectKind.NONDETERMINISTIC, hist))
    planner = make_planner("safezone", score_step=step)
    planner.reset([12.0, 4.0], _OPEN, _BRAKES, DT)
    dec = planner.plan(Observation(0.0, RobotState(act, v0), tuple(objects), _OPEN))
    if dec.mode != DecisionMode.NORMAL:
        return None
    cap = np.array([dec.info["speed_cap"]])
    return planner.trajectories(act, v0, np.asarray(dec.target)[None], cap)[0, k]  # type: ignore[no-any-return]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    people=st.lists(
        st.tuples(
            st.floats(0.8, 4.0),  # ahead, m
            st.floats(-1.5, 1.5),  # aside, m
            st.floats(-0.9, 0.3),  # velocity along the robot's line, m/s
            st.floats(-0.5, 0.5),  # across it, m/s
        ),
        min_size=1,
        max_size=3,
    ),
    speed=st.floats(0.0, 1.0),
    k=st.integers(2, 8),
)
def test_score_step_ranks_the_admissible_motions_where_they_are_k_steps_on(
    people: list[tuple[float, float, float, float]], speed: float, k: int
) -> None:
    """``score_step=k`` takes, of the same admissible motions, the one nearest the goal
    ``k`` steps on (in the open the way to the goal is straight): its position then is no
    farther from the goal than that of the motion the one-step rule picks."""
    one, ours = (_where_k_steps_on(people, speed, step, k) for step in (1, k))
    if one is None or ours is None:  # (no admissible motion: nothing ranked)
        return
    goal = np.array([12.0, 4.0])
    assert np.linalg.norm(ours - goal) <= np.linalg.norm(one - goal) + 1e-6
    assert make_planner("safezone", score_step=k).config()["score_step"] == k
    assert "score_step" not in make_planner("safezone").config()


def test_scored_three_steps_on_the_robot_keeps_on_past_one_who_stands() -> None:
    """One stands 1.5 m ahead of the robot at full speed: scored one step on, the robot
    swerves (three steps later 0.07 m on and 0.26 m aside); scored three steps on, it
    brakes on its line toward the goal (0.28 m on), nearer the goal then."""
    people = [(1.5, 0.0, 0.0, 0.0)]
    one, ours = (_where_k_steps_on(people, 1.0, step, 3) for step in (1, 3))
    assert one is not None and ours is not None
    assert np.linalg.norm(ours - [12.0, 4.0]) < np.linalg.norm(one - [12.0, 4.0]) - 0.05


@pytest.mark.parametrize(
    "bad",
    [{"score_step": 0}, {"score_step": 9}, {"score_step": 2.0}, {"lookahead": 6, "score_step": 6}],
)
def test_score_step_is_checked(bad: dict[str, object]) -> None:
    from safezone.errors import SafezoneError

    with pytest.raises(SafezoneError, match="score_step"):
        make_planner("safezone", **bad)
