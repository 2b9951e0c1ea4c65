"""Per-step planners (one interface, one registry)."""

from safezone.control.base import (
    Planner,
    make_planner,
    planner_descriptions,
    planner_names,
    register,
)

__all__ = ["Planner", "make_planner", "planner_descriptions", "planner_names", "register"]
