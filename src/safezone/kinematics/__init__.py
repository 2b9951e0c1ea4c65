"""Robot kinematics: holonomic, differential drive, car-like (see :mod:`.model`), exact
motion along arcs (:mod:`.arcs`) and the tracking of world velocities (:mod:`.tracking`)."""

from safezone.kinematics.arcs import body_at, integrate, sweep_margin
from safezone.kinematics.model import (
    HOLONOMIC,
    MODELS,
    Kinematics,
    braking_twists,
    kinematics_from,
    limit_twists,
)
from safezone.kinematics.tracking import track, world_velocity, wrap

__all__ = [
    "HOLONOMIC",
    "MODELS",
    "Kinematics",
    "body_at",
    "braking_twists",
    "integrate",
    "kinematics_from",
    "limit_twists",
    "sweep_margin",
    "track",
    "world_velocity",
    "wrap",
]
