"""One step of the passive-safety shield, drawn: reachable sets and braking paths."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import shapely
from matplotlib.patches import Polygon as MplPolygon

from safezone.control.shield import PassiveSafetyShield, braking_plans
from safezone.io import write_bytes_atomic
from safezone.types import Observation
from safezone.viz.plot import KIND_COLOURS, ROBOT_COLOUR


def _path(obs: Observation, plan: np.ndarray, dt: float) -> np.ndarray:
    """Robot positions at the step boundaries of a plan ``(n, 2)`` of step velocities."""
    steps = plan[np.linalg.norm(plan, axis=1) > 0] * dt
    return np.vstack([obs.robot.position, obs.robot.position + np.cumsum(steps, axis=0)])


def plot_shield_step(
    obs: Observation,
    shield: PassiveSafetyShield,
    planner_velocity: np.ndarray,
    path: str | Path,
    title: str = "",
    view: float = 2.0,
) -> Path:
    """Draw what the shield decided at one step and write a PNG.

    The objects (true shapes) with their reachable sets at the end of the planner's braking
    path (lighter) and of the shield's (darker), the planner's command followed by braking
    (red, dashed) and the shield's (green), the robot at the ends of each.

    Parameters
    ----------
    obs
        The step's observation.
    shield
        A reset shield (its robot and step).
    planner_velocity
        The planner's command, m/s.
    path
        The PNG file.
    view
        Half the width of the view around the robot, m.
    """
    r = shield.robot
    dt = shield.dt
    verdict = shield.filter(obs, planner_velocity)
    first = shield.executed(planner_velocity, np.asarray(obs.robot.velocity, float))
    plans = braking_plans(np.vstack([first, verdict.velocity]), r.a_max, dt, r.v_max)
    u = shield.speed_bounds(obs)
    fig, ax = plt.subplots(figsize=(6.4, 6.4), dpi=110)
    walls = shield.walls(obs.static_map)
    box = shapely.box(*(obs.robot.position - view), *(obs.robot.position + view))
    for poly in shapely.get_parts(shapely.intersection(walls, box)):
        if isinstance(poly, shapely.Polygon) and not poly.is_empty:
            ax.add_patch(MplPolygon(np.asarray(poly.exterior.coords), color="#555555", zorder=1))
    for plan, alpha in ((plans[0], 0.12), (plans[1], 0.25)):
        t_end = float(np.count_nonzero(np.linalg.norm(plan, axis=1) > 0)) * dt
        for o, ui in zip(obs.objects, u, strict=True):
            if ui <= 0 or t_end == 0:
                continue
            reach = shapely.buffer(shapely.Polygon(o.shape + o.position), ui * t_end, quad_segs=16)
            col = KIND_COLOURS.get(str(o.kind), "#d62728")
            ax.add_patch(
                MplPolygon(np.asarray(reach.exterior.coords), color=col, alpha=alpha, zorder=2)
            )
    for o in obs.objects:
        col = KIND_COLOURS.get(str(o.kind), "#d62728")
        ax.add_patch(MplPolygon(o.shape + o.position, color=col, zorder=3))
        if np.any(o.velocity != 0):
            ax.arrow(*o.position, *(o.velocity * 0.5), width=0.02, color=col, zorder=4)
    for plan, col, ls, label in (
        (plans[0], "#d62728", "--", "planner's command, then braking"),
        (plans[1], ROBOT_COLOUR, "-", "shield's command, then braking"),
    ):
        pts = _path(obs, plan, dt)
        ax.plot(pts[:, 0], pts[:, 1], ls, color=col, lw=2, marker="o", ms=3, zorder=5, label=label)
        ax.add_patch(MplPolygon(r.shape + pts[-1], fill=False, ec=col, ls=ls, lw=1.2, zorder=5))
    ax.add_patch(MplPolygon(r.shape + obs.robot.position, color=ROBOT_COLOUR, alpha=0.8, zorder=6))
    ax.set_xlim(obs.robot.position[0] - view, obs.robot.position[0] + view)
    ax.set_ylim(obs.robot.position[1] - view, obs.robot.position[1] + view)
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "passive-safety shield", fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    plt.close(fig)
    out = Path(path)
    write_bytes_atomic(out, buf.getvalue())
    return out
