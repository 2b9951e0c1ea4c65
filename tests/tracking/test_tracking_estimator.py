"""The estimator's scan segmentation: a surface seen at a grazing angle stays one thing."""

from __future__ import annotations

import numpy as np
import shapely

from safezone.sensing.lidar import Lidar, geometry_edges
from safezone.tracking.estimator import EstimatorParams, LidarEstimator, surface_links

LIDAR = Lidar(beams=720, max_range=10.0)


def _scan(sensor: np.ndarray, polygons: list[shapely.Polygon]):  # type: ignore[no-untyped-def]
    ranges = LIDAR.scan(sensor, geometry_edges(polygons))
    angles = LIDAR.angles()
    hit = np.flatnonzero(ranges < LIDAR.max_range)
    pts = sensor + ranges[hit, None] * np.column_stack([np.cos(angles[hit]), np.sin(angles[hit])])
    return angles, ranges, hit, pts


def test_a_box_seen_nearly_edge_on_is_one_track() -> None:
    """A 0.6 m × 0.4 m box 3 m away whose top face is seen at about 7° (as the patrolling
    robot of ``default`` often is): the returns on the top are 20–25 cm apart, farther than
    the clustering distance, yet the box is one track."""
    box = shapely.box(3.0, 0.0, 3.6, 0.4)
    sensor = np.array([0.0, 0.8])
    angles, ranges, _hit, pts = _scan(sensor, [box])
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert gaps.max() > 0.12  # farther apart than the clustering distance
    est = LidarEstimator((-1.0, -3.0, 8.0, 4.0), EstimatorParams(cell=0.1))
    res = est.update(0.0, sensor, angles, ranges, LIDAR.max_range)
    assert len(np.unique(res.track)) == 1 and res.track[0] >= 0


def test_two_things_side_by_side_stay_apart() -> None:
    """Two discs 3 m away with a 20 cm gap that beams pass through: two surfaces."""
    a, b = shapely.Point(3.0, 0.0).buffer(0.25), shapely.Point(3.0, 0.7).buffer(0.25)
    back = shapely.box(6.0, -3.0, 6.2, 3.0)
    sensor = np.zeros(2)
    angles, ranges, hit, pts = _scan(sensor, [a, b, back])
    spacing = float(angles[1] - angles[0])
    incidence = EstimatorParams().breakpoint_incidence
    first, same = surface_links(hit, pts, ranges[hit], spacing, incidence)
    on_a = shapely.intersects_xy(a.buffer(1e-6), pts[:, 0], pts[:, 1])
    on_b = shapely.intersects_xy(b.buffer(1e-6), pts[:, 0], pts[:, 1])
    crossing = (on_a[first] & on_b[first + 1]) | (on_b[first] & on_a[first + 1])
    assert not (same & crossing).any()
    assert same[on_a[first] & on_a[first + 1]].all()  # each disc's returns are one surface
