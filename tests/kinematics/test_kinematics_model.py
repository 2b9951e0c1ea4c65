"""Kinematic models: exact arcs, limits, tracking, and their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from safezone.errors import SafezoneError
from safezone.kinematics import (
    HOLONOMIC,
    Kinematics,
    braking_twists,
    integrate,
    kinematics_from,
    limit_twists,
    track,
)
from safezone.kinematics.arcs import body_at, sweep_margin

DIFF = Kinematics("diff-drive", omega_max=2.0, alpha_max=3.0)
CAR = Kinematics.car_like(wheelbase=0.5, min_turning_radius=1.0)
finite = st.floats(-3, 3, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(finite, finite, st.floats(-4, 4), st.floats(-2, 2), st.floats(-6, 6), st.floats(0, 2))
def test_the_closed_form_arc_matches_a_fine_numerical_integration(x, y, th, v, w, t):
    exact = integrate(np.array([x, y, th]), np.array([v, w]), t)
    sol = solve_ivp(
        lambda _, s: [v * math.cos(s[2]), v * math.sin(s[2]), w],
        (0.0, t),
        [x, y, th],
        rtol=1e-11,
        atol=1e-12,
    )
    assert np.allclose(exact, sol.y[:, -1], atol=1e-8)


def test_integration_is_vectorised_over_poses_twists_and_times():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    twists = np.array([[1.0, 0.0], [0.5, 2.0]])
    one = integrate(poses, twists, 0.5)
    assert one.shape == (2, 3)
    assert np.allclose(one[0], [0.5, 0.0, 0.0])  # ω = 0: a straight segment, no NaN
    times = integrate(poses[:, None, :], twists[:, None, :], np.array([0.0, 0.5]))
    assert times.shape == (2, 2, 3) and np.allclose(times[:, 1], one)


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-3, 3), st.floats(0.05, 0.5), st.integers(0, 2**31 - 1))
def test_the_sweep_margin_bounds_every_body_point_off_its_chord(v, w, h, seed):
    """Each vertex of the body, under a constant twist, stays within the margin of the
    linear interpolation of its two end positions, at every time of the interval."""
    rng = np.random.default_rng(seed)
    shape = rng.uniform(-0.5, 0.5, (5, 2))
    pose = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-3, 3)])
    tw = np.array([v, w])
    lam = np.linspace(0, 1, 101)
    poses = integrate(pose[None], tw[None], lam * h)
    pts = body_at(shape, poses)  # (101, 5, 2)
    chord = pts[0] + lam[:, None, None] * (pts[-1] - pts[0])
    off = np.linalg.norm(pts - chord, axis=2).max()
    assert off <= float(sweep_margin(shape, tw, h)) + 1e-12


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from([DIFF, CAR, Kinematics("diff-drive", v_min=-0.5)]),
    st.tuples(st.floats(-5, 5), st.floats(-9, 9)),
    st.tuples(st.floats(-1.2, 1.2), st.floats(-3, 3)),
    st.sampled_from([1.0, 2.0, math.inf]),
    st.sampled_from([0.1, 0.25]),
)
def test_limited_twists_keep_every_limit(kin, desired, current, a_max, dt):
    cur = np.array(current)
    out = limit_twists(kin, np.array([desired]), cur[None], 1.0, a_max, dt)[0]
    v, w = out
    v_lo = kin.lowest_speed(1.0)
    inside_v = v_lo - 1e-12 <= cur[0] <= 1.0 + 1e-12
    if inside_v or not math.isfinite(a_max):
        assert v_lo - 1e-12 <= v <= 1.0 + 1e-12
    if math.isfinite(a_max):
        assert abs(v - cur[0]) <= a_max * dt + 1e-12
    if kin.model == "car-like":
        assert abs(w) <= abs(v) / kin.min_turning_radius + 1e-12
    else:
        if abs(cur[1]) <= kin.omega_max or not math.isfinite(kin.alpha_max):
            assert abs(w) <= kin.omega_max + 1e-12
        if math.isfinite(kin.alpha_max):
            assert abs(w - cur[1]) <= kin.alpha_max * dt + 1e-12


def test_a_twist_already_past_its_limit_slows_as_fast_as_allowed():
    out = limit_twists(DIFF, np.array([[2.0, 0.0]]), np.array([[1.5, 2.9]]), 1.0, 1.0, 0.25)
    assert np.allclose(out, [[1.25, 2.9 - 0.75]])


def test_braking_ends_at_rest_within_the_limits():
    plans = braking_twists(DIFF, np.array([[1.0, 2.0], [0.0, -2.0]]), 1.0, 1.0, 0.25)
    assert np.allclose(plans[:, -1], 0.0)
    assert (np.abs(np.diff(plans[:, :, 0], axis=1)) <= 0.25 + 1e-12).all()
    assert (np.abs(np.diff(plans[:, :, 1], axis=1)) <= 0.75 + 1e-12).all()
    assert braking_twists(
        Kinematics("diff-drive"), np.array([[1.0, 1.0]]), 1.0, math.inf, 0.25
    ).shape == (1, 1, 2)


def test_tracking_turns_on_the_spot_first_and_a_car_keeps_moving():
    behind = np.array([[-1.0, 0.0]])
    tw = track(DIFF, behind, 0.0, np.zeros((1, 2)), 1.0, 1.0, 0.25)[0]
    assert tw[0] == 0.0 and tw[1] != 0.0
    ahead = track(DIFF, np.array([[1.0, 0.0]]), 0.0, np.array([[1.0, 0.0]]), 1.0, 1.0, 0.25)[0]
    assert np.allclose(ahead, [1.0, 0.0])
    car = Kinematics.car_like(wheelbase=0.5, min_turning_radius=1.0, v_min=0.0)
    tw = track(car, np.array([[0.0, 1.0]]), 0.0, np.array([[0.5, 0.0]]), 1.0, 1.0, 0.25)[0]
    assert tw[0] > 0 and 0 < tw[1] <= tw[0] / 1.0 + 1e-12
    back = track(CAR, behind, 0.0, np.zeros((1, 2)), 1.0, 1.0, 0.25)[0]
    assert back[0] < 0  # a car that may reverse backs up toward a point behind it


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("bicycle", "kinematics.model: unknown 'bicycle'"),
        ("car-like", "needs min_turning_radius"),
        ({"model": "diff-drive", "omega_max": -1}, "kinematics.omega_max: must be > 0"),
        ({"model": "diff-drive", "omega_max": "fast"}, "kinematics.omega_max: must be a number"),
        ({"model": "diff-drive", "v_min": 0.5}, "kinematics.v_min: must be <= 0"),
        ({"model": "car-like", "alpha_max": 1.0, "min_turning_radius": 1}, "alpha_max: only"),
        ({"model": "car-like", "wheelbase": 0.5, "max_steering": 2.0}, "max_steering"),
        ({"model": "diff-drive", "wheel": 1}, "unknown field 'wheel'"),
        (3, "a model name or a mapping"),
    ],
)
def test_bad_kinematics_name_the_field(value, message):
    with pytest.raises(SafezoneError, match=message):
        kinematics_from(value)


def test_kinematics_from_names_mappings_and_a_cars_steering():
    assert (
        kinematics_from(None) is HOLONOMIC and kinematics_from("diff-drive").model == "diff-drive"
    )
    car = kinematics_from({"model": "car-like", "wheelbase": 0.5, "max_steering": math.atan(0.5)})
    assert car.min_turning_radius == pytest.approx(1.0)
    assert car.lowest_speed(1.0) == -1.0 and DIFF.lowest_speed(1.0) == 0.0
    assert DIFF.to_dict() == {"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0}
