from functools import cache

import numpy as np
import pytest
import shapely

from safezone.geometry.visibility import VisibilityGraph, _reflex_vertices
from safezone.scenario.movingai import load_builtin


@cache
def _movingai_graph(name: str) -> VisibilityGraph:
    grid, _ = load_builtin(name)
    return VisibilityGraph.from_obstacles(grid.polygons(0.5), grid.bounds(0.5))


def test_straight_line_when_visible_and_detour_around_box():
    box = shapely.box(4, -1, 6, 1)
    g = VisibilityGraph.from_obstacles(box, (0, -5, 10, 5))
    gd = g.to_goal([10, 0])
    assert gd.distance([0, 3])[0] == pytest.approx(np.hypot(10, 3))  # clear line above box
    d = gd.distance([0, 0])[0]
    exact = 2 * np.hypot(4, 1) + 2  # over a corner, along the top, down to the goal
    assert d == pytest.approx(exact, rel=1e-12)
    path = gd.path([0, 0])
    assert np.allclose(path[0], [0, 0]) and np.allclose(path[-1], [10, 0])
    assert shapely.LineString(path).length == pytest.approx(exact)


def test_unreachable_and_inside_obstacle_are_inf():
    wall = shapely.box(4, -5, 6, 5)  # splits the map
    g = VisibilityGraph.from_obstacles(wall, (0, -5, 10, 5))
    gd = g.to_goal([9, 0])
    assert np.isinf(gd.distance([1, 0])[0])
    assert np.isinf(gd.distance([5, 0])[0])
    assert gd.path([1, 0]) is None


@pytest.mark.parametrize("name", ["arena", "lak303d"])
def test_geodesic_between_straight_line_and_octile_optimum(name):
    """Point robot on 0.5 m cells: the any-angle geodesic can only be as long as the file's
    8-connected optimum or shorter, and never shorter than the straight line."""
    grid, lines = load_builtin(name)
    cell = 0.5
    g = _movingai_graph(name)
    sample = lines[:: max(1, len(lines) // 60)]
    checked = 0
    for ln in sample:
        s = np.array(grid.cell_centre(*ln.start, cell))
        b = np.array(grid.cell_centre(*ln.goal, cell))
        d = g.to_goal(b).distance(s)[0]
        assert np.linalg.norm(s - b) - 1e-9 <= d <= ln.optimal_length * cell + 1e-3, ln
        checked += 1
    assert checked >= 40


def test_clipped_visibility_tests_agree_with_the_whole_region():
    """On a region large enough to be clipped around the queries (a lak303d map), the
    visibility of segments between nearby nodes, nodes and random points, and random points
    is what ``covers`` on the whole free region says."""
    grid, _ = load_builtin("lak303d")
    g = VisibilityGraph.region(grid.polygons(0.5), grid.bounds(0.5))
    assert shapely.get_num_coordinates(g.free) >= 2_000  # clipped
    rng = np.random.default_rng(0)
    nodes, _, _ = _reflex_vertices(g.free)
    for _ in range(20):
        c = nodes[rng.integers(len(nodes))]
        near = nodes[np.linalg.norm(nodes - c, axis=1) < 6.0]
        pts = c + rng.uniform(-5, 5, (40, 2))
        p = np.vstack([np.repeat(near[:1], len(near), axis=0), pts, pts[:20]])
        q = np.vstack([near, near[rng.integers(len(near), size=40)], pts[20:]])
        whole = shapely.covers(g.free, shapely.linestrings(np.stack([p, q], axis=1)))
        assert np.array_equal(g.visible(p, q), whole)
    assert g._clipped  # the clipped regions were used


@pytest.mark.parametrize("share", [0.1, 0.3])
def test_a_region_of_many_holes_is_clipped_to_the_same_region(share, monkeypatch):
    """The clip cuts each part's outline and only the holes near the box: the same region
    as intersecting the whole, for boxes anywhere (on the edge, off the region, across
    parts) of a cluttered free region (blocked cells scattered, walls grown; clipped hole
    by hole however few its holes, here)."""
    from safezone.geometry import visibility
    from safezone.mapping.occupancy import cells_to_geometry

    monkeypatch.setattr(visibility, "_CLIP_HOLES", 0)

    rng = np.random.default_rng(int(share * 10))
    cells = cells_to_geometry(rng.random((80, 80)) < share, (0.0, 0.0), 0.5)
    g = VisibilityGraph.region(shapely.buffer(cells, 0.2), (0.0, 0.0, 40.0, 40.0))
    assert (
        len(shapely.get_parts(g.free)) >= 1
        and shapely.get_num_interior_rings(shapely.get_parts(g.free)).sum() > 50
    )
    for _ in range(60):
        lo = rng.uniform(-4.0, 40.0, 2)
        box = shapely.box(*lo, *(lo + rng.uniform(0.5, 16.0, 2)))
        clip = g._clip(box)
        assert clip.is_valid
        assert shapely.equals(clip, shapely.intersection(g.free, box)) or (
            clip.is_empty and shapely.intersection(g.free, box).is_empty
        )


@pytest.mark.parametrize("name", ["lak303d"])
def test_nodes_hidden_from_a_hub_change_no_distance(name, monkeypatch):
    """Dropping the nodes provably hidden from every point near a hub gives the same
    distances, for clusters of points like a planner's candidates (tight ones, and ones
    spread over 10 m, pruned square by square), as ranking them all."""
    grid, lines = load_builtin(name)
    g = _movingai_graph(name)
    assert g.raster is not None
    rng = np.random.default_rng(1)
    pruned = 0
    for ln in lines[len(lines) // 2 :: max(1, len(lines) // 16)][:8]:
        gd = g.to_goal(np.array(grid.cell_centre(*ln.goal, 0.5)))
        s = np.array(grid.cell_centre(*ln.start, 0.5))
        for spread in (0.3, 5.0):
            pts = s + rng.uniform(-spread, spread, (60, 2))
            fast = gd.distance(pts)
            with monkeypatch.context() as m:
                m.setattr(type(gd), "_not_blocked_near", lambda self, x, finite, sq=None: finite)
                slow = gd.distance(pts)
            assert np.array_equal(fast, slow)
        pruned += sum(int(h.sum()) for h in gd._hidden.values())
    assert pruned > 0  # it dropped some


def test_the_rejection_raster_is_sound():
    """Every cell the raster calls solid lies wholly outside the free region, and every
    cell it calls clear (with its 8 neighbours) wholly inside it; open space far from any
    wall is found clear, and the inside of a wall solid."""
    from safezone.geometry.visibility import _build_raster, _free_region

    rng = np.random.default_rng(4)
    walls = shapely.union_all(
        [
            shapely.box(x, y, x + w, y + 0.3)
            for x, y, w in rng.uniform([0, 0, 0.5], [18, 18, 4], (12, 3))
        ]
        + [shapely.Point(*c).buffer(0.5, quad_segs=4) for c in rng.uniform(0, 20, (6, 2))]
    )
    bounds = (0.0, 0.0, 20.0, 20.0)
    free = _free_region(walls, bounds)
    r = _build_raster(free, bounds)
    ny, nx = r.solid.shape
    iy, ix = np.mgrid[0:ny, 0:nx]
    boxes = shapely.box(
        r.origin[0] + ix * r.cell,
        r.origin[1] + iy * r.cell,
        r.origin[0] + (ix + 1) * r.cell,
        r.origin[1] + (iy + 1) * r.cell,
    )
    solid = rng.choice(np.flatnonzero(r.solid.ravel()), 3000, replace=False)
    assert not shapely.intersects(free, boxes.ravel()[solid]).any()
    clear = rng.choice(np.flatnonzero(r.clear.ravel()), 3000, replace=False)
    grown = shapely.buffer(boxes.ravel()[clear], r.cell, cap_style="square", join_style="mitre")
    assert shapely.covers(free, shapely.intersection(grown, shapely.box(*bounds))).all()
    # Not merely sound: most of the open space is clear, and a wall's inside is solid.
    assert r.clear.mean() > 0.5 and r.solid.sum() > 0


def test_the_clearance_grid_accepts_only_segments_in_the_free_region():
    """A map small enough to go without a raster answers many short segments from its
    clearance grid: every one it accepts lies in the free region (GEOS ``covers``), the
    answers of ``visible`` are GEOS's, and the grid does accept most of the open ones."""
    walls = shapely.union_all(
        [shapely.box(3, 0, 3.3, 4), shapely.Point(6, 6).buffer(1.0), shapely.box(7, 1, 9, 1.4)]
    )
    g = VisibilityGraph.from_obstacles(walls, (0.0, 0.0, 10.0, 8.0))
    assert g.raster is None
    rng = np.random.default_rng(0)
    a = rng.uniform([-0.5, -0.5], [10.5, 8.5], (4000, 2))
    b = a + rng.uniform(-0.6, 0.6, (4000, 2))
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    want = shapely.covers(g.free, lines)
    assert np.array_equal(g.visible(a, b), want)
    assert g._clearance is not None
    sure = g._clearance.surely_free(a, b)
    assert not (sure & ~want).any()
    assert sure.sum() > 0.5 * want.sum()


def test_the_last_path_knows_its_length_from_its_start_only():
    """``last_path_length``: the geodesic distance of the last path's start (what a
    planner's search bound takes from the robot's path of the step), None elsewhere."""
    walls = shapely.union_all([shapely.box(4, -1, 6, 1), shapely.box(7, 1.5, 8, 4)])
    gd = VisibilityGraph.from_obstacles(walls, (0, -5, 10, 5)).to_goal([10, 0])
    rng = np.random.default_rng(1)
    for x in rng.uniform([0, -5], [10, 5], (40, 2)):
        if not gd.graph.contains(x)[0]:
            continue
        assert gd.last_path_length(x) is None or gd._last_path[0] != x.tobytes()
        gd.path(x)
        assert gd.last_path_length(x) == pytest.approx(gd.distance(x)[0], abs=1e-12)
        assert gd.last_path_length(x + 1e-9) is None
    gd.path([5.0, 0.0])  # inside a wall: no path, an infinite length
    assert gd.last_path_length([5.0, 0.0]) == np.inf


def test_a_region_with_no_free_space_sees_nothing():
    """A map whose walls cover it all: every segment is blocked (the clearance grid of an
    empty region has no room anywhere)."""
    g = VisibilityGraph.region(shapely.box(-1, -1, 11, 11), (0.0, 0.0, 10.0, 10.0))
    a = np.array([[1.0, 1.0], [5.0, 5.0], [2.0, 8.0]])
    assert not g.visible(a, a + 0.1).any()
