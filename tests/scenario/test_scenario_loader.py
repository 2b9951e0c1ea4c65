import textwrap

import pytest

from safezone.errors import ScenarioError, UnknownNameError
from safezone.scenario import builtin_names, load_scenario, load_scenario_file, load_scenario_text

GOOD = """
name: t
bounds: [0, 0, 10, 10]
robot: {start: [1, 1], goal: [9, 9]}
objects:
  - name: w
    shape: {type: polygon, vertices: [[4, 4], [6, 4], [6, 6], [4, 6]]}
  - name: p
    shape: {type: disc, radius: 0.3}
    position: [2, 8]
    motion: {type: random, speed: 0.5}
"""


def test_good_scenario_loads():
    sc = load_scenario_text(GOOD)
    assert len(sc.world.objects) == 1 and sc.world.static.area == pytest.approx(4.0)


@pytest.mark.parametrize(
    ("text", "field", "words"),
    [
        ("", None, "empty"),
        ("- 1\n- 2\n", None, "mapping"),
        ("name: [unclosed\n", None, "YAML syntax error at line"),
        (
            GOOD.replace("[[4, 4], [6, 4], [6, 6], [4, 6]]", "[[4, 4], [6, 6], [6, 4], [4, 6]]"),
            "objects[0].shape.vertices",
            "self-intersecting",
        ),
        (GOOD.replace("radius: 0.3", "radius: -1"), "objects[1].shape.radius", "greater than 0"),
        (GOOD.replace("speed: 0.5", "speed: -0.5"), "objects[1].motion.speed", "-0.5"),
        (GOOD.replace("speed: 0.5", "speed: .nan"), "objects[1].motion.speed", "finite"),
        (GOOD.replace("goal: [9, 9]", "goal: [90, 9]"), "robot.goal", "outside the map"),
        (GOOD.replace("start: [1, 1]", "start: [5, 5]"), "robot.start", "overlaps a wall"),
        (
            GOOD.replace("position: [2, 8]", "position: [1.2, 1.2]"),
            "robot.start",
            "overlaps object",
        ),
        (GOOD.replace("type: random", "type: teleport"), "objects[1].motion", "teleport"),
        (GOOD.replace("name: t", "nmae: t"), "nmae", "Extra inputs"),
        (
            GOOD.replace("robot: {start: [1, 1], goal: [9, 9]}", "robot: {start: [1, 1]}"),
            "robot.goal",
            "required",
        ),
        (GOOD.replace("bounds: [0, 0, 10, 10]", "bounds: [10, 0, 0, 10]"), "bounds", "xmin < xmax"),
    ],
)
def test_bad_scenarios_name_field_and_value(text, field, words):
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, source="bad.yaml")
    msg = str(info.value)
    assert msg.startswith("bad.yaml: ")
    if field:
        assert f": {field}: " in msg, msg
    assert words in msg, msg


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario_file(tmp_path / "nope.yaml")
    with pytest.raises(UnknownNameError, match="valid: default"):
        load_scenario("no-such-builtin")


def test_map_file_relative_to_scenario(tmp_path):
    (tmp_path / "tiny.map").write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    (tmp_path / "s.yaml").write_text(
        textwrap.dedent(
            """
            map: {file: tiny.map, cell_size: 1.0}
            robot: {start: [0.5, 0.5], goal: [3.5, 2.5], shape: {type: disc, radius: 0.2}}
            """
        )
    )
    sc = load_scenario_file(tmp_path / "s.yaml")
    assert sc.world.bounds == (0.0, 0.0, 4.0, 3.0)
    assert sc.world.static.area == pytest.approx(2.0)


def test_builtins_load_with_stable_names():
    names = builtin_names()
    for n in ("default", "movingai/arena", "movingai/lak303d", "movingai/Berlin_0_256"):
        assert n in names
    sc = load_scenario("movingai/arena", scen_line=100)
    assert sc.name == "movingai/arena#100"
    with pytest.raises(ScenarioError, match="out of range"):
        load_scenario("movingai/arena", scen_line=10_000)
