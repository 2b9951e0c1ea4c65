"""Minkowski sums of arbitrary simple polygons by convex decomposition, and configuration space.

The Minkowski sum of two convex polygons is the convex hull of their pairwise vertex sums.
A non-convex polygon is split into convex pieces (a constrained Delaunay triangulation from
GEOS, or the polygon itself when it is already convex), the pieces are summed pairwise and
the union is taken. All of it is vectorised through shapely 2: no per-piece Python loop.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import shapely
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def is_convex(vertices: FloatArray, tol: float = 1e-12) -> bool:
    """Whether a counter-clockwise ring (no closing vertex) is convex."""
    d1 = np.roll(vertices, -1, axis=0) - vertices
    d2 = np.roll(d1, -1, axis=0)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    return bool(np.all(cross >= -tol * max(1.0, float(np.abs(vertices).max()))))


def convex_pieces(geom: shapely.Geometry | FloatArray) -> list[FloatArray]:
    """Split a polygon (or multipolygon, holes allowed) into convex pieces.

    Parameters
    ----------
    geom
        A shapely (multi)polygon, or an ``(n, 2)`` vertex array of a simple polygon, m.

    Returns
    -------
    list of ndarray
        Convex vertex arrays whose union is ``geom``.
    """
    if isinstance(geom, np.ndarray):
        if is_convex(geom):
            return [np.asarray(geom, dtype=float)]
        geom = shapely.Polygon(geom)
    pieces: list[FloatArray] = []
    for part in shapely.get_parts(geom):
        if part.is_empty or part.area <= 0:
            continue
        ring = np.asarray(part.exterior.coords)[:-1]
        if len(part.interiors) == 0 and is_convex(_ccw(ring)):
            pieces.append(_ccw(ring))
            continue
        tris = shapely.get_parts(shapely.constrained_delaunay_triangles(part))
        coords = shapely.get_coordinates(tris).reshape(len(tris), 4, 2)[:, :3]
        pieces.extend(coords[i] for i in range(len(coords)))
    return pieces


def _ccw(ring: FloatArray) -> FloatArray:
    x, y = ring[:, 0], ring[:, 1]
    area = np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)
    return ring if area >= 0 else ring[::-1].copy()


def _stack(pieces: Sequence[FloatArray]) -> FloatArray:
    """Pad convex pieces to one vertex count (repeating a vertex does not change a hull)."""
    m = max(len(p) for p in pieces)
    out = np.empty((len(pieces), m, 2))
    for i, p in enumerate(pieces):
        out[i, : len(p)] = p
        out[i, len(p) :] = p[-1]
    return out


def hull_sums(a: FloatArray, b: FloatArray) -> NDArray[np.object_]:
    """Convex hulls of the pairwise Minkowski sums of stacked convex pieces.

    Parameters
    ----------
    a, b
        Arrays of shape ``(na, ka, 2)`` and ``(nb, kb, 2)``: padded convex pieces, m.

    Returns
    -------
    ndarray of shapely geometries, shape ``(na * nb,)``.
    """
    sums = a[:, None, :, None, :] + b[None, :, None, :, :]  # na, nb, ka, kb, 2
    pts = sums.reshape(a.shape[0] * b.shape[0], a.shape[1] * b.shape[1], 2)
    return shapely.convex_hull(shapely.multipoints(pts))


def minkowski_sum(
    a: shapely.Geometry | FloatArray | Sequence[FloatArray],
    b: shapely.Geometry | FloatArray | Sequence[FloatArray],
    grid_size: float | None = None,
) -> shapely.Geometry:
    """Exact Minkowski sum ``a ⊕ b`` of two polygonal sets.

    Parameters
    ----------
    a, b
        Each a shapely (multi)polygon, an ``(n, 2)`` vertex array, or a list of convex
        vertex arrays (already decomposed), m.
    grid_size
        Optional precision grid of the final union, m (None: full float precision).

    Returns
    -------
    shapely.Geometry
        The sum, a (multi)polygon.
    """
    pa = _as_pieces(a)
    pb = _as_pieces(b)
    if not pa or not pb:
        return shapely.Polygon()
    hulls = hull_sums(_stack(pa), _stack(pb))
    return shapely.union_all(hulls, grid_size=grid_size)


def _as_pieces(x: shapely.Geometry | FloatArray | Sequence[FloatArray]) -> list[FloatArray]:
    if isinstance(x, shapely.Geometry):
        return convex_pieces(x)
    if isinstance(x, np.ndarray) and x.ndim == 2:
        return convex_pieces(x)
    return [np.asarray(p, dtype=float) for p in x]


def configuration_space(
    obstacles: Iterable[shapely.Geometry | FloatArray] | Sequence[FloatArray],
    robot_vertices: FloatArray,
) -> shapely.Geometry:
    """Configuration-space obstacle ``∪ obstacle ⊕ (−R)`` for a translating robot.

    The robot's reference point (its body-frame origin) collides with an obstacle exactly
    when it lies in the interior of the returned set (MODEL.md §3).

    Parameters
    ----------
    obstacles
        Obstacles in the world frame: shapely polygons, vertex arrays, or convex pieces, m.
    robot_vertices
        The robot's shape in its body frame, m.

    Returns
    -------
    shapely.Geometry
        The union of the configuration-space obstacles.
    """
    pieces: list[FloatArray] = []
    for ob in obstacles:
        pieces.extend(_as_pieces(ob))
    if not pieces:
        return shapely.Polygon()
    reflected = [-p for p in convex_pieces(np.asarray(robot_vertices, dtype=float))]
    return minkowski_sum(pieces, reflected)


def swept_pieces(pieces: Sequence[FloatArray], displacement: FloatArray) -> NDArray[np.object_]:
    """Convex hulls of each convex piece and its translate by ``displacement`` (m).

    Their union is the region the pieces sweep when translated linearly by the displacement.
    """
    seg = np.array([[0.0, 0.0], np.asarray(displacement, dtype=float)])[None]
    return hull_sums(_stack(pieces), seg)
