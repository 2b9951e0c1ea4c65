"""The episode loop: perception → planner → robot and world step → swept collision check."""

from safezone.sim.episode import Episode, Outcome
from safezone.sim.simulator import Simulator, run_episode

__all__ = ["Episode", "Outcome", "Simulator", "run_episode"]
