"""Whether recent scans saw through a point: free evidence at the scale of a point.

An occupancy grid says whether a *cell* was seen free. Beams that graze a curved wall (a
pillar) cross the free part of the cells its surface runs through and clear them, so that
when the robot later sees that side of the wall face-on its returns fall in "known free"
cells and read as a mover. A point is *seen through* by a scan when both beams of the scan
on either side of it went beyond it (by ``margin``): the point lies in the free wedge
between them. The surface of a convex static thing never does (the beams beside a visible
surface point end on the surface, and those toward a hidden one end on the thing's near
side), while the place a walker steps into was seen through before it arrived.

Written here rather than taken from a library: it is a comparison of range images (scan
differencing, as in moving-object detection from lidar), a few numpy lines over the
scans kept.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class RecentScans:
    """The last scans, to tell which points lay between beams that went beyond them.

    Parameters
    ----------
    scans
        How many recent scans are kept.
    margin
        A beam went beyond a point when its range exceeds the point's distance by more than
        this, m (a few times the range noise).
    """

    def __init__(self, scans: int = 40, margin: float = 0.05):
        if scans < 1:
            raise ValueError(f"RecentScans scans must be >= 1, got {scans}")
        if not margin >= 0:
            raise ValueError(f"RecentScans margin must be >= 0 m, got {margin}")
        self.margin = float(margin)
        self._scans: deque[tuple[FloatArray, float, float, FloatArray, float]] = deque(maxlen=scans)

    def add(
        self,
        origin: FloatArray,
        angles: FloatArray,
        ranges: FloatArray,
        max_range: float = np.inf,
    ) -> None:
        """Keep one scan: its origin (m), ``(B,)`` beam directions (rad, evenly spaced in
        increasing order, all round or a part of it) and ranges (m; ``max_range`` or more:
        no return, which counts as beyond every point in range, and says nothing of the
        points out of it)."""
        ang = np.asarray(angles, dtype=float)
        if len(ang) < 2:
            return
        spacing = float((ang[-1] - ang[0]) / (len(ang) - 1))
        if not spacing > 0:
            return
        self._scans.append(
            (
                np.asarray(origin, dtype=float).reshape(2).copy(),
                float(ang[0]),
                spacing,
                np.where(np.asarray(ranges, dtype=float) < max_range, ranges, np.inf),
                float(max_range),
            )
        )

    def seen_through(self, points: FloatArray, latest: int | None = None) -> BoolArray:
        """``(P,)`` whether each of ``(P, 2)`` points (m) was seen through by a kept scan
        (by one of the ``latest`` scans kept last, when given)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(len(pts), dtype=bool)
        scans = list(self._scans) if latest is None else list(self._scans)[-latest:]
        for o, a0, spacing, rng, max_range in scans:
            v = pts - o
            rho = np.hypot(v[:, 0], v[:, 1])
            n = len(rng)
            u = np.mod(np.arctan2(v[:, 1], v[:, 0]) - a0, 2 * np.pi) / spacing
            lo = np.floor(u).astype(np.int64)
            hi = lo + 1
            if abs(n * spacing - 2 * np.pi) < 0.5 * spacing:  # all round: wraps
                lo, hi = lo % n, hi % n
            # (a point out of the sensor's range is not seen through by beams without a
            # return: they say nothing of it)
            ok = np.flatnonzero((lo >= 0) & (hi < n) & (rho + self.margin < max_range))
            beyond = rho[ok] + self.margin
            out[ok] |= (rng[lo[ok]] > beyond) & (rng[hi[ok]] > beyond)
        return out
