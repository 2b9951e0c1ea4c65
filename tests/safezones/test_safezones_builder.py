import itertools

import numpy as np
import pytest
import shapely

from safezone.geometry.minkowski import minkowski_sum
from safezone.geometry.shapes import disc_vertices, rectangle_vertices
from safezone.safezones.builder import SafeZoneBuilder
from safezone.safezones.sector import MAX_ARC_STEP, sector_pieces, sector_pieces_many
from safezone.types import ObjectKind, TrackedObject

L_SHAPE = np.array([[0, 0], [1.2, 0], [1.2, 0.4], [0.4, 0.4], [0.4, 1.0], [0, 1.0]]) - [0.4, 0.35]
U_SHAPE = (
    np.array([[0, 0], [1, 0], [1, 1], [0.75, 1], [0.75, 0.3], [0.25, 0.3], [0.25, 1], [0, 1]]) - 0.5
)


def _sampled_union(shape, heading, half, radius, rng, n=3000):
    phi = heading + rng.uniform(-half, half, n)
    s = radius * np.sqrt(rng.uniform(0, 1, n))
    # Plus the boundary of K: both radial edges and the arc, densely.
    t = np.linspace(0, 1, 200)
    arc = heading + np.linspace(-half, half, 400)
    edges = np.concatenate(
        [
            np.column_stack(
                [radius * t * np.cos(heading - half), radius * t * np.sin(heading - half)]
            ),
            np.column_stack(
                [radius * t * np.cos(heading + half), radius * t * np.sin(heading + half)]
            ),
            np.column_stack([radius * np.cos(arc), radius * np.sin(arc)]),
        ]
    )
    d = np.vstack([np.column_stack([s * np.cos(phi), s * np.sin(phi)]), edges])
    polys = shapely.polygons(shape[None] + d[:, None, :])
    return shapely.union_all(polys), d


@pytest.mark.parametrize(
    "shape",
    [rectangle_vertices(0.6, 0.3), disc_vertices(0.25, 16), L_SHAPE, U_SHAPE],
    ids=["rectangle", "disc", "L", "U"],
)
@pytest.mark.parametrize(
    ("half", "radius"),
    [(0.1, 0.8), (0.6, 1.0), (2.0, 0.7), (np.pi, 0.5)],
    ids=["narrow", "medium", "wide", "full"],
)
def test_zone_contains_sampled_translates_and_is_tight(shape, half, radius):
    rng = np.random.default_rng(0)
    heading = 0.7
    zone = minkowski_sum(shape, sector_pieces(heading, half, radius))
    union, _ = _sampled_union(shape, heading, half, radius, rng)
    assert zone.buffer(1e-9).covers(union)
    assert zone.area <= 1.02 * union.area


def _track(shape, pos, vel, kind, history=None):
    pos = np.asarray(pos, float)
    vel = np.asarray(vel, float)
    h = history if history is not None else np.vstack([pos - vel * 0.25 * 2, pos - vel * 0.25, pos])
    return TrackedObject(0, shape, pos, vel, kind, h)


def test_static_and_deterministic_zones_in_configuration_space():
    robot = disc_vertices(0.3, 16)
    b = SafeZoneBuilder(robot, 0.95)
    box = rectangle_vertices(1.0, 1.0)
    still = b.build([_track(box, [0, 0], [0, 0], ObjectKind.STATIC)], [None], 0.25).union(1)
    assert (
        still.equals_exact(minkowski_sum(box, -robot), 1e-9)
        or still.symmetric_difference(minkowski_sum(box, -robot)).area < 1e-9
    )
    cart = b.build(
        [_track(box, [0, 0], [2.0, 0], ObjectKind.DETERMINISTIC)], [None], 0.25, horizon=3
    )
    for k in (1, 2, 3):
        ref = minkowski_sum(
            minkowski_sum(box, np.array([[0.0, 0.0], [2.0 * 0.25 * k, 0.0]])), -robot
        )
        assert cart.union(k).symmetric_difference(ref).area < 1e-9


def test_horizon_zones_grow_and_nest():
    from safezone.prediction.predictors import WindowPredictor

    robot = disc_vertices(0.3, 16)
    t = _track(disc_vertices(0.25), [0, 0], [1.0, 0.0], ObjectKind.NONDETERMINISTIC)
    f = WindowPredictor().forecast(t.history, 0.25, 1)
    zs = SafeZoneBuilder(robot, 0.9).build([t], [f], 0.25, horizon=4)
    areas = [zs.union(k).area for k in range(1, 5)]
    assert all(a < b for a, b in itertools.pairwise(areas))
    for k in range(1, 4):
        assert zs.union(k + 1).buffer(1e-9).covers(zs.union(k))
    assert list(zs.containing(np.array([0.0, 0.0]))) == [0]


def test_a_person_standing_for_long_is_no_longer_taken_as_paused():
    from safezone.prediction.predictors import Forecast

    def person(history):
        h = np.asarray(history, float)
        return TrackedObject(
            0,
            disc_vertices(0.3, 16),
            h[-1],
            np.zeros(2),
            ObjectKind.NONDETERMINISTIC,
            h,
            max_speed=1.0,
        )

    stopped = Forecast(np.zeros(1), np.zeros(1), 0.1, 0.2, stopped=True)
    b = SafeZoneBuilder(disc_vertices(0.3, 16), 0.95, wary_of_paused=True, wary_steps=7)
    just_stopped = person([[x, 0.0] for x in (-1.0, -0.75, -0.5, -0.25, 0, 0, 0, 0)])
    long_standing = person([[0.0, 0.0]] * 8)
    a_recent = b.build([just_stopped], [stopped], 0.25, 1).geometry(1).area
    a_long = b.build([long_standing], [stopped], 0.25, 1).geometry(1).area
    assert a_long < 0.7 * a_recent  # restarting at 1 m/s is no longer assumed
    forever = SafeZoneBuilder(disc_vertices(0.3, 16), 0.95, wary_of_paused=True)
    assert forever.build([long_standing], [stopped], 0.25, 1).geometry(1).area == pytest.approx(
        a_recent
    )


@pytest.mark.parametrize(("half", "inner"), [(0.0, 0.5), (0.1, 0.6), (0.6, 0.3), (2.0, 0.7)])
def test_annular_pieces_cover_the_annular_sector_and_leave_its_hole(half, inner):
    heading, radius = -0.4, 1.0
    rng = np.random.default_rng(3)
    union = shapely.union_all(
        [
            shapely.LineString(p) if len(p) == 2 else shapely.Polygon(p)
            for p in sector_pieces(heading, half, radius, inner)
        ]
    )
    phi = heading + rng.uniform(-half, half, 4000)
    s = np.sqrt(rng.uniform(inner**2, radius**2, 4000))
    inside = shapely.points(np.column_stack([s * np.cos(phi), s * np.sin(phi)]))
    assert union.buffer(1e-9).covers(shapely.multipoints(inside))
    # Nothing nearer than the inner chords (a piece is at most π wide): the origin and the
    # points a little short of the inner radius are out.
    width = min(2 * half, np.pi)
    near = inner * np.cos(width / 2) * 0.999
    phi_near = heading + rng.uniform(-half, half, 500)
    s_near = rng.uniform(0, near, 500)
    pts = shapely.points(np.column_stack([s_near * np.cos(phi_near), s_near * np.sin(phi_near)]))
    assert not shapely.intersects(union, pts).any()


def test_a_whole_disc_stays_whole_with_an_inner_radius():
    ring = sector_pieces(0.0, np.pi, 1.0, 0.5)
    disc = sector_pieces(0.0, np.pi, 1.0)
    assert len(ring) == len(disc) == 1 and np.array_equal(ring[0], disc[0])


def test_annular_zones_hold_the_whole_step_of_every_motion_in_the_band():
    from safezone.prediction.errors import heading_bound, speed_bound, speed_lower_bound
    from safezone.prediction.predictors import Forecast

    robot = disc_vertices(0.3, 16)
    dt, horizon, p = 0.25, 8, 0.95
    person = _track(disc_vertices(0.3, 16), [1.0, -2.0], [0.0, 1.0], ObjectKind.NONDETERMINISTIC)
    f = Forecast(np.array([1.0]), np.array([np.pi / 2]), 0.08, 0.12, stopped=False)
    annular = SafeZoneBuilder(robot, p, annular=True).build([person], [f], dt, horizon)
    plain = SafeZoneBuilder(robot, p).build([person], [f], dt, horizon)
    lo, hi = float(speed_lower_bound(1.0, 0.08, p)), float(speed_bound(1.0, 0.08, p))
    half = float(heading_bound(0.12, p))
    assert 0.7 < lo < 1.0 < hi
    cspace = SafeZoneBuilder(robot, p).cspace_pieces(person.shape)[0] + person.position
    rng = np.random.default_rng(5)
    speed = np.concatenate([[lo, hi], rng.uniform(lo, hi, 30)])
    head = np.pi / 2 + np.concatenate([[-half, half], rng.uniform(-half, half, 30)])
    vel = np.column_stack([speed * np.cos(head), speed * np.sin(head)])
    for k in range(1, horizon + 1):
        zone = annular.union(k).buffer(1e-9)
        for t in np.linspace((k - 1) * dt, k * dt, 5):
            bodies = shapely.polygons(cspace[None] + t * vel[:, None, :])
            assert zone.covers(shapely.union_all(bodies)), (k, t)
        # Within the plain zone, which also holds where the person is now; from step 2 on
        # the annular one leaves that out once the slowest motion has carried them off.
        assert plain.union(k).buffer(1e-9).covers(annular.union(k))
        gone = (k - 1) * dt * lo > 0.6 + 1e-6
        assert bool(annular.contains_points(person.position[None], k)[0]) is not gone
        assert bool(plain.contains_points(person.position[None], k)[0])


def test_annular_zones_of_a_known_motion_are_its_step():
    robot = disc_vertices(0.3, 16)
    box = rectangle_vertices(1.0, 1.0)
    cart = SafeZoneBuilder(robot, 0.95, annular=True).build(
        [_track(box, [0, 0], [2.0, 0], ObjectKind.DETERMINISTIC)], [None], 0.25, horizon=3
    )
    for k in (1, 2, 3):
        step = np.array([[2.0 * 0.25 * (k - 1), 0.0], [2.0 * 0.25 * k, 0.0]])
        ref = minkowski_sum(minkowski_sum(box, step), -robot)
        assert cart.union(k).symmetric_difference(ref).area < 1e-9


def _sector_by_loop(heading, half_angle, radius, inner):  # type: ignore[no-untyped-def]
    """The pieces of a sector with an opening and a radius, as ``sector_pieces`` computed
    them before the vectorised pieces: one sub-sector, one point, at a time (the
    reference); None for the degenerate ones (no radius, no opening, a whole turn), whose
    code did not change."""
    half = float(np.clip(half_angle, 0.0, np.pi))
    if radius <= 0 or half <= 1e-12 or half >= np.pi - 1e-12:
        return None
    r_in = float(np.clip(inner, 0.0, radius))
    width = 2 * half
    parts = int(np.ceil(width / (np.pi - 1e-9)))
    out = []
    edges = heading - half + width * np.arange(parts + 1) / parts
    for a0, a1 in itertools.pairwise(edges):
        n = max(1, int(np.ceil((a1 - a0) / MAX_ARC_STEP)))
        step = (a1 - a0) / n
        mids = a0 + (np.arange(n) + 0.5) * step
        r_mid = radius / np.cos(step / 2)
        pts = [[0.0, 0.0]] if r_in <= 0 else [[r_in * np.cos(a0), r_in * np.sin(a0)]]
        pts.append([radius * np.cos(a0), radius * np.sin(a0)])
        pts += [[r_mid * np.cos(m), r_mid * np.sin(m)] for m in mids]
        pts.append([radius * np.cos(a1), radius * np.sin(a1)])
        if r_in > 0:
            pts.append([r_in * np.cos(a1), r_in * np.sin(a1)])
        out.append(np.array(pts))
    return out


def test_sectors_built_at_once_are_the_same_arrays_as_one_by_one():
    """``sector_pieces`` and ``sector_pieces_many`` (the builder's, vectorised) against the
    point-by-point loop, byte for byte, over every kind of sector: whole turns, zero
    widths, openings over π (several pieces), annular ones, zero and negative radii and
    inner radii beyond the outer."""
    rng = np.random.default_rng(2)
    n = 4000
    heading = rng.uniform(-7, 7, n)
    half = rng.choice([0.0, 1e-13, np.pi, 4.0, -0.1, np.pi / 2], n)
    drawn = rng.random(n) < 0.8
    half[drawn] = rng.uniform(0, np.pi, drawn.sum())
    radius = rng.uniform(-0.1, 2, n)
    radius[rng.random(n) < 0.05] = 0.0
    inner = np.where(rng.random(n) < 0.5, 0.0, rng.uniform(-0.1, 2.5, n))
    many = sector_pieces_many(heading, half, radius, inner)
    for i in range(n):
        args = (float(heading[i]), float(half[i]), float(radius[i]), float(inner[i]))
        want = _sector_by_loop(*args)
        if want is None:
            want = sector_pieces(*args)
        for got in (many[i], sector_pieces(*args)):
            assert len(got) == len(want)
            for a, b in zip(got, want, strict=True):
                assert a.shape == b.shape and a.tobytes() == b.tobytes()


def test_zone_segment_tests_agree_with_geos_pair_by_pair():
    """``ZoneSet.meets_segments`` (boxes from the tree, prepared hulls) against a plain
    GEOS ``intersects`` of every segment with every hull, touching ones included."""
    rng = np.random.default_rng(5)
    b = SafeZoneBuilder(disc_vertices(0.3), p=0.9)
    objs = [
        TrackedObject(
            id=i,
            shape=disc_vertices(0.3),
            position=rng.uniform(-3, 3, 2),
            velocity=rng.uniform(-1, 1, 2),
            kind=ObjectKind.DETERMINISTIC,
            history=np.zeros((2, 2)),
        )
        for i in range(6)
    ]
    zs = b.build(objs, [None] * len(objs), 0.4, horizon=3)
    a = rng.uniform(-4, 4, (400, 2))
    e = a + rng.uniform(-0.5, 0.5, (400, 2))
    # segments that end exactly on a hull's vertex (touching counts)
    corner = shapely.get_coordinates(zs.hulls[1][0])[:5]
    a[:5], e[:5] = corner + 1.0, corner
    for k in (1, 2, 3):
        lines = shapely.linestrings(np.stack([a, e], axis=1))
        want = shapely.intersects(lines[:, None], zs.hulls[k - 1][None, :]).any(axis=1)
        got = zs.meets_segments(a, e, k)
        assert (got == want).all()
        assert 0 < got.sum() < len(got)
    assert zs.meets_segments(a, e, 2)[:5].all()
