import json

import numpy as np
from PIL import Image

from safezone.cli import main


def test_run_default_writes_all_four_files(tmp_path, capsys):
    assert main(["run", "--out", str(tmp_path), "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "default" in out and "safezone" in out
    for f in ("summary.json", "episode.json", "plot.png", "animation.gif"):
        assert (tmp_path / f).stat().st_size > 0, f
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "scenario",
        "planner",
        "seed",
        "success",
        "collision",
        "timeout",
        "steps",
        "time_s",
        "path_length_m",
        "shortest_path_m",
        "cost_J",
        "min_clearance_m",
        "plan_ms_median",
        "plan_ms_p99",
        "plan_cpu_ms_median",
        "plan_cpu_ms_p99",
    ):
        assert key in s
    assert s["scenario"] == "default" and s["seed"] == 3
    assert s["perception"] == "lidar"  # the default: the robot knows what it has seen
    ep = json.loads((tmp_path / "episode.json").read_text())
    assert len(ep["steps"]) == s["steps"] + 1
    # The PNG shows the scene: many distinct colours, not a blank canvas.
    img = np.asarray(Image.open(tmp_path / "plot.png").convert("RGB"))
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    gif = Image.open(tmp_path / "animation.gif")
    assert gif.n_frames > 5


def test_no_animation_flag(tmp_path):
    assert main(["run", "default", "--out", str(tmp_path), "--no-animation", "--quiet"]) == 0
    assert not (tmp_path / "animation.gif").exists()


def test_perfect_perception_switch(tmp_path):
    args = ["run", "default", "--out", str(tmp_path), "--no-animation", "--quiet"]
    assert main([*args, "--perception", "perfect"]) == 0
    assert json.loads((tmp_path / "summary.json").read_text())["perception"] == "perfect"


def test_lidar_map_perception_switch(tmp_path):
    args = ["run", "runaway-skip", "--out", str(tmp_path), "--no-animation", "--quiet"]
    assert main([*args, "--perception", "lidar-map"]) == 0
    assert json.loads((tmp_path / "summary.json").read_text())["perception"] == "lidar-map"
    assert (tmp_path / "plot.png").stat().st_size > 0


def test_bad_scenario_file_exits_2_without_traceback(tmp_path, capsys):
    bad = tmp_path / "scenario.yaml"
    bad.write_text(
        "bounds: [0, 0, 10, 10]\nrobot: {start: [1, 1], goal: [9, 9]}\nobjects:\n"
        "  - shape: {type: polygon, vertices: [[4, 4], [6, 6], [6, 4], [4, 6]]}\n"
    )
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "objects[0].shape.vertices: polygon is self-intersecting" in err
    assert "Traceback" not in err


def test_unknown_planner_and_scenario_exit_2(tmp_path, capsys):
    assert main(["run", "--planner", "nope", "--out", str(tmp_path)]) == 2
    assert "valid: " in capsys.readouterr().err
    assert main(["run", "nope", "--out", str(tmp_path)]) == 2


def test_listings(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "default" in out and "movingai/arena" in out
    assert main(["planners"]) == 0
    assert "shortest-path" in capsys.readouterr().out


def test_run_movingai_builtin(tmp_path, capsys):
    assert (
        main(
            [
                "run",
                "movingai/arena",
                "--scen-line",
                "120",
                "--out",
                str(tmp_path),
                "--no-animation",
                "--quiet",
            ]
        )
        == 0
    )
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["scenario"] == "movingai/arena#120" and s["success"]
    assert s["path_length_m"] >= s["shortest_path_m"] - 0.1 - 1e-9


def test_shield_and_max_speed_flags(tmp_path, capsys):
    args = ["run", "runaway-skip", "--perception", "perfect", "--no-animation", "--quiet"]
    out = tmp_path / "a"
    assert main([*args, "--out", str(out), "--max-speed", "person=1.2", "--no-shield"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["max_speeds"]["nondeterministic"] == 1.2 and "shield" not in s["planner_config"]
    out = tmp_path / "b"
    assert main([*args, "--out", str(out), "--planner", "paper", "--shield"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["planner_config"]["shield"] is True and s["max_speeds"]["nondeterministic"] == 0.9
    assert main([*args, "--out", str(tmp_path / "c"), "--max-speed", "cat=1"]) == 2
    assert "--max-speed" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "c"), "--max-speed", "person=-1"]) == 2


def test_assignments_read_numbers_in_scientific_notation() -> None:
    from safezone.cli import parse_assignments

    got = parse_assignments(["a_max=2e0", "p=9.5E-1", "name=1e", "speeds=[1e-1, 3]"], "--robot")
    assert got == {"a_max": 2.0, "p": 0.95, "name": "1e", "speeds": [0.1, 3]}


def test_a_robot_overridden_to_brake_too_slowly_is_refused_by_name(tmp_path, capsys):
    args = ["run", "--robot", "a_max=1e-9", "--no-animation", "--out", str(tmp_path)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "a_max (m/s²): braking from v_max 1 m/s would take 4e+09 steps" in err
    assert "Traceback" not in err
