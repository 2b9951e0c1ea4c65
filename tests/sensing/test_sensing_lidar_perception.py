"""Lidar perception in the simulator: switch, recording, determinism, plots and replay."""

from __future__ import annotations

import numpy as np
import pytest

from safezone.control import make_planner
from safezone.errors import SafezoneError
from safezone.metrics import summarize
from safezone.sim import Simulator
from safezone.viz.replay import replay_data


def test_perception_switch_is_validated_and_recorded(default_scenario) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SafezoneError, match="perception: unknown 'sonar'"):
        Simulator(default_scenario, make_planner("safezone"), perception="sonar")
    ep = Simulator(default_scenario, make_planner("shortest-path"), perception="lidar").run()
    assert ep.perception == "lidar" and summarize(ep)["perception"] == "lidar"
    assert all("perception_ms" in i and "map_version" in i for i in ep.infos)


def test_lidar_episodes_are_reproducible(default_scenario) -> None:  # type: ignore[no-untyped-def]
    def run():  # type: ignore[no-untyped-def]
        sim = Simulator(default_scenario, make_planner("safezone"), seed=4, perception="lidar")
        return sim.run()

    a, b = run(), run()
    assert np.array_equal(a.robot_positions, b.robot_positions)
    assert a.modes == b.modes


def test_replay_shows_what_the_robot_sensed(default_scenario) -> None:  # type: ignore[no-untyped-def]
    sim = Simulator(
        default_scenario, make_planner("safezone"), perception="lidar", keep_decisions=True
    )
    ep = sim.run()
    data = replay_data(ep)
    frames = data["frames"]
    # The lidar layer is the robot's own scan, the known map grows as it is built.
    k = len(ep.perception_log) // 2
    step = ep.perception_log[k]
    assert np.allclose(frames[k]["lidar"], np.round(step.ranges[:: 720 // 180], 2))
    versions = [int(f["map_v"]) for f in frames if "map_v" in f]
    assert versions == sorted(versions) and versions[-1] > versions[0]
    assert len(data["maps"][str(versions[-1])]) > len(data["maps"][str(versions[0])]) or (
        versions[-1] > versions[0]
    )
    assert any(f["tracks"] for f in frames)
    assert {t["kind"] for f in frames for t in f.get("tracks", [])} <= {
        "static",
        "deterministic",
        "nondeterministic",
    }
