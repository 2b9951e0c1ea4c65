"""Missions: what the robot is asked to do in an unknown place (MODEL.md §9).

``navigate`` is any planner under lidar perception: it plans optimistically on what it has
seen (unknown space is free) and replans as walls appear. ``explore`` is
:class:`~safezone.missions.explore.ExplorePlanner` around a planner.
"""

from safezone.missions.explore import ExplorePlanner

__all__ = ["ExplorePlanner"]
