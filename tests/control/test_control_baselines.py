"""The baselines on small cases with known answers: DWA, ORCA, social force."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from safezone.control import make_planner, planner_names
from safezone.geometry.shapes import disc_vertices
from safezone.planning.geodesic import geodesic_map
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.scenario import build_scenario
from safezone.sim import run_episode
from safezone.types import (
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)

ROBOT = RobotSpec(shape=disc_vertices(0.3, 16), v_max=1.0)
EMPTY = StaticMap(obstacles=shapely.Polygon(), bounds=(-10.0, -10.0, 10.0, 10.0))


def _obs(p, v=(0.0, 0.0), objects=(), static_map=EMPTY):
    return Observation(
        time=0.0,
        robot=RobotState(position=np.asarray(p, float), velocity=np.asarray(v, float)),
        objects=tuple(objects),
        static_map=static_map,
    )


def _person(i, p, v):
    p, v = np.asarray(p, float), np.asarray(v, float)
    return TrackedObject(
        id=i,
        shape=disc_vertices(0.3, 16),
        position=p,
        velocity=v,
        kind=ObjectKind.NONDETERMINISTIC,
        history=np.array([p - v * 0.25, p]),
        max_speed=float(np.hypot(*v)),
    )


def test_every_baseline_is_registered():
    assert {"dwa", "orca", "social-force", "shortest-path", "paper", "safezone"} <= set(
        planner_names()
    )


@pytest.mark.parametrize("name", ["dwa", "orca", "social-force"])
def test_free_goal_straight_ahead_gets_the_obvious_velocity(name):
    # Nothing around: full speed toward the goal (social force: the driving force alone
    # takes v from 0 to v_max·dt/τ in one step, along the goal direction).
    pl = make_planner(name)
    pl.reset((5.0, 0.0), EMPTY, ROBOT, 0.25)
    d = pl.plan(_obs((0.0, 0.0)))
    v = np.asarray(d.velocity)
    assert abs(v[1]) < 1e-6
    expected = 0.5 if name == "social-force" else 1.0  # 1 m/s · 0.25 s / 0.5 s
    assert v[0] == pytest.approx(expected, rel=1e-6)


def test_dwa_never_takes_an_arc_it_cannot_brake_on():
    # Near a wall at 1 m/s with a_max = 1 m/s²: the chosen arc is free for one step and a
    # full brake after it (or the robot brakes now).
    from safezone.control.dwa import arc_points

    wall = StaticMap(obstacles=shapely.box(0.6, -1.0, 0.8, 1.0), bounds=(-10, -10, 10, 10))
    robot = RobotSpec(shape=ROBOT.shape, v_max=1.0, a_max=1.0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        pl = make_planner("dwa", v_samples=6, w_samples=9)
        pl.reset((5.0, 0.0), wall, robot, 0.25)
        p = np.array([rng.uniform(-0.8, -0.1), rng.uniform(-0.5, 0.5)])
        pl._theta = 0.0  # facing the wall
        d = pl.plan(_obs(p, (1.0, 0.0), static_map=wall))
        if str(d.mode) == "brake":
            continue
        v, w = d.info["v"], d.info["omega"]
        reach = v * 0.25 + v**2 / 2.0
        s_ = np.linspace(0.0, reach, 50)
        x, y, _ = arc_points(p, 0.0, np.array([v]), np.array([w]), s_)
        cspace = geodesic_map(wall, robot.shape, 0.0).cspace
        assert not shapely.contains_xy(cspace, x, y).any()


def test_dwa_drives_around_a_pillar_to_the_goal():
    data = {
        "dt": 0.25,
        "time_limit": 30,
        "bounds": [-2, -3, 8, 3],
        "robot": {"start": [0, 0], "goal": [6, 0], "v_max": 1.0, "a_max": 2.0},
        "objects": [{"shape": {"type": "disc", "radius": 0.5}, "position": [3, 0.2]}],
    }
    sc = build_scenario(spec_from_mapping(data, "t"), "t")
    ep = run_episode(sc, make_planner("dwa"), perception="perfect")
    assert str(ep.outcome) == "success"


def test_orca_yields_to_a_person_walking_at_it():
    pl = make_planner("orca")
    pl.reset((0.0, 8.0), EMPTY, ROBOT, 0.25)
    head_on = _person(0, (0.05, 2.0), (0.0, -1.0))
    v = np.asarray(pl.plan(_obs((0.0, 0.0), (0.0, 1.0), [head_on])).velocity)
    assert abs(v[0]) > 0.05 or v[1] < 0.99  # it deviates or slows down


def test_orca_agents_pass_each_other_without_collision():
    from safezone.world.crowd import orca_crowd

    # Head-on and crossing (not perfectly symmetric: ORCA can deadlock when it is).
    starts = np.array([[-4.0, 0.1], [4.0, -0.1], [0.5, -4.0]])
    traj = orca_crowd(starts, -starts, 0.25, 80)
    gaps = np.linalg.norm(traj[:, :, None] - traj[:, None], axis=-1)
    gaps += np.eye(3)[None] * 10
    assert gaps.min() > 0.6 - 0.02  # radii 0.3 each (RVO2's linear program is approximate)
    assert np.linalg.norm(traj[-1] + starts, axis=1).max() < 0.3  # all reached their goals


def test_social_force_is_pushed_away_by_a_person_ahead():
    pl = make_planner("social-force")
    pl.reset((6.0, 0.0), EMPTY, ROBOT, 0.25)
    alone = np.asarray(pl.plan(_obs((0.0, 0.0), (1.0, 0.0))).velocity)
    near = np.asarray(
        pl.plan(_obs((0.0, 0.0), (1.0, 0.0), [_person(0, (0.9, 0.1), (-1.0, 0.0))])).velocity
    )
    assert near[0] < alone[0]  # repelled backwards
    assert near[1] < 0.0  # and sideways, away from the person's side


def test_social_force_model_name_is_validated():
    from safezone.errors import SafezoneError

    with pytest.raises(SafezoneError, match="model must be one of"):
        make_planner("social-force", model="nope")
