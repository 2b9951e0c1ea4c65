"""The record of one episode: every step's true states, decision and planning time."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from safezone.scenario.scenario import Scenario

FloatArray = NDArray[np.float64]


class Outcome(StrEnum):
    """How an episode ended."""

    SUCCESS = "success"
    COLLISION = "collision"
    TIMEOUT = "timeout"


@dataclass
class Episode:
    """Everything that happened in one episode.

    Arrays are indexed by step boundary ``k = 0..T`` (positions) or by step ``k = 0..T-1``
    (decisions). Positions are m, velocities m/s, times s, planning times ms.

    ``plan_ms`` is the wall time of each ``plan()`` call; ``plan_cpu_ms`` the CPU time of
    the calling thread over the same call, which leaves out whatever the machine did
    meanwhile (other processes, or a virtual machine's host taking the core: "steal"),
    so it is the one to compare across runs on a shared machine.

    Attributes
    ----------
    end_time
        Time the episode ended, s: the exact instant of arrival or first contact inside the
        last step, or the time limit.
    collided_with
        Name of what the robot hit (an object's name or ``"wall"``), if anything.
    contact
        The first contact's fault accounting (:class:`~safezone.sim.fault.Contact`), if
        the episode ended in a collision.
    perception_log
        Under lidar perception with decisions kept: each step's
        :class:`~safezone.sensing.lidar_perception.StepPerception` (scan, map, tracks).
    lidar_angles
        The beam directions of those scans, rad.
    robot_headings, robot_twists, twist_commands
        For a robot with a heading (non-holonomic kinematics), at each step boundary: its
        heading (rad) and twist ``(v, ω)`` (m/s, rad/s); and each step's twist command as
        the planner gave it (NaN where it gave a velocity, which was tracked). None for a
        holonomic robot.
    """

    scenario: Scenario
    planner: str
    planner_config: dict[str, Any]
    seed: int
    perception: str
    times: FloatArray
    robot_positions: FloatArray
    robot_velocities: FloatArray
    object_positions: FloatArray
    commands: FloatArray
    targets: FloatArray
    modes: list[str]
    plan_ms: FloatArray
    outcome: Outcome
    end_time: float
    collided_with: str | None = None
    contact: Any = None
    plan_cpu_ms: FloatArray = field(default_factory=lambda: np.zeros(0))
    infos: list[dict[str, Any]] = field(default_factory=list)
    decisions: list[Any] = field(default_factory=list, repr=False)
    perception_log: list[Any] = field(default_factory=list, repr=False)
    lidar_angles: FloatArray | None = field(default=None, repr=False)
    robot_headings: FloatArray | None = field(default=None, repr=False)
    robot_twists: FloatArray | None = field(default=None, repr=False)
    twist_commands: FloatArray | None = field(default=None, repr=False)

    @property
    def steps(self) -> int:
        """Number of steps taken."""
        return len(self.commands)

    def robot_body(self, k: int) -> FloatArray:
        """The robot's polygon at step boundary ``k`` (m), turned by its heading if it has
        one."""
        shape = self.scenario.robot.shape
        if self.robot_headings is None:
            return shape + self.robot_positions[k]
        from safezone.kinematics.arcs import body_at

        pose = np.array([*self.robot_positions[k], self.robot_headings[k]])
        return body_at(shape, pose)

    def end_position(self) -> FloatArray:
        """Robot position at ``end_time`` (interpolated inside the last step), m."""
        if self.steps == 0:
            return self.robot_positions[0]
        t0 = self.times[-2]
        dt = self.times[-1] - t0
        f = 1.0 if dt <= 0 else (self.end_time - t0) / dt
        return self.robot_positions[-2] + f * (self.robot_positions[-1] - self.robot_positions[-2])

    def _pose_fields(self, k: int) -> dict[str, Any]:
        """A turning robot's heading and twist at boundary ``k`` and the twist it was
        commanded at step ``k`` (none for a holonomic robot)."""
        if self.robot_headings is None or self.robot_twists is None:
            return {}
        out: dict[str, Any] = {
            "heading": float(self.robot_headings[k]),
            "twist": self.robot_twists[k].tolist(),
        }
        if self.twist_commands is not None and k < len(self.twist_commands):
            c = self.twist_commands[k]
            out["twist_command"] = None if not np.isfinite(c).all() else c.tolist()
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able record of every step (``episode.json``)."""
        w = self.scenario.world
        return {
            "scenario": self.scenario.name,
            "planner": self.planner,
            "planner_config": self.planner_config,
            "seed": self.seed,
            "perception": self.perception,
            "dt": self.scenario.dt,
            "outcome": str(self.outcome),
            "end_time": self.end_time,
            "collided_with": self.collided_with,
            "contact": None if self.contact is None else self.contact.to_dict(),
            "robot": {
                "shape": self.scenario.robot.shape.tolist(),
                "v_max": self.scenario.robot.v_max,
                "a_max": None
                if not np.isfinite(self.scenario.robot.a_max)
                else self.scenario.robot.a_max,
                "start": self.scenario.start.tolist(),
                "goal": self.scenario.goal.tolist(),
                "goal_tolerance": self.scenario.goal_tolerance,
                **(
                    {}
                    if self.robot_headings is None
                    else {
                        "kinematics": self.scenario.robot.kinematics.to_dict(),
                        "heading": float(self.robot_headings[0]),
                    }
                ),
            },
            "bounds": list(w.bounds),
            "objects": [
                {
                    "id": o.id,
                    "name": o.name,
                    "kind": str(o.kind),
                    "shape": o.shape.tolist(),
                    "max_speed": o.max_speed,
                }
                for o in w.objects
            ],
            "steps": [
                {
                    "k": k,
                    "t": float(self.times[k]),
                    "robot": self.robot_positions[k].tolist(),
                    "velocity": self.robot_velocities[k].tolist(),
                    **self._pose_fields(k),
                    "objects": [
                        None if not np.isfinite(q).all() else q.tolist()
                        for q in self.object_positions[k]
                    ],
                    **(
                        {
                            "command": [
                                float(c) if np.isfinite(c) else None for c in self.commands[k]
                            ],
                            "mode": self.modes[k],
                            "target": None
                            if np.isnan(self.targets[k]).any()
                            else self.targets[k].tolist(),
                            "plan_ms": float(self.plan_ms[k]),
                            **(
                                {"plan_cpu_ms": float(self.plan_cpu_ms[k])}
                                if k < len(self.plan_cpu_ms)
                                else {}
                            ),
                            "info": self.infos[k] if k < len(self.infos) else {},
                        }
                        if k < self.steps
                        else {}
                    ),
                }
                for k in range(len(self.times))
            ],
        }
