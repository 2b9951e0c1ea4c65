"""``dwa``: the Dynamic Window Approach (Fox, Burgard, Thrun 1997).

The robot is driven as the synchro-drive of the paper: a translational speed ``v`` and a
rotational speed ``ω``, a heading kept by the planner, circular arcs as trajectories. Each
step it searches the dynamic window (the ``(v, ω)`` reachable within one step under the
acceleration limits), keeps the admissible pairs (those on whose arc the robot can brake
before the nearest obstacle, ``v <= sqrt(2·dist·a_max)``), and maximises

    G(v, ω) = σ(α·heading(v, ω) + β·dist(v, ω) + γ·vel(v, ω))

with each term normalised to [0, 1]: ``heading = 1 − |θ_target − θ_pred| / π`` at the pose
reached after one step and a full brake, ``dist`` the arc length to the first obstacle
(capped at ``horizon·v_max``, the paper's "large constant" when there is none) over the cap,
``vel = v / v_max``. Obstacles are what the robot sees now, taken as static (the paper's
model): the walls and every object at its current position, exact in configuration space.
The target is the next vertex of the static shortest path (see :mod:`global_path`).

On a holonomic robot, DWA keeps a heading of its own and its command is the chord of its
arc over the step divided by ``dt``, so the robot moves exactly along the arc's end point.
On a robot with a heading (differential drive, car-like) DWA is native: the window is
built from the robot's own heading, twist and limits (``omega_max`` and ``alpha_max`` of
its kinematics where given, else ``w_max`` and ``w_acc``; a car's ``|ω| ≤ |v| / R_min``),
and the command is the twist ``(v, ω)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.control.base import register
from safezone.control.global_path import PathFollowingPlanner
from safezone.errors import SafezoneError
from safezone.geometry.minkowski import configuration_space, convex_pieces
from safezone.planning.geodesic import geodesic_map
from safezone.types import Decision, DecisionMode, Observation, StaticMap
from safezone.world.motion import polyline_point

FloatArray = NDArray[np.float64]


def arc_points(
    p: FloatArray, theta: float, v: FloatArray, w: FloatArray, s: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Points at arc lengths ``s`` (m) along the arcs of ``(v, ω)`` from pose ``(p, θ)``.

    Parameters
    ----------
    p, theta
        Start position (m) and heading (rad).
    v, w
        ``(K,)`` translational (m/s) and rotational (rad/s) speeds.
    s
        ``(S,)`` arc lengths shared by every arc, or ``(K, 1)`` one per arc, m.

    Returns
    -------
    x, y, heading
        ``(K, S)`` arrays: positions (m) and headings (rad).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(v > 1e-9, w / np.maximum(v, 1e-9), 0.0)[:, None]  # curvature, 1/m
    ss = s[None, :] if s.ndim == 1 else s
    th = theta + kappa * ss
    straight = np.abs(kappa) < 1e-9
    safe_k = np.where(straight, 1.0, kappa)
    x = np.where(straight, p[0] + np.cos(theta) * ss, p[0] + (np.sin(th) - np.sin(theta)) / safe_k)
    y = np.where(straight, p[1] + np.sin(theta) * ss, p[1] + (np.cos(theta) - np.cos(th)) / safe_k)
    return x, y, th


@register("dwa", "Dynamic Window Approach (Fox, Burgard, Thrun 1997), obstacles as seen now")
class DWAPlanner(PathFollowingPlanner):
    """The Dynamic Window Approach.

    Parameters
    ----------
    alpha, beta, gamma
        Weights of heading, distance and velocity.
    w_max
        Largest rotational speed, rad/s.
    w_acc
        Rotational acceleration limit, rad/s² (inf: none).
    v_samples, w_samples
        Resolution of the dynamic window.
    horizon
        Arc length searched for obstacles, in seconds at ``v_max``.
    resolution
        Spacing of the collision checks along an arc, m.
    lookahead
        Distance along the static path of the point steered to, m.
    margin
        Clearance kept from walls, m.
    """

    name = "dwa"

    def __init__(
        self,
        alpha: float = 2.0,
        beta: float = 0.2,
        gamma: float = 0.2,
        w_max: float = 2.0,
        w_acc: float = float("inf"),
        v_samples: int = 11,
        w_samples: int = 21,
        horizon: float = 3.0,
        resolution: float = 0.05,
        lookahead: float = 1.0,
        margin: float = 0.02,
    ):
        for key, val in (("alpha", alpha), ("beta", beta), ("gamma", gamma)):
            if not np.isfinite(val) or val < 0:
                raise SafezoneError(f"dwa: {key} must be >= 0, got {val}")
        for key, val in (
            ("w_max", w_max),
            ("horizon", horizon),
            ("resolution", resolution),
            ("lookahead", lookahead),
        ):
            if not np.isfinite(val) or val <= 0:
                raise SafezoneError(f"dwa: {key} must be > 0, got {val}")
        if not w_acc > 0:
            raise SafezoneError(f"dwa: w_acc must be > 0, got {w_acc}")
        if int(v_samples) < 2 or int(w_samples) < 2:
            raise SafezoneError(
                f"dwa: v_samples and w_samples must be >= 2, got {v_samples}, {w_samples}"
            )
        self.alpha, self.beta, self.gamma = float(alpha), float(beta), float(gamma)
        self.w_max, self.w_acc = float(w_max), float(w_acc)
        self.v_samples, self.w_samples = int(v_samples), int(w_samples)
        self.horizon, self.resolution, self.margin = float(horizon), float(resolution), margin
        self.lookahead = float(lookahead)

    def config(self) -> dict[str, Any]:
        """See :class:`~safezone.control.base.Planner`."""
        return {
            "alpha": self.alpha,
            "beta": self.beta,
            "gamma": self.gamma,
            "w_max": self.w_max,
            "w_acc": self.w_acc if np.isfinite(self.w_acc) else None,
            "v_samples": self.v_samples,
            "w_samples": self.w_samples,
            "horizon": self.horizon,
            "resolution": self.resolution,
            "lookahead": self.lookahead,
            "margin": self.margin,
        }

    def on_reset(self, static_map: StaticMap) -> None:
        """See :class:`~safezone.control.global_path.PathFollowingPlanner`."""
        self._theta: float | None = None
        self._v = 0.0
        self._w = 0.0
        self._walls_version = -1
        self._shapes: dict[bytes, shapely.Geometry] = {}

    def _inside(self, obs: Observation, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """Which points (m) lie in an obstacle in configuration space: the walls, and every
        object where it is now. Both configuration spaces are built once (the walls' per
        map version, each object's around its own origin) and the points moved instead."""
        if obs.static_map.version != self._walls_version:
            # The exact configuration space: the followed path keeps ``margin`` from it.
            self._walls = geodesic_map(obs.static_map, self.robot.shape, 0.0).cspace
            shapely.prepare(self._walls)
            self._walls_version = obs.static_map.version
        hit = shapely.contains_xy(self._walls, x, y)
        for o in obs.objects:
            key = np.ascontiguousarray(o.shape, dtype=float).tobytes()
            cs = self._shapes.get(key)
            if cs is None:
                cs = configuration_space(convex_pieces(o.shape), self.robot.shape)
                shapely.prepare(cs)
                self._shapes[key] = cs
            hit |= shapely.contains_xy(cs, x - o.position[0], y - o.position[1])
        return hit

    def plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        p = obs.robot.position
        found = self.target(obs)
        if isinstance(found, Decision):
            return found
        _, path = found
        # The target: the point of the path ``lookahead`` ahead (a carrot), so that the
        # heading term does not swing round as the robot reaches a vertex.
        q = polyline_point(path, self.lookahead)
        kin = self.robot.kinematics
        w_max, w_acc = self.w_max, self.w_acc
        if kin.holonomic:
            if self._theta is None:  # the robot starts facing its path
                self._theta = float(np.arctan2(q[1] - p[1], q[0] - p[0]))
            self._v = float(np.hypot(*obs.robot.velocity))  # the robot's actual speed
        else:  # the robot's own heading, twist and turn limits
            self._theta = float(obs.robot.heading)
            tw = np.zeros(2) if obs.robot.twist is None else np.asarray(obs.robot.twist, float)
            self._v, self._w = float(tw[0]), float(tw[1])
            w_max = kin.omega_max if np.isfinite(kin.omega_max) else w_max
            w_acc = kin.alpha_max if np.isfinite(kin.alpha_max) else w_acc
        theta, dt, r = self._theta, self.dt, self.robot
        a = r.a_max
        v_lo, v_hi = max(0.0, self._v - a * dt), min(r.v_max, self._v + a * dt)
        if np.allclose(q, path[-1]) and len(path) == 2:  # do not overshoot the goal
            v_hi = min(v_hi, float(np.hypot(*(q - p))) / dt)
        v_lo = min(v_lo, v_hi)
        w_lo = max(-w_max, self._w - w_acc * dt)
        w_hi = min(w_max, self._w + w_acc * dt)
        vv, ww = np.meshgrid(
            np.linspace(v_lo, v_hi, self.v_samples), np.linspace(w_lo, w_hi, self.w_samples)
        )
        v, w = vv.ravel(), ww.ravel()
        if kin.model == "car-like":  # a car turns only as it moves
            bound = np.abs(v) / kin.min_turning_radius
            w = np.clip(w, -bound, bound)

        # dist(v, ω): arc length to the first obstacle along each arc.
        cap = self.horizon * r.v_max
        s = np.arange(0.0, cap + self.resolution, self.resolution)
        x, y, _ = arc_points(p, theta, v, w, s)
        hit = self._inside(obs, x, y)
        hit[:, 0] = False  # the robot's own position: judged by the first step
        first = np.where(hit.any(axis=1), hit.argmax(axis=1), len(s))
        # The last sample before the first hit (conservative by up to one resolution).
        dist = np.where(first == len(s), cap, s[np.maximum(first - 1, 0)])
        # Admissible: the robot can brake on the arc before the obstacle.
        brake = v * dt + (v**2 / (2 * a) if np.isfinite(a) else 0.0)
        ok = brake < dist
        ok |= v <= 1e-9  # standing (turning in place) is always admissible
        if not ok.any():
            return self._command(0.0, 0.0, DecisionMode.BRAKE, q, path, obs)

        # heading(v, ω) at the pose after one step and a full brake along the same arc.
        px, py, th_arc = (c[:, 0] for c in arc_points(p, theta, v, w, brake[:, None]))
        th_pred = np.where(v > 1e-9, th_arc, theta + w * dt)  # turning in place
        bearing = np.arctan2(q[1] - py, q[0] - px)
        err = np.abs((bearing - th_pred + np.pi) % (2 * np.pi) - np.pi)
        heading = 1.0 - err / np.pi
        vel = v / r.v_max
        g = self.alpha * heading + self.beta * (dist / cap) + self.gamma * vel
        g[~ok] = -np.inf
        best = int(np.argmax(g))
        return self._command(float(v[best]), float(w[best]), DecisionMode.NORMAL, q, path, obs)

    def _command(
        self,
        v: float,
        w: float,
        mode: DecisionMode,
        q: FloatArray,
        path: FloatArray,
        obs: Observation,
    ) -> Decision:
        """The holonomic velocity that moves the robot to the arc's end after one step;
        for a robot with a heading the twist itself."""
        theta, dt = float(self._theta or 0.0), self.dt
        if not self.robot.kinematics.holonomic:
            self._v, self._w = v, w
            return Decision(
                velocity=v * np.array([np.cos(theta), np.sin(theta)]),
                mode=mode,
                target=q,
                path=path,
                info={"v": v, "omega": w},
                twist=np.array([v, w]),
            )
        x, y, _ = arc_points(np.zeros(2), theta, np.array([v]), np.array([w]), np.array([v * dt]))
        vel = np.array([x[0, 0], y[0, 0]]) / dt
        if v <= 1e-9:
            vel = np.zeros(2)
        self._theta = theta + w * dt
        self._v, self._w = v, w
        return Decision(
            velocity=self.feasible(vel, obs),
            mode=mode,
            target=q,
            path=path,
            info={"v": v, "omega": w},
        )
