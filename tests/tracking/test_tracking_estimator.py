"""The estimator's scan segmentation: a surface seen at a grazing angle stays one thing."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st

from safezone.errors import ParameterError
from safezone.sensing.lidar import Lidar, geometry_edges
from safezone.tracking.estimator import (
    EstimatorParams,
    LidarEstimator,
    movable_structures,
    surface_links,
)
from safezone.tracking.tracker import TrackerParams
from safezone.types import ObjectKind

LIDAR = Lidar(beams=720, max_range=10.0)


def _scan(sensor: np.ndarray, polygons: list[shapely.Polygon]):  # type: ignore[no-untyped-def]
    ranges = LIDAR.scan(sensor, geometry_edges(polygons))
    angles = LIDAR.angles()
    hit = np.flatnonzero(ranges < LIDAR.max_range)
    pts = sensor + ranges[hit, None] * np.column_stack([np.cos(angles[hit]), np.sin(angles[hit])])
    return angles, ranges, hit, pts


def test_a_box_seen_nearly_edge_on_is_one_track() -> None:
    """A 0.6 m × 0.4 m box 3 m away whose top face is seen at about 7° (as the patrolling
    robot of ``default`` often is): the returns on the top are 20–25 cm apart, farther than
    the clustering distance, yet the box is one track."""
    box = shapely.box(3.0, 0.0, 3.6, 0.4)
    sensor = np.array([0.0, 0.8])
    angles, ranges, _hit, pts = _scan(sensor, [box])
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert gaps.max() > 0.12  # farther apart than the clustering distance
    est = LidarEstimator((-1.0, -3.0, 8.0, 4.0), EstimatorParams(cell=0.1))
    res = est.update(0.0, sensor, angles, ranges, LIDAR.max_range)
    assert len(np.unique(res.track)) == 1 and res.track[0] >= 0


def test_two_things_side_by_side_stay_apart() -> None:
    """Two discs 3 m away with a 20 cm gap that beams pass through: two surfaces."""
    a, b = shapely.Point(3.0, 0.0).buffer(0.25), shapely.Point(3.0, 0.7).buffer(0.25)
    back = shapely.box(6.0, -3.0, 6.2, 3.0)
    sensor = np.zeros(2)
    angles, ranges, hit, pts = _scan(sensor, [a, b, back])
    spacing = float(angles[1] - angles[0])
    incidence = EstimatorParams().breakpoint_incidence
    first, same = surface_links(hit, pts, ranges[hit], spacing, incidence)
    on_a = shapely.intersects_xy(a.buffer(1e-6), pts[:, 0], pts[:, 1])
    on_b = shapely.intersects_xy(b.buffer(1e-6), pts[:, 0], pts[:, 1])
    crossing = (on_a[first] & on_b[first + 1]) | (on_b[first] & on_a[first + 1])
    assert not (same & crossing).any()
    assert same[on_a[first] & on_a[first + 1]].all()  # each disc's returns are one surface


def _drive(things_at, poses: np.ndarray, dt: float = 0.25):  # type: ignore[no-untyped-def]
    """Scan from each pose in turn, the scene at step k given by ``things_at(k)``; yield each
    step's scene and result."""
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    est = LidarEstimator((0.0, 0.0, 16.0, 10.0), EstimatorParams(cell=0.1))
    for k, o in enumerate(poses):
        things = things_at(k)
        ranges = LIDAR.scan(o, geometry_edges([room, *things]))
        yield things, est.update(k * dt, o, LIDAR.angles(), ranges, LIDAR.max_range)


def test_a_pillar_driven_past_never_reads_as_moving() -> None:
    """The pillar of ``default``, passed along its south side: the beams that graze it
    clear the free part of the cells its surface runs through, yet none of its returns is
    taken for a mover's (each was in a known-free cell 104 times over this drive when cell
    evidence alone decided)."""
    pillar = shapely.Point(11.5, 6.5).buffer(0.4, quad_segs=16)
    poses = np.column_stack([np.arange(6.0, 15.0, 0.25), np.full(36, 5.0)])
    for _, res in _drive(lambda k: [pillar], poses):
        on = shapely.dwithin(pillar, shapely.points(res.points), 0.01)
        assert not (res.moving & on).any()


def test_a_walker_crossing_reads_as_moving() -> None:
    """A person crossing the robot's path at 0.8 m/s, in space the scans saw free."""
    poses = np.column_stack([np.arange(3.0, 7.5, 0.25), np.full(18, 5.0)])

    def person(k: int) -> list[shapely.Polygon]:
        return [shapely.Point(9.0, 2.0 + 0.2 * k).buffer(0.25)]

    moving = seen = 0
    for k, (things, res) in enumerate(_drive(person, poses)):
        on = shapely.dwithin(things[0], shapely.points(res.points), 0.01)
        if k >= 4:
            seen += int(on.sum())
            moving += int((res.moving & on).sum())
    assert seen > 0 and moving >= 0.9 * seen


def test_a_closed_door_is_not_eaten_into_the_map_from_the_walls_end() -> None:
    """A doorway seen open, then closed by a door standing flush with the wall: returns
    next to the wall's end are explained by it, and written they would make the next cell
    a wall, which explains the next return, a cell a second along the door. Space the scans
    saw through is not written, so the door stays a door for a while."""
    wall = shapely.box(7.9, 0.0, 8.1, 4.0)
    door = shapely.box(7.925, 4.0, 8.075, 6.0)
    poses = np.tile([10.0, 5.0], (36, 1))
    est = LidarEstimator((0.0, 0.0, 16.0, 10.0), EstimatorParams(cell=0.1))
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    for k, o in enumerate(poses):
        things = [room, wall] if k < 16 else [room, wall, door]
        est.update(0.25 * k, o, LIDAR.angles(), LIDAR.scan(o, geometry_edges(things)), 10.0)
    occ = est.grid.occupied()
    xs = est.grid.origin[0] + (np.arange(occ.shape[1]) + 0.5) * est.grid.cell
    ys = est.grid.origin[1] + (np.arange(occ.shape[0]) + 0.5) * est.grid.cell
    in_door = (np.abs(xs - 8.0) < 0.15)[None, :] & ((ys > 4.15) & (ys < 5.85))[:, None]
    assert not (occ & in_door).any()


def test_a_door_seen_closed_then_open_is_remembered_as_structure_that_moves() -> None:
    """A door panel seen in its doorway and then gone into its wall: the doorway is the
    vacated region, the wall's ends beside it are where the door may come out again, at
    the declared speed. A doorway always seen open is no such thing."""
    wall_s, wall_n = shapely.box(7.9, 0.0, 8.1, 4.0), shapely.box(7.9, 6.0, 8.1, 10.0)
    door = shapely.box(7.925, 4.0, 8.075, 6.0)
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    o = np.array([4.0, 5.0])

    def run(closed_first: bool) -> LidarEstimator:
        est = LidarEstimator((0.0, 0.0, 16.0, 10.0), EstimatorParams(cell=0.1), 0.8)
        for k in range(40):
            things = [room, wall_s, wall_n] + ([door] if closed_first and k < 20 else [])
            est.update(0.25 * k, o, LIDAR.angles(), LIDAR.scan(o, geometry_edges(things)), 10.0)
        return est

    (door_memory,) = run(True).static_map.movable
    assert door_memory.speed_limit == 0.8
    # The doorway (grown by a cell) is the region; the wall's ends next to it the source.
    assert door_memory.region.contains(shapely.box(7.95, 4.1, 8.05, 5.9))
    assert door_memory.source.intersects(shapely.Point(8.0, 3.95))
    assert door_memory.source.intersects(shapely.Point(8.0, 6.05))
    assert door_memory.source.within(shapely.union(wall_s, wall_n).buffer(0.11))
    assert run(False).static_map.movable == ()


def test_a_doorway_always_seen_open_may_hide_a_door_where_the_site_has_doors() -> None:
    """A site that declares doors of up to 2 m: the ends of a 2 m doorway never seen shut
    may still let a panel out (it may be inside the wall), at the doors' speed."""
    wall_s, wall_n = shapely.box(7.9, 0.0, 8.1, 4.0), shapely.box(7.9, 6.0, 8.1, 10.0)
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    o = np.array([4.0, 5.0])
    est = LidarEstimator((0.0, 0.0, 16.0, 10.0), EstimatorParams(cell=0.1), 0.8, door_span=2.0)
    for k in range(8):
        scan = LIDAR.scan(o, geometry_edges([room, wall_s, wall_n]))
        est.update(0.25 * k, o, LIDAR.angles(), scan, 10.0)
    doorway = shapely.box(7.95, 4.1, 8.05, 5.9)
    found = [m for m in est.static_map.movable if m.region.contains(doorway)]
    ends = sorted(m.source.centroid.y for m in found)
    assert len(found) == 2 and ends[0] == pytest.approx(3.95, abs=0.06)
    assert ends[1] == pytest.approx(6.05, abs=0.06)
    assert all(m.speed_limit == 0.8 for m in found)
    with pytest.raises(ParameterError, match=r"LidarEstimator.door_span must be .*-1\.0"):
        LidarEstimator((0.0, 0.0, 16.0, 10.0), door_span=-1.0)


def test_a_panel_coming_out_of_its_wall_is_a_machine_and_a_person_crossing_is_not() -> None:
    """A site with doors of up to 2 m, a doorway seen open: a panel sliding out of the
    south wall's end shows a face shorter than any that tells a machine from a person for
    its first scans, yet its track is deterministic from the first scan, as it moves
    within the region of structure that may move; a person walking through the doorway,
    in that region for a scan of their track, stays non-deterministic (the shield takes
    both to move either way)."""
    wall_s, wall_n = shapely.box(7.9, 0.0, 8.1, 4.0), shapely.box(7.9, 6.0, 8.1, 10.0)
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    o = np.array([4.0, 5.0])
    face = TrackerParams().rigid_face()

    def run(mover):  # type: ignore[no-untyped-def]
        est = LidarEstimator((0.0, 0.0, 16.0, 10.0), EstimatorParams(cell=0.1), 0.8, 2.0)
        kinds = []
        for k in range(20):
            things = [room, wall_s, wall_n] + ([mover(k - 8)] if k >= 8 else [])
            est.update(0.25 * k, o, LIDAR.angles(), LIDAR.scan(o, geometry_edges(things)), 10.0)
            seen = [t for t in est.tracker.tracks.values() if t.last_seen == 0.25 * k]
            if k >= 8 and seen:
                (tr,) = seen
                kinds.append((tr.kind, tr.faces[-1], tr.in_structure[-1]))
        return kinds

    # At 0.4 m/s (its returns beside the wall's end are the wall's).
    door = run(lambda j: shapely.box(7.925, 2.0 + 0.1 * (j + 1), 8.075, 4.0 + 0.1 * (j + 1)))
    assert len(door) >= 10 and door[0][1] < face and door[1][1] < face  # faces tell nothing
    assert all(kind == ObjectKind.DETERMINISTIC and inside for kind, _, inside in door[:8])
    # (Past its tenth scan, its fits by straight runs would make a walker this steady
    # deterministic, with or without a doorway.)
    person = run(lambda j: shapely.Point(6.2 + 0.25 * j, 5.3).buffer(0.25, quad_segs=32))[:10]
    assert all(kind == ObjectKind.NONDETERMINISTIC for kind, _, _ in person)
    assert 1 <= sum(inside for _, _, inside in person) <= 2
    # Walking along the doorway's far edge, partly in its region scan after scan.
    beside = run(lambda j: shapely.Point(8.22, 4.3 + 0.12 * j).buffer(0.25, quad_segs=32))[:10]
    assert all(kind == ObjectKind.NONDETERMINISTIC for kind, _, _ in beside)


def test_vacated_regions_that_are_structure() -> None:
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 10] = True  # a wall along x = 1.0..1.1
    occ[8:12, 10] = False  # with a gap
    gap = np.zeros_like(occ)
    gap[8:12, 10] = True  # 4 cells: seen solid, now free
    open_floor = np.zeros_like(occ)
    open_floor[2:5, 2:5] = True  # 9 cells in the open: nothing beside them
    assert movable_structures(gap, occ, (0.0, 0.0), 0.1, 1.6) == ()  # below the noise floor
    gap[6:14, 10] = True
    occ[6:14, 10] = False  # 8 cells
    (m,) = movable_structures(gap | open_floor, occ, (0.0, 0.0), 0.1, 1.6)
    assert shapely.get_num_geometries(m.source) == 2  # one wall end each side
    ends = shapely.union(shapely.box(1.0, 0.5, 1.1, 0.6), shapely.box(1.0, 1.4, 1.1, 1.5))
    assert m.source.symmetric_difference(ends).area < 1e-9
    # The gap grown by a cell (a panel thinner than a cell may lie across two).
    assert m.region.symmetric_difference(shapely.box(0.9, 0.5, 1.2, 1.5)).area < 1e-9
    assert m.speed_limit == 1.6


@pytest.mark.parametrize(
    ("make", "field", "value"),
    [
        (EstimatorParams, "cell", 0.0),
        (EstimatorParams, "recent_scans", 0),
        (EstimatorParams, "history", 1.5),
        (EstimatorParams, "publish_period", -1.0),
        (EstimatorParams, "breakpoint_incidence", 2.0),
        (TrackerParams, "eps", float("nan")),
        (TrackerParams, "coast", 2.0),  # longer than max_age
        (TrackerParams, "velocity_window", 2),
        (TrackerParams, "straight_fraction", 1.5),
        (TrackerParams, "min_observations", True),
        (TrackerParams, "mover_size", 0.0),
        (TrackerParams, "mover_size", float("nan")),
        (TrackerParams, "straight_tol", -0.01),
        (TrackerParams, "mover_radius", 0.0),
        (TrackerParams, "mover_radius", float("nan")),
        (TrackerParams, "wall_crumbs", -1),
        (TrackerParams, "wall_crumbs", 2.5),
    ],
)
def test_a_bad_parameter_is_refused_by_name_and_value(make, field, value):
    with pytest.raises(ParameterError) as info:
        make(**{field: value})
    msg = str(info.value)
    assert msg.startswith(f"{make.__name__}.{field} must be") and repr(value) in msg


def test_the_default_parameters_are_valid():
    assert EstimatorParams().tracker == TrackerParams()


def test_straight_run_tells_a_wall_face_from_people() -> None:
    from safezone.tracking.tracker import straight_run

    wall = np.column_stack([np.full(60, 3.0), np.linspace(-1.5, 1.5, 60)])
    assert straight_run(wall, 0.03) == pytest.approx(3.0, abs=1e-9)
    # An L seen from its corner's side: the longer leg.
    ell = np.vstack([wall[:40], np.column_stack([np.linspace(3.0, 4.0, 20), np.full(20, 0.5)])])
    assert straight_run(ell, 0.03) == pytest.approx(2.0, abs=0.06)
    # Three people side by side, each a half circle of radius 0.25 m seen from the left.
    a = np.linspace(np.pi / 2, 3 * np.pi / 2, 15)
    people = np.vstack(
        [np.column_stack([3 + 0.25 * np.cos(a), y + 0.25 * np.sin(a)]) for y in (-0.6, 0.0, 0.6)]
    )
    people = people[np.argsort(np.arctan2(people[:, 1], people[:, 0]))]  # in scan order
    assert straight_run(people, 0.03) < 0.7
    assert straight_run(wall[:2], 0.03) == 0.0  # too few points to say


def _scene_run(things_at, poses, est=None):  # type: ignore[no-untyped-def]
    est = est or LidarEstimator((0.0, 0.0, 16.0, 10.0), EstimatorParams(cell=0.1))
    for k, o in enumerate(poses):
        things = things_at(k)
        est.update(0.25 * k, o, LIDAR.angles(), LIDAR.scan(o, geometry_edges(things)), 10.0)
        yield k, est


def test_a_wall_is_static_at_first_sight_and_a_person_is_not() -> None:
    wall = shapely.box(7.9, 2.0, 8.1, 6.0)
    person = shapely.Point(5.0, 8.0).buffer(0.25)
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    poses = np.tile([3.0, 5.0], (1, 1))
    _, est = next(_scene_run(lambda k: [room, wall, person], poses))
    objs = est.objects(0.0)
    w = min(objs, key=lambda o: np.linalg.norm(o.position - [8.0, 4.0]))
    p = min(objs, key=lambda o: np.linalg.norm(o.position - [5.0, 8.0]))
    tracks = est.tracker.tracks
    assert w.kind == ObjectKind.STATIC and w.max_speed == 0.0
    assert float(tracks[w.id].wall_evidence.split()[2]) == pytest.approx(4.0, abs=0.1)
    assert p.kind == ObjectKind.NONDETERMINISTIC and p.max_speed > 0
    assert tracks[p.id].wall_evidence is None


@pytest.mark.parametrize("motion", ["slides along itself", "backs away"])
def test_a_wall_at_first_sight_that_moves_is_a_mover_in_the_same_scan(motion: str) -> None:
    """A 2 m door first seen standing, then moving at 0.8 m/s: along its own face (a sliding
    door opening) or away from the robot. The scan after it starts, it is no longer static,
    its returns are moving, and a planner hears of it with a speed."""
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    start = 0  # scans standing (a closed door seen longer is in the map, no longer a track)

    def door(k: int) -> list[shapely.Polygon]:
        s = 0.8 * 0.25 * max(0, k - start)
        dx, dy = (0.0, -s) if motion == "slides along itself" else (s, 0.0)
        return [room, shapely.box(7.925 + dx, 4.0 + dy, 8.075 + dx, 6.0 + dy)]

    poses = np.tile([4.0, 5.0], (start + 6, 1))
    tid = None
    for k, est in _scene_run(door, poses):
        if tid is None:  # the door's track, from its first scan
            tid = min(
                est.tracker.tracks,
                key=lambda i: float(np.linalg.norm(est.tracker.tracks[i].position - [8, 5])),
            )
        tr = est.tracker.tracks[tid]
        obj = {o.id: o for o in est.objects(0.25 * k)}[tid]
        if k <= start:
            assert tr.wall_at_first_sight and obj.kind == ObjectKind.STATIC
            assert obj.max_speed == 0.0
        else:  # from the first scan after it moved on
            assert tr.moved_at == pytest.approx(0.25 * (start + 1))
            assert obj.kind != ObjectKind.STATIC and tr.is_moving and obj.max_speed > 0
            assert tr.wall_evidence is not None  # the evidence stays recorded


def test_a_wall_driven_along_never_reads_as_moving() -> None:
    """Driving past a 4 m wall, whose seen part (and so its centre) shifts as the robot
    moves: it stays a wall at first sight, never seen to move."""
    wall = shapely.box(7.9, 2.0, 8.1, 6.0)
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    poses = np.column_stack([np.full(24, 6.0), np.linspace(1.0, 9.0, 24)])
    moved, drift, published = [], 0.0, []
    for k, est in _scene_run(lambda k: [room, wall], poses):
        moved += [tr.moved_at for tr in est.tracker.tracks.values() if tr.wall_evidence]
        walls = {i for i, tr in est.tracker.tracks.items() if tr.wall_at_first_sight}
        drift = max([drift] + [est.tracker.tracks[i].max_speed for i in walls])
        published += [o.max_speed for o in est.objects(0.25 * k) if o.id in walls]
    assert moved and all(at is None for at in moved)
    # The seen part's centre drifts as the robot drives (a "speed" of metres per second),
    # but a wall at first sight is handed over with none.
    assert drift > 1.0 and published and all(v == 0.0 for v in published)


def test_a_track_classed_static_that_moves_is_a_mover_in_the_same_scan() -> None:
    """A standing thing seen five scans where earlier returns fell is static; the scan whose
    returns fall in known-free space makes it a mover at once, handed over with the prior
    speed (its velocity fit has not caught up)."""
    from safezone.tracking.tracker import Tracker

    tracker = Tracker()
    prm = tracker.params
    a = np.linspace(0, np.pi, 12)
    pts = np.column_stack([5 + 0.25 * np.cos(a + np.pi / 2), 5 + 0.25 * np.sin(a + np.pi / 2)])
    for k in range(5):
        (tid,) = set(tracker.update(0.25 * k, pts, sensor=np.array([3.0, 5.0])))
        tracker.tracks[tid].note_evidence(static=True, dynamic=False, params=prm)
    tr = tracker.tracks[tid]
    assert tr.kind == ObjectKind.STATIC and tr.moved_at is None
    tracker.update(1.25, pts + [0.05, 0.0], sensor=np.array([3.0, 5.0]))
    tr.note_evidence(static=False, dynamic=True, params=prm)
    (obj,) = tracker.objects(1.25)
    assert tr.moved_at == 1.25 and obj.kind != ObjectKind.STATIC
    assert obj.max_speed == prm.prior_speed


def test_no_wall_at_first_sight_with_an_infinite_mover_size() -> None:
    wall = shapely.box(7.9, 2.0, 8.1, 6.0)
    est = LidarEstimator(
        (0.0, 0.0, 16.0, 10.0),
        EstimatorParams(cell=0.1, tracker=TrackerParams(mover_size=float("inf"))),
    )
    o = np.array([3.0, 5.0])
    est.update(0.0, o, LIDAR.angles(), LIDAR.scan(o, geometry_edges([wall])), 10.0)
    (obj,) = est.objects(0.0)
    assert obj.kind == ObjectKind.NONDETERMINISTIC
    assert est.tracker.tracks[obj.id].wall_evidence is None


def test_arc_radius_tells_a_pillar_from_people_faces_and_corners() -> None:
    from safezone.tracking.tracker import arc_radius

    a = np.linspace(np.pi / 2, 3 * np.pi / 2, 30)  # near halves, seen from the left
    assert arc_radius(np.column_stack([3 + 0.4 * np.cos(a), 0.4 * np.sin(a)]), 0.01) == (
        pytest.approx(0.4)
    )
    assert arc_radius(np.column_stack([3 + 0.25 * np.cos(a), 0.25 * np.sin(a)]), 0.01) == (
        pytest.approx(0.25)
    )
    face = np.column_stack([np.full(30, 3.0), np.linspace(-0.3, 0.3, 30)])
    assert arc_radius(face, 0.01) == 0.0  # flat
    # A face bent by 9 mm over 0.6 m lies on a circle of 5 m, but bulges too little to be
    # told from a flat one (a robot's side is no pillar).
    b = np.linspace(-0.06, 0.06, 30)
    bent = np.column_stack([8.0 - 5.0 * np.cos(b), 5.0 * np.sin(b)])
    assert arc_radius(bent, 0.01) == 0.0
    corner = np.vstack([face[:15], np.column_stack([np.linspace(3.0, 3.4, 15), np.zeros(15)])])
    assert arc_radius(corner, 0.01) == 0.0  # no circle within 1 cm
    assert arc_radius(face[:5], 0.01) == 0.0  # too few points to say


@pytest.mark.parametrize("distance", [2.0, 5.0, 8.0])
def test_a_pillar_is_static_at_first_sight_and_people_and_a_robot_are_not(distance: float) -> None:
    """The `default` scene's round pillar (radius 0.4 m) is a wall at first sight, from near
    and far; people (0.25 and 0.3 m) and the patrolling robot (0.6 m × 0.4 m, seen at its
    corner) start as movers: the people non-deterministic newcomers, the robot, whose
    straight faces no person shows, deterministic, and no newcomer: its motion, if any,
    shows in the next scan."""
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    o = np.array([1.0, 5.0])
    pillar = shapely.Point(o[0] + distance, 5.0).buffer(0.4, quad_segs=32)
    people = [
        shapely.Point(o[0] + distance, 7.5).buffer(0.25, quad_segs=32),
        shapely.Point(o[0] + distance, 2.5).buffer(0.3, quad_segs=32),
    ]
    robot = shapely.affinity.rotate(shapely.box(-0.3, -0.2, 0.3, 0.2), 35.0)
    robot = shapely.affinity.translate(robot, o[0] + distance + 1.5, 6.2)
    _, est = next(_scene_run(lambda k: [room, pillar, robot, *people], o[None]))
    objs, tracks = est.objects(0.0), est.tracker.tracks

    def nearest(x: float, y: float) -> int:
        return min(objs, key=lambda ob: float(np.linalg.norm(ob.position - [x, y]))).id

    p = nearest(o[0] + distance, 5.0)
    assert tracks[p].wall_at_first_sight and tracks[p].kind == ObjectKind.STATIC
    assert tracks[p].wall_evidence.startswith("round, radius 0.4")
    for x, y, kind in [
        (o[0] + distance, 7.5, ObjectKind.NONDETERMINISTIC),
        (o[0] + distance, 2.5, ObjectKind.NONDETERMINISTIC),
        (o[0] + distance + 1.5, 6.2, ObjectKind.DETERMINISTIC),
    ]:
        t = nearest(x, y)
        assert tracks[t].wall_evidence is None and tracks[t].kind == kind
        # People are newcomers that may walk any way; the robot is not static, so the
        # shield takes it as a mover whatever its speed so far.
        assert ({ob.id: ob for ob in objs}[t].max_speed > 0) == (
            kind == ObjectKind.NONDETERMINISTIC
        )


def test_a_cluster_across_the_scans_seam_reads_as_one_outline() -> None:
    """A person straddling the scan's first beam comes as two runs of beams (those from
    beam 0 on, then those up to the last): the straight run and the arc are those of the
    outline in order, not of a chord jumping across the person."""
    from safezone.tracking.tracker import arc_radius, scan_order, straight_run

    a = np.linspace(np.pi / 2, 3 * np.pi / 2, 31)  # the near half, seen from the left
    ordered = np.column_stack([3 + 0.25 * np.cos(a), 0.25 * np.sin(a)])[::-1]
    seam = np.roll(ordered, 12, axis=0)  # beams from 0 on first, then the last ones
    assert straight_run(seam, 0.03) == pytest.approx(straight_run(ordered, 0.03))
    assert straight_run(seam, 0.03) < TrackerParams().rigid_face()
    assert arc_radius(seam, 0.01) == pytest.approx(0.25)
    np.testing.assert_array_equal(scan_order(seam), ordered)
    np.testing.assert_array_equal(scan_order(ordered), ordered)


@settings(max_examples=60, deadline=None)
@given(
    radius=st.floats(0.1, 0.35),
    distance=st.floats(1.0, 9.0),
    bearing=st.floats(-np.pi, np.pi),
    polygon=st.booleans(),
)
# The longest run found over a grid of views: the chord of a 0.35 m circle within 3 cm.
@example(radius=0.35, distance=8.0, bearing=2.0944, polygon=False)
def test_no_round_mover_shows_a_rigid_face(
    radius: float, distance: float, bearing: float, polygon: bool
) -> None:
    """A disc no larger than ``mover_radius`` (the simulator's 16-gon or a fine circle),
    seen from anywhere, the scan's seam included, never has a straight run that makes a
    track rigid."""
    from safezone.geometry.shapes import disc_vertices
    from safezone.tracking.tracker import straight_run

    centre = distance * np.array([np.cos(bearing), np.sin(bearing)])
    shape = (
        shapely.Polygon(disc_vertices(radius) + centre)
        if polygon
        else shapely.Point(*centre).buffer(radius, quad_segs=64)
    )
    _, _, _, pts = _scan(np.zeros(2), [shape])
    assert len(pts) > 0
    assert straight_run(pts, TrackerParams().straight_tol) < TrackerParams().rigid_face()


def test_a_moving_robot_is_deterministic_from_its_first_scan_and_a_person_is_not() -> None:
    """The `default` scene's patrolling robot (0.6 m × 0.4 m) driving toward the sensor at
    0.6 m/s and a person walking away beside it: the robot's straight faces make its track
    deterministic at every scan, from the first; the person stays non-deterministic
    (neither is static, so the shield takes both as movers)."""
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)

    def things(k: int) -> list[shapely.Polygon]:
        s = 0.6 * 0.25 * k
        return [
            room,
            shapely.box(6.7 - s, 3.8, 7.3 - s, 4.2),
            shapely.Point(7.0 + s, 6.5).buffer(0.25, quad_segs=32),
        ]

    poses = np.tile([3.0, 5.0], (8, 1))
    for k, est in _scene_run(things, poses):
        objs = est.objects(0.25 * k)
        s = 0.6 * 0.25 * k
        robot = min(objs, key=lambda o: float(np.linalg.norm(o.position - [7.0 - s, 4.0])))
        person = min(objs, key=lambda o: float(np.linalg.norm(o.position - [7.0 + s, 6.5])))
        assert robot.kind == ObjectKind.DETERMINISTIC, k
        assert person.kind == ObjectKind.NONDETERMINISTIC, k


def test_a_machine_coming_into_view_is_deterministic_at_its_first_face() -> None:
    """A box (the patrolling robot's 0.6 m × 0.4 m) driving out from behind a wall's end:
    its first clusters are a return or two and a short piece, too small to show a face;
    they tell nothing, so its track is deterministic from the first scan that shows a
    face, not once such scans outnumber them. A person coming out the same way is not."""
    wall = shapely.box(7.9, 0.0, 8.1, 4.0)
    room = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)
    face = TrackerParams().rigid_face()

    def run(shape):  # type: ignore[no-untyped-def]
        poses = np.tile([4.0, 6.0], (16, 1))
        out = []
        for k, est in _scene_run(lambda k: [room, wall, shape(0.15 * max(k - 4, 0))], poses):
            mine = [t for t in est.tracker.tracks.values() if t.position[0] > 8.15]
            if k >= 4 and mine and mine[0].last_seen == 0.25 * k:
                out.append((mine[0].kind, mine[0].faces[-1]))
        return out

    box = run(lambda s: shapely.box(8.2, 3.0 + s, 8.8, 3.4 + s))
    shown = next(i for i, (_, f) in enumerate(box) if f > face)
    assert shown >= 1  # it was tracked before it showed a face
    assert all(kind == ObjectKind.DETERMINISTIC for kind, _ in box[shown:])
    person = run(lambda s: shapely.Point(8.5, 3.4 + s).buffer(0.25, quad_segs=32))[:10]
    assert len(person) >= 6
    assert all(kind == ObjectKind.NONDETERMINISTIC for kind, _ in person)


@pytest.mark.parametrize(
    ("static", "by_wall", "kind"),
    [
        (True, True, ObjectKind.STATIC),  # where returns fell, against a mapped wall
        (True, False, ObjectKind.NONDETERMINISTIC),  # in the open: anything
        (False, True, ObjectKind.NONDETERMINISTIC),  # unseen space by a wall: anything
    ],
)
def test_a_new_piece_of_a_mapped_wall_is_static_from_its_first_scan(
    static: bool, by_wall: bool, kind: ObjectKind
) -> None:
    """A new track whose returns all fell where earlier returns fell, against a mapped wall
    (a wall's end the map has not confirmed yet) is static from its first scan, handed over
    standing; anything else that young is taken to be anything; once it is seen in known
    free space, it is a mover in that scan."""
    from safezone.tracking.tracker import Tracker

    tracker = Tracker()
    prm = tracker.params
    pts = np.column_stack([np.full(3, 8.0), [5.0, 5.04, 5.08]])  # a few returns
    (tid,) = set(tracker.update(0.0, pts, sensor=np.array([3.0, 5.0])))
    tr = tracker.tracks[tid]
    tr.note_evidence(static=static, dynamic=False, params=prm, by_wall=by_wall)
    (obj,) = tracker.objects(0.0)
    assert obj.kind == kind
    if kind == ObjectKind.STATIC:
        assert obj.max_speed == 0.0  # handed over standing: the shield takes it as static
    tracker.update(0.25, pts + [0.1, 0.0], sensor=np.array([3.0, 5.0]))
    tr.note_evidence(static=False, dynamic=True, params=prm, by_wall=by_wall)
    (obj,) = tracker.objects(0.25)
    assert obj.kind != ObjectKind.STATIC and obj.max_speed > 0


@pytest.mark.parametrize(
    ("returns", "hugs_wall", "evidence", "kind"),
    [
        (3, True, "U", ObjectKind.STATIC),  # a few returns, each beside a mapped wall
        (1, True, "U", ObjectKind.STATIC),
        (4, True, "U", ObjectKind.NONDETERMINISTIC),  # more than a wall piece's crumbs
        (3, False, "U", ObjectKind.NONDETERMINISTIC),  # one of them off the wall
        (3, True, "D", ObjectKind.NONDETERMINISTIC),  # in space known to be free
    ],
)
def test_a_few_returns_beside_a_mapped_wall_are_a_wall_piece_the_shield_still_watches(
    returns: int, hugs_wall: bool, evidence: str, kind: ObjectKind
) -> None:
    """A young track of at most ``wall_crumbs`` (3) returns, every one beside a mapped wall
    and none in known-free space, is the next piece of that wall coming into view: static
    for planners, yet handed over with the prior speed, so that the shield takes it to
    move (someone stepping out from behind the wall's end looks the same for a scan or
    two); once it is seen in known-free space it is a mover in that scan, and once it is
    old enough the usual rules decide."""
    from safezone.sensing.lidar_perception import LidarPerception
    from safezone.tracking.tracker import Tracker
    from safezone.world.world import World

    tracker = Tracker()
    prm = tracker.params
    assert prm.wall_crumbs == 3
    pts = np.column_stack([np.full(returns, 8.0), 5.0 + 0.04 * np.arange(returns)])
    sensor = np.array([3.0, 5.0])
    (tid,) = set(tracker.update(0.0, pts, sensor=sensor))
    tr = tracker.tracks[tid]
    tr.note_evidence(
        static=False, dynamic=evidence == "D", params=prm, by_wall=True, hugs_wall=hugs_wall
    )
    (obj,) = tracker.objects(0.0)
    assert obj.kind == kind
    if kind == ObjectKind.STATIC:
        assert obj.max_speed == prm.prior_speed  # handed over with the prior speed
    world = World(bounds=(0.0, 0.0, 10.0, 10.0), static=shapely.Polygon(), objects=[])
    (labelled,) = LidarPerception(world).with_speed_limits([obj])
    assert labelled.speed_limit is not None and labelled.speed_limit >= 1.6
    if kind != ObjectKind.STATIC:
        return
    # Seen in known-free space: a mover in that very scan.
    moved = Tracker()
    (mid,) = set(moved.update(0.0, pts, sensor=sensor))
    moved.tracks[mid].note_evidence(False, False, prm, by_wall=True, hugs_wall=True)
    moved.update(0.25, pts + [0.1, 0.0], sensor=sensor)
    moved.tracks[mid].note_evidence(False, True, prm, by_wall=True, hugs_wall=True)
    assert moved.objects(0.25)[0].kind != ObjectKind.STATIC
    # Seen again and again where it was (returns where earlier ones fell): a wall, and
    # once old enough, handed over standing.
    for k in range(1, prm.min_observations):
        tracker.update(0.25 * k, pts, sensor=sensor)
        tr.note_evidence(True, False, prm, by_wall=True, hugs_wall=True)
    (obj,) = tracker.objects(0.25 * (prm.min_observations - 1))
    assert obj.kind == ObjectKind.STATIC and obj.max_speed == 0.0
    # Off: no track is a wall piece by its crumbs.
    off = Tracker(TrackerParams(wall_crumbs=0))
    (oid,) = set(off.update(0.0, pts, sensor=sensor))
    off.tracks[oid].note_evidence(False, False, off.params, by_wall=True, hugs_wall=True)
    assert off.objects(0.0)[0].kind == ObjectKind.NONDETERMINISTIC


def test_a_walls_end_coming_into_view_is_static_at_once_and_a_person_by_it_is_not() -> None:
    """A robot drives along a long wall seen out to its 5 m range: the wall's next cells come
    into view beyond the seen end, two returns at a time, as a track classed static from its
    first scan and handed over with the prior speed (the shield takes it to move); a person
    standing beside the mapped wall shows many returns and is a person."""
    lidar = Lidar(beams=720, max_range=5.0)
    wall = shapely.box(-20.0, 3.0, 20.0, 3.2)
    person = shapely.Point(-2.0, 2.55).buffer(0.25, quad_segs=16)
    est = LidarEstimator((-21.0, -2.0, 21.0, 5.0), EstimatorParams(cell=0.1))

    def scan(t: float, x: float, things: list[shapely.Geometry]) -> None:
        sensor = np.array([x, 0.0])
        ranges = lidar.scan(sensor, geometry_edges(things))
        est.update(t, sensor, lidar.angles(), ranges, lidar.max_range)

    for k in range(6):
        scan(0.25 * k, 0.0, [wall])
    assert est.objects(1.25) == []  # the seen wall is mapped
    scan(1.5, 0.2, [wall, person])
    objs = est.objects(1.5)
    end = [o for o in objs if o.position[0] > 3.5]
    near = [o for o in objs if o.position[0] < 0.0]
    assert len(end) == 1 and end[0].kind == ObjectKind.STATIC
    assert end[0].max_speed == est.tracker.params.prior_speed
    assert len(est.tracker.tracks[end[0].id].clouds[-1]) <= est.tracker.params.wall_crumbs
    assert len(near) == 1 and near[0].kind == ObjectKind.NONDETERMINISTIC
