"""``social-force``: the robot as a social-force agent (Helbing & Molnár 1995).

The forces come from ``pysocialforce`` (Gao's implementation, cited in its docs): each step
the robot is agent 0 of a scene holding every observed person as another agent (its goal
ahead along its observed velocity), and the walls and the other objects (doors, carts,
robots) as boundary lines. The robot's acceleration is the sum of

* the driving force ``(v0·e − v)/τ`` toward the next vertex of the static shortest path
  (``v0 = v_max``, slowed onto the goal so it does not overshoot; ``τ = 0.5 s``),
* the repulsion of each person, from Helbing & Molnár's elliptical potential
  ``V0·exp(−b/σ)`` (``V0 = 2.1 m²/s²``, ``σ = 0.3 m``, a 200° field of view with weight 0.5
  behind), and
* the repulsion of each boundary, ``U0·exp(−d/R)`` (``U0 = 10 m²/s²``, ``R = 0.2 m``),

(``model="helbing-molnar"``), or pysocialforce's own default, the extended model with
Moussaïd's interaction force and an obstacle force that accounts for the agent's radius
(``model="extended"``). The velocity is integrated over one step, ``v + F·dt``, and capped
at ``v_max``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.agents.social_force import load
from safezone.control.base import register
from safezone.control.global_path import PathFollowingPlanner
from safezone.errors import SafezoneError
from safezone.geometry.shapes import point_segment_distance
from safezone.types import Decision, DecisionMode, ObjectKind, Observation, StaticMap
from safezone.world.world import map_walls

FloatArray = NDArray[np.float64]

_MODELS = ("helbing-molnar", "extended")
# Helbing & Molnár (1995): person-person potential V0·exp(-b/σ) with the step Δt of its
# ellipse, a field of view of 2φ = 200° (weight c outside), boundary potential U0·exp(-d/R).
_V0, _SIGMA, _DELTA_T = 2.1, 0.3, 2.0
_FOV_PHI, _FOV_C = 100.0, 0.5
_U0, _R = 10.0, 0.2
_RESOLUTION = 10.0  # boundary points per metre (pysocialforce's default)


def polygon_edges(geom: shapely.Geometry) -> FloatArray:
    """``(E, 4)`` edges ``(x0, y0, x1, y1)`` of every ring of a polygonal geometry, m."""
    rings = shapely.get_rings(shapely.get_parts(geom))
    out = []
    for ring in np.atleast_1d(rings):
        xy = shapely.get_coordinates(ring)
        if len(xy) >= 2:
            out.append(np.hstack([xy[:-1], xy[1:]]))
    return np.vstack(out) if out else np.zeros((0, 4))


def segment_distances(p: FloatArray, edges: FloatArray) -> FloatArray:
    """Distances (m) from point ``p`` to each edge ``(x0, y0, x1, y1)``."""
    return point_segment_distance(p, edges[:, :2], edges[:, 2:])


@register("social-force", "the robot as a social-force agent (Helbing & Molnár), pysocialforce")
class SocialForcePlanner(PathFollowingPlanner):
    """The social force model for the robot.

    Parameters
    ----------
    model
        ``"helbing-molnar"`` (the 1995 potentials) or ``"extended"`` (pysocialforce's
        default forces).
    relaxation_time
        ``τ`` of the driving force, s.
    wall_range
        Boundaries farther than this from the robot are left out (their force is below
        ``U0/R·exp(−wall_range/R)``), m.
    margin
        Wall clearance of the followed static path, m.
    """

    name = "social-force"

    def __init__(
        self,
        model: str = "helbing-molnar",
        relaxation_time: float = 0.5,
        wall_range: float = 2.0,
        margin: float = 0.02,
    ):
        if model not in _MODELS:
            raise SafezoneError(f"social-force: model must be one of {_MODELS}, got {model!r}")
        if not np.isfinite(relaxation_time) or relaxation_time <= 0:
            raise SafezoneError(
                f"social-force: relaxation_time must be > 0 s, got {relaxation_time}"
            )
        if not np.isfinite(wall_range) or wall_range <= 0:
            raise SafezoneError(f"social-force: wall_range must be > 0 m, got {wall_range}")
        self.model = model
        self.relaxation_time = float(relaxation_time)
        self.wall_range = float(wall_range)
        self.margin = float(margin)
        self._psf = load()

    def config(self) -> dict[str, Any]:
        """See :class:`~safezone.control.base.Planner`."""
        return {
            "model": self.model,
            "relaxation_time": self.relaxation_time,
            "wall_range": self.wall_range,
            "margin": self.margin,
        }

    def on_reset(self, static_map: StaticMap) -> None:
        """See :class:`~safezone.control.global_path.PathFollowingPlanner`."""
        self._set_walls(static_map)

    def _set_walls(self, static_map: StaticMap) -> None:
        walls = map_walls(static_map)
        self._walls = polygon_edges(walls)
        self._map_version = static_map.version

    def _helbing_molnar(self, state: FloatArray, lines: list[tuple[float, ...]]) -> FloatArray:
        """Helbing & Molnár's forces on agent 0 from pysocialforce's potentials.

        pysocialforce 1.1's own ``PedRepulsiveForce`` passes a (directions, distances) pair
        where its potential expects directions, so the gradient is taken here, by the same
        finite differences, with the right argument.
        """
        psf = self._psf
        su = psf.utils.stateutils
        e = su.desired_directions(state)[0]
        speeds = su.speeds(state)
        pot = psf.potentials.PedPedPotential(_DELTA_T, v0=_V0, sigma=_SIGMA)
        r_ab = pot.r_ab(state)
        h = 1e-3
        v = pot.value_r_ab(r_ab, speeds, e)
        dvdx = (pot.value_r_ab(r_ab + np.array([[[h, 0.0]]]), speeds, e) - v) / h
        dvdy = (pot.value_r_ab(r_ab + np.array([[[0.0, h]]]), speeds, e) - v) / h
        np.fill_diagonal(dvdx, 0.0)
        np.fill_diagonal(dvdy, 0.0)
        f_ab = -np.stack((dvdx, dvdy), axis=-1)
        fov = psf.fieldofview.FieldOfView(phi=_FOV_PHI, out_of_view_factor=_FOV_C)
        social = (fov(e, -f_ab)[..., None] * f_ab).sum(axis=1)[0]
        wall = np.zeros(2)
        if lines:
            points = _with_short_edges(psf.scene.EnvState(lines, _RESOLUTION), lines)
            space = psf.potentials.PedSpacePotential(points, u0=_U0, r=_R)
            wall = -space.grad_r_aB(state[:1]).sum(axis=1)[0]
        return social + wall

    def _extended(self, state: FloatArray, lines: list[tuple[float, ...]]) -> FloatArray:
        """pysocialforce's default forces (Moussaïd's interaction, radius-aware walls)."""
        f = self._psf.forces
        sim = self._psf.Simulator(state, obstacles=lines or None)
        if lines:
            sim.env._obstacles = _with_short_edges(sim.env, lines)
        sim.peds.agent_radius = self.radius
        total = np.zeros(2)
        for force in (f.SocialForce(), f.ObstacleForce()):
            force.init(sim, sim.config)
            total += force.get_force()[0]
        return total

    def plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        if obs.static_map.version != self._map_version:
            self._set_walls(obs.static_map)
        p = obs.robot.position
        v = obs.robot.velocity
        found = self.target(obs)
        if isinstance(found, Decision):
            return found
        q, path = found
        v0 = self.robot.v_max
        if np.allclose(q, path[-1]):
            v0 = min(v0, float(np.hypot(*(q - p))) / self.dt)

        people = [o for o in obs.objects if o.kind == ObjectKind.NONDETERMINISTIC]
        things = [o for o in obs.objects if o.kind != ObjectKind.NONDETERMINISTIC]
        rows = [[p[0], p[1], v[0], v[1], q[0], q[1]]]
        for o in people:
            ahead = o.position + o.velocity * 10.0
            if np.hypot(*o.velocity) < 1e-6:
                ahead = o.position + np.array([1e-3, 0.0])
            rows.append([*o.position, *o.velocity, *ahead])
        edges = [self._walls]
        for o in things:
            edges.append(polygon_edges(shapely.Polygon(o.shape + o.position)))
        near = np.vstack(edges)
        reach = self.wall_range + (self.radius if self.model == "extended" else 0.0)
        near = near[segment_distances(p, near) < reach]
        lines = [(a[0], a[2], a[1], a[3]) for a in near]  # pysocialforce: (x0, x1, y0, y1)

        state = np.array(rows, dtype=float)
        interact = self._helbing_molnar if self.model == "helbing-molnar" else self._extended
        e = (q - p) / max(float(np.hypot(*(q - p))), 1e-12)
        force = (v0 * e - v) / self.relaxation_time + interact(state, lines)
        vel = v + force * self.dt
        speed = float(np.hypot(*vel))
        if speed > self.robot.v_max:
            vel *= self.robot.v_max / speed
        return Decision(
            velocity=self.feasible(vel, obs),
            mode=DecisionMode.NORMAL,
            target=q,
            path=path,
            info={"force": [float(force[0]), float(force[1])]},
        )


def _with_short_edges(env: Any, lines: list[tuple[float, ...]]) -> list[FloatArray]:
    """pysocialforce's boundary points of each line, with its two ends for a line shorter
    than one sample spacing: pysocialforce 1.1 samples such a line with no point at all,
    and its potentials then fail on the empty array (a small polygon's edges, e.g. a
    0.3 m disc's)."""
    out = []
    for pts, (x0, x1, y0, y1) in zip(env.obstacles, lines, strict=True):
        out.append(pts if len(pts) else np.array([[x0, y0], [x1, y1]], dtype=float))
    return out
