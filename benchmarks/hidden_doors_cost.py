"""Benchmark: what the wall ends that may hide a door cost per step, CPU of this thread.

``safezone`` under lidar perception on a scenario's seeds (``default`` by default, whose
door declares a 2 m span), one episode after another in this process. At every step:

* the estimator's update (a scan into the map and tracks) and, within it, the search for
  wall ends beside a gap (:class:`safezone.mapping.hidden_doors.HiddenDoors`), CPU time;
* every question the planner puts to its passive-safety shield, asked twice on the same
  commands: of the observation as it is, and of the same observation without the wall
  ends (a twin shield with caches of its own), CPU time of each, and whether the verdicts
  differ (they may: the wall ends are what makes a motion beside a doorway inadmissible).

Usage::

    python benchmarks/hidden_doors_cost.py --seeds 20
    python benchmarks/hidden_doors_cost.py --scenario default-door-hidden --seeds 20

Prints a Markdown table (ms per step, means over all steps) and the ratios, and with
``--out`` writes them as JSON (atomically).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np

from safezone.control import make_planner
from safezone.control.shield import PassiveSafetyShield
from safezone.io import write_json_atomic
from safezone.mapping.hidden_doors import HiddenDoors
from safezone.scenario import load_scenario
from safezone.sim import Simulator
from safezone.tracking.estimator import LidarEstimator
from safezone.types import MovableStructure, Observation


class _Meter:
    """CPU times (s) summed per step, and the structures the search returned."""

    def __init__(self) -> None:
        self.update = 0.0
        self.search = 0.0
        self.shield = 0.0
        self.shield_without = 0.0
        self.questions = 0
        self.differ = 0
        # id → the structure itself (kept, so that no other object takes its id)
        self.found: dict[int, MovableStructure] = {}
        self.twins: dict[int, PassiveSafetyShield] = {}
        self.stripped: tuple[Observation, Observation] | None = None


METER = _Meter()
_update, _find, _passes = LidarEstimator.update, HiddenDoors.find, PassiveSafetyShield.passes


def _timed_update(self: LidarEstimator, *args: Any, **kwargs: Any) -> Any:
    t0 = time.thread_time()
    try:
        return _update(self, *args, **kwargs)
    finally:
        METER.update += time.thread_time() - t0


def _timed_find(self: HiddenDoors, *args: Any, **kwargs: Any) -> Any:
    t0 = time.thread_time()
    out = _find(self, *args, **kwargs)
    METER.search += time.thread_time() - t0
    METER.found.update((id(m), m) for m in out)
    return out


def _without_ends(obs: Observation) -> Observation:
    """``obs`` with the wall ends that may hide a door taken out of its map (one copy per
    observation, so that the twin's caches work as the shield's do)."""
    if METER.stripped is not None and METER.stripped[0] is obs:
        return METER.stripped[1]
    smap = obs.static_map
    kept = tuple(m for m in smap.movable if METER.found.get(id(m)) is not m)
    out = dataclasses.replace(obs, static_map=dataclasses.replace(smap, movable=kept))
    METER.stripped = (obs, out)
    return out


def _timed_passes(self: PassiveSafetyShield, obs: Observation, first: Any) -> Any:
    if getattr(self, "_twin", False):
        return _passes(self, obs, first)
    t0 = time.thread_time()
    ok = _passes(self, obs, first)
    METER.shield += time.thread_time() - t0
    twin = METER.twins.get(id(self))
    if twin is None:
        twin = copy.copy(self)
        twin._twin = True  # type: ignore[attr-defined]
        # Caches of its own: sharing the shield's would let it ride on the shapes the
        # shield has just paid for.
        twin._scene_of = twin._verdicts_of = None
        twin._parts_of = None  # type: ignore[attr-defined]
        twin._walls_of = None  # type: ignore[attr-defined]
        twin._cspace_of = OrderedDict()  # type: ignore[attr-defined]
        METER.twins[id(self)] = twin
    bare = _without_ends(obs)
    t0 = time.thread_time()
    ok_bare = _passes(twin, bare, first)
    METER.shield_without += time.thread_time() - t0
    METER.questions += len(ok)
    METER.differ += int(np.count_nonzero(ok != ok_bare))
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="default", help="a built-in name or a YAML file")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="write the figures as JSON")
    args = ap.parse_args()
    if args.seeds < 1:
        ap.error(f"--seeds: at least 1, got {args.seeds}")
    sc0 = load_scenario(args.scenario)  # a bad name is refused here, in one line
    LidarEstimator.update = _timed_update  # type: ignore[method-assign]
    HiddenDoors.find = _timed_find  # type: ignore[method-assign]
    PassiveSafetyShield.passes = _timed_passes  # type: ignore[method-assign]
    steps = 0
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        sc = copy.deepcopy(sc0)
        ep = Simulator(sc, make_planner("safezone"), seed=seed, perception="lidar").run()
        steps += len(ep.times)
        METER.twins.clear()
        METER.found.clear()
    per = {
        "perception update": METER.update,
        "of which the wall-end search": METER.search,
        "shield, with the wall ends": METER.shield,
        "shield, without them (same questions)": METER.shield_without,
    }
    rows = {k: 1e3 * v / steps for k, v in per.items()}
    print(
        f"`{args.scenario}`, seeds {args.first_seed}-{args.first_seed + args.seeds - 1}, "
        f"{steps} steps; CPU of this thread, ms per step (mean)\n"
    )
    print("| part | ms per step |\n|---|---|")
    for k, v in rows.items():
        print(f"| {k} | {v:.2f} |")
    share = METER.search / METER.update if METER.update else 0.0
    ratio = METER.shield / METER.shield_without if METER.shield_without else float("nan")
    print(
        f"\nThe search is {100 * share:.1f} % of the perception update; the shield with the "
        f"wall ends takes {ratio:.2f}x its time without them; {METER.differ} of "
        f"{METER.questions} verdicts differ."
    )
    if args.out is not None:
        write_json_atomic(
            args.out,
            {
                "scenario": args.scenario,
                "seeds": [args.first_seed, args.first_seed + args.seeds - 1],
                "steps": steps,
                "ms_per_step": rows,
                "search_share_of_update": share,
                "shield_ratio": ratio,
                "verdicts": METER.questions,
                "verdicts_differ": METER.differ,
            },
        )


if __name__ == "__main__":
    main()
