"""Where a disc robot may stand on a grid map: local regions and connectivity, exact."""

from __future__ import annotations

import numpy as np
import shapely

from safezone.scenario.builtin import MOVINGAI_CELL, MOVINGAI_ROBOT_RADIUS
from safezone.scenario.free_space import FreeSpace
from safezone.scenario.movingai import load_builtin, read_map


def _space(name: str = "arena") -> FreeSpace:
    grid, _ = load_builtin(name)
    return FreeSpace(grid, MOVINGAI_CELL, MOVINGAI_ROBOT_RADIUS)


def test_the_local_region_is_the_whole_one_clipped() -> None:
    space = _space()
    whole = space.whole()
    rng = np.random.default_rng(0)
    for p in rng.uniform(0, 24.5, (12, 2)):
        lo, hi = p - 1.0, p + 1.0
        local = space.local(lo, hi)
        clipped = shapely.intersection(whole, shapely.box(*lo, *hi))
        assert shapely.symmetric_difference(local, clipped).area < 1e-9


def _corridors(gap_cells: int, cell: float = MOVINGAI_CELL) -> FreeSpace:
    """Two open rooms joined by a door ``gap_cells`` wide in a wall one cell thick. With
    0.5 m cells one cell is closed to the 0.6 m disc, two and three are open and hold
    wholly free sub-cells; with 0.7 m cells one is open but too narrow for a wholly free
    sub-cell (then the whole region decides)."""
    rows = ["@" * 21]
    for r in range(1, 14):
        row = ["."] * 21
        row[0] = row[-1] = "@"
        row[10] = "." if 5 <= r < 5 + gap_cells else "@"
        rows.append("".join(row))
    rows.append("@" * 21)
    text = f"type octile\nheight {len(rows)}\nwidth 21\nmap\n" + "\n".join(rows) + "\n"
    return FreeSpace(read_map("rooms.map", text), cell, MOVINGAI_ROBOT_RADIUS)


def test_connectivity_agrees_with_the_whole_region() -> None:
    for gap, cell, joined in ((1, 0.5, False), (2, 0.5, True), (3, 0.5, True), (1, 0.7, True)):
        left, right = np.array([5.0, 7.0]) * cell, np.array([16.5, 7.0]) * cell
        space = _corridors(gap, cell)
        assert space.connected(left, right) is joined, gap
        assert space.connected(left, left + 1.0)  # within one room
        parts = [p for p in shapely.get_parts(space.whole()) if p.covers(shapely.Point(left))]
        assert bool(parts[0].covers(shapely.Point(right))) is joined


def test_connectivity_needs_no_whole_region_when_cells_prove_it() -> None:
    left, right = np.array([2.5, 3.5]), np.array([8.25, 3.5])
    for gap in (2, 3):
        space = _corridors(gap)
        assert space.connected(left, right)
        assert space._whole is None  # proved by wholly free sub-cells alone
    space = _corridors(1)
    assert not space.connected(left, right)
    assert space._whole is None  # disproved by the cells that may hold free points
    space = _corridors(1, 0.7)
    assert space.connected(left / 0.5 * 0.7, right / 0.5 * 0.7)
    assert space._whole is not None  # neither: decided on the whole region


def test_a_door_one_cell_wide_is_proved_open_without_the_whole_region() -> None:
    # 1 m cells (8room_000's): a free passage of 0.37 m through the door, where no quarter
    # cell fits; sixths do.
    space = _corridors(1, 1.0)
    assert space.split == 6
    assert space.connected(np.array([5.0, 7.0]), np.array([16.5, 7.0]))
    assert space._whole is None
    parts = [p for p in shapely.get_parts(space.whole()) if p.covers(shapely.Point(5.0, 7.0))]
    assert parts[0].covers(shapely.Point(16.5, 7.0))
