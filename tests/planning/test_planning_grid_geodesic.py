"""Grid distance fields on built maps: close to the exact geodesic, exact wall tests."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.geometry.shapes import disc_vertices
from safezone.mapping.occupancy import GridSnapshot, OccupancyGrid
from safezone.planning import grid_geodesic
from safezone.planning.geodesic import geodesic_map
from safezone.planning.grid_geodesic import _OFFSETS, GridGeodesicMap, _MoveLayout
from safezone.scenario import load_scenario
from safezone.types import StaticMap


def _truth(sc, cell=0.25):  # type: ignore[no-untyped-def]
    g = OccupancyGrid(sc.world.bounds, cell)
    xs = g.origin[0] + (np.arange(g.nx) + 0.5) * cell
    ys = g.origin[1] + (np.arange(g.ny) + 0.5) * cell
    gx, gy = np.meshgrid(xs, ys)
    occ = shapely.intersects_xy(sc.world.static, gx.ravel(), gy.ravel()).reshape(gx.shape)
    return GridSnapshot(g.origin, cell, occ, np.ones_like(occ))


def test_field_is_close_to_the_exact_geodesic_and_paths_are_free() -> None:
    sc = load_scenario("movingai/arena")
    snap = _truth(sc)
    grid_map = geodesic_map(StaticMap(snap.polygons(), sc.world.bounds, grid=snap), sc.robot.shape)
    assert isinstance(grid_map, GridGeodesicMap)
    exact = geodesic_map(StaticMap(sc.world.static, sc.world.bounds), sc.robot.shape)
    rng = np.random.default_rng(0)
    pts = rng.uniform(sc.world.bounds[:2], sc.world.bounds[2:], (200, 2))
    pts = pts[grid_map.graph.contains(pts)]
    d_grid = grid_map.to_goal(sc.goal).distance(pts)
    d_exact = exact.to_goal(sc.goal).distance(pts)
    ok = np.isfinite(d_exact)
    ratio = d_grid[ok] / d_exact[ok]
    # 16-neighbour metric (≤ 2.7 % long) on a c-space grown by the circumscribed disc.
    assert np.median(ratio) < 1.03 and ratio.min() > 0.99 and ratio.max() < 1.08
    for p in pts[:20]:
        path = grid_map.path(p, sc.goal)
        assert path is not None
        assert grid_map.graph.visible(path[:-1], path[1:]).all()  # exact test, every leg
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        assert length <= 1.05 * exact.length(p, sc.goal) + 1e-6  # pulled tight


def test_unknown_space_counts_as_free() -> None:
    sc = load_scenario("movingai/arena")
    snap = _truth(sc)
    empty = GridSnapshot(snap.origin, snap.cell, np.zeros_like(snap.occupied), snap.observed)
    geo = geodesic_map(StaticMap(shapely.Polygon(), sc.world.bounds, grid=empty), sc.robot.shape)
    d = geo.to_goal(sc.goal).distance(sc.start)[0]
    straight = np.linalg.norm(sc.goal - sc.start)
    assert straight - 1e-6 <= d <= 1.027 * straight  # the 16-neighbour metric's bound


def _reference_distances(m: GridGeodesicMap, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distance field the obvious way: every move as one undirected COO edge."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    lengths = m._move_lengths()
    ny, nx = m.free_cells.shape
    n = ny * nx
    steps = np.array([dr * nx + dc for dr, dc in _OFFSETS])
    i, k = np.nonzero(np.isfinite(lengths))
    near = m._around(goal, 2)
    if len(near) and m.graph.contains(goal)[0]:
        near = near[m.graph.visible(goal, m._centre(near))]
    gw = np.maximum(np.linalg.norm(m._centre(near) - goal, axis=1), 1e-12)
    mat = coo_matrix(
        (
            np.concatenate([lengths[i, k], gw]),
            (np.concatenate([i, np.full(len(near), n)]), np.concatenate([i + steps[k], near])),
        ),
        shape=(n + 1, n + 1),
    ).tocsr()
    dist, pred = dijkstra(mat, directed=False, indices=n, return_predecessors=True)
    return dist[:n].reshape(ny, nx), pred[:n]


def _realised(m: GridGeodesicMap, f) -> None:  # type: ignore[no-untyped-def]
    """Every reachable cell's distance is its predecessor's plus the move between them
    (to rounding), and every predecessor chain ends at the goal."""
    d = f.cell_dist.reshape(-1)
    n = len(d)
    reach = np.flatnonzero(np.isfinite(d))
    assert np.all(f.pred[np.flatnonzero(~np.isfinite(d))] == -9999)
    p = f.pred[reach]
    to_goal = p == n
    near = dict(zip(f.near.tolist(), f.gw.tolist(), strict=True))
    assert np.allclose(d[reach[to_goal]], [near[int(c)] for c in reach[to_goal]], rtol=1e-12)
    a, b = reach[~to_goal], p[~to_goal]
    step = np.linalg.norm(m._centre(a) - m._centre(b), axis=1)
    assert np.allclose(d[a], d[b] + step, rtol=1e-12, atol=1e-12)
    steps = {dr * m.free_cells.shape[1] + dc for dr, dc in _OFFSETS}
    assert {int(x) for x in np.abs(b - a)} <= steps  # along a move of the grid


def test_a_map_built_from_the_previous_one_is_the_map_built_afresh(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Free cells and moves are those of a fresh build; the distance fields, repaired from
    the previous map's, are the fresh ones to rounding, with a predecessor tree that
    realises them (ties may pick another of several equal paths). On this small grid a
    change affects a larger share of it than the planner would repair (it would run the
    whole Dijkstra): the share is raised so that the repair itself is tested."""
    import safezone.planning.grid_geodesic as gg

    monkeypatch.setattr(gg, "_REPAIR_SHARE", 0.5)
    sc = load_scenario("movingai/arena")
    truth = _truth(sc)
    rng = np.random.default_rng(3)
    occupied = truth.occupied.copy()
    occupied[:, occupied.shape[1] // 2 :] = False  # half the map not yet seen
    radius = 0.31
    prev = None
    repaired = 0
    for step in range(12):
        snap = GridSnapshot(truth.origin, truth.cell, occupied.copy(), truth.observed)
        built = GridGeodesicMap.build(snap, sc.world.bounds, radius, prev)
        fresh = GridGeodesicMap.build(snap, sc.world.bounds, radius)
        assert (built._previous is not None) == (step > 0)
        assert np.array_equal(built.free_cells, fresh.free_cells)
        ra, rb = built.graph.raster, fresh.graph.raster  # the rejection raster: the same
        assert ra is not None and rb is not None
        for part in ("solid", "clear", "free"):
            assert np.array_equal(getattr(ra, part), getattr(rb, part)), part
        assert np.array_equal(built._lengths(), fresh._lengths(), equal_nan=True)
        a, b = built.to_goal(sc.goal), fresh.to_goal(sc.goal)
        # The matrix, written only where moves changed, is the one written whole.
        whole = _MoveLayout(built.free_cells.size, built.free_cells.shape[1])
        whole.matrix(built._lengths(), object(), np.zeros(0, np.int64), np.zeros(0))
        assert built._layout is not None
        assert np.array_equal(built._layout.weights, whole.weights)
        repaired += a.repaired
        assert not b.repaired
        assert np.allclose(a.cell_dist, b.cell_dist, rtol=1e-12, atol=1e-12, equal_nan=True)
        assert np.array_equal(np.isfinite(a.cell_dist), np.isfinite(b.cell_dist))
        _realised(built, a)
        ref_dist, ref_pred = _reference_distances(fresh, sc.goal)
        assert np.array_equal(b.cell_dist, ref_dist) and np.array_equal(b.pred, ref_pred)
        # The robot sees more: a block of the unseen half, a few stray cells, one cell less.
        r0, c0 = rng.integers(0, occupied.shape[0] - 8), occupied.shape[1] // 2 + 2 * step
        occupied[r0 : r0 + 8, c0 : c0 + 4] |= truth.occupied[r0 : r0 + 8, c0 : c0 + 4]
        occupied[tuple(rng.integers(0, occupied.shape, (5, 2)).T)] = True
        if step % 3 == 2:  # now and then a cell seen free again (a new move: no repair)
            occupied[tuple(np.argwhere(occupied)[rng.integers(0, occupied.sum())])] = False
        prev = built
    assert repaired >= 5  # most fields were repaired, not recomputed


def test_repairs_with_walls_added_and_removed_at_once(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Walls appear and disappear in the same map change (a cell seen free again inside a
    region whose paths a new wall cut): the repaired field is a fresh one's to rounding,
    or the whole Dijkstra ran; never a field that misses a shorter path."""
    import safezone.planning.grid_geodesic as gg

    monkeypatch.setattr(gg, "_REPAIR_SHARE", 0.9)
    sc = load_scenario("movingai/arena")
    truth = _truth(sc)
    rng = np.random.default_rng(11)
    occupied = truth.occupied.copy()
    radius = 0.31
    prev = None
    repaired = 0
    ny, nx = occupied.shape
    for _ in range(25):
        snap = GridSnapshot(truth.origin, truth.cell, occupied.copy(), truth.observed)
        built = GridGeodesicMap.build(snap, sc.world.bounds, radius, prev)
        fresh = GridGeodesicMap.build(snap, sc.world.bounds, radius)
        a, b = built.to_goal(sc.goal), fresh.to_goal(sc.goal)
        repaired += a.repaired
        assert np.allclose(a.cell_dist, b.cell_dist, rtol=1e-12, atol=1e-12, equal_nan=True)
        _realised(built, a)
        # A wall block appears somewhere, and another somewhere else is cleared.
        r, c = rng.integers(4, ny - 8), rng.integers(4, nx - 8)
        occupied[r : r + 4, c : c + 4] = True
        r, c = rng.integers(4, ny - 8), rng.integers(4, nx - 8)
        occupied[r : r + 4, c : c + 4] = False
        prev = built
    assert repaired >= 3


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), share=st.sampled_from([0.05, 0.1, 0.3]))
def test_walls_in_many_parts_grow_into_the_same_polygon(seed: int, share: float) -> None:
    rng = np.random.default_rng(seed)
    occupied = rng.random((24, 30)) < share
    snap = GridSnapshot((0.0, 0.0), 0.5, occupied, np.ones_like(occupied))
    bounds = (0.0, 0.0, 15.0, 12.0)
    together = grid_geodesic.grown_walls(snap, bounds, 0.3)
    old = grid_geodesic._BUFFER_PARTS_TOGETHER
    try:
        grid_geodesic._BUFFER_PARTS_TOGETHER = 0  # every part grown alone, then united
        apart = grid_geodesic.grown_walls(snap, bounds, 0.3)
    finally:
        grid_geodesic._BUFFER_PARTS_TOGETHER = old
    assert shapely.equals_exact(shapely.normalize(together), shapely.normalize(apart), 0.0)


def test_the_distance_falls_along_the_way_through_clutter() -> None:
    """A window of a 512 × 512 map with 10 % of its cells blocked at random, where the way
    on passes a gap that holds no free cell centre: the distance must fall along the
    shortest path (it rose by 0.4 m toward the gap when only the free corners of a point's
    cell were asked, and the robot stood there for good)."""
    blocked = np.random.default_rng(0).random((512, 512)) < 0.10
    r0, c0 = 250, 424
    win = blocked[::-1][r0 : r0 + 40, c0 : c0 + 24].copy()
    origin = (c0 * 0.5, r0 * 0.5)
    snap = GridSnapshot(origin, 0.5, win, np.ones_like(win))
    bounds = (origin[0], origin[1], origin[0] + 12.0, origin[1] + 20.0)
    geo = GridGeodesicMap.build(snap, bounds, 0.31)
    field = geo.to_goal(np.array([origin[0] + 6.25, origin[1] + 19.25]))
    path = field.path(np.array([218.2333, 131.2654]))
    assert path is not None
    t = np.linspace(0.0, 1.0, 9)[:-1, None]
    along = np.concatenate([a + t * (b - a) for a, b in itertools.pairwise(path)])
    assert np.all(np.diff(field.distance(along)) <= 1e-9)


def test_the_start_of_a_path_is_the_whole_paths_beginning() -> None:
    """``start_only`` stops pulling the path tight at its first vertex more than 1 mm from
    the start (what a planner steering for the next vertex needs): the same vertices up
    to there, then the goal; the next vertex the zone planners take from it is the same."""
    blocked = np.random.default_rng(3).random((60, 60)) < 0.10
    snap = GridSnapshot((0.0, 0.0), 0.5, blocked, np.ones_like(blocked))
    bounds = (0.0, 0.0, 30.0, 30.0)
    geo = GridGeodesicMap.build(snap, bounds, 0.31)
    goal = np.array([27.25, 28.75])
    field = geo.to_goal(goal)
    rng = np.random.default_rng(1)
    pts = rng.uniform(1.0, 29.0, (120, 2))
    shortened = 0
    for p in pts[geo.graph.contains(pts)]:
        whole, start = field.path(p), field.path(p, start_only=True)
        if whole is None:
            assert start is None
            continue
        assert start is not None
        k = len(start) - 1  # the vertices before the goal
        assert np.array_equal(start[:k], whole[:k]) and np.array_equal(start[-1], goal)
        far = np.linalg.norm(whole[1:-1] - p, axis=1) > 1e-3
        far_start = np.linalg.norm(start[1:-1] - p, axis=1) > 1e-3
        assert far.any() == far_start.any()
        if far.any():
            assert np.array_equal(whole[1:-1][far][0], start[1:-1][far_start][0])
        shortened += len(start) < len(whole)
        two = field.path(p, start_only=2)  # (up to the second such vertex)
        assert two is not None
        k = len(two) - 1
        assert np.array_equal(two[:k], whole[:k]) and np.array_equal(two[-1], goal)
        assert len(two) >= min(len(start) + 1, len(whole))
    assert shortened > 10  # most paths here have more than one bend


def _open_grid() -> tuple[StaticMap, np.ndarray, np.ndarray]:
    """A 12 m square of 1 m cells, free to its edge but for a block in the middle: its map,
    a disc robot of radius 0.3 m and a goal."""
    occ = np.zeros((12, 12), dtype=bool)
    occ[5:7, 4:8] = True
    snap = GridSnapshot((0.0, 0.0), 1.0, occ, np.ones_like(occ))
    static = StaticMap(snap.polygons(), (0.0, 0.0, 12.0, 12.0), grid=snap)
    return static, disc_vertices(0.3, 16), np.array([6.0, 10.5])


@pytest.mark.parametrize("where", ["arena", "open grid"])
def test_points_inside_the_grown_walls_leave_by_the_free_cells_next_to_them(where: str) -> None:
    if where == "arena":
        sc = load_scenario("movingai/arena")
        snap = _truth(sc)
        static = StaticMap(snap.polygons(), sc.world.bounds, grid=snap)
        shape, goal = sc.robot.shape, sc.goal
    else:  # (1 m cells free at the edge: cells off the map must not stand in for them)
        static, shape, goal = _open_grid()
    grid_map = geodesic_map(static, shape)
    assert isinstance(grid_map, GridGeodesicMap)
    field = grid_map.to_goal(goal)
    rng = np.random.default_rng(1)
    # (and off the map by up to 3 m: no free cell within one cell of those far out)
    lo, hi = np.array(static.bounds[:2]) - 3.0, np.array(static.bounds[2:]) + 3.0
    pts = rng.uniform(lo, hi, (3000, 2))
    walled = pts[~grid_map.graph.contains(pts)]
    assert len(walled) > 100
    got = field.distance(walled)
    ny, nx = grid_map.free_cells.shape
    cell, (ox, oy) = grid_map.cell, grid_map.origin
    want = np.full(len(walled), np.inf)
    for k, (x, y) in enumerate(walled):  # the reference: each of the 3 × 3 cells in turn
        r0, c0 = int(np.floor((y - oy) / cell)), int(np.floor((x - ox) / cell))
        for r, c in itertools.product(range(r0 - 1, r0 + 2), range(c0 - 1, c0 + 2)):
            if 0 <= r < ny and 0 <= c < nx and grid_map.free_cells[r, c]:
                centre = np.array([ox + (c + 0.5) * cell, oy + (r + 0.5) * cell])
                d = field.cell_dist[r, c] + float(np.linalg.norm(centre - (x, y)))
                want[k] = min(want[k], d)
    assert np.isfinite(want).any() and np.isinf(want).any()
    np.testing.assert_allclose(got, want, rtol=1e-12)


def _zigzag() -> tuple[StaticMap, np.ndarray]:
    """A 20 m × 12 m grid of 0.5 m cells crossed by five walls, each with a gap at the
    other end from the last: a way with a bend at every wall's end; and a disc robot of
    radius 0.3 m."""
    occ = np.zeros((24, 40), dtype=bool)
    for j, c in enumerate(range(6, 40, 8)):
        occ[:, c] = True
        occ[(slice(19, 24) if j % 2 == 0 else slice(0, 5)), c] = False
    snap = GridSnapshot((0.0, 0.0), 0.5, occ, np.ones_like(occ))
    return StaticMap(snap.polygons(), (0.0, 0.0, 20.0, 12.0), grid=snap), disc_vertices(0.3, 16)


def _zigzag_fields():  # type: ignore[no-untyped-def]
    """The zigzag's grid map, its field to the goal at the far end, and the exact one."""
    static, shape = _zigzag()
    geo = geodesic_map(static, shape)
    assert isinstance(geo, GridGeodesicMap)
    exact = geodesic_map(StaticMap(static.obstacles, static.bounds), shape)
    goal = np.array([18.6, 10.9])
    return geo, geo.to_goal(goal), exact.to_goal(goal)


def test_the_first_bend_is_a_corner_of_the_exact_geodesic() -> None:
    """The grid's way pulled tight bends at cell centres, up to a cell off the walls' ends
    (going through one of them costs up to 0.44 m here); the bend found from it lies on a
    shortest way: going through it costs nothing against the exact geodesic (up to the
    grid's walls, grown by a 32-gon, and the exact ones by the robot's 16-gon)."""
    geo, field, exact_field = _zigzag_fields()
    pts = np.random.default_rng(0).uniform((0.0, 0.0), (20.0, 12.0), (300, 2))
    pts = pts[geo.graph.contains(pts)][:60]
    through_centre, through_bend = [], []
    for p in pts:
        way = field.path(p, start_only=True)
        assert way is not None
        bend = grid_geodesic.first_bend(field, p, way[1])
        two = field.path(p, start_only=2)  # (its second vertex given: the same bend)
        assert two is not None and np.array_equal(two[:2], way[:2])
        if len(two) > 2:
            assert np.array_equal(grid_geodesic.first_bend(field, p, two[1], two[2]), bend)
        assert geo.graph.visible(p, bend)[0]
        here = exact_field.distance(p[None])[0]
        for c, out in ((way[1], through_centre), (bend, through_bend)):
            out.append(np.linalg.norm(p - c) + exact_field.distance(c[None])[0] - here)
    assert max(through_bend) < 0.005
    assert max(through_centre) > 0.1  # (what the bend mends)


def test_distances_through_the_bend_where_it_is_seen_and_the_fields_elsewhere() -> None:
    static, shape = _zigzag()
    geo = geodesic_map(static, shape)
    assert isinstance(geo, GridGeodesicMap)
    goal = np.array([18.6, 10.9])
    field = geo.to_goal(goal)
    start = np.array([5.2, 2.0])
    way = field.path(start, start_only=True)
    via = grid_geodesic.ViaCorner.of(field, way)
    assert isinstance(via, grid_geodesic.ViaCorner)
    assert np.linalg.norm(via.corner - start) > 1.0  # (a wall's end up ahead)
    pts = start + np.random.default_rng(2).uniform(-2.0, 2.0, (400, 2))
    got, own = via.distance(pts), field.distance(pts)
    seen = geo.graph.visible(pts, via.corner) & np.isfinite(own)
    assert 50 < seen.sum() < len(pts)
    want = np.linalg.norm(pts[seen] - via.corner, axis=1) + via.corner_dist
    np.testing.assert_allclose(got[seen], want, rtol=1e-12)
    np.testing.assert_array_equal(got[~seen], own[~seen])
    # Never below the straight distance: a lazy search may still be ordered by it.
    ok = np.isfinite(got)
    assert np.all(got[ok] >= np.linalg.norm(pts[ok] - goal, axis=1) - 1e-9)
    # No way: the field itself; the goal in sight: straight there.
    assert grid_geodesic.ViaCorner.of(field, None) is field
    near = np.array([18.0, 10.0])
    straight = grid_geodesic.ViaCorner.of(field, field.path(near, start_only=True))
    assert isinstance(straight, grid_geodesic.ViaCorner) and straight.corner_dist == 0.0
    np.testing.assert_allclose(straight.distance(near[None]), np.linalg.norm(near - goal))


def test_past_a_near_corner_points_are_ranked_by_the_bends_beyond_it() -> None:
    """From beside a wall's end, the point the robot ranks first among those it can reach
    in a step (three rings, as the planner's shorter steps) is nearly the best by the
    exact geodesic. Ranked through the near corner alone, a point past it that still sees
    it counts as going back to it, and the robot is drawn onto the corner (from (2.76,
    9.72) it took a step of 0.12 m and lost 0.13 m: the crawl round a grown wall end)."""
    geo, field, exact_field = _zigzag_fields()
    ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    ring = np.vstack([r * np.column_stack([np.cos(ang), np.sin(ang)]) for r in (0.06, 0.12, 0.25)])
    rng = np.random.default_rng(0)
    losses, followed = [], 0
    for end in ((3.25, 9.5), (7.25, 2.5), (11.25, 9.5), (15.25, 2.5)):  # the walls' ends
        for start in np.array(end) + rng.uniform(-0.9, 0.9, (60, 2)):
            if not geo.graph.contains(start[None])[0]:
                continue
            via = grid_geodesic.ViaCorner.of(field, field.path(start, start_only=True))
            assert isinstance(via, grid_geodesic.ViaCorner)
            followed += len(via.beyond) > 0
            pts = start + ring
            got, best = via.distance(pts), exact_field.distance(pts)
            ok = np.isfinite(got) & np.isfinite(best)
            pick = np.flatnonzero(ok)[np.argmin(got[ok])]
            losses.append(best[pick] - best[ok].min())
            # the field's value, or through the corner where it is seen; then the
            # shortest of that and the ways through the bends beyond that the point sees
            want = field.distance(pts)
            fin = np.isfinite(want)
            for k, (c, dc) in enumerate(
                zip([via.corner, *via.beyond], [via.corner_dist, *via.beyond_dist], strict=True)
            ):
                through = np.linalg.norm(pts - c, axis=1) + dc
                sees = fin & geo.graph.visible(pts, c)
                want[sees] = through[sees] if k == 0 else np.minimum(want, through)[sees]
            np.testing.assert_allclose(got, want, rtol=1e-12)
    assert len(losses) > 100 and followed > 20
    assert max(losses) < 0.05
