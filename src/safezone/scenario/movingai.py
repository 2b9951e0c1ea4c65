"""Moving AI grid benchmark maps (``.map``) and their scenario files (``.map.scen``).

World frame: x = column · cell, y = (height − 1 − row) · cell, so that y points up and the
map's top-left cell is at the top-left of the plot; a cell ``(x, y)`` of the file has its
centre at ``((x + 0.5)·cell, (height − y − 0.5)·cell)`` m.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.errors import ScenarioError
from safezone.io import MAX_MAP_BYTES, read_text_limited
from safezone.mapping.occupancy import cell_runs, cells_to_geometry

#: Characters of passable cells (the format's ``.``, ``G`` and swamp ``S``).
PASSABLE = frozenset(".GS")
#: Longest side of a map read, cells (Moving AI's benchmark maps have at most 1024; a
#: larger grid is refused before it is parsed).
MAX_MAP_SIDE = 2048


@dataclass(frozen=True)
class GridMap:
    """An occupancy grid read from a ``.map`` file.

    Attributes
    ----------
    name
        Map name (file stem).
    occupied
        ``(height, width)`` booleans, row 0 at the top as in the file.
    """

    name: str
    occupied: NDArray[np.bool_]

    @property
    def height(self) -> int:
        """Rows."""
        return int(self.occupied.shape[0])

    @property
    def width(self) -> int:
        """Columns."""
        return int(self.occupied.shape[1])

    def bounds(self, cell: float) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the map in metres."""
        return (0.0, 0.0, self.width * cell, self.height * cell)

    def rectangles(self, cell: float) -> NDArray[np.float64]:
        """Occupied cells merged along rows: ``(k, 4)`` boxes ``xmin, ymin, xmax, ymax`` (m)."""
        # Row 0 of the file is the top: flip so that row i lies at y = i·cell.
        return cell_runs(self.occupied[::-1], (0.0, 0.0), cell)

    def polygons(self, cell: float) -> shapely.Geometry:
        """The occupied cells as one (multi)polygon, merged, m."""
        return cells_to_geometry(self.occupied[::-1], (0.0, 0.0), cell)

    def cell_centre(self, x: int, y: int, cell: float) -> tuple[float, float]:
        """World position (m) of the centre of file cell ``(x, y)``."""
        return ((x + 0.5) * cell, (self.height - y - 0.5) * cell)


@dataclass(frozen=True)
class ScenLine:
    """One problem of a ``.map.scen`` file (cells, with the octile optimum in cells)."""

    bucket: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


def read_map(path: str | Path, text: str | None = None) -> GridMap:
    """Read a Moving AI ``.map`` file.

    Raises
    ------
    ScenarioError
        If the header or the grid is malformed (the message names the line).
    """
    src = str(path)
    if text is None:
        text = read_text_limited(path, MAX_MAP_BYTES, "map file")
    lines = text.splitlines()
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0]] = parts[1]
        i += 1
    try:
        h, w = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise ScenarioError("map header needs 'height H' and 'width W'", source=src) from None
    if not (0 < h <= MAX_MAP_SIDE and 0 < w <= MAX_MAP_SIDE):
        raise ScenarioError(
            f"map is {h} × {w} cells; each side must be 1 to {MAX_MAP_SIDE} (the limit)",
            source=src,
        )
    rows = [ln.rstrip("\r\n") for ln in lines[i + 1 : i + 1 + h]]
    if len(rows) != h or any(len(r) < w for r in rows):
        raise ScenarioError(f"map grid must have {h} rows of {w} characters", source=src)
    grid = np.array([list(r[:w]) for r in rows])
    occupied = ~np.isin(grid, list(PASSABLE))
    return GridMap(name=Path(src).name.removesuffix(".map"), occupied=occupied)


def read_scen(path: str | Path, text: str | None = None) -> list[ScenLine]:
    """Read a Moving AI ``.map.scen`` file (version 1)."""
    src = str(path)
    if text is None:
        text = read_text_limited(path, MAX_MAP_BYTES, "scen file")
    out: list[ScenLine] = []
    for k, ln in enumerate(text.splitlines()[1:], start=2):
        parts = ln.split("\t") if "\t" in ln else ln.split()
        if len(parts) < 9:
            if ln.strip():
                raise ScenarioError(f"line {k}: expected 9 tab-separated columns", source=src)
            continue
        b, _, _, _, sx, sy, gx, gy, opt = parts[:9]
        out.append(ScenLine(int(b), (int(sx), int(sy)), (int(gx), int(gy)), float(opt)))
    return out


#: The cell size (m) of a shipped map where it is not the default 0.5 m: 8room_000's rooms
#: are joined by doors one cell wide, which a disc of radius 0.3 m cannot pass at 0.5 m
#: cells (every problem but its one of length 0 is refused), so its cells are 1 m.
MAP_CELLS: dict[str, float] = {"8room_000": 1.0}
#: The cell size (m) of every other map.
DEFAULT_CELL = 0.5


def map_cell(name: str | None) -> float:
    """The cell size (m) a shipped map is read with (:data:`MAP_CELLS`, else 0.5 m)."""
    return MAP_CELLS.get(name or "", DEFAULT_CELL)


def builtin_map_names() -> list[str]:
    """Names of the Moving AI maps shipped as package data."""
    root = resources.files("safezone") / "data" / "maps"
    return sorted(p.name.removesuffix(".map") for p in root.iterdir() if p.name.endswith(".map"))


def load_builtin(name: str) -> tuple[GridMap, list[ScenLine]]:
    """Load a shipped map and its scenario lines by name (e.g. ``"arena"``)."""
    root = resources.files("safezone") / "data" / "maps"
    m = root / f"{name}.map"
    s = root / f"{name}.map.scen"
    if not m.is_file():
        from safezone.errors import UnknownNameError

        raise UnknownNameError("Moving AI map", name, builtin_map_names())
    grid = read_map(f"movingai/{name}", m.read_text())
    lines = read_scen(f"movingai/{name}.scen", s.read_text()) if s.is_file() else []
    return grid, lines
