"""Fuzzed scenario files: every one loads and runs, or is refused with a clear error.

CI runs a few hundred cases; the documented large run is

    SAFEZONE_FUZZ_EXAMPLES=10000 pytest tests/scenario/test_scenario_fuzz.py -q

A refusal is a :class:`~safezone.errors.ScenarioError` whose message names where the
problem is (a field path, or a line of the file); anything else escaping is a failure.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import re
import time

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from safezone.cli import EXIT_INPUT, main
from safezone.control import make_planner
from safezone.errors import ScenarioError
from safezone.scenario.loader import load_scenario_text
from safezone.sim import Simulator

EXAMPLES = int(os.environ.get("SAFEZONE_FUZZ_EXAMPLES", "200"))
#: With SAFEZONE_FUZZ_REPORT=FILE, the large run appends one line per case (outcome, ms).
REPORT = os.environ.get("SAFEZONE_FUZZ_REPORT")

BASE = {
    "name": "fuzz",
    "dt": 0.5,
    "time_limit": 4.0,
    "bounds": [0, 0, 10, 6],
    "robot": {"start": [1, 3], "goal": [9, 3], "v_max": 1.0},
    "objects": [
        {"shape": {"type": "polygon", "vertices": [[4, 0], [5, 0], [5, 2], [4, 2]]}},
        {
            "shape": {"type": "disc", "radius": 0.3},
            "position": [6, 4],
            "motion": {"type": "random", "speed": 0.5, "heading": 3.0},
        },
        {
            "shape": {"type": "rectangle", "width": 0.5, "height": 0.3},
            "motion": {"type": "waypoints", "points": [[7, 1], [7, 5]], "speed": 0.4},
        },
    ],
}

# Paths into BASE that mutations may hit.
PATHS = [
    ("dt",),
    ("time_limit",),
    ("bounds",),
    ("robot",),
    ("robot", "start"),
    ("robot", "goal"),
    ("robot", "v_max"),
    ("robot", "shape"),
    ("objects",),
    ("objects", 0, "shape", "vertices"),
    ("objects", 1, "shape", "radius"),
    ("objects", 1, "position"),
    ("objects", 1, "motion", "speed"),
    ("objects", 1, "motion", "heading"),
    ("objects", 1, "motion", "type"),
    ("objects", 2, "motion", "points"),
    ("objects", 2, "shape", "width"),
]

WEIRD_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=5),
    st.just([[0, 0], [1, 1], [2, 2]]),  # collinear
    st.just([[0, 0], [2, 2], [2, 0], [0, 2]]),  # self-intersecting
    st.just([[0, 0], [1, 0]]),  # too few vertices
    st.just([[4.5, 1.0], [4.6, 1.0], [4.6, 1.0000001]]),  # a sliver
    st.just([1e300, 1e300]),
    st.just([-5.0, 3.0]),  # outside the map
    st.just([4.5, 1.0]),  # inside a wall
    st.just({"type": "disc"}),
    st.just(-1.0),
)


def _set(doc, path, value):  # type: ignore[no-untyped-def]
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def _delete(doc, path):  # type: ignore[no-untyped-def]
    node = doc
    for key in path[:-1]:
        node = node[key]
    del node[path[-1]]


@st.composite
def documents(draw):  # type: ignore[no-untyped-def]
    kind = draw(st.sampled_from(["mutate", "mutate", "mutate", "raw", "enclosed", "overlap"]))
    if kind == "raw":
        return draw(
            st.sampled_from(
                [
                    "",
                    "   \n",
                    "- 1\n- 2\n",
                    "42",
                    "just a string",
                    "robot: [\n",
                    "{{{",
                    "robot: {start: [1, 3], goal: [9, 3]}\n",  # no bounds and no map
                    "\x00\x01",
                    "bounds: [0, 0, 1, 1]\nrobot: {start: [.nan, 0], goal: [1, 1]}\n",
                ]
            )
        )
    doc = copy.deepcopy(BASE)
    if kind == "enclosed":  # the goal inside a closed box: unreachable, but valid
        doc["objects"].append(
            {"shape": {"type": "polygon", "vertices": [[8, 2], [10, 2], [10, 4], [8, 4]]}}
        )
        doc["robot"]["goal"] = [9.5, 3.5]
    elif kind == "overlap":  # a mover placed on the robot's start
        doc["objects"][1]["position"] = list(doc["robot"]["start"])
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        try:
            if draw(st.booleans()):
                _set(doc, path, draw(WEIRD_VALUES))
            else:
                _delete(doc, path)
        except (KeyError, IndexError, TypeError):
            pass  # the path no longer exists after an earlier mutation
    return yaml.safe_dump(doc, allow_unicode=True)


# Where the problem is: a field of the schema, or the file itself (empty, not a mapping,
# a YAML syntax error at a line).
_WHERE = re.compile(
    r"\b(dt|time_limit|bounds|map|robot|objects|name|description)\b|YAML|empty|top level"
)


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(text=documents())
def test_every_document_loads_and_runs_or_is_refused_clearly(text):
    t0 = time.perf_counter()
    outcome = _check(text)
    if REPORT:
        with open(REPORT, "a", encoding="utf-8") as fh:
            fh.write(f"{outcome}\t{(time.perf_counter() - t0) * 1e3:.1f}\n")


def _check(text: str) -> str:
    """Load (and run) one document; returns "refused" or the episode's outcome."""
    try:
        scenario = load_scenario_text(text, source="fuzz.yaml")
    except ScenarioError as exc:
        msg = str(exc)
        assert msg.startswith("fuzz.yaml: ") and len(msg) < 2000, msg
        assert _WHERE.search(msg), msg
        assert "Traceback" not in msg and " object at 0x" not in msg, msg
        return "refused"
    # Valid: it runs (a few steps are enough to reach every code path of a step).
    short = dataclasses.replace(scenario, time_limit=min(scenario.time_limit, 8 * scenario.dt))
    ep = Simulator(short, make_planner("shortest-path"), seed=0, perception="perfect").run()
    assert str(ep.outcome) in {"success", "collision", "timeout"}
    assert np.all(np.isfinite(ep.robot_positions))
    assert math.isfinite(ep.end_time)
    return str(ep.outcome)


def test_the_cli_refuses_broken_files_with_exit_2_and_one_line(tmp_path, capsys):
    cases = {
        "empty.yaml": "",
        "list.yaml": "- 1\n",
        "syntax.yaml": "robot: [\n",
        "negative.yaml": yaml.safe_dump({**BASE, "robot": {**BASE["robot"], "v_max": -1.0}}),
        "selfx.yaml": yaml.safe_dump(
            {
                **BASE,
                "objects": [
                    {"shape": {"type": "polygon", "vertices": [[0, 0], [2, 2], [2, 0], [0, 2]]}}
                ],
            }
        ),
        "outside.yaml": yaml.safe_dump({**BASE, "robot": {**BASE["robot"], "start": [-5, 3]}}),
    }
    for name, text in cases.items():
        path = tmp_path / name
        path.write_text(text)
        code = main(["run", str(path), "--no-animation", "--quiet", "--out", str(tmp_path)])
        err = capsys.readouterr().err
        assert code == EXIT_INPUT, name
        assert err.startswith("safezone: error: ") and "Traceback" not in err, err
        assert str(path) in err
