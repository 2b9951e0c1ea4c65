"""How a robot can move: holonomic, differential drive or car-like, and the limits of each.

A holonomic robot is commanded a world-frame velocity ``(vx, vy)`` (m/s), as every robot of
safezone was before kinematics existed; nothing about it changes here. A differential-drive
or car-like robot has a heading ``θ`` (rad, counter-clockwise from +x) and is commanded a
*twist* ``(v, ω)`` in its own frame, the convention of ROS ``geometry_msgs/Twist``: ``v``
the forward speed (m/s, ``linear.x``; negative: reverse), ``ω`` the turn rate (rad/s,
``angular.z``, counter-clockwise positive).

Limits, each enforced by :func:`limit_twists` exactly as the simulator executes a command:

* ``diff-drive``: ``v_min ≤ v ≤ v_max``, ``|Δv| ≤ a_max·dt``, ``|ω| ≤ omega_max``,
  ``|Δω| ≤ alpha_max·dt``; it can turn on the spot (``v = 0``).
* ``car-like`` (a kinematic bicycle with instantaneous steering): ``v_min ≤ v ≤ v_max``,
  ``|Δv| ≤ a_max·dt`` and a bounded curvature ``|ω| ≤ |v| / R_min``, ``R_min`` the minimum
  turning radius (``wheelbase / tan(max_steering)``); it cannot turn without moving.

When the robot's current twist is already outside a limit (it was reported faster than
allowed), the acceleration limit wins: the speed moves toward the allowed range as fast as
``a_max`` (or ``alpha_max``) allows, as :func:`safezone.control.base.limit_velocity` does
for holonomic robots.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from safezone.errors import ParameterError

FloatArray = NDArray[np.float64]

#: The kinematic models, by name.
MODELS = ("holonomic", "diff-drive", "car-like")
#: The most steps of ``dt`` braking from ``v_max`` at ``a_max`` may take: the shield plans
#: every braking to a stop, step by step, for hundreds of commands a step, so a robot that
#: needs more (an ``a_max`` of 1e-300 m/s² would need 1e300) cannot be planned for.
MAX_BRAKING_STEPS = 1000


def braking_problem(v_max: float, a_max: float, dt: float) -> str | None:
    """Why a robot of these limits cannot be planned for (None: it can): braking from
    ``v_max`` (m/s) at ``a_max`` (m/s², inf: at once) takes more than
    :data:`MAX_BRAKING_STEPS` steps of ``dt`` (s)."""
    if not math.isfinite(a_max):
        return None
    rate = a_max * dt  # m/s lost per step; 0 when the product underflows (1e-200 · 1e-200)
    steps = v_max / rate if rate > 0 else math.inf
    if steps <= MAX_BRAKING_STEPS:
        return None
    return (
        f"braking from v_max {v_max:g} m/s would take {steps:.3g} steps of dt {dt:g} s, "
        f"at most {MAX_BRAKING_STEPS}: give at least {v_max / (MAX_BRAKING_STEPS * dt):.3g} "
        f"m/s², got {a_max:g}"
    )


@dataclass(frozen=True)
class Kinematics:
    """A robot's kinematic model and the limits that come with it (the linear ones,
    ``v_max`` and ``a_max``, are the :class:`~safezone.types.RobotSpec`'s).

    Attributes
    ----------
    model
        ``"holonomic"`` (the default), ``"diff-drive"`` or ``"car-like"``.
    v_min
        Lowest forward speed, m/s (``-v_max ≤ v_min ≤ 0``; negative: it may reverse).
        None: 0 for ``diff-drive`` (forward only), ``-v_max`` for ``car-like`` (a car
        reverses to turn in a dead end).
    omega_max
        Largest turn rate, rad/s (``inf``: none).
    alpha_max
        Largest angular acceleration, rad/s² (``inf``: none); ``diff-drive`` only (a
        car-like robot's turn rate follows its speed).
    min_turning_radius
        ``car-like``: the smallest radius of a turn, m (> 0).
    wheelbase
        ``car-like``: the distance between the axles, m (for the record and for
        :meth:`car_like`'s steering angle; the motion depends on ``min_turning_radius``).
    """

    model: str = "holonomic"
    v_min: float | None = None
    omega_max: float = math.inf
    alpha_max: float = math.inf
    min_turning_radius: float = 0.0
    wheelbase: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ParameterError(
                f"kinematics.model: unknown {self.model!r}; valid: {', '.join(MODELS)}"
            )
        for name in ("omega_max", "alpha_max"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or math.isnan(v) or v <= 0:
                raise ParameterError(f"kinematics.{name}: must be > 0 (inf: none), got {v!r}")
        if self.v_min is not None and not (
            isinstance(self.v_min, int | float) and math.isfinite(self.v_min) and self.v_min <= 0
        ):
            raise ParameterError(f"kinematics.v_min: must be <= 0 m/s, got {self.v_min!r}")
        for name in ("min_turning_radius", "wheelbase"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ParameterError(f"kinematics.{name}: must be >= 0 m, got {v!r}")
        if self.model == "car-like" and self.min_turning_radius <= 0:
            raise ParameterError(
                "kinematics.min_turning_radius: a car-like robot needs one > 0 m "
                f"(or wheelbase and max_steering), got {self.min_turning_radius!r}"
            )
        if self.model != "diff-drive" and math.isfinite(self.alpha_max):
            raise ParameterError(
                f"kinematics.alpha_max: only for diff-drive, not {self.model} "
                f"(got {self.alpha_max!r})"
            )

    @classmethod
    def car_like(
        cls,
        wheelbase: float,
        max_steering: float | None = None,
        min_turning_radius: float | None = None,
        v_min: float | None = None,
        omega_max: float = math.inf,
    ) -> Kinematics:
        """A car-like robot from its wheelbase (m) and either its maximum steering angle
        (rad, in (0, π/2)) or its minimum turning radius (m)."""
        if (max_steering is None) == (min_turning_radius is None):
            raise ParameterError(
                "kinematics: give exactly one of max_steering (rad) or min_turning_radius (m)"
            )
        if max_steering is not None:
            if not (isinstance(max_steering, int | float) and 0 < max_steering < math.pi / 2):
                raise ParameterError(
                    f"kinematics.max_steering: must be in (0, π/2) rad, got {max_steering!r}"
                )
            if not (isinstance(wheelbase, int | float) and math.isfinite(wheelbase)) or (
                wheelbase <= 0
            ):
                raise ParameterError(f"kinematics.wheelbase: must be > 0 m, got {wheelbase!r}")
            min_turning_radius = wheelbase / math.tan(max_steering)
        assert min_turning_radius is not None
        return cls(
            "car-like",
            v_min=v_min,
            omega_max=omega_max,
            min_turning_radius=float(min_turning_radius),
            wheelbase=float(wheelbase),
        )

    @property
    def holonomic(self) -> bool:
        """Whether the robot moves in any direction at once (commanded in ``(vx, vy)``)."""
        return self.model == "holonomic"

    @property
    def turns_in_place(self) -> bool:
        """Whether it can turn without moving (holonomic robots have no heading to turn)."""
        return self.model != "car-like"

    def lowest_speed(self, v_max: float) -> float:
        """``v_min`` resolved (m/s): see the attribute."""
        if self.v_min is not None:
            return max(float(self.v_min), -float(v_max))
        return -float(v_max) if self.model == "car-like" else 0.0

    def to_dict(self) -> dict[str, Any]:
        """The fields that differ from the defaults (JSON-able; infinities left out)."""
        out = {k: v for k, v in asdict(self).items() if v != getattr(HOLONOMIC, k)}
        return {"model": self.model, **out}


#: The default: a robot that moves in any direction.
HOLONOMIC = Kinematics()


def kinematics_from(value: Kinematics | str | dict[str, Any] | None) -> Kinematics:
    """A :class:`Kinematics` from itself, a model name, or a mapping of its fields (a car's
    ``max_steering`` with its ``wheelbase`` allowed in place of ``min_turning_radius``).

    Raises
    ------
    ParameterError
        Naming the field and the value.
    """
    if value is None:
        return HOLONOMIC
    if isinstance(value, Kinematics):
        return value
    if isinstance(value, str):
        if value == "car-like":
            raise ParameterError(
                "kinematics: a car-like robot needs min_turning_radius (or wheelbase and "
                "max_steering): give a mapping, e.g. {model: car-like, wheelbase: 0.5, "
                "min_turning_radius: 1.0}"
            )
        return Kinematics(value)
    if not isinstance(value, dict):
        raise ParameterError(
            f"kinematics: a model name or a mapping of its fields, got {value!r:.80}"
        )
    fields = dict(value)
    model = fields.pop("model", "holonomic")
    for k, v in fields.items():
        if v is not None and (not isinstance(v, int | float) or isinstance(v, bool)):
            raise ParameterError(f"kinematics.{k}: must be a number, got {v!r:.80}")
    valid = {"v_min", "omega_max", "alpha_max", "min_turning_radius", "wheelbase"}
    if model == "car-like" and "max_steering" in fields:
        fields.setdefault("wheelbase", 0.0)
        return Kinematics.car_like(**fields)
    unknown = sorted(set(fields) - valid)
    if unknown:
        raise ParameterError(
            f"kinematics: unknown field{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(map(repr, unknown))}; valid: model, {', '.join(sorted(valid))}"
            + (", max_steering (car-like)" if model == "car-like" else "")
        )
    if not isinstance(model, str):
        raise ParameterError(f"kinematics.model: a name, got {model!r:.80}")
    return Kinematics(model, **{k: float(v) if v is not None else None for k, v in fields.items()})


def limit_twists(
    kin: Kinematics,
    desired: FloatArray,
    current: FloatArray,
    v_max: float,
    a_max: float,
    dt: float,
) -> FloatArray:
    """The executable twists ``(N, 2)`` nearest each ``desired`` ``(v, ω)`` from the
    ``current`` ones (m/s, rad/s), within every limit of ``kin`` over one step ``dt`` (s).

    Each component is clipped to the interval its limits allow (the speed first; a car's
    turn rate then to ``|v| / R_min`` of the speed chosen).
    """
    desired = np.asarray(desired, dtype=float).reshape(-1, 2)
    current = np.broadcast_to(np.asarray(current, dtype=float).reshape(-1, 2), desired.shape)
    v = _clip_rate(desired[:, 0], current[:, 0], kin.lowest_speed(v_max), float(v_max), a_max * dt)
    if kin.model == "car-like":
        w = np.clip(desired[:, 1], -kin.omega_max, kin.omega_max)
        bound = np.abs(v) / kin.min_turning_radius
        w = np.clip(w, -bound, bound)
    else:
        w = _clip_rate(
            desired[:, 1], current[:, 1], -kin.omega_max, kin.omega_max, kin.alpha_max * dt
        )
    return np.column_stack([v, w])


def _clip_rate(x: FloatArray, x0: FloatArray, lo: float, hi: float, step: float) -> FloatArray:
    """``x`` clipped to ``[lo, hi]`` and to within ``step`` of ``x0``; where both cannot hold
    (``x0`` outside ``[lo, hi]`` by more than ``step``), ``x0`` moved ``step`` toward it."""
    if not math.isfinite(step):
        return np.clip(x, lo, hi)
    a = np.maximum(lo, x0 - step)
    b = np.minimum(hi, x0 + step)
    out = np.minimum(np.maximum(x, a), b)
    return np.where(a > b, np.where(x0 > hi, x0 - step, x0 + step), out)


def braking_twists(
    kin: Kinematics, first: FloatArray, v_max: float, a_max: float, dt: float
) -> FloatArray:
    """Twists ``(M, n, 2)`` of executing each ``first[m]`` for one step and then braking as
    the simulator does with zero commands (``(0, 0)`` through :func:`limit_twists`), zero
    once stopped. ``n`` covers the longest stop of the robot's limits (1 + the steps to
    stop from ``v_max`` and from ``omega_max``; 1 with unlimited accelerations)."""
    first = np.asarray(first, dtype=float).reshape(-1, 2)
    n = 0
    if math.isfinite(a_max):
        n = max(n, math.ceil(max(v_max, -kin.lowest_speed(v_max)) / (a_max * dt) - 1e-12))
    if kin.model == "diff-drive" and math.isfinite(kin.alpha_max):
        top = kin.omega_max if math.isfinite(kin.omega_max) else float(np.abs(first[:, 1]).max())
        n = max(n, math.ceil(top / (kin.alpha_max * dt) - 1e-12))
    out = np.zeros((len(first), 1 + n + (1 if n else 0), 2))
    out[:, 0] = first
    zero = np.zeros_like(first)
    for j in range(1, out.shape[1]):
        out[:, j] = limit_twists(kin, zero, out[:, j - 1], v_max, a_max, dt)
    return out
