"""The compiled kernels against the numpy code they replace, bit for bit."""

import os
import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from safezone.control.base import limit_velocities, row_norms
from safezone.control.kernels import drive_to_targets
from safezone.control.shield import braking_plans


def _numpy_drive(act, v0, targets, speeds, steps, dt, v_max, a):  # type: ignore[no-untyped-def]
    """The planner's trajectories as numpy computed them before the kernel."""
    m = len(targets)
    pos = np.empty((m, steps + 1, 2))
    pos[:, 0] = act
    v = np.broadcast_to(v0, (m, 2)).copy()
    for k in range(1, steps + 1):
        rem = targets - pos[:, k - 1]
        d = row_norms(rem)
        u = np.where(d[:, None] > 1e-12, rem / np.maximum(d, 1e-12)[:, None], 0.0)
        s = np.minimum(speeds, d / dt)
        if np.isfinite(a):
            s = np.minimum(s, np.sqrt(2 * a * d))
        v = limit_velocities(u * s[:, None], v, v_max, a, dt)
        pos[:, k] = pos[:, k - 1] + v * dt
    return pos


@settings(max_examples=300, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 40),
    steps=st.integers(1, 12),
    dt=st.sampled_from([0.1, 0.25, 0.4]),
    v_max=st.sampled_from([0.5, 1.0, 2.0]),
    a_max=st.sampled_from([np.inf, 1e-9, 0.5, 1.0, 2.0]),
    reach=st.sampled_from([1e-13, 0.1, 1.0, 5.0]),
    v0_scale=st.sampled_from([0.0, 1.0, 3.0]),
)
def test_the_compiled_motions_are_the_numpy_ones_bit_for_bit(  # type: ignore[no-untyped-def]
    seed, m, steps, dt, v_max, a_max, reach, v0_scale
):
    rng = np.random.default_rng(seed)
    act = rng.uniform(-5, 5, 2)
    v0 = rng.uniform(-1.5, 1.5, 2) * v0_scale  # up to 3 × v_max: braking from too fast
    targets = act + rng.uniform(-3, 3, (m, 2)) * reach
    targets[0] = act  # a target where the robot stands
    speeds = rng.uniform(0, 1.2, m) * v_max
    speeds[rng.random(m) < 0.2] = 0.0
    want = _numpy_drive(act, v0, targets, speeds, steps, dt, v_max, a_max)
    got = drive_to_targets(act, v0, targets, speeds, steps, dt, v_max, a_max)
    assert got.shape == want.shape
    assert got.tobytes() == want.tobytes()


def _numpy_braking(first, a_max, dt, v_max):  # type: ignore[no-untyped-def]
    """The shield's braking plans as numpy computed them before the kernel."""
    n_brake = 0 if not np.isfinite(a_max) else int(np.ceil(v_max / (a_max * dt) - 1e-12)) + 1
    out = np.zeros((len(first), 1 + n_brake, 2))
    out[:, 0] = first
    zero = np.zeros_like(first)
    for j in range(1, 1 + n_brake):
        out[:, j] = limit_velocities(zero, out[:, j - 1], np.inf, a_max, dt)
    return out


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 40),
    scale=st.sampled_from([0.0, 1e-12, 1.0, 3.0]),
    a_max=st.sampled_from([np.inf, 0.3, 1.0, 2.0, 5.0]),
    dt=st.sampled_from([0.1, 0.25, 0.4]),
    v_max=st.sampled_from([0.5, 1.0, 2.0]),
)
def test_the_compiled_braking_plans_are_the_numpy_ones_bit_for_bit(  # type: ignore[no-untyped-def]
    seed, m, scale, a_max, dt, v_max
):
    first = np.random.default_rng(seed).uniform(-2, 2, (m, 2)) * scale
    want = _numpy_braking(first, a_max, dt, v_max)
    got = braking_plans(first, a_max, dt, v_max)
    assert got.shape == want.shape
    assert got.tobytes() == want.tobytes()


def test_the_kernels_work_where_numba_has_nowhere_to_cache():
    """Where numba finds no place for its on-disk cache (here: only the zip-file locator
    allowed, which serves no regular file), the kernels are compiled anew instead of
    failing at import."""
    code = (
        "import numpy as np\n"
        "from safezone.control.kernels import drive_to_targets\n"
        "p = drive_to_targets(np.zeros(2), np.zeros(2), np.ones((2, 2)), np.ones(2), 3,"
        " 0.25, 1.0, 2.0)\n"
        "print(p.shape)\n"
    )
    env = {**os.environ, "NUMBA_CACHE_LOCATOR_CLASSES": "ZipCacheLocator"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(2, 4, 2)"
