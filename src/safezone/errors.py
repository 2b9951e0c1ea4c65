"""Typed errors of safezone.

Every error a user can cause by bad input derives from :class:`SafezoneError`, so that the
command line can print it as one clear line and exit with status 2 instead of a traceback.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np


class SafezoneError(Exception):
    """Base class of every error safezone raises on purpose."""


class ScenarioError(SafezoneError):
    """A scenario (file, built-in name or parameters) is invalid.

    Parameters
    ----------
    message
        What is wrong, in words.
    source
        The file or built-in name the scenario came from, if any.
    field
        The path of the offending field, e.g. ``objects[3].shape.vertices``.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.message = message
        self.source = source
        self.field = field
        parts = [p for p in (source, field) if p]
        super().__init__(": ".join([*parts, message]))


class GeometryError(SafezoneError):
    """A polygon or other shape is invalid (degenerate, self-intersecting, not finite)."""


class PlanningError(SafezoneError):
    """A planner cannot produce a command."""


class NoPathError(PlanningError):
    """The goal cannot be reached from the given point on the known static map."""


class InvalidStartError(PlanningError):
    """The robot's reference point lies inside an obstacle of configuration space."""


class UnknownNameError(SafezoneError, KeyError):
    """A name (planner, scenario, ...) is not registered; the message lists the valid ones."""

    def __init__(self, kind: str, name: str, valid: list[str]):
        self.kind, self.name, self.valid = kind, name, valid
        msg = f"unknown {kind} {name!r}; valid: {', '.join(sorted(valid))}"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class ParameterError(SafezoneError):
    """A parameter of a component is out of its range (the message names it and its value)."""


def check_fields(obj: object, rules: dict[str, tuple[Callable[[Any], bool], str]]) -> None:
    """Raise :class:`ParameterError` for the first field of ``obj`` that breaks its rule.

    Parameters
    ----------
    obj
        A parameters object (e.g. a dataclass), read by attribute.
    rules
        ``field → (test, what it must be)``; a test that raises counts as failed.
    """
    for name, (ok, what) in rules.items():
        value = getattr(obj, name)
        try:
            good = bool(ok(value))
        except (TypeError, ValueError):
            good = False
        if not good:
            raise ParameterError(f"{type(obj).__name__}.{name} must be {what}, got {value!r}")


def positive(v: float) -> bool:
    """A finite number above 0 (a rule for :func:`check_fields`)."""
    return bool(np.isfinite(v) and v > 0)


def non_negative(v: float) -> bool:
    """A finite number, 0 or above (a rule for :func:`check_fields`)."""
    return bool(np.isfinite(v) and v >= 0)


def integer_at_least(least: int) -> Callable[[Any], bool]:
    """A rule for :func:`check_fields`: an integer (not a bool) of at least ``least``."""

    def ok(v: Any) -> bool:
        return isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= least

    return ok
