"""The Gymnasium environment: registered, conformant, reproducible."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import safezone.envs  # noqa: E402, F401
from safezone.envs.navigation import COLLISION_PENALTY, SUCCESS_REWARD  # noqa: E402


def test_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("safezone/Navigation-v0", scenario="default")
    check_env(env.unwrapped)


def test_reset_with_a_seed_is_reproducible():
    env = gym.make("safezone/Navigation-v0", scenario="default")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        traj = [obs]
        for _ in range(20):
            obs, *_ = env.step(np.array([0.5, 0.2], dtype=np.float32))
            traj.append(obs)
        runs.append(np.array(traj))
    assert np.array_equal(runs[0], runs[1])


def test_goal_and_collision_terminate_with_the_documented_rewards():
    env = gym.make("safezone/Navigation-v0", scenario="runaway-skip")
    env.reset(seed=0)
    # Standing still between two people walking at the robot: a collision.
    for _ in range(40):
        _, r, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and info["outcome"] == "collision" and r == COLLISION_PENALTY
    env = gym.make("safezone/Navigation-v0", scenario="movingai/arena")
    obs, _ = env.reset(seed=0)
    # Drive straight at the goal (the observation holds it): arena's default problem may
    # need a turn, so steer by the relative goal each step until done.
    for _ in range(4000):
        rel = obs[:2]
        a = rel / max(np.linalg.norm(rel), 1e-9)
        obs, r, terminated, truncated, info = env.step(a.astype(np.float32))
        if terminated or truncated:
            break
    assert info["outcome"] in {"success", "collision", "timeout"}
    if info["outcome"] == "success":
        assert r == SUCCESS_REWARD


def test_any_scenario_file_can_be_the_world(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(
        "dt: 0.5\ntime_limit: 5\nbounds: [0, 0, 6, 4]\nrobot: {start: [1, 2], goal: [5, 2]}\n"
    )
    env = gym.make("safezone/Navigation-v0", scenario=str(f), lidar_beams=16)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4 + 16,)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        total += r
        done = term or trunc
    assert info["outcome"] == "success" and total == SUCCESS_REWARD


def test_import_safezone_registers_the_environment():
    import subprocess
    import sys

    code = (
        "import safezone, gymnasium\n"
        "env = gymnasium.make('safezone/Navigation-v0', scenario='default')\n"
        "print(env.reset(seed=0)[0].shape)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")
def test_a_diff_drive_robot_takes_twists_and_drives_arcs():
    from gymnasium.utils.env_checker import check_env

    kin = {"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0}
    env = gym.make("safezone/Navigation-v0", scenario="default", kinematics=kin)
    check_env(env.unwrapped)
    assert env.action_space.high.tolist() == [1.0, 2.0] and env.action_space.low[0] == 0.0
    obs, _ = env.reset(seed=0)
    theta0 = np.arctan2(obs[5], obs[4])
    for _ in range(4):  # turn on the spot, counter-clockwise, as fast as alpha allows
        obs, *_ = env.step(np.array([0.0, 2.0], dtype=np.float32))
    u = env.unwrapped
    assert np.allclose(u._p, u.scenario.start) and obs[7] == pytest.approx(2.0)
    assert np.arctan2(obs[5], obs[4]) - theta0 == pytest.approx(
        (0.75 + 1.5 + 2.0 + 2.0) * 0.25, abs=1e-5
    )
