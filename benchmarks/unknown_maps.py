"""Benchmark: navigate and explore on the Moving AI maps under lidar perception (issue 4).

* ``navigate``: for each map, ``--lines`` scenario lines spread evenly over the lines whose
  octile optimum is at most ``--max-length`` m (the .scen files are ordered by length), run
  under lidar perception (the robot starts knowing nothing); prints success, collisions and
  the ratio of the path driven to the shortest path on the known (true) map (to within the
  goal tolerance, where the episode ends).
* ``explore``: frontier exploration from the default problem of each ``--explore`` map
  (``--order``: the sweep, the default; the nearest frontier first, the tour, or the gain);
  prints coverage of the reachable free area, Explore-Bench's times to 90 % and to all of
  it, path and time; beside them the reference of each map, the length of a route that
  sees it all when the map is known (:func:`safezone.missions.known_map_route.
  known_map_route`, computed once per start and kept with the results), and the ratio of
  the distance the explorer drove until it had seen all to that route. One run is one
  sample of a chaotic process (a step's difference early on changes the whole tour), so
  ``--explore-starts N`` also explores from ``N - 1`` more starts, the goals of problems of
  the map spread evenly over its .scen lines, and prints the median and range over them.

The cell is 0.5 m, the robot a disc of radius 0.3 m, the lidar 720 beams all round, 10 m.
Episodes run in ``--workers`` processes; results are appended to ``--out`` (JSON lines) as
they finish, and a rerun skips the ones already there.

Run:  python benchmarks/unknown_maps.py [--maps arena,lak303d,Berlin_0_256] [--lines 20]
      [--explore arena,lak303d] [--order sweep|nearest|tour|gain] [--explore-starts 1]
      [--workers 2] [--out unknown-maps.jsonl]
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path

import numpy as np

from safezone.missions.explore import DEFAULT_ORDER, ORDERS
from safezone.scenario.builtin import MOVINGAI_CELL, _movingai_free, load_builtin_scenario
from safezone.scenario.scenario import Scenario


def _lines(map_name: str, n: int, max_length: float, back: bool = False) -> list[int]:
    """``n`` lines spread evenly over those of at most ``max_length`` m, each replaced by the
    next one when the disc robot cannot solve it (start or goal too close to a wall), and
    with ``back`` by the one before when no later line is left (the last pick: the
    navigate benchmark's lines are those without it)."""
    _, lines, _ = _movingai_free(map_name)
    ok = [i for i, ln in enumerate(lines) if ln.optimal_length * MOVINGAI_CELL <= max_length]
    picks = np.unique(np.linspace(0, len(ok) - 1, min(n, len(ok))).round().astype(int))
    out: list[int] = []
    for j in picks:
        for i in ok[j:] + (ok[:j][::-1] if back else []):
            if i in out:
                continue
            try:
                load_builtin_scenario(f"movingai/{map_name}", scen_line=i)
            except Exception:  # unsolvable for the disc robot: try the next line
                continue
            out.append(i)
            break
    return out


def _navigate(job: tuple[str, int, str]) -> dict[str, object]:
    from safezone.control import make_planner
    from safezone.metrics import summarize
    from safezone.sim import Simulator

    map_name, line, planner = job
    try:
        sc = load_builtin_scenario(f"movingai/{map_name}", scen_line=line)
    except Exception as exc:  # a line the disc robot cannot solve
        return {"kind": "navigate", "map": map_name, "line": line, "skipped": str(exc)}
    ep = Simulator(sc, make_planner(planner), seed=0, perception="lidar").run()
    s = summarize(ep)
    return {
        "kind": "navigate",
        "map": map_name,
        "line": line,
        "planner": planner,
        "outcome": str(ep.outcome),
        "path_length_m": s["path_length_m"],
        "shortest_path_m": s["shortest_path_m"],
        # The episode ends within the goal tolerance: compare with the shortest path to there.
        "ratio": (
            s["path_length_m"] / (s["shortest_path_m"] - sc.goal_tolerance)
            if s["shortest_path_m"] and s["shortest_path_m"] > sc.goal_tolerance
            else None
        ),
        "time_s": s["time_s"],
        # the paper's cost: 1 is the known-map shortest path driven at full speed
        "cost_J": s["cost_J"],
        "plan_ms_median": s["plan_ms_median"],
        "plan_ms_p99": s["plan_ms_p99"],
        # CPU time of the planning thread (the wall time above also holds what the host
        # took the core away for)
        "plan_cpu_ms_median": s["plan_cpu_ms_median"],
        "plan_cpu_ms_p99": s["plan_cpu_ms_p99"],
    }


def _explore_scenario(map_name: str, line: int) -> Scenario:
    """The map's default problem (``line`` -1), or the problem of that .scen line reversed:
    the explorer starts at its goal (the lines' starts cluster in one corner on some maps,
    arena's all within 3.4 m, where their goals spread over the map)."""
    if line < 0:
        return load_builtin_scenario(f"movingai/{map_name}")
    sc = load_builtin_scenario(f"movingai/{map_name}", scen_line=line)
    return replace(sc, start=sc.goal.copy(), goal=sc.start.copy())


def _explore(job: tuple[str, int, str, str]) -> dict[str, object]:
    from safezone.missions.run import run_explore

    map_name, line, planner, order = job
    res = run_explore(_explore_scenario(map_name, line), planner, order=order)
    summary = dict(res.summary)
    summary.pop("coverage_curve")
    return {"kind": "explore", "map": map_name, "line": line, **summary}


def _route(job: tuple[str, int, str, str]) -> dict[str, object]:
    from safezone.missions.known_map_route import known_map_route

    map_name, line = job[0], job[1]
    figures = known_map_route(_explore_scenario(map_name, line)).summary()
    figures.pop("path_at_full_over_route")  # per explore run: printed with each below
    return {"kind": "known-map-route", "map": map_name, "line": line, **figures}


def _spread(values: list[float], fmt: str) -> str:
    """``median (min–max)`` of ``values``."""
    return f"{np.median(values):{fmt}} ({min(values):{fmt}}–{max(values):{fmt}})"


Row = dict[str, object]


def _index(rows: list[Row]) -> tuple[dict[tuple[object, object], Row], dict[tuple, Row]]:
    """The known-map routes by ``(map, line)`` and the explore runs by ``(map, line,
    order)``."""
    routes = {(r["map"], r["line"]): r for r in rows if r["kind"] == "known-map-route"}
    runs = {
        (r["map"], r["line"], r.get("order", "nearest")): r for r in rows if r["kind"] == "explore"
    }
    return routes, runs


def _over_route(run: Row, route: Row | None) -> float | None:
    """The distance ``run`` drove until it had seen all over ``route``'s length."""
    if route is None or run.get("path_at_full_m") is None:
        return None
    return float(run["path_at_full_m"]) / float(route["length_m"])  # type: ignore[arg-type]


def _compare_orders(
    m: str, lines: list[int], routes: dict[tuple[object, object], Row], runs: dict[tuple, Row]
) -> None:
    """A markdown table of every order run from all of ``lines`` on map ``m``: the time to
    see all and the distance driven by then over each start's known-map route (median and
    range), T₉₀, and from how many starts it saw all sooner and later than the default
    order."""
    orders = [o for o in ORDERS if all((m, ln, o) in runs for ln in lines)]
    if not orders:
        return

    def t_full(r: Row) -> float:
        return np.inf if r.get("t_full_s") is None else float(r["t_full_s"])  # type: ignore[arg-type]

    print(f"\n{m}, {len(lines)} starts (lines {', '.join(map(str, lines))}; -1: the default)\n")
    print(
        "| order | all seen (s) | driven by then (× known-map route) | T₉₀ (s) "
        f"| against {DEFAULT_ORDER}, start by start |\n|---|---|---|---|---|"
    )
    for o in orders:
        rs = [runs[(m, ln, o)] for ln in lines]
        full = [t_full(r) for r in rs]
        seen = [t for t in full if np.isfinite(t)]
        over = [_over_route(r, routes.get((m, ln))) for ln, r in zip(lines, rs, strict=True)]
        ratios = [x for x in over if x is not None]
        t90 = [float(r["t90_s"]) for r in rs if r.get("t90_s") is not None]  # type: ignore[arg-type]
        if o == DEFAULT_ORDER or DEFAULT_ORDER not in orders:
            sooner = "–"
        else:
            other = [t_full(runs[(m, ln, DEFAULT_ORDER)]) for ln in lines]
            won = sum(t < b for t, b in zip(full, other, strict=True))
            lost = sum(t > b for t, b in zip(full, other, strict=True))
            sooner = f"{won} sooner, {lost} later"
        print(
            f"| {o} | {_spread(seen, '.1f') if seen else '–'}"
            + ("" if len(seen) == len(rs) else f" ({len(rs) - len(seen)} never)")
            + f" | {_spread(ratios, '.2f') if ratios else '–'} | "
            f"{_spread(t90, '.1f') if t90 else '–'} | {sooner} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="arena,lak303d,Berlin_0_256")
    ap.add_argument("--lines", type=int, default=20)
    ap.add_argument("--max-length", type=float, default=60.0, help="m")
    ap.add_argument("--explore", default="arena,lak303d")
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--order", default=DEFAULT_ORDER, choices=ORDERS, help="explore order")
    ap.add_argument(
        "--explore-starts",
        type=int,
        default=1,
        help="explore each map from this many starts: the default problem's and those of "
        "evenly spread .scen lines",
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("unknown-maps.jsonl"))
    args = ap.parse_args()
    if args.explore_starts < 1:
        ap.error(f"--explore-starts must be >= 1, got {args.explore_starts}")
    done: set[tuple[str, str, int, str]] = set()
    rows: list[dict[str, object]] = []
    if args.out.exists():
        for text in args.out.read_text().splitlines():
            if text.strip():
                r = json.loads(text)
                rows.append(r)
                done.add(
                    (
                        str(r["kind"]),
                        str(r["map"]),
                        int(r.get("line", -1)),  # type: ignore[arg-type]
                        str(r.get("order", "nearest")) if r["kind"] == "explore" else "",
                    )
                )
    jobs = []
    for m in [x for x in args.maps.split(",") if x]:
        for line in _lines(m, args.lines, args.max_length):
            if ("navigate", m, line, "") not in done:
                jobs.append((_navigate, (m, line, args.planner)))
    starts: dict[str, list[int]] = {}
    for m in [x for x in args.explore.split(",") if x]:
        more = (
            _lines(m, args.explore_starts - 1, np.inf, back=True) if args.explore_starts > 1 else []
        )
        starts[m] = [-1, *more]
        for line in starts[m]:
            if ("explore", m, line, args.order) not in done:
                jobs.append((_explore, (m, line, args.planner, args.order)))
            if ("known-map-route", m, line, "") not in done:
                jobs.append((_route, (m, line, args.planner, args.order)))
    with ProcessPoolExecutor(args.workers) as ex, args.out.open("a") as fh:
        futs = [ex.submit(fn, job) for fn, job in jobs]
        for f in as_completed(futs):
            r = f.result()
            if r["kind"] == "explore":
                r.setdefault("line", -1)
            fh.write(json.dumps(r) + "\n")
            fh.flush()
            rows.append(r)
            print(json.dumps(r), flush=True)
    print()
    routes, runs = _index(rows)
    for m, lines in starts.items():
        for line in lines:
            ref, run = routes.get((m, line)), runs.get((m, line, args.order))
            where = m if line < 0 else f"{m} (line {line})"
            if ref is not None:
                print(
                    f"known-map route {where}: {ref['length_m']:.1f} m over {ref['viewpoints']} "
                    f"viewpoints ({ref['candidates']} candidates), coverage {ref['coverage']:.4f}"
                )
            if run is None:
                continue
            ratio = _over_route(run, ref)
            if ratio is not None:
                print(
                    f"explore {where} ({run['order']}): driven until all was seen "
                    f"{run['path_at_full_m']:.1f} m = {ratio:.2f} × the known-map route"
                )
            print(
                f"explore {where} ({run.get('order', 'nearest')}): coverage "
                f"{run['coverage']:.3f}, 90 % at {run.get('t90_s')} s, all at "
                f"{run.get('t_full_s')} s, explored in {run['explore_time_s']} s, path "
                f"{run['path_length_m']:.1f} m, time {run['time_s']:.1f} s, collision "
                f"{run['collision']}, reached goal {run['success']}"
            )
        if len(lines) > 1:
            _compare_orders(m, lines, routes, runs)
    for m in [x for x in args.maps.split(",") if x]:
        rs = [r for r in rows if r["kind"] == "navigate" and r["map"] == m and "outcome" in r]
        if not rs:
            continue
        ok = [r for r in rs if r["outcome"] == "success"]
        col = sum(r["outcome"] == "collision" for r in rs)
        ratios = [float(r["ratio"]) for r in ok if r["ratio"]]  # type: ignore[arg-type]
        cpu = [float(r["plan_cpu_ms_p99"]) for r in rs if r.get("plan_cpu_ms_p99") is not None]
        if cpu:
            print(
                f"navigate {m}: plan CPU p99 per episode: worst {max(cpu):.0f} ms, median "
                f"{np.median(cpu):.0f} ms; wall p99 worst "
                f"{max(float(r['plan_ms_p99']) for r in rs):.0f} ms"  # type: ignore[arg-type]
            )
        print(
            f"navigate {m}: {len(ok)}/{len(rs)} reached, {col} collisions; path / known-map "
            f"shortest path: median {np.median(ratios):.3f}, mean {np.mean(ratios):.3f}, "
            f"max {np.max(ratios):.3f}"
            if ratios
            else f"navigate {m}: 0/{len(rs)} reached"
        )
        costs = [float(r["cost_J"]) for r in ok if r.get("cost_J") is not None]  # type: ignore[arg-type]
        if costs:
            print(
                f"navigate {m}: J median {np.median(costs):.3f}, mean {np.mean(costs):.3f}, "
                f"max {np.max(costs):.3f}; time of the reached: total "
                f"{sum(float(r['time_s']) for r in ok):.1f} s"  # type: ignore[arg-type]
            )


if __name__ == "__main__":
    main()
