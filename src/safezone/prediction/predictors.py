"""Motion prediction from a track's history (MODEL.md §6).

A predictor turns the last observed (speed, heading) pairs of one object into predicted
(speed, heading) for the next ``k`` steps, and the per-object error spreads ``σ_v``, ``σ_d``
estimated from its own one-step prediction residuals (with floors). Headings are averaged
on the circle (the paper's arithmetic mean fails across 0/2π). Predictions are recomputed
from scratch at every step from the observed history, so an observation always replaces a
prediction (the paper's state update).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from safezone.errors import UnknownNameError

FloatArray = NDArray[np.float64]

#: Floors of the estimated error spreads (m/s, rad): a perfectly regular history still
#: leaves some room for error.
SIGMA_V_FLOOR = 0.05
SIGMA_D_FLOOR = 0.05
#: Below this speed (m/s) an object is taken as standing still (uniform next heading).
STOPPED_SPEED = 1e-3


def circular_mean(angles: ArrayLike, weights: ArrayLike | None = None) -> float:
    """Weighted mean direction of angles (rad), in [0, 2π).

    >>> round(np.degrees(circular_mean(np.radians([359.0, 1.0]))), 9) % 360
    0.0
    """
    a = np.asarray(angles, dtype=float)
    w = np.ones_like(a) if weights is None else np.asarray(weights, dtype=float)
    m = float(np.arctan2((w * np.sin(a)).sum(), (w * np.cos(a)).sum()) % (2 * np.pi))
    return 0.0 if m >= 2 * np.pi - 1e-12 else m


def wrap(angle: ArrayLike) -> FloatArray:
    """Angle(s) wrapped to [−π, π)."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def velocities_from_positions(history: ArrayLike, dt: float) -> tuple[FloatArray, FloatArray]:
    """Observed (speed m/s, heading rad) of each step of a position history ``(n, 2)``."""
    h = np.asarray(history, dtype=float)
    d = np.diff(h, axis=0)
    speed = np.hypot(d[:, 0], d[:, 1]) / dt
    heading = np.arctan2(d[:, 1], d[:, 0]) % (2 * np.pi)
    return speed, heading


@dataclass(frozen=True)
class Forecast:
    """Predicted motion of one object.

    Attributes
    ----------
    speed, heading
        Expected speed (m/s) and heading (rad) of each of the next ``k`` steps.
    sigma_v, sigma_d
        Estimated error spreads, m/s and rad.
    stopped
        Whether the object did not move in the last observed step.
    """

    speed: FloatArray
    heading: FloatArray
    sigma_v: float
    sigma_d: float
    stopped: bool

    def positions(self, start: ArrayLike, dt: float) -> FloatArray:
        """Predicted positions ``(k, 2)`` after each step from ``start`` (m)."""
        start = np.asarray(start, dtype=float).reshape(1, 2)
        return forecast_paths(start, self.speed[None], self.heading[None], dt)[0]


def forecast_paths(
    starts: FloatArray, speeds: FloatArray, headings: FloatArray, dt: float
) -> FloatArray:
    """Predicted positions ``(n, k, 2)`` (m) of ``n`` objects from ``starts`` ``(n, 2)``
    (m) at the speeds ``(n, k)`` (m/s) and headings ``(n, k)`` (rad) of each of ``k``
    steps ``dt`` (s): :meth:`Forecast.positions` of many at once."""
    unit = np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    return starts[:, None, :] + np.cumsum(speeds[..., None] * unit * dt, axis=1)


WeightFn = Callable[[int, np.random.Generator | None], tuple[FloatArray, FloatArray]]


def spread(residuals: ArrayLike, floor: float, prior_weight: float = 0.0) -> float:
    """A per-object error spread (σ_v in m/s or σ_d in rad) from one-step residuals.

    ``prior_weight = 0``: the residuals' RMS, never below ``floor`` (the floor as a hard
    minimum). ``prior_weight = n0 > 0``: the floor is a prior worth ``n0`` residuals,
    ``σ² = (Σ r² + n0·floor²) / (n + n0)``: a short or missing history gives the prior, a
    long steady one (a person walking straight) earns a narrower spread, and a noisy one
    (the paper's random mover) keeps its own.
    """
    r = np.asarray(residuals, dtype=float).reshape(1, -1)
    return float(row_spreads(r, np.ones(r.shape, dtype=bool), floor, prior_weight)[0])


def row_spreads(
    residuals: FloatArray, valid: NDArray[np.bool_], floor: float, prior_weight: float = 0.0
) -> FloatArray:
    """:func:`spread` of each row of ``residuals`` ``(n, m)``, counting only the entries
    where ``valid`` is True (one computation for one object or many)."""
    r2 = np.where(valid, residuals, 0.0) ** 2
    total, count = r2.sum(axis=1), valid.sum(axis=1)
    if prior_weight <= 0:
        rms = np.sqrt(total / np.maximum(count, 1))
        return np.where(count > 0, np.maximum(floor, rms), floor)
    return np.sqrt((total + prior_weight * floor**2) / (count + prior_weight))


def _ma_weights(h: int, rng: np.random.Generator | None) -> tuple[FloatArray, FloatArray]:
    w = np.full(h, 1.0 / h)
    return w, w


def _naive_ar_weights(h: int, rng: np.random.Generator | None) -> tuple[FloatArray, FloatArray]:
    # (1, 1/2, ..., 1/2^(H-1)) normalised, the largest on the most recent (last) entry.
    w = 0.5 ** np.arange(h)[::-1]
    w = w / w.sum()
    return w, w


def _general_ar_weights(h: int, rng: np.random.Generator | None) -> tuple[FloatArray, FloatArray]:
    # Random weights in (0, 1) summing to 1, non-decreasing toward the most recent: a sorted
    # Dirichlet sample, drawn separately for speed and heading (MODEL.md §6).
    g = rng if rng is not None else np.random.default_rng(0)
    return np.sort(g.dirichlet(np.ones(h))), np.sort(g.dirichlet(np.ones(h)))


_WEIGHTS: dict[str, WeightFn] = {
    "moving-average": _ma_weights,
    "naive-ar": _naive_ar_weights,
    "general-ar": _general_ar_weights,
}


class WindowPredictor:
    """The paper's three predictors: a weighted window over the last ``H`` observations.

    For ``k > 1`` each prediction is appended to the window and feeds the next one.

    Parameters
    ----------
    method
        ``moving-average``, ``naive-ar`` or ``general-ar``.
    window
        ``H``, the number of past (speed, heading) pairs used.
    noise
        Standard deviation of optional white noise added to each generalised-AR prediction
        (as a fraction of the estimated σ); 0 for none.
    """

    def __init__(
        self,
        method: str = "moving-average",
        window: int = 4,
        noise: float = 0.0,
        sigma_v_min: float = SIGMA_V_FLOOR,
        sigma_d_min: float = SIGMA_D_FLOOR,
        prior_weight: float = 0.0,
    ):
        if method not in _WEIGHTS:
            raise UnknownNameError("predictor", method, [*_WEIGHTS, "kalman"])
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        self.method = method
        self.window = int(window)
        self.noise = float(noise)
        self.sigma_v_min = float(sigma_v_min)
        self.sigma_d_min = float(sigma_d_min)
        self.prior_weight = float(prior_weight)

    def _next(
        self, speeds: list[float], headings: list[float], rng: np.random.Generator | None
    ) -> tuple[float, float]:
        h = min(self.window, len(speeds))
        wv, wd = _WEIGHTS[self.method](h, rng)
        return float(np.dot(wv, speeds[-h:])), circular_mean(headings[-h:], wd)

    def forecast(
        self, history: ArrayLike, dt: float, steps: int, rng: np.random.Generator | None = None
    ) -> Forecast:
        """Predict ``steps`` steps from a position history ``(n, 2)`` (oldest first, m)."""
        speed, heading = velocities_from_positions(history, dt)
        if len(speed) == 0:
            z = np.zeros(steps)
            return Forecast(z, z.copy(), self.sigma_v_min, self.sigma_d_min, stopped=True)
        if self.window == 1 and self.noise == 0:
            return self._forecast_last(speed, heading, steps)
        # One-step residuals of the same predictor over the history.
        rv, rd = [], []
        for i in range(1, len(speed)):
            pv, pd = self._next(list(speed[:i]), list(heading[:i]), rng)
            rv.append(speed[i] - pv)
            if speed[i] > STOPPED_SPEED and speed[i - 1] > STOPPED_SPEED:
                rd.append(float(wrap(heading[i] - pd)))
        sigma_v = spread(rv, self.sigma_v_min, self.prior_weight)
        sigma_d = spread(rd, self.sigma_d_min, self.prior_weight)
        sv, sh = list(speed), list(heading)
        out_v, out_d = [], []
        for _ in range(steps):
            v, d = self._next(sv, sh, rng)
            if self.noise > 0 and self.method == "general-ar" and rng is not None:
                v = max(0.0, v + self.noise * sigma_v * float(rng.standard_normal()))
                d = float((d + self.noise * sigma_d * float(rng.standard_normal())) % (2 * np.pi))
            out_v.append(v)
            out_d.append(d)
            sv.append(v)
            sh.append(d)
        return Forecast(
            np.array(out_v),
            np.array(out_d),
            sigma_v,
            sigma_d,
            stopped=bool(speed[-1] <= STOPPED_SPEED),
        )

    def forecast_many(
        self,
        histories: list[FloatArray],
        dt: float,
        steps: int,
        rng: np.random.Generator | None = None,
    ) -> list[Forecast]:
        """:meth:`forecast` of each history, the same forecasts; window 1 (the last
        observation) is computed at once for all the histories of each length (a planner
        forecasts every object at every step)."""
        if self.window != 1 or self.noise != 0 or any(len(h) < 2 for h in histories):
            return [self.forecast(h, dt, steps, rng) for h in histories]
        out: list[Forecast | None] = [None] * len(histories)
        by_length: dict[int, list[int]] = {}
        for i, h in enumerate(histories):
            by_length.setdefault(len(h), []).append(i)
        for idx in by_length.values():
            h = np.asarray([histories[i] for i in idx], dtype=float)  # (n, L, 2)
            d = np.diff(h, axis=1)
            speed = np.hypot(d[..., 0], d[..., 1]) / dt
            heading = np.arctan2(d[..., 1], d[..., 0]) % (2 * np.pi)
            for i, f in zip(idx, self._last_many(speed, heading, steps), strict=True):
                out[i] = f
        return [f for f in out if f is not None]

    def _last_many(self, speed: FloatArray, heading: FloatArray, steps: int) -> list[Forecast]:
        """Window-1 forecasts of objects with observed speeds and headings ``(n, m)``: the
        last observation, and the spreads of the one-step residuals (heading residuals
        only between two moving steps)."""
        rv = np.diff(speed, axis=1)
        moving = (speed[:, 1:] > STOPPED_SPEED) & (speed[:, :-1] > STOPPED_SPEED)
        rd = wrap(np.diff(heading, axis=1))
        sigma_v = row_spreads(
            rv, np.ones(rv.shape, dtype=bool), self.sigma_v_min, self.prior_weight
        )
        sigma_d = row_spreads(rd, moving, self.sigma_d_min, self.prior_weight)
        # (each row built once for all: a planner forecasts every object at every step)
        last_v = speed[:, -1]
        v_rows = np.repeat(last_v[:, None], steps, axis=1)
        d_rows = np.repeat((heading[:, -1] % (2 * np.pi))[:, None], steps, axis=1)
        stopped = (last_v <= STOPPED_SPEED).tolist()
        return [
            Forecast(v_rows[j], d_rows[j], sv, sd, stopped=st)
            for j, (sv, sd, st) in enumerate(
                zip(sigma_v.tolist(), sigma_d.tolist(), stopped, strict=True)
            )
        ]

    def _forecast_last(self, speed: FloatArray, heading: FloatArray, steps: int) -> Forecast:
        """Window 1 (the last observation), vectorised: the same result as the loop."""
        return self._last_many(speed[None], heading[None], steps)[0]


class KalmanPredictor:
    """Constant-velocity Kalman filter over the position history (an extension: the
    paper's future work). The velocity estimate drives the forecast; the spread of the
    innovations gives σ_v and σ_d.

    Parameters
    ----------
    accel_std
        Process noise: standard deviation of the unmodelled acceleration, m/s².
    meas_std
        Position measurement noise, m.
    """

    method = "kalman"

    def __init__(
        self,
        accel_std: float = 0.5,
        meas_std: float = 0.02,
        sigma_v_min: float = SIGMA_V_FLOOR,
        sigma_d_min: float = SIGMA_D_FLOOR,
        prior_weight: float = 0.0,
    ):
        self.accel_std = float(accel_std)
        self.meas_std = float(meas_std)
        self.sigma_v_min = float(sigma_v_min)
        self.sigma_d_min = float(sigma_d_min)
        self.prior_weight = float(prior_weight)

    def filter(self, history: ArrayLike, dt: float) -> tuple[FloatArray, FloatArray]:
        """Filtered state ``(x, y, vx, vy)`` and covariance after the last position."""
        h = np.asarray(history, dtype=float)
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        g = np.array([[0.5 * dt * dt, 0], [0, 0.5 * dt * dt], [dt, 0], [0, dt]])
        q = g @ g.T * self.accel_std**2
        hm = np.eye(2, 4)
        r = np.eye(2) * self.meas_std**2
        x = np.array([h[0, 0], h[0, 1], 0.0, 0.0])
        p = np.diag([r[0, 0], r[1, 1], 4.0, 4.0])
        if len(h) >= 2:
            x[2:] = (h[1] - h[0]) / dt
        for z in h[1:]:
            x = f @ x
            p = f @ p @ f.T + q
            s = hm @ p @ hm.T + r
            k = p @ hm.T @ np.linalg.inv(s)
            x = x + k @ (z - hm @ x)
            p = (np.eye(4) - k @ hm) @ p
        return x, p

    def forecast(
        self, history: ArrayLike, dt: float, steps: int, rng: np.random.Generator | None = None
    ) -> Forecast:
        """See :meth:`WindowPredictor.forecast`."""
        h = np.asarray(history, dtype=float)
        if len(h) < 2:
            z = np.zeros(steps)
            return Forecast(z, z.copy(), self.sigma_v_min, self.sigma_d_min, stopped=True)
        x, _cov = self.filter(h, dt)
        v = float(np.hypot(x[2], x[3]))
        d = float(np.arctan2(x[3], x[2]) % (2 * np.pi))
        speed, heading = velocities_from_positions(h, dt)
        moving = speed > STOPPED_SPEED
        rv = speed - v
        rd = wrap(heading[moving] - d) if moving.any() else np.zeros(0)
        sigma_v = spread(rv[-8:], self.sigma_v_min, self.prior_weight)
        sigma_d = spread(rd[-8:], self.sigma_d_min, self.prior_weight)
        return Forecast(
            np.full(steps, v),
            np.full(steps, d),
            sigma_v,
            sigma_d,
            stopped=bool(speed[-1] <= STOPPED_SPEED),
        )


Predictor = WindowPredictor | KalmanPredictor


def make_predictor(name: str, **kwargs: float) -> Predictor:
    """Build a predictor by name: ``moving-average``, ``naive-ar``, ``general-ar``, ``kalman``.

    Keyword arguments go to its constructor (``window`` applies to the window methods only).
    """
    if name == "kalman":
        kwargs.pop("window", None)
    if name == "kalman":
        return KalmanPredictor(**kwargs)
    return WindowPredictor(method=name, **kwargs)  # type: ignore[arg-type]


def predictor_names() -> list[str]:
    """Valid predictor names."""
    return [*_WEIGHTS, "kalman"]
