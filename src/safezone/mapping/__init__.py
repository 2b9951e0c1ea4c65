"""Mapping: the static map the robot builds from its scans."""

from safezone.mapping.occupancy import GridSnapshot, OccupancyGrid, cells_to_geometry
from safezone.mapping.recent_scans import RecentScans

__all__ = ["GridSnapshot", "OccupancyGrid", "RecentScans", "cells_to_geometry"]
