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
* Arbitrary points interpolate the field bilinearly between the four surrounding cells;
  beside the grown walls (not all four free), the best of ``D(c) + |x − c|`` over the free
  cells within two cells that the point sees.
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

#: (the previous moves' token, cells, offsets, previous lengths): see ``_changes``.
_Changes = tuple[object, NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]

#: Half of the 16-neighbourhood: (row, column) offsets; the others are their opposites.
_OFFSETS = ((0, 1), (1, -1), (1, 0), (1, 1), (1, -2), (1, 2), (2, -1), (2, 1))
#: Quadrant segments of the buffer that grows the walls by the robot's disc: a 32-gon with
#: its vertices on the circle, which contains a disc robot given as a polygon of at most 32
#: vertices on the same circle (the built-in discs are 16-gons), so the growth is never too
#: small for it; for other shapes it can be smaller by at most 0.5 % of the radius.
_QUAD_SEGS = 8
#: Walls of at most this many parts are grown in one buffer (see :func:`grown_walls`).
_BUFFER_PARTS_TOGETHER = 2000


def grown_walls(
    snapshot: GridSnapshot, bounds: tuple[float, float, float, float], radius: float
) -> shapely.Geometry:
    """Occupied cells and the map's edge grown by a disc of ``radius`` (m) (a 32-gon on the
    circle, see :data:`_QUAD_SEGS`)."""
    walls = shapely.union(snapshot.polygons(), bound_walls(bounds))
    if radius <= 0:
        return walls
    parts = shapely.get_parts(walls)
    if len(parts) <= _BUFFER_PARTS_TOGETHER:
        return shapely.buffer(walls, radius, quad_segs=_QUAD_SEGS)
    # Walls in many parts (a map with thousands of scattered blocked cells): each part
    # grown alone, then united (cascaded). The same region, and the same polygon up to
    # the order of its vertices (``shapely.normalize`` of both is equal, tested), 2.5×
    # faster with 26,000 parts (3.2 s against 8.0 s on a 512 × 512 map with 10 % of its
    # cells blocked at random), where GEOS grows all their offset curves in one overlay;
    # on a few large parts it is slower, so those are grown together.
    return shapely.union_all(shapely.buffer(parts, radius, quad_segs=_QUAD_SEGS))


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
    #: The previous map's moves and goal fields, from which :meth:`to_goal` repairs the
    #: first field it is asked for (then dropped).
    _prior: dict[tuple[float, float], GridGoalDistances] | None = field(default=None, repr=False)
    #: The CSR layout of the moves (shared along a chain of maps of the same grid).
    _layout: _MoveLayout | None = field(default=None, repr=False)
    #: Identifies the values of ``_moves`` (a new token whenever they are computed).
    _moves_token: object | None = field(default=None, repr=False)
    #: The previous map's moves token, the (cell, offset) pairs whose move differs from
    #: them, and their previous lengths (NaN: not allowed).
    _changes: _Changes | None = field(default=None, repr=False)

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
        same = previous is not None and previous._same_grid(snapshot, bounds, radius)
        changed = None
        if same:
            assert previous is not None and previous.occupied is not None
            changed = previous.occupied != snapshot.occupied
        raster = grid_raster(
            snapshot.occupied,
            snapshot.origin,
            snapshot.cell,
            bounds,
            radius,
            previous.graph.raster if same and previous is not None else None,
            changed,
        )
        graph = VisibilityGraph.region(cspace, bounds, raster)
        xs, ys = snapshot.centres()
        redo = None
        if same and previous is not None and changed is not None:
            # Cells within radius + 2 cells of a changed cell (a square, which holds the disc).
            k = int(np.ceil(radius / snapshot.cell)) + 2
            dirty = _square_dilation(changed, k)
            free = previous.free_cells.copy()
            rows, cols = np.nonzero(dirty)
            free[rows, cols] = shapely.intersects_xy(graph.free, xs[cols], ys[rows])
            if previous._moves is None:  # its moves were never needed: nothing to reuse
                previous = None
            else:  # moves reach two cells from their start
                redo = _square_dilation(dirty, 2)
        else:
            previous = None
            gx, gy = np.meshgrid(xs, ys)
            free = shapely.intersects_xy(graph.free, gx.ravel(), gy.ravel()).reshape(gx.shape)
        layout = None
        if previous is not None:
            layout = previous._layout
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
            _layout=layout,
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
        more than two cells from every dirty one, computed afresh for the others.

        The previous map's array is taken over and updated in place (on a large grid a
        copy of it costs more than the update: the previous map recomputes its own if it
        is ever asked again)."""
        if self._moves is None:
            prev = self._previous
            if prev is None or self._redo is None:
                self._moves = self._move_lengths()
            else:
                base, token = prev._lengths(), prev._moves_token
                redo = np.flatnonzero(self._redo.reshape(-1))
                old = base[redo]  # (a copy: fancy indexing)
                prev._moves = prev._moves_token = None
                self._moves = self._move_lengths(self._redo, base)
                # The moves that differ from the previous map's (only moves from the
                # recomputed cells can): for the matrix and the repair of the fields.
                new = self._moves[redo]
                differ = np.isfinite(old) != np.isfinite(new)
                differ |= np.isfinite(old) & np.isfinite(new) & (old != new)
                r, k = np.nonzero(differ)
                self._changes = (token, redo[r], k, old[r, k])
                if prev._goals:
                    self._prior = dict(prev._goals)
            self._moves_token = object()
            # The chain ends here: an older map is not needed again.
            self._previous = self._redo = None
        return self._moves

    def _move_lengths(
        self, starts: BoolArray | None = None, base: FloatArray | None = None
    ) -> FloatArray:
        """Grid moves: a move is allowed when every cell of its bounding box is free, or,
        failing that, when both ends are free and the exact test finds the segment between
        the two centres free (a corridor narrower than two cells, e.g. a diagonal one).
        ``starts``: only the moves from these cells, the others kept from ``base``, which
        is updated in place and returned (only the window of rows and columns that holds
        ``starts`` is looked at)."""
        free = self.free_cells
        ny, nx = free.shape
        out = np.full((ny * nx, len(_OFFSETS)), np.nan) if base is None else base
        r_lo, r_hi, c_lo, c_hi = 0, ny, 0, nx
        if starts is not None:
            rows, cols = np.nonzero(starts)
            if len(rows) == 0:
                return out
            r_lo, r_hi = int(rows.min()), int(rows.max()) + 1
            c_lo, c_hi = int(cols.min()), int(cols.max()) + 1
            out[rows * nx + cols] = np.nan
        narrow: list[tuple[NDArray[np.int64], NDArray[np.int64], int]] = []
        for k, (dr, dc) in enumerate(_OFFSETS):
            c0, c1 = min(0, dc), max(0, dc)
            # Moves are indexed by the lower-left corner (row, column) of their bounding
            # box: corners of the start window's moves that stay on the grid.
            ra, rb = r_lo, min(r_hi, ny - dr)
            ca, cb = max(c_lo + c0, 0), min(c_hi + c0, nx - (c1 - c0))
            h, w = rb - ra, cb - ca
            if h <= 0 or w <= 0:
                continue
            box = np.ones((h, w), dtype=bool)
            for r in range(dr + 1):
                for c in range(c0, c1 + 1):
                    box &= free[ra + r : ra + r + h, ca + c - c0 : ca + c - c0 + w]
            s0 = ca - c0  # the start's column for corner column ca
            ends = (
                free[ra : ra + h, s0 : s0 + w] & free[ra + dr : ra + dr + h, s0 + dc : s0 + dc + w]
            )
            if starts is not None:
                box &= starts[ra : ra + h, s0 : s0 + w]
                ends &= starts[ra : ra + h, s0 : s0 + w]
            rs, cs = np.nonzero(box)
            out[(ra + rs) * nx + s0 + cs, k] = self.cell * np.hypot(dr, dc)
            rs, cs = np.nonzero(ends & ~box)
            narrow.append(((ra + rs) * nx + s0 + cs, (ra + rs + dr) * nx + s0 + cs + dc, k))
        if not narrow:
            return out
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

        One Dijkstra (scipy.sparse.csgraph) over the grid's moves, both ways, from the goal,
        on a matrix of fixed layout (:class:`_MoveLayout`). A map built from the previous
        one repairs the previous field of the same goal instead where it can
        (:func:`_repaired`): only the cells whose path used a move no longer allowed are
        searched again.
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
        lengths = self._lengths()
        mat = self._matrix(lengths, near, gw)
        hit = None
        if self._prior is not None:
            before = self._prior.get(key)
            if before is not None:
                assert self._changes is not None
                hit = _repaired(self, before, self._changes, lengths, near, gw)
        if hit is None:
            dist, pred = dijkstra(mat, directed=True, indices=n, return_predecessors=True)
            hit = GridGoalDistances(
                self, g, dist[:n].reshape(ny, nx), pred[:n].astype(np.int64), near, gw
            )
        # The previous map is let go (it would otherwise keep its own predecessors alive).
        self._prior = self._changes = None
        self._goals[key] = hit
        while len(self._goals) > 16:
            self._goals.pop(next(iter(self._goals)))
        return hit

    def _matrix(self, lengths: FloatArray, near: NDArray[np.int64], gw: FloatArray) -> csr_matrix:
        """The moves both ways and the goal's edges as a CSR matrix (see :class:`_MoveLayout`)."""
        ny, nx = self.free_cells.shape
        if self._layout is None or self._layout.n != ny * nx or self._layout.nx != nx:
            self._layout = _MoveLayout(ny * nx, nx)
        return self._layout.matrix(lengths, self._moves_token, near, gw, self._changes)

    def cell_distances(self, sources: NDArray[np.int64]) -> FloatArray:
        """``(len(sources), ny·nx)``: the distance of every cell centre from each source
        cell (flat indices of free cells), m (inf: unreachable). One Dijkstra per source
        over the same moves as :meth:`to_goal`, not cached (for one-off questions, such as
        the lengths between exploration targets, that must not evict the goals' fields)."""
        n = self.free_cells.size
        src = np.asarray(sources, dtype=np.int64).reshape(-1)
        if len(src) == 0:
            return np.zeros((0, n))
        mat = self._matrix(self._lengths(), src[:0], np.zeros(0))
        return np.atleast_2d(dijkstra(mat, directed=True, indices=src))[:, :n]

    def length(self, start: ArrayLike, goal: ArrayLike) -> float:
        """Shortest-path length from ``start`` to ``goal``, m (inf when there is none)."""
        return float(self.to_goal(goal).distance(start)[0])

    def path(
        self, start: ArrayLike, goal: ArrayLike, start_only: bool | int = False
    ) -> FloatArray | None:
        """Shortest path polyline ``(k, 2)`` from ``start`` to ``goal``, or None; with
        ``start_only``, only its beginning (see :meth:`GridGoalDistances.path`)."""
        return self.to_goal(goal).path(start, start_only)

    # ---------------------------------------------------------------------------- helpers
    def _centre(self, flat: NDArray[np.int64]) -> FloatArray:
        nx = self.free_cells.shape[1]
        r, c = np.divmod(flat, nx)
        return np.column_stack(
            [self.origin[0] + (c + 0.5) * self.cell, self.origin[1] + (r + 0.5) * self.cell]
        )

    def _around(self, p: FloatArray, k: int) -> NDArray[np.int64]:
        """Flat indices of the free cells within ``k`` cells of the cell of ``p``."""
        rr, cc, ok = self._blocks(np.asarray(p, dtype=float).reshape(1, 2), k)
        return (rr[0, ok[0]] * self.free_cells.shape[1] + cc[0, ok[0]]).astype(np.int64)

    def _blocks(
        self, pts: FloatArray, k: int
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], BoolArray]:
        """The ``(2k + 1)²`` cells about the cell of each point ``(n, 2)`` (m), row by row:
        their rows and columns ``(n, (2k + 1)²)`` (clipped into the grid) and whether each
        is in the grid and free."""
        ny, nx = self.free_cells.shape
        col = np.floor((pts[:, 0] - self.origin[0]) / self.cell).astype(np.int64)
        row = np.floor((pts[:, 1] - self.origin[1]) / self.cell).astype(np.int64)
        dr, dc = np.mgrid[-k : k + 1, -k : k + 1]
        rr = row[:, None] + dr.reshape(1, -1)
        cc = col[:, None] + dc.reshape(1, -1)
        ok = (rr >= 0) & (rr < ny) & (cc >= 0) & (cc < nx)
        rr, cc = np.where(ok, rr, 0), np.where(ok, cc, 0)
        return rr, cc, ok & self.free_cells[rr, cc]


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
    near, gw
        The cells joined to the goal and the lengths of those edges, m.
    repaired
        Whether the field was repaired from the previous map's (:func:`_repaired`) rather
        than computed by a Dijkstra over the whole grid.
    next_bends
        The bend after each bend found so far (:func:`_bends_beyond`), by the bend's
        coordinates' bytes; None: the goal comes next, or no way on. It depends on the
        map and the goal alone, so it lives as long as the field.
    """

    geo: GridGeodesicMap
    goal: FloatArray
    cell_dist: FloatArray
    pred: NDArray[np.int64]
    near: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    gw: FloatArray = field(default_factory=lambda: np.zeros(0))
    repaired: bool = False
    next_bends: dict[bytes, FloatArray | None] = field(
        default_factory=dict, repr=False, compare=False
    )

    def distance(self, points: ArrayLike) -> FloatArray:
        """Length of the shortest path from each point to the goal, m (inf if none or not free).

        Bilinear between the four surrounding cell centres when all four are reachable;
        otherwise the best of ``D(c) + |x − c|`` over those that are and over the free cells
        within two cells that ``x`` sees (:meth:`_through_neighbours`).
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        geo = self.geo
        out = np.full(len(p), np.inf)
        inside = geo.graph.contains(p)
        walled = np.flatnonzero(~inside)
        if len(walled):
            # Just inside the grown walls (a robot that touches them within rounding): the
            # way out through the free cells next to it, all such points at once (a
            # lookahead's window asks for thousands of them).
            rr, cc, ok = geo._blocks(p[walled], 1)
            cen = np.stack(
                [geo.origin[0] + (cc + 0.5) * geo.cell, geo.origin[1] + (rr + 0.5) * geo.cell],
                axis=-1,
            )
            d = self.cell_dist[rr, cc] + np.linalg.norm(cen - p[walled][:, None, :], axis=-1)
            out[walled] = np.where(ok, d, np.inf).min(axis=1)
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
        partial = np.flatnonzero(~finite.all(axis=1))
        if len(partial):
            res[partial] = self._through_neighbours(q[partial], res[partial])
        # Right next to the goal, the straight line is the answer.
        close = np.linalg.norm(q - self.goal, axis=1) <= 1.5 * geo.cell
        if close.any():
            idx = np.flatnonzero(close)
            vis = geo.graph.visible(q[idx], self.goal)
            res[idx[vis]] = np.linalg.norm(q[idx[vis]] - self.goal, axis=1)
        out[inside] = res
        return out

    def _through_neighbours(self, q: FloatArray, best: FloatArray) -> FloatArray:
        """``best`` (m) lowered to ``D(c) + |q − c|`` for the free cells ``c`` within two
        cells of each point of ``q`` that it sees, where that is shorter.

        For a point whose four surrounding cell centres are not all free (beside grown
        walls): on a cluttered map the way on may pass through a gap that holds no free
        cell centre, so the free corners alone can all lie behind the point; the robot
        then finds every step forward worse than standing and stays (measured: a 512 ×
        512 map with 10 % of its cells blocked, problem 1, stuck 44 m from its goal). The
        cells it sees one ring farther include those beyond the gap, as :meth:`path` takes
        them."""
        geo = self.geo
        rr, cc, ok = geo._blocks(q, 2)  # (the cells of ``_around(x, 2)``, for every point)
        cx = geo.origin[0] + (cc + 0.5) * geo.cell
        cy = geo.origin[1] + (rr + 0.5) * geo.cell
        ex, ey = cx - q[:, :1], cy - q[:, 1:]
        total = self.cell_dist[rr, cc] + np.sqrt(ex * ex + ey * ey)  # (as np.linalg.norm)
        i, j = np.nonzero(ok & np.isfinite(total) & (total < best[:, None] - 1e-12))
        out = best.copy()
        if len(i) == 0:
            return out
        seen = geo.graph.visible(q[i], np.column_stack([cx[i, j], cy[i, j]]))
        np.minimum.at(out, i[seen], total[i, j][seen])
        return out

    def path(self, start: ArrayLike, start_only: bool | int = False) -> FloatArray | None:
        """The shortest path from ``start`` to the goal as a ``(k, 2)`` polyline, or None.

        ``start_only``: only its vertices up to the first one more than 1 mm from
        ``start`` (an integer ``n``: up to the ``n``-th such vertex), then the goal (the
        same vertices as the whole path's, which is pulled tight greedily from its start;
        a planner that steers for the next vertex needs no more, and on a cluttered map
        pulling the rest tight cost 0.1-0.2 s a step).
        """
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
        n_far = int(start_only)
        return _pull_tight(geo.graph, pts, first_far=_FAR if n_far else None, far_count=n_far)


#: A way's vertex nearer than this to its start (m) is the start again (a robot just
#: inside the grown walls leaves by a cell centre next to it).
_FAR = 1e-3


def _far_vertices(way: FloatArray) -> list[FloatArray]:
    """The vertices of ``way`` after its start farther than :data:`_FAR` from it, m."""
    start = np.asarray(way[0], dtype=float)
    return [np.asarray(v, dtype=float) for v in way[1:] if np.hypot(*(v - start)) > _FAR]


@dataclass(frozen=True)
class ViaCorner:
    """Distances to the goal through the next corner of the way, where it is in sight.

    A 16-neighbour field overestimates a length by up to 2.7 %, and by how much depends on
    its direction, so a robot that ranks its next positions by the field alone drifts
    toward the grid's directions (measured: path / exact geodesic 1.020-1.024 at the
    median on the 512 × 512 maps). The way from the robot pulled tight
    (:meth:`GridGoalDistances.path`) bends at cell centres near the corners the exact
    geodesic bends at, and :func:`first_bend` finds the first of those corners; from any
    point that sees it, ``corner``, the length on is taken as ``|x − corner| +
    D(corner)``, the same for every such point up to the straight part, so the ranking
    among them is that of the exact geodesic through that corner. Points that do not see
    it keep the field's value. Never below the straight distance to the goal
    (``D(corner) ≥ |corner − goal|``), so that stays a valid bound for a lazy search.

    A corner within :data:`BEYOND_REACH` of the robot is followed by the way's next bends,
    up to that far along it (``beyond``): a point that sees one of them takes ``|x − c_k| +
    D_k`` where it is shorter than the value above, where ``D_k`` is ``D(corner)`` less the
    way from ``corner`` to ``c_k``. Without them, a point past the corner, which still sees
    it, is ranked as if it had to go back to it, so the robot is drawn onto the corner
    itself and stops there; where the corner is one vertex of a wall's end grown round by
    the robot's disc, whose next vertex is a few centimetres on, it crept round the arc at
    that step's length (`maze512-4-0` problem 119 under lidar: 29.6 s for 21.7 m, 21.95
    s with them). Every ``|x − c_k| + D_k`` is the length of a way (``c_k`` seen from ``x``,
    then the way's own segments), so the shortest is the tightest of them; past the corner,
    where it is out of sight, the field's value may be lower still (the field may go another
    way, or round the corner in the grid's directions, up to 2.7 % long).

    Attributes
    ----------
    field
        The grid field.
    corner
        The first bend of the way from the robot (the goal if it is in sight), m.
    corner_dist
        The field's distance of ``corner`` to the goal, m.
    beyond
        ``(k, 2)`` the way's next bends after ``corner`` within :data:`BEYOND_REACH` of the
        robot along it (empty when ``corner`` is farther than that), m.
    beyond_dist
        ``(k,)`` their distances to the goal, ``D_k``, m.
    """

    field: GridGoalDistances
    corner: FloatArray
    corner_dist: float
    beyond: FloatArray = field(default_factory=lambda: np.empty((0, 2)))
    beyond_dist: FloatArray = field(default_factory=lambda: np.empty(0))

    @classmethod
    def of(cls, field: GridGoalDistances, way: FloatArray | None) -> GridGoalDistances | ViaCorner:
        """``field`` through the first bend of ``way`` (a polyline from the robot to the
        goal, m, as :meth:`GridGoalDistances.path` gives it; best with ``start_only=2``,
        whose second vertex saves pulling it tight again), or ``field`` itself when there
        is no way."""
        if way is None or len(way) < 2:
            return field
        start = np.asarray(way[0], dtype=float)
        corner = _bend_of_way(field, way)
        if corner is None or np.linalg.norm(corner - field.goal) <= 1e-12:
            return cls(field, field.goal.copy(), 0.0)
        d = float(field.distance(corner[None])[0])
        if not np.isfinite(d):
            return field
        beyond, beyond_dist = _bends_beyond(field, start, corner, d)
        return cls(field, corner, d, beyond, beyond_dist)

    def distance(self, points: ArrayLike) -> FloatArray:
        """Length of the way from each point to the goal, m (inf if none or not free)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        out = self.field.distance(p)
        idx = np.flatnonzero(np.isfinite(out))
        if not len(idx):
            return out
        # Every point against the corner and the bends beyond at once (one query: they
        # are near each other, and a query's cost is most of all its region's).
        targets = np.vstack([self.corner[None], self.beyond])
        seen = self.field.geo.graph.visible(
            np.repeat(p[idx], len(targets), axis=0), np.tile(targets, (len(idx), 1))
        ).reshape(len(idx), len(targets))
        through = np.linalg.norm(p[idx, None, :] - targets[None], axis=2)
        through += np.concatenate([[self.corner_dist], self.beyond_dist])[None]
        val = out[idx]
        val[seen[:, 0]] = through[seen[:, 0], 0]
        if len(self.beyond):
            # then the bends beyond, where seen and shorter
            val = np.minimum(val, np.where(seen[:, 1:], through[:, 1:], np.inf).min(axis=1))
        out[idx] = val
        return out


#: How far along the way from the robot :class:`ViaCorner` follows the bends after a
#: near corner, m (two steps of 0.25 m at 1 m/s, and some).
BEYOND_REACH = 0.6
#: The most bends it follows after the corner.
BEYOND_BENDS = 16
#: Of the bends it follows, it keeps those this far apart along the way, m (the
#: vertices of a grown wall's round end are a few centimetres apart: a point that sees a
#: skipped one still sees the way on through a kept one, if less tightly).
BEYOND_SPACING = 0.15


def _bends_beyond(
    field: GridGoalDistances, start: FloatArray, corner: FloatArray, corner_dist: float
) -> tuple[FloatArray, FloatArray]:
    """The way's bends after ``corner`` (m) and their distances to the goal (m), up to
    the first one at least :data:`BEYOND_REACH` along the way from ``start`` (see
    :class:`ViaCorner`)."""
    along = last = float(np.hypot(*(corner - start)))
    pts: list[FloatArray] = []
    dists: list[float] = []
    at, d = corner, corner_dist
    while along < BEYOND_REACH and len(pts) < BEYOND_BENDS:
        key = at.tobytes()
        if key not in field.next_bends:
            field.next_bends[key] = _next_bend(field, at)
        nxt = field.next_bends[key]
        if nxt is None:
            break
        step = float(np.hypot(*(nxt - at)))
        if step <= _FAR:
            break
        along += step
        d -= step
        at = nxt
        if pts and along - last < BEYOND_SPACING and along < BEYOND_REACH:
            continue
        last = along
        pts.append(nxt)
        dists.append(max(d, float(np.hypot(*(nxt - field.goal)))))
    if not pts:
        return np.empty((0, 2)), np.empty(0)
    return np.array(pts), np.array(dists)


def _next_bend(field: GridGoalDistances, at: FloatArray) -> FloatArray | None:
    """The first bend of the way from the bend ``at`` (m), or None if the goal is there
    or no way goes on."""
    if np.linalg.norm(at - field.goal) <= 1e-12:
        return None
    way = field.path(at, start_only=2)
    return None if way is None else _bend_of_way(field, way)


def _bend_of_way(field: GridGoalDistances, way: FloatArray) -> FloatArray | None:
    """The first bend (:func:`first_bend`) of ``way``, a polyline from its start to the
    goal (m, as :meth:`GridGoalDistances.path` gives it; best with ``start_only=2``, whose
    second vertex saves pulling it tight again), or None when no vertex of it is farther
    than :data:`_FAR` from the start."""
    start = np.asarray(way[0], dtype=float)
    ahead = _far_vertices(way)
    if not ahead:
        return None
    after = ahead[1] if len(ahead) > 1 else None
    if after is not None and len(ahead) == 2:
        # A way cut short ends with the goal, whether the vertex before sees it or
        # not (with ``start_only=2`` it is the whole way's: the goal is appended early
        # only after a second far vertex; with ``start_only=True`` it may not be).
        if not field.geo.graph.visible(ahead[0], after)[0]:
            after = None
    return first_bend(field, start, ahead[0], after)


def first_bend(
    field: GridGoalDistances,
    start: FloatArray,
    vertex: FloatArray,
    after: FloatArray | None = None,
    tries: int = 8,
) -> FloatArray:
    """The corner where the shortest way from ``start`` first bends, m, from the first
    vertex ``vertex`` of the way pulled tight (:meth:`GridGoalDistances.path`: a cell
    centre, up to a cell off the corner it turns at, or short of it) and the vertex
    ``after`` it (pulled tight from ``vertex`` when not given).

    The taut way in the same homotopy goes around every wall inside the triangle
    ``start, vertex, after`` on ``vertex``'s side: its first bend is the wall vertex inside
    it seen from ``start`` at the widest angle from ``after`` (the nearest of those in
    line). If no wall vertex lies inside, ``start`` sees ``after``, which becomes the
    vertex (at most ``tries`` times; the goal ends it)."""
    graph = field.geo.graph
    for _ in range(tries):
        if np.linalg.norm(vertex - field.goal) <= 1e-12:
            return vertex
        if after is None:
            nxt = field.path(vertex, start_only=True)
            far = [] if nxt is None else _far_vertices(nxt)
            if not far:
                return vertex
            after = far[0]
        e, f = after - start, vertex - start
        side = float(np.sign(e[0] * f[1] - e[1] * f[0]))
        if side != 0:
            tri = np.array([start, vertex, after])
            region, _ = graph.region_within(tri, tri)
            pts = shapely.get_coordinates(shapely.boundary(region))
            # Strictly inside the triangle: on the inner side of each of its edges in
            # turn (the triangle start, vertex, after turns against ``side``).
            inside = np.ones(len(pts), dtype=bool)
            for a, b in ((start, vertex), (vertex, after), (after, start)):
                ab, ap = b - a, pts - a
                inside &= -side * (ab[0] * ap[:, 1] - ab[1] * ap[:, 0]) > 1e-9
            cand = pts[inside]
            if len(cand):
                rel = cand - start
                # The angle from ``after`` toward ``vertex``'s side; the distance for ties.
                ang = side * np.arctan2(e[0] * rel[:, 1] - e[1] * rel[:, 0], rel @ e)
                far = np.hypot(rel[:, 0], rel[:, 1])
                return cand[int(np.lexsort((far, -np.round(ang, 12)))[0])]
        vertex, after = after, None
    return vertex


#: Slots of the goal's row: the cells within two cells of the goal's (5 × 5).
_GOAL_SLOTS = 25


class _MoveLayout:
    """A fixed CSR layout of a grid's moves, both ways, and the goal's edges, for a
    Dijkstra from the goal (node ``n``; the edges into it, which such a search never uses,
    are left out).

    Row ``s`` has one slot per move that ends at ``s`` (from ``s − d``, for the offsets'
    flat steps ``d`` in decreasing order), then one per move that starts there (``s + d``,
    increasing), whether the move is allowed or not: a move not allowed has length inf,
    which the Dijkstra never relaxes, and a slot off the grid points at ``s`` itself. The
    allowed moves of each row come in increasing column order, as in the canonical matrix
    of the same edges, so the search visits them in the same order as on that matrix.
    Because the indices never change, a map of the same grid only writes the lengths into
    one reused buffer: no matrix of millions of edges is assembled (its fresh memory cost
    hundreds of ms per map on the large maps, most of it page faults).

    The buffer is shared by every map of a chain: a matrix returned by :meth:`matrix` is
    valid until the next call (each caller runs its Dijkstra at once).
    """

    def __init__(self, n: int, nx: int):
        self.n, self.nx = n, nx
        steps = np.array([dr * nx + dc for dr, dc in _OFFSETS], dtype=np.int64)
        self.up = np.argsort(steps)
        self.steps = steps
        m = len(steps)
        offset = np.concatenate([-steps[self.up[::-1]], steps[self.up]]).astype(np.int32)
        moves = n * 2 * m
        self.end = moves + _GOAL_SLOTS  # the matrix's entries end here
        # Beyond them, the row of a source (node n + 1) for repairs: one slot per cell.
        self.indices = np.empty(self.end + n, dtype=np.int32)
        self.cols = self.indices[:moves].reshape(n, 2 * m)  # (n, 2m), a view
        rows = np.arange(n, dtype=np.int32)[:, None]
        np.add(rows, offset[None], out=self.cols)
        np.copyto(self.cols, rows, where=(self.cols < 0) | (self.cols >= n))
        self.indptr = np.arange(n + 2, dtype=np.int32) * (2 * m)
        self.indptr[n + 1] = self.end
        self.data = np.empty(self.end + n)
        self.weights = self.data[:moves].reshape(n, 2 * m)  # a view of the buffer
        self.indices[self.end :] = n + 1  # unused source slots: a loop, never relaxed
        self.data[self.end :] = np.inf
        #: Position of each offset among the increasing steps (its slot in a row's half).
        self.slot_of = np.argsort(self.up)
        #: The token of the lengths whose values the buffer holds.
        self.written: object | None = None

    def matrix(
        self,
        lengths: FloatArray,
        token: object,
        near: NDArray[np.int64],
        gw: FloatArray,
        changes: _Changes | None = None,
    ) -> csr_matrix:
        """The ``(n + 1)²`` matrix of ``lengths`` (:meth:`GridGeodesicMap._lengths`; NaN:
        not allowed) and of the goal joined to the cells ``near`` (sorted) by ``gw``, m.

        ``token`` identifies the values of ``lengths``; ``changes`` (see
        ``GridGeodesicMap._changes``) the previous lengths' token and the moves that
        differ from them. When the buffer holds those previous lengths, only the two slots
        of each changed move are written (a few hundred instead of millions)."""
        n, m = self.n, len(self.steps)
        w = self.weights
        if token is not None and self.written is token:
            pass  # the buffer holds these lengths already
        elif changes is not None and self.written is changes[0]:
            _, rows, ks, _ = changes
            val = lengths[rows, ks]
            val = np.where(np.isnan(val), np.inf, val)
            w[rows, m + self.slot_of[ks]] = val  # the move from the cell
            w[rows + self.steps[ks], m - 1 - self.slot_of[ks]] = val  # and into its end
        else:
            for col, k in enumerate(self.up[::-1]):
                d = int(self.steps[k])
                w[:d, col] = np.inf
                w[d:, col] = lengths[: n - d, k]
            w[:, m:] = lengths[:, self.up]
            np.copyto(w, np.inf, where=np.isnan(w))
        self.written = token
        if len(near) > _GOAL_SLOTS:  # (never for the 5 × 5 cells about the goal)
            raise ValueError(f"at most {_GOAL_SLOTS} goal edges, got {len(near)}")
        tail = slice(self.end - _GOAL_SLOTS, self.end)
        self.indices[tail] = n  # unused slots: a loop at the goal, never relaxed
        self.indices[tail][: len(near)] = near
        self.data[tail] = np.inf
        self.data[tail][: len(near)] = gw
        return csr_matrix(
            (self.data[: self.end], self.indices[: self.end], self.indptr),
            shape=(n + 1, n + 1),
            copy=False,
        )

    def search_within(
        self, region: NDArray[np.int64], inside: BoolArray, seeds: FloatArray
    ) -> tuple[FloatArray, NDArray[np.int32]]:
        """A Dijkstra over the cells ``region`` only (``inside``: the same as a mask of
        all cells), from a source joined to each region cell by ``seeds`` (m; inf: not
        joined), on the moves last written by :meth:`matrix`.

        The moves that leave the region are cut (set to inf) for the search and restored
        after it, and the source is node ``n + 1``, whose row has a slot for every cell:
        the search never leaves the region, so it costs what the region holds, not the
        grid. Returns the distances and predecessors of all ``n + 2`` nodes (inf and
        −9999 outside the region; a predecessor ``n + 1`` is the source)."""
        n = self.n
        w = self.weights[region]
        leave = ~inside[self.cols[region]] & np.isfinite(w)
        rr, jj = np.nonzero(leave)
        saved = w[rr, jj]
        src = np.flatnonzero(np.isfinite(seeds))
        slots = slice(self.end, self.end + len(src))
        try:
            self.weights[region[rr], jj] = np.inf
            self.indices[slots] = region[src]
            self.data[slots] = seeds[src]
            indptr = np.append(self.indptr, self.end + n)
            mat = csr_matrix((self.data, self.indices, indptr), shape=(n + 2, n + 2), copy=False)
            dist, pred = dijkstra(mat, directed=True, indices=n + 1, return_predecessors=True)
        finally:
            self.weights[region[rr], jj] = saved
            self.indices[slots] = n + 1
            self.data[slots] = np.inf
        return dist, pred

    def edges_of(self, rows: NDArray[np.int64]) -> tuple[NDArray[np.int32], FloatArray]:
        """The neighbour columns and lengths (inf: no move) of each row ``(len(rows), 2m)``,
        as last written by :meth:`matrix`."""
        return self.cols[rows], self.weights[rows]


#: Repair a field only when the cells whose distance may change are at most this share
#: of the grid: beyond it, one Dijkstra over the whole grid costs no more than the repair.
_REPAIR_SHARE = 0.3


def _repaired(
    geo: GridGeodesicMap,
    before: GridGoalDistances,
    changes: _Changes,
    lengths: FloatArray,
    near: NDArray[np.int64],
    gw: FloatArray,
) -> GridGoalDistances | None:
    """The goal's field on ``geo`` repaired from the previous map's field ``before``, or
    None when a whole Dijkstra is needed (the goal's edges changed, a new move shortens
    some path, or most of the grid is affected).

    Exact (the shortest distances of the new moves): the moves that the new map no longer
    allows change only the distances of the cells whose path to the goal used one of them
    (the subtrees of the shortest-path tree below the removed tree edges, found by pointer
    jumping); those are recomputed by one Dijkstra restricted to them
    (:meth:`_MoveLayout.search_within`), from a source joined to each by its best move
    from an unaffected neighbour (whose distance stands).
    The result is then checked against every move at the changed cells and at the rim of
    the affected ones (``D(a) ≤ D(b) + |ab|`` both ways; the moves within the region were
    relaxed by its search, those outside it kept): with every move satisfied and every distance
    realised by its predecessor chain, the distances are the shortest; a violation (a new
    move that shortens a path) falls back to the whole Dijkstra. Distances agree with a
    fresh build to rounding (the sums may run along another of several equal paths).
    """
    if not (np.array_equal(before.near, near) and np.array_equal(before.gw, gw)):
        return None
    ny, nx = geo.free_cells.shape
    n = ny * nx
    layout = geo._layout
    assert layout is not None
    _, rows, ks, old = changes
    dist = np.append(before.cell_dist.reshape(-1), 0.0)  # (n + 1): the goal is node n
    pred = before.pred
    if len(rows) == 0:
        return GridGoalDistances(geo, before.goal, before.cell_dist, before.pred, near, gw, True)
    a = rows.astype(np.int64)
    b = a + layout.steps[ks]
    removed = np.isfinite(old) & ~np.isfinite(lengths[rows, ks])
    # Removed tree edges: the cell whose predecessor was the other end loses its path.
    ra, rb = a[removed], b[removed]
    roots = np.concatenate([ra[pred[ra] == rb], rb[pred[rb] == ra]])
    affected = np.zeros(n + 1, dtype=bool)
    if len(roots):
        affected[roots] = True
        parent = np.where(pred >= 0, pred, n)
        parent = np.append(parent, n)
        # Pointer jumping: after round j, affected covers the first 2^j ancestors.
        while True:
            grown = affected | affected[parent]
            parent = parent[parent]
            if np.array_equal(grown, affected) and np.all(parent == n):
                break
            affected = grown
        affected[n] = False
    idx = np.flatnonzero(affected[:n])
    if len(idx) > _REPAIR_SHARE * n:
        return None
    new_dist = dist.copy()
    new_pred = pred.copy()
    rim = idx[:0]
    if len(idx):
        nb, w = layout.edges_of(idx)
        outside = ~affected[nb]
        # The affected cells with a move to an unaffected one: the region's rim.
        rim = idx[(outside & np.isfinite(w)).any(axis=1)]
        with np.errstate(invalid="ignore"):
            cand = np.where(outside & np.isfinite(w), dist[nb] + w, np.inf)
        best = cand.argmin(axis=1)
        seed = cand[np.arange(len(idx)), best]
        via = nb[np.arange(len(idx)), best].astype(np.int64)
        # The goal's own edges to affected cells.
        pos = np.searchsorted(idx, near)
        hit = (pos < len(idx)) & (idx[np.minimum(pos, len(idx) - 1)] == near)
        for p, length in zip(pos[hit], gw[hit], strict=True):
            if length < seed[p]:
                seed[p], via[p] = length, n
        d_all, p_all = layout.search_within(idx, affected[:n], seed)
        new_dist[idx] = d_all[idx]
        p = p_all[idx]
        new_pred[idx] = np.where(p == n + 1, via, p)
        new_pred[idx[~np.isfinite(d_all[idx])]] = -9999
    # Every move at a changed cell or at the rim, both ways (the moves within the region
    # were relaxed by its Dijkstra, the others outside it are unchanged and keep the
    # previous field's distances, which satisfied them).
    check = np.unique(np.concatenate([a, b, rim]))
    check = check[check < n]
    nb, w = layout.edges_of(check)
    with np.errstate(invalid="ignore"):
        d0, d1 = new_dist[check][:, None], new_dist[nb]
        if np.any(d0 > d1 + w) or np.any(d1 > d0 + w):
            return None
        if np.any(new_dist[near] > gw):
            return None
    return GridGoalDistances(
        geo, before.goal, new_dist[:n].reshape(ny, nx), new_pred, near, gw, True
    )


def _square_dilation(mask: BoolArray, k: int) -> BoolArray:
    """``mask`` dilated by the ``(2k + 1)²`` square (as ``binary_dilation`` with that
    structure), computed only in the window of its True cells grown by ``k``."""
    out = np.zeros_like(mask)
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return out
    ny, nx = mask.shape
    r0, r1 = max(int(rows.min()) - k, 0), min(int(rows.max()) + k + 1, ny)
    c0, c1 = max(int(cols.min()) - k, 0), min(int(cols.max()) + k + 1, nx)
    out[r0:r1, c0:c1] = binary_dilation(
        mask[r0:r1, c0:c1], structure=np.ones((2 * k + 1, 2 * k + 1), bool)
    )
    return out


def _pull_tight(
    graph: VisibilityGraph,
    pts: FloatArray,
    window: int = 64,
    first_far: float | None = None,
    far_count: int = 1,
) -> FloatArray:
    """Shortcut a polyline: from each kept point, jump to the farthest point it sees.

    ``first_far``: stop at the ``far_count``-th kept point farther than this from
    ``pts[0]`` (m) and end with ``pts[-1]``: the whole result's vertices up to there, since
    each jump depends only on the point it starts from."""
    out = [pts[0]]
    i, m = 0, len(pts) - 1
    far = 0
    while i < m:
        hi = min(i + window, m)
        cand = np.arange(i + 1, hi + 1)
        vis = graph.visible(pts[i], pts[cand])
        j = int(cand[np.flatnonzero(vis)[-1]]) if vis.any() else i + 1
        out.append(pts[j])
        i = j
        if first_far is not None and np.hypot(*(pts[j] - pts[0])) > first_far:
            far += 1
            if far >= far_count and i < m:
                out.append(pts[m])
                break
    return np.array(out)
