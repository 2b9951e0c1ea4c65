"""The explore mission: every reachable frontier visited, then the goal; and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from safezone.cli import main
from safezone.errors import SafezoneError
from safezone.missions.coverage import coverage, covered_fraction, reachable_area
from safezone.missions.run import run_explore
from safezone.scenario.loader import load_scenario_text

TWO_ROOMS = """
name: two-rooms
dt: 0.25
time_limit: 120
bounds: [0, 0, 10, 6]
robot: {shape: {type: disc, radius: 0.25}, start: [1.5, 1.5], goal: [1.5, 4.5], v_max: 1.0}
objects:
  - name: wall
    shape: {type: polygon, vertices: [[4.9, 0], [5.1, 0], [5.1, 4], [4.9, 4]]}
  - name: shelf
    shape: {type: polygon, vertices: [[7, 2.5], [9, 2.5], [9, 2.8], [7, 2.8]]}
"""


def test_explore_covers_the_reachable_area_then_reaches_the_goal() -> None:
    sc = load_scenario_text(TWO_ROOMS, "two-rooms")
    res = run_explore(sc, "safezone", seed=0, keep_at=(0.9, 0.5, 0.9))
    s = res.summary
    assert not s["collision"]
    assert s["coverage"] >= 0.95
    assert s["explore_time_s"] is not None and s["success"]
    # Explore-Bench's times: the coverage after every step only grows, 90 % comes first.
    curve = np.array(s["coverage_curve"])
    assert len(curve) == res.episode.steps and (np.diff(curve) >= 0).all()
    assert curve[-1] == pytest.approx(s["coverage"], abs=1e-4)
    assert s["t90_s"] is not None and 0 < s["t90_s"] <= s["t_full_s"] <= s["time_s"]
    assert curve[round(s["t90_s"] / sc.dt) - 1] >= 0.9 > curve[round(s["t90_s"] / sc.dt) - 2]
    # The goal is in the first room, yet the robot went through the gap into the second.
    assert res.episode.robot_positions[:, 0].max() > 6.0
    assert s["path_length_m"] > 10.0
    # The distance driven until all was seen: the positions up to that instant.
    k = round(s["t_full_s"] / sc.dt)
    driven = np.linalg.norm(np.diff(res.episode.robot_positions[: k + 1], axis=0), axis=1).sum()
    assert s["path_at_full_m"] == pytest.approx(driven, abs=1e-3) and driven <= s["path_length_m"]
    # Coverage is measured on the reachable free area only (not inside walls).
    area = reachable_area(sc, res.built)
    assert area.sum() > 0 and coverage(sc, res.built) == s["coverage"]
    # The grids kept at 50 % and 90 %: after the first step at each level.
    assert sorted(res.at_levels) == [0.5, 0.9]
    assert res.at_levels[0.9][0] == round(s["t90_s"] / sc.dt) - 1
    for level, (step, snap) in res.at_levels.items():
        assert curve[step] >= level > (curve[step - 1] if step else 0.0)
        assert covered_fraction(area, snap.observed) == pytest.approx(curve[step], abs=1e-4)


@pytest.mark.parametrize("keep_at", [(0.0,), (1.5,), (0.5, float("nan")), ("half",), 0.5])
def test_explore_refuses_coverage_levels_outside_0_1(keep_at) -> None:  # type: ignore[no-untyped-def]
    sc = load_scenario_text(TWO_ROOMS, "two-rooms")
    with pytest.raises(SafezoneError, match="keep_at"):
        run_explore(sc, "safezone", keep_at=keep_at)


def test_explore_command_writes_summary_and_map(tmp_path: Path) -> None:
    f = tmp_path / "rooms.yaml"
    f.write_text(TWO_ROOMS)
    out = tmp_path / "out"
    assert main(["explore", str(f), "--out", str(out), "--time-limit", "20", "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("coverage", "path_length_m", "time_s", "collision"):
        assert key in s
    assert 0.0 < s["coverage"] <= 1.0 and s["time_s"] <= 20.0 + 1e-9
    from PIL import Image

    img = np.asarray(Image.open(out / "map.png").convert("L"), dtype=float)
    assert img.std() > 5  # not blank


def test_explore_command_puts_the_known_map_route_beside_the_run(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "rooms.yaml"
    f.write_text(TWO_ROOMS)
    out = tmp_path / "out"
    assert main(["explore", str(f), "--out", str(out), "--reference", "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    ref = s["known_map_route"]
    assert ref["coverage"] == 1.0 and ref["viewpoints"] >= 1 and ref["length_m"] > 0
    assert ref["path_at_full_over_route"] == pytest.approx(
        s["path_at_full_m"] / ref["length_m"], abs=1e-3
    )
    printed = capsys.readouterr().out
    assert f"known-map route: {ref['length_m']:.1f} m" in printed
    assert f"{ref['path_at_full_over_route']:.2f}× the route" in printed
    # The route is drawn on the true map in its own colour (matplotlib's first, #1f77b4),
    # which nothing else in the picture uses.
    from PIL import Image

    img = np.asarray(Image.open(out / "map.png").convert("RGB"), dtype=float)
    route_blue = np.abs(img - np.array([31.0, 119.0, 180.0])).max(axis=2) < 30
    assert route_blue.sum() > 50


def test_explore_command_rejects_bad_input(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["explore", "default", "--time-limit", "-1"]) == 2
    assert "--time-limit" in capsys.readouterr().err
