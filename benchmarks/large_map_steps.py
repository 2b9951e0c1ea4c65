"""Benchmark: planning time per step on a large Moving AI map, perfect or lidar perception.

Runs the first ``--steps`` steps of one problem and prints the CPU time of ``plan()`` per
step (median, p99, max, sum; the planning thread's ``time.thread_time``, which leaves out
what else the machine did) and a hash of the robot's positions and commands, so that two
versions of the code can be compared on the same steps: run it once per version (e.g.
``PYTHONPATH=<other checkout>/src python benchmarks/large_map_steps.py ...``); the hashes
say whether the trajectories are the same. It times ``plan()`` itself, so it also runs on
versions that do not record CPU time.

Run:  python benchmarks/large_map_steps.py [--map Berlin_0_256] [--line 697]
          [--planner safezone] [--perception lidar|perfect] [--steps 120]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import gc  # noqa: E402
import hashlib  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from safezone import make_planner  # noqa: E402
from safezone.scenario import load_scenario  # noqa: E402
from safezone.sim.simulator import Simulator  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="Berlin_0_256")
    ap.add_argument("--line", type=int, default=697, help="problem of the .scen file, 0-based")
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--perception", default="lidar", choices=("lidar", "perfect"))
    ap.add_argument("--steps", type=int, default=120)
    args = ap.parse_args()
    sc = load_scenario(f"movingai/{args.map}", scen_line=args.line)
    sc = dataclasses.replace(sc, time_limit=args.steps * sc.dt)
    planner = make_planner(args.planner)
    plan, cpu_ms = planner.plan, []

    def timed(obs):  # type: ignore[no-untyped-def]
        c0 = time.thread_time()
        dec = plan(obs)
        cpu_ms.append((time.thread_time() - c0) * 1e3)
        return dec

    planner.plan = timed  # type: ignore[method-assign]
    gc.collect()
    gc.freeze()  # see planner_latency.py
    ep = Simulator(sc, planner, seed=0, perception=args.perception).run()
    c = np.asarray(cpu_ms)
    digest = hashlib.sha1(ep.robot_positions.tobytes() + ep.commands.tobytes()).hexdigest()
    print(
        f"{sc.name} {args.planner} {args.perception}: {ep.steps} steps ({ep.outcome}); "
        f"plan CPU ms median {np.median(c):.1f}, p99 {np.percentile(c, 99):.1f}, "
        f"max {c.max():.1f}, sum {c.sum() / 1e3:.1f} s; trajectory {digest[:12]}"
    )


if __name__ == "__main__":
    main()
