"""Mapping: the static map the robot builds from its scans."""

from safezone.mapping.occupancy import GridSnapshot, OccupancyGrid, cells_to_geometry

__all__ = ["GridSnapshot", "OccupancyGrid", "cells_to_geometry"]
