"""Tracking: clustering, velocity estimates and classification against the ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from safezone.scenario.loader import load_scenario_text
from safezone.sensing.lidar_perception import LidarPerception, classification_accuracy
from safezone.tracking.tracker import Tracker, cluster_points, contain_points, hold_pauses
from safezone.types import ObjectKind, RobotState

OPEN_FLOOR = """
name: open-floor
dt: 0.25
time_limit: 20
bounds: [0, 0, 20, 12]
robot: {shape: {type: disc, radius: 0.3}, start: [10, 1], goal: [10, 11], v_max: 1.0}
objects:
  - name: cart
    shape: {type: rectangle, width: 0.8, height: 0.5}
    position: [2, 7]
    motion: {type: constant_velocity, velocity: [0.8, 0.0]}
  - name: walker
    shape: {type: disc, radius: 0.25}
    position: [18, 3]
    motion: {type: constant_velocity, velocity: [-0.6, 0.15]}
  - name: patrol
    shape: {type: rectangle, width: 0.6, height: 0.4}
    motion: {type: waypoints, points: [[2, 10], [18, 10], [18, 11], [2, 11]], speed: 0.6}
  - name: person
    shape: {type: disc, radius: 0.25}
    position: [14, 6]
    motion: {type: random, speed: 0.8, heading: 2.0, sigma_v: 0.1, sigma_d: 0.3}
"""


def _watch(steps: int = 60):  # type: ignore[no-untyped-def]
    sc = load_scenario_text(OPEN_FLOOR, "open-floor")
    per = LidarPerception(sc.world, keep=True)
    states = sc.world.initial_states(sc.initial_positions)
    rng = np.random.default_rng(3)
    log = []
    for k in range(steps):
        t = k * sc.dt
        robot = RobotState(np.array([10.0, 1.0 + 0.05 * k]), np.zeros(2))  # the robot moves too
        obs = per.observe(t, robot, states, sc.dt)
        log.append((obs, states))
        states = sc.world.step(states, t, sc.dt, rng)
    return sc, per, log


def test_clusters_join_points_closer_than_eps() -> None:
    pts = np.array([[0, 0], [0.1, 0], [0.2, 0], [1.0, 0], [1.05, 0.05]], float)
    lab = cluster_points(pts, 0.15)
    assert lab[0] == lab[1] == lab[2] and lab[3] == lab[4] and lab[0] != lab[3]
    # Per-point distances: a pair joins only when closer than both of its points' values.
    lab = cluster_points(pts, np.array([0.15, 0.15, 0.05, 0.15, 0.15]))
    assert lab[0] == lab[1] and lab[2] != lab[1]


def test_stray_returns_join_the_nearest_larger_cluster_within_reach() -> None:
    """Crumbs (clusters of at most ``crumbs`` returns) join the larger cluster with the
    nearest point within ``reach``; farther ones, and larger clusters, stay apart."""
    face = np.column_stack([np.full(6, 3.0), np.linspace(0.0, 0.5, 6)])
    other = face + [0.0, 2.0]
    crumb = np.array([[3.05, 0.7], [3.1, 0.72]])  # 0.2 m beyond the face's end
    far = np.array([[3.4, 1.0]])  # 0.4 m and more from everything
    pair = np.array([[3.0, 1.45], [3.0, 1.5], [3.0, 1.55]])  # three: a thing of its own
    pts = np.vstack([face, other, crumb, far, pair])
    eps = np.full(len(pts), 0.12)
    apart = cluster_points(pts, eps)
    assert len(set(apart)) == 5
    lab = cluster_points(pts, eps, crumbs=2, reach=0.3)
    assert set(lab[12:14]) == {lab[0]}  # the crumb joined the nearer face
    assert lab[14] not in set(lab[:14]) | set(lab[15:])  # too far from anything larger
    assert len(set(lab[15:])) == 1 and lab[15] not in set(lab[:15])
    assert len(set(lab[6:12])) == 1 and lab[6] != lab[0]
    assert sorted(set(lab)) == list(range(len(set(lab))))  # labels stay 0..k-1
    np.testing.assert_array_equal(cluster_points(pts, eps, crumbs=0, reach=0.3), apart)
    # The tracker's defaults: the face and its crumb are one track.
    ids = Tracker().update(0.0, np.vstack([face, crumb]), np.full(8, 0.12))
    assert len(set(ids)) == 1


def test_constant_velocity_objects_are_estimated_within_5_percent() -> None:
    _sc, per, log = _watch()
    truth = {0: np.array([0.8, 0.0]), 1: np.array([-0.6, 0.15])}
    checked = {0: 0, 1: 0}
    seen: dict[int, int] = {}
    for (obs, _), step in zip(log, per.steps, strict=True):
        for tid, _, owner in step.tracks:
            seen[tid] = seen.get(tid, 0) + 1
            # From the 10th scan on (2.5 s): the first few extreme returns of a far object
            # seen near its silhouette are a beam spacing apart.
            if owner not in truth or seen[tid] < 10:
                continue
            # Within 2 m the seen outline of a disc shifts with the viewing angle (by about
            # r²/d): estimates there are within 6 %, as the note on the issue says.
            me = next(o for o in obs.objects if o.id == tid)
            if np.linalg.norm(me.position - obs.robot.position) < 2.0:
                continue
            est = next(o for o in obs.objects if o.id == tid).velocity
            rel = np.linalg.norm(est - truth[owner]) / np.linalg.norm(truth[owner])
            assert rel <= 0.05, (owner, tid, est)
            checked[owner] += 1
    assert min(checked.values()) >= 30


def test_classes_match_the_ground_truth() -> None:
    sc, per, _ = _watch(80)
    acc, n = classification_accuracy(sc.world, per.steps)
    assert n >= 100
    assert acc >= 0.95
    kinds = {(owner, kind) for st in per.steps for _, kind, owner in st.tracks if owner in (2, 3)}
    assert (2, ObjectKind.DETERMINISTIC.value) in kinds  # the patrol
    assert (3, ObjectKind.NONDETERMINISTIC.value) in kinds  # the random mover


def test_the_planner_gets_tracks_not_the_truth(default_scenario) -> None:  # type: ignore[no-untyped-def]
    per = LidarPerception(default_scenario.world)
    states = default_scenario.world.initial_states(default_scenario.initial_positions)
    robot = RobotState(default_scenario.start.copy(), np.zeros(2))
    obs = per.observe(0.0, robot, states, default_scenario.dt)
    # Shapes are what the beams showed (partial), not the scenario's polygons.
    true_shapes = {o.shape.tobytes() for o in default_scenario.world.objects}
    assert obs.objects and all(o.shape.tobytes() not in true_shapes for o in obs.objects)
    # The static map starts from nothing but the first scan.
    assert obs.static_map.grid is not None and obs.static_map.version == 1
    assert obs.static_map.obstacles.area < default_scenario.world.static.area


@pytest.mark.parametrize("name", ["default", "runaway-skip"])
def test_classification_on_builtin_scenarios(name: str) -> None:
    from safezone.control import make_planner
    from safezone.scenario import load_scenario
    from safezone.sim import Simulator

    sc = load_scenario(name)
    # The unshielded planner: it escapes runaway-skip, so its tracks live long enough to be
    # classified (shielded, under lidar's first-sight shapes, it stands and is hit).
    planner = make_planner("safezone", shield=False)
    sim = Simulator(sc, planner, seed=1, perception="lidar", keep_decisions=True)
    sim.run()
    acc, n = classification_accuracy(sc.world, sim.sensor.steps)  # type: ignore[union-attr]
    assert n > 0 and acc >= 0.9


def _ring(centre: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Returns from a disc of radius 0.25 m seen all round, a centimetre of jitter."""
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    return centre + 0.25 * np.column_stack([np.cos(a), np.sin(a)]) + rng.normal(0, 0.01, (24, 2))


def test_a_standing_track_is_published_standing_and_its_restart_at_once() -> None:
    """A walker stops: its jittering outline is published as standing still (velocity zero,
    history without motion, as a planner's stopped rule needs), and it moves again in the
    first scan after it restarts."""
    rng = np.random.default_rng(0)
    tracker = Tracker()
    path = [np.array([1.0 + 0.25 * k, 2.0]) for k in range(8)]  # 1 m/s for 2 s
    path += [path[-1]] * 6  # stands 1.5 s
    path += [path[-1] + [0.0, 0.25 * (k + 1)] for k in range(3)]  # restarts, turned 90°
    published = []
    for k, c in enumerate(path):
        tracker.update(0.25 * k, _ring(c, rng))
        (obj,) = tracker.objects(0.25 * k)
        published.append(obj)
    standing = published[10:14]
    for obj in standing:
        assert np.all(obj.velocity == 0.0)
        assert np.all(np.diff(obj.history[-3:], axis=0) == 0.0)
        assert np.linalg.norm(obj.position - path[10]) < 0.03
    first = published[14]
    assert np.linalg.norm(first.velocity) > 0.3
    # The restart's heading (90°) within 20° after two scans, where the 6-scan fit of the
    # standing positions would still point nowhere.
    v = published[15].velocity
    assert abs(np.degrees(np.arctan2(v[1], v[0])) - 90.0) < 20.0


def test_hold_pauses_leaves_motion_alone() -> None:
    t = 0.25 * np.arange(10)
    walk = np.column_stack([0.5 * t, 0.1 * t])  # 0.51 m/s, slow but walking
    held, paused = hold_pauses(t, walk, 0.15)
    assert not paused and np.array_equal(held, walk)


def test_a_partly_hidden_track_stays_with_the_points_it_shows() -> None:
    """A 0.6 m × 0.4 m box stands in full view for four scans, then drives off at 0.6 m/s
    with only its front half seen (the rest behind something nearer, so each cluster is
    flagged cut): the track's position is the predicted one moved just enough to hold the
    seen points, so it follows the box, where the prediction alone (velocity zero) would
    stay behind until the box left the gate."""
    tracker = Tracker()
    sensor = np.array([1.0, -3.0])  # below the box: its bottom face is seen
    xs = np.linspace(-0.3, 0.3, 13)

    def bottom(cx: float, half: bool) -> np.ndarray:
        x = xs[xs >= 0] if half else xs
        return np.column_stack([cx + x, np.full(len(x), -0.2)])

    for k in range(4):
        (first,) = set(tracker.update(0.25 * k, bottom(1.0, False), sensor=sensor))
    for k in range(4, 14):
        cx = 1.0 + 0.15 * (k - 3)
        pts = bottom(cx, True)
        hidden = np.zeros(len(pts), dtype=bool)
        hidden[0] = True  # the edge next to the nearer thing
        assert set(tracker.update(0.25 * k, pts, sensor=sensor, hidden=hidden)) == {first}
        tr = tracker.tracks[first]
        # Its centre holds the seen half: at most 0.3 m behind the seen front edge.
        assert cx - 1e-9 <= tr.position[0] <= cx + 0.15
    assert abs(tr.velocity[0] - 0.6) < 0.05


def test_contain_points_moves_a_guess_just_enough() -> None:
    size = np.array([0.6, 0.4])
    lo, hi = np.array([1.0, 0.0]), np.array([1.3, 0.1])
    inside = np.array([1.1, 0.0])
    assert np.array_equal(contain_points(inside, lo, hi, size), inside)
    # Too far left to hold the point at x = 1.3: moved to x = 1.3 − 0.3.
    assert np.allclose(contain_points(np.array([0.5, 0.0]), lo, hi, size), [1.0, 0.0])
    # Seen wider than the size (a size still being learned): the middle of the points.
    assert np.allclose(contain_points(inside, lo, np.array([2.0, 0.1]), size), [1.5, 0.0])
