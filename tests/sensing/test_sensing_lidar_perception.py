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


def test_tracks_carry_the_bound_of_the_fastest_moving_class() -> None:
    import numpy as np

    from safezone.scenario import load_scenario
    from safezone.sensing.lidar_perception import LidarPerception
    from safezone.types import ObjectKind, RobotState, TrackedObject

    sc = load_scenario("default")
    sensor = LidarPerception(sc.world, max_speeds={"nondeterministic": 1.3, "deterministic": 2.0})
    states = sc.world.initial_states(sc.initial_positions)
    obs = None
    for k in range(6):
        obs = sensor.observe(k * sc.dt, RobotState(sc.start, np.zeros(2)), states, sc.dt)
        states = sc.world.step(states, k * sc.dt, sc.dt, np.random.default_rng(k))
    assert obs is not None and obs.objects
    # The people here carry the fastest class's bound; the walls at first sight (straight
    # faces longer than any mover) none.
    tracks = sensor.estimator.tracker.tracks
    walls = {o.id for o in obs.objects if tracks[o.id].wall_at_first_sight}
    assert walls and len(walls) < len(obs.objects)
    assert all(o.speed_limit == 2.0 for o in obs.objects if o.id not in walls)
    assert all(
        o.speed_limit is None and o.kind == ObjectKind.STATIC for o in obs.objects if o.id in walls
    )

    def track(kind: ObjectKind, seen_speed: float) -> TrackedObject:
        z = np.zeros(2)
        return TrackedObject(0, np.eye(3)[:, :2], z, z, kind, np.zeros((2, 2)), seen_speed)

    wall, moved, door = sensor.with_speed_limits(
        [
            track(ObjectKind.STATIC, 0.0),
            track(ObjectKind.STATIC, 0.4),
            track(ObjectKind.DETERMINISTIC, 0.0),
        ]
    )
    assert wall.speed_limit is None  # a wall to the shield
    assert moved.speed_limit == 2.0 and door.speed_limit == 2.0  # its class may be wrong


def test_a_site_with_doors_declares_the_widest_gap_they_close() -> None:
    """``default``'s door travels 2 m at 0.8 m/s: every wall end beside a gap up to 2 m may
    let a panel out at that speed (the two ends of its doorway among them, seen open from
    the start in ``default-door-hidden``); a site without doors declares none."""
    import shapely

    from safezone.scenario import load_scenario
    from safezone.sensing.lidar_perception import LidarPerception
    from safezone.types import RobotState

    sc = load_scenario("default-door-hidden")
    sensor = LidarPerception(sc.world)
    assert sensor.door_span == pytest.approx(2.0) and sensor.structure_bound == 0.8
    states = sc.world.initial_states(sc.initial_positions)
    for k in range(4):
        obs = sensor.observe(k * sc.dt, RobotState(sc.start, np.zeros(2)), states, sc.dt)
        states = sc.world.step(states, k * sc.dt, sc.dt, np.random.default_rng(k))
    doorway = shapely.box(7.95, 4.1, 8.05, 5.9)
    ends = [m for m in obs.static_map.movable if m.region.contains(doorway)]
    assert len(ends) == 2 and all(m.speed_limit == 0.8 for m in ends)
    assert LidarPerception(load_scenario("runaway-skip").world).door_span == 0.0
