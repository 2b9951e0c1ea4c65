"""``turn_speeds``: the speed levels of a robot with a heading, in place of ``speeds``."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from safezone import make_planner
from safezone.control.safezone_planner import SafeZonePlanner
from safezone.errors import SafezoneError
from safezone.geometry.shapes import disc_vertices
from safezone.scenario import load_scenario_text
from safezone.sim.episode import Episode
from safezone.sim.simulator import Simulator
from safezone.types import Decision, RobotSpec, StaticMap

# A differential-drive robot at rest with a person standing beside it, 0.49 m from its
# side: the shield passes no first step of the 0.3 level (0.25 m/s from rest), only
# slower ones.
SCENE = """
name: beside-a-standing-person
dt: 0.25
time_limit: 3
bounds: [-2, -3, 6, 3]
robot:
  shape: {type: disc, radius: 0.3}
  start: [0.0, 0.0]
  goal: [4.0, 0.0]
  v_max: 1.0
  a_max: 1.0
  heading: 0.0
  kinematics: {model: diff-drive, omega_max: 2.0, alpha_max: 3.0}
  goal_tolerance: 0.1
objects:
  - name: person
    shape: {type: disc, radius: 0.3}
    position: [0.3, 1.05]
    motion: {type: random, speed: 0.0, heading: 0.0, sigma_v: 0.0, sigma_d: 0.0}
"""


def _forward_speeds(**config: object) -> np.ndarray:
    e = Simulator(
        load_scenario_text(SCENE), make_planner("safezone", **config), seed=0, perception="perfect"
    ).run()
    assert e.robot_twists is not None
    return e.robot_twists[1:6, 0]


def test_a_robot_with_a_heading_drives_at_its_turn_speeds_and_by_default_at_the_speeds():
    creeping = _forward_speeds(turn_speeds=(1.0, 0.6, 0.3, 0.1))
    assert np.allclose(creeping[1:], 0.1)  # the creep level, after the first step
    default = _forward_speeds()
    assert (default[1:] > 0.2).all()  # the 0.3 level, tracked
    assert np.array_equal(default, _forward_speeds(speeds=(1.0, 0.6, 0.3)))
    assert np.array_equal(default, _forward_speeds(creep=False))  # no stall here


def test_turn_speeds_leave_a_holonomic_robot_at_its_speeds_and_enter_the_config_when_given():
    p = SafeZonePlanner(turn_speeds=(1.0, 0.1))
    free = StaticMap(shapely.Polygon(), (-5.0, -5.0, 5.0, 5.0))
    p.reset((4.0, 0.0), free, RobotSpec(disc_vertices(0.3, 12), 1.0), 0.25)
    assert p.speeds == (1.0, 0.6, 0.3)
    assert p.config()["turn_speeds"] == [1.0, 0.1]
    assert "turn_speeds" not in make_planner("safezone").config()


@pytest.mark.parametrize("levels", [(), (0.0, 0.5), (1.5,)])
def test_turn_speeds_out_of_range_are_refused_by_name(levels):  # type: ignore[no-untyped-def]
    with pytest.raises(SafezoneError, match="turn_speeds"):
        make_planner("safezone", turn_speeds=levels)


def _creeping(scene: str) -> tuple[Episode, list[int], Decision]:
    """An episode of ``scene`` (decisions kept), the steps at which the robot crept (one at
    least), each one's twist checked within the lowest level and not the shield's, and the
    decision of the planner without ``creep`` at the first of them."""
    seen: list = []
    planner = make_planner("safezone")
    inner = planner.planner  # (the shield's planner)
    plan = inner.plan
    inner.plan = lambda obs: (seen.append(obs), plan(obs))[1]  # type: ignore[method-assign]
    e = Simulator(
        load_scenario_text(scene), planner, seed=0, perception="perfect", keep_decisions=True
    ).run()
    crept = [k for k, d in enumerate(e.decisions) if d.info.get("creep")]
    assert crept
    for k in crept:
        d = e.decisions[k]
        assert 0 < d.twist[0] <= 0.3 + 1e-9 and not d.info["shielded"]
    plain = make_planner("safezone", creep=False)
    sc = load_scenario_text(scene)
    plain.reset(sc.goal, sc.world.static_map(), sc.robot, sc.dt)
    return e, crept, plain.plan(seen[crept[0]])


def test_creep_moves_where_the_best_admissible_motion_only_turns_and_the_shield_passes_it():
    """``creep``: where the best admissible motion of a robot with a heading only turns it
    on the spot, it creeps along the way on at the fastest speed the shield passes, below
    the lowest level; at that very observation the planner without it only turns."""
    scene = SCENE.replace("time_limit: 3", "time_limit: 2").replace(
        "position: [0.3, 1.05]", "position: [0.6, 0.9]"
    )
    _, _, d = _creeping(scene)
    assert abs(d.twist[0]) < 1e-9 and "creep" not in d.info
    assert make_planner("safezone").config()["creep"] is True  # the default
    assert make_planner("safezone", creep=False).config()["creep"] is False


# The scene of SCENE with a car (it cannot turn on the spot).
CAR = SCENE.replace(
    "kinematics: {model: diff-drive, omega_max: 2.0, alpha_max: 3.0}",
    "kinematics: {model: car-like, wheelbase: 0.5, min_turning_radius: 1.0}",
)


def test_a_car_whose_best_admissible_motion_crawls_creeps_on_at_the_fastest_speed_passed():
    """A car cannot turn on the spot: beside a person who stands, its best admissible
    motion is a crawl (0.09 m/s, slower than the lowest level), which is its stall; the
    creep then drives on at the fastest speed the shield passes (0.25 m/s), and over the
    same 3 s the car gets more than twice as far."""
    e, crept, plain = _creeping(CAR)
    assert all(e.decisions[k].twist[0] > 0.2 for k in crept)
    assert 0 < plain.twist[0] < e.decisions[crept[0]].twist[0] - 0.1 and "creep" not in plain.info
    without = Simulator(
        load_scenario_text(CAR), make_planner("safezone", creep=False), seed=0, perception="perfect"
    ).run()
    assert e.robot_positions[-1][0] > 2 * without.robot_positions[-1][0] > 0.5


# A differential-drive robot at rest facing a person who stands 0.5 m ahead (between
# their discs), its goal behind it: it must turn around beside them.
FACING = (
    SCENE.replace("name: beside-a-standing-person", "name: facing-a-standing-person")
    .replace("time_limit: 3", "time_limit: 8")
    .replace("bounds: [-2, -3, 6, 3]", "bounds: [-5, -3, 3, 3]")
    .replace("goal: [4.0, 0.0]", "goal: [-3.0, 0.3]")
    .replace("position: [0.3, 1.05]", "position: [1.1, 0.0]")
)
assert FACING.count("facing") == 1 and "[1.1, 0.0]" in FACING and "[-3.0, 0.3]" in FACING


def test_gentle_turns_let_a_robot_turn_around_beside_a_person_where_faster_turns_fail():
    """``gentle_turns``: a turn counts as motion for the shield (people 1.6 m/s), and beside
    a person this near only a turn the robot can stop within one step passes; offered the
    gentle turn it faces about and drives off toward its goal, without it it turns one way
    and then the other and gets nowhere."""
    runs = {}
    for gentle in (True, False):
        e = Simulator(
            load_scenario_text(FACING),
            make_planner("safezone", gentle_turns=gentle),
            seed=0,
            perception="perfect",
        ).run()
        assert e.twist_commands is not None and e.contact is None
        w = e.twist_commands[:, 1]
        flips = int((np.sign(w[1:]) * np.sign(w[:-1]) < 0).sum())
        runs[gentle] = (float(e.robot_positions[-1, 0]), flips)
    assert runs[True][0] < -2.5 and runs[True][1] <= 3
    assert runs[False][0] > -0.5 and runs[False][1] >= 10
    assert make_planner("safezone").config()["gentle_turns"] is True  # the default
