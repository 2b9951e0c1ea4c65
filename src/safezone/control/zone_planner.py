"""What the paper's planner and its improved variant share: per-step perception of zones.

Each step: forecasts from every non-deterministic track's history → safe zones in
configuration space (one step or a horizon) → the static shortest-path field ``|SP(x, B)|``.
The subclasses differ only in how they choose the command from these.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.control.base import limit_velocity, planning_robot
from safezone.control.candidates import BudgetExceeded
from safezone.errors import SafezoneError
from safezone.planning.geodesic import GeodesicMap, geodesic_map
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.prediction.predictors import (
    Forecast,
    forecast_paths,
    make_predictor,
    predictor_names,
)
from safezone.safezones.builder import SafeZoneBuilder, ZoneSet
from safezone.types import Decision, DecisionMode, ObjectKind, Observation, RobotSpec, StaticMap

FloatArray = NDArray[np.float64]


class ZonePlannerBase:
    """Common state of the safe-zone planners.

    Parameters
    ----------
    p
        Confidence level of the error bounds (MODEL.md §4), in (0, 1).
    window
        ``H``: past (speed, heading) pairs the predictor uses.
    predictor
        ``moving-average``, ``naive-ar``, ``general-ar`` or ``kalman``.
    n_directions, samples
        Candidate resolution: rays from the robot, and points per ray.
    runaway_resolution
        Angular samples of the reachable set in run-away.
    sigma_v_min, sigma_d_min
        Floors of the per-object error spreads estimated from residuals (m/s, rad): the
        paper takes σ as given; these are the least the planner assumes.
    time_budget_ms
        None: no limit. Otherwise, a search still running after this long is abandoned and
        the robot brakes as hard as it can (mode ``brake``, ``info["budget_exceeded"]``);
        the budget is checked between rounds of the search, so an answer may come up to
        one round late.
    spread_history
        Observed steps from which each object's error spreads (σ_v, σ_d) are estimated,
        from the predictor's one-step residuals over them (never below the floors). None:
        the predictor's window alone (with ``window = 1`` no residual at all: the floors).
    sigma_prior_weight
        0: the floors are hard minima. ``n0 > 0``: they are a prior worth ``n0`` residuals
        (see :func:`safezone.prediction.predictors.spread`).
    margin
        Clearance kept from walls, m: numeric safety only (a robot driven exactly onto a
        configuration-space vertex touches the wall, and rounding can make that overlap).
    max_range
        Candidate points lie within this distance of the robot, m (rays are cast to the
        first wall or zone, at most this far). The robot moves one step and replans, so
        this bounds the work on large maps without changing the direction it takes.
    """

    name = "zone-base"

    def __init__(
        self,
        p: float = 0.95,
        window: int = 4,
        predictor: str = "moving-average",
        n_directions: int = 72,
        samples: int = 4,
        runaway_resolution: int = 32,
        sigma_v_min: float = 0.1,
        sigma_d_min: float = 0.2,
        margin: float = 0.01,
        max_range: float = 10.0,
        sigma_prior_weight: float = 0.0,
        time_budget_ms: float | None = None,
        spread_history: int | None = None,
    ):
        if not 0 < p < 1:
            raise SafezoneError(f"{self.name}: p must be in (0, 1), got {p}")
        if window < 1:
            raise SafezoneError(f"{self.name}: window must be >= 1, got {window}")
        if predictor not in predictor_names():
            valid = ", ".join(predictor_names())
            raise SafezoneError(f"{self.name}: unknown predictor {predictor!r}; valid: {valid}")
        if n_directions < 4 or samples < 1 or runaway_resolution < 8:
            raise SafezoneError(
                f"{self.name}: need n_directions >= 4, samples >= 1, runaway_resolution >= 8"
            )
        self.p = float(p)
        self.window = int(window)
        self.predictor_name = predictor
        self.n_directions = int(n_directions)
        self.samples = int(samples)
        self.runaway_resolution = int(runaway_resolution)
        if not np.isfinite(margin) or margin < 0:
            raise SafezoneError(f"{self.name}: margin must be >= 0 m, got {margin}")
        self.margin = float(margin)
        if not max_range > 0:
            raise SafezoneError(f"{self.name}: max_range must be > 0 m, got {max_range}")
        self.max_range = float(max_range)
        if sigma_v_min < 0 or sigma_d_min < 0:
            raise SafezoneError(f"{self.name}: sigma floors must be >= 0")
        self.sigma_v_min = float(sigma_v_min)
        self.sigma_d_min = float(sigma_d_min)
        if not np.isfinite(sigma_prior_weight) or sigma_prior_weight < 0:
            raise SafezoneError(
                f"{self.name}: sigma_prior_weight must be >= 0, got {sigma_prior_weight}"
            )
        self.sigma_prior_weight = float(sigma_prior_weight)
        if spread_history is not None and (
            isinstance(spread_history, bool)
            or not isinstance(spread_history, int)
            or spread_history < 1
        ):
            raise SafezoneError(
                f"{self.name}: spread_history must be an integer >= 1 or None, "
                f"got {spread_history!r}"
            )
        self.spread_history = spread_history
        if time_budget_ms is not None and not time_budget_ms > 0:
            raise SafezoneError(f"{self.name}: time_budget_ms must be > 0, got {time_budget_ms}")
        self.time_budget_ms = None if time_budget_ms is None else float(time_budget_ms)
        self._deadline: float | None = None
        self._predictor = make_predictor(
            predictor,
            window=self.window,
            sigma_v_min=self.sigma_v_min,
            sigma_d_min=self.sigma_d_min,
            prior_weight=self.sigma_prior_weight,
        )
        self._geo: GeodesicMap | None = None
        #: Observed steps handed to the predictor (0: the whole history, for the Kalman
        #: filter).
        self._history_steps = 0 if predictor == "kalman" else max(self.window, spread_history or 0)

    def config(self) -> dict[str, Any]:
        """See :class:`~safezone.control.base.Planner`."""
        return {
            "p": self.p,
            "window": self.window,
            "predictor": self.predictor_name,
            "n_directions": self.n_directions,
            "samples": self.samples,
            "runaway_resolution": self.runaway_resolution,
            "sigma_v_min": self.sigma_v_min,
            "sigma_d_min": self.sigma_d_min,
            "margin": self.margin,
            "max_range": self.max_range,
            "sigma_prior_weight": self.sigma_prior_weight,
            # (time_budget_ms only when set, so that configurations without one keep
            # their identity in results stores)
            **({"time_budget_ms": self.time_budget_ms} if self.time_budget_ms else {}),
            # (only when set, likewise)
            **({"spread_history": self.spread_history} if self.spread_history is not None else {}),
        }

    def plan(self, obs: Observation) -> Decision:
        """See :class:`~safezone.control.base.Planner` (with the time budget)."""
        budget = self.time_budget_ms
        self._deadline = None if budget is None else time.perf_counter() + budget / 1e3
        t0 = time.perf_counter()
        try:
            return self._plan(obs)
        except BudgetExceeded:
            v0 = np.asarray(obs.robot.velocity, dtype=float)
            stop = limit_velocity(np.zeros(2), v0, np.inf, self.robot.a_max, self.dt)
            return Decision(
                stop,
                DecisionMode.BRAKE,
                info={
                    "budget_exceeded": True,
                    "elapsed_ms": (time.perf_counter() - t0) * 1e3,
                },
            )

    def over_budget(self) -> bool:
        """Whether this step's time budget is spent."""
        return self._deadline is not None and time.perf_counter() > self._deadline

    def _plan(self, obs: Observation) -> Decision:  # pragma: no cover - abstract
        raise NotImplementedError

    def reset(
        self,
        goal: ArrayLike,
        static_map: StaticMap,
        robot: RobotSpec,
        dt: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        """See :class:`~safezone.control.base.Planner`."""
        self.goal = np.asarray(goal, dtype=float).reshape(2)
        self.robot = planning_robot(robot)
        self.dt = float(dt)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        #: Whether the robot has a heading (commanded in twists).
        self._turns = not robot.kinematics.holonomic
        self._load_maps(static_map)
        self._builder = self._make_builder()
        b = static_map.bounds
        self._ray_length = min(float(np.hypot(b[2] - b[0], b[3] - b[1])), self.max_range)
        # What the first step would build for this map is built now, in the setup: the
        # index of the free region's edges, and on a grid the goal's distance field (and
        # the grid's matrix layout), which a map built from sensing afterwards repairs.
        self._local_walls(self._geo_margin, self.goal)
        if isinstance(self._geo_margin, GridGeodesicMap):
            self._geo_margin.to_goal(self.goal)

    def _load_maps(self, static_map: StaticMap) -> None:
        self._geo_margin = geodesic_map(static_map, self.robot.shape, self.margin)
        self._exact_of: GeodesicMap | None = None
        self._map = static_map
        self._geo = self._geo_margin
        self._version = static_map.version

    @property
    def _geo_exact(self) -> GeodesicMap:
        """The map without the margin, built when first needed (the robot within the
        margin of a wall, or no way to the goal with it): on a map built from lidar, which
        changes every few steps, most versions never need it."""
        if self._exact_of is None:
            self._exact_of = (
                self._geo_margin
                if self.margin == 0
                else geodesic_map(self._map, self.robot.shape, 0.0)
            )
        return self._exact_of

    def _make_builder(self) -> SafeZoneBuilder:
        return SafeZoneBuilder(self.robot.shape, self.p)

    def _sync_map(self, obs: Observation) -> GeodesicMap:
        """The map for this step: walls grown by the margin, or the exact ones while the
        robot stands within the margin of a wall (e.g. at its start)."""
        if obs.static_map.version != self._version:
            self._load_maps(obs.static_map)
        inside = self._geo_margin.graph.contains(obs.robot.position)[0]
        self._geo = self._geo_margin if inside else self._geo_exact
        self._static_boundary = self._local_walls(self._geo, np.asarray(obs.robot.position))
        return self._geo

    def _local_walls(self, geo: GeodesicMap, at: FloatArray) -> FloatArray:
        """The free region's boundary edges ``(E, 2, 2)`` within ray reach of ``at`` (m)."""
        # Cached per map object, holding the map itself: an ``id()`` alone is reused by
        # the next map once the old one is freed, which handed a planner the walls of an
        # earlier map (results then depended on what the process had run before).
        cache: list[tuple[GeodesicMap, FloatArray, shapely.STRtree]] = getattr(
            self, "_edge_trees", []
        )
        hit = next((c for c in cache if c[0] is geo), None)
        if hit is None:
            parts = shapely.get_parts(geo.graph.free.boundary)
            edges = []
            for line in parts:
                c = shapely.get_coordinates(line)
                edges.append(np.stack([c[:-1], c[1:]], axis=1))
            arr = np.concatenate(edges) if edges else np.zeros((0, 2, 2))
            hit = (geo, arr, shapely.STRtree(shapely.linestrings(arr)))
            self._edge_trees = [*cache[-3:], hit]
        _, arr, tree = hit
        r = self._ray_length
        idx = tree.query(shapely.box(at[0] - r, at[1] - r, at[0] + r, at[1] + r))
        return arr[idx]

    def forecasts(self, obs: Observation, steps: int) -> list[Forecast | None]:
        """Forecast of each non-deterministic object (None for the others)."""
        out: list[Forecast | None] = [None] * len(obs.objects)
        which, histories = [], []
        for i, o in enumerate(obs.objects):
            if o.kind == ObjectKind.NONDETERMINISTIC:
                h = o.history[-(self._history_steps + 1) :] if self._history_steps else o.history
                if len(h) < 2:  # nothing observed yet but the current velocity
                    h = np.vstack([o.position - o.velocity * self.dt, o.position])
                which.append(i)
                histories.append(h)
        many = getattr(self._predictor, "forecast_many", None)
        fs = (
            many(histories, self.dt, steps, self.rng)
            if many is not None
            else [self._predictor.forecast(h, self.dt, steps, self.rng) for h in histories]
        )
        for i, f in zip(which, fs, strict=True):
            out[i] = f
        return out

    def unreachable(self, act: FloatArray, v0: FloatArray) -> Decision | None:
        """A braking NO_PATH decision when the goal cannot be reached on the static map."""
        assert self._geo is not None
        # (reused by fixed_candidates, which needs only the path's next vertex, and by
        # safezone's ranking through the next bend on a grid map, the one after it too)
        self._path = self._geo.path(act, self.goal, start_only=2)
        if self._path is not None:
            return None
        if np.isfinite(self._geo_exact.to_goal(self.goal).distance(act)[0]):
            return None
        v = limit_velocity(np.zeros(2), v0, self.robot.v_max, self.robot.a_max, self.dt)
        return Decision(v, DecisionMode.NO_PATH)

    def fixed_candidates(self, act: FloatArray) -> FloatArray:
        """The goal and the first vertex of the static shortest path from ``act`` (m): the
        map vertex where the best route bends (MODEL.md §5 allows map vertices)."""
        assert self._geo is not None
        pts = [self.goal]
        path = getattr(self, "_path", None)
        if path is None or not np.array_equal(path[0], act):
            path = self._geo.path(act, self.goal, start_only=True)
        if path is not None:
            ahead = path[1:-1][np.linalg.norm(path[1:-1] - act, axis=1) > 1e-3]
            if len(ahead):
                pts.append(ahead[0])
        return np.array(pts)

    def predicted(
        self, obs: Observation, forecasts: list[Forecast | None], steps: int
    ) -> dict[str, list[list[float]]]:
        """Predicted positions of each moving object for ``steps`` steps (for plots), m."""
        out: dict[str, list[list[float]]] = {}
        fc = [j for j, f in enumerate(forecasts) if f is not None]
        paths: dict[int, list[list[float]]] = {}
        if fc:  # (all at once, each at its first step's speed and heading)
            speed = np.array([forecasts[j].speed[0] for j in fc])  # type: ignore[union-attr]
            heading = np.array([forecasts[j].heading[0] for j in fc])  # type: ignore[union-attr]
            start = np.array([obs.objects[j].position for j in fc], dtype=float)
            pos = forecast_paths(
                start,
                np.repeat(speed[:, None], steps, axis=1),
                np.repeat(heading[:, None], steps, axis=1),
                self.dt,
            )
            paths = dict(zip(fc, np.round(pos, 4).tolist(), strict=True))
        k = np.arange(1, steps + 1)[:, None]
        for j, (o, f) in enumerate(zip(obs.objects, forecasts, strict=True)):
            if f is not None:
                out[str(o.id)] = paths[j]
            elif np.any(o.velocity != 0):
                out[str(o.id)] = np.round(o.position + k * o.velocity * self.dt, 4).tolist()
        return out

    def zones(self, obs: Observation, horizon: int) -> ZoneSet:
        """Safe zones of every object for ``k = 1..horizon``."""
        return self._builder.build(obs.objects, self.forecasts(obs, 1), self.dt, horizon)
