import numpy as np
import pytest

from safezone.control import make_planner
from safezone.metrics import cost_j, summarize
from safezone.metrics.summary import shortest_path
from safezone.scenario import load_scenario_text
from safezone.sim import run_episode

ROOM = """
name: room
dt: 0.2
time_limit: 60
bounds: [0, 0, 10, 6]
robot: {{start: [1, 1], goal: [9, 1], v_max: 1.0, goal_tolerance: 0.1{extra}}}
objects:
  - name: block
    shape: {{type: polygon, vertices: [[4, 0], [6, 0], [6, 3], [4, 3]]}}
"""


def _drive_along(path, v, dt, tol):
    """Positions every dt of a point driving a polyline at speed v until within tol of its end."""
    seg = np.diff(path, axis=0)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])
    stop = cum[-1] - tol
    s = np.append(np.arange(0.0, stop, v * dt), stop)
    pts = []
    for si in s:
        i = min(np.searchsorted(cum, si, side="right") - 1, len(seg) - 1)
        pts.append(path[i] + (si - cum[i]) / (cum[i + 1] - cum[i]) * seg[i])
    return np.array(pts), stop / v


def test_j_is_one_on_the_exact_shortest_path_at_full_speed():
    sc = load_scenario_text(ROOM.format(extra=""))
    ep = run_episode(sc, make_planner("shortest-path"), seed=0, perception="perfect")
    sp = shortest_path(ep)
    assert len(sp) >= 4  # around the block
    pos, arrival = _drive_along(sp, sc.robot.v_max, sc.dt, sc.goal_tolerance)
    j = cost_j(pos, arrival, sc.dt, sc.robot.v_max, sp, sc.goal_tolerance)
    assert abs(j - 1.0) < 1e-6


def test_j_grows_when_slower_or_off_the_path():
    sc = load_scenario_text(ROOM.format(extra=""))
    sp = shortest_path(run_episode(sc, make_planner("shortest-path"), seed=0, perception="perfect"))
    pos, arrival = _drive_along(sp, 0.5, sc.dt, sc.goal_tolerance)
    assert cost_j(pos, arrival, sc.dt, 1.0, sp, sc.goal_tolerance) == pytest.approx(2.0, rel=1e-6)
    pos, arrival = _drive_along(sp, 1.0, sc.dt, sc.goal_tolerance)
    shifted = pos + [0.0, 0.3]
    assert cost_j(shifted, arrival, sc.dt, 1.0, sp, sc.goal_tolerance) > 1.0 + 1e-4


def test_simulated_runs_have_j_at_least_one_and_more_with_acceleration_limit():
    free = summarize(
        run_episode(
            load_scenario_text(ROOM.format(extra="")),
            make_planner("shortest-path", margin=0.0),
            perception="perfect",
        )
    )
    limited = summarize(
        run_episode(
            load_scenario_text(ROOM.format(extra=", a_max: 0.5")),
            make_planner("shortest-path"),
            perception="perfect",
        )
    )
    assert free["success"] and limited["success"]
    assert 1.0 <= free["cost_J"] < 1.05
    assert limited["cost_J"] > free["cost_J"]
    assert free["path_length_m"] >= free["shortest_path_m"] - 0.1 - 1e-9
