"""A scenario ready to simulate, built from a validated :class:`ScenarioSpec`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.errors import ScenarioError
from safezone.geometry.shapes import centroid
from safezone.scenario.movingai import GridMap, load_builtin, read_map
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
    from safezone.scenario.builtin import free_region, map_problem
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
    free = free_region(grid, cell, radius)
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
        cell = spec.map.cell_size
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
    static = shapely.union_all(static_parts) if static_parts else shapely.Polygon()
    world = World(bounds=tuple(float(b) for b in bounds), static=static, objects=objects)  # type: ignore[arg-type]

    r = spec.robot
    robot = RobotSpec(
        shape=shape_vertices(r.shape)
        - (centroid(shape_vertices(r.shape)) if isinstance(r.shape, PolygonShape) else 0.0),
        v_max=r.v_max,
        a_max=float("inf") if r.a_max is None else r.a_max,
    )
    start = np.asarray(r.start, dtype=float)
    goal = np.asarray(r.goal, dtype=float)
    xmin, ymin, xmax, ymax = world.bounds
    for name, p in (("robot.start", start), ("robot.goal", goal)):
        if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
            raise ScenarioError(
                f"{tuple(p.tolist())} lies outside the map bounds {world.bounds}",
                source=source,
                field=name,
            )
    robot_at = {n: shapely.Polygon(robot.shape + p) for n, p in (("start", start), ("goal", goal))}
    for n, poly in robot_at.items():
        if shapely.relate_pattern(world.walls, poly, "T********"):
            raise ScenarioError(
                f"the robot at {tuple(np.round(start if n == 'start' else goal, 6).tolist())} "
                "overlaps a wall or the map's edge",
                source=source,
                field=f"robot.{n}",
            )
    for o, p, here in zip(objects, positions, present, strict=True):
        if here and shapely.relate_pattern(world.shape_at(o, p), robot_at["start"], "T********"):
            raise ScenarioError(
                f"the robot at its start overlaps object {o.name!r} at time 0",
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
