"""The passive-safety shield on robots with a heading: its invariant along exact arcs,
checked by code of its own.

After any twist the shield calls admissible, the robot's body while it moves (the
commanded step, then braking as the simulator brakes) keeps out of every object's
reachable set (its shape grown by ``u·τ``) and out of every wall. The check shares nothing
with the shield but the scene: the poses come from the circle about the centre of rotation
(not the shield's closed form), the braking from the limits written out here, and the least
margin ``dist(body(τ), obj) − u·τ`` over each step is certified by interval bisection with
a Lipschitz bound (every body point moves at most ``|v| + ρ·|ω|``), to 1e-7 m.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from safezone.control.base import executable_twist
from safezone.control.shield import PassiveSafetyShield
from safezone.geometry.shapes import disc_vertices, rectangle_vertices
from safezone.kinematics import Kinematics
from safezone.kinematics.arcs import fastest_point_speed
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
KINDS = [
    Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0),
    Kinematics("diff-drive", omega_max=1.5, v_min=-0.5),
    Kinematics.car_like(wheelbase=0.5, min_turning_radius=1.0),
]


def _pose_at(pose: np.ndarray, v: float, w: float, t: float) -> np.ndarray:
    """The pose after ``t`` s of ``(v, ω)``: a rotation about the centre of the circle
    (written here apart from the library's sinc form)."""
    x, y, th = pose
    if abs(w) < 1e-9:
        return np.array([x + v * t * math.cos(th), y + v * t * math.sin(th), th])
    r = v / w
    cx, cy = x - r * math.sin(th), y + r * math.cos(th)
    th1 = th + w * t
    return np.array([cx + r * math.sin(th1), cy - r * math.cos(th1), th1])


def _body(shape: np.ndarray, pose: np.ndarray) -> shapely.Polygon:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])
    return shapely.Polygon(shape @ rot.T + pose[:2])


#: Slower than this (m/s, rad/s), the robot stands: braking in floating point may leave a
#: residue (a speed of 1e-17 m/s), and a reachable set that then reaches the robot
#: reaches it at rest (as in ``test_control_shield.py``).
_STANDS = 1e-9


def _braking(kin: Kinematics, first: np.ndarray, a_max: float, dt: float) -> list:
    """The twists of ``first`` then zero commands under the limits, until at rest."""
    out = [np.asarray(first, float)]
    while np.any(np.abs(out[-1]) > _STANDS):
        v, w = out[-1]
        dv = a_max * dt if math.isfinite(a_max) else math.inf
        v = max(v - dv, 0.0) if v > 0 else min(v + dv, 0.0)
        if kin.model == "car-like":
            w = 0.0  # the zero command's turn rate, within |v| / R_min
        else:
            dw = kin.alpha_max * dt if math.isfinite(kin.alpha_max) else math.inf
            w = max(w - dw, 0.0) if w > 0 else min(w + dw, 0.0)
        out.append(np.array([v, w]))
        assert len(out) < 1000
    return out[:-1]


def _least_margin_ok(shape, rho, pose, v, w, t0, dt, obj, u, tol=1e-7) -> bool:  # type: ignore[no-untyped-def]
    """Whether ``dist(body(τ), obj) − u·τ >= −tol`` for τ in [t0, t0 + dt]: bisection
    with the Lipschitz bound ``L = |v| + ρ|ω| + u``."""
    lip = abs(v) + rho * abs(w) + u

    def m(tau: float) -> float:
        return float(shapely.distance(_body(shape, _pose_at(pose, v, w, tau - t0)), obj)) - u * tau

    stack = [(t0, t0 + dt, m(t0), m(t0 + dt))]
    while stack:
        a, b, ma, mb = stack.pop()
        if min(ma, mb) < -tol:
            return False
        if (ma + mb) / 2 - lip * (b - a) / 2 >= -tol:
            continue
        if b - a < 1e-9:
            continue
        c = 0.5 * (a + b)
        mc = m(c)
        stack += [(a, c, ma, mc), (c, b, mc, mb)]
    return True


def _independent_check(robot: RobotSpec, dt: float, obs: Observation, first: np.ndarray) -> None:
    shape = np.asarray(robot.shape)
    rho = float(np.hypot(*shape.T).max())
    walls = shapely.union(obs.static_map.obstacles, bound_walls(obs.static_map.bounds))
    pose = np.array([*obs.robot.position, obs.robot.heading])
    for j, (v, w) in enumerate(_braking(robot.kinematics, first, robot.a_max, dt)):
        solid = [walls] + [
            shapely.Polygon(o.shape + o.position) for o in obs.objects if o.speed_limit == 0
        ]
        for s in solid:
            assert _least_margin_ok(shape, rho, pose, v, w, j * dt, dt, s, 0.0), ("wall", j)
        for o in obs.objects:
            if o.speed_limit:
                obj = shapely.Polygon(o.shape + o.position)
                ok = _least_margin_ok(shape, rho, pose, v, w, j * dt, dt, obj, o.speed_limit)
                assert ok, ("reachable set met", o.id, j)
        # Movable structure: wherever the body overlaps the region, it keeps u·τ from the
        # source (sampled finely: the set of such τ need not be an interval).
        for ms in obs.static_map.movable:
            slack = (abs(v) + rho * abs(w) + ms.speed_limit) * dt / 100
            for f in np.linspace(0.0, 1.0, 101):
                body = _body(shape, _pose_at(pose, v, w, f * dt))
                if body.intersects(ms.region):
                    m = float(body.distance(ms.source)) - ms.speed_limit * (j + f) * dt
                    assert m >= -slack - 1e-7, ("movable structure met", j, f, m)
        pose = _pose_at(pose, v, w, dt)


@st.composite
def scenes(draw):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    kin = draw(st.sampled_from(KINDS))
    a_max = draw(st.sampled_from([1.0, 2.0, math.inf]))
    dt = draw(st.sampled_from([0.1, 0.25]))
    shape = draw(st.sampled_from([rectangle_vertices(0.7, 0.4), disc_vertices(0.3, 12)]))
    robot = RobotSpec(shape=shape, v_max=1.0, a_max=float(a_max), kinematics=kin)
    heading = float(rng.uniform(-math.pi, math.pi))
    here = _body(shape, np.array([0.0, 0.0, heading]))
    walls = [shapely.box(*(c - 0.4), *(c + 0.4)) for c in rng.uniform(-4, 4, (3, 2))]
    walls = [b for b in walls if b.distance(here) > 0.05]
    smap = StaticMap(shapely.union_all(walls) if walls else shapely.Polygon(), BOUNDS)
    objs = []
    for i in range(int(rng.integers(0, 5))):
        pos = rng.uniform(-3, 3, 2)
        ob = disc_vertices(float(rng.uniform(0.15, 0.35)), 10)
        if shapely.Polygon(ob + pos).distance(here) <= 0.05:
            continue
        still = rng.random() < 0.3
        vel = np.zeros(2) if still else rng.uniform(-1, 1, 2)
        objs.append(
            TrackedObject(
                i,
                ob,
                pos,
                vel,
                ObjectKind.STATIC if still else ObjectKind.NONDETERMINISTIC,
                np.array([pos - vel * dt, pos]),
                speed_limit=0.0 if still else float(rng.uniform(0.3, 1.6)),
            )
        )
    if rng.random() < 0.5:
        # Structure seen to move near the robot: a post 0.6–1.6 m away, and a region
        # about the robot that what comes out of it keeps to.
        a = float(rng.uniform(-math.pi, math.pi))
        c = float(rng.uniform(0.6, 1.6)) * np.array([math.cos(a), math.sin(a)])
        source = shapely.box(*(c - 0.1), *(c + 0.1))
        if source.distance(here) > 0.05:
            region = shapely.box(*rng.uniform(-1.5, 0.0, 2), *rng.uniform(0.0, 1.5, 2))
            movable = (MovableStructure(source, region, float(rng.uniform(0.2, 2.0))),)
            smap = StaticMap(shapely.union(smap.obstacles, source), BOUNDS, movable=movable)
    v0 = float(rng.uniform(kin.lowest_speed(1.0), 1.0))
    w0 = float(rng.uniform(-1, 1)) * (abs(v0) if kin.model == "car-like" else 1.0)
    state = RobotState(
        np.zeros(2),
        v0 * np.array([math.cos(heading), math.sin(heading)]),
        heading,
        np.array([v0, w0]),
    )
    obs = Observation(0.0, state, tuple(objs), smap)
    wish = Decision(rng.uniform(-1.5, 1.5, 2), DecisionMode.NORMAL)
    return robot, dt, obs, executable_twist(wish, state, robot, dt)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_an_admissible_shielded_twist_keeps_the_moving_robot_out_of_every_reachable_set(scene):  # type: ignore[no-untyped-def]
    robot, dt, obs, twist = scene
    shield = PassiveSafetyShield()
    shield.reset(robot, dt)
    verdict = shield.filter_twist(obs, twist)
    if verdict.admissible:
        _independent_check(robot, dt, obs, verdict.velocity)


def test_the_shield_refuses_a_turn_that_swings_the_body_into_a_wall_and_passes_it_in_the_open():
    kin = Kinematics("diff-drive", omega_max=2.0)
    robot = RobotSpec(shape=rectangle_vertices(1.0, 0.4), v_max=1.0, a_max=1.0, kinematics=kin)
    corridor = shapely.union(shapely.box(-3, 0.35, 3, 2), shapely.box(-3, -2, 3, -0.35))
    state = RobotState(np.zeros(2), np.zeros(2), 0.0, np.zeros(2))
    shield = PassiveSafetyShield()
    shield.reset(robot, 0.25)
    spin = np.array([0.0, 2.0])  # half a radian in one step: the corners reach 0.415 m
    closed = shield.filter_twist(Observation(0.0, state, (), StaticMap(corridor, BOUNDS)), spin)
    assert closed.overridden and abs(closed.velocity[1]) < 2.0
    opened = shield.filter_twist(
        Observation(0.0, state, (), StaticMap(shapely.Polygon(), BOUNDS)), spin
    )
    assert not opened.overridden and np.allclose(opened.velocity, spin)


def test_a_diff_drive_robot_is_slowed_into_a_doorway_seen_to_close_and_free_beside_it():
    # A wall at x = 2 with a 2 m doorway (y 0..2) seen closed before: something may come out
    # of either end of the wall into the doorway at 1.6 m/s.
    walls = shapely.union(shapely.box(1.9, -6, 2.1, 0), shapely.box(1.9, 2, 2.1, 6))
    door = MovableStructure(
        source=shapely.union(shapely.box(1.9, -0.1, 2.1, 0), shapely.box(1.9, 2, 2.1, 2.1)),
        region=shapely.box(1.8, 0, 2.2, 2),
        speed_limit=1.6,
    )
    smap = StaticMap(walls, BOUNDS, movable=(door,))
    kin = Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0)
    robot = RobotSpec(shape=disc_vertices(0.3, 12), v_max=1.0, a_max=2.0, kinematics=kin)
    shield = PassiveSafetyShield()
    shield.reset(robot, 0.25)
    full = np.array([1.0, 0.0])
    # Facing the doorway at full speed: slowed.
    into = RobotState(np.array([1.3, 1.0]), np.array([1.0, 0.0]), 0.0, full)
    verdict = shield.filter_twist(Observation(0.0, into, (), smap), full)
    assert verdict.overridden and verdict.velocity[0] < 0.8
    _independent_check(robot, 0.25, Observation(0.0, into, (), smap), verdict.velocity)
    # Beside the wall's end, out of the doorway, driving away: left alone.
    away = RobotState(np.array([1.55, -0.35]), np.array([-1.0, 0.0]), math.pi, full)
    verdict = shield.filter_twist(Observation(0.0, away, (), smap), full)
    assert not verdict.overridden and verdict.admissible


def test_a_corner_that_sweeps_an_arc_is_caught_between_the_end_placements():
    """A rectangle spinning on the spot by 1 rad in one piece: its corner's arc bulges
    0.038 m beyond the hull of the two end placements (at 1 rad, between the corners it
    starts and ends at), and a small box sits in the bulge.
    The sweep margin makes the shield refuse the spin; the simulator's test finds the
    contact."""
    from safezone.geometry.minkowski import convex_pieces
    from safezone.sim.collision import arc_first_contact

    kin = Kinematics("diff-drive")
    shape = rectangle_vertices(1.0, 0.4)
    robot = RobotSpec(shape=shape, v_max=1.0, kinematics=kin)
    at = 0.52 * np.array([math.cos(1.0), math.sin(1.0)])  # the hull reaches 0.500 m there
    box = shapely.box(*(at - 0.005), *(at + 0.005))
    here = shapely.Polygon(shape)
    ends = shapely.convex_hull(shapely.union(here, _body(shape, np.array([0.0, 0.0, 1.0]))))
    assert not ends.intersects(box)  # the end placements' hull misses it ...
    spin = np.array([0.0, 2.0])
    assert arc_first_contact(convex_pieces(shape), np.zeros(3), spin, 0.5, box, np.zeros(2))
    shield = PassiveSafetyShield(substeps=1)
    shield.reset(robot, 0.5)
    state = RobotState(np.zeros(2), np.zeros(2), 0.0, np.zeros(2))
    verdict = shield.filter_twist(Observation(0.0, state, (), StaticMap(box, BOUNDS)), spin)
    assert verdict.overridden  # ... the swept arc does not


def test_a_round_robot_turning_on_the_spot_is_moving_for_the_shield():
    """A round body turning on the spot stays in the disc it stands in, but its rim moves
    at ``ρ·|ω|`` (0.6 m/s at 2 rad/s), and that is the speed the fault accounting counts at
    a contact (the body's fastest point, :func:`~safezone.kinematics.arcs.fastest_point_speed`).
    So the shield passes such a turn only if the robot can stop turning before anything
    could reach it: beside a person 0.45 m away who may walk at 1 m/s, the turn it can stop
    within a step (``|ω| ≤ alpha_max·dt``) passes, the fast one (three steps to stop) does
    not. (Taking such a turn for standing was tried: on the first 100 differential-drive
    episodes of ``crowdnav-circle`` the robot was then at fault twice, hit while
    spinning.)"""
    kin = Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0)
    robot = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0, a_max=1.0, kinematics=kin)
    assert float(fastest_point_speed(robot.shape, np.array([0.0, 2.0]))) > 0.55
    person_at = np.array([0.0, 1.0])
    person = TrackedObject(
        0,
        disc_vertices(0.25, 16),
        person_at,
        np.zeros(2),
        ObjectKind.NONDETERMINISTIC,
        np.array([person_at, person_at]),
        speed_limit=1.0,
    )
    state = RobotState(np.zeros(2), np.zeros(2), 0.0, np.zeros(2))
    obs = Observation(0.0, state, (person,), StaticMap(shapely.Polygon(), BOUNDS))
    shield = PassiveSafetyShield()
    shield.reset(robot, 0.25)
    gentle, fast = np.array([0.0, 0.75]), np.array([0.0, 2.0])
    assert shield.passes(obs, np.array([gentle, -gentle])).all()
    _independent_check(robot, 0.25, obs, gentle)
    assert not shield.passes(obs, np.array([fast, -fast])).any()
