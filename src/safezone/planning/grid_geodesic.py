"""Shortest paths on a map the robot is building: a distance field on its occupancy grid.

The exact visibility graph (:mod:`safezone.geometry.visibility`) takes seconds to build on a
large map, and a map built from lidar changes every few steps, so on such maps the distances
come from a grid instead (MODEL.md §7 allows distance fields):

* The configuration-space obstacles are the occupied cells grown by the robot's
  circumradius (a 32-gon buffer: never too small for the built-in disc robots, at most
  0.5 % of the radius too small for other shapes); unknown cells count as free.
* A cell is free when its centre lies in the free region. One Dijkstra (scipy.sparse.csgraph)
  from the goal over the 16-neighbour grid (the 8 neighbours and the knight's moves, each
  allowed only when every cell it crosses is free) gives the distance of every cell; a
  16-neighbour metric overestimates Euclidean lengths by at most 2.7 %.
* Arbitrary points interpolate the field bilinearly between the four surrounding cells.
* A new map of the same grid (the robot saw a few more cells) starts from the previous
  one: only near the changed cells can a cell's free state or a move change, so only
  there are they recomputed (the same map as one built afresh, and the Dijkstra is run
  again on the whole grid).
* Paths follow the Dijkstra tree and are then pulled tight with the exact visibility test of
  the free region, so they bend only at obstacle corners, as exact geodesics do.

The exact ``contains`` and ``visible`` tests are those of the polygonal free region, so a
planner's wall checks stay exact; only the ranking of candidate points by their remaining
length uses the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import binary_dilation
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from safezone.geometry.visibility import VisibilityGraph, grid_raster
from safezone.mapping.occupancy import GridSnapshot
from safezone.world.world import bound_walls

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Half of the 16-neighbourhood: (row, column) offsets; the others are their opposites.
_OFFSETS = ((0, 1), (1, -1), (1, 0), (1, 1), (1, -2), (1, 2), (2, -1), (2, 1))
#: Quadrant segments of the buffer that grows the walls by the robot's disc: a 32-gon with
#: its vertices on the circle, which contains a disc robot given as a polygon of at most 32
#: vertices on the same circle (the built-in discs are 16-gons), so the growth is never too
#: small for it; for other shapes it can be smaller by at most 0.5 % of the radius.
_QUAD_SEGS = 8


def grown_walls(
    snapshot: GridSnapshot, bounds: tuple[float, float, float, float], radius: float
) -> shapely.Geometry:
    """Occupied cells and the map's edge grown by a disc of ``radius`` (m) (a 32-gon on the
    circle, see :data:`_QUAD_SEGS`)."""
    walls = shapely.union(snapshot.polygons(), bound_walls(bounds))
    if radius <= 0:
        return walls
    return shapely.buffer(walls, radius, quad_segs=_QUAD_SEGS)


@dataclass
class GridGeodesicMap:
    """Free region and 16-neighbour distance fields of one built map for one robot.

    Attributes
    ----------
    cspace
        Configuration-space obstacles (grown cells and the map's edge), m.
    graph
        The free region with exact ``contains`` and ``visible`` tests (no graph edges).
    free_cells
        ``(ny, nx)`` cells whose centre is in the free region.
    origin, cell
        Grid geometry, m.
    """

    cspace: shapely.Geometry
    graph: VisibilityGraph
    free_cells: BoolArray
    origin: tuple[float, float]
    cell: float
    _goals: dict[tuple[float, float], GridGoalDistances] = field(default_factory=dict)
    _moves: FloatArray | None = field(default=None, repr=False)
    #: What it was built from, so that the next map of the same grid can reuse its work.
    occupied: BoolArray | None = field(default=None, repr=False)
    bounds: tuple[float, float, float, float] | None = None
    radius: float | None = None
    #: The map whose moves are reused, and the cells whose moves are computed afresh.
    _previous: GridGeodesicMap | None = field(default=None, repr=False)
    _redo: BoolArray | None = field(default=None, repr=False)

    @classmethod
    def build(
        cls,
        snapshot: GridSnapshot,
        bounds: tuple[float, float, float, float],
        radius: float,
        previous: GridGeodesicMap | None = None,
    ) -> GridGeodesicMap:
        """The map of ``snapshot`` for a robot of circumradius ``radius`` (m).

        ``previous``: the map of an earlier snapshot of the same grid, if there is one.
        The robot sees a few new cells at a time, and only near them can a cell's free
        state or a move change: the grown walls lie within ``radius`` of the occupied
        cells, and a move stays within two cells of its start. The rest (the free state
        of far cells, and their moves with the exact test of the narrow ones, most of the
        cost) is taken from it; the result is the same as without it.
        """
        cspace = grown_walls(snapshot, bounds, radius)
        raster = grid_raster(snapshot.occupied, snapshot.origin, snapshot.cell, bounds, radius)
        graph = VisibilityGraph.region(cspace, bounds, raster)
        xs, ys = snapshot.centres()
        redo = None
        if previous is not None and previous._same_grid(snapshot, bounds, radius):
            assert previous.occupied is not None
            # Cells within radius + 2 cells of a changed cell (a square, which holds the disc).
            k = int(np.ceil(radius / snapshot.cell)) + 2
            dirty = binary_dilation(
                previous.occupied != snapshot.occupied, structure=np.ones((2 * k + 1,) * 2, bool)
            )
            free = previous.free_cells.copy()
            rows, cols = np.nonzero(dirty)
            free[rows, cols] = shapely.intersects_xy(graph.free, xs[cols], ys[rows])
            if previous._moves is None:  # its moves were never needed: nothing to reuse
                previous = None
            else:  # moves reach two cells from their start
                redo = binary_dilation(dirty, structure=np.ones((5, 5), bool))
        else:
            previous = None
            gx, gy = np.meshgrid(xs, ys)
            free = shapely.intersects_xy(graph.free, gx.ravel(), gy.ravel()).reshape(gx.shape)
        return cls(
            cspace=cspace,
            graph=graph,
            free_cells=free,
            origin=snapshot.origin,
            cell=snapshot.cell,
            occupied=snapshot.occupied,
            bounds=tuple(bounds),  # type: ignore[arg-type]
            radius=float(radius),
            _previous=previous,
            _redo=redo,
        )

    def _same_grid(
        self, snapshot: GridSnapshot, bounds: tuple[float, float, float, float], radius: float
    ) -> bool:
        """Whether ``snapshot`` is of the grid this map was built from, for the same robot."""
        return (
            self.occupied is not None
            and self.occupied.shape == snapshot.occupied.shape
            and tuple(self.origin) == tuple(snapshot.origin)
            and self.cell == snapshot.cell
            and self.bounds == tuple(bounds)
            and self.radius == float(radius)
        )

    # ----------------------------------------------------------------------------- graph
    def _lengths(self) -> FloatArray:
        """``(ny·nx, 8)``: the length of the move from each cell by each offset of
        :data:`_OFFSETS`, m (NaN: not allowed). Taken from the previous map for the cells
        more than two cells from every dirty one, computed afresh for the others."""
        if self._moves is None:
            prev = self._previous
            if prev is None or self._redo is None:
                self._moves = self._move_lengths()
            else:
                self._moves = self._move_lengths(self._redo, prev._lengths())
            # The chain ends here: an older map is not needed again.
            self._previous = self._redo = None
        return self._moves

    def _move_lengths(
        self, starts: BoolArray | None = None, base: FloatArray | None = None
    ) -> FloatArray:
        """Grid moves: a move is allowed when every cell of its bounding box is free, or,
        failing that, when both ends are free and the exact test finds the segment between
        the two centres free (a corridor narrower than two cells, e.g. a diagonal one).
        ``starts``: only the moves from these cells, the others copied from ``base``."""
        free = self.free_cells
        ny, nx = free.shape
        out = np.full((ny * nx, len(_OFFSETS)), np.nan) if base is None else base.copy()
        if starts is not None:
            out[starts.reshape(-1)] = np.nan
        narrow: list[tuple[NDArray[np.int64], NDArray[np.int64], int]] = []
        for k, (dr, dc) in enumerate(_OFFSETS):
            c0, c1 = min(0, dc), max(0, dc)
            h, w = ny - dr, nx - (c1 - c0)
            box = np.ones((h, w), dtype=bool)
            for r in range(dr + 1):
                for c in range(c0, c1 + 1):
                    box &= free[r : r + h, c - c0 : c - c0 + w]
            # ``box`` is indexed by the lower-left corner of the move's bounding box.
            ends = free[0:h, -c0 : -c0 + w] & free[dr : dr + h, dc - c0 : dc - c0 + w]
            if starts is not None:
                box &= starts[0:h, -c0 : -c0 + w]
                ends &= starts[0:h, -c0 : -c0 + w]
            rs, cs = np.nonzero(box)
            out[rs * nx + cs - c0, k] = self.cell * np.hypot(dr, dc)
            rs, cs = np.nonzero(ends & ~box)
            narrow.append((rs * nx + cs - c0, (rs + dr) * nx + cs - c0 + dc, k))
        a = np.concatenate([n[0] for n in narrow])
        if len(a):
            b = np.concatenate([n[1] for n in narrow])
            kk = np.concatenate([np.full(len(n[0]), n[2]) for n in narrow])
            ok = self.graph.visible(self._centre(a), self._centre(b))
            a, b, kk = a[ok], b[ok], kk[ok]
            out[a, kk] = np.linalg.norm(self._centre(a) - self._centre(b), axis=1)
        return out

    def to_goal(self, goal: ArrayLike) -> GridGoalDistances:
        """Distances to ``goal`` (cached per goal), m.

        One Dijkstra (scipy.sparse.csgraph) over the grid's moves, both ways, from the goal.
        The symmetric matrix is assembled row by row from the move lengths (each row's
        neighbours in increasing order, as the canonical CSR of those edges has them), so
        no sort of the millions of edges of a large grid is needed.
        """
        g = np.asarray(goal, dtype=float).reshape(2)
        key = (float(g[0]), float(g[1]))
        hit = self._goals.get(key)
        if hit is not None:
            return hit
        ny, nx = self.free_cells.shape
        n = ny * nx
        # The goal is one more node, joined to the free cells around it that it sees; a goal
        # just inside the grown walls (placed for the exact robot shape) is joined to the
        # free cells next to it, so that the robot can still get as close as it fits.
        near = self._around(g, 2)
        if len(near) and self.graph.contains(g)[0]:
            near = near[self.graph.visible(g, self._centre(near))]
        near = np.sort(near)
        gw = np.maximum(np.linalg.norm(self._centre(near) - g, axis=1), 1e-12)
        mat = _symmetric_matrix(self._lengths(), nx, near, gw)
        dist, pred = dijkstra(mat, directed=True, indices=n, return_predecessors=True)
        hit = GridGoalDistances(self, g, dist[:n].reshape(ny, nx), pred[:n].astype(np.int64))
        self._goals[key] = hit
        while len(self._goals) > 16:
            self._goals.pop(next(iter(self._goals)))
        return hit

    def cell_distances(self, sources: NDArray[np.int64]) -> FloatArray:
        """``(len(sources), ny·nx)``: the distance of every cell centre from each source
        cell (flat indices of free cells), m (inf: unreachable). One Dijkstra per source
        over the same moves as :meth:`to_goal`, not cached (for one-off questions, such as
        the lengths between exploration targets, that must not evict the goals' fields)."""
        n = self.free_cells.size
        src = np.asarray(sources, dtype=np.int64).reshape(-1)
        if len(src) == 0:
            return np.zeros((0, n))
        mat = _symmetric_matrix(self._lengths(), self.free_cells.shape[1], src[:0], np.zeros(0))
        return np.atleast_2d(dijkstra(mat, directed=True, indices=src))[:, :n]

    def length(self, start: ArrayLike, goal: ArrayLike) -> float:
        """Shortest-path length from ``start`` to ``goal``, m (inf when there is none)."""
        return float(self.to_goal(goal).distance(start)[0])

    def path(self, start: ArrayLike, goal: ArrayLike) -> FloatArray | None:
        """Shortest path polyline ``(k, 2)`` from ``start`` to ``goal``, or None."""
        return self.to_goal(goal).path(start)

    # ---------------------------------------------------------------------------- helpers
    def _centre(self, flat: NDArray[np.int64]) -> FloatArray:
        nx = self.free_cells.shape[1]
        r, c = np.divmod(flat, nx)
        return np.column_stack(
            [self.origin[0] + (c + 0.5) * self.cell, self.origin[1] + (r + 0.5) * self.cell]
        )

    def _around(self, p: FloatArray, k: int) -> NDArray[np.int64]:
        """Flat indices of the free cells within ``k`` cells of the cell of ``p``."""
        ny, nx = self.free_cells.shape
        c = int(np.floor((p[0] - self.origin[0]) / self.cell))
        r = int(np.floor((p[1] - self.origin[1]) / self.cell))
        rr, cc = np.mgrid[r - k : r + k + 1, c - k : c + k + 1]
        rr, cc = rr.ravel(), cc.ravel()
        ok = (rr >= 0) & (rr < ny) & (cc >= 0) & (cc < nx)
        rr, cc = rr[ok], cc[ok]
        ok = self.free_cells[rr, cc]
        return (rr[ok] * nx + cc[ok]).astype(np.int64)


@dataclass
class GridGoalDistances:
    """Distances to one goal on a :class:`GridGeodesicMap`.

    Attributes
    ----------
    geo
        The map.
    goal
        The goal, m.
    cell_dist
        ``(ny, nx)`` distance of each cell centre to the goal, m (inf: unreachable).
    pred
        Next cell towards the goal of each cell (the goal node is ``ny·nx``; −9999: none).
    """

    geo: GridGeodesicMap
    goal: FloatArray
    cell_dist: FloatArray
    pred: NDArray[np.int64]

    def distance(self, points: ArrayLike) -> FloatArray:
        """Length of the shortest path from each point to the goal, m (inf if none or not free).

        Bilinear between the four surrounding cell centres when all four are reachable;
        otherwise the best of ``D(c) + |x − c|`` over those that are.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        geo = self.geo
        out = np.full(len(p), np.inf)
        inside = geo.graph.contains(p)
        for i in np.flatnonzero(~inside):
            # Just inside the grown walls (a robot that touches them within rounding): the
            # way out through the free cells next to it.
            near = geo._around(p[i], 1)
            if len(near):
                d = self.cell_dist.reshape(-1)[near] + np.linalg.norm(
                    geo._centre(near) - p[i], axis=1
                )
                out[i] = float(d.min())
        if not inside.any():
            return out
        q = p[inside]
        ny, nx = self.cell_dist.shape
        fx = (q[:, 0] - geo.origin[0]) / geo.cell - 0.5
        fy = (q[:, 1] - geo.origin[1]) / geo.cell - 0.5
        c0 = np.clip(np.floor(fx).astype(np.int64), 0, nx - 2)
        r0 = np.clip(np.floor(fy).astype(np.int64), 0, ny - 2)
        tx = np.clip(fx - c0, 0.0, 1.0)
        ty = np.clip(fy - r0, 0.0, 1.0)
        d = self.cell_dist
        corners = np.stack([d[r0, c0], d[r0, c0 + 1], d[r0 + 1, c0], d[r0 + 1, c0 + 1]], axis=1)
        w = np.stack([(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty], axis=1)
        finite = np.isfinite(corners)
        with np.errstate(invalid="ignore"):
            bil = (np.where(finite, corners, 0.0) * w).sum(axis=1)
        cx = geo.origin[0] + (np.stack([c0, c0 + 1, c0, c0 + 1], axis=1) + 0.5) * geo.cell
        cy = geo.origin[1] + (np.stack([r0, r0, r0 + 1, r0 + 1], axis=1) + 0.5) * geo.cell
        via = np.where(finite, corners + np.hypot(cx - q[:, :1], cy - q[:, 1:]), np.inf)
        res = np.where(finite.all(axis=1), bil, via.min(axis=1))
        # Right next to the goal, the straight line is the answer.
        close = np.linalg.norm(q - self.goal, axis=1) <= 1.5 * geo.cell
        if close.any():
            idx = np.flatnonzero(close)
            vis = geo.graph.visible(q[idx], self.goal)
            res[idx[vis]] = np.linalg.norm(q[idx[vis]] - self.goal, axis=1)
        out[inside] = res
        return out

    def path(self, start: ArrayLike) -> FloatArray | None:
        """The shortest path from ``start`` to the goal as a ``(k, 2)`` polyline, or None."""
        x = np.asarray(start, dtype=float).reshape(2)
        geo = self.geo
        inside = bool(geo.graph.contains(x)[0])
        if inside and geo.graph.visible(x, self.goal)[0]:
            return np.array([x, self.goal])
        near = geo._around(x, 2 if inside else 1)
        if len(near) == 0:
            return None
        cen = geo._centre(near)
        total = self.cell_dist.reshape(-1)[near] + np.linalg.norm(cen - x, axis=1)
        order = np.argsort(total)
        order = order[np.isfinite(total[order])]
        if len(order) == 0:
            return None
        # From just inside the grown walls, straight to the best free cell next to it.
        vis = geo.graph.visible(x, cen[order]) if inside else np.ones(len(order), bool)
        if not vis.any():
            return None
        cur = int(near[order[int(np.argmax(vis))]])
        n_goal = self.cell_dist.size
        chain = [cur]
        while True:
            cur = int(self.pred[cur])
            if cur < 0 or cur == n_goal:
                break
            chain.append(cur)
        pts = np.vstack([x[None], geo._centre(np.array(chain, np.int64)), self.goal[None]])
        return _pull_tight(geo.graph, pts)


def _symmetric_matrix(
    lengths: FloatArray, nx: int, near: NDArray[np.int64], gw: FloatArray
) -> csr_matrix:
    """The ``(n + 1)²`` CSR matrix of the moves both ways, and of the goal (node ``n``)
    joined to the cells ``near`` (sorted) with lengths ``gw``, m, for a Dijkstra from the
    goal (the edges into the goal, which such a search never uses, are left out).

    Row ``s`` holds the moves that end at ``s`` (from ``s − d``, for the offsets' flat steps
    ``d`` in decreasing order), then those that start there (``s + d``, increasing): its
    columns increase, as in the canonical matrix of the same edges.
    """
    n = len(lengths)
    steps = np.array([dr * nx + dc for dr, dc in _OFFSETS], dtype=np.int64)
    up = np.argsort(steps)
    m = len(steps)
    weights = np.empty((n, 2 * m))
    for col, k in enumerate(up[::-1]):
        d = int(steps[k])
        weights[:d, col] = np.nan
        weights[d:, col] = lengths[: n - d, k]
    weights[:, m:] = lengths[:, up]
    mask = np.isfinite(weights)
    offset = np.concatenate([-steps[up[::-1]], steps[up]]).astype(np.int32)
    indices = (np.arange(n, dtype=np.int32)[:, None] + offset[None])[mask]
    indptr = np.zeros(n + 2, dtype=np.int32)
    np.cumsum(mask.sum(axis=1), out=indptr[1 : n + 1])
    indptr[n + 1] = indptr[n] + len(near)
    return csr_matrix(
        (
            np.concatenate([weights[mask], gw]),
            np.concatenate([indices, near.astype(np.int32)]),
            indptr,
        ),
        shape=(n + 1, n + 1),
    )


def _pull_tight(graph: VisibilityGraph, pts: FloatArray, window: int = 64) -> FloatArray:
    """Shortcut a polyline: from each kept point, jump to the farthest point it sees."""
    out = [pts[0]]
    i, m = 0, len(pts) - 1
    while i < m:
        hi = min(i + window, m)
        cand = np.arange(i + 1, hi + 1)
        vis = graph.visible(pts[i], pts[cand])
        j = int(cand[np.flatnonzero(vis)[-1]]) if vis.any() else i + 1
        out.append(pts[j])
        i = j
    return np.array(out)
