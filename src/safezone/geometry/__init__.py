"""Exact polygon geometry: shapes, Minkowski sums, configuration space, shortest paths."""

from safezone.geometry.minkowski import configuration_space, convex_pieces, minkowski_sum
from safezone.geometry.shapes import (
    centroid,
    disc_vertices,
    polygon_from_vertices,
    rectangle_vertices,
    validate_vertices,
)
from safezone.geometry.visibility import VisibilityGraph

__all__ = [
    "VisibilityGraph",
    "centroid",
    "configuration_space",
    "convex_pieces",
    "disc_vertices",
    "minkowski_sum",
    "polygon_from_vertices",
    "rectangle_vertices",
    "validate_vertices",
]
