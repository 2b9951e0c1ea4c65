"""Exact Euclidean shortest paths of a translating robot among the static obstacles.

The configuration-space obstacles are the walls (and the map's edge) ⊕ (−R); the visibility
graph of their complement gives exact geodesics (see :mod:`safezone.geometry.visibility`).
Graphs are cached per (static map, robot shape, margin), so every episode and every planner
on the same map shares one.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.geometry.minkowski import configuration_space, convex_pieces
from safezone.geometry.shapes import disc_vertices
from safezone.geometry.visibility import GoalDistances, VisibilityGraph
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.types import StaticMap
from safezone.world.world import map_walls

FloatArray = NDArray[np.float64]

_CACHE: OrderedDict[str, GeodesicMap | GridGeodesicMap] = OrderedDict()
_CACHE_SIZE = 8


@dataclass
class GeodesicMap:
    """Configuration space and visibility graph of one static map for one robot shape.

    Attributes
    ----------
    cspace
        The configuration-space obstacles (walls and edge ⊕ (−R), grown by ``margin``), m.
    graph
        The visibility graph of the free region.
    """

    cspace: shapely.Geometry
    graph: VisibilityGraph
    _goals: OrderedDict[tuple[float, float], GoalDistances]

    def to_goal(self, goal: ArrayLike) -> GoalDistances:
        """Distances to ``goal`` (cached per goal), m."""
        g = np.asarray(goal, dtype=float).reshape(2)
        key = (float(g[0]), float(g[1]))
        hit = self._goals.get(key)
        if hit is None:
            hit = self.graph.to_goal(g)
            self._goals[key] = hit
            while len(self._goals) > 16:
                self._goals.popitem(last=False)
        return hit

    def length(self, start: ArrayLike, goal: ArrayLike) -> float:
        """Shortest-path length from ``start`` to ``goal``, m (inf when there is none)."""
        return float(self.to_goal(goal).distance(start)[0])

    def path(
        self, start: ArrayLike, goal: ArrayLike, start_only: bool | int = False
    ) -> FloatArray | None:
        """Shortest path polyline ``(k, 2)`` from ``start`` to ``goal``, or None.
        ``start_only`` is accepted for the grid maps' sake (:meth:`GridGeodesicMap.path
        <safezone.planning.grid_geodesic.GridGeodesicMap.path>`): the whole path here,
        which the graph gives at once."""
        return self.to_goal(goal).path(start)


def _key(static_map: StaticMap, robot_shape: FloatArray, margin: float) -> str:
    h = hashlib.sha1()
    if static_map.grid is not None:
        h.update(b"grid")
        h.update(static_map.grid.digest())
    else:
        h.update(shapely.to_wkb(static_map.obstacles))
    h.update(np.asarray(static_map.bounds, dtype=float).tobytes())
    h.update(np.ascontiguousarray(robot_shape, dtype=float).tobytes())
    h.update(np.float64(margin).tobytes())
    return h.hexdigest()


def geodesic_map(
    static_map: StaticMap, robot_shape: FloatArray, margin: float = 0.0
) -> GeodesicMap | GridGeodesicMap:
    """The (cached) geodesic map of a static map for a robot shape.

    A map built from sensing (``static_map.grid`` set) gets a grid distance field
    (:class:`~safezone.planning.grid_geodesic.GridGeodesicMap`, the robot as its circumscribed
    disc); a given polygonal map gets the exact visibility graph.

    Parameters
    ----------
    static_map
        Known static obstacles and bounds.
    robot_shape
        ``(n, 2)`` body-frame robot polygon, m.
    margin
        Extra clearance kept from every wall, m (0: the exact configuration space). The
        robot shape is grown by a disc of this radius before the Minkowski sum.
    """
    key = _key(static_map, robot_shape, margin)
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return hit
    shape = np.asarray(robot_shape, dtype=float)
    if static_map.grid is not None:
        radius = float(np.sqrt((shape**2).sum(axis=1)).max()) + margin
        previous = next(
            (
                m
                for m in reversed(_CACHE.values())
                if isinstance(m, GridGeodesicMap)
                and m._same_grid(static_map.grid, static_map.bounds, radius)
            ),
            None,
        )
        grid_map = GridGeodesicMap.build(static_map.grid, static_map.bounds, radius, previous)
        _remember(key, grid_map)
        return grid_map
    gm = build_exact(static_map, shape, margin)
    _remember(key, gm)
    return gm


def build_exact(static_map: StaticMap, robot_shape: FloatArray, margin: float = 0.0) -> GeodesicMap:
    """The exact geodesic map of a polygonal static map, built afresh and not cached (see
    :func:`geodesic_map` for the parameters)."""
    shape = np.asarray(robot_shape, dtype=float)
    pieces = convex_pieces(map_walls(static_map))
    if margin > 0:
        robot_pieces = convex_pieces(shape)
        grown = [
            np.asarray(
                shapely.get_coordinates(
                    shapely.convex_hull(
                        shapely.multipoints(
                            (p[:, None, :] + disc_vertices(margin, 8)[None]).reshape(-1, 2)
                        )
                    )
                )[:-1]
            )
            for p in robot_pieces
        ]
        cspace = shapely.union_all([configuration_space(pieces, g) for g in grown])
    else:
        cspace = configuration_space(pieces, shape)
    graph = VisibilityGraph.from_obstacles(cspace, static_map.bounds)
    return GeodesicMap(cspace=cspace, graph=graph, _goals=OrderedDict())


def _remember(key: str, value: GeodesicMap | GridGeodesicMap) -> None:
    _CACHE[key] = value
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
