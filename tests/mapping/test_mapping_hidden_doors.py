"""Wall ends beside a gap, where a door hidden in its wall may come out."""

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.mapping.hidden_doors import HiddenDoors

CELL = 0.1


def _find(occ, span=2.0, observed=None, speed=0.8):
    seen = np.ones_like(occ) if observed is None else observed
    return HiddenDoors(span, speed).find(occ, seen, (0.0, 0.0), CELL)


def _doorway(gap_cells=10):
    """A 2-cell-thick wall at x = 1.0..1.2 across a 3 m by 4 m room (30 × 40 cells), with
    a doorway of ``gap_cells`` cells from y = 1.5."""
    occ = np.zeros((30, 40), dtype=bool)
    occ[:, 10:12] = True
    occ[15 : 15 + gap_cells, 10:12] = False
    return occ


def test_each_end_of_a_doorway_may_let_a_panel_out_across_it():
    (low, high) = sorted(_find(_doorway()), key=lambda m: m.source.bounds[1])
    # The sources are the two wall ends, the region the doorway grown by a cell.
    assert low.source.symmetric_difference(shapely.box(1.0, 1.4, 1.2, 1.5)).area < 1e-9
    assert high.source.symmetric_difference(shapely.box(1.0, 2.5, 1.2, 2.6)).area < 1e-9
    for m in (low, high):
        assert m.region.symmetric_difference(shapely.box(0.9, 1.4, 1.3, 2.6)).area < 1e-9
        assert m.speed_limit == 0.8


def test_a_gap_wider_than_the_doors_span_is_no_doorway():
    """With a cell of slack each side (the walls' rasterisation), no more."""
    assert len(_find(_doorway(10), span=1.0)) == 2
    assert len(_find(_doorway(10), span=0.8)) == 2
    assert _find(_doorway(10), span=0.79) == ()
    assert _find(_doorway(), span=0.0) == () and _find(_doorway(), speed=0.0) == ()


def test_the_side_of_a_wall_is_no_end():
    """A corridor 1 m wide between two long counters 0.6 m deep: their sides face each
    other across a gap a door could span, but a panel slides along its wall, not out of
    its side."""
    occ = np.zeros((50, 60), dtype=bool)
    occ[6:12, 5:55] = True
    occ[22:28, 5:55] = True
    found = _find(occ, span=1.5)
    corridor = shapely.box(0.6, 1.2, 5.4, 2.2)
    assert all(not m.region.intersects(corridor.buffer(-0.15)) for m in found)


@pytest.mark.parametrize("gap", [10, 12, 13])
def test_the_maps_bounds_close_a_gap_as_a_wall_does(gap):
    """A wall from the bottom of the map ending ``gap`` cells short of its top: a doorway
    up to the span and its cell of slack each side (12 cells for 1 m), to the cell."""
    occ = np.zeros((25 + gap, 20), dtype=bool)
    occ[:25, 10:12] = True
    found = _find(occ, span=1.0)
    assert len(found) == (gap <= 12)
    if found:
        (m,) = found
        top = (25 + gap) * CELL
        assert m.source.symmetric_difference(shapely.box(1.0, 2.4, 1.2, 2.5)).area < 1e-9
        assert m.region.symmetric_difference(shapely.box(0.9, 2.4, 1.3, top)).area < 1e-9


def test_a_gap_never_seen_is_no_doorway():
    """A gap none of whose cells has been seen is the inside of something seen only from
    outside (a counter whose far faces are still unseen), where the robot cannot be."""
    occ = _doorway()
    seen = np.ones_like(occ)
    seen[15:25, 10:12] = False
    assert _find(occ, observed=seen) == ()
    seen[20, 11] = True
    assert len(_find(occ, observed=seen)) == 2


def test_the_ends_are_found_again_only_when_the_occupied_cells_change():
    doors = HiddenDoors(2.0, 0.8)
    occ, seen = _doorway(), np.ones((30, 40), dtype=bool)
    first = doors.find(occ, seen, (0.0, 0.0), CELL)
    assert doors.find(occ.copy(), seen, (0.0, 0.0), CELL) == first  # the same objects
    occ[15:25, 10:12] = True  # the doorway shut
    assert doors.find(occ, seen, (0.0, 0.0), CELL) == ()


def _grids():
    """Random rooms of axis-aligned wall pieces."""
    piece = st.tuples(st.integers(0, 23), st.integers(0, 23), st.integers(1, 12), st.integers(1, 3))
    return st.lists(st.tuples(piece, st.booleans()), min_size=1, max_size=6)


def _grid(pieces):
    occ = np.zeros((24, 24), dtype=bool)
    for (r, c, length, thick), vertical in pieces:
        if vertical:
            occ[r : r + length, c : c + thick] = True
        else:
            occ[r : r + thick, c : c + length] = True
    return occ


def _mirror(geom, n, axis):
    """``geom`` reflected across the middle of an ``n``-cell grid along ``axis``."""
    size = n * CELL
    if axis == 1:
        return shapely.transform(geom, lambda xy: np.c_[size - xy[:, 0], xy[:, 1]])
    return shapely.transform(geom, lambda xy: np.c_[xy[:, 0], size - xy[:, 1]])


def _signature(structures):
    return sorted(
        (round(m.source.area, 6), round(m.region.area, 6), tuple(np.round(m.region.bounds, 6)))
        for m in structures
    )


@settings(max_examples=60, deadline=None)
@given(_grids(), st.sampled_from(["transpose", "flip-x", "flip-y"]))
def test_the_ends_do_not_depend_on_which_way_the_grid_runs(pieces, how):
    """Each of the four directions is found the same way: the grid transposed or mirrored
    gives the structures transposed or mirrored."""
    occ = _grid(pieces)
    found = _find(occ, span=1.0)
    if how == "transpose":
        other = _find(occ.T.copy(), span=1.0)
        moved = [
            (
                shapely.transform(m.source, lambda xy: xy[:, ::-1]),
                shapely.transform(m.region, lambda xy: xy[:, ::-1]),
            )
            for m in found
        ]
    else:
        axis = 1 if how == "flip-x" else 0
        other = _find(np.flip(occ, axis=axis).copy(), span=1.0)
        moved = [(_mirror(m.source, 24, axis), _mirror(m.region, 24, axis)) for m in found]
    assert len(other) == len(moved)
    want = sorted(
        (round(s.area, 6), round(r.area, 6), tuple(np.round(r.bounds, 6))) for s, r in moved
    )
    assert _signature(other) == want


@settings(max_examples=60, deadline=None)
@given(_grids())
def test_every_source_is_wall_and_every_region_reaches_into_unoccupied_space(pieces):
    occ = _grid(pieces)
    walls = shapely.union_all(
        [
            shapely.box(c * CELL, r * CELL, (c + 1) * CELL, (r + 1) * CELL)
            for r, c in np.argwhere(occ)
        ]
    )
    for m in _find(occ, span=1.0):
        assert m.source.difference(walls).area < 1e-9
        assert m.region.difference(walls).area > 0


@pytest.mark.parametrize("gap", [6, 8, 12])
def test_the_wall_behind_an_end_must_hold_half_the_gap(gap):
    """A stub of wall 0.4 m long beside a gap: a pocket that short holds no panel for a gap
    wider than 0.8 m."""
    occ = np.zeros((40, 20), dtype=bool)
    occ[0:10, 10:12] = True  # a long wall from the bottom
    occ[10 + gap : 14 + gap, 10:12] = True  # a 4-cell stub beyond the gap
    stub_ends = [m for m in _find(occ) if m.source.bounds[1] >= (10 + gap) * CELL - 1e-9]
    # The stub's lower end faces the gap; its upper end faces the map's top.
    facing_gap = [m for m in stub_ends if m.region.bounds[1] < (10 + gap) * CELL]
    assert bool(facing_gap) == (gap <= 8)
