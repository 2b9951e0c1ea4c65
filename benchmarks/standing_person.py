"""A robot with a heading driving past a person who stands beside its start: the time to
its goal 4 m ahead, for planner configurations side by side.

    python benchmarks/standing_person.py --config "" --config "turn_speeds=[1.0,0.6,0.3,0.1]"

The robot (differential drive: ``v_max`` 1 m/s, ``a_max`` 1 m/s², ``omega_max`` 2 rad/s,
``alpha_max`` 3 rad/s², a 0.3 m disc) starts at rest at the origin facing its goal at
(4, 0); a person (a 0.3 m disc, declared 1.6 m/s after ISO 13855) stands for good at
(x, y) for each x in ``--xs`` and y in ``--ys``. The shield lets the robot move near the
person only as slowly as it can then stop before the person could reach it, so how the
planner picks its speed there decides the time. Perfect perception, a 20 s limit; one
row per position, one column per configuration (the episode's outcome and time, s).
"""

from __future__ import annotations

import argparse

from compare_configs import _assignments

from safezone import make_planner
from safezone.cli import parse_assignments
from safezone.scenario import load_scenario_text
from safezone.sim.simulator import Simulator

SCENE = """
name: standing-person
dt: 0.25
time_limit: 20
bounds: [-2, -3, 6, 3]
robot:
  shape: {{type: disc, radius: 0.3}}
  start: [0.0, 0.0]
  goal: [4.0, 0.0]
  v_max: 1.0
  a_max: 1.0
  heading: 0.0
  kinematics: {{model: diff-drive, omega_max: 2.0, alpha_max: 3.0}}
  goal_tolerance: 0.1
objects:
  - name: person
    shape: {{type: disc, radius: 0.3}}
    position: [{x}, {y}]
    motion: {{type: random, speed: 0.0, heading: 0.0, sigma_v: 0.0, sigma_d: 0.0}}
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", action="append", default=None, help="key=value,... ('' = defaults)")
    ap.add_argument("--xs", default="0.3,0.5,0.7", help="the person's x positions, m")
    ap.add_argument("--ys", default="0.95,1.05,1.15,1.25", help="the person's y positions, m")
    args = ap.parse_args()
    configs = args.config or [""]
    print("| person at (m) | " + " | ".join(c or "defaults" for c in configs) + " |")
    print("|---|" + "---|" * len(configs))
    for x in (float(v) for v in args.xs.split(",")):
        for y in (float(v) for v in args.ys.split(",")):
            cells = []
            for cfg in configs:
                sc = load_scenario_text(SCENE.format(x=x, y=y))
                planner = make_planner("safezone", **parse_assignments(_assignments(cfg)))
                e = Simulator(sc, planner, seed=0, perception="perfect").run()
                cells.append(f"{e.outcome} {e.end_time:.1f}")
            print(f"| ({x:g}, {y:g}) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
