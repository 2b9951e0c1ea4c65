"""A non-disc robot enters planning exactly through configuration space."""

import numpy as np
import pytest

from safezone.control import make_planner
from safezone.metrics import summarize
from safezone.scenario import load_scenario_text
from safezone.sim import run_episode

# A 0.4 m wide, 1.2 m long robot (long along y); it translates without turning. Both gaps are
# 0.6 m: one in a horizontal wall (passable moving along its length), one in a vertical wall
# (it would have to pass sideways: 1.2 m > 0.6 m).
LENGTHWISE = """
dt: 0.25
time_limit: 30
bounds: [0, 0, 10, 10]
robot: {shape: {type: rectangle, width: 0.4, height: 1.2}, start: [3, 2], goal: [7, 8]}
objects:
  - shape: {type: polygon, vertices: [[0, 4.9], [4.7, 4.9], [4.7, 5.1], [0, 5.1]]}
  - shape: {type: polygon, vertices: [[5.3, 4.9], [10, 4.9], [10, 5.1], [5.3, 5.1]]}
"""
SIDEWAYS = """
dt: 0.25
time_limit: 10
bounds: [0, 0, 10, 10]
robot: {shape: {type: rectangle, width: 0.4, height: 1.2}, start: [2, 3], goal: [8, 7]}
objects:
  - shape: {type: polygon, vertices: [[4.9, 0], [5.1, 0], [5.1, 4.7], [4.9, 4.7]]}
  - shape: {type: polygon, vertices: [[4.9, 5.3], [5.1, 5.3], [5.1, 10], [4.9, 10]]}
"""


@pytest.mark.parametrize("planner", ["shortest-path", "paper", "safezone"])
def test_rectangular_robot_passes_a_gap_lengthwise(planner):
    s = summarize(
        run_episode(
            load_scenario_text(LENGTHWISE), make_planner(planner), seed=0, perception="perfect"
        )
    )
    assert s["success"] and not s["collision"]
    assert s["shortest_path_m"] is not None and s["cost_J"] < 1.1


@pytest.mark.parametrize("planner", ["shortest-path", "paper", "safezone"])
def test_rectangular_robot_is_refused_a_gap_that_does_not_fit(planner):
    ep = run_episode(
        load_scenario_text(SIDEWAYS), make_planner(planner), seed=0, perception="perfect"
    )
    s = summarize(ep)
    assert s["shortest_path_m"] is None  # no path in configuration space
    assert s["timeout"] and not s["collision"]
    assert set(ep.modes) == {"no_path"}
    assert np.all(ep.robot_positions[:, 0] < 5.0)
