"""The planner interface and the one registry that builds planners by name.

A planner is configured by the keyword arguments of its constructor (so the CLI, the
benchmark and a user's script build the same object from the same configuration), reset
once per episode, then asked for one :class:`~safezone.types.Decision` per step.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from safezone.errors import UnknownNameError
from safezone.types import Decision, Observation, RobotSpec, RobotState, StaticMap

FloatArray = NDArray[np.float64]


@runtime_checkable
class Planner(Protocol):
    """One per-step decision; the planner never sees the simulator."""

    name: str

    def reset(
        self,
        goal: ArrayLike,
        static_map: StaticMap,
        robot: RobotSpec,
        dt: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        """Start an episode.

        Parameters
        ----------
        goal
            Goal position ``B``, m.
        static_map
            What is known of the walls at the start.
        robot
            The robot's shape and limits.
        dt
            Step length, s.
        rng
            The planner's own random generator (for planners that sample).
        """
        ...

    def plan(self, obs: Observation) -> Decision:
        """The velocity command for the next step, with diagnostics."""
        ...

    def config(self) -> dict[str, Any]:
        """The constructor's keyword arguments (JSON-able): the planner's configuration."""
        ...


_REGISTRY: dict[str, tuple[Callable[..., Planner], str]] = {}
#: Planners built with the passive-safety shield unless told otherwise.
_SHIELDED_BY_DEFAULT: set[str] = set()


def register(
    name: str, description: str, shield: bool = False
) -> Callable[[Callable[..., Planner]], Callable[..., Planner]]:
    """Class decorator: register a planner factory under ``name`` (``shield``: whether
    :func:`make_planner` puts the passive-safety shield over it by default)."""

    def deco(factory: Callable[..., Planner]) -> Callable[..., Planner]:
        _REGISTRY[name] = (factory, description)
        if shield:
            _SHIELDED_BY_DEFAULT.add(name)
        return factory

    return deco


def shielded_by_default(name: str) -> bool:
    """Whether :func:`make_planner` shields planner ``name`` unless told otherwise."""
    _load_builtin()
    return name in _SHIELDED_BY_DEFAULT


def planner_names() -> list[str]:
    """Registered planner names."""
    _load_builtin()
    return sorted(_REGISTRY)


def planner_descriptions() -> dict[str, str]:
    """Registered planner name → one-line description."""
    _load_builtin()
    return {k: v[1] for k, v in sorted(_REGISTRY.items())}


def make_planner(name: str, **kwargs: Any) -> Planner:
    """Build a registered planner by name with keyword configuration.

    ``shield`` (any planner): True to put the passive-safety shield
    (:class:`~safezone.control.shield.ShieldedPlanner`) between the planner and the robot,
    False for none, or a mapping of the shield's parameters
    (:class:`~safezone.control.shield.PassiveSafetyShield`); default: on for the planners
    registered with ``shield=True`` (``safezone``), off for the others (``paper`` stays
    the paper's method).

    Raises
    ------
    UnknownNameError
        If ``name`` is not registered (the message lists the valid names).
    safezone.errors.SafezoneError
        If a keyword is unknown or a value is invalid.
    """
    _load_builtin()
    if name not in _REGISTRY:
        raise UnknownNameError("planner", name, list(_REGISTRY))
    factory = _REGISTRY[name][0]
    from safezone.errors import SafezoneError

    shield = kwargs.pop("shield", name in _SHIELDED_BY_DEFAULT)
    if not isinstance(shield, bool | dict):
        raise SafezoneError(
            f"planner {name!r}: shield must be true, false or a mapping of shield "
            f"parameters, got {shield!r}"
        )
    try:
        planner = factory(**kwargs)
    except TypeError as exc:
        # The message of a TypeError names the internal class that refused the keyword:
        # name the planner's own options instead.
        valid = planner_options(factory)
        unknown = sorted(set(kwargs) - set(valid))
        if valid and unknown:
            raise SafezoneError(
                f"planner {name!r}: unknown option{'s' if len(unknown) > 1 else ''} "
                f"{', '.join(map(repr, unknown))}; valid: {', '.join(valid)}, shield"
            ) from None
        given = ", ".join(f"{k}={v!r}"[:80] for k, v in kwargs.items())
        raise SafezoneError(f"planner {name!r}: {exc} (options given: {given})") from None
    except (ValueError, KeyError) as exc:
        raise SafezoneError(f"planner {name!r}: {exc}") from None
    if shield is False:
        return planner
    from safezone.control.shield import PassiveSafetyShield, ShieldedPlanner

    try:
        guard = PassiveSafetyShield(**(shield if isinstance(shield, dict) else {}))
    except TypeError as exc:
        raise SafezoneError(f"planner {name!r}: shield: {exc}") from None
    attach = getattr(planner, "attach_shield", None)
    if attach is not None:  # a planner that searches among the shield's commands itself
        attach(guard)
    return ShieldedPlanner(planner, guard)


def planner_options(factory: Callable[..., Any]) -> list[str]:
    """The keyword options a planner class takes (its own ``__init__`` and those it
    passes ``**kwargs`` on to), sorted."""
    names: set[str] = set()
    for cls in getattr(factory, "__mro__", (factory,)):
        init = cls.__dict__.get("__init__") if isinstance(cls, type) else cls
        if init is None or init is object.__init__:
            continue
        params = inspect.signature(init).parameters.values()
        names |= {
            p.name
            for p in params
            if p.name != "self" and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
        }
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return sorted(names)


def planner_from_spec(spec: str, **params: Any) -> Planner:
    """A planner from ``NAME``, ``NAME+shield`` (under the passive-safety shield) or
    ``NAME-shield`` (without it), as benchmark scripts name them, with its ``params``."""
    if spec.endswith("+shield"):
        return make_planner(spec[: -len("+shield")], shield=True, **params)
    if spec.endswith("-shield"):
        return make_planner(spec[: -len("-shield")], shield=False, **params)
    return make_planner(spec, **params)


def timed_plan(planner: Planner, obs: Observation) -> tuple[Decision, float, float]:
    """``planner.plan(obs)`` with its wall time and the CPU time of the calling thread
    (ms): the second leaves out whatever else the machine did meanwhile (other processes,
    or the host of a virtual machine taking the core)."""
    t0, c0 = time.perf_counter(), time.thread_time()
    dec = planner.plan(obs)
    return dec, (time.perf_counter() - t0) * 1e3, (time.thread_time() - c0) * 1e3


def _load_builtin() -> None:
    # Importing the modules registers their planners.
    from safezone.control import (  # noqa: F401
        dwa,
        orca,
        paper,
        safezone_planner,
        shortest_path,
        social_force,
    )


def limit_velocity(
    desired: FloatArray, current: FloatArray, v_max: float, a_max: float, dt: float
) -> FloatArray:
    """A velocity near ``desired`` within ``|v| <= v_max`` and ``|v - current| <= a_max·dt``.

    When ``current`` is so far above ``v_max`` that no velocity meets both (a robot
    reported faster than its limit), the acceleration limit wins: the robot slows along
    its velocity as hard as ``a_max`` allows, whatever ``desired`` is, so that every
    planner treats such a robot alike.

    Parameters
    ----------
    desired, current
        Velocities, m/s.
    v_max
        Speed limit, m/s.
    a_max
        Acceleration limit, m/s² (inf: none).
    dt
        Step, s.
    """
    v = np.asarray(desired, dtype=float)
    speed = float(np.hypot(v[0], v[1]))
    if speed > v_max:
        v = v * (v_max / speed)
    if np.isfinite(a_max):
        c = float(np.hypot(current[0], current[1]))
        if c - a_max * dt > v_max:
            return np.asarray(current, dtype=float) * ((c - a_max * dt) / c)
        dv = v - current
        n = float(np.hypot(dv[0], dv[1]))
        lim = a_max * dt
        if n > lim:
            v = current + dv * (lim / n)
        speed = float(np.hypot(v[0], v[1]))
        if speed > v_max:  # both limits: a point of the speed disc near the reachable disc
            v = v * (v_max / speed)
    return v


def along_direction(
    direction: FloatArray, speed: float, current: FloatArray, a_max: float, dt: float
) -> FloatArray:
    """Largest velocity ``s·u`` with ``s <= speed`` reachable from ``current`` in one step.

    Used to keep the robot on a straight segment under an acceleration limit. When no
    velocity along ``u`` is reachable, returns the reachable velocity closest to ``speed·u``.
    """
    u = np.asarray(direction, dtype=float)
    n = float(np.hypot(u[0], u[1]))
    if n == 0 or speed <= 0:
        return limit_velocity(np.zeros(2), current, np.inf, a_max, dt)
    u = u / n
    if not np.isfinite(a_max):
        return u * speed
    r = a_max * dt
    # |s u - c|^2 <= r^2  <=>  s^2 - 2 s (u.c) + |c|^2 - r^2 <= 0
    uc = float(u @ current)
    disc = uc * uc - float(current @ current) + r * r
    if disc < 0:
        return limit_velocity(u * speed, current, np.inf, a_max, dt)
    hi = uc + np.sqrt(disc)
    lo = uc - np.sqrt(disc)
    if hi < 0:
        return limit_velocity(u * speed, current, np.inf, a_max, dt)
    s = min(speed, hi)
    s = max(s, lo, 0.0)
    return u * s


def row_norms(v: FloatArray) -> FloatArray:
    """Euclidean norm of each row of ``(m, 2)`` ``v``: the same numbers as
    ``np.linalg.norm(v, axis=1)`` (``sqrt(x² + y²)``), without its generic machinery (this
    runs for every candidate at every horizon step)."""
    x, y = v[:, 0], v[:, 1]
    return np.sqrt(x * x + y * y)


def unique_points(v: FloatArray) -> tuple[FloatArray, NDArray[np.int64]]:
    """The distinct rows of ``(m, 2)`` ``v`` in lexicographic order, and each row's index
    among them: what ``np.unique(v, axis=0, return_inverse=True)`` gives, from one flat
    sort of the rows taken as complex numbers (about ten times faster for a step's
    candidates; finite values)."""
    flat = np.ascontiguousarray(v, dtype=float).view(np.complex128).reshape(-1)
    _, first, inverse = np.unique(flat, return_index=True, return_inverse=True)
    return np.asarray(v, dtype=float)[first], inverse.reshape(-1)


def limit_velocities(
    desired: FloatArray, current: FloatArray, v_max: float, a_max: float, dt: float
) -> FloatArray:
    """Vectorised :func:`safezone.control.base.limit_velocity` over rows (m/s)."""
    v = desired.copy()
    s = row_norms(v)
    over = s > v_max
    if over.any():
        v[over] *= (v_max / s[over])[:, None]
    if np.isfinite(a_max):
        dv = v - current
        n = row_norms(dv)
        lim = a_max * dt
        big = n > lim
        if big.any():
            v[big] = current[big] + dv[big] * (lim / n[big])[:, None]
        s = row_norms(v)
        over = s > v_max
        if over.any():
            v[over] *= (v_max / s[over])[:, None]
        c = row_norms(current)
        fast = c - lim > v_max
        if fast.any():
            v[fast] = current[fast] * ((c[fast] - lim) / c[fast])[:, None]
    return v


def planning_robot(robot: RobotSpec) -> RobotSpec:
    """The robot a planner plans for: ``robot`` itself, or for a round robot with a heading
    the same robot with the body it covers at every heading
    (:func:`safezone.kinematics.arcs.turning_footprint`), so that its paths leave room to
    turn. The simulator and the shield keep the true body."""
    if robot.kinematics.holonomic:
        return robot
    import dataclasses

    from safezone.kinematics.arcs import turning_footprint

    return dataclasses.replace(robot, shape=turning_footprint(robot.shape))


def executable_twist(
    decision: Decision, state: RobotState, robot: RobotSpec, dt: float
) -> FloatArray:
    """The twist ``(v, ω)`` (m/s, rad/s) a robot with a heading executes for
    ``decision``: its ``twist`` within the limits, or else its ``velocity`` tracked
    (:func:`safezone.kinematics.track`); a command that is not a number brakes.

    Raises
    ------
    ValueError
        For a holonomic robot (it executes velocities: :func:`limit_velocity`).
    """
    from safezone.kinematics import limit_twists, track

    kin = robot.kinematics
    if kin.holonomic:
        raise ValueError("a holonomic robot executes velocities, not twists")
    current = np.zeros(2) if state.twist is None else np.asarray(state.twist, dtype=float)
    if decision.twist is not None:
        cmd = np.asarray(decision.twist, dtype=float).reshape(2)
        if not np.all(np.isfinite(cmd)):
            cmd = np.zeros(2)
        return limit_twists(kin, cmd[None], current[None], robot.v_max, robot.a_max, dt)[0]
    vel = np.asarray(decision.velocity, dtype=float).reshape(2)
    if not np.all(np.isfinite(vel)):
        return limit_twists(kin, np.zeros((1, 2)), current[None], robot.v_max, robot.a_max, dt)[0]
    return track(kin, vel[None], state.heading, current[None], robot.v_max, robot.a_max, dt)[0]
