"""Bring your own data: a pedestrian recording and a Moving AI map of the user's own."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from safezone.bench.store import ResultStore
from safezone.bench.suites import pedestrian_suite
from safezone.cli import main


def _recording(path, people=10, frames=200, seed=0):  # type: ignore[no-untyped-def]
    """An ETH/UCY-format file: people crossing a 12 m × 8 m square in straight lines,
    annotated every 10 frames (0.4 s at 25 fps), some entering late."""
    rng = np.random.default_rng(seed)
    lines = ["# frame id x y"]
    for pid in range(1, people + 1):
        a, b = rng.uniform([-6, -4], [6, 4]), rng.uniform([-6, -4], [6, 4])
        start = int(rng.integers(0, 40)) * 10
        n = int(rng.integers(60, 150))
        for k in range(n):
            f = start + 10 * k
            if f > frames * 10:
                break
            p = a + (b - a) * (k / n)
            lines.append(f"{f}\t{pid}\t{p[0]:.4f}\t{p[1]:.4f}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_bench_on_a_users_recording_gives_the_episodes_of_the_same_yaml(tmp_path, capsys):
    rec = _recording(tmp_path / "square.txt")
    db = tmp_path / "r.sqlite"
    args = ["bench", "pedestrians", "--data", str(rec), "--planners", "shortest-path"]
    args += ["--episodes", "2", "--workers", "2", "--db", str(db), "--out", str(tmp_path / "o")]
    assert main([*args, "--quiet"]) == 0
    assert "square" in (tmp_path / "o" / "report.md").read_text()
    with ResultStore(db) as store:
        rows = {r["episode"]: r for r in store.rows()}
    assert sorted(rows) == [0, 1] and rows[0]["suite"].startswith("pedestrians:square@")
    # The same episode as a YAML file of trajectory objects, through `safezone run`.
    ep = pedestrian_suite([str(rec)]).episode(1)
    f = tmp_path / "ep1.yaml"
    f.write_text(yaml.safe_dump(ep.data))
    out = tmp_path / "run"
    run = ["run", str(f), "--planner", "shortest-path"]  # lidar, the one default
    assert main([*run, "--seed", str(ep.sim_seed), "--out", str(out), "--no-animation"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for k in ("steps", "time_s", "path_length_m", "success", "collision", "collided_with"):
        assert s[k] == rows[1][k], k


def test_the_data_identity_is_in_the_suite_name(tmp_path):
    a = pedestrian_suite([str(_recording(tmp_path / "a.txt", seed=1))])
    b = pedestrian_suite([str(_recording(tmp_path / "a.txt", seed=2))])
    assert a.name != b.name and a.name.startswith("pedestrians:a@")


def _map_files(tmp_path):  # type: ignore[no-untyped-def]
    """A 24 × 16 map with a wall across the middle (a gap at the top) and a .scen file of
    three problems."""
    w, h = 24, 16
    rows = []
    for y in range(h):
        row = ["."] * w
        if y >= 4:
            row[12] = "@"
        rows.append("".join(row))
    (tmp_path / "room.map").write_text(
        f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n"
    )
    scen = ["version 1"] + [
        f"0\troom.map\t{w}\t{h}\t{sx}\t{sy}\t{gx}\t{gy}\t30.0"
        for sx, sy, gx, gy in ((2, 12, 21, 12), (3, 8, 20, 9), (1, 14, 22, 2))
    ]
    (tmp_path / "room.map.scen").write_text("\n".join(scen) + "\n")
    return tmp_path / "room.map", tmp_path / "room.map.scen"


def test_a_users_map_and_scen_through_the_cli_and_yaml_agree(tmp_path, capsys):
    m, scen = _map_files(tmp_path)
    a = tmp_path / "a"
    args = ["--planner", "shortest-path", "--perception", "perfect", "--no-animation"]
    assert (
        main(["run", str(m), "--scen", str(scen), "--scen-line", "1", "--out", str(a), *args]) == 0
    )
    (tmp_path / "s.yaml").write_text(
        "map: {file: room.map, scen: room.map.scen, line: 1}\n"
        "robot: {shape: {type: disc, radius: 0.3}, v_max: 1.0, goal_tolerance: 0.1}\n"
        "time_limit: 600\n"
    )
    b = tmp_path / "b"
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(b), *args]) == 0
    ea = json.loads((a / "episode.json").read_text())
    eb = json.loads((b / "episode.json").read_text())
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["success"] and sa["steps"] == sb["steps"] and sa["time_s"] == sb["time_s"]
    assert ea["steps"][0]["robot"] == eb["steps"][0]["robot"]
    # The start is the .scen line's cell centre (3, 8): x = 3.5 · 0.5 m, y = (16 − 8.5) · 0.5 m.
    assert np.allclose(ea["steps"][0]["robot"], [1.75, 3.75], atol=0.25)
    # --scen-line overrides the YAML's line; a bad one is refused as for the built-ins.
    assert main(["run", str(tmp_path / "s.yaml"), "--scen-line", "7", "--out", str(b), *args]) == 2
    assert "scenario line 7 out of range 0..2" in capsys.readouterr().err
    # The .scen beside the map is found without --scen.
    assert main(["run", str(m), "--scen-line", "0", "--out", str(a), *args]) == 0


def test_the_summary_bounds_the_shortest_path_on_a_large_grid(tmp_path, monkeypatch):
    import types

    import safezone.metrics.summary as summary
    from safezone.scenario import load_scenario

    m, scen = _map_files(tmp_path)
    sc = load_scenario(str(m), scen=str(scen), scen_line=2)
    ep = types.SimpleNamespace(scenario=sc)
    exact, is_exact = summary.reference_path(ep)
    assert is_exact is True
    import safezone.planning.bounded_geodesic as bounded
    import safezone.scenario.scenario as scenario_module

    def length(p):  # type: ignore[no-untyped-def]
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    monkeypatch.setattr(scenario_module, "MAX_EXACT_VERTICES", 0)  # as if it were cluttered
    # The grid field's path bounds where the geodesic can be; the graph of the map cut to
    # that ellipse finds it.
    cut, is_exact = summary.reference_path(ep)
    assert is_exact is True and length(cut) == pytest.approx(length(exact), abs=1e-9)
    monkeypatch.setattr(bounded, "MAX_VERTICES", 0)  # the cut map too large: the bound
    bound, is_exact = summary.reference_path(ep)
    assert is_exact is False
    assert length(exact) - 1e-9 <= length(bound) <= 1.05 * length(exact)
    assert np.allclose(bound[0], sc.start) and np.allclose(bound[-1], sc.goal)


def test_a_yaml_suite_file_runs_on_workers(tmp_path):
    (tmp_path / "one.yaml").write_text(
        "robot: {start: [0, 0], goal: [4, 0]}\nbounds: [-5, -5, 5, 5]\ntime_limit: 20\n"
        "objects:\n  - {shape: {type: disc, radius: 0.3}, position: [2, 2],"
        " motion: {type: constant_velocity, velocity: [0, -0.5]}}\n"
    )
    _map_files(tmp_path)
    (tmp_path / "suite.yaml").write_text(
        "name: mine\nscenarios:\n  - one.yaml\n"
        "  - {map: {file: room.map, scen: room.map.scen, line: 0}, robot: {}}\nepisodes: 4\n"
    )
    db = tmp_path / "r.sqlite"
    args = ["bench", str(tmp_path / "suite.yaml"), "--planners", "shortest-path", "--workers"]
    args += ["2", "--perception", "perfect", "--db", str(db), "--out", str(tmp_path / "o")]
    assert main([*args, "--quiet"]) == 0
    with ResultStore(db) as store:
        rows = store.rows()
    assert len(rows) == 4 and all(r["suite"].startswith("mine@") for r in rows)
    assert {r["steps"] for r in rows if r["episode"] % 2 == 0} == {
        r["steps"] for r in rows if r["episode"] == 0
    }


def test_an_installed_suite_is_found_by_name_in_every_process(tmp_path):
    import subprocess
    import sys

    site = tmp_path / "site"
    (site / "mysuites-0.1.dist-info").mkdir(parents=True)
    (site / "mysuites-0.1.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: mysuites\nVersion: 0.1\n"
    )
    (site / "mysuites-0.1.dist-info" / "entry_points.txt").write_text(
        "[safezone.suites]\ntiny = mysuites:tiny\n"
    )
    (site / "mysuites.py").write_text(
        "from safezone.bench.suites import Suite\n"
        "def _gen(rng, i):\n"
        "    return {'robot': {'start': [0, 0], 'goal': [3, float(i)]},"
        " 'bounds': [-5, -5, 5, 5], 'time_limit': 20}\n"
        "def tiny():\n"
        "    return Suite('tiny', 'a user suite', 3, _gen)\n"
    )
    env = {**__import__("os").environ, "PYTHONPATH": str(site)}
    cmd = [sys.executable, "-m", "safezone.cli", "bench", "tiny", "--planners", "shortest-path"]
    cmd += ["--workers", "2", "--out", str(tmp_path / "o"), "--quiet"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "3 run" in out.stdout
    listed = subprocess.run(
        [sys.executable, "-m", "safezone.cli", "suites"], capture_output=True, text=True, env=env
    )
    assert "tiny" in listed.stdout


def test_perfect_perception_hands_a_large_grid_map_to_the_planner_as_a_grid(tmp_path, monkeypatch):
    import safezone.scenario.scenario as scenario_module
    from safezone.control.base import make_planner
    from safezone.scenario import load_scenario
    from safezone.sim.simulator import Simulator

    m, scen = _map_files(tmp_path)
    sc = load_scenario(str(m), scen=str(scen), scen_line=0)
    seen = []
    planner = make_planner("shortest-path")
    plan = planner.plan
    planner.plan = lambda obs: (seen.append(obs.static_map.grid), plan(obs))[1]  # type: ignore[method-assign]
    Simulator(sc, planner, perception="perfect").run()
    assert seen and seen[0] is None  # a small map: the exact graph
    monkeypatch.setattr(scenario_module, "MAX_EXACT_VERTICES", 0)
    seen.clear()
    ep = Simulator(sc, planner, perception="perfect").run()
    assert seen[0] is not None and seen[0].occupied.shape == sc.grid.occupied.shape
    assert ep.outcome.value == "success"
