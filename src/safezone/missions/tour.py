"""The order in which to visit exploration targets: the shortest open tour over them.

Going to the nearest frontier first is greedy: it leaves small pieces behind and crosses
the map again to fetch them (on ``lak303d``, 1,404 m of driving to explore). Planning the
whole tour over the frontier regions and going to its first stop (the TSP view of
exploration: Kulich et al., ICRA 2011; Zhou et al., FUEL, RA-L 2021) visits what is near
before what is far, in an order that does not come back.

:func:`open_tour` is exact (Held–Karp dynamic programming over subsets, O(2ⁿ·n²)) for the
few regions worth ordering (``n`` ≤ :data:`MAX_EXACT`), and the nearest neighbour improved by
2-opt beyond. It is written here rather than taken from a TSP package: python-tsp's
dynamic programming is the same algorithm in pure Python, but pulls ``requests``,
``tsplib95`` and ``networkx`` with it; LKH and OR-Tools are large native dependencies for a
problem of ten nodes.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Largest number of stops ordered exactly (2¹⁰·10² = 10⁵ table entries).
MAX_EXACT = 10


def tour_length(start: FloatArray, pair: FloatArray, order: list[int]) -> float:
    """Length of the open tour that leaves from the start and visits ``order``, m."""
    if not order:
        return 0.0
    return float(start[order[0]] + sum(pair[a, b] for a, b in itertools.pairwise(order)))


def open_tour(start: ArrayLike, pair: ArrayLike) -> list[int]:
    """The shortest open tour from the robot over every stop.

    Parameters
    ----------
    start
        ``(n,)`` length from the robot to each stop, m.
    pair
        ``(n, n)`` length from stop ``i`` to stop ``j``, m (need not be symmetric; inf where
        there is no way).

    Returns
    -------
    list of int
        The stops in the order to visit them (exact for ``n`` ≤ :data:`MAX_EXACT`; the
        nearest neighbour improved by 2-opt above that). Ties go to the lower index.
    """
    d0 = np.asarray(start, dtype=float).reshape(-1)
    d = np.asarray(pair, dtype=float)
    n = len(d0)
    if d.shape != (n, n):
        raise ValueError(f"pair: expected shape ({n}, {n}), got {d.shape}")
    if n <= 1:
        return list(range(n))
    if n <= MAX_EXACT:
        return _held_karp(d0, d)
    return _two_opt(d0, d, _nearest_neighbour(d0, d))


def _held_karp(d0: FloatArray, d: FloatArray) -> list[int]:
    """Exact: ``best[S, j]`` is the shortest path from the robot through the stops of the
    set ``S`` (a bit mask) ending at ``j`` ∈ ``S``; filled in order of increasing ``S``."""
    n = len(d0)
    full = 1 << n
    best = np.full((full, n), np.inf)
    back = np.full((full, n), -1, dtype=np.int64)
    for j in range(n):
        best[1 << j, j] = d0[j]
    bits = (np.arange(full)[:, None] >> np.arange(n)[None, :]) & 1
    for mask in range(1, full):
        row = best[mask]
        if not np.isfinite(row).any():
            continue
        # Extend every path ending at j in ``mask`` by a stop k not in it.
        out = np.flatnonzero(bits[mask] == 0)
        if len(out) == 0:
            continue
        via = row[:, None] + d[:, out]  # (j, k)
        j = np.argmin(via, axis=0)
        cost = via[j, np.arange(len(out))]
        for k, c, jj in zip(out, cost, j, strict=True):
            m2 = mask | (1 << int(k))
            if c < best[m2, k]:
                best[m2, k], back[m2, k] = c, int(jj)
    end = int(np.argmin(best[full - 1]))
    if not np.isfinite(best[full - 1, end]):  # some stop cannot be reached from the others
        return _two_opt(d0, d, _nearest_neighbour(d0, d))
    order, mask = [end], full - 1
    while back[mask, order[-1]] >= 0:
        prev = int(back[mask, order[-1]])
        mask &= ~(1 << order[-1])
        order.append(prev)
    return order[::-1]


def _nearest_neighbour(d0: FloatArray, d: FloatArray) -> list[int]:
    left = set(range(len(d0)))
    cur = int(np.argmin(d0))
    order = [cur]
    left.discard(cur)
    while left:
        rest = sorted(left)
        cur = rest[int(np.argmin(d[cur, rest]))]
        order.append(cur)
        left.discard(cur)
    return order


def _two_opt(d0: FloatArray, d: FloatArray, order: list[int]) -> list[int]:
    """Reverse segments while that shortens the open tour (first improvement)."""
    best = tour_length(d0, d, order)
    improved = True
    while improved:
        improved = False
        for i in range(len(order) - 1):
            for j in range(i + 1, len(order)):
                cand = order[:i] + order[i : j + 1][::-1] + order[j + 1 :]
                length = tour_length(d0, d, cand)
                if length < best - 1e-9:
                    order, best, improved = cand, length, True
    return order
