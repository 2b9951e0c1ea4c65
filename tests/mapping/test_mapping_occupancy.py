"""The occupancy grid: walls seen from several poses appear, walkers do not, unknown ≠ free."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.mapping.occupancy import (
    GridSnapshot,
    OccupancyGrid,
    cell_runs,
    cells_to_geometry,
    stacked_runs,
)
from safezone.sensing.lidar import Lidar, cast_rays, geometry_edges
from safezone.tracking.estimator import EstimatorParams, LidarEstimator

BOUNDS = (0.0, 0.0, 12.0, 8.0)
WALL = shapely.box(2.0, 6.0, 10.0, 6.2)  # a wall along y = 6
LIDAR = Lidar(beams=720, max_range=10.0)


def _scene(person: np.ndarray | None) -> np.ndarray:
    polys = [WALL] + ([shapely.Point(person).buffer(0.25, 8)] if person is not None else [])
    return geometry_edges(polys)


def _run(steps: int = 40) -> tuple[LidarEstimator, list[np.ndarray]]:
    est = LidarEstimator(BOUNDS, EstimatorParams(cell=0.1))
    walker = []
    for k in range(steps):
        robot = np.array([2.0 + 0.2 * k, 1.0])  # several poses along the room
        person = np.array([1.0 + 0.25 * k, 4.0])  # walks across, between robot and wall
        walker.append(person)
        ranges = LIDAR.scan(robot, _scene(person))
        est.update(0.25 * k, robot, LIDAR.angles(), ranges, LIDAR.max_range)
    return est, walker


def test_wall_seen_from_several_poses_is_in_the_grid() -> None:
    est, _ = _run()
    occ = cells_to_geometry(est.grid.occupied(), est.grid.origin, est.grid.cell)
    # The wall's face towards the robot is covered along its length (its first row of cells).
    face = shapely.LineString([(2.3, 6.05), (9.7, 6.05)]).buffer(0.01)
    assert shapely.intersection(face, occ).area / face.area > 0.95
    # And published as the planner's static map.
    assert est.static_map.version > 0
    assert est.static_map.obstacles.intersects(shapely.Point(6.0, 6.05))


def test_person_walking_through_is_not_burned_in() -> None:
    est, walker = _run()
    occ = cells_to_geometry(est.grid.occupied(), est.grid.origin, est.grid.cell)
    corridor = shapely.LineString(walker).buffer(0.35)
    assert shapely.intersection(corridor, occ).area < 0.02  # at most two cells, m²
    # ... though it was seen: it is a track with its velocity.
    objs = est.objects(0.25 * (len(walker) - 1))
    near = [o for o in objs if np.linalg.norm(o.position - walker[-1]) < 0.4]
    assert near and abs(float(near[0].velocity[0]) - 1.0) < 0.05


def test_unknown_is_not_free() -> None:
    grid = OccupancyGrid(BOUNDS, 0.1)
    robot = np.array([6.0, 1.0])
    for _ in range(2):  # one scan makes a cell less likely occupied; two make it free
        grid.update(robot, LIDAR.angles(), LIDAR.scan(robot, _scene(None)), LIDAR.max_range)
    # Behind the wall nothing was seen: unknown, neither free nor occupied.
    behind = np.array([[6.0, 7.5]])
    assert not grid.free_at(behind)[0] and not grid.occupied_at(behind)[0]
    r, c, _ = grid.index(behind)
    assert not grid.observed[r[0], c[0]]
    # In front of it: free and observed.
    front = np.array([[6.0, 3.0]])
    assert grid.free_at(front)[0]


def test_bad_grid_parameters_name_the_field() -> None:
    with pytest.raises(ValueError, match="cell"):
        OccupancyGrid(BOUNDS, 0.0)
    with pytest.raises(ValueError, match="bounds"):
        OccupancyGrid((0, 0, 0, 1), 0.1)


def test_returns_next_to_a_corner_land_in_the_walls_cell() -> None:
    """A wall on cell boundaries: a slanting beam that hits its face a few millimetres from
    the corner is written into the wall's cell, not into the free cell past the corner."""
    grid = OccupancyGrid(BOUNDS, cell=0.25)
    wall = shapely.box(5.0, 3.0, 5.25, 5.0)  # one column of cells, bottom end at y = 3
    sensor = np.array([3.0, 6.0])
    hit = np.array([5.0, 3.004])  # on its left face, 4 mm above the corner
    ang = np.arctan2(*(hit - sensor)[::-1])
    rng = float(np.linalg.norm(hit - sensor))
    cast = cast_rays(sensor, np.array([ang]), 10.0, geometry_edges([wall]))
    assert cast[0] == pytest.approx(rng)
    for _ in range(5):
        grid.update(sensor, np.array([ang]), np.array([rng]), 10.0)
    r, c, _ = grid.index(np.array([[5.1, 3.1], [5.1, 2.9]]))
    assert grid.occupied()[r[0], c[0]]
    assert not grid.occupied()[r[1], c[1]]


_masks = st.integers(1, 14).flatmap(
    lambda ny: st.integers(1, 14).flatmap(
        lambda nx: st.lists(st.booleans(), min_size=ny * nx, max_size=ny * nx).map(
            lambda v: np.array(v, dtype=bool).reshape(ny, nx)
        )
    )
)


def _boxes_union(mask: np.ndarray, origin: tuple[float, float], cell: float) -> shapely.Geometry:
    """The reference: every cell's box, overlaid by GEOS's ordinary union."""
    iy, ix = np.nonzero(mask)
    x0, y0 = origin
    return shapely.union_all(
        shapely.box(x0 + ix * cell, y0 + iy * cell, x0 + (ix + 1) * cell, y0 + (iy + 1) * cell)
    )


@settings(max_examples=150, deadline=None)
@given(mask=_masks, cell=st.sampled_from([0.25, 0.5, 0.3, 1.0]))
def test_cells_to_geometry_is_the_union_of_the_cells(mask: np.ndarray, cell: float) -> None:
    origin = (-3.7, 1.1)
    got = cells_to_geometry(mask, origin, cell)
    want = _boxes_union(mask, origin, cell)
    assert got.is_valid
    assert got.is_empty == want.is_empty
    assert got.is_empty or (shapely.equals(got, want) and got.area == pytest.approx(want.area))
    # (Douglas–Peucker at tolerance 0 drops vertices, never adds or moves one; it does not
    # drop every collinear vertex: one that was the farthest from a chord stays)
    iy, ix = np.nonzero(mask)
    x0, y0 = origin
    corners = {(x0 + i * cell, y0 + j * cell) for i, j in zip(ix, iy, strict=True)}
    corners |= {(x0 + (i + 1) * cell, y0 + (j + 1) * cell) for i, j in zip(ix, iy, strict=True)}
    corners |= {(x0 + (i + 1) * cell, y0 + j * cell) for i, j in zip(ix, iy, strict=True)}
    corners |= {(x0 + i * cell, y0 + (j + 1) * cell) for i, j in zip(ix, iy, strict=True)}
    assert {tuple(c) for c in shapely.get_coordinates(got)} <= corners


@settings(max_examples=150, deadline=None)
@given(mask=_masks)
def test_stacked_runs_cover_the_same_cells_in_fewer_boxes(mask: np.ndarray) -> None:
    runs = cell_runs(mask, (0.0, 0.0), 1.0)
    boxes = stacked_runs(runs)
    assert len(boxes) <= len(runs)
    back = np.zeros_like(mask)
    for x0, y0, x1, y1 in boxes.astype(int):
        assert not back[y0:y1, x0:x1].any()  # the boxes do not overlap
        back[y0:y1, x0:x1] = True
    assert np.array_equal(back, mask)


def test_a_wall_across_the_rows_is_one_box() -> None:
    mask = np.zeros((6, 5), dtype=bool)
    mask[:, 2] = True
    assert len(cell_runs(mask, (0.0, 0.0), 0.5)) == 6
    assert stacked_runs(cell_runs(mask, (0.0, 0.0), 0.5)).tolist() == [[1.0, 0.0, 1.5, 3.0]]


@settings(max_examples=100, deadline=None)
@given(
    mask=_masks,
    box=st.tuples(*[st.floats(-2.0, 12.0, allow_nan=False)] * 4).map(
        lambda b: (min(b[0], b[2]), min(b[1], b[3]), max(b[0], b[2]) + 0.01, max(b[1], b[3]) + 0.01)
    ),
)
def test_unobserved_is_the_unseen_cells_meeting_the_box(mask: np.ndarray, box) -> None:  # type: ignore[no-untyped-def]
    """``GridSnapshot.unobserved``: the union of the boxes of the cells never observed
    whose box meets the given one (and no cell outside the grid)."""
    origin, cell = (-0.7, 0.4), 0.5
    snap = GridSnapshot(origin, cell, np.zeros_like(mask), ~mask)
    got = snap.unobserved(box)
    iy, ix = np.nonzero(mask)
    x0, y0 = origin
    boxes = shapely.box(x0 + ix * cell, y0 + iy * cell, x0 + (ix + 1) * cell, y0 + (iy + 1) * cell)
    given = shapely.box(*box)
    want = shapely.union_all(boxes[shapely.area(shapely.intersection(boxes, given)) > 1e-9])
    # (a cell whose box only touches the given one's edge, to rounding, may be in or out)
    near = shapely.union_all(boxes[shapely.distance(boxes, given) < 1e-9])
    assert shapely.difference(want, got).area < 1e-9
    assert shapely.difference(got, near).area < 1e-9
