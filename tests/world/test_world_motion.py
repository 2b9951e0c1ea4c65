import numpy as np
import pytest
from scipy import stats

from safezone.world.motion import ConstantVelocity, Door, MotionState, RandomMover, Waypoints


def never(_p):
    return False


def test_random_mover_errors_follow_configured_truncated_normals():
    """Goodness of fit (Kolmogorov-Smirnov) of the simulated heading and speed errors."""
    m = RandomMover(speed=0.5, heading=0.0, sigma_v=0.4, sigma_d=1.5)
    rng = np.random.default_rng(7)
    dt = 0.25
    s = m.initial(np.zeros(2))
    dth, dv = [], []
    for k in range(4000):
        new = m.advance(s, k * dt, dt, rng, never)
        dth.append((new.heading - s.heading + np.pi) % (2 * np.pi) - np.pi)
        dv.append(new.speed - m.speed)
        s = new
    sig_d, sig_v = m.sigma_d, m.sigma_v
    heading_law = stats.truncnorm(-np.pi / sig_d, np.pi / sig_d, scale=sig_d)
    speed_law = stats.truncnorm(-m.speed / sig_v, np.inf, scale=sig_v)
    assert stats.kstest(dth, heading_law.cdf).pvalue > 0.01
    assert stats.kstest(dv, speed_law.cdf).pvalue > 0.01
    # The truncation is real: no speed below zero, a sizeable mass cut off at -v.
    assert min(dv) >= -m.speed
    # And the law is not a plain normal: the KS test tells them apart.
    assert stats.kstest(dv, stats.norm(scale=sig_v).cdf).pvalue < 1e-6


def test_heading_is_uniform_after_a_stop():
    m = RandomMover(speed=1.0, heading=0.0, sigma_v=0.0, sigma_d=0.01)
    rng = np.random.default_rng(3)
    headings = []
    for _ in range(2000):
        stopped = MotionState(position=np.zeros(2), heading=0.0, speed=0.0)
        headings.append(m.advance(stopped, 0.0, 0.25, rng, never).heading)
    assert stats.kstest(np.array(headings) / (2 * np.pi), "uniform").pvalue > 0.01


def test_blocked_mover_stops_in_place():
    m = RandomMover(speed=1.0, sigma_v=0.0, sigma_d=0.0)
    s = m.initial(np.array([1.0, 2.0]))
    new = m.advance(s, 0.0, 0.25, np.random.default_rng(0), lambda p: True)
    assert np.array_equal(new.position, s.position) and new.speed == 0.0


def test_constant_velocity_is_exact():
    m = ConstantVelocity(velocity=(1.0, -2.0))
    s = m.initial(np.array([0.0, 0.0]))
    for k in range(10):
        s = m.advance(s, k * 0.1, 0.1, None, never)
    assert np.allclose(s.position, [1.0, -2.0])
    assert s.speed == pytest.approx(np.sqrt(5))


def test_waypoint_loop_and_back_and_forth():
    pts = ((0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0))
    loop = Waypoints(points=pts, speed=1.0)
    s = loop.initial(np.zeros(2))
    positions = []
    for k in range(16):  # 8 m around the square
        s = loop.advance(s, k * 0.5, 0.5, None, never)
        positions.append(s.position)
    assert np.allclose(positions[3], [2.0, 0.0]) and np.allclose(positions[7], [2.0, 2.0])
    assert np.allclose(positions[-1], [0.0, 0.0], atol=1e-9)  # back to the start
    bf = Waypoints(points=pts, speed=1.0, back_and_forth=True)
    s = bf.initial(np.zeros(2))
    for k in range(24):  # 6 m out, 6 m back
        s = bf.advance(s, k * 0.5, 0.5, None, never)
    assert np.allclose(s.position, [0.0, 0.0])


def test_door_schedule():
    d = Door(open_offset=(0.0, 2.0), closed_time=4, open_time=3, speed=1.0)
    assert d.period == pytest.approx(4 + 3 + 2 * 2)
    assert d.openness(1.0) == 0.0
    assert d.openness(5.0) == pytest.approx(0.5)
    assert d.openness(7.0) == 1.0
    assert d.openness(10.0) == pytest.approx(0.5)
    assert d.openness(11.5) == 0.0
    s = d.initial(np.array([0.0, 0.0]))
    for k in range(7):
        s = d.advance(s, float(k), 1.0, None, never)
    assert np.allclose(s.position, [0.0, 2.0])
