import numpy as np
import pytest
from scipy import integrate, stats

from safezone.prediction.errors import (
    heading_bound,
    heading_error_pdf,
    speed_bound,
    speed_error_pdf,
    speed_lower_bound,
)


@pytest.mark.parametrize(("v", "sigma"), [(0.0, 0.3), (0.2, 0.5), (1.0, 0.1), (1.5, 2.0)])
def test_speed_error_pdf_integrates_to_one(v, sigma):
    total, _ = integrate.quad(lambda x: speed_error_pdf(x, v, sigma), -v, np.inf)
    assert total == pytest.approx(1.0, abs=1e-8)
    assert speed_error_pdf(-v - 1e-6, v, sigma) == 0.0


@pytest.mark.parametrize("sigma", [0.05, 0.5, 1.0, 3.0, 10.0])
def test_heading_error_pdf_integrates_to_one(sigma):
    total, _ = integrate.quad(lambda x: heading_error_pdf(x, sigma), -np.pi, np.pi, points=[0.0])
    assert total == pytest.approx(1.0, abs=1e-8)
    stopped, _ = integrate.quad(lambda x: heading_error_pdf(x, sigma, stopped=True), -np.pi, np.pi)
    assert stopped == pytest.approx(1.0, abs=1e-12)


def test_the_papers_normaliser_would_not_integrate_to_one():
    """The paper's erf(π/σ) normaliser (instead of erf(π/(σ√2))) is off: a check that the
    fixed one is what we use."""
    from scipy.special import erf

    sigma = 3.0

    def paper(x: float) -> float:
        density = np.sqrt(2) / (np.sqrt(np.pi) * sigma) * np.exp(-(x**2) / (2 * sigma**2))
        return density / (erf(np.pi / sigma) - erf(-np.pi / sigma))

    total, _ = integrate.quad(paper, -np.pi, np.pi)
    assert abs(total - 1.0) > 0.01


@pytest.mark.parametrize("p", [0.5, 0.9, 0.95, 0.99])
def test_bounds_match_scipy_truncnorm(p):
    for s in (0.05, 0.3, 1.0, 4.0):
        ref = stats.truncnorm(-np.pi / s, np.pi / s, scale=s)
        dth = float(heading_bound(s, p))
        assert dth == pytest.approx(ref.ppf((1 + p) / 2), rel=1e-9)
        assert ref.cdf(dth) - ref.cdf(-dth) == pytest.approx(p, rel=1e-9)
    for v, s in ((0.0, 0.2), (0.8, 0.1), (1.2, 0.6)):
        ref = stats.truncnorm(-v / s, np.inf, scale=s)
        assert float(speed_bound(v, s, p)) == pytest.approx(v + ref.ppf((1 + p) / 2), rel=1e-9)
        lo = float(speed_lower_bound(v, s, p))
        assert lo == pytest.approx(max(v + ref.ppf((1 - p) / 2), 0.0), rel=1e-9, abs=1e-12)
        # The speed lies between the two bounds with probability p.
        hi = float(speed_bound(v, s, p))
        assert ref.cdf(hi - v) - ref.cdf(lo - v) == pytest.approx(p, rel=1e-9)


def test_stopped_heading_bound_is_pi_and_exact_speed_has_no_margin():
    assert float(heading_bound(0.1, 0.9, stopped=True)) == pytest.approx(np.pi)
    assert float(speed_bound(1.3, 0.0, 0.95)) == 1.3
    assert float(heading_bound(0.0, 0.95)) == 0.0
