"""Load scenarios from YAML files or built-in names, with errors that name field and value."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from safezone.errors import GeometryError, ScenarioError
from safezone.scenario.scenario import Scenario, build_scenario
from safezone.scenario.schema import ScenarioSpec

#: Tags pydantic inserts into error locations for discriminated unions (dropped in messages).
_TAGS = {
    "disc",
    "rectangle",
    "polygon",
    "static",
    "constant_velocity",
    "waypoints",
    "door",
    "random",
}


def format_location(loc: tuple[int | str, ...]) -> str:
    """``('objects', 3, 'shape', 'polygon', 'vertices')`` → ``objects[3].shape.vertices``."""
    out = ""
    prev: int | str | None = None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _TAGS and prev in ("shape", "motion"):
            pass
        elif part.startswith(("function-", "tagged-union")):
            pass
        else:
            out += ("." if out else "") + part
        prev = part
    return out


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def spec_from_mapping(data: Any, source: str) -> ScenarioSpec:
    """Validate a parsed YAML document.

    Raises
    ------
    ScenarioError
        Naming the first offending field, the problem and the bad value.
    """
    if data is None:
        raise ScenarioError("the scenario is empty", source=source)
    if not isinstance(data, dict):
        raise ScenarioError(
            f"the top level must be a mapping of fields, got {type(data).__name__}", source=source
        )
    try:
        return ScenarioSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        msg = str(err["msg"]).removeprefix("Value error, ")
        field = format_location(tuple(err["loc"])) or None
        if err["type"] not in ("missing",) and "input" in err:
            msg = f"{msg} (got {_short(err['input'])})"
        more = len(exc.errors()) - 1
        if more:
            msg += f" [and {more} more error{'s' if more > 1 else ''}]"
        raise ScenarioError(msg, source=source, field=field) from None


def load_scenario_file(path: str | Path) -> Scenario:
    """Load and validate a YAML scenario file.

    Raises
    ------
    ScenarioError
        If the file cannot be read or parsed, or any field is invalid.
    """
    p = Path(path)
    src = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("no such file", source=src) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read the file ({exc})", source=src) from None
    return load_scenario_text(text, source=src, base_dir=p.parent)


def load_scenario_text(
    text: str, source: str = "<string>", base_dir: Path | None = None
) -> Scenario:
    """Load a scenario from YAML text (see :func:`load_scenario_file`)."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ScenarioError(f"YAML syntax error{where}: {problem}", source=source) from None
    spec = spec_from_mapping(data, source)
    try:
        return build_scenario(spec, source=source, base_dir=base_dir)
    except GeometryError as exc:
        raise ScenarioError(str(exc), source=source) from None


def load_scenario(name_or_path: str | Path | None = None, scen_line: int | None = None) -> Scenario:
    """Load a scenario by built-in name or YAML path; ``None`` gives the built-in default.

    Parameters
    ----------
    name_or_path
        A built-in name (``default``, ``movingai/arena``, ...) or a path to a YAML file.
    scen_line
        For ``movingai/<map>``: the 0-based index of the problem in the map's ``.scen`` file.
    """
    from safezone.scenario.builtin import builtin_names, load_builtin_scenario

    if name_or_path is None:
        name_or_path = "default"
    key = str(name_or_path)
    if key in builtin_names() or key.startswith("movingai/"):
        return load_builtin_scenario(key, scen_line=scen_line)
    p = Path(key)
    if p.suffix.lower() in (".yaml", ".yml") or p.exists():
        if scen_line is not None:
            raise ScenarioError("--scen-line applies only to movingai/<map> scenarios", source=key)
        return load_scenario_file(p)
    from safezone.errors import UnknownNameError

    raise UnknownNameError("scenario", key, builtin_names())
