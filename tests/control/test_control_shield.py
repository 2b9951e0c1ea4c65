"""The passive-safety shield: its invariant, checked exactly by code of its own.

The invariant: after any shielded command that the shield calls admissible, the robot's
path while it moves (the commanded step, then braking under ``a_max``) keeps out of every
object's reachable set (its shape grown by ``u·τ``) and out of every wall. The check here
shares nothing with the shield but the scene: the braking is simulated with the scalar
limit of the simulator, and for convex robot and object shapes the distance between them
along a straight piece of motion is a convex function of time, so the least margin
``dist(τ) − u·τ`` over a piece is found by golden-section search (to 1e-9 s), not sampled.
Walls are tested with the simulator's own swept collision test.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from safezone.control import make_planner
from safezone.control.base import limit_velocity
from safezone.control.shield import (
    PassiveSafetyShield,
    ShieldedPlanner,
    _placed_polygons,
    braking_plans,
    stopping,
)
from safezone.errors import SafezoneError
from safezone.geometry.shapes import disc_vertices
from safezone.scenario.loader import load_scenario, spec_from_mapping
from safezone.scenario.scenario import build_scenario
from safezone.sim import run_episode
from safezone.sim.collision import first_contact
from safezone.types import (
    Decision,
    DecisionMode,
    MovableStructure,
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)
from safezone.world.world import bound_walls

BOUNDS = (-6.0, -6.0, 6.0, 6.0)


def _convex(rng: np.random.Generator) -> np.ndarray:
    pts = rng.uniform(-0.4, 0.4, (6, 2))
    hull = shapely.convex_hull(shapely.multipoints(pts))
    if hull.geom_type != "Polygon" or hull.area < 1e-3:
        return disc_vertices(0.2, 8)
    return np.asarray(hull.exterior.coords)[:-1]


@st.composite
def scenes(draw):  # type: ignore[no-untyped-def]
    seed = draw(st.integers(0, 2**31 - 1))
    a_max = draw(st.sampled_from([np.inf, 1.0, 2.0, 4.0]))
    dt = draw(st.sampled_from([0.1, 0.25, 0.5]))
    return _scene(seed, float(a_max), dt)


def _scene(seed: int, a_max: float, dt: float):  # type: ignore[no-untyped-def]
    """A random scene of walls, objects and structure that may move about a robot at the
    origin, and a random command (the robot, dt, the observation, the command)."""
    rng = np.random.default_rng(seed)
    robot = RobotSpec(shape=disc_vertices(0.3, 12), v_max=1.0, a_max=float(a_max))
    walls = [shapely.box(*(c - 0.4), *(c + 0.4)) for c in rng.uniform(-5, 5, (3, 2))]
    walls = [w for w in walls if w.distance(shapely.Point(0, 0)) > 0.35]
    smap = StaticMap(shapely.union_all(walls) if walls else shapely.Polygon(), BOUNDS)
    objs = []
    for i in range(int(rng.integers(0, 6))):
        pos = rng.uniform(-4, 4, 2)
        shape = _convex(rng)
        if shapely.Polygon(shape + pos).distance(shapely.Polygon(robot.shape)) <= 0.01:
            continue
        kind = [ObjectKind.NONDETERMINISTIC, ObjectKind.DETERMINISTIC, ObjectKind.STATIC][
            int(rng.integers(3))
        ]
        vel = rng.uniform(-1, 1, 2) if kind != ObjectKind.STATIC else np.zeros(2)
        limit = 0.0 if kind == ObjectKind.STATIC else float(rng.uniform(0.2, 2.0))
        objs.append(
            TrackedObject(
                id=i,
                shape=shape,
                position=pos,
                velocity=vel,
                kind=kind,
                history=np.array([pos - vel * dt, pos]),
                max_speed=float(np.hypot(*vel)),
                speed_limit=limit,
            )
        )
    movable = []
    if walls and rng.random() < 0.5:
        # Part of the first wall seen to move: something may come out of its edge into
        # the strip next to it.
        _, y0, x1, y1 = walls[0].bounds
        source = shapely.box(x1 - 0.2, y0, x1, y1)
        region = shapely.box(x1, y0, x1 + float(rng.uniform(0.3, 2.0)), y1)
        movable.append(MovableStructure(source, region, float(rng.uniform(0.2, 2.0))))
    smap = StaticMap(smap.obstacles, BOUNDS, movable=tuple(movable))
    v0 = limit_velocity(rng.uniform(-1.2, 1.2, 2), np.zeros(2), 1.0, np.inf, dt)
    obs = Observation(0.0, RobotState(np.zeros(2), v0), tuple(objs), smap)
    command = rng.uniform(-1.5, 1.5, 2)
    return robot, dt, obs, command


#: A robot slower than this stands, m/s: braking leaves the residue of floating point
#: (2.8e-17 m/s after braking from 1 m/s at 1 m/s² in steps of 0.25 s), and a reachable
#: set that then reaches the robot reaches it at rest.
_STANDS = 1e-9


def _motion(first: np.ndarray, robot: RobotSpec, dt: float) -> list[np.ndarray]:
    """Step velocities of executing ``first`` then braking, by the simulator's scalar
    limit, until the robot stands (:data:`_STANDS`)."""
    out = [first]
    while np.hypot(*out[-1]) > _STANDS:
        out.append(limit_velocity(np.zeros(2), out[-1], np.inf, robot.a_max, dt))
        if len(out) > 1000:  # pragma: no cover - braking always ends
            raise AssertionError("braking does not end")
    return out[:-1]


def _least_margin(
    robot: np.ndarray, a: np.ndarray, v: np.ndarray, t0: float, dt: float, obj, u: float
) -> float:
    """min over τ in [t0, t0 + dt] of dist(robot at a + (τ − t0)·v, obj) − u·τ, for a
    convex robot and object (the distance is convex in τ, so is the margin)."""

    def f(tau: float) -> float:
        poly = shapely.Polygon(robot + a + (tau - t0) * v)
        return float(shapely.distance(poly, obj)) - u * tau

    lo, hi = t0, t0 + dt
    g = (np.sqrt(5) - 1) / 2
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    while hi - lo > 1e-9:
        if f1 > f2:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = f(x2)
        else:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = f(x1)
    return min(f1, f2, f(t0), f(t0 + dt))


def _independent_check(robot: RobotSpec, dt: float, obs: Observation, v1: np.ndarray) -> None:
    walls = shapely.union(obs.static_map.obstacles, bound_walls(obs.static_map.bounds))
    pieces = [robot.shape]
    p = np.asarray(obs.robot.position, dtype=float)
    for j, v in enumerate(_motion(v1, robot, dt)):
        # Walls and static things: no overlap of interiors over the step.
        for o in obs.objects:
            if o.speed_limit == 0:
                f = first_contact(pieces, p, v * dt, shapely.Polygon(o.shape + o.position), 0 * v)
                assert f is None, ("static object met", j)
        assert first_contact(pieces, p, v * dt, walls, 0 * v) is None, ("wall met", j)
        for o in obs.objects:
            if o.speed_limit:
                obj = shapely.Polygon(o.shape + o.position)
                m = _least_margin(robot.shape, p, v, j * dt, dt, obj, o.speed_limit)
                assert m >= -1e-7, ("reachable set met", o.id, j, m)
        # Movable structure: wherever the robot's body overlaps the region, its distance to
        # the source is at least u·τ (sampled finely: the set of such τ need not be convex).
        for ms in obs.static_map.movable:
            u = ms.speed_limit
            for f in np.linspace(0.0, 1.0, 101):
                body = shapely.Polygon(robot.shape + p + f * v * dt)
                if not body.intersects(ms.region):
                    continue
                m = float(body.distance(ms.source)) - u * (j + f) * dt
                slack = (np.hypot(*v) + u) * dt / 100
                assert m >= -slack - 1e-7, ("movable structure met", j, f, m)
        p = p + v * dt


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
# Found by this test in a fresh venv: its own braking left the robot at 2.8e-17 m/s for a
# fifth step, where a reachable set met the robot at rest (no fault: see _STANDS).
@example(scene=_scene(2124, 1.0, 0.25))
def test_an_admissible_shielded_command_keeps_the_moving_robot_out_of_every_reachable_set(
    scene,
):  # type: ignore[no-untyped-def]
    robot, dt, obs, command = scene
    shield = PassiveSafetyShield()
    shield.reset(robot, dt)
    verdict = shield.filter(obs, command)
    v1 = verdict.velocity
    # Always executable ...
    assert np.hypot(*v1) <= robot.v_max + 1e-9
    if np.isfinite(robot.a_max):
        assert np.hypot(*(v1 - obs.robot.velocity)) <= robot.a_max * dt + 1e-9
    if verdict.admissible:
        _independent_check(robot, dt, obs, v1)
    else:
        # ... and when nothing passed, the hardest brake.
        assert np.allclose(
            v1, limit_velocity(np.zeros(2), obs.robot.velocity, np.inf, robot.a_max, dt)
        )


def test_a_command_that_passes_is_left_alone():
    robot = RobotSpec(shape=disc_vertices(0.3, 12), v_max=1.0, a_max=2.0)
    shield = PassiveSafetyShield()
    shield.reset(robot, 0.25)
    obs = Observation(
        0.0, RobotState(np.zeros(2), np.zeros(2)), (), StaticMap(shapely.Polygon(), BOUNDS)
    )
    verdict = shield.filter(obs, np.array([0.4, 0.2]))
    assert not verdict.overridden and verdict.admissible
    assert np.allclose(verdict.velocity, [0.4, 0.2])


def test_the_shield_stops_a_robot_driving_into_a_person_and_finds_a_way_past():
    robot = RobotSpec(shape=disc_vertices(0.3, 12), v_max=1.0, a_max=np.inf)
    person = TrackedObject(
        0,
        disc_vertices(0.3, 12),
        np.array([1.0, 0.0]),
        np.zeros(2),
        ObjectKind.NONDETERMINISTIC,
        np.array([[1.0, 0.0], [1.0, 0.0]]),
        speed_limit=1.6,
    )
    obs = Observation(
        0.0, RobotState(np.zeros(2), np.zeros(2)), (person,), StaticMap(shapely.Polygon(), BOUNDS)
    )
    shield = PassiveSafetyShield()
    shield.reset(robot, 0.25)
    verdict = shield.filter(obs, np.array([1.0, 0.0]))  # straight at the person, full speed
    assert verdict.overridden and verdict.admissible
    assert verdict.velocity[0] < 1.0  # not into them at full speed
    _independent_check(robot, 0.25, obs, verdict.velocity)


def _doorway(robot_at: tuple[float, float]) -> Observation:
    """A wall at x = 2 with a 2 m doorway (y 0..2) seen closed before: something may come
    out of either end of the wall into the doorway at 1.6 m/s."""
    walls = shapely.union(shapely.box(1.9, -6, 2.1, 0), shapely.box(1.9, 2, 2.1, 6))
    door = MovableStructure(
        source=shapely.union(shapely.box(1.9, -0.1, 2.1, 0), shapely.box(1.9, 2, 2.1, 2.1)),
        region=shapely.box(1.8, 0, 2.2, 2),
        speed_limit=1.6,
    )
    return Observation(
        0.0,
        RobotState(np.array(robot_at, dtype=float), np.zeros(2)),
        (),
        StaticMap(walls, BOUNDS, movable=(door,)),
    )


def test_structure_seen_to_move_keeps_the_robot_slow_in_its_doorway_only():
    robot = RobotSpec(shape=disc_vertices(0.3, 12), v_max=1.0, a_max=2.0)
    shield = PassiveSafetyShield()
    shield.reset(robot, 0.25)
    # Into the doorway at full speed: a door closing at 1.6 m/s could catch the robot
    # before it stops, so the shield slows it.
    obs = _doorway((1.5, 1.0))
    v = shield.filter(obs, np.array([1.0, 0.0])).velocity
    assert 0 < v[0] < 0.6
    _independent_check(robot, 0.25, obs, v)
    # Without the memory of the door, full speed would pass.
    bare = Observation(obs.time, obs.robot, (), StaticMap(obs.static_map.obstacles, BOUNDS))
    assert not shield.filter(bare, np.array([1.0, 0.0])).overridden
    # Beside the wall's end but out of the doorway, the robot may leave at full speed.
    obs = _doorway((1.55, -0.35))
    verdict = shield.filter(obs, np.array([-1.0, 0.0]))
    assert not verdict.overridden and verdict.admissible


def test_a_door_hidden_in_its_wall_from_the_start_does_not_catch_the_moving_robot():
    # default-door-hidden, seed 40, lidar: the door closes at 8.0 s out of the south wall's
    # end. Before the map took every wall end beside a gap to hide a door
    # (safezone.mapping.hidden_doors), the robot was beside that end and moving, at fault
    # (0.32 m/s at the contact, 8.07 s).
    sc = load_scenario("default-door-hidden")
    sc.time_limit = 9.0  # the contact comes at 8.07 s
    ep = run_episode(sc, make_planner("safezone"), seed=40, perception="lidar")
    assert ep.contact is None or not ep.contact.at_fault


def test_braking_figures():
    assert stopping(1.0, np.inf, 0.25) == (0.0, 0.0)
    t, d = stopping(1.0, 1.0, 0.25)  # 0.75, 0.5, 0.25 m/s for a step each
    assert t == pytest.approx(0.75) and d == pytest.approx(1.5 * 0.25)


class _Straight:
    """A reckless planner: full speed at the goal, whatever is in the way."""

    name = "straight"

    def reset(self, goal, static_map, robot, dt, rng=None):  # type: ignore[no-untyped-def]
        self.goal, self.robot = np.asarray(goal, float), robot

    def plan(self, obs):  # type: ignore[no-untyped-def]
        d = self.goal - obs.robot.position
        n = float(np.hypot(*d))
        v = d / n * self.robot.v_max if n > 1e-9 else np.zeros(2)
        return Decision(v, DecisionMode.NORMAL)

    def config(self):  # type: ignore[no-untyped-def]
        return {}


def _crossing(a_max: float | None, speed: float) -> dict:
    """People walking across the robot's straight line at ``speed`` m/s."""
    objects = []
    for i, (x, y, vy) in enumerate(
        [(2.0, -3.0, 1), (3.5, 3.0, -1), (5.0, -2.0, 1), (6.5, 2.5, -1)]
    ):
        objects.append(
            {
                "name": f"p{i}",
                "shape": {"type": "disc", "radius": 0.3},
                "position": [x, y],
                "motion": {"type": "constant_velocity", "velocity": [0.0, vy * speed]},
                "max_speed": 1.6 if i != 2 else None,
            }
        )
    robot = {"start": [0.0, 0.0], "goal": [8.0, 0.0], "v_max": 1.0}
    if a_max is not None:
        robot["a_max"] = a_max
    return {
        "dt": 0.25,
        "time_limit": 30,
        "bounds": [-2, -6, 10, 6],
        "robot": robot,
        "objects": objects,
    }


@pytest.mark.parametrize("a_max", [None, 1.0, 3.0])
def test_a_reckless_planner_under_the_shield_is_never_moving_at_a_contact(a_max):
    sc = build_scenario(spec_from_mapping(_crossing(a_max, 1.0), "crossing"), "crossing")
    bare = run_episode(sc, _Straight(), perception="perfect")
    assert str(bare.outcome) == "collision" and bare.contact.at_fault  # it drives into them
    ep = run_episode(sc, ShieldedPlanner(_Straight()), perception="perfect")
    assert any(i["shielded"] for i in ep.infos)
    if str(ep.outcome) == "collision":
        assert not ep.contact.at_fault and ep.contact.robot_speed <= 0.05


def test_shield_option_of_make_planner():
    assert make_planner("safezone").config()["shield"] is True
    assert "shield" not in make_planner("safezone", shield=False).config()
    assert "shield" not in make_planner("paper").config()  # the paper's method, as written
    assert make_planner("orca", shield=True).config()["shield"] is True
    cfg = make_planner("dwa", shield={"substeps": 2}).config()["shield"]
    assert cfg["substeps"] == 2
    with pytest.raises(SafezoneError, match="shield"):
        make_planner("dwa", shield="yes")
    with pytest.raises(SafezoneError, match="substeps"):
        make_planner("dwa", shield={"substeps": 0})
    with pytest.raises(SafezoneError, match="unknown class"):
        make_planner("dwa", shield={"max_speeds": {"cat": 1.0}})


def test_placed_polygons_are_the_shapes_placed() -> None:
    shapes = [disc_vertices(0.3, 16), np.array([[0, 0], [1, 0], [0, 1.0]]), disc_vertices(0.2, 16)]
    origins = [np.array([1.0, 2.0]), np.array([3.0, 4.0]), np.array([-1.0, 0.0])]
    got = _placed_polygons(shapes, origins)
    for g, s, o in zip(got, shapes, origins, strict=True):
        assert shapely.equals_exact(g, shapely.Polygon(s + o), 0.0)
    assert len(_placed_polygons([], [])) == 0


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes(), picks=st.lists(st.integers(0, 5), min_size=1, max_size=20))
def test_the_planner_asks_its_shield_once_per_command_with_the_same_verdicts(scene, picks) -> None:  # type: ignore[no-untyped-def]
    robot, dt, obs, _ = scene
    planner = make_planner("safezone")
    planner.reset(np.array([5.0, 0.0]), obs.static_map, robot, dt)
    inner, shield = planner.planner, planner.shield
    rng = np.random.default_rng(len(picks))
    distinct = rng.uniform(-0.7, 0.7, (6, 2))
    cmds = distinct[picks]
    # each row asked of the shield's own test
    want = shield.admissible(obs, braking_plans(cmds, robot.a_max, dt, robot.v_max))
    asked: list[int] = []
    raw = shield.admissible

    def counting(o, plans):  # type: ignore[no-untyped-def]
        asked.append(len(plans))
        return raw(o, plans)

    shield.admissible = counting
    assert np.array_equal(inner._passes_shield(obs, cmds), want)
    assert asked == [len(set(picks))]
    assert np.array_equal(inner._passes_shield(obs, cmds[::-1]), want[::-1])
    assert asked == [len(set(picks))]  # the same step: nothing asked again
    # the shield over the planner does not ask again about a command the planner asked
    # (a command the filter executes as it is: limiting it again leaves it bit for bit)
    v0 = np.asarray(obs.robot.velocity, float)
    executable = shield.executed(distinct[picks[0]], v0)
    inner._passes_shield(obs, executable[None])
    n = len(asked)
    verdict = shield.filter(obs, executable)
    if shield.executed(executable, v0).tobytes() == executable.tobytes():
        assert len(asked) == n or verdict.overridden
    later = Observation(obs.time + dt, obs.robot, obs.objects, obs.static_map)
    inner._passes_shield(later, cmds)
    assert asked[-1] == len(set(picks))  # a new step asks afresh


def test_the_planners_kept_verdicts_belong_to_their_commands() -> None:
    robot = RobotSpec(shape=disc_vertices(0.3, 12), v_max=1.0)
    person = TrackedObject(
        id=0,
        shape=disc_vertices(0.25, 12),
        position=np.array([0.9, 0.0]),
        velocity=np.zeros(2),
        kind=ObjectKind.NONDETERMINISTIC,
        history=np.array([[0.9, 0.0], [0.9, 0.0]]),
        speed_limit=1.6,
    )
    smap = StaticMap(shapely.Polygon(), BOUNDS)
    obs = Observation(0.0, RobotState(np.zeros(2), np.zeros(2)), (person,), smap)
    planner = make_planner("safezone")
    planner.reset(np.array([5.0, 0.0]), smap, robot, 0.25)
    toward, away, stand = [1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]
    cmds = np.array([toward, away, toward, stand, away, toward])
    got = planner.planner._passes_shield(obs, cmds)
    assert got.tolist() == [False, True, False, True, True, False]
    again = planner.planner._passes_shield(obs, cmds[[3, 0, 1]])
    assert again.tolist() == [True, False, True]


@pytest.mark.parametrize("model", ["holonomic", "diff-drive"])
def test_the_regions_box_test_and_shared_hulls_give_the_verdicts_of_every_hull(model):
    """The shield tests a braking piece against a structure's region only where their boxes
    meet, and builds each piece's hulls once: the verdicts are those of building every
    hull for every structure (the region boxes taken as the whole plane), beside the
    doorway of ``default-door-hidden``, whose ends may hide the door."""
    import dataclasses

    from safezone.control.shield import braking_plans
    from safezone.kinematics import braking_twists, kinematics_from
    from safezone.sensing.lidar_perception import LidarPerception

    sc = load_scenario("default-door-hidden")
    kin = kinematics_from(
        "holonomic"
        if model == "holonomic"
        else {"model": model, "omega_max": 2.0, "alpha_max": 3.0}
    )
    robot = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0, a_max=1.0, kinematics=kin)
    first = np.random.default_rng(3).uniform(-1.0, 1.0, (300, 2))
    refused_for_the_ends = 0
    for x, y, heading in [(7.45, 4.3, 0.3), (7.55, 4.4, 0.0), (7.6, 4.5, 0.2)]:
        sensor = LidarPerception(sc.world)
        states = sc.world.initial_states(sc.initial_positions)
        here = RobotState(np.array([x, y]), np.array([0.6, 0.0]), heading, np.array([0.6, 0.0]))
        for k in range(4):
            obs = sensor.observe(k * sc.dt, here, states, sc.dt)
            states = sc.world.step(states, k * sc.dt, sc.dt, np.random.default_rng(k))
        bare = dataclasses.replace(obs, static_map=dataclasses.replace(obs.static_map, movable=()))
        verdicts = []
        for o, wide in ((obs, False), (obs, True), (bare, False)):
            shield = PassiveSafetyShield()
            shield.reset(robot, sc.dt)
            if wide:
                scene = shield._scene(o)
                boxes = np.tile([-np.inf, -np.inf, np.inf, np.inf], (len(scene.movers), 1))
                shield._scene_of = (o, dataclasses.replace(scene, region_boxes=boxes))
            if model == "holonomic":
                plans = braking_plans(first, robot.a_max, sc.dt, robot.v_max)
                verdicts.append(shield.admissible(o, plans))
            else:
                twists = braking_twists(kin, first * [1.0, 2.0], robot.v_max, robot.a_max, sc.dt)
                verdicts.append(shield.admissible_twists(o, twists))
        assert np.array_equal(verdicts[0], verdicts[1])
        refused_for_the_ends += int(np.count_nonzero(verdicts[2] & ~verdicts[0]))
    assert refused_for_the_ends > 50  # the test reaches the wall ends' structures


_SHAPES = st.sampled_from(
    [
        disc_vertices(0.3, 16),
        np.array([[-0.5, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.5, 0.2]]),  # off-centre
        np.array([[0.0, 0.0], [0.6, 0.0], [0.6, 0.2], [0.2, 0.2], [0.2, 0.5], [0.0, 0.5]]),
    ]
)
_XY = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(_SHAPES, _XY, _XY, _XY, _XY)
def test_a_pieces_box_holds_the_body_swept_along_it(shape, ax, ay, bx, by):
    """The box the shield tests against a structure's region holds the robot's body swept
    along the piece of its braking path (a piece outside it cannot meet the region)."""
    from safezone.control.shield import swept_box
    from safezone.geometry.minkowski import convex_pieces

    a, b = np.array([[ax, ay]]), np.array([[bx, by]])
    (box,) = swept_box(a, b, shape.min(axis=0), shape.max(axis=0))
    for piece in convex_pieces(shape):
        swept = shapely.convex_hull(shapely.multipoints(np.vstack([piece + a, piece + b])))
        assert shapely.box(*box).buffer(1e-9).covers(swept)


@settings(max_examples=80, deadline=None)
@given(
    _SHAPES,
    _XY,
    _XY,
    st.floats(-np.pi, np.pi),
    st.floats(-1.0, 1.0),
    st.floats(-2.0, 2.0),
)
def test_a_turning_pieces_box_holds_the_body_and_its_sweep_margin(shape, x, y, th, v, w):
    """For a robot that turns: the hull of its body at a piece's two poses grown by the
    piece's sweep margin (what the shield measures to a region) lies in the box of the two
    reference points grown by the robot's radius and that margin."""
    from safezone.control.shield import swept_box
    from safezone.geometry.minkowski import convex_pieces
    from safezone.kinematics.arcs import integrate, sweep_margin, swept_hulls

    h = 0.25 / 8
    a = np.array([[x, y, th]])
    twist = np.array([[v, w]])
    b = integrate(a, twist, h)
    margin = sweep_margin(shape, twist, h)
    reach = (np.hypot(*shape.T).max() + margin)[:, None]
    (box,) = swept_box(a[:, :2], b[:, :2], -reach, reach)
    for hull in swept_hulls(convex_pieces(shape), a, b)[0]:
        lo, hi = np.array(hull.bounds[:2]), np.array(hull.bounds[2:])
        assert np.all(lo - margin[0] >= box[:2] - 1e-9) and np.all(hi + margin[0] <= box[2:] + 1e-9)


def test_boxes_meet_when_they_overlap_or_touch_and_not_when_apart_on_either_axis():
    from safezone.control.shield import boxes_meet

    unit = np.array([0.0, 0.0, 1.0, 1.0])
    others = np.array(
        [
            [0.5, 0.5, 2.0, 2.0],  # overlapping
            [1.0, 0.0, 2.0, 1.0],  # touching along a side
            [1.0, 1.0, 2.0, 2.0],  # touching at a corner
            [1.1, 0.0, 2.0, 1.0],  # apart along x
            [0.0, 1.1, 1.0, 2.0],  # apart along y
            [-2.0, 0.0, -0.1, 1.0],  # apart along x, the other side
            [0.0, -2.0, 1.0, -0.1],  # apart along y, the other side
        ]
    )
    want = [True, True, True, False, False, False, False]
    assert boxes_meet(unit, others).tolist() == want
    assert boxes_meet(others, unit).tolist() == want
