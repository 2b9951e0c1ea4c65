"""Information gain: how much unknown area a sensor would see from a point of the grid.

The exploration order ``"gain"`` (:mod:`safezone.missions.explore`) weighs each frontier
stop by the unknown area its lidar would see from there (González-Baños & Latombe, IJRR
2002: gain times ``exp(-λ·distance)``). The area is estimated by casting rays through the
robot's grid: a ray goes on through free and unknown cells and stops at the first cell
known to be occupied (or the grid's edge), and each unknown cell it passes counts for the
area of its ring sector, ``r·Δθ·Δr``. Unknown space is taken as open, the usual optimistic
reading: the walls not seen yet are not known to block anything.

Written here because it is a few vectorised lines over the grid the robot already keeps;
the ray casters of the field (scikit-image's ``draw.line``, Bresenham in OctoMap or
``grid_map``) trace one ray at a time or need a map server.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from safezone.mapping.occupancy import GridSnapshot

FloatArray = NDArray[np.float64]

#: Rays cast from each point (4° apart).
GAIN_RAYS = 90


def visible_unknown_area(
    snapshot: GridSnapshot,
    points: ArrayLike,
    max_range: float,
    rays: int = GAIN_RAYS,
) -> FloatArray:
    """The unknown area (m²) a sensor of range ``max_range`` (m) would see from each point.

    Parameters
    ----------
    snapshot
        The robot's grid.
    points
        ``(n, 2)`` sensor positions, m.
    max_range
        Sensor range, m.
    rays
        Rays cast from each point, evenly over the full turn.

    Returns
    -------
    numpy.ndarray
        ``(n,)`` areas, m² (see the module docstring): at most ``π·max_range²``.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not (np.isfinite(max_range) and max_range > 0):
        raise ValueError(f"visible_unknown_area: max_range must be > 0 m, got {max_range!r}")
    if len(pts) == 0:
        return np.zeros(0)
    dr = float(snapshot.cell)  # one sample per cell along a ray
    r = np.arange(dr / 2, max_range, dr)
    ang = np.linspace(0.0, 2 * np.pi, int(rays), endpoint=False)
    x = pts[:, 0, None, None] + r[None, None, :] * np.cos(ang)[None, :, None]
    y = pts[:, 1, None, None] + r[None, None, :] * np.sin(ang)[None, :, None]
    col = np.floor((x - snapshot.origin[0]) / snapshot.cell).astype(np.int64)
    row = np.floor((y - snapshot.origin[1]) / snapshot.cell).astype(np.int64)
    ny, nx = snapshot.occupied.shape
    inside = (col >= 0) & (col < nx) & (row >= 0) & (row < ny)
    col, row = np.clip(col, 0, nx - 1), np.clip(row, 0, ny - 1)
    wall = (snapshot.occupied & snapshot.observed)[row, col] | ~inside
    open_ = ~np.logical_or.accumulate(wall, axis=2)
    unknown = open_ & ~snapshot.observed[row, col]
    return (unknown * r).sum(axis=(1, 2)) * dr * (2 * np.pi / len(ang))
