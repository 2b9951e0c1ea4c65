"""The embedding API: drive a safezone planner from your own control loop.

No simulator is needed. Describe what your robot knows with plain data (positions in m,
velocities in m/s, polygons as vertex lists), and ask for a velocity command::

    from safezone.api import Navigator, Obstacle

    nav = Navigator("safezone", robot_radius=0.3, v_max=1.0, dt=0.25)
    nav.reset(goal=(8.0, 0.0), walls=[[(3, -2), (4, -2), (4, 1), (3, 1)]],
              bounds=(-1, -3, 10, 3))
    decision = nav.step((0, 0), (0, 0), [Obstacle((5, 0.5), velocity=(-0.8, 0), radius=0.3)])
    decision.velocity   # the command, m/s

See ``docs/api.md`` for the whole of it.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.control.base import Planner, make_planner, timed_plan
from safezone.errors import GeometryError, SafezoneError
from safezone.geometry.shapes import disc_vertices, validate_vertices
from safezone.types import (
    Decision,
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)
from safezone.world.speed_limits import DEFAULT_MAX_SPEEDS

FloatArray = NDArray[np.float64]

__all__ = [
    "Decision",
    "Navigator",
    "Obstacle",
    "make_observation",
    "make_planner",
    "static_map",
]

_KINDS = {
    "person": ObjectKind.NONDETERMINISTIC,
    "nondeterministic": ObjectKind.NONDETERMINISTIC,
    "deterministic": ObjectKind.DETERMINISTIC,
    "static": ObjectKind.STATIC,
}


def _point(value: ArrayLike, name: str) -> FloatArray:
    try:
        p = np.asarray(value, dtype=float).reshape(2)
    except (ValueError, TypeError):
        raise SafezoneError(f"{name}: expected a point [x, y], got {value!r}") from None
    if not np.all(np.isfinite(p)):
        raise SafezoneError(f"{name}: must be finite, got {p.tolist()}")
    return p


@dataclass
class Obstacle:
    """Something that moves (or may move), as your perception reports it.

    Parameters
    ----------
    position
        Where its reference point is, m.
    velocity
        Its velocity, m/s (None: estimated from ``history``, or from the positions that
        :class:`Navigator` saw under the same ``id``; at rest if there are none).
    radius
        A disc of this radius (m) around ``position``; or give ``polygon``.
    polygon
        Its shape as vertices around ``position`` (body frame, m), any simple polygon.
    history
        Its past positions, oldest first (m), if you track them.
    id
        A stable identifier, so that :class:`Navigator` keeps its history for you.
    kind
        ``"person"`` / ``"nondeterministic"`` (moves at random, the default),
        ``"deterministic"`` (a door, a cart on a track) or ``"static"``.
    max_speed
        The most it can move, m/s, if you know it (a cart's limit): the passive-safety
        shield assumes it. None: the :class:`Navigator`'s ``max_speeds`` for its kind.
    """

    position: ArrayLike
    velocity: ArrayLike | None = None
    radius: float | None = None
    polygon: ArrayLike | None = None
    history: ArrayLike | None = None
    id: int | None = None
    kind: str = "person"
    max_speed: float | None = None

    def shape(self, index: int) -> FloatArray:
        """Body-frame vertices (m)."""
        where = f"obstacles[{index}]"
        if (self.radius is None) == (self.polygon is None):
            raise SafezoneError(f"{where}: give exactly one of radius or polygon")
        if self.radius is not None:
            if not np.isfinite(self.radius) or self.radius <= 0:
                raise SafezoneError(f"{where}.radius: must be > 0 m, got {self.radius}")
            return disc_vertices(float(self.radius), 16)
        try:
            return validate_vertices(self.polygon)
        except GeometryError as exc:
            raise SafezoneError(f"{where}.polygon: {exc}") from None


def _speed(value: object, name: str, none_ok: bool = False) -> float | None:
    if value is None and none_ok:
        return None
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SafezoneError(f"{name}: expected a speed in m/s, got {value!r}") from None
    if not (np.isfinite(v) and v >= 0):
        raise SafezoneError(f"{name}: must be a finite speed >= 0 m/s, got {value!r}")
    return v


def speed_table(max_speeds: dict[str, float | None] | None) -> dict[str, float | None]:
    """Class → declared maximum speed (m/s; None: the largest observed), from a kind →
    speed mapping over the defaults (:data:`safezone.world.speed_limits.DEFAULT_MAX_SPEEDS`).

    Raises
    ------
    SafezoneError
        For an unknown kind or a speed that is not a finite number >= 0.
    """
    table = dict(DEFAULT_MAX_SPEEDS)
    if max_speeds is not None and not isinstance(max_speeds, dict):
        raise SafezoneError(f"max_speeds: expected a mapping kind -> m/s, got {max_speeds!r}")
    for k, val in (max_speeds or {}).items():
        if k not in _KINDS:
            raise SafezoneError(f"max_speeds: unknown kind {k!r}; valid: {', '.join(_KINDS)}")
        table[str(_KINDS[k])] = _speed(val, f"max_speeds[{k!r}]", none_ok=True)
    return table


def static_map(
    walls: Sequence[ArrayLike] | shapely.Geometry | None = None,
    bounds: tuple[float, float, float, float] | None = None,
    grid: ArrayLike | None = None,
    cell_size: float = 0.5,
    origin: ArrayLike = (0.0, 0.0),
    version: int = 0,
) -> StaticMap:
    """A static map from wall polygons and/or an occupancy grid.

    Parameters
    ----------
    walls
        Polygons (each a vertex list, world frame, m) or a shapely geometry.
    bounds
        ``(xmin, ymin, xmax, ymax)`` of the map, m (outside counts as a wall). Default: the
        walls' and the grid's extent plus 1 m.
    grid
        ``(rows, cols)`` occupancy: True (or a probability > 0.5) for occupied cells; row 0
        is the lowest ``y``.
    cell_size
        Grid cell size, m.
    origin
        World position of the grid's lower-left corner, m.
    version
        Increase it whenever the map changes (planners replan on a new version).
    """
    parts: list[shapely.Geometry] = []
    if isinstance(walls, shapely.Geometry):
        parts.append(walls)
    elif walls is not None:
        for i, w in enumerate(walls):
            try:
                parts.append(shapely.Polygon(validate_vertices(w)))
            except GeometryError as exc:
                raise SafezoneError(f"walls[{i}]: {exc}") from None
    if grid is not None:
        g = np.asarray(grid, dtype=float)
        if g.ndim != 2:
            raise SafezoneError(f"grid: expected a 2-D array, got shape {g.shape}")
        if not cell_size > 0:
            raise SafezoneError(f"cell_size: must be > 0 m, got {cell_size}")
        o = _point(origin, "origin")
        rows, cols = np.nonzero(g > 0.5)
        if len(rows):
            boxes = shapely.box(
                o[0] + cols * cell_size,
                o[1] + rows * cell_size,
                o[0] + (cols + 1) * cell_size,
                o[1] + (rows + 1) * cell_size,
            )
            parts.append(shapely.union_all(boxes))
    obstacles = shapely.union_all(parts) if parts else shapely.Polygon()
    if bounds is None:
        boxes = [obstacles.bounds] if not obstacles.is_empty else []
        if grid is not None:
            o = _point(origin, "origin")
            g = np.asarray(grid)
            boxes.append((o[0], o[1], o[0] + g.shape[1] * cell_size, o[1] + g.shape[0] * cell_size))
        if not boxes:
            raise SafezoneError("bounds: give the map's bounds (there are no walls to infer them)")
        b = np.array(boxes)
        bounds = (b[:, 0].min() - 1, b[:, 1].min() - 1, b[:, 2].max() + 1, b[:, 3].max() + 1)
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    if not (xmin < xmax and ymin < ymax):
        raise SafezoneError(f"bounds: need xmin < xmax and ymin < ymax, got {bounds}")
    return StaticMap(obstacles=obstacles, bounds=(xmin, ymin, xmax, ymax), version=version)


def make_observation(
    robot_position: ArrayLike,
    robot_velocity: ArrayLike,
    obstacles: Sequence[Obstacle],
    static_map: StaticMap,
    dt: float,
    time: float = 0.0,
    max_speeds: dict[str, float | None] | None = None,
) -> Observation:
    """An :class:`~safezone.types.Observation` from plain data (see :class:`Obstacle`).

    An obstacle's history is its own ``history`` if given, else ``[p − v·dt, p]`` from its
    velocity (at rest without one). ``max_speeds``: kind → declared maximum speed (m/s)
    for obstacles without their own ``max_speed`` (default: people 1.6 m/s after ISO
    13855, static 0, deterministic ones their largest observed speed).
    """
    table = speed_table(max_speeds)
    objs = []
    for i, ob in enumerate(obstacles):
        p = _point(ob.position, f"obstacles[{i}].position")
        hist = None if ob.history is None else np.asarray(ob.history, dtype=float).reshape(-1, 2)
        if hist is not None and not np.allclose(hist[-1], p):
            hist = np.vstack([hist, p])  # the history ends where the obstacle is now
        if ob.velocity is not None:
            v = _point(ob.velocity, f"obstacles[{i}].velocity")
        elif hist is not None and len(hist) >= 2:
            v = (hist[-1] - hist[-2]) / dt
        else:
            v = np.zeros(2)
        if hist is None or len(hist) < 2:
            hist = np.array([p - v * dt, p])
        if ob.kind not in _KINDS:
            raise SafezoneError(f"obstacles[{i}].kind: one of {', '.join(_KINDS)}, got {ob.kind!r}")
        speeds = np.linalg.norm(np.diff(hist, axis=0), axis=1) / dt if len(hist) > 1 else [0.0]
        limit = (
            _speed(ob.max_speed, f"obstacles[{i}].max_speed")
            if ob.max_speed is not None
            else table[str(_KINDS[ob.kind])]
        )
        objs.append(
            TrackedObject(
                id=i if ob.id is None else int(ob.id),
                shape=ob.shape(i),
                position=p,
                velocity=v,
                kind=_KINDS[ob.kind],
                history=hist,
                max_speed=float(max(np.max(speeds), np.hypot(*v))),
                speed_limit=limit,
            )
        )
    return Observation(
        time=float(time),
        robot=RobotState(
            position=_point(robot_position, "robot_position"),
            velocity=_point(robot_velocity, "robot_velocity"),
        ),
        objects=tuple(objs),
        static_map=static_map,
    )


@dataclass
class Navigator:
    """A planner with the bookkeeping of a control loop: histories by obstacle id, time.

    Parameters
    ----------
    planner
        A registered planner name (``safezone``, ``paper``, ``orca``, ``dwa``,
        ``social-force``, ``shortest-path``).
    robot_radius
        A disc robot of this radius, m; or give ``robot_shape``.
    robot_shape
        The robot's polygon around its reference point, m.
    v_max, a_max
        Speed (m/s) and acceleration (m/s²) limits.
    dt
        Control period, s: call :meth:`step` once per period.
    history
        Past positions kept per obstacle id.
    options
        The planner's keyword arguments (see ``safezone planners`` and docs/planners.md).
    shield
        The passive-safety shield between the planner and your robot (see
        docs/planners.md): None for the planner's default (on for ``safezone``), True or
        False; ``decision.info["shielded"]`` tells when it overrode the planner.
    max_speeds
        Kind (``person``, ``deterministic``, ``static``) → the most such obstacles can
        move, m/s, for obstacles without their own ``max_speed``: what the shield assumes
        (default: people 1.6 m/s, the human approach speed of ISO 13855).
    """

    planner: str = "safezone"
    robot_radius: float | None = 0.3
    robot_shape: ArrayLike | None = None
    v_max: float = 1.0
    a_max: float = float("inf")
    dt: float = 0.25
    history: int = 8
    options: dict[str, Any] = field(default_factory=dict)
    shield: bool | None = None
    max_speeds: dict[str, float | None] | None = None

    def __post_init__(self) -> None:
        if self.robot_shape is not None:
            try:
                shape = validate_vertices(self.robot_shape)
            except GeometryError as exc:
                raise SafezoneError(f"robot_shape: {exc}") from None
        elif self.robot_radius is not None and self.robot_radius > 0:
            shape = disc_vertices(float(self.robot_radius), 16)
        else:
            raise SafezoneError(f"robot_radius: must be > 0 m, got {self.robot_radius}")
        if not self.v_max > 0:
            raise SafezoneError(f"v_max: must be > 0 m/s, got {self.v_max}")
        if not self.a_max > 0:
            raise SafezoneError(f"a_max: must be > 0 m/s², got {self.a_max}")
        if not self.dt > 0:
            raise SafezoneError(f"dt: must be > 0 s, got {self.dt}")
        self.robot = RobotSpec(shape=shape, v_max=float(self.v_max), a_max=float(self.a_max))
        if self.shield is not None and not isinstance(self.shield, bool):
            raise SafezoneError(f"shield: expected True, False or None, got {self.shield!r}")
        opts = dict(self.options)
        if self.shield is not None:
            opts["shield"] = self.shield
        self._planner: Planner = make_planner(self.planner, **opts)
        speed_table(self.max_speeds)  # refused now, not at the first step
        self._map: StaticMap | None = None

    def reset(
        self,
        goal: ArrayLike,
        walls: Sequence[ArrayLike] | StaticMap | None = None,
        bounds: tuple[float, float, float, float] | None = None,
        seed: int = 0,
    ) -> None:
        """Start toward ``goal`` (m) with the known walls (polygons or a :class:`StaticMap`)."""
        g = _point(goal, "goal")
        if isinstance(walls, StaticMap):
            smap = walls
        else:
            if bounds is None and walls is None:
                raise SafezoneError("bounds: give the map's bounds or some walls")
            smap = static_map(walls, bounds=bounds)
        self._map = smap
        self._given = smap
        self._estimator: Any = None
        self._t = 0.0
        self._hist: dict[int, deque[FloatArray]] = {}
        self._planner.reset(g, smap, self.robot, self.dt, np.random.default_rng(seed))

    def update_map(self, new_map: StaticMap) -> None:
        """Replace the static map (give it a higher ``version``)."""
        self._map = new_map

    def step_scan(
        self,
        position: ArrayLike,
        velocity: ArrayLike,
        angles: ArrayLike,
        ranges: ArrayLike,
        max_range: float,
    ) -> Decision:
        """One decision from a lidar scan instead of a list of obstacles.

        The scan goes through safezone's own mapping and tracking
        (:class:`~safezone.tracking.estimator.LidarEstimator`, created at the first call
        over the bounds given to :meth:`reset`): walls seen are added to the static map,
        everything else becomes tracked obstacles with velocities and classes.

        Parameters
        ----------
        position, velocity
            The robot's position (m) and velocity (m/s), world frame.
        angles, ranges
            ``(B,)`` world-frame beam directions (rad) and measured ranges (m); a range of
            ``max_range`` or more means no return.
        max_range
            The sensor's range, m.
        """
        if self._map is None:
            raise SafezoneError("call reset(goal, ...) before step_scan()")
        a = np.asarray(angles, dtype=float).reshape(-1)
        r = np.asarray(ranges, dtype=float).reshape(-1)
        if a.shape != r.shape or len(a) == 0:
            raise SafezoneError(
                f"ranges: need one range per angle, got {len(r)} ranges for {len(a)} angles"
            )
        if not np.all(np.isfinite(a)) or np.any(np.isnan(r)) or np.any(r < 0):
            raise SafezoneError("ranges: angles must be finite and ranges >= 0 m (inf: none)")
        if not max_range > 0:
            raise SafezoneError(f"max_range: must be > 0 m, got {max_range}")
        if self._estimator is None:
            from safezone.sensing.lidar_perception import default_cell
            from safezone.tracking.estimator import EstimatorParams, LidarEstimator

            self._estimator = LidarEstimator(
                self._map.bounds, EstimatorParams(cell=default_cell(self._map.bounds))
            )
        p = _point(position, "position")
        self._estimator.update(self._t, p, a, np.minimum(r, max_range), float(max_range))
        sensed = self._estimator.static_map
        # Walls given at reset stay known; the grid adds what the scans showed.
        smap = StaticMap(
            obstacles=shapely.union(self._given.obstacles, sensed.obstacles),
            bounds=self._map.bounds,
            version=sensed.version,
            grid=sensed.grid if self._given.obstacles.is_empty else None,
        )
        obs = Observation(
            time=self._t,
            robot=RobotState(p, _point(velocity, "velocity")),
            objects=tuple(self._estimator.objects(self._t)),
            static_map=smap,
        )
        dec = self._timed_plan(obs)
        dec.info["tracks"] = len(obs.objects)
        self._t += self.dt
        return dec

    def _timed_plan(self, obs: Observation) -> Decision:
        """The planner's decision, with its wall and CPU time in ``info`` (ms)."""
        dec, dec.info["plan_ms"], dec.info["plan_cpu_ms"] = timed_plan(self._planner, obs)
        return dec

    def step(
        self, position: ArrayLike, velocity: ArrayLike, obstacles: Sequence[Obstacle] = ()
    ) -> Decision:
        """One decision: the velocity command for the next ``dt``, with diagnostics.

        ``decision.velocity`` (m/s), ``decision.mode``, ``decision.target`` (Q, m),
        ``decision.zones`` (shapely geometries) and ``decision.info["plan_ms"]`` (wall
        time, ms) and ``["plan_cpu_ms"]`` (CPU time of the calling thread, ms).
        """
        if self._map is None:
            raise SafezoneError("call reset(goal, ...) before step()")
        obs_list = []
        for i, ob in enumerate(obstacles):
            if ob.id is not None and ob.history is None:
                h = self._hist.setdefault(int(ob.id), deque(maxlen=self.history))
                h.append(_point(ob.position, f"obstacles[{i}].position"))
                if len(h) >= 2:
                    ob = dataclasses.replace(ob, history=np.array(h))
            obs_list.append(ob)
        obs = make_observation(
            position, velocity, obs_list, self._map, self.dt, self._t, self.max_speeds
        )
        dec = self._timed_plan(obs)
        self._t += self.dt
        return dec
