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

import gc
import math
import numbers
import reprlib
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.control.base import (
    Planner,
    executable_twist,
    limit_velocity,
    make_planner,
    timed_plan,
)
from safezone.errors import GeometryError, SafezoneError
from safezone.geometry.shapes import MAX_COORDINATE, disc_vertices, validate_vertices
from safezone.kinematics import Kinematics, kinematics_from, world_velocity
from safezone.kinematics.model import braking_problem
from safezone.mapping.occupancy import cells_to_geometry
from safezone.types import (
    Decision,
    DecisionMode,
    ObjectKind,
    Observation,
    RobotSpec,
    RobotState,
    StaticMap,
    TrackedObject,
)
from safezone.world.speed_limits import DEFAULT_MAX_SPEEDS, ISO_13855_APPROACH_SPEED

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


#: Most past positions an obstacle's ``history`` may hold.
MAX_HISTORY = 10_000
#: Most obstacles in one observation.
MAX_OBSTACLES = 100_000
#: Largest speed (m/s) and control period (s) accepted.
MAX_SPEED = 1e3
MAX_DT = 60.0
#: Largest heading accepted, rad (any angle is meant modulo 2π; this only refuses junk).
MAX_ANGLE = 1e6

_short = reprlib.Repr()
_short.maxstring = _short.maxother = 60
_short.maxlist = _short.maxtuple = 4


def _show(value: object) -> str:
    """A short, safe ``repr`` of a (possibly huge or hostile) value for a message."""
    try:
        return _short.repr(value)
    except Exception:  # a repr that fails is the user's, not ours to raise
        return f"<{type(value).__name__}>"


def _number(
    value: object,
    name: str,
    *,
    low: float | None = None,
    strict: bool = False,
    high: float = MAX_COORDINATE,
    inf_ok: bool = False,
) -> float:
    """``value`` as a float, or a :class:`SafezoneError` naming ``name`` and the value:
    a real number (not a bool, not a string), finite unless ``inf_ok`` (then only
    ``+inf``), ``>= low`` (``> low`` if ``strict``) and ``<= high`` when finite."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SafezoneError(f"{name}: expected a number, got {_show(value)}")
    try:
        v = float(value)
    except (OverflowError, ValueError):
        raise SafezoneError(f"{name}: expected a number, got {_show(value)}") from None
    if np.isnan(v) or (np.isinf(v) and not (inf_ok and v > 0)):
        raise SafezoneError(f"{name}: must be finite, got {v}")
    if low is not None and (v <= low if strict else v < low):
        raise SafezoneError(f"{name}: must be {'>' if strict else '>='} {low:g}, got {v:g}")
    if np.isfinite(v) and abs(v) > high:
        raise SafezoneError(f"{name}: must be within ±{high:g}, got {v:g}")
    return v


def _points(value: object, name: str, n: int | None = None, most: int = MAX_HISTORY) -> FloatArray:
    """``(k, 2)`` finite points (m) within the coordinate limit; exactly ``n`` if given,
    else 1 to ``most`` of them."""
    try:
        a = np.asarray(value, dtype=float)
    except (ValueError, TypeError, OverflowError):
        raise SafezoneError(f"{name}: expected [x, y] points, got {_show(value)}") from None
    if n is not None and a.shape == (2,):
        a = a.reshape(1, 2)
    if a.ndim != 2 or a.shape[1] != 2 or not 1 <= len(a) <= (most if n is None else n):
        what = "a point [x, y]" if n == 1 else f"a list of 1 to {most} [x, y] points"
        raise SafezoneError(f"{name}: expected {what}, got {_show(value)}")
    if n is not None and len(a) != n:
        raise SafezoneError(f"{name}: expected {n} points, got {len(a)}")
    if not np.all(np.isfinite(a)):
        raise SafezoneError(f"{name}: must be finite, got {_show(a.tolist())}")
    if np.abs(a).max() > MAX_COORDINATE:
        raise SafezoneError(
            f"{name}: coordinates must be within ±{MAX_COORDINATE:g} m, got {_show(a.tolist())}"
        )
    return a


def _plain_pair(value: object) -> FloatArray | None:
    """``value`` as a point (m) if it is the common case, a tuple or list of two plain
    finite numbers within :data:`MAX_COORDINATE`, checked without numpy's per-call overhead
    (a navigator checks a few points per obstacle per step); None otherwise."""
    if type(value) in (tuple, list) and len(value) == 2:  # type: ignore[arg-type]
        x, y = value  # type: ignore[misc]
        if (
            isinstance(x, float | int)
            and isinstance(y, float | int)
            and not (isinstance(x, bool) or isinstance(y, bool))
        ):
            if math.isfinite(x) and math.isfinite(y):
                if abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE:
                    return np.array((float(x), float(y)))
    return None


def _point(value: ArrayLike, name: str) -> FloatArray:
    # The common case at once; anything else goes the general way, which names what is
    # wrong.
    p = _plain_pair(value)
    return p if p is not None else _points(value, name, n=1)[0]


def _obstacle_point(value: ArrayLike, i: int, field: str) -> FloatArray:
    """:func:`_point` of ``obstacles[i].<field>``, the name written only for an error (a
    navigator checks a few points per obstacle per step)."""
    p = _plain_pair(value)
    return p if p is not None else _points(value, f"obstacles[{i}].{field}", n=1)[0]


def _identifier(value: object, name: str) -> int:
    """An obstacle id: an integer (or a float with an integral value)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SafezoneError(f"{name}: expected an integer, got {_show(value)}")
    try:
        i = int(value)
    except (OverflowError, ValueError):
        raise SafezoneError(f"{name}: expected an integer, got {_show(value)}") from None
    if i != value or abs(i) >= 2**63:
        raise SafezoneError(f"{name}: expected an integer below 2**63, got {_show(value)}")
    return i


def _ids(obstacles: Sequence[object]) -> dict[int, int]:
    """Id → index of the obstacles given an id; each checked, a shared one refused."""
    seen: dict[int, int] = {}
    for i, ob in enumerate(obstacles):
        if not isinstance(ob, Obstacle):
            raise SafezoneError(f"obstacles[{i}]: expected an Obstacle, got {_show(ob)}")
        if ob.id is None:
            continue
        ident = _identifier(ob.id, f"obstacles[{i}].id")
        if ident in seen:
            raise SafezoneError(
                f"obstacles[{i}].id: {ident} is also obstacles[{seen[ident]}]'s "
                "(each obstacle needs its own id)"
            )
        seen[ident] = i
    return seen


def _free_id(i: int, given: dict[int, int]) -> int:
    """The id of the ``i``-th obstacle given without one: ``i``, unless another obstacle
    was given that id (then a negative one of its own)."""
    return i if i not in given else -(i + 1)


@lru_cache(maxsize=256)
def _disc(radius: float) -> FloatArray:
    """The 16-gon of a disc obstacle (m), built once per radius (read-only)."""
    v = disc_vertices(radius, 16)
    v.setflags(write=False)
    return v


def _bounds(value: object) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` (m), finite, within the coordinate limit, non-empty."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise SafezoneError(f"bounds: expected (xmin, ymin, xmax, ymax), got {_show(value)}")
    if len(value) != 4:
        raise SafezoneError(
            f"bounds: expected 4 numbers (xmin, ymin, xmax, ymax), got {len(value)}: {_show(value)}"
        )
    xmin, ymin, xmax, ymax = (_number(v, f"bounds[{i}]") for i, v in enumerate(value))
    if not (xmin < xmax and ymin < ymax):
        raise SafezoneError(f"bounds: need xmin < xmax and ymin < ymax, got {_show(value)}")
    return xmin, ymin, xmax, ymax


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
        r = self.radius
        if type(r) is float and 0.0 < r <= MAX_COORDINATE and self.polygon is None:
            return _disc(r)  # (the common case, at once)
        where = f"obstacles[{index}]"
        if (r is None) == (self.polygon is None):
            raise SafezoneError(f"{where}: give exactly one of radius or polygon")
        if r is not None:
            return _disc(_number(r, f"{where}.radius", low=0.0, strict=True))
        try:
            return validate_vertices(self.polygon)
        except GeometryError as exc:
            raise SafezoneError(f"{where}.polygon: {exc}") from None
        except Exception:
            raise SafezoneError(
                f"{where}.polygon: expected a list of [x, y] vertices, got {_show(self.polygon)}"
            ) from None


def _speed(value: object, name: str, none_ok: bool = False) -> float | None:
    if value is None and none_ok:
        return None
    return _number(value, f"{name} (m/s)", low=0.0, high=MAX_SPEED)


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
        try:
            g = np.asarray(grid, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise SafezoneError(
                f"grid: expected a 2-D array of numbers, got {_show(grid)}"
            ) from None
        if g.ndim != 2:
            raise SafezoneError(f"grid: expected a 2-D array, got shape {g.shape}")
        cell_size = _number(cell_size, "cell_size (m)", low=0.0, strict=True)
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
    return StaticMap(obstacles=obstacles, bounds=_bounds(bounds), version=int(version))


def _fastest_steps(hists: Sequence[FloatArray], dt: float) -> list[float]:
    """The largest step speed (m/s) of each ``(k, 2)`` history of positions ``dt`` (s)
    apart, computed at once for the histories of each length."""
    out = [0.0] * len(hists)
    by_len: dict[int, list[int]] = {}
    for j, h in enumerate(hists):
        by_len.setdefault(len(h), []).append(j)
    for idx in by_len.values():
        stack = np.stack([hists[j] for j in idx])
        step = stack[:, 1:] - stack[:, :-1]
        fast = np.sqrt((step * step).sum(axis=2).max(axis=1)) / dt
        for j, f in zip(idx, fast.tolist(), strict=True):
            out[j] = f
    return out


def _check_obstacle_list(obstacles: object) -> None:
    """A list (sequence) of at most :data:`MAX_OBSTACLES` items, or a :class:`SafezoneError`."""
    if isinstance(obstacles, str | bytes) or not isinstance(obstacles, Sequence):
        raise SafezoneError(f"obstacles: expected a list of Obstacle, got {_show(obstacles)}")
    if len(obstacles) > MAX_OBSTACLES:
        raise SafezoneError(f"obstacles: at most {MAX_OBSTACLES}, got {len(obstacles)}")


def _observed_objects(
    obstacles: Sequence[Obstacle],
    dt: float,
    table: dict[str, float | None],
    seen: dict[int, int],
    tracked: Sequence[FloatArray | None] | None = None,
) -> tuple[TrackedObject, ...]:
    """The tracked objects of checked ``obstacles`` (a list of :class:`Obstacle`; ``seen``
    their ids, :func:`_ids`) for steps ``dt`` (s), with the class speeds ``table``.

    ``tracked``: for each obstacle, the history (m) a :class:`Navigator` gathered for its
    id from positions it checked, ending at its position, or None (its own, else one from
    its velocity)."""
    rows: list[tuple[int, FloatArray, FloatArray, FloatArray, ObjectKind, float | None]] = []
    hists: list[FloatArray] = []
    for i, ob in enumerate(obstacles):
        known = None if tracked is None else tracked[i]
        if known is not None:  # (checked, and ending where the obstacle is)
            hist = known
            p = hist[-1].copy()
        else:
            p = _obstacle_point(ob.position, i, "position")
            hist = None if ob.history is None else _points(ob.history, f"obstacles[{i}].history")
            if hist is not None and max(abs(hist[-1, 0] - p[0]), abs(hist[-1, 1] - p[1])) > 1e-9:
                hist = np.vstack([hist, p])  # the history ends where the obstacle is now
        if ob.velocity is not None:
            v = _obstacle_point(ob.velocity, i, "velocity")
        elif hist is not None and len(hist) >= 2:
            v = (hist[-1] - hist[-2]) / dt
        else:
            v = np.zeros(2)
        if hist is None or len(hist) < 2:
            hist = np.array([p - v * dt, p])
        if not isinstance(ob.kind, str) or ob.kind not in _KINDS:
            raise SafezoneError(
                f"obstacles[{i}].kind: one of {', '.join(_KINDS)}, got {_show(ob.kind)}"
            )
        limit = (
            _speed(ob.max_speed, f"obstacles[{i}].max_speed")
            if ob.max_speed is not None
            else table[str(_KINDS[ob.kind])]
        )
        ident = _free_id(i, seen) if ob.id is None else int(ob.id)
        rows.append((ident, ob.shape(i), p, v, _KINDS[ob.kind], limit))
        hists.append(hist)
    fastest = _fastest_steps(hists, dt)
    return tuple(
        TrackedObject(
            id=ident,
            shape=shape,
            position=p,
            velocity=v,
            kind=kind,
            history=hist,
            max_speed=max(fast, math.hypot(v[0], v[1])),
            speed_limit=limit,
        )
        for (ident, shape, p, v, kind, limit), hist, fast in zip(rows, hists, fastest, strict=True)
    )


def make_observation(
    robot_position: ArrayLike,
    robot_velocity: ArrayLike,
    obstacles: Sequence[Obstacle],
    static_map: StaticMap,
    dt: float,
    time: float = 0.0,
    max_speeds: dict[str, float | None] | None = None,
    robot_heading: float = 0.0,
    robot_twist: ArrayLike | None = None,
) -> Observation:
    """An :class:`~safezone.types.Observation` from plain data (see :class:`Obstacle`).

    ``robot_heading`` (rad) and ``robot_twist`` ``(v, ω)`` (m/s, rad/s): for a robot with
    a heading (non-holonomic kinematics).

    An obstacle's history is its own ``history`` if given, else ``[p − v·dt, p]`` from its
    velocity (at rest without one). ``max_speeds``: kind → declared maximum speed (m/s)
    for obstacles without their own ``max_speed`` (default: people 1.6 m/s after ISO
    13855, static 0, deterministic ones their largest observed speed).
    """
    table = speed_table(max_speeds)
    dt = _number(dt, "dt (s)", low=0.0, strict=True, high=MAX_DT)
    time = _number(time, "time (s)")
    _check_obstacle_list(obstacles)
    objs = _observed_objects(obstacles, dt, table, _ids(obstacles))
    return Observation(
        time=float(time),
        robot=RobotState(
            position=_point(robot_position, "robot_position"),
            velocity=_point(robot_velocity, "robot_velocity"),
            heading=_number(robot_heading, "robot_heading (rad)", low=-MAX_ANGLE, high=MAX_ANGLE),
            twist=None if robot_twist is None else _point(robot_twist, "robot_twist"),
        ),
        objects=objs,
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
        Speed (m/s, finite) and acceleration (m/s²; None or inf: unlimited) limits. Every
        command is one the robot can execute from its reported velocity: within
        ``a_max·dt`` of it and at most ``v_max`` (a robot reported faster than ``v_max``
        slows as hard as ``a_max`` allows, whatever the planner).
    dt
        Control period, s: call :meth:`step` once per period (or pass its time ``t``).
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
    door_span
        With scans (:meth:`step_scan`): the widest gap (m) a sliding door of your site may
        close. A door open in its wall's pocket is invisible to scans until it comes out,
        so every wall end beside a gap up to this wide is taken as one that may let a
        panel out at the deterministic movers' speed bound (``max_speeds``), and the
        shield keeps the moving robot out of its reach (see docs/planners.md). 0 (the
        default): your site has no doors that hide in walls.
    goal_tolerance
        Within this distance of the goal (m) the robot has arrived: mode ``at_goal``, and
        the command brakes to a stop.
    forget_after
        An obstacle id unseen for this long (s) loses its history (a new object may take
        its id; memory stays bounded however many ids come and go).
    open_margin
        Open space (``reset`` without walls or bounds): the map's box is kept at least
        this far (m) beyond the robot, the goal and every obstacle, growing as they move.
    kinematics
        How the robot moves: ``"holonomic"`` (the default: any direction at once),
        ``"diff-drive"``, or a mapping with the model's limits, e.g. ``{"model":
        "diff-drive", "omega_max": 2.0, "alpha_max": 3.0}`` or ``{"model": "car-like",
        "wheelbase": 0.5, "min_turning_radius": 1.0}`` (see
        :class:`~safezone.kinematics.Kinematics`). A robot with a heading passes it to
        :meth:`step` and gets ``decision.twist`` ``(v, ω)``, the ROS ``geometry_msgs/Twist``
        convention (m/s forward, rad/s counter-clockwise), besides the world velocity.
    freeze_gc
        At each :meth:`reset`, collect garbage once and freeze what exists then
        (``gc.freeze()``): the imported modules' tens of thousands of objects are never
        scanned again, so no step pays a full collection (~40 ms). It acts on your whole
        process; turn it off if you manage the garbage collector yourself.
    """

    planner: str = "safezone"
    robot_radius: float | None = 0.3
    robot_shape: ArrayLike | None = None
    v_max: float = 1.0
    a_max: float | None = float("inf")
    dt: float = 0.25
    history: int = 8
    options: dict[str, Any] = field(default_factory=dict)
    shield: bool | None = None
    max_speeds: dict[str, float | None] | None = None
    door_span: float = 0.0
    goal_tolerance: float = 0.05
    forget_after: float = 5.0
    open_margin: float = 20.0
    freeze_gc: bool = True
    kinematics: Kinematics | str | dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.robot_shape is not None:
            try:
                shape = validate_vertices(self.robot_shape)
            except GeometryError as exc:
                raise SafezoneError(f"robot_shape: {exc}") from None
            except Exception:
                got = _show(self.robot_shape)
                raise SafezoneError(
                    f"robot_shape: expected a list of [x, y] vertices, got {got}"
                ) from None
        else:
            if self.robot_radius is None:
                raise SafezoneError("robot_radius: give a radius (m) or a robot_shape")
            shape = disc_vertices(
                _number(self.robot_radius, "robot_radius (m)", low=0, strict=True), 16
            )
        v_max = _number(self.v_max, "v_max (m/s)", low=0.0, strict=True, high=MAX_SPEED)
        a_max = (
            np.inf
            if self.a_max is None
            else _number(self.a_max, "a_max (m/s²)", low=0.0, strict=True, inf_ok=True)
        )
        self.dt = _number(self.dt, "dt (s)", low=0.0, strict=True, high=MAX_DT)
        problem = braking_problem(v_max, float(a_max), self.dt)
        if problem is not None:
            raise SafezoneError(f"a_max (m/s²): {problem}")
        if (
            isinstance(self.history, bool)
            or not isinstance(self.history, int)
            or not (2 <= self.history <= MAX_HISTORY)
        ):
            raise SafezoneError(
                f"history: expected an integer from 2 to {MAX_HISTORY}, got {_show(self.history)}"
            )
        self.goal_tolerance = _number(self.goal_tolerance, "goal_tolerance (m)", low=0.0)
        self.door_span = _number(self.door_span, "door_span (m)", low=0.0)
        self.forget_after = _number(self.forget_after, "forget_after (s)", low=0.0, strict=True)
        self.open_margin = _number(self.open_margin, "open_margin (m)", low=0.0, strict=True)
        try:
            kin = kinematics_from(self.kinematics)  # type: ignore[arg-type]
        except SafezoneError:
            raise
        except Exception:
            raise SafezoneError(
                f"kinematics: a model name or a mapping of its fields, got {_show(self.kinematics)}"
            ) from None
        self.robot = RobotSpec(shape=shape, v_max=v_max, a_max=float(a_max), kinematics=kin)
        self._turns = not kin.holonomic
        if self.shield is not None and not isinstance(self.shield, bool):
            raise SafezoneError(f"shield: expected True, False or None, got {_show(self.shield)}")
        if not isinstance(self.options, dict):
            raise SafezoneError(
                f"options: expected a mapping of planner options, got {_show(self.options)}"
            )
        opts = dict(self.options)
        if self.shield is not None:
            opts["shield"] = self.shield
        self._planner: Planner = make_planner(self.planner, **opts)
        speed_table(self.max_speeds)  # refused now, not at the first step
        self._map: StaticMap | None = None
        self.invalid_commands = 0

    def reset(
        self,
        goal: ArrayLike,
        walls: Sequence[ArrayLike] | StaticMap | None = None,
        bounds: tuple[float, float, float, float] | None = None,
        seed: int = 0,
    ) -> None:
        """Start toward ``goal`` (m) with the known walls (polygons or a :class:`StaticMap`).

        Without walls and bounds the robot is in open space: the map is a box around
        everything, grown as needed (see ``open_margin``).
        """
        g = _point(goal, "goal")
        self._open = False
        if isinstance(walls, StaticMap):
            smap = walls
        elif bounds is None and walls is None:
            self._open = True
            m = self.open_margin
            smap = StaticMap(
                obstacles=shapely.Polygon(), bounds=(g[0] - m, g[1] - m, g[0] + m, g[1] + m)
            )
        else:
            smap = static_map(walls, bounds=bounds)
        self._goal = g
        self._map = smap
        self._given = smap
        self._estimator: Any = None
        #: The map the scans published last, the planner's map made from it with the
        #: walls given, and (with walls given) the occupied cells it holds (see
        #: :meth:`_scan_map`).
        self._merged: tuple[StaticMap, StaticMap, NDArray[np.bool_] | None] | None = None
        #: The grid's (origin, cell, shape) and its cells the given walls explain.
        self._explained: tuple[object, NDArray[np.bool_]] | None = None
        self._t: float | None = None
        self._hist: dict[int, _Sightings] = {}
        self._last_seen: dict[int, float] = {}
        self._planner.reset(g, smap, self.robot, self.dt, np.random.default_rng(seed))
        if self.freeze_gc:
            gc.collect()
            gc.freeze()

    def _clock(self, t: float | None) -> float:
        """This step's time (s): ``t`` if given (it must increase), else one ``dt`` on."""
        if t is None:
            return 0.0 if self._t is None else self._t + self.dt
        now = _number(t, "t (s)")
        if self._t is not None and now <= self._t:
            raise SafezoneError(f"t: must increase from step to step, got {now} after {self._t}")
        return now

    def _cover(self, points: FloatArray) -> None:
        """Open space: grow the map's box so that it keeps ``open_margin`` beyond
        ``points`` (m) and the goal (a new map version when it grows)."""
        m = self.open_margin
        pts = np.vstack([points, self._goal[None]])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        b = self._map.bounds  # type: ignore[union-attr]
        if (
            lo[0] - b[0] >= m / 2
            and lo[1] - b[1] >= m / 2
            and b[2] - hi[0] >= m / 2
            and b[3] - hi[1] >= m / 2
        ):
            return
        box = (float(lo[0] - m), float(lo[1] - m), float(hi[0] + m), float(hi[1] + m))
        self._map = StaticMap(
            obstacles=shapely.Polygon(),
            bounds=_bounds(box),
            version=self._map.version + 1,  # type: ignore[union-attr]
        )

    def _inside(self, p: FloatArray, name: str) -> None:
        b = self._map.bounds  # type: ignore[union-attr]
        if not (b[0] <= p[0] <= b[2] and b[1] <= p[1] <= b[3]):
            raise SafezoneError(
                f"{name}: {p.tolist()} is outside the map's bounds {list(b)} "
                "(reset with bounds that hold the robot, or none for open space)"
            )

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
        t: float | None = None,
        *,
        heading: float | None = None,
        twist: ArrayLike | None = None,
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
        t
            The scan's time, s (see :meth:`step`).
        heading, twist
            For a robot with a heading (see :meth:`step`).
        """
        if self._map is None:
            raise SafezoneError("call reset(goal, ...) before step_scan()")
        try:
            a = np.asarray(angles, dtype=float).reshape(-1)
            r = np.asarray(ranges, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            raise SafezoneError(
                f"angles, ranges: expected arrays of numbers, got {_show(angles)}, {_show(ranges)}"
            ) from None
        if a.shape != r.shape or len(a) == 0:
            raise SafezoneError(
                f"ranges: need one range per angle, got {len(r)} ranges for {len(a)} angles"
            )
        if not np.all(np.isfinite(a)) or np.any(np.isnan(r)) or np.any(r < 0):
            raise SafezoneError("ranges: angles must be finite and ranges >= 0 m (inf: none)")
        max_range = _number(max_range, "max_range (m)", low=0.0, strict=True)
        if self._estimator is None:
            from safezone.sensing.lidar_perception import default_cell
            from safezone.tracking.estimator import EstimatorParams, LidarEstimator

            # What may come out of structure seen to move: the declared bound of
            # deterministic movers (machines), else of the fastest moving class.
            table = speed_table(self.max_speeds)
            moving = [
                v
                for k in (str(ObjectKind.DETERMINISTIC), str(ObjectKind.NONDETERMINISTIC))
                if (v := table.get(k)) is not None
            ]
            self._estimator = LidarEstimator(
                self._map.bounds,
                EstimatorParams(cell=default_cell(self._map.bounds)),
                movable_speed=moving[0] if moving else ISO_13855_APPROACH_SPEED,
                door_span=self.door_span,
            )
        p, theta = self._pose(position, heading)
        now = self._clock(t)
        self._inside(p, "position")
        self._estimator.update(now, p, a, np.minimum(r, max_range), float(max_range))
        smap = self._scan_map(self._estimator.static_map)
        v0 = _point(velocity, "velocity")
        obs = Observation(
            time=now,
            robot=RobotState(p, v0, theta, self._twist(twist, v0, theta)),
            objects=tuple(self._estimator.objects(now)),
            static_map=smap,
        )
        self._t = now
        dec = self._command(self._timed_plan(obs), obs.robot)
        dec.info["tracks"] = len(obs.objects)
        return dec

    def _scan_map(self, sensed: StaticMap) -> StaticMap:
        """The planner's map from the map the scans published: the walls given at
        :meth:`reset` stay known, and the scans add what they showed.

        Without walls given it is the scans' map (its grid included). With walls given
        the planner gets walls alone, exact: the given ones and the occupied cells they
        do not explain (a cell whose centre lies within half a cell's diagonal of a given
        wall is that wall seen; the others are structure the walls did not tell of). It is
        made again only when those cells, or the structure seen to move, change: the
        planner and its shield keep their walls per map object, and each new map rebuilt
        the exact visibility graph (60 ms a step, as a wall seen from a new angle changes
        a few cells nearly every scan).
        """
        given = self._given
        if given.obstacles.is_empty:
            if self._merged is None or self._merged[0] is not sensed:
                merged = StaticMap(
                    obstacles=shapely.union(given.obstacles, sensed.obstacles),
                    bounds=self._map.bounds,
                    version=sensed.version,
                    grid=sensed.grid,
                    movable=given.movable + sensed.movable,
                )
                self._merged = (sensed, merged, None)
            return self._merged[1]
        grid = sensed.grid
        if grid is None:  # (the estimator always publishes a grid)
            raise SafezoneError("step_scan: the scans' map has no grid")
        key = (grid.origin, grid.cell, grid.shape)
        if self._explained is None or self._explained[0] != key:
            xs, ys = grid.centres()
            cx, cy = np.meshgrid(xs, ys)
            near = shapely.dwithin(
                given.obstacles,
                shapely.points(np.column_stack([cx.ravel(), cy.ravel()])),
                grid.cell * np.sqrt(0.5) + 1e-9,
            ).reshape(grid.shape)
            self._explained = (key, near)
        occupied = grid.occupied & ~self._explained[1]
        held = self._merged
        if (
            held is not None
            and held[2] is not None
            and np.array_equal(held[2], occupied)
            and held[0].movable == sensed.movable
        ):
            return held[1]
        merged = StaticMap(
            obstacles=shapely.union(
                given.obstacles, cells_to_geometry(occupied, grid.origin, grid.cell)
            ),
            bounds=self._map.bounds,
            version=sensed.version,
            grid=None,
            movable=given.movable + sensed.movable,
        )
        self._merged = (sensed, merged, occupied)
        return merged

    def _timed_plan(self, obs: Observation) -> Decision:
        """The planner's decision, with its wall and CPU time in ``info`` (ms)."""
        dec, dec.info["plan_ms"], dec.info["plan_cpu_ms"] = timed_plan(self._planner, obs)
        return dec

    def step(
        self,
        position: ArrayLike,
        velocity: ArrayLike,
        obstacles: Sequence[Obstacle] = (),
        t: float | None = None,
        *,
        heading: float | None = None,
        twist: ArrayLike | None = None,
    ) -> Decision:
        """One decision: the velocity command for the next ``dt``, with diagnostics.

        A robot with a heading (``kinematics`` not holonomic) gives its ``heading`` (rad,
        counter-clockwise from +x; or ``position`` as a pose ``(x, y, heading)``) and its
        current ``twist`` ``(v, ω)`` (m/s, rad/s; default: ``velocity`` along the heading,
        not turning); it gets ``decision.twist``, the command to send, within all its
        limits, and ``decision.velocity``, the world velocity that twist starts with.

        ``t`` is the time of this observation (s, increasing; default: one ``dt`` after
        the last step): obstacles' velocities are estimated from their positions at the
        times they were seen, so a late or missed period does not skew them.

        ``decision.velocity`` (m/s), ``decision.mode``, ``decision.target`` (Q, m),
        ``decision.zones`` (shapely geometries) and ``decision.info["plan_ms"]`` (wall
        time, ms) and ``["plan_cpu_ms"]`` (CPU time of the calling thread, ms). A planner
        command that is not a number is replaced by braking, with
        ``info["invalid_command"]`` set and :attr:`invalid_commands` counted.
        """
        if self._map is None:
            raise SafezoneError("call reset(goal, ...) before step()")
        now = self._clock(t)
        p, theta = self._pose(position, heading)
        v0 = _point(velocity, "velocity")
        w0 = self._twist(twist, v0, theta)
        _check_obstacle_list(obstacles)
        ids = _ids(obstacles)
        if self._open:
            where = [p[None]] + [
                _obstacle_point(ob.position, i, "position")[None] for i, ob in enumerate(obstacles)
            ]
            self._cover(np.vstack(where))
        self._inside(p, "position")
        tracked = [self._history(i, ob, now) for i, ob in enumerate(obstacles)]
        self._forget(now, set(ids))
        self._t = now
        if np.hypot(*(self._goal - p)) <= self.goal_tolerance:
            stop = limit_velocity(np.zeros(2), v0, np.inf, self.robot.a_max, self.dt)
            dec = Decision(stop, DecisionMode.AT_GOAL, target=self._goal.copy())
            if self._turns:
                dec.velocity, dec.twist = np.zeros(2), np.zeros(2)
                state = RobotState(p, v0, theta, w0)
                return self._command(dec, state)
            return dec
        obs = Observation(
            time=float(now),
            robot=RobotState(position=p, velocity=v0, heading=theta, twist=w0),
            objects=_observed_objects(
                obstacles, self.dt, speed_table(self.max_speeds), ids, tracked
            ),
            static_map=self._map,
        )
        return self._command(self._timed_plan(obs), obs.robot)

    def _pose(self, position: ArrayLike, heading: float | None) -> tuple[FloatArray, float]:
        """The position (m) and heading (rad) of a step: a robot with a heading needs
        one, given as ``heading`` or as the third element of ``position``."""
        if heading is None and self._turns:
            try:
                pose = np.asarray(position, dtype=float).reshape(-1)
            except (TypeError, ValueError, OverflowError):
                pose = np.zeros(0)
            if len(pose) != 3:
                raise SafezoneError(
                    f"heading: required for a {self.robot.kinematics.model} robot (rad, "
                    f"counter-clockwise from +x): pass heading=... or position as "
                    f"(x, y, heading); got position {_show(position)}"
                )
            heading, position = float(pose[2]), pose[:2]
        p = _point(position, "position")
        if heading is None:
            return p, 0.0
        theta = _number(heading, "heading (rad)", low=-MAX_ANGLE, high=MAX_ANGLE)
        return p, float(theta)

    def _twist(self, twist: ArrayLike | None, v0: FloatArray, theta: float) -> FloatArray | None:
        """The robot's current twist ``(v, ω)`` (None for a holonomic robot)."""
        if not self._turns:
            return None
        if twist is None:
            return np.array([float(v0[0] * np.cos(theta) + v0[1] * np.sin(theta)), 0.0])
        return _point(twist, "twist")

    def _history(self, i: int, ob: Obstacle, now: float) -> FloatArray | None:
        """The history (m) the id of ``ob`` has gathered, resampled every ``dt`` back from
        ``now`` (s) from the times it was seen (as given when steps are ``dt`` apart);
        None for an obstacle without an id, with its own history, or first seen now."""
        if ob.id is None or ob.history is not None:
            return None
        ident = int(ob.id)
        h = self._hist.get(ident)
        if h is None:
            h = self._hist[ident] = _Sightings(self.history)
        h.add(now, _obstacle_point(ob.position, i, "position"), self.dt)
        self._last_seen[ident] = now
        if len(h.times) < 2:
            return None
        pts = h.points
        if not any(h.odd):
            return pts
        times = np.array(h.times)
        k = np.arange(int(np.floor((now - times[0]) / self.dt + 1e-9)), -1, -1)
        at = now - k * self.dt
        hist = np.column_stack([np.interp(at, times, pts[:, 0]), np.interp(at, times, pts[:, 1])])
        return hist if len(hist) >= 2 else pts[-2:]

    def _forget(self, now: float, present: set[int]) -> None:
        """Drop the histories of ids unseen for longer than ``forget_after``."""
        old = [
            i
            for i, seen in self._last_seen.items()
            if i not in present and now - seen > self.forget_after
        ]
        for i in old:
            del self._last_seen[i]
            self._hist.pop(i, None)

    def _command(self, dec: Decision, state: RobotState) -> Decision:
        """The decision with a command the robot can execute from ``state``: a velocity
        (m/s), or for a robot with a heading a twist (and the world velocity it starts
        with)."""
        v0 = state.velocity
        cmd = np.asarray(dec.velocity, dtype=float).reshape(2)
        if self._turns:
            given = cmd if dec.twist is None else np.asarray(dec.twist, dtype=float)
            if not np.all(np.isfinite(given)):
                self.invalid_commands += 1
                dec.info["invalid_command"] = True
                dec.velocity, dec.twist = np.zeros(2), np.zeros(2)
                dec.mode = DecisionMode.BRAKE
            tw = executable_twist(dec, state, self.robot, self.dt)
            dec.twist = tw
            dec.velocity = world_velocity(tw, state.heading)[0]
            return dec
        if not np.all(np.isfinite(cmd)):
            self.invalid_commands += 1
            dec.info["invalid_command"] = True
            dec.info["planner_velocity"] = [float(x) for x in cmd]
            cmd = np.zeros(2)
            dec.mode = DecisionMode.BRAKE
        r = self.robot
        dec.velocity = limit_velocity(cmd, v0, r.v_max, r.a_max, self.dt)
        return dec


class _Sightings:
    """The last sightings of one obstacle id: their times (s) and checked positions (m),
    and for each two in a row whether they are not ``dt`` apart (kept as they come, so
    that a step does not compare every pair again)."""

    __slots__ = ("_buffer", "odd", "times")

    def __init__(self, n: int):
        self.times: deque[float] = deque(maxlen=n)
        self.odd: deque[bool] = deque(maxlen=n - 1)
        # The positions, the last ``len(times)`` rows (kept in an array: a step reads every
        # id's as one, which from a deque of points cost a conversion per point).
        self._buffer = np.zeros((n, 2))

    def add(self, t: float, p: FloatArray, dt: float) -> None:
        """One more sighting at time ``t`` (s) and position ``p`` (m) of steps ``dt`` (s)."""
        if self.times:
            self.odd.append(abs(t - self.times[-1] - dt) > 1e-9 * max(1.0, dt))
        buf = self._buffer
        if len(self.times) == len(buf):
            buf[:-1] = buf[1:]
            buf[-1] = p
        else:
            buf[len(self.times)] = p
        self.times.append(t)

    @property
    def points(self) -> FloatArray:
        """The positions (m) of :attr:`times`, oldest first, ``(len(times), 2)`` (a copy)."""
        return self._buffer[: len(self.times)].copy()
