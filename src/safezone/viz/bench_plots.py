"""Plots of benchmark results: success per planner, time against success, planning time."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from safezone.viz.plot import save_figure


def _save(fig: Any, path: str | Path) -> None:
    save_figure(fig, path, dpi=110)


def plot_success(stats: Sequence[dict[str, Any]], path: str | Path, title: str = "") -> None:
    """Stacked success / collision (at fault, not at fault) / timeout rates per planner."""
    names = [s["planner"] for s in stats]
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(1.2 * len(names) + 2, 3.2))
    bottom = np.zeros(len(names))
    n = np.array([max(s["episodes"], 1) for s in stats], dtype=float)
    known = all(s.get("at_fault") is not None for s in stats)
    parts: list[tuple[np.ndarray, str, str, str | None]] = [
        (np.array([s["success"] for s in stats]), "success", "#2a9d8f", None)
    ]
    if known:
        fault = np.array([s["at_fault"] for s in stats]) / n
        parts += [
            (fault, "collision, at fault", "#e63946", None),
            (
                np.array([s["collision"] for s in stats]) - fault,
                "collision, not at fault",
                "#f4a3a8",
                "//",
            ),
        ]
    else:
        parts.append((np.array([s["collision"] for s in stats]), "collision", "#e63946", None))
    parts.append((np.array([s["timeout"] for s in stats]), "timeout", "#adb5bd", None))
    for v, label, colour, hatch in parts:
        ax.bar(x, v, bottom=bottom, color=colour, label=label, hatch=hatch, edgecolor="white")
        bottom += v
    ax.set_xticks(x, names, rotation=20, ha="right")
    ax.set_ylim(0, 1)
    ax.set_ylabel("fraction of episodes")
    ax.set_title(f"{title}: outcomes" if title else "outcomes", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    _save(fig, path)


def plot_time_vs_success(
    stats: Sequence[dict[str, Any]], path: str | Path, title: str = ""
) -> None:
    """Mean time of successful episodes against the success rate, one point per planner."""
    fig, ax = plt.subplots(figsize=(4.6, 3.4))
    for s in stats:
        if s["time_s"] is None:
            continue
        ax.scatter(s["success"], s["time_s"], s=30)
        ax.annotate(
            s["planner"],
            (s["success"], s["time_s"]),
            fontsize=8,
            xytext=(4, 3),
            textcoords="offset points",
        )
    ax.set_xlim(-0.02, 1.05)
    ax.set_xlabel("success rate")
    ax.set_ylabel("mean time of successes (s)")
    ax.set_title(f"{title}: time vs success" if title else "time vs success", fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def plot_latency(rows: Sequence[dict[str, Any]], path: str | Path, title: str = "") -> None:
    """Median and 99th percentile planning time per step against the number of objects."""
    by: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        by[r["planner"]][int(r.get("n_objects") or 0)].extend(r["plan_ms"])
    fig, ax = plt.subplots(figsize=(5.0, 3.4))
    for planner, per_n in sorted(by.items()):
        ns = sorted(per_n)
        med = [np.median(per_n[n]) if per_n[n] else np.nan for n in ns]
        p99 = [np.percentile(per_n[n], 99) if per_n[n] else np.nan for n in ns]
        (line,) = ax.plot(ns, med, "o-", label=f"{planner} median", ms=3)
        ax.plot(ns, p99, "x--", color=line.get_color(), ms=4, lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("objects in the episode")
    ax.set_ylabel("planning time per step (ms)")
    ax.set_title(
        f"{title}: planning time (–: median, --: p99)" if title else "planning time", fontsize=10
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)
