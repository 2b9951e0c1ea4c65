"""``paper``: the one-step decision rule of the paper, faithfully (MODEL.md §5).

Each step: ``SZ_{t+1}`` = union of all objects' one-step safe zones in configuration space.
``Q = argmin |SP(x, B)|`` over candidate points ``x`` outside ``SZ_{t+1}`` whose segment from
the robot meets neither ``SZ_{t+1}`` nor a wall (exact test); speed
``min(v_max, |Q − act|/dt)`` toward ``Q``, under ``a_max``. With no admissible point, run away:
the best point of the skip zone ``D = C_r \\ SZ_{t+1}``, or, when ``D`` is empty, the point of
``C_r`` that the threatening objects are least likely to reach (sum of the densities of the
heading and speed errors each would need), then the one nearest the goal.

A robot with a heading (differential drive, car-like) drives toward ``Q`` along the arc
its tracking controller gives (:func:`safezone.kinematics.track`); ``Q`` is admissible
only if that first step's arc also avoids ``SZ_{t+1}`` and the walls, and the command is
its twist. Run-away points are tracked likewise.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.control.base import along_direction, limit_velocity, register
from safezone.control.candidates import lazy_argmin, ray_candidates, reachable_samples
from safezone.control.zone_planner import ZonePlannerBase
from safezone.kinematics import integrate, track, world_velocity
from safezone.prediction.errors import heading_error_pdf, speed_error_pdf
from safezone.prediction.predictors import Forecast, wrap
from safezone.safezones.builder import ZoneSet
from safezone.types import Decision, DecisionMode, ObjectKind, Observation

FloatArray = NDArray[np.float64]

#: A robot with a heading: its first step's arc toward Q is tested as this many chords.
ARC_CHORDS = 4


@register("paper", "the paper's one-step safe-zone rule with run-away (faithful)")
class PaperPlanner(ZonePlannerBase):
    """The paper's planner. Parameters: see :class:`ZonePlannerBase`."""

    name = "paper"

    def _plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner`."""
        geo = self._sync_map(obs)
        act = np.asarray(obs.robot.position, dtype=float)
        v0 = np.asarray(obs.robot.velocity, dtype=float)
        stuck = self.unreachable(act, v0)
        if stuck is not None:
            return stuck
        forecasts = self.forecasts(obs, 1)
        zs = self._builder.build(obs.objects, forecasts, self.dt, 1)
        dist = geo.to_goal(self.goal)
        zones_out = [zs.geometry(1)]
        if np.linalg.norm(self.goal - act) < 1e-9:
            return Decision(np.zeros(2), DecisionMode.AT_GOAL, target=self.goal, zones=zones_out)

        cands = ray_candidates(
            act,
            self.n_directions,
            self.samples,
            self._ray_length,
            [self._static_boundary, zs.boundary(1)],
        )
        cands = np.vstack([self.fixed_candidates(act), cands])
        i, _ = lazy_argmin(
            cands,
            np.linalg.norm(cands - self.goal, axis=1),
            dist.distance,
            lambda pts: self._admissible(act, pts, zs, obs),
            stop=self.over_budget,
        )
        if i >= 0:
            q = cands[i]
            if self._turns:  # the arc of its first step toward Q, checked as admitted
                tw = self._arcs_toward(obs, q[None])[0]
                return Decision(
                    world_velocity(tw[None], obs.robot.heading)[0],
                    DecisionMode.NORMAL,
                    target=q,
                    zones=zones_out,
                    info={"predicted": self.predicted(obs, forecasts, 1)},
                    twist=tw,
                )
            d = float(np.linalg.norm(q - act))
            v = along_direction(
                q - act, min(self.robot.v_max, d / self.dt), v0, self.robot.a_max, self.dt
            )
            return Decision(
                v,
                DecisionMode.NORMAL,
                target=q,
                zones=zones_out,
                info={"predicted": self.predicted(obs, forecasts, 1)},
            )
        dec = self._run_away(obs, act, v0, zs, forecasts, zones_out)
        dec.info["predicted"] = self.predicted(obs, forecasts, 1)
        return dec

    def _admissible(
        self, act: FloatArray, pts: FloatArray, zs: ZoneSet, obs: Observation | None = None
    ) -> NDArray[np.bool_]:
        """Exact test: the segment from ``act`` to each point avoids the zone and the walls;
        for a robot with a heading also the arc it drives in its first step toward the
        point (cut into :data:`ARC_CHORDS` chords)."""
        assert self._geo is not None
        start = np.broadcast_to(act, pts.shape)
        ok = ~zs.meets_segments(start, pts, 1) & self._geo.graph.visible(act, pts)
        if obs is None or not self._turns or not ok.any():
            return ok
        idx = np.flatnonzero(ok)
        tw = self._arcs_toward(obs, pts[idx])
        pose = np.array([*act, obs.robot.heading])
        f = np.linspace(0.0, 1.0, ARC_CHORDS + 1)
        path = integrate(pose[None, None, :], tw[:, None, :], f[None, :] * self.dt)[..., :2]
        a = path[:, :-1].reshape(-1, 2)
        b = path[:, 1:].reshape(-1, 2)
        clear = ~zs.meets_segments(a, b, 1) & self._geo.graph.visible(a, b)
        ok[idx] = clear.reshape(len(idx), ARC_CHORDS).all(axis=1)
        return ok

    def _arcs_toward(self, obs: Observation, pts: FloatArray) -> FloatArray:
        """The twists ``(K, 2)`` a robot with a heading drives toward each point at the
        paper's speed ``min(v_max, |Q − act|/dt)`` (tracked:
        :func:`safezone.kinematics.track`)."""
        r = self.robot
        rel = pts - np.asarray(obs.robot.position, dtype=float)
        d = np.hypot(rel[:, 0], rel[:, 1])
        speed = np.minimum(r.v_max, d / self.dt)
        u = rel * (speed / np.maximum(d, 1e-12))[:, None]
        cur = np.zeros(2) if obs.robot.twist is None else np.asarray(obs.robot.twist, float)
        return track(r.kinematics, u, obs.robot.heading, cur[None], r.v_max, r.a_max, self.dt)

    def _run_away(
        self,
        obs: Observation,
        act: FloatArray,
        v0: FloatArray,
        zs: ZoneSet,
        forecasts: list[Forecast | None],
        zones_out: list[shapely.Geometry],
    ) -> Decision:
        geo = self._geo
        assert geo is not None
        reach = reachable_samples(
            act, v0, self.robot.v_max, self.robot.a_max, self.dt, self.runaway_resolution
        )
        reach = reach[geo.graph.visible(act, reach)]
        if len(reach) == 0:
            v = limit_velocity(np.zeros(2), v0, self.robot.v_max, self.robot.a_max, self.dt)
            return Decision(v, DecisionMode.BRAKE, zones=zones_out)
        outside = ~zs.contains_points(reach, 1)
        dist = geo.to_goal(self.goal)
        if outside.any():
            skip = reach[outside]
            q = skip[int(np.argmin(dist.distance(skip)))]
            mode = DecisionMode.SKIP_ZONE
        else:
            threat = zs.containing(act, 1)
            score = self._threat_density(obs, forecasts, threat, reach)
            best = score <= score.min() * (1 + 1e-6) + 1e-12  # exact ties: nearest the goal
            m = reach[best]
            q = m[int(np.argmin(dist.distance(m)))]
            mode = DecisionMode.LEAST_PROBABILITY
        v = limit_velocity((q - act) / self.dt, v0, self.robot.v_max, self.robot.a_max, self.dt)
        return Decision(v, mode, target=q, zones=zones_out)

    def _threat_density(
        self,
        obs: Observation,
        forecasts: list[Forecast | None],
        threat: NDArray[np.int64],
        pts: FloatArray,
    ) -> FloatArray:
        """``Σ_j [P_j(Δθ needed) + P_j(Δv needed)]`` at each point (MODEL.md §5).

        For object ``j`` at ``q_j`` with expected heading ``d_j`` and speed ``v_j``, reaching
        ``x`` in one step needs ``Δθ = wrap(angle(x − q_j) − d_j)`` and
        ``Δv = |x − q_j|/dt − v_j``. A deterministic or static object cannot deviate: its
        density is infinite inside its zone and zero outside.
        """
        score = np.zeros(len(pts))
        for j in threat:
            o = obs.objects[int(j)]
            f = forecasts[int(j)]
            if o.kind != ObjectKind.NONDETERMINISTIC or f is None:
                continue  # Dirac errors: every reachable point is inside its zone alike
            rel = pts - o.position
            need_d = wrap(np.arctan2(rel[:, 1], rel[:, 0]) - f.heading[0])
            need_v = np.hypot(rel[:, 0], rel[:, 1]) / self.dt - f.speed[0]
            score += heading_error_pdf(need_d, f.sigma_d, f.stopped)
            score += speed_error_pdf(need_v, float(f.speed[0]), f.sigma_v)
        return score
