"""Benchmark suites: seeded generators of episodes.

An episode is identified by ``(suite, seed, index)``: its scenario document and its
simulation seed follow from these alone, so every planner of a run (and of any later run)
sees exactly the same episode. Scenario documents are plain mappings validated by the
scenario schema, so any episode can be written out as a YAML file and run on its own.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from safezone.errors import ScenarioError, UnknownNameError
from safezone.geometry.shapes import point_segment_distance
from safezone.scenario.builtin import movingai_scenario_data
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.movingai import load_builtin
from safezone.scenario.pedestrians import (
    SAMPLE_PERIOD,
    PedestrianScene,
    load_scene,
    scene_names,
)
from safezone.scenario.scenario import Scenario, build_scenario
from safezone.world.crowd import orca_crowd

FloatArray = NDArray[np.float64]

#: Draws of an episode before the generator is declared broken.
_ATTEMPTS = 50
#: CrowdNav's discomfort distance, m (time closer than this to a human is reported).
DISCOMFORT_DIST = 0.2


@dataclass(frozen=True)
class EpisodeSpec:
    """One benchmark episode.

    Attributes
    ----------
    suite, seed, index
        Its identity.
    sim_seed
        Seed of the simulation (random movers, planners that sample).
    data
        The scenario document (validated by :func:`scenario`).
    """

    suite: str
    seed: int
    index: int
    sim_seed: int
    data: dict[str, Any]

    def scenario(self) -> Scenario:
        """The scenario, validated and built (once: it holds no state of a run)."""
        built = self.__dict__.get("_built")
        if built is None:
            src = f"{self.suite}#{self.index}"
            built = build_scenario(spec_from_mapping(self.data, src), source=src)
            object.__setattr__(self, "_built", built)
        return built


@dataclass(frozen=True)
class Suite:
    """A named generator of episodes."""

    name: str
    description: str
    default_episodes: int
    generate: Callable[[np.random.Generator, int], dict[str, Any]]
    #: The part of the suite an episode belongs to (a pedestrian scene, a map), for
    #: reports that break results down; None: one part.
    group: Callable[[int], str] | None = None
    #: Bumped whenever the suite draws different episodes for the same (seed, index), so
    #: that a results store never mixes rows of the old episodes with the new ones.
    version: int = 1

    def episode(self, index: int, seed: int = 0) -> EpisodeSpec:
        """Episode ``index`` of the run seeded ``seed``."""
        ss = np.random.SeedSequence([int(seed), int(index), zlib.crc32(self.name.encode())])
        gen_ss, sim_ss = ss.spawn(2)
        rng = np.random.default_rng(gen_ss)
        last: ScenarioError | None = None
        for _ in range(_ATTEMPTS):
            data = self.generate(rng, int(index))
            data["name"] = f"{self.name}#{index}"
            ep = EpisodeSpec(
                suite=self.name,
                seed=int(seed),
                index=int(index),
                sim_seed=int(sim_ss.generate_state(1)[0]),
                data=data,
            )
            try:
                ep.scenario()  # drawn again if invalid (e.g. a mover on the robot's start)
            except ScenarioError as exc:
                last = exc
                continue
            return ep
        raise ScenarioError(
            f"no valid episode in {_ATTEMPTS} draws; last: {last}", source=f"{self.name}#{index}"
        )


def _disc(r: float, resolution: int = 16) -> dict[str, Any]:
    return {"type": "disc", "radius": r, "resolution": resolution}


def _replayed(
    name: str, positions: np.ndarray, dt: float, radius: float, resolution: int = 16
) -> dict[str, Any]:
    """A human replaying precomputed positions (holding its end point afterwards)."""
    return {
        "name": name,
        "shape": _disc(radius, resolution),
        "motion": {
            "type": "trajectory",
            "times": [round(k * dt, 9) for k in range(len(positions))],
            "points": np.round(positions, 6).tolist(),
            "outside": "hold",
        },
    }


# --------------------------------------------------------------------------- CrowdNav


@dataclass(frozen=True)
class CrowdNavConfig:
    """CrowdNav's test setting (Chen et al., ICRA 2019; their code's defaults).

    Attributes are metres, seconds and m/s.
    """

    humans: int = 5
    circle_radius: float = 4.0
    square_width: float = 10.0
    human_radius: float = 0.3
    v_pref: float = 1.0
    robot_radius: float = 0.3
    robot_start: tuple[float, float] = (0.0, -4.0)
    robot_goal: tuple[float, float] = (0.0, 4.0)
    dt: float = 0.25
    time_limit: float = 25.0
    discomfort_dist: float = DISCOMFORT_DIST
    #: Vertices of the polygons that stand for CrowdNav's discs (they circumscribe them:
    #: 32 vertices make them 0.5 % larger).
    disc_resolution: int = 32


def _circle_humans(rng: np.random.Generator, cfg: CrowdNavConfig) -> tuple[np.ndarray, np.ndarray]:
    """CrowdNav's circle crossing: a point on the circle plus uniform noise of ±v_pref/2 in
    x and y, walking to the opposite point; redrawn while closer than
    ``2 radii + discomfort`` to any agent's start or goal."""
    agents_p = [np.array(cfg.robot_start)]
    agents_g = [np.array(cfg.robot_goal)]
    radii = [cfg.robot_radius]
    for _ in range(cfg.humans):
        while True:
            angle = rng.random() * np.pi * 2
            px_noise = (rng.random() - 0.5) * cfg.v_pref
            py_noise = (rng.random() - 0.5) * cfg.v_pref
            p = np.array(
                [
                    cfg.circle_radius * np.cos(angle) + px_noise,
                    cfg.circle_radius * np.sin(angle) + py_noise,
                ]
            )
            ok = all(
                np.linalg.norm(p - ap) >= cfg.human_radius + r + cfg.discomfort_dist
                and np.linalg.norm(p - ag) >= cfg.human_radius + r + cfg.discomfort_dist
                for ap, ag, r in zip(agents_p, agents_g, radii, strict=True)
            )
            if ok:
                break
        agents_p.append(p)
        agents_g.append(-p)
        radii.append(cfg.human_radius)
    return np.array(agents_p[1:]), np.array(agents_g[1:])


def _square_humans(rng: np.random.Generator, cfg: CrowdNavConfig) -> tuple[np.ndarray, np.ndarray]:
    """CrowdNav's square crossing: start on one side (x sign random) of a square of width
    ``square_width``, goal on the other; starts kept clear of the agents' starts and goals
    clear of their goals."""
    agents_p = [np.array(cfg.robot_start)]
    agents_g = [np.array(cfg.robot_goal)]
    radii = [cfg.robot_radius]
    w = cfg.square_width
    for _ in range(cfg.humans):
        sign = -1.0 if rng.random() > 0.5 else 1.0
        while True:
            p = np.array([rng.random() * w * 0.5 * sign, (rng.random() - 0.5) * w])
            if all(
                np.linalg.norm(p - ap) >= cfg.human_radius + r + cfg.discomfort_dist
                for ap, r in zip(agents_p, radii, strict=True)
            ):
                break
        while True:
            g = np.array([rng.random() * w * 0.5 * -sign, (rng.random() - 0.5) * w])
            if all(
                np.linalg.norm(g - ag) >= cfg.human_radius + r + cfg.discomfort_dist
                for ag, r in zip(agents_g, radii, strict=True)
            ):
                break
        agents_p.append(p)
        agents_g.append(g)
        radii.append(cfg.human_radius)
    return np.array(agents_p[1:]), np.array(agents_g[1:])


def crowdnav_document(
    starts: np.ndarray, goals: np.ndarray, cfg: CrowdNavConfig, name: str
) -> dict[str, Any]:
    """The scenario of CrowdNav humans walking from ``starts`` to ``goals`` under ORCA,
    ignoring the robot (their motion is computed here, once)."""
    steps = int(np.ceil(cfg.time_limit / cfg.dt - 1e-9))
    traj = orca_crowd(starts, goals, cfg.dt, steps, cfg.human_radius, cfg.v_pref)
    half = max(cfg.circle_radius, cfg.square_width / 2) + 6.0
    return {
        "name": name,
        "description": "CrowdNav: humans driven by ORCA, ignoring the robot",
        "dt": cfg.dt,
        "time_limit": cfg.time_limit,
        "bounds": [-half, -half, half, half],
        "robot": {
            "shape": _disc(cfg.robot_radius, cfg.disc_resolution),
            "start": list(cfg.robot_start),
            "goal": list(cfg.robot_goal),
            "v_max": cfg.v_pref,
            "goal_tolerance": cfg.robot_radius,
        },
        "objects": [
            _replayed(f"human-{i}", traj[:, i], cfg.dt, cfg.human_radius, cfg.disc_resolution)
            for i in range(len(starts))
        ],
        # ORCA (RVO2) never lets an agent exceed its maximum speed, the preferred speed.
        "max_speeds": {"nondeterministic": cfg.v_pref},
    }


def _crowdnav(layout: str, cfg: CrowdNavConfig) -> Callable[[np.random.Generator, int], dict]:  # type: ignore[type-arg]
    draw = _circle_humans if layout == "circle" else _square_humans

    def generate(rng: np.random.Generator, index: int) -> dict[str, Any]:
        starts, goals = draw(rng, cfg)
        return crowdnav_document(starts, goals, cfg, f"crowdnav-{layout}")

    return generate


_R20 = 6.0 * np.sqrt(2.0)
CROWD_20 = CrowdNavConfig(
    humans=20,
    circle_radius=float(_R20),
    robot_start=(0.0, -float(_R20)),
    robot_goal=(0.0, float(_R20)),
    time_limit=50.0,
)


# --------------------------------------------------------------------------- paper-world


def _paper_world(rng: np.random.Generator, index: int) -> dict[str, Any]:
    """The ``default`` hall with everything that moves drawn at random: the door's phase,
    the patrol's starting corner and direction, four random movers (position, heading,
    speed, error spreads, stops) and the robot's start and goal on either side."""
    walls = [
        {
            "name": "wall-south",
            "shape": {"type": "polygon", "vertices": [[7.9, 0], [8.1, 0], [8.1, 4], [7.9, 4]]},
        },
        {
            "name": "wall-middle",
            "shape": {"type": "polygon", "vertices": [[7.9, 6], [8.1, 6], [8.1, 8.2], [7.9, 8.2]]},
        },
        {
            "name": "counter",
            "shape": {
                "type": "polygon",
                "vertices": [[3, 1.5], [5.5, 1.5], [5.5, 2.3], [3.8, 2.3], [3.8, 3.5], [3, 3.5]],
            },
        },
        {"name": "pillar", "shape": _disc(0.4), "position": [11.5, 6.5]},
    ]
    corners = [[10.0, 2.0], [10.0, 8.0], [13.5, 8.0], [13.5, 2.0]]
    k = int(rng.integers(4))
    corners = corners[k:] + corners[:k]
    if rng.random() < 0.5:
        corners = corners[::-1]
    movers = [
        {
            "name": "door",
            "shape": {"type": "rectangle", "width": 0.15, "height": 2.0},
            "position": [8.0, 5.0],
            "motion": {
                "type": "door",
                "open_offset": [0.0, -2.0],
                "closed_time": 6,
                "open_time": 8,
                "speed": 0.8,
                "phase": round(float(rng.uniform(0, 19)), 3),
            },
        },
        {
            "name": "patrol-robot",
            "shape": {"type": "rectangle", "width": 0.6, "height": 0.4},
            "motion": {
                "type": "waypoints",
                "points": corners,
                "speed": round(float(rng.uniform(0.4, 0.8)), 3),
            },
        },
    ]
    start = [round(float(rng.uniform(1.0, 2.0)), 3), round(float(rng.uniform(2.0, 8.5)), 3)]
    goal = [round(float(rng.uniform(14.0, 15.0)), 3), round(float(rng.uniform(1.0, 9.0)), 3)]
    people = []
    for i in range(4):
        people.append(
            {
                "name": f"person-{i + 1}",
                "shape": _disc(0.25),
                "position": [
                    round(float(rng.uniform(2.5, 15.0)), 3),
                    round(float(rng.uniform(0.6, 9.4)), 3),
                ],
                "motion": {
                    "type": "random",
                    "speed": round(float(rng.uniform(0.5, 1.0)), 3),
                    "heading": round(float(rng.uniform(0, 2 * np.pi)), 4),
                    "sigma_v": round(float(rng.uniform(0.05, 0.15)), 3),
                    "sigma_d": round(float(rng.uniform(0.15, 0.35)), 3),
                    "p_stop": 0.02 if rng.random() < 0.5 else 0.0,
                    "stop_steps": 6,
                },
            }
        )
    return {
        "description": "the default hall, its movers drawn at random",
        "dt": 0.25,
        "time_limit": 60.0,
        "bounds": [0, 0, 16, 10],
        "robot": {
            "shape": _disc(0.3),
            "start": start,
            "goal": goal,
            "v_max": 1.0,
            "a_max": 2.0,
            "goal_tolerance": 0.1,
        },
        "objects": walls + movers + people,
        # The random movers' speed is their nominal one plus a normal error: 5 sigma_v
        # above it is what they can really do (exceeded with probability 3e-7 a step).
        "max_speeds": {"random_sigmas": 5.0},
    }


# --------------------------------------------------------------------------- runaway


def _runaway(rng: np.random.Generator, index: int) -> dict[str, Any]:
    """The paper's high-risk case: 2 to 4 movers close around the robot, aimed at it (small
    heading errors), the goal 6 m away in a random direction."""
    n = int(rng.integers(2, 5))
    base = rng.uniform(0, 2 * np.pi)
    movers = []
    for i in range(n):
        ang = base + 2 * np.pi * i / n + rng.uniform(-0.3, 0.3)
        dist = rng.uniform(1.0, 2.5)
        pos = dist * np.array([np.cos(ang), np.sin(ang)])
        heading = (ang + np.pi + rng.normal(0.0, 0.05)) % (2 * np.pi)
        movers.append(
            {
                "name": f"mover-{i + 1}",
                "shape": _disc(0.25),
                "position": np.round(pos, 4).tolist(),
                "motion": {
                    "type": "random",
                    "speed": round(float(rng.uniform(0.6, 1.0)), 3),
                    "heading": round(float(heading), 4),
                    "sigma_v": 0.05,
                    "sigma_d": 0.1,
                },
            }
        )
    g = rng.uniform(0, 2 * np.pi)
    return {
        "description": "movers aimed at the robot",
        "dt": 0.25,
        "time_limit": 30.0,
        "bounds": [-9, -9, 9, 9],
        "robot": {
            "shape": _disc(0.3),
            "start": [0.0, 0.0],
            "goal": np.round(6.0 * np.array([np.cos(g), np.sin(g)]), 4).tolist(),
            "v_max": 1.0,
            "goal_tolerance": 0.1,
        },
        "objects": movers,
        "max_speeds": {"random_sigmas": 5.0},
    }


# --------------------------------------------------------------------------- maps

#: Maps of the ``maps`` suite, and the longest problems taken from them (m).
MAPS = ("arena", "lak303d")
_MAX_MAP_PROBLEM = 40.0


def _maps(rng: np.random.Generator, index: int) -> dict[str, Any]:
    """A problem of a Moving AI map's ``.scen`` (no longer than 40 m), drawn at random."""
    name = MAPS[index % len(MAPS)]
    _, lines = load_builtin(name)
    ok = [i for i, ln in enumerate(lines) if 0.5 * ln.optimal_length <= _MAX_MAP_PROBLEM]
    for _ in range(200):
        i = int(ok[int(rng.integers(len(ok)))])
        try:
            data = movingai_scenario_data(name, i)
        except ScenarioError:
            continue
        data["time_limit"] = 200.0
        data["description"] = f"{data['name']}: {data['description']}"
        return data
    raise ScenarioError(f"no solvable problem drawn from map {name}", source="maps")


# --------------------------------------------------------------------------- pedestrians

#: Length of a pedestrian episode, s.
PEDESTRIAN_WINDOW = 40.0
#: Half-width (m) of the corridor about the robot's straight line in which nobody should
#: enter the recording during the window (the robot's path strays from the line); where no
#: window of a scene allows it, the window whose entries keep farthest from the line, and
#: never nearer than the robot's and a person's radii and the discomfort distance.
ENTRY_CORRIDOR = 2.0
#: Windows tried per episode.
_WINDOW_TRIES = 200
#: Nobody comes within the robot's and a person's radii and the discomfort distance of the
#: robot's start over this long from the window's beginning, s.
START_CLEAR_S = 2.0
#: Longest time (s) one person may stay next to the goal during the window.
GOAL_BLOCKED_S = 4.0


def _pedestrians(rng: np.random.Generator, index: int) -> dict[str, Any]:
    scenes = scene_names()
    return _pedestrian_episode(load_scene(scenes[index % len(scenes)]), rng)


def pedestrian_suite(
    paths: list[str], frame_period: float | None = None, episodes: int = 100
) -> Suite:
    """The ``pedestrians`` suite over a user's own recordings (ETH/UCY ``frame id x y``
    files, see :func:`~safezone.scenario.pedestrians.load_recording`): the same windows,
    crossings and entry rules as over the shipped scenes, episode ``i`` on recording
    ``i mod len(paths)``. Its name holds the files' stems and a digest of their contents,
    so that results of other data are never taken for these.
    """
    import hashlib

    from safezone.scenario.pedestrians import load_recording

    if not paths:
        raise ScenarioError("--data: give at least one recording", source="pedestrians")
    scenes = [load_recording(str(p), frame_period) for p in paths]
    h = hashlib.sha1()
    for sc in scenes:  # the people's times and positions, as read
        for t, xy in sc.tracks:
            h.update(t.tobytes())
            h.update(xy.tobytes())
    stems = [sc.name.replace("+", "_").replace("@", "_") for sc in scenes]
    name = f"pedestrians:{'+'.join(stems)}@{h.hexdigest()[:10]}"

    def generate(rng: np.random.Generator, index: int) -> dict[str, Any]:
        return _pedestrian_episode(scenes[index % len(scenes)], rng)

    return Suite(
        name,
        f"real people of {', '.join(sc.name for sc in scenes)} replayed",
        episodes,
        generate,
        group=lambda i: stems[i % len(stems)],
        version=_SUITES["pedestrians"].version,
    )


def episode_group(suite: str, index: int) -> str | None:
    """The part (a scene, a map) episode ``index`` of ``suite`` belongs to, or None: from
    the registry, or from the name of a suite over a user's recordings (their stems)."""
    if suite in _SUITES:
        group = _SUITES[suite].group
        return None if group is None else group(index)
    if suite.startswith("pedestrians:"):
        stems = suite.removeprefix("pedestrians:").rsplit("@", 1)[0].split("+")
        return stems[index % len(stems)]
    return None


def _pedestrian_episode(scene: PedestrianScene, rng: np.random.Generator) -> dict[str, Any]:
    """Real people replayed as discs of radius 0.3 m (interpolated between the 0.4 s
    samples, not reacting to the robot). A time window of the scene is drawn; the robot
    crosses the busy part of it (the 10–90 % box of the people's positions), from one side
    to the other, its start kept clear of everyone for :data:`START_CLEAR_S`, its goal not
    taken by someone standing there, and people entering the recording kept out of a
    corridor about its line (:data:`ENTRY_CORRIDOR`)."""
    radius, clear = 0.3, 0.3 + 0.3 + DISCOMFORT_DIST
    best: tuple[float, dict[str, Any]] | None = None
    for _ in range(_WINDOW_TRIES):
        t0 = float(rng.uniform(0.0, max(scene.duration - PEDESTRIAN_WINDOW, 0.0)))
        t1 = t0 + PEDESTRIAN_WINDOW
        who = scene.present(t0, t1)
        if len(who) < 3:
            continue
        pts = np.vstack([xy[(t >= t0) & (t <= t1)] for t, xy in (scene.tracks[i] for i in who)])
        lo, hi = np.percentile(pts, 10, axis=0), np.percentile(pts, 90, axis=0)
        centre = (lo + hi) / 2
        ext = hi - lo
        axis = 0 if ext[0] >= ext[1] else 1
        ang = (0.0 if axis == 0 else np.pi / 2) + rng.uniform(-np.pi / 6, np.pi / 6)
        if rng.random() < 0.5:
            ang += np.pi
        u = np.array([np.cos(ang), np.sin(ang)])
        half = max(3.0, 0.5 * float(ext[axis]))
        start, goal = centre - half * u, centre + half * u
        # The start is clear of everyone over the first START_CLEAR_S seconds (a person
        # walking through it at once would hit a robot that had no time to move).
        early = []
        for i in who:
            t, xy = scene.tracks[i]
            at = np.concatenate([[t0], t[(t > t0) & (t <= t0 + START_CLEAR_S)]])
            at = at[(at >= t[0]) & (at <= t[-1])]
            if len(at):
                early.append(
                    np.column_stack([np.interp(at, t, xy[:, 0]), np.interp(at, t, xy[:, 1])])
                )
        if early and np.min(np.linalg.norm(np.vstack(early) - start, axis=1)) < clear:
            continue
        # The goal is not taken by someone who stands there (nobody within ``clear`` of it
        # for more than GOAL_BLOCKED_S of the window): no robot could arrive.
        if _blocked_for(scene, who, t0, t1, goal, clear) > GOAL_BLOCKED_S:
            continue
        # Nobody should appear (enter the recording) next to the robot's way: it could not
        # have seen them coming (counted as "appeared in contact", not as its fault).
        entries = [scene.tracks[i][1][0] for i in who if t0 < scene.tracks[i][0][0] <= t1]
        gap = (
            float(point_segment_distance(np.array(entries), start, goal).min())
            if entries
            else np.inf
        )
        if gap < clear or (best is not None and gap <= best[0]):
            continue
        best = (gap, _pedestrian_document(scene, t0, who, pts, start, goal, radius))
        if gap >= ENTRY_CORRIDOR:
            break
    if best is None:
        raise ScenarioError(
            f"no episode could be drawn from scene {scene.name}", source="pedestrians"
        )
    return best[1]


def _blocked_for(
    scene: PedestrianScene, who: list[int], t0: float, t1: float, p: FloatArray, r: float
) -> float:
    """The longest time (s) any one of ``who`` spends within ``r`` (m) of ``p`` in
    ``[t0, t1]``, counted on the recording's samples."""
    longest = 0.0
    for i in who:
        t, xy = scene.tracks[i]
        sel = (t >= t0) & (t <= t1)
        if sel.any():
            near = np.linalg.norm(xy[sel] - p, axis=1) < r
            longest = max(longest, float(near.sum()) * SAMPLE_PERIOD)
    return longest


def _pedestrian_document(
    scene: PedestrianScene,
    t0: float,
    who: list[int],
    pts: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    radius: float,
) -> dict[str, Any]:
    """The scenario document of a window ``[t0, t0 + PEDESTRIAN_WINDOW]`` (s) of ``scene``
    with the people ``who`` (their positions ``pts`` in it, m) and the robot's crossing."""
    t1 = t0 + PEDESTRIAN_WINDOW
    objects = []
    for i in who:
        t, xy = scene.tracks[i]
        sel = (t >= t0 - 0.4) & (t <= t1 + 0.4)
        if sel.sum() < 2:
            continue
        objects.append(
            {
                "name": f"{scene.name}-{i}",
                "shape": _disc(radius),
                "motion": {
                    "type": "trajectory",
                    "times": np.round(t[sel] - t0, 6).tolist(),
                    "points": np.round(xy[sel], 4).tolist(),
                    "outside": "absent",
                },
            }
        )
    allp = np.vstack([pts, start, goal])
    lo_b, hi_b = allp.min(axis=0) - 2.0, allp.max(axis=0) + 2.0
    return {
        "description": f"real pedestrians of {scene.name}, t = {t0:.1f} s + window",
        "dt": 0.25,
        "time_limit": PEDESTRIAN_WINDOW,
        "bounds": np.round([*lo_b, *hi_b], 3).tolist(),
        "robot": {
            "shape": _disc(0.3),
            "start": np.round(start, 4).tolist(),
            "goal": np.round(goal, 4).tolist(),
            "v_max": 1.0,
            "goal_tolerance": 0.3,
        },
        "objects": objects,
        # Real people are not bounded by ISO 13855's 1.6 m/s (ETH's walk at 1.47 m/s
        # median): the scene's 99th percentile of speed is what they can really do.
        "max_speeds": {"nondeterministic": round(scene.speed_percentile(99.0), 3)},
    }


# --------------------------------------------------------------------------- registry

_SUITES: dict[str, Suite] = {
    s.name: s
    for s in (
        Suite(
            "crowdnav-circle",
            "CrowdNav circle crossing: 5 ORCA humans, radius 4 m",
            500,
            _crowdnav("circle", CrowdNavConfig()),
        ),
        Suite(
            "crowdnav-square",
            "CrowdNav square crossing: 5 ORCA humans, 10 m square",
            500,
            _crowdnav("square", CrowdNavConfig()),
        ),
        Suite(
            "crowd-20",
            "20 ORCA humans on a circle of radius 6√2 m, 50 s",
            100,
            _crowdnav("circle", CROWD_20),
        ),
        Suite(
            "paper-world",
            "walls, a door, a patrol and the paper's random movers",
            100,
            _paper_world,
        ),
        Suite(
            "runaway", "2–4 movers aimed at the robot (the paper's high-risk case)", 100, _runaway
        ),
        Suite(
            "maps",
            "static Moving AI maps (arena, lak303d), problems up to 40 m",
            20,
            _maps,
            group=lambda i: MAPS[i % len(MAPS)],
        ),
        Suite(
            "pedestrians",
            "real people of ETH, HOTEL and UCY replayed",
            100,
            _pedestrians,
            group=lambda i: scene_names()[i % len(scene_names())],
            # 2: people entering the recording kept out of a 2 m corridor (was 0.8 m);
            # 3: the start clear of everyone over the first 2 s (was: at time 0), and
            # the goal not taken by someone standing there
            version=3,
        ),
    )
}


def suite_names() -> list[str]:
    """Names of the suites (built-in, then installed through entry points)."""
    return list(_SUITES) + sorted(n for n in _installed() if n not in _SUITES)


#: The entry-point group through which an installed package adds suites: each entry point
#: names a :class:`Suite`, or a function of no arguments that returns one. Installed
#: suites are found by name in every process (local workers, Dask workers) like the
#: built-in ones.
ENTRY_POINT_GROUP = "safezone.suites"


def _installed() -> dict[str, Any]:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def get_suite(name: str) -> Suite:
    """A suite by name: a built-in one or one an installed package adds through the
    ``safezone.suites`` entry points (:data:`ENTRY_POINT_GROUP`).

    Raises
    ------
    UnknownNameError
        Listing the valid names.
    """
    if name in _SUITES:
        return _SUITES[name]
    found = _installed().get(name)
    if found is None:
        raise UnknownNameError("suite", name, suite_names())
    try:
        obj = found.load()
        suite = obj() if callable(obj) and not isinstance(obj, Suite) else obj
    except Exception as exc:
        raise ScenarioError(
            f"cannot load suite {name!r} ({exc})", source=str(found.value)
        ) from None
    if not isinstance(suite, Suite):
        raise ScenarioError(f"entry point {name!r} is not a Suite", source=str(found.value))
    return suite


def load_suite_file(path: str) -> Suite:
    """A suite from a YAML file: ``scenarios``, a list of scenario files (relative to the
    suite file) or inline scenario documents, episode ``i`` being scenario ``i`` mod their
    number (with its own simulation seed); optional ``name``, ``description`` and
    ``episodes`` (default: one per scenario). The suite's name holds a digest of the file
    and of the scenario files, so that edited data are never taken for the old; its
    episodes travel with the benchmark's tasks, so workers and Dask need no copy.

    Raises
    ------
    ScenarioError
        Naming the field, for a malformed file or scenario.
    """
    import hashlib
    from pathlib import Path

    from safezone.io import MAX_SCENARIO_BYTES, read_text_limited
    from safezone.scenario.loader import parse_yaml

    src = str(path)
    text = read_text_limited(src, MAX_SCENARIO_BYTES, "suite file")
    data = parse_yaml(text, src)
    if not isinstance(data, dict) or not isinstance(data.get("scenarios"), list):
        raise ScenarioError("a suite file needs 'scenarios': a list", source=src)
    unknown = set(data) - {"name", "description", "episodes", "scenarios"}
    if unknown:
        raise ScenarioError(f"unknown field(s): {', '.join(sorted(unknown))}", source=src)
    base = Path(src).resolve().parent
    h = hashlib.sha1(text.encode())
    docs: list[dict[str, Any]] = []
    for k, entry in enumerate(data["scenarios"]):
        if isinstance(entry, str):
            f = base / entry
            entry_text = read_text_limited(str(f), MAX_SCENARIO_BYTES, "scenario file")
            h.update(entry_text.encode())
            doc = parse_yaml(entry_text, str(f))
            where = f.parent
        else:
            doc, where = entry, base
        if not isinstance(doc, dict):
            raise ScenarioError(
                "must be a scenario file or mapping", source=src, field=f"scenarios[{k}]"
            )
        m = doc.get("map")
        if isinstance(m, dict):  # map files relative to their scenario file
            m = dict(m)
            for key in ("file", "scen"):
                if isinstance(m.get(key), str) and not Path(m[key]).is_absolute():
                    m[key] = str(where / m[key])
            doc = {**doc, "map": m}
        docs.append(doc)
    if not docs:
        raise ScenarioError("'scenarios' is empty", source=src, field="scenarios")
    n = data.get("episodes", len(docs))
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ScenarioError(f"must be an integer >= 1, got {n!r}", source=src, field="episodes")
    stem = str(data.get("name") or Path(src).stem).replace("@", "_")

    def generate(rng: np.random.Generator, index: int) -> dict[str, Any]:
        import copy

        return copy.deepcopy(docs[index % len(docs)])

    suite = Suite(
        f"{stem}@{h.hexdigest()[:10]}",
        str(data.get("description", f"scenarios of {Path(src).name}")),
        n,
        generate,
    )
    for i in range(min(n, len(docs))):
        suite.episode(i)  # every scenario validated now, each error naming its file
    return suite
