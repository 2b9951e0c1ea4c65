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
  known_map_route`, computed once per map and kept with the results), and the ratio of the
  distance the explorer drove until it had seen all to that route.

The cell is 0.5 m, the robot a disc of radius 0.3 m, the lidar 720 beams all round, 10 m.
Episodes run in ``--workers`` processes; results are appended to ``--out`` (JSON lines) as
they finish, and a rerun skips the ones already there.

Run:  python benchmarks/unknown_maps.py [--maps arena,lak303d,Berlin_0_256] [--lines 20]
      [--explore arena,lak303d] [--order sweep|nearest|tour|gain] [--workers 2]
      [--out unknown-maps.jsonl]
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from safezone.missions.explore import DEFAULT_ORDER, ORDERS
from safezone.scenario.builtin import MOVINGAI_CELL, _movingai_free, load_builtin_scenario


def _lines(map_name: str, n: int, max_length: float) -> list[int]:
    """``n`` lines spread evenly over those of at most ``max_length`` m, each replaced by the
    next one when the disc robot cannot solve it (start or goal too close to a wall)."""
    _, lines, _ = _movingai_free(map_name)
    ok = [i for i, ln in enumerate(lines) if ln.optimal_length * MOVINGAI_CELL <= max_length]
    picks = np.unique(np.linspace(0, len(ok) - 1, min(n, len(ok))).round().astype(int))
    out: list[int] = []
    for j in picks:
        for i in ok[j:]:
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
        "plan_ms_median": s["plan_ms_median"],
        "plan_ms_p99": s["plan_ms_p99"],
        # CPU time of the planning thread (the wall time above also holds what the host
        # took the core away for)
        "plan_cpu_ms_median": s["plan_cpu_ms_median"],
        "plan_cpu_ms_p99": s["plan_cpu_ms_p99"],
    }


def _explore(job: tuple[str, int, str, str]) -> dict[str, object]:
    from safezone.missions.run import run_explore

    map_name, _, planner, order = job
    sc = load_builtin_scenario(f"movingai/{map_name}")
    res = run_explore(sc, planner, order=order)
    summary = dict(res.summary)
    summary.pop("coverage_curve")
    return {"kind": "explore", "map": map_name, **summary}


def _route(job: tuple[str, int, str, str]) -> dict[str, object]:
    from safezone.missions.known_map_route import known_map_route

    map_name = job[0]
    route = known_map_route(load_builtin_scenario(f"movingai/{map_name}"))
    figures = route.summary()
    figures.pop("path_at_full_over_route")  # per explore run: printed with each below
    return {"kind": "known-map-route", "map": map_name, "line": -1, **figures}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="arena,lak303d,Berlin_0_256")
    ap.add_argument("--lines", type=int, default=20)
    ap.add_argument("--max-length", type=float, default=60.0, help="m")
    ap.add_argument("--explore", default="arena,lak303d")
    ap.add_argument("--planner", default="safezone")
    ap.add_argument("--order", default=DEFAULT_ORDER, choices=ORDERS, help="explore order")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("unknown-maps.jsonl"))
    args = ap.parse_args()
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
    for m in [x for x in args.explore.split(",") if x]:
        if ("explore", m, -1, args.order) not in done:
            jobs.append((_explore, (m, -1, args.planner, args.order)))
        if ("known-map-route", m, -1, "") not in done:
            jobs.append((_route, (m, -1, args.planner, args.order)))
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
    for m in [x for x in args.explore.split(",") if x]:
        ref = next((r for r in rows if r["kind"] == "known-map-route" and r["map"] == m), None)
        if ref is not None:
            print(
                f"known-map route {m}: {ref['length_m']:.1f} m over {ref['viewpoints']} "
                f"viewpoints ({ref['candidates']} candidates), coverage {ref['coverage']:.4f}"
            )
        for r in rows:
            if r["kind"] == "explore" and r["map"] == m and r.get("order", "nearest") == args.order:
                if ref is not None and r.get("path_at_full_m") is not None:
                    print(
                        f"explore {m} ({r['order']}): driven until all was seen "
                        f"{r['path_at_full_m']:.1f} m = "
                        f"{float(r['path_at_full_m']) / float(ref['length_m']):.2f}"  # type: ignore[arg-type]
                        " × the known-map route"
                    )
                print(
                    f"explore {m} ({r.get('order', 'nearest')}): coverage {r['coverage']:.3f}, "
                    f"90 % at {r.get('t90_s')} s, all at {r.get('t_full_s')} s, explored in "
                    f"{r['explore_time_s']} s, path {r['path_length_m']:.1f} m, time "
                    f"{r['time_s']:.1f} s, collision {r['collision']}, reached goal {r['success']}"
                )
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


if __name__ == "__main__":
    main()
