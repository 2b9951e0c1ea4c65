"""The scenario file schema (pydantic 2). Documented for users in ``docs/scenarios.md``.

Units: metres, seconds, radians. Every model forbids unknown keys, so that a typo in a
field name is reported instead of silently ignored.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from safezone.errors import GeometryError
from safezone.geometry.shapes import MAX_COORDINATE, validate_vertices
from safezone.kinematics.model import braking_problem

Finite = Annotated[float, Field(allow_inf_nan=False, ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False, le=MAX_COORDINATE)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False, le=MAX_COORDINATE)]
Point = tuple[Finite, Finite]
#: Shortest step (s) and most steps of an episode: a scenario must end in reasonable time.
MIN_DT = 1e-3
MAX_STEPS = 1_000_000
#: Most objects of a scenario, vertices of one polygon, points of one motion, and
#: vertices of all the objects' shapes together (discs count their resolution).
MAX_OBJECTS = 5_000
MAX_VERTICES = 10_000
MAX_MOTION_POINTS = 100_000
MAX_TOTAL_VERTICES = 200_000


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class DiscShape(_Model):
    """A disc of ``radius`` m, as a regular polygon of ``resolution`` vertices around it."""

    type: Literal["disc"]
    radius: Positive
    resolution: Annotated[int, Field(ge=3, le=1024)] = 16


class RectangleShape(_Model):
    """An axis-aligned ``width`` × ``height`` m rectangle centred on the position."""

    type: Literal["rectangle"]
    width: Positive
    height: Positive


class PolygonShape(_Model):
    """A simple polygon (non-convex allowed): ``vertices`` as ``[x, y]`` pairs, m."""

    type: Literal["polygon"]
    vertices: Annotated[list[Point], Field(max_length=MAX_VERTICES)]

    @field_validator("vertices")
    @classmethod
    def _simple(cls, v: list[Point]) -> list[Point]:
        try:
            validate_vertices(v)
        except GeometryError as exc:
            raise ValueError(str(exc)) from None
        return v


Shape = Annotated[DiscShape | RectangleShape | PolygonShape, Field(discriminator="type")]


class StaticMotion(_Model):
    """Never moves (a wall, furniture): part of the static map."""

    type: Literal["static"]


class ConstantVelocityMotion(_Model):
    """Constant ``velocity`` [vx, vy], m/s."""

    type: Literal["constant_velocity"]
    velocity: Point


class WaypointsMotion(_Model):
    """Along ``points`` at ``speed`` m/s: a loop, or back and forth."""

    type: Literal["waypoints"]
    points: Annotated[list[Point], Field(min_length=2, max_length=MAX_MOTION_POINTS)]
    speed: Positive
    back_and_forth: bool = False


class DoorMotion(_Model):
    """A sliding door: closed, slides by ``open_offset`` m, open, slides back; periodic."""

    type: Literal["door"]
    open_offset: Point
    closed_time: NonNegative = 5.0
    open_time: NonNegative = 5.0
    speed: Positive = 0.5
    phase: NonNegative = 0.0

    @field_validator("open_offset")
    @classmethod
    def _nonzero(cls, v: Point) -> Point:
        if math.hypot(*v) == 0:
            raise ValueError("open_offset must not be zero")
        return v


class RandomMotion(_Model):
    """The paper's random mover: truncated-normal speed and heading errors."""

    type: Literal["random"]
    speed: NonNegative = 1.0
    heading: Finite = 0.0
    sigma_v: NonNegative = 0.1
    sigma_d: NonNegative = 0.3
    p_stop: Annotated[float, Field(ge=0, le=1)] = 0.0
    stop_steps: Annotated[int, Field(ge=1, le=10_000)] = 4


class TrajectoryMotion(_Model):
    """A replayed trajectory: ``points`` (m) at strictly increasing ``times`` (s),
    interpolated linearly; outside them the object is absent (``outside: absent``) or
    holds its end positions (``outside: hold``)."""

    type: Literal["trajectory"]
    times: Annotated[
        list[Annotated[float, Field(ge=-1e6, le=1e6, allow_inf_nan=False)]],
        Field(min_length=2, max_length=MAX_MOTION_POINTS),
    ]
    points: Annotated[list[Point], Field(min_length=2, max_length=MAX_MOTION_POINTS)]
    outside: Literal["absent", "hold"] = "absent"
    kind: Literal["deterministic", "nondeterministic"] = "nondeterministic"

    @model_validator(mode="after")
    def _matching(self) -> TrajectoryMotion:
        if len(self.times) != len(self.points):
            raise ValueError(
                f"times and points must have the same length (got {len(self.times)} and "
                f"{len(self.points)})"
            )
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError("times must be strictly increasing")
        return self


Motion = Annotated[
    StaticMotion
    | ConstantVelocityMotion
    | WaypointsMotion
    | DoorMotion
    | RandomMotion
    | TrajectoryMotion,
    Field(discriminator="type"),
]


def _vertex_count(shape: DiscShape | RectangleShape | PolygonShape) -> int:
    if isinstance(shape, DiscShape):
        return shape.resolution
    if isinstance(shape, RectangleShape):
        return 4
    return len(shape.vertices)


class ObjectSpec(_Model):
    """One object: a shape, where it is, and how it moves.

    Without ``position``, a polygon's vertices are world coordinates. With it, the shape is
    centred (area centroid) on ``position``.
    """

    name: str | None = None
    shape: Shape
    position: Point | None = None
    motion: Motion = StaticMotion(type="static")
    max_speed: NonNegative | None = None

    @model_validator(mode="after")
    def _placed(self) -> ObjectSpec:
        if self.position is None and not isinstance(self.shape, PolygonShape):
            if not isinstance(self.motion, WaypointsMotion | TrajectoryMotion):
                raise ValueError(f"a {self.shape.type} needs a position")
        return self


class KinematicsSpec(_Model):
    """How the robot moves (see :class:`safezone.kinematics.Kinematics`): ``holonomic``,
    ``diff-drive`` (``v_min``, ``omega_max``, ``alpha_max``) or ``car-like``
    (``wheelbase`` with ``max_steering`` or ``min_turning_radius``, ``v_min``).
    Speeds m/s, turn rates rad/s, angular accelerations rad/s², lengths m, angles rad."""

    model: Literal["holonomic", "diff-drive", "car-like"] = "holonomic"
    v_min: Annotated[float, Field(le=0, allow_inf_nan=False, ge=-MAX_COORDINATE)] | None = None
    omega_max: Positive | None = None
    alpha_max: Positive | None = None
    wheelbase: Positive | None = None
    max_steering: Annotated[float, Field(gt=0, lt=math.pi / 2)] | None = None
    min_turning_radius: Positive | None = None

    def fields(self) -> dict[str, float | str]:
        """The given fields, as :func:`safezone.kinematics.kinematics_from` takes them."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class RobotSpecModel(_Model):
    """The robot: shape, start, goal, limits, and (for a robot with a heading) its
    kinematics and heading at the start (rad; default: facing the goal)."""

    shape: Shape = DiscShape(type="disc", radius=0.3)
    start: Point | None = None
    goal: Point | None = None
    v_max: Positive = 1.0
    a_max: Positive | None = None
    goal_tolerance: NonNegative = 0.1
    kinematics: KinematicsSpec = KinematicsSpec()
    heading: Finite | None = None


class MapSpec(_Model):
    """A Moving AI ``.map`` grid as the static map: a shipped ``movingai`` name or a ``file``."""

    movingai: str | None = None
    file: str | None = None
    #: m; None: the shipped map's own (1 m for 8room_000) or 0.5 m.
    cell_size: Positive | None = None
    #: A ``.scen`` file of problems for the map (relative to the scenario file): the
    #: robot's start and goal are then those of problem ``line`` (0-based; default the
    #: first solvable one from three quarters into the file), moved as the built-in
    #: ``movingai/<map>`` scenarios move them.
    scen: str | None = None
    line: Annotated[int, Field(ge=0)] | None = None

    @model_validator(mode="after")
    def _one(self) -> MapSpec:
        if (self.movingai is None) == (self.file is None):
            raise ValueError("give exactly one of 'movingai' (a shipped map) or 'file'")
        return self


class MaxSpeedsSpec(_Model):
    """Declared maximum speeds per class, m/s (see :mod:`safezone.world.speed_limits`):
    ``nondeterministic`` (people; ISO 13855's 1.6 m/s by default), ``deterministic`` (None:
    each object's known motion); ``random_sigmas``: the paper's random movers are declared
    at their own nominal speed plus this many ``sigma_v`` instead (their speed error is a
    normal truncated only below)."""

    nondeterministic: NonNegative = 1.6
    deterministic: NonNegative | None = None
    random_sigmas: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] | None = None


class ScenarioSpec(_Model):
    """A whole scenario file."""

    name: str = "scenario"
    description: str = ""
    dt: Annotated[float, Field(ge=MIN_DT, le=10, allow_inf_nan=False)] = 0.25
    time_limit: Annotated[float, Field(gt=0, le=1e6, allow_inf_nan=False)] = 60.0
    bounds: tuple[Finite, Finite, Finite, Finite] | None = None
    map: MapSpec | None = None
    robot: RobotSpecModel
    objects: Annotated[list[ObjectSpec], Field(max_length=MAX_OBJECTS)] = []
    max_speeds: MaxSpeedsSpec = MaxSpeedsSpec()

    @field_validator("objects")
    @classmethod
    def _total_vertices(cls, v: list[ObjectSpec]) -> list[ObjectSpec]:
        total = sum(_vertex_count(o.shape) for o in v)
        if total > MAX_TOTAL_VERTICES:
            raise ValueError(
                f"the objects' shapes have {total:,} vertices together; the limit is "
                f"{MAX_TOTAL_VERTICES:,}"
            )
        return v

    @field_validator("bounds")
    @classmethod
    def _ordered(
        cls, v: tuple[float, float, float, float] | None
    ) -> tuple[float, float, float, float] | None:
        if v is not None and not (v[0] < v[2] and v[1] < v[3]):
            raise ValueError(
                "bounds must be [xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax"
            )
        return v

    @model_validator(mode="after")
    def _has_bounds(self) -> ScenarioSpec:
        if self.bounds is None and self.map is None:
            raise ValueError("give 'bounds' or a 'map'")
        from_scen = self.map is not None and self.map.scen is not None
        if self.map is not None and self.map.line is not None and self.map.scen is None:
            raise ValueError("map.line needs map.scen (the file of problems)")
        given = (self.robot.start is not None, self.robot.goal is not None)
        if from_scen and any(given):
            raise ValueError("robot: give start and goal, or map.scen for them, not both")
        if not from_scen and not all(given):
            missing = "start" if not given[0] else "goal"
            raise ValueError(f"robot.{missing}: Field required (or give map.scen)")
        if self.robot.a_max is not None:
            problem = braking_problem(self.robot.v_max, self.robot.a_max, self.dt)
            if problem is not None:
                raise ValueError(f"robot.a_max: {problem}")
        steps = self.time_limit / self.dt
        if steps > MAX_STEPS:
            raise ValueError(
                f"time_limit / dt = {steps:.3g} steps; at most {MAX_STEPS:,} "
                f"(time_limit {self.time_limit} s, dt {self.dt} s)"
            )
        return self


def shape_vertices(shape: DiscShape | RectangleShape | PolygonShape) -> np.ndarray:
    """Vertices (m) of a shape spec; polygons as given (world or body frame)."""
    from safezone.geometry.shapes import disc_vertices, rectangle_vertices

    if isinstance(shape, DiscShape):
        return disc_vertices(shape.radius, shape.resolution)
    if isinstance(shape, RectangleShape):
        return rectangle_vertices(shape.width, shape.height)
    return validate_vertices(shape.vertices)
