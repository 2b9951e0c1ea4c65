import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.geometry.minkowski import (
    ConvexSumBatch,
    configuration_space,
    convex_pieces,
    minkowski_sum,
    prepare_piece,
)
from safezone.geometry.shapes import disc_vertices
from safezone.safezones.sector import sector_pieces

L_SHAPE = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]], dtype=float)


def test_convex_pieces_cover_nonconvex_polygon():
    pieces = convex_pieces(L_SHAPE)
    assert len(pieces) > 1
    union = shapely.union_all([shapely.Polygon(p) for p in pieces])
    assert abs(union.area - shapely.Polygon(L_SHAPE).area) < 1e-9


def test_minkowski_of_squares_is_exact():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    s = minkowski_sum(sq, sq)
    assert abs(s.area - 4.0) < 1e-12


@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, 1.0), st.floats(-3, 3), st.floats(-3, 3))
def test_minkowski_contains_sampled_sums(r, dx, dy):
    disc = disc_vertices(r, 12) + [dx, dy]
    s = minkowski_sum(L_SHAPE, disc)
    rng = np.random.default_rng(0)
    a = L_SHAPE[rng.integers(0, len(L_SHAPE), 200)]
    b = disc[rng.integers(0, len(disc), 200)]
    pts = a + b
    assert shapely.covers(s.buffer(1e-9), shapely.points(pts)).all()


def test_configuration_space_of_disc_robot_grows_by_radius():
    wall = np.array([[0, 0], [4, 0], [4, 1], [0, 1]], dtype=float)
    cs = configuration_space([wall], disc_vertices(0.3, 32))
    # A point 0.29 m above the wall is forbidden, 0.31 m is free.
    assert cs.contains(shapely.Point(2, 1.29))
    assert not cs.contains(shapely.Point(2, 1.31))


def test_convex_obstacles_taken_as_they_are_give_the_same_configuration_space() -> None:
    rng = np.random.default_rng(3)
    lo = rng.uniform(0, 10, (30, 2))
    hi = lo + rng.uniform(0.2, 2.0, (30, 2))
    boxes = [
        np.array([[a, b], [c, b], [c, d], [a, d]]) for (a, b), (c, d) in zip(lo, hi, strict=True)
    ]
    robot = disc_vertices(0.3, 16)
    fast = configuration_space(boxes, robot, convex=True)
    slow = configuration_space(boxes, robot)
    assert shapely.equals(fast, slow)
    assert fast.area == pytest.approx(slow.area, rel=1e-12)


def test_sums_at_many_scales_are_the_polygons_of_each_scale() -> None:
    """``ConvexSumBatch.polygons_at`` (one call for a whole horizon) builds the same
    polygons, vertex for vertex, as ``polygons`` at each scale."""
    rng = np.random.default_rng(3)
    a = [prepare_piece(disc_vertices(0.6) + rng.uniform(-5, 5, 2)) for _ in range(30)]
    b = [sector_pieces(rng.uniform(-4, 4), rng.uniform(0, 3), rng.uniform(0, 1))[0] for _ in a]
    b[0] = np.zeros((1, 2))  # a point: the shape itself at every scale
    sums = ConvexSumBatch(a, b, a_prepared=True, b_ccw=True)
    scales = [1.0, 2.0, 2.5, 8.0]
    at = sums.polygons_at(scales)
    assert at.shape == (4, 30)
    for i, k in enumerate(scales):
        one = sums.polygons(k)
        assert all(shapely.to_wkb(x) == shapely.to_wkb(y) for x, y in zip(at[i], one, strict=True))
    assert ConvexSumBatch([], [], a_prepared=True, b_ccw=True).polygons_at(scales).shape == (4, 0)
