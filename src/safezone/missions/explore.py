"""The explore mission (MODEL.md §9): frontier-based exploration, then the best route to B.

:class:`ExplorePlanner` wraps any planner. While frontiers are left it hands the inner
planner a frontier target as its goal; when none is left it hands it the mission's goal
``B``. While it explores, :attr:`ExplorePlanner.exploring` is True, and the simulator does
not count a pass through ``B`` as the end of the episode.

The target (``order``):

* ``"nearest"`` (MODEL.md §9): the reachable frontier cell with the shortest
  path, re-chosen whenever the map is republished.
* ``"tour"``: the frontier cells are grouped into regions; each region's stop is its cell
  nearest to the robot by the shortest path; the shortest open tour over the ``tour_size``
  nearest stops (:func:`~safezone.missions.tour.open_tour`, on the grid's shortest-path
  lengths between them) gives the next one (the TSP view of exploration). The tour is
  planned again when its stop is seen (no longer by a frontier), reached or given up, and
  every ``tour_period`` seconds as the map grows. Measured, it sees all *later* than the
  nearest frontier (``arena`` from 10 starts: 83.4 s against 67.5 s at the median, later
  from every start; the README's tables): seeing a region from afar clears its
  neighbours on the way, which a tour over the regions as they are does not know. It is
  kept as the measured alternative.
* ``"gain"``: each frontier region's stop (as for ``"tour"``) is weighed by the unknown area
  the lidar would see from it (:func:`~safezone.mapping.gain.visible_unknown_area`), the
  stop of the largest ``gain·exp(-gain_decay·distance)`` first (González-Baños & Latombe,
  IJRR 2002), among the ``tour_size`` nearest. It sees most of a place far sooner than
  the nearest frontier where the distance counts for little, and leaves small pieces
  behind that it fetches at the end (the README's tables: on ``arena`` from 10 starts 90 %
  seen in 27.1 s instead of 46.2 s at the median, all in 104.4 s instead of 67.5 s; on
  ``lak303d`` all seen at 1,776 s against 1,297 s).
* ``"sweep"`` (the default, :data:`DEFAULT_ORDER`; an extension of MODEL.md §9, measured in
  the README against the others): the gain order's stop (at ``λ`` = :data:`SWEEP_DECAY`)
  says where to head, and the robot *sweeps up* on the way what it would otherwise leave
  behind: it goes first to the nearest stop whose detour (the path to it and on to the
  heading stop, less the path straight there) is at most ``detour`` m. Gain alone leaves
  the pockets that only a near view shows (a nook at the tip of an obstacle, the far side
  of a pillar beyond the lidar's range from the way, an alcove) and fetches them one by
  one across the map at the end; the nearest first leaves large open regions behind
  instead. Measured (the README's tables, on the version before the planner's bends
  past a near corner): ``arena`` from 10 starts all seen in 58.5 s at
  the median against 67.5 s for the nearest frontier, sooner from 7 of them; ``lak303d``
  from 3 starts 90 % seen sooner from all three (814.8 s against 1,035.8 s at the median),
  all seen sooner from one (1,317.5 s against 1,297.0 s at the median; the previous
  version's sweep was sooner from all three): which finishes it first turns on small
  changes of the trajectories.

A target is given up after ``patience`` seconds without getting closer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import binary_dilation, distance_transform_edt, label

from safezone.control.base import Planner
from safezone.errors import SafezoneError
from safezone.mapping.frontiers import frontier_cells
from safezone.mapping.gain import visible_unknown_area
from safezone.mapping.occupancy import GridSnapshot
from safezone.missions.tour import open_tour
from safezone.planning.geodesic import geodesic_map
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.sensing.lidar import DEFAULT_RANGE
from safezone.types import Decision, Observation, RobotSpec, StaticMap

FloatArray = NDArray[np.float64]

#: The ways of choosing the next frontier target (see the module docstring).
ORDERS = ("nearest", "tour", "gain", "sweep")
#: The order of ``safezone explore`` and :class:`ExplorePlanner` unless told otherwise.
DEFAULT_ORDER = "sweep"
_EIGHT = np.ones((3, 3), dtype=bool)
#: ``λ`` of ``gain·exp(-λ·distance)`` by default, 1/m: the gain order's and the sweep's.
GAIN_DECAY, SWEEP_DECAY = 0.1, 0.3
#: ``order="sweep"``: the longest detour to a stop on the way by default, m.
DETOUR = 4.0


class ExplorePlanner:
    """Explore first, then go to the goal (see the module docstring).

    Parameters
    ----------
    inner
        The planner that drives the robot to each goal.
    reach
        Distance at which a frontier target counts as reached, m.
    patience
        Time without getting closer to a target before it is given up, s.
    margin
        Clearance from walls of the robot's path to a frontier, m.
    min_frontier
        Smallest frontier region worth a trip, cells.
    order
        One of :data:`ORDERS` (see the module docstring); :data:`DEFAULT_ORDER` by default.
    tour_period
        With ``order="tour"``: the tour is planned again at least this often, s.
    tour_size
        With ``order="tour"``: the frontier regions (the nearest) the tour visits; more than
        :data:`~safezone.missions.tour.MAX_EXACT` are ordered by the nearest neighbour and
        2-opt. With ``order="gain"``: the regions (the nearest) weighed.
    gain_decay
        With ``order="gain"``: ``λ`` of ``gain·exp(-λ·distance)``, 1/m (0.1: a stop 10 m
        farther must promise e ≈ 2.7 times the area). None: :data:`GAIN_DECAY` (0.1), and
        :data:`SWEEP_DECAY` (0.3) with ``order="sweep"``.
    gain_floor
        With ``order="gain"``: added to every stop's gain, m² (the weight is
        ``(gain + gain_floor)·exp(-λ·distance)``): small pieces left to fetch, which
        promise about as little as one another, are then taken by their distance rather
        than by a square metre more or less. 0 by default: measured with 5 m², ``arena``
        was explored in 95.8 s instead of 151.5 s (no more going back and forth between
        such pieces), but ``lak303d`` was 90 % seen at 997 s instead of 626 s.
    sensor_range
        With ``order="gain"``: the lidar's range, m (the gain's rays reach this far;
        by default the lidar's own default).
    detour
        With ``order="sweep"``: the longest detour taken to a stop on the way to the gain
        order's, m.

    ``gain_decay``, ``gain_floor``, ``sensor_range`` and ``tour_size`` apply to ``"sweep"``
    as to ``"gain"``.
    """

    def __init__(
        self,
        inner: Planner,
        reach: float = 0.5,
        patience: float = 20.0,
        margin: float = 0.0,
        min_frontier: int = 3,
        order: str = DEFAULT_ORDER,
        tour_period: float = 5.0,
        tour_size: int = 40,
        gain_decay: float | None = None,
        gain_floor: float = 0.0,
        sensor_range: float = DEFAULT_RANGE,
        detour: float = DETOUR,
    ):
        if order not in ORDERS:
            raise SafezoneError(f"explore: order must be one of {ORDERS}, got {order!r}")
        if not tour_period > 0:
            raise SafezoneError(f"explore: tour_period must be > 0 s, got {tour_period!r}")
        if isinstance(tour_size, bool) or not isinstance(tour_size, int) or tour_size < 1:
            raise SafezoneError(f"explore: tour_size must be an integer >= 1, got {tour_size!r}")
        if gain_decay is None:
            gain_decay = SWEEP_DECAY if order == "sweep" else GAIN_DECAY
        if not (np.isfinite(gain_decay) and gain_decay >= 0):
            raise SafezoneError(f"explore: gain_decay must be >= 0 per m, got {gain_decay!r}")
        if not (np.isfinite(sensor_range) and sensor_range > 0):
            raise SafezoneError(f"explore: sensor_range must be > 0 m, got {sensor_range!r}")
        if not (np.isfinite(gain_floor) and gain_floor >= 0):
            raise SafezoneError(f"explore: gain_floor must be >= 0 m², got {gain_floor!r}")
        if not (np.isfinite(detour) and detour >= 0):
            raise SafezoneError(f"explore: detour must be >= 0 m, got {detour!r}")
        self.detour = float(detour)
        self.gain_decay = float(gain_decay)
        self.gain_floor = float(gain_floor)
        self.sensor_range = float(sensor_range)
        self.inner = inner
        self.name = f"explore+{inner.name}"
        self.reach = float(reach)
        self.patience = float(patience)
        self.margin = float(margin)
        self.min_frontier = int(min_frontier)
        self.order = order
        self.tour_period = float(tour_period)
        self.tour_size = int(tour_size)
        self.exploring = True

    def config(self) -> dict[str, Any]:
        """Parameters of this planner and of the inner one."""
        return {
            "mission": "explore",
            "reach": self.reach,
            "patience": self.patience,
            "margin": self.margin,
            "min_frontier": self.min_frontier,
            "order": self.order,
            **(
                {"tour_period": self.tour_period, "tour_size": self.tour_size}
                if self.order == "tour"
                else {}
            ),
            **(
                {
                    "tour_size": self.tour_size,
                    "gain_decay": self.gain_decay,
                    "gain_floor": self.gain_floor,
                    "sensor_range": self.sensor_range,
                }
                if self.order in ("gain", "sweep")
                else {}
            ),
            **({"detour": self.detour} if self.order == "sweep" else {}),
            "inner": self.inner.name,
            **{f"inner.{k}": v for k, v in self.inner.config().items()},
        }

    def reset(
        self,
        goal: ArrayLike,
        static_map: StaticMap,
        robot: RobotSpec,
        dt: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        """See :class:`~safezone.control.base.Planner`."""
        self.goal = np.asarray(goal, dtype=float).reshape(2)
        self.robot = robot
        self.dt = float(dt)
        self.rng = rng
        self.exploring = True
        self.target: FloatArray | None = None
        self._given_up: list[FloatArray] = []
        self._version = -1
        self._best = np.inf
        self._since = 0.0
        self._toured = -np.inf
        self._map = static_map
        self.inner.reset(self.goal, static_map, robot, dt, rng)

    def _retarget(self, obs: Observation) -> None:
        smap = obs.static_map
        at = np.asarray(obs.robot.position, dtype=float)
        if (
            self.order == "tour"
            and self.target is not None
            and obs.time - self._toured < self.tour_period
            and self._still_frontier(smap, self.target)
        ):
            return  # the tour's stop is still worth the trip
        target = self._choose(smap, at)
        self._toured = obs.time
        if target is None:
            self.exploring = False
            self.target = None
            self.inner.reset(self.goal, smap, self.robot, self.dt, self.rng)
            return
        if self.target is None or np.linalg.norm(target - self.target) > 1e-9:
            self.target = target
            self._best, self._since = np.inf, obs.time
            self.inner.reset(target, smap, self.robot, self.dt, self.rng)

    def _choose(self, smap: StaticMap, at: FloatArray) -> FloatArray | None:
        """The next frontier target from ``at`` by :attr:`order` (the module docstring), or
        None if no reachable frontier is left."""
        snap = smap.grid
        if snap is None:
            return None
        geo = geodesic_map(smap, self.robot.shape, self.margin)
        assert isinstance(geo, GridGeodesicMap)
        frontier = frontier_cells(snap, self.min_frontier)
        if not frontier.any():
            return None
        # Cells the robot can stand on within its own radius of a frontier cell.
        k = self._reach_cells(snap)
        near = binary_dilation(frontier, np.ones((3, 3), bool), iterations=k)
        cand = near & geo.free_cells
        if not cand.any():
            return None
        dist = geo.to_goal(at).cell_dist
        rows, cols = np.nonzero(cand & np.isfinite(dist))
        if len(rows) == 0:
            return None
        xs, ys = snap.centres()
        pts = np.column_stack([xs[cols], ys[rows]])
        d = dist[rows, cols]
        for g in self._given_up:
            d = np.where(np.linalg.norm(pts - g, axis=1) < 2 * self.reach, np.inf, d)
        # Not where the robot already stands: it would see nothing new there.
        d = np.where(np.linalg.norm(pts - at, axis=1) < self.reach, np.inf, d)
        if not np.isfinite(d).any():
            return None
        if self.order == "nearest":
            return pts[int(np.argmin(d))]
        # Each candidate cell belongs to the region of its nearest frontier cell; a region's
        # stop is its candidate with the shortest path from the robot.
        labels, _ = label(frontier, structure=_EIGHT)
        _, (ir, ic) = distance_transform_edt(~frontier, return_indices=True)
        region = labels[ir[rows, cols], ic[rows, cols]]
        ok = np.flatnonzero(np.isfinite(d))
        by = np.lexsort((d[ok], region[ok]))
        first = np.ones(len(by), dtype=bool)
        first[1:] = region[ok][by][1:] != region[ok][by][:-1]
        stops = ok[by[first]]
        stops = stops[np.argsort(d[stops], kind="stable")][: self.tour_size]
        flat = rows[stops] * snap.occupied.shape[1] + cols[stops]
        if self.order in ("gain", "sweep"):
            gain = visible_unknown_area(snap, pts[stops], self.sensor_range)
            # (log form: the same argmax; a stop that promises nothing counts 1e-9 m²)
            score = np.log(np.maximum(gain + self.gain_floor, 1e-9)) - self.gain_decay * d[stops]
            head = int(np.argmax(score))
            if self.order == "gain":
                return pts[stops[head]]
            return pts[stops[self._sweep(geo, d[stops], flat, head)]]
        pair = geo.cell_distances(flat)[:, flat]
        return pts[stops[open_tour(d[stops], pair)[0]]]

    def _sweep(
        self,
        geo: GridGeodesicMap,
        d: FloatArray,
        flat: NDArray[np.int64],
        head: int,
    ) -> int:
        """The stop to go to first with ``order="sweep"`` (the module docstring): ``d`` the
        path length to each stop (m), ``flat`` their cells, ``head`` the gain order's
        choice."""
        onward = geo.cell_distances(flat[head : head + 1])[0, flat]
        on_the_way = np.flatnonzero(d + onward - d[head] <= self.detour)  # holds ``head``
        return int(on_the_way[np.argmin(d[on_the_way])])

    def _reach_cells(self, snap: GridSnapshot) -> int:
        """How many cells from a frontier cell the robot may stand and still count as at
        it: its circumradius and the path margin, and one cell more."""
        r = float(np.sqrt((self.robot.shape**2).sum(axis=1)).max())
        return int(np.ceil((r + self.margin) / snap.cell)) + 1

    def _still_frontier(self, smap: StaticMap, target: FloatArray) -> bool:
        """Whether a frontier cell is still within the robot's reach of ``target`` (its
        region has not been seen yet)."""
        snap = smap.grid
        if snap is None:
            return False
        k = self._reach_cells(snap)
        c = int(np.floor((target[0] - snap.origin[0]) / snap.cell))
        row = int(np.floor((target[1] - snap.origin[1]) / snap.cell))
        ny, nx = snap.occupied.shape
        r0, r1 = max(row - k - 1, 0), min(row + k + 2, ny)
        c0, c1 = max(c - k - 1, 0), min(c + k + 2, nx)
        if r0 >= r1 or c0 >= c1:
            return False
        window = GridSnapshot(
            snap.origin, snap.cell, snap.occupied[r0:r1, c0:c1], snap.observed[r0:r1, c0:c1]
        )
        near = frontier_cells(window, 1)
        rr, cc = np.nonzero(near)
        if not (0 <= row < ny and 0 <= c < nx) or snap.occupied[row, c]:
            return False
        return bool(len(rr)) and bool(
            (np.maximum(np.abs(rr + r0 - row), np.abs(cc + c0 - c)) <= k).any()
        )

    def plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        if self.exploring:
            p = np.asarray(obs.robot.position, dtype=float)
            if self.target is not None:
                gap = float(np.linalg.norm(p - self.target))
                if gap < self.reach:
                    self._given_up.append(self.target)  # reached: never again
                    self.target = None
                elif gap < self._best - 0.05:
                    self._best, self._since = gap, obs.time
                elif obs.time - self._since > self.patience:
                    self._given_up.append(self.target)
                    self.target = None
            if self.target is None or obs.static_map.version != self._version:
                self._version = obs.static_map.version
                self._retarget(obs)
        dec = self.inner.plan(obs)
        dec.info["exploring"] = self.exploring
        if self.target is not None:
            dec.info["frontier_target"] = [round(float(v), 3) for v in self.target]
        return dec
