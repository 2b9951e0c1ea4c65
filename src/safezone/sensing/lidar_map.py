"""Lidar mapping with perfect tracking (``perception="lidar-map"``): an ablation.

The planner gets what the robot's lidar has made of the walls so far, exactly as under
``"lidar"`` (:class:`~safezone.sensing.lidar_perception.LidarPerception`: the same scans,
grid, structure seen to move and doors that may hide in walls, and the tracks it takes for
walls: classed static and never seen to move, those the shield too takes as walls, such as
a pillar seen for the first time, before the map holds it), but every object as perfect
perception gives it (:class:`~safezone.sensing.perfect.PerfectPerception`: true shapes,
positions, last-step velocities, classes and declared speeds, seen or not). The
difference between ``"perfect"`` and ``"lidar-map"`` is then what not knowing the walls
costs, and between ``"lidar-map"`` and ``"lidar"`` what tracking from scans costs; the
usual split of a perception stack's cost in robotics benchmarks ("oracle tracking").

It is ground truth given to the planner, so benchmarks record it as a perception of its own
(``perception = "lidar-map"``), never as lidar.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from safezone.sensing.lidar_perception import LidarPerception, taken_for_wall
from safezone.sensing.perfect import PerfectPerception
from safezone.types import Observation, RobotState
from safezone.world.motion import MotionState
from safezone.world.world import World

#: Added to the ids of the lidar's tracks taken for walls, to keep them apart from the true
#: objects' ids.
WALL_TRACK_IDS = 1_000_000


class LidarMapPerception(LidarPerception):
    """The lidar's map and the true objects (see the module docstring).

    Parameters are those of :class:`~safezone.sensing.lidar_perception.LidarPerception`;
    ``history`` is the number of past positions kept per object, as for
    :class:`~safezone.sensing.perfect.PerfectPerception`. The recorded steps
    (:attr:`steps`, with ``keep``) hold the lidar's scans and tracks, and the objects the
    planner had: the true ones, then the lidar's tracks taken for walls (their ids
    :data:`WALL_TRACK_IDS` on).
    """

    name = "lidar-map"

    def __init__(self, world: World, *args: Any, history: int = 8, **kwargs: Any):
        super().__init__(world, *args, **kwargs)
        self._truth = PerfectPerception(world, history=history)

    def observe(
        self, t: float, robot: RobotState, states: list[MotionState], dt: float
    ) -> Observation:
        """Scan and map as under lidar; the objects from the true scene."""
        mapped = super().observe(t, robot, states, dt)
        # (the lidar's ids apart from the true objects')
        walls = tuple(
            replace(o, id=o.id + WALL_TRACK_IDS) for o in mapped.objects if taken_for_wall(o)
        )
        objects = self._truth.observe(t, robot, states, dt).objects + walls
        if self.keep and self.steps:
            self.steps[-1] = replace(self.steps[-1], objects=objects)
        return replace(mapped, objects=objects)
