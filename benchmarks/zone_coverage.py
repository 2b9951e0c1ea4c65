"""Empirical coverage of the safe zones on the shipped pedestrian tracks (ETH, HOTEL, UCY).

For each predictor and confidence ``p``, the share of people's true positions ``k`` steps
ahead that fall inside the ``k``-step zone: the paper's zones (error bounds from each
track's residuals, with the planners' default floors) and the calibrated ones (adaptive
conformal prediction, learnt online). The three scenes are replayed one after the other at
the data's own 0.4 s step; each starts with an empty calibration.

    python benchmarks/zone_coverage.py                  # the table
    python benchmarks/zone_coverage.py --json rows.json # and the rows as JSON
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from safezone.io import write_json_atomic
from safezone.prediction.coverage import zone_coverage
from safezone.prediction.predictors import predictor_names
from safezone.scenario.pedestrians import SAMPLE_PERIOD, load_scene, scene_names


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--predictors", default=",".join(predictor_names()))
    ap.add_argument("--p", default="0.9,0.95,0.99", help="confidence levels")
    ap.add_argument("--horizon", type=int, default=8, help="steps of 0.4 s")
    ap.add_argument("--stride", type=int, default=1, help="forecast every N-th step")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args()
    ps = [float(x) for x in args.p.split(",")]
    totals: dict[tuple[str, bool, float, int], list[int]] = defaultdict(lambda: [0, 0])
    t0 = time.perf_counter()
    for name in args.predictors.split(","):
        for scene in scene_names():
            sc = load_scene(scene)
            for r in zone_coverage(
                sc.tracks, SAMPLE_PERIOD, name, ps, args.horizon, stride=args.stride
            ):
                cell = totals[(r.predictor, r.calibrated, r.p, r.k)]
                cell[0] += r.covered
                cell[1] += r.n
    rows = [
        {
            "predictor": pr,
            "calibrated": c,
            "p": p,
            "k": k,
            "coverage": round(v[0] / v[1], 4) if v[1] else None,
            "n": v[1],
        }
        for (pr, c, p, k), v in sorted(totals.items())
    ]
    ks = sorted({r["k"] for r in rows})
    print(f"coverage of the k-step zones (k × {SAMPLE_PERIOD} s), {', '.join(scene_names())}")
    print("| predictor | zones | p | " + " | ".join(f"k={k}" for k in ks) + " | n (k=1) |")
    print("|---|---|---|" + "---|" * len(ks) + "---|")
    for pr in args.predictors.split(","):
        for c in (False, True):
            for p in ps:
                sel = {
                    r["k"]: r
                    for r in rows
                    if (r["predictor"], r["calibrated"], r["p"]) == (pr, c, p)
                }
                cells = " | ".join(f"{sel[k]['coverage']:.3f}" for k in ks)
                print(
                    f"| {pr} | {'calibrated' if c else 'paper'} | {p} | {cells} | {sel[1]['n']} |"
                )
    if args.json:
        write_json_atomic(args.json, rows)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
