"""Exact Euclidean shortest paths among polygons: a reduced visibility graph.

Written here because no maintained library does it with numpy >= 2 (pyvisgraph is pure
Python and unmaintained since 2018; extremitypathfinder pins numpy < 2).

Method (standard, e.g. de Berg et al., *Computational Geometry*, ch. 15):

* The free region ``F`` (closed) is the map's box minus the configuration-space obstacles.
  Nodes are the reflex vertices of ``F`` (convex corners of the obstacles): every shortest
  path bends only there.
* An edge joins two nodes when the segment between them lies in ``F`` and is tangent to the
  boundary at both ends (a *bitangent*); other visible pairs can never be on a shortest path.
* Visibility is decided exactly by GEOS (``covers`` on the prepared free region, clipped on
  large regions to a box around the segments of a query). Before it, an exact and cheap
  rejection test samples points along each candidate segment on a raster of cells that lie
  wholly inside an obstacle: a sample in such a cell proves the segment blocked. Only
  segments it cannot reject reach GEOS.
* Distances from a goal ``B`` to every node come from one Dijkstra (scipy.sparse.csgraph).
  The length of the shortest path from any point ``x`` is then
  ``min over nodes v visible from x and tangent there of |x - v| + D(v)`` (or ``|x - B|``
  when ``B`` is visible). Candidates are tested in increasing order of that sum, so the first
  visible one is the exact answer. On large maps many nodes far behind walls rank before it;
  for points queried together (near one another), the nodes provably hidden from all of them
  are dropped first, with one raster test per node from a hub.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import binary_erosion, distance_transform_edt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

#: Above this many candidate pairs the raster rejection test is used before GEOS.
_PREFILTER_MIN_PAIRS = 20_000
#: Largest number of raster samples processed at once (memory bound).
_SAMPLES_PER_CHUNK = 4_000_000
#: Free regions with at least this many vertices are clipped around the segments of a
#: visibility query (see :meth:`VisibilityGraph._region_around`), to tiles of this size (m),
#: keeping this many clipped regions.
_CLIP_MIN_VERTICES, _CLIP_TILE, _CLIP_CACHE = 2_000, 8.0, 16
#: A free region with at least this many holes is clipped hole by hole (VisibilityGraph._clip).
_CLIP_HOLES = 1_000
#: Hubs of points queried together, and their radii, are on a grid of this size (m).
_HUB_GRID = 0.5
#: Points queried together that spread wider than this (m) are pruned in groups of it.
_GROUP_SPREAD = 2.0
#: Hubs whose hidden nodes are kept (see :meth:`GoalDistances._not_blocked_near`).
_HUB_CACHE = 256
#: The cells of :class:`_Clearance`: this size (m), or coarser so that the longer side of
#: the map has at most ``_CLEARANCE_CELLS`` of them.
_CLEARANCE_CELL = 0.25
_CLEARANCE_CELLS = 200


def _side(a: FloatArray, b: FloatArray, p: FloatArray) -> FloatArray:
    """Cross product (b - a) x (p - a): > 0 when p is left of the line a -> b."""
    return (b[..., 0] - a[..., 0]) * (p[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
        p[..., 0] - a[..., 0]
    )


@dataclass
class _Raster:
    """Cells that lie wholly inside the obstacles (or outside the box), for fast rejection."""

    origin: FloatArray
    cell: float
    solid: BoolArray  # (ny, nx): wholly outside the free region
    clear: BoolArray | None = None  # (ny, nx): the cell and its 8 neighbours wholly free
    free: BoolArray | None = None  # (ny, nx): the cell wholly free (grid rasters)

    def __post_init__(self) -> None:
        self._not_clear = ~self.clear if self.clear is not None else self.solid

    @cached_property
    def depth(self) -> FloatArray:
        """``(ny, nx)`` a lower bound on the distance from any point of each solid cell to
        the free region, m (0 elsewhere): the free region lies in the cells that are not
        solid, at least ``(centres' distance − cell·√2)`` away."""
        d = distance_transform_edt(self.solid) * self.cell - self.cell * np.sqrt(2.0)
        return np.where(self.solid, np.maximum(d, 0.0), 0.0)

    def accepted(self, p: FloatArray, q: FloatArray) -> BoolArray:
        """Whether each segment provably lies in the free region.

        At the finest level, samples at most one cell apart: every point of the segment is
        within half a cell of a sample, so inside the sample's cell or a neighbour; when
        every sample's cell and all its neighbours are wholly free, so is the segment (exact
        acceptance). Coarse to fine: one sample off the clear cells ends a segment's chance.
        """
        if self.clear is None:
            return np.zeros(len(p), dtype=bool)
        mask = self._not_clear
        return ~self._coarse_to_fine(p, q, lambda iy, ix, t: mask[iy, ix], outside=True)

    def blocked(self, p: FloatArray, q: FloatArray) -> BoolArray:
        """Whether each segment p[i] -> q[i] provably meets the obstacle interior.

        Coarse to fine: a few samples per segment first, then denser samples only for the
        segments not yet rejected, down to one sample per cell. In clutter most blocked
        segments are rejected at the first levels, so the cost is dominated by the few
        segments that are actually free.
        """
        solid = self.solid
        return self._coarse_to_fine(p, q, lambda iy, ix, t: solid[iy, ix], outside=False)

    def blocked_near(self, hub: FloatArray, q: FloatArray, radius: float) -> BoolArray:
        """Whether every segment from a point within ``radius`` (m) of ``hub`` to each
        ``q[i]`` provably meets the obstacle interior.

        The point at parameter ``t`` (from the hub) of such a segment lies within
        ``(1 − t)·radius`` of the point at ``t`` of ``hub → q[i]``; a sample of the latter
        in a solid cell deeper than that proves them all blocked. Coarse to fine, as
        :meth:`blocked`.
        """
        depth = self.depth
        p = np.broadcast_to(np.asarray(hub, dtype=float), np.shape(q))
        return self._coarse_to_fine(
            p, q, lambda iy, ix, t: depth[iy, ix] > (1.0 - t) * radius, outside=False
        )

    def _coarse_to_fine(
        self,
        p: FloatArray,
        q: FloatArray,
        hit_at: Callable[[IntArray, IntArray, FloatArray], BoolArray],
        outside: bool,
    ) -> BoolArray:
        """Whether some sample of each segment ``p[i] → q[i]`` hits (``hit_at(row, col,
        t)`` of its cell and parameter; samples off the raster hit when ``outside``):
        5 samples a segment, then 30, 180, …, down to one per cell, each level only for the
        segments no sample has hit yet."""
        n = len(p)
        out = np.zeros(n, dtype=bool)
        if n == 0:
            return out
        finest = np.ceil(np.linalg.norm(q - p, axis=1) / self.cell).astype(np.int64) + 1
        alive = np.arange(n)
        k = 5
        while len(alive):
            kk = np.minimum(finest[alive], k)
            out[alive] = self._hits(p[alive], q[alive], kk, hit_at, outside)
            alive = alive[(~out[alive]) & (finest[alive] > k)]
            k *= 6
        return out

    def _hits(
        self,
        p: FloatArray,
        q: FloatArray,
        k: NDArray[np.int64],
        hit_at: Callable[[IntArray, IntArray, FloatArray], BoolArray],
        outside: bool,
    ) -> BoolArray:
        """Whether any of k[i] evenly spaced samples of segment i hits (see
        :meth:`_coarse_to_fine`)."""
        n = len(p)
        out = np.zeros(n, dtype=bool)
        ny, nx = self.solid.shape
        start = 0
        while start < n:
            cum = np.cumsum(k[start : start + _SAMPLES_PER_CHUNK])
            stop = start + max(1, int(np.searchsorted(cum, _SAMPLES_PER_CHUNK)))
            kk = k[start:stop]
            seg = np.repeat(np.arange(start, stop), kk)
            first = np.repeat(np.cumsum(kk) - kk, kk)
            frac = (np.arange(len(seg)) - first) / np.maximum(np.repeat(kk, kk) - 1, 1)
            pts = p[seg] + (q[seg] - p[seg]) * frac[:, None]
            ix = np.floor((pts[:, 0] - self.origin[0]) / self.cell).astype(np.int64)
            iy = np.floor((pts[:, 1] - self.origin[1]) / self.cell).astype(np.int64)
            inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
            hit = np.full(len(seg), outside)
            hit[inside] = hit_at(iy[inside], ix[inside], frac[inside])
            out[start:stop] = np.bincount(seg[hit] - start, minlength=stop - start) > 0
            start = stop
        return out


@dataclass
class _Clearance:
    """Lower bounds of every point's room in the free region, per grid cell: a segment
    shorter than the room of its start's cell lies in the region (for maps small enough to
    go without a :class:`_Raster`, where every visibility test would otherwise ask GEOS)."""

    origin: FloatArray
    cell: float
    room: FloatArray  # (ny, nx), m

    @classmethod
    def of(cls, free: shapely.Geometry) -> _Clearance:
        """The cells' rooms: each centre's distance to the region's boundary (0 outside
        the region) less the cell's half diagonal, the farthest a point of the cell can be
        from its centre (no room anywhere for an empty region)."""
        if free.is_empty:
            return cls(origin=np.zeros(2), cell=1.0, room=np.zeros((1, 1)))
        xmin, ymin, xmax, ymax = free.bounds
        extent = max(xmax - xmin, ymax - ymin, 1e-9)
        cell = max(_CLEARANCE_CELL, extent / _CLEARANCE_CELLS)
        nx, ny = int(np.ceil((xmax - xmin) / cell)), int(np.ceil((ymax - ymin) / cell))
        gx, gy = np.meshgrid(
            xmin + (np.arange(nx) + 0.5) * cell, ymin + (np.arange(ny) + 0.5) * cell
        )
        x, y = gx.ravel(), gy.ravel()
        inside = shapely.intersects_xy(free, x, y)
        d = np.zeros(len(x))
        d[inside] = shapely.distance(shapely.boundary(free), shapely.points(x[inside], y[inside]))
        room = np.maximum(d - cell * np.sqrt(0.5), 0.0).reshape(ny, nx)
        return cls(origin=np.array([xmin, ymin]), cell=cell, room=room)

    def surely_free(self, p: FloatArray, q: FloatArray) -> BoolArray:
        """Whether each segment ``p[i] → q[i]`` is shorter than the room of ``p[i]``'s cell
        (so lies in the free region: exact acceptance)."""
        ny, nx = self.room.shape
        ix = np.floor((p[:, 0] - self.origin[0]) / self.cell).astype(np.int64)
        iy = np.floor((p[:, 1] - self.origin[1]) / self.cell).astype(np.int64)
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        room = np.zeros(len(p))
        room[inside] = self.room[iy[inside], ix[inside]]
        return np.hypot(q[:, 0] - p[:, 0], q[:, 1] - p[:, 1]) < room


@dataclass
class VisibilityGraph:
    """Reduced visibility graph of a free region, goal-independent.

    Build it with :meth:`from_obstacles`; ask for a goal with :meth:`to_goal`.

    Attributes
    ----------
    free
        The closed free region (prepared shapely geometry), m.
    nodes
        ``(N, 2)`` reflex vertices of the free region, m.
    prev, next
        ``(N, 2)`` neighbours of each node along its boundary ring, m.
    edges
        ``(E, 2)`` node index pairs of the bitangent visible segments.
    """

    free: shapely.Geometry
    nodes: FloatArray
    prev: FloatArray
    next: FloatArray
    edges: NDArray[np.int64]
    raster: _Raster | None = field(default=None, repr=False)
    _clipped: dict[tuple[int, ...], shapely.Geometry] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )
    _clearance: _Clearance | None = field(default=None, init=False, repr=False, compare=False)

    @classmethod
    def region(
        cls,
        obstacles: shapely.Geometry,
        bounds: tuple[float, float, float, float],
        raster: _Raster | None = None,
    ) -> VisibilityGraph:
        """Only the free region of ``box(bounds) \\ obstacles`` and its exact ``contains`` and
        ``visible`` tests: no nodes, no edges, so it is cheap to build when another method
        supplies the distances. ``raster`` (see :func:`grid_raster`) speeds the tests up."""
        free = _free_region(obstacles, bounds)
        shapely.prepare(free)
        empty = np.zeros((0, 2))
        return cls(
            free=free,
            nodes=empty,
            prev=empty,
            next=empty,
            edges=np.empty((0, 2), np.int64),
            raster=raster,
        )

    @classmethod
    def from_obstacles(
        cls, obstacles: shapely.Geometry, bounds: tuple[float, float, float, float]
    ) -> VisibilityGraph:
        """Build the graph of ``box(bounds) \\ obstacles``.

        Parameters
        ----------
        obstacles
            Configuration-space obstacles (their interior is forbidden), m.
        bounds
            ``(xmin, ymin, xmax, ymax)`` of the region the reference point may use, m.
        """
        free = _free_region(obstacles, bounds)
        nodes, prev, nxt = _reflex_vertices(free)
        shapely.prepare(free)
        g = cls(free=free, nodes=nodes, prev=prev, next=nxt, edges=np.empty((0, 2), np.int64))
        n = len(nodes)
        if n * (n - 1) // 2 >= _PREFILTER_MIN_PAIRS:
            g.raster = _build_raster(free, bounds)
        g.edges = g._bitangent_edges()
        return g

    # ----------------------------------------------------------------------------- queries
    def contains(self, points: ArrayLike) -> BoolArray:
        """Whether each point lies in the closed free region."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        return shapely.intersects_xy(self.free, p[:, 0], p[:, 1])

    def visible(self, p: ArrayLike, q: ArrayLike) -> BoolArray:
        """Exact test: whether each segment ``p[i] -> q[i]`` lies in the closed free region.

        ``p`` or ``q`` may be a single point, broadcast against the other.
        """
        pa = np.atleast_2d(np.asarray(p, dtype=float))
        qa = np.atleast_2d(np.asarray(q, dtype=float))
        pa, qa = np.broadcast_arrays(pa, qa)
        out = np.zeros(len(pa), dtype=bool)
        todo = np.ones(len(pa), dtype=bool)
        if self.raster is None and len(pa) > 1:
            if self._clearance is None:
                self._clearance = _Clearance.of(self.free)
            sure = self._clearance.surely_free(pa, qa)
            out[sure] = True
            todo[sure] = False
        if self.raster is not None:
            todo &= ~self.raster.blocked(pa, qa)
            idx = np.flatnonzero(todo)
            sure = self.raster.accepted(pa[idx], qa[idx])
            out[idx[sure]] = True
            todo[idx[sure]] = False
        idx = np.flatnonzero(todo)
        if len(idx):
            same = np.all(pa[idx] == qa[idx], axis=1)
            lines = shapely.linestrings(np.stack([pa[idx], qa[idx]], axis=1))
            ok = np.empty(len(idx), dtype=bool)
            region = self._region_around(pa[idx], qa[idx])
            ok[~same] = shapely.covers(region, lines[~same])
            ok[same] = self.contains(pa[idx][same])
            out[idx] = ok
        return out

    def _region_around(self, p: FloatArray, q: FloatArray) -> shapely.Geometry:
        """The free region clipped to a box that holds every segment ``p[i] → q[i]``
        (prepared, cached), or the whole region when that box is most of it.

        Exact: a segment inside a box lies in the free region exactly when it lies in its
        part inside the box. Faster: GEOS decides ``covers`` of a segment that touches the
        boundary (every segment to a node does) by a full relate, whose cost grows with the
        region's vertices; on the large Moving AI maps (about 15,000) a clipped region has a
        few hundred. The box is snapped outwards to a grid of ``_CLIP_TILE`` m, so that the
        queries of nearby points share it.
        """
        return self.region_within(p, q)[0]

    def region_within(
        self, p: FloatArray, q: FloatArray
    ) -> tuple[shapely.Geometry, FloatArray | None]:
        """:meth:`_region_around` of the points ``p`` and ``q`` and the box it was clipped
        to, ``(xmin, ymin, xmax, ymax)`` m (None: the whole region)."""
        n_vertices = self._n_vertices
        if n_vertices < _CLIP_MIN_VERTICES or len(p) == 0:
            return self.free, None
        lo = np.minimum(p.min(axis=0), q.min(axis=0))
        hi = np.maximum(p.max(axis=0), q.max(axis=0))
        key = (*np.floor(lo / _CLIP_TILE).astype(int), *np.ceil(hi / _CLIP_TILE).astype(int))
        x0, y0, x1, y1 = self.free.bounds
        box = np.array(key, dtype=float) * _CLIP_TILE
        if (box[2] - box[0]) * (box[3] - box[1]) > 0.25 * (x1 - x0) * (y1 - y0):
            return self.free, None
        hit = self._clipped.get(key)
        if hit is None:
            hit = self._clip(shapely.box(*box))
            shapely.prepare(hit)
            if len(self._clipped) >= _CLIP_CACHE:
                self._clipped.pop(next(iter(self._clipped)))
            self._clipped[key] = hit
        return hit, box

    def _clip(self, box: shapely.Geometry) -> shapely.Geometry:
        """The free region within ``box``: with at least ``_CLIP_HOLES`` holes, each
        part's outline clipped to it, less the holes that meet it; else
        ``intersection(free, box)``. The same region either way; the first is faster where
        the region has thousands of holes (a cluttered map's scattered cells: 10 ms a clip
        there), since only the holes near the box are cut, but its index is built once per
        region, which a map under lidar renews every few steps."""
        if self._n_holes < _CLIP_HOLES:
            return shapely.intersection(self.free, box)
        shells, holes, tree = self._outline
        pieces = []
        for i in np.flatnonzero(shapely.intersects(shells, box)):
            piece = shapely.intersection(shells[i], box)
            near = holes[i][tree[i].query(box, predicate="intersects")] if tree[i] else []
            if len(near):
                piece = shapely.difference(piece, shapely.union_all(near))
            pieces.append(piece)
        if not pieces:
            return shapely.Polygon()
        return pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)

    @cached_property
    def _outline(
        self,
    ) -> tuple[NDArray[np.object_], list[NDArray[np.object_]], list[shapely.STRtree | None]]:
        """The free region's parts as outlines (polygons without holes), the holes of each
        (polygons) and an STRtree of them (None without holes)."""
        parts = shapely.get_parts(self.free)
        shells = shapely.polygons(shapely.get_exterior_ring(parts))
        holes, trees = [], []
        for part in parts:
            rings = shapely.get_rings(part)[1:]
            h = shapely.polygons(rings) if len(rings) else np.zeros(0, dtype=object)
            holes.append(h)
            trees.append(shapely.STRtree(h) if len(h) else None)
        return shells, holes, trees

    @cached_property
    def _n_holes(self) -> int:
        return int(shapely.get_num_interior_rings(shapely.get_parts(self.free)).sum())

    @cached_property
    def _n_vertices(self) -> int:
        return int(shapely.get_num_coordinates(self.free))

    def tangent_at_nodes(self, idx: NDArray[np.int64], other: FloatArray) -> BoolArray:
        """Whether the line node[idx] -- other is tangent to the boundary at node[idx]."""
        u = self.nodes[idx]
        s1 = _side(u, other, self.prev[idx])
        s2 = _side(u, other, self.next[idx])
        scale = np.maximum(np.abs(u).max(axis=-1, initial=1.0), 1.0) ** 2
        return s1 * s2 >= -1e-18 * scale

    def to_goal(self, goal: ArrayLike) -> GoalDistances:
        """Exact shortest-path distances from every node to ``goal`` (m)."""
        b = np.asarray(goal, dtype=float).reshape(2)
        n = len(self.nodes)
        if not self.contains(b)[0]:
            return GoalDistances(self, b, np.full(n, np.inf), np.full(n, -1, np.int64))
        cand = np.arange(n)
        if n:
            cand = cand[self.tangent_at_nodes(cand, b[None])]
            cand = cand[self.visible(self.nodes[cand], b)]
        i = np.concatenate([self.edges[:, 0], self.edges[:, 1], cand, np.full(len(cand), n)])
        j = np.concatenate([self.edges[:, 1], self.edges[:, 0], np.full(len(cand), n), cand])
        pts = np.vstack([self.nodes, b[None]])
        w = np.linalg.norm(pts[i] - pts[j], axis=1)
        w = np.maximum(w, 1e-300)  # csgraph treats 0 as "no edge"
        graph = coo_matrix((w, (i, j)), shape=(n + 1, n + 1)).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
        return GoalDistances(self, b, dist[:n], pred[:n].astype(np.int64))

    # ------------------------------------------------------------------------------- build
    def _bitangent_edges(self) -> NDArray[np.int64]:
        n = len(self.nodes)
        if n < 2:
            return np.empty((0, 2), np.int64)
        rows: list[NDArray[np.int64]] = []
        cols: list[NDArray[np.int64]] = []
        block = max(1, 2_000_000 // n)
        for lo in range(0, n - 1, block):
            i = np.arange(lo, min(lo + block, n - 1))
            ii, jj = np.nonzero(np.arange(n)[None, :] > i[:, None])
            ii = i[ii]
            keep = self.tangent_at_nodes(ii, self.nodes[jj]) & self.tangent_at_nodes(
                jj, self.nodes[ii]
            )
            rows.append(ii[keep])
            cols.append(jj[keep])
        ii = np.concatenate(rows)
        jj = np.concatenate(cols)
        ok = self.visible(self.nodes[ii], self.nodes[jj])
        return np.column_stack([ii[ok], jj[ok]])


def _free_region(
    obstacles: shapely.Geometry, bounds: tuple[float, float, float, float]
) -> shapely.Geometry:
    """``box(bounds) \\ obstacles``, valid, oriented, without collinear vertices."""
    free = shapely.box(*bounds)
    if not obstacles.is_empty:
        free = shapely.difference(free, obstacles)
    free = shapely.orient_polygons(shapely.make_valid(free))
    free = shapely.simplify(free, 0.0)  # drop collinear vertices, keep the set
    return shapely.orient_polygons(free)


def _reflex_vertices(free: shapely.Geometry) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Reflex vertices of an oriented free region and their ring neighbours."""
    nodes, prevs, nexts = [], [], []
    for poly in shapely.get_parts(free):
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            continue
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            if len(xy) < 3:
                continue
            prv = np.roll(xy, 1, axis=0)
            nxt = np.roll(xy, -1, axis=0)
            # Oriented polygons keep the free region on the left of every ring, so a right
            # turn (negative cross product) is a reflex vertex of the free region.
            cross = _side(prv, xy, nxt)
            m = cross < 0
            nodes.append(xy[m])
            prevs.append(prv[m])
            nexts.append(nxt[m])
    if not nodes:
        z = np.empty((0, 2))
        return z, z, z
    return np.concatenate(nodes), np.concatenate(prevs), np.concatenate(nexts)


def _build_raster(free: shapely.Geometry, bounds: tuple[float, float, float, float]) -> _Raster:
    """Raster of cells wholly outside the free region (an exact rejection structure)."""
    xmin, ymin, xmax, ymax = bounds
    extent = max(xmax - xmin, ymax - ymin)
    cell = max(extent / 512.0, 1e-6)
    nx = int(np.ceil((xmax - xmin) / cell))
    ny = int(np.ceil((ymax - ymin) / cell))
    cx = xmin + (np.arange(nx) + 0.5) * cell
    cy = ymin + (np.arange(ny) + 0.5) * cell
    gx, gy = np.meshgrid(cx, cy)
    outside = ~shapely.intersects_xy(free, gx.ravel(), gy.ravel())
    # Distance from cell centres to the boundary, from densified boundary points: the
    # KD-tree distance overestimates the true one by at most half the sample spacing.
    step = cell / 4
    boundary = shapely.segmentize(shapely.boundary(free), step)
    bpts = shapely.get_coordinates(boundary)
    solid = np.zeros(gx.size, dtype=bool)
    free_cell = np.zeros(gx.size, dtype=bool)
    if len(bpts):
        # Only "farther than the threshold" matters: a search bounded by it answers that
        # alike (inf beyond it) and stops early, where a full nearest search crosses the
        # open space to the nearest wall (0.62 against 0.06 s on a 20 m map, 512² cells).
        thr = cell * np.sqrt(0.5) + step
        # (bounded a little beyond it, so that a distance of exactly thr is still found)
        d, _ = cKDTree(bpts).query(
            np.column_stack([gx.ravel(), gy.ravel()]), distance_upper_bound=thr * (1 + 1e-9)
        )
        deep = d > thr
        solid = outside & deep
        free_cell = ~outside & deep
    # A cell is "clear" when it and its 8 neighbours are wholly free (binary erosion).
    clear = binary_erosion(
        free_cell.reshape(ny, nx), structure=np.ones((3, 3), bool), border_value=0
    )
    return _Raster(
        origin=np.array([xmin, ymin]), cell=cell, solid=solid.reshape(ny, nx), clear=clear
    )


def grid_raster(
    occupied: BoolArray,
    origin: tuple[float, float],
    cell: float,
    bounds: tuple[float, float, float, float],
    radius: float,
    previous: _Raster | None = None,
    changed: BoolArray | None = None,
) -> _Raster:
    """The rejection raster of occupied grid cells grown by a disc of ``radius`` (m).

    Occupied cells are wholly inside the grown obstacles. A cell is wholly free when the
    distance between its centre and every occupied centre (or the map's edge, a ring of
    occupied cells around the grid) exceeds ``radius + cell·√2`` (two boxes are at least
    their centres' distance minus ``cell·√2`` apart), and it lies inside ``bounds``.

    ``previous``: the raster of the same grid before the cells ``changed`` changed (same
    ``origin``, ``cell``, ``bounds`` and ``radius``). Only cells within that distance of a
    changed one can change, so only a window around them is computed again, from the
    occupied cells within the same distance of it: the same raster as a fresh one.
    """
    ny, nx = occupied.shape
    threshold = radius + 1e-9
    # Cells farther than m from a changed one keep their state (see below).
    m = int(np.ceil((threshold + cell * np.sqrt(2.0)) / cell)) + 1
    if previous is None or previous.free is None or changed is None:
        r0, r1, c0, c1 = 0, ny, 0, nx
        free_cell = np.zeros((ny, nx), dtype=bool)
        clear = np.zeros((ny, nx), dtype=bool)
    else:
        rows, cols = np.nonzero(changed)
        if len(rows) == 0:
            return _Raster(
                origin=np.array(origin, float),
                cell=cell,
                solid=occupied.copy(),
                clear=previous.clear,
                free=previous.free,
            )
        r0, r1 = max(int(rows.min()) - m, 0), min(int(rows.max()) + m + 1, ny)
        c0, c1 = max(int(cols.min()) - m, 0), min(int(cols.max()) + m + 1, nx)
        free_cell = previous.free.copy()
        assert previous.clear is not None
        clear = previous.clear.copy()
    # The window's free cells, from the occupied cells (and the edge ring) within m of it:
    # a nearer occupied cell lies in that margin, a farther one cannot make a cell unfree.
    # Rows and columns pr0..pr1, pc0..pc1 of the grid padded by a ring of occupied cells
    # (the map's edge), built for the window only.
    pr0, pr1 = max(r0 + 1 - m, 0), min(r1 + 1 + m, ny + 2)
    pc0, pc1 = max(c0 + 1 - m, 0), min(c1 + 1 + m, nx + 2)
    window = np.ones((pr1 - pr0, pc1 - pc0), dtype=bool)
    gr0, gr1, gc0, gc1 = max(pr0 - 1, 0), min(pr1 - 1, ny), max(pc0 - 1, 0), min(pc1 - 1, nx)
    window[gr0 + 1 - pr0 : gr1 + 1 - pr0, gc0 + 1 - pc0 : gc1 + 1 - pc0] = occupied[
        gr0:gr1, gc0:gc1
    ]
    d = distance_transform_edt(~window)
    d = d[r0 + 1 - pr0 : r1 + 1 - pr0, c0 + 1 - pc0 : c1 + 1 - pc0] * cell
    win = d - cell * np.sqrt(2.0) > threshold
    inside_x = origin[0] + (np.arange(c0, c1) + 1) * cell <= bounds[2] + 1e-12
    inside_y = origin[1] + (np.arange(r0, r1) + 1) * cell <= bounds[3] + 1e-12
    free_cell[r0:r1, c0:c1] = win & inside_y[:, None] & inside_x[None, :]
    # Clear: the cell and its 8 neighbours free (an erosion; one more cell around).
    e0, e1 = max(r0 - 1, 0), min(r1 + 1, ny)
    f0, f1 = max(c0 - 1, 0), min(c1 + 1, nx)
    g0, g1 = max(e0 - 1, 0), min(e1 + 1, ny)
    h0, h1 = max(f0 - 1, 0), min(f1 + 1, nx)
    eroded = binary_erosion(
        free_cell[g0:g1, h0:h1], structure=np.ones((3, 3), bool), border_value=0
    )
    clear[e0:e1, f0:f1] = eroded[e0 - g0 : e1 - g0, f0 - h0 : f1 - h0]
    return _Raster(
        origin=np.array(origin, float),
        cell=cell,
        solid=occupied.copy(),
        clear=clear,
        free=free_cell,
    )


@dataclass
class GoalDistances:
    """Exact shortest-path lengths to one goal from anywhere in the free region.

    Attributes
    ----------
    graph
        The visibility graph the distances were computed on.
    goal
        The goal point ``B``, m.
    node_dist
        Shortest-path length from each node to the goal, m (inf when unreachable).
    node_pred
        Next node on the way to the goal (-1: the goal itself or unreachable).
    """

    graph: VisibilityGraph
    goal: FloatArray
    node_dist: FloatArray
    node_pred: NDArray[np.int64]
    _hidden: dict[tuple[float, float, float], BoolArray] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )
    #: The start of the last :meth:`path` (its bytes) and the path's length, m.
    _last_path: tuple[bytes, float] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def _first_vertex(self, x: FloatArray) -> tuple[float, int]:
        """Length of the shortest path from x and its first node (-1: straight to goal)."""
        g = self.graph
        if not g.contains(x)[0]:
            return np.inf, -2
        if g.visible(x, self.goal)[0]:
            return float(np.linalg.norm(x - self.goal)), -1
        finite = np.flatnonzero(np.isfinite(self.node_dist))
        if len(finite) == 0:
            return np.inf, -2
        total = np.linalg.norm(g.nodes[finite] - x, axis=1) + self.node_dist[finite]
        order = finite[np.argsort(total, kind="stable")]
        order = order[g.tangent_at_nodes(order, x[None])]
        start, batch = 0, 8
        while start < len(order):
            chunk = order[start : start + batch]
            vis = g.visible(x, g.nodes[chunk])
            if vis.any():
                v = int(chunk[np.argmax(vis)])
                return float(np.linalg.norm(g.nodes[v] - x) + self.node_dist[v]), v
            start += batch
            batch = min(batch * 4, 4096)
        return np.inf, -2

    def distance(self, points: ArrayLike) -> FloatArray:
        """Shortest-path length from each point to the goal, m (inf if none or not free).

        Exact, and vectorised over the points: every point ranks the nodes by
        ``|x − v| + D(v)`` (tangent ones only); then, rank by rank, one visibility test per
        still unresolved point decides it when that node is visible. Most points resolve in
        the first few ranks.

        Parameters
        ----------
        points
            ``(n, 2)`` or ``(2,)`` query points, m.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.full(len(p), np.inf)
        g = self.graph
        idx = np.flatnonzero(g.contains(p))
        if len(idx) == 0:
            return out
        direct = g.visible(p[idx], self.goal)
        out[idx[direct]] = np.linalg.norm(p[idx[direct]] - self.goal, axis=1)
        rest = idx[~direct]
        finite = np.flatnonzero(np.isfinite(self.node_dist))
        if len(rest) == 0 or len(finite) == 0:
            return out
        for group, square in self._groups(p[rest]):
            near = self._not_blocked_near(p[rest[group]], finite, square)
            if len(near) == 0:
                continue
            chunk = max(1, 2_000_000 // len(near))
            for lo in range(0, len(group), chunk):
                self._resolve(p, rest[group[lo : lo + chunk]], near, out)
        return out

    def _groups(self, x: FloatArray) -> list[tuple[NDArray[np.int64], FloatArray | None]]:
        """The points as one group, or, when they spread wider than ``_GROUP_SPREAD`` m
        (the candidates of a planner that looks far), grouped by the squares of that size
        they fall in, each with its square's lower-left corner: the nodes hidden from each
        group are dropped for it (:meth:`_not_blocked_near`), and a tight group proves many
        more of them hidden than one hub for all the points."""
        every = [(np.arange(len(x)), None)]
        if self.graph.raster is None or len(x) < 2:
            return every  # type: ignore[return-value]
        if (x.max(axis=0) - x.min(axis=0)).max() <= _GROUP_SPREAD:
            return every  # type: ignore[return-value]
        cell = np.floor(x / _GROUP_SPREAD)
        squares, inverse = np.unique(cell, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        order = np.argsort(inverse, kind="stable")
        parts = np.split(order, np.flatnonzero(np.diff(inverse[order])) + 1)
        return [(part, squares[inverse[part[0]]] * _GROUP_SPREAD) for part in parts]

    def _not_blocked_near(
        self, x: FloatArray, finite: NDArray[np.int64], square: FloatArray | None = None
    ) -> NDArray[np.int64]:
        """The nodes of ``finite`` not provably hidden from every point of ``x``.

        Points queried together (a planner's candidates) are near one another, while most
        nodes that rank before the answer (``|x − v| + D(v)`` is a lower bound) lie far
        behind walls: each would cost a long visibility test per point. The points lie
        within some radius of a hub (their centroid snapped to a grid of ``_HUB_GRID``, the
        radius rounded up to it, so that the calls of one planning step share them); the
        nodes whose segments from the hub pass deep enough inside a wall are dropped once
        for all of them (exact: see :meth:`_Raster.blocked_near`). The nearer the points
        to one another, the more nodes go. Points of one square of :meth:`_groups`
        (``square``: its lower-left corner) take its centre as hub and its half-diagonal
        as radius, so that every query in that square shares them.
        """
        raster = self.graph.raster
        if raster is None or len(x) < 2 or len(finite) < 64:
            return finite
        if square is not None:
            hub = square + 0.5 * _GROUP_SPREAD
            radius = np.ceil(np.sqrt(0.5) * _GROUP_SPREAD / _HUB_GRID) * _HUB_GRID
        else:
            hub = np.round(x.mean(axis=0) / _HUB_GRID) * _HUB_GRID
            radius = np.ceil(np.linalg.norm(x - hub, axis=1).max() / _HUB_GRID) * _HUB_GRID
        key = (float(hub[0]), float(hub[1]), float(radius))
        hit = self._hidden.get(key)
        if hit is None:
            nodes = np.flatnonzero(np.isfinite(self.node_dist))
            hidden = np.zeros(len(self.graph.nodes), dtype=bool)
            hidden[nodes] = raster.blocked_near(hub, self.graph.nodes[nodes], radius)
            if len(self._hidden) >= _HUB_CACHE:
                self._hidden.pop(next(iter(self._hidden)))
            self._hidden[key] = hit = hidden
        return finite[~hit[finite]]

    def _resolve(
        self, p: FloatArray, which: NDArray[np.int64], finite: NDArray[np.int64], out: FloatArray
    ) -> None:
        g = self.graph
        x = p[which]
        nodes = g.nodes[finite]
        total = np.linalg.norm(x[:, None, :] - nodes[None], axis=2) + self.node_dist[finite][None]
        tangent = self._tangent_matrix(x, finite)
        total = np.where(tangent, total, np.inf)
        order = np.argsort(total, axis=1, kind="stable")
        ranked = np.take_along_axis(total, order, axis=1)
        open_ = np.arange(len(which))
        # (the first rank alone first: it is the answer for most points, 85 % of the
        # candidates of planner_latency.py's hall; then blocks of 4, 16, ...)
        r, block, n_rank = 0, 1, order.shape[1]
        while len(open_) and r < n_rank:
            cols = np.arange(r, min(r + block, n_rank))
            vals = ranked[open_][:, cols]
            live = np.isfinite(vals)
            rows, cc = np.nonzero(live)
            vis = np.zeros(vals.shape, dtype=bool)
            if len(rows):
                v = finite[order[open_[rows], cols[cc]]]
                vis[rows, cc] = g.visible(x[open_[rows]], g.nodes[v])
            hit = vis.any(axis=1)
            first = np.argmax(vis, axis=1)
            done = open_[hit]
            out[which[done]] = vals[hit, first[hit]]
            # Rows whose remaining ranks are all inf (no more tangent nodes) are finished too.
            open_ = open_[~hit & live.all(axis=1)]
            r += block
            block *= 4

    def _tangent_matrix(self, x: FloatArray, finite: NDArray[np.int64]) -> NDArray[np.bool_]:
        """``(m, N)``: whether the line from each point to each node is tangent there."""
        g = self.graph
        u = g.nodes[finite][None]
        s1 = _side(u, x[:, None, :], g.prev[finite][None])
        s2 = _side(u, x[:, None, :], g.next[finite][None])
        scale = max(float(np.abs(g.nodes).max(initial=1.0)), 1.0) ** 2
        return s1 * s2 >= -1e-18 * scale

    def last_path_length(self, start: ArrayLike) -> float | None:
        """The length (m, inf if none) of the last :meth:`path` asked, if it was from
        ``start`` (the same point, bit for bit); None otherwise. A planner that asked for
        the robot's path this step has its geodesic distance without asking again."""
        x = np.asarray(start, dtype=float).reshape(2)
        if self._last_path is not None and self._last_path[0] == x.tobytes():
            return self._last_path[1]
        return None

    def path(self, start: ArrayLike) -> FloatArray | None:
        """The shortest path from ``start`` to the goal as a ``(k, 2)`` polyline, or None."""
        x = np.asarray(start, dtype=float).reshape(2)
        length, v = self._first_vertex(x)
        self._last_path = (x.tobytes(), length)
        if not np.isfinite(length):
            return None
        pts = [x]
        while v >= 0:
            pts.append(self.graph.nodes[v])
            v = int(self.node_pred[v])
            if v == len(self.graph.nodes):
                break
        pts.append(self.goal)
        return np.array(pts)
