"""A time-aware value of where the robot stands: the time to the goal past people who keep
walking.

The paper's rule scores a motion by ``|SP(x, B)|``, the static shortest path left from
where it takes the robot. That value does not know that someone will walk across the way:
in a crowd, the step that looks best now can lead where the way is about to close, and a
step aside or a wait would have been quicker.

:class:`TimeToGoal` is the value that knows: on a grid about the robot, by dynamic
programming backwards over ``T`` steps of ``dt``, the least time to the goal of a robot
that moves at most ``v_max`` per step (or waits) and stays out of every object's nominal
future (its shape's circumscribed disc, grown by the robot's and a margin, moving at its
observed velocity; the margin at most :data:`STANDING_MARGIN` for one that stands, unless a
wider ``standing_margin`` is asked); after ``T``
steps, ``|SP(x, B)| / v_max``. The planner adds the *delay* it finds (the value less the
same sweep with nobody about, which cancels the grid's own error) to ``|SP(x₁, B)|``. It
is a value, not a constraint: the safe zones and the shield still decide what is
admissible; this only ranks what they admit.

Written by hand because it is the planner's own model: a backward Bellman sweep on a
time-expanded grid, a few separable ``scipy.ndimage.minimum_filter1d`` passes per step (no
library takes moving discs and a geodesic terminal cost).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from safezone.geometry.shapes import max_radius
from safezone.types import ObjectKind, TrackedObject

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

#: Grid cells per robot step ``v_max·dt``. A step moves the robot to any cell of the
#: footprint ``|Δ| ≤ 2.25`` cells: straight moves of 2 cells, knight's moves of √5, so no
#: direction is slower than ``v_max`` and none more than 12 % faster (the delay, a
#: difference of two sweeps on the same grid, cancels most of that).
CELLS_PER_STEP = 2
#: The footprint's reach, cells.
_REACH = 2.25
#: An object slower than this stands (m/s) ...
STANDS = 0.1
#: ... and is kept at most this far from (m): a wide berth of someone who stands by the
#: goal would keep the robot from it.
STANDING_MARGIN = 0.1
#: A wider berth of one who stands (``standing_margin``) leaves this much of a way (m)
#: between them and the goal: people standing at their own goals beside the robot's
#: (``crowd-20``) would otherwise close it.
GOAL_PASSAGE = 0.5
#: Terminal values are computed in square tiles of this many cells a side, kept per goal
#: field (the robot's window moves about two cells a step; most of it was computed before).
TILE = 16


class TerminalTiles:
    """``|SP(x, B)|`` (m) on the cell centres of a grid aligned to multiples of ``cell``
    (m), computed cell by cell on demand and kept (for one goal field ``distance``) in
    square tiles of :data:`TILE` cells, NaN where not computed yet."""

    def __init__(self, distance: Callable[[FloatArray], FloatArray], cell: float):
        self.distance = distance
        self.cell = float(cell)
        self._tiles: dict[tuple[int, int], FloatArray] = {}

    def window(self, i0: int, j0: int, n: int) -> FloatArray:
        """Values ``(n, n)`` of the cells ``(i0 + r, j0 + c)`` (row: y, column: x).

        Only the window's cells not computed before are asked for, in one query: the
        robot's window moves about two cells a step, so a step asks for a strip of about
        ``2n`` cells (whole tiles on new ground would come in bursts of ``TILE·n`` cells
        every ``TILE / 2`` steps)."""
        t = TILE
        keys = [
            (ti, tj)
            for ti in range(i0 // t, (i0 + n - 1) // t + 1)
            for tj in range(j0 // t, (j0 + n - 1) // t + 1)
        ]
        if len(self._tiles) + len(keys) > 4096:
            self._tiles.clear()
        out = np.empty((n, n))
        spans: list[tuple[FloatArray, int, int]] = []
        for ti, tj in keys:
            tile = self._tiles.get((ti, tj))
            if tile is None:
                tile = self._tiles[(ti, tj)] = np.full((t, t), np.nan)
            r0, c0 = max(i0, ti * t), max(j0, tj * t)
            r1, c1 = min(i0 + n, (ti + 1) * t), min(j0 + n, (tj + 1) * t)
            part = tile[r0 - ti * t : r1 - ti * t, c0 - tj * t : c1 - tj * t]
            out[r0 - i0 : r1 - i0, c0 - j0 : c1 - j0] = part
            spans.append((part, r0 - i0, c0 - j0))
        rows, cols = np.nonzero(np.isnan(out))
        if len(rows):
            # (one query for all of them: the goal field's work is shared by its points)
            pts = self.cell * np.column_stack([j0 + cols, i0 + rows]).astype(float)
            out[rows, cols] = np.asarray(self.distance(pts), dtype=float)
            for part, r, c in spans:  # (views of the tiles: written back in place)
                part[...] = out[r : r + part.shape[0], c : c + part.shape[1]]
        return out


def _min_footprint(v: FloatArray) -> FloatArray:
    """The least of each cell's footprint (``|Δ| ≤ 2.25`` cells: the union of a 5 × 3 and a
    3 × 5 box), over the last two axes, by four separable passes."""
    m3 = ndimage.minimum_filter1d(v, 3, axis=-1, mode="nearest")
    m5 = ndimage.minimum_filter1d(v, 5, axis=-1, mode="nearest")
    a = ndimage.minimum_filter1d(m5, 3, axis=-2, mode="nearest")
    b = ndimage.minimum_filter1d(m3, 5, axis=-2, mode="nearest")
    return np.minimum(a, b)


def _disc_offsets(radius_cells: float) -> tuple[IntArray, IntArray]:
    r = int(np.ceil(radius_cells))
    dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
    inside = dx**2 + dy**2 <= radius_cells**2
    return dy[inside], dx[inside]


class TimeToGoal:
    """The value of one step (see the module docstring).

    Parameters
    ----------
    centre
        The robot's position, m.
    goal
        The goal, m; within half a cell of it counts as arrived.
    objects
        What to keep out of (those of circumscribed radius above ``max_object_radius`` m, walls
        as tracks, are left to the zones).
    robot_radius, v_max, dt, steps, margin
        The robot's circumscribed radius (m), top speed (m/s), the step (s), the steps
        ``T`` looked ahead, and the clearance kept from each object's disc (m).
    standing_margin
        The clearance kept from one that stands (m), where it leaves
        :data:`GOAL_PASSAGE` of a way to the goal (less near the goal, never below
        ``min(margin, STANDING_MARGIN)``, which is all it gets with 0, the default).
    terminal
        ``|SP(x, B)|`` on the grid's cells (:class:`TerminalTiles` of cell
        ``v_max·dt / CELLS_PER_STEP``).
    keep_steps
        The steps (1..T) whose delay :meth:`delay` gives.
    """

    def __init__(
        self,
        centre: FloatArray,
        goal: FloatArray,
        objects: Sequence[TrackedObject],
        robot_radius: float,
        v_max: float,
        dt: float,
        steps: int,
        margin: float,
        terminal: TerminalTiles,
        max_object_radius: float = 1.0,
        keep_steps: Sequence[int] = (1,),
        standing_margin: float = 0.0,
    ):
        self.dt, self.steps = float(dt), int(steps)
        self.goal = np.asarray(goal, dtype=float)
        self.standing_margin = float(standing_margin)
        cell = self.cell = terminal.cell
        # Cells the robot can reach by step t lie within _REACH·t of the centre's cell.
        i0, j0, n = self.window_of(centre, cell, steps)
        self.n = n
        half = n // 2
        self.origin = np.array([j0, i0], dtype=float) * cell  # (x, y) of cell (0, 0), m
        value = terminal.window(i0, j0, n) / v_max
        walls = ~np.isfinite(value)
        gi = np.arange(n)
        gy, gx = (i0 + gi)[:, None] * cell, (j0 + gi)[None, :] * cell
        at_goal = (gx - goal[0]) ** 2 + (gy - goal[1]) ** 2 <= (0.5 * cell) ** 2
        fixed = np.where(walls, np.inf, np.where(at_goal, 0.0, np.nan))
        occ = self._occupancy(objects, robot_radius, margin, max_object_radius, i0, j0)
        # Channel 0: with the objects; channel 1: nobody about.
        v = np.stack([value, value])
        keep = ~np.isnan(fixed)
        v[:, keep] = fixed[keep]
        v[0][occ[self.steps]] = np.inf
        self._kept: dict[int, FloatArray] = {}
        for t in range(self.steps - 1, 0, -1):
            # Only the cells the robot can reach by step t matter (within h of the centre's
            # cell); the footprint reads 2 cells farther, at step t + 1, all still valid.
            h = int(np.ceil(_REACH * t)) + 1
            lo, hi = half - h - 2, half + h + 3
            inner = slice(lo + 2, hi - 2)
            box = _min_footprint(v[:, lo:hi, lo:hi])[:, 2:-2, 2:-2] + self.dt
            v[:, inner, inner] = box
            sub = v[:, inner, inner]
            fx = fixed[inner, inner]
            keep = ~np.isnan(fx)
            sub[:, keep] = fx[keep]
            sub[0][occ[t][inner, inner]] = np.inf
            if t in keep_steps:
                # (no delay where the walls already rule the cell out)
                walled = np.isinf(v[1])
                self._kept[t] = np.where(walled, 0.0, v[0] - np.where(walled, 0.0, v[1]))

    @staticmethod
    def window_of(centre: FloatArray, cell: float, steps: int) -> tuple[int, int, int]:
        """The grid about ``centre`` (m) for ``steps``: its first row and column and its
        size (cells)."""
        half = int(np.ceil(_REACH * steps)) + 2
        c0 = np.round(np.asarray(centre, float) / cell).astype(int)
        return int(c0[1]) - half, int(c0[0]) - half, 2 * half + 1

    def _occupancy(
        self,
        objects: Sequence[TrackedObject],
        robot_radius: float,
        margin: float,
        max_object_radius: float,
        i0: int,
        j0: int,
    ) -> BoolArray:
        """``occ[t]``: the cells (row, column) within each object's disc, grown by the
        robot's radius and ``margin`` (m; for an object that stands at most
        :data:`STANDING_MARGIN`, or ``standing_margin`` where the way to the goal allows),
        where its nominal motion has it at step ``t`` (0..T)."""
        n, cell, steps = self.n, self.cell, self.steps
        occ = np.zeros((steps + 1, n, n), dtype=bool)
        if not objects:
            return occ
        pos = np.array([o.position for o in objects], dtype=float).reshape(-1, 2)
        vel = np.array(
            [np.zeros(2) if o.kind == ObjectKind.STATIC else o.velocity for o in objects],
            dtype=float,
        ).reshape(-1, 2)
        rad = np.array([max_radius(o.shape) for o in objects])
        keep = rad <= max_object_radius
        moving = np.hypot(vel[:, 0], vel[:, 1]) > STANDS
        # One who stands: the floor, or the wider berth where it leaves a way to the goal
        # (its disc, grown so, and the robot's at the goal GOAL_PASSAGE apart, and a cell).
        room = np.hypot(*(pos - self.goal).T) - rad - robot_radius - cell - GOAL_PASSAGE
        standing = np.maximum(min(margin, STANDING_MARGIN), np.minimum(self.standing_margin, room))
        grow = robot_radius + np.where(moving, margin, standing)
        t = np.arange(steps + 1)
        # Radii to the cell (a stamp per distinct radius: people share theirs).
        r_cells = np.round((rad[keep] + grow[keep]) / cell * 4) / 4
        for r in np.unique(r_cells):
            dy, dx = _disc_offsets(float(r))
            mine = np.flatnonzero(keep)[r_cells == r]
            # Centre cells of each object at each step, (objects, T + 1, 2) as (col, row).
            at = pos[mine, None, :] + vel[mine, None, :] * (t[None, :, None] * self.dt)
            cc = np.round(at / cell).astype(int) - np.array([j0, i0])
            rows = cc[..., 1][..., None] + dy  # (objects, T + 1, stamp)
            cols = cc[..., 0][..., None] + dx
            tt = np.broadcast_to(t[None, :, None], rows.shape)
            ok = (rows >= 0) & (rows < n) & (cols >= 0) & (cols < n)
            occ[tt[ok], rows[ok], cols[ok]] = True
        return occ

    def delay(self, points: FloatArray, step: int = 1) -> FloatArray:
        """The time lost to the objects (s) from points ``(m, 2)`` (m) at step ``step`` (one
        of ``keep_steps``; the points within its reach): the value less the same with
        nobody about, interpolated bilinearly (inf where any of the four cells about a
        point is inf, or off the grid)."""
        d = self._kept[step]
        f = (np.asarray(points, float) - self.origin) / self.cell
        j0 = np.floor(f).astype(int)
        w = f - j0
        n = self.n
        ok = (j0 >= 0).all(axis=1) & (j0 < n - 1).all(axis=1)
        out = np.full(len(f), np.inf)
        j, i = j0[ok, 0], j0[ok, 1]
        wx, wy = w[ok, 0], w[ok, 1]
        with np.errstate(invalid="ignore"):
            out[ok] = (
                d[i, j] * (1 - wx) * (1 - wy)
                + d[i, j + 1] * wx * (1 - wy)
                + d[i + 1, j] * (1 - wx) * wy
                + d[i + 1, j + 1] * wx * wy
            )
        return np.where(np.isnan(out), np.inf, out)
