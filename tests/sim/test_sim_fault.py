"""Fault accounting on constructed collisions: who was to blame."""

from __future__ import annotations

import numpy as np
import pytest

from safezone.bench.store import ResultStore
from safezone.metrics import summarize
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.scenario import build_scenario
from safezone.sim import run_episode
from safezone.types import Decision, DecisionMode


class _Fixed:
    """Commands one velocity, always."""

    name = "fixed"

    def __init__(self, v: tuple[float, float]):
        self.v = np.asarray(v, dtype=float)

    def reset(self, goal, static_map, robot, dt, rng=None):  # type: ignore[no-untyped-def]
        pass

    def plan(self, obs):  # type: ignore[no-untyped-def]
        return Decision(self.v.copy(), DecisionMode.NORMAL)

    def config(self):  # type: ignore[no-untyped-def]
        return {"v": self.v.tolist()}


def _scenario(objects: list[dict], **extra) -> object:  # type: ignore[type-arg]
    doc = {
        "dt": 0.25,
        "time_limit": 10,
        "bounds": [-5, -5, 5, 5],
        "robot": {"start": [0.0, 0.0], "goal": [4.0, 4.0], "v_max": 1.0},
        "objects": objects,
        **extra,
    }
    return build_scenario(spec_from_mapping(doc, "t"), "t")


def _person(x: float, vx: float, **kw) -> dict:  # type: ignore[type-arg]
    return {
        "name": "person",
        "shape": {"type": "disc", "radius": 0.3},
        "position": [x, 0.0],
        "motion": {"type": "constant_velocity", "velocity": [vx, 0.0]},
        **kw,
    }


def test_a_robot_moving_into_a_wall_is_at_fault():
    wall = {
        "name": "w",
        "shape": {"type": "polygon", "vertices": [[2, -1], [3, -1], [3, 1], [2, 1]]},
    }
    ep = run_episode(_scenario([wall]), _Fixed((1.0, 0.0)), perception="perfect")
    assert ep.collided_with == "wall"
    c = ep.contact
    assert c.robot_speed == pytest.approx(1.0) and c.object_speed == 0.0
    assert c.at_fault and not c.over_speed and not c.appeared_in_contact
    s = summarize(ep)
    assert s["at_fault"] is True and s["robot_speed_at_contact_mps"] == pytest.approx(1.0)


def test_a_person_walking_into_a_stopped_robot_is_not_its_fault():
    ep = run_episode(_scenario([_person(3.0, -1.0)]), _Fixed((0.0, 0.0)), perception="perfect")
    assert str(ep.outcome) == "collision" and ep.collided_with == "person"
    c = ep.contact
    assert c.robot_speed == 0.0 and c.object_speed == pytest.approx(1.0)
    assert not c.at_fault and not c.over_speed
    s = summarize(ep)
    assert s["at_fault"] is False and s["object_speed_at_contact_mps"] == pytest.approx(1.0)
    assert s["object_max_speed_mps"] == pytest.approx(1.0)  # constant velocity: known motion


def test_a_person_faster_than_declared_is_reported_as_such_not_as_the_robots_fault():
    person = _person(3.0, -2.0)
    person["motion"] = {
        "type": "random",
        "speed": 2.0,
        "heading": np.pi,
        "sigma_v": 0.0,
        "sigma_d": 0.0,
    }
    sc = _scenario([person], max_speeds={"nondeterministic": 1.0})
    ep = run_episode(
        sc, _Fixed((0.5, 0.0)), perception="perfect"
    )  # the robot walks toward them, slowly
    c = ep.contact
    assert c.robot_speed == pytest.approx(0.5) and c.object_speed == pytest.approx(2.0)
    assert c.object_max_speed == 1.0 and c.over_speed and not c.at_fault
    # The same at the declared speed is the robot's fault.
    person["motion"]["speed"] = 1.0
    ep = run_episode(
        _scenario([person], max_speeds={"nondeterministic": 1.0}),
        _Fixed((0.5, 0.0)),
        perception="perfect",
    )
    assert ep.contact.at_fault and not ep.contact.over_speed


def test_a_person_who_appears_in_contact_is_not_the_robots_fault():
    # Absent until t = 1 s, then there, right in front of the moving robot.
    ghost = {
        "name": "ghost",
        "shape": {"type": "disc", "radius": 0.3},
        "motion": {
            "type": "trajectory",
            "times": [1.0, 5.0],
            "points": [[1.65, 0.0], [1.65, 0.0]],
            "outside": "absent",
        },
    }
    ep = run_episode(_scenario([ghost]), _Fixed((1.0, 0.0)), perception="perfect")
    c = ep.contact
    assert ep.collided_with == "ghost" and c.robot_speed == pytest.approx(1.0)
    assert c.appeared_in_contact and not c.at_fault
    # Seen coming from far away, the same contact is the robot's fault.
    ghost["motion"]["times"] = [0.0, 5.0]
    ghost["motion"]["points"] = [[1.65, 3.0], [1.65, -17.0]]
    ep = run_episode(_scenario([ghost]), _Fixed((1.0, 0.0)), perception="perfect")
    if str(ep.outcome) == "collision":
        assert not ep.contact.appeared_in_contact and ep.contact.at_fault


def test_fault_fields_reach_the_store(tmp_path):
    ep = run_episode(_scenario([_person(3.0, -1.0)]), _Fixed((0.0, 0.0)), perception="perfect")
    row = {**summarize(ep), "key": "k", "suite": "s", "episode": 0, "planner_config": {}}
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.add(row)
        got = store.rows()[0]
    assert got["at_fault"] is False and got["robot_speed_at_contact_mps"] == 0.0
    assert got["max_speeds"]["nondeterministic"] == 1.6
    assert got["appeared_in_contact"] is False and got["object_over_speed"] is False


def test_no_collision_no_fault():
    ep = run_episode(_scenario([]), _Fixed((0.5, 0.5)), perception="perfect")
    s = summarize(ep)
    assert s["at_fault"] is None and s["robot_speed_at_contact_mps"] is None


def test_the_speed_at_contact_is_that_of_the_contact_step():
    # Accelerating under a_max into a wall: the speed over the step of the contact, not
    # the one before it.
    wall = {
        "name": "w",
        "shape": {"type": "polygon", "vertices": [[2, -1], [3, -1], [3, 1], [2, 1]]},
    }
    doc_robot = {"start": [0.0, 0.0], "goal": [4.0, 4.0], "v_max": 1.0, "a_max": 0.25}
    sc = build_scenario(
        spec_from_mapping(
            {
                "dt": 0.25,
                "time_limit": 10,
                "bounds": [-5, -5, 5, 5],
                "robot": doc_robot,
                "objects": [wall],
            },
            "t",
        ),
        "t",
    )
    ep = run_episode(sc, _Fixed((1.0, 0.0)), perception="perfect")
    speeds = np.linalg.norm(ep.robot_velocities, axis=1)
    assert ep.collided_with == "wall" and speeds[-1] > speeds[-2] > 0
    assert ep.contact.robot_speed == pytest.approx(speeds[-1])


def test_a_command_that_is_not_a_number_is_recorded_and_counted_never_zeroed():
    from safezone.control.shortest_path import ShortestPathPlanner
    from safezone.scenario.builtin import load_builtin_scenario
    from safezone.sim.simulator import Simulator

    class Broken(ShortestPathPlanner):
        def plan(self, obs):  # type: ignore[no-untyped-def]
            dec = super().plan(obs)
            if 3 <= round(obs.time / 0.25) < 6:
                dec.velocity = np.array([np.nan, 0.5])
            return dec

    sc = load_builtin_scenario("default")
    ep = Simulator(sc, Broken(), seed=0, perception="perfect").run()
    assert np.isnan(ep.commands[3:6, 0]).all()  # as the planner gave it
    assert sum(bool(i.get("invalid_command")) for i in ep.infos) == 3
    assert summarize(ep)["invalid_commands"] == 3
    # The robot braked meanwhile (the scenario's a_max allowing).
    assert np.all(np.isfinite(ep.robot_positions))
    from safezone.bench.soak import _violations

    assert _violations(ep) >= 3
