"""The paper's two high-risk cases (objects converging on the robot), as built-in scenarios."""

import numpy as np
import pytest

from safezone.control import make_planner
from safezone.scenario import load_scenario
from safezone.sim import run_episode

SEEDS = range(10)
GIVEN_SIGMA = {"sigma_d_min": 1.0, "sigma_v_min": 0.3}  # the paper takes σ as given


def test_with_a_skip_zone_the_paper_steps_into_it_and_escapes():
    sc = load_scenario("runaway-skip")
    for seed in SEEDS:
        ep = run_episode(sc, make_planner("paper"), seed=seed, perception="perfect")
        assert ep.modes[0] == "skip_zone"
        # It starts inside both zones, steps sideways (the free direction) ...
        assert abs(ep.robot_positions[1, 1]) > 0.3
        # ... and gets through without a collision.
        assert str(ep.outcome) == "success", seed


def test_without_a_skip_zone_the_paper_takes_the_least_probable_step():
    sc = load_scenario("runaway-trapped")
    for seed in SEEDS:
        ep = run_episode(sc, make_planner("paper", **GIVEN_SIGMA), seed=seed, perception="perfect")
        assert ep.modes[0] == "least_probability"
        step = ep.robot_positions[1] - ep.robot_positions[0]
        # Between two movers (the diagonal), toward the goal (north-east), at full reach.
        assert np.degrees(np.arctan2(step[1], step[0])) == pytest.approx(45.0, abs=1.0)
        assert np.linalg.norm(step) == pytest.approx(sc.robot.v_max * sc.dt, rel=1e-6)
        assert ep.steps > 1 or str(ep.outcome) != "collision"  # the first step is safe


@pytest.mark.parametrize("name", ["runaway-skip", "runaway-trapped"])
def test_safezone_without_its_shield_escapes_both_cases_without_collision(name):
    sc = load_scenario(name)
    kwargs = GIVEN_SIGMA if name == "runaway-trapped" else {}
    for seed in SEEDS:
        ep = run_episode(
            sc, make_planner("safezone", shield=False, **kwargs), seed=seed, perception="perfect"
        )
        assert str(ep.outcome) == "success", (name, seed, ep.collided_with)


def test_shielded_safezone_escapes_the_skip_case():
    sc = load_scenario("runaway-skip")
    for seed in SEEDS:
        ep = run_episode(sc, make_planner("safezone"), seed=seed, perception="perfect")
        assert str(ep.outcome) == "success", (seed, ep.collided_with)


def test_shielded_safezone_trapped_is_hit_standing_never_moving():
    # Four movers close in at up to their declared 0.5 m/s: no motion can be proven safe,
    # so passive safety brakes, and the movers walk into a robot that stands still.
    sc = load_scenario("runaway-trapped")
    for seed in SEEDS:
        ep = run_episode(
            sc, make_planner("safezone", **GIVEN_SIGMA), seed=seed, perception="perfect"
        )
        if str(ep.outcome) == "collision":
            assert ep.contact is not None and not ep.contact.at_fault, seed
            assert ep.contact.robot_speed == 0.0
