"""The episode loop.

Each step, in this order (one-way data flow): the world's true state → perception →
observation → planner → command (clipped to the robot's limits) → robot and objects move
for ``dt`` → swept collision and goal tests over the step → record.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from safezone.control.base import Planner, executable_twist, limit_velocity, timed_plan
from safezone.geometry.minkowski import convex_pieces
from safezone.kinematics import integrate, world_velocity
from safezone.kinematics.arcs import fastest_point_speed
from safezone.scenario.scenario import Scenario
from safezone.sensing.lidar import Lidar
from safezone.sensing.lidar_map import LidarMapPerception
from safezone.sensing.lidar_perception import LidarPerception
from safezone.sensing.perfect import PerfectPerception
from safezone.sim.collision import (
    arc_step_contact_detail,
    goal_fraction_along,
    goal_reached_fraction,
    step_contact_detail,
)
from safezone.sim.episode import Episode, Outcome
from safezone.sim.fault import Contact, FaultLog
from safezone.types import RobotState

ProgressCallback = Callable[[int, int], None]

#: Valid values of ``perception``: ``"lidar-map"`` is the lidar's map with the true objects,
#: an ablation (:mod:`safezone.sensing.lidar_map`).
PERCEPTIONS = ("perfect", "lidar", "lidar-map")


class Simulator:
    """Runs one scenario with one planner.

    Parameters
    ----------
    scenario
        The scenario.
    planner
        A planner (see :mod:`safezone.control`).
    seed
        Seed of the episode: the world and the planner draw from independent streams
        spawned from it, so the same seed gives the same episode bit for bit.
    perception
        ``"lidar"`` (the default, as for ``safezone run`` and ``safezone bench``: a
        simulated lidar, occupancy mapping and tracking; the planner knows only what it
        has seen), ``"perfect"`` (the explicit switch to true shapes and states: planning
        measured apart from perception; recorded with the episode) or ``"lidar-map"``
        (the lidar's map with the true objects: what mapping alone costs, an ablation;
        :mod:`safezone.sensing.lidar_map`).
    keep_decisions
        Keep every :class:`~safezone.types.Decision` (zones, paths) for plots.
    lidar
        The sensor under ``"lidar"`` and ``"lidar-map"`` perception (default
        :class:`~safezone.sensing.Lidar`).
    """

    def __init__(
        self,
        scenario: Scenario,
        planner: Planner,
        seed: int = 0,
        perception: str = "lidar",
        keep_decisions: bool = False,
        lidar: Lidar | None = None,
    ):
        if perception not in PERCEPTIONS:
            from safezone.errors import SafezoneError

            raise SafezoneError(
                f"perception: unknown {perception!r}; valid: {', '.join(PERCEPTIONS)}"
            )
        self.scenario = scenario
        self.planner = planner
        self.seed = int(seed)
        self.perception = perception
        self.keep_decisions = keep_decisions
        self.lidar = lidar
        self.sensor: PerfectPerception | LidarPerception | None = None
        self._robot_pieces = convex_pieces(scenario.robot.shape)

    def _make_sensor(self, rng: np.random.Generator) -> PerfectPerception | LidarPerception:
        if self.perception in ("lidar", "lidar-map"):
            make = LidarPerception if self.perception == "lidar" else LidarMapPerception
            return make(
                self.scenario.world,
                self.lidar,
                rng=rng,
                keep=self.keep_decisions,
                max_speeds=self.scenario.max_speeds,
            )
        from safezone.scenario.scenario import large_grid

        return PerfectPerception(self.scenario.world, grid=large_grid(self.scenario))

    def run(self, progress: ProgressCallback | None = None) -> Episode:
        """Simulate until success, collision or the time limit."""
        sc = self.scenario
        world = sc.world
        dt = sc.dt
        # Independent streams; the sensor's is the third child, so adding it left the
        # world's and the planner's streams (and every earlier result) unchanged.
        world_ss, planner_ss, sensor_ss = np.random.SeedSequence(self.seed).spawn(3)
        world_rng = np.random.default_rng(world_ss)
        planner_rng = np.random.default_rng(planner_ss)
        sensor = self.sensor = self._make_sensor(np.random.default_rng(sensor_ss))
        states = world.initial_states(sc.initial_positions)
        self.planner.reset(sc.goal, sensor.static_map, sc.robot, dt, planner_rng)

        p = sc.start.copy()
        v = np.zeros(2)
        robot = sc.robot
        turns = not robot.kinematics.holonomic
        theta, w = float(sc.heading), np.zeros(2)
        times = [0.0]
        rpos = [p.copy()]
        rvel = [v.copy()]
        headings, twists, twist_cmds = [theta], [w.copy()], []
        opos = [_positions(states)]
        cmds, targets, modes, plan_ms, infos, decisions = [], [], [], [], [], []
        plan_cpu_ms: list[float] = []
        outcome = Outcome.TIMEOUT
        end_time = sc.max_steps * dt
        hit: str | None = None
        contact: Contact | None = None
        n_steps = sc.max_steps
        faults = FaultLog(
            [o.shape for o in world.objects],
            [o.max_speed for o in world.objects],
            sc.robot.shape,
            sc.robot.a_max,
            dt,
        )

        # A robot that starts at the goal has succeeded at once.
        if goal_reached_fraction(p, p, sc.goal, sc.goal_tolerance) is not None:
            n_steps, outcome, end_time = 0, Outcome.SUCCESS, 0.0

        for k in range(n_steps):
            t = k * dt
            faults.observe(k, p, float(np.hypot(*v)), states, theta if turns else 0.0)
            t0 = time.perf_counter()
            state = (
                RobotState(p.copy(), v.copy(), theta, w.copy())
                if turns
                else RobotState(position=p.copy(), velocity=v.copy())
            )
            obs = sensor.observe(t, state, states, dt)
            t1 = time.perf_counter()
            dec, ms, cpu_ms = timed_plan(self.planner, obs)
            cmd = np.asarray(dec.velocity, dtype=float).reshape(2)
            # A command that is not a number is the planner's failure: recorded as given
            # and counted (``invalid_command``), while the robot brakes as a drive would.
            invalid = not bool(np.all(np.isfinite(cmd)))
            new_states = world.step(states, t, dt, world_rng)
            if turns:
                # A robot with a heading: the twist it executes, along its exact arc.
                if dec.twist is not None:
                    invalid = not bool(np.all(np.isfinite(dec.twist)))
                w_new = executable_twist(dec, state, robot, dt)
                pose = integrate(np.array([p[0], p[1], theta]), w_new, dt)
                p_new, theta_new = pose[:2], float(pose[2])
                v_new = world_velocity(w_new, theta_new)[0]
                twist_cmds.append(
                    np.full(2, np.nan) if dec.twist is None else np.asarray(dec.twist, float)
                )
                f_hit, hit, hit_index = arc_step_contact_detail(
                    world,
                    self._robot_pieces,
                    np.array([p[0], p[1], theta]),
                    w_new,
                    dt,
                    states,
                    new_states,
                )
                # The fastest point of the body (a robot turning on the spot moves too).
                speed_at = np.array([float(fastest_point_speed(robot.shape, w_new)), 0.0])
            else:
                v_new = limit_velocity(
                    np.zeros(2) if invalid else cmd, v, robot.v_max, robot.a_max, dt
                )
                p_new = p + v_new * dt
                f_hit, hit, hit_index = step_contact_detail(
                    world, self._robot_pieces, p, p_new - p, states, new_states
                )
                speed_at = v_new
            step_fault = None
            if f_hit is not None:
                j = -1 if hit_index is None else hit_index
                step_fault = faults.contact(
                    k,
                    j,
                    speed_at,
                    None if j < 0 else states[j].position,
                    None if j < 0 or not new_states[j].present else new_states[j].position,
                )
            # A planner on a mission that is not yet heading for the goal (exploring) may
            # pass through it without ending the episode.
            f_goal = (
                None
                if getattr(self.planner, "exploring", False)
                else goal_fraction_along(
                    p, p_new, sc.goal, sc.goal_tolerance, (theta, w_new, dt) if turns else None
                )
            )

            cmds.append(cmd)
            targets.append(
                np.full(2, np.nan) if dec.target is None else np.asarray(dec.target, float)
            )
            modes.append(str(dec.mode))
            plan_ms.append(ms)
            plan_cpu_ms.append(cpu_ms)
            info = dict(dec.info)
            if invalid:
                info["invalid_command"] = True
            if isinstance(sensor, LidarPerception):
                info["perception_ms"] = round((t1 - t0) * 1e3, 3)
                info["map_version"] = obs.static_map.version
            infos.append(info)
            if self.keep_decisions:
                decisions.append(dec)
            p, v, states = p_new, v_new, new_states
            times.append((k + 1) * dt)
            rpos.append(p.copy())
            rvel.append(v.copy())
            if turns:
                theta, w = theta_new, w_new
                headings.append(theta)
                twists.append(w.copy())
            opos.append(_positions(states))
            if progress is not None:
                progress(k + 1, sc.max_steps)
            if f_hit is not None and (f_goal is None or f_hit <= f_goal):
                outcome, end_time = Outcome.COLLISION, t + f_hit * dt
                contact = step_fault
                break
            if f_goal is not None:
                outcome, end_time, hit = Outcome.SUCCESS, t + f_goal * dt, None
                break
            hit = None

        return Episode(
            scenario=sc,
            planner=self.planner.name,
            planner_config=self.planner.config(),
            seed=self.seed,
            perception=self.perception,
            times=np.array(times),
            robot_positions=np.array(rpos),
            robot_velocities=np.array(rvel),
            object_positions=np.array(opos),
            commands=np.array(cmds).reshape(-1, 2),
            targets=np.array(targets).reshape(-1, 2),
            modes=modes,
            plan_ms=np.array(plan_ms),
            plan_cpu_ms=np.array(plan_cpu_ms),
            outcome=outcome,
            end_time=float(end_time),
            collided_with=hit,
            contact=contact,
            infos=infos,
            decisions=decisions,
            perception_log=list(getattr(sensor, "steps", [])),
            lidar_angles=(
                sensor.lidar.angles(0.0) if isinstance(sensor, LidarPerception) else None
            ),
            robot_headings=np.array(headings) if turns else None,
            robot_twists=np.array(twists).reshape(-1, 2) if turns else None,
            twist_commands=np.array(twist_cmds).reshape(-1, 2) if turns else None,
        )


def _positions(states: list) -> np.ndarray:  # type: ignore[type-arg]
    """``(N, 2)`` object positions, m; NaN for objects absent from the scene."""
    return np.array(
        [s.position if s.present else (np.nan, np.nan) for s in states], dtype=float
    ).reshape(-1, 2)


def run_episode(
    scenario: Scenario,
    planner: Planner,
    seed: int = 0,
    keep_decisions: bool = False,
    progress: ProgressCallback | None = None,
    perception: str = "lidar",
) -> Episode:
    """Run one episode (see :class:`Simulator`)."""
    return Simulator(
        scenario, planner, seed=seed, keep_decisions=keep_decisions, perception=perception
    ).run(progress)
