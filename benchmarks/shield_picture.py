"""Draw the passive-safety shield at a step where it overrode the planner (docs/shield.png).

    python benchmarks/shield_picture.py [--scenario default] [--planner paper] [--seed 0]

Runs the planner under the shield, keeps every observation at which the shield replaced
the command, and draws the one, within 2 m of a person, where it changed the command most.
"""

from __future__ import annotations

import argparse

import numpy as np
import shapely

from safezone.control import make_planner
from safezone.scenario import load_scenario
from safezone.sim import run_episode
from safezone.types import ObjectKind
from safezone.viz.shield_plot import plot_shield_step


class _Recorder:
    """The shielded planner, keeping the observations at which the shield overrode it."""

    def __init__(self, shielded):  # type: ignore[no-untyped-def]
        self.inner = shielded
        self.name = shielded.name
        self.kept: list = []  # type: ignore[type-arg]

    def reset(self, *a, **k):  # type: ignore[no-untyped-def]
        self.inner.reset(*a, **k)

    def config(self):  # type: ignore[no-untyped-def]
        return self.inner.config()

    def plan(self, obs):  # type: ignore[no-untyped-def]
        dec = self.inner.plan(obs)
        if dec.info.get("shielded"):
            self.kept.append((obs, np.array(dec.info["planner_velocity"]), str(dec.mode)))
        return dec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--planner", default="paper")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/shield.png")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    rec = _Recorder(make_planner(args.planner, shield=True))
    ep = run_episode(sc, rec, seed=args.seed, perception="perfect")
    if not rec.kept:
        raise SystemExit("the shield never overrode the planner in this episode")

    def score(item):  # type: ignore[no-untyped-def]
        # Near a person, and the shield's command far from the planner's.
        obs, cmd, _ = item
        robot = shapely.Polygon(sc.robot.shape + obs.robot.position)
        d = [
            shapely.distance(robot, shapely.Polygon(o.shape + o.position))
            for o in obs.objects
            if o.kind == ObjectKind.NONDETERMINISTIC
        ]
        verdict = rec.inner.shield.filter(obs, cmd)
        change = float(np.hypot(*(verdict.velocity - cmd)))
        return change if d and min(d) < 2.0 else -np.inf

    obs, cmd, mode = max(rec.kept, key=score)
    shield = rec.inner.shield
    out = plot_shield_step(
        obs,
        shield,
        cmd,
        args.out,
        title=f"{args.scenario}, {args.planner} under the shield, t = {obs.time:.2f} s "
        f"(planner's mode {mode}); episode: {ep.outcome}",
    )
    print(f"{len(rec.kept)} overridden steps of {ep.steps}; drew t = {obs.time:.2f} s to {out}")


if __name__ == "__main__":
    main()
