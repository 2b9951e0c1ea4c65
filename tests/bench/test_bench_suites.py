"""Each suite's generator against its definition."""

from __future__ import annotations

import numpy as np
import pytest

from safezone.bench.suites import get_suite, suite_names
from safezone.errors import UnknownNameError


def _humans(data):
    return [o for o in data["objects"] if o["motion"]["type"] == "trajectory"]


def test_unknown_suite_lists_the_valid_ones():
    with pytest.raises(UnknownNameError, match="crowdnav-circle"):
        get_suite("crowdnav")


@pytest.mark.parametrize("name", suite_names())
def test_episodes_are_reproducible_and_distinct(name):
    s = get_suite(name)
    a, b, c = s.episode(0, 3), s.episode(0, 3), s.episode(1, 3)
    assert a.data == b.data and a.sim_seed == b.sim_seed
    assert a.data != c.data
    assert a.scenario().name == f"{name}#0"


def test_crowdnav_circle_matches_its_definition():
    for i in range(5):
        ep = get_suite("crowdnav-circle").episode(i, 0)
        d = ep.data
        assert d["dt"] == 0.25 and d["time_limit"] == 25.0
        r = d["robot"]
        assert r["start"] == [0.0, -4.0] and r["goal"] == [0.0, 4.0]
        assert r["shape"]["radius"] == 0.3 and r["v_max"] == 1.0 and "a_max" not in r
        assert r["goal_tolerance"] == 0.3  # success: within the robot's radius of the goal
        hs = _humans(d)
        assert len(hs) == 5
        pts = np.array([h["motion"]["points"] for h in hs])  # (5, T, 2)
        starts, ends = pts[:, 0], pts[:, -1]
        # On the circle of radius 4 plus uniform noise of ±0.5 m in x and y ...
        angle = np.arctan2(starts[:, 1], starts[:, 0])
        ideal = 4.0 * np.c_[np.cos(angle), np.sin(angle)]
        assert np.abs(starts - ideal).max() <= 0.5 * np.sqrt(2) + 1e-9
        # ... clear of each other and of the robot's start and goal by 2 radii + 0.2 m ...
        gaps = np.linalg.norm(starts[:, None] - starts[None], axis=-1) + np.eye(5) * 9
        assert gaps.min() >= 0.8 - 1e-6
        for p in (np.array(r["start"]), np.array(r["goal"])):
            assert np.linalg.norm(starts - p, axis=1).min() >= 0.8 - 1e-6
        # ... walking (ORCA, at most 1 m/s) to the opposite point, which most reach.
        speeds = np.linalg.norm(np.diff(pts, axis=1), axis=-1) / 0.25
        assert speeds.max() <= 1.0 + 1e-4  # (positions are stored to the micrometre)
        assert np.median(np.linalg.norm(ends + starts, axis=1)) < 0.3
        assert all(h["shape"]["radius"] == 0.3 for h in hs)


def test_crowdnav_square_matches_its_definition():
    for i in range(5):
        d = get_suite("crowdnav-square").episode(i, 0).data
        pts = np.array([h["motion"]["points"] for h in _humans(d)])
        assert pts.shape[0] == 5
        starts = pts[:, 0]
        assert np.abs(starts).max() <= 5.0
        # The goal is on the other side (x sign flipped), inside the 10 m square.
        goals_side = np.sign(pts[:, -1, 0])
        moved = np.linalg.norm(pts[:, -1] - starts, axis=1) > 1.0
        assert (goals_side[moved] != np.sign(starts[moved, 0])).all()


def test_crowd_20_has_twenty_humans_on_a_larger_circle():
    d = get_suite("crowd-20").episode(0, 0).data
    starts = np.array([h["motion"]["points"][0] for h in _humans(d)])
    assert len(starts) == 20 and d["time_limit"] == 50.0
    radius = np.linalg.norm(starts, axis=1)
    assert np.abs(radius - 6 * np.sqrt(2)).max() <= 0.5 * np.sqrt(2) + 1e-9


def test_paper_world_has_walls_a_door_a_patrol_and_four_random_movers():
    d = get_suite("paper-world").episode(2, 0).data
    kinds = [o.get("motion", {"type": "static"})["type"] for o in d["objects"]]
    assert kinds.count("door") == 1 and kinds.count("waypoints") == 1
    assert kinds.count("random") == 4 and kinds.count("static") >= 3


def test_runaway_movers_are_aimed_at_the_robot():
    for i in range(5):
        d = get_suite("runaway").episode(i, 0).data
        start = np.array(d["robot"]["start"])
        for o in d["objects"]:
            p = np.array(o["position"])
            bearing = np.arctan2(*(start - p)[::-1])
            err = (o["motion"]["heading"] - bearing + np.pi) % (2 * np.pi) - np.pi
            assert abs(err) < 0.3
            assert np.linalg.norm(p - start) <= 2.5 + 1e-9


def test_maps_episodes_are_moving_ai_problems():
    sc = get_suite("maps").episode(1, 0).scenario()
    assert sc.grid is not None and sc.description.startswith("movingai/lak303d#")


def test_pedestrian_episodes_replay_real_people_interpolated():
    from safezone.scenario.pedestrians import load_scene

    ep = get_suite("pedestrians").episode(0, 0)
    d = ep.data
    hs = _humans(d)
    assert len(hs) >= 3
    assert all(h["shape"]["radius"] == 0.3 and h["motion"]["outside"] == "absent" for h in hs)
    # The samples are the file's, every 0.4 s, shifted to the episode's clock.
    scene = load_scene(hs[0]["name"].split("-")[0])
    t = np.diff(hs[0]["motion"]["times"])
    assert np.allclose(t, 0.4, atol=1e-6) or len(t) == 0
    sc = ep.scenario()
    # Positions between two samples are interpolated linearly.
    obj = sc.world.objects[0]
    times, points = obj.model.times, np.array(obj.model.points)
    mid = 0.5 * (times[0] + times[1])
    p, _ = obj.model.at(mid)
    assert np.allclose(p, 0.5 * (points[0] + points[1]))
    assert scene.name in {"eth", "hotel", "univ"}


def _entry_gaps(data):  # type: ignore[no-untyped-def]
    """Distance (m) from the robot's straight line to where each person enters."""
    from safezone.geometry.shapes import point_segment_distance

    st, gl = np.array(data["robot"]["start"]), np.array(data["robot"]["goal"])
    ent = [o["motion"]["points"][0] for o in data["objects"] if o["motion"]["times"][0] > 0]
    return point_segment_distance(np.array(ent), st, gl) if ent else np.array([np.inf])


def test_pedestrians_enter_away_from_the_robots_line_where_the_data_allows():
    from safezone.bench.suites import ENTRY_CORRIDOR

    suite = get_suite("pedestrians")
    gaps = {i: float(_entry_gaps(suite.episode(i, 0).data).min()) for i in range(12)}
    # Never next to the line (the robot's and a person's radii and the discomfort distance).
    assert min(gaps.values()) >= 0.8
    # ETH (every third episode from 0) has windows with nobody entering in the corridor.
    assert all(gaps[i] >= ENTRY_CORRIDOR for i in range(0, 12, 3))
    # UNIV (2, 5, ...) has none: the window drawn is the best of those tried.
    assert all(0.8 <= gaps[i] < ENTRY_CORRIDOR for i in range(2, 12, 3))


def test_a_suite_version_keys_its_rows_and_hides_stale_ones(tmp_path):
    from dataclasses import replace

    import safezone.bench.suites as suites
    from safezone.bench.runner import make_tasks, run_task
    from safezone.bench.store import ResultStore

    task = make_tasks("runaway", ["shortest-path"], 1, seed=3, perception="perfect")[0]
    row = run_task(task)
    assert row["suite_version"] == 1
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.add(row)
        assert task.key in store.keys() and len(store.rows()) == 1
        bumped = replace(suites._SUITES["runaway"], version=2)
        old = suites._SUITES["runaway"]
        suites._SUITES["runaway"] = bumped
        try:
            # The same task under the new version is another row: it is not "done" ...
            assert task.key not in store.keys()
            # ... and the old version's row is left out of the tables (kept in the file).
            assert store.rows() == [] and len(store.rows(stale=True)) == 1
        finally:
            suites._SUITES["runaway"] = old


def test_pedestrian_starts_are_clear_at_first_and_goals_not_taken():
    from safezone.bench.suites import GOAL_BLOCKED_S, START_CLEAR_S

    suite = get_suite("pedestrians")
    for i in range(9):
        d = suite.episode(i, 0).data
        start, goal = np.array(d["robot"]["start"]), np.array(d["robot"]["goal"])
        for o in d["objects"]:
            t, xy = np.array(o["motion"]["times"]), np.array(o["motion"]["points"])
            early = (t >= 0) & (t <= START_CLEAR_S)
            assert np.all(np.linalg.norm(xy[early] - start, axis=1) >= 0.8)
            inside = (t >= 0) & (t <= 40.0)
            near = np.linalg.norm(xy[inside] - goal, axis=1) < 0.8
            assert near.sum() * 0.4 <= GOAL_BLOCKED_S
