"""Load scenarios from YAML files or built-in names, with errors that name field and value."""

from __future__ import annotations

import re
import reprlib
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from safezone.errors import GeometryError, ScenarioError
from safezone.io import MAX_SCENARIO_BYTES, read_text_limited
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


_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 4
_REPR.maxlevel = 3

#: Most values (scalars, lists and mappings, counted as YAML aliases expand them) and the
#: deepest nesting a scenario document may have.
MAX_VALUES = 1_000_000
MAX_DEPTH = 64
#: Most lines and flow-list items of a scenario text (counted before it is parsed, so
#: that a huge document is refused in milliseconds rather than parsed for minutes).
MAX_ITEMS = 300_000
#: libyaml's parser when PyYAML has it (about 5 times faster; it refuses nesting deeper
#: than 1,000 levels itself), else PyYAML's own.
_BASE_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _YAMLLoader(_BASE_LOADER):  # type: ignore[misc,valid-type]
    """The safe loader, with integers too long for Python (over 4,300 digits) kept as
    their text, so that validation names the field that holds one."""


def _int_or_text(loader: Any, node: Any) -> Any:
    try:
        return yaml.SafeLoader.construct_yaml_int(loader, node)
    except ValueError:
        return str(node.value)[:40] + "..."


_YAMLLoader.add_constructor("tag:yaml.org,2002:int", _int_or_text)
_YAML_LOADER = _YAMLLoader


class _ValueLoader(_YAMLLoader):
    """:class:`_YAMLLoader` with floats as YAML 1.2 writes them, for one value typed on the
    command line: PyYAML follows YAML 1.1, whose floats need a dot, so ``1e-3`` was the
    text "1e-3", which a scenario file's validation converts (a numeric field takes a
    numeric text) but the command line's robot overrides refused as not a number. (The
    resolver is PyYAML's float pattern with the dot made optional before an exponent.)"""


_ValueLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def yaml_value(text: str) -> Any:
    """One YAML value typed on the command line (``--set``, ``--robot``): YAML 1.2 floats
    such as ``1e-3`` are numbers; integers too long for Python are kept as text."""
    return yaml.load(text, Loader=_ValueLoader)  # a safe loader (C or Python)


def _short(value: Any, limit: int = 60) -> str:
    # reprlib: bounded work and output whatever the value (a YAML alias bomb is a small
    # graph of shared lists whose full repr would be astronomically long).
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_size(data: Any, source: str) -> None:
    """Refuse a document of more than :data:`MAX_VALUES` values or nested deeper than
    :data:`MAX_DEPTH` (counted as aliases expand: bounded work, whatever the input)."""
    # Each value with its depth and the top-level field it lies under (for the message).
    stack: list[tuple[Any, int, str]] = [(data, 0, "the top level")]
    n = 0
    while stack:
        v, depth, where = stack.pop()
        n += 1
        if n > MAX_VALUES:
            raise ScenarioError(
                f"the document holds more than {MAX_VALUES:,} values (the limit; YAML "
                "aliases count once per use)",
                source=source,
            )
        if isinstance(v, dict | list):
            if depth >= MAX_DEPTH:
                raise ScenarioError(
                    f"{where}: the document is nested deeper than {MAX_DEPTH} levels (the limit)",
                    source=source,
                )
            if depth == 0 and isinstance(v, dict):
                stack.extend((x, 1, f"top level field {str(k)[:40]!r}") for k, x in v.items())
            else:
                items = v.values() if isinstance(v, dict) else v
                stack.extend((x, depth + 1, where) for x in items)
            if isinstance(v, dict):
                n += len(v)  # the keys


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
    check_size(data, source)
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


def load_scenario_file(path: str | Path, scen_line: int | None = None) -> Scenario:
    """Load and validate a YAML scenario file (``scen_line``: see
    :func:`load_scenario_text`).

    Raises
    ------
    ScenarioError
        If the file cannot be read or parsed, or any field is invalid.
    """
    p = Path(path)
    text = read_text_limited(p, MAX_SCENARIO_BYTES, "scenario file")
    return load_scenario_text(text, source=str(path), base_dir=p.parent, scen_line=scen_line)


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """Parse scenario YAML text within the limits (size, items, nesting, long integers).

    Raises
    ------
    ScenarioError
        For a syntax error (with its line and column) or a text beyond the limits.
    """
    if len(text) > MAX_SCENARIO_BYTES:
        raise ScenarioError(
            f"the scenario is over the limit of {MAX_SCENARIO_BYTES / 2**20:.0f} MB", source=source
        )
    items = text.count(",") + text.count("\n")
    if items > MAX_ITEMS:
        raise ScenarioError(
            f"the document has {items:,} lines and list items; the limit is {MAX_ITEMS:,}",
            source=source,
        )
    try:
        data = yaml.load(text, Loader=_YAML_LOADER)  # a safe loader (C or Python)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ScenarioError(f"YAML syntax error{where}: {problem}", source=source) from None
    except RecursionError:
        raise ScenarioError(
            f"the document is nested deeper than {MAX_DEPTH} levels (the limit)", source=source
        ) from None
    except ValueError as exc:  # e.g. an integer beyond Python's 4300-digit conversion limit
        raise ScenarioError(f"a value cannot be read: {str(exc)[:120]}", source=source) from None
    return data


def load_scenario_text(
    text: str,
    source: str = "<string>",
    base_dir: Path | None = None,
    scen_line: int | None = None,
) -> Scenario:
    """Load a scenario from YAML text (see :func:`load_scenario_file`); ``scen_line``, if
    given, replaces ``map.line`` (the scenario's map must have a ``scen`` file)."""
    data = parse_yaml(text, source)
    if scen_line is not None:
        m = data.get("map") if isinstance(data, dict) else None
        if not isinstance(m, dict) or "scen" not in m:
            raise ScenarioError(
                "--scen-line applies to movingai/<map>, a .map file, or a scenario whose "
                "map has a scen file",
                source=source,
            )
        data["map"] = {**m, "line": int(scen_line)}
    spec = spec_from_mapping(data, source)
    try:
        return build_scenario(spec, source=source, base_dir=base_dir)
    except GeometryError as exc:
        raise ScenarioError(str(exc), source=source) from None


def load_scenario(
    name_or_path: str | Path | None = None,
    scen_line: int | None = None,
    scen: str | Path | None = None,
) -> Scenario:
    """Load a scenario by built-in name, YAML path or Moving AI ``.map`` path; ``None``
    gives the built-in default.

    Parameters
    ----------
    name_or_path
        A built-in name (``default``, ``movingai/arena``, ...), a YAML file, or a ``.map``
        file (its problems from ``scen``, default ``<map>.scen`` beside it).
    scen_line
        The 0-based index of the problem in the map's ``.scen`` file (``movingai/<map>``,
        a ``.map`` file, or a YAML scenario whose ``map`` has a ``scen``).
    scen
        A ``.map`` file's ``.scen`` file.
    """
    from safezone.scenario.builtin import (
        builtin_names,
        load_builtin_scenario,
        map_file_scenario_data,
    )

    if name_or_path is None:
        name_or_path = "default"
    key = str(name_or_path)
    p = Path(key)
    if scen is not None and p.suffix.lower() != ".map":
        raise ScenarioError("--scen applies only to a .map file", source=key)
    if key in builtin_names() or key.startswith("movingai/"):
        return load_builtin_scenario(key, scen_line=scen_line)
    if p.suffix.lower() == ".map":
        data = map_file_scenario_data(key, None if scen is None else str(scen), scen_line)
        return build_scenario(spec_from_mapping(data, key), source=key)
    if p.suffix.lower() in (".yaml", ".yml") or p.exists():
        return load_scenario_file(p, scen_line=scen_line)
    from safezone.errors import UnknownNameError

    raise UnknownNameError("scenario", key, builtin_names())
