"""The lookahead's time-to-goal value: the sweep against a plain reference, and its sense."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from safezone.control.lookahead import (
    CELLS_PER_STEP,
    GOAL_PASSAGE,
    TerminalTiles,
    TimeToGoal,
    _min_footprint,
)
from safezone.geometry.shapes import disc_vertices
from safezone.types import ObjectKind, TrackedObject

V, DT = 1.0, 0.25
CELL = V * DT / CELLS_PER_STEP
GOAL = np.array([0.0, 8.0])


def _euclid(pts):
    return np.linalg.norm(np.asarray(pts) - GOAL, axis=1)


def _person(i, p, v, r=0.3):
    p, v = np.asarray(p, float), np.asarray(v, float)
    return TrackedObject(
        id=i,
        shape=disc_vertices(r, 16),
        position=p,
        velocity=v,
        kind=ObjectKind.NONDETERMINISTIC,
        history=np.array([p - v * DT, p]),
        max_speed=float(np.hypot(*v)),
    )


def _value(objects, at=(0.0, 0.0), steps=12):
    return TimeToGoal(
        np.asarray(at, float),
        GOAL,
        objects,
        0.3,
        V,
        DT,
        steps,
        0.1,
        TerminalTiles(_euclid, CELL),
    )


def _disc_footprint():
    y, x = np.mgrid[-3:4, -3:4]
    return x**2 + y**2 <= 2.25**2


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_separable_footprint_is_the_disc_minimum_filter(seed):
    v = np.random.default_rng(seed).random((2, 23, 19))
    v[v < 0.1] = np.inf
    ref = np.stack(
        [ndimage.minimum_filter(c, footprint=_disc_footprint(), mode="nearest") for c in v]
    )
    assert np.array_equal(_min_footprint(v), ref)


@pytest.mark.parametrize("i0,j0,n", [(0, 0, 16), (-37, 5, 41), (-3, -70, 9), (100, -1, 33)])
def test_terminal_tiles_assemble_the_window_exactly(i0, j0, n):
    asked: list[int] = []

    def counted(pts):  # type: ignore[no-untyped-def]
        asked.append(len(pts))
        return _euclid(pts)

    tiles = TerminalTiles(counted, CELL)
    tiles.window(i0 - 5, j0 + 3, n)  # (cells kept from another window)
    got = tiles.window(i0, j0, n)
    gy, gx = np.mgrid[i0 : i0 + n, j0 : j0 + n] * CELL
    ref = _euclid(np.column_stack([gx.ravel(), gy.ravel()])).reshape(n, n)
    assert np.array_equal(got, ref)
    # Only the cells the first window did not hold were asked for, once each.
    overlap = max(0, n - 5) * max(0, n - 3)
    assert asked == [n * n, n * n - overlap] if overlap < n * n else asked == [n * n]
    assert np.array_equal(tiles.window(i0, j0, n), ref) and len(asked) == 2


def _reference_delay(objects, at, steps):
    """The same Bellman sweep over the whole grid with scipy's footprint filter, step by
    step, every cell (no box, no separable passes): the reference the value must equal."""
    tt = _value(objects, at, steps)  # (for its grid)
    n, o = tt.n, tt.origin
    gy, gx = np.mgrid[0:n, 0:n]
    pts = np.column_stack([(o[0] + gx.ravel() * CELL), (o[1] + gy.ravel() * CELL)])
    term = _euclid(pts).reshape(n, n) / V
    at_goal = (np.linalg.norm(pts - GOAL, axis=1) <= 0.5 * CELL).reshape(n, n)

    def occ(t):
        out = np.zeros((n, n), dtype=bool)
        for ob in objects:
            c = np.round((ob.position + ob.velocity * t * DT) / CELL)
            reach = float(np.hypot(*ob.shape.T).max())  # (its circumscribed radius)
            r = np.round((reach + 0.1 + 0.3) / CELL * 4) / 4
            cells = np.round(pts / CELL)
            out |= (((cells - c) ** 2).sum(axis=1) <= r * r).reshape(n, n)
        return out

    val, free = term.copy(), term.copy()
    val[at_goal] = free[at_goal] = 0.0
    val[occ(steps)] = np.inf
    for t in range(steps - 1, 0, -1):
        val = DT + ndimage.minimum_filter(val, footprint=_disc_footprint(), mode="nearest")
        free = DT + ndimage.minimum_filter(free, footprint=_disc_footprint(), mode="nearest")
        val[at_goal] = free[at_goal] = 0.0
        val[occ(t)] = np.inf
    return tt, val - free


@settings(max_examples=15, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-3, 3), st.floats(-1, 5), st.floats(-1, 1), st.floats(-1, 1)),
        max_size=4,
    ),
    st.floats(-0.5, 0.5),
    st.floats(-0.5, 0.5),
)
def test_the_sweep_equals_the_reference_where_the_robot_can_be(people, ax, ay):
    objects = [_person(i, (x, y), (vx, vy)) for i, (x, y, vx, vy) in enumerate(people)]
    at = np.array([ax, ay])
    tt, ref = _reference_delay(objects, at, 10)
    # Every point one robot step from the robot, and the robot itself.
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    pts = np.vstack([at, at + V * DT * np.column_stack([np.cos(ang), np.sin(ang)])])
    f = (pts - tt.origin) / CELL
    j, i = np.floor(f).astype(int).T
    w = f - np.floor(f)
    with np.errstate(invalid="ignore"):
        want = (
            ref[i, j] * (1 - w[:, 0]) * (1 - w[:, 1])
            + ref[i, j + 1] * w[:, 0] * (1 - w[:, 1])
            + ref[i + 1, j] * (1 - w[:, 0]) * w[:, 1]
            + ref[i + 1, j + 1] * w[:, 0] * w[:, 1]
        )
    want = np.where(np.isnan(want), np.inf, want)
    np.testing.assert_allclose(tt.delay(pts), want, rtol=0, atol=1e-9)


def test_nobody_about_no_delay():
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    pts = 0.25 * np.column_stack([np.cos(ang), np.sin(ang)])
    assert np.allclose(_value([]).delay(pts), 0.0)


def test_a_person_standing_in_the_way_delays_the_straight_way_not_the_side_step():
    tt = _value([_person(0, (0.0, 1.5), (0.0, 0.0))])
    ahead, aside = tt.delay(np.array([[0.0, 0.25], [0.25, 0.0]]))
    assert ahead > 0.0
    assert aside < ahead


def test_a_person_walking_away_ahead_costs_nothing_and_one_walking_across_does():
    away = _value([_person(0, (0.0, 1.2), (0.0, 1.0))]).delay(np.array([[0.0, 0.25]]))[0]
    # Across the way from the right, reaching x = 0 when the robot would.
    across = _value([_person(0, (2.0, 2.0), (-1.0, 0.0))]).delay(np.array([[0.0, 0.25]]))[0]
    assert away == pytest.approx(0.0, abs=1e-9)
    assert across > 0.05


def test_the_margin_is_for_people_walking_not_for_those_who_stand():
    """0.4 m from a walking person's disc, 0.1 m at most from a standing one's (a wide
    berth of someone standing by the goal would keep the robot from it)."""
    here = np.array([0.0, 0.0])

    def blocked_at(speed: float) -> bool:
        ob = _person(0, (0.85, 0.0), (0.0, speed))  # 0.85 m away: 0.3 + 0.3 + 0.25
        tt = TimeToGoal(here, GOAL, [ob], 0.3, V, DT, 6, 0.4, TerminalTiles(_euclid, CELL))
        occ = tt._occupancy([ob], 0.3, 0.4, 1.0, *tt.window_of(here, CELL, 6)[:2])
        c = tt.n // 2
        return bool(occ[0][c, c])

    assert blocked_at(0.5)
    assert not blocked_at(0.0)


def _standing_occupancy(at, standing_margin: float, here=(0.0, 0.0)):
    """The lookahead and step 0's cells ruled out by one person standing at ``at`` (m),
    the robot at ``here``, the margin for walkers 0.4 m."""
    here = np.asarray(here, float)
    ob = _person(0, at, (0.0, 0.0))
    tt = TimeToGoal(
        here,
        GOAL,
        [ob],
        0.3,
        V,
        DT,
        6,
        0.4,
        TerminalTiles(_euclid, CELL),
        standing_margin=standing_margin,
    )
    return tt, tt._occupancy([ob], 0.3, 0.4, 1.0, *tt.window_of(here, CELL, 6)[:2])[0]


def _blocked(tt: TimeToGoal, occ: np.ndarray, point) -> bool:
    j, i = np.round((np.asarray(point, float) - tt.origin) / tt.cell).astype(int)
    return bool(occ[i, j])


def test_a_wider_berth_of_one_who_stands_is_kept_where_the_goal_is_far():
    """With ``standing_margin`` 0.6 m a standing person's disc is grown by the robot's
    radius and 0.6 m (not the floor's 0.1 m); 0, the default, keeps the floor alone."""
    wide = _standing_occupancy((1.3, 0.0), 0.6)
    floor = _standing_occupancy((1.3, 0.0), 0.0)
    assert _blocked(*wide, (0.25, 0.0))  # 1.05 m off: within 0.3 + 0.3 + 0.6
    assert not _blocked(*floor, (0.25, 0.0))  # beyond 0.3 + 0.3 + 0.1
    assert _blocked(*floor, (0.65, 0.0))  # 0.65 m off: within 0.3 + 0.3 + 0.1
    assert not _blocked(*wide, (0.0, 0.0))  # 1.3 m off: beyond 1.2 m


def test_a_wider_berth_leaves_a_way_to_the_goal():
    """Someone standing 1.2 m from the goal: a berth of 0.6 m would reach the robot's
    disc at the goal (0.3 + 0.3 + 0.6); the berth kept leaves GOAL_PASSAGE of a way
    between them, so the goal and the way toward the person stay open."""
    person = GOAL + np.array([1.2, 0.0])
    tt, occ = _standing_occupancy(person, 0.6, here=GOAL - np.array([0.5, 0.0]))
    way = GOAL_PASSAGE - 0.1  # (less a hair under a cell's rounding)
    for d in np.linspace(0.0, way, 5):
        assert not _blocked(tt, occ, GOAL + np.array([d, 0.0]))
    assert _blocked(tt, occ, person - np.array([0.6, 0.0]))  # the floor's part still
