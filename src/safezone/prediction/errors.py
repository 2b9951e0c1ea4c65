"""Error models of MODEL.md §2 and the bounds a confidence level gives them.

Speed error ``Δv ~ N(0, σ_v²)`` truncated to ``[−v, ∞)``; heading error ``Δθ ~ N(0, σ_d²)``
truncated to ``[−π, π)``; uniform heading after a stop. The paper's normalisers are fixed:
a normal truncated to ``[a, b]`` is normalised by ``Φ(b/σ) − Φ(a/σ)``.

The densities are scipy's ``truncnorm``. The quantiles use the same closed form
``Φ⁻¹(Φ(a) + u(Φ(b) − Φ(a)))`` through ``scipy.special`` so that they vectorise over many
objects at once; a test checks them against ``truncnorm.ppf``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtr, ndtri
from scipy.stats import truncnorm

FloatArray = NDArray[np.float64]

#: Smallest σ used in bounds (a σ of 0 means an exact value).
_SIGMA_EPS = 1e-12


def speed_error_pdf(x: ArrayLike, v: float, sigma_v: float) -> FloatArray:
    """Density of the speed error Δv at ``x`` (m/s) for expected speed ``v`` (m/s)."""
    return truncnorm.pdf(x, -v / sigma_v, np.inf, scale=sigma_v)


def heading_error_pdf(x: ArrayLike, sigma_d: float, stopped: bool = False) -> FloatArray:
    """Density of the heading error Δθ at ``x`` (rad); uniform ``1/2π`` after a stop."""
    x = np.asarray(x, dtype=float)
    if stopped:
        return np.where((x >= -np.pi) & (x < np.pi), 1.0 / (2 * np.pi), 0.0)
    return truncnorm.pdf(x, -np.pi / sigma_d, np.pi / sigma_d, scale=sigma_d)


def _truncated_quantile(u: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Quantile of a standard normal truncated to [a, b] (standardised bounds)."""
    fa, fb = ndtr(a), ndtr(b)
    return ndtri(fa + u * (fb - fa))


def sample_truncated_normal(
    rng: np.random.Generator, sigma: float, low: float, high: float, size: int | None = None
) -> FloatArray:
    """Samples of N(0, σ²) truncated to ``[low, high]`` by inverse transform (the same law
    as ``truncnorm(low/σ, high/σ, scale=σ)``, about 50 times faster per call)."""
    u = rng.random(size)
    return (
        _truncated_quantile(np.asarray(u), np.asarray(low / sigma), np.asarray(high / sigma))
        * sigma
    )


def heading_bound(sigma_d: ArrayLike, p: float, stopped: ArrayLike = False) -> FloatArray:
    """``Δθ_p`` with ``P(|Δθ| <= Δθ_p) = p``, rad (π for a stopped object).

    Parameters
    ----------
    sigma_d
        Heading error standard deviation(s), rad.
    p
        Confidence level in (0, 1].
    stopped
        Whether each object did not move in the previous step (uniform heading).
    """
    s = np.maximum(np.asarray(sigma_d, dtype=float), _SIGMA_EPS)
    b = np.pi / s
    q = _truncated_quantile(np.full_like(s, (1 + p) / 2), -b, b) * s
    q = np.where(np.asarray(sigma_d) <= 0, 0.0, q)
    q = np.where(p >= 1, np.pi, q)
    return np.where(np.asarray(stopped, dtype=bool), np.pi, np.clip(q, 0.0, np.pi))


def _speed_quantile(v: ArrayLike, sigma_v: ArrayLike, u: float) -> FloatArray:
    """``v + q_v(u)``: the speed at quantile ``u`` of the truncated speed error, m/s."""
    v = np.maximum(np.asarray(v, dtype=float), 0.0)
    s = np.maximum(np.asarray(sigma_v, dtype=float), _SIGMA_EPS)
    q = _truncated_quantile(np.full_like(s * v, u), -v / s, np.full_like(v * s, np.inf)) * s
    return v + np.where(np.asarray(sigma_v) <= 0, 0.0, q)


def speed_bound(v: ArrayLike, sigma_v: ArrayLike, p: float) -> FloatArray:
    """``v_hi = v + q_v((1 + p)/2)``: the upper speed bound at confidence ``p``, m/s.

    Parameters
    ----------
    v
        Expected speed(s), m/s (>= 0).
    sigma_v
        Speed error standard deviation(s), m/s.
    p
        Confidence level in (0, 1).
    """
    return _speed_quantile(v, sigma_v, (1 + p) / 2)


def speed_lower_bound(v: ArrayLike, sigma_v: ArrayLike, p: float) -> FloatArray:
    """``v_lo = v + q_v((1 − p)/2)``: the lower speed bound at confidence ``p``, m/s (>= 0;
    with :func:`speed_bound`, the speed lies in ``[v_lo, v_hi]`` with probability ``p``).
    The parameters are :func:`speed_bound`'s: ``v`` and ``sigma_v`` in m/s, ``p`` in (0, 1).
    """
    return np.maximum(_speed_quantile(v, sigma_v, (1 - p) / 2), 0.0)
