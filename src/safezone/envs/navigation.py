"""``safezone/Navigation-v0``: a Gymnasium environment over any safezone scenario.

Observation (a float32 vector): the goal relative to the robot (m, 2), the robot's velocity
(m/s, 2), then ``lidar_beams`` lidar ranges (m, all round, from the robot's centre, against
the walls and every object present). Action: the velocity command (m/s, 2); the simulator
clips it to ``v_max`` and ``a_max`` exactly as it does for a planner.

With ``kinematics`` (a robot with a heading: ``"diff-drive"``, or a mapping with its
limits, see :class:`safezone.kinematics.Kinematics`) the action is the twist ``(v, ω)``
(m/s forward, rad/s counter-clockwise), limited as the simulator limits it and driven
along its exact arc, and the observation has ``cos θ, sin θ, v, ω`` after the velocity.

Reward, CrowdNav's: +1 on reaching the goal, −0.25 on a collision, and while the robot is
closer than 0.2 m to a person (a non-deterministic object) ``(d − 0.2)·0.5·dt`` per step;
0 otherwise. ``terminated`` on the goal or a collision; ``truncated`` at the scenario's
time limit. ``reset(seed=...)`` makes an episode reproducible bit for bit (the world's
random movers draw from the seed).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.control.base import limit_velocity
from safezone.geometry.minkowski import convex_pieces
from safezone.kinematics import integrate, limit_twists, world_velocity
from safezone.kinematics.arcs import body_at
from safezone.metrics.summary import DISCOMFORT_DIST
from safezone.scenario import load_scenario
from safezone.scenario.scenario import Scenario
from safezone.sensing.lidar import Lidar, geometry_edges
from safezone.sim.collision import arc_step_contact_detail, goal_fraction_along, step_contact

FloatArray = NDArray[np.float64]

SUCCESS_REWARD = 1.0
COLLISION_PENALTY = -0.25
DISCOMFORT_FACTOR = 0.5


class NavigationEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Navigate a scenario's robot to its goal.

    Parameters
    ----------
    scenario
        A built-in name (``safezone scenarios``), a YAML file, or a :class:`Scenario`.
    lidar_beams, lidar_range
        The lidar of the observation.
    render_mode
        ``"rgb_array"`` or None.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: str | Scenario = "default",
        lidar_beams: int = 72,
        lidar_range: float = 10.0,
        render_mode: str | None = None,
        kinematics: str | dict[str, Any] | None = None,
    ):
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if kinematics is not None:
            from safezone.scenario.scenario import with_robot

            fields = {"model": kinematics} if isinstance(kinematics, str) else dict(kinematics)
            self.scenario = with_robot(self.scenario, fields)
        sc = self.scenario
        self.kinematics = sc.robot.kinematics
        self._turns = not self.kinematics.holonomic
        self.lidar = Lidar(beams=int(lidar_beams), max_range=float(lidar_range))
        self.render_mode = render_mode
        xmin, ymin, xmax, ymax = sc.world.bounds
        span = float(np.hypot(xmax - xmin, ymax - ymin))
        vmax = sc.robot.v_max
        pose_lo, pose_hi = [], []
        if self._turns:
            kin = self.kinematics
            w_top = kin.omega_max if np.isfinite(kin.omega_max) else 2 * np.pi / sc.dt
            if kin.model == "car-like":
                w_top = min(w_top, vmax / kin.min_turning_radius)
            v_lo = kin.lowest_speed(vmax)
            pose_lo, pose_hi = [-1.0, -1.0, v_lo, -w_top], [1.0, 1.0, vmax, w_top]
            self.action_space = gym.spaces.Box(
                np.array([v_lo, -w_top], np.float32), np.array([vmax, w_top], np.float32)
            )
        else:
            self.action_space = gym.spaces.Box(-vmax, vmax, shape=(2,), dtype=np.float32)
        low = np.concatenate([[-span, -span, -vmax, -vmax], pose_lo, np.zeros(self.lidar.beams)])
        high = np.concatenate(
            [[span, span, vmax, vmax], pose_hi, np.full(self.lidar.beams, lidar_range)]
        )
        self.observation_space = gym.spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
        )
        self._robot_pieces = convex_pieces(sc.robot.shape)
        self._wall_edges = geometry_edges([sc.world.walls])
        self._people = [
            i for i, o in enumerate(sc.world.objects) if str(o.kind) == "nondeterministic"
        ]
        self._rng = np.random.default_rng(0)
        self._p = sc.start.copy()
        self._v = np.zeros(2)
        self._theta = float(sc.heading)
        self._w = np.zeros(2)
        self._states: list[Any] = []
        self._k = 0

    # -- helpers -----------------------------------------------------------------------
    def _object_polys(self) -> list[shapely.Geometry]:
        w = self.scenario.world
        return [
            w.shape_at(o, s.position)
            for o, s in zip(w.objects, self._states, strict=True)
            if s.present
        ]

    def _obs(self) -> NDArray[np.float32]:
        edges = self._wall_edges
        polys = self._object_polys()
        if polys:
            edges = np.vstack([edges, geometry_edges(polys)])
        ranges = self.lidar.scan(self._p, edges)
        rel = self.scenario.goal - self._p
        pose = (
            [np.cos(self._theta), np.sin(self._theta), self._w[0], self._w[1]]
            if self._turns
            else []
        )
        out = np.concatenate([rel, self._v, pose, ranges]).astype(np.float32)
        return np.clip(out, self.observation_space.low, self.observation_space.high)

    def _body(self) -> FloatArray:
        """The robot's polygon where it is (turned by its heading if it has one), m."""
        shape = self.scenario.robot.shape
        if not self._turns:
            return shape + self._p
        return body_at(shape, np.array([*self._p, self._theta]))

    def _person_distance(self) -> float:
        w = self.scenario.world
        robot = shapely.Polygon(self._body())
        ds = [
            shapely.distance(robot, w.shape_at(w.objects[i], self._states[i].position))
            for i in self._people
            if self._states[i].present
        ]
        return float(min(ds)) if ds else float("inf")

    # -- gymnasium API -----------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode (``seed``: the world's random movers)."""
        super().reset(seed=seed)
        world_ss, _ = np.random.SeedSequence(seed if seed is not None else 0).spawn(2)
        self._rng = np.random.default_rng(world_ss)
        sc = self.scenario
        self._states = sc.world.initial_states(sc.initial_positions)
        self._p = sc.start.copy()
        self._v = np.zeros(2)
        self._theta = float(sc.heading)
        self._w = np.zeros(2)
        self._k = 0
        return self._obs(), {"time": 0.0}

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Apply a velocity command (a twist for a robot with a heading) for one ``dt``."""
        sc = self.scenario
        cmd = np.asarray(action, dtype=float).reshape(2)
        if not np.all(np.isfinite(cmd)):
            cmd = np.zeros(2)
        t = self._k * sc.dt
        new_states = sc.world.step(self._states, t, sc.dt, self._rng)
        r = sc.robot
        if self._turns:  # a twist, along its exact arc
            w = limit_twists(r.kinematics, cmd[None], self._w[None], r.v_max, r.a_max, sc.dt)[0]
            pose0 = np.array([*self._p, self._theta])
            pose1 = integrate(pose0, w, sc.dt)
            p_new, v = pose1[:2], world_velocity(w, pose1[2])[0]
            f_hit, hit, _ = arc_step_contact_detail(
                sc.world, self._robot_pieces, pose0, w, sc.dt, self._states, new_states
            )
            arc = (self._theta, w, sc.dt)
            self._theta, self._w = float(pose1[2]), w
        else:
            v = limit_velocity(cmd, self._v, r.v_max, r.a_max, sc.dt)
            p_new = self._p + v * sc.dt
            f_hit, hit = step_contact(
                sc.world, self._robot_pieces, self._p, p_new - self._p, self._states, new_states
            )
            arc = None
        f_goal = goal_fraction_along(self._p, p_new, sc.goal, sc.goal_tolerance, arc)
        self._p, self._v, self._states = p_new, v, new_states
        self._k += 1
        collision = f_hit is not None and (f_goal is None or f_hit <= f_goal)
        success = not collision and f_goal is not None
        d = self._person_distance()
        if collision:
            reward, outcome = COLLISION_PENALTY, "collision"
        elif success:
            reward, outcome = SUCCESS_REWARD, "success"
        elif d < DISCOMFORT_DIST:
            reward, outcome = (d - DISCOMFORT_DIST) * DISCOMFORT_FACTOR * sc.dt, "discomfort"
        else:
            reward, outcome = 0.0, "running"
        terminated = collision or success
        truncated = not terminated and self._k >= sc.max_steps
        if truncated:
            outcome = "timeout"
        info = {
            "time": self._k * sc.dt,
            "outcome": outcome,
            "collided_with": hit,
            "person_distance": d,
        }
        return self._obs(), float(reward), bool(terminated), bool(truncated), info

    def render(self) -> NDArray[np.uint8] | None:  # type: ignore[override]
        """An RGB frame of the scene (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        from safezone.viz.frame import render_frame

        return render_frame(self.scenario, self._p, self._object_polys(), self._body())
