"""The embedding API from plain data."""

from __future__ import annotations

import numpy as np
import pytest

from safezone.api import Navigator, Obstacle, make_observation, static_map
from safezone.errors import SafezoneError
from safezone.types import ObjectKind


def test_static_map_from_a_grid_and_polygons():
    grid = np.zeros((4, 6), dtype=bool)
    grid[1, 2] = True
    m = static_map(walls=[[(10, 0), (11, 0), (11, 1)]], grid=grid, cell_size=0.5, origin=(1.0, 2.0))
    assert m.obstacles.contains(__import__("shapely").Point(2.25, 2.75))
    assert m.bounds[2] >= 11.0


def test_obstacle_velocity_from_history_and_from_ids():
    smap = static_map(bounds=(-5, -5, 5, 5))
    obs = make_observation(
        (0, 0), (0, 0), [Obstacle((1.0, 0.0), radius=0.2, history=[(0.5, 0.0)])], smap, dt=0.5
    )
    assert np.allclose(obs.objects[0].velocity, [1.0, 0.0])
    assert obs.objects[0].kind == ObjectKind.NONDETERMINISTIC
    nav = Navigator("safezone", dt=0.25)
    nav.reset((4.0, 0.0), bounds=(-5, -5, 5, 5))
    nav.step((0, 0), (0, 0), [Obstacle((2.0, 2.0), radius=0.3, id=3)])
    d = nav.step((0, 0), (0, 0), [Obstacle((2.0, 1.75), radius=0.3, id=3)])
    assert d.info["plan_ms"] > 0 and np.all(np.isfinite(d.velocity))
    assert 0 < d.info["plan_cpu_ms"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"radius": -1.0}, "radius"),
        ({"radius": 0.3, "polygon": [(0, 0), (1, 0), (0, 1)]}, "exactly one"),
        ({"polygon": [(0, 0), (1, 1), (1, 0), (0, 1)]}, "polygon"),
        ({"radius": 0.3, "kind": "ghost"}, "kind"),
    ],
)
def test_bad_obstacles_name_the_field(kwargs, match):
    smap = static_map(bounds=(-5, -5, 5, 5))
    with pytest.raises(SafezoneError, match=match):
        make_observation((0, 0), (0, 0), [Obstacle((1, 1), **kwargs)], smap, dt=0.25)


def test_navigator_refuses_bad_settings_and_step_before_reset():
    with pytest.raises(SafezoneError, match="v_max"):
        Navigator(v_max=0)
    with pytest.raises(SafezoneError, match="reset"):
        Navigator().step((0, 0), (0, 0))
    with pytest.raises(SafezoneError, match="planner"):
        Navigator("nope")


def test_navigator_drives_from_lidar_scans() -> None:
    """A control loop that hands the navigator raw scans: it maps and tracks by itself."""
    import shapely

    from safezone.api import Navigator
    from safezone.sensing.lidar import Lidar, geometry_edges

    wall = shapely.box(4.0, 0.0, 4.3, 4.0)  # unknown to the navigator: only the lidar sees it
    lidar = Lidar(beams=360, max_range=8.0)
    nav = Navigator(robot_radius=0.25, v_max=1.0, dt=0.25)
    nav.reset(goal=[7.0, 1.0], bounds=(0.0, 0.0, 8.0, 6.0))
    p, v = np.array([1.0, 1.0]), np.zeros(2)
    tracked = 0
    for k in range(120):
        person = np.array([0.5 + 0.15 * k, 5.0])  # walks along the top at 0.6 m/s
        edges = geometry_edges([wall, shapely.Point(person).buffer(0.25, 8)])
        dec = nav.step_scan(p, v, lidar.angles(), lidar.scan(p, edges), lidar.max_range)
        v = np.asarray(dec.velocity)
        p = p + v * 0.25
        tracked = max(tracked, dec.info["tracks"])
        assert not wall.intersects(shapely.Point(p).buffer(0.24))
        if np.linalg.norm(p - [7.0, 1.0]) < 0.1:
            break
    assert np.linalg.norm(p - [7.0, 1.0]) < 0.1  # around the wall it never was told about
    assert tracked >= 1  # the person, tracked from the scans


def test_navigator_scan_input_is_checked() -> None:
    from safezone.api import Navigator

    nav = Navigator()
    nav.reset(goal=[1.0, 1.0], bounds=(0.0, 0.0, 5.0, 5.0))
    with pytest.raises(SafezoneError, match="ranges: need one range per angle"):
        nav.step_scan([0.5, 0.5], [0, 0], [0.0, 1.0], [1.0], 5.0)
    with pytest.raises(SafezoneError, match="max_range"):
        nav.step_scan([0.5, 0.5], [0, 0], [0.0], [1.0], 0.0)


def test_shield_and_declared_speeds_through_the_api():
    import pytest

    from safezone.api import Navigator, Obstacle
    from safezone.errors import SafezoneError

    nav = Navigator("orca", shield=True, max_speeds={"person": 1.0})
    nav.reset(goal=(8.0, 0.0), bounds=(-1, -3, 10, 3))
    # A person 0.2 m ahead, coming at 1 m/s: ORCA's own sidestep is too slow to be proven
    # safe; the shield replaces it with one that is, and says so.
    d = nav.step((0, 0), (0, 0), [Obstacle((0.8, 0.0), velocity=(-1.0, 0.0), radius=0.3)])
    assert d.info["shielded"] and d.info["planner_velocity"] != list(d.velocity)
    assert d.velocity[0] < 0  # away from the person
    assert (
        Navigator("safezone").options == {} and "shield" in Navigator("safezone")._planner.config()
    )
    assert "shield" not in Navigator("safezone", shield=False)._planner.config()
    with pytest.raises(SafezoneError, match="max_speeds: unknown kind"):
        Navigator(max_speeds={"cat": 1.0})
    with pytest.raises(SafezoneError, match="max_speeds"):
        Navigator(max_speeds={"person": float("inf")})
    with pytest.raises(SafezoneError, match="shield"):
        Navigator(shield="yes")  # type: ignore[arg-type]
    with pytest.raises(SafezoneError, match=r"obstacles\[0\].max_speed"):
        nav.step((0, 0), (0, 0), [Obstacle((3, 0), radius=0.3, max_speed=-1.0)])


def test_navigator_remembers_a_door_seen_closed_then_open_from_its_scans() -> None:
    """Through the API too, the map built from scans carries the structure seen to move
    to the planner and its shield, at the declared speed of machines."""
    import shapely

    from safezone.sensing.lidar import Lidar, geometry_edges
    from safezone.types import Observation

    walls = [shapely.box(3.9, 0.0, 4.1, 2.0), shapely.box(3.9, 4.0, 4.1, 6.0)]
    door = shapely.box(3.925, 2.0, 4.075, 4.0)
    lidar = Lidar(beams=720, max_range=8.0)
    nav = Navigator(robot_radius=0.25, v_max=1.0, dt=0.25, max_speeds={"deterministic": 0.5})
    nav.reset(goal=[1.0, 3.0], bounds=(0.0, 0.0, 8.0, 6.0))  # it stays where it is
    seen: list[Observation] = []
    plan = nav._planner.plan
    nav._planner.plan = lambda obs: (seen.append(obs), plan(obs))[1]  # type: ignore[method-assign]
    p = np.array([1.0, 3.0])
    for k in range(40):
        things = walls + ([door] if k < 20 else [])
        nav.step_scan(p, (0, 0), lidar.angles(), lidar.scan(p, geometry_edges(things)), 8.0)
    assert seen[19].static_map.movable == ()
    (m,) = seen[-1].static_map.movable
    assert m.region.contains(shapely.Point(4.0, 3.0)) and m.speed_limit == 0.5


@pytest.mark.parametrize("door_span", [0.0, 2.0])
def test_navigator_takes_a_doorways_ends_as_hiding_a_door_where_the_site_has_doors(
    door_span: float,
) -> None:
    """A doorway always seen open: with ``door_span`` its two wall ends may let a panel
    out across it (the shield is told), without it nothing moves there."""
    import shapely

    from safezone.sensing.lidar import Lidar, geometry_edges

    walls = [shapely.box(3.9, 0.0, 4.1, 2.0), shapely.box(3.9, 4.0, 4.1, 6.0)]
    lidar = Lidar(beams=720, max_range=8.0)
    nav = Navigator(
        robot_radius=0.25, dt=0.25, max_speeds={"deterministic": 0.5}, door_span=door_span
    )
    nav.reset(goal=[1.0, 3.0], bounds=(0.0, 0.0, 8.0, 6.0))
    p = np.array([1.0, 3.0])
    for _ in range(4):
        nav.step_scan(p, (0, 0), lidar.angles(), lidar.scan(p, geometry_edges(walls)), 8.0)
    doorway = shapely.box(3.95, 2.1, 4.05, 3.9)
    found = [m for m in nav._estimator.static_map.movable if m.region.contains(doorway)]
    assert len(found) == (2 if door_span else 0)
    assert all(m.speed_limit == 0.5 for m in found)


@pytest.mark.parametrize("scans", [False, True])
def test_a_door_declared_in_the_map_reaches_the_planner_whatever_the_input(scans: bool) -> None:
    import shapely

    from safezone.types import MovableStructure, Observation, StaticMap

    wall = shapely.union(shapely.box(3.9, 0.0, 4.1, 2.0), shapely.box(3.9, 4.0, 4.1, 6.0))
    door = MovableStructure(shapely.box(3.9, 1.9, 4.1, 2.0), shapely.box(3.8, 2.0, 4.2, 4.0), 0.8)
    nav = Navigator(robot_radius=0.25, v_max=1.0, dt=0.25)
    nav.reset(goal=[7.0, 3.0], walls=StaticMap(wall, (0.0, 0.0, 8.0, 6.0), movable=(door,)))
    seen: list[Observation] = []
    plan = nav._planner.plan
    nav._planner.plan = lambda obs: (seen.append(obs), plan(obs))[1]  # type: ignore[method-assign]
    if scans:
        nav.step_scan([1.0, 3.0], (0, 0), [0.0, np.pi], [2.9, 1.0], 8.0)
    else:
        nav.step([1.0, 3.0], (0, 0), [])
    assert seen[-1].static_map.movable == (door,)


def test_walls_given_and_seen_make_one_map_while_the_scans_show_nothing_new() -> None:
    """With walls given at reset, a wall they did not tell of joins the planner's map from
    the scans, and then the map stays the same object while the scans, taken from new
    places, are published again and again (the given walls seen from new angles change
    cells that those walls explain): the planner rebuilds nothing."""
    import shapely

    from safezone.sensing.lidar import Lidar, geometry_edges
    from safezone.types import Observation

    walls = shapely.union(shapely.box(3.9, 0.0, 4.1, 2.5), shapely.Point(2.0, 4.0).buffer(0.4))
    extra = shapely.box(0.5, 2.8, 3.0, 3.0)  # not given
    lidar = Lidar(beams=360, max_range=8.0)
    nav = Navigator(robot_radius=0.25, v_max=1.0, dt=0.25)
    nav.reset(goal=[7.0, 1.0], walls=walls, bounds=(0.0, 0.0, 8.0, 6.0))
    seen: list[Observation] = []
    plan = nav._planner.plan
    nav._planner.plan = lambda obs: (seen.append(obs), plan(obs))[1]  # type: ignore[method-assign]
    published = []
    for k in range(12):
        p = np.array([1.0 + 0.1 * k, 1.0])
        ranges = lidar.scan(p, geometry_edges([walls, extra]))
        nav.step_scan(p, (0.4, 0.0), lidar.angles(), ranges, 8.0)
        published.append(nav._estimator.static_map)
    assert len({id(m) for m in published}) == 12  # the scans' map: new every scan
    maps = [o.static_map for o in seen]
    assert all(m is maps[0] for m in maps)
    assert maps[0].grid is None and maps[0].obstacles.covers(walls)
    assert maps[0].obstacles.intersects(extra.centroid)
