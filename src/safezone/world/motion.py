"""Motion models of objects (MODEL.md §2).

Deterministic models are pure functions of time, so a position is exact at any instant.
The random mover is the paper's generative model: each step the heading changes by a
truncated-normal error on ``[-π, π)``, the speed is the nominal speed plus a truncated-normal
error on ``[-v, ∞)``, and after a stop the heading is uniform on ``[0, 2π)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from safezone.prediction.errors import sample_truncated_normal
from safezone.types import ObjectKind

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class MotionState:
    """State of a moving object at a step boundary.

    Attributes
    ----------
    position
        Position of the body-frame origin, m.
    heading
        Direction of the last step's motion, rad in [0, 2π).
    speed
        Speed of the last step, m/s.
    stop_left
        Steps of a stop still to come (random mover).
    present
        Whether the object is in the scene (a replayed pedestrian enters and leaves it);
        an absent object is neither seen nor hit.
    """

    position: FloatArray
    heading: float = 0.0
    speed: float = 0.0
    stop_left: int = 0
    present: bool = True


class MotionModel(Protocol):
    """How one object moves."""

    kind: ObjectKind

    def initial(self, position: FloatArray) -> MotionState:
        """State at time 0 for an object placed at ``position`` (m)."""
        ...

    def advance(
        self,
        state: MotionState,
        t: float,
        dt: float,
        rng: np.random.Generator,
        blocked: Callable[[FloatArray], bool],
    ) -> MotionState:
        """State at ``t + dt`` from the state at ``t`` (s); ``blocked(p)`` tells walls."""
        ...


def _moved(state: MotionState, new_pos: FloatArray, dt: float) -> MotionState:
    d = new_pos - state.position
    speed = float(np.hypot(d[0], d[1])) / dt
    heading = float(np.arctan2(d[1], d[0]) % (2 * np.pi)) if speed > 0 else state.heading
    return MotionState(position=new_pos, heading=heading, speed=speed)


@dataclass(frozen=True)
class Static:
    """Never moves."""

    kind: ObjectKind = field(default=ObjectKind.STATIC, init=False)

    def initial(self, position: FloatArray) -> MotionState:
        """See :class:`MotionModel`."""
        return MotionState(position=np.asarray(position, dtype=float))

    def advance(self, state, t, dt, rng, blocked):  # type: ignore[no-untyped-def]
        """See :class:`MotionModel`."""
        return replace(state, speed=0.0)


@dataclass(frozen=True)
class _TimeFunction:
    """Base of deterministic models: the position is a function of time."""

    kind: ObjectKind = field(default=ObjectKind.DETERMINISTIC, init=False)

    def offset(self, t: float) -> FloatArray:  # pragma: no cover - abstract
        """Displacement from the initial position at time ``t`` (s), m."""
        raise NotImplementedError

    def initial(self, position: FloatArray) -> MotionState:
        """See :class:`MotionModel`: at rest or moving with its current (observable) velocity."""
        return self._current(np.asarray(position, dtype=float) + self.offset(0.0))

    def _current(self, p0: FloatArray) -> MotionState:
        eps = 1e-6
        v = (self.offset(eps) - self.offset(0.0)) / eps
        speed = float(np.hypot(v[0], v[1]))
        heading = float(np.arctan2(v[1], v[0]) % (2 * np.pi)) if speed > 1e-9 else 0.0
        return MotionState(position=p0, heading=heading, speed=speed if speed > 1e-9 else 0.0)

    def advance(self, state, t, dt, rng, blocked):  # type: ignore[no-untyped-def]
        """See :class:`MotionModel`."""
        origin = state.position - self.offset(t)
        return _moved(state, origin + self.offset(t + dt), dt)


@dataclass(frozen=True)
class ConstantVelocity(_TimeFunction):
    """Moves with a constant velocity ``velocity`` (m/s), through walls if told to."""

    velocity: tuple[float, float] = (0.0, 0.0)

    def offset(self, t: float) -> FloatArray:
        """See :class:`_TimeFunction`."""
        return np.asarray(self.velocity, dtype=float) * t


def polyline_point(points: FloatArray, s: float) -> FloatArray:
    """Point at arclength ``s`` (m) along an open polyline."""
    seg = np.diff(points, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s = float(np.clip(s, 0.0, cum[-1]))
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1))
    f = 0.0 if lengths[i] == 0 else (s - cum[i]) / lengths[i]
    return points[i] + f * seg[i]


@dataclass(frozen=True)
class Waypoints(_TimeFunction):
    """Moves at constant ``speed`` (m/s) along waypoints (m), looping or back and forth.

    The object starts at the first waypoint; its scenario position is ignored.
    """

    points: tuple[tuple[float, float], ...] = ()
    speed: float = 1.0
    back_and_forth: bool = False

    def _path(self) -> FloatArray:
        pts = np.asarray(self.points, dtype=float)
        if not self.back_and_forth:
            pts = np.vstack([pts, pts[:1]])
        return pts

    def offset(self, t: float) -> FloatArray:
        """See :class:`_TimeFunction`."""
        pts = self._path()
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        if length == 0:
            return pts[0] * 0
        s = self.speed * t
        if self.back_and_forth:
            s = s % (2 * length)
            s = s if s <= length else 2 * length - s
        else:
            s = s % length
        return polyline_point(pts, s) - pts[0]

    def initial(self, position: FloatArray) -> MotionState:
        """See :class:`MotionModel`: the object starts at the first waypoint."""
        return self._current(np.asarray(self.points[0], dtype=float))


@dataclass(frozen=True)
class Door(_TimeFunction):
    """A sliding door panel that opens and closes on a periodic schedule.

    Within each ``period`` (s), starting at ``phase`` (s): closed for ``closed_time`` s,
    sliding by ``open_offset`` (m) at ``speed`` (m/s), open for ``open_time`` s, sliding back.
    """

    open_offset: tuple[float, float] = (1.0, 0.0)
    closed_time: float = 5.0
    open_time: float = 5.0
    speed: float = 0.5
    phase: float = 0.0

    @property
    def travel(self) -> float:
        """How far the panel slides between closed and open, m."""
        return float(np.hypot(*self.open_offset))

    @property
    def travel_time(self) -> float:
        """Time to slide fully open or closed, s."""
        return self.travel / self.speed

    @property
    def period(self) -> float:
        """Length of one schedule cycle, s."""
        return self.closed_time + self.open_time + 2 * self.travel_time

    def openness(self, t: float) -> float:
        """Fraction open in [0, 1] at time ``t`` (s)."""
        u = (t + self.phase) % self.period
        tt = self.travel_time
        if u < self.closed_time:
            return 0.0
        u -= self.closed_time
        if u < tt:
            return u / tt
        u -= tt
        if u < self.open_time:
            return 1.0
        return max(0.0, 1.0 - (u - self.open_time) / tt)

    def offset(self, t: float) -> FloatArray:
        """See :class:`_TimeFunction`."""
        return np.asarray(self.open_offset, dtype=float) * (self.openness(t) - self.openness(0.0))


@dataclass(frozen=True)
class RandomMover:
    """The paper's non-deterministic mover (MODEL.md §2).

    Attributes
    ----------
    speed
        Nominal (expected) speed ``v``, m/s.
    heading
        Initial heading, rad.
    sigma_v
        Standard deviation of the speed error, m/s (0: exact speed).
    sigma_d
        Standard deviation of the heading error, rad (0: straight line).
    p_stop
        Probability per step of starting a stop.
    stop_steps
        Length of a stop, steps.
    """

    speed: float = 1.0
    heading: float = 0.0
    sigma_v: float = 0.1
    sigma_d: float = 0.3
    p_stop: float = 0.0
    stop_steps: int = 4
    kind: ObjectKind = field(default=ObjectKind.NONDETERMINISTIC, init=False)

    def initial(self, position: FloatArray) -> MotionState:
        """See :class:`MotionModel`."""
        return MotionState(
            position=np.asarray(position, dtype=float),
            heading=float(self.heading % (2 * np.pi)),
            speed=self.speed,
        )

    def speed_error(self, rng: np.random.Generator, size: int | None = None) -> FloatArray:
        """Samples of Δv ~ N(0, σ_v²) truncated to [−v, ∞), m/s."""
        if self.sigma_v == 0:
            return np.zeros(() if size is None else size)
        return sample_truncated_normal(rng, self.sigma_v, -self.speed, np.inf, size)

    def heading_error(self, rng: np.random.Generator, size: int | None = None) -> FloatArray:
        """Samples of Δθ ~ N(0, σ_d²) truncated to [−π, π), rad."""
        if self.sigma_d == 0:
            return np.zeros(() if size is None else size)
        return sample_truncated_normal(rng, self.sigma_d, -np.pi, np.pi, size)

    def advance(self, state, t, dt, rng, blocked):  # type: ignore[no-untyped-def]
        """See :class:`MotionModel`."""
        if state.stop_left > 0:
            return replace(state, speed=0.0, stop_left=state.stop_left - 1)
        if self.p_stop > 0 and rng.random() < self.p_stop:
            return replace(state, speed=0.0, stop_left=max(self.stop_steps - 1, 0))
        if state.speed == 0.0:
            heading = float(rng.uniform(0.0, 2 * np.pi))
        else:
            heading = float((state.heading + float(self.heading_error(rng))) % (2 * np.pi))
        speed = max(0.0, self.speed + float(self.speed_error(rng)))
        new = state.position + speed * dt * np.array([np.cos(heading), np.sin(heading)])
        if blocked(new):
            # Blocked by a wall or the map's edge: the mover stops for this step, so its
            # next heading is uniform (the paper's rule after a stop).
            return replace(state, heading=heading, speed=0.0)
        return MotionState(position=new, heading=heading, speed=speed)


@dataclass(frozen=True)
class Trajectory:
    """Replays a recorded or precomputed trajectory, linearly interpolated in time.

    Used for real pedestrians (samples every 0.4 s) and for crowds whose motion does not
    depend on the robot (humans that ignore it, as in CrowdNav), so that their motion can
    be computed once when the episode is generated.

    Attributes
    ----------
    times
        Strictly increasing sample times, s.
    points
        Positions at ``times``, m.
    absent_outside
        Outside ``[times[0], times[-1]]`` the object is absent (True) or holds its first
        or last position (False).
    kind
        What it is to a planner with perfect perception (people: non-deterministic).
    """

    times: tuple[float, ...] = ()
    points: tuple[tuple[float, float], ...] = ()
    absent_outside: bool = True
    kind: ObjectKind = ObjectKind.NONDETERMINISTIC

    def __post_init__(self) -> None:
        # The samples as arrays, once (``at`` runs every step for every replayed object).
        object.__setattr__(self, "_t", np.asarray(self.times, dtype=float))
        object.__setattr__(self, "_xy", np.asarray(self.points, dtype=float).reshape(-1, 2))

    def at(self, t: float) -> tuple[FloatArray, bool]:
        """Position (m) at time ``t`` (s) and whether the object is present."""
        ts: FloatArray = self._t  # type: ignore[attr-defined]
        pts: FloatArray = self._xy  # type: ignore[attr-defined]
        present = bool(ts[0] - 1e-9 <= t <= ts[-1] + 1e-9) or not self.absent_outside
        x = float(np.interp(t, ts, pts[:, 0]))
        y = float(np.interp(t, ts, pts[:, 1]))
        return np.array([x, y]), present

    def initial(self, position: FloatArray) -> MotionState:
        """See :class:`MotionModel`: the object starts on its trajectory at time 0, with the
        velocity it had just before (at rest if its trajectory starts at 0): what an
        observer has seen, never its future."""
        p, present = self.at(0.0)
        q, _ = self.at(-1e-6)
        v = (p - q) / 1e-6
        speed = float(np.hypot(v[0], v[1]))
        heading = float(np.arctan2(v[1], v[0]) % (2 * np.pi)) if speed > 1e-9 else 0.0
        return MotionState(position=p, heading=heading, speed=speed, present=present)

    def advance(self, state, t, dt, rng, blocked):  # type: ignore[no-untyped-def]
        """See :class:`MotionModel`."""
        p, present = self.at(t + dt)
        moved = _moved(state, p, dt)
        if not (present and state.present):
            moved = replace(moved, speed=0.0, heading=state.heading)
        return replace(moved, present=present)
