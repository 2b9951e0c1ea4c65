"""Calibrated safe zones: adaptive conformal prediction of where each object will be.

The paper's zones claim a confidence ``p`` from assumed error distributions; measured on
real people (``benchmarks/zone_coverage.py``) they cover far more or far less than ``p``
depending on the horizon. Conformal prediction makes the claim true from data instead:

* the **score** of a ``k``-step prediction is the distance (m) between where the object
  is ``k`` steps later and where its forecast put it (constant speed and heading);
* the **calibrated zone** at step ``k`` is the disc of radius ``q_k`` around the
  predicted position, ``q_k`` a quantile of past scores at that horizon;
* **adaptive conformal inference** (Gibbs & Candès, NeurIPS 2021) adjusts the quantile's
  level online for each object: ``α ← α + γ·(1 − p − err)`` after each score, ``err``
  being whether the score exceeded the radius used, so the long-run share of misses of
  every object's zones tends to ``1 − p`` whatever the data, without assuming a
  distribution;
* the scores are **pooled per class** (a window of the most recent ones, from every
  object of that class), so that a new object starts from its class's calibration (the
  per-class prior) and its own level adapts as its own predictions come true or not. The
  class of a forecast is the kind of object and how it moves now (:func:`motion_class`:
  standing or walking), i.e. Mondrian (group-conditional) conformal prediction: a
  standing person's zone is calibrated on standing people, not on walkers.

Written here because the method is a few lines over numpy; the packages that implement
conformal prediction (e.g. MAPIE) calibrate batch regressors, not online per-object
quantiles.
"""

from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from safezone.errors import SafezoneError

FloatArray = NDArray[np.float64]


#: Below this forecast speed (m/s) a person is in the ``standing`` class.
STANDING_SPEED = 0.3


def motion_class(kind: str, speed: float) -> str:
    """The calibration class of a forecast: ``kind`` and whether it stands or walks."""
    return f"{kind}-{'standing' if speed < STANDING_SPEED else 'walking'}"


@dataclass
class _Pending:
    """A forecast waiting for its outcomes: predicted positions ``(H, 2)`` made at step
    ``made`` in class ``cls``, with the radii used then."""

    made: int
    cls: str
    predicted: FloatArray
    radii: FloatArray


@dataclass
class ConformalCalibrator:
    """Online per-horizon zone radii at coverage ``p`` (see the module).

    Parameters
    ----------
    p
        Target coverage in (0, 1).
    horizon
        Number of horizon steps ``H``.
    gamma
        ACI step size of each object's level.
    window
        Scores kept per class and horizon.
    min_scores
        Fewer pooled scores than this at a horizon: no calibrated radius yet (None), the
        caller keeps its uncalibrated zone.
    max_level
        The highest quantile level used (see :meth:`radii`).
    """

    p: float = 0.95
    horizon: int = 8
    gamma: float = 0.01
    window: int = 2000
    min_scores: int = 30
    max_level: float = 0.999
    _scores: dict[str, list[deque[float]]] = field(default_factory=dict, repr=False)
    _alpha: dict[tuple[str, int], FloatArray] = field(default_factory=dict, repr=False)
    _pending: dict[int, deque[_Pending]] = field(
        default_factory=lambda: defaultdict(deque), repr=False
    )
    _last_seen: dict[int, int] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if not 0 < self.p < 1:
            raise SafezoneError(f"calibration: p must be in (0, 1), got {self.p}")
        if int(self.horizon) < 1:
            raise SafezoneError(f"calibration: horizon must be >= 1, got {self.horizon}")
        if not 0 < self.gamma < 1:
            raise SafezoneError(f"calibration: gamma must be in (0, 1), got {self.gamma}")
        self.horizon = int(self.horizon)

    def _pool(self, cls: str) -> list[deque[float]]:
        if cls not in self._scores:
            self._scores[cls] = [deque(maxlen=self.window) for _ in range(self.horizon)]
        return self._scores[cls]

    def radii(self, cls: str, obj: int) -> FloatArray:
        """Radii ``(H,)`` (m) of object ``obj``'s zones now; NaN where its class has too
        few scores yet."""
        pool = self._pool(cls)
        alpha = self._alpha.get((cls, obj))
        if alpha is None:
            alpha = np.full(self.horizon, 1.0 - self.p)
        out = np.full(self.horizon, np.nan)
        for k in range(self.horizon):
            s = pool[k]
            if len(s) < self.min_scores:
                continue
            # A run of misses drives the level past 1, where ACI's set is everything: a
            # zone over the whole map. The level is held at ``max_level`` (the largest
            # scores seen) instead, so a zone stays finite.
            level = min(1.0 - float(alpha[k]), self.max_level)
            if level > 0.0:
                # The conformal quantile: the ceil((n + 1)·level)-th smallest score.
                arr = np.fromiter(s, dtype=float, count=len(s))
                rank = int(np.ceil((len(arr) + 1) * level))
                out[k] = np.inf if rank > len(arr) else float(np.partition(arr, rank - 1)[rank - 1])
            else:
                out[k] = 0.0
        return out

    def observe(self, step: int, obj: int, position: FloatArray) -> None:
        """Object ``obj`` is at ``position`` (m) at step ``step``: score every earlier
        forecast of it that aimed at this step."""
        last = self._last_seen.get(obj)
        self._last_seen[obj] = step
        queue = self._pending.get(obj)
        if not queue:
            return
        if last is not None and last != step - 1:
            queue.clear()  # lost and found again: its old forecasts are not comparable
            return
        pos = np.asarray(position, dtype=float)
        while queue and step - queue[0].made > self.horizon:
            queue.popleft()
        for f in queue:
            k = step - f.made
            if 1 <= k <= self.horizon:
                score = float(np.hypot(*(pos - f.predicted[k - 1])))
                r = f.radii[k - 1]
                if not np.isnan(r):  # a calibrated radius was used: adapt the level
                    alpha = self._alpha.setdefault(
                        (f.cls, obj), np.full(self.horizon, 1.0 - self.p)
                    )
                    alpha[k - 1] += self.gamma * ((1.0 - self.p) - float(score > r))
                self._pool(f.cls)[k - 1].append(score)

    def forecast(self, step: int, cls: str, obj: int, predicted: FloatArray) -> FloatArray:
        """Record the forecast ``predicted`` ``(H, 2)`` (m) of object ``obj`` in class
        ``cls`` made at ``step``; returns the radii (m, NaN: not calibrated yet) of its
        zones."""
        radii = self.radii(cls, obj)
        p = np.asarray(predicted, dtype=float)[: self.horizon]
        self._pending[obj].append(_Pending(step, cls, p, radii))
        return radii

    def forget(self, keep: set[int]) -> None:
        """Drop the per-object state of objects not in ``keep`` (bounded memory)."""
        for key in [k for k in self._alpha if k[1] not in keep]:
            del self._alpha[key]
        for d in (self._pending, self._last_seen):
            for key in [k for k in d if k not in keep]:
                del d[key]
