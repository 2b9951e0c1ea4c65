"""The lazy search of the zone planners: the exact argmin, found with little work."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.control.base import unique_points
from safezone.control.candidates import (
    _MANY_EDGES,
    _ray_segment_lengths,
    lazy_argmin,
    ray_segment_lengths,
)


def _brute_force(cost: np.ndarray, ok: np.ndarray) -> tuple[int, float]:
    live = np.flatnonzero(ok & np.isfinite(cost))
    if len(live) == 0:
        return -1, np.inf
    j = live[np.argmin(cost[live])]
    return int(j), float(cost[j])


@settings(max_examples=200, deadline=None)
@given(
    n=st.integers(1, 300),
    seed=st.integers(0, 2**32 - 1),
    p_ok=st.floats(0.0, 1.0),
    p_inf=st.floats(0.0, 0.3),
)
def test_lazy_argmin_is_the_admissible_argmin(n, seed, p_ok, p_inf):
    rng = np.random.default_rng(seed)
    # Few distinct values, so that ties are common (any of the tied points may win).
    cost = rng.integers(0, 20, n).astype(float)
    cost[rng.random(n) < p_inf] = np.inf
    ok = rng.random(n) < p_ok
    bound = np.where(np.isfinite(cost), cost, 20.0) - rng.uniform(0, 5, n)
    i, v = lazy_argmin(np.arange(n), bound, lambda idx: cost[idx], lambda idx: ok[idx])
    j, best = _brute_force(cost, ok)
    assert v == best
    assert (i == -1) == (j == -1)
    if i >= 0:
        assert ok[i] and cost[i] == best


def test_nothing_admissible_costs_no_exact_evaluation():
    n = 500
    evaluated: list[int] = []

    def exact(idx: np.ndarray) -> np.ndarray:
        evaluated.extend(idx.tolist())
        return np.ones(len(idx))

    i, v = lazy_argmin(np.arange(n), np.zeros(n), exact, lambda idx: np.zeros(len(idx), dtype=bool))
    assert (i, v) == (-1, np.inf)
    assert evaluated == []


def test_points_that_cannot_beat_the_best_are_never_evaluated():
    n = 1000
    bound = np.arange(n, dtype=float)  # exact here: cost == bound
    evaluated: list[int] = []

    def exact(idx: np.ndarray) -> np.ndarray:
        evaluated.extend(idx.tolist())
        return bound[idx]

    i, v = lazy_argmin(np.arange(n), bound, exact, lambda idx: idx >= 30)
    assert (i, v) == (30, 30.0)
    assert max(evaluated) < 100  # two rounds (24 + 48), not the 1000 points


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), length=st.sampled_from([1.5, 5.0, 12.0]))
def test_rays_among_many_edges_meet_the_same_first_edge(seed: int, length: float) -> None:
    """Cast first against the edges near the origin, then the rest: the same lengths,
    exactly, as against every edge (clutter near and far, and rays that meet nothing)."""
    rng = np.random.default_rng(seed)
    n = _MANY_EDGES + 500
    a = rng.uniform(-12, 12, (n, 2))
    a[: n // 2] *= rng.uniform(0.0, 1.0)  # some of it near the origin, some far
    edges = np.stack([a, a + rng.normal(0, 0.3, (n, 2))], axis=1)
    edges[:7, 1] = edges[:7, 0] + [0.5, 0.0]  # and some parallel to a ray
    origin = rng.uniform(-0.5, 0.5, 2)
    ang = np.arange(48) * (2 * np.pi / 48)
    dirs = np.column_stack([np.cos(ang), np.sin(ang)])
    got = ray_segment_lengths(origin, dirs, edges, length)
    assert np.array_equal(got, _ray_segment_lengths(origin, dirs, edges, length))
    assert np.array_equal(
        ray_segment_lengths(origin, dirs, edges[: n // 8], length),
        _ray_segment_lengths(origin, dirs, edges[: n // 8], length),
    )


@settings(max_examples=100, deadline=None)
@given(n=st.integers(1, 400), seed=st.integers(0, 2**32 - 1), grid=st.sampled_from([0.5, 0.1]))
def test_unique_points_are_numpys_unique_rows(n: int, seed: int, grid: float) -> None:
    """:func:`~safezone.control.base.unique_points`: the rows and groups of
    ``np.unique(axis=0)``, repeats (many) and signed zeros included."""
    rng = np.random.default_rng(seed)
    v = np.round(rng.normal(0.0, 1.0, (n, 2)) / grid) * grid
    v[rng.random(n) < 0.1] *= -1.0  # (some -0.0 beside 0.0)
    rows, groups = unique_points(v[:, :])
    want_rows, want_groups = np.unique(v, axis=0, return_inverse=True)
    assert np.array_equal(rows, want_rows)
    assert np.array_equal(groups, want_groups.reshape(-1))
    assert np.array_equal(rows[groups], v)
    strided = np.hstack([v, v])[:, ::2]  # (a view with strides, as a trajectory's column)
    assert np.array_equal(unique_points(strided)[0], np.unique(strided, axis=0))
