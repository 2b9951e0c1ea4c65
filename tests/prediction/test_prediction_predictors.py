import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.prediction.predictors import (
    KalmanPredictor,
    WindowPredictor,
    circular_mean,
    make_predictor,
    predictor_names,
)


def test_circular_mean_across_zero():
    m = circular_mean(np.radians([359.0, 1.0]))
    assert min(m, 2 * np.pi - m) < 1e-12
    assert circular_mean(np.radians([90.0, 180.0])) == pytest.approx(np.radians(135.0))


def _line(heading, speed, n=10, dt=0.25):
    step = speed * dt * np.array([np.cos(heading), np.sin(heading)])
    return np.arange(n)[:, None] * step


@pytest.mark.parametrize("name", predictor_names())
def test_each_predictor_follows_a_straight_line_across_zero_heading(name):
    # Heading wiggles around 0 rad (±3°): the arithmetic mean would say ~180°.
    dt = 0.25
    h = [np.zeros(2)]
    for i in range(10):
        a = np.radians(3.0 if i % 2 else -3.0)
        h.append(h[-1] + dt * np.array([np.cos(a), np.sin(a)]))
    f = make_predictor(name).forecast(np.array(h), dt, 3, np.random.default_rng(0))
    assert np.all(np.abs(((f.heading + np.pi) % (2 * np.pi)) - np.pi) < np.radians(5))
    assert np.allclose(f.speed, 1.0, atol=0.05)


def test_naive_ar_weights_favour_the_latest():
    # Speeds 1 then a jump to 2: naive AR moves further toward 2 than the moving average.
    dt = 0.25
    pos = np.concatenate([_line(0.0, 1.0, 6), _line(0.0, 2.0, 4)[1:] + _line(0.0, 1.0, 6)[-1]])
    ma = WindowPredictor("moving-average", window=4).forecast(pos, dt, 1)
    ar = WindowPredictor("naive-ar", window=4).forecast(pos, dt, 1)
    assert ar.speed[0] > ma.speed[0]


def test_general_ar_weights_are_ordered_and_seeded():
    rng = np.random.default_rng(5)
    pos = _line(1.0, 0.7, 8)
    a = WindowPredictor("general-ar", window=4).forecast(pos, 0.25, 4, np.random.default_rng(5))
    b = WindowPredictor("general-ar", window=4).forecast(pos, 0.25, 4, rng)
    assert np.array_equal(a.speed, b.speed)
    assert np.allclose(a.speed, 0.7)


def test_sigma_is_estimated_from_residuals_with_floors():
    rng = np.random.default_rng(0)
    dt = 0.25
    calm = _line(0.5, 1.0, 12)
    erratic = np.cumsum(rng.normal(0, 0.3, (12, 2)), axis=0)
    f_calm = WindowPredictor().forecast(calm, dt, 1)
    f_err = WindowPredictor().forecast(erratic, dt, 1)
    assert f_calm.sigma_v == pytest.approx(0.05) and f_calm.sigma_d == pytest.approx(0.05)
    assert f_err.sigma_v > 0.3 and f_err.sigma_d > 0.3


def test_kalman_velocity_estimate():
    pos = _line(2.0, 1.5, 12) + np.random.default_rng(1).normal(0, 0.005, (12, 2))
    x, _ = KalmanPredictor().filter(pos, 0.25)
    assert np.hypot(x[2], x[3]) == pytest.approx(1.5, rel=0.05)


def test_prediction_is_recomputed_from_observations():
    # After a turn is observed, the next forecast follows the observation, not the old one.
    pos = np.vstack([_line(0.0, 1.0, 6), _line(0.0, 1.0, 6)[-1] + _line(np.pi / 2, 1.0, 6)[1:]])
    f = WindowPredictor("naive-ar", window=2).forecast(pos, 0.25, 1)
    assert abs(f.heading[0] - np.pi / 2) < 0.2


def test_unknown_predictor_lists_valid_names():
    with pytest.raises(KeyError, match="kalman"):
        make_predictor("oracle")


def test_window_one_spreads_come_from_the_residuals():
    """With a history longer than two points the last-observation forecast takes its
    spreads from the one-step residuals (a hard floor below them), the heading's only
    between moving steps: a mover that turns 0.5 rad every step has σ_d 0.5."""
    p = WindowPredictor(window=1, sigma_v_min=0.02, sigma_d_min=0.1)
    a = np.arange(5) * 0.5
    zigzag = np.cumsum(np.column_stack([np.cos(a), np.sin(a)]) * 0.25, axis=0)
    f = p.forecast(np.vstack([[0.0, 0.0], zigzag]), 0.25, 3)
    assert f.sigma_d == pytest.approx(0.5)
    assert f.sigma_v == pytest.approx(0.02)  # constant speed: the floor
    straight = np.column_stack([np.arange(6) * 0.25, np.zeros(6)])
    g = p.forecast(straight, 0.25, 3)
    assert (g.sigma_v, g.sigma_d) == (0.02, 0.1)
    # A stop inside the history: no heading residual across it (the floor).
    paused = np.array([[0.0, 0.0], [0.25, 0.0], [0.25, 0.0], [0.25, 0.25]])
    assert p.forecast(paused, 0.25, 3).sigma_d == 0.1


def test_spread_hard_floor_and_prior():
    from safezone.prediction.predictors import spread

    steady = [0.01] * 6
    assert spread(steady, 0.2) == 0.2  # the floor as a hard minimum
    shrunk = spread(steady, 0.2, prior_weight=2)
    assert shrunk == pytest.approx(np.sqrt((6 * 0.01**2 + 2 * 0.04) / 8))
    assert 0.01 < shrunk < 0.2
    assert spread([], 0.2, prior_weight=2) == pytest.approx(0.2)  # no history: the prior
    noisy = [0.5, -0.5] * 3
    assert spread(noisy, 0.2, prior_weight=2) > 0.4  # a noisy mover keeps its own spread


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.integers(2, 6).flatmap(
            lambda n: st.lists(st.floats(-20, 20), min_size=2 * n, max_size=2 * n)
        ),
        min_size=0,
        max_size=12,
    ),
    st.sampled_from([0.0, 2.0]),
    st.sampled_from([1, 3]),
    st.floats(0.0, 0.02),
)
def test_forecast_many_is_forecast_of_each(coords, prior_weight, window, jitter):
    """The batched forecast gives exactly each history's own forecast (window 1 is
    vectorised per history length, other windows fall back to the loop); histories of
    2 to 6 points, standing and slow objects and a stop within a history included."""
    hs = [np.array(c, dtype=float).reshape(-1, 2) for c in coords]
    hs += [np.zeros((2, 2)), np.array([[1.0, 1.0], [1.0 + jitter, 1.0]])]
    hs += [np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.0], [0.4, 0.1]])]
    p = WindowPredictor(
        window=window, prior_weight=prior_weight, sigma_v_min=0.07, sigma_d_min=0.11
    )
    batch = p.forecast_many(hs, 0.25, 5)
    for h, b in zip(hs, batch, strict=True):
        a = p.forecast(h, 0.25, 5)
        assert np.array_equal(a.speed, b.speed) and np.array_equal(a.heading, b.heading)
        assert (a.sigma_v, a.sigma_d, a.stopped) == (b.sigma_v, b.sigma_d, b.stopped)
