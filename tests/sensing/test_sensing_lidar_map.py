"""``perception="lidar-map"``: the lidar's map, the true objects (an ablation)."""

from __future__ import annotations

import numpy as np

from safezone.control import make_planner
from safezone.metrics import summarize
from safezone.scenario import load_scenario
from safezone.sensing.lidar_map import WALL_TRACK_IDS, LidarMapPerception
from safezone.sensing.lidar_perception import LidarPerception, taken_for_wall
from safezone.sensing.perfect import PerfectPerception
from safezone.sim import Simulator
from safezone.types import RobotState


def test_the_map_is_the_lidars_and_the_objects_are_true() -> None:
    sc = load_scenario("default")
    mapped = LidarMapPerception(sc.world, rng=np.random.default_rng(3))
    lidar = LidarPerception(sc.world, rng=np.random.default_rng(3))
    truth = PerfectPerception(sc.world)
    states = sc.world.initial_states(sc.initial_positions)
    seen_walls = 0
    for k in range(8):
        robot = RobotState(sc.start + [0.2 * k, 0.0], np.array([0.8, 0.0]))
        a = mapped.observe(k * sc.dt, robot, states, sc.dt)
        b = lidar.observe(k * sc.dt, robot, states, sc.dt)
        c = truth.observe(k * sc.dt, robot, states, sc.dt)
        # The same scans make the same map, step by step: unseen cells and all.
        assert a.static_map.version == b.static_map.version
        assert a.static_map.grid is not None and b.static_map.grid is not None
        assert np.array_equal(a.static_map.grid.occupied, b.static_map.grid.occupied)
        assert np.array_equal(a.static_map.grid.observed, b.static_map.grid.observed)
        assert not a.static_map.grid.observed.all()
        assert len(a.static_map.movable) == len(b.static_map.movable)
        # The objects are the true ones, those behind walls too, with their declared speeds,
        # then what the lidar takes for pieces of wall (static, never seen to move: a pillar
        # seen for the first time, before the map holds it), under ids of their own.
        n = len(c.objects)
        assert [o.id for o in a.objects[:n]] == [o.id for o in c.objects]
        for got, true in zip(a.objects[:n], c.objects, strict=True):
            assert np.array_equal(got.position, true.position)
            assert np.array_equal(got.shape, true.shape)
            assert got.kind == true.kind and got.speed_limit == true.speed_limit
        walls = [o for o in b.objects if taken_for_wall(o)]
        assert [o.id + WALL_TRACK_IDS for o in walls] == [o.id for o in a.objects[n:]]
        pairs = zip(walls, a.objects[n:], strict=True)
        assert all(np.array_equal(w.position, o.position) for w, o in pairs)
        seen_walls += len(walls)
        states = sc.world.step(states, k * sc.dt, sc.dt, np.random.default_rng(k))
    assert seen_walls and len(b.objects) > len(walls)  # the lidar's movers are not handed on


def test_lidar_map_episodes_are_recorded_as_their_own_perception() -> None:
    sc = load_scenario("default")
    sim = Simulator(
        sc, make_planner("safezone"), seed=1, perception="lidar-map", keep_decisions=True
    )
    ep = sim.run()
    assert ep.perception == "lidar-map" and summarize(ep)["perception"] == "lidar-map"
    assert all("perception_ms" in i and "map_version" in i for i in ep.infos)
    # The recorded steps hold the robot's scans and the objects it was given: the true ones.
    step = ep.perception_log[len(ep.perception_log) // 2]
    assert len(step.ranges) == len(ep.lidar_angles)
    true = [o for o in step.objects if o.id < WALL_TRACK_IDS]
    assert {o.id for o in true} == {o.id for o in sc.world.objects}
    assert {o.kind for o in true} == {o.kind for o in sc.world.objects}
