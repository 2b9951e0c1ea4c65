"""safezone: robot navigation among static and moving polygons, after Alirezazadeh &
Alexandre, *Exploration, Path Planning with Obstacle and Collision Avoidance in a Dynamic
Environment*. Units everywhere: metres, seconds, radians.

Quick start::

    from safezone import load_scenario, make_planner, run_episode, summarize
    ep = run_episode(load_scenario("default"), make_planner("shortest-path"), seed=0)
    print(summarize(ep))
"""

from safezone.control import make_planner, planner_names
from safezone.errors import SafezoneError, ScenarioError
from safezone.metrics import summarize
from safezone.scenario import Scenario, builtin_names, load_scenario
from safezone.sim import Episode, Simulator, run_episode
from safezone.types import Decision, DecisionMode, Observation, RobotSpec, RobotState, StaticMap

__version__ = "0.1.0"


def _register_gymnasium() -> None:
    """Register ``safezone/Navigation-v0`` when gymnasium is installed (gymnasium 1.x has
    no plugin entry points, so packages register on their own import)."""
    from importlib.util import find_spec

    if find_spec("gymnasium") is not None:
        from safezone.envs import register_envs

        register_envs()


_register_gymnasium()

__all__ = [
    "Decision",
    "DecisionMode",
    "Episode",
    "Observation",
    "RobotSpec",
    "RobotState",
    "SafezoneError",
    "Scenario",
    "ScenarioError",
    "Simulator",
    "StaticMap",
    "builtin_names",
    "load_scenario",
    "make_planner",
    "planner_names",
    "run_episode",
    "summarize",
]
