"""A hash of safezone's trajectories and commands on fixed episodes, with its planning CPU
time: run it on two versions to show that a speed-up left every decision as it was.

    python benchmarks/decisions_hash.py                       # this checkout
    PYTHONPATH=/path/to/other/checkout/src python benchmarks/decisions_hash.py

The episodes: ``default`` seeds 0–7 and the first episodes of ``crowdnav-circle`` (15),
``pedestrians`` (15), ``paper-world`` (30), ``runaway`` (8) and ``crowd-20`` (4), 80 in
all, perfect perception, the planner as it is built by default (shielded). With
``--lidar-seeds N``, a second hash of lidar episodes (where the map's structure that may
move reaches the shield): ``default`` and ``default-door-hidden`` seeds 0 to N − 1, with
the scenario's holonomic robot and with a differential-drive one.

    python benchmarks/decisions_hash.py --lidar-seeds 4
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

from safezone import load_scenario, make_planner, run_episode
from safezone.bench.suites import get_suite
from safezone.scenario.scenario import with_robot

#: The differential-drive robot of issue 17's goals.
DIFF_DRIVE = {"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0, "a_max": 1.0}

SUITES = (
    ("crowdnav-circle", 15),
    ("pedestrians", 15),
    ("paper-world", 30),
    ("runaway", 8),
    ("crowd-20", 4),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--planner", default="safezone")
    ap.add_argument(
        "--skip",
        default="",
        help="comma-separated suites to leave out (one whose episodes changed between the "
        "versions compared)",
    )
    ap.add_argument(
        "--lidar-seeds",
        type=int,
        default=0,
        help="also hash this many lidar episodes of default and default-door-hidden, "
        "with a holonomic and a differential-drive robot",
    )
    args = ap.parse_args()
    skip = set(filter(None, args.skip.split(",")))
    h = hashlib.sha1()
    cpu: list[float] = []
    runs = [(load_scenario("default"), s) for s in range(8)]
    for name, n in SUITES:
        if name in skip:
            continue
        suite = get_suite(name)
        runs += [(e.scenario(), e.sim_seed) for e in (suite.episode(i) for i in range(n))]
    for sc, seed in runs:
        ep = run_episode(sc, make_planner(args.planner), seed=seed, perception="perfect")
        h.update(ep.robot_positions.tobytes())
        h.update(ep.commands.tobytes())
        cpu.extend(ep.plan_cpu_ms.tolist())
    c = np.asarray(cpu)
    print(f"{len(runs)} episodes, {len(c)} steps: hash {h.hexdigest()}")
    print(
        f"planning CPU: {c.sum() / 1e3:.1f} s in all, median {np.median(c):.2f} ms, "
        f"p99 {np.percentile(c, 99):.1f} ms"
    )
    if args.lidar_seeds > 0:
        h = hashlib.sha1()
        cpu = []
        count = 0
        for name in ("default", "default-door-hidden"):
            for robot in (None, DIFF_DRIVE):
                for seed in range(args.lidar_seeds):
                    sc = load_scenario(name)
                    if robot is not None:
                        sc = with_robot(sc, robot)
                    ep = run_episode(sc, make_planner(args.planner), seed=seed, perception="lidar")
                    h.update(ep.robot_positions.tobytes())
                    h.update(ep.commands.tobytes())
                    cpu.extend(ep.plan_cpu_ms.tolist())
                    count += 1
        c = np.asarray(cpu)
        print(f"lidar: {count} episodes, {len(c)} steps: hash {h.hexdigest()}")
        print(
            f"planning CPU: {c.sum() / 1e3:.1f} s in all, median {np.median(c):.2f} ms, "
            f"p99 {np.percentile(c, 99):.1f} ms"
        )


if __name__ == "__main__":
    main()
