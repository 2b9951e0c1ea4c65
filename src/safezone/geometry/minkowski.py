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


def stacked_pieces(pieces: Sequence[FloatArray]) -> FloatArray:
    """Convex pieces padded to one array ``(n, k, 2)`` (m), as :func:`hull_sums` takes them
    (repeating a vertex does not change a hull)."""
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
    hulls = hull_sums(stacked_pieces(pa), stacked_pieces(pb))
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
    convex: bool = False,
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
    convex
        Whether every obstacle is already a convex counter-clockwise vertex array (not
        tested again: tens of thousands of wall boxes take a second to test).

    Returns
    -------
    shapely.Geometry
        The union of the configuration-space obstacles.
    """
    pieces: list[FloatArray] = []
    for ob in obstacles:
        if convex:
            pieces.append(np.asarray(ob, dtype=float))
        else:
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
    return hull_sums(stacked_pieces(pieces), seg)


def _edges_from_lowest(piece: FloatArray, ccw: bool = False) -> tuple[FloatArray, FloatArray]:
    """Start vertex (lowest, then leftmost) and ccw edge vectors of a convex piece.

    ``ccw=True`` skips the orientation check for pieces known to be counter-clockwise.
    """
    p = np.asarray(piece, dtype=float)
    n = len(p)
    if n == 1:
        return p[0], np.zeros((0, 2))
    if n >= 3 and not ccw and _signed_area2(p) < 0:
        p = p[::-1]
    ys = p[:, 1]
    low = np.flatnonzero(ys == ys.min())
    i = int(low[np.argmin(p[low, 0])])
    q = np.concatenate([p[i:], p[:i]])
    return q[0], np.concatenate([q[1:], q[:1]]) - q


def _signed_area2(p: FloatArray) -> float:
    return float(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))


class ConvexSumBatch:
    """Pairwise Minkowski sums ``a[i] ⊕ k·b[i]`` of convex pieces, for any scale ``k > 0``.

    Uses the classic edge merge: starting from the sum of the two lowest vertices, the
    edges of both polygons sorted by direction trace the boundary of the sum. Scaling ``b``
    by ``k > 0`` changes neither its lowest vertex nor its edge directions, so the merge
    order is computed once and every scale costs two cumulative sums (vectorised over all
    pairs; shorter edge lists are padded with zero edges). Points and segments are accepted
    as degenerate pieces (a segment's "edges" go out and back).

    Parameters
    ----------
    a, b
        Equal-length sequences of convex vertex arrays, m.
    a_prepared
        ``a`` holds ``(start, edges)`` pairs already (see :func:`prepare_piece`).
    b_ccw
        The pieces of ``b`` are known to be counter-clockwise.
    """

    def __init__(
        self,
        a: Sequence[FloatArray] | Sequence[tuple[FloatArray, FloatArray]],
        b: Sequence[FloatArray],
        a_prepared: bool = False,
        b_ccw: bool = False,
    ):
        n = len(a)
        self.n = n
        sa = np.empty((n, 2))
        sb = np.empty((n, 2))
        la, lb = [], []
        for i in range(n):
            if a_prepared:
                sa[i], ea = a[i]  # type: ignore[misc]
            else:
                sa[i], ea = _edges_from_lowest(a[i])  # type: ignore[arg-type]
            sb[i], eb = _edges_from_lowest(b[i], ccw=b_ccw)
            la.append(ea)
            lb.append(eb)
        m = max([len(x) + len(y) for x, y in zip(la, lb, strict=True)] + [1])
        edges = np.zeros((n, m, 2))
        from_b = np.zeros((n, m), dtype=bool)
        for i, (ea, eb) in enumerate(zip(la, lb, strict=True)):
            edges[i, : len(ea)] = ea
            edges[i, len(ea) : len(ea) + len(eb)] = eb
            from_b[i, len(ea) : len(ea) + len(eb)] = True
        ang = np.arctan2(edges[..., 1], edges[..., 0]) % (2 * np.pi)
        zero = (edges[..., 0] == 0) & (edges[..., 1] == 0)
        ang = np.where(zero, -1.0, ang)  # zero edges first: they only repeat the start
        order = np.argsort(ang, axis=1, kind="stable")
        e = np.take_along_axis(edges, order[..., None], axis=1)
        fb = np.take_along_axis(from_b, order, axis=1)[..., None]
        self._start_a, self._start_b = sa, sb
        self._cum_a = self._cum(np.where(fb, 0.0, e))
        self._cum_b = self._cum(np.where(fb, e, 0.0))

    @staticmethod
    def _cum(e: FloatArray) -> FloatArray:
        n = e.shape[0]
        return np.concatenate([np.zeros((n, 1, 2)), np.cumsum(e, axis=1)[:, :-1]], axis=1)

    def vertices(self, k: float = 1.0) -> FloatArray:
        """Vertex arrays ``(n, m, 2)`` of ``a[i] ⊕ k·b[i]`` (m)."""
        return (self._start_a + k * self._start_b)[:, None, :] + self._cum_a + k * self._cum_b

    def polygons(self, k: float = 1.0) -> NDArray[np.object_]:
        """The sums ``a[i] ⊕ k·b[i]`` as shapely polygons."""
        if self.n == 0:
            return np.empty(0, dtype=object)
        return shapely.polygons(self.vertices(k))

    def polygons_at(self, scales: Sequence[float]) -> NDArray[np.object_]:
        """``(len(scales), n)``: :meth:`polygons` at each scale, built in one call (the
        same vertices; a planner's horizon asks for 8 scales every step)."""
        if self.n == 0 or len(scales) == 0:
            return np.empty((len(scales), self.n), dtype=object)
        v = np.stack([self.vertices(float(k)) for k in scales])
        return shapely.polygons(v.reshape(-1, *v.shape[2:])).reshape(len(scales), self.n)


def prepare_piece(piece: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(start, edges)`` of a convex piece, reusable by :class:`ConvexSumBatch`."""
    return _edges_from_lowest(piece)


def convex_sum_batch(a: Sequence[FloatArray], b: Sequence[FloatArray]) -> NDArray[np.object_]:
    """Pairwise Minkowski sums ``a[i] ⊕ b[i]`` of convex pieces (see :class:`ConvexSumBatch`)."""
    return ConvexSumBatch(a, b).polygons(1.0)
