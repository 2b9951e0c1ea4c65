"""From scans to what a planner sees: the static map and the tracked objects.

One :meth:`LidarEstimator.update` per scan, in this order:

1. Returns that fall in or next to a confirmed cell of the static map as last published are
   explained by it (as are those beyond the map's bounds, its edge).
2. The others are clustered and tracked (:class:`~safezone.tracking.tracker.Tracker`).
3. A cluster is *moving* when its track has recently had most of its returns in cells the
   grid knew to be free (something is where nothing was). Moving returns are not written into
   the grid; all others are, and every beam clears the cells it crosses. (A track's
   centroid speed is no test: the centroid of a wall's visible part moves as the robot
   does.)
4. The grid's occupied and observed cells are published as the new static map when they
   have changed and ``publish_period`` has passed since the last publication, or at once
   when a newly occupied cell lies within ``urgent_radius`` of the robot (planners rebuild
   their distance fields when the occupied cells differ); until then, far new walls reach
   the planner as tracks.

The estimator sees only scans and the robot's pose: it works as well on a real robot's
scans as on the simulator's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage

from safezone.errors import check_fields, integer_at_least, non_negative, positive
from safezone.mapping.hidden_doors import HiddenDoors
from safezone.mapping.occupancy import GridSnapshot, OccupancyGrid, cells_to_geometry
from safezone.mapping.recent_scans import RecentScans
from safezone.tracking.tracker import Tracker, TrackerParams
from safezone.types import MovableStructure, ObjectKind, StaticMap, TrackedObject
from safezone.world.speed_limits import ISO_13855_APPROACH_SPEED

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Clustering distance: this many beam spacings at the return's range, at least _EPS_MIN m.
_SPACINGS, _EPS_MIN = 4.0, 0.12
#: A return is next to an occluder when a neighbouring beam's range is shorter by this, m.
_OCCLUDER_GAP = 0.15
#: Grids of up to this many cells republish the static map at every scan.
_SMALL_GRID = 50_000
#: A static track has moved when at least this many, and this share, of its earlier
#: returns are seen through by a scan (one could be a beam's rounding at a corner).
_MOVED_MIN_POINTS, _MOVED_FRACTION = 3, 0.05


@dataclass
class EstimatorParams:
    """Parameters of :class:`LidarEstimator`.

    Attributes
    ----------
    cell
        Grid cell size, m.
    publish_period
        Shortest time between two publications of the static map, s (``None``: every scan
        on grids of up to 50,000 cells, where rebuilding the planner's distance fields
        takes a few milliseconds, and every second on larger ones).
    confirmed_above
        Log-odds above which a mapped cell explains the returns in and next to it. A cell
        is in the map after one return, but explains returns only once it has had more:
        a person who walked through unseen space leaves cells hit once, and returns there
        must still be tracked.
    urgent_radius
        A newly occupied cell this close to the robot (m) is published at once, whatever
        ``publish_period`` says.
    history
        Past positions handed to the planner per object.
    breakpoint_incidence
        Returns of neighbouring beams are taken as one surface when they are no farther
        apart than a straight surface seen at this angle would put them, rad (see
        :func:`surface_links`). 5°: Borges & Aldon suggest 10°, which still split the top
        of the patrolling robot of ``default`` seen at 7°; over 30 seeds of ``default``,
        classification at 12 scans was 0.936 without the test, 0.941 with 10° and 0.948
        with 5° (``benchmarks/perception.py``).
    recent_scans, beyond_margin
        A return counts as falling in known-free space when its cell was seen free and
        one of the last ``recent_scans`` scans had the beams on either side of it go beyond
        it by more than ``beyond_margin`` (m; see
        :class:`~safezone.mapping.recent_scans.RecentScans`).
    tracker
        Tracking parameters.
    """

    cell: float = 0.1
    publish_period: float | None = None
    confirmed_above: float = 1.5
    urgent_radius: float = 1.5
    history: int = 8
    breakpoint_incidence: float = float(np.radians(5.0))
    recent_scans: int = 40
    beyond_margin: float = 0.05
    tracker: TrackerParams = field(default_factory=TrackerParams)

    def __post_init__(self) -> None:
        check_fields(
            self,
            {
                "cell": (positive, "> 0 m"),
                "publish_period": (lambda v: v is None or non_negative(v), "None or >= 0 s"),
                "confirmed_above": (lambda v: bool(np.isfinite(v)), "a finite log-odds"),
                "urgent_radius": (non_negative, ">= 0 m"),
                "history": (integer_at_least(2), "an integer >= 2"),
                "breakpoint_incidence": (lambda v: 0 < v < np.pi / 2, "in (0, π/2) rad"),
                "recent_scans": (integer_at_least(1), "an integer >= 1"),
                "beyond_margin": (non_negative, ">= 0 m"),
                "tracker": (lambda v: isinstance(v, TrackerParams), "a TrackerParams"),
            },
        )


@dataclass
class ScanResult:
    """What one update found (for plots and evaluation).

    Attributes
    ----------
    points
        ``(P, 2)`` returns of the scan, m.
    beam
        ``(P,)`` beam index of each return.
    track
        ``(P,)`` track id of each return (−1: explained by the static map).
    moving
        ``(P,)`` whether each return was judged to come from a moving thing.
    """

    points: FloatArray
    beam: IntArray
    track: IntArray
    moving: NDArray[np.bool_]


def surface_links(
    beams: IntArray,
    points: FloatArray,
    ranges: FloatArray,
    spacing: float,
    incidence: float,
) -> tuple[IntArray, NDArray[np.bool_]]:
    """Which returns of neighbouring beams lie on one surface: the adaptive breakpoint
    detector (Borges & Aldon 2004).

    Two returns of neighbouring beams (``spacing`` rad apart) on one straight surface seen
    at an incidence of at least ``incidence`` (rad, from the surface) are at most
    ``r·sin(Δφ) / sin(incidence − Δφ)`` apart, ``r`` the nearer range (m). Returns that far
    apart are a surface seen at a grazing angle (the top of a patrolling robot seen nearly
    edge-on gives returns 10–30 cm apart at 3 m, each of which would otherwise be a track
    of its own); farther, a break between two things.

    Returns
    -------
    first
        ``(P − 1,)`` index of the first return of each pair of consecutive returns.
    same
        Whether the pair are neighbouring beams on one surface.
    """
    first = np.arange(max(len(beams) - 1, 0))
    if len(first) == 0 or spacing <= 0 or incidence <= spacing:
        return first, np.zeros(len(first), dtype=bool)
    adjacent = np.diff(beams) == 1
    gap = np.linalg.norm(np.diff(points, axis=0), axis=1)
    r = np.minimum(ranges[:-1], ranges[1:])
    limit = r * np.sin(spacing) / np.sin(incidence - spacing)
    return first, adjacent & (gap <= limit)


def _any_near(
    test: Callable[[IntArray, IntArray], NDArray[np.bool_]],
    rows: IntArray,
    cols: IntArray,
    k: int,
    shape: tuple[int, ...],
) -> NDArray[np.bool_]:
    """Whether ``test`` holds for a cell within ``k`` cells (rows and columns) of each given
    cell, cells off the grid excluded: a dilation read only where the returns fell, so a
    scan costs its returns, not the grid's size."""
    out = np.zeros(len(rows), dtype=bool)
    for dr in range(-k, k + 1):
        for dc in range(-k, k + 1):
            i, j = rows + dr, cols + dc
            on = (i >= 0) & (i < shape[0]) & (j >= 0) & (j < shape[1])
            out[on] |= test(i[on], j[on])
    return out


class LidarEstimator:
    """Occupancy mapping and tracking from scans (see the module docstring).

    Parameters
    ----------
    bounds
        ``(xmin, ymin, xmax, ymax)`` of the area, m.
    params
        Estimator parameters.
    movable_speed
        Declared speed bound (m/s) of what may come out of structure seen to move (see
        :class:`~safezone.types.MovableStructure`), and of the site's doors.
    door_span
        The widest gap (m) a sliding door of the site may close: every wall end beside a
        gap up to this wide may let a panel out that no scan has seen
        (:mod:`safezone.mapping.hidden_doors`), published with the structure seen to move.
        0 (the default): the site declares no such doors.
    """

    def __init__(
        self,
        bounds: tuple[float, float, float, float],
        params: EstimatorParams | None = None,
        movable_speed: float = ISO_13855_APPROACH_SPEED,
        door_span: float = 0.0,
    ):
        self.params = params or EstimatorParams()
        self.movable_speed = float(movable_speed)
        self.door_span = door_span
        check_fields(self, {"door_span": (non_negative, "a finite number of metres >= 0")})
        self.door_span = float(door_span)
        self._doors = HiddenDoors(self.door_span, self.movable_speed)
        self.bounds = tuple(float(b) for b in bounds)
        self.grid = OccupancyGrid(self.bounds, self.params.cell)  # type: ignore[arg-type]
        period = self.params.publish_period
        if period is None:
            period = 0.0 if self.grid.nx * self.grid.ny <= _SMALL_GRID else 1.0
        self.publish_period = float(period)
        self.tracker = Tracker(self.params.tracker)
        self._recent = RecentScans(self.params.recent_scans, self.params.beyond_margin)
        # Cells once confirmed occupied, and those of them later seen free (vacated).
        self._held = np.zeros((self.grid.ny, self.grid.nx), dtype=bool)
        self._vacated = np.zeros_like(self._held)
        self._movable: tuple[MovableStructure, ...] = ()
        # The union of the published structures' regions (prepared), or None.
        self._structure_area: shapely.Geometry | None = None
        self._vacated_new = False
        self._published: GridSnapshot = self.grid.snapshot()
        self._published_at = -np.inf
        self._version = 0
        self.static_map = self._make_map()

    def _make_map(self) -> StaticMap:
        snap = self._published
        return StaticMap(
            obstacles=snap.polygons(),
            bounds=self.bounds,  # type: ignore[arg-type]
            version=self._version,
            grid=snap,
            movable=self._movable,
        )

    def update(
        self,
        t: float,
        origin: FloatArray,
        angles: FloatArray,
        ranges: FloatArray,
        max_range: float,
    ) -> ScanResult:
        """Integrate one scan taken at time ``t`` (s) from ``origin`` (m).

        Parameters
        ----------
        angles, ranges
            ``(B,)`` world-frame beam directions (rad) and ranges (m; ``max_range``: none).
        max_range
            The sensor's range, m.
        """
        o = np.asarray(origin, dtype=float).reshape(2)
        ang = np.asarray(angles, dtype=float)
        rng = np.asarray(ranges, dtype=float)
        hit = np.flatnonzero(rng < max_range)
        d = np.stack([np.cos(ang[hit]), np.sin(ang[hit])], axis=1)
        pts = o + d * rng[hit, None]
        r, c, ok = self.grid.index_returns(o, d, rng[hit])
        # Returns beyond the map's bounds are its edge, which the planner knows as a wall.
        # Explained: in or next to a cell that is in the published map and has had at
        # least two returns by now (so a wall the published map holds explains its returns
        # from the next scan on, and a cell a walker hit once explains nothing).
        lodds, pub = self.grid.logodds, self._published.occupied
        confirmed = self.params.confirmed_above
        explained = ~ok
        explained[ok] = _any_near(
            lambda i, j: pub[i, j] & (lodds[i, j] > confirmed), r[ok], c[ok], 1, pub.shape
        )
        track = np.full(len(pts), -1, dtype=np.int64)
        # Neighbouring returns on one surface are about range × beam spacing apart: join
        # points up to a few spacings apart, so that two people side by side stay apart.
        spacing = float(np.median(np.abs(np.diff(ang)))) if len(ang) > 1 else 0.0
        eps = np.clip(_SPACINGS * rng[hit] * spacing, _EPS_MIN, self.tracker.params.eps)
        # Neighbouring returns on one surface seen at a grazing angle are farther apart
        # than that: they are joined when the breakpoint test finds them on one surface.
        first, same = surface_links(hit, pts, rng[hit], spacing, self.params.breakpoint_incidence)
        # A return whose neighbouring beam met something nearer, not on its own surface,
        # is the edge of a partly hidden thing.
        near_l = np.roll(rng, 1)[hit] < rng[hit] - _OCCLUDER_GAP
        near_r = np.roll(rng, -1)[hit] < rng[hit] - _OCCLUDER_GAP
        near_l[first[same] + 1] = False
        near_r[first[same]] = False
        hidden = near_l | near_r
        # The links between unexplained returns, in the numbering of those returns.
        pos = np.cumsum(~explained) - 1
        both = same & ~explained[first] & ~explained[first + 1]
        links = np.column_stack([pos[first[both]], pos[first[both] + 1]])
        track[~explained] = self.tracker.update(
            t, pts[~explained], eps[~explained], o, hidden[~explained], links
        )
        moving = np.zeros(len(pts), dtype=bool)
        lo = np.zeros(len(pts))
        lo[ok] = self.grid.logodds[r[ok], c[ok]]
        # Known free: the cell was seen free and the point itself lay between beams of a
        # recent scan that went beyond it (grazing beams clear the cells a curved wall's
        # surface runs through, but never pass beyond that surface).
        was_free = lo < self.grid.free_below
        was_free[was_free] = self._recent.seen_through(pts[was_free])
        self._recent.add(o, ang, rng, max_range)
        # A static track (a wall at first sight among them) that this scan sees through
        # where it was (its earlier returns lie between beams that went beyond them) has
        # moved: a door sliding open leaves its old place, a cart pushed away or a person
        # who stood and walks off too. It is a mover from this scan on.
        for tr in self.tracker.tracks.values():
            if tr.kind == ObjectKind.STATIC and tr.moved_at is None and len(tr.clouds) >= 2:
                before = tr.clouds[-2] if tr.last_seen == t else tr.clouds[-1]
                gone = self._recent.seen_through(before, latest=1)
                if gone.sum() >= max(_MOVED_MIN_POINTS, _MOVED_FRACTION * len(before)):
                    tr.mark_moved(t, self.tracker.params)
        was_hit = np.zeros(len(pts), dtype=bool)
        was_hit[ok] = _any_near(lambda i, j: lodds[i, j] > 0, r[ok], c[ok], 1, pub.shape)
        by_wall = np.zeros(len(pts), dtype=bool)
        above = self.grid.occupied_above
        by_wall[ok] = _any_near(lambda i, j: lodds[i, j] > above, r[ok], c[ok], 2, pub.shape)
        # In the region of structure that may move (a doorway a panel closes), by the map
        # the planner has.
        in_structure = np.zeros(len(pts), dtype=bool)
        if self._structure_area is not None:
            tracked = track >= 0
            in_structure[tracked] = shapely.contains_xy(
                self._structure_area, pts[tracked, 0], pts[tracked, 1]
            )
        for tid in np.unique(track[track >= 0]):
            mine = track == tid
            tr = self.tracker.tracks[int(tid)]
            tr.note_evidence(
                static=was_hit[mine].mean() >= 0.5,
                dynamic=was_free[mine].mean() > 0.5,
                params=self.tracker.params,
                by_wall=bool(by_wall[mine].any()),
                hugs_wall=bool(by_wall[mine].all()),
                in_structure=bool(in_structure[mine].all()),
            )
            if tr.is_moving:
                moving[mine] = True
        # A return where space was known free is not written either, whatever its track:
        # the leading edge of a face sliding along itself (a cart seen side-on) lands there,
        # while the rest of the face lands where the face was a scan ago. Nor is one that
        # a mapped wall next to it explains: written, it would make the next cell a wall,
        # which explains the next return, so that a closed door (or anything standing
        # against a wall) would be eaten into the map a cell at a time.
        moving |= was_free
        burn = np.ones(len(ang), dtype=bool)
        burn[hit[moving]] = False
        self.grid.update(o, ang, rng, max_range, burn)
        self._held |= self.grid.logodds > confirmed
        newly = self._held & (self.grid.logodds < self.grid.free_below) & ~self._vacated
        if newly.any():  # the map's movable structure changes: published as a change
            self._vacated |= newly
            self._vacated_new = True
        self._maybe_publish(t, o)
        return ScanResult(points=pts, beam=hit, track=track, moving=moving)

    def _maybe_publish(self, t: float, at: FloatArray) -> None:
        occ = self.grid.occupied()
        if t - self._published_at < self.publish_period - 1e-9:
            # Between periodic publications, a wall newly seen near the robot is published
            # at once: returns next to a mapped wall count as explained by it, so until then
            # a wall seen round a corner would be neither in the map nor tracked.
            new = occ & ~self._published.occupied
            if not new.any():
                return
            rows, cols = np.nonzero(new)
            xs, ys = self._published.centres()
            near = np.hypot(xs[cols] - at[0], ys[rows] - at[1]) <= self.params.urgent_radius
            if not near.any():
                return
        same = np.array_equal(occ, self._published.occupied)
        if (
            same
            and not self._vacated_new
            and np.array_equal(self.grid.observed, self._published.observed)
        ):
            return
        self._vacated_new = False
        self._published = self.grid.snapshot()
        self._published_at = t
        self._version += 1
        self._movable = movable_structures(
            self._vacated & self.grid.free(),
            self._published.occupied,
            self._published.origin,
            self._published.cell,
            self.movable_speed,
        ) + self._doors.find(
            self._published.occupied,
            self._published.observed,
            self._published.origin,
            self._published.cell,
        )
        self._structure_area = None
        if self._movable:
            self._structure_area = shapely.union_all([m.region for m in self._movable])
            shapely.prepare(self._structure_area)
        self.static_map = self._make_map()

    def objects(self, t: float) -> list[TrackedObject]:
        """The tracked objects a planner sees at time ``t`` (s)."""
        return self.tracker.objects(t, self.params.history)


#: A vacated region of fewer cells than this is noise (a wall cell that grazing beams wore
#: down), not something that moved away.
_MIN_VACATED_CELLS = 8


def movable_structures(
    vacated: NDArray[np.bool_],
    occupied: NDArray[np.bool_],
    origin: tuple[float, float],
    cell: float,
    speed_limit: float,
) -> tuple[MovableStructure, ...]:
    """The structure seen to move (:class:`~safezone.types.MovableStructure`): each
    8-connected region of ``vacated`` cells (once confirmed occupied, now free) of at least
    :data:`_MIN_VACATED_CELLS`, with the ``occupied`` cells next to it as its source. The
    region published is grown by one cell: the thing that left was seen only where its
    returns fell, and a door panel thinner than a cell may lie across two of them.

    A region with no occupied cell next to it (a person who stood in the open and walked
    off) has nowhere a hidden thing could come from, and is left out.
    """
    if not vacated.any():
        return ()
    labels, _ = ndimage.label(vacated, structure=np.ones((3, 3), dtype=bool))
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None:
            continue
        # The region's bounding box grown by one cell, where its neighbours lie.
        rows = slice(max(sl[0].start - 1, 0), sl[0].stop + 1)
        cols = slice(max(sl[1].start - 1, 0), sl[1].stop + 1)
        mine = labels[rows, cols] == k
        if mine.sum() < _MIN_VACATED_CELLS:
            continue
        near = ndimage.binary_dilation(mine, structure=np.ones((3, 3), dtype=bool))
        src = near & occupied[rows, cols]
        if not src.any():
            continue
        at = (origin[0] + cols.start * cell, origin[1] + rows.start * cell)
        out.append(
            MovableStructure(
                source=cells_to_geometry(src, at, cell),
                region=cells_to_geometry(near, at, cell),
                speed_limit=float(speed_limit),
            )
        )
    return tuple(out)
