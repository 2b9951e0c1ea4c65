"""Metrics of an episode: outcome, time, path length, the paper's cost J, clearance, timing."""

from safezone.metrics.cost import cost_j, point_to_polyline_distance
from safezone.metrics.summary import SUMMARY_FIELDS, summarize

__all__ = ["SUMMARY_FIELDS", "cost_j", "point_to_polyline_distance", "summarize"]
