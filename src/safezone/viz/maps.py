"""The map a robot built, next to the true one (``map.png`` of ``safezone explore``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from safezone.mapping.occupancy import GridSnapshot
from safezone.viz.plot import ROBOT_COLOUR, _draw_geometry, save_figure

if TYPE_CHECKING:
    from safezone.missions.known_map_route import KnownMapRoute
    from safezone.missions.run import ExploreResult

#: Unknown, free and occupied cells.
MAP_COLOURS = ((0.78, 0.78, 0.78), (1.0, 1.0, 1.0), (0.15, 0.15, 0.15))


def grid_image(snap: GridSnapshot) -> np.ndarray:
    """``(ny, nx, 3)`` RGB image of a grid: grey unknown, white free, black occupied."""
    img = np.empty(snap.occupied.shape + (3,))
    img[:] = MAP_COLOURS[0]
    img[snap.observed & ~snap.occupied] = MAP_COLOURS[1]
    img[snap.occupied] = MAP_COLOURS[2]
    return img


def draw_grid(ax: Axes, snap: GridSnapshot, alpha: float = 1.0) -> None:
    """Draw a grid in world coordinates (m)."""
    ny, nx = snap.shape
    x0, y0 = snap.origin
    ax.imshow(
        grid_image(snap),
        origin="lower",
        extent=(x0, x0 + nx * snap.cell, y0, y0 + ny * snap.cell),
        interpolation="nearest",
        alpha=alpha,
        zorder=0,
    )


def plot_built_map(
    result: ExploreResult, path: str | Path, route: KnownMapRoute | None = None
) -> None:
    """Write the built map (with the robot's path) beside the true map, and on the true map
    the known-map route with its viewpoints when ``route`` is given."""
    ep = result.episode
    sc = ep.scenario
    xmin, ymin, xmax, ymax = sc.world.bounds
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig, (ax_b, ax_t) = plt.subplots(1, 2, figsize=(12, 6 * aspect + 1.0))
    draw_grid(ax_b, result.built)
    path_xy = ep.robot_positions
    ax_b.plot(path_xy[:, 0], path_xy[:, 1], color=ROBOT_COLOUR, lw=1.2, zorder=3)
    ax_b.plot(*sc.start, "o", color=ROBOT_COLOUR, zorder=4)
    ax_b.plot(*sc.goal, "*", color="#d62728", ms=12, zorder=4)
    s = result.summary
    ax_b.set_title(
        f"built map: coverage {s['coverage']:.3f}, path {s['path_length_m']:.1f} m, "
        f"{s['time_s']:.0f} s",
        fontsize=10,
    )
    ax_t.set_facecolor("white")
    _draw_geometry(ax_t, sc.world.static, facecolor="0.15", edgecolor="0.15")
    ax_t.plot(*sc.goal, "*", color="#d62728", ms=12, zorder=4)
    ax_t.set_title(f"true map: {sc.name}", fontsize=10)
    if route is not None:
        ax_t.plot(route.path[:, 0], route.path[:, 1], color="#1f77b4", lw=1.2, zorder=3)
        ax_t.plot(*route.viewpoints[1:].T, "o", color="#1f77b4", ms=3, zorder=4)
        ax_t.plot(*sc.start, "o", color=ROBOT_COLOUR, zorder=4)
        ax_t.set_title(
            f"true map: {sc.name}\nthe known-map route: {route.length_m:.1f} m, "
            f"{len(route.viewpoints) - 1} viewpoints",
            fontsize=10,
        )
    for ax in (ax_b, ax_t):
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(ymin, ymax)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
    ax_b.set_ylabel("y (m)")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
