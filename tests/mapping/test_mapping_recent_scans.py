"""Free evidence at the scale of a point: what recent scans saw through."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from safezone.mapping.recent_scans import RecentScans
from safezone.sensing.lidar import Lidar, geometry_edges

LIDAR = Lidar(beams=720, max_range=10.0)
ROOM = shapely.box(0.0, 0.0, 16.0, 10.0).exterior.buffer(0.1)


def _memory(poses: np.ndarray, things: list[shapely.Polygon]) -> RecentScans:
    memory = RecentScans(scans=len(poses))
    edges = geometry_edges([ROOM, *things])
    for o in poses:
        memory.add(o, LIDAR.angles(), LIDAR.scan(o, edges), LIDAR.max_range)
    return memory


def test_a_pillar_is_never_seen_through_though_beams_graze_it() -> None:
    """A robot drives past a pillar: beams graze it from every pose, yet no point of its
    surface lies between two beams that went beyond it."""
    pillar = shapely.Point(11.5, 6.5).buffer(0.4, quad_segs=32)
    poses = np.column_stack([np.arange(6.0, 15.0, 0.25), np.full(36, 5.0)])
    ring = shapely.get_coordinates(pillar.exterior)
    assert not _memory(poses, [pillar]).seen_through(ring).any()


def test_where_a_walker_stands_now_was_seen_through_before() -> None:
    """Points of a person's outline where the person was not yet are seen through: the
    beams then ended on the wall behind. What lay hidden behind a wall, and the wall's face
    the beams ended on, are not."""
    poses = np.column_stack([np.arange(2.0, 4.0, 0.25), np.full(8, 5.0)])
    outline = shapely.get_coordinates(shapely.Point(6.0, 6.0).buffer(0.25).exterior)
    assert _memory(poses, []).seen_through(outline).all()
    wall = shapely.box(5.0, 2.0, 5.2, 8.0)
    memory = _memory(poses, [wall])
    assert not memory.seen_through(outline).any()
    face = np.column_stack([np.full(9, 5.0), np.linspace(4.0, 6.0, 9)])
    assert not memory.seen_through(face).any()


def test_no_return_counts_as_beyond_and_a_part_sweep_does_not_wrap() -> None:
    memory = RecentScans(scans=2)
    angles = np.linspace(-0.5, 0.5, 101)  # a 57° sweep facing +x, nothing in range
    memory.add(np.zeros(2), angles, np.full(101, 10.0), max_range=10.0)
    assert memory.seen_through(np.array([[9.9, 0.0]])).all()
    assert not memory.seen_through(np.array([[-3.0, 0.0]])).any()  # behind: never swept
    # Out of the sensor's range (within the margin of it, or beyond): beams without a
    # return say nothing of it.
    assert not memory.seen_through(np.array([[9.99, 0.0], [10.5, 0.0]])).any()


def test_bad_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="scans"):
        RecentScans(scans=0)
    with pytest.raises(ValueError, match="margin"):
        RecentScans(margin=-1.0)
