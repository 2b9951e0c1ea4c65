"""Tables of benchmark results, read from the store (analysis kept apart from the runs)."""

from __future__ import annotations

import hashlib
import json
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from safezone.bench.runner import success_interval
from safezone.io import write_text_atomic

#: Columns of the per-planner table: (key, header, format).
TABLE: tuple[tuple[str, str, str], ...] = (
    ("planner", "planner", "{}"),
    ("episodes", "episodes", "{}"),
    ("success", "success", "{:.3f}"),
    ("success_ci", "95 % CI", "{}"),
    ("collision", "collision", "{:.3f}"),
    ("at_fault", "collisions at fault", "{}"),
    ("not_at_fault", "not at fault", "{}"),
    ("timeout", "timeout", "{:.3f}"),
    ("time_s", "time of successes (s)", "{:.2f}"),
    ("path_length_m", "path of successes (m)", "{:.2f}"),
    ("cost_J", "mean J", "{:.3f}"),
    ("min_clearance_m", "min clearance (m)", "{:.3f}"),
    ("discomfort_s", "discomfort (s)", "{:.2f}"),
    ("plan_ms_median", "plan median (ms)", "{:.2f}"),
    ("plan_ms_p99", "plan p99 (ms)", "{:.1f}"),
    ("plan_cpu_ms_p99", "plan CPU p99 (ms)", "{:.1f}"),
)


def _mean(values: list[float | None]) -> float | None:
    xs = [float(v) for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(xs)) if xs else None


def _pooled(rows: Sequence[dict[str, Any]], series: str) -> np.ndarray:
    """Every step's value of a per-step series (ms) over ``rows``; rows without it (a
    store from an earlier version has no CPU times) add nothing."""
    parts = [np.asarray(r.get(series) or [], float) for r in rows]
    return np.concatenate(parts) if parts else np.zeros(0)


def aggregate(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (suite, planner, perception): rates, means of successful episodes, mean J, mean
    of the episodes' minimum clearance (collisions excluded), mean discomfort time, and the
    median and 99th percentile of the planning time over every step."""
    groups: dict[tuple[str, str, str, str, str], list[dict[str, Any]]] = defaultdict(list)
    configs: dict[str, set[str]] = defaultdict(set)
    for r in rows:
        cfg = json.dumps(r["planner_config"], sort_keys=True)
        label = planner_label(r["planner"], r["planner_config"])
        configs[label].add(cfg)
        groups[(r["suite"], robot_label(r), label, cfg, r["perception"])].append(r)
    out = []
    for (suite, robot, planner, cfg, perception), rs in sorted(groups.items()):
        if len(configs[planner]) > 1:  # one planner run with several configurations
            planner = f"{planner} [{hashlib.sha1(cfg.encode()).hexdigest()[:6]}]"
        n = len(rs)
        hits = [r for r in rs if r["collision"]]
        known = all(r.get("at_fault") is not None for r in hits)
        at_fault = sum(bool(r.get("at_fault")) for r in hits) if known else None
        k = sum(r["success"] for r in rs)
        ok = [r for r in rs if r["success"]]
        lo, hi = success_interval(k, n)
        ms = _pooled(rs, "plan_ms")
        cpu = _pooled(rs, "plan_cpu_ms")
        out.append(
            {
                "suite": suite,
                "robot": robot,
                "planner": planner,
                "perception": perception,
                "episodes": n,
                "success": k / n,
                "success_ci": f"{lo:.2f}–{hi:.2f}",
                "collision": sum(r["collision"] for r in rs) / n,
                "at_fault": at_fault,
                "not_at_fault": None if at_fault is None else len(hits) - at_fault,
                "timeout": sum(r["timeout"] for r in rs) / n,
                "time_s": _mean([r["time_s"] for r in ok]),
                "path_length_m": _mean([r["path_length_m"] for r in ok]),
                "cost_J": _mean([r["cost_J"] for r in ok]),
                "min_clearance_m": _mean([r["min_clearance_m"] for r in rs if not r["collision"]]),
                "discomfort_s": _mean([r["discomfort_s"] for r in rs]),
                "plan_ms_median": float(np.median(ms)) if len(ms) else None,
                "plan_ms_p99": float(np.percentile(ms, 99)) if len(ms) else None,
                "plan_cpu_ms_median": float(np.median(cpu)) if len(cpu) else None,
                "plan_cpu_ms_p99": float(np.percentile(cpu, 99)) if len(cpu) else None,
            }
        )
    return out


def robot_label(row: dict[str, Any]) -> str:
    """The kinematics of a row's robot, with the fields its run overrode (e.g.
    ``diff-drive (a_max=1, alpha_max=3, omega_max=2)``); ``holonomic`` for rows stored
    before kinematics existed."""
    model = row.get("kinematics") or "holonomic"
    given = json.loads(row["robot"]) if row.get("robot") else {}
    rest = ", ".join(
        f"{k}={v:g}" if isinstance(v, int | float) else f"{k}={v}"
        for k, v in sorted(given.items())
        if k != "model"
    )
    return f"{model} ({rest})" if rest else model


def planner_label(planner: str, config: dict[str, Any]) -> str:
    """The name a report gives a planner: ``+shield`` when the passive-safety shield was
    on."""
    return f"{planner} +shield" if config.get("shield") else planner


def declared_speeds(rows: Sequence[dict[str, Any]]) -> str:
    """The declared maximum speeds of a suite's rows, as a sentence fragment."""
    seen = {json.dumps(r.get("max_speeds"), sort_keys=True) for r in rows if r.get("max_speeds")}
    if not seen:
        return "not recorded"
    parts = []
    for text in sorted(seen):
        d = json.loads(text)
        nd = d.get("nondeterministic")
        det = d.get("deterministic")
        rs = d.get("random_sigmas")
        parts.append(
            (f"the paper's random movers their nominal speed + {rs:g} σ_v, other " if rs else "")
            + f"people {nd:g} m/s, deterministic movers "
            + ("their known motion" if det is None else f"{det:g} m/s")
            + ", static 0"
        )
    return "; ".join(parts)


#: Columns of the per-part tables of a suite (a pedestrian scene, a map).
GROUP_TABLE: tuple[tuple[str, str, str], ...] = (
    ("planner", "planner", "{}"),
    ("episodes", "episodes", "{}"),
    ("success", "success", "{:.3f}"),
    ("collision", "collision", "{:.3f}"),
    ("at_fault", "at fault", "{}"),
    ("not_at_fault", "not at fault", "{}"),
    ("timeout", "timeout", "{:.3f}"),
    ("time_s", "time of successes (s)", "{:.2f}"),
)


def group_tables(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Markdown lines of one table per part of a suite whose episodes fall into parts
    (:attr:`safezone.bench.suites.Suite.group`); none for the others."""
    from safezone.bench.suites import episode_group

    if not rows or episode_group(rows[0]["suite"], 0) is None:
        return []
    parts: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        parts[str(episode_group(r["suite"], int(r["episode"])))].append(r)
    out = []
    for name in sorted(parts):
        out += [f"**{name}**", "", markdown_table(aggregate(parts[name]), GROUP_TABLE), ""]
    return out


def markdown_table(
    stats: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str, str]] = TABLE
) -> str:
    """A Markdown table of :func:`aggregate` rows (one suite); with a ``robot`` column
    after the planner's when the rows are of more than one robot or of a robot with a
    heading (their kinematics)."""
    robots = {s.get("robot", "holonomic") for s in stats}
    if robots - {"holonomic"} and columns and columns[0][0] == "planner":
        columns = (columns[0], ("robot", "robot", "{}"), *columns[1:])
    head = "| " + " | ".join(h for _, h, _ in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    lines = [head, rule]
    for s in stats:
        cells = []
        for key, _, fmt in columns:
            v = s.get(key)
            cells.append("–" if v is None else fmt.format(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(
    rows: Sequence[dict[str, Any]], out: str | Path, title: str = "safezone benchmark"
) -> Path:
    """Write ``out/report.md`` with one table per suite and the plots beside it."""
    from safezone.viz.bench_plots import plot_latency, plot_success, plot_time_vs_success

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stats = aggregate(rows)
    parts = [f"# {title}", ""]
    for suite in sorted({s["suite"] for s in stats}):
        ss = [s for s in stats if s["suite"] == suite]
        perceptions = sorted({s["perception"] for s in ss})
        n = max(s["episodes"] for s in ss)
        parts += [
            f"## {suite}",
            "",
            f"{n} episodes per planner, the same for every planner; perception: "
            f"{', '.join(perceptions)}. Times and paths are means over successful episodes; "
            "clearance is the mean of each episode's minimum (collisions excluded); "
            "discomfort is the mean time closer than 0.2 m to a person; planning times are "
            "over every step. Collisions at fault: the robot was moving (faster than "
            "0.05 m/s) at the first contact, and the object kept to its declared maximum "
            "speed and did not appear within its reach of the robot; declared maximum "
            f"speeds: {declared_speeds([r for r in rows if r['suite'] == suite])}.",
            "",
            markdown_table(ss),
            "",
        ]
        parts += group_tables([r for r in rows if r["suite"] == suite])
        suite_rows = [r for r in rows if r["suite"] == suite]
        for name, fn in (
            ("success", plot_success),
            ("time-vs-success", plot_time_vs_success),
            ("latency", plot_latency),
        ):
            png = out / f"{suite}-{name}.png"
            fn(suite_rows if name == "latency" else ss, png, suite)
            parts += [f"![{suite}: {name}]({png.name})", ""]
    path = out / "report.md"
    write_text_atomic(path, "\n".join(parts))
    return path
