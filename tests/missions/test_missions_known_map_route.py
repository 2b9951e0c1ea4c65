"""The known-map coverage route: the reference beside an explorer's times."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from safezone.mapping.occupancy import OccupancyGrid
from safezone.missions.coverage import covered_fraction, reachable_area, true_reach, true_snapshot
from safezone.missions.known_map_route import known_map_route
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.scenario.loader import load_scenario_text
from safezone.sensing.lidar import geometry_edges
from safezone.sensing.lidar_perception import LidarPerception

# Two lanes 3 m wide and 20 m long, joined at the left end only: the start (left, lower
# lane) sees neither lane's far end (the lidar reaches 10 m), so the route must drive down
# both lanes far enough to see their ends.
TWO_LANES = """
name: two-lanes
dt: 0.25
time_limit: 120
bounds: [0, 0, 24, 6]
robot: {shape: {type: disc, radius: 0.25}, start: [1.5, 1.5], goal: [1.5, 4.5], v_max: 1.0}
objects:
  - name: divider
    shape: {type: polygon, vertices: [[4, 2.9], [24, 2.9], [24, 3.1], [4, 3.1]]}
"""

ONE_ROOM = """
name: one-room
dt: 0.25
time_limit: 60
bounds: [0, 0, 6, 4]
robot: {shape: {type: disc, radius: 0.25}, start: [3, 2], goal: [5, 3], v_max: 1.0}
objects: []
"""


def _seen_along(sc, path: np.ndarray, step: float = 0.25) -> np.ndarray:
    """The cells a robot's lidar observes from scans every ``step`` m along ``path``,
    written into its own kind of grid (computed here independently of the module)."""
    sensor = LidarPerception(sc.world)
    g = sensor.estimator.grid
    grid = OccupancyGrid(g.bounds, g.cell)
    edges = geometry_edges(sc.world.walls)
    ang = sensor.lidar.angles(0.0)
    pts = [path[-1]]
    for a, b in itertools.pairwise(path):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pts += [a + (b - a) * s for s in np.arange(n) / n]
    for p in pts:
        grid.update(p, ang, sensor.lidar.scan(p, edges), sensor.lidar.max_range)
    return grid.observed


def test_the_route_sees_both_lanes_to_their_ends_and_no_stop_can_go() -> None:
    sc = load_scenario_text(TWO_LANES, "two-lanes")
    r = known_map_route(sc, spacing=2.0, scan_step=0.5)
    assert r.coverage == 1.0
    snap = LidarPerception(sc.world).estimator.grid.snapshot()
    area = reachable_area(sc, snap)
    assert covered_fraction(area, _seen_along(sc, r.path, 0.5)) == 1.0
    # It leaves from the start, drives between its stops and its length is the path's.
    assert np.allclose(r.path[0], [1.5, 1.5]) and np.allclose(r.viewpoints[0], [1.5, 1.5])
    assert r.length_m == pytest.approx(np.linalg.norm(np.diff(r.path, axis=0), axis=1).sum())
    # Each lane's far end (x = 24) is seen only from x ≥ 14 in that lane; the return
    # between the lanes passes x = 4: at least (14 − 1.5) + (14 − 4) + (14 − 4) m.
    lower = r.path[r.path[:, 1] < 2.9]
    upper = r.path[r.path[:, 1] > 3.1]
    assert lower[:, 0].max() >= 13.5 and upper[:, 0].max() >= 13.5
    assert 32.5 <= r.length_m <= 40.0
    # No stop can be dropped: the route that skips it (by the shortest paths between the
    # others) sees less.
    geo = GridGeodesicMap.build(true_snapshot(sc, snap), sc.world.bounds, 0.25)
    for i in range(1, len(r.viewpoints)):
        stops = np.delete(r.viewpoints, i, axis=0)
        ways = [geo.path(a, b) for a, b in itertools.pairwise(stops)]
        skip = np.vstack([stops[:1]] + [w[1:] for w in ways]) if ways else stops
        assert covered_fraction(area, _seen_along(sc, skip, 0.5)) < 1.0


LANE = """
name: lane
dt: 0.25
time_limit: 60
bounds: [0, 0, 18, 3]
robot: {shape: {type: disc, radius: 0.25}, start: [1.5, 1.5], goal: [1.5, 2], v_max: 1.0}
objects: []
"""


def test_a_stop_that_sees_more_than_needed_moves_back_along_the_way() -> None:
    """An 18 × 3 m lane seen from its start (x = 1.5 m) but for its far end: the greedy
    cover's stop is the lattice point that sees the most (beyond the end's reach), and
    resampling moves it back to the first lattice point from which the lidar (10 m)
    reaches the far corners: x = 9.05 m (from 8.05 m the corner cells are 10.08 m away)."""
    r = known_map_route(load_scenario_text(LANE, "lane"), spacing=1.0, scan_step=0.5)
    assert r.coverage == 1.0 and len(r.viewpoints) == 2
    assert r.viewpoints[1][0] == pytest.approx(9.05)
    assert r.length_m == pytest.approx(np.hypot(9.05 - 1.5, 1.5 - r.viewpoints[1][1]))


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    boxes=st.lists(
        st.tuples(
            st.floats(3.0, 19.0), st.floats(0.5, 4.5), st.floats(0.3, 2.0), st.floats(0.3, 1.5)
        ),
        min_size=1,
        max_size=5,
    )
)
# A lattice point 0.26 m below a box: reachable for a 0.25 m radius, not for the polygon's
# 0.255 m (the test once built its lattice with 0.25 m and found it unseen).
@example(boxes=[(3.0, 1.0, 1.0, 0.5), (12.0, 2.3125, 1.0, 1.0), (18.0, 3.5, 1.0, 1.25)])
def test_the_route_sees_what_its_viewpoints_see_among_random_boxes(boxes) -> None:  # type: ignore[no-untyped-def]
    """A 22 × 6 m hall with random boxes: scanned again independently along the route, the
    route sees every cell that any lattice candidate sees, and the coverage it reports."""
    objects = "".join(
        f"  - shape: {{type: polygon, vertices: [[{x}, {y}], [{x + w}, {y}], [{x + w}, {y + h}], "
        f"[{x}, {y + h}]]}}\n"
        for x, y, w, h in boxes
    )
    doc = (
        "name: boxes\ndt: 0.25\ntime_limit: 60\nbounds: [0, 0, 22, 6]\n"
        "robot: {shape: {type: disc, radius: 0.25}, start: [1.0, 3.0], goal: [1.0, 1.0]}\n"
        "objects:\n" + objects
    )
    sc = load_scenario_text(doc, "boxes")
    r = known_map_route(sc, spacing=2.0, scan_step=0.5)
    snap = LidarPerception(sc.world).estimator.grid.snapshot()
    area = reachable_area(sc, snap)
    seen = _seen_along(sc, r.path, 0.5)
    assert covered_fraction(area, seen) == pytest.approx(r.coverage, abs=1e-12)
    # What the candidates see (the lattice of reachable cells every 2 m, as the module
    # builds it: the reach of the robot's circumradius, 0.255 m for this 0.25 m disc's
    # polygon, which holds the disc) is all seen by the route.
    reach = true_reach(sc, snap)[1]
    xs, ys = snap.centres()
    k = round(2.0 / snap.cell)
    rows, cols = np.nonzero(reach[::k, ::k])
    for p in np.column_stack([xs[::k][cols], ys[::k][rows]]):
        assert not (_seen_along(sc, np.array([p, p]), 0.5) & area & ~seen).any()


def test_a_room_the_start_sees_whole_needs_no_route() -> None:
    sc = load_scenario_text(ONE_ROOM, "one-room")
    r = known_map_route(sc, spacing=1.0)
    assert len(r.viewpoints) == 1 and r.length_m == 0.0 and r.coverage == 1.0


@pytest.mark.parametrize(
    "field,value", [("spacing", 0.0), ("scan_step", -1.0), ("spacing", np.nan)]
)
def test_bad_spacings_are_refused_by_name(field: str, value: float) -> None:
    sc = load_scenario_text(ONE_ROOM, "one-room")
    with pytest.raises(ValueError, match=field):
        known_map_route(sc, **{field: value})


def test_from_a_state_of_an_exploration_the_route_sees_only_what_was_left() -> None:
    """The route from a state: the robot in the upper lane with the lower lane seen whole
    drives only down the upper lane, the one lane the route from the start also drives
    (with the other and the return between them), to the first lattice point from which
    the lane's far corners are within the lidar's 10 m (x ≥ 14.2 m: 15.05 m, where the
    greedy cover's stop was farther and resampling moved it back), and what it sees with
    what was seen is all."""
    sc = load_scenario_text(TWO_LANES, "two-lanes")
    whole = known_map_route(sc, spacing=2.0, scan_step=0.5)
    snap = LidarPerception(sc.world).estimator.grid.snapshot()
    area = reachable_area(sc, snap)
    lower_lane = np.array([[1.5, 1.5], [23.0, 1.5]])
    seen = _seen_along(sc, lower_lane, 0.5)
    assert covered_fraction(area, seen) < 0.75  # (the upper lane unseen but its start)
    r = known_map_route(sc, spacing=1.0, scan_step=0.5, start=(1.5, 4.5), seen=seen)
    assert r.coverage == 1.0
    assert covered_fraction(area, seen | _seen_along(sc, r.path, 0.5)) == 1.0
    assert np.allclose(r.path[0], [1.5, 4.5]) and (r.path[:, 1] > 3.1).all()
    assert len(r.viewpoints) == 2 and r.viewpoints[1][0] == pytest.approx(15.05)
    assert 12.5 <= r.length_m <= 14.0 < 0.5 * whole.length_m
    # Nothing left: no route.
    done = known_map_route(sc, spacing=2.0, start=(1.5, 4.5), seen=np.ones_like(seen))
    assert len(done.viewpoints) == 1 and done.length_m == 0.0 and done.coverage == 1.0


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"start": (30.0, 1.0)}, "start"),
        ({"start": (5.0, 3.0)}, "start"),  # inside the divider
        ({"start": (1.0, np.nan)}, "start"),
        ({"start": "here"}, "start"),
        ({"seen": np.zeros((3, 3), dtype=bool)}, "seen"),
        ({"seen": "all"}, "seen"),
    ],
)
def test_a_bad_start_or_seen_is_refused_by_name(kwargs, match) -> None:  # type: ignore[no-untyped-def]
    sc = load_scenario_text(TWO_LANES, "two-lanes")
    with pytest.raises(ValueError, match=match):
        known_map_route(sc, spacing=2.0, **kwargs)
