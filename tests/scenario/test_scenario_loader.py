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


def test_numbers_in_scientific_notation_are_numbers():
    """``15e-1`` (no dot) is text to YAML 1.1, which PyYAML reads; a numeric field takes
    it as the number it spells."""
    text = GOOD.replace(
        "robot: {start: [1, 1], goal: [9, 9]}",
        "robot: {start: [1, 1], goal: [9, 9], v_max: 15e-1, a_max: 2E0}",
    )
    sc = load_scenario_text(text)
    assert sc.robot.v_max == 1.5 and sc.robot.a_max == 2.0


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
        (
            GOOD.replace(
                "robot: {start: [1, 1], goal: [9, 9]}",
                "robot: {start: [1, 1], goal: [9, 9], a_max: 0.000001}",
            ),
            "robot.a_max",
            "would take 4e+06 steps",
        ),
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


def test_8room_is_read_with_its_own_metre_cells() -> None:
    """8room_000's doors are one cell wide: at 0.5 m no 0.3 m disc passes one, so the map
    is shipped to be read with 1 m cells (its scenarios, and a map entry without a
    cell size); a cell size given in the scenario still wins."""
    assert "movingai/8room_000" in builtin_names()
    sc = load_scenario("movingai/8room_000", scen_line=50)
    assert sc.cell_size == 1.0 and sc.name == "movingai/8room_000#50"
    assert sc.world.bounds == (0.0, 0.0, 512.0, 512.0)
    doc = "{name: t, map: {movingai: %s}, robot: {start: [%g, %g], goal: [%g, %g]}}"
    # (problem 50's cells: free at either size)
    own = load_scenario_text(doc % ("8room_000", *sc.start, *sc.goal), source="t")
    assert own.cell_size == 1.0 and own.world.bounds[2] == 512.0
    half = (*(sc.start / 2), *(sc.goal / 2))
    small = doc.replace("robot: {", "robot: {shape: {type: disc, radius: 0.1}, ")
    given = load_scenario_text(small % ("8room_000, cell_size: 0.5", *half), source="t")
    assert given.cell_size == 0.5 and given.world.bounds[2] == 256.0
    arena = load_scenario("movingai/arena", scen_line=100)
    other = load_scenario_text(doc % ("arena", *arena.start, *arena.goal), source="t")
    assert other.cell_size == 0.5
