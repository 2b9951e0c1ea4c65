"""One RGB frame of a scene (the Gymnasium environment's ``render``)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import shapely
from matplotlib.patches import Polygon as MplPolygon
from numpy.typing import NDArray

from safezone.scenario.scenario import Scenario


def render_frame(
    scenario: Scenario,
    robot: NDArray[np.float64],
    objects: list[shapely.Geometry],
    body: NDArray[np.float64] | None = None,
) -> NDArray[np.uint8]:
    """``(H, W, 3)`` image: walls grey, objects red, the robot green, the goal a star
    (``body``: the robot's polygon where it is, m, for a robot turned by its heading;
    default its shape at ``robot``)."""
    xmin, ymin, xmax, ymax = scenario.world.bounds
    fig, ax = plt.subplots(figsize=(5, 5 * (ymax - ymin) / max(xmax - xmin, 1e-9)), dpi=80)
    for part in shapely.get_parts(scenario.world.static):
        if isinstance(part, shapely.Polygon) and not part.is_empty:
            ax.add_patch(MplPolygon(np.asarray(part.exterior.coords), fc="#7f7f7f"))
    for g in objects:
        ax.add_patch(MplPolygon(np.asarray(g.exterior.coords), fc="#d62728"))
    ax.add_patch(MplPolygon(scenario.robot.shape + robot if body is None else body, fc="#2ca02c"))
    ax.plot(*scenario.goal, "*", color="black", ms=10)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.axis("off")
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img
