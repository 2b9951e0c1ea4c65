"""The README's benchmark tables from a results database (one Markdown table per suite).

    python benchmarks/bench_tables.py bench-results/results.sqlite [--suites a,b]

Columns: success (95 % CI), collisions at fault and not at fault, timeouts, time of
successes, mean J, planning time (wall median, CPU p99); each planner with and without the
passive-safety shield where both were run. Per-scene (and per-map) tables follow for the
suites whose episodes fall into parts.
"""

from __future__ import annotations

import argparse

from safezone.bench.report import aggregate, group_tables, markdown_table
from safezone.bench.store import ResultStore

COLUMNS = (
    ("planner", "planner", "{}"),
    ("episodes", "episodes", "{}"),
    ("success", "success", "{:.3f}"),
    ("success_ci", "95 % CI", "{}"),
    ("at_fault", "collisions at fault", "{}"),
    ("not_at_fault", "not at fault", "{}"),
    ("timeout", "timeout", "{:.3f}"),
    ("time_s", "time of successes (s)", "{:.2f}"),
    ("cost_J", "mean J", "{:.3f}"),
    ("plan_ms_median", "plan median (ms)", "{:.1f}"),
    ("plan_cpu_ms_p99", "plan CPU p99 (ms)", "{:.0f}"),
)


def fault_table(rows: list[dict], suites: list[str]) -> str:  # type: ignore[type-arg]
    """Planners × suites: collisions at fault / all collisions (episodes)."""
    stats = {(s["suite"], s["planner"]): s for s in aggregate(rows)}
    planners = sorted({p for _, p in stats})
    head = "| planner | " + " | ".join(f"`{s}`" for s in suites) + " |"
    lines = [head, "|---|" + "---|" * len(suites)]
    for p in planners:
        cells = []
        for s in suites:
            st = stats.get((s, p))
            if st is None:
                cells.append("–")
                continue
            hits = round(st["collision"] * st["episodes"])
            cells.append(f"{st['at_fault']} / {hits}")
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    shielded = [r for r in rows if r["collision"] and r["planner_config"].get("shield")]
    moving = [r for r in shielded if (r.get("robot_speed_at_contact_mps") or 0) > 0.05]
    over = sum(bool(r.get("object_over_speed")) for r in moving)
    appeared = sum(bool(r.get("appeared_in_contact")) for r in moving)
    lines += [
        "",
        f"Shielded planners: {len(shielded)} collisions, {len(moving)} of them with the robot "
        f"moving ({over} with an object faster than declared, {appeared} with one that "
        "appeared in contact).",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("db")
    ap.add_argument("--suites", default=None)
    ap.add_argument("--episodes", type=int, default=None, help="only the first N of a suite")
    ap.add_argument(
        "--faults", action="store_true", help="one table: collisions at fault / all, per suite"
    )
    args = ap.parse_args()
    with ResultStore(args.db) as store:
        rows = store.rows()
    if args.episodes is not None:
        rows = [r for r in rows if r["episode"] < args.episodes]
    suites = sorted({r["suite"] for r in rows})
    if args.suites:
        suites = [s for s in args.suites.split(",") if s in suites]
    if args.faults:
        print(fault_table(rows, suites))
        return
    for suite in suites:
        rs = [r for r in rows if r["suite"] == suite]
        print(f"**`{suite}`**\n")
        print(markdown_table(aggregate(rs), COLUMNS))
        print()
        for line in group_tables(rs):
            print(line)


if __name__ == "__main__":
    main()
