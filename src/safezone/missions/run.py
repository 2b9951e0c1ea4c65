"""Running the explore mission and summarising it (``safezone explore``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from safezone.control import make_planner
from safezone.errors import SafezoneError
from safezone.mapping.occupancy import GridSnapshot, OccupancyGrid
from safezone.metrics.summary import summarize
from safezone.missions.coverage import covered_fraction, reachable_area
from safezone.missions.explore import DEFAULT_ORDER, ExplorePlanner
from safezone.scenario.scenario import Scenario
from safezone.sensing.lidar_perception import LidarPerception
from safezone.sim.episode import Episode
from safezone.sim.simulator import ProgressCallback, Simulator

#: Default time budget of an exploration: at least this many seconds per m² of free area.
SECONDS_PER_M2 = 0.5


@dataclass
class ExploreResult:
    """An explore run: its summary, the episode and the map the robot built.

    Attributes
    ----------
    summary
        ``summary.json``: coverage (fraction of the reachable free area observed),
        ``path_length_m``, ``time_s``, ``explore_time_s`` (when no reachable frontier was
        left; None if that never happened), Explore-Bench's ``t90_s`` and ``t_full_s`` (the
        times to 90 % and to the final coverage) and ``path_at_full_m`` (the distance driven
        by ``t_full_s``), ``collision``, ``success`` (reached the goal
        after exploring), and the usual episode metrics.
    episode
        The episode.
    built
        The robot's grid at the end.
    at_levels
        For each coverage level asked for (``run_explore``'s ``keep_at``) that was reached:
        the first step at it and the robot's grid after that step (the robot was then at
        ``episode.robot_positions[step + 1]``).
    """

    summary: dict[str, Any]
    episode: Episode
    built: GridSnapshot
    at_levels: dict[float, tuple[int, GridSnapshot]] = field(default_factory=dict)


def default_time_limit(scenario: Scenario) -> float:
    """The scenario's time limit, but at least :data:`SECONDS_PER_M2` per m² of free area."""
    xmin, ymin, xmax, ymax = scenario.world.bounds
    free = (xmax - xmin) * (ymax - ymin) - float(scenario.world.static.area)
    return max(scenario.time_limit, SECONDS_PER_M2 * free)


def run_explore(
    scenario: Scenario,
    planner: str = "safezone",
    seed: int = 0,
    time_limit: float | None = None,
    progress: ProgressCallback | None = None,
    order: str = DEFAULT_ORDER,
    keep_at: Sequence[float] = (),
    **planner_args: Any,
) -> ExploreResult:
    """Explore ``scenario`` under lidar perception with ``planner`` driving, then go to B.

    ``order``: how the next frontier is chosen (:data:`~safezone.missions.explore.ORDERS`).
    ``keep_at``: coverage levels (fractions in (0, 1]) at which to keep the robot's grid
    (:attr:`ExploreResult.at_levels`).
    """
    try:
        levels = sorted({float(v) for v in keep_at})
    except (TypeError, ValueError):
        levels = [np.nan]
    if any(not 0 < v <= 1 for v in levels):
        raise SafezoneError(f"run_explore: keep_at must be fractions in (0, 1], got {keep_at!r}")
    limit = default_time_limit(scenario) if time_limit is None else float(time_limit)
    sc = dataclasses.replace(scenario, time_limit=limit)
    mission = ExplorePlanner(make_planner(planner, **planner_args), order=order)
    sim = Simulator(sc, mission, seed=seed, perception="lidar")  # type: ignore[arg-type]
    # Coverage after every step (the simulator's ground truth, for the figures only: the
    # planner never sees it). The sensor and its grid exist once the run has started.
    curve: list[float] = []
    area: NDArray[np.bool_] | None = None
    at_levels: dict[float, tuple[int, GridSnapshot]] = {}

    def grid() -> OccupancyGrid:
        sensor = sim.sensor
        assert isinstance(sensor, LidarPerception)
        return sensor.estimator.grid

    def step_done(k: int, n: int) -> None:
        nonlocal area
        if area is None:
            area = reachable_area(sc, grid().snapshot())
        curve.append(covered_fraction(area, grid().observed))
        for level in levels:
            if level not in at_levels and curve[-1] >= level - 1e-12:
                at_levels[level] = (len(curve) - 1, grid().snapshot())
        if progress is not None:
            progress(k, n)

    ep = sim.run(step_done)
    built = grid().snapshot()
    if area is None:
        area = reachable_area(sc, built)
    base = summarize(ep)
    done = [i for i, info in enumerate(ep.infos) if not info.get("exploring", True)]
    summary = {
        "scenario": sc.name,
        "planner": planner,
        "mission": "explore",
        "seed": int(seed),
        "perception": "lidar",
        "coverage": round(covered_fraction(area, built.observed), 4),
        "path_length_m": base["path_length_m"],
        "time_s": base["time_s"],
        "explore_time_s": None if not done else round(float(ep.times[done[0]]), 3),
        "order": order,
        # Explore-Bench's figures: the time to 90 % of the reachable area observed and to all
        # of it (the first step at the final coverage when that is below 1).
        "t90_s": _first_time(ep, curve, 0.9),
        "t_full_s": _first_time(ep, curve, max(curve, default=0.0)),
        # The distance driven by then (beside a known-map route's length, the benchmark's
        # reference: :mod:`safezone.missions.known_map_route`).
        "path_at_full_m": _path_until(ep, curve, max(curve, default=0.0)),
        "coverage_curve": [round(c, 4) for c in curve],
        "collision": base["collision"],
        "collided_with": base["collided_with"],
        "at_fault": base["at_fault"],
        "robot_speed_at_contact_mps": base["robot_speed_at_contact_mps"],
        "success": base["success"],
        "timeout": base["timeout"],
        "time_limit_s": limit,
        "steps": ep.steps,
        "grid_cell_m": built.cell,
        "map_versions": int(ep.infos[-1].get("map_version", 0)) if ep.infos else 0,
        "plan_ms_median": base["plan_ms_median"],
        "plan_ms_p99": base["plan_ms_p99"],
        "perception_ms_median": float(
            np.median([i.get("perception_ms", 0.0) for i in ep.infos]) if ep.infos else 0.0
        ),
    }
    return ExploreResult(summary=summary, episode=ep, built=built, at_levels=at_levels)


def _first_step(curve: list[float], level: float) -> int | None:
    """The first step whose coverage reached ``level`` (> 0), or None."""
    hit = [k for k, c in enumerate(curve) if c >= level - 1e-12]
    return hit[0] if hit and level > 0 else None


def _path_until(ep: Episode, curve: list[float], level: float) -> float | None:
    """Distance (m) the robot drove until the end of the first step whose coverage reached
    ``level``, or None."""
    k = _first_step(curve, level)
    if k is None:
        return None
    legs = np.linalg.norm(np.diff(ep.robot_positions[: k + 2], axis=0), axis=1)
    return round(float(legs.sum()), 3)


def _first_time(ep: Episode, curve: list[float], level: float) -> float | None:
    """Time (s) after the first step whose coverage reached ``level``, or None."""
    k = _first_step(curve, level)
    return None if k is None else round(float(ep.times[k + 1]), 3)
