"""Built-in scenarios with stable names: YAML files shipped as package data and
``movingai/<map>`` problems generated from the shipped Moving AI maps."""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Any

import numpy as np
import shapely
import yaml
from shapely.ops import nearest_points

from safezone.errors import ScenarioError, UnknownNameError
from safezone.scenario.free_space import FreeSpace
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.movingai import (
    DEFAULT_CELL,
    GridMap,
    ScenLine,
    builtin_map_names,
    load_builtin,
    map_cell,
)
from safezone.scenario.scenario import Scenario, build_scenario

#: Defaults of ``movingai/<map>`` scenarios (issue: cell 0.5 m, disc robot of radius 0.3 m).
MOVINGAI_CELL = DEFAULT_CELL  # (8room_000's is 1 m: movingai.MAP_CELLS)
MOVINGAI_ROBOT_RADIUS = 0.3
#: Start and goal are moved at most this far (m) to clear the walls for the robot's shape.
MOVINGAI_MAX_SNAP = 0.5 * MOVINGAI_CELL
_SNAP_MARGIN = 0.05


def _yaml_root():  # type: ignore[no-untyped-def]
    return resources.files("safezone") / "data" / "scenarios"


def yaml_builtin_names() -> list[str]:
    """Names of the YAML scenarios shipped as package data."""
    return sorted(
        p.name.removesuffix(".yaml") for p in _yaml_root().iterdir() if p.name.endswith(".yaml")
    )


def builtin_names() -> list[str]:
    """Every built-in scenario name."""
    return yaml_builtin_names() + [f"movingai/{m}" for m in builtin_map_names()]


def builtin_descriptions() -> dict[str, str]:
    """Built-in name → one-line description."""
    out = {}
    for n in yaml_builtin_names():
        data = yaml.safe_load((_yaml_root() / f"{n}.yaml").read_text())
        out[n] = (
            str(data.get("description", "")).strip().splitlines()[0]
            if data.get("description")
            else ""
        )
    for m in builtin_map_names():
        out[f"movingai/{m}"] = f"Moving AI map {m} (cell {map_cell(m)} m), problems from its .scen"
    return out


@cache
def _movingai_free(name: str) -> tuple[GridMap, list[ScenLine], FreeSpace]:
    grid, lines = load_builtin(name)
    return grid, lines, FreeSpace(grid, map_cell(name), MOVINGAI_ROBOT_RADIUS)


def _snap(free: FreeSpace, p: np.ndarray, max_snap: float = MOVINGAI_MAX_SNAP) -> np.ndarray | None:
    """The nearest point at least a small margin inside the free region, within reach."""
    pt = shapely.Point(p)
    local = free.local(p - 1.0, p + 1.0)
    inner = local.buffer(-_SNAP_MARGIN)
    if inner.is_empty:
        return None
    if inner.contains(pt):
        return p
    q = nearest_points(inner, pt)[0]
    q = np.array([q.x, q.y])
    return q if np.linalg.norm(q - p) <= max_snap else None


def _movingai_problem(name: str, index: int | None) -> tuple[int, np.ndarray, np.ndarray]:
    grid, lines, free = _movingai_free(name)
    return map_problem(
        grid, lines, free, index, map_cell(name), MOVINGAI_ROBOT_RADIUS, f"movingai/{name}"
    )


def map_problem(
    grid: GridMap,
    lines: list[ScenLine],
    free: FreeSpace,
    index: int | None,
    cell: float,
    radius: float,
    source: str,
) -> tuple[int, np.ndarray, np.ndarray]:
    """Problem ``index`` of a map's ``.scen`` lines as ``(index, start, goal)`` (m), start
    and goal moved (at most half a cell) to clear the walls; None: the first solvable one
    from three quarters into the file (a long one).

    Raises
    ------
    ScenarioError
        If there are no lines, the index is out of range, or the robot cannot solve it.
    """
    if not lines:
        raise ScenarioError("this map has no scenario file", source=source)
    max_snap = 0.5 * cell

    def attempt(i: int) -> tuple[np.ndarray, np.ndarray] | None:
        ln = lines[i]
        s = _snap(free, np.array(grid.cell_centre(*ln.start, cell)), max_snap)
        g = _snap(free, np.array(grid.cell_centre(*ln.goal, cell)), max_snap)
        if s is None or g is None:
            return None
        return (s, g) if free.connected(s, g) else None

    if index is not None:
        if not 0 <= index < len(lines):
            raise ScenarioError(
                f"scenario line {index} out of range 0..{len(lines) - 1}", source=source
            )
        got = attempt(index)
        if got is None:
            raise ScenarioError(
                f"problem {index} cannot be solved by a disc robot of radius "
                f"{radius} m (start or goal too close to a wall, or no passage "
                "wide enough); try another --scen-line",
                source=source,
            )
        return index, *got
    order = list(range(3 * len(lines) // 4, -1, -1)) + list(
        range(3 * len(lines) // 4 + 1, len(lines))
    )
    for i in order:
        got = attempt(i)
        if got is not None:
            return i, *got
    raise ScenarioError("no problem of this map is solvable by the robot", source=source)


def map_file_scenario_data(
    map_file: str, scen_file: str | None = None, scen_line: int | None = None
) -> dict:  # type: ignore[type-arg]
    """The scenario document of problem ``scen_line`` of a user's Moving AI map: the map
    file, the problems of ``scen_file`` (default: ``<map>.scen`` beside it), and the
    defaults and snapping of the built-in ``movingai/<map>`` scenarios.

    Raises
    ------
    ScenarioError
        If a file cannot be read, the line is out of range or the robot cannot solve it.
    """
    from pathlib import Path

    from safezone.scenario.movingai import read_map, read_scen

    mp = Path(map_file).resolve()
    sp = Path(scen_file).resolve() if scen_file else Path(str(mp) + ".scen")
    if scen_file is None and not sp.is_file():
        raise ScenarioError(
            f"no problems: give --scen (no {sp.name} beside the map)", source=str(mp)
        )
    grid = read_map(mp)
    lines = read_scen(sp)
    free = FreeSpace(grid, MOVINGAI_CELL, MOVINGAI_ROBOT_RADIUS)
    index, start, goal = map_problem(
        grid, lines, free, scen_line, MOVINGAI_CELL, MOVINGAI_ROBOT_RADIUS, str(sp)
    )
    return _problem_document(
        f"{mp.name}#{index}",
        f"Moving AI map {mp.name}, problem {index} of {sp.name}",
        {"file": str(mp)},
        start,
        goal,
    )


def movingai_scenario_data(map_name: str, scen_line: int | None = None) -> dict:  # type: ignore[type-arg]
    """The scenario document (a mapping) of problem ``scen_line`` of a shipped map.

    Raises
    ------
    ScenarioError
        If the line is out of range or the robot cannot solve it.
    """
    name = f"movingai/{map_name}"
    if map_name not in builtin_map_names():
        raise UnknownNameError("scenario", name, builtin_names())
    index, start, goal = _movingai_problem(map_name, scen_line)
    return _problem_document(
        f"{name}#{index}",
        f"Moving AI {map_name}, problem {index}",
        {"movingai": map_name},
        start,
        goal,
        map_cell(map_name),
    )


def _problem_document(
    name: str,
    description: str,
    map_entry: dict[str, Any],
    start: np.ndarray,
    goal: np.ndarray,
    cell: float = MOVINGAI_CELL,
) -> dict[str, Any]:
    """The scenario document of one map problem with the ``movingai/<map>`` defaults
    (``cell``: the map's cell size, m)."""
    return {
        "name": name,
        "description": description,
        "dt": 0.25,
        "time_limit": 600.0,
        "map": {**map_entry, "cell_size": cell},
        "robot": {
            "shape": {"type": "disc", "radius": MOVINGAI_ROBOT_RADIUS},
            "start": start.tolist(),
            "goal": goal.tolist(),
            "v_max": 1.0,
            "goal_tolerance": 0.1,
        },
    }


def load_builtin_scenario(name: str, scen_line: int | None = None) -> Scenario:
    """Build a built-in scenario by name."""
    if name.startswith("movingai/"):
        data = movingai_scenario_data(name.split("/", 1)[1], scen_line)
        spec = spec_from_mapping(data, name)
        return build_scenario(spec, source=name)
    if scen_line is not None:
        raise ScenarioError("--scen-line applies only to movingai/<map> scenarios", source=name)
    if name not in yaml_builtin_names():
        raise UnknownNameError("scenario", name, builtin_names())
    text = (_yaml_root() / f"{name}.yaml").read_text()
    spec = spec_from_mapping(yaml.safe_load(text), name)
    return build_scenario(spec, source=name)
