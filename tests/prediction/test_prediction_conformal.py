"""Calibrated zones: adaptive conformal radii reach their coverage, and the coverage
measurement counts what it should."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from safezone.control import make_planner
from safezone.errors import SafezoneError
from safezone.geometry.shapes import disc_vertices
from safezone.prediction.conformal import ConformalCalibrator, motion_class
from safezone.prediction.coverage import zone_coverage
from safezone.safezones.builder import SafeZoneBuilder
from safezone.types import ObjectKind, TrackedObject


def _walk(calib: ConformalCalibrator, steps: int, noise, rng) -> np.ndarray:  # type: ignore[no-untyped-def]
    """A person walking at 1 m/s along x with position noise ``noise(step)`` (m); the
    forecast is the noiseless line. Returns whether each 1-step position was covered."""
    hits = []
    radii_used: dict[int, float] = {}
    for step in range(steps):
        x = np.array([step * 0.25, 0.0]) + rng.normal(0, noise(step), 2)
        if step - 1 in radii_used:
            r = radii_used.pop(step - 1)
            pred = np.array([step * 0.25, 0.0])
            if not np.isnan(r):
                hits.append(np.hypot(*(x - pred)) <= r)
        calib.observe(step, 0, x)
        pred = np.array([[(step + k) * 0.25, 0.0] for k in range(1, calib.horizon + 1)])
        radii_used[step] = calib.forecast(step, "person-walking", 0, pred)[0]
    return np.array(hits)


def test_online_radii_reach_the_target_coverage():
    rng = np.random.default_rng(1)
    for p in (0.9, 0.95):
        hits = _walk(ConformalCalibrator(p=p, horizon=1), 6000, lambda s: 0.1, rng)
        assert abs(hits.mean() - p) < 0.01, (p, hits.mean())


def test_adaptive_level_recovers_after_the_errors_grow():
    # The errors triple half-way and the pool keeps every old score: a fixed quantile of
    # the pool would cover far less of the new errors; the adaptive level brings it back.
    rng = np.random.default_rng(2)
    calib = ConformalCalibrator(p=0.9, horizon=1, window=100_000, gamma=0.02)
    hits = _walk(calib, 8000, lambda s: 0.05 if s < 4000 else 0.15, rng)
    late = hits[-2000:]
    assert abs(late.mean() - 0.9) < 0.03, late.mean()
    frozen = ConformalCalibrator(p=0.9, horizon=1, window=100_000, gamma=1e-9)
    stuck = _walk(frozen, 8000, lambda s: 0.05 if s < 4000 else 0.15, np.random.default_rng(2))
    assert stuck[-2000:].mean() < 0.8  # without adapting, the old scores undercover


def test_the_radius_is_the_conformal_quantile_of_the_scores():
    # Scores 1..100 m (the forecast stays at the origin, the object is 1..100 m away):
    # the radius is the ceil(101 · p)-th smallest (91 m at p = 0.9).
    for p, expected in ((0.9, 91.0), (0.8, 81.0), (0.5, 51.0)):
        # No radius is used while the scores come (too few), so the level stays 1 - p.
        calib = ConformalCalibrator(p=p, horizon=1, min_scores=1000)
        for step in range(101):
            if step:
                calib.observe(step, 0, np.array([float(step), 0.0]))
            calib.forecast(step, "person-walking", 0, np.zeros((1, 2)))
        calib.min_scores = 10
        assert calib.radii("person-walking", 0)[0] == pytest.approx(expected), p
        assert np.isnan(calib.radii("person-standing", 0)[0])  # another class: no scores


def test_no_radius_before_enough_scores_and_bad_parameters():
    calib = ConformalCalibrator(p=0.9, horizon=3, min_scores=30)
    assert np.isnan(calib.radii("person-walking", 0)).all()
    with pytest.raises(SafezoneError, match="p must be"):
        ConformalCalibrator(p=1.0)
    with pytest.raises(SafezoneError, match="gamma"):
        ConformalCalibrator(gamma=0.0)
    assert motion_class("person", 0.1) == "person-standing"
    assert motion_class("person", 1.0) == "person-walking"


def test_coverage_of_a_steady_walker():
    # A person walking straight and steadily: the paper's sector zones hold every future
    # position; the calibrated discs hold about p of them once calibrated.
    rng = np.random.default_rng(3)
    tracks = []
    for j in range(30):
        t = np.arange(0, 30, 0.4)
        y = 2.0 * j + rng.normal(0, 0.03, len(t))
        tracks.append((t + 0.1 * j, np.column_stack([1.2 * t, y])))
    rows = zone_coverage(tracks, 0.4, "moving-average", ps=(0.9,), horizon=4)
    paper = {r.k: r for r in rows if not r.calibrated}
    cal = {r.k: r for r in rows if r.calibrated}
    assert all(paper[k].coverage > 0.97 for k in paper)
    assert all(abs(cal[k].coverage - 0.9) < 0.04 for k in cal), {k: cal[k].coverage for k in cal}
    assert set(rows[0].to_dict()) == {"predictor", "calibrated", "p", "k", "coverage", "n"}


def test_a_calibrated_zone_is_the_swept_shape_grown_by_the_radius():
    b = SafeZoneBuilder(disc_vertices(0.3, 16), 0.95)
    o = TrackedObject(
        0,
        disc_vertices(0.3, 16),
        np.zeros(2),
        np.array([1.0, 0.0]),
        ObjectKind.NONDETERMINISTIC,
        np.array([[-0.25, 0.0], [0.0, 0.0]]),
    )
    pred = np.array([[0.25, 0.0], [0.5, 0.0]])
    zs = b.build([o], [None], 0.25, 2, calibrated={0: (pred, np.array([0.1, 0.2]))})
    z2 = zs.union(2)
    # Step 2: from the step-1 prediction to the step-2 one, grown by 0.6 m + 0.2 m.
    assert z2.contains(shapely.Point(0.5 + 0.78, 0.0)) and not z2.contains(shapely.Point(1.35, 0))
    assert z2.contains(shapely.Point(0.25, 0.78)) and not z2.contains(shapely.Point(0.0, 0.79))


def test_the_planner_with_calibrated_zones():
    pl = make_planner("safezone", calibrate=True)
    assert pl.config()["calibrate"] is True
    assert "calibrate" not in make_planner("safezone").config()
    with pytest.raises(SafezoneError, match="calibration_gamma"):
        make_planner("safezone", calibrate=True, calibration_gamma=2.0)
