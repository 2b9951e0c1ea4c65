"""Benchmark: one planner under lidar and under perfect perception on the same seeds, and
the tracker's classification against the simulator's ground truth (issue 4).

For each perception (``--perceptions``, of ``perfect``, ``lidar`` and ``lidar-map``: the
lidar's map with the true objects, which splits what mapping costs from what tracking
costs): success, collision and timeout counts, mean time of successes, and the per-step
planning and perception times. For lidar: classification accuracy over all
(step, track) pairs, over those of a track's first 3 s, and over those of tracks seen at
least W scans, for several W, and the confusions.

Run:  python benchmarks/perception.py [--scenario default] [--seeds 100] [--first-seed 0]
      [--planner safezone] [--set KEY=VALUE ...] [--workers 2]
      [--perceptions perfect,lidar]
"""

from __future__ import annotations

import argparse
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from compare_configs import add_set_option

WARMUPS = (4, 8, 12, 16, 20)
#: "A track's first seconds" of the classification figures (issue 20), s.
FIRST_SECONDS = 3.0


def _one(job: tuple[str, str, int, str, dict[str, object]]) -> dict[str, object]:
    from safezone.control import make_planner
    from safezone.scenario import load_scenario
    from safezone.sensing.lidar_perception import WALL, expected_kinds
    from safezone.sim import Simulator
    from safezone.types import ObjectKind

    scenario, planner, seed, perception, options = job
    sc = load_scenario(scenario)
    lidar = perception == "lidar"
    sim = Simulator(
        sc,
        make_planner(planner, **options),
        seed=seed,
        perception=perception,
        keep_decisions=lidar,
    )
    ep = sim.run()
    pairs: Counter[tuple[object, ...]] = Counter()
    if lidar:
        seen: Counter[int] = Counter()
        for st in sim.sensor.steps:  # type: ignore[union-attr]
            for tid, kind, owner in st.tracks:
                seen[tid] += 1
                ok = ObjectKind(kind) in expected_kinds(sc.world, owner)
                name = "wall" if owner == WALL else sc.world.objects[owner].name
                pairs[("all", ok)] += 1
                # A track's first 3 s: its first 3 / dt scans.
                if seen[tid] * sc.dt <= FIRST_SECONDS + 1e-9:
                    pairs[("first", ok)] += 1
                    if not ok:
                        pairs[("wrong-first", name, kind)] += 1
                for w in WARMUPS:
                    if seen[tid] >= w:
                        pairs[("warmup", w, ok)] += 1
                if seen[tid] >= 12 and not ok:
                    pairs[("wrong", name, kind)] += 1
    return {
        "seed": seed,
        "outcome": str(ep.outcome),
        "hit": ep.collided_with,
        "at_fault": None if ep.contact is None else ep.contact.at_fault,
        "robot_speed": None if ep.contact is None else ep.contact.robot_speed,
        "time": ep.end_time,
        "plan_ms": ep.plan_ms.tolist(),
        "perception_ms": [float(i.get("perception_ms", 0.0)) for i in ep.infos],
        "pairs": pairs,
    }


def _print_split(times: dict[str, dict[int, float]]) -> None:
    """With ``perfect``, ``lidar-map`` and ``lidar`` all run: what the map and what the
    tracks cost a success, over the seeds that all three reached (the same episodes)."""
    if not {"perfect", "lidar-map", "lidar"} <= set(times):
        return
    both = sorted(set(times["perfect"]) & set(times["lidar-map"]) & set(times["lidar"]))
    if not both:
        return
    mean = {k: float(np.mean([times[k][s] for s in both])) for k in times}
    print(
        f"\nover the {len(both)} seeds all three reached: perfect {mean['perfect']:.2f} s, "
        f"lidar-map {mean['lidar-map']:.2f} s, lidar {mean['lidar']:.2f} s: the map costs "
        f"{mean['lidar-map'] - mean['perfect']:.2f} s a success, the tracks "
        f"{mean['lidar'] - mean['lidar-map']:.2f} s"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--perceptions", default="perfect,lidar")
    ap.add_argument("--workers", type=int, default=2)
    add_set_option(ap)
    args = ap.parse_args()
    from safezone.cli import parse_assignments

    options = parse_assignments(args.set)
    shown = "".join(f", {k}={v}" for k, v in options.items())
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(f"{args.scenario}, {args.planner}{shown}, seeds {seeds[0]}..{seeds[-1]}\n")
    print(
        "| perception | success | collision | at fault | timeout | mean time of successes (s) "
        "| plan ms median / p99 | perception ms median / p99 |"
    )
    print("|---|---|---|---|---|---|---|---|")
    confusions: Counter[tuple[object, ...]] = Counter()
    times: dict[str, dict[int, float]] = {}  # per perception: the successes' times by seed
    for perception in args.perceptions.split(","):
        jobs = [(args.scenario, args.planner, s, perception, options) for s in seeds]
        with ProcessPoolExecutor(args.workers) as ex:
            rows = list(ex.map(_one, jobs))
        times[perception] = {
            int(r["seed"]): float(r["time"])  # type: ignore[call-overload, arg-type]
            for r in rows
            if r["outcome"] == "success"
        }
        out = Counter(str(r["outcome"]) for r in rows)
        ok = list(times[perception].values())
        plan = np.concatenate([r["plan_ms"] for r in rows])  # type: ignore[misc]
        perc = np.concatenate([r["perception_ms"] for r in rows])  # type: ignore[misc]
        fault = sum(bool(r["at_fault"]) for r in rows)
        print(
            f"| {perception} | {out['success']} | {out['collision']} | {fault} | "
            f"{out['timeout']} | "
            f"{np.mean(ok) if ok else float('nan'):.2f} | "
            f"{np.median(plan):.1f} / {np.percentile(plan, 99):.1f} | "
            f"{np.median(perc):.1f} / {np.percentile(perc, 99):.1f} |"
        )
        for r in rows:
            if r["outcome"] == "collision":
                fault = "at fault" if r["at_fault"] else "not at fault"
                print(
                    f"|   collision: seed {r['seed']} with {r['hit']} at {r['time']:.2f} s, "
                    f"{fault}, robot at {r['robot_speed']:.2f} m/s ||||||||"
                )
            confusions.update(r["pairs"])  # type: ignore[arg-type]
    _print_split(times)
    if confusions:
        print("\nclassification (per step and track):")
        for key, label in (("all", "all steps"), ("first", f"a track's first {FIRST_SECONDS:g} s")):
            good, bad = confusions[(key, True)], confusions[(key, False)]
            print(f"  {label}: {good / max(good + bad, 1):.3f} of {good + bad}")
        print("tracks seen at least W scans:")
        for w in WARMUPS:
            good, bad = confusions[("warmup", w, True)], confusions[("warmup", w, False)]
            print(f"  W = {w:2d}: {good / max(good + bad, 1):.3f} of {good + bad}")
        for tag, label in (("wrong", "wrong (W = 12)"), ("wrong-first", "wrong (first 3 s)")):
            print(f"{label}:")
            for key, n in sorted(confusions.items(), key=lambda kv: -kv[1]):
                if key[0] == tag:
                    print(f"  {key[1]} as {key[2]}: {n}")


if __name__ == "__main__":
    main()
