"""A log-odds occupancy grid built from lidar scans (MODEL.md §9).

Each cell holds the log-odds of being occupied; 0 means never observed (unknown). A scan
lowers the log-odds of every cell its beams cross before their return and raises those of
the cells the returns fall in, once per scan and cell (a cell hit by one beam is not cleared
by another beam of the same scan that grazes it). Returns the tracker has found to come from
moving objects are left out, so that people walking by are not burned in as walls.

Written here rather than taken from a library: the occupancy-grid packages on PyPI are tied
to ROS messages or to 3-D point clouds; the update itself is a few numpy lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class GridSnapshot:
    """An immutable copy of what a grid knows, as a planner receives it.

    Attributes
    ----------
    origin
        World position of the lower-left corner of cell ``(0, 0)``, m.
    cell
        Cell size, m.
    occupied
        ``(ny, nx)`` cells believed occupied (row ``i`` is ``y = origin_y + i·cell``).
    observed
        ``(ny, nx)`` cells observed at least once (the others are unknown).
    """

    origin: tuple[float, float]
    cell: float
    occupied: BoolArray
    observed: BoolArray

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (int(self.occupied.shape[0]), int(self.occupied.shape[1]))

    def centres(self) -> tuple[FloatArray, FloatArray]:
        """Cell-centre x (``nx``) and y (``ny``) coordinates, m."""
        ny, nx = self.shape
        return (
            self.origin[0] + (np.arange(nx) + 0.5) * self.cell,
            self.origin[1] + (np.arange(ny) + 0.5) * self.cell,
        )

    def polygons(self) -> shapely.Geometry:
        """The occupied cells as one geometry (:func:`cells_to_geometry`), m."""
        return cells_to_geometry(self.occupied, self.origin, self.cell)

    def unobserved(self, bounds: tuple[float, float, float, float]) -> shapely.Geometry:
        """The cells never observed that meet the box ``bounds`` ``(xmin, ymin, xmax,
        ymax)`` (m), as one geometry (:func:`cells_to_geometry`), m; outside the grid
        nothing."""
        return self._cells_within(~self.observed, bounds)

    def seen_free(self, bounds: tuple[float, float, float, float]) -> shapely.Geometry:
        """The cells observed and not believed occupied (beams have crossed them) that meet
        the box ``bounds`` (m), as one geometry, m; outside the grid nothing."""
        return self._cells_within(self.observed & ~self.occupied, bounds)

    def _cells_within(
        self, mask: BoolArray, bounds: tuple[float, float, float, float]
    ) -> shapely.Geometry:
        ny, nx = self.shape
        c = self.cell
        ox, oy = self.origin
        j0 = max(int(np.floor((bounds[0] - ox) / c)), 0)
        j1 = min(int(np.ceil((bounds[2] - ox) / c)), nx)
        i0 = max(int(np.floor((bounds[1] - oy) / c)), 0)
        i1 = min(int(np.ceil((bounds[3] - oy) / c)), ny)
        if j0 >= j1 or i0 >= i1:
            return shapely.Polygon()
        return cells_to_geometry(mask[i0:i1, j0:j1], (ox + j0 * c, oy + i0 * c), c)

    def digest(self) -> bytes:
        """Bytes that identify the occupied set (for caches)."""
        return (
            np.asarray(self.origin, float).tobytes()
            + np.float64(self.cell).tobytes()
            + np.asarray(self.shape, np.int64).tobytes()
            + np.packbits(self.occupied).tobytes()
        )


def cell_runs(mask: BoolArray, origin: tuple[float, float], cell: float) -> FloatArray:
    """The ``True`` cells of ``mask`` merged along rows: ``(k, 4)`` boxes
    ``xmin, ymin, xmax, ymax`` (m), row ``i`` at ``y0 + i·cell``."""
    pad = np.pad(np.asarray(mask).astype(np.int8), ((0, 0), (1, 1)))
    d = np.diff(pad, axis=1)
    rs, cs = np.nonzero(d == 1)
    _, ce = np.nonzero(d == -1)  # row-major order: the i-th end closes the i-th start
    x0, y0 = origin
    return np.column_stack(
        [x0 + cs * cell, y0 + rs * cell, x0 + ce * cell, y0 + (rs + 1) * cell]
    ).astype(float)


def stacked_runs(runs: FloatArray) -> FloatArray:
    """Row runs (:func:`cell_runs`) of the same extent in x in consecutive rows merged into
    one box: ``(k, 4)`` boxes ``xmin, ymin, xmax, ymax`` (m) covering exactly the same cells,
    fewer where walls run across the rows (a wall one cell wide along y is one box, not one
    per row)."""
    r = np.asarray(runs, dtype=float).reshape(-1, 4)
    if len(r) < 2:
        return r.copy()
    o = np.lexsort((r[:, 1], r[:, 2], r[:, 0]))  # by x0, then x1, then y0
    s = r[o]
    same = (s[1:, 0] == s[:-1, 0]) & (s[1:, 2] == s[:-1, 2]) & (s[1:, 1] == s[:-1, 3])
    first = np.flatnonzero(np.concatenate([[True], ~same]))
    last = np.concatenate([first[1:] - 1, [len(s) - 1]])
    out = s[first].copy()
    out[:, 3] = s[last, 3]
    return out


def cells_to_geometry(
    mask: BoolArray, origin: tuple[float, float], cell: float
) -> shapely.Geometry:
    """Union of the boxes of the ``True`` cells of ``mask`` (row ``i`` at ``y0 + i·cell``), m.

    The cells of a grid form a *coverage* (polygons that meet only along whole shared edges
    or at corners), which GEOS unions by dropping the shared edges
    (:func:`shapely.coverage_union_all`) instead of overlaying polygons: the same region
    (tested against :func:`shapely.union_all`), 10× faster on a 512 × 512 map with 10 % of
    its cells blocked at random (0.3 s against 3.2 s with its simplification). Row runs
    would not do: a run's edge meets those of the rows beside it only in part. Most of the
    vertices where cell edges meet along a straight side are then dropped (Douglas–Peucker
    at tolerance 0: only vertices exactly on a chord go, which cannot change the region;
    one that was the farthest from a chord stays).
    """
    iy, ix = np.nonzero(np.asarray(mask, dtype=bool))
    if len(iy) == 0:
        return shapely.Polygon()
    x0, y0 = origin
    boxes = shapely.box(x0 + ix * cell, y0 + iy * cell, x0 + (ix + 1) * cell, y0 + (iy + 1) * cell)
    return shapely.simplify(shapely.coverage_union_all(boxes), 0.0, preserve_topology=False)


@dataclass
class OccupancyGrid:
    """Log-odds occupancy grid over a rectangle.

    Parameters
    ----------
    bounds
        ``(xmin, ymin, xmax, ymax)`` covered, m.
    cell
        Cell size, m.
    l_hit, l_miss
        Log-odds added for a return in a cell, and for a beam crossing it (negative).
    l_min, l_max
        Clamping bounds of the log-odds (so a cell can change its mind).
    occupied_above
        A cell is occupied when its log-odds exceed this.
    free_below
        A cell is known free when its log-odds are below this.
    """

    bounds: tuple[float, float, float, float]
    cell: float = 0.1
    l_hit: float = 0.85
    l_miss: float = -0.4
    l_min: float = -4.0
    l_max: float = 4.0
    occupied_above: float = 0.6
    free_below: float = -0.6

    def __post_init__(self) -> None:
        if not self.cell > 0:
            raise ValueError(f"grid cell must be > 0 m, got {self.cell}")
        if not self.l_hit > 0 or not self.l_miss < 0:
            raise ValueError(
                f"grid l_hit must be > 0 and l_miss < 0, got {self.l_hit}, {self.l_miss}"
            )
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(f"grid bounds must have positive size, got {self.bounds}")
        self.nx = int(np.ceil((xmax - xmin) / self.cell - 1e-9))
        self.ny = int(np.ceil((ymax - ymin) / self.cell - 1e-9))
        self.origin = (float(xmin), float(ymin))
        self.logodds = np.zeros((self.ny, self.nx))
        self.observed = np.zeros((self.ny, self.nx), dtype=bool)

    # --------------------------------------------------------------------------- queries
    def index(self, points: FloatArray) -> tuple[IntArray, IntArray, BoolArray]:
        """Row, column of the cell of each point, and whether it lies on the grid."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        c = np.floor((p[:, 0] - self.origin[0]) / self.cell).astype(np.int64)
        r = np.floor((p[:, 1] - self.origin[1]) / self.cell).astype(np.int64)
        ok = (c >= 0) & (c < self.nx) & (r >= 0) & (r < self.ny)
        return r, c, ok

    def index_returns(
        self, origin: FloatArray, directions: FloatArray, ranges: FloatArray
    ) -> tuple[IntArray, IntArray, BoolArray]:
        """:meth:`index` of the cells the returns hit, from the sensor ``origin`` (m), unit
        beam ``directions`` ``(P, 2)`` and ``ranges`` (m).

        Each return is taken a hair (a thousandth of a cell) beyond the surface, so that a
        wall lying on a cell boundary lands in the wall's cell. Not more: a return next to a
        wall's corner, pushed farther along a slanting beam, would pass the corner into the
        free cell beside it (seen on Moving AI maps, whose walls lie on cell boundaries,
        with a push of 2 cm: false wall cells that closed passages).
        """
        o = np.asarray(origin, dtype=float).reshape(2)
        r = np.asarray(ranges, dtype=float)
        return self.index(o + np.asarray(directions, dtype=float) * (r + 1e-3 * self.cell)[:, None])

    def occupied(self) -> BoolArray:
        """``(ny, nx)`` cells believed occupied."""
        return self.logodds > self.occupied_above

    def free(self) -> BoolArray:
        """``(ny, nx)`` cells known to be free."""
        return self.logodds < self.free_below

    def occupied_at(self, points: FloatArray) -> BoolArray:
        """Whether each point lies in an occupied cell (off the grid: False)."""
        r, c, ok = self.index(points)
        out = np.zeros(len(r), dtype=bool)
        out[ok] = self.occupied()[r[ok], c[ok]]
        return out

    def free_at(self, points: FloatArray) -> BoolArray:
        """Whether each point lies in a cell known to be free (off the grid: False)."""
        r, c, ok = self.index(points)
        out = np.zeros(len(r), dtype=bool)
        out[ok] = self.logodds[r[ok], c[ok]] < self.free_below
        return out

    def snapshot(self) -> GridSnapshot:
        """An immutable copy of the occupied and observed cells."""
        return GridSnapshot(
            origin=self.origin,
            cell=self.cell,
            occupied=self.occupied().copy(),
            observed=self.observed.copy(),
        )

    # ---------------------------------------------------------------------------- update
    def scan_cells(
        self,
        origin: FloatArray,
        angles: FloatArray,
        ranges: FloatArray,
        max_range: float,
        burn: BoolArray | None = None,
    ) -> tuple[IntArray, IntArray, IntArray]:
        """The cells one scan speaks of, as flat indices (with repeats, in no set order):
        those its beams cross (samples every half cell up to just before each return), those
        its returns that may be written hit, and those its other returns hit (the arguments
        as for :meth:`update`, which writes them)."""
        o = np.asarray(origin, dtype=float).reshape(2)
        ang = np.asarray(angles, dtype=float)
        rng = np.minimum(np.asarray(ranges, dtype=float), max_range)
        hit = np.asarray(ranges) < max_range
        burn = hit if burn is None else (hit & np.asarray(burn, dtype=bool))
        d = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        # Free space: samples every half cell up to just before the return.
        step = 0.5 * self.cell
        stop = np.where(hit, rng - 0.5 * self.cell, rng)
        n = np.maximum(np.floor(stop / step).astype(np.int64) + 1, 0)
        beam = np.repeat(np.arange(len(ang)), n)
        s = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) * step
        pts = o + d[beam] * s[:, None]
        fr, fc, fok = self.index(pts)
        hr, hc, hok = self.index_returns(o, d[hit], rng[hit])
        flat = hr * self.nx + hc
        return fr[fok] * self.nx + fc[fok], flat[hok & burn[hit]], flat[hok & ~burn[hit]]

    def update(
        self,
        origin: FloatArray,
        angles: FloatArray,
        ranges: FloatArray,
        max_range: float,
        burn: BoolArray | None = None,
    ) -> None:
        """Integrate one scan taken at ``origin``.

        Parameters
        ----------
        origin
            Sensor position, m.
        angles, ranges
            ``(B,)`` beam directions (rad, world frame) and measured ranges (m); a range of
            ``max_range`` or more means no return.
        max_range
            The sensor's range, m.
        burn
            ``(B,)`` which returns may be written as occupied (default all); the others
            (returns from moving objects) neither occupy nor clear their cell.
        """
        free_flat, hit_flat, skip_flat = self.scan_cells(origin, angles, ranges, max_range, burn)
        free_flat = np.unique(free_flat)
        hit_flat = np.unique(hit_flat)
        skip_flat = np.unique(skip_flat)  # moving objects: left as they are
        free_flat = np.setdiff1d(free_flat, np.union1d(hit_flat, skip_flat), assume_unique=True)
        lo = self.logodds.reshape(-1)
        lo[free_flat] = np.maximum(lo[free_flat] + self.l_miss, self.l_min)
        lo[hit_flat] = np.minimum(lo[hit_flat] + self.l_hit, self.l_max)
        obs = self.observed.reshape(-1)
        obs[free_flat] = True
        obs[hit_flat] = True
