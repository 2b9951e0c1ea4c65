"""The per-episode summary (``summary.json`` and one benchmark row)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import shapely

from safezone.kinematics import body_at
from safezone.metrics.cost import cost_j
from safezone.planning.bounded_geodesic import bounded_exact_path
from safezone.planning.geodesic import geodesic_map
from safezone.scenario.scenario import large_grid
from safezone.sim.episode import Episode, Outcome

#: The fault accounting of the first contact (None without a collision): see
#: :mod:`safezone.sim.fault`.
FAULT_FIELDS = (
    "at_fault",
    "robot_speed_at_contact_mps",
    "object_speed_at_contact_mps",
    "object_max_speed_mps",
    "object_over_speed",
    "appeared_in_contact",
)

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
    *FAULT_FIELDS,
    "steps",
    "time_s",
    "path_length_m",
    "shortest_path_m",
    "shortest_path_exact",
    "cost_J",
    "min_clearance_m",
    "discomfort_s",
    "plan_ms_median",
    "plan_ms_p99",
    "plan_cpu_ms_median",
    "plan_cpu_ms_p99",
    "shielded_steps",
    "invalid_commands",
    "max_speeds",
    "kinematics",
)


#: Closer than this to a person counts as discomfort (CrowdNav's ``discomfort_dist``), m.
DISCOMFORT_DIST = 0.2


def distances(ep: Episode) -> tuple[np.ndarray, np.ndarray]:
    """Distances (m) between the robot's true shape and the walls, ``(T+1,)``, and each
    object, ``(T+1, N)``, at the step boundaries (inf while an object is absent)."""
    sc = ep.scenario
    world = sc.world
    n = len(ep.times)
    if ep.robot_headings is None:
        robots = shapely.polygons(sc.robot.shape[None] + ep.robot_positions[:, None, :])
    else:  # a robot with a heading: its body turned
        poses = np.column_stack([ep.robot_positions, ep.robot_headings])
        robots = shapely.polygons(body_at(sc.robot.shape, poses))
    walls = np.full(n, np.inf)
    if not world.walls.is_empty:
        walls = shapely.distance(world.walls, robots)
    objs = np.full((n, len(world.objects)), np.inf)
    for i, o in enumerate(world.objects):
        q = ep.object_positions[:, i]
        here = np.isfinite(q).all(axis=1)  # absent objects (NaN) are not near anything
        if here.any():
            polys = shapely.polygons(o.shape[None] + q[here, None, :])
            objs[here, i] = shapely.distance(polys, robots[here])
    return walls, objs


def min_clearance(ep: Episode, dists: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """Smallest distance (m) between the robot's true shape and any object or wall, over
    the step boundaries of the episode (0 at a collision); ``dists``: :func:`distances`
    if already computed."""
    walls, objs = distances(ep) if dists is None else dists
    best = np.minimum(walls, objs.min(axis=1)) if objs.size else walls
    out = float(best.min()) if len(best) else float("inf")
    return 0.0 if ep.outcome == Outcome.COLLISION else out


def discomfort_time(ep: Episode, objs: np.ndarray | None = None) -> float:
    """Time (s) the robot spent closer than :data:`DISCOMFORT_DIST` to a person (a
    non-deterministic object), counted by step: CrowdNav's discomfort."""
    if objs is None:
        objs = distances(ep)[1]
    people = [
        i for i, o in enumerate(ep.scenario.world.objects) if str(o.kind) == "nondeterministic"
    ]
    if not people or len(objs) < 2:
        return 0.0
    near = objs[1:, people].min(axis=1) < DISCOMFORT_DIST
    return float(near.sum() * ep.scenario.dt)


def shortest_path(ep: Episode) -> np.ndarray | None:
    """The reference shortest path from start to goal on the true static map (m), or None
    (see :func:`reference_path`)."""
    return reference_path(ep)[0]


def reference_path(ep: Episode) -> tuple[np.ndarray | None, bool | None]:
    """The shortest path from start to goal on the true static map (m) and whether it is
    exact (False: an upper bound).

    Exact: the visibility graph of the exact configuration space. On a large grid
    (:func:`~safezone.scenario.scenario.large_grid`), whose whole graph takes minutes, the
    path of the planners' grid distance field (pulled tight with the exact visibility test,
    for the robot's circumscribed disc: collision-free, so an upper bound, 1.1 % above the
    geodesic on ``lak303d``, 7.4 % on ``maze512-4-0`` problem 119) bounds where the
    geodesic can be, and the graph is built on the map cut to that ellipse alone
    (:func:`~safezone.planning.bounded_geodesic.bounded_exact_path`); the upper bound is
    returned, as not exact, only when that cut map is too large.
    """
    sc = ep.scenario
    snap = large_grid(sc)
    static = sc.world.static_map()
    if snap is None:
        path = geodesic_map(static, sc.robot.shape).path(sc.start, sc.goal)
        return path, None if path is None else True
    # (the map perfect perception hands the planners, cached alike)
    upper = geodesic_map(dataclasses.replace(static, grid=snap), sc.robot.shape).path(
        sc.start, sc.goal
    )
    if upper is None:
        return None, None
    bound = float(np.linalg.norm(np.diff(upper, axis=0), axis=1).sum())
    exact = bounded_exact_path(static, sc.robot.shape, sc.start, sc.goal, bound)
    return (upper, False) if exact is None else (exact, True)


def summarize(ep: Episode) -> dict[str, Any]:
    """The metrics of an episode, JSON-able (see :data:`SUMMARY_FIELDS`)."""
    sc = ep.scenario
    k = ep.steps
    pos = np.vstack([ep.robot_positions[:k], ep.end_position()[None]]) if k else ep.robot_positions
    seg = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    if ep.robot_twists is not None and k:
        # Along arcs: each step's length is |v|·dt (the last one up to the end time).
        seg = np.abs(ep.robot_twists[1 : k + 1, 0]) * sc.dt
        seg[-1] *= (ep.end_time - ep.times[k - 1]) / sc.dt
    sp, sp_exact = reference_path(ep)
    sp_len = None if sp is None else float(np.linalg.norm(np.diff(sp, axis=0), axis=1).sum())
    success = ep.outcome == Outcome.SUCCESS
    j = None
    if success and sp is not None:
        val = cost_j(pos, ep.end_time, sc.dt, sc.robot.v_max, sp, sc.goal_tolerance)
        j = None if not np.isfinite(val) else val
    ms, cpu = ep.plan_ms, ep.plan_cpu_ms
    dists = distances(ep)
    c = ep.contact
    return {
        "scenario": sc.name,
        "planner": ep.planner,
        "seed": ep.seed,
        "perception": ep.perception,
        "success": success,
        "collision": ep.outcome == Outcome.COLLISION,
        "timeout": ep.outcome == Outcome.TIMEOUT,
        "collided_with": ep.collided_with,
        # Fault accounting of the first contact (None without a collision); see
        # safezone.sim.fault.
        "at_fault": None if c is None else c.at_fault,
        "robot_speed_at_contact_mps": None if c is None else c.robot_speed,
        "object_speed_at_contact_mps": None if c is None else c.object_speed,
        "object_max_speed_mps": None if c is None else c.object_max_speed,
        "object_over_speed": None if c is None else c.over_speed,
        "appeared_in_contact": None if c is None else c.appeared_in_contact,
        "steps": k,
        "time_s": ep.end_time,
        "path_length_m": float(seg.sum()),
        "shortest_path_m": sp_len,
        # True: exact; False: an upper bound (a cluttered grid map; see reference_path).
        "shortest_path_exact": sp_exact,
        "cost_J": j,
        "min_clearance_m": min_clearance(ep, dists),
        "discomfort_s": discomfort_time(ep, dists[1]),
        "plan_ms_median": float(np.median(ms)) if len(ms) else 0.0,
        "plan_ms_p99": float(np.percentile(ms, 99)) if len(ms) else 0.0,
        "plan_cpu_ms_median": float(np.median(cpu)) if len(cpu) else 0.0,
        "plan_cpu_ms_p99": float(np.percentile(cpu, 99)) if len(cpu) else 0.0,
        "shielded_steps": int(sum(bool(i.get("shielded")) for i in ep.infos)),
        # Steps whose command was not a number (the planner failed; the robot braked).
        "invalid_commands": int(sum(bool(i.get("invalid_command")) for i in ep.infos)),
        "max_speeds": dict(sc.max_speeds),
        "kinematics": sc.robot.kinematics.model,
        "planner_config": ep.planner_config,
    }
