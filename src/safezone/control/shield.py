"""A passive-safety shield over any planner: if a collision happens, the robot is stopped.

Passive safety (Macek et al. 2009; Mitsch, Ghorbal & Platzer, RSS 2013) asks that the robot
never be *moving* when it touches anything. The shield enforces it step by step, whatever
planner proposes the command:

* Each object ``i`` may be anywhere in its **reachable set** ``R_i(τ) = S_i ⊕ D(u_i·τ)``
  ``τ`` seconds from now: its exact shape grown by its declared maximum speed ``u_i``
  (:mod:`safezone.world.speed_limits`: people 1.6 m/s after ISO 13855, deterministic
  movers their known motion, static things 0) times the elapsed time. A map built from
  scans adds its structure seen to move (:class:`~safezone.types.MovableStructure`): each
  part of its source grown so, which counts only where the robot's body overlaps the
  region the thing that left moves in.
* A command passes only if, after executing it for one step (as the simulator will: within
  ``v_max`` and ``a_max``), the robot can still brake to a stop under ``a_max`` without its
  shape, while it moves, meeting any object's reachable set or any wall. With unlimited
  acceleration the robot stops at once, so the step itself must be clear. A robot with a
  heading moves while it turns on the spot, a round one too: its rim then moves at
  ``ρ·|ω|`` against whatever touches it, the speed :mod:`safezone.sim.fault` counts.
* The test is exact and conservative: each step of the braking path is cut into
  ``substeps`` pieces, and the region the robot sweeps over a piece ending at time ``τ``
  must keep a distance of at least ``u_i·τ`` from object ``i`` (GEOS distances between
  exact polygons, the discs of the reachable sets never approximated) and must not overlap
  a wall's interior.
* With a map built from scans, every cell never observed within reach of the braking
  path is a wall too (:meth:`~safezone.mapping.occupancy.GridSnapshot.unobserved`): the
  robot never moves where it has not looked. Such a map can grow onto the robot (a cell
  marked occupied reaches beyond the surface that returned the beam). Where the robot's
  body overlaps the solid, it is off there by at least that depth: the solid near the
  robot is then taken only where beams have not crossed, and back by the depth the body
  still lies in it (an erosion from the free space around the body,
  :func:`_grown_onto_taken_back`), so a motion deeper into it still fails, one along or
  out of it passes, and the walls beyond stay in the test.
* A command that fails is replaced by the admissible velocity nearest to it, searched over
  the velocities reachable in one step; if none is admissible, the robot brakes as hard as
  it can.

Why it holds (recursive feasibility): if every object keeps to its bound, the braking
continuation of the last admissible command is admissible again one step later (each
object is then within ``u_i·dt`` of where it was, and ``D(u·dt) ⊕ D(u·τ) = D(u·(dt + τ))``),
so the robot can always fall back on braking, and braking never moves it into a reachable
set. What can still happen: an object faster than declared, or one that enters the scene
within its reach of the robot's braking path, which the simulator counts as not the robot's
fault (:mod:`safezone.sim.fault`); or one that was hidden from the sensor, which it counts
as the robot's fault. Under lidar that includes a track the tracker coasts (unseen, at a
position extrapolated from its velocity, not grown by its bound for the time since) or
lost (unseen for longer than its coasting time: out of the test until seen again).

Hand-written because no library does this: reachability-based safety shields exist for
automated driving (e.g. CommonRoad's set-based tools) but not for polygonal robots among
people in Python, and the check has to share the simulator's exact dynamics.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.control.base import Planner, limit_velocities, limit_velocity, unique_points
from safezone.errors import SafezoneError
from safezone.geometry.minkowski import (
    configuration_space,
    convex_pieces,
    hull_sums,
    stacked_pieces,
)
from safezone.kinematics import braking_twists
from safezone.kinematics.arcs import round_radius
from safezone.kinematics.model import braking_problem
from safezone.types import Decision, DecisionMode, Observation, RobotSpec, StaticMap
from safezone.world.speed_limits import DEFAULT_MAX_SPEEDS
from safezone.world.world import map_walls

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_INTERIORS = "T********"


def braking_plans(first: FloatArray, a_max: float, dt: float, v_max: float) -> FloatArray:
    """Step velocities ``(M, n, 2)`` (m/s) of executing each ``first[m]`` for one step and
    then braking as hard as ``a_max`` allows (each later step ``a_max·dt`` slower along its
    direction), zero once stopped: exactly what the simulator does with zero commands.

    ``n`` is ``1 + ceil(v_max / (a_max·dt))`` (1 with unlimited acceleration).
    """
    first = np.ascontiguousarray(first, dtype=float).reshape(-1, 2)
    n_brake = 0 if not np.isfinite(a_max) else int(np.ceil(v_max / (a_max * dt) - 1e-12)) + 1
    # (a compiled loop: a step's shield asks for a few hundred plans; the same numbers;
    # numba loaded with the first shield, not with the package)
    from safezone.control.kernels import brake_from

    return brake_from(first, n_brake, float(a_max), float(dt))  # type: ignore[no-any-return]


def stopping(speed: float, a_max: float, dt: float) -> tuple[float, float]:
    """Time (s) the robot still moves and distance (m) it covers when it brakes from
    ``speed`` (m/s) at a step boundary (0 and 0 with unlimited acceleration)."""
    if not np.isfinite(a_max) or speed <= 0:
        return 0.0, 0.0
    first_brake = max(speed - a_max * dt, 0.0)
    steps = np.linalg.norm(
        braking_plans(np.array([[first_brake, 0.0]]), a_max, dt, speed)[0], axis=1
    )
    steps = steps[steps > 0]
    return float(len(steps) * dt), float(steps.sum() * dt)


@dataclass(frozen=True)
class ShieldVerdict:
    """The shield's answer for one step.

    Attributes
    ----------
    velocity
        The command to execute, m/s.
    overridden
        Whether it differs from the planner's (executed) command.
    admissible
        Whether it passed the test (False only for the hard-brake fallback).
    """

    velocity: FloatArray
    overridden: bool
    admissible: bool


#: How far around the robot the shield looks for walls when it bounds its distance to
#: them, m (beyond it the bound is this: a lower bound only makes more of the exact tests).
_WALL_LOOK = 5.0


def _areas(geoms: shapely.Geometry | NDArray[np.object_]) -> list[shapely.Geometry]:
    """The polygons of positive area among the parts of ``geoms`` (an overlay's slivers
    of lower dimension dropped)."""
    return [r for r in shapely.get_parts(geoms) if r.geom_type == "Polygon" and r.area > 0]


def _grown_boxes(geoms: NDArray[np.object_], d: FloatArray) -> NDArray[np.object_]:
    """Each geometry's bounding box grown by ``d`` (m, one each): what lies within ``d``
    of a geometry meets its grown box."""
    b = shapely.bounds(geoms)
    return shapely.box(b[:, 0] - d, b[:, 1] - d, b[:, 2] + d, b[:, 3] + d)


class _Solid:
    """What the robot must not overlap while it moves: the map's walls, one prepared part
    each in an STRtree (cached per map), and the objects that cannot move. Each question
    is answered from the parts near its geometries, exactly as from their union: the
    walls' parts are the parts of one union, and a still object that overlaps a wall
    changes no answer (each is about any part). On a cluttered map (26,000 wall parts)
    asking the union cost 15 ms a step."""

    def __init__(self, tree: shapely.STRtree, extra: list[shapely.Geometry]):
        self.tree = tree
        self.parts = tree.geometries
        self.extra = np.array(extra, dtype=object)

    def overlaps(self, geoms: NDArray[np.object_]) -> BoolArray:
        """Whether the interior of anything solid meets each of ``geoms``' interiors."""
        g = np.asarray(geoms, dtype=object).reshape(-1)
        out = np.zeros(len(g), dtype=bool)
        gi, pi = self.tree.query(g)  # the parts whose boxes meet
        if len(gi):
            hit = shapely.relate_pattern(self.parts[pi], g[gi], _INTERIORS)
            out[gi[hit]] = True
        if len(self.extra):
            out |= shapely.relate_pattern(self.extra[None, :], g[:, None], _INTERIORS).any(axis=1)
        return out

    def closer_than(self, geoms: NDArray[np.object_], dist: FloatArray) -> BoolArray:
        """Whether anything solid is nearer than ``dist`` (m, one per geometry) to each of
        ``geoms``."""
        g = np.asarray(geoms, dtype=object).reshape(-1)
        d = np.broadcast_to(np.asarray(dist, dtype=float).reshape(-1), g.shape)
        out = np.zeros(len(g), dtype=bool)
        gi, pi = self.tree.query(_grown_boxes(g, d))  # the parts whose boxes come near
        if len(gi):
            near = shapely.distance(self.parts[pi], g[gi]) < d[gi]
            out[gi[near]] = True
        if len(self.extra):
            out |= (shapely.distance(self.extra[None, :], g[:, None]) < d[:, None]).any(axis=1)
        return out

    def gap(self, geom: shapely.Geometry) -> float:
        """A lower bound on the distance (m) from anything solid to ``geom``: exact within
        :data:`_WALL_LOOK`, else that."""
        out = _WALL_LOOK
        pi = self.tree.query(_grown_boxes(np.array([geom], dtype=object), np.array([out])))[1]
        if len(pi):
            out = min(out, float(shapely.distance(self.parts[pi], geom).min()))
        if len(self.extra):
            out = min(out, float(shapely.distance(self.extra, geom).min()))
        return out


#: The step (m) of the depth by which walls grown onto the robot are taken back
#: (:func:`_grown_onto_taken_back`): the smallest multiple of it that clears the body.
_DEPTH_STEP = 0.002

#: The widest crack (m, half of it) between solid things that :func:`_grown_onto_taken_back`
#: does not count as free space.
_CRACK = 0.001

#: The grid (m) the solid taken back is snapped to: the slivers an overlay leaves where the
#: cut meets itself inside the solid (a wall a cell thick eroded by half a cell from both
#: sides) collapse and go, so that no verdict hangs on floating-point debris.
_SNAP = 1e-9


def _grown_onto_taken_back(
    tree: shapely.STRtree,
    extra: list[shapely.Geometry],
    here: shapely.Geometry,
    near: float,
    cap: float,
    seen_free: shapely.Geometry | None = None,
) -> tuple[list[shapely.Geometry], list[shapely.Geometry], float]:
    """The walls' parts and the still objects, where they overlap the robot's body
    ``here``, taken back from the free space around it by the depth the body lies in them.

    First, near the robot, the solid is taken only where beams have not crossed
    (``seen_free``: the map's cells observed and not occupied, m; None: no map of scans).
    The map's walls are its occupied cells, so this leaves them whole; it takes from a
    track taken for a wall what its outline spans of space seen free: the hull of a
    cluster of returns from two walls beside the robot (a corridor it starts in) covers
    the robot and the free space between them, where no wall can be.

    A map built from scans can grow onto the robot: an occupancy cell marked newly
    occupied reaches up to a cell beyond the surface that returned the beam, and the robot
    stands in free space (had it stood in a true wall, it would have touched it). So the
    map is off by at least the body's depth ``δ`` where the robot stands, and the shield
    trusts it there only beyond that: every solid point within ``δ`` of the free space
    within ``near`` (m) of the body's box is dropped (an erosion of the solid by ``δ`` near
    the robot). Its surfaces near the robot are then pushed back by ``δ``: a motion that
    would go deeper into them still fails, one along them or out of them passes, and walls
    farther away are the map's own.

    ``δ`` is the least multiple of :data:`_DEPTH_STEP` for which the body no longer
    overlaps the rest (found by bisection: more erosion leaves less solid); at most ``cap``
    (m), beyond which the body itself is dropped as well (no motion then goes deeper than
    where it stands). The solid near the robot is taken as one set (the union of the parts
    and still objects there, clipped to a box), never part by part, so the answer does not
    depend on how the walls are cut into parts nor on whether a still thing is a wall of
    the map or an object.

    Returns the parts (those near the robot merged, still objects among them), the still
    objects left apart and ``δ`` (m).
    """
    x0, y0, x1, y1 = here.bounds
    box = shapely.box(x0 - near, y0 - near, x1 + near, y1 + near)
    g = near + cap + _DEPTH_STEP  # the box every cut lies in
    clip = shapely.box(x0 - g, y0 - g, x1 + g, y1 + g)
    parts = np.asarray(tree.geometries, dtype=object)
    others = np.asarray(extra, dtype=object)
    hit = np.zeros(len(parts), dtype=bool)
    hit[tree.query(clip, predicate="intersects")] = True
    hit_other = shapely.intersects(clip, others) if len(others) else np.zeros(0, dtype=bool)
    around = np.concatenate([parts[hit], others[hit_other]])
    solid = shapely.union_all(shapely.intersection(around, clip))
    if seen_free is not None:
        solid = shapely.set_precision(shapely.difference(solid, seen_free), _SNAP)
    # The free space around the body, opened by a millimetre: a crack between two solid
    # things that nearly touch (a track beside the map's cells, floating-point apart)
    # is no free space the robot stands in, and eroding from it would eat them both.
    # (mitred both ways: a corner comes back where it was; round joins would move it)
    free = shapely.buffer(
        shapely.buffer(shapely.difference(box, solid), -_CRACK, join_style="mitre"),
        _CRACK,
        join_style="mitre",
    )

    def cut(k: int) -> shapely.Geometry:
        return shapely.buffer(free, k * _DEPTH_STEP)

    def rest(taken: shapely.Geometry) -> list[shapely.Geometry]:
        return _areas(shapely.set_precision(shapely.difference(solid, taken), _SNAP))

    rests: dict[int, list[shapely.Geometry]] = {}  # the solid left at each depth tried

    def clears(k: int) -> bool:
        if k not in rests:
            rests[k] = rest(cut(k))
        return not any(shapely.relate_pattern(r, here, _INTERIORS) for r in rests[k])

    hi = max(1, int(np.ceil(cap / _DEPTH_STEP)))
    if clears(0):  # the space seen free was all the body overlapped
        hi = 0
        left = rests[0]
    elif clears(hi):
        lo = 0  # overlapping at 0, clear at hi
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if clears(mid):
                hi = mid
            else:
                lo = mid
        left = rests[hi]
    else:
        left = rest(shapely.union(cut(hi), here))
    new_parts = [*parts[~hit], *left, *_areas(shapely.difference(around, clip))]
    shapely.prepare(np.asarray(new_parts, dtype=object))
    return new_parts, list(others[~hit_other]), hi * _DEPTH_STEP


def swept_box(a: FloatArray, b: FloatArray, below: ArrayLike, above: ArrayLike) -> FloatArray:
    """``(K, 4)`` boxes ``(xmin, ymin, xmax, ymax)`` (m) of a body swept from reference
    point ``a[k]`` to ``b[k]``: the box of the two points grown by ``below`` (the body's
    least offsets from its reference point, ≤ 0) and ``above`` (its greatest), each ``(2,)``
    or ``(K, 1)``. It holds the hull of the body at both ends, and so the body swept along
    the straight piece; for a robot that turns, give its radius (grown by the piece's sweep
    margin) each way."""
    lo = np.minimum(a, b) + below
    hi = np.maximum(a, b) + above
    return np.concatenate([lo, hi], axis=1)


def boxes_meet(a: FloatArray, b: FloatArray) -> BoolArray:
    """Whether boxes ``(xmin, ymin, xmax, ymax)`` meet, closed (touching counts), pairwise
    over broadcast ``(..., 4)`` arrays."""
    return (
        (a[..., 0] <= b[..., 2])
        & (a[..., 1] <= b[..., 3])
        & (a[..., 2] >= b[..., 0])
        & (a[..., 3] >= b[..., 1])
    )


@dataclass(frozen=True)
class _Scene:
    """One observation as the shield's test sees it: each object's speed bound (m/s),
    which cannot move, the walls with them (taken back where a map has grown onto the
    robot: :func:`_grown_onto_taken_back`), the distance (m) from the robot to those and
    from its reference point to each moving object's configuration-space obstacle.

    The objects are the observed ones, then one per part of the map's movable structure
    (:class:`~safezone.types.MovableStructure`), which moves only within its region.
    """

    bounds: FloatArray
    still: BoolArray
    hard: _Solid
    wall_gap: float
    gaps: FloatArray
    movers: NDArray[np.int64]
    positions: FloatArray  # (len(movers), 2): their origins, m
    cspaces: NDArray[np.object_]  # (len(movers),): their configuration-space obstacles
    shapes: NDArray[np.object_]  # (len(movers),): their shapes (world frame), m, for a
    # robot with a heading (empty otherwise)
    regions: NDArray[np.object_]  # (len(movers),): where each moves (None: anywhere)
    region_boxes: FloatArray  # (len(movers), 4): each region's bounds (xmin, ymin, xmax,
    # ymax), m (inf, inf, -inf, -inf where there is none: confined nowhere)


def _movable_parts(
    static_map: StaticMap,
) -> list[tuple[FloatArray, FloatArray, float, shapely.Geometry]]:
    """``(shape, position, speed bound, region)`` of each part of the map's movable
    structure: the convex hull of each connected part of its source (a superset of it, so
    the test stays sound), around the hull's centroid (m); the regions prepared."""
    out = []
    for m in static_map.movable:
        if m.speed_limit <= 0:
            continue
        shapely.prepare(m.region)
        for part in shapely.get_parts(m.source):
            hull = shapely.convex_hull(part)
            if hull.is_empty or hull.area <= 0:
                continue
            xy = np.asarray(hull.exterior.coords, dtype=float)[:-1]
            c = np.asarray(hull.centroid.coords, dtype=float)[0]
            out.append((xy - c, c, float(m.speed_limit), m.region))
    return out


class PassiveSafetyShield:
    """Passes a command only if the robot can still stop before anything can reach it.

    Parameters
    ----------
    substeps
        Pieces each step of the braking path is cut into for the test (more: less
        conservative, slower; the test is sound for any value).
    directions
        Directions of the velocity search when the planner's command fails.
    speed_levels
        Speeds of the search, as fractions of ``v_max``.
    max_speeds
        Class → assumed maximum speed (m/s) for objects whose perception gives no
        ``speed_limit`` (None for a class: the object's largest observed speed). Default:
        :data:`safezone.world.speed_limits.DEFAULT_MAX_SPEEDS`.
    """

    def __init__(
        self,
        substeps: int = 8,
        directions: int = 16,
        speed_levels: tuple[float, ...] = (1.0, 0.75, 0.5, 0.25),
        max_speeds: Mapping[str, float | None] | None = None,
    ):
        if int(substeps) < 1:
            raise SafezoneError(f"shield: substeps must be >= 1, got {substeps}")
        if int(directions) < 4:
            raise SafezoneError(f"shield: directions must be >= 4, got {directions}")
        if not speed_levels or any(not 0 < s <= 1 for s in speed_levels):
            raise SafezoneError(
                f"shield: speed_levels must be fractions in (0, 1], got {speed_levels}"
            )
        table = dict(DEFAULT_MAX_SPEEDS)
        for k, v in (max_speeds or {}).items():
            if str(k) not in table:
                raise SafezoneError(
                    f"shield: max_speeds: unknown class {k!r}; valid: {', '.join(table)}"
                )
            if v is not None and not (np.isfinite(v) and v >= 0):
                raise SafezoneError(f"shield: max_speeds[{k!r}] must be >= 0 m/s, got {v}")
            table[str(k)] = None if v is None else float(v)
        self.substeps = int(substeps)
        self.directions = int(directions)
        self.speed_levels = tuple(float(s) for s in speed_levels)
        self.max_speeds = table
        self._given_max_speeds = dict(max_speeds or {})

    def config(self) -> dict[str, Any]:
        """The shield's parameters (JSON-able)."""
        return {
            "substeps": self.substeps,
            "directions": self.directions,
            "speed_levels": list(self.speed_levels),
            **({"max_speeds": self._given_max_speeds} if self._given_max_speeds else {}),
        }

    def reset(self, robot: RobotSpec, dt: float) -> None:
        """Start an episode with this robot and step (s)."""
        self.robot = robot
        self.dt = float(dt)
        #: Whether the robot has a heading (commanded in twists, moving along arcs).
        self.turns = not robot.kinematics.holonomic
        self._radius = float(np.hypot(*np.asarray(robot.shape, dtype=float).T).max())
        # A round robot is tested as its circumscribed disc among moving objects (see
        # admissible_twists).
        self._round = round_radius(robot.shape)
        self._pieces = convex_pieces(np.asarray(robot.shape, dtype=float))
        self._verts = np.vstack(self._pieces)
        self._stacked = stacked_pieces(self._pieces)
        self._walls_of: tuple[StaticMap, shapely.Geometry, shapely.STRtree] | None = None
        self._parts_of: tuple[StaticMap, list[Any]] | None = None
        self._cspace_of: OrderedDict[bytes, shapely.Geometry] = OrderedDict()
        self._scene_of: tuple[Observation, _Scene] | None = None
        self._verdicts_of: tuple[Observation, dict[bytes, bool]] | None = None
        # A robot that brakes for too many steps cannot be planned for (the scenario and
        # the API refuse it earlier; this for robots changed on the command line).
        problem = braking_problem(robot.v_max, robot.a_max, self.dt)
        if problem is not None:
            raise SafezoneError(f"a_max (m/s²): {problem}")
        # (the compiled braking loop loaded in the setup, not in a step)
        braking_plans(np.zeros((1, 2)), robot.a_max, self.dt, robot.v_max)
        # How far the robot's reference point can get while the shield's plans move it:
        # one step at v_max, then braking (m).
        self._reach = float(robot.v_max) * self.dt + stopping(robot.v_max, robot.a_max, self.dt)[1]

    # ------------------------------------------------------------------ the test

    def passes(self, obs: Observation, first: FloatArray) -> BoolArray:
        """Whether each first command of ``first`` ``(M, 2)`` passes: followed by the
        hardest braking (:func:`braking_plans`; for a robot with a heading, ``first``
        are twists and :func:`~safezone.kinematics.braking_twists`), the robot keeps clear
        (:meth:`admissible`, :meth:`admissible_twists`).

        The verdicts are kept for the step's observation and each command asked once: a
        verdict depends on the command and the observation alone, a planner that searches
        among the shield's commands asks about the same command many times (38 % of the
        commands ``safezone`` asks with 20 people are distinct, ``planner_latency.py``'s
        episodes), and :meth:`filter` then asks again about the one it chose."""
        if self._verdicts_of is None or self._verdicts_of[0] is not obs:
            self._verdicts_of = (obs, {})
        verdicts = self._verdicts_of[1]
        rows = np.ascontiguousarray(first, dtype=float).reshape(-1, 2)
        keys = [row.tobytes() for row in rows]
        ask: dict[bytes, int] = {}
        for i, k in enumerate(keys):
            if k not in verdicts and k not in ask:
                ask[k] = i
        if ask:
            new = rows[list(ask.values())]
            r = self.robot
            if self.turns:
                ok = self.admissible_twists(
                    obs, braking_twists(r.kinematics, new, r.v_max, r.a_max, self.dt)
                )
            else:
                ok = self.admissible(obs, braking_plans(new, r.a_max, self.dt, r.v_max))
            verdicts.update(zip(ask, ok.tolist(), strict=True))
        return np.array([verdicts[k] for k in keys], dtype=bool)

    def speed_bounds(self, obs: Observation) -> FloatArray:
        """The speed bound ``u_i`` (m/s) assumed for each object of ``obs``."""
        out = np.empty(len(obs.objects))
        for i, o in enumerate(obs.objects):
            if o.speed_limit is not None:
                out[i] = o.speed_limit
                continue
            v = self.max_speeds.get(str(o.kind))
            out[i] = max(o.max_speed, float(np.hypot(*o.velocity))) if v is None else v
        return out

    def walls(self, static_map: StaticMap) -> shapely.Geometry:
        """The static obstacles and the map's edge (prepared; cached per map)."""
        return self._wall_parts(static_map)[0]

    def _wall_parts(self, static_map: StaticMap) -> tuple[shapely.Geometry, shapely.STRtree]:
        """:meth:`walls` and an STRtree of its parts (cached per map)."""
        if self._walls_of is None or self._walls_of[0] is not static_map:
            w = map_walls(static_map)
            shapely.prepare(w)
            parts = shapely.get_parts(w)
            shapely.prepare(parts)
            self._walls_of = (static_map, w, shapely.STRtree(parts))
        return self._walls_of[1], self._walls_of[2]

    def movable_parts(
        self, static_map: StaticMap
    ) -> list[tuple[FloatArray, FloatArray, float, shapely.Geometry]]:
        """:func:`_movable_parts` of ``static_map`` (cached per map)."""
        if self._parts_of is None or self._parts_of[0] is not static_map:
            self._parts_of = (static_map, _movable_parts(static_map))
        return self._parts_of[1]

    def _swept(self, a: FloatArray, b: FloatArray) -> NDArray[np.object_]:
        """``(K, P)`` convex hulls of each robot piece swept from ``a[k]`` to ``b[k]`` (m)."""
        segments = np.stack([a, b], axis=1)  # (K, 2, 2): each a two-point convex piece
        return hull_sums(self._stacked, segments).reshape(len(self._pieces), len(a)).T

    def admissible(self, obs: Observation, plans: FloatArray) -> BoolArray:
        """Whether each plan ``(M, n, 2)`` (step velocities, m/s, from
        :func:`braking_plans`) keeps the moving robot clear of every reachable set and wall.

        A plan whose robot never moves is admissible: a standing robot is never at fault.
        """
        m, n = plans.shape[:2]
        dt, sub = self.dt, self.substeps
        p = np.asarray(obs.robot.position, dtype=float)
        speed = np.linalg.norm(plans, axis=2)  # (M, n)
        moving = speed > 0
        ok = np.ones(m, dtype=bool)
        if not moving.any():
            return ok
        # Positions at the sub-step boundaries, (M, n, sub + 1, 2), and the path length
        # covered by the end of each piece (a bound on how far the robot has got from p).
        starts = p + np.concatenate(
            [np.zeros((m, 1, 2)), np.cumsum(plans[:, :-1] * dt, axis=1)], axis=1
        )
        frac = np.arange(sub + 1) / sub
        pts = starts[:, :, None, :] + plans[:, :, None, :] * dt * frac[None, None, :, None]
        covered = np.cumsum(speed * dt, axis=1)[:, :, None] - speed[:, :, None] * dt * (
            1 - frac[None, None, 1:]
        )  # (M, n, sub)
        t_end = (np.arange(n)[:, None] + frac[None, 1:]) * dt  # (n, sub)
        scene = self._scene(obs)
        u, hard = scene.bounds, scene.hard
        reach = np.cumsum(speed * dt, axis=1)  # (M, n): path length at each step's end
        need = moving & (reach >= scene.wall_gap - 1e-9)
        idx = np.nonzero(need)
        if len(idx[0]):
            a = pts[idx[0], idx[1], 0]
            b = pts[idx[0], idx[1], sub]
            swept = self._swept(a, b)
            hit = hard.overlaps(swept).reshape(swept.shape).any(axis=1)
            ok[np.unique(idx[0][hit])] = False

        # Moving objects: the piece ending at τ keeps a distance >= u·τ from the shape.
        # The distance from the robot swept along a piece to the shape is the distance
        # from the piece (a segment of the reference point) to the shape's configuration-
        # space obstacle ``shape ⊕ (−R)``, exactly: no swept polygon is built. All the
        # (object, plan, piece) triples that come near enough go to GEOS in one call.
        movers = scene.movers
        if len(movers):
            um, gm = u[movers], scene.gaps[movers]
            need = (moving & ok[:, None])[None, :, :, None] & (
                gm[:, None, None, None] - covered[None]
                < um[:, None, None, None] * t_end[None, None] - 1e-12
            )
            kk, mm, jj, ss = np.nonzero(need)
            confined = np.array([r is not None for r in scene.regions], dtype=bool)
            if len(kk) and confined[kk].any():
                # Movable structure moves only within its region: a piece whose swept
                # body stays out of it cannot meet it. The body swept over a piece lies in
                # the box of its ends grown by the robot's extent, so a piece whose box
                # misses the region's misses the region (exact, and no hull to build);
                # the others' hulls are built once per piece, whatever the structures.
                c = np.flatnonzero(confined[kk])
                a, b = pts[mm[c], jj[c], ss[c]], pts[mm[c], jj[c], ss[c] + 1]
                box = swept_box(a, b, self._verts.min(axis=0), self._verts.max(axis=0))
                inside = boxes_meet(box, scene.region_boxes[kk[c]])
                if inside.any():
                    d = np.flatnonzero(inside)
                    flat = (mm[c[d]] * n + jj[c[d]]) * sub + ss[c[d]]
                    pieces, back = np.unique(flat, return_inverse=True)
                    pm, rest = np.divmod(pieces, n * sub)
                    pj, ps = np.divmod(rest, sub)
                    hulls = self._swept(pts[pm, pj, ps], pts[pm, pj, ps + 1])[back]
                    regions = scene.regions[kk[c[d]]][:, None]
                    inside[d] = shapely.intersects(regions, hulls).any(axis=1)
                keep = np.ones(len(kk), dtype=bool)
                keep[c[~inside]] = False
                kk, mm, jj, ss = kk[keep], mm[keep], jj[keep], ss[keep]
            if len(kk):
                origin = scene.positions[kk]
                a = pts[mm, jj, ss] - origin
                b = pts[mm, jj, ss + 1] - origin
                segs = shapely.linestrings(np.stack([a, b], axis=1))
                d = shapely.distance(scene.cspaces[kk], segs)
                bad = d < um[kk] * t_end[jj, ss]
                ok[np.unique(mm[bad])] = False
        return ok

    def admissible_twists(self, obs: Observation, plans: FloatArray) -> BoolArray:
        """:meth:`admissible` for a robot with a heading: ``plans`` ``(M, n, 2)`` are step
        twists ``(v, ω)`` (from :func:`~safezone.kinematics.braking_twists`), driven along
        their exact arcs from the observed pose.

        Each piece of a step (a ``substeps``-th of it, ending at time ``τ``) is bounded by
        the hull of the robot at its two ends grown by the sweep margin ``δ``
        (:mod:`safezone.kinematics.arcs`): the hull must keep ``u_i·τ + δ`` from object
        ``i`` and ``δ`` from the walls (no overlap of interiors when ``δ = 0``).
        """
        from safezone.kinematics.arcs import integrate, sweep_margin, swept_hulls

        m, n = plans.shape[:2]
        dt, sub = self.dt, self.substeps
        r = obs.robot
        ok = np.ones(m, dtype=bool)
        moving = (plans != 0).any(axis=2)  # (M, n)
        if not moving.any():
            return ok
        # Poses at the start of each step, then at the sub-step boundaries (M, n, sub+1, 3).
        starts = np.empty((m, n, 3))
        starts[:, 0] = (r.position[0], r.position[1], r.heading)
        for j in range(1, n):
            starts[:, j] = integrate(starts[:, j - 1], plans[:, j - 1], dt)
        frac = np.arange(sub + 1) / sub
        poses = integrate(starts[:, :, None, :], plans[:, :, None, :], frac[None, None, :] * dt)
        margin = sweep_margin(self._verts, plans.reshape(-1, 2), dt / sub).reshape(m, n)
        ref_margin = sweep_margin(np.zeros((1, 2)), plans.reshape(-1, 2), dt / sub).reshape(m, n)
        # How far any body point may have got by the end of each piece (a bound): the
        # path covered plus the radius times the turn.
        step_len = (np.abs(plans[:, :, 0]) + self._radius * np.abs(plans[:, :, 1])) * dt
        covered = np.cumsum(step_len, axis=1)[:, :, None] - step_len[:, :, None] * (
            1 - frac[None, None, 1:]
        )  # (M, n, sub)
        t_end = (np.arange(n)[:, None] + frac[None, 1:]) * dt  # (n, sub)
        scene = self._scene(obs)
        u, hard = scene.bounds, scene.hard
        need_hull = moving[:, :, None] & np.ones((1, 1, sub), dtype=bool)
        wall_need = need_hull & (covered + margin[:, :, None] >= scene.wall_gap - 1e-9)
        obj_need = np.zeros_like(need_hull)
        movers = scene.movers
        for i in movers:
            obj_need |= need_hull & (
                scene.gaps[i] - covered < u[i] * t_end[None] + margin[:, :, None] + 1e-12
            )
        idx = np.nonzero(wall_need | obj_need)
        if len(idx[0]) == 0:
            return ok
        a = poses[idx[0], idx[1], idx[2]]
        b = poses[idx[0], idx[1], idx[2] + 1]
        delta = margin[idx[0], idx[1]]
        w = wall_need[idx]
        if w.any():  # walls: the turned body itself (a robot may stand touching them)
            hw = swept_hulls(self._pieces, a[w], b[w])
            dw = delta[w][:, None]
            bad = hard.closer_than(hw, np.broadcast_to(dw, hw.shape)).reshape(hw.shape)
            touch = (dw == 0).reshape(-1) & ~bad.any(axis=1)
            if touch.any():  # no margin: touching is allowed, overlapping is not
                bad[touch] |= hard.overlaps(hw[touch]).reshape(hw[touch].shape)
            ok[np.unique(idx[0][w][bad.any(axis=1)])] = False
        if self._round is not None:
            # Moving objects and a round robot: it lies in the disc of radius ρ about its
            # reference point at every heading, so the chords of the reference point's
            # arcs, kept ρ (and the reference point's own sweep margin) farther away,
            # bound the body. Far cheaper than hulls of the turned body, and at most
            # ρ − inradius (2 % of ρ for a 16-gon) more cautious.
            extra = self._round
            geoms = shapely.linestrings(np.stack([a[:, :2], b[:, :2]], axis=1))[:, None]
            delta = ref_margin[idx[0], idx[1]]
        else:
            extra = 0.0
            geoms = swept_hulls(self._pieces, a, b)  # (K, P)
        tau = t_end[idx[1], idx[2]]
        # For movable structure (see admissible): the turned body over a piece lies in the
        # box of its ends' reference points grown by the robot's radius and the piece's
        # sweep margin, and its hulls are built once per piece, whatever the structures.
        piece_margin = margin[idx[0], idx[1]]
        reach = (self._radius + piece_margin)[:, None]
        piece_box = swept_box(a[:, :2], b[:, :2], -reach, reach)
        bodies = np.empty((len(a), len(self._pieces)), dtype=object)
        built = np.zeros(len(a), dtype=bool)
        for k, i in enumerate(movers):
            sel = obj_need[idx] & ok[idx[0]]
            sel &= scene.gaps[i] - covered[idx] < u[i] * tau + delta + extra + 1e-12
            region = scene.regions[k]
            if region is not None and sel.any():
                # Movable structure moves only within its region (see admissible).
                sel &= boxes_meet(piece_box, scene.region_boxes[k])
                s_idx = np.flatnonzero(sel)
                new = s_idx[~built[s_idx]]
                if len(new):
                    bodies[new] = swept_hulls(self._pieces, a[new], b[new])
                    built[new] = True
                near = shapely.dwithin(region, bodies[s_idx], piece_margin[s_idx][:, None])
                sel[s_idx[~near.any(axis=1)]] = False
            if not sel.any():
                continue
            shape = scene.shapes[k]
            d = shapely.distance(shape, geoms[sel]).min(axis=1)
            bad = d < u[i] * tau[sel] + delta[sel] + extra
            ok[np.unique(idx[0][sel][bad])] = False
        return ok

    def _scene(self, obs: Observation) -> _Scene:
        """What :meth:`admissible` needs of ``obs`` whatever the plans (computed once per
        observation: a planner asks about several rounds of candidates each step)."""
        if self._scene_of is not None and self._scene_of[0] is obs:
            return self._scene_of[1]
        p = np.asarray(obs.robot.position, dtype=float)
        if self.turns:  # its body turned by its heading
            from safezone.kinematics.arcs import body_at

            here = shapely.polygons(body_at(self.robot.shape, np.array([*p, obs.robot.heading])))
        else:
            here = shapely.polygons(self.robot.shape + p)
        parts = self.movable_parts(obs.static_map)  # all with a speed bound > 0
        n_obs = len(obs.objects)
        local = [o.shape for o in obs.objects] + [q[0] for q in parts]
        origins = [o.position for o in obs.objects] + [q[1] for q in parts]
        u = np.concatenate([self.speed_bounds(obs), [q[2] for q in parts]])
        still = u <= 0
        # Walls, and objects that cannot move: no overlap of interiors while moving.
        tree = self._wall_parts(obs.static_map)[1]
        still_objects = [
            shapely.Polygon(o.shape + o.position)
            for o, s in zip(obs.objects, still[:n_obs], strict=True)
            if s
        ]
        grid = obs.static_map.grid
        if grid is not None:
            # Space never seen is solid to the shield: the robot never moves where it
            # has not looked (a wall's far side, a corner's shadow), so what was hidden
            # from the sensor is in the proof too. Only the cells its plans can reach.
            r = self._reach + self._radius + grid.cell
            unseen = grid.unobserved((p[0] - r, p[1] - r, p[0] + r, p[1] + r))
            still_objects.extend(shapely.get_parts(unseen))
        hard = _Solid(tree, still_objects)
        # A map grown onto the robot (lidar) cannot be trusted where it stands, but what
        # lies deeper can: the solid near the robot is taken back by the body's depth in
        # it, so that no motion goes deeper and one along or out of it passes (measured:
        # with these walls left to the planner, as before, an evasion drove on into a
        # pillar at 0.9 m/s).
        if bool(hard.overlaps(np.array([here], dtype=object))[0]):
            near = self._reach + self._radius
            seen_free = None
            if grid is not None:  # over the box the function clips to (cap: the radius)
                r = self._radius + near + self._radius + _DEPTH_STEP
                seen_free = grid.seen_free((p[0] - r, p[1] - r, p[0] + r, p[1] + r))
            walls, still_objects, _ = _grown_onto_taken_back(
                tree, still_objects, here, near, self._radius, seen_free
            )
            hard = _Solid(shapely.STRtree(walls), still_objects)
        gaps = np.full(len(u), np.inf)
        movers = np.flatnonzero(~still)
        # (the placed shapes: only the test of a robot with a heading measures to them)
        shapes = (
            _placed_polygons([local[i] for i in movers], [origins[i] for i in movers])
            if self.turns
            else np.empty(0, dtype=object)
        )
        regions = np.empty(len(movers), dtype=object)
        regions[:] = [None if i < n_obs else parts[i - n_obs][3] for i in movers]
        region_boxes = np.array(
            [(np.inf, np.inf, -np.inf, -np.inf) if r is None else r.bounds for r in regions],
            dtype=float,
        ).reshape(-1, 4)
        if self.turns and len(movers):  # from the turned body to each moving shape
            gaps[movers] = shapely.distance(here, shapes)
        positions = np.array([origins[i] for i in movers], float).reshape(-1, 2)
        # (each moving object's configuration-space obstacle: the holonomic test's)
        cspaces = np.array(
            [] if self.turns else [self._cspace(local[i]) for i in movers],
            dtype=object,
        )
        if len(movers) and not self.turns:
            gaps[movers] = shapely.distance(cspaces, shapely.points(p - positions))
        scene = _Scene(
            u,
            still,
            hard,
            hard.gap(here),
            gaps,
            movers,
            positions,
            cspaces,
            shapes,
            regions,
            region_boxes,
        )
        self._scene_of = (obs, scene)
        return scene

    def _cspace(self, shape: FloatArray) -> shapely.Geometry:
        """``shape ⊕ (−R)`` around the object's origin, exact (cached per shape, the 256
        used last: a track's outline changes from scan to scan, a wall end's that may hide
        a door stays the same for the whole episode)."""
        key = np.ascontiguousarray(shape, dtype=float).tobytes()
        hit = self._cspace_of.get(key)
        if hit is None:
            hit = configuration_space([np.asarray(shape, dtype=float)], self.robot.shape)
            shapely.prepare(hit)
            if len(self._cspace_of) >= 256:
                self._cspace_of.popitem(last=False)
            self._cspace_of[key] = hit
        else:
            self._cspace_of.move_to_end(key)
        return hit

    # ------------------------------------------------------------------ the filter

    def executed(self, command: ArrayLike, v0: FloatArray) -> FloatArray:
        """The velocity the robot will execute for ``command`` (m/s), within its limits."""
        r = self.robot
        return limit_velocity(np.asarray(command, dtype=float), v0, r.v_max, r.a_max, self.dt)

    def candidates(self, first: FloatArray, v0: FloatArray) -> FloatArray:
        """Executable velocities ``(K, 2)`` to fall back on, nearest to ``first`` first:
        slower along its direction and a polar grid of the reachable set. Braking is not
        among them: it is the last resort (a robot that stops in the way of people who
        keep coming is hit, even if not at fault)."""
        r = self.robot
        ang = 2 * np.pi * np.arange(self.directions) / self.directions
        unit = np.column_stack([np.cos(ang), np.sin(ang)])
        levels = np.array(self.speed_levels) * r.v_max
        grid = (unit[None] * levels[:, None, None]).reshape(-1, 2)
        slower = first[None] * np.array([0.75, 0.5, 0.25])[:, None]
        parts = [slower, grid]
        if np.isfinite(r.a_max):
            # The reachable velocities are a disc of radius a_max·dt around v0: a grid of
            # it, so that slow moves (away from someone near) are among the candidates.
            reach = np.array(self.speed_levels) * r.a_max * self.dt
            parts.append((v0 + unit[None] * reach[:, None, None]).reshape(-1, 2))
        desired = np.vstack(parts)
        cur = np.broadcast_to(v0, desired.shape).copy()
        v = limit_velocities(desired, cur, r.v_max, r.a_max, self.dt)
        v = unique_points(np.round(v, 12))[0]
        v = v[np.linalg.norm(v, axis=1) > 1e-9]
        order = np.lexsort((np.linalg.norm(v, axis=1), np.linalg.norm(v - first, axis=1)))
        return v[order]

    def twist_candidates(self, first: FloatArray, current: FloatArray) -> FloatArray:
        """Executable twists ``(K, 2)`` to fall back on, nearest to ``first`` first (the
        turn rate weighted by the robot's radius): a grid of the dynamic window, slower
        versions of ``first``, turning on the spot where it can. Stopping is left out."""
        from safezone.kinematics import limit_twists

        r, kin = self.robot, self.robot.kinematics
        v_lo = kin.lowest_speed(r.v_max)
        dv = r.a_max * self.dt if np.isfinite(r.a_max) else r.v_max - v_lo
        w_top = kin.omega_max if np.isfinite(kin.omega_max) else 4.0 * r.v_max / self._radius
        dw = kin.alpha_max * self.dt if np.isfinite(kin.alpha_max) else 2 * w_top
        n = max(4, self.directions // 2)
        vs = current[0] + dv * np.linspace(-1, 1, 5)
        vs = np.concatenate([vs, np.array(self.speed_levels) * r.v_max, [0.0]])
        ws = current[1] + dw * np.linspace(-1, 1, n + 1)
        ws = np.concatenate([ws, np.array([-1, -0.5, 0, 0.5, 1]) * w_top])
        grid = np.stack(np.meshgrid(vs, ws, indexing="ij"), axis=-1).reshape(-1, 2)
        slower = first[None] * np.array([0.75, 0.5, 0.25])[:, None]
        desired = np.vstack([slower, grid])
        tw = limit_twists(kin, desired, current, r.v_max, r.a_max, self.dt)
        tw = unique_points(np.round(tw, 12))[0]
        tw = tw[np.abs(tw).sum(axis=1) > 1e-9]
        scale = np.array([1.0, self._radius])
        gap = np.linalg.norm((tw - first) * scale, axis=1)
        order = np.lexsort((np.linalg.norm(tw * scale, axis=1), gap))
        return tw[order]

    def filter_twist(self, obs: Observation, twist: FloatArray, chunk: int = 16) -> ShieldVerdict:
        """:meth:`filter` for a robot with a heading: ``twist`` (executable, from
        :func:`~safezone.control.base.executable_twist`) or the nearest admissible twist,
        else the hardest brake; the verdict's ``velocity`` is the twist."""
        from safezone.kinematics import limit_twists

        r = self.robot
        kin = r.kinematics
        current = np.zeros(2) if obs.robot.twist is None else np.asarray(obs.robot.twist, float)
        first = np.asarray(twist, dtype=float).reshape(2)
        if self.passes(obs, first[None])[0]:
            return ShieldVerdict(first, False, True)
        found = _first_passing(
            self.twist_candidates(first, current),
            lambda part: self.admissible_twists(
                obs, braking_twists(kin, part, r.v_max, r.a_max, self.dt)
            ),
            chunk,
        )
        if found is not None:
            return ShieldVerdict(found, True, True)
        brake = limit_twists(kin, np.zeros((1, 2)), current[None], r.v_max, r.a_max, self.dt)[0]
        return ShieldVerdict(brake, True, False)

    def filter(self, obs: Observation, command: ArrayLike, chunk: int = 16) -> ShieldVerdict:
        """The command to execute in place of ``command`` (m/s) (see the module)."""
        r = self.robot
        v0 = np.asarray(obs.robot.velocity, dtype=float)
        first = self.executed(command, v0)
        if self.passes(obs, first[None])[0]:
            return ShieldVerdict(first, False, True)
        found = _first_passing(
            self.candidates(first, v0),
            lambda part: self.admissible(obs, braking_plans(part, r.a_max, self.dt, r.v_max)),
            chunk,
        )
        if found is not None:
            return ShieldVerdict(found, True, True)
        brake = limit_velocity(np.zeros(2), v0, np.inf, r.a_max, self.dt)
        return ShieldVerdict(brake, True, False)


def _first_passing(candidates: FloatArray, passes: Any, chunk: int) -> FloatArray | None:
    """The first of ``candidates`` (rows, in order) that ``passes(rows) -> bools`` lets
    through, asked ``chunk`` rows at a time; None if none does."""
    for lo in range(0, len(candidates), chunk):
        part = candidates[lo : lo + chunk]
        ok = passes(part)
        if ok.any():
            return part[int(np.argmax(ok))]  # type: ignore[no-any-return]
    return None


class ShieldedPlanner:
    """Any planner with a :class:`PassiveSafetyShield` between it and the robot.

    ``decision.info["shielded"]`` tells whether the shield overrode the planner's command
    at that step (the planner's own command is then in ``info["planner_velocity"]``);
    ``info["shield_brake"]`` whether nothing was admissible and the robot braked as hard
    as it can (mode ``brake``). Other attributes are the wrapped planner's.
    """

    def __init__(self, planner: Planner, shield: PassiveSafetyShield | None = None):
        self.planner = planner
        self.shield = shield if shield is not None else PassiveSafetyShield()
        self.name = planner.name

    def __getattr__(self, item: str) -> Any:
        # Only reached for attributes this wrapper lacks: the wrapped planner's (e.g. a
        # mission planner's ``exploring``).
        if item in ("planner", "shield"):
            raise AttributeError(item)
        return getattr(self.planner, item)

    def reset(
        self,
        goal: ArrayLike,
        static_map: StaticMap,
        robot: RobotSpec,
        dt: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        """See :class:`~safezone.control.base.Planner`."""
        self.planner.reset(goal, static_map, robot, dt, rng)
        self.shield.reset(robot, dt)
        self.shield.walls(static_map)  # (built in the setup rather than the first step)

    def plan(self, obs: Observation) -> Decision:
        """The wrapped planner's decision, its command passed through the shield (for a
        robot with a heading, the twist it would execute; the decision then carries the
        shield's twist and the world velocity it starts with)."""
        dec = self.planner.plan(obs)
        sh = self.shield
        if sh.turns:
            from safezone.control.base import executable_twist
            from safezone.kinematics import world_velocity

            cmd = executable_twist(dec, obs.robot, sh.robot, sh.dt)
            verdict = sh.filter_twist(obs, cmd)
            given = "planner_twist"
        else:
            cmd = np.asarray(dec.velocity, dtype=float).reshape(2)
            if not np.all(np.isfinite(cmd)):
                cmd = np.zeros(2)
            verdict = sh.filter(obs, cmd)
            given = "planner_velocity"
        dec.info["shielded"] = verdict.overridden
        if verdict.overridden:
            dec.info[given] = [float(x) for x in cmd]
            dec.info["planner_mode"] = str(dec.mode)
        if sh.turns:
            dec.twist = verdict.velocity
            dec.velocity = world_velocity(verdict.velocity, obs.robot.heading)[0]
        elif verdict.overridden:
            dec.velocity = verdict.velocity
        if not verdict.admissible:
            dec.info["shield_brake"] = True
            dec.mode = DecisionMode.BRAKE
        return dec

    def config(self) -> dict[str, Any]:
        """The wrapped planner's configuration with ``shield`` (its parameters)."""
        defaults = PassiveSafetyShield().config()
        mine = self.shield.config()
        return {**self.planner.config(), "shield": True if mine == defaults else mine}


def _placed_polygons(shapes: list[FloatArray], origins: list[FloatArray]) -> NDArray[np.object_]:
    """The polygons of body-frame ``shapes`` placed at ``origins`` (m), as an object array:
    one vectorised shapely call per vertex count (the same polygons as one
    ``shapely.Polygon`` each, at a fraction of the cost with dozens of people)."""
    out = np.empty(len(shapes), dtype=object)
    if not shapes:
        return out
    counts = np.array([len(a) for a in shapes])
    for n in np.unique(counts):
        idx = np.flatnonzero(counts == n)
        rings = np.stack([shapes[i] for i in idx]) + np.stack([origins[i] for i in idx])[:, None]
        out[idx] = shapely.polygons(rings)
    return out
