"""The world: a static map and moving objects with exact polygon shapes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.geometry.minkowski import convex_pieces
from safezone.types import ObjectKind, StaticMap
from safezone.world.motion import MotionModel, MotionState

FloatArray = NDArray[np.float64]

#: Thickness of the walls placed just outside the map bounds, as a fraction of its size.
_BOUND_WALL = 0.05


@dataclass
class WorldObject:
    """An object: a shape in its body frame and a motion model.

    Attributes
    ----------
    id
        Index, stable over the episode.
    name
        Name from the scenario.
    shape
        ``(n, 2)`` body-frame polygon, m (counter-clockwise).
    model
        How it moves.
    pieces
        Convex pieces of ``shape`` (computed once, for swept collision tests).
    max_speed
        Its declared maximum speed, m/s (see :mod:`safezone.world.speed_limits`): what a
        planner may assume of it, and above which a contact is not the robot's fault.
    """

    id: int
    name: str
    shape: FloatArray
    model: MotionModel
    pieces: list[FloatArray] = field(default_factory=list)
    max_speed: float = 1.6

    def __post_init__(self) -> None:
        if not self.pieces:
            self.pieces = convex_pieces(self.shape)

    @property
    def kind(self) -> ObjectKind:
        """Static, deterministic or non-deterministic."""
        return self.model.kind


def bound_walls(bounds: tuple[float, float, float, float]) -> shapely.Geometry:
    """Four rectangles just outside ``bounds``: the map's edge as walls (m)."""
    xmin, ymin, xmax, ymax = bounds
    w = _BOUND_WALL * max(xmax - xmin, ymax - ymin, 1.0)
    boxes = shapely.box(
        [xmin - w, xmax, xmin - w, xmin - w],
        [ymin - w, ymin - w, ymax, ymin - w],
        [xmin, xmax + w, xmax + w, xmax + w],
        [ymax + w, ymax + w, ymax + w, ymin],
    )
    return shapely.union_all(boxes)


def map_walls(static_map: StaticMap) -> shapely.Geometry:
    """A static map's obstacles and its edge (:func:`bound_walls`) as one geometry (m)."""
    return shapely.union(static_map.obstacles, bound_walls(static_map.bounds))


@dataclass
class World:
    """Static obstacles, map bounds and moving objects.

    Attributes
    ----------
    bounds
        ``(xmin, ymin, xmax, ymax)`` of the map, m.
    static
        Union of the static obstacles in the world frame, m.
    objects
        The moving (or movable) objects.
    """

    bounds: tuple[float, float, float, float]
    static: shapely.Geometry
    objects: list[WorldObject]
    _walls: shapely.Geometry = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._walls = shapely.union(self.static, bound_walls(self.bounds))
        shapely.prepare(self._walls)

    @property
    def walls(self) -> shapely.Geometry:
        """Static obstacles plus the map's edge, prepared (m)."""
        return self._walls

    def static_map(self) -> StaticMap:
        """The true static map, as perfect perception hands it to a planner."""
        return StaticMap(obstacles=self.static, bounds=self.bounds, version=0)

    def initial_states(self, positions: FloatArray) -> list[MotionState]:
        """Initial motion states of the objects placed at ``positions`` (m)."""
        return [o.model.initial(p) for o, p in zip(self.objects, positions, strict=True)]

    def shape_at(self, obj: WorldObject, position: FloatArray) -> shapely.Polygon:
        """The object's true shape placed at ``position`` (m)."""
        return shapely.Polygon(obj.shape + position)

    def blocked_for(self, obj: WorldObject) -> object:
        """A test ``p -> bool``: whether ``obj`` placed at ``p`` would overlap a wall."""

        def blocked(p: FloatArray) -> bool:
            poly = shapely.Polygon(obj.shape + p)
            return bool(shapely.relate_pattern(self._walls, poly, "T********"))

        return blocked

    def step(
        self, states: list[MotionState], t: float, dt: float, rng: np.random.Generator
    ) -> list[MotionState]:
        """Advance every object from time ``t`` to ``t + dt`` (s).

        Objects are advanced in id order, each drawing from ``rng``, so an episode is
        reproducible bit for bit from its seed.
        """
        return [
            o.model.advance(s, t, dt, rng, self.blocked_for(o))  # type: ignore[arg-type]
            for o, s in zip(self.objects, states, strict=True)
        ]
