"""Declared maximum speeds: classes, known motions, the random movers' sigmas, overrides."""

from __future__ import annotations

import pytest

from safezone.bench.suites import get_suite
from safezone.scenario.loader import spec_from_mapping
from safezone.scenario.scenario import build_scenario


def _scenario(max_speeds=None):  # type: ignore[no-untyped-def]
    doc = {
        "bounds": [-10, -10, 10, 10],
        "robot": {"start": [0, 0], "goal": [5, 5]},
        "objects": [
            {
                "name": "walker",
                "shape": {"type": "disc", "radius": 0.3},
                "position": [3, 0],
                "motion": {"type": "random", "speed": 0.8, "sigma_v": 0.1},
            },
            {
                "name": "cart",
                "shape": {"type": "disc", "radius": 0.3},
                "position": [-3, 0],
                "motion": {"type": "waypoints", "points": [[-3, 0], [-3, 5]], "speed": 0.7},
            },
            {
                "name": "fast",
                "shape": {"type": "disc", "radius": 0.3},
                "position": [0, 4],
                "motion": {"type": "random", "speed": 0.5},
                "max_speed": 3.0,
            },
        ],
    }
    if max_speeds is not None:
        doc["max_speeds"] = max_speeds
    sc = build_scenario(spec_from_mapping(doc, "t"), "t")
    return {o.name: o.max_speed for o in sc.world.objects}, sc.max_speeds


def test_defaults_known_motion_and_overrides():
    speeds, declared = _scenario()
    assert speeds == {"walker": 1.6, "cart": 0.7, "fast": 3.0}
    assert declared == {"static": 0.0, "nondeterministic": 1.6, "deterministic": None}
    speeds, _ = _scenario({"nondeterministic": 1.2, "deterministic": 2.0})
    assert speeds == {"walker": 1.2, "cart": 2.0, "fast": 3.0}
    speeds, declared = _scenario({"random_sigmas": 5})
    assert speeds["walker"] == pytest.approx(0.8 + 5 * 0.1) and speeds["cart"] == 0.7
    assert declared["random_sigmas"] == 5


def test_suites_declare_what_their_movers_can_do():
    assert get_suite("crowdnav-circle").episode(0).scenario().max_speeds["nondeterministic"] == 1.0
    peds = {
        get_suite("pedestrians").episode(i).data["max_speeds"]["nondeterministic"] for i in range(3)
    }
    assert peds == {2.36, 2.195, 1.715}
    assert get_suite("paper-world").episode(0).data["max_speeds"] == {"random_sigmas": 5.0}
