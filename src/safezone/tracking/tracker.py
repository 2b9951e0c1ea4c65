"""Tracking of the things the static map does not explain (MODEL.md §9).

Each scan's unexplained returns are clustered (points closer than ``eps`` are joined, via
``scipy.spatial.cKDTree`` and connected components; a cluster of one or two returns joins
the larger one beside it), clusters are associated with tracks by
the Hungarian method (``scipy.optimize.linear_sum_assignment``) on the distance between a
track's predicted position and where the cluster puts the centre of an object of the
track's size, within a gate; velocities are least-squares slopes over the last
observations; each track is classified from its history and its shape (MODEL.md §9 asks
for the history; the shape rules are an extension, each measured in the README):

* **static**: it has not been seen in space known to be free in its last scans, and its
  returns keep falling where earlier returns fell (a wall, whose visible part changes as the
  robot moves so that its centre seems to move), or it has never moved faster than
  ``v_static``; and from its first scan on, a *wall at first sight*: a cluster with a
  straight run longer than any mover (``mover_size``), which no person or small mover
  makes (:func:`straight_run`), the evidence recorded in :attr:`Track.wall_evidence`, or a
  new track whose returns all fell where earlier returns fell against a mapped wall (a
  piece of that wall the map has not confirmed yet), or, while it is young, of a few
  returns each beside a mapped wall in space not seen before (the next piece of its
  surface coming into view, :attr:`TrackerParams.wall_crumbs`; the shield still takes
  it to move). A
  static track that is then seen to move (its returns in space known to be free, or the
  place of its earlier returns seen through by a scan: :meth:`Track.mark_moved`) is a mover
  from that scan on, for good, and is handed over with the prior speed while its velocity
  fit catches up;
* **deterministic**: from its first scan, a track whose clusters (those large enough to
  show one) mostly show a straight face that no round mover shows (:meth:`Track.is_rigid`:
  a door, a robot, a cart, never a person), or whose clusters mostly lay wholly within
  the region of structure that may move (:attr:`Track.moves_with_structure`: the panel
  of a door coming out of its wall, which shows no long face at first); or a good part
  of its fits by two constant-velocity pieces over sliding windows have tiny residuals
  (straight runs at steady speed, with turns between them, or standing still: doors,
  patrolling robots);
* **non-deterministic**: otherwise (people, the paper's random movers), and also while a
  track is too young to tell (the cautious choice).

What planners get of a track (:meth:`Tracker.objects`) is its velocity from the longest
recent window that a constant velocity fits to within the positions' noise (so a start,
stop or turn shows within a scan or two, where a fixed six-scan fit lags by more than half
a second), and, while it stands, a held position and a history without motion (so a
planner's stop rule, the paper's uniform heading after a stop, sees a stop and not the
centimetre jitter of the seen outline).

A track's position is the centre of its cluster's bounding box, corrected on each axis
where the sensor lies beyond the seen points by the object's size learned from earlier
views (:func:`extent_centre`): it depends only on the extreme returns, not on how densely
the beams sample each part (the centroid does, and drifts as the robot moves). Registering
clusters on earlier ones (ICP) was tried and dropped: a face seen edge-on slides along
itself, and the estimate lagged the motion by 10 %. A track's shape is the convex hull of
its points from the last few observations, each taken relative to the track's position at
the time (so it grows as more of the object is seen), grown by ``shape_margin``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from safezone.errors import check_fields, integer_at_least, non_negative, positive
from safezone.types import ObjectKind, TrackedObject

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def cluster_points(
    points: FloatArray,
    eps: float | FloatArray,
    links: IntArray | None = None,
    crumbs: int = 0,
    reach: float | None = None,
) -> IntArray:
    """Cluster label of each point: points closer than ``eps`` (m) share a cluster.

    ``eps`` may be given per point (e.g. from the beam spacing at its range); a pair is then
    joined when it is closer than the smaller of its two values. ``links`` ``(k, 2)`` are
    index pairs joined whatever their distance (neighbouring returns on one surface, see
    :func:`~safezone.tracking.estimator.surface_links`). A cluster of at most ``crumbs``
    points joins the larger cluster with the nearest point, if that is within ``reach``
    (m; the largest ``eps`` when ``None``): the stray returns of a face seen at a grazing
    angle, beside the rest of it.
    """
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    e = np.broadcast_to(np.asarray(eps, dtype=float), (n,))
    pairs = cKDTree(points).query_pairs(float(e.max()), output_type="ndarray")
    if len(pairs):
        gap = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
        pairs = pairs[gap < np.minimum(e[pairs[:, 0]], e[pairs[:, 1]])]
    if links is not None and len(links):
        pairs = np.vstack([pairs.reshape(-1, 2), np.asarray(links, dtype=np.int64)])
    mat = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(mat, directed=False)
    labels = labels.astype(np.int64)
    if crumbs > 0:
        small = np.bincount(labels)[labels] <= crumbs
        if small.any() and not small.all():
            big = np.flatnonzero(~small)
            far = float(e.max() if reach is None else reach)
            d, j = cKDTree(points[big]).query(points[small], distance_upper_bound=far)
            # Each crumb cluster goes to the cluster of its point nearest to a larger one.
            lab, near = labels[small], np.isfinite(d)
            order = np.lexsort((d[near], lab[near]))
            crumb, first = np.unique(lab[near][order], return_index=True)
            to = labels[big[j[near][order][first]]]
            relabel = np.arange(labels.max() + 1)
            relabel[crumb] = to
            labels = np.unique(relabel[labels], return_inverse=True)[1].astype(np.int64)
    return labels


def _positive_or_inf(v: float) -> bool:
    """A size that is a number > 0, inf allowed (none is that large)."""
    return not isinstance(v, bool) and v > 0 and not np.isnan(v)


@dataclass
class TrackerParams:
    """Parameters of :class:`Tracker` (m, s, m/s).

    Attributes
    ----------
    eps
        Clustering distance, m (the largest, when the estimator gives one per point).
    gate
        Largest distance between a track's predicted position and a cluster, m.
    max_age
        A track not seen for longer than this is dropped, s.
    coast
        A track not seen for at most this long is still reported (extrapolated), s.
    velocity_window
        Observations in the least-squares velocity fit.
    fit_window
        Observations in each two-piece fit of the classification.
    v_static
        Speed below which a track counts as not moving, m/s.
    straight_tau, straight_fraction, min_windows
        A moving track is deterministic when at least ``straight_fraction`` of its last
        two-piece fits (at least ``min_windows`` of them) have an RMS residual below
        ``straight_tau`` (m): it moves in straight runs at steady speed with turns between
        them, or stands still, for a good part of the time. A random mover's heading
        changes every step, so its fits are seldom that good.
    min_observations
        Observations before a track may be classified as anything but non-deterministic.
    shape_margin
        Growth of the hull of the seen points, m.
    shape_memory
        Observations whose points make up the shape.
    prior_speed
        Speed a newcomer (see :meth:`Track.unexplained_newcomer`) or a mover seen fewer
        than two velocity windows may have, whatever its few positions say, m/s: a brisk
        walk.
    velocity_tolerance
        The velocity fit uses the longest window, from ``velocity_window`` observations
        down to 3, whose constant-velocity fit has an RMS residual within this, m (the
        positions' own noise): a straight run keeps the long, quiet fit, a start, a stop or
        a turn gets a short one instead of lagging it.
    pause_speed
        A track whose speed fitted over its last 3 observations is below this is
        published as standing still (held at the mean of those positions, velocity zero,
        its history still), m/s: the noise of a standing person's seen outline is not a
        heading, and a planner that is told it stands can be wary of its restart.
    mover_size
        The longest straight face of a mover that can start moving unseen, m: a track
        with a longer one is a wall at first sight (``inf``: none is, and every track
        starts non-deterministic). 1.5 m by default (people, carts, small robots); a
        door or anything else longer is taken for a wall until it is seen to move, one
        scan later. A scene with cars or trucks needs its own. ``inf`` also turns off
        the rigid faces of ``mover_radius``.
    straight_tol
        Largest distance of a straight run's points from their chord, m (a few times the
        range noise); a third of it, the RMS a round thing's points keep from their circle.
    mover_radius
        The largest radius of a round mover, m: a track whose returns are the near side of
        a round thing of a larger radius (:func:`arc_radius`: a pillar, a column, a
        round table) is a wall at first sight, as one with a long straight face is
        (``inf``: none is). 0.35 m by default: people are 0.25-0.3 m in every scene here;
        a round robot or cart larger than that is taken for a pillar until it is seen to
        move, one scan later. It also bounds a round mover's straight faces: a track
        whose clusters mostly have a straight run longer than the longest chord of a
        circle of this radius within ``straight_tol`` (0.28 m at the defaults), by a
        quarter for the noise (:meth:`rigid_face`: 0.35 m), is a machine or a piece of a
        wall, not a person (see :func:`classify`).
    crumbs
        A cluster of at most this many returns joins the larger cluster nearest to it
        within ``eps`` (:func:`cluster_points`; 0: none does; 2 by default): the stray
        returns of a face seen at a grazing angle are no thing of their own.
    wall_crumbs
        A young track (fewer than ``min_observations`` scans) of at most this many
        returns, every one of them beside a mapped wall (within two cells of an occupied
        cell) and none ever in space known to be free, is a piece of that wall coming
        into view (the next cells of its surface beyond its seen end) and is classed
        static (0: none is; 3 by default). A person just stepping out from behind the
        wall's end looks the same for a scan or two, so such a track is handed to the
        shield with the prior speed (:meth:`Tracker.objects`): the class tells planners
        where a wall is, not the shield that nothing moves there.
    """

    eps: float = 0.3
    gate: float = 0.8
    max_age: float = 1.0
    coast: float = 0.5
    velocity_window: int = 6
    fit_window: int = 10
    v_static: float = 0.25
    straight_tau: float = 0.01
    straight_fraction: float = 0.25
    min_windows: int = 3
    min_observations: int = 4
    shape_margin: float = 0.1
    shape_memory: int = 8
    prior_speed: float = 1.5
    velocity_tolerance: float = 0.02
    pause_speed: float = 0.15
    mover_size: float = 1.5
    straight_tol: float = 0.03
    mover_radius: float = 0.35
    crumbs: int = 2
    wall_crumbs: int = 3

    def __post_init__(self) -> None:
        check_fields(
            self,
            {
                "eps": (positive, "> 0 m"),
                "gate": (positive, "> 0 m"),
                "max_age": (positive, "> 0 s"),
                "coast": (lambda v: 0 <= v <= self.max_age, "in [0, max_age] s"),
                "velocity_window": (integer_at_least(3), "an integer >= 3"),
                "fit_window": (integer_at_least(4), "an integer >= 4"),
                "v_static": (non_negative, ">= 0 m/s"),
                "straight_tau": (positive, "> 0 m"),
                "straight_fraction": (lambda v: 0 <= v <= 1, "in [0, 1]"),
                "min_windows": (integer_at_least(1), "an integer >= 1"),
                "min_observations": (integer_at_least(1), "an integer >= 1"),
                "shape_margin": (non_negative, ">= 0 m"),
                "shape_memory": (integer_at_least(1), "an integer >= 1"),
                "prior_speed": (positive, "> 0 m/s"),
                "velocity_tolerance": (non_negative, ">= 0 m"),
                "pause_speed": (non_negative, ">= 0 m/s"),
                "mover_size": (_positive_or_inf, "> 0 m (inf: no wall at first sight)"),
                "straight_tol": (positive, "> 0 m"),
                "mover_radius": (_positive_or_inf, "> 0 m (inf: no round wall at first sight)"),
                "crumbs": (integer_at_least(0), "an integer >= 0"),
                "wall_crumbs": (integer_at_least(0), "an integer >= 0"),
            },
        )

    def rigid_face(self) -> float:
        """The shortest straight run that no round mover shows, m: the longest chord of a
        circle of radius ``mover_radius`` whose sagitta is within ``straight_tol``, by a
        quarter (``inf``, no track is rigid, when ``mover_radius`` or ``mover_size`` is:
        then movers may be of any shape)."""
        r, tol = self.mover_radius, self.straight_tol
        if not (np.isfinite(r) and np.isfinite(self.mover_size)):
            return float("inf")
        return 1.25 * 2.0 * float(np.sqrt(max(r * r - (r - tol) ** 2, 0.0)))


@dataclass
class Track:
    """One tracked thing (see :class:`Tracker`)."""

    id: int
    times: deque[float]
    positions: deque[FloatArray]
    #: Per kept observation: the box of its points, where the sensor was (m), and the
    #: predicted position used instead when the cluster was partly hidden (else None).
    boxes: deque[tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]]
    #: The points of the last observations (the shape is made of them), m.
    clouds: deque[FloatArray]
    residuals: deque[float] = field(default_factory=lambda: deque(maxlen=40))
    velocity: FloatArray = field(default_factory=lambda: np.zeros(2))
    #: The velocity handed to planners: the longest quiet fit (see
    #: :attr:`TrackerParams.velocity_tolerance`), m/s.
    quick_velocity: FloatArray = field(default_factory=lambda: np.zeros(2))
    max_speed: float = 0.0
    observations: int = 0
    kind: ObjectKind = ObjectKind.NONDETERMINISTIC
    shape: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    #: Per recent scan: ``"S"`` when its returns mostly fell where earlier scans had returns
    #: (walls do that), ``"D"`` when they mostly fell in space known to be free (only
    #: movers do that), ``"U"`` otherwise (space not seen before).
    evidence: deque[str] = field(default_factory=lambda: deque(maxlen=8))
    #: Bounding-box sizes of the last clusters, m (the object's size is learned from them).
    extents: deque[FloatArray] = field(default_factory=lambda: deque(maxlen=40))
    #: Whether the last scan's returns touched a mapped wall.
    by_wall: bool = False
    #: Whether every one of the last scan's returns was beside a mapped wall.
    hugs_wall: bool = False
    #: Why the track is a wall at first sight (e.g. ``"straight run 3.95 m > 1.5 m"``), or
    #: None; it stays recorded after the track was seen to move.
    wall_evidence: str | None = None
    #: When the track was seen to move having been classed static (s), or None.
    moved_at: float | None = None
    #: The longest straight run of each of the last clusters (:func:`straight_run`), m.
    faces: deque[float] = field(default_factory=lambda: deque(maxlen=8))
    #: The diagonal of the box of each of those clusters (no chord of it is longer), m.
    spans: deque[float] = field(default_factory=lambda: deque(maxlen=8))
    #: Per recent scan: whether every return of its cluster lay in the region of structure
    #: that may move (:class:`~safezone.types.MovableStructure`: a doorway a panel closes).
    in_structure: deque[bool] = field(default_factory=lambda: deque(maxlen=8))

    def is_rigid(self, params: TrackerParams) -> bool:
        """Most of its last clusters large enough to show it have a straight face that no
        round mover shows (:meth:`TrackerParams.rigid_face`): a door, a robot, a cart or a
        piece of a wall. A cluster spanning no more than that face (a few returns of a
        thing partly hidden or seen edge-on) tells nothing either way."""
        face = params.rigid_face()
        votes = [f > face for f, s in zip(self.faces, self.spans, strict=True) if s > face]
        return 2 * sum(votes) > len(votes)

    @property
    def moves_with_structure(self) -> bool:
        """Most of its last clusters lay wholly within the region of structure that may
        move (see :meth:`note_evidence`): the panel coming out of its wall, a machine.
        Someone crossing a doorway is in it for a scan or two of their track."""
        return 2 * sum(self.in_structure) > len(self.in_structure)

    @property
    def is_moving(self) -> bool:
        """Whether the track was seen in space known to be free in at least two of its
        last scans (one could be a beam grazing a wall), or seen to move having been classed
        static (:meth:`mark_moved`)."""
        return (
            self.evidence.count("D") >= 2
            or (len(self.evidence) > 0 and self.evidence[-1] == "D" and self.observations <= 2)
            or self.moved_at is not None
        )

    @property
    def wall_at_first_sight(self) -> bool:
        """Taken for a wall from its shape and never seen to move."""
        return self.wall_evidence is not None and self.moved_at is None

    def mark_moved(self, t: float, params: TrackerParams) -> None:
        """A track classed static (a wall at first sight among them) was seen to move at
        time ``t`` (s): it is a mover from now on, and is reclassified at once (so the
        planner gets its zone at this step)."""
        if self.kind == ObjectKind.STATIC and self.moved_at is None:
            self.moved_at = float(t)
            self.kind = classify(self, params)

    def recently_moved(self, scans: int) -> bool:
        """Seen to move (:meth:`mark_moved`) within its last ``scans`` observations."""
        return self.moved_at is not None and sum(x >= self.moved_at for x in self.times) < scans

    def note_evidence(
        self,
        static: bool,
        dynamic: bool,
        params: TrackerParams,
        by_wall: bool = False,
        hugs_wall: bool = False,
        in_structure: bool = False,
    ) -> None:
        """Record where this scan's returns fell (see :class:`LidarEstimator`), whether
        they touch a mapped wall (``by_wall``: any of them; ``hugs_wall``: every one) and
        lie in the region of structure that may move (``in_structure``: every one), and
        reclassify."""
        self.evidence.append("D" if dynamic else ("S" if static else "U"))
        self.in_structure.append(bool(in_structure))
        self.by_wall = bool(by_wall)
        self.hugs_wall = bool(hugs_wall)
        if dynamic:  # in known-free space: a static track moved, and is reclassified now
            self.mark_moved(self.times[-1], params)
        self.kind = classify(self, params)

    def wall_piece_in_view(self, params: TrackerParams) -> bool:
        """Young, never seen to move nor in known-free space, and its last cluster a few
        returns (at most :attr:`TrackerParams.wall_crumbs`) each beside a mapped wall: the
        next piece of that wall's surface coming into view (see
        :attr:`TrackerParams.wall_crumbs`)."""
        return (
            self.observations < params.min_observations
            and self.moved_at is None
            and self.hugs_wall
            and "D" not in self.evidence
            and 0 < len(self.clouds[-1]) <= params.wall_crumbs
        )

    def unexplained_newcomer(self, params: TrackerParams) -> bool:
        """Too young for a velocity, never seen where returns were before, not touching a
        mapped wall (so not a newly seen face of one), and with no straight face that no
        person shows (:meth:`is_rigid`: a machine or a piece of a wall, whose motion the
        next scan shows, :attr:`is_moving`): it may be anyone walking any way."""
        return (
            self.observations < params.min_observations
            and "S" not in self.evidence
            and not self.by_wall
            and not self.wall_at_first_sight
            and not self.is_rigid(params)
        )

    @property
    def position(self) -> FloatArray:
        """Last observed position, m."""
        return self.positions[-1]

    @property
    def last_seen(self) -> float:
        """Time of the last observation, s."""
        return self.times[-1]

    def size(self) -> FloatArray:
        """The object's size along x and y learned from its clusters, m."""
        if not self.extents:
            return np.zeros(2)
        return np.quantile(np.array(self.extents), 0.9, axis=0)

    def predict(self, t: float) -> FloatArray:
        """Position extrapolated to time ``t`` at the estimated velocity, m."""
        return self.position + self.velocity * (t - self.last_seen)


def extent_centre(
    lo: FloatArray, hi: FloatArray, size: FloatArray, sensor: FloatArray | None
) -> FloatArray:
    """Centre of an object (m) from the box ``lo..hi`` of its seen points and its size.

    On each axis where the sensor lies beyond the seen points, the near side is the one
    seen in full (for a convex object the hidden part lies away from the sensor), so the
    centre is half the object's size beyond it. Where the sensor lies between them, both
    extremes are seen and the centre is their middle.
    """
    c = 0.5 * (lo + hi)
    if sensor is None:
        return c
    s = np.asarray(sensor, dtype=float)
    c = np.where(s < lo, lo + 0.5 * size, c)
    return np.where(s > hi, hi - 0.5 * size, c)


def contain_points(
    centre: FloatArray, lo: FloatArray, hi: FloatArray, size: FloatArray
) -> FloatArray:
    """The position nearest ``centre`` (m) at which an object of ``size`` (m) holds the box
    ``lo..hi`` of the points seen of it.

    A partly hidden object's predicted position is only a guess; the points that are seen
    bound where it can be: on each axis its centre lies within half its size of both
    extremes. Without this, a track first seen partly hidden keeps the velocity of its
    first, poor fit for as long as it stays partly hidden. Where the seen points are wider
    than the size (a size still being learned), their middle is taken.
    """
    a = hi - 0.5 * size
    b = lo + 0.5 * size
    return np.where(a <= b, np.clip(centre, a, b), 0.5 * (lo + hi))


def scan_order(points: FloatArray) -> FloatArray:
    """A cluster's returns (m, in beam order) from one end of the seen outline to the other.

    A cluster that straddles the scan's first beam comes in two runs of beams, from the
    first beam on and up to the last: the order starts after the widest gap between
    consecutive points (cyclically), the scan's seam, so that the outline never jumps
    across the object. A cluster that does not straddle it keeps its order (its widest
    cyclic gap is from its last point back to its first).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 3:
        return pts
    gaps = np.linalg.norm(pts - np.roll(pts, 1, axis=0), axis=1)  # gaps[i]: point i−1 to i
    return np.roll(pts, -int(np.argmax(gaps)), axis=0)


def straight_run(points: FloatArray, tol: float) -> float:
    """The longest straight run of a cluster, m: its points in scan order as a polyline,
    simplified by Douglas–Peucker (``shapely.simplify``) to within ``tol`` (m), and the
    longest segment left. A wall seen face-on or askew gives its visible length; a person,
    a round thing or a group of them only short pieces.

    The points are taken in scan order (:func:`scan_order`).
    """
    pts = scan_order(points)
    if len(pts) < 3:
        return 0.0
    line = shapely.simplify(shapely.linestrings(pts), tol, preserve_topology=False)
    xy = shapely.get_coordinates(line)
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).max()) if len(xy) > 1 else 0.0


def arc_radius(points: FloatArray, tol: float, min_points: int = 8) -> float:
    """The radius of the round thing a cluster is the near side of, m, or 0 when it is not
    one: its points (at least ``min_points``) lie on a circle to within ``tol`` (m, RMS)
    and bulge from their chord by at least ``3·tol`` toward the sensor's side (a flat or
    cornered face, or a group of people, does not). The circle is the algebraic
    least-squares fit (Kåsa 1976: one ``numpy.linalg.lstsq``); hand-written since
    scipy has no circle fit, and an iterative geometric fit buys nothing at this noise.
    The points are taken in scan order (:func:`scan_order`).
    """
    pts = scan_order(points)
    if len(pts) < min_points:
        return 0.0
    mid = pts.mean(axis=0)
    q = pts - mid
    a = np.column_stack([2.0 * q, np.ones(len(q))])
    sol, *_ = np.linalg.lstsq(a, (q * q).sum(axis=1), rcond=None)
    centre = sol[:2]
    r2 = float(sol[2] + centre @ centre)
    if not r2 > 0:
        return 0.0
    r = float(np.sqrt(r2))
    off = np.hypot(q[:, 0] - centre[0], q[:, 1] - centre[1]) - r
    if float(np.sqrt(np.mean(off * off))) > tol:
        return 0.0
    # How far the arc bulges from the chord of its ends.
    chord = q[-1] - q[0]
    length = float(np.hypot(*chord))
    if length <= 0:
        return 0.0
    bulge = np.abs(chord[0] * (q[:, 1] - q[0, 1]) - chord[1] * (q[:, 0] - q[0, 0])) / length
    return r if float(bulge.max()) >= 3.0 * tol else 0.0


def classify(tr: Track, prm: TrackerParams) -> ObjectKind:
    """The class of a track from its history and its shape (see the module docstring)."""
    if tr.wall_at_first_sight:
        return ObjectKind.STATIC
    ev = tr.evidence
    # Straight faces that no round mover shows: a machine (or a piece of a wall, which
    # may be taken for a deterministic thing): never a person. So is what moves within a
    # doorway that a panel closes, scan after scan: the panel.
    machine = tr.is_rigid(prm) or tr.moves_with_structure
    if tr.observations < prm.min_observations:
        if tr.moved_at is None and tr.by_wall and len(ev) > 0 and ev.count("S") == len(ev):
            # Every scan of it fell where earlier returns fell, against a mapped wall: the
            # wall's own surface, which the map has not confirmed yet (its end or edge).
            return ObjectKind.STATIC
        if tr.wall_piece_in_view(prm):
            return ObjectKind.STATIC
        return ObjectKind.DETERMINISTIC if machine else ObjectKind.NONDETERMINISTIC
    if tr.moved_at is None:  # a static track that moved is a mover for good
        if "D" not in ev and 2 * ev.count("S") >= len(ev) > 0:
            return ObjectKind.STATIC  # seen again and again where it was: a wall, parked thing
        if tr.max_speed < prm.v_static:
            return ObjectKind.STATIC
    if machine:
        return ObjectKind.DETERMINISTIC
    if (
        len(tr.residuals) >= prm.min_windows
        # "At least a fraction of the fits": counted, not interpolated (with three fits,
        # one good one is a third of them).
        and float(np.quantile(tr.residuals, prm.straight_fraction, method="lower"))
        < prm.straight_tau
    ):
        return ObjectKind.DETERMINISTIC
    return ObjectKind.NONDETERMINISTIC


def _smooth_residual(times: FloatArray, pts: FloatArray) -> float:
    """RMS residual (m) of the best fit by two constant-velocity pieces (one break anywhere,
    shared end point) through the positions.

    Two pieces, so that a turn between two straight runs (a patrolling robot at a corner) is
    not taken for wandering; a random mover's heading changes every step, which two
    straight pieces do not follow.
    """
    n = len(times)
    best = np.inf
    for j in range(3, n - 3):
        a = _fit(times[: j + 1], pts[: j + 1])[1] ** 2 * (j + 1)
        b = _fit(times[j:], pts[j:])[1] ** 2 * (n - j)
        best = min(best, a + b)
    if not np.isfinite(best):
        best = _fit(times, pts)[1] ** 2 * n
    return float(np.sqrt(best / (n + 1)))


def _adaptive_velocity(
    times: FloatArray, pos: FloatArray, window: int, tolerance: float
) -> FloatArray:
    """Least-squares velocity (m/s) over the longest window of at most ``window`` last
    observations (at least 3) whose constant-velocity fit is within ``tolerance`` (m)."""
    n = min(len(times), window)
    if n < 2:
        return np.zeros(2)
    for w in range(n, 2, -1):
        slope, rms = _fit(times[-w:], pos[-w:])
        if rms <= tolerance:
            return slope
    return _fit(times[-min(n, 3) :], pos[-min(n, 3) :])[0]


def hold_pauses(times: FloatArray, pos: FloatArray, pause_speed: float) -> tuple[FloatArray, bool]:
    """Positions (m) with each pause held still, and whether the last one is in a pause.

    Observation ``i`` is in a pause when the constant-velocity fit over observations
    ``i − 2 .. i`` is slower than ``pause_speed`` (m/s); the observations of one pause all
    take the mean of the first window's positions, so that a standing object's history
    shows no motion (the seen outline of a standing person still jitters by a centimetre
    or two from scan to scan).
    """
    out = np.array(pos, dtype=float, copy=True)
    held: FloatArray | None = None
    for i in range(2, len(out)):
        slope, _ = _fit(times[i - 2 : i + 1], pos[i - 2 : i + 1])
        if float(np.hypot(slope[0], slope[1])) < pause_speed:
            if held is None:
                held = pos[i - 2 : i + 1].mean(axis=0)
                out[i - 2 : i] = held
            out[i] = held
        else:
            held = None
    return out, held is not None


def _fit(times: FloatArray, pts: FloatArray) -> tuple[FloatArray, float]:
    """Least-squares constant-velocity fit: slope (m/s) and RMS residual (m)."""
    tc = times - times.mean()
    den = float((tc**2).sum())
    if den <= 0:
        return np.zeros(2), 0.0
    slope = (tc[:, None] * (pts - pts.mean(axis=0))).sum(axis=0) / den
    res = pts - pts.mean(axis=0) - tc[:, None] * slope
    return slope, float(np.sqrt((res**2).sum(axis=1).mean()))


class Tracker:
    """Associates clusters of returns over time (see the module docstring).

    Parameters
    ----------
    params
        Tracking parameters.
    """

    def __init__(self, params: TrackerParams | None = None):
        self.params = params or TrackerParams()
        self.tracks: dict[int, Track] = {}
        self._next_id = 0

    def update(
        self,
        t: float,
        points: FloatArray,
        eps: FloatArray | None = None,
        sensor: FloatArray | None = None,
        hidden: NDArray[np.bool_] | None = None,
        links: IntArray | None = None,
    ) -> IntArray:
        """Integrate the unexplained returns of one scan at time ``t`` (s).

        ``eps`` (m, per point) overrides the clustering distance and ``links`` joins pairs of
        points whatever their distance (see :func:`cluster_points`);
        ``sensor`` is where the scan was taken (m), which tells the seen side of an object
        from the hidden one (see :func:`extent_centre`). ``hidden`` flags the returns next
        to a nearer one (the edge of something partly hidden behind something else): a
        cluster with such a return gives no position of its own, as its box is cut.

        Returns
        -------
        The track id of each point.
        """
        prm = self.params
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        labels = cluster_points(pts, prm.eps if eps is None else eps, links, prm.crumbs, prm.eps)
        n_cl = int(labels.max()) + 1 if len(labels) else 0
        groups = [pts[labels == k] for k in range(n_cl)]
        lo = np.array([g.min(axis=0) for g in groups]).reshape(-1, 2)
        hi = np.array([g.max(axis=0) for g in groups]).reshape(-1, 2)
        ids = list(self.tracks)
        assigned: dict[int, int] = {}
        if ids and n_cl:
            # Distance from each track's predicted position to where each cluster puts the
            # centre of an object of that track's size.
            cost = np.empty((len(ids), n_cl))
            for i, tid in enumerate(ids):
                tr = self.tracks[tid]
                size = tr.size()
                cen = np.array(
                    [extent_centre(a, b, size, sensor) for a, b in zip(lo, hi, strict=True)]
                )
                cost[i] = np.linalg.norm(cen - tr.predict(t), axis=1)
            big = 1e6
            rows, cols = linear_sum_assignment(np.where(cost <= prm.gate, cost, big))
            for r, c in zip(rows, cols, strict=True):
                if cost[r, c] <= prm.gate:
                    assigned[int(c)] = ids[int(r)]
        point_track = np.empty(len(pts), dtype=np.int64)
        for k in range(n_cl):
            tid = assigned.get(k)
            mine = pts[labels == k]
            cut = hidden is not None and bool(hidden[labels == k].any())
            if tid is None:
                tid = self._new_track(t, mine, sensor)
            else:
                self._observe(self.tracks[tid], t, mine, sensor, cut)
            point_track[labels == k] = tid
        for tid in [i for i, tr in self.tracks.items() if t - tr.last_seen > prm.max_age]:
            del self.tracks[tid]
        return point_track

    def _new_track(self, t: float, pts: FloatArray, sensor: FloatArray | None) -> int:
        tid = self._next_id
        self._next_id += 1
        m = self.params.shape_memory
        keep = max(self.params.fit_window, self.params.velocity_window, m, 12)
        tr = Track(
            id=tid,
            times=deque(maxlen=keep),
            positions=deque(maxlen=keep),
            boxes=deque(maxlen=keep),
            clouds=deque(maxlen=m),
        )
        self.tracks[tid] = tr
        self._observe(tr, t, pts, sensor)
        return tid

    def _observe(
        self,
        tr: Track,
        t: float,
        pts: FloatArray,
        sensor: FloatArray | None,
        cut: bool = False,
    ) -> None:
        prm = self.params
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        # A partly hidden cluster keeps the track where it was predicted to be (once it
        # has a velocity) and does not teach the object's size.
        held = tr.predict(t) if cut and tr.observations >= 3 else None
        if held is None:
            tr.extents.append(hi - lo)
        tr.times.append(float(t))
        tr.boxes.append((lo, hi, None if sensor is None else np.asarray(sensor, float), held))
        tr.clouds.append(pts)
        # Every kept position again, from the size as now known, so that a window never
        # mixes positions computed from different sizes (a step that is no motion).
        size = tr.size()
        tr.positions.clear()
        tr.positions.extend(
            extent_centre(a, b, size, o) if h is None else contain_points(h, a, b, size)
            for a, b, o, h in tr.boxes
        )
        tr.observations += 1
        run = straight_run(pts, prm.straight_tol)
        tr.faces.append(run)
        tr.spans.append(float(np.hypot(*(hi - lo))))
        if tr.wall_evidence is None and tr.moved_at is None and not tr.is_moving:
            if run > prm.mover_size:
                tr.wall_evidence = f"straight run {run:.2f} m > {prm.mover_size:g} m"
            elif np.isfinite(prm.mover_radius):
                r = arc_radius(pts, prm.straight_tol / 3)
                if r > prm.mover_radius:
                    tr.wall_evidence = f"round, radius {r:.2f} m > {prm.mover_radius:g} m"
        times = np.array(tr.times)
        pos = np.array(tr.positions)
        w = min(len(times), prm.velocity_window)
        tr.velocity, _ = _fit(times[-w:], pos[-w:]) if w >= 2 else (np.zeros(2), 0.0)
        tr.quick_velocity = _adaptive_velocity(
            times, pos, prm.velocity_window, prm.velocity_tolerance
        )
        if w >= 4:  # short fits are too noisy to say that something moved
            tr.max_speed = max(tr.max_speed, float(np.linalg.norm(tr.velocity)))
        if len(times) >= prm.fit_window:
            tr.residuals.append(_smooth_residual(times[-prm.fit_window :], pos[-prm.fit_window :]))
        tr.kind = classify(tr, prm)
        tr.shape = self._shape(tr)

    def _shape(self, tr: Track) -> FloatArray:
        pos = list(tr.positions)[-len(tr.clouds) :]
        body = np.vstack([c - p for c, p in zip(tr.clouds, pos, strict=True)])
        hull = shapely.convex_hull(shapely.multipoints(body))
        poly = shapely.buffer(hull, self.params.shape_margin, quad_segs=2)
        poly = shapely.simplify(poly, 0.01)
        c = shapely.get_coordinates(shapely.orient_polygons(poly))[:-1]
        return np.asarray(c, dtype=float)

    def objects(self, t: float, history: int = 8) -> list[TrackedObject]:
        """The tracks seen within the coasting time, as the planner sees them."""
        out = []
        for tr in self.tracks.values():
            age = t - tr.last_seen
            if age > self.params.coast + 1e-9:
                continue
            kept = np.array(tr.positions)
            hist, paused = hold_pauses(np.array(tr.times), kept, self.params.pause_speed)
            hist = hist[-history:]
            velocity = np.zeros(2) if paused else tr.quick_velocity.copy()
            pos = hist[-1] + velocity * age
            if age > 0:
                hist = np.vstack([hist, pos])[-history:]
            # A newcomer may be anything moving any way, and a mover seen for a short while
            # may be faster than its first positions said (its velocity fit lags a start):
            # both are handed over with the prior speed as the most they have moved; so is
            # a wall piece coming into view, which may yet be someone stepping out.
            young = (
                tr.unexplained_newcomer(self.params)
                or (tr.kind == ObjectKind.STATIC and tr.wall_piece_in_view(self.params))
                or (tr.is_moving and tr.observations < 2 * self.params.velocity_window)
                or tr.recently_moved(2 * self.params.velocity_window)
            )
            out.append(
                TrackedObject(
                    id=tr.id,
                    shape=tr.shape,
                    position=pos,
                    velocity=velocity,
                    kind=tr.kind,
                    history=hist,
                    # (a wall at first sight has not moved: the drift of its seen part's
                    # centre as the robot moves is no speed)
                    max_speed=0.0
                    if tr.wall_at_first_sight
                    else max(tr.max_speed, self.params.prior_speed if young else 0.0),
                )
            )
        return out
