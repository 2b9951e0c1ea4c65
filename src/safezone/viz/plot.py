"""A still plot of an episode and an animated GIF of it (matplotlib Agg + Pillow)."""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon as MplPolygon
from PIL import Image

from safezone.io import write_bytes_atomic
from safezone.sim.episode import Episode

KIND_COLOURS = {"static": "#7f7f7f", "deterministic": "#1f77b4", "nondeterministic": "#d62728"}
ROBOT_COLOUR = "#2ca02c"
ZONE_COLOURS = ("#ff7f0e", "#ffbb78")  # step-1 zone, horizon zone
MODE_COLOURS = {
    "normal": "#2ca02c",
    "follow_path": "#2ca02c",
    "skip_zone": "#ff7f0e",
    "least_probability": "#d62728",
    "evade": "#9467bd",
    "brake": "#8c564b",
    "no_path": "#7f7f7f",
}


def _zone_paths(geom: shapely.Geometry) -> list[np.ndarray]:
    """Exterior rings of the polygon parts of a zone geometry."""
    out = []
    for part in shapely.get_parts(geom):
        for poly in shapely.get_parts(part):
            if isinstance(poly, shapely.Polygon) and not poly.is_empty:
                out.append(np.asarray(poly.exterior.coords))
    return out


def _draw_decision(ax: Axes, dec: object, step_target: np.ndarray | None) -> list[object]:
    """Zones (horizon zone lighter, under), predicted positions and Q of one decision."""
    from matplotlib.collections import PolyCollection

    artists: list[object] = []
    zones = list(getattr(dec, "zones", []) or [])
    for geom, col, alpha in reversed(list(zip(zones, ZONE_COLOURS, (0.45, 0.2), strict=False))):
        paths = _zone_paths(geom)
        if paths:
            pc = PolyCollection(paths, facecolors=col, edgecolors="none", alpha=alpha, zorder=2)
            ax.add_collection(pc)
            artists.append(pc)
    for pts in (getattr(dec, "info", {}) or {}).get("predicted", {}).values():
        p = np.asarray(pts)
        (ln,) = ax.plot(p[:, 0], p[:, 1], ".", color="#d62728", ms=3, alpha=0.8, zorder=3)
        artists.append(ln)
    if step_target is not None and not np.isnan(step_target).any():
        (qm,) = ax.plot(
            [step_target[0]], [step_target[1]], "x", color="purple", ms=8, mew=2, zorder=7
        )
        artists.append(qm)
    return artists


def _draw_perception(ax: Axes, step: object) -> list[object]:
    """What the robot perceived at one step (lidar perception): the known map (hatched),
    its structure that may move (orange: seen to move, or wall ends that may hide a door),
    the scan's returns and each track's shape,
    outlined in its class's colour."""
    from matplotlib.collections import PolyCollection

    artists: list[object] = []
    smap = getattr(step, "static_map", None)
    if smap is not None and not smap.obstacles.is_empty:
        rings = _zone_paths(smap.obstacles)
        pc = PolyCollection(
            rings, facecolors="#c7c7e8", edgecolors="#5b5ba8", lw=0.4, alpha=0.6, zorder=1
        )
        ax.add_collection(pc)
        artists.append(pc)
    if smap is not None:
        # Structure that may move: where it is or went (the source, orange: a wall's end)
        # and the place it may move in, which the shield keeps the robot slow in (hatched).
        for m in smap.movable:
            for geom, kw in (
                (m.region, {"facecolors": "none", "hatch": "////", "lw": 0.6}),
                (m.source, {"facecolors": "#ff7f0e", "lw": 0.4, "alpha": 0.8}),
            ):
                pc = PolyCollection(_zone_paths(geom), edgecolors="#ff7f0e", zorder=2, **kw)
                ax.add_collection(pc)
                artists.append(pc)
    res = getattr(step, "result", None)
    if res is not None and len(res.points):
        moving = res.moving
        artists.append(ax.scatter(*res.points[~moving].T, s=1.5, c="#1f9bcf", lw=0, zorder=3))
        if moving.any():
            artists.append(ax.scatter(*res.points[moving].T, s=2.5, c="#d62728", lw=0, zorder=3))
    for o in getattr(step, "objects", ()):
        patch = MplPolygon(
            o.shape + o.position,
            closed=True,
            fill=False,
            ec=KIND_COLOURS[str(o.kind)],
            lw=1.2,
            ls="--",
            zorder=4,
        )
        ax.add_patch(patch)
        artists.append(patch)
    return artists


def _draw_geometry(ax: Axes, geom: shapely.Geometry, **kw: object) -> None:
    for part in shapely.get_parts(geom):
        if isinstance(part, shapely.Polygon) and not part.is_empty:
            ax.add_patch(MplPolygon(np.asarray(part.exterior.coords), closed=True, **kw))
            for hole in part.interiors:
                ax.add_patch(
                    MplPolygon(np.asarray(hole.coords), closed=True, fc="white", ec="none")
                )


def _base(ep: Episode, ax: Axes) -> None:
    sc = ep.scenario
    xmin, ymin, xmax, ymax = sc.world.bounds
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.add_patch(
        MplPolygon(
            [[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], fill=False, ec="black", lw=1.0
        )
    )
    _draw_geometry(ax, sc.world.static, fc="#555555", ec="#333333", lw=0.5)
    ax.plot(*sc.start, marker="o", color=ROBOT_COLOUR, ms=7, label="start", zorder=5)
    ax.plot(*sc.goal, marker="*", color="gold", mec="black", ms=14, label="goal", zorder=5)


def plot_episode(
    ep: Episode, path: str | Path | None = None, title: str | None = None
) -> plt.Figure:
    """Map, objects (where they ended, with their tracks), the robot's path and the
    shortest path on the true static map; under lidar perception also what the robot knew
    at the last step (its map, scan and tracks).

    Parameters
    ----------
    ep
        The episode.
    path
        Where to save a PNG (None: do not save).
    title
        Figure title (default: scenario, planner, outcome).
    """
    from safezone.metrics.summary import shortest_path

    sc = ep.scenario
    fig, ax = plt.subplots(figsize=_figsize(sc.world.bounds), dpi=110)
    _base(ep, ax)
    k_end = len(ep.times) - 1
    for i, o in enumerate(sc.world.objects):
        col = KIND_COLOURS[str(o.kind)]
        track = ep.object_positions[:, i]
        ax.plot(track[:, 0], track[:, 1], color=col, lw=0.8, alpha=0.5)
        if not np.isfinite(track[k_end]).all():
            continue  # absent at the end (a pedestrian who left)
        ax.add_patch(
            MplPolygon(o.shape + track[k_end], closed=True, fc=col, ec="black", lw=0.5, alpha=0.8)
        )
    sp = shortest_path(ep)
    if sp is not None:
        ax.plot(sp[:, 0], sp[:, 1], "--", color="black", lw=1.2, label="shortest path (static)")
    rp = ep.robot_positions
    ax.plot(rp[:, 0], rp[:, 1], "-", color=ROBOT_COLOUR, lw=2.0, label="robot path")
    ax.add_patch(
        MplPolygon(ep.robot_body(len(rp) - 1), closed=True, fc=ROBOT_COLOUR, ec="black", lw=0.8)
    )
    for kind, col in KIND_COLOURS.items():
        if any(str(o.kind) == kind for o in sc.world.objects):
            ax.plot([], [], "s", color=col, label=kind)
    if ep.perception_log:
        _draw_perception(ax, ep.perception_log[-1])
        ax.fill([], [], fc="#c7c7e8", ec="#5b5ba8", label="known map (last step)")
        ax.plot([], [], ".", color="#1f9bcf", label="lidar returns (red: moving)")
        ax.plot([], [], "--", color="black", label="tracks (colour: class)")
        if ep.perception_log[-1].static_map.movable:
            ax.fill([], [], fc="none", ec="#ff7f0e", hatch="////", label="structure that may move")
    if ep.decisions:
        k = len(ep.decisions) - 1
        _draw_decision(ax, ep.decisions[k], ep.targets[k])
        if any(d.zones for d in ep.decisions):
            ax.fill([], [], color=ZONE_COLOURS[0], alpha=0.45, label="safe zones (last step)")
            ax.plot([], [], "x", color="purple", label="Q (last step)")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)
    modes = ", ".join(f"{m} {ep.modes.count(m)}" for m in dict.fromkeys(ep.modes))
    head = f"{sc.name} · {ep.planner} · {ep.outcome} at {ep.end_time:.2f} s"
    ax.set_title(title or f"{head}\nsteps by mode: {modes}", fontsize=9)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: float | None = None) -> None:
    """Save ``fig`` as a PNG atomically and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    write_bytes_atomic(path, buf.getvalue())


def _figsize(bounds: tuple[float, float, float, float]) -> tuple[float, float]:
    w = bounds[2] - bounds[0]
    h = bounds[3] - bounds[1]
    s = 7.0 / max(w, h)
    return (max(4.0, w * s + 1.2), max(3.5, h * s + 0.8))


def animate_episode(
    ep: Episode,
    path: str | Path,
    max_frames: int = 150,
    fps: int = 8,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Write an animated GIF of the episode.

    Parameters
    ----------
    ep
        The episode.
    path
        Output ``.gif`` path.
    max_frames
        At most this many frames (steps are subsampled evenly).
    fps
        Frames per second of the GIF.
    progress
        Called with (frames done, total).

    Returns
    -------
    int
        Number of frames written.
    """
    sc = ep.scenario
    n = len(ep.times)
    idx = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
    fig, ax = plt.subplots(figsize=_figsize(sc.world.bounds), dpi=80)
    _base(ep, ax)
    obj_patches = []
    for o in sc.world.objects:
        patch = MplPolygon(
            o.shape, closed=True, fc=KIND_COLOURS[str(o.kind)], ec="black", lw=0.5, alpha=0.85
        )
        ax.add_patch(patch)
        obj_patches.append(patch)
    robot = MplPolygon(sc.robot.shape, closed=True, fc=ROBOT_COLOUR, ec="black", lw=0.8, zorder=6)
    ax.add_patch(robot)
    # A robot with a heading: a line from its reference point the way it faces.
    arrow = 1.5 * float(np.hypot(*sc.robot.shape.T).max())
    (nose,) = ax.plot([], [], "-", color="black", lw=1.5, zorder=7)
    (trail,) = ax.plot([], [], "-", color=ROBOT_COLOUR, lw=1.5)
    title = ax.set_title("", fontsize=9)
    transient: list[object] = []
    fig.tight_layout()
    frames: list[Image.Image] = []
    for j, k in enumerate(idx):
        for patch, o, q in zip(obj_patches, sc.world.objects, ep.object_positions[k], strict=True):
            here = bool(np.isfinite(q).all())
            patch.set_visible(here)
            if here:
                patch.set_xy(o.shape + q)
        robot.set_xy(ep.robot_body(k))
        if ep.robot_headings is not None:
            p, th = ep.robot_positions[k], ep.robot_headings[k]
            nose.set_data([p[0], p[0] + arrow * np.cos(th)], [p[1], p[1] + arrow * np.sin(th)])
        trail.set_data(ep.robot_positions[: k + 1, 0], ep.robot_positions[: k + 1, 1])
        for a in transient:
            a.remove()  # type: ignore[attr-defined]
        transient = []
        if k < len(ep.perception_log):
            transient.extend(_draw_perception(ax, ep.perception_log[k]))
        if k < ep.steps:
            dec = ep.decisions[k] if k < len(ep.decisions) else None
            if dec is not None:
                transient.extend(_draw_decision(ax, dec, ep.targets[k]))
            elif not np.isnan(ep.targets[k]).any():
                transient.extend(_draw_decision(ax, object(), ep.targets[k]))
        mode = ep.modes[k] if k < ep.steps else str(ep.outcome)
        title.set_color(MODE_COLOURS.get(mode, "black"))
        title.set_text(f"{sc.name} · {ep.planner} · t = {ep.times[k]:.2f} s · {mode}")
        fig.canvas.draw()
        buf = np.asarray(fig.canvas.buffer_rgba())[..., :3]
        frames.append(
            Image.fromarray(buf.copy()).quantize(colors=64, method=Image.Quantize.MEDIANCUT)
        )
        if progress is not None:
            progress(j + 1, len(idx))
    plt.close(fig)
    tmp = Path(str(path) + ".tmp.gif")
    frames[0].save(tmp, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    tmp.replace(path)
    return len(frames)
