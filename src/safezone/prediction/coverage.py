"""Empirical coverage of safe zones on recorded trajectories.

A zone that claims confidence ``p`` should contain the object's true position ``k`` steps
later in a share ``p`` of cases. This module measures that share on real tracks, for the
paper's zones (``shape ⊕ k·K``, ``K`` the sector of MODEL.md §4, as
:class:`~safezone.safezones.builder.SafeZoneBuilder` builds it) and for the calibrated
zones of :mod:`safezone.prediction.conformal` (the disc of radius ``q_k`` around the
forecast position), both from the same forecasts.

The object's reference point is what is tested (its shape adds the same to a zone and to
the object), so a position counts as covered when its displacement from now lies in the
displacement set of step ``k``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.prediction.conformal import ConformalCalibrator, motion_class
from safezone.prediction.predictors import Forecast, make_predictor
from safezone.safezones.builder import SafeZoneBuilder
from safezone.types import ObjectKind, TrackedObject

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CoverageRow:
    """Coverage of the ``k``-step zones: ``covered`` of ``n`` future positions."""

    predictor: str
    calibrated: bool
    p: float
    k: int
    covered: int
    n: int

    @property
    def coverage(self) -> float:
        """The share covered (NaN without cases)."""
        return self.covered / self.n if self.n else float("nan")

    def to_dict(self) -> dict[str, object]:
        """``{predictor, calibrated, p, k, coverage, n}``."""
        return {
            "predictor": self.predictor,
            "calibrated": self.calibrated,
            "p": self.p,
            "k": self.k,
            "coverage": round(self.coverage, 4),
            "n": self.n,
        }


def resample(
    tracks: Sequence[tuple[FloatArray, FloatArray]], dt: float
) -> list[tuple[NDArray[np.int64], FloatArray]]:
    """Each track at the step times ``j·dt`` inside it (linear interpolation): ``(steps,
    positions)``, the steps global so that tracks share a clock."""
    out = []
    for t, xy in tracks:
        if len(t) < 2:
            continue
        j = np.arange(int(np.ceil(t[0] / dt - 1e-9)), int(np.floor(t[-1] / dt + 1e-9)) + 1)
        if len(j) < 2:
            continue
        tt = j * dt
        out.append((j, np.column_stack([np.interp(tt, t, xy[:, 0]), np.interp(tt, t, xy[:, 1])])))
    return out


def zone_coverage(
    tracks: Sequence[tuple[FloatArray, FloatArray]],
    dt: float,
    predictor: str = "moving-average",
    ps: Sequence[float] = (0.9, 0.95, 0.99),
    horizon: int = 8,
    window: int = 4,
    sigma_v_min: float = 0.1,
    sigma_d_min: float = 0.2,
    stride: int = 1,
    rng: np.random.Generator | None = None,
) -> list[CoverageRow]:
    """Coverage of the uncalibrated and calibrated ``k``-step zones on ``tracks``
    (``(times s, positions m)`` per object), replayed in time order at step ``dt`` (s).

    A forecast is made for every object at every ``stride``-th step once it has
    ``window + 1`` positions, from its last ``window + 1`` (all of them for ``kalman``);
    its zones are scored against the positions it really reached ``k`` steps later.
    The calibrated zones learn online from the scores of earlier steps only.
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    pred = make_predictor(
        predictor, window=window, sigma_v_min=sigma_v_min, sigma_d_min=sigma_d_min
    )
    res = resample(tracks, dt)
    if not res:
        return []
    first = min(int(j[0]) for j, _ in res)
    last = max(int(j[-1]) for j, _ in res)
    builders = {p: SafeZoneBuilder(np.zeros((1, 2)), p) for p in ps}
    calib = {p: ConformalCalibrator(p=p, horizon=horizon) for p in ps}
    counts = {(p, c, k): [0, 0] for p in ps for c in (False, True) for k in range(1, horizon + 1)}
    where = [dict(zip(j.tolist(), range(len(j)), strict=True)) for j, _ in res]
    for step in range(first, last + 1):
        for oid, ((_j, xy), idx) in enumerate(zip(res, where, strict=True)):
            i = idx.get(step)
            if i is None:
                continue
            for c in calib.values():
                c.observe(step, oid, xy[i])
            if i < window or (step - first) % stride:
                continue
            hist = xy[: i + 1] if predictor == "kalman" else xy[i - window : i + 1]
            f = pred.forecast(hist, dt, horizon, rng)
            future = [idx.get(step + k) for k in range(1, horizon + 1)]
            disp = np.array(
                [xy[f_i] - xy[i] if f_i is not None else (np.nan, np.nan) for f_i in future]
            )
            nominal = _nominal(f, dt, horizon)
            obj = TrackedObject(
                id=oid,
                shape=np.zeros((1, 2)),
                position=xy[i],
                velocity=(xy[i] - xy[i - 1]) / dt,
                kind=ObjectKind.NONDETERMINISTIC,
                history=hist,
            )
            for p in ps:
                cls = motion_class("person", float(f.speed[0]))
                radii = calib[p].forecast(step, cls, oid, xy[i] + nominal)
                for k in range(1, horizon + 1):
                    d = disp[k - 1]
                    if not np.isfinite(d).all():
                        continue
                    pieces = builders[p].displacement_pieces(obj, f, dt, k)
                    inside = _in_pieces(pieces, d)
                    cell = counts[(p, False, k)]
                    cell[0] += inside
                    cell[1] += 1
                    r = radii[k - 1]
                    if not np.isnan(r):
                        cell = counts[(p, True, k)]
                        cell[0] += bool(np.hypot(*(d - nominal[k - 1])) <= r)
                        cell[1] += 1
    return [CoverageRow(predictor, c, p, k, v[0], v[1]) for (p, c, k), v in sorted(counts.items())]


def _nominal(f: Forecast, dt: float, horizon: int) -> FloatArray:
    """Predicted displacements ``(H, 2)`` at constant forecast speed and heading (m)."""
    k = np.arange(1, horizon + 1)[:, None]
    u = np.array([np.cos(f.heading[0]), np.sin(f.heading[0])])
    return k * float(f.speed[0]) * dt * u[None]


def _in_pieces(pieces: list[FloatArray], d: FloatArray) -> bool:
    """Whether the point ``d`` lies in the union of convex pieces (closed)."""
    for q in pieces:
        if len(q) < 3:
            if len(q) == 1:
                if np.allclose(q[0], d):
                    return True
                continue
            if shapely.distance(shapely.LineString(q), shapely.Point(d)) <= 1e-9:
                return True
            continue
        if shapely.intersects_xy(shapely.Polygon(q), d[0], d[1]):
            return True
    return False
