"""The information gain of a viewpoint: the unknown area its sensor would see."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.mapping.gain import visible_unknown_area
from safezone.mapping.occupancy import GridSnapshot

CELL = 0.25


def _grid(known_radius: float, wall: tuple[float, float] | None = None) -> GridSnapshot:
    """A 40 m square grid centred on (20, 20): observed (free) within ``known_radius`` of
    the centre, unknown beyond; ``wall``: a ring of known occupied cells between these radii."""
    n = int(40 / CELL)
    c = (np.arange(n) + 0.5) * CELL - 20.0
    r = np.hypot(*np.meshgrid(c, c))
    observed = r <= known_radius
    occupied = np.zeros_like(observed)
    if wall is not None:
        ring = (r >= wall[0]) & (r <= wall[1])
        occupied |= ring
        observed |= ring
    return GridSnapshot((0.0, 0.0), CELL, occupied, observed)


@settings(max_examples=20, deadline=None)
@given(st.floats(0.0, 8.0), st.floats(2.0, 12.0))
def test_open_unknown_area_is_the_ring_beyond_what_is_known(known: float, reach: float) -> None:
    # Nothing blocks: the unknown area within range is the annulus between the known disc
    # and the sensor's range (up to the discretisation of rays and samples).
    got = visible_unknown_area(_grid(known), [[20.0, 20.0]], reach)[0]
    want = np.pi * max(reach**2 - known**2, 0.0)
    assert got == pytest.approx(want, abs=0.05 * np.pi * reach**2 + 2 * np.pi * reach * CELL)


def test_a_known_wall_hides_the_unknown_behind_it() -> None:
    walled = _grid(3.0, wall=(3.0, 3.6))
    assert visible_unknown_area(walled, [[20.0, 20.0]], 10.0)[0] == 0.0
    # Outside the wall, the same unknown as without it, but the side the wall hides.
    outside = visible_unknown_area(walled, [[20.0, 27.0]], 10.0)[0]
    open_ = visible_unknown_area(_grid(3.0), [[20.0, 27.0]], 10.0)[0]
    assert 0 < outside < open_


def test_every_cell_seen_leaves_nothing_to_gain_and_points_off_the_grid_see_nothing() -> None:
    seen = _grid(100.0)
    assert visible_unknown_area(seen, [[20.0, 20.0], [5.0, 30.0]], 10.0).tolist() == [0.0, 0.0]
    assert visible_unknown_area(_grid(0.0), [[-50.0, -50.0]], 10.0)[0] == 0.0
    assert visible_unknown_area(seen, np.zeros((0, 2)), 10.0).shape == (0,)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.inf, np.nan])
def test_refuses_a_range_that_is_not_positive(bad: float) -> None:
    with pytest.raises(ValueError, match="max_range"):
        visible_unknown_area(_grid(1.0), [[20.0, 20.0]], bad)
