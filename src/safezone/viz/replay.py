"""``replay.html``: one self-contained page that plays an episode in a browser.

The episode's data is embedded as JSON and drawn on a canvas by a small script; nothing is
fetched from the network. Controls: play/pause, a time slider, the playback speed, toggles
for the safe zones, the predicted positions, the lidar, the known map and Q, and a panel
with the step's decision (mode, speed, planning time).
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from safezone.io import write_text_atomic
from safezone.sensing.lidar import Lidar, geometry_edges
from safezone.sim.episode import Episode

#: Coordinates are rounded to this many decimals (1 mm) and zones simplified by 1 cm.
_DECIMALS = 3
_SIMPLIFY = 0.01


def _rings(geom: shapely.Geometry) -> list[list[list[float]]]:
    """Exterior and hole rings of a polygonal geometry, as coordinate lists."""
    out = []
    for part in shapely.get_parts(geom):
        if not isinstance(part, shapely.Polygon) or part.is_empty:
            continue
        part = part.simplify(_SIMPLIFY)
        for ring in [part.exterior, *part.interiors]:
            out.append(np.round(np.asarray(ring.coords)[:-1], _DECIMALS).tolist())
    return out


def replay_data(ep: Episode, lidar: Lidar | None = None) -> dict[str, Any]:
    """The JSON-able content of the replay (one entry per step boundary).

    Under lidar perception (with the perception log kept) the lidar layer is the scan the
    robot had (its ranges, and its returns with the tracker's moving flag), the known map is
    the map it had at each step (``maps`` by version), and each frame lists its tracks (id,
    class, speed, outline); otherwise the lidar is a scan recomputed from the true scene and
    the known map is the true one (``scan_recorded`` tells which).
    """
    sc = ep.scenario
    w = sc.world
    log = ep.perception_log
    sensed = bool(log) and ep.lidar_angles is not None
    lidar = lidar or Lidar(beams=180)  # (the default range)
    stride = max(1, len(ep.lidar_angles) // 180) if sensed else 1  # type: ignore[arg-type]
    angles = np.asarray(ep.lidar_angles)[::stride] if sensed else lidar.angles()
    wall_edges = geometry_edges([w.walls])
    maps: dict[str, Any] = {}
    movable: dict[str, Any] = {}
    frames = []
    for k in range(len(ep.times)):
        objs = ep.object_positions[k]
        step = log[min(k, len(log) - 1)] if sensed else None
        if step is not None:
            scan = np.asarray(step.ranges)[::stride]
        else:
            polys = [
                w.shape_at(o, q)
                for o, q in zip(w.objects, objs, strict=True)
                if np.isfinite(q).all()
            ]
            edges = np.vstack([wall_edges, geometry_edges(polys)]) if polys else wall_edges
            scan = lidar.scan(ep.robot_positions[k], edges)
        f: dict[str, Any] = {
            "t": round(float(ep.times[k]), 4),
            "robot": np.round(ep.robot_positions[k], _DECIMALS).tolist(),
            "objects": [
                None if not np.isfinite(q).all() else np.round(q, _DECIMALS).tolist() for q in objs
            ],
            "lidar": np.round(scan, 2).tolist(),
        }
        if ep.robot_headings is not None:  # a robot with a heading: its body turns
            f["heading"] = round(float(ep.robot_headings[k]), 5)
        if step is not None and step.static_map is not None:
            v = str(step.static_map.version)
            if v not in maps:
                maps[v] = _rings(step.static_map.obstacles)
                # Its structure that may move (seen to move, or a wall end that may hide a
                # door): the place it may move in, and where it is or went.
                movable[v] = [
                    {"region": _rings(m.region), "source": _rings(m.source)}
                    for m in step.static_map.movable
                ]
            f["map_v"] = v
            f["tracks"] = [
                {
                    "id": int(o.id),
                    "kind": str(o.kind),
                    "speed": round(float(np.hypot(*o.velocity)), 3),
                    "ring": np.round(o.shape + o.position, _DECIMALS).tolist(),
                }
                for o in step.objects
            ]
            # The returns of the scan the robot had, each with whether the tracker took
            # it for a moving thing (the beams drawn are every ``stride``-th).
            res = step.result
            pick = res.beam % stride == 0
            f["returns"] = np.round(res.points[pick], 2).tolist()
            f["moving"] = [int(m) for m in res.moving[pick]]
        if k < ep.steps:
            f["mode"] = ep.modes[k]
            f["speed"] = round(float(np.hypot(*ep.robot_velocities[k + 1])), 3)
            f["plan_ms"] = round(float(ep.plan_ms[k]), 3)
            tgt = ep.targets[k]
            f["q"] = None if np.isnan(tgt).any() else np.round(tgt, _DECIMALS).tolist()
            info = ep.infos[k] if k < len(ep.infos) else {}
            f["predicted"] = [
                np.round(np.asarray(v), _DECIMALS).tolist()
                for v in (info.get("predicted") or {}).values()
            ]
            if k < len(ep.decisions):
                f["zones"] = [_rings(z) for z in ep.decisions[k].zones]
        frames.append(f)
    return {
        "scenario": sc.name,
        "planner": ep.planner,
        "seed": ep.seed,
        "perception": ep.perception,
        "outcome": str(ep.outcome),
        "end_time": ep.end_time,
        "dt": sc.dt,
        "bounds": list(w.bounds),
        "walls": _rings(w.static),
        "known_map": _rings(w.static_map().obstacles),
        "robot_shape": np.round(sc.robot.shape, _DECIMALS).tolist(),
        "goal": sc.goal.tolist(),
        "objects": [
            {"name": o.name, "kind": str(o.kind), "shape": np.round(o.shape, _DECIMALS).tolist()}
            for o in w.objects
        ],
        "lidar_angles": np.round(angles, 5).tolist(),
        # Whether the lidar layer is the robot's own recorded scan (lidar perception with its
        # log kept) or one recomputed from the true scene.
        "scan_recorded": sensed,
        "maps": maps,
        "movable": movable,
        "frames": frames,
    }


def write_replay(ep: Episode, path: str | Path) -> Path:
    """Write the self-contained ``replay.html`` of an episode."""
    data = json.dumps(replay_data(ep), separators=(",", ":"), allow_nan=False)
    template = (resources.files("safezone") / "viz" / "replay_template.html").read_text()
    html = template.replace("__DATA__", data.replace("</", "<\\/"))
    write_text_atomic(path, html)
    return Path(path)
