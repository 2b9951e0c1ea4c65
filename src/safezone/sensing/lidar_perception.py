"""Lidar perception: a simulated scan of the true scene, then mapping and tracking.

The simulator's truth enters only through the ray casting (the sensor model); everything the
planner receives comes from :class:`~safezone.tracking.estimator.LidarEstimator`, which
sees nothing but the scans and the robot's pose. What each return really hit is kept beside
it, only to score the tracker against the ground truth (:func:`classification_accuracy`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.sensing.lidar import Lidar, geometry_edges
from safezone.tracking.estimator import EstimatorParams, LidarEstimator, ScanResult
from safezone.types import ObjectKind, Observation, RobotState, StaticMap, TrackedObject
from safezone.world.motion import Door, MotionState
from safezone.world.speed_limits import DEFAULT_MAX_SPEEDS, ISO_13855_APPROACH_SPEED
from safezone.world.world import World

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Beams of the default lidar (0.5° apart): at 6 m a 0.4 m object still gets 8 returns.
DEFAULT_BEAMS = 720

#: Owner of the returns from walls and the map's edge.
WALL = -1

#: Default grid cell (m) for areas up to this size (m); larger areas get a coarser grid.
_FINE_CELL, _COARSE_CELL, _FINE_UP_TO = 0.1, 0.25, 40.0


def default_cell(bounds: tuple[float, float, float, float]) -> float:
    """Grid cell for an area (m): 0.1 m up to 40 m across, else 0.25 m."""
    extent = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    return _FINE_CELL if extent <= _FINE_UP_TO else _COARSE_CELL


@dataclass
class StepPerception:
    """One step of lidar perception, for plots and evaluation.

    Attributes
    ----------
    ranges
        ``(B,)`` measured ranges, m.
    result
        What the estimator made of the scan.
    owner
        ``(P,)`` what each return truly hit (object id, or :data:`WALL`): ground truth,
        never given to the planner.
    tracks
        ``(id, kind, true owner)`` of every track seen this step.
    static_map
        The static map the planner had.
    objects
        The tracked objects the planner had.
    """

    ranges: FloatArray
    result: ScanResult
    owner: IntArray
    tracks: list[tuple[int, str, int]] = field(default_factory=list)
    static_map: StaticMap | None = None
    objects: tuple[TrackedObject, ...] = ()


class LidarPerception:
    """The robot's lidar and estimator, run against a simulated world.

    Parameters
    ----------
    world
        The simulated world (its true shapes are what the beams hit).
    lidar
        The sensor (default: 720 beams all round, 10 m, no noise).
    params
        Estimator parameters (grid cell from :func:`default_cell` when ``None``).
    rng
        Stream of the range noise.
    keep
        Keep every step's :class:`StepPerception` in :attr:`steps`.
    max_speeds
        The scenario's declared maximum speeds per class (m/s; see
        :mod:`safezone.world.speed_limits`). Tracks are labelled with the bound of the
        fastest moving class (a track's estimated class may be wrong), and those classed
        static and never seen moving with none (the shield then takes them as static).
        Structure seen to move (:class:`~safezone.types.MovableStructure`) gets the
        largest declared speed of the world's deterministic movers (the site's machines:
        doors, carts, robots), or the moving bound when there are none. A world with doors
        declares the widest gap they close (the longest travel of its doors): any wall end
        beside a gap up to that wide may let a panel out that no scan has seen
        (:mod:`safezone.mapping.hidden_doors`), at that speed.
    """

    name = "lidar"

    def __init__(
        self,
        world: World,
        lidar: Lidar | None = None,
        params: EstimatorParams | None = None,
        rng: np.random.Generator | None = None,
        keep: bool = False,
        max_speeds: Mapping[str, float | None] | None = None,
    ):
        self.world = world
        moving = [
            v
            for k, v in {**DEFAULT_MAX_SPEEDS, **(max_speeds or {})}.items()
            if k in (str(ObjectKind.DETERMINISTIC), str(ObjectKind.NONDETERMINISTIC))
            and v is not None
        ]
        self.moving_bound = max(moving) if moving else ISO_13855_APPROACH_SPEED
        # What may come out of structure seen to move (a door into its wall): a machine of
        # the site, so the fastest declared deterministic mover (the scenario's declaration
        # of its machines' speeds, as the fault accounting takes it), else any mover.
        machines = [o.max_speed for o in world.objects if o.kind == ObjectKind.DETERMINISTIC]
        self.structure_bound = max(machines) if machines else self.moving_bound
        self.lidar = lidar or Lidar(beams=DEFAULT_BEAMS)
        if params is None:
            params = EstimatorParams(cell=default_cell(world.bounds))
        # The widest gap a door of the site closes (the scenario's declaration of its doors,
        # read like their speeds): any wall end beside a gap up to this wide may hide one.
        travels = [o.model.travel for o in world.objects if isinstance(o.model, Door)]
        self.door_span = max(travels) if travels else 0.0
        self.estimator = LidarEstimator(
            world.bounds, params, self.structure_bound, door_span=self.door_span
        )
        self.rng = rng
        self.keep = keep
        self.steps: list[StepPerception] = []
        self._wall_edges = geometry_edges(world.walls)
        self._object_edges = [geometry_edges(shapely.Polygon(o.shape)) for o in world.objects]

    def with_speed_limits(self, objects: list[TrackedObject]) -> list[TrackedObject]:
        """The tracks labelled with their declared speed (see the class): the fastest
        moving class's bound, none for a track classed static and never seen moving."""
        return [
            o if taken_for_wall(o) else replace(o, speed_limit=self.moving_bound) for o in objects
        ]

    @property
    def static_map(self) -> StaticMap:
        """The static map as published so far."""
        return self.estimator.static_map

    def _scene(self, states: list[MotionState]) -> tuple[FloatArray, IntArray]:
        edges = [self._wall_edges]
        owners = [np.full(len(self._wall_edges), WALL, dtype=np.int64)]
        for o, s, e in zip(self.world.objects, states, self._object_edges, strict=True):
            if not s.present:
                continue
            edges.append(e + np.tile(s.position, 2))
            owners.append(np.full(len(e), o.id, dtype=np.int64))
        return np.vstack(edges), np.concatenate(owners)

    def observe(
        self, t: float, robot: RobotState, states: list[MotionState], dt: float
    ) -> Observation:
        """Scan, update the map and the tracks, and return the planner's observation."""
        edges, owners = self._scene(states)
        ranges, which = self.lidar.scan_indexed(robot.position, edges, 0.0, self.rng)
        angles = self.lidar.angles(0.0)
        res = self.estimator.update(t, robot.position, angles, ranges, self.lidar.max_range)
        objects = self.with_speed_limits(self.estimator.objects(t))
        if self.keep:
            owner = np.where(which[res.beam] >= 0, owners[np.maximum(which[res.beam], 0)], WALL)
            seen = []
            for o in objects:
                mine = owner[res.track == o.id]
                if len(mine):
                    vals, counts = np.unique(mine, return_counts=True)
                    seen.append((o.id, str(o.kind), int(vals[np.argmax(counts)])))
            self.steps.append(
                StepPerception(ranges, res, owner, seen, self.estimator.static_map, tuple(objects))
            )
        return Observation(
            time=t, robot=robot, objects=tuple(objects), static_map=self.estimator.static_map
        )


def taken_for_wall(track: TrackedObject) -> bool:
    """Whether a track is taken for a piece of wall: classed static and never seen to move
    (the shield then takes it as a wall, with no speed bound)."""
    return track.kind == ObjectKind.STATIC and track.max_speed <= 0


def expected_kinds(world: World, owner: int) -> frozenset[ObjectKind]:
    """Classes that count as right for a track of ``owner`` (MODEL.md §9): walls and doors
    static or deterministic, other deterministic movers deterministic, random movers and
    people non-deterministic."""
    if owner == WALL:
        return frozenset({ObjectKind.STATIC, ObjectKind.DETERMINISTIC})
    obj = world.objects[owner]
    if isinstance(obj.model, Door) or obj.kind == ObjectKind.STATIC:
        return frozenset({ObjectKind.STATIC, ObjectKind.DETERMINISTIC})
    return frozenset({obj.kind})


def classification_accuracy(
    world: World, steps: list[StepPerception], min_observations: int = 12
) -> tuple[float, int]:
    """Fraction of (step, track) pairs classified right, over tracks observed at least
    ``min_observations`` times, and the number of such pairs."""
    seen: dict[int, int] = {}
    good = total = 0
    for st in steps:
        for tid, kind, owner in st.tracks:
            seen[tid] = seen.get(tid, 0) + 1
            if seen[tid] < min_observations:
                continue
            total += 1
            good += ObjectKind(kind) in expected_kinds(world, owner)
    return (good / total if total else 1.0), total
