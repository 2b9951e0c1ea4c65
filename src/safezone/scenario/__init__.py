"""Scenarios: the YAML schema, loading with clear errors, Moving AI maps, built-ins."""

from safezone.scenario.builtin import builtin_descriptions, builtin_names
from safezone.scenario.loader import load_scenario, load_scenario_file, load_scenario_text
from safezone.scenario.scenario import Scenario

__all__ = [
    "Scenario",
    "builtin_descriptions",
    "builtin_names",
    "load_scenario",
    "load_scenario_file",
    "load_scenario_text",
]
