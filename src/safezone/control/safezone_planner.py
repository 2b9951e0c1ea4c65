"""``safezone``: the team's planner, the paper's rule made safe over a horizon.

Departures from ``paper`` (each kept because it measured better; see the README table):

* **Space-time zones** (MODEL.md §4 extension): zones ``SZ_{t+k}`` for ``k = 1..H``, the
  object's shape ⊕ ``k·K``. A candidate is admissible only if the robot's own motion toward
  it stays out of ``SZ_{t+k}`` during every step ``k`` of the horizon.
* **Speed as a decision** ("changing the robot's speed is a better way to avoid
  collisions"): each direction is tried at several speeds, and the robot's motion is
  simulated under its acceleration limit, braking to stop at the target.
* **Objective**: the shortest-path length left after the first step, ``|SP(x₁, B)|``
  (the robot replans every step), instead of ``|SP(Q, B)|``: it never crawls to a path
  vertex and stops there; with ``score_step=k``, left after ``k`` steps.
* **Evasion** instead of run-away: when no candidate is admissible, the one (or a stop)
  that keeps the robot out of the zones for the most steps, then the fastest.
* Standing objects' zones grow for at most ``standing_growth`` steps (a person who stands
  still near the goal would otherwise seal the way as ``k`` grows).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.control.base import register, unique_points
from safezone.control.candidates import BudgetExceeded, lazy_argmin, ray_candidates
from safezone.control.lookahead import CELLS_PER_STEP, TerminalTiles, TimeToGoal
from safezone.control.shield import PassiveSafetyShield
from safezone.control.zone_planner import ZonePlannerBase
from safezone.errors import SafezoneError
from safezone.geometry.shapes import max_radius, point_segment_distance
from safezone.geometry.visibility import GoalDistances, VisibilityGraph
from safezone.kinematics import integrate, track, world_velocity, wrap
from safezone.planning.grid_geodesic import GridGoalDistances, ViaCorner
from safezone.prediction.conformal import ConformalCalibrator, motion_class
from safezone.prediction.errors import speed_bound
from safezone.prediction.predictors import Forecast
from safezone.safezones.builder import SafeZoneBuilder, ZoneSet, seen_moving
from safezone.types import Decision, DecisionMode, ObjectKind, Observation, StaticMap
from safezone.world.speed_limits import ISO_13855_APPROACH_SPEED
from safezone.world.world import map_walls

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The default ``turn_score_step`` (see :class:`SafeZonePlanner`).
TURN_SCORE_STEP = 4
#: The default ``score_step`` (see :class:`SafeZonePlanner`).
SCORE_STEP = 1
#: The default ``turn_horizon`` (see :class:`SafeZonePlanner`).
TURN_HORIZON = 16
#: ``person_margin`` of a robot that turns on the spot by default, m (see the parameter).
TURN_PERSON_MARGIN = 0.3
#: The default ``speeds`` (see :class:`SafeZonePlanner`).
SPEEDS = (1.0, 0.6, 0.3)
#: Within this of the goal (m) a robot with a heading owes no turn (the scenarios' goal
#: tolerance).
ARRIVED = 0.1
#: Halvings of the creep's speed cap (see :meth:`SafeZonePlanner._creep`): to within
#: 0.3·v_max/64.
CREEP_STEPS = 6
#: A robot that turns on the spot also tries each target turning first, moving once its
#: heading is within this of the way there, rad.
TURN_FIRST = 0.3


@register(
    "safezone",
    "space-time safe zones over a horizon, speed choice under a_max, evasion; shielded",
    shield=True,
)
class SafeZonePlanner(ZonePlannerBase):
    """The improved planner.

    Parameters
    ----------
    horizon
        Steps ``H`` of the space-time check.
    speeds
        Speed levels tried, as fractions of ``v_max``.
    standing_growth
        Steps a standing object's zone keeps growing (None: always).
    wary_steps
        A person who has stood still this many observed steps is standing, no longer
        "paused" (None: paused forever); see :class:`SafeZoneBuilder`.
    calibrate
        Calibrated zones (:mod:`safezone.prediction.conformal`): each person's zone at
        step ``k`` is the disc of a radius learnt online, by adaptive conformal
        prediction from every person's observed prediction errors, to hold the true
        position with probability ``p``; a person's zones are the sectors until their class
        has enough scores.
    calibration_gamma
        The step size of each person's adaptive level.
    turn_horizon
        The horizon (steps) for a robot with a heading, in place of ``horizon``: it needs
        longer to get out of anyone's way (measured with diff-drive on episodes 40–69 of
        ``crowdnav-circle``, where the failures were: 8 steps fail often; 12 steps 23
        successes, 6 timeouts, 1 collision (not at fault), 13.5 s; 16 steps 28 successes,
        2 timeouts, 15.2 s).
    person_margin
        Clearance kept from people who walk (non-deterministic objects seen moving within
        their last ``wary_steps`` observed steps), m: their zones are those of their shape
        grown by this; a person who has stood longer (at their destination, say), or has not
        been seen moving at all, keeps their own zone, so that the robot may pass them as
        close as before. None (the default): :data:`TURN_PERSON_MARGIN` (0.3 m) for a
        differential-drive robot, 0 for a holonomic or a car-like one. With the shield, a
        robot standing inside a person's reach cannot drive off, so a person who walks into
        it ends the episode (not at fault): a margin keeps it far enough to get out of the
        way, and a robot that must turn before it can leave needs it most (differential
        drive, perfect perception, ``crowdnav-circle`` episodes 0-199: 0.915 successes
        without, 0.940 with 0.1 m, 0.955 with 0.2 m, 0.960 with 0.3 m, 0.935 with 0.4 m;
        ``crowd-20`` episodes 0-99: 0.87, 0.86, 0.87, 0.91, 0.88). A car, whose failures
        there are stalls (no one walked into it on the circle, 3 on ``crowd-20``), only
        stalls more (episodes 0-99 with 0.3 m: ``crowdnav-circle`` 0.90 -> 0.80, twice the
        timeouts; ``crowd-20`` 0.80 -> 0.70). Where people avoid the robot it only costs; see
        the README.
    turn_speeds
        The speed levels for a robot with a heading, in place of ``speeds``; None (the
        default): ``speeds``. ``(1.0, 0.6, 0.3, 0.1)`` lets a robot that brakes slowly
        creep on beside a person who stands, where the shield passes no faster first
        step (from rest at ``a_max`` = 1 m/s² the 0.3 level's is already 0.25 m/s). It
        trades (measured with ``creep`` off): with diff-drive (``a_max`` 1 m/s², perfect
        perception) ``crowdnav-circle``
        (500 episodes) 0.878 -> 0.928 successes (timeouts 34 -> 13) in 14.05 -> 14.31 s,
        but past a person standing 0.4-0.8 m beside the robot's start it creeps at 0.1
        m/s where the three levels drive on at about 0.24 m/s (4 m in 13.1-19.0 s
        instead of 8.6-11.2 s; ``benchmarks/standing_person.py``); see the README.
    annular
        Zones that leave behind where a moving object surely no longer is: each step's zone
        holds the object's positions during that step only, under the speed band
        ``[v_lo, v_hi]`` at confidence ``p``
        (:func:`~safezone.prediction.errors.speed_lower_bound`; a deterministic mover's
        known step), rather than everything from where it is now (``shape ⊕ k·K``, the
        sector from the origin). Off by default: measured with the shield, perfect
        perception, the same episodes, ``crowd-20`` (100) 24.80 -> 23.40 s,
        ``crowdnav-circle`` (100) 11.12 -> 11.08 s and ``paper-world`` (100) 0.79 -> 0.84
        successes, ``runaway`` the same, but ``pedestrians`` (100) 0.93 -> 0.89
        successes (UNIV 0.85 -> 0.79, HOTEL 0.97 -> 0.91: real people slow down and turn,
        and a robot that passes close behind them is walked into more often); see the
        README.
    creep
        For a robot with a heading: where the best admissible motion only turns it on the
        spot (the stall beside a person who stands, when even the lowest level's first
        step fails the shield), or, for a car, which cannot turn on the spot, where it
        is slower than the lowest level (its stall: a crawl on tight arcs), creep along
        the way on at the fastest speed below the lowest level that the shield passes
        (bisection, :data:`CREEP_STEPS` halvings), if that motion is admissible and
        scores better. Unlike a creep level in ``turn_speeds`` it is tried only there, so
        it does not slow a robot that could drive on. On by default (measured with
        differential drive, ``a_max`` 1 m/s²: ``crowdnav-circle`` (500) 0.878 -> 0.900,
        ``crowd-20`` (100) 0.85 -> 0.87, ``maps`` the same, past a standing person the
        same times in 10 of 12 placements; with a car, wheelbase 0.5 m, turning radius
        1 m, ``a_max`` 1 m/s², the crawl taken as its stall: ``crowdnav-circle`` (100)
        0.81 -> 0.90, ``crowd-20`` (100) 0.72 -> 0.80, ``maps`` the same; see the README's
        kinematics section). A holonomic robot never turns on the spot: no change.
    gentle_turns
        For a robot that turns on the spot with a finite ``alpha_max``: every target tried
        turned to first is also tried turning *gently*, no faster than it can stop turning
        within one step (``alpha_max·dt``). A turn counts as motion for the shield, so
        beside a person nearer than a faster turn's braking allows, the gentle turn is the
        only way to face a way out; without it the robot stood, or turned to and fro from
        step to step, among people standing at their goals. On by default (measured with
        differential drive, ``a_max`` 1 m/s², perfect perception: ``crowdnav-circle`` (500)
        0.900 -> 0.916 successes, timeouts 23 -> 16, in 14.19 -> 14.38 s; ``crowd-20``
        (100) 0.87 -> 0.88; ``maps`` (20) all reached, path / geodesic 0.995 -> 0.993;
        past a standing person the same times in 11 of 12 placements; see the README's
        kinematics section). A holonomic robot never turns on the spot: no change.
    lookahead
        Steps ``T`` of the time-aware value (:mod:`safezone.control.lookahead`); 0 (the
        default): off. When on, each admissible motion is scored by ``|SP(x₁, B)|`` plus
        ``lookahead_weight`` times the delay (m, at ``v_max``) that objects walking on at
        their observed velocities would cost the quickest way to the goal from ``x₁``
        over the next ``T`` steps: where the first step that looks best leads into
        someone's way, a step aside or a wait ranks first. It ranks only; what is
        admissible is unchanged. Measured with the shield, perfect perception, the same
        episodes (``lookahead=16``): ``crowdnav-circle`` (500) 0.990 -> 0.994 successes
        in 11.13 -> 10.93 s, ``crowd-20`` (100) 24.80 -> 23.61 s, ``pedestrians`` (100)
        0.93 -> 0.98 (UNIV 0.85 -> 0.94) in 12.89 -> 13.86 s, ``paper-world`` 0.79 ->
        0.81, ``runaway`` 0.97 both (7.04 -> 7.27 s), ``default`` 0.89 -> 0.88 in 19.49
        -> 18.69 s. Off by default: about 1.7× the median step and 0.1 s on the first
        step of a map with walls would cost issue 16's latency goals, and every table
        would have to be rerun with it (see the README).
    lookahead_margin
        Clearance the lookahead keeps from each moving object's disc (its shape's
        circumscribed one grown by the robot's), m; from one that stands at most
        :data:`~safezone.control.lookahead.STANDING_MARGIN` (a wide berth of someone who
        stands by the goal kept the robot from it: 8 timeouts in 100 ``crowd-20``
        episodes). 0.4 by default: the robot keeps out of where people are walking, and
        fewer walk into it (measured with ``lookahead=16``, against 0.1: ``pedestrians``
        0.93 -> 0.98 successes, UNIV 0.82 -> 0.94, in 12.71 -> 13.86 s; ``default``
        0.85 -> 0.88; ``crowdnav-circle`` 0.988 -> 0.994). With ``lookahead_weight=1``,
        ``annular`` zones and ``p=0.6``, 0.2 m is the fastest measured: ``crowdnav-circle``
        (500) 0.996 in 10.33 s, ``crowd-20`` (100) 22.23 s (0.1 and 0.3 m: 22.47 s),
        ``pedestrians`` 0.93, ``paper-world`` 0.78 (see the README).
    lookahead_standing_margin
        Clearance the lookahead keeps from one that stands (m) where it leaves
        :data:`~safezone.control.lookahead.GOAL_PASSAGE` of a way to the goal (less
        nearer the goal; never below the floor above). 0, the default: the floor alone.
        Among real people, who stand in groups, the robot that passes them at the floor
        is boxed in when someone walks up: the shield holds it still beside people who
        may start at their scene's speed bound, and the walker walks into it (see the
        README for what 0.6 m gains).
    lookahead_weight
        The weight of the lookahead's delay against ``|SP(x₁, B)|`` (measured on
        ``crowdnav-circle``, 500 episodes, ``lookahead=24`` and 16: 1, the time to the
        goal alone, 11.60 s; 0.5, the default, 11.02 and 10.95 s; 0.3 at 16: 11.01 s,
        with ``lookahead_margin`` 0.1 then; with the margin at 0.4, the first 100
        episodes: 0.5 11.01 s, 1 10.79 s, 2 11.52 s; with ``annular`` zones, 0.5 10.96 s,
        1 10.68 s, 1.5 11.00 s; see the README).
    corner_guided
        On a grid map (a large map, or one built from lidar), rank the next positions by
        their way to the goal through the next corner of the way where they see it
        (:class:`~safezone.planning.grid_geodesic.ViaCorner`) rather than by the grid
        field alone, whose error depends on the direction and bends the robot's path
        toward the grid's; the bend is a candidate in place of the cell centre near it.
        On by default (measured: path / exact geodesic on the 512 × 512 maps 1.020-1.024
        -> 1.004-1.007 at the median; under lidar, ``default`` 72 -> 76 successes of 100
        and lak303d's paths 1.070 -> 1.038 of the shortest, for 1-5 ms more a step at the
        median); no change on an exact map (see the README).
    score_step
        A holonomic robot's motions are scored where each has taken it after this many
        steps, ``|SP(x_k, B)|``; 1 (the default) is the rule above, ``|SP(x₁, B)|``.
        Scored a few steps on, a first step that leads only to a stop ranks below one
        whose motion goes on: beside people the robot keeps the moves that stay open
        (round them, back off) rather than edging forward into a stop where a person who
        does not look walks into it. Measured with the shield, perfect perception, the
        same episodes (``score_step=3``): ``default`` (100 seeds) 0.89 -> 0.92 successes
        in 19.49 -> 19.30 s (``score_step=4``: 0.93 in 19.74 s), under lidar 0.77 ->
        0.80 in 25.15 -> 26.24 s, ``paper-world`` 0.79 -> 0.84 in 21.78 -> 23.15 s,
        ``crowdnav-circle`` 1.000 in 11.12 s both, ``crowd-20`` 24.80 -> 24.98 s,
        ``pedestrians`` 0.93 -> 0.92 (a timeout), ``runaway`` the same (100 episodes
        each); but ``default`` seed 0 under lidar 25.31 -> 35.46 s. With
        ``lookahead=16`` as well: ``default`` 0.94 in 18.86 s, ``paper-world`` 0.87,
        ``crowdnav-circle`` 10.70 s, ``crowd-20`` 23.69 s, ``pedestrians`` 0.95, under
        lidar 0.77 in 25.66 s. Off by default (see the README).
    turn_score_step
        A robot with a heading (non-holonomic) is scored where its motion toward ``Q``
        has taken it after this many steps, with the turn it still needs there (a robot
        that must turn first makes no progress in one step; measured on
        ``crowdnav-circle`` with diff-drive: 1 step stalls at a standing object, 2 steps
        13.9 s with a timeout in 10 episodes, 4 steps 14.6 s, 8 steps 16.4 s).
    **kwargs
        See :class:`~safezone.control.zone_planner.ZonePlannerBase`.
    """

    name = "safezone"

    def __init__(
        self,
        horizon: int = 8,
        speeds: tuple[float, ...] = SPEEDS,
        standing_growth: int | None = 2,
        wary_steps: int | None = 7,
        calibrate: bool = False,
        calibration_gamma: float = 0.01,
        turn_score_step: int = TURN_SCORE_STEP,
        turn_horizon: int = TURN_HORIZON,
        person_margin: float | None = None,
        turn_speeds: tuple[float, ...] | None = None,
        annular: bool = False,
        creep: bool = True,
        lookahead: int = 0,
        lookahead_margin: float = 0.4,
        lookahead_weight: float = 0.5,
        lookahead_standing_margin: float = 0.0,
        corner_guided: bool = True,
        gentle_turns: bool = True,
        score_step: int = SCORE_STEP,
        **kwargs: Any,
    ):
        self.annular = bool(annular)
        self.gentle_turns = bool(gentle_turns)
        self.corner_guided = bool(corner_guided)
        self.creep = bool(creep)
        if isinstance(lookahead, bool) or not isinstance(lookahead, int) or lookahead < 0:
            raise SafezoneError(
                f"safezone: lookahead must be an integer >= 0 (steps; 0: off), got {lookahead!r}"
            )
        for name, value in (
            ("lookahead_margin", lookahead_margin),
            ("lookahead_weight", lookahead_weight),
            ("lookahead_standing_margin", lookahead_standing_margin),
        ):
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not (0 <= value < np.inf)
            ):
                raise SafezoneError(f"safezone: {name} must be a finite number >= 0, got {value!r}")
        self.lookahead = int(lookahead)
        self.lookahead_margin = float(lookahead_margin)
        self.lookahead_weight = float(lookahead_weight)
        self.lookahead_standing_margin = float(lookahead_standing_margin)
        kwargs.setdefault("n_directions", 48)
        kwargs.setdefault("samples", 3)
        # The last observed velocity predicts a random walk best (measured: window 1 gave
        # 40/40 on the default scene where the 4-step moving average collided in 2/40).
        kwargs.setdefault("window", 1)
        # Each object's spreads from its own one-step residuals over the 7 steps the
        # perception keeps, the floors (0.1 m/s, 0.2 rad) a prior worth 8 residuals: a
        # person seen walking straight gets a narrower zone, the paper's random mover its
        # own wide one, a track just begun the floors. Measured against the floors alone,
        # shielded, perfect perception, the same episodes: crowdnav-circle (500) 11.39 ->
        # 11.13 s, crowd-20 24.92 -> 24.80 s, paper-world 0.77 -> 0.79, pedestrians 0.92
        # -> 0.93, default 81 -> 89 successes (lidar 63 -> 70), no suite's success lower.
        # A prior of 2 was faster (10.95 s, 24.13 s) but cost UNIV and the robots that
        # brake at 1 m/s² (crowdnav-circle 0.94 -> 0.85); see the README.
        kwargs.setdefault("spread_history", 7)
        kwargs.setdefault("sigma_prior_weight", 8.0)
        super().__init__(**kwargs)
        if horizon < 1:
            raise SafezoneError(f"safezone: horizon must be >= 1, got {horizon}")
        given = [("speeds", speeds)] + (
            [("turn_speeds", turn_speeds)] if turn_speeds is not None else []
        )
        for name, levels in given:
            if not levels or any(not 0 < s <= 1 for s in levels):
                raise SafezoneError(f"safezone: {name} must be fractions in (0, 1], got {levels}")
        self.horizon = int(horizon)
        self.speeds = tuple(float(s) for s in speeds)
        self._base_speeds = self.speeds
        self.turn_speeds = None if turn_speeds is None else tuple(float(s) for s in turn_speeds)
        self.standing_growth = standing_growth
        if wary_steps is not None and int(wary_steps) < 1:
            raise SafezoneError(f"safezone: wary_steps must be >= 1 or None, got {wary_steps}")
        self.wary_steps = None if wary_steps is None else int(wary_steps)
        self.calibrate = bool(calibrate)
        if not 0 < calibration_gamma < 1:
            raise SafezoneError(
                f"safezone: calibration_gamma must be in (0, 1), got {calibration_gamma}"
            )
        self.calibration_gamma = float(calibration_gamma)
        for name, value in (("score_step", score_step), ("turn_score_step", turn_score_step)):
            if (
                isinstance(value, bool)
                or not isinstance(value, int)
                or not (1 <= value <= self.horizon)
            ):
                raise SafezoneError(
                    f"safezone: {name} must be an integer from 1 to horizon "
                    f"({self.horizon}), got {value!r}"
                )
            if self.lookahead and self.lookahead <= value:
                raise SafezoneError(
                    f"safezone: lookahead must exceed {name} ({value}) when on, "
                    f"got {self.lookahead}"
                )
        self.score_step = int(score_step)
        self.turn_score_step = int(turn_score_step)
        if isinstance(turn_horizon, bool) or not isinstance(turn_horizon, int) or turn_horizon < 1:
            raise SafezoneError(
                f"safezone: turn_horizon must be an integer >= 1, got {turn_horizon!r}"
            )
        self.turn_horizon = int(turn_horizon)
        if person_margin is not None and not (
            isinstance(person_margin, int | float)
            and not isinstance(person_margin, bool)
            and 0 <= person_margin < np.inf
        ):
            raise SafezoneError(
                "safezone: person_margin must be a finite number >= 0 m or None, got "
                f"{person_margin!r}"
            )
        #: As given (None: by the robot's kinematics, resolved in :meth:`reset`).
        self.person_margin = None if person_margin is None else float(person_margin)
        self._person_margin = 0.0 if person_margin is None else float(person_margin)
        self._grown_shapes: dict[bytes, FloatArray] = {}
        self._radii: dict[bytes, float] = {}
        self._base_horizon = self.horizon
        self._shield: PassiveSafetyShield | None = None
        #: The map's obstacles, (bounds, version) and its walls (see :meth:`_walls`).
        self._walls_of: tuple[shapely.Geometry, object, shapely.Geometry] | None = None
        self._keep_out_of: tuple[StaticMap, shapely.Geometry | None] | None = None
        self._calib: ConformalCalibrator | None = None
        #: The lookahead's terminal values, with the goal field they are of.
        self._tiles: tuple[Any, TerminalTiles] | None = None
        #: The step's lookahead (None: off this step).
        self._lookahead_value: TimeToGoal | None = None

    def reset(self, goal, static_map, robot, dt, rng=None):  # type: ignore[no-untyped-def]
        """See :class:`~safezone.control.base.Planner`."""
        # (before the base's reset, which sets ``_turns`` and builds from the horizon)
        turns = not robot.kinematics.holonomic
        self.horizon = self.turn_horizon if turns else self._base_horizon
        self.speeds = (
            self.turn_speeds if turns and self.turn_speeds is not None else self._base_speeds
        )
        super().reset(goal, static_map, robot, dt, rng)
        self._step = 0
        # The robot's reach about its reference point, m; the keep-out regions of a goal.
        self._reach = float(np.hypot(*np.asarray(robot.shape, dtype=float).T).max())
        self._keep_out_of = None
        self._walls_of = None
        self._walls(static_map)
        if not turns:  # the compiled kernel loaded (or compiled) in the setup, not a step
            self.trajectories(np.zeros(2), np.zeros(2), np.zeros((1, 2)), np.zeros(1))
        self._score_step = min(self.turn_score_step if turns else self.score_step, self.horizon)
        self._person_margin = (
            self.person_margin
            if self.person_margin is not None
            else (TURN_PERSON_MARGIN if turns and robot.kinematics.turns_in_place else 0.0)
        )
        self._grown_shapes = {}
        self._tiles = None
        self._calib = (
            ConformalCalibrator(p=self.p, horizon=self.horizon, gamma=self.calibration_gamma)
            if self.calibrate
            else None
        )

    def attach_shield(self, shield: PassiveSafetyShield) -> None:
        """Search only among commands ``shield`` passes (the planner and its shield
        designed together): the best admissible target is then one the robot can brake
        from, and the shield over the planner seldom has to override it."""
        self._shield = shield

    def _passes_shield(self, obs: Observation, first: FloatArray) -> BoolArray:
        """Whether the shield passes the first commands ``first`` (velocities, or twists
        for a robot with a heading; all True without a shield): :meth:`PassiveSafetyShield.
        passes`, which asks each distinct command once per observation (and answers the
        shield over this planner from the same verdicts)."""
        if self._shield is None or len(first) == 0:
            return np.ones(len(first), dtype=bool)
        return self._shield.passes(obs, first)

    def config(self) -> dict[str, Any]:
        """See :class:`~safezone.control.base.Planner`."""
        return {
            **super().config(),
            "horizon": self._base_horizon,
            "speeds": list(self._base_speeds),
            "standing_growth": self.standing_growth,
            "wary_steps": self.wary_steps,
            # (only when not the default, so that earlier configurations keep their
            # identity in the results store)
            **(
                {"turn_score_step": self.turn_score_step}
                if self.turn_score_step != TURN_SCORE_STEP
                else {}
            ),
            **({"score_step": self.score_step} if self.score_step != SCORE_STEP else {}),
            **({"turn_horizon": self.turn_horizon} if self.turn_horizon != TURN_HORIZON else {}),
            **({"turn_speeds": list(self.turn_speeds)} if self.turn_speeds is not None else {}),
            # (always: its default changed with the robots that turn, whose earlier
            # results it must not be taken for)
            "person_margin": self.person_margin,
            **({"annular": True} if self.annular else {}),
            **(
                {
                    "lookahead": self.lookahead,
                    "lookahead_margin": self.lookahead_margin,
                    "lookahead_weight": self.lookahead_weight,
                    **(
                        {"lookahead_standing_margin": self.lookahead_standing_margin}
                        if self.lookahead_standing_margin
                        else {}
                    ),
                }
                if self.lookahead
                else {}
            ),
            # (recorded on or off: it changes what a robot with a heading does, so the
            # configurations from before it existed must not match today's)
            "creep": self.creep,
            # (the same: it changes what any robot does on a grid map)
            "corner_guided": self.corner_guided,
            # (the same as creep's)
            "gentle_turns": self.gentle_turns,
            # (only when on, so that configurations without it keep their identity)
            **(
                {"calibrate": True, "calibration_gamma": self.calibration_gamma}
                if self.calibrate
                else {}
            ),
        }

    def _make_builder(self) -> SafeZoneBuilder:
        return SafeZoneBuilder(
            self.robot.shape,
            self.p,
            standing_growth=self.standing_growth,
            wary_of_paused=True,
            wary_steps=self.wary_steps,
            annular=self.annular,
        )

    def forecasts(self, obs: Observation, steps: int) -> list[Forecast | None]:
        """As the paper's, and *wall-aware*: a mover whose predicted straight motion runs into
        a wall (or off the map) within the horizon will stop there, and after a stop its
        heading is uniform (MODEL.md §2), so it gets the stopped (whole-disc) zone."""
        return self._wall_aware(obs, super().forecasts(obs, steps))

    def _wall_aware(self, obs: Observation, out: list[Forecast | None]) -> list[Forecast | None]:
        """Mark forecasts whose straight motion meets a wall within the horizon as stopped."""
        out = list(out)
        walls = self._walls(obs.static_map)
        moving = [i for i, f in enumerate(out) if f is not None and not f.stopped]
        if not moving:
            return out
        # Each object swept along its predicted straight motion over the horizon (one
        # vectorised hull per object: its vertices now and at the end of the horizon).
        fs = [out[i] for i in moving]
        speed = np.array([f.speed[0] for f in fs])  # type: ignore[union-attr]
        heading = np.array([f.heading[0] for f in fs])  # type: ignore[union-attr]
        reach = speed * self.dt * self.horizon
        d = reach[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
        # (shapes of fewer vertices padded with their last one: one array for all)
        shapes = [obs.objects[i].shape for i in moving]
        m = max(len(v) for v in shapes)
        body = np.stack(
            [
                v if len(v) == m else np.vstack([v, np.repeat(v[-1:], m - len(v), axis=0)])
                for v in shapes
            ]
        )
        now = body + np.array([obs.objects[i].position for i in moving])[:, None]
        pad = np.concatenate([now, now + d[:, None]], axis=1)
        sweeps = shapely.convex_hull(shapely.multipoints(pad))
        # Interiors that meet meet at all: the prepared walls' cheap test first, the
        # pattern only for the sweeps that touch them (the same verdicts).
        blocked = shapely.intersects(walls, sweeps)
        if blocked.any():
            blocked[blocked] = shapely.relate_pattern(walls, sweeps[blocked], "T********")
        for i, b in zip(moving, blocked, strict=True):
            f = out[i]
            if b and f is not None:
                out[i] = Forecast(f.speed, f.heading, f.sigma_v, f.sigma_d, stopped=True)
        return out

    def _nearby(
        self, obs: Observation, forecasts: list[Forecast | None]
    ) -> tuple[Observation, list[Forecast | None]]:
        """Drop the objects that cannot reach any robot motion of the horizon (exact).

        Object ``i``'s zone at step ``k`` lies within ``r_i + r_R + k·v_hi,i·dt`` of its
        position and the robot within ``k·v_max·dt`` of its own, so an object farther than
        ``r_i + r_R + H·dt·(v_max + v_hi,i)`` can meet no trajectory the planner checks.
        ``v_hi,i`` is bounded from above (the largest speed seen, the stopped rule).
        """
        objs = obs.objects
        if not objs:
            return obs, forecasts
        pos = np.array([o.position for o in objs])
        radius = np.array([self._circumradius(o.shape) for o in objs])
        vel = np.array([o.velocity for o in objs], dtype=float).reshape(-1, 2)
        vmax = np.maximum(np.hypot(vel[:, 0], vel[:, 1]), [o.max_speed for o in objs])
        sig = np.array([f.sigma_v if f is not None else 0.0 for f in forecasts])
        fv = np.array([float(f.speed[0]) if f is not None else 0.0 for f in forecasts])
        v_hi = np.where(sig > 0, speed_bound(np.maximum(vmax, fv), sig, self.p), vmax)
        reach = radius + self._reach + self.horizon * self.dt * (self.robot.v_max + v_hi) + 0.05
        keep = np.linalg.norm(pos - obs.robot.position, axis=1) <= reach
        if keep.all():
            return obs, forecasts
        idx = np.flatnonzero(keep)
        sub = Observation(obs.time, obs.robot, tuple(objs[i] for i in idx), obs.static_map)
        return sub, [forecasts[i] for i in idx]

    def _circumradius(self, shape: FloatArray) -> float:
        """The largest distance (m) of a body-frame shape's vertices from its origin
        (cached per shape)."""
        return _per_shape(self._radii, shape, max_radius)  # type: ignore[no-any-return]

    def _with_person_margin(self, obs: Observation) -> Observation:
        """``obs`` with every person who walks grown by :attr:`person_margin` (cached per
        shape), for the zones and the evasion's nominal contacts (the shield keeps the
        true shapes); a person not seen moving in ``wary_steps`` observed steps is not."""
        if not self._person_margin or not obs.objects:
            return obs
        out = []
        for o in obs.objects:
            if o.kind != ObjectKind.NONDETERMINISTIC or not seen_moving(o, self.wary_steps):
                out.append(o)
                continue
            grown = _per_shape(self._grown_shapes, o.shape, self._grown)
            out.append(replace(o, shape=grown))
        return Observation(obs.time, obs.robot, tuple(out), obs.static_map)

    def _grown(self, shape: FloatArray) -> FloatArray:
        """``shape`` grown by the margin in use (:attr:`person_margin` resolved for the
        robot, m), counter-clockwise vertices."""
        poly = shapely.buffer(shapely.Polygon(shape), self._person_margin, quad_segs=4)
        return shapely.get_coordinates(shapely.orient_polygons(poly))[:-1]  # type: ignore[no-any-return]

    def _walls(self, m: StaticMap) -> shapely.Geometry:
        """The map's walls and edge as one prepared geometry (m), built once per map: at
        the reset for the first (a union of a cluttered 512 × 512 map's walls takes 0.2 s,
        which was the first step's), then whenever the map changes."""
        held = self._walls_of
        if held is None or not (held[0] is m.obstacles and held[1] == (m.bounds, m.version)):
            geom = map_walls(m)
            shapely.prepare(geom)
            # (holding the obstacles themselves: an id() could be reused by another map)
            self._walls_of = held = (m.obstacles, (m.bounds, m.version), geom)
        return held[2]

    def trajectories(
        self, act: FloatArray, v0: FloatArray, targets: FloatArray, speeds: FloatArray
    ) -> FloatArray:
        """Positions ``(m, H + 1, 2)`` of the robot driving to each target at each speed cap.

        Each step the desired velocity points at the target with speed
        ``min(cap, remaining/dt, sqrt(2·a_max·remaining))`` (so it can stop there), and the
        velocity actually reached is limited by ``v_max`` and ``a_max`` from the last one
        (:func:`~safezone.control.base.limit_velocities`), in a compiled loop
        (:func:`~safezone.control.kernels.drive_to_targets`, the same numbers).
        """
        # (numba loaded with the first planner, not with the package: a run that fails on
        # its input never needs it)
        from safezone.control.kernels import drive_to_targets

        return drive_to_targets(  # type: ignore[no-any-return]
            np.asarray(act, dtype=float).reshape(2),
            np.asarray(v0, dtype=float).reshape(2),
            np.ascontiguousarray(targets, dtype=float).reshape(-1, 2),
            np.ascontiguousarray(speeds, dtype=float).reshape(-1),
            int(self.horizon),
            float(self.dt),
            float(self.robot.v_max),
            float(self.robot.a_max),
        )

    def motions(
        self,
        obs: Observation,
        targets: FloatArray,
        speeds: FloatArray,
        align: FloatArray | None = None,
        turn_cap: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """Positions ``(m, H + 1, 2)`` of the robot driving to each target at each speed
        cap (:meth:`trajectories`), the first command of each (the velocity of its first
        step, or for a robot with a heading the twist), and for a robot with a heading its
        headings at the step ends (rad; :meth:`arc_trajectories`), else None."""
        act = np.asarray(obs.robot.position, dtype=float)
        if self._turns:
            return self.arc_trajectories(obs, targets, speeds, align, turn_cap=turn_cap)
        traj = self.trajectories(act, np.asarray(obs.robot.velocity, float), targets, speeds)
        return traj, (traj[:, 1] - act) / self.dt, None

    def arc_trajectories(
        self,
        obs: Observation,
        targets: FloatArray,
        speeds: FloatArray,
        align: FloatArray | None = None,
        steps: int | None = None,
        turn_cap: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`trajectories` for a robot with a heading: each step the velocity
        toward the target (as there) is tracked (:func:`safezone.kinematics.track`) within
        the robot's limits and driven along its exact arc. Returns the arcs' step ends
        ``(m, H + 1, 2)`` (m), the twists of the first step ``(m, 2)`` and the headings at
        the step ends ``(m, H + 1)`` (rad). ``align``, ``turn_cap``: see
        :func:`~safezone.kinematics.track`.
        ``steps``: drive only this many steps (``H``, the horizon, by default; 1 when only
        the first twist is wanted)."""
        r = self.robot
        kin = r.kinematics
        m = len(targets)
        h = self.horizon if steps is None else int(steps)
        pos = np.empty((m, h + 1, 2))
        pose = np.empty((m, 3))
        pose[:, :2] = obs.robot.position
        pose[:, 2] = obs.robot.heading
        pos[:, 0] = pose[:, :2]
        tw = np.broadcast_to(
            np.zeros(2) if obs.robot.twist is None else np.asarray(obs.robot.twist, float),
            (m, 2),
        ).copy()
        first = np.empty((m, 2))
        heads = np.empty((m, h + 1))
        heads[:, 0] = pose[:, 2]
        a = r.a_max
        for k in range(1, h + 1):
            rem = targets - pose[:, :2]
            d = np.linalg.norm(rem, axis=1)
            u = np.where(d[:, None] > 1e-12, rem / np.maximum(d, 1e-12)[:, None], 0.0)
            sp = np.minimum(speeds, d / self.dt)
            if np.isfinite(a):
                sp = np.minimum(sp, np.sqrt(2 * a * d))
            tw = track(kin, u * sp[:, None], pose[:, 2], tw, r.v_max, a, self.dt, align, turn_cap)
            if k == 1:
                first[:] = tw
            pose = integrate(pose, tw, self.dt)
            pos[:, k] = pose[:, :2]
            heads[:, k] = pose[:, 2]
        return pos, first, heads

    def _turn_first(
        self, q: FloatArray, s: FloatArray, only: int | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
        """The targets and speed caps to try, and how each is driven (``align`` and
        ``turn_cap`` of :func:`~safezone.kinematics.track`): a robot that turns on the spot
        tries each target pursued (moving while it turns), and the first ``only`` of them
        (all if None) also turned to first (the way out of a corner where moving while
        turning would cut into the wall), at its fastest turn and, with ``gentle_turns``
        and a finite ``alpha_max``, no faster than it can stop turning within one step
        (``alpha_max·dt``; why: the option's docstring)."""
        if not (self._turns and self.robot.kinematics.turns_in_place):
            return q, s, None, None
        n = len(q)
        k = n if only is None else min(int(only), n)
        alpha = self.robot.kinematics.alpha_max
        copies = 2 if self.gentle_turns and np.isfinite(alpha) else 1
        align = np.concatenate([np.full(n, np.inf), np.full(copies * k, TURN_FIRST)])
        cap = None
        if copies == 2:
            cap = np.concatenate([np.full(n + k, np.inf), np.full(k, alpha * self.dt)])
        return (
            np.vstack([q] + [q[:k]] * copies),
            np.concatenate([s] + [s[:k]] * copies),
            align,
            cap,
        )

    def _turn_cost(self, way: FloatArray, at: FloatArray, heading: FloatArray) -> FloatArray:
        """For a robot with a heading: the turn still needed at ``at`` (m) with ``heading``
        (rad) to face the way on (``way``: :meth:`fixed_candidates`, the goal then the next
        vertex of the static shortest path from the robot, if any; that vertex, else the
        goal), as the distance it costs (m): ``|Δθ|·v_max/omega_max`` when it
        turns on the spot, ``|Δθ|·R_min`` (the arc of its tightest turn) for a car; 0 with
        an unlimited turn rate. Added to ``|SP(at, B)|``, the score is the time to the goal
        (× v_max) with the turn counted."""
        kin = self.robot.kinematics
        if kin.turns_in_place:
            if not np.isfinite(kin.omega_max):
                return np.zeros(len(at))
            per_rad = self.robot.v_max / kin.omega_max
        else:
            per_rad = kin.min_turning_radius
        nxt = way[1] if len(way) > 1 else way[0]
        rel = nxt - at
        e = np.abs(wrap(np.arctan2(rel[:, 1], rel[:, 0]) - heading))
        if kin.lowest_speed(self.robot.v_max) < 0 and not kin.turns_in_place:
            e = np.minimum(e, np.pi - e)  # a car may back up the way it faces away
        # Within ARRIVED of the way point (the goal: arrived; a path vertex: passing it)
        # no turn is owed.
        far = np.hypot(rel[:, 0], rel[:, 1]) > ARRIVED
        return np.where(far, e * per_rad, 0.0)

    def _walls_met(self, traj: FloatArray) -> BoolArray:
        """Whether each step ``k`` (1..H) of each trajectory meets a wall, ``(m, H)``: one
        exact test of all the steps at once."""
        assert self._geo is not None
        m, h = len(traj), self.horizon
        a = traj[:, :h].reshape(-1, 2)
        b = traj[:, 1 : h + 1].reshape(-1, 2)
        return _blocked_by_walls(self._geo.graph, a, b).reshape(m, h)

    def _first_violation(
        self,
        traj: FloatArray,
        zs: ZoneSet,
        segments: bool,
        clear_only: bool = False,
        walls: BoolArray | None = None,
    ) -> NDArray[np.int64]:
        """First step ``k`` (1..H) at which each trajectory meets ``SZ_{t+k}``; H + 1 if none;
        0 if it ever meets a wall (walls are hard constraints, zones are risks).

        ``segments``: whether the whole step must avoid the zone, or only its end.
        ``clear_only``: only whether a trajectory is wholly clear (> H) matters: walls are
        tested only for the trajectories that avoid every zone (cheaper, same verdict), and
        any other gets 1; the steps are then tested from the last, whose zones are the
        widest and stop most trajectories at once (the same verdicts; measured on
        ``peers.py``'s scene at N = 50: 57,000 segments tested instead of 137,000 over 200
        steps, 0.5 ms a step saved). ``walls``: :meth:`_walls_met` of ``traj``, if already
        known.
        """
        m = len(traj)
        first = np.full(m, self.horizon + 1)
        steps = range(self.horizon, 0, -1) if clear_only else range(1, self.horizon + 1)
        for k in steps:
            idx = np.flatnonzero(first > self.horizon)
            if len(idx) == 0:
                break
            a, b = traj[idx, k - 1], traj[idx, k]
            hit = zs.meets_segments(a, b, k) if segments else zs.contains_points(b, k)
            first[idx[hit]] = k
        if clear_only:
            first[first <= self.horizon] = 1
            idx = np.flatnonzero(first > self.horizon)
            if len(idx):
                met = walls[idx] if walls is not None else self._walls_met(traj[idx])
                first[idx[met.any(axis=1)]] = 0
            return first
        met = walls if walls is not None else self._walls_met(traj)
        first[met.any(axis=1)] = 0
        return first

    def _plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        geo = self._sync_map(obs)
        act = np.asarray(obs.robot.position, dtype=float)
        v0 = np.asarray(obs.robot.velocity, dtype=float)
        if np.linalg.norm(self.goal - act) < 1e-9:
            return Decision(np.zeros(2), DecisionMode.AT_GOAL, target=self.goal)
        stuck = self.unreachable(act, v0)
        if stuck is not None:
            return stuck
        seen = obs  # every object: the shield's reachable sets are not the zones' horizon
        obs = self._with_person_margin(obs)
        obs, raw = self._nearby(obs, ZonePlannerBase.forecasts(self, obs, 1))
        forecasts = self._wall_aware(obs, raw)
        calibrated = self._calibrated(seen, obs, forecasts)
        zs = self._builder.build(obs.objects, forecasts, self.dt, self.horizon, calibrated)
        predicted = self.predicted(obs, forecasts, self.horizon)
        zones_out = [zs.geometry(k) for k in (1, self.horizon)]
        field = geo.to_goal(self.goal)
        dist = (
            ViaCorner.of(field, self._path)
            if self.corner_guided and isinstance(field, GridGoalDistances)
            else field
        )

        pts = ray_candidates(
            act, self.n_directions, self.samples, self._ray_length, [self._static_boundary]
        )
        fixed = self.fixed_candidates(act)
        if isinstance(dist, ViaCorner) and len(fixed) > 1:
            # The bend itself rather than the cell centre near it that the grid's way
            # turns at.
            fixed = np.array([fixed[0], dist.corner])
        pts = np.vstack([fixed, pts])
        n_s = len(self.speeds)
        q = np.repeat(pts, n_s, axis=0)
        s = np.tile(np.array(self.speeds) * self.robot.v_max, len(pts))
        # Turned to first: the goal and the next vertex of the way (the corner case);
        # every target when evading (measured with diff-drive: the same successes on
        # crowdnav-circle episodes 40-69, 28 of 30, in 14.9 s against 15.2 s, and maps
        # problem 5 in 1.7 s of planning against 17.6 s).
        q, s, align, cap = self._turn_first(q, s, len(fixed) * n_s)
        traj, first, headings = self.motions(obs, q, s, align, cap)
        # Score: the shortest-path length left after this step, |SP(x1, B)| (the robot
        # replans every step), or after ``score_step`` steps (``x1`` is then that step's
        # position). Ties go to the farther target, which need not be braked for.
        # A robot with a heading is scored where its motion toward Q has taken it after
        # ``turn_score_step`` steps, with the turn it still needs there (one step of a
        # robot that must turn first shows no progress: every manoeuvre would tie with
        # standing still).
        x1 = traj[:, self._score_step]
        tie = 1e-9 * np.linalg.norm(q - act, axis=1)
        # Many candidates share their first step (targets beyond one step's reach along the
        # same ray, at the same speed): compute |SP(x1, B)| once per distinct x1.
        ux1, group = unique_points(x1)
        known = np.full(len(ux1), np.nan)

        def sp_x1(idx: NDArray[np.int64]) -> FloatArray:
            g = group[idx]
            need = np.unique(g[np.isnan(known[g])])
            if len(need):
                known[need] = dist.distance(ux1[need])
            return known[g]

        # A robot with a heading also needs the time to turn onto the way on.
        turn = (
            np.zeros(len(x1))
            if headings is None
            else self._turn_cost(fixed, x1, headings[:, self._score_step])
        )
        # Standing inside a step-1 zone, every segment from here meets it: nothing can be
        # admissible, so go straight to evasion.
        inside_now = bool(zs.contains_points(act[None], 1)[0])
        bound = np.linalg.norm(x1 - self.goal, axis=1)
        if obs.static_map.grid is None:
            # Behind a wall the straight distance is a loose bound, and the search then
            # evaluates the exact geodesic of candidate after candidate; its own bound
            # |SP(x, B)| >= |SP(act, B)| - |x - act| (it is 1-Lipschitz) is far tighter.
            # The same argmin (the search returns the least exact cost whatever valid
            # bound orders it; measured: the same trajectories on 9 episodes with a
            # heading, planning CPU 26.8 -> 20.1 s, and the same decisions_hash.py of
            # holonomic robots, the exact distances of planner_latency.py's slowest 4 % of
            # steps with 20 people 7.3 -> 2.0 ms). Grid fields keep the straight bound.
            walked = dist.last_path_length(act) if isinstance(dist, GoalDistances) else None
            # (the robot's path of this step, if asked, knows it: less a hair, as that
            # length and the exact scores are summed in different orders)
            here = float(dist.distance(act[None])[0]) if walked is None else walked - 1e-9
            if np.isfinite(here):
                bound = np.maximum(bound, here - np.linalg.norm(x1 - act, axis=1))
        exact_score = lambda idx: sp_x1(idx) - tie[idx] + turn[idx]  # noqa: E731
        self._lookahead_value = None
        if self.lookahead and not inside_now:
            step = self._score_step
            ttg = TimeToGoal(
                act,
                self.goal,
                seen.objects,
                self._reach,
                self.robot.v_max,
                self.dt,
                self.lookahead,
                self.lookahead_margin,
                self._terminal(field),
                keep_steps=(step,),
                standing_margin=self.lookahead_standing_margin,
            )
            late = self._late(ttg, x1, step)
            self._lookahead_value = ttg
            bound = bound + late
            exact_score = lambda idx: sp_x1(idx) - tie[idx] + turn[idx] + late[idx]  # noqa: E731
        i, best = (
            (-1, np.inf)
            if inside_now
            else lazy_argmin(
                np.arange(len(q)),
                bound - tie,
                exact_score,
                lambda idx: self._admissible(seen, traj[idx], zs, first[idx]),
                stop=self.over_budget,
            )
        )
        if i >= 0 and self.creep and headings is not None and self._stalled(first[i]):
            creep = self._creep(obs, seen, fixed, zs, dist, best)
            if creep is not None:
                cmd, target, cap = creep
                return self._decision(
                    obs,
                    cmd,
                    DecisionMode.NORMAL,
                    target=target,
                    zones=zones_out,
                    info={"speed_cap": cap, "creep": True, "predicted": predicted},
                )
        if i >= 0:
            return self._decision(
                obs,
                first[i],
                DecisionMode.NORMAL,
                target=q[i],
                zones=zones_out,
                info={"speed_cap": float(s[i]), "predicted": predicted},
            )
        if self.over_budget():
            raise BudgetExceeded
        dec = self._evade(obs, act, v0, q, s, zs, dist, zones_out, seen)
        dec.info["predicted"] = predicted
        return dec

    def _late(self, ttg: TimeToGoal, at: FloatArray, step: int) -> FloatArray:
        """The lookahead's term of the score at points ``at`` of step ``step``: the delay
        (s) at ``v_max``, weighted, m; 1000 m where the way is shut."""
        late = self.lookahead_weight * self.robot.v_max * ttg.delay(at, step)
        return np.where(np.isfinite(late), late, 1e3)

    def _terminal(self, dist: Any) -> TerminalTiles:
        """The lookahead's terminal values of goal field ``dist``, kept while it stands."""
        held = self._tiles
        if held is None or held[0] is not dist:
            cell = self.robot.v_max * self.dt / CELLS_PER_STEP
            self._tiles = held = (dist, TerminalTiles(dist.distance, cell))
        return held[1]

    def _stalled(self, first: FloatArray) -> bool:
        """Whether the first twist ``first`` (v m/s, ω rad/s) of the best admissible motion
        of a robot with a heading is a stall that a creep may beat: a turn on the spot, or,
        for a robot that cannot turn on the spot (a car), any motion slower than the lowest
        speed level (at a creep a car's turn rate is bounded by its speed over its turning
        radius: it edges to and fro on tight arcs beside the person it waits on)."""
        v = abs(float(first[0]))
        if v < 1e-9:
            return True
        lowest = min(self.speeds) * self.robot.v_max
        return not self.robot.kinematics.turns_in_place and v < lowest - 1e-9

    def _creep(
        self,
        obs: Observation,
        seen: Observation,
        way: FloatArray,
        zs: ZoneSet,
        dist: Any,
        best: float,
    ) -> tuple[FloatArray, FloatArray, float] | None:
        """For a robot with a heading whose best admissible motion stalls
        (:meth:`_stalled`): the fastest creep along the way on (the goal, the next path
        vertex) that the shield passes, below the lowest speed level, if it is admissible
        and scores better than ``best``. The speed cap is found by bisection on the first
        step's twist (``CREEP_STEPS`` halvings), then checked whole. Returns the first
        twist, the target and the cap (m/s), or None."""
        r = self.robot
        hi = min(self.speeds) * r.v_max
        out = None
        for target in way:
            if self.over_budget():  # (a planning time budget: the turn found stands)
                break
            lo_c, hi_c, found = 0.0, hi, None
            for _ in range(CREEP_STEPS):
                c = 0.5 * (lo_c + hi_c)
                _, tw, _ = self.arc_trajectories(obs, target[None], np.array([c]), steps=1)
                if tw[0, 0] <= 1e-9:  # facing away: no creep that way
                    break
                if self._passes_shield(seen, tw)[0]:
                    lo_c, found = c, c
                else:
                    hi_c = c
            if found is None:
                continue
            traj, tw, heads = self.arc_trajectories(obs, target[None], np.array([found]))
            if not self._admissible(seen, traj, zs, tw)[0]:
                continue
            at = traj[:, self._score_step]
            score = float(dist.distance(at)[0]) + float(
                self._turn_cost(way, at, heads[:, self._score_step])[0]
            )
            if self._lookahead_value is not None:  # (scored as the others were)
                score += float(self._late(self._lookahead_value, at, self._score_step)[0])
            if score < best and (out is None or score < out[3]):
                out = (tw[0], target, found, score)
        return None if out is None else out[:3]

    def _calibrated(
        self, seen: Observation, obs: Observation, forecasts: list[Forecast | None]
    ) -> dict[int, tuple[FloatArray, FloatArray]]:
        """Score the earlier forecasts of everyone seen now, and the calibrated zones
        (predicted positions and radii) of the nearby objects that have them."""
        cal = self._calib
        if cal is None:
            return {}
        step = self._step
        self._step += 1
        people = [o for o in seen.objects if o.kind == ObjectKind.NONDETERMINISTIC]
        for o in people:
            cal.observe(step, int(o.id), o.position)
        if step % 50 == 0:
            cal.forget({int(o.id) for o in people})
        out: dict[int, tuple[FloatArray, FloatArray]] = {}
        k = np.arange(1, self.horizon + 1)[:, None]
        for i, (o, f) in enumerate(zip(obs.objects, forecasts, strict=True)):
            if f is None or o.kind != ObjectKind.NONDETERMINISTIC:
                continue
            u = np.array([np.cos(f.heading[0]), np.sin(f.heading[0])])
            pred = o.position + k * float(f.speed[0]) * self.dt * u
            cls = motion_class("person", float(f.speed[0]))
            radii = cal.forecast(step, cls, int(o.id), pred)
            if np.isnan(radii).any():
                continue
            # Never beyond where the person could get at all (their declared speed).
            limit = o.speed_limit if o.speed_limit is not None else ISO_13855_APPROACH_SPEED
            cap = np.linalg.norm(pred - o.position, axis=1) + limit * self.dt * k[:, 0]
            out[i] = (pred, np.minimum(radii, cap))
        # Objects not nearby are forecast too, so that their scores keep coming.
        near = {int(o.id) for o in obs.objects}
        for o in people:
            if int(o.id) not in near and len(o.history) >= 2:
                v = (o.history[-1] - o.history[-2]) / self.dt
                cls = motion_class("person", float(np.hypot(*v)))
                cal.forecast(step, cls, int(o.id), o.position + k * v * self.dt)
        return out

    def _decision(
        self, obs: Observation, first: FloatArray, mode: DecisionMode, **kw: Any
    ) -> Decision:
        """The decision of first command ``first``: a velocity, or for a robot with a
        heading a twist (with the world velocity it starts with)."""
        if not self._turns:
            return Decision(first, mode, **kw)
        v = world_velocity(first, obs.robot.heading)[0]
        return Decision(v, mode, twist=np.array(first, dtype=float), **kw)

    def _admissible(
        self, seen: Observation, traj: FloatArray, zs: ZoneSet, first: FloatArray
    ) -> BoolArray:
        """Clear of the zones over the horizon (and of the walls), and passed by the
        shield (tested only for the zone-clear ones)."""
        ok = self._first_violation(traj, zs, segments=True, clear_only=True) > self.horizon
        keep_out = self._keep_out(seen.static_map)
        if keep_out is not None and ok.any():
            ok &= ~shapely.dwithin(keep_out, shapely.points(traj[:, -1]), self._reach)
        idx = np.flatnonzero(ok)
        if len(idx) and self._shield is not None:
            ok[idx] = self._passes_shield(seen, first[idx])
        return ok

    def _keep_out(self, static_map: StaticMap) -> shapely.Geometry | None:
        """Where the robot must not plan to stand (cached per map): the regions of the map's
        structure seen to move (a doorway whose door slid into the wall), since the shield
        lets a robot stop there and the door then closes on it; None if there are none, or
        if the goal is in one (the robot must be able to arrive)."""
        if self._keep_out_of is None or self._keep_out_of[0] is not static_map:
            regions = None
            if static_map.movable:
                regions = shapely.union_all([m.region for m in static_map.movable])
                if shapely.dwithin(regions, shapely.Point(self.goal), self._reach):
                    regions = None
                else:
                    shapely.prepare(regions)
            self._keep_out_of = (static_map, regions)
        return self._keep_out_of[1]

    def _first_contact_nominal(
        self, traj: FloatArray, obs: Observation, walls: BoolArray
    ) -> NDArray[np.int64]:
        """First step (1..H) at which each trajectory touches an object that keeps its
        observed velocity (H + 1 if never; 0 if it meets a wall, ``walls`` being its
        :meth:`_walls_met`): exact in time, from the robot's motion relative to each
        object, as the simulator tests collisions."""
        first = np.full(len(traj), self.horizon + 1)
        if obs.objects:
            shapes = np.array(
                [
                    shapely.union_all(shapely.polygons(self._builder.cspace_pieces(o.shape)))
                    for o in obs.objects
                ],
                dtype=object,
            )
            pos = np.array([o.position for o in obs.objects])
            step = np.array([o.velocity for o in obs.objects]) * self.dt
            # Each shape lies within ``reach`` of its origin: only the relative steps that
            # come that near it are handed to GEOS (most are far: an exact prefilter).
            reach = np.array([np.hypot(*shapely.get_coordinates(g).T).max() for g in shapes])
            for k in range(1, self.horizon + 1):
                open_ = np.flatnonzero(first > self.horizon)
                if len(open_) == 0:
                    break
                a = traj[open_, k - 1][:, None, :] - (pos + (k - 1) * step)[None]
                b = traj[open_, k][:, None, :] - (pos + k * step)[None]
                near = np.nonzero(point_segment_distance(0.0, a, b) <= reach[None, :] + 1e-9)
                if len(near[0]) == 0:
                    continue
                segs = shapely.linestrings(np.stack([a[near], b[near]], axis=1))
                met = shapely.intersects(shapes[near[1]], segs)
                hit = np.zeros(len(open_), dtype=bool)
                hit[near[0][met]] = True
                first[open_[hit]] = k
        first[walls.any(axis=1)] = 0
        return first

    def _evade(self, obs, act, v0, q, s, zs, dist, zones_out, seen=None):  # type: ignore[no-untyped-def]
        """No admissible candidate: first stay clear of the objects' *nominal* motion (each
        swept along its predicted velocity, where contact is near certain) for as many steps
        as possible, then of the cautious zones, then go the shortest way. With a shield,
        the motions it passes come first."""
        # One target per ray (the farthest of its samples) at each speed, and stopping.
        rel = q - act
        ang = np.round(np.arctan2(rel[:, 1], rel[:, 0]), 9)
        order = np.lexsort((-np.hypot(rel[:, 0], rel[:, 1]), s, ang))
        first = np.ones(len(order), dtype=bool)
        first[1:] = (ang[order][1:] != ang[order][:-1]) | (s[order][1:] != s[order][:-1])
        keep = np.zeros(len(q), dtype=bool)
        keep[order[first]] = True
        q_all = np.vstack([q[keep], act[None]])
        s_all = np.append(s[keep], 0.0)
        q_all, s_all, align, cap = self._turn_first(q_all, s_all)
        traj, first_cmd, _ = self.motions(obs, q_all, s_all, align, cap)
        walls = self._walls_met(traj)
        first_nominal = self._first_contact_nominal(traj, obs, walls)
        first = self._first_violation(traj, zs, segments=False, walls=walls)
        # Ties (e.g. the robot starts inside a zone, so every motion is "inside at step 1"):
        # the fewest horizon steps spent inside the zones, i.e. leave them soonest; then the
        # shortest way on (computed only for the best-ranked group).
        inside = np.zeros(len(traj), dtype=np.int64)
        for k in range(1, self.horizon + 1):
            inside += zs.contains_points(traj[:, k], k)
        top = self._best_passing(
            seen if seen is not None else obs, traj, first_cmd, first_nominal, first, inside
        )
        t = dist.distance(traj[top, -1])
        j = int(top[np.argmin(np.where(np.isfinite(t), t, np.inf))])
        return self._decision(
            obs,
            first_cmd[j],
            DecisionMode.EVADE,
            target=q_all[j],
            zones=zones_out,
            info={"steps_clear": int(first[j]) - 1},
        )

    def _best_passing(
        self,
        obs: Observation,
        traj: FloatArray,
        commands: FloatArray,
        first_nominal: NDArray[np.int64],
        first: NDArray[np.int64],
        inside: NDArray[np.int64],
    ) -> NDArray[np.int64]:
        """The evasion's best motions: those the shield passes first, then the latest
        nominal contact, the latest zone contact, the fewest steps inside; all tied ones,
        in index order. The shield is asked in rank order until one passes (and then for
        the motions tied with it), not for every motion: the same answer as ranking them
        all."""
        order = np.lexsort((inside, -first, -first_nominal))
        keys = np.stack([first_nominal, first, inside], axis=1)
        passes = np.zeros(len(traj), dtype=bool)
        tested = np.zeros(len(traj), dtype=bool)
        hit = -1
        for lo in range(0, len(order), 16):
            idx = order[lo : lo + 16]
            ok = self._passes_shield(obs, commands[idx])
            passes[idx], tested[idx] = ok, True
            if ok.any():
                hit = int(idx[int(np.argmax(ok))])
                break
        if hit < 0:  # nothing passes: the best by the other keys, as without a shield
            return order[(keys[order] == keys[order[0]]).all(axis=1)]
        same = order[(keys[order] == keys[hit]).all(axis=1)]
        rest = same[~tested[same]]
        if len(rest):
            passes[rest] = self._passes_shield(obs, commands[rest])
        return same[passes[same]]


def _per_shape(store: dict[bytes, Any], shape: FloatArray, make: Any) -> Any:
    """``make(shape)``, kept in ``store`` by the shape's vertices: the same few shapes
    (people's discs) come back every step. At most 4096 kept (then it starts again)."""
    key = np.ascontiguousarray(shape, dtype=float).tobytes()
    hit = store.get(key)
    if hit is None:
        hit = make(shape)
        if len(store) > 4096:
            store.clear()
        store[key] = hit
    return hit


def _blocked_by_walls(graph: VisibilityGraph, a: FloatArray, b: FloatArray) -> BoolArray:
    """Whether each step ``a[i] → b[i]`` meets a wall: the whole segment, exactly.

    A step that starts inside the grown walls is blocked only when it does not get out of
    them: its end, and its middle, must be nearer the free region than its start. A robot
    finds itself there when a map built from lidar grows onto it (occupied cells stick out
    of a curved or slanting surface by up to a cell, and more of them appear as more of the
    surface is seen); without this rule every step would count as blocked, deeper ones
    included.
    """
    blocked = ~graph.visible(a, b)
    idx = np.flatnonzero(blocked)
    if len(idx) == 0:
        return blocked
    idx = idx[~graph.contains(a[idx])]
    if len(idx) == 0:
        return blocked
    # Depth below the free region's edge of each start, middle and end, in one call.
    ends = np.concatenate([a[idx], 0.5 * (a[idx] + b[idx]), b[idx]])
    depth = _depth(graph, ends)
    depth_a, depth_m, depth_b = depth.reshape(3, -1)
    blocked[idx] = ~((depth_b < depth_a - 1e-6) & (depth_m <= depth_a + 1e-9))
    return blocked


#: The distances below the free region's edge are taken on the region within this much
#: (m) of the points where the region is large (see :func:`_depth`).
_DEPTH_REACH = 1.0


def _depth(graph: VisibilityGraph, pts: FloatArray) -> FloatArray:
    """Distance (m) from each point to the free region, exactly.

    On a large region (a 512 × 512 map: tens of thousands of vertices, 30 ms per GEOS
    distance call) it is taken on the region clipped to a box about the points, cached:
    exact wherever the distance found is at most the point's distance to the box's edge
    (a nearer free point outside the box would be farther than that); the others, if
    any, are asked of the whole region."""
    lo, hi = pts.min(axis=0) - _DEPTH_REACH, pts.max(axis=0) + _DEPTH_REACH
    region, box = graph.region_within(lo[None], hi[None])
    d = shapely.distance(region, shapely.points(pts))
    if box is None:
        return d
    edge = np.minimum.reduce(
        [pts[:, 0] - box[0], box[2] - pts[:, 0], pts[:, 1] - box[1], box[3] - pts[:, 1]]
    )
    far = ~(d <= edge)
    if far.any():
        d[far] = shapely.distance(graph.free, shapely.points(pts[far]))
    return d


#: What :class:`CrowdPlanner` sets apart from :class:`SafeZonePlanner`'s defaults.
CROWD_DEFAULTS: dict[str, Any] = {
    "lookahead": 16,
    "lookahead_weight": 1.0,
    "lookahead_margin": 0.2,
    "lookahead_standing_margin": 0.6,
    "annular": True,
    "p": 0.6,
    "standing_growth": 1,
}


@register(
    "safezone-crowd",
    "safezone for crowds of people: a look past the horizon, annular zones of p 0.6; shielded",
    shield=True,
)
class CrowdPlanner(SafeZonePlanner):
    """``safezone`` configured for crowds of people (:data:`CROWD_DEFAULTS`; any option of
    :class:`SafeZonePlanner` may still be given): the time-aware lookahead ranks the
    motions past people who walk on (16 steps, weight 1, 0.2 m from walkers and 0.6 m
    from people who stand, where that leaves a way to the goal), each zone holds only
    where a person can be during its step (``annular``), sized at ``p = 0.6``, with the
    shield as the backstop.

    Measured on the benchmark's episodes (shield on, perfect perception; the README's
    tables): ``crowdnav-circle`` (500) 0.994 in 10.32 s, ``crowdnav-square`` (500) 0.998
    in 9.08 s, ``crowd-20`` 1.000 in 21.97 s, ``runaway`` 1.00 in 6.60 s, each at least
    ``safezone``'s successes and faster; ``pedestrians`` 0.95 (ETH 0.97, HOTEL 0.97, UNIV
    0.91) against 0.93 (UNIV 0.85), in 13.07 s against 12.89 s; never at fault. Not the
    default: among the paper's random movers, who turn at random, its smaller zones let
    more of them walk into the robot (``default`` 0.80 against 0.89 successes,
    ``paper-world`` 0.77 against 0.79; a differential-drive robot that brakes at 1 m/s² on
    ``crowdnav-circle`` 0.81 against 0.96), and its median step costs 1.7–2.3×
    ``safezone``'s (50 and 20 objects of ``planner_latency.py``).
    """

    name = "safezone-crowd"

    def __init__(self, **kwargs: Any):
        super().__init__(**{**CROWD_DEFAULTS, **kwargs})
