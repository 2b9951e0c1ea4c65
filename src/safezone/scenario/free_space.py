"""Where a disc robot may stand on a grid map, computed only where a question needs it.

A map problem's start and goal are moved clear of the walls (within a small box around
each) and must lie in one connected part of the free region. On a large map (512 × 512
cells, tens of thousands of wall rectangles) the whole configuration space takes seconds
to build, so :class:`FreeSpace` answers both questions locally and exactly:

* the free region within a box comes from the wall rectangles near it only (the others'
  configuration-space obstacles cannot reach it): the same region as the whole one
  clipped to the box;
* connectivity is first asked of the cells that lie wholly in the free region (each
  wholly free cell, and the segment between the centres of two side-by-side ones, is free,
  so cells connected side by side are connected in the free region too); a point joins
  the wholly free cells it sees within its box. Disconnection is asked of the cells that
  may hold free points (every cell but the wall cells and those that the grown walls on
  two opposite sides cover): a path in the free region runs through such cells, each
  next to the last by a side or a corner, so points in different groups of them are not
  connected. Only when neither proves anything (a passage narrower than a wholly free
  cell) is the whole region built and asked.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.ndimage import binary_dilation, label

from safezone.geometry.minkowski import configuration_space
from safezone.geometry.shapes import disc_vertices
from safezone.mapping.occupancy import stacked_runs
from safezone.scenario.movingai import GridMap

FloatArray = NDArray[np.float64]

#: The disc robot is this polygon (as the scenarios build it).
_DISC_VERTICES = 16
#: The map's edge is kept this multiple of the radius away (a mitred inward buffer).
_EDGE_FACTOR = 1.05
#: Half side of the box about a point in which it looks for wholly free sub-cells, m.
_LINK_REACH = 1.5
#: Each cell is split at least this many times along each axis for the wholly free test ...
_SPLIT = 4
#: ... and at most this many, so that a door one cell wide holds wholly free sub-cells.
_MAX_SPLIT = 8


def sub_cells(cell: float, radius: float) -> int:
    """How many times to split a cell of ``cell`` m along each axis for the wholly free
    test: :data:`_SPLIT`, or more (up to :data:`_MAX_SPLIT`) when a door one cell wide is
    open to the disc of ``radius`` m. Its free passage is ``w = cell − 2·1.05·radius``
    wide, anywhere against the sub-cells' grid, so it holds a whole sub-cell once they are
    no wider than ``w / 2``: on 8room_000 at 1 m cells, 6 sub-cells of 0.17 m in a passage
    of 0.37 m, where quarter cells never fit and every problem through a door built the
    whole region (2.2 s of a 3 s build)."""
    w = cell - 2 * radius * _EDGE_FACTOR
    for n in range(_SPLIT, _MAX_SPLIT + 1):
        if w > 0 and cell / n <= w / 2:
            return n
    return _SPLIT


class FreeSpace:
    """The closed region where the reference point of a disc robot of ``radius`` (m) may
    be on ``grid`` with cells of ``cell`` m: inside the map's box shrunk by
    ``1.05·radius`` (mitred), outside every wall cell grown by the robot's 16-gon."""

    def __init__(self, grid: GridMap, cell: float, radius: float):
        self.grid, self.cell, self.radius = grid, float(cell), float(radius)
        # (runs stacked down the rows: the same walls in fewer boxes, so fewer pieces to
        # sum and unite: 8room_000's 28,657 runs at 1 m cells are 9,612 boxes,
        # maze512-4-0's 23,616 at 0.5 m are 6,449)
        self.rects = stacked_runs(grid.rectangles(cell))
        self.bounds = tuple(float(b) for b in grid.bounds(cell))
        self._disc = disc_vertices(radius, _DISC_VERTICES)
        self.split = sub_cells(self.cell, self.radius)
        self._inner = shapely.box(*self.bounds).buffer(-radius * _EDGE_FACTOR, join_style="mitre")
        self._whole: shapely.Geometry | None = None
        self._labels: NDArray[np.int32] | None = None
        self._possible: NDArray[np.int32] | None = None

    # ------------------------------------------------------------------------ regions
    def local(self, lo: FloatArray, hi: FloatArray) -> shapely.Geometry:
        """The free region within the box ``lo``–``hi`` (m), exact."""
        box = shapely.box(lo[0], lo[1], hi[0], hi[1])
        r = self.radius
        near = (
            (self.rects[:, 0] <= hi[0] + r)
            & (self.rects[:, 2] >= lo[0] - r)
            & (self.rects[:, 1] <= hi[1] + r)
            & (self.rects[:, 3] >= lo[1] - r)
        )
        region = shapely.intersection(self._inner, box)
        if near.any():
            region = shapely.difference(region, self._cspace(self.rects[near]))
        return region

    def whole(self) -> shapely.Geometry:
        """The whole free region (prepared; built on first use: seconds on a large map)."""
        if self._whole is None:
            free = self._inner
            if len(self.rects):
                free = shapely.difference(free, self._cspace(self.rects))
            shapely.prepare(free)
            self._whole = free
        return self._whole

    def _cspace(self, rects: FloatArray) -> shapely.Geometry:
        """The configuration-space obstacles of wall rectangles ``(k, 4)`` (m)."""
        a, b, c, d = rects.T
        boxes = np.stack([np.column_stack(q) for q in ((a, b), (c, b), (c, d), (a, d))], axis=1)
        return configuration_space(list(boxes), self._disc, convex=True)

    def _padded(self) -> NDArray[np.bool_]:
        """The wall cells, flipped so that row i lies at y = i·cell (as the rectangles),
        with a ring of wall cells around them (the map's edge)."""
        return np.pad(self.grid.occupied[::-1], 1, constant_values=True)

    # -------------------------------------------------------------------- connectivity
    def connected(self, s: FloatArray, g: FloatArray) -> bool:
        """Whether ``s`` and ``g`` (free points, m) lie in one connected part of the free
        region."""
        a, b = self._links(s), self._links(g)
        if a & b:
            return True
        la, lb = self._possible_label(s), self._possible_label(g)
        if la and lb and la != lb:
            return False
        whole = self.whole()
        for part in shapely.get_parts(whole):
            if part.covers(shapely.Point(s)):
                return bool(part.covers(shapely.Point(g)))
        return False

    def _cell_labels(self) -> NDArray[np.int32]:
        """Labels of the side-by-side connected parts of the wholly free sub-cells (a
        cell split ``split`` × ``split``, :func:`sub_cells`; 0: not wholly free). A sub-cell is
        wholly free when every wall cell, and the map's edge (a ring of wall cells), is
        farther from it than ``1.05·radius``: the robot's polygon lies in its circle, so
        the sub-cell then meets no configuration-space obstacle and lies in the shrunk
        box. Walls are unions of sub-cells, and the distance between two sub-cells' boxes
        is that between the first's centre and the 3 × 3 block of centres about the
        second (per axis, the index gap less one, not below zero), so growing the wall
        sub-cells by that block and then by the disc of that radius gives it exactly. (Sub-cells,
        not cells: the free passage through a door one cell wide lies in its middle.)"""
        if self._labels is None:
            n = self.split
            occ = np.repeat(np.repeat(self._padded(), n, axis=0), n, axis=1)
            grown = binary_dilation(occ, structure=np.ones((3, 3), bool))
            # Within 1.05·radius of a grown sub-cell's centre: a dilation by the disc of
            # that radius in sub-cells (the same as a distance transform's threshold, and
            # cheaper on millions of sub-cells).
            reach = (self.radius * _EDGE_FACTOR + 1e-9) / (self.cell / n)
            k = int(np.floor(reach))
            dy, dx = np.mgrid[-k : k + 1, -k : k + 1]
            near = binary_dilation(grown, structure=dx * dx + dy * dy <= reach * reach)
            wholly = ~near[n:-n, n:-n]
            self._labels = label(wholly)[0].astype(np.int32)
        return self._labels

    def _possible_label(self, p: FloatArray) -> int:
        """The group (8-connected) of cells that may hold free points in which ``p`` lies
        (0: its cell is not among them, when ``p`` lies on the edge of a covered one)."""
        if self._possible is None:
            occ = self._padded()
            # The robot's polygon reaches out at least its inradius along the axes (and the
            # shrunk edge 1.05·radius): a cell no wider than twice that between two wall
            # cells (or a wall and the edge) is covered.
            reach = min(self.radius * np.cos(np.pi / _DISC_VERTICES), self.radius * _EDGE_FACTOR)
            covered = occ[1:-1, 1:-1].copy()
            if self.cell < 2 * reach:  # (strictly: touching grown walls leave a seam)
                covered |= occ[:-2, 1:-1] & occ[2:, 1:-1]  # below and above
                covered |= occ[1:-1, :-2] & occ[1:-1, 2:]  # left and right
            self._possible = label(~covered, structure=np.ones((3, 3), bool))[0]
        ny, nx = self._possible.shape
        c = int(np.floor((p[0] - self.bounds[0]) / self.cell))
        r = int(np.floor((p[1] - self.bounds[1]) / self.cell))
        if not (0 <= r < ny and 0 <= c < nx):
            return 0
        return int(self._possible[r, c])

    def _links(self, p: FloatArray) -> set[int]:
        """Labels of the wholly free sub-cells whose centre ``p`` sees within its box."""
        labels = self._cell_labels()
        ny, nx = labels.shape
        x0, y0 = self.bounds[0], self.bounds[1]
        sub = self.cell / self.split
        k = int(np.ceil(_LINK_REACH / sub))
        c = int(np.floor((p[0] - x0) / sub))
        r = int(np.floor((p[1] - y0) / sub))
        if 0 <= r < ny and 0 <= c < nx and labels[r, c] > 0:  # p in a wholly free one
            return {int(labels[r, c])}
        rr, cc = np.mgrid[max(r - k, 0) : min(r + k + 1, ny), max(c - k, 0) : min(c + k + 1, nx)]
        rr, cc = rr.ravel(), cc.ravel()
        keep = labels[rr, cc] > 0
        rr, cc = rr[keep], cc[keep]
        if len(rr) == 0:
            return set()
        # One sub-cell per group is enough: the nearest of each.
        centres = np.column_stack([x0 + (cc + 0.5) * sub, y0 + (rr + 0.5) * sub])
        order = np.argsort(np.hypot(*(centres - p).T), kind="stable")
        lab = labels[rr[order], cc[order]]
        first = np.unique(lab, return_index=True)[1]
        pick = order[np.sort(first)]
        lo = np.minimum(centres[pick].min(axis=0), p) - 1e-6
        hi = np.maximum(centres[pick].max(axis=0), p) + 1e-6
        region = self.local(lo, hi)
        ends = centres[pick]
        segs = shapely.linestrings(np.stack([np.broadcast_to(p, ends.shape), ends], 1))
        seen = shapely.covers(region, segs)
        return {int(v) for v in labels[rr[pick][seen], cc[pick][seen]]}
