"""A scenario ready to simulate, built from a validated :class:`ScenarioSpec`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.errors import SafezoneError, ScenarioError
from safezone.geometry.shapes import centroid
from safezone.kinematics import body_at, kinematics_from
from safezone.scenario.movingai import GridMap, load_builtin, map_cell, read_map
from safezone.scenario.schema import (
    ConstantVelocityMotion,
    DiscShape,
    DoorMotion,
    PolygonShape,
    RandomMotion,
    ScenarioSpec,
    StaticMotion,
    TrajectoryMotion,
    WaypointsMotion,
    shape_vertices,
)
from safezone.types import ObjectKind, RobotSpec

if TYPE_CHECKING:
    from safezone.mapping.occupancy import GridSnapshot
from safezone.world.motion import (
    ConstantVelocity,
    Door,
    MotionModel,
    RandomMover,
    Trajectory,
    Waypoints,
)
from safezone.world.speed_limits import declared_max_speed
from safezone.world.world import World, WorldObject

FloatArray = NDArray[np.float64]


@dataclass
class Scenario:
    """Everything needed to run an episode.

    Attributes
    ----------
    name
        Scenario name.
    source
        Where it came from (file path or built-in name).
    dt
        Step length, s.
    time_limit
        Episode time limit, s.
    robot
        Robot shape and limits.
    start, goal
        Robot start and goal positions, m.
    goal_tolerance
        Success radius around the goal, m.
    heading
        The robot's heading at the start, rad (it matters to a robot with a heading:
        ``robot.kinematics`` not holonomic; and its body turns with it).
    world
        Static map and moving objects.
    initial_positions
        ``(N, 2)`` positions of the moving objects at time 0, m.
    grid
        The Moving AI grid behind the static map, if any, and its cell size (m).
    max_speeds
        Declared maximum speed of each class, m/s (None: each object's known motion);
        every object's own bound is ``world.objects[i].max_speed``.
    """

    name: str
    source: str
    dt: float
    time_limit: float
    robot: RobotSpec
    start: FloatArray
    goal: FloatArray
    goal_tolerance: float
    world: World
    initial_positions: FloatArray
    description: str = ""
    grid: GridMap | None = None
    cell_size: float = 0.5
    spec: ScenarioSpec | None = field(default=None, repr=False)
    max_speeds: dict[str, float | None] = field(default_factory=dict)
    heading: float = 0.0

    @property
    def max_steps(self) -> int:
        """Number of steps before a timeout."""
        return int(np.ceil(self.time_limit / self.dt - 1e-9))


def _motion(m: object) -> MotionModel:
    if isinstance(m, ConstantVelocityMotion):
        return ConstantVelocity(velocity=m.velocity)
    if isinstance(m, WaypointsMotion):
        return Waypoints(points=tuple(m.points), speed=m.speed, back_and_forth=m.back_and_forth)
    if isinstance(m, DoorMotion):
        return Door(
            open_offset=m.open_offset,
            closed_time=m.closed_time,
            open_time=m.open_time,
            speed=m.speed,
            phase=m.phase,
        )
    if isinstance(m, RandomMotion):
        return RandomMover(
            speed=m.speed,
            heading=m.heading,
            sigma_v=m.sigma_v,
            sigma_d=m.sigma_d,
            p_stop=m.p_stop,
            stop_steps=m.stop_steps,
        )
    if isinstance(m, TrajectoryMotion):
        return Trajectory(
            times=tuple(m.times),
            points=tuple(m.points),
            absent_outside=m.outside == "absent",
            kind=ObjectKind(m.kind),
        )
    raise TypeError(f"unknown motion {m!r}")  # pragma: no cover - schema forbids it


def _with_scen_problem(
    spec: ScenarioSpec, grid: GridMap, cell: float, base_dir: Path | None
) -> ScenarioSpec:
    """``spec`` with the robot's start and goal from its map's ``.scen`` problem."""
    from safezone.scenario.builtin import map_problem
    from safezone.scenario.free_space import FreeSpace
    from safezone.scenario.movingai import read_scen

    assert spec.map is not None and spec.map.scen is not None
    sp = Path(spec.map.scen)
    if not sp.is_absolute() and base_dir is not None:
        sp = base_dir / sp
    lines = read_scen(sp)
    shape = spec.robot.shape
    if isinstance(shape, DiscShape):
        radius = float(shape.radius)
    else:
        radius = float(np.sqrt((shape_vertices(shape) ** 2).sum(axis=1)).max())
    free = FreeSpace(grid, cell, radius)
    _, start, goal = map_problem(grid, lines, free, spec.map.line, cell, radius, str(sp))
    robot = spec.robot.model_copy(update={"start": tuple(start), "goal": tuple(goal)})
    return spec.model_copy(update={"robot": robot})


def build_scenario(spec: ScenarioSpec, source: str, base_dir: Path | None = None) -> Scenario:
    """Turn a validated spec into a :class:`Scenario`, checking what the schema cannot.

    Raises
    ------
    ScenarioError
        If a map file cannot be read, the start or goal lies outside the map, or the robot
        overlaps a wall or an object at its start. The message names the field.
    """
    grid: GridMap | None = None
    static_parts: list[shapely.Geometry] = []
    cell = 0.5
    if spec.map is not None:
        cell = spec.map.cell_size if spec.map.cell_size is not None else map_cell(spec.map.movingai)
        if spec.map.movingai is not None:
            try:
                grid, _ = load_builtin(spec.map.movingai)
            except KeyError as exc:
                raise ScenarioError(str(exc), source=source, field="map.movingai") from None
        else:
            path = Path(spec.map.file or "")
            if not path.is_absolute() and base_dir is not None:
                path = base_dir / path
            grid = read_map(path)
        static_parts.append(grid.polygons(cell))
        if spec.map.scen is not None:
            spec = _with_scen_problem(spec, grid, cell, base_dir)
    bounds = spec.bounds if spec.bounds is not None else grid.bounds(cell)  # type: ignore[union-attr]

    declared: dict[str, float | None] = {
        "nondeterministic": spec.max_speeds.nondeterministic,
        "deterministic": spec.max_speeds.deterministic,
    }
    objects: list[WorldObject] = []
    positions: list[FloatArray] = []
    present: list[bool] = []
    for i, ob in enumerate(spec.objects):
        verts = shape_vertices(ob.shape)
        if isinstance(ob.shape, PolygonShape):
            c = centroid(verts)
            body = verts - c
            pos = c if ob.position is None else np.asarray(ob.position, dtype=float)
        else:
            body = verts
            pos = np.asarray(ob.position if ob.position is not None else (0.0, 0.0), dtype=float)
        if isinstance(ob.motion, StaticMotion):
            static_parts.append(shapely.Polygon(body + pos))
            continue
        model = _motion(ob.motion)
        limit = (
            float(ob.max_speed)
            if ob.max_speed is not None
            else declared_max_speed(model, model.kind, declared, spec.max_speeds.random_sigmas)
        )
        wo = WorldObject(
            id=len(objects),
            name=ob.name or f"object{i}",
            shape=body,
            model=model,
            max_speed=limit,
        )
        objects.append(wo)
        init = model.initial(pos)
        positions.append(init.position)
        present.append(init.present)
    if grid is not None and len(static_parts) == 1:
        static = static_parts[0]  # the map's cells, already one union (2 s on a 512² map)
    else:
        static = shapely.union_all(static_parts) if static_parts else shapely.Polygon()
    world = World(bounds=tuple(float(b) for b in bounds), static=static, objects=objects)  # type: ignore[arg-type]

    r = spec.robot
    try:
        kinematics = kinematics_from(r.kinematics.fields())
    except SafezoneError as exc:
        raise ScenarioError(str(exc), source=source, field="robot.kinematics") from None
    robot = RobotSpec(
        shape=shape_vertices(r.shape)
        - (centroid(shape_vertices(r.shape)) if isinstance(r.shape, PolygonShape) else 0.0),
        v_max=r.v_max,
        a_max=float("inf") if r.a_max is None else r.a_max,
        kinematics=kinematics,
    )
    start = np.asarray(r.start, dtype=float)
    goal = np.asarray(r.goal, dtype=float)
    heading = float(np.arctan2(*(goal - start)[::-1])) if r.heading is None else float(r.heading)
    xmin, ymin, xmax, ymax = world.bounds
    for name, p in (("robot.start", start), ("robot.goal", goal)):
        if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
            raise ScenarioError(
                f"{tuple(p.tolist())} lies outside the map bounds {world.bounds}",
                source=source,
                field=name,
            )
    # A robot with a heading starts turned by it (and may turn as it likes at the goal).
    turned = (
        robot.shape if kinematics.holonomic else body_at(robot.shape, np.array([0, 0, heading]))
    )
    robot_at = {
        "start": shapely.Polygon(turned + start),
        "goal": shapely.Polygon(robot.shape + goal),
    }
    for n, poly in robot_at.items():
        hit = _overlapped(world, poly, positions if n == "start" else None, present)
        if hit == _WALL:
            raise ScenarioError(
                f"the robot at {tuple(np.round(start if n == 'start' else goal, 6).tolist())} "
                "overlaps a wall or the map's edge",
                source=source,
                field=f"robot.{n}",
            )
        if hit is not None:
            raise ScenarioError(
                f"the robot at its start overlaps object {hit!r} at time 0",
                source=source,
                field="robot.start",
            )
    return Scenario(
        name=spec.name,
        source=source,
        dt=spec.dt,
        time_limit=spec.time_limit,
        robot=robot,
        start=start,
        goal=goal,
        goal_tolerance=r.goal_tolerance,
        heading=heading,
        world=world,
        initial_positions=np.array(positions).reshape(-1, 2),
        description=spec.description,
        grid=grid,
        cell_size=cell,
        spec=spec,
        max_speeds={
            "static": 0.0,
            **declared,
            **(
                {"random_sigmas": spec.max_speeds.random_sigmas}
                if spec.max_speeds.random_sigmas is not None
                else {}
            ),
        },
    )


#: What :func:`_overlapped` returns for a wall (or the map's edge).
_WALL = "\x00wall"


def _overlapped(
    world: World,
    body: shapely.Geometry,
    positions: Any | None,
    present: Any,
) -> str | None:
    """What the robot's ``body`` overlaps (interiors): :data:`_WALL`, else the name of
    the first object present at ``positions`` (its time-0 places; None: walls only), else
    None."""
    if shapely.relate_pattern(world.walls, body, "T********"):
        return _WALL
    if positions is None:
        return None
    for o, p, here in zip(world.objects, positions, present, strict=True):
        if here and shapely.relate_pattern(world.shape_at(o, p), body, "T********"):
            return o.name
    return None


def with_max_speeds(scenario: Scenario, speeds: dict[str, float]) -> Scenario:
    """The scenario rebuilt with some classes' declared maximum speeds replaced (m/s;
    keys ``nondeterministic``, ``deterministic``)."""
    if scenario.spec is None:
        raise ScenarioError("a scenario without its spec cannot be rebuilt", source=scenario.source)
    spec = scenario.spec
    merged = type(spec.max_speeds)(**{**spec.max_speeds.model_dump(), **speeds})
    source = Path(scenario.source)
    base_dir = source.parent if source.is_file() else None  # a map file beside the YAML
    return build_scenario(spec.model_copy(update={"max_speeds": merged}), scenario.source, base_dir)


#: Above this many vertices of static walls, a map that is a Moving AI grid and nothing
#: else gets its shortest paths from the grid distance field (seconds to build on any
#: Moving AI map) rather than the exact visibility graph (minutes, or more, on a cluttered
#: 512 × 512 map): for planners under perfect perception and for the summary's reference.
MAX_EXACT_VERTICES = 10_000


def large_grid(scenario: Scenario) -> GridSnapshot | None:
    """The scenario's Moving AI grid as a fully observed
    :class:`~safezone.mapping.occupancy.GridSnapshot`, when its walls are that grid alone
    with more than :data:`MAX_EXACT_VERTICES` vertices; else None (exact paths)."""
    from safezone.mapping.occupancy import GridSnapshot

    sc = scenario
    if sc.grid is None:
        return None
    if sc.spec is not None and any(o.motion.type == "static" for o in sc.spec.objects):
        return None
    if shapely.get_num_coordinates(sc.world.static) <= MAX_EXACT_VERTICES:
        return None
    occupied = np.ascontiguousarray(sc.grid.occupied[::-1])  # row 0 at the bottom
    # A Moving AI grid starts at the origin (GridMap.bounds).
    return GridSnapshot(
        origin=(0.0, 0.0), cell=sc.cell_size, occupied=occupied, observed=np.ones_like(occupied)
    )


#: The robot fields :func:`with_robot` overrides: the kinematic model's, the linear
#: limits and the heading at the start.
ROBOT_FIELDS = (
    "model",
    "v_min",
    "omega_max",
    "alpha_max",
    "wheelbase",
    "max_steering",
    "min_turning_radius",
    "v_max",
    "a_max",
    "heading",
)


def with_robot(scenario: Scenario, overrides: dict[str, Any]) -> Scenario:
    """The scenario with some of its robot's fields replaced (:data:`ROBOT_FIELDS`:
    ``model`` and the kinematics' fields, ``v_max`` (m/s), ``a_max`` (m/s², None or inf:
    unlimited), ``heading`` (rad)). Given kinematic fields replace the scenario's
    kinematics as a whole; the heading defaults to the scenario's own if it gave one, else
    facing the goal.

    Raises
    ------
    ScenarioError
        Naming the field, for an unknown field or value, or a robot that, turned, overlaps
        a wall or an object at its start.
    """
    import dataclasses

    sc = scenario
    unknown = sorted(set(overrides) - set(ROBOT_FIELDS))
    if unknown:
        raise ScenarioError(
            f"unknown robot field{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(map(repr, unknown))}; valid: {', '.join(ROBOT_FIELDS)}",
            source=sc.source,
            field="robot",
        )
    fields = dict(overrides)
    v_max, a_max = sc.robot.v_max, sc.robot.a_max
    for name in ("v_max", "a_max"):
        if name not in fields:
            continue
        value = fields.pop(name)
        if name == "a_max" and value is None:
            value = float("inf")
        if not isinstance(value, int | float) or isinstance(value, bool) or not value > 0:
            raise ScenarioError(
                f"must be a number > 0, got {value!r}", source=sc.source, field=f"robot.{name}"
            )
        if name == "v_max" and not np.isfinite(value):
            raise ScenarioError(
                f"must be finite, got {value!r}", source=sc.source, field="robot.v_max"
            )
        v_max, a_max = (float(value), a_max) if name == "v_max" else (v_max, float(value))
    heading = fields.pop("heading", None)
    if heading is not None and not (
        isinstance(heading, int | float) and not isinstance(heading, bool) and np.isfinite(heading)
    ):
        raise ScenarioError(
            f"must be a finite angle (rad), got {heading!r}",
            source=sc.source,
            field="robot.heading",
        )
    try:
        kin = kinematics_from(fields) if fields else sc.robot.kinematics
    except SafezoneError as exc:
        raise ScenarioError(str(exc), source=sc.source, field="robot.kinematics") from None
    if heading is None:
        given = sc.spec is not None and sc.spec.robot.heading is not None
        rel = sc.goal - sc.start
        heading = sc.heading if given else float(np.arctan2(rel[1], rel[0]))
    robot = dataclasses.replace(sc.robot, kinematics=kin, v_max=v_max, a_max=a_max)
    spec = sc.spec
    if spec is not None:
        from safezone.scenario.schema import KinematicsSpec

        kspec = {k: v for k, v in kin.to_dict().items() if k in KinematicsSpec.model_fields}
        spec = spec.model_copy(
            update={
                "robot": spec.robot.model_copy(
                    update={
                        "kinematics": KinematicsSpec(**kspec),
                        "heading": float(heading),
                        "v_max": v_max,
                        "a_max": None if not np.isfinite(a_max) else a_max,
                    }
                )
            }
        )
    if not kin.holonomic:
        body = shapely.Polygon(body_at(robot.shape, np.array([*sc.start, heading])))
        states = sc.world.initial_states(sc.initial_positions)
        hit = _overlapped(
            sc.world, body, [st.position for st in states], [st.present for st in states]
        )
        if hit is not None:
            what = "a wall" if hit == _WALL else f"object {hit!r}"
            raise ScenarioError(
                f"the robot turned to heading {heading:.6g} rad overlaps {what} at its start",
                source=sc.source,
                field="robot.heading",
            )
    return dataclasses.replace(sc, robot=robot, heading=float(heading), spec=spec)
