"""The depth below the free region's edge, taken on a clipped region where the region is
large, is the depth on the whole region."""

from __future__ import annotations

import numpy as np
import shapely

from safezone.control.safezone_planner import _depth
from safezone.geometry.visibility import _CLIP_MIN_VERTICES, VisibilityGraph


def test_depth_on_a_large_region_is_the_whole_regions() -> None:
    rng = np.random.default_rng(7)
    centres = rng.uniform(1, 79, (700, 2))
    centres = centres[np.abs(centres - 40.0).max(axis=1) > 11.0]
    blocks = shapely.union_all(shapely.buffer(shapely.points(centres), 0.4, quad_segs=1))
    big = shapely.box(30.0, 30.0, 50.0, 50.0)  # a point at its centre is 10 m deep
    graph = VisibilityGraph.region(shapely.union(blocks, big), (0.0, 0.0, 80.0, 80.0))
    assert graph._n_vertices >= _CLIP_MIN_VERTICES  # the clipped path is taken
    for _ in range(20):
        # A robot's step ends: a few points together, some inside the blocks, some near
        # the 8 m tiles' edges.
        at = rng.uniform(1, 79, 2)
        pts = np.vstack(
            [centres[rng.integers(len(centres), size=3)], at + rng.normal(0, 0.3, (3, 2))]
        )
        pts[0] = np.round(pts[0] / 8.0) * 8.0 + 0.01  # next to a tile's edge
        want = shapely.distance(graph.free, shapely.points(pts))
        got = _depth(graph, pts)
        assert np.allclose(got, want, rtol=0, atol=1e-9)
        assert (want > 0).any()
    # Deeper than the clipped box reaches: the whole region answers.
    deep = np.array([[40.0, 40.0], [40.2, 40.0]])
    assert np.allclose(_depth(graph, deep), [10.0, 9.8], atol=1e-9)
