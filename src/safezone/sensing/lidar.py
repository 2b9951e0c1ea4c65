"""A 2-D lidar: rays cast against exact polygon edges, vectorised with numpy.

Each edge is intersected only with the beams inside the angle it subtends from the sensor
(an exact segment–segment test for each such pair, all pairs in one numpy pass), and each
beam keeps its nearest hit, so occlusion is real: nothing behind the first surface is
returned. No library offers this for
polygons without a per-ray Python loop (shapely would intersect one beam at a time), hence
the few lines here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def geometry_edges(geoms: shapely.Geometry | list[shapely.Geometry]) -> FloatArray:
    """``(E, 4)`` edges ``(x0, y0, x1, y1)`` of every ring of polygonal geometries, m."""
    parts = shapely.get_parts(np.atleast_1d(np.asarray(geoms, dtype=object)))
    rings = shapely.get_rings(parts)
    if len(rings) == 0:
        return np.zeros((0, 4))
    coords, index = shapely.get_coordinates(rings, return_index=True)
    same = index[1:] == index[:-1]
    return np.hstack([coords[:-1][same], coords[1:][same]])


def _hits(origin: FloatArray, angles: FloatArray, edges: FloatArray) -> FloatArray:
    """Ray parameter ``t`` (m) of each (beam, edge) pair's intersection, inf if none."""
    d = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    a = edges[..., :2] - origin
    e = edges[..., 2:] - edges[..., :2]
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # den ≈ 0: no hit
        t = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]) / den
        u = (a[..., 0] * d[..., 1] - a[..., 1] * d[..., 0]) / den
    ok = (np.abs(den) > 1e-12) & (t >= 0) & (u >= -1e-12) & (u <= 1 + 1e-12)
    return np.where(ok, t, np.inf)


def cast_rays(
    origin: FloatArray,
    angles: FloatArray,
    max_range: float,
    edges: FloatArray,
) -> FloatArray:
    """Distance (m) along each ray to the nearest edge, ``max_range`` when none is hit.

    See :func:`cast_rays_indexed` for the parameters.
    """
    return cast_rays_indexed(origin, angles, max_range, edges)[0]


def cast_rays_indexed(
    origin: FloatArray,
    angles: FloatArray,
    max_range: float,
    edges: FloatArray,
) -> tuple[FloatArray, NDArray[np.int64]]:
    """Distance (m) along each ray to the nearest edge, and that edge's index (−1: none).

    Parameters
    ----------
    origin
        Ray origin, m.
    angles
        ``(B,)`` ray directions, rad (world frame), evenly spaced and increasing (a scan).
    max_range
        Longest distance returned, m.
    edges
        ``(E, 4)`` segments ``(x0, y0, x1, y1)``, m.
    """
    origin = np.asarray(origin, dtype=float)
    angles = np.asarray(angles, dtype=float)
    nb = len(angles)
    out = np.full(nb, float(max_range))
    which = np.full(nb, -1, dtype=np.int64)
    if len(edges) == 0 or nb == 0:
        return out, which
    # Edges out of range cannot be hit.
    a, b = edges[:, :2] - origin, edges[:, 2:] - edges[:, :2]
    t = np.clip(-(a * b).sum(axis=1) / np.maximum((b * b).sum(axis=1), 1e-18), 0.0, 1.0)
    near_idx = np.flatnonzero(np.hypot(*(a + t[:, None] * b).T) <= max_range)
    edges = edges[near_idx]
    if len(edges) == 0:
        return out, which
    if nb < 3:  # too few beams to index by angle: test every pair
        tt = _hits(origin, angles[:, None], edges[None])
        j = tt.argmin(axis=1)
        best = tt[np.arange(nb), j]
        hit = best < max_range
        which[hit] = near_idx[j[hit]]
        return np.minimum(best, max_range), which
    # The beams each edge can meet: those within the angle its end points subtend.
    th0 = float(angles[0])
    step = float(angles[1] - angles[0]) if nb > 1 else 2 * np.pi
    full = nb * step >= 2 * np.pi - 1e-9
    p0, p1 = edges[:, :2] - origin, edges[:, 2:] - origin
    a0 = np.arctan2(p0[:, 1], p0[:, 0])
    width = (np.arctan2(p1[:, 1], p1[:, 0]) - a0 + np.pi) % (2 * np.pi) - np.pi
    lo = np.where(width >= 0, a0, a0 + width)
    span = np.abs(width)
    # First beam at or after ``lo``: all round, any turn; otherwise unwrapped into the
    # window around the first beam.
    rel = (lo - th0) % (2 * np.pi) if full else ((lo - th0 + np.pi) % (2 * np.pi)) - np.pi
    k0 = np.ceil(rel / step - 1e-9).astype(np.int64)
    count = np.floor(span / step + 1e-9).astype(np.int64) + 1
    if full:
        count = np.minimum(count, nb)
    else:  # only the beams of the window
        end = np.minimum(k0 + count - 1, nb - 1)
        k0 = np.maximum(k0, 0)
        count = np.maximum(end - k0 + 1, 0)
    total = int(count.sum())
    edge_idx = np.repeat(np.arange(len(edges)), count)
    offs = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    beam = k0[edge_idx] + offs
    if full:
        beam %= nb
    else:
        keep = (beam >= 0) & (beam < nb)
        beam, edge_idx = beam[keep], edge_idx[keep]
        if len(beam) == 0:
            return out, which
    t = _hits(origin, angles[beam], edges[edge_idx])
    # Nearest hit per beam: sort the pairs by beam, then by distance; the first pair of
    # each run of a beam is its nearest hit.
    order = np.lexsort((t, beam))
    beam, t, edge_idx = beam[order], t[order], edge_idx[order]
    starts = np.flatnonzero(np.r_[True, beam[1:] != beam[:-1]])
    b0, t0 = beam[starts], t[starts]
    hit = t0 < max_range
    out[b0] = np.minimum(t0, max_range)
    which[b0[hit]] = near_idx[edge_idx[starts][hit]]
    return out, which


#: The lidar's default range, m.
DEFAULT_RANGE = 10.0


@dataclass(frozen=True)
class Lidar:
    """A planar lidar.

    Attributes
    ----------
    beams
        Number of beams, spread evenly over ``fov``.
    fov
        Field of view, rad (``2π``: all round, no beam repeated).
    max_range
        Range, m.
    noise
        Standard deviation of Gaussian range noise, m (0: exact).
    """

    beams: int = 360
    fov: float = 2 * np.pi
    max_range: float = DEFAULT_RANGE
    noise: float = 0.0

    def __post_init__(self) -> None:
        if self.beams < 1:
            raise ValueError(f"lidar beams must be >= 1, got {self.beams}")
        if not 0 < self.fov <= 2 * np.pi:
            raise ValueError(f"lidar fov must be in (0, 2π] rad, got {self.fov}")
        if not self.max_range > 0:
            raise ValueError(f"lidar max_range must be > 0 m, got {self.max_range}")
        if self.noise < 0:
            raise ValueError(f"lidar noise must be >= 0 m, got {self.noise}")

    def angles(self, heading: float = 0.0) -> FloatArray:
        """Beam directions (rad), centred on ``heading``."""
        if self.beams == 1:
            return np.array([float(heading)])
        if self.fov >= 2 * np.pi - 1e-12:
            return heading + np.arange(self.beams) * (2 * np.pi / self.beams)
        return heading + np.linspace(-self.fov / 2, self.fov / 2, self.beams)

    def scan(
        self,
        origin: FloatArray,
        edges: FloatArray,
        heading: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> FloatArray:
        """Ranges (m) of one scan from ``origin`` against ``edges`` (see :func:`cast_rays`)."""
        return self.scan_indexed(origin, edges, heading, rng)[0]

    def scan_indexed(
        self,
        origin: FloatArray,
        edges: FloatArray,
        heading: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> tuple[FloatArray, NDArray[np.int64]]:
        """Ranges (m) of one scan and the index of the edge each beam hit (−1: none)."""
        r, which = cast_rays_indexed(
            np.asarray(origin, float), self.angles(heading), self.max_range, edges
        )
        if self.noise > 0 and rng is not None:
            hit = r < self.max_range
            r[hit] = np.clip(r[hit] + rng.normal(0.0, self.noise, hit.sum()), 0.0, self.max_range)
        return r, which
