"""Tracking: clusters of lidar returns followed over time, their velocities and classes."""

from safezone.tracking.estimator import EstimatorParams, LidarEstimator, ScanResult
from safezone.tracking.tracker import Track, Tracker, TrackerParams, cluster_points

__all__ = [
    "EstimatorParams",
    "LidarEstimator",
    "ScanResult",
    "Track",
    "Tracker",
    "TrackerParams",
    "cluster_points",
]
