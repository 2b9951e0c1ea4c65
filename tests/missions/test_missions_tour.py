"""The exploration order: the exact open tour, and the explore mission going where the tour
starts rather than to the nearest frontier."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.control import make_planner
from safezone.errors import SafezoneError
from safezone.geometry.shapes import disc_vertices
from safezone.mapping.occupancy import GridSnapshot
from safezone.missions.explore import ExplorePlanner
from safezone.missions.tour import MAX_EXACT, open_tour, tour_length
from safezone.types import RobotSpec, StaticMap


def _brute_force(d0: np.ndarray, d: np.ndarray) -> float:
    return min(tour_length(d0, d, list(p)) for p in itertools.permutations(range(len(d0))))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 7), st.integers(0, 2**32 - 1), st.booleans())
def test_open_tour_is_the_shortest(n: int, seed: int, asymmetric: bool) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, (n + 1, 2))
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    if asymmetric:
        d = d + rng.uniform(0, 3, d.shape) * (1 - np.eye(n + 1))
    d0, pair = d[0, 1:], d[1:, 1:]
    order = open_tour(d0, pair)
    assert sorted(order) == list(range(n))
    assert tour_length(d0, pair, order) == pytest.approx(_brute_force(d0, pair), abs=1e-9)


def test_open_tour_goes_back_first_where_the_nearest_neighbour_would_not() -> None:
    # Stops on a line: one 3 m behind the robot, three ahead from 2 m on, 4 m apart.
    x = np.array([-3.0, 2.0, 6.0, 10.0])
    order = open_tour(np.abs(x), np.abs(x[:, None] - x[None]))
    assert order == [0, 1, 2, 3]  # 3 + 5 + 4 + 4 = 16 m; nearest first: 2 + 4 + 4 + 13 = 23 m


def test_open_tour_beyond_exact_size_is_a_permutation_no_longer_than_nearest_first() -> None:
    rng = np.random.default_rng(3)
    n = MAX_EXACT + 5
    pts = rng.uniform(0, 20, (n + 1, 2))
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    order = open_tour(d[0, 1:], d[1:, 1:])
    assert sorted(order) == list(range(n))
    greedy, left, cur = [], set(range(n)), None
    while left:
        row = d[0, 1:] if cur is None else d[1 + cur, 1:]
        cur = min(left, key=lambda j: row[j])
        greedy.append(cur)
        left.discard(cur)
    assert tour_length(d[0, 1:], d[1:, 1:], order) <= tour_length(d[0, 1:], d[1:, 1:], greedy)


def test_open_tour_refuses_a_pair_matrix_of_the_wrong_shape() -> None:
    with pytest.raises(ValueError, match="pair"):
        open_tour([1.0, 2.0], np.zeros((3, 3)))


def _corridor_with_pockets(robot_x: float) -> tuple[StaticMap, np.ndarray]:
    """A 20 m x 4 m corridor seen everywhere but 1 m pockets 3 m behind the robot and 2, 6 and
    10 m ahead of it (on its centre line)."""
    cell = 0.5
    ny, nx = 8, 40
    observed = np.ones((ny, nx), dtype=bool)
    for x in (robot_x - 3, robot_x + 2, robot_x + 6, robot_x + 10):
        c = int(x / cell)
        observed[3:5, c - 1 : c + 1] = False
    snap = GridSnapshot((0.0, 0.0), cell, np.zeros((ny, nx), dtype=bool), observed)
    smap = StaticMap(shapely.GeometryCollection(), (0.0, 0.0, 20.0, 4.0), version=1, grid=snap)
    return smap, np.array([robot_x, 2.0])


@pytest.mark.parametrize(("order", "side"), [("tour", -1), ("nearest", 1)])
def test_explore_goes_where_the_tour_starts(order: str, side: int) -> None:
    smap, at = _corridor_with_pockets(6.5)
    robot = RobotSpec(shape=disc_vertices(0.25), v_max=1.0)
    mission = ExplorePlanner(make_planner("shortest-path"), order=order)
    mission.reset([19.0, 2.0], smap, robot, 0.25)
    target = mission._choose(smap, at)
    assert target is not None
    # Left: the pocket 3 m behind (then the three ahead in one sweep); right: the one 2 m ahead.
    assert np.sign(target[0] - at[0]) == side
    assert abs(target[0] - at[0]) < (3.0 if side < 0 else 2.0)


def test_explore_refuses_an_unknown_order() -> None:
    with pytest.raises(SafezoneError, match="order"):
        ExplorePlanner(make_planner("shortest-path"), order="random")


def _pocket_and_open_side(pocket_x: float = 15.0) -> tuple[StaticMap, np.ndarray]:
    """A 40 m x 20 m place seen for x < 24 m but a 1 m pocket centred on ``pocket_x`` (by
    default 2 m behind the robot, which stands at x = 17 m); beyond x = 24 m all unknown,
    7 m ahead."""
    cell = 0.5
    ny, nx = 40, 80
    observed = np.zeros((ny, nx), dtype=bool)
    observed[:, : int(24 / cell)] = True
    observed[19:21, int(pocket_x / cell) - 1 : int(pocket_x / cell) + 1] = False
    snap = GridSnapshot((0.0, 0.0), cell, np.zeros((ny, nx), dtype=bool), observed)
    smap = StaticMap(shapely.GeometryCollection(), (0.0, 0.0, 40.0, 20.0), version=1, grid=snap)
    return smap, np.array([17.0, 10.0])


@pytest.mark.parametrize(
    ("order", "decay", "side"), [("gain", 0.1, 1), ("gain", 5.0, -1), ("nearest", 0.1, -1)]
)
def test_explore_by_gain_goes_where_the_most_is_left_unseen(
    order: str, decay: float, side: int
) -> None:
    # The pocket is nearer, but the open side promises a hundred times its area: the gain
    # order goes there unless the distance is discounted steeply; the nearest goes to the
    # pocket.
    smap, at = _pocket_and_open_side()
    robot = RobotSpec(shape=disc_vertices(0.25), v_max=1.0)
    mission = ExplorePlanner(make_planner("shortest-path"), order=order, gain_decay=decay)
    mission.reset([1.0, 1.0], smap, robot, 0.25)
    target = mission._choose(smap, at)
    assert target is not None
    assert np.sign(target[0] - at[0]) == side
    assert mission.config()["order"] == order
    assert ("gain_decay" in mission.config()) == (order == "gain")


def _two_pockets() -> tuple[StaticMap, np.ndarray]:
    """A 30 m x 10 m place all seen but a 1 m x 1 m pocket 3 m left of the robot and a
    2.5 m x 2.5 m one 12 m right of it (more than the lidar's 10 m from each other)."""
    cell = 0.5
    observed = np.ones((20, 60), dtype=bool)
    observed[9:11, 13:15] = False  # x 6.5-7.5 m
    observed[8:13, 44:49] = False  # x 22-24.5 m
    snap = GridSnapshot((0.0, 0.0), cell, np.zeros((20, 60), dtype=bool), observed)
    smap = StaticMap(shapely.GeometryCollection(), (0.0, 0.0, 30.0, 10.0), version=1, grid=snap)
    return smap, np.array([10.0, 5.0])


@pytest.mark.parametrize(("floor", "side"), [(50.0, -1), (0.0, 1)])
def test_the_gain_floor_fetches_the_pieces_left_by_their_distance(floor: float, side: int) -> None:
    # Two small pieces left: with a floor well above what they promise, the nearer one;
    # with none, the one that promises six times as much, five times as far.
    smap, at = _two_pockets()
    robot = RobotSpec(shape=disc_vertices(0.25), v_max=1.0)
    mission = ExplorePlanner(make_planner("shortest-path"), order="gain", gain_floor=floor)
    mission.reset([1.0, 1.0], smap, robot, 0.25)
    target = mission._choose(smap, at)
    assert target is not None
    assert np.sign(target[0] - at[0]) == side


@pytest.mark.parametrize(
    ("pocket_x", "order", "side"),
    [
        (20.0, "sweep", 1),  # on the way to the open side (no detour): swept up first
        (15.0, "sweep", -1),  # 2 m behind: a detour of 1.1 m, swept up too
        (10.0, "sweep", 1),  # 7 m behind: a detour of 10.5 m, left for later
        (20.0, "gain", 1),
        (15.0, "gain", 1),
    ],
)
def test_the_sweep_takes_the_pockets_on_the_way_to_where_the_gain_heads(
    pocket_x: float, order: str, side: int
) -> None:
    # At λ = 0.1 the gain heads for the open side whatever the pocket; the sweep heads there
    # too but goes to the pocket first when that costs at most ``detour`` (4 m) more than
    # going straight there.
    smap, at = _pocket_and_open_side(pocket_x)
    robot = RobotSpec(shape=disc_vertices(0.25), v_max=1.0)
    mission = ExplorePlanner(make_planner("shortest-path"), order=order, gain_decay=0.1)
    mission.reset([1.0, 1.0], smap, robot, 0.25)
    target = mission._choose(smap, at)
    assert target is not None
    assert np.sign(target[0] - at[0]) == side
    pocket = abs(target[0] - pocket_x) < 2.0  # (a stop is within the robot's reach of it)
    assert pocket == (order == "sweep" and pocket_x != 10.0)
    assert ("detour" in mission.config()) == (order == "sweep")


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("gain_decay", -0.1),
        ("gain_floor", -1.0),
        ("sensor_range", 0.0),
        ("detour", -1.0),
        ("detour", float("nan")),
    ],
)
def test_explore_refuses_a_bad_gain_parameter(field: str, value: float) -> None:
    with pytest.raises(SafezoneError, match=field):
        ExplorePlanner(make_planner("shortest-path"), order="gain", **{field: value})


def test_the_command_line_offers_every_order() -> None:
    from safezone.cli import _parser
    from safezone.missions.explore import ORDERS

    for order in ORDERS:
        args = _parser().parse_args(["explore", "movingai/arena", "--order", order])
        assert args.order == order
