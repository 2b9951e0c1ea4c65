"""Robots with a heading in the simulator: exact arcs, swept contacts, every limit kept by
every planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.control import make_planner, planner_names
from safezone.geometry.minkowski import convex_pieces
from safezone.geometry.shapes import rectangle_vertices
from safezone.kinematics import integrate
from safezone.kinematics.arcs import body_at
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.scenario import build_scenario, with_robot
from safezone.sim import run_episode
from safezone.sim.collision import arc_first_contact

DIFF = {"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0}
CAR = {"model": "car-like", "wheelbase": 0.5, "min_turning_radius": 1.0}


def _sampled_contact(shape, pose, twist, dt, obstacle, d_obs, n=4000):  # type: ignore[no-untyped-def]
    """The first of ``n`` sample times at which the body overlaps the obstacle (None)."""
    f = np.linspace(0, 1, n + 1)
    poses = integrate(pose[None], twist[None], f * dt)
    polys = shapely.polygons(body_at(shape, poses) - (f[:, None, None] * d_obs))
    hit = shapely.relate_pattern(obstacle, polys, "T********")
    return None if not hit.any() else float(f[int(np.argmax(hit))])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.floats(-1.0, 1.0),
    st.floats(-3.0, 3.0),
    st.booleans(),
)
def test_the_arc_contact_is_the_first_time_the_turning_body_overlaps(seed, v, w, moving):
    rng = np.random.default_rng(seed)
    shape = rectangle_vertices(0.8, 0.4)
    pose = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
    centre = rng.uniform(-0.9, 0.9, 2)
    box = shapely.box(*(centre - 0.15), *(centre + 0.15))
    if shapely.relate_pattern(box, shapely.Polygon(body_at(shape, pose)), "T********"):
        return  # overlapping at the start: not this test's case
    d_obs = rng.uniform(-0.3, 0.3, 2) if moving else np.zeros(2)
    tw = np.array([v, w])
    got = arc_first_contact(convex_pieces(shape), pose, tw, 0.5, box, d_obs)
    want = _sampled_contact(shape, pose, tw, 0.5, box, d_obs)
    if want is None:
        # No sample overlaps: a contact, if found, is shorter than the sampling's spacing.
        assert got is None or _sampled_contact(shape, pose, tw, 0.5, box, d_obs, 40000) is not None
    else:
        assert got is not None and got <= want + 1e-9 and want - got <= 1.0 / 4000 + 1e-9


def _open(kinematics, shape=None, heading=None, **robot):  # type: ignore[no-untyped-def]
    doc = {
        "name": "open",
        "dt": 0.25,
        "time_limit": 20.0,
        "bounds": [-5, -5, 5, 5],
        "robot": {
            "start": [-3, 0],
            "goal": [3, 0],
            "a_max": 1.0,
            "kinematics": kinematics,
            **({"shape": shape} if shape else {}),
            **({"heading": heading} if heading is not None else {}),
            **robot,
        },
        "objects": [
            {
                "shape": {"type": "disc", "radius": 0.3},
                "position": [0.0, 0.3],
                "motion": {"type": "constant_velocity", "velocity": [0.0, 0.0]},
            },
            {
                "name": "walker",
                "shape": {"type": "disc", "radius": 0.25},
                "position": [1.0, -3.0],
                "motion": {"type": "waypoints", "points": [[1.0, -3.0], [1.0, 3.0]], "speed": 0.5},
            },
        ],
    }
    return build_scenario(spec_from_mapping(doc, "open"), "open")


@pytest.mark.parametrize("kinematics", [DIFF, CAR], ids=["diff-drive", "car-like"])
@pytest.mark.parametrize("planner", planner_names())
def test_every_planner_keeps_every_limit_of_every_kinematics(planner, kinematics):
    sc = _open(kinematics, heading=math.pi / 2)  # starts facing away from its way
    ep = run_episode(sc, make_planner(planner), seed=1, perception="perfect")
    tw = ep.robot_twists
    assert tw is not None and len(tw) == ep.steps + 1
    v, w = tw[:, 0], tw[:, 1]
    kin = sc.robot.kinematics
    assert (v <= 1.0 + 1e-9).all() and (v >= kin.lowest_speed(1.0) - 1e-9).all()
    assert (np.abs(np.diff(v)) <= 1.0 * 0.25 + 1e-9).all()
    if kin.model == "car-like":
        assert (np.abs(w) <= np.abs(v) / 1.0 + 1e-9).all()
    else:
        assert (np.abs(w) <= 2.0 + 1e-9).all()
        assert (np.abs(np.diff(w)) <= 3.0 * 0.25 + 1e-9).all()
    # The recorded poses are the exact arcs of the recorded twists.
    poses = np.column_stack([ep.robot_positions, ep.robot_headings])
    again = integrate(poses[:-1], tw[1:], 0.25)
    assert np.allclose(again[:-1], poses[1:-1], atol=1e-9)
    d = ep.to_dict()
    assert "heading" in d["steps"][0] and d["robot"]["kinematics"]["model"] == kin.model
    if planner in ("safezone", "paper", "dwa"):  # these plan in twists (arcs) themselves
        assert np.isfinite(ep.twist_commands).all(axis=1).any()


@pytest.mark.parametrize("planner", ["safezone", "orca", "social-force"])
def test_a_diff_drive_robot_reaches_the_goal_in_open_space(planner):
    ep = run_episode(_open(DIFF), make_planner(planner, shield=True), seed=0, perception="perfect")
    assert str(ep.outcome) == "success"


def test_a_holonomic_robot_records_no_heading():
    sc = _open({"model": "holonomic"})
    ep = run_episode(sc, make_planner("shortest-path"), seed=0, perception="perfect")
    assert ep.robot_headings is None and "heading" not in ep.to_dict()["steps"][0]


def _corridor(width: float):  # type: ignore[no-untyped-def]
    """A rectangular diff-drive robot (1.0 × 0.4 m) facing +x in a corridor along x, its
    goal behind it: in a wide place it turns on the spot; in a corridor narrower than its
    length it cannot."""
    h = width / 2
    doc = {
        "name": "corridor",
        "dt": 0.25,
        "time_limit": 12.0,
        "bounds": [-4, -3, 4, 3],
        "robot": {
            "start": [0, 0],
            "goal": [-3, 0],
            "heading": 0.0,
            "shape": {"type": "rectangle", "width": 1.0, "height": 0.4},
            "a_max": 1.0,
            "kinematics": DIFF,
        },
        "objects": [
            {"shape": {"type": "polygon", "vertices": [[-4, h], [4, h], [4, 3], [-4, 3]]}},
            {"shape": {"type": "polygon", "vertices": [[-4, -3], [4, -3], [4, -h], [-4, -h]]}},
        ],
    }
    return build_scenario(spec_from_mapping(doc, "corridor"), "corridor")


def test_a_rectangular_robot_turns_on_the_spot_where_it_fits_and_refuses_where_it_does_not():
    wide = run_episode(_corridor(2.0), make_planner("safezone"), seed=0, perception="perfect")
    turned = np.abs(np.diff(np.unwrap(wide.robot_headings))).sum()
    assert str(wide.outcome) == "success" and turned >= math.pi - 0.2
    # It turned in place: barely moved while facing away.
    away = np.cos(wide.robot_headings) > 0
    assert np.linalg.norm(wide.robot_positions[away] - [0, 0], axis=1).max() < 0.3
    narrow = _corridor(0.7)  # 0.4 m wide robot, 1.0 m long: it cannot turn round here
    for planner in ("safezone", "shortest-path", "orca"):
        ep = run_episode(narrow, make_planner(planner, shield=True), seed=0, perception="perfect")
        assert str(ep.outcome) != "collision", planner
        # The shield never let the body turn into the walls ...
        assert np.all(np.cos(ep.robot_headings) > 0.5), planner
        if planner == "shortest-path":  # ... though the planner asked it to turn round
            asked = [i.get("planner_twist") for i in ep.infos if i.get("shielded")]
            assert any(t is not None and abs(t[1]) > 0.1 for t in asked)


def test_a_robot_turned_into_a_wall_at_its_start_is_refused():
    from safezone.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"robot\.heading"):
        with_robot(_corridor(0.7), {"heading": math.pi / 2})


def test_fault_accounting_counts_a_robot_turning_on_the_spot_as_moving():
    doc = {
        "name": "spin",
        "dt": 0.25,
        "time_limit": 3.0,
        "bounds": [-3, -3, 3, 3],
        "robot": {
            "start": [0, 0],
            "goal": [0, 2.5],
            "heading": 0.0,
            "shape": {"type": "rectangle", "width": 1.2, "height": 0.3},
            "kinematics": {"model": "diff-drive", "omega_max": 2.0},
        },
        "objects": [
            {"shape": {"type": "rectangle", "width": 0.2, "height": 0.2}, "position": [0.35, 0.5]}
        ],
    }
    sc = build_scenario(spec_from_mapping(doc, "spin"), "spin")
    ep = run_episode(sc, make_planner("shortest-path"), seed=0, perception="perfect")
    assert str(ep.outcome) == "collision" and ep.contact is not None
    assert ep.contact.robot_speed > 0.05 and ep.contact.at_fault


def test_a_car_in_a_dead_end_corridor_backs_out_rather_than_getting_stuck():
    """A car-like robot (wheelbase 0.5 m, minimum turning radius 1.0 m, reverse at up to
    0.3 m/s) facing the closed end of a 2 m corridor too narrow to turn round in, its goal
    behind it outside: it reaches the goal, never turning tighter than its radius."""
    doc = {
        "name": "dead-end",
        "dt": 0.25,
        "time_limit": 40.0,
        "bounds": [-6, -4, 4, 4],
        "robot": {
            "start": [1.5, 0],
            "goal": [-4, 0],
            "heading": 0.0,
            "shape": {"type": "rectangle", "width": 0.8, "height": 0.5},
            "a_max": 1.0,
            "kinematics": {**CAR, "v_min": -0.3},
        },
        "objects": [
            {"shape": {"type": "polygon", "vertices": [[-2, 1], [3, 1], [3, 4], [-2, 4]]}},
            {"shape": {"type": "polygon", "vertices": [[-2, -4], [3, -4], [3, -1], [-2, -1]]}},
            {"shape": {"type": "polygon", "vertices": [[3, -4], [4, -4], [4, 4], [3, 4]]}},
        ],
    }
    sc = build_scenario(spec_from_mapping(doc, "dead-end"), "dead-end")
    ep = run_episode(sc, make_planner("safezone"), seed=0, perception="perfect")
    assert str(ep.outcome) == "success"
    v, w = ep.robot_twists[:, 0], ep.robot_twists[:, 1]
    assert (v < 0).any() and (np.abs(w) <= np.abs(v) / 1.0 + 1e-9).all()


def test_a_holonomic_robots_body_does_not_turn_in_the_fault_accounting():
    """A holonomic 2.0 × 0.2 m robot whose goal lies straight ahead in +y (its scenario
    heading π/2, which a holonomic body ignores); a person appears 0.1 m from its right
    end and walks into it. The person appeared within reach of the body as it is, not of
    the body turned by the heading."""
    doc = {
        "name": "appear",
        "dt": 0.25,
        "time_limit": 3.0,
        "bounds": [-4, -4, 4, 6],
        "robot": {
            "start": [0, 0],
            "goal": [0, 5],
            "a_max": 0.5,
            "shape": {"type": "rectangle", "width": 2.0, "height": 0.2},
        },
        "objects": [
            {
                "name": "person",
                "shape": {"type": "disc", "radius": 0.2},
                "motion": {
                    "type": "trajectory",
                    "times": [0.25, 1.25],
                    "points": [[1.3, 0.0], [0.3, 0.0]],
                    "outside": "absent",
                },
            }
        ],
    }
    sc = build_scenario(spec_from_mapping(doc, "appear"), "appear")
    assert sc.heading == pytest.approx(math.pi / 2)
    ep = run_episode(sc, make_planner("shortest-path"), seed=0, perception="perfect")
    assert str(ep.outcome) == "collision" and ep.contact is not None
    assert ep.contact.appeared_in_contact and not ep.contact.at_fault
