"""Frontier cells: known free cells next to unknown ones; specks dropped."""

from __future__ import annotations

import numpy as np

from safezone.mapping.frontiers import frontier_cells
from safezone.mapping.occupancy import GridSnapshot


def test_frontier_is_the_border_of_the_known_free_space() -> None:
    observed = np.zeros((10, 10), dtype=bool)
    observed[:, :5] = True
    occupied = np.zeros_like(observed)
    occupied[0:3, 4] = True  # a wall on part of the border: no frontier there
    snap = GridSnapshot((0.0, 0.0), 1.0, occupied, observed)
    f = frontier_cells(snap, min_cells=1)
    assert f[:, 4].sum() == 7 and not f[0:3, 4].any()
    assert not f[:, :4].any() and not f[:, 5:].any()


def test_small_frontiers_are_dropped() -> None:
    observed = np.ones((10, 10), dtype=bool)
    observed[5, 5] = False  # one unknown cell: a ring of 8 frontier cells
    snap = GridSnapshot((0.0, 0.0), 1.0, np.zeros_like(observed), observed)
    assert frontier_cells(snap, min_cells=8).sum() == 8
    assert frontier_cells(snap, min_cells=9).sum() == 0
