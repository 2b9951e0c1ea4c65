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
