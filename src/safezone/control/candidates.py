"""Candidate points of the decision rule (MODEL.md §5).

The argmin of the paper is over a continuous set. The candidates are: points along rays
from the robot, each ray cast to the first obstacle or zone boundary (so every candidate is
visible from the robot by construction, up to a tiny ε), at several fractions of that
distance, plus the goal. ``n_directions`` and ``samples`` are the resolution; the result
converges as they grow (tested). Every chosen point is then re-checked by an exact test.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import shapely
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Candidates stop this far (m) before the boundary they were cast to.
EPSILON = 1e-6
#: Candidates closer than this (m) to the robot are dropped: "stay where you are" is not a
#: direction, and near a wall it would tie with every real progress.
MIN_DISTANCE = 1e-3


#: With more edges than this, rays are first cast against those near the origin only.
_MANY_EDGES = 2000
#: How near (m): the half-size of the box about the origin of that first pass.
_NEAR_BOX = 2.0


def ray_segment_lengths(
    origin: FloatArray, directions: FloatArray, edges: FloatArray, length: float
) -> FloatArray:
    """Distance (m) along each unit direction from ``origin`` to the first of ``edges``
    ``(E, 2, 2)`` it meets (at most ``length``): vectorised line intersection.

    Among many edges (a cluttered map: 16,000 within a ray's reach), the rays are cast
    first against the edges whose bounding box meets the box of half-size
    :data:`_NEAR_BOX` about ``origin``: a hit within that distance lies in the box, so
    its edge is among them, and the same pairs give the same numbers, exactly; only the
    rays that hit nothing so near are cast again against all the edges.
    """
    if len(edges) <= _MANY_EDGES or length <= _NEAR_BOX:
        return _ray_segment_lengths(origin, directions, edges, length)
    lo = np.minimum(edges[:, 0], edges[:, 1])
    hi = np.maximum(edges[:, 0], edges[:, 1])
    near = np.all((hi >= origin - _NEAR_BOX) & (lo <= origin + _NEAR_BOX), axis=1)
    out = _ray_segment_lengths(origin, directions, edges[near], length)
    far = out > _NEAR_BOX
    if far.any():
        out[far] = _ray_segment_lengths(origin, directions[far], edges, length)
    return out


def _ray_segment_lengths(
    origin: FloatArray, directions: FloatArray, edges: FloatArray, length: float
) -> FloatArray:
    """:func:`ray_segment_lengths` against every edge."""
    best = np.full(len(directions), float(length))
    if len(edges) == 0:
        return best
    a = edges[:, 0] - origin  # (E, 2)
    e = edges[:, 1] - edges[:, 0]  # (E, 2)
    u = directions  # (R, 2)
    denom = u[:, None, 0] * e[None, :, 1] - u[:, None, 1] * e[None, :, 0]  # (R, E)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]) / denom
        s = (a[None, :, 0] * u[:, None, 1] - a[None, :, 1] * u[:, None, 0]) / denom
    ok = (np.abs(denom) > 1e-15) & (t >= 0) & (s >= 0) & (s <= 1)
    # Edges parallel to a ray: the nearer endpoint when it lies on the ray.
    par = np.abs(denom) <= 1e-15
    if par.any():
        for end in (edges[:, 0], edges[:, 1]):
            d = end - origin
            along = u @ d.T  # (R, E)
            off = np.abs(u[:, 0, None] * d[None, :, 1] - u[:, 1, None] * d[None, :, 0])
            hit = par & (off <= 1e-12) & (along >= 0)
            t = np.where(hit & (~ok | (along < t)), along, t)
            ok |= hit
    t = np.where(ok, t, np.inf)
    return np.minimum(best, t.min(axis=1))


def ray_lengths(
    origin: FloatArray,
    directions: FloatArray,
    length: float,
    boundaries: list[shapely.Geometry | FloatArray],
) -> FloatArray:
    """Distance (m) from ``origin`` along each unit direction to the first boundary hit.

    Each boundary is a shapely geometry or an ``(E, 2, 2)`` array of segments.
    """
    ends = origin + directions * length
    rays = None
    best = np.full(len(directions), length)
    for b in boundaries:
        if isinstance(b, np.ndarray):
            best = np.minimum(best, ray_segment_lengths(origin, directions, b, length))
            continue
        if b is None or b.is_empty:
            continue
        if rays is None:
            rays = shapely.linestrings(
                np.stack([np.broadcast_to(origin, ends.shape), ends], axis=1)
            )
        hits = shapely.intersection(rays, b)
        coords, idx = shapely.get_coordinates(hits, return_index=True)
        if len(idx):
            d = np.linalg.norm(coords - origin, axis=1)
            np.minimum.at(best, idx, d)
    return best


def ray_candidates(
    origin: FloatArray,
    n_directions: int,
    samples: int,
    length: float,
    boundaries: list[shapely.Geometry | FloatArray],
) -> FloatArray:
    """Candidate points ``(n, 2)`` along ``n_directions`` rays at ``samples`` fractions."""
    ang = np.arange(n_directions) * (2 * np.pi / n_directions)
    dirs = np.column_stack([np.cos(ang), np.sin(ang)])
    r = np.maximum(ray_lengths(origin, dirs, length, boundaries) - EPSILON, 0.0)
    frac = np.arange(1, samples + 1) / samples
    dist = (r[:, None] * frac[None, :]).reshape(-1)
    pts = origin + np.repeat(dirs, samples, axis=0) * dist[:, None]
    return pts[dist >= MIN_DISTANCE]


def reachable_samples(
    position: FloatArray,
    velocity: FloatArray,
    v_max: float,
    a_max: float,
    dt: float,
    resolution: int,
) -> FloatArray:
    """Points the robot can reach in one step, sampled on a polar grid (m).

    Without an acceleration limit the set ``C_r`` is the disc of radius ``v_max·dt``;
    with one, the disc of radius ``a_max·dt²`` around ``position + velocity·dt``, within
    the speed limit (MODEL.md §5).
    """
    rings = max(1, resolution // 4)
    n_ang = max(8, resolution)
    ang = np.arange(n_ang) * (2 * np.pi / n_ang)
    radii = np.arange(1, rings + 1) / rings
    unit = (radii[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)[None]).reshape(
        -1, 2
    )
    unit = np.vstack([[0.0, 0.0], unit])
    if np.isfinite(a_max):
        centre = position + velocity * dt
        pts = centre + unit * (a_max * dt * dt)
        d = pts - position
        n = np.linalg.norm(d, axis=1)
        lim = v_max * dt
        scale = np.where(n > lim, lim / np.maximum(n, 1e-300), 1.0)
        pts = position + d * scale[:, None]
        return np.unique(pts, axis=0)
    return position + unit * (v_max * dt)


class BudgetExceeded(Exception):
    """Raised inside a planner's search when its time budget has run out."""


def lazy_argmin(
    points: FloatArray,
    lower_bound: FloatArray,
    exact: Callable[[FloatArray], FloatArray],
    admissible: Callable[[FloatArray], NDArray[np.bool_]],
    batch: int = 24,
    stop: Callable[[], bool] | None = None,
) -> tuple[int, float]:
    """Index and value of the admissible point with the least exact cost, evaluated lazily.

    Points are visited in increasing ``lower_bound`` (which must not exceed the exact
    cost); the search stops once the next bound cannot beat the best admissible value, so
    the answer is the exact argmin while most points are never evaluated.

    ``stop()`` is asked before each round; when it says so, :class:`BudgetExceeded` is
    raised (the planner's time budget is spent).

    Each round evaluates the exact cost of its points and tests the admissibility of those
    that would improve on the best so far; until a point is admissible, every point of a
    round with a finite cost would be tested, so it tests first and evaluates only the
    admissible ones (the same answer; when no point is admissible at all, as before an
    evasion, no exact cost is computed).

    Returns
    -------
    (index, value)
        ``(-1, inf)`` when no point is admissible with a finite cost.
    """
    order = np.argsort(lower_bound, kind="stable")
    best_i, best_v = -1, np.inf
    lo = 0
    while lo < len(order):
        idx = order[lo : lo + batch]
        lo += batch
        batch = min(batch * 2, 96)  # deep searches: fewer, larger rounds (measured)
        if lower_bound[idx[0]] >= best_v:
            break
        if stop is not None and stop():
            raise BudgetExceeded
        tested = best_v == np.inf
        if tested:
            idx = idx[admissible(points[idx])]
            if len(idx) == 0:
                continue
        val = exact(points[idx])
        live = np.flatnonzero(np.isfinite(val) & (val < best_v))
        if len(live) == 0:
            continue
        ok = np.ones(len(live), dtype=bool) if tested else admissible(points[idx[live]])
        if ok.any():
            j = live[ok][np.argmin(val[live[ok]])]
            best_i, best_v = int(idx[j]), float(val[j])
    return best_i, best_v
