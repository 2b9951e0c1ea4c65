"""The exact geodesic searched inside the ellipse of a known path: the whole map's geodesic."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from safezone.geometry.shapes import disc_vertices
from safezone.mapping.occupancy import GridSnapshot
from safezone.planning.bounded_geodesic import TOLERANCE, bounded_exact_path, ellipse_polygon
from safezone.planning.geodesic import geodesic_map
from safezone.types import StaticMap


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


@pytest.mark.parametrize(
    "total,ax,ay", [(10.0, 3.0, 1.0), (4.0001, -2.0, 0.0), (300.0, 40.0, 90.0)]
)
def test_the_cutting_polygon_lies_inside_its_ellipse_and_near_it(total, ax, ay):
    s, g = np.array([ax, ay]), np.array([ax + 4.0 * np.cos(0.7), ay + 4.0 * np.sin(0.7)])
    poly = ellipse_polygon(s, g, total)
    v = shapely.get_coordinates(poly)[:-1]
    sums = np.linalg.norm(v - s, axis=1) + np.linalg.norm(v - g, axis=1)
    np.testing.assert_allclose(sums, total, rtol=1e-12)  # its vertices on the ellipse
    # Points of the ellipse (by the angle of its parametrisation) are near the polygon.
    a = total / 2
    c = np.linalg.norm(g - s) / 2
    b = np.sqrt(a * a - c * c)
    u = (g - s) / (2 * c)
    w = np.array([-u[1], u[0]])
    t = np.linspace(0, 2 * np.pi, 20_000)
    on = (s + g) / 2 + np.outer(a * np.cos(t), u) + np.outer(b * np.sin(t), w)
    assert shapely.distance(poly.exterior, shapely.points(on)).max() <= TOLERANCE


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_cut_search_finds_the_whole_maps_geodesic(seed: int) -> None:
    # A cluttered map of 1 m blocks whose whole graph is quick to build.
    rng = np.random.default_rng(seed)
    cells = rng.integers(0, 30, (120, 2))
    walls = shapely.union_all([shapely.box(x, y, x + 1.0, y + 1.0) for x, y in cells])
    static = StaticMap(walls, (0.0, 0.0, 30.0, 30.0))
    shape = disc_vertices(0.3, 16)
    whole = geodesic_map(static, shape)
    cell = 0.25
    gx, gy = np.meshgrid(*(2 * [(np.arange(120) + 0.5) * cell]))
    occ = shapely.intersects_xy(walls, gx.ravel(), gy.ravel()).reshape(gx.shape)
    snap = GridSnapshot((0.0, 0.0), cell, occ, np.ones_like(occ))
    grid = geodesic_map(dataclasses.replace(static, grid=snap), shape)
    found = 0
    while found < 3:
        s, g = rng.uniform(1.0, 29.0, (2, 2))
        exact = whole.path(s, g)
        upper = grid.path(s, g)
        if exact is None or upper is None or _length(exact) < 15:
            continue
        found += 1
        # The bound from a grid field's path, as the benchmark reference takes it, and looser.
        for bound in (_length(upper), 1.5 * _length(upper)):
            assert bound >= _length(exact) - 1e-9
            got = bounded_exact_path(static, shape, s, g, bound)
            assert got is not None
            assert _length(got) == pytest.approx(_length(exact), abs=1e-9)


def test_a_bound_that_is_the_straight_line_still_finds_it() -> None:
    # The ellipse of a straight path is flat: only its widening by the robot's reach keeps
    # the robot's poses along it free.
    shape = disc_vertices(0.3, 16)
    static = StaticMap(shapely.box(4.0, 3.0, 5.0, 4.0), (0.0, 0.0, 10.0, 10.0))
    s, g = np.array([1.0, 1.0]), np.array([9.0, 1.5])
    got = bounded_exact_path(static, shape, s, g, float(np.linalg.norm(g - s)))
    assert got is not None and _length(got) == pytest.approx(np.linalg.norm(g - s), abs=1e-9)


def test_no_path_within_a_bound_shorter_than_the_geodesic() -> None:
    shape = disc_vertices(0.3, 16)
    wall = shapely.box(4.0, 0.0, 5.0, 8.0)
    static = StaticMap(wall, (0.0, 0.0, 10.0, 10.0))
    s, g = np.array([1.0, 1.0]), np.array([9.0, 1.0])
    exact = geodesic_map(static, shape).path(s, g)
    assert exact is not None
    assert bounded_exact_path(static, shape, s, g, 0.99 * _length(exact)) is None
    got = bounded_exact_path(static, shape, s, g, 1.01 * _length(exact))
    assert got is not None and _length(got) == pytest.approx(_length(exact), abs=1e-9)
