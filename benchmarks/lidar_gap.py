"""Where lidar perception costs: the same seeds under perfect and lidar perception, side by
side, episode by episode.

    python benchmarks/lidar_gap.py [--scenario default] [--seeds 100] [--first 2.0]
                                   [--gate 8,7] [--workers 2] [--out lidar-gap.json]

For each seed, each perception's outcome, time and, for a collision, whether the robot was
at fault; the first time (s) the two robots are
more than 0.5 m apart (where the runs part); the mean area (m²) of the planner's safe zones
at the first step and at the horizon over the first ``--first`` seconds, outside the
scenario's true static obstacles (what the planner keeps out of for the movers, and for
what it takes for movers: under lidar the tracks' shapes, velocities and classes are
estimates, and a static thing not yet in the map is a track with a zone); and,
with ``--gate X,Y``, where the robot first crosses the line ``x = X``: above ``y = Y`` or
below it (which way it went; in ``default`` the dividing wall's open passage lies above
y = 8.2 and its door below y = 6, so ``--gate 8,7`` tells the two apart). Prints the totals
by perception and way, and writes every row as JSON (atomically).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import shapely

from safezone.control import make_planner
from safezone.errors import SafezoneError
from safezone.io import write_json_atomic
from safezone.scenario.loader import load_scenario
from safezone.sim.simulator import Simulator

PERCEPTIONS = ("perfect", "lidar")
#: The robots of the two runs are taken to have parted once this far apart, m.
PART_DISTANCE = 0.5


def _zone_areas(decisions: list[Any], steps: int, static: shapely.Geometry) -> tuple[float, float]:
    """Mean area (m²) of the zones at the first step and at the horizon outside ``static``
    over the first ``steps`` decisions that carry zones."""
    first, last = [], []
    for d in decisions[:steps]:
        if d.zones is None or len(d.zones) < 2:
            continue
        first.append(float(shapely.area(shapely.difference(d.zones[0], static))))
        last.append(float(shapely.area(shapely.difference(d.zones[-1], static))))
    return (float(np.mean(first)) if first else 0.0, float(np.mean(last)) if last else 0.0)


def _way(positions: np.ndarray, gate: tuple[float, float] | None) -> str | None:
    """Where the robot first crosses ``x = gate[0]``: "above" or "below" ``y = gate[1]``;
    "none" if it never does; None without a gate."""
    if gate is None:
        return None
    x = positions[:, 0]
    cross = np.flatnonzero((x[:-1] < gate[0]) & (x[1:] >= gate[0]))
    if not len(cross):
        return "none"
    return "above" if positions[cross[0], 1] > gate[1] else "below"


def run_seed(args: tuple[str, int, float, tuple[float, float] | None]) -> dict[str, Any]:
    """Both perceptions of one seed: the row described in the module's docstring."""
    name, seed, first_s, gate = args
    row: dict[str, Any] = {"seed": seed}
    paths = {}
    for per in PERCEPTIONS:
        sc = load_scenario(name)
        e = Simulator(
            sc, make_planner("safezone"), seed=seed, perception=per, keep_decisions=True
        ).run()
        steps = max(1, round(first_s / sc.dt))
        z1, zh = _zone_areas(e.decisions, steps, sc.world.static)
        paths[per] = e.robot_positions
        row[per] = {
            "outcome": e.outcome.value,
            "time_s": float(e.end_time),
            "collided_with": e.collided_with,
            "at_fault": bool(e.contact.at_fault) if e.contact is not None else None,
            "zone_area_step1_m2": z1,
            "zone_area_horizon_m2": zh,
            "way": _way(e.robot_positions, gate),
        }
    a, b = paths["perfect"], paths["lidar"]
    n = min(len(a), len(b))
    apart = np.flatnonzero(np.linalg.norm(a[:n] - b[:n], axis=1) > PART_DISTANCE)
    row["parted_at_s"] = float(apart[0] * sc.dt) if len(apart) else None
    return row


def _summary(rows: list[dict[str, Any]], gate: bool) -> str:
    lines = [
        "| perception | way | episodes | success | collisions | at fault | "
        "mean time of successes (s) | zone area at step 1 / H, first seconds (m²) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for per in PERCEPTIONS:
        ways = sorted({r[per]["way"] for r in rows}, key=str) if gate else [None]
        for way in ways + ([] if not gate else ["all"]):
            part = [r[per] for r in rows if way in (None, "all") or r[per]["way"] == way]
            if not part:
                continue
            ok = [p["time_s"] for p in part if p["outcome"] == "success"]
            col = sum(p["outcome"] == "collision" for p in part)
            fault = sum(bool(p["at_fault"]) for p in part)
            z1 = np.mean([p["zone_area_step1_m2"] for p in part])
            zh = np.mean([p["zone_area_horizon_m2"] for p in part])
            mean = f"{np.mean(ok):.2f}" if ok else "–"
            lines.append(
                f"| {per} | {way or 'all'} | {len(part)} | {len(ok)} | {col} | {fault} | {mean} "
                f"| {z1:.2f} / {zh:.2f} |"
            )
    parted = [r["parted_at_s"] for r in rows if r["parted_at_s"] is not None]
    if parted:
        lines.append("")
        lines.append(
            f"The two robots part (> {PART_DISTANCE} m apart) in {len(parted)} of {len(rows)} "
            f"episodes, at {np.median(parted):.2f} s at the median "
            f"({np.min(parted):.2f}–{np.max(parted):.2f} s)."
        )
    return "\n".join(lines)


def _gate(text: str | None) -> tuple[float, float] | None:
    if not text:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise SystemExit(f"--gate: expected X,Y (two numbers, m), got {text!r}") from None
    return x, y


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="default", help="a built-in name or a YAML file")
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--first", type=float, default=2.0, help="seconds the zones are averaged over")
    ap.add_argument("--gate", default=None, help="X,Y: which side of y = Y the robot crosses x = X")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="lidar-gap.json")
    args = ap.parse_args()
    if args.seeds < 1 or args.first <= 0 or args.workers < 1:
        raise SystemExit("--seeds and --workers must be >= 1 and --first > 0")
    gate = _gate(args.gate)
    try:  # a bad name or file fails here, in one line, before any worker starts
        load_scenario(args.scenario)
    except SafezoneError as e:
        raise SystemExit(f"--scenario: {e}") from None
    tasks = [
        (args.scenario, s, args.first, gate)
        for s in range(args.first_seed, args.first_seed + args.seeds)
    ]
    with ProcessPoolExecutor(args.workers) as ex:
        rows = list(ex.map(run_seed, tasks))
    write_json_atomic(args.out, rows, indent=1)
    print(_summary(rows, gate is not None))


if __name__ == "__main__":
    main()
