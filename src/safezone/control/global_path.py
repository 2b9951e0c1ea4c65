"""The static shortest path that local planners follow (a global plan, as in Nav2).

The baselines of the field (DWA, ORCA, social force) are local methods: they steer toward a
goal and would be trapped behind the first wall of a map. Each of them follows the exact
static shortest path instead, steering toward its next vertex, so that they are compared
with ``paper`` and ``safezone`` on their local behaviour, not on their lack of a map.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from safezone.control.base import planning_robot
from safezone.geometry.shapes import max_radius
from safezone.planning.geodesic import GeodesicMap, geodesic_map
from safezone.types import Decision, DecisionMode, Observation, RobotSpec, StaticMap

FloatArray = NDArray[np.float64]


class GlobalPath:
    """Exact shortest path to the goal, replanned when the static map changes.

    Parameters
    ----------
    margin
        Clearance kept from walls, m; when the robot stands closer to a wall than that
        (e.g. at its start), the exact configuration space is used instead.
    """

    def __init__(self, margin: float = 0.02):
        self.margin = float(margin)
        self._geo: GeodesicMap | None = None
        self._version = -1
        self.goal = np.zeros(2)
        self._shape = np.zeros((0, 2))
        self._map: StaticMap | None = None

    def reset(self, goal: ArrayLike, static_map: StaticMap, robot_shape: FloatArray) -> None:
        """Start an episode toward ``goal`` (m) on ``static_map`` for ``robot_shape``."""
        self.goal = np.asarray(goal, dtype=float).reshape(2)
        self._shape = np.asarray(robot_shape, dtype=float)
        self._map = static_map
        self._geo = geodesic_map(static_map, self._shape, self.margin)
        self._version = static_map.version

    @property
    def geodesics(self) -> GeodesicMap:
        """The geodesic map in use."""
        assert self._geo is not None, "reset() first"
        return self._geo

    def path(self, obs: Observation) -> FloatArray | None:
        """The shortest path ``(k, 2)`` from the robot to the goal (m), or None."""
        if self._geo is None or obs.static_map.version != self._version:
            self._geo = geodesic_map(obs.static_map, self._shape, self.margin)
            self._version = obs.static_map.version
        p = obs.robot.position
        path = self._geo.path(p, self.goal)
        if path is None and self.margin > 0:
            path = geodesic_map(obs.static_map, self._shape, 0.0).path(p, self.goal)
        return path

    def waypoint(self, obs: Observation) -> tuple[FloatArray | None, FloatArray | None]:
        """The next path vertex the robot does not stand on (m), and the path.

        Returns ``(None, path)`` at the goal and ``(None, None)`` when there is no path.
        """
        path = self.path(obs)
        if path is None:
            return None, None
        p = obs.robot.position
        ahead = path[1:][np.linalg.norm(path[1:] - p, axis=1) > 1e-9]
        return (ahead[0] if len(ahead) else None), path


class PathFollowingPlanner:
    """Base of the planners that follow the static path: ``reset`` and the common state.

    Subclasses set ``name`` and ``margin``, and may override :meth:`on_reset`.
    """

    name = "path-following"
    margin = 0.02

    def reset(
        self,
        goal: ArrayLike,
        static_map: StaticMap,
        robot: RobotSpec,
        dt: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        """See :class:`~safezone.control.base.Planner`."""
        self.goal = np.asarray(goal, dtype=float).reshape(2)
        self.robot = planning_robot(robot)
        self.dt = float(dt)
        self.radius = max_radius(robot.shape)
        self._global = GlobalPath(self.margin)
        self._global.reset(self.goal, static_map, robot.shape)
        self.on_reset(static_map)

    def on_reset(self, static_map: StaticMap) -> None:
        """Further set-up at the start of an episode."""

    def target(self, obs: Observation) -> tuple[FloatArray, FloatArray] | Decision:
        """The next path vertex and the path, or the decision when there is none to follow
        (``no_path``: the goal cannot be reached; ``at_goal``)."""
        q, path = self._global.waypoint(obs)
        stop = self.feasible(np.zeros(2), obs)
        if path is None:
            return Decision(velocity=stop, mode=DecisionMode.NO_PATH)
        if q is None:
            return Decision(velocity=stop, mode=DecisionMode.AT_GOAL, target=self.goal)
        return q, path

    def feasible(self, velocity: FloatArray, obs: Observation) -> FloatArray:
        """The command nearest to ``velocity`` within ``v_max`` and ``a_max`` (m/s): a
        planner's command is always one the robot can execute."""
        from safezone.control.base import limit_velocity

        v = np.asarray(velocity, dtype=float)
        if not np.all(np.isfinite(v)):
            v = np.zeros(2)
        return limit_velocity(v, obs.robot.velocity, self.robot.v_max, self.robot.a_max, self.dt)
