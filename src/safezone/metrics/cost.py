"""The paper's cost ``J`` (MODEL.md §8).

``J = sqrt( (T / T*)² + ( Σ_t dist(P_t, SP)² / |SP|² )² )``

with two readings made precise so that ``J = 1`` is exactly the physical limit:

* ``T`` is the time of arrival in steps, counted continuously (the simulator finds the exact
  instant inside the last step at which the robot comes within the goal tolerance).
* ``T*`` is the least such time: ``(|SP| − tol) / (v_max·dt)``, the shortest path driven at
  full speed until it enters the tolerance disc.

The sum runs over the robot's positions at the step boundaries ``t = 0..T`` and the point of
arrival. A robot that drives the exact shortest path at ``v_max`` gets ``J = 1``; any
slower or longer run gets more.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def point_to_polyline_distance(points: ArrayLike, polyline: ArrayLike) -> FloatArray:
    """Euclidean distance (m) from each point to a polyline (vectorised)."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    line = np.atleast_2d(np.asarray(polyline, dtype=float))
    if len(line) == 1:
        return np.linalg.norm(p - line[0], axis=1)
    a = line[:-1][None]
    ab = (line[1:] - line[:-1])[None]
    ap = p[:, None, :] - a
    denom = np.maximum((ab**2).sum(-1), 1e-300)
    s = np.clip((ap * ab).sum(-1) / denom, 0.0, 1.0)
    d = ap - s[..., None] * ab
    return np.sqrt((d**2).sum(-1)).min(axis=1)


def cost_j(
    positions: ArrayLike,
    arrival_time: float,
    dt: float,
    v_max: float,
    shortest_path: ArrayLike,
    goal_tolerance: float = 0.0,
) -> float:
    """The paper's cost of a successful run.

    Parameters
    ----------
    positions
        Robot positions at the step boundaries and the point of arrival, m.
    arrival_time
        Time the robot came within ``goal_tolerance`` of the goal, s.
    dt
        Step length, s.
    v_max
        Robot speed limit, m/s.
    shortest_path
        The shortest path from start to goal on the true static map ``(k, 2)``, m.
    goal_tolerance
        Success radius, m.

    Returns
    -------
    float
        ``J >= 1`` (``nan`` when the shortest path is shorter than the tolerance).
    """
    sp = np.asarray(shortest_path, dtype=float)
    length = float(np.linalg.norm(np.diff(sp, axis=0), axis=1).sum())
    t_star = (length - goal_tolerance) / (v_max * dt)
    if length <= 0 or t_star <= 0:
        return float("nan")
    t = arrival_time / dt
    dev = point_to_polyline_distance(positions, sp)
    return float(np.hypot(t / t_star, float((dev**2).sum()) / length**2))
