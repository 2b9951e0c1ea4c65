"""Declared maximum speeds: what each class of object can really do (m/s).

A passive-safety guarantee ("if a collision happens, the robot is standing still") holds
only against objects that keep to a declared bound on their speed: the bound is what the
robot may assume, and a contact with an object that broke it is not the robot's fault. The
bounds are declared per class, and per object where a scenario knows better:

* ``static``: 0;
* ``deterministic``: its known motion (a sliding door's or a patrol's speed), unless the
  scenario declares a bound for the class;
* ``nondeterministic`` (people, the paper's random movers): 1.6 m/s by default, the human
  approach speed of ISO 13855 used by ISO/TS 15066 speed-and-separation monitoring.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from safezone.types import ObjectKind

#: The human approach speed of ISO 13855 (walking), m/s.
ISO_13855_APPROACH_SPEED = 1.6

#: Class → declared maximum speed (m/s); None: the object's known motion.
DEFAULT_MAX_SPEEDS: dict[str, float | None] = {
    str(ObjectKind.STATIC): 0.0,
    str(ObjectKind.DETERMINISTIC): None,
    str(ObjectKind.NONDETERMINISTIC): ISO_13855_APPROACH_SPEED,
}

#: A measured speed above ``declared * (1 + rel) + abs`` exceeds the declaration (rounding
#: of replayed positions to 1e-6 m must not count as speeding).
OVER_SPEED_REL, OVER_SPEED_ABS = 1e-6, 1e-4


def known_max_speed(model: object) -> float | None:
    """The largest speed (m/s) of a motion model whose motion is known, else None."""
    from safezone.world.motion import ConstantVelocity, Door, Static, Trajectory, Waypoints

    if isinstance(model, Static):
        return 0.0
    if isinstance(model, ConstantVelocity):
        return float(np.hypot(*model.velocity))
    if isinstance(model, Waypoints | Door):
        return float(model.speed)
    if isinstance(model, Trajectory) and model.kind == ObjectKind.DETERMINISTIC:
        t = np.asarray(model.times, dtype=float)
        xy = np.asarray(model.points, dtype=float).reshape(-1, 2)
        return float((np.linalg.norm(np.diff(xy, axis=0), axis=1) / np.diff(t)).max())
    return None


def declared_max_speed(
    model: object,
    kind: ObjectKind,
    declared: Mapping[str, float | None] | None = None,
    random_sigmas: float | None = None,
) -> float:
    """The declared bound (m/s) of an object of class ``kind`` moving by ``model``:
    the class's declaration, else the known motion, else the person default; with
    ``random_sigmas``, a random mover's nominal speed plus that many ``sigma_v``."""
    from safezone.world.motion import RandomMover

    if random_sigmas is not None and isinstance(model, RandomMover):
        return float(model.speed + random_sigmas * model.sigma_v)
    table = {**DEFAULT_MAX_SPEEDS, **(declared or {})}
    v = table.get(str(kind))
    if v is None:
        v = known_max_speed(model)
    if v is None:
        v = table[str(ObjectKind.NONDETERMINISTIC)] or ISO_13855_APPROACH_SPEED
    return float(v)


def exceeds(speed: float, declared: float) -> bool:
    """Whether a measured ``speed`` (m/s) broke the ``declared`` bound (m/s)."""
    return bool(speed > declared * (1 + OVER_SPEED_REL) + OVER_SPEED_ABS)
