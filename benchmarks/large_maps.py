"""Benchmark: cluttered and large maps (512 × 512 cells): scenario build, reach, path, speed.

Maps:

* ``random``: 512 × 512 cells, 10 % of them blocked at random (seeded), with 20 problems
  of free start and goal cells 10–60 m apart that an 8-connected path joins (written to
  ``--data``, a ``.map`` and ``.map.scen`` pair, made again only when missing);
* ``maze512-4-0`` (shipped), corridors 4 cells wide;
* ``8room_000`` (shipped; or from ``--maps-dir``): rooms joined by one-cell doors, which a
  disc of radius 0.3 m cannot pass at 0.5 m cells, so it runs with ``--room-cell`` m cells
  (1.0 by default, as the built-in ``movingai/8room_000``: doors of 1 m).

For each map, ``--problems`` problems spread over those of at most ``--max-length`` m;
per problem: the CPU time to build the scenario (reading the map, snapping start and goal,
checking that they are joined, the world), then one episode of ``--planner`` under
``--perception`` (default perfect: the static map is known) with the outcome, the path
against the summary's reference shortest path (the exact geodesic where it can be built,
else the planners' grid field pulled tight, an upper bound: ``exact`` says which), the time
to the goal and the paper's cost J (1 is the reference driven at full speed; see
``safezone.metrics.cost``), and the planning CPU time per step (median and p99). Results
are appended to ``--out`` (JSON lines) as episodes finish; a rerun skips those already
there. ``--set KEY=VALUE`` (repeatable) sets a planner parameter; each configuration's rows
are kept apart in ``--out``.
``--build-only`` times the scenario builds alone (no episode; written to
``large-maps-build.jsonl`` unless ``--out`` is given).

    python benchmarks/large_maps.py [--maps random,maze512-4-0,8room_000] [--problems 20]
        [--maps-dir DIR] [--perception perfect|lidar] [--workers 2] [--out large-maps.jsonl]
    python benchmarks/large_maps.py --build-only
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from compare_configs import add_set_option

CELL = 0.5


def random_map(path: Path, size: int = 512, share: float = 0.10, seed: int = 0) -> None:
    """Write a ``size``² map with ``share`` of its cells blocked at random, and 20
    problems (free cells 10–60 m apart, joined by an 8-connected path, with their octile
    optimum in cells as Moving AI's files give it)."""
    from scipy.sparse.csgraph import dijkstra

    rng = np.random.default_rng(seed)
    blocked = rng.random((size, size)) < share
    rows = ["".join("@" if b else "." for b in row) for row in blocked]
    path.write_text(f"type octile\nheight {size}\nwidth {size}\nmap\n" + "\n".join(rows) + "\n")
    graph = _octile_graph(~blocked)
    lines = ["version 1"]
    free = np.argwhere(~blocked)
    while len(lines) < 21:
        a, b = free[rng.integers(len(free), size=2)]
        d_m = CELL * float(np.hypot(*(a - b)))
        if not 10.0 <= d_m <= 60.0:
            continue
        opt = float(dijkstra(graph, indices=int(a[0] * size + a[1]))[b[0] * size + b[1]])
        if not np.isfinite(opt):
            continue
        # file (x, y) = (column, row), row 0 at the top
        cols = [int(opt // 4), path.name, size, size, a[1], a[0], b[1], b[0], f"{opt:.8f}"]
        lines.append("\t".join(str(c) for c in cols))
    Path(str(path) + ".scen").write_text("\n".join(lines) + "\n")


def _octile_graph(free: np.ndarray):  # type: ignore[no-untyped-def]
    """8-connected moves between free cells (no corner cutting), lengths in cells."""
    from scipy.sparse import coo_matrix

    ny, nx = free.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    a, b, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = 0, ny - dr
        c0, c1 = max(0, -dc), nx - max(0, dc)
        ok = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc:  # no corner cutting: both side cells free
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        a.append(idx[r0:r1, c0:c1][ok])
        b.append(idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][ok])
        w.append(np.full(int(ok.sum()), np.hypot(dr, dc)))
    aa, bb, ww = np.concatenate(a), np.concatenate(b), np.concatenate(w)
    m = coo_matrix((ww, (aa, bb)), shape=(ny * nx, ny * nx)).tocsr()
    return m + m.T


def _problems(map_path: Path, n: int, max_length: float, cell: float) -> list[int]:
    from safezone.scenario.movingai import read_scen

    lines = read_scen(Path(str(map_path) + ".scen"))
    ok = [i for i, ln in enumerate(lines) if 0 < ln.optimal_length * cell <= max_length]
    picks = np.unique(np.linspace(0, len(ok) - 1, min(n, len(ok))).round().astype(int))
    return [ok[j] for j in picks]


def _episode(job: tuple[str, str, int, float, str, str, bool, str]) -> dict[str, object]:
    from safezone.control import make_planner
    from safezone.errors import SafezoneError
    from safezone.metrics import summarize
    from safezone.scenario.loader import load_scenario_text
    from safezone.sim import Simulator

    label, map_file, line, cell, planner, perception, build_only, config = job
    doc = json.dumps(  # a YAML flow mapping
        {
            "name": f"{label}#{line}",
            "map": {"file": map_file, "scen": map_file + ".scen", "line": line, "cell_size": cell},
            "robot": {
                "shape": {"type": "disc", "radius": 0.3},
                "v_max": 1.0,
                "goal_tolerance": 0.1,
            },
            "dt": 0.25,
            "time_limit": 600,
        }
    )
    c0 = time.process_time()
    try:
        sc = load_scenario_text(doc, source=label)
    except SafezoneError as exc:
        return {"map": label, "line": line, "skipped": str(exc)}
    build_s = time.process_time() - c0
    if build_only:
        return {"map": label, "line": line, "cell": cell, "build_cpu_s": build_s}
    planned = make_planner(planner, **json.loads(config))
    ep = Simulator(sc, planned, seed=0, perception=perception).run()
    s = summarize(ep)
    ref = s["shortest_path_m"]
    return {
        "map": label,
        "line": line,
        "cell": cell,
        "planner": planner,
        "config": config,
        "perception": perception,
        "build_cpu_s": build_s,
        "outcome": str(ep.outcome),
        "path_length_m": s["path_length_m"],
        "shortest_path_m": ref,
        "exact": s["shortest_path_exact"],
        "ratio": s["path_length_m"] / (ref - sc.goal_tolerance) if ref and ref > 0.2 else None,
        "time_s": s["time_s"],
        "cost_J": s["cost_J"],
        "plan_cpu_ms_median": s["plan_cpu_ms_median"],
        "plan_cpu_ms_p99": s["plan_cpu_ms_p99"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="random,maze512-4-0,8room_000")
    ap.add_argument("--problems", type=int, default=20)
    ap.add_argument("--max-length", type=float, default=60.0, help="m")
    ap.add_argument(
        "--maps-dir", type=Path, default=None, help="where 8room_000.map is (default: shipped)"
    )
    ap.add_argument("--room-cell", type=float, default=1.0, help="8room_000's cell, m")
    ap.add_argument("--data", type=Path, default=Path("large-maps-data"))
    ap.add_argument("--planner", default="safezone")
    add_set_option(ap)
    ap.add_argument("--perception", default="perfect", choices=("perfect", "lidar"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="default: large-maps.jsonl")
    ap.add_argument("--build-only", action="store_true", help="time the scenario builds alone")
    args = ap.parse_args()
    from safezone.cli import parse_assignments

    config = json.dumps(parse_assignments(args.set), sort_keys=True)
    if args.out is None:
        args.out = Path("large-maps-build.jsonl" if args.build_only else "large-maps.jsonl")
    from importlib import resources

    rows = []
    if args.out.exists():
        rows = [json.loads(t) for t in args.out.read_text().splitlines() if t.strip()]
    # (a row without a configuration is of the defaults; build rows have none)
    key = "{}" if args.build_only else config
    rows = [r for r in rows if r.get("config", "{}") == key]
    done = {(r["map"], r["line"]) for r in rows}
    jobs = []
    for name in [m for m in args.maps.split(",") if m]:
        cell = CELL
        if name == "random":
            args.data.mkdir(parents=True, exist_ok=True)
            path = args.data / "random512-10.map"
            if not path.exists() or not Path(str(path) + ".scen").exists():
                random_map(path)
        elif name == "8room_000":
            folder = (
                args.maps_dir
                if args.maps_dir is not None
                else Path(str(resources.files("safezone") / "data" / "maps"))
            )
            path, cell = folder / "8room_000.map", args.room_cell
        else:
            path = Path(str(resources.files("safezone") / "data" / "maps" / f"{name}.map"))
        for line in _problems(path, args.problems, args.max_length, cell):
            if (name, line) not in done:
                jobs.append(
                    (
                        name,
                        str(path.resolve()),
                        line,
                        cell,
                        args.planner,
                        args.perception,
                        args.build_only,
                        config,
                    )
                )
    with ProcessPoolExecutor(args.workers) as ex, args.out.open("a") as fh:
        for f in as_completed([ex.submit(_episode, j) for j in jobs]):
            r = f.result()
            fh.write(json.dumps(r) + "\n")
            fh.flush()
            rows.append(r)
            print(json.dumps(r), flush=True)
    if args.build_only:
        print("\n| map | problems | built | refused | build CPU s: median / max |")
        print("|---|---|---|---|---|")
        for name in [m for m in args.maps.split(",") if m]:
            rs = [r for r in rows if r["map"] == name]
            built = [float(r["build_cpu_s"]) for r in rs if "build_cpu_s" in r]
            if rs:
                print(
                    f"| {name} | {len(rs)} | {len(built)} | {len(rs) - len(built)} | "
                    + (f"{np.median(built):.2f} / {max(built):.2f} |" if built else "– |")
                )
        return
    print(
        "\n| map | problems | reached | build CPU s, max | path / reference: median (max) "
        "| reference | J: median (max) | plan CPU ms median / p99 (worst episode) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name in [m for m in args.maps.split(",") if m]:
        rs = [r for r in rows if r["map"] == name and "outcome" in r]
        if not rs:
            continue
        ok = [r for r in rs if r["outcome"] == "success"]
        ratios = [float(r["ratio"]) for r in ok if r["ratio"]]
        # (rows written before the cost was recorded have none)
        costs = [float(r["cost_J"]) for r in ok if r.get("cost_J") is not None]
        cost = f"{np.median(costs):.3f} ({max(costs):.3f})" if costs else "–"
        exact = {bool(r["exact"]) for r in rs}
        ref = "exact" if exact == {True} else "grid bound" if exact == {False} else "mixed"
        print(
            f"| {name} | {len(rs)} | {len(ok)} | {max(r['build_cpu_s'] for r in rs):.2f} | "
            f"{np.median(ratios):.3f} ({max(ratios):.3f}) | {ref} | {cost} | "
            f"{np.median([r['plan_cpu_ms_median'] for r in rs]):.1f} / "
            f"{max(r['plan_cpu_ms_p99'] for r in rs):.0f} |"
            if ratios
            else f"| {name} | {len(rs)} | 0 | | | | | |"
        )


if __name__ == "__main__":
    main()
