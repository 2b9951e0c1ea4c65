"""Robots with a heading through the user-facing boundaries: the API, the CLI, scenario
files and the benchmark."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from safezone.api import Navigator, Obstacle
from safezone.cli import main
from safezone.errors import SafezoneError, ScenarioError
from safezone.kinematics import integrate
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.scenario import build_scenario

DIFF = {"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0}


def test_the_navigator_returns_twists_within_the_robots_limits():
    nav = Navigator("safezone", a_max=1.0, dt=0.25, kinematics=DIFF)
    nav.reset(goal=(4.0, 0.0), bounds=(-2.0, -3.0, 6.0, 3.0))
    pose, twist = np.array([0.0, 0.0, math.pi]), np.zeros(2)
    for _ in range(60):
        dec = nav.step(
            pose[:2],
            np.zeros(2),
            [Obstacle((2.0, 1.5), radius=0.3, id=1)],
            heading=pose[2],
            twist=twist,
        )
        assert dec.twist is not None
        assert 0.0 <= dec.twist[0] <= 1.0 and abs(dec.twist[0] - twist[0]) <= 0.25 + 1e-9
        assert abs(dec.twist[1]) <= 2.0 and abs(dec.twist[1] - twist[1]) <= 0.75 + 1e-9
        assert np.allclose(
            dec.velocity, dec.twist[0] * np.array([np.cos(pose[2]), np.sin(pose[2])])
        )
        twist = dec.twist
        pose = integrate(pose, twist, 0.25)
        if str(dec.mode) == "at_goal":
            break
    assert np.hypot(*(pose[:2] - (4.0, 0.0))) < 0.1
    # The pose may come as one (x, y, heading) triple.
    nav.reset(goal=(4.0, 0.0), bounds=(-2.0, -3.0, 6.0, 3.0))
    assert nav.step((0.0, 0.0, 0.0), (0.0, 0.0)).twist is not None


def test_navigator_kinematics_errors_name_the_field():
    with pytest.raises(SafezoneError, match=r"kinematics\.model"):
        Navigator(kinematics="tank")
    with pytest.raises(SafezoneError, match=r"kinematics\.alpha_max"):
        Navigator(kinematics={"model": "diff-drive", "alpha_max": -1})
    nav = Navigator(kinematics="diff-drive")
    nav.reset(goal=(1.0, 0.0))
    with pytest.raises(SafezoneError, match="heading: required for a diff-drive robot"):
        nav.step((0.0, 0.0), (0.0, 0.0))
    with pytest.raises(SafezoneError, match="heading"):
        nav.step((0.0, 0.0), (0.0, 0.0), heading=float("nan"))
    with pytest.raises(SafezoneError, match="twist"):
        nav.step((0.0, 0.0), (0.0, 0.0), heading=0.0, twist=(1.0,))


def test_a_scenario_file_gives_the_kinematics_and_bad_ones_name_the_field():
    doc = {
        "bounds": [-3, -3, 3, 3],
        "robot": {"start": [0, 0], "goal": [2, 0], "heading": 1.0, "kinematics": DIFF},
    }
    sc = build_scenario(spec_from_mapping(doc, "k"), "k")
    assert sc.robot.kinematics.model == "diff-drive" and sc.heading == 1.0
    car = {**doc, "robot": {**doc["robot"], "kinematics": {"model": "car-like"}}}
    with pytest.raises(ScenarioError, match=r"robot\.kinematics"):
        build_scenario(spec_from_mapping(car, "k"), "k")
    bad = {**doc, "robot": {**doc["robot"], "kinematics": {"model": "diff-drive", "spin": 1}}}
    with pytest.raises(ScenarioError, match="spin"):
        build_scenario(spec_from_mapping(bad, "k"), "k")


def test_the_cli_runs_a_diff_drive_robot_and_refuses_a_bad_field(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["run", "runaway-skip", "--perception", "perfect", "--no-animation", "--quiet"]
    assert (
        main([*args, "--out", str(out), "--kinematics", "diff-drive", "--robot", "omega_max=2"])
        == 0
    )
    ep = json.loads((out / "episode.json").read_text())
    assert ep["robot"]["kinematics"] == {"model": "diff-drive", "omega_max": 2.0}
    assert "heading" in ep["steps"][1] and "twist_command" in ep["steps"][1]
    assert json.loads((out / "summary.json").read_text())["kinematics"] == "diff-drive"
    capsys.readouterr()
    assert main([*args, "--out", str(out), "--robot", "spin=1"]) == 2
    assert "unknown robot field 'spin'" in capsys.readouterr().err
    assert main([*args, "--out", str(out), "--kinematics", "car-like"]) == 2
    assert "min_turning_radius" in capsys.readouterr().err


def test_benchmark_rows_keep_the_robot_apart(tmp_path):
    from safezone.bench.report import aggregate
    from safezone.bench.runner import make_tasks, run_benchmark
    from safezone.bench.store import ResultStore

    plain = make_tasks("runaway", ["shortest-path"], 1, perception="perfect")
    diff = make_tasks("runaway", ["shortest-path"], 1, perception="perfect", robot=DIFF)
    assert plain[0].key != diff[0].key and plain[0].robot == {}
    with pytest.raises(ScenarioError, match="kinematics"):
        make_tasks("runaway", ["shortest-path"], 1, robot={"model": "tank"})
    with ResultStore(tmp_path / "r.sqlite") as store:
        run_benchmark(plain + diff, store)
        rows = store.rows()
    robots = sorted(s["robot"] for s in aggregate(rows))
    assert robots == ["diff-drive (alpha_max=3, omega_max=2)", "holonomic"]


_num = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.integers(-(10**6), 10**6),
    st.just("1.0"),
    st.none(),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    st.one_of(st.floats(-10, 10), _num),
    st.one_of(st.tuples(st.floats(-2, 2), st.floats(-4, 4)), st.tuples(_num, _num), st.none()),
    st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(0.05, 1.0)), max_size=4),
)
def test_careless_poses_and_twists_get_a_named_error_or_an_executable_twist(
    position, heading, twist, discs
):  # type: ignore[no-untyped-def]
    nav = _fuzz_navigator()
    obstacles = [Obstacle((x, y), radius=r, id=i) for i, (x, y, r) in enumerate(discs)]
    try:
        dec = nav.step(position, (0.0, 0.0), obstacles, heading=heading, twist=twist)
    except SafezoneError:
        return
    tw = dec.twist
    assert tw is not None and np.all(np.isfinite(tw))
    v0 = 0.0 if twist is None else float(twist[0])
    w0 = 0.0 if twist is None else float(twist[1])
    assert abs(tw[0] - v0) <= 0.25 + 1e-9 and abs(tw[1] - w0) <= 0.75 + 1e-9
    if 0.0 <= v0 <= 1.0:  # (a robot reported beyond its limits slows toward them)
        assert -1e-9 <= tw[0] <= 1.0 + 1e-9
    if abs(w0) <= 2.0:
        assert abs(tw[1]) <= 2.0 + 1e-9


_NAV: list[Navigator] = []


def _fuzz_navigator() -> Navigator:
    """One diff-drive navigator for the fuzz test, reset each example (building one per
    example would be most of its time)."""
    if not _NAV:
        _NAV.append(Navigator("safezone", a_max=1.0, dt=0.25, kinematics=DIFF, freeze_gc=False))
    nav = _NAV[0]
    nav.reset(goal=(2.0, 0.0), bounds=(-5.0, -5.0, 5.0, 5.0))
    return nav
