"""Typed errors of safezone.

Every error a user can cause by bad input derives from :class:`SafezoneError`, so that the
command line can print it as one clear line and exit with status 2 instead of a traceback.
"""

from __future__ import annotations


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
