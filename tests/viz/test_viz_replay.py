"""replay.html: self-contained, and driven in a real headless Chromium."""

from __future__ import annotations

import contextlib
import os
import shutil

import numpy as np
import pytest
import shapely

from safezone.control import make_planner
from safezone.scenario import load_scenario
from safezone.sim import Simulator
from safezone.viz.replay import replay_data, write_replay


@pytest.fixture(scope="module")
def episode():
    sc = load_scenario("runaway-skip")
    return Simulator(
        sc, make_planner("safezone"), seed=0, keep_decisions=True, perception="perfect"
    ).run()


def test_replay_is_self_contained_and_complete(episode, tmp_path):
    page = write_replay(episode, tmp_path / "replay.html")
    html = page.read_text()
    assert "http://" not in html and "https://" not in html  # nothing fetched
    data = replay_data(episode)
    assert len(data["frames"]) == len(episode.times)
    f0 = data["frames"][0]
    assert {"mode", "speed", "plan_ms", "q", "zones", "predicted", "lidar"} <= set(f0)
    assert len(f0["lidar"]) == len(data["lidar_angles"])


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@contextlib.contextmanager
def _replay_page(path, errors):  # type: ignore[no-untyped-def]
    """The replay at ``path`` open in headless Chromium (skipped without it, unless CI
    requires it); page errors go to ``errors``."""
    browser_path = _chromium()
    required = os.environ.get("SAFEZONE_REQUIRE_BROWSER") == "1"
    if browser_path is None and not required:
        pytest.skip("no Chromium here (CI installs it and sets SAFEZONE_REQUIRE_BROWSER=1)")
    assert browser_path is not None, "Chromium is required (SAFEZONE_REQUIRE_BROWSER=1)"
    sync_api = (
        pytest.importorskip("playwright.sync_api")
        if not required
        else __import__("playwright.sync_api", fromlist=["sync_playwright"])
    )
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=browser_path, headless=True, args=["--no-sandbox"]
        )
        page = browser.new_page(viewport={"width": 900, "height": 600})
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(path.resolve().as_uri())
        page.wait_for_function("window.safezoneReplay !== undefined")
        yield page
        browser.close()


def test_replay_plays_in_headless_chromium(episode, tmp_path):
    page_path = write_replay(episode, tmp_path / "replay.html")
    errors: list[str] = []
    with _replay_page(page_path, errors) as page:
        assert errors == []
        # The slider moves the robot to the recorded position of that step.
        k = len(episode.times) // 2
        page.eval_on_selector(
            "#time", f"(el) => {{ el.value = {k}; el.dispatchEvent(new Event('input')); }}"
        )
        shown = page.inner_text("#robot-pos")
        x, y = (float(v) for v in shown.split(","))
        assert np.allclose([x, y], episode.robot_positions[k], atol=1e-3)
        assert page.evaluate("window.safezoneReplay.step()") == k
        # Toggles and play do not break the page.
        page.click("#show-lidar")
        page.click("#play")
        page.wait_for_timeout(300)
        page.click("#play")
        shot = tmp_path / "shot.png"
        page.screenshot(path=str(shot))
    assert errors == []
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert img.std() > 5.0  # not blank


def test_a_turning_robots_replay_shows_its_heading(tmp_path):
    from safezone.scenario.scenario import with_robot
    from safezone.viz.plot import animate_episode, plot_episode

    sc = with_robot(load_scenario("runaway-skip"), {"model": "diff-drive", "omega_max": 2.0})
    ep = Simulator(
        sc, make_planner("safezone"), seed=0, keep_decisions=True, perception="perfect"
    ).run()
    data = replay_data(ep)
    assert [f["heading"] for f in data["frames"]] == pytest.approx(ep.robot_headings, abs=1e-5)
    plot_episode(ep, tmp_path / "plot.png")
    assert animate_episode(ep, tmp_path / "a.gif", max_frames=10) > 0
    page_path = write_replay(ep, tmp_path / "replay.html")
    errors: list[str] = []
    with _replay_page(page_path, errors) as page:
        k = len(ep.times) - 1
        page.eval_on_selector(
            "#time", f"(el) => {{ el.value = {k}; el.dispatchEvent(new Event('input')); }}"
        )
        shown = page.inner_text("#robot-pos")
    assert errors == []
    theta = float(shown.split("θ")[1].split()[0])
    assert theta == pytest.approx(ep.robot_headings[k], abs=1e-3)


@pytest.fixture(scope="module")
def lidar_episode():
    import dataclasses

    sc = dataclasses.replace(load_scenario("default"), time_limit=4.0)
    return Simulator(sc, make_planner("safezone"), seed=0, keep_decisions=True).run()


def test_a_lidar_replay_holds_the_robots_own_scan_and_tracks(lidar_episode):
    ep = lidar_episode
    assert ep.perception == "lidar" and ep.perception_log
    data = replay_data(ep)
    assert data["scan_recorded"] is True
    stride = len(ep.lidar_angles) // len(data["lidar_angles"])
    for k in (0, len(ep.perception_log) // 2, len(ep.perception_log) - 1):
        f, log = data["frames"][k], ep.perception_log[k]
        # The recorded ranges (noise, occlusion and all), not a scan of the true scene.
        assert f["lidar"] == pytest.approx(np.round(log.ranges[::stride], 2), abs=1e-9)
        assert [(t["id"], t["kind"]) for t in f["tracks"]] == [
            (int(o.id), str(o.kind)) for o in log.objects
        ]
        pick = log.result.beam % stride == 0
        assert len(f["returns"]) == int(pick.sum()) == len(f["moving"])
    # Perfect perception says so instead.
    sc = load_scenario("runaway-skip")
    perfect = Simulator(sc, make_planner("safezone"), seed=0, perception="perfect").run()
    assert replay_data(perfect)["scan_recorded"] is False


def test_a_lidar_replay_holds_the_structure_the_robot_saw_move():
    import dataclasses

    # The door of default opens at 6 s (into its wall): by 12 s the doorway is vacated.
    sc = dataclasses.replace(load_scenario("default"), time_limit=12.0)
    ep = Simulator(sc, make_planner("safezone"), seed=0, keep_decisions=True).run()
    data = replay_data(ep)
    seen = 0
    for f, log in zip(data["frames"], ep.perception_log, strict=False):
        held = data["movable"][f["map_v"]]
        assert len(held) == len(log.static_map.movable)
        for m, want in zip(held, log.static_map.movable, strict=True):
            region = shapely.union_all([shapely.Polygon(r) for r in m["region"]])
            assert region.symmetric_difference(want.region).area < 1e-3
        seen += bool(held)
    assert seen  # the doorway, once the door slid away


def test_a_lidar_replay_shows_the_robots_scan_and_tracks_in_chromium(lidar_episode, tmp_path):
    ep = lidar_episode
    page_path = write_replay(ep, tmp_path / "replay.html")
    errors: list[str] = []
    k = len(ep.perception_log) - 1
    with _replay_page(page_path, errors) as page:
        page.evaluate(f"window.safezoneReplay.seek({k})")
        assert page.is_checked("#show-lidar")  # on by default for the robot's own scan
        rows = page.eval_on_selector_all(
            "#p-tracks tr", "(rs) => rs.map(r => [...r.cells].map(c => c.textContent))"
        )
        shown_scan = page.evaluate("window.safezoneReplay.frame().lidar")
        summary = page.inner_text("#p-scan")
        with_truth = page.screenshot()
        page.click("#show-truth")  # the robot's view alone: its map, scan and tracks
        without_truth = page.screenshot()
    assert errors == []
    log = ep.perception_log[k]
    assert [(int(r[0]), r[1]) for r in rows] == [(int(o.id), str(o.kind)) for o in log.objects]
    assert rows and all(r[2].endswith("m/s") for r in rows)
    stride = len(ep.lidar_angles) // len(shown_scan)
    assert shown_scan == pytest.approx(np.round(log.ranges[::stride], 2), abs=1e-9)
    assert "its own scan" in summary and f"{len(log.objects)} tracks" in summary
    assert with_truth != without_truth
