"""``orca``: the robot as an ORCA agent (van den Berg, Guy, Lin, Manocha 2011).

The velocity comes from RVO2, the authors' library, through its maintained binding
``pyrvo``. The robot is run as CrowdNav's ORCA policy runs it (Chen et al. 2019): each step
a simulation holds the robot and every observed object as agents with their observed
velocities, the others with a preferred velocity of zero (their goals are unknown), radii
grown by 0.01 m, and one RVO2 step gives the robot's new velocity. The robot's preferred
velocity points to the next vertex of the static shortest path at ``v_max``; on the last
segment it is CrowdNav's ``d / |d|`` if ``|d| > 1`` else ``d`` (in units of ``v_max``).

ORCA models agents as discs: each object is the disc around its polygon (the smallest
disc centred on its reference point), the robot the disc around its own shape. Walls are
RVO2 obstacles, exact polygons (counter-clockwise, holes clockwise, as RVO2 requires).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import shapely

from safezone.agents.rvo import OrcaParams, OrcaStepper, preferred_velocity
from safezone.control.base import register
from safezone.control.global_path import PathFollowingPlanner
from safezone.errors import SafezoneError
from safezone.geometry.shapes import max_radius
from safezone.types import Decision, DecisionMode, Observation, StaticMap
from safezone.world.world import map_walls


def _rings(geom: shapely.Geometry) -> list[list[tuple[float, float]]]:
    """RVO2 obstacle vertex lists of a polygonal geometry: exteriors counter-clockwise,
    holes clockwise (the free space inside a room is a "negative" obstacle)."""
    out: list[list[tuple[float, float]]] = []
    for poly in shapely.get_parts(geom):
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            continue
        poly = shapely.orient_polygons(poly, exterior_cw=False)
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            if len(xy) >= 2:
                out.append([(float(x), float(y)) for x, y in xy])
    return out


@register("orca", "ORCA (van den Berg et al. 2011) through RVO2, as CrowdNav runs it")
class OrcaPlanner(PathFollowingPlanner):
    """ORCA for the robot.

    Parameters
    ----------
    neighbor_dist
        Largest centre distance of agents taken into account, m.
    max_neighbors
        Largest number of agents taken into account.
    time_horizon
        Time for which velocities are safe with respect to other agents, s.
    time_horizon_obst
        Time for which velocities are safe with respect to walls, s.
    safety_space
        Added to every radius, m (CrowdNav: 0).
    others_max_speed
        Maximum speed given to the other agents, m/s (CrowdNav: 1).
    margin
        Wall clearance of the followed static path, m.
    """

    name = "orca"

    def __init__(
        self,
        neighbor_dist: float = 10.0,
        max_neighbors: int = 10,
        time_horizon: float = 5.0,
        time_horizon_obst: float = 5.0,
        safety_space: float = 0.0,
        others_max_speed: float = 1.0,
        margin: float = 0.02,
    ):
        for key, val in (
            ("neighbor_dist", neighbor_dist),
            ("time_horizon", time_horizon),
            ("time_horizon_obst", time_horizon_obst),
            ("others_max_speed", others_max_speed),
        ):
            if not np.isfinite(val) or val <= 0:
                raise SafezoneError(f"orca: {key} must be > 0, got {val}")
        if int(max_neighbors) < 0:
            raise SafezoneError(f"orca: max_neighbors must be >= 0, got {max_neighbors}")
        if not np.isfinite(safety_space) or safety_space < 0:
            raise SafezoneError(f"orca: safety_space must be >= 0 m, got {safety_space}")
        self.params = OrcaParams(
            float(neighbor_dist),
            int(max_neighbors),
            float(time_horizon),
            float(time_horizon_obst),
            float(safety_space),
            float(others_max_speed),
        )
        self.margin = float(margin)

    def config(self) -> dict[str, Any]:
        """See :class:`~safezone.control.base.Planner`."""
        return {**dataclasses.asdict(self.params), "margin": self.margin}

    def on_reset(self, static_map: StaticMap) -> None:
        """See :class:`~safezone.control.global_path.PathFollowingPlanner`."""
        self._build(static_map)

    def _build(self, static_map: StaticMap) -> None:
        walls = map_walls(static_map)
        self._sim = OrcaStepper(self.dt, self.params, _rings(walls))
        self._map_version = static_map.version

    def plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        if obs.static_map.version != self._map_version:
            self._build(obs.static_map)
        p = obs.robot.position
        found = self.target(obs)
        if isinstance(found, Decision):
            return found
        q, path = found
        final = bool(np.allclose(q, path[-1]))
        pref = preferred_velocity(p, q, self.robot.v_max, final)
        objs = obs.objects
        vel = self._sim.velocity(
            p,
            obs.robot.velocity,
            self.radius,
            self.robot.v_max,
            pref,
            np.array([o.position for o in objs]).reshape(-1, 2),
            np.array([o.velocity for o in objs]).reshape(-1, 2),
            np.array([max_radius(o.shape) for o in objs]),
        )
        return Decision(
            velocity=self.feasible(vel, obs),
            mode=DecisionMode.NORMAL,
            target=q,
            path=path,
            info={"preferred_velocity": pref.tolist()},
        )
