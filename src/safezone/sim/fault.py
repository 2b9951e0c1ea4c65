"""Fault accounting: was the robot to blame for a collision?

Passive safety (see :mod:`safezone.control.shield`) promises only that the robot is not
*moving* when something touches it, and only against objects that keep to their declared
maximum speeds (:mod:`safezone.world.speed_limits`). So every collision is recorded with:

* the robot's speed over the step of the first contact (its velocity is constant within a
  step), and whether it was moving (faster than :data:`AT_FAULT_SPEED`);
* the object's speed over that step and its declared maximum; whether it exceeded it;
* whether the object *appeared in contact*: it entered the scene (or came back into it)
  so near the robot that no robot could have stopped in time, namely within its reach of
  the robot's braking path, ``u·(dt + T_stop) + D_stop`` (``u`` its declared speed,
  ``T_stop`` and ``D_stop`` the time and distance the robot needs to stop from its speed
  then; 0 with unlimited acceleration, so ``u·dt``: its one-step reach), and the contact
  came before the robot could have stopped.

The robot is **at fault** when it was moving, the object kept to its bound, and the object
did not appear in contact. A wall is an object of speed 0.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.control.shield import stopping
from safezone.kinematics.arcs import body_at
from safezone.world.speed_limits import exceeds

FloatArray = NDArray[np.float64]

#: Faster than this (m/s) at contact, the robot was moving.
AT_FAULT_SPEED = 0.05


@dataclass(frozen=True)
class Contact:
    """The first contact of an episode, for fault accounting.

    Attributes
    ----------
    robot_speed
        Robot speed over the step of the contact, m/s.
    object_speed
        The object's speed over that step, m/s (0 for a wall).
    object_max_speed
        Its declared maximum speed, m/s.
    over_speed
        Whether ``object_speed`` exceeded ``object_max_speed``.
    appeared_in_contact
        Whether the object appeared within its reach of the robot's braking path just
        before (see the module).
    """

    robot_speed: float
    object_speed: float
    object_max_speed: float
    over_speed: bool
    appeared_in_contact: bool

    @property
    def moving(self) -> bool:
        """Whether the robot was moving at the contact."""
        return self.robot_speed > AT_FAULT_SPEED

    @property
    def at_fault(self) -> bool:
        """Whether the robot is to blame (see the module)."""
        return self.moving and not self.over_speed and not self.appeared_in_contact

    def to_dict(self) -> dict[str, Any]:
        """JSON-able fields, with ``at_fault``."""
        return {**asdict(self), "at_fault": self.at_fault}


class FaultLog:
    """Watches an episode's objects appear, to account for a collision when it happens.

    Parameters
    ----------
    shapes
        Body-frame polygon of each object, m.
    max_speeds
        Declared maximum speed of each object, m/s.
    robot_shape
        The robot's body-frame polygon, m.
    a_max
        Robot acceleration limit, m/s² (inf: none).
    dt
        Step, s.
    """

    def __init__(
        self,
        shapes: list[FloatArray],
        max_speeds: list[float],
        robot_shape: FloatArray,
        a_max: float,
        dt: float,
    ):
        self.shapes = shapes
        self.max_speeds = [float(u) for u in max_speeds]
        self.robot_shape = np.asarray(robot_shape, dtype=float)
        self.a_max = float(a_max)
        self.dt = float(dt)
        self._present = [False] * len(shapes)
        # Object index → (step of its latest appearance, whether it was within reach then,
        # the time the robot needed to stop then, s).
        self._appeared: dict[int, tuple[int, bool, float]] = {}

    def observe(
        self,
        k: int,
        robot_position: FloatArray,
        robot_speed: float,
        states: list,  # type: ignore[type-arg]
        heading: float = 0.0,
    ) -> None:
        """Record the objects present at step boundary ``k`` that were absent before
        (the robot's body turned by ``heading``, rad)."""
        new = [i for i, s in enumerate(states) if s.present and not self._present[i]]
        self._present = [bool(s.present) for s in states]
        if not new:
            return
        t_stop, d_stop = stopping(robot_speed, self.a_max, self.dt)
        robot = shapely.Polygon(body_at(self.robot_shape, np.array([*robot_position, heading])))
        polys = [shapely.Polygon(self.shapes[i] + states[i].position) for i in new]
        gaps = shapely.distance(robot, np.array(polys, dtype=object))
        for i, gap in zip(new, gaps, strict=True):
            reach = self.max_speeds[i] * (self.dt + t_stop) + d_stop
            self._appeared[i] = (k, bool(gap <= reach), t_stop)

    def contact(
        self,
        k: int,
        index: int,
        robot_velocity: FloatArray,
        q0: FloatArray | None,
        q1: FloatArray | None,
    ) -> Contact:
        """The :class:`Contact` of a collision during step ``k`` with object ``index``
        (-1: a wall) that moved from ``q0`` to ``q1`` (m) over the step."""
        v_r = float(np.hypot(*robot_velocity))
        if index < 0:
            return Contact(v_r, 0.0, 0.0, False, False)
        speed = 0.0 if q0 is None or q1 is None else float(np.hypot(*(q1 - q0))) / self.dt
        u = self.max_speeds[index]
        app = self._appeared.get(index)
        near = False
        if app is not None:
            k_app, within, t_stop = app
            near = within and (k - k_app) * self.dt <= t_stop + self.dt + 1e-9
        return Contact(v_r, speed, u, exceeds(speed, u), near)
