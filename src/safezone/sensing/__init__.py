"""Sensing: what the robot perceives of the world each step."""

from safezone.sensing.perfect import PerfectPerception

__all__ = ["PerfectPerception"]
