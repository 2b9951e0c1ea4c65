"""Missions: what the robot is asked to do in an unknown place (MODEL.md §9).

``navigate`` is any planner under lidar perception: it plans optimistically on what it has
seen (unknown space is free) and replans as walls appear. ``explore`` is
:class:`~safezone.missions.explore.ExplorePlanner` around a planner; beside an explorer's
distance, :func:`~safezone.missions.known_map_route.known_map_route` is the route that sees
the same place when the map is known.
"""

from safezone.missions.explore import ExplorePlanner
from safezone.missions.known_map_route import KnownMapRoute, known_map_route

__all__ = ["ExplorePlanner", "KnownMapRoute", "known_map_route"]
