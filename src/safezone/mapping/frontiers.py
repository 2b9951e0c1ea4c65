"""Frontiers: the known free space that borders the unknown (Yamauchi 1997).

A frontier cell is a cell observed free with an unobserved cell among its 8 neighbours.
Frontier cells are grouped into 8-connected regions, and regions smaller than ``min_cells``
are dropped (specks left by beam spacing, not worth a trip).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import binary_dilation, label

from safezone.mapping.occupancy import GridSnapshot

BoolArray = NDArray[np.bool_]

_EIGHT = np.ones((3, 3), dtype=bool)


def frontier_cells(snapshot: GridSnapshot, min_cells: int = 3) -> BoolArray:
    """``(ny, nx)`` frontier cells of a grid (see the module docstring)."""
    known_free = snapshot.observed & ~snapshot.occupied
    unknown = ~snapshot.observed
    frontier = known_free & binary_dilation(unknown, _EIGHT)
    if min_cells > 1 and frontier.any():
        labels, n = label(frontier, structure=_EIGHT)
        sizes = np.bincount(labels.ravel(), minlength=n + 1)
        small = sizes < min_cells
        small[0] = True
        frontier &= ~small[labels]
    return frontier
