"""The explore mission (MODEL.md §9): frontier-based exploration, then the best route to B.

:class:`ExplorePlanner` wraps any planner. While frontiers are left it hands the inner
planner the reachable frontier with the shortest path as its goal (re-chosen whenever the
map is republished, when the robot gets there, or when it has made no progress towards it
for ``patience`` seconds); when none is left it hands it the mission's goal ``B``. While it
explores, :attr:`ExplorePlanner.exploring` is True, and the simulator does not count a pass
through ``B`` as the end of the episode.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import binary_dilation

from safezone.control.base import Planner
from safezone.mapping.frontiers import frontier_cells
from safezone.planning.geodesic import geodesic_map
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.types import Decision, Observation, RobotSpec, StaticMap

FloatArray = NDArray[np.float64]


class ExplorePlanner:
    """Explore first, then go to the goal (see the module docstring).

    Parameters
    ----------
    inner
        The planner that drives the robot to each goal.
    reach
        Distance at which a frontier target counts as reached, m.
    patience
        Time without getting closer to a target before it is given up, s.
    margin
        Clearance from walls of the robot's path to a frontier, m.
    min_frontier
        Smallest frontier region worth a trip, cells.
    """

    def __init__(
        self,
        inner: Planner,
        reach: float = 0.5,
        patience: float = 20.0,
        margin: float = 0.0,
        min_frontier: int = 3,
    ):
        self.inner = inner
        self.name = f"explore+{inner.name}"
        self.reach = float(reach)
        self.patience = float(patience)
        self.margin = float(margin)
        self.min_frontier = int(min_frontier)
        self.exploring = True

    def config(self) -> dict[str, Any]:
        """Parameters of this planner and of the inner one."""
        return {
            "mission": "explore",
            "reach": self.reach,
            "patience": self.patience,
            "margin": self.margin,
            "min_frontier": self.min_frontier,
            "inner": self.inner.name,
            **{f"inner.{k}": v for k, v in self.inner.config().items()},
        }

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
        self.robot = robot
        self.dt = float(dt)
        self.rng = rng
        self.exploring = True
        self.target: FloatArray | None = None
        self._given_up: list[FloatArray] = []
        self._version = -1
        self._best = np.inf
        self._since = 0.0
        self._map = static_map
        self.inner.reset(self.goal, static_map, robot, dt, rng)

    def _retarget(self, obs: Observation) -> None:
        smap = obs.static_map
        target = self._choose(smap, np.asarray(obs.robot.position, dtype=float))
        if target is None:
            self.exploring = False
            self.target = None
            self.inner.reset(self.goal, smap, self.robot, self.dt, self.rng)
            return
        if self.target is None or np.linalg.norm(target - self.target) > 1e-9:
            self.target = target
            self._best, self._since = np.inf, obs.time
            self.inner.reset(target, smap, self.robot, self.dt, self.rng)

    def _choose(self, smap: StaticMap, at: FloatArray) -> FloatArray | None:
        """The reachable frontier cell with the shortest path from ``at``, or None."""
        snap = smap.grid
        if snap is None:
            return None
        geo = geodesic_map(smap, self.robot.shape, self.margin)
        assert isinstance(geo, GridGeodesicMap)
        frontier = frontier_cells(snap, self.min_frontier)
        if not frontier.any():
            return None
        # Cells the robot can stand on within its own radius of a frontier cell.
        r = float(np.sqrt((self.robot.shape**2).sum(axis=1)).max())
        k = int(np.ceil((r + self.margin) / snap.cell)) + 1
        near = binary_dilation(frontier, np.ones((3, 3), bool), iterations=k)
        cand = near & geo.free_cells
        if not cand.any():
            return None
        dist = geo.to_goal(at).cell_dist
        rows, cols = np.nonzero(cand & np.isfinite(dist))
        if len(rows) == 0:
            return None
        xs, ys = snap.centres()
        pts = np.column_stack([xs[cols], ys[rows]])
        d = dist[rows, cols]
        for g in self._given_up:
            d = np.where(np.linalg.norm(pts - g, axis=1) < 2 * self.reach, np.inf, d)
        # Not where the robot already stands: it would see nothing new there.
        d = np.where(np.linalg.norm(pts - at, axis=1) < self.reach, np.inf, d)
        i = int(np.argmin(d))
        return pts[i] if np.isfinite(d[i]) else None

    def plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        if self.exploring:
            p = np.asarray(obs.robot.position, dtype=float)
            if self.target is not None:
                gap = float(np.linalg.norm(p - self.target))
                if gap < self.reach:
                    self._given_up.append(self.target)  # reached: never again
                    self.target = None
                elif gap < self._best - 0.05:
                    self._best, self._since = gap, obs.time
                elif obs.time - self._since > self.patience:
                    self._given_up.append(self.target)
                    self.target = None
            if self.target is None or obs.static_map.version != self._version:
                self._version = obs.static_map.version
                self._retarget(obs)
        dec = self.inner.plan(obs)
        dec.info["exploring"] = self.exploring
        if self.target is not None:
            dec.info["frontier_target"] = [round(float(v), 3) for v in self.target]
        return dec
