"""The per-episode summary (``summary.json`` and one benchmark row)."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from safezone.metrics.cost import cost_j
from safezone.planning.geodesic import geodesic_map
from safezone.sim.episode import Episode, Outcome

#: Fields every summary holds, in order.
SUMMARY_FIELDS = (
    "scenario",
    "planner",
    "seed",
    "perception",
    "success",
    "collision",
    "timeout",
    "collided_with",
    "steps",
    "time_s",
    "path_length_m",
    "shortest_path_m",
    "cost_J",
    "min_clearance_m",
    "plan_ms_median",
    "plan_ms_p99",
)


def min_clearance(ep: Episode) -> float:
    """Smallest distance (m) between the robot's true shape and any object or wall, over
    the step boundaries of the episode (0 at a collision)."""
    sc = ep.scenario
    world = sc.world
    shape = sc.robot.shape
    n = len(ep.times)
    robots = shapely.polygons(shape[None] + ep.robot_positions[:, None, :])
    best = np.full(n, np.inf)
    walls = world.walls
    if not walls.is_empty:
        best = np.minimum(best, shapely.distance(walls, robots))
    for i, o in enumerate(world.objects):
        objs = shapely.polygons(o.shape[None] + ep.object_positions[:, i, None, :])
        best = np.minimum(best, shapely.distance(objs, robots))
    out = float(best.min()) if n else float("inf")
    return 0.0 if ep.outcome == Outcome.COLLISION else out


def shortest_path(ep: Episode) -> np.ndarray | None:
    """The exact shortest path from start to goal on the true static map (m), or None."""
    sc = ep.scenario
    return geodesic_map(sc.world.static_map(), sc.robot.shape).path(sc.start, sc.goal)


def summarize(ep: Episode) -> dict[str, Any]:
    """The metrics of an episode, JSON-able (see :data:`SUMMARY_FIELDS`)."""
    sc = ep.scenario
    k = ep.steps
    pos = np.vstack([ep.robot_positions[:k], ep.end_position()[None]]) if k else ep.robot_positions
    seg = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    sp = shortest_path(ep)
    sp_len = None if sp is None else float(np.linalg.norm(np.diff(sp, axis=0), axis=1).sum())
    success = ep.outcome == Outcome.SUCCESS
    j = None
    if success and sp is not None:
        val = cost_j(pos, ep.end_time, sc.dt, sc.robot.v_max, sp, sc.goal_tolerance)
        j = None if not np.isfinite(val) else val
    ms = ep.plan_ms
    return {
        "scenario": sc.name,
        "planner": ep.planner,
        "seed": ep.seed,
        "perception": ep.perception,
        "success": success,
        "collision": ep.outcome == Outcome.COLLISION,
        "timeout": ep.outcome == Outcome.TIMEOUT,
        "collided_with": ep.collided_with,
        "steps": k,
        "time_s": ep.end_time,
        "path_length_m": float(seg.sum()),
        "shortest_path_m": sp_len,
        "cost_J": j,
        "min_clearance_m": min_clearance(ep),
        "plan_ms_median": float(np.median(ms)) if len(ms) else 0.0,
        "plan_ms_p99": float(np.percentile(ms, 99)) if len(ms) else 0.0,
        "planner_config": ep.planner_config,
    }
