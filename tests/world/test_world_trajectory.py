"""Replayed trajectories: interpolation, absence outside the samples, what sensing and the
collision test make of an absent object."""

from __future__ import annotations

import numpy as np
import pytest

from safezone.control import make_planner
from safezone.errors import ScenarioError
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.scenario import build_scenario
from safezone.sensing.perfect import PerfectPerception
from safezone.sim import run_episode
from safezone.types import RobotState
from safezone.world.motion import Trajectory


def test_interpolates_and_is_absent_outside():
    m = Trajectory(times=(1.0, 2.0), points=((0.0, 0.0), (1.0, 0.0)))
    p, here = m.at(1.5)
    assert here and np.allclose(p, [0.5, 0.0])
    assert not m.at(0.5)[1] and not m.at(2.5)[1]
    s0 = m.initial(np.zeros(2))
    assert not s0.present
    s = m.advance(s0, 0.75, 0.5, np.random.default_rng(0), lambda q: False)
    assert s.present and s.speed == 0.0  # it appears: no velocity seen yet
    s = m.advance(s, 1.25, 0.25, np.random.default_rng(0), lambda q: False)
    assert s.speed == pytest.approx(1.0)


def test_initial_velocity_is_the_past_one_never_the_future():
    at_rest = Trajectory(times=(0.0, 1.0), points=((0.0, 0.0), (1.0, 0.0)))
    assert at_rest.initial(np.zeros(2)).speed == 0.0
    moving = Trajectory(times=(-1.0, 0.0, 1.0), points=((-2.0, 0.0), (0.0, 0.0), (0.0, 5.0)))
    s = moving.initial(np.zeros(2))
    assert s.speed == pytest.approx(2.0) and s.heading == pytest.approx(0.0)


def _scenario(times, points, outside="absent"):
    data = {
        "dt": 0.5,
        "time_limit": 6,
        "bounds": [-5, -5, 5, 5],
        "robot": {"start": [-3, 0], "goal": [3, 0], "v_max": 1.0},
        "objects": [
            {
                "name": "ghost",
                "shape": {"type": "disc", "radius": 0.3},
                "motion": {
                    "type": "trajectory",
                    "times": times,
                    "points": points,
                    "outside": outside,
                },
            }
        ],
    }
    return build_scenario(spec_from_mapping(data, "t"), "t")


def test_an_absent_object_is_neither_seen_nor_hit():
    # It stands on the robot's straight path, but only before t = 1 s (the robot is far).
    sc = _scenario([0.0, 1.0], [[0.0, 0.0], [0.0, 0.0]])
    ep = run_episode(sc, make_planner("shortest-path"), perception="perfect")
    assert str(ep.outcome) == "success"
    assert np.isnan(ep.object_positions[-1]).all()
    sensor = PerfectPerception(sc.world)
    states = sc.world.initial_states(sc.initial_positions)
    rs = RobotState(position=sc.start, velocity=np.zeros(2))
    assert len(sensor.observe(0.0, rs, states, sc.dt).objects) == 1
    later = sc.world.step(states, 0.0, 1.5, np.random.default_rng(0))
    assert len(sensor.observe(1.5, rs, later, sc.dt).objects) == 0


def test_a_held_object_is_hit():
    sc = _scenario([0.0, 1.0], [[0.0, 0.0], [0.0, 0.0]], outside="hold")
    ep = run_episode(sc, make_planner("shortest-path"), perception="perfect")
    assert str(ep.outcome) == "collision" and ep.collided_with == "ghost"


@pytest.mark.parametrize(
    ("times", "points", "match"),
    [
        ([0.0, 1.0, 2.0], [[0, 0], [1, 0]], "same length"),
        ([0.0, 0.0], [[0, 0], [1, 0]], "strictly increasing"),
    ],
)
def test_bad_trajectories_are_refused_with_the_field(times, points, match):
    with pytest.raises(ScenarioError, match=match) as info:
        _scenario(times, points)
    assert "objects[0].motion" in str(info.value)
