"""A reference for exploration: the route that sees everything when the map is known.

An explorer that does not know the map is measured by the time it takes to see it all
(Explore-Bench's T_full). How good a time is depends on the place, so the benchmark puts
beside it the length of a route that sees the same reachable area with the same lidar when
the map *is* known: the watchman route, NP-hard (Chin & Ntafos, 1988), here approximated
in the usual two stages (art-gallery viewpoints, then a tour over them; e.g. Bircher et
al., "Three-dimensional coverage path planning via viewpoint resampling and tour
optimization", Autonomous Robots 2016):

1. **Viewpoints**: candidates on a lattice (``spacing``) of the cells the robot can reach;
   each one's view is one scan of the robot's own lidar against the true walls, the cells
   its grid would mark observed (:meth:`~safezone.mapping.occupancy.OccupancyGrid.
   scan_cells`, what ``update`` writes), so a cell counts as seen exactly as it does for the
   explorer. A greedy set cover (lazy, Minoux's accelerated greedy) picks viewpoints until
   every cell any candidate sees is seen.
2. **Tour**: the shortest open tour from the start over them (:func:`~safezone.missions.
   tour.open_tour`) on the robot's shortest-path lengths (its configuration space on the
   true map).
3. **Pruning and resampling**: the robot sees all along the way, not only at the
   viewpoints, so a viewpoint whose cells the route that skips it (by the shortest path
   from the one before to the one after) still sees, together with the rest of the route,
   is dropped; and a viewpoint is moved to a lattice point within two spacings that
   shortens its two legs while everything is still seen (Bircher et al.'s resampling). The
   survivors are ordered again where that is shorter; repeated until nothing changes, so
   the length only falls. The route is scanned every ``scan_step``.

From a state of an exploration (``start``: where the explorer is; ``seen``: what its grid
has observed) the same stages give the route that sees what is left: beside the distance the
explorer still drives, it tells how much of its excess is the order it fetches what is left
in and how much what it left behind.

The result is an upper bound on the shortest route that sees every cell the candidates see
(every stage is a heuristic), so an explorer's distance over it *under*-states how far the
explorer is from the best possible; ``length / v_max`` is a lower bound on the time of any
robot driving that route.

Written here because no library of the field plans coverage over a 2-D occupancy grid with
a given sensor model from a Python API (the coverage planners of ROS, such as
``full_coverage_path_planner``, sweep with a tool footprint, not a range sensor's view).
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from safezone.missions.coverage import true_reach
from safezone.missions.tour import open_tour
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.scenario.scenario import Scenario
from safezone.sensing.lidar import geometry_edges
from safezone.sensing.lidar_perception import LidarPerception

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Lattice spacing of the candidate viewpoints by default, m.
SPACING = 1.0
#: Distance between the scans taken along the route by default, m (the explorer's own
#: spacing at 1 m/s and 0.25 s steps).
SCAN_STEP = 0.25


@dataclass(frozen=True)
class KnownMapRoute:
    """The known-map coverage route of a scenario (see the module docstring).

    Attributes
    ----------
    viewpoints
        ``(k, 2)`` the stops in the order driven, the start first, m.
    path
        ``(m, 2)`` the route as a polyline (shortest paths between the stops), m.
    length_m
        Length of ``path``, m.
    coverage
        Fraction of the reachable area (:func:`~safezone.missions.coverage.reachable_area`)
        that the scans along ``path`` see.
    candidates
        Number of candidate viewpoints considered.
    """

    viewpoints: FloatArray
    path: FloatArray
    length_m: float
    coverage: float
    candidates: int

    def summary(self, driven: float | None = None) -> dict[str, float | int | None]:
        """The route's figures for a results file: its length (m), viewpoints (the start
        not counted), candidates and coverage, and, given the distance an explorer
        ``driven`` (m) until it had seen all, that distance over the route's length."""
        return {
            "length_m": round(self.length_m, 3),
            "viewpoints": len(self.viewpoints) - 1,
            "candidates": self.candidates,
            "coverage": round(self.coverage, 4),
            "path_at_full_over_route": (
                None
                if driven is None or self.length_m <= 0
                else round(float(driven) / self.length_m, 3)
            ),
        }


class _Views:
    """What the robot's lidar sees of the reachable area from a point of the true map."""

    def __init__(self, scenario: Scenario):
        self.sensor = LidarPerception(scenario.world)
        self.grid = self.sensor.estimator.grid
        self.cell = self.grid.cell
        self.snapshot = self.grid.snapshot()
        #: The robot's shortest paths on the true map and the cells its reference point
        #: reaches from the start.
        self.geo, self.reach, area = true_reach(scenario, self.snapshot)
        self.area = area.reshape(-1)
        self.edges = geometry_edges(scenario.world.walls)
        self.angles = self.sensor.lidar.angles(0.0)

    def cells(self, p: FloatArray) -> IntArray:
        """Flat indices of the reachable area's cells one scan from ``p`` observes."""
        return np.flatnonzero(self._observe([p]).reshape(-1) & self.area)

    def along(self, path: FloatArray, step: float) -> BoolArray:
        """The reachable area's cells the scans every ``step`` m along ``path`` observe."""
        pts = [path[-1]]
        for a, b in itertools.pairwise(path):
            n = max(1, int(np.ceil(float(np.linalg.norm(b - a)) / step)))
            pts += [a + (b - a) * s for s in np.arange(n) / n]
        return self._observe(pts).reshape(-1) & self.area

    def _observe(self, points: list[FloatArray]) -> BoolArray:
        """``(ny, nx)`` cells observed by one scan from each point: those the scan's beams
        cross or its returns hit (:meth:`OccupancyGrid.scan_cells`; what a scan observes
        does not depend on what the grid held, and every return of the static walls is
        written)."""
        seen = np.zeros(self.grid.logodds.size, dtype=bool)
        for p in points:
            ranges = self.sensor.lidar.scan(p, self.edges)
            free, hit, _ = self.grid.scan_cells(p, self.angles, ranges, self.sensor.lidar.max_range)
            seen[free] = True
            seen[hit] = True
        return seen.reshape(self.grid.logodds.shape)


def _greedy_cover(views: list[IntArray], size: int, seen: BoolArray) -> list[int]:
    """Indices of ``views`` that together see every cell any of them sees beyond ``seen``
    (lazy greedy: a view's gain only falls as others are taken, so a stale gain bounds it)."""
    covered = seen.copy()
    wanted = np.zeros(size, dtype=bool)
    for v in views:
        wanted[v] = True
    wanted &= ~covered
    heap = [(-int(wanted[v].sum()), i) for i, v in enumerate(views)]
    heapq.heapify(heap)
    chosen: list[int] = []
    while heap and wanted.any():
        _, i = heapq.heappop(heap)
        gain = int(wanted[views[i]].sum())
        if gain == 0:
            continue
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, i))
            continue
        chosen.append(i)
        wanted[views[i]] = False
    return chosen


def known_map_route(
    scenario: Scenario,
    spacing: float = SPACING,
    scan_step: float = SCAN_STEP,
    start: ArrayLike | None = None,
    seen: BoolArray | None = None,
) -> KnownMapRoute:
    """The known-map coverage route of ``scenario`` from its start (see the module
    docstring), or from a state of an exploration: the route from ``start`` that sees what
    ``seen`` has not.

    Parameters
    ----------
    scenario
        The place; its static walls are the map, its robot's body the configuration space.
    spacing
        Lattice spacing of the candidate viewpoints, m.
    scan_step
        Distance between the scans taken along the route, m.
    start
        Where the route starts, m (None: the scenario's start); it must be where the
        robot can be, reachable from the scenario's start.
    seen
        ``(ny, nx)`` cells already observed, on the grid of the robot's lidar map of this
        scenario (an explorer's ``observed`` at some step); None: nothing.

    Returns
    -------
    KnownMapRoute
        Its ``coverage`` counts ``seen`` with what the route sees.
    """
    for name, value in (("spacing", spacing), ("scan_step", scan_step)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"known_map_route: {name} must be > 0 m, got {value!r}")
    given_start = start
    try:
        start = np.asarray(scenario.start if start is None else start, dtype=float)
    except (TypeError, ValueError):
        start = np.full(1, np.nan)
    if start.shape != (2,) or not np.isfinite(start).all():
        raise ValueError(
            f"known_map_route: start must be a finite point (x, y), m, got {given_start!r}"
        )
    vw = _Views(scenario)
    if not np.isfinite(vw.geo.to_goal(np.asarray(scenario.start, float)).distance(start[None]))[0]:
        raise ValueError(
            f"known_map_route: start {start.tolist()} is not where the robot can get to "
            "from the scenario's start"
        )
    if seen is not None:
        seen = np.asarray(seen)
        if seen.dtype != np.bool_ or seen.shape != vw.snapshot.observed.shape:
            raise ValueError(
                "known_map_route: seen must be a boolean array of the robot's grid, shape "
                f"{vw.snapshot.observed.shape}, got {seen.dtype} {seen.shape}"
            )
    xs, ys = vw.snapshot.centres()
    k = max(1, round(spacing / vw.cell))
    rows, cols = np.nonzero(vw.reach[::k, ::k])
    lattice = np.column_stack([xs[::k][cols], ys[::k][rows]])
    views = [vw.cells(p) for p in lattice]
    # ``given``: what was seen before the route (none of its business); the legs must see
    # the rest of what any candidate or the start sees.
    given = np.zeros(vw.area.size, dtype=bool) if seen is None else seen.reshape(-1) & vw.area
    seen0 = given.copy()
    seen0[vw.cells(start)] = True
    target = seen0.copy()
    for v in views:
        target[v] = True
    target &= ~given
    tour = _Tour(vw, scan_step, target, [start])
    route = tour.ordered([0] + tour.add(lattice[_greedy_cover(views, vw.area.size, seen0)]))
    while True:
        route, dropped = tour.pruned(route)
        route, moved = tour.resampled(route, lattice, _RESAMPLE_RADIUS * spacing)
        if not (dropped or moved):
            break
        # Ordered again where that is shorter and still sees all (so the length only falls
        # and the loop ends).
        again = tour.ordered(route)
        if tour.length(again) < tour.length(route) - 1e-9 and tour.sees_all(again):
            route = again
    ways = [tour.segment(a, b)[0] for a, b in itertools.pairwise(route)]
    path = np.vstack([ways[0]] + [w[1:] for w in ways[1:]]) if ways else start[None]
    seen = seen0 | tour.count(route).astype(bool)
    area = int(vw.area.sum())
    return KnownMapRoute(
        viewpoints=np.array([tour.stops[i] for i in route]),
        path=path,
        length_m=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
        coverage=float(seen[vw.area].sum() / area) if area else 1.0,
        candidates=len(lattice),
    )


class _Tour:
    """Stops, the shortest paths between them and what the scans along those paths see."""

    def __init__(self, views: _Views, scan_step: float, target: BoolArray, stops: list[FloatArray]):
        self.geo: GridGeodesicMap = views.geo
        self.views, self.scan_step, self.target = views, scan_step, target
        self.stops = list(stops)
        self._segments: dict[tuple[int, int], tuple[FloatArray, BoolArray]] = {}

    def add(self, points: FloatArray) -> list[int]:
        """Indices of new stops at ``points``."""
        first = len(self.stops)
        self.stops += [np.asarray(p, dtype=float) for p in points]
        return list(range(first, len(self.stops)))

    def distances(self, i: int, to: list[int]) -> FloatArray:
        """Shortest-path lengths from stop ``i`` to the stops ``to``, m."""
        pts = np.array([self.stops[j] for j in to]).reshape(-1, 2)
        return np.asarray(self.geo.to_goal(self.stops[i]).distance(pts), dtype=float)

    def segment(self, i: int, j: int) -> tuple[FloatArray, BoolArray]:
        """The shortest path from stop ``i`` to stop ``j`` and the cells its scans see."""
        a, b = (i, j) if i < j else (j, i)
        if (a, b) not in self._segments:
            way = self.geo.path(self.stops[a], self.stops[b])
            way = np.array([self.stops[a], self.stops[b]]) if way is None else way
            self._segments[(a, b)] = (way, self.views.along(way, self.scan_step))
        way, seen = self._segments[(a, b)]
        return (way if a == i else way[::-1]), seen

    def count(self, route: list[int]) -> IntArray:
        """How many of the route's legs see each cell."""
        count = np.zeros(self.views.area.size, dtype=np.int64)
        for a, b in itertools.pairwise(route):
            count += self.segment(a, b)[1]
        return count

    def length(self, route: list[int]) -> float:
        """Length of the route's legs, m."""
        return sum(
            float(np.linalg.norm(np.diff(self.segment(a, b)[0], axis=0), axis=1).sum())
            for a, b in itertools.pairwise(route)
        )

    def sees_all(self, route: list[int]) -> bool:
        return bool((self.count(route)[self.target] > 0).all()) or len(route) == 1

    def ordered(self, ids: list[int]) -> list[int]:
        """``ids`` (the start first) as the shortest open tour from the start."""
        rest = ids[1:]
        if not rest:
            return list(ids)
        d0 = self.distances(ids[0], rest)
        pair = np.array([self.distances(i, rest) for i in rest])
        return [ids[0]] + [rest[o] for o in open_tour(d0, np.minimum(pair, pair.T))]

    def _change(self, route: list[int], i: int, new: int | None) -> IntArray:
        """What the legs' count changes by when stop ``route[i]`` is replaced by ``new``
        (None: dropped, the legs joined)."""
        a, b = route[i - 1], route[i]
        c = route[i + 1] if i + 1 < len(route) else None
        change = -self.segment(a, b)[1].astype(np.int64)
        if c is not None:
            change = change - self.segment(b, c)[1]
        via = [a] if new is None else [a, new]
        if new is not None:
            change = change + self.segment(a, new)[1]
        if c is not None:
            change = change + self.segment(via[-1], c)[1]
        return change

    def pruned(self, route: list[int]) -> tuple[list[int], bool]:
        """The route without every stop whose cells the route skipping it still sees."""
        route, count, dropped, i = list(route), self.count(route), False, 1
        while i < len(route):
            trial = count + self._change(route, i, None)
            if (trial[self.target] > 0).all():
                count, dropped = trial, True
                del route[i]
            else:
                i += 1
        return route, dropped

    def resampled(
        self, route: list[int], lattice: FloatArray, radius: float
    ) -> tuple[list[int], bool]:
        """The route with each stop moved, where that shortens its two legs, to the
        lattice point within ``radius`` m that shortens them most while everything is
        still seen (Bircher et al.'s viewpoint resampling)."""
        route, count, moved = list(route), self.count(route), False
        for i in range(1, len(route)):
            a, b = route[i - 1], route[i]
            c = route[i + 1] if i + 1 < len(route) else None
            near = lattice[np.linalg.norm(lattice - self.stops[b], axis=1) <= radius]
            if len(near) == 0:
                continue
            ids = self.add(near)
            ends = [a] if c is None else [a, c]
            now = self.distances(b, ends).sum()
            via = sum(self.distances(e, ids) for e in ends)
            for j in np.argsort(via, kind="stable")[:_RESAMPLE_TRIALS]:
                if via[j] >= now - _RESAMPLE_GAIN:
                    break
                route[i] = ids[int(j)]
                trial = count + self._change(route[:i] + [b] + route[i + 1 :], i, ids[int(j)])
                if (trial[self.target] > 0).all():
                    count, moved = trial, True
                    break
                route[i] = b
        return route, moved


#: Viewpoint resampling: the candidates tried per stop (those that shorten its legs most),
#: the least shortening worth a move (m), and how far a stop may move in one pass (in
#: lattice spacings).
_RESAMPLE_TRIALS, _RESAMPLE_GAIN, _RESAMPLE_RADIUS = 6, 0.25, 2.0
