"""Where a sliding door hidden in its wall may come out: wall ends beside a gap.

A scan sees the faces of walls, never inside them. A sliding door that is open when the
robot arrives lies in its wall's pocket, where no scan has seen it or seen it move, so the
map's memory of structure seen to move (:class:`~safezone.types.MovableStructure` built by
:func:`safezone.tracking.estimator.movable_structures`) holds nothing there, and the first
sign of the door is its panel leaving the wall's end into the doorway, at a machine's speed.
The only sound reading of a site that declares such doors is that *any* wall end beside a
gap the door could close may let a panel out. This module finds those ends on the
occupancy grid:

* a cell is a **wall end** in direction ``d`` (one of the grid's four axes) when it is
  occupied, the cell ahead of it is not, and the occupied run behind it along ``d`` is
  longer than the wall is thick across ``d`` (a wall's end, not the face of its side: a
  panel slides along its wall);
* the **gap** ahead of it is the run of unoccupied cells (free or unseen) up to the next
  occupied cell along ``d`` (the map's bounds count as a wall); a door spans it when it is
  no wider than ``span`` (with a cell of slack each side for the walls' rasterisation) and
  the wall behind is at least half as long as the gap (a pocket holds the panel that closes
  it, or half of a bi-parting pair); a gap none of whose cells has been seen is left out
  (the inside of a counter whose far faces are still unseen, where the robot cannot be);
* each 8-connected group of such ends facing one way is a
  :class:`~safezone.types.MovableStructure`: its source those end cells, its region the gap
  cells ahead of them grown by one cell (as for structure seen to move), its speed bound the
  site's declared machine speed. The passive-safety shield
  (:class:`~safezone.control.shield.PassiveSafetyShield`) then keeps the robot, while its
  body is in a doorway, out of reach of a panel that may come out of either end: it crosses
  away from the ends, or slowly near them; and ``safezone`` never plans to stand in the
  doorway (its goal aside), where the shield would let it stop and the door close on it.

Measured (README, "A door hidden in its wall"): on ``default-door-hidden`` the lidar robot
is no longer at fault with the door no scan saw (6 of seeds 0-99 before); on ``default``
228 successes of 300 seeds against 226, for 0.38 s more per success. The search costs
about 2.3 ms a step on ``default``'s grid, 12 % of the perception update
(``benchmarks/hidden_doors_cost.py``).

Hand-written because it is a reading of this project's grid and of what a door is, not a
general algorithm a library offers; the scans of runs use NumPy's cumulative maxima.
Limits: only walls running along the grid's axes have ends here (a diagonal wall's cells
make runs of one or two); a door that slides out of a wall's side is not a sliding door.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from safezone.mapping.occupancy import cells_to_geometry
from safezone.types import MovableStructure

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

_EIGHT = np.ones((3, 3), dtype=bool)


def _runs(mask: BoolArray, axis: int, forward: bool) -> IntArray:
    """Per cell, the length of the run of ``True`` cells that ends at it coming along
    ``axis`` in the increasing (``forward``) or decreasing direction (0 where ``False``),
    cells."""
    m = mask if axis == 1 else mask.T
    if not forward:
        m = m[:, ::-1]
    idx = np.arange(m.shape[1])
    last_false = np.maximum.accumulate(np.where(m, -1, idx), axis=1)
    run = np.where(m, idx - last_false, 0)
    if not forward:
        run = run[:, ::-1]
    return run if axis == 1 else run.T


@dataclass(frozen=True)
class _Candidate:
    """A group of wall ends facing one way and the gap ahead of them (cells of the box
    ``rows, cols``), before the test that the gap has been seen."""

    rows: slice
    cols: slice
    region: BoolArray
    structure: MovableStructure
    key: tuple[int, int, int, int, bytes, bytes]


def _candidates(
    occupied: BoolArray,
    origin: tuple[float, float],
    cell: float,
    most: int,
    speed: float,
    known: dict[tuple[int, int, int, int, bytes, bytes], _Candidate],
) -> list[_Candidate]:
    """Every group of wall ends with a gap of at most ``most`` cells ahead (see the module
    docstring), whether or not its gap has been seen. A group found before (in ``known``,
    by its box and cells) is reused with its geometry: most changes of a map are elsewhere."""
    padded = np.pad(occupied, 1, constant_values=True)  # the map's bounds are walls
    free = ~padded
    # Runs along each axis, coming each way: of occupied cells and of unoccupied ones.
    occ_runs = {(a, f): _runs(padded, a, f) for a in (0, 1) for f in (True, False)}
    free_runs = {(a, f): _runs(free, a, f) for a in (0, 1) for f in (True, False)}
    out: list[_Candidate] = []
    for axis in (1, 0):  # along x (columns), then along y (rows)
        # The wall's thickness across this axis: its occupied run through each cell.
        across = occ_runs[(1 - axis, True)] + occ_runs[(1 - axis, False)] - 1
        for forward in (True, False):
            step = 1 if forward else -1
            along = occ_runs[(axis, forward)]  # the wall behind the cell, itself included
            # The gap ahead of a cell: the unoccupied run starting at the next cell (the
            # roll wraps the padding's cells, occupied, onto each other).
            gap = np.roll(free_runs[(axis, not forward)], -step, axis=axis)
            ends = padded & (gap >= 1) & (gap <= most) & (along > across) & (2 * along >= gap)
            if not ends.any():
                continue
            labels, _ = ndimage.label(ends, structure=_EIGHT)
            # Each unoccupied cell lies in the gap of the occupied cell nearest behind it.
            n = padded.shape[axis]
            pos = np.arange(n).reshape((1, n) if axis == 1 else (n, 1))
            owner = np.clip(pos - step * free_runs[(axis, forward)], 0, n - 1)
            gaps = np.where(free, np.take_along_axis(labels, owner, axis=axis), 0)
            labels, gaps = labels[1:-1, 1:-1], gaps[1:-1, 1:-1]  # the padding cut away
            for lab, box in enumerate(ndimage.find_objects(np.maximum(labels, gaps)), start=1):
                if box is None:
                    continue
                # The box grown by one cell, where the region's growth reaches.
                rows = slice(max(box[0].start - 1, 0), box[0].stop + 1)
                cols = slice(max(box[1].start - 1, 0), box[1].stop + 1)
                source = labels[rows, cols] == lab
                region = gaps[rows, cols] == lab
                if not source.any() or not region.any():
                    continue  # an end on the map's edge
                key = (
                    rows.start,
                    rows.stop,
                    cols.start,
                    cols.stop,
                    source.tobytes(),
                    region.tobytes(),
                )
                found = known.get(key)
                if found is None:
                    at = (origin[0] + cols.start * cell, origin[1] + rows.start * cell)
                    grown = ndimage.binary_dilation(region, structure=_EIGHT)
                    found = _Candidate(
                        rows,
                        cols,
                        region,
                        MovableStructure(
                            source=cells_to_geometry(source, at, cell),
                            region=cells_to_geometry(grown, at, cell),
                            speed_limit=speed,
                        ),
                        key,
                    )
                out.append(found)
    return out


class HiddenDoors:
    """The wall ends beside a gap a hidden sliding door could close, as
    :class:`~safezone.types.MovableStructure` (see the module docstring), kept up to date
    with a grid: the ends are found again only when its occupied cells change.

    Parameters
    ----------
    span
        The widest gap (m) a door of the site may close (0: no hidden doors, none found).
    speed_limit
        The doors' declared speed bound, m/s.
    """

    def __init__(self, span: float, speed_limit: float):
        self.span = float(span)
        self.speed_limit = float(speed_limit)
        self._occupied: BoolArray | None = None
        self._candidates: list[_Candidate] = []

    def find(
        self,
        occupied: BoolArray,
        observed: BoolArray,
        origin: tuple[float, float],
        cell: float,
    ) -> tuple[MovableStructure, ...]:
        """The structures of the grid given.

        Parameters
        ----------
        occupied, observed
            ``(ny, nx)`` cells believed occupied and cells ever observed (row ``i`` at
            ``y = origin_y + i·cell``). A gap none of whose cells has been observed is left
            out: it is the inside of something seen only from outside (a counter, a
            pillar), where the robot's body cannot be.
        origin, cell
            The grid's lower-left corner and cell size, m (the same at every call).
        """
        occupied = np.asarray(occupied, dtype=bool)
        if self.span <= 0 or self.speed_limit <= 0 or not occupied.any():
            return ()
        if self._occupied is None or not np.array_equal(occupied, self._occupied):
            most = int(np.floor(self.span / cell + 1e-9)) + 2  # a cell of slack each side
            known = {c.key: c for c in self._candidates}
            self._candidates = _candidates(occupied, origin, cell, most, self.speed_limit, known)
            self._occupied = occupied.copy()
        seen = np.asarray(observed, dtype=bool)
        return tuple(
            c.structure for c in self._candidates if (c.region & seen[c.rows, c.cols]).any()
        )
