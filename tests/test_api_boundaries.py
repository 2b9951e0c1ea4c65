"""The embedding API under careless and hostile input: every bad value is a SafezoneError
naming the field, and every command the robot can execute."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from safezone.api import Navigator, Obstacle, make_observation, static_map
from safezone.control import planner_names
from safezone.errors import SafezoneError
from safezone.types import DecisionMode

BOX = (-5.0, -5.0, 5.0, 5.0)


def _nav(**kw):  # type: ignore[no-untyped-def]
    nav = Navigator(**{"planner": "shortest-path", **kw})
    nav.reset((4.0, 0.0), bounds=BOX)
    return nav


@pytest.mark.parametrize(
    ("obstacle", "field"),
    [
        (Obstacle((1, 1), radius=0.3, history=[]), "history"),
        (Obstacle((1, 1), radius=0.3, history=[1, 2, 3]), "history"),
        (Obstacle((1, 1), radius=0.3, history=[(0, 0), (np.inf, 0)]), "history"),
        (Obstacle((1, 1), radius=0.3, id="a"), "id"),  # type: ignore[arg-type]
        (Obstacle((1, 1), radius=0.3, id=np.nan), "id"),  # type: ignore[arg-type]
        (Obstacle((1, 1), radius=0.3, id=1.5), "id"),  # type: ignore[arg-type]
        (Obstacle((1, 1), radius="abc"), "radius"),  # type: ignore[arg-type]
        (Obstacle((1, 1), radius=1e300), "radius"),
        (Obstacle((1e300, 1), radius=0.3), "position"),
        (Obstacle((1, 1), velocity=(np.nan, 0), radius=0.3), "velocity"),
        (Obstacle((1, 1), polygon="square"), "polygon"),  # type: ignore[arg-type]
        (Obstacle((1, 1), radius=0.3, kind=3), "kind"),  # type: ignore[arg-type]
        (Obstacle((1, 1), radius=0.3, max_speed=-1), "max_speed"),
        (Obstacle("here", radius=0.3), "position"),  # type: ignore[arg-type]
    ],
)
def test_bad_obstacles_are_refused_naming_the_field(obstacle, field):
    with pytest.raises(SafezoneError, match=rf"obstacles\[0\]\.{field}"):
        _nav().step((0, 0), (0, 0), [obstacle])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"dt": np.inf}, "dt"),
        ({"dt": "0.25"}, "dt"),
        ({"v_max": np.inf}, "v_max"),
        ({"v_max": -1}, "v_max"),
        ({"a_max": 0}, "a_max"),
        ({"robot_radius": "big"}, "robot_radius"),
        ({"robot_radius": None}, "robot_radius"),
        ({"history": 1}, "history"),
        ({"goal_tolerance": -1}, "goal_tolerance"),
        ({"door_span": -1}, "door_span"),
        ({"a_max": 1e-296}, "a_max .*would take 4e\\+296 steps"),
        # (found by the property test below: a_max · dt underflowed to 0, ZeroDivisionError)
        ({"a_max": 5.7e-227, "dt": 5.7e-227}, "a_max .*would take inf steps"),
        ({"a_max": 0.003}, "a_max .*at least 0.004 m/s²"),
        ({"door_span": "2 m"}, "door_span"),
        ({"options": {"horizon": 3}}, "unknown option 'horizon'"),
        ({"options": "p=0.9"}, "options"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(kwargs, field):
    with pytest.raises(SafezoneError, match=field):
        _nav(**kwargs)


def test_a_max_none_means_unlimited_as_documented():
    assert Navigator(a_max=None).robot.a_max == np.inf


@pytest.mark.parametrize(
    "bounds", [(-np.inf, -3, 10, 3), (0, 0, 1), (0, 0, "a", 1), (1, 1, 0, 0), "box", 5]
)
def test_bad_bounds_are_refused(bounds):
    with pytest.raises(SafezoneError, match="bounds"):
        Navigator().reset((1, 1), bounds=bounds)


def test_an_unknown_planner_option_names_the_planner_and_the_valid_ones():
    with pytest.raises(SafezoneError, match=r"planner 'safezone': unknown option 'nope'.*horizon"):
        Navigator("safezone", options={"nope": 1})


def test_two_obstacles_sharing_an_id_are_refused():
    obs = [Obstacle((1, 1), radius=0.3, id=7), Obstacle((2, 2), radius=0.3, id=7)]
    with pytest.raises(SafezoneError, match=r"obstacles\[1\]\.id: 7 is also obstacles\[0\]"):
        _nav().step((0, 0), (0, 0), obs)


def test_obstacles_without_ids_never_take_another_ones_id():
    smap = static_map(bounds=BOX)
    obs = make_observation(
        (0, 0),
        (0, 0),
        [Obstacle((1, 1), radius=0.3), Obstacle((2, 2), radius=0.3, id=0)],
        smap,
        0.25,
    )
    assert len({o.id for o in obs.objects}) == 2


def test_histories_of_ids_unseen_for_a_while_are_forgotten():
    nav = _nav(forget_after=1.0)
    for k in range(400):  # a new id every step, as a tracker that loses its tracks
        nav.step((0, 0), (0, 0), [Obstacle((2.0, 2.0 - 0.001 * k), radius=0.2, id=k)])
    assert len(nav._hist) <= 1.0 / 0.25 + 2


def test_a_robot_outside_the_bounds_is_an_error_not_a_silent_stop():
    with pytest.raises(SafezoneError, match=r"position: \[20.0, 0.0\] is outside the map's bounds"):
        _nav().step((20, 0), (0, 0))


def test_open_space_needs_no_box_and_follows_the_robot():
    nav = Navigator("safezone")
    nav.reset((40.0, 0.0))
    d = nav.step((-30.0, 5.0), (0, 0), [Obstacle((-28.0, 5.0), radius=0.3, velocity=(-0.5, 0))])
    assert d.mode != DecisionMode.NO_PATH and np.hypot(*d.velocity) > 0.5
    b = nav._map.bounds
    assert b[0] <= -30 - 10 and b[2] >= 40 + 10


def test_goal_tolerance_ends_the_run():
    nav = _nav(goal_tolerance=0.2)
    d = nav.step((3.85, 0.0), (0.0, 0.0))
    assert d.mode == DecisionMode.AT_GOAL and np.allclose(d.velocity, 0)
    d = _nav(goal_tolerance=0.0).step((3.85, 0.0), (0.0, 0.0))
    assert d.mode != DecisionMode.AT_GOAL


def _first_object_seen(nav: Navigator) -> dict:  # type: ignore[type-arg]
    """``{"obj": ...}``: the first tracked object the navigator's planner was given at its
    last step (None without any), kept as the planner saw it."""
    seen: dict = {}  # type: ignore[type-arg]
    real = nav._planner.plan

    def spy(obs):  # type: ignore[no-untyped-def]
        seen["obj"] = obs.objects[0] if obs.objects else None
        return real(obs)

    nav._planner.plan = spy  # type: ignore[method-assign]
    return seen


def test_a_missed_period_stops_counting_once_it_leaves_the_history():
    # history=4: a person at x = t (1 m/s), a period (t = 0.5) missed; the planner's
    # history is resampled every dt while the gap is among the last four sightings, and
    # is the sightings themselves once it has left them.
    nav = _nav(history=4)
    seen = _first_object_seen(nav)
    wanted = {
        1.25: [0.25, 0.5, 0.75, 1.0, 1.25],  # the gap inside: 0.5 interpolated
        1.5: [0.75, 1.0, 1.25, 1.5],  # four sightings dt apart
        1.75: [1.0, 1.25, 1.5, 1.75],
    }
    for t in (0.0, 0.25, 0.75, 1.0, 1.25, 1.5, 1.75):
        nav.step((0, -3), (0, 0), [Obstacle((t, 2.0), radius=0.3, id=1)], t=t)
        if t in wanted:
            h = seen["obj"].history
            assert np.allclose(h[:, 0], wanted[t]) and np.allclose(h[:, 1], 2.0)


def test_timestamps_keep_velocity_estimates_right_when_a_period_is_missed():
    nav = _nav()
    seen = _first_object_seen(nav)
    # A person walking at 1 m/s along x, seen at t = 0, 0.25 and then (a period missed) 0.75.
    for t in (0.0, 0.25, 0.75):
        nav.step((0, -3), (0, 0), [Obstacle((-2.0 + t, 2.0), radius=0.3, id=1)], t=t)
    assert np.allclose(seen["obj"].velocity, [1.0, 0.0])
    with pytest.raises(SafezoneError, match="t: must increase"):
        nav.step((0, -3), (0, 0), t=0.5)


@pytest.mark.parametrize("planner", planner_names())
def test_every_planner_slows_a_robot_reported_above_v_max_within_a_max(planner):
    nav = Navigator(planner, v_max=1.0, a_max=1.0, dt=0.25)
    nav.reset((4.0, 0.0), bounds=BOX)
    d = nav.step((0, 0), (1.45, 0.0), [Obstacle((3.0, 2.0), radius=0.3)])
    assert np.allclose(d.velocity, [1.2, 0.0]), d.velocity  # 1.45 − a_max·dt, along it


def test_a_command_that_is_not_a_number_is_flagged_and_replaced_by_braking():
    from safezone.types import Decision

    nav = _nav(a_max=2.0)
    nan = Decision(np.array([np.nan, 0.0]), DecisionMode.NORMAL)
    nav._planner.plan = lambda obs: nan  # type: ignore[method-assign]
    d = nav.step((0, 0), (1.0, 0.0))
    assert d.info["invalid_command"] and d.mode == DecisionMode.BRAKE
    assert np.allclose(d.velocity, [0.5, 0.0]) and nav.invalid_commands == 1


# ------------------------------------------------------------------ fuzz


def _assert_executable(nav: Navigator, command: object, velocity: object) -> None:
    """A finite velocity command (m/s) no faster than ``v_max`` or the reported velocity
    (which the API takes as ``[x, y]`` or ``[[x, y]]``)."""
    v = np.asarray(command, dtype=float)
    assert v.shape == (2,) and np.all(np.isfinite(v))
    reported = float(np.linalg.norm(np.asarray(velocity, float).reshape(-1)))
    assert np.hypot(*v) <= max(nav.robot.v_max, reported) + 1e-9


_junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**400), 10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), max_size=5),
    st.lists(st.lists(st.floats(-1e3, 1e3), min_size=0, max_size=3), max_size=4),
    st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
)
_pt = st.one_of(st.tuples(st.floats(-6, 6), st.floats(-6, 6)), _junk)


@st.composite
def _obstacle(draw):  # type: ignore[no-untyped-def]
    kw = {
        "position": draw(_pt),
        "velocity": draw(st.one_of(st.none(), _pt)),
        "radius": draw(st.one_of(st.floats(0.05, 1.0), _junk)),
        "history": draw(st.one_of(st.none(), _junk)),
        "id": draw(st.one_of(st.none(), st.integers(0, 5), _junk)),
        "kind": draw(st.one_of(st.sampled_from(["person", "static", "deterministic"]), _junk)),
        "max_speed": draw(st.one_of(st.none(), st.floats(0, 3), _junk)),
    }
    if draw(st.booleans()):
        kw["polygon"], kw["radius"] = draw(_junk), None
    return Obstacle(**kw)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    planner=st.sampled_from(["safezone", "paper", "orca", "dwa", "shortest-path"]),
    setup=st.fixed_dictionaries(
        {},
        optional={
            "v_max": st.one_of(st.floats(0.1, 3), _junk),
            "a_max": st.one_of(st.floats(0.5, 5), _junk),
            "dt": st.one_of(st.floats(0.05, 1), _junk),
            "robot_radius": st.one_of(st.floats(0.1, 0.5), _junk),
        },
    ),
    goal=_pt,
    bounds=st.one_of(st.none(), st.just(BOX), _junk),
    steps=st.lists(
        st.tuples(_pt, _pt, st.lists(_obstacle(), max_size=3), st.one_of(st.none(), _junk)),
        min_size=1,
        max_size=4,
    ),
)
# Found by this test: an a_max so small that braking would take 1e296 steps reached the
# compiled braking loop as a huge integer (now refused by name at construction).
@example(planner="safezone", setup={"a_max": 1e-296}, goal=(0.0, 0.0), bounds=None, steps=[])
def test_random_calls_raise_nothing_but_safezone_errors_and_commands_are_executable(
    planner, setup, goal, bounds, steps
):
    try:
        nav = Navigator(planner, **setup)
        nav.reset(goal, bounds=bounds)
    except SafezoneError:
        return
    for position, velocity, obstacles, t in steps:
        try:
            d = nav.step(position, velocity, obstacles, t=t)
        except SafezoneError:
            continue
        _assert_executable(nav, d.velocity, velocity)


def _mostly(good: st.SearchStrategy) -> st.SearchStrategy:  # type: ignore[type-arg]
    """``good`` four times in five, else junk: every field junk as often would leave few
    calls with all fields good enough to plan."""
    return st.integers(0, 4).flatmap(lambda k: _junk if k == 0 else good)


_ANGLES = np.linspace(-np.pi, np.pi, 36, endpoint=False)
_good_ranges = st.lists(st.floats(0.05, 12.0), min_size=36, max_size=36)
# A scan, now and then with one bad range among the good ones.
_scan_ranges = st.one_of(
    _good_ranges,
    st.tuples(_good_ranges, st.integers(0, 35), _junk).map(
        lambda x: [*x[0][: x[1]], x[2], *x[0][x[1] + 1 :]]
    ),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    planner=st.sampled_from(["safezone", "paper", "dwa"]),
    kinematics=st.one_of(
        st.none(),
        st.just({"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0}),
        st.fixed_dictionaries({"model": st.just("diff-drive"), "omega_max": _junk}),
        st.just({"model": "car-like", "wheelbase": 0.5, "min_turning_radius": 1.0}),
    ),
    door_span=_mostly(st.sampled_from([0.0, 2.0])),
    steps=st.lists(
        st.tuples(
            _mostly(st.tuples(st.floats(-4, 4), st.floats(-4, 4))),
            _mostly(st.tuples(st.floats(-1, 1), st.floats(-1, 1))),
            _mostly(st.just(_ANGLES.tolist())),
            _mostly(_scan_ranges),
            _mostly(st.just(10.0)),
            _mostly(st.floats(-4, 4)),
            st.one_of(st.none(), _mostly(st.tuples(st.floats(-1, 1), st.floats(-2, 2)))),
        ),
        min_size=1,
        max_size=3,
    ),
)
# Found by this test in CI: a velocity given as [[vx, vy]] (the API takes it) broke the
# test's own bound, not the navigator.
@example(
    planner="safezone",
    kinematics=None,
    door_span=0.0,
    steps=[((0.0, 0.0), [[0.1, 0.2]], _ANGLES.tolist(), [5.0] * 36, 10.0, 0.0, None)],
)
def test_random_scans_and_poses_raise_nothing_but_safezone_errors(
    planner, kinematics, door_span, steps
):
    """``step_scan`` with careless scans, and a robot with a heading given careless poses and
    twists: refused by name or answered with an executable command, never anything else."""
    try:
        nav = Navigator(planner, kinematics=kinematics, door_span=door_span)
        nav.reset((4.0, 0.0), bounds=BOX)
    except SafezoneError:
        return
    for position, velocity, angles, ranges, max_range, heading, twist in steps:
        try:
            d = nav.step_scan(
                position, velocity, angles, ranges, max_range, heading=heading, twist=twist
            )
        except SafezoneError:
            continue
        event("planned")
        _assert_executable(nav, d.velocity, velocity)
        if d.twist is not None:
            assert np.all(np.isfinite(np.asarray(d.twist, dtype=float)))
