"""The small typed records that flow through one step (MODEL.md §1: metres, seconds, radians).

World → sensing → :class:`Observation` → planner → :class:`Decision` → world. A planner sees
only an :class:`Observation`; nothing in it refers to the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.kinematics.model import HOLONOMIC, Kinematics
from safezone.mapping.occupancy import GridSnapshot

FloatArray = NDArray[np.float64]


class ObjectKind(StrEnum):
    """How an object moves (MODEL.md §2)."""

    STATIC = "static"
    DETERMINISTIC = "deterministic"
    NONDETERMINISTIC = "nondeterministic"


class DecisionMode(StrEnum):
    """Which rule produced a decision (MODEL.md §5), or why there is none."""

    NORMAL = "normal"
    SKIP_ZONE = "skip_zone"
    LEAST_PROBABILITY = "least_probability"
    EVADE = "evade"
    FOLLOW_PATH = "follow_path"
    BRAKE = "brake"
    NO_PATH = "no_path"
    AT_GOAL = "at_goal"


@dataclass(frozen=True)
class RobotSpec:
    """The robot: shape and limits (MODEL.md §3).

    Attributes
    ----------
    shape
        ``(n, 2)`` body-frame polygon around the reference point, m.
    v_max
        Maximum speed, m/s.
    a_max
        Maximum acceleration (and deceleration), m/s²; ``inf`` for none.
    kinematics
        How it moves (:class:`~safezone.kinematics.Kinematics`): holonomic (the default),
        differential drive or car-like, with the limits of its turn rate; ``shape`` turns
        with the heading of a robot that has one.
    """

    shape: FloatArray
    v_max: float
    a_max: float = float("inf")
    kinematics: Kinematics = HOLONOMIC


@dataclass(frozen=True)
class RobotState:
    """Position (m) and velocity (m/s, world frame) of the robot's reference point; for a
    robot with a heading (non-holonomic kinematics), its heading (rad, counter-clockwise
    from +x) and its twist ``(v, ω)`` (m/s forward, rad/s counter-clockwise)."""

    position: FloatArray
    velocity: FloatArray
    heading: float = 0.0
    twist: FloatArray | None = None


@dataclass(frozen=True)
class TrackedObject:
    """What the planner knows of one object that is not part of the static map.

    Attributes
    ----------
    id
        Stable identifier over time.
    shape
        ``(n, 2)`` polygon in the object's body frame (around ``position``), m.
    position
        Current position of the body-frame origin, m.
    velocity
        Velocity estimated from the last observed step, m/s.
    kind
        Static, deterministic or non-deterministic.
    history
        ``(H, 2)`` last observed positions, oldest first, the current one last, m.
    max_speed
        Largest speed observed over the track's whole life, m/s (a door that stands open
        now but has slid before may slide again).
    speed_limit
        Its declared maximum speed, m/s, where perception knows one (the class's bound of
        :mod:`safezone.world.speed_limits`, or the object's own); None: the shield's
        default for its ``kind``.
    """

    id: int
    shape: FloatArray
    position: FloatArray
    velocity: FloatArray
    kind: ObjectKind
    history: FloatArray
    max_speed: float = 0.0
    speed_limit: float | None = None


@dataclass(frozen=True)
class MovableStructure:
    """Part of a built map that has been seen to move, so may move again: a sliding door
    that vanished into its wall, a cart that left its place.

    Perception built from scans cannot see a door panel inside its wall, but it can remember
    that a place it once mapped as solid was later seen empty (the *vacated* region). The
    map's cells next to that region are where the thing went, so something may come out of
    them into it at any moment.

    Attributes
    ----------
    source
        The published obstacle cells next to the vacated region (world frame), m.
    region
        The vacated region: cells once confirmed occupied and now seen free (world frame),
        m. Whatever comes out of ``source`` moves within it.
    speed_limit
        The declared speed bound (m/s) of whatever may come out.
    """

    source: shapely.Geometry
    region: shapely.Geometry
    speed_limit: float


@dataclass(frozen=True)
class StaticMap:
    """What is known of the walls: obstacles in the world frame and the map's bounds.

    Attributes
    ----------
    obstacles
        Union of the static obstacles (shapely geometry), m.
    bounds
        ``(xmin, ymin, xmax, ymax)``, m; outside is treated as a wall.
    version
        Increases whenever the map changes, so that planners can cache on it.
    grid
        The occupancy grid the map was built from, when it was built from sensing
        (``obstacles`` are then its occupied cells); planners use grid distance fields on it.
    movable
        Parts of the map seen to move (built from sensing only; see
        :class:`MovableStructure`): the passive-safety shield gives each a reachable set.
    """

    obstacles: shapely.Geometry
    bounds: tuple[float, float, float, float]
    version: int = 0
    grid: GridSnapshot | None = None
    movable: tuple[MovableStructure, ...] = ()


@dataclass(frozen=True)
class Observation:
    """Everything a planner may see at one step."""

    time: float
    robot: RobotState
    objects: tuple[TrackedObject, ...]
    static_map: StaticMap


@dataclass
class Decision:
    """A planner's answer for one step: a velocity command and its diagnostics.

    Attributes
    ----------
    velocity
        Commanded velocity for the next step, m/s (the simulator clips it to the limits).
    twist
        For a robot with a heading: the commanded twist ``(v, ω)`` (m/s forward, rad/s
        counter-clockwise, ROS ``geometry_msgs/Twist``), when the planner plans in twists;
        None: ``velocity`` is tracked (:func:`safezone.kinematics.track`).
    mode
        The rule that produced it.
    target
        The point ``Q`` steered to, m, if the planner has one.
    path
        The planned path ``(k, 2)``, m, if any.
    zones
        Safe zones as shapely geometries, for plots, if any.
    info
        Further planner-specific diagnostics (plain JSON-able values).
    """

    velocity: FloatArray
    mode: DecisionMode
    target: FloatArray | None = None
    path: FloatArray | None = None
    zones: list[shapely.Geometry] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    twist: FloatArray | None = None
