"""Perfect perception: the true shapes and observed states of every object, never their
future. Benchmarks record when it is used (``perception = "perfect"``)."""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np
from numpy.typing import NDArray

from safezone.mapping.occupancy import GridSnapshot
from safezone.types import Observation, RobotState, StaticMap, TrackedObject
from safezone.world.motion import MotionState
from safezone.world.world import World

FloatArray = NDArray[np.float64]


class PerfectPerception:
    """Hands the planner the true shapes, positions, last-step velocities and kinds.

    Parameters
    ----------
    world
        The simulated world (read-only here).
    history
        Number of past positions kept per object (the paper's ``H``).
    grid
        The map's grid, fully observed, for a large map
        (:func:`~safezone.scenario.scenario.large_grid`): planners then take their shortest
        paths from its distance field (seconds to build) rather than from the exact
        visibility graph; their wall tests stay exact.
    """

    name = "perfect"

    def __init__(self, world: World, history: int = 8, grid: GridSnapshot | None = None):
        self.world = world
        self.history = history
        self._hist: list[deque[FloatArray]] = [deque(maxlen=history) for _ in world.objects]
        self._max_speed = [0.0 for _ in world.objects]
        self.static_map: StaticMap = world.static_map()
        if grid is not None:
            self.static_map = dataclasses.replace(self.static_map, grid=grid)

    def observe(
        self, t: float, robot: RobotState, states: list[MotionState], dt: float
    ) -> Observation:
        """The observation at time ``t`` (s) from the objects' current states."""
        objs = []
        for o, s, h in zip(self.world.objects, states, self._hist, strict=True):
            if not s.present:
                h.clear()  # a pedestrian who left and came back is a new sighting
                continue
            h.append(s.position.copy())
            vel = s.speed * np.array([np.cos(s.heading), np.sin(s.heading)])
            self._max_speed[o.id] = max(self._max_speed[o.id], float(s.speed))
            objs.append(
                TrackedObject(
                    id=o.id,
                    shape=o.shape,
                    position=s.position.copy(),
                    velocity=vel,
                    kind=o.kind,
                    history=np.array(h),
                    max_speed=self._max_speed[o.id],
                    speed_limit=o.max_speed,
                )
            )
        return Observation(time=t, robot=robot, objects=tuple(objs), static_map=self.static_map)
