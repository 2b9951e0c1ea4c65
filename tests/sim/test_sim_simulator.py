import time

import numpy as np

from safezone.control import make_planner
from safezone.sim import run_episode


def _fingerprint(ep):
    return (
        ep.robot_positions.tobytes(),
        ep.robot_velocities.tobytes(),
        ep.object_positions.tobytes(),
        ep.commands.tobytes(),
        ep.targets.tobytes(),
        tuple(ep.modes),
        str(ep.outcome),
        ep.end_time,
    )


def test_same_seed_same_episode_bit_for_bit(default_scenario):
    a = run_episode(default_scenario, make_planner("shortest-path"), seed=11, perception="perfect")
    b = run_episode(default_scenario, make_planner("shortest-path"), seed=11, perception="perfect")
    assert _fingerprint(a) == _fingerprint(b)
    # Only the wall-clock planning times may differ.
    assert a.plan_ms.shape == b.plan_ms.shape


def test_different_seeds_move_random_objects_differently(default_scenario):
    a = run_episode(default_scenario, make_planner("shortest-path"), seed=1, perception="perfect")
    b = run_episode(default_scenario, make_planner("shortest-path"), seed=2, perception="perfect")
    n = min(len(a.times), len(b.times))
    assert not np.array_equal(a.object_positions[:n], b.object_positions[:n])


def test_episode_records_every_step(default_scenario):
    ep = run_episode(default_scenario, make_planner("shortest-path"), seed=0, perception="perfect")
    assert len(ep.times) == ep.steps + 1 == len(ep.robot_positions)
    assert ep.object_positions.shape == (ep.steps + 1, len(default_scenario.world.objects), 2)
    assert len(ep.modes) == len(ep.plan_ms) == ep.steps
    d = ep.to_dict()
    assert len(d["steps"]) == ep.steps + 1 and "plan_ms" in d["steps"][0]


def test_cpu_time_leaves_out_what_the_planner_waited_for(default_scenario):
    class Sleepy(type(make_planner("shortest-path"))):  # type: ignore[misc]
        def plan(self, obs):
            time.sleep(0.004)
            return super().plan(obs)

    ep = run_episode(default_scenario, Sleepy(), seed=0, perception="perfect")
    assert len(ep.plan_cpu_ms) == len(ep.plan_ms) == ep.steps
    assert (ep.plan_ms >= 4.0).all()
    # The sleep is wall time but no CPU time; the planning itself is both.
    assert (ep.plan_cpu_ms <= ep.plan_ms - 3.0).all() and (ep.plan_cpu_ms > 0).all()
    assert "plan_cpu_ms" in ep.to_dict()["steps"][0]


def test_robot_limits_are_enforced(default_scenario):
    ep = run_episode(default_scenario, make_planner("shortest-path"), seed=0, perception="perfect")
    sc = default_scenario
    speed = np.linalg.norm(ep.robot_velocities, axis=1)
    assert speed.max() <= sc.robot.v_max + 1e-12
    acc = np.linalg.norm(np.diff(ep.robot_velocities, axis=0), axis=1) / sc.dt
    assert acc.max() <= sc.robot.a_max + 1e-9


def test_unreachable_goal_is_a_typed_status_not_an_exception():
    from safezone.metrics import summarize
    from safezone.scenario import load_scenario_text

    sc = load_scenario_text(
        """
        dt: 0.5
        time_limit: 3
        bounds: [0, 0, 10, 4]
        robot: {start: [1, 2], goal: [9, 2]}
        objects:
          - shape: {type: polygon, vertices: [[4.8, 0], [5.2, 0], [5.2, 4], [4.8, 4]]}
        """
    )
    ep = run_episode(sc, make_planner("shortest-path"), seed=0, perception="perfect")
    assert set(ep.modes) == {"no_path"} and str(ep.outcome) == "timeout"
    s = summarize(ep)
    assert s["timeout"] and s["shortest_path_m"] is None and s["cost_J"] is None
