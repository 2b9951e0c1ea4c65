"""Shortest paths ``|SP(x, B)|`` on the known static map, in configuration space (MODEL.md §7)."""

from safezone.planning.geodesic import GeodesicMap, geodesic_map

__all__ = ["GeodesicMap", "geodesic_map"]
