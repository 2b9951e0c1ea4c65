"""The ``safezone`` command line: ``run``, ``explore``, ``bench``, ``plot``, ``view``,
``scenarios``, ``suites``, ``planners``.

Any error caused by input (a scenario file, a name, a parameter) is printed as one line
naming the field and the value, and the command exits with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from safezone.errors import SafezoneError

EXIT_INPUT = 2


def _parser() -> argparse.ArgumentParser:
    from safezone.missions.explore import DEFAULT_ORDER, ORDERS
    from safezone.sim.simulator import PERCEPTIONS

    p = argparse.ArgumentParser(
        prog="safezone",
        description="Safe-zone robot navigation among static and moving polygons: "
        "simulator, planners and benchmark.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    r = sub.add_parser(
        "run",
        help="run one episode and write summary.json, episode.json, plot.png, animation.gif",
        description="Run one episode of a scenario with a planner.",
    )
    r.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="a YAML file or a built-in name (see 'safezone scenarios'); default: 'default'",
    )
    r.add_argument(
        "--planner",
        default="safezone",
        help="planner name (see 'safezone planners'); default safezone",
    )
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="planner_args",
        help="a planner parameter (repeatable), e.g. --set p=0.99 --set horizon=6",
    )
    _shield_flags(r)
    _robot_flags(r)
    r.add_argument(
        "--max-speed",
        action="append",
        default=[],
        metavar="CLASS=M/S",
        dest="max_speeds",
        help="declared maximum speed of a class of objects (nondeterministic, "
        "deterministic), overriding the scenario's: what the shield assumes, and above "
        "which a contact is not the robot's fault (default: people 1.6 m/s after ISO "
        "13855, deterministic movers their known motion)",
    )
    r.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    r.add_argument("--out", type=Path, default=Path("safezone-out"), help="output folder")
    r.add_argument(
        "--scen-line",
        type=int,
        default=None,
        metavar="N",
        help="the 0-based problem of the map's .scen file (movingai/<map>, a .map file, or "
        "a YAML scenario whose map has a scen)",
    )
    r.add_argument(
        "--scen",
        default=None,
        metavar="FILE",
        help="for a .map file: its problems (default: <map>.scen beside it)",
    )
    r.add_argument(
        "--perception",
        default="lidar",
        choices=list(PERCEPTIONS),
        help="lidar: the robot knows only what its lidar has shown it (map and tracks built "
        "as it goes); perfect: true shapes and states; lidar-map: the lidar's map with the "
        "true objects, an ablation (default lidar)",
    )
    r.add_argument("--no-animation", action="store_true", help="skip animation.gif")
    r.add_argument("--quiet", action="store_true", help="print only the summary line")

    e = sub.add_parser(
        "explore",
        help="explore an unknown place with the lidar, then go to the goal; write "
        "summary.json and map.png",
        description="Frontier-based exploration under lidar perception (by default, "
        "--order sweep, toward the frontier whose unseen area, discounted by its distance, "
        "is largest, taking first the frontiers on the way that a short detour reaches; "
        "with --order gain straight to that one; with --order nearest always to the "
        "reachable frontier with the shortest path; with --order tour to the first stop of "
        "the shortest tour over the frontier regions; until none is left), then the "
        "best route to the goal on the built map. Writes summary.json (coverage, t90_s and "
        "t_full_s, the times to 90 %% and all of the reachable area seen, path_length_m, "
        "time_s, collision, ...) and map.png (the built map next to the true one).",
    )
    e.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="a YAML file or a built-in name; default: 'movingai/arena'",
    )
    e.add_argument("--planner", default="safezone", help="planner that drives (default safezone)")
    e.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    e.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="seconds (default: the scenario's, but at least 1 s per 2 m² of the map)",
    )
    e.add_argument("--scen-line", type=int, default=None, metavar="N", help="movingai problem")
    e.add_argument(
        "--order",
        choices=ORDERS,
        default=DEFAULT_ORDER,
        help=f"how the next frontier is chosen (default {DEFAULT_ORDER})",
    )
    e.add_argument(
        "--reference",
        action="store_true",
        help="also compute the route that sees it all when the map is known "
        "(safezone.missions.known_map_route; lak303d: about 3.5 min of CPU), put the "
        "distance driven until all was seen beside it and draw it on the true map",
    )
    e.add_argument("--out", type=Path, default=Path("safezone-explore"), help="output folder")
    e.add_argument("--quiet", action="store_true", help="print only the summary line")

    b = sub.add_parser(
        "bench",
        help="run a benchmark suite with several planners into a results database",
        description="Run a suite's episodes with each planner (the same episodes for all); "
        "rows go to an SQLite database as they finish, a rerun resumes, and OUT/report.md "
        "holds the table and plots.",
    )
    b.add_argument(
        "suite",
        help="suite name (see 'safezone suites'; also those installed packages add through "
        "the 'safezone.suites' entry points) or a YAML suite file (scenarios: [files])",
    )
    b.add_argument(
        "--planners",
        default="safezone,paper,orca,dwa,social-force,shortest-path",
        help="comma-separated planner names (default: all six)",
    )
    b.add_argument("--episodes", type=int, default=None, help="episodes (default: the suite's)")
    b.add_argument("--seed", type=int, default=0, help="seed of the suite's generator")
    b.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    b.add_argument("--engine", default="local", choices=["local", "dask"], help="where tasks run")
    b.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    b.add_argument(
        "--db", type=Path, default=None, help="results database (default OUT/results.sqlite)"
    )
    b.add_argument("--out", type=Path, default=Path("safezone-bench"), help="report folder")
    b.add_argument(
        "--data",
        nargs="+",
        default=None,
        metavar="FILE",
        help="pedestrians only: your own recordings (ETH/UCY 'frame id x y' text, metres) "
        "instead of the shipped scenes",
    )
    b.add_argument(
        "--frame-period",
        type=float,
        default=None,
        help="with --data: seconds per unit of the frame column (default: the most common "
        "frame step is one 0.4 s sample, as in ETH/UCY)",
    )
    b.add_argument(
        "--perception",
        default="lidar",
        choices=list(PERCEPTIONS),
        help="perception of every episode (default lidar, as for 'safezone run' and the "
        "Python API; perfect: the true scene, planning measured apart from perception; "
        "lidar-map: the lidar's map with the true objects); recorded with each row",
    )
    b.add_argument(
        "--shield",
        default="default",
        choices=["default", "on", "off", "both"],
        help="the passive-safety shield: each planner's default (on for safezone only), on "
        "or off for every planner, or both (each planner with and without it)",
    )
    _robot_flags(b)
    b.add_argument("--quiet", action="store_true", help="no progress bar")

    pl = sub.add_parser(
        "plot",
        help="write report.md and plots from a results database",
        description="Tables and plots (success per planner, time vs success, planning time vs "
        "number of objects) of the rows in a results database.",
    )
    pl.add_argument("db", type=Path, help="results database")
    pl.add_argument("--suite", default=None, help="only this suite")
    pl.add_argument("--out", type=Path, default=None, help="folder (default: beside the db)")

    sub.add_parser(
        "scenarios", help="list the built-in scenarios", description="List built-in scenarios."
    )
    sub.add_parser("suites", help="list the benchmark suites", description="List suites.")
    v = sub.add_parser(
        "view",
        help="open an episode's replay.html in a browser",
        description="Open DIR/replay.html (written by 'safezone run ... --out DIR').",
    )
    v.add_argument("dir", type=Path, nargs="?", default=Path("safezone-out"), help="run folder")
    sub.add_parser("planners", help="list the registered planners", description="List planners.")
    return p


def _shield_flags(parser: argparse.ArgumentParser) -> None:
    g = parser.add_mutually_exclusive_group()
    g.add_argument(
        "--shield",
        dest="shield",
        action="store_const",
        const=True,
        default=None,
        help="put the passive-safety shield over the planner (default: on for safezone)",
    )
    g.add_argument(
        "--no-shield", dest="shield", action="store_const", const=False, help="no shield"
    )


def _robot_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--kinematics",
        default=None,
        metavar="MODEL",
        help="the robot's kinematic model: holonomic, diff-drive or car-like (its limits "
        "with --robot), replacing the scenario's",
    )
    parser.add_argument(
        "--robot",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="robot_fields",
        help="a robot field (repeatable): v_max, a_max (m/s, m/s²), heading (rad), and the "
        "kinematics' v_min, omega_max (rad/s), alpha_max (rad/s²), wheelbase, "
        "min_turning_radius (m), max_steering (rad); e.g. --kinematics diff-drive --robot "
        "omega_max=2 --robot alpha_max=3 --robot a_max=1",
    )


def robot_overrides(args: argparse.Namespace) -> dict[str, object]:
    """The robot fields of ``--kinematics`` and ``--robot`` (see
    :func:`safezone.scenario.scenario.with_robot`)."""
    out = parse_assignments(args.robot_fields, flag="--robot")
    if args.kinematics is not None:
        if "model" in out:
            raise SafezoneError("--robot model=...: give the model with --kinematics only")
        out["model"] = args.kinematics
    return out


def _planner_kwargs(args: argparse.Namespace) -> dict[str, object]:
    kwargs = parse_assignments(args.planner_args)
    if args.shield is not None:
        kwargs["shield"] = args.shield
    return kwargs


def parse_max_speeds(items: Sequence[str]) -> dict[str, float]:
    """``CLASS=M/S`` items → a mapping, with errors that name the item."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in ("nondeterministic", "person", "deterministic"):
            raise SafezoneError(
                f"--max-speed: expected CLASS=M/S with CLASS nondeterministic (or person) "
                f"or deterministic, got {item!r}"
            )
        try:
            v = float(value)
        except ValueError:
            raise SafezoneError(f"--max-speed {key}: not a number: {value!r}") from None
        if not (v >= 0 and v < float("inf")):
            raise SafezoneError(f"--max-speed {key}: must be a finite speed >= 0, got {v}")
        out["nondeterministic" if key == "person" else key] = v
    return out


def parse_assignments(items: Sequence[str], flag: str = "--set") -> dict[str, object]:
    """``["p=0.99", "speeds=[1, 0.5]"]`` → ``{"p": 0.99, "speeds": [1, 0.5]}`` (YAML values,
    read as a scenario's are: ``1e-3`` is a number; errors name ``flag``)."""
    import yaml

    from safezone.scenario.loader import yaml_value

    out: dict[str, object] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise SafezoneError(f"{flag}: expected KEY=VALUE, got {item!r}")
        try:
            out[key.strip()] = yaml_value(value)
        except yaml.YAMLError:
            raise SafezoneError(f"{flag} {key}: cannot read the value {value!r}") from None
    return out


def _progress(console: Console) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )


def _freeze_gc() -> None:
    """Collect once and freeze what exists (the imported modules): no step of the run then
    pays a full garbage collection, which would show in its planning time."""
    import gc

    gc.collect()
    gc.freeze()


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    """``safezone run``."""
    from safezone.control import make_planner
    from safezone.io import write_json_atomic
    from safezone.metrics import summarize
    from safezone.scenario import load_scenario
    from safezone.sim import Simulator

    if args.seed < 0:
        raise SafezoneError(f"--seed: must be >= 0, got {args.seed}")
    scenario = load_scenario(args.scenario, scen_line=args.scen_line, scen=args.scen)
    speeds = parse_max_speeds(args.max_speeds)
    if speeds:
        from safezone.scenario.scenario import with_max_speeds

        scenario = with_max_speeds(scenario, speeds)
    robot = robot_overrides(args)
    if robot:
        from safezone.scenario.scenario import with_robot

        scenario = with_robot(scenario, robot)
    planner = make_planner(args.planner, **_planner_kwargs(args))
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    _freeze_gc()
    t0 = time.perf_counter()
    with _progress(console) as prog:
        task = prog.add_task(f"simulating {escape(scenario.name)}", total=scenario.max_steps)
        sim = Simulator(
            scenario, planner, seed=args.seed, keep_decisions=True, perception=args.perception
        )
        ep = sim.run(progress=lambda k, n: prog.update(task, completed=k))
        summary = summarize(ep)
        write_json_atomic(out / "summary.json", summary)
        write_json_atomic(out / "episode.json", ep.to_dict(), indent=None)
        from safezone.viz import animate_episode, plot_episode

        prog.update(task, description="plotting", completed=scenario.max_steps)
        plot_episode(ep, out / "plot.png")
        from safezone.viz.replay import write_replay

        write_replay(ep, out / "replay.html")
        if not args.no_animation:
            anim = prog.add_task("animation.gif", total=1)
            animate_episode(
                ep,
                out / "animation.gif",
                progress=lambda j, n: prog.update(anim, completed=j, total=n),
            )
    wall = time.perf_counter() - t0
    outcome = (
        "success" if summary["success"] else ("collision" if summary["collision"] else "timeout")
    )
    hit = f" with {summary['collided_with']}" if summary["collided_with"] else ""
    if summary["collision"]:
        fault = "at fault" if summary["at_fault"] else "not at fault"
        hit += f" ({fault}: robot at {summary['robot_speed_at_contact_mps']:.2f} m/s)"
    j = summary["cost_J"]
    line = (
        f"{summary['scenario']} · {summary['planner']} · {summary['perception']} · "
        f"seed {summary['seed']}: {outcome}{hit} "
        f"at {summary['time_s']:.2f} s, path {summary['path_length_m']:.2f} m "
        f"(shortest {summary['shortest_path_m'] or float('nan'):.2f} m), "
        f"J {'n/a' if j is None else f'{j:.3f}'}, clearance {summary['min_clearance_m']:.3f} m, "
        f"plan {summary['plan_ms_median']:.2f} ms median / {summary['plan_ms_p99']:.2f} ms p99"
    )
    console.print(line, highlight=False, markup=False, soft_wrap=True)
    if not args.quiet:
        files = ["summary.json", "episode.json", "plot.png", "replay.html"] + (
            [] if args.no_animation else ["animation.gif"]
        )
        console.print(
            f"wrote {', '.join(str(out / f) for f in files)} in {wall:.1f} s",
            highlight=False,
            markup=False,
        )
    return 0


def cmd_explore(args: argparse.Namespace, console: Console) -> int:
    """``safezone explore``."""
    from safezone.io import write_json_atomic
    from safezone.missions.run import run_explore
    from safezone.scenario import load_scenario
    from safezone.viz.maps import plot_built_map

    if args.seed < 0:
        raise SafezoneError(f"--seed: must be >= 0, got {args.seed}")
    if args.time_limit is not None and not args.time_limit > 0:
        raise SafezoneError(f"--time-limit: must be > 0 s, got {args.time_limit}")
    scenario = load_scenario(args.scenario or "movingai/arena", scen_line=args.scen_line)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    _freeze_gc()
    t0 = time.perf_counter()
    with _progress(console) as prog:
        task = prog.add_task(f"exploring {escape(scenario.name)}", total=None)
        result = run_explore(
            scenario,
            args.planner,
            seed=args.seed,
            time_limit=args.time_limit,
            progress=lambda k, n: prog.update(task, completed=k, total=n),
            order=args.order,
        )
        route = None
        if args.reference:
            from safezone.missions.known_map_route import known_map_route

            prog.update(task, description="the known-map route", completed=0, total=None)
            route = known_map_route(scenario)
            result.summary["known_map_route"] = route.summary(result.summary["path_at_full_m"])
        write_json_atomic(out / "summary.json", result.summary)
        plot_built_map(result, out / "map.png", route)
    s = result.summary
    outcome = "collision" if s["collision"] else ("reached the goal" if s["success"] else "timeout")

    def secs(v: float | None) -> str:
        return "never" if v is None else f"{v:.1f} s"

    console.print(
        f"{s['scenario']} · explore+{s['planner']} · seed {s['seed']}: coverage "
        f"{s['coverage']:.3f}, {outcome}, path {s['path_length_m']:.1f} m in {s['time_s']:.1f} s "
        f"(90 % seen at {secs(s['t90_s'])}, all at {secs(s['t_full_s'])}, explored in "
        f"{secs(s['explore_time_s'])})",
        highlight=False,
        markup=False,
        soft_wrap=True,
    )
    ref = s.get("known_map_route")
    if ref is not None:
        ratio = ref["path_at_full_over_route"]
        console.print(
            f"known-map route: {ref['length_m']:.1f} m over {ref['viewpoints']} viewpoints"
            + (
                ""
                if ratio is None
                else f"; driven until all was seen {s['path_at_full_m']:.1f} m = "
                f"{ratio:.2f}× the route"
            ),
            highlight=False,
            markup=False,
            soft_wrap=True,
        )
    if not args.quiet:
        console.print(
            f"wrote {out / 'summary.json'}, {out / 'map.png'} in {time.perf_counter() - t0:.1f} s",
            highlight=False,
            markup=False,
        )
    return 0


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """``safezone bench``."""
    from safezone.bench.report import aggregate, markdown_table, write_report
    from safezone.bench.runner import make_tasks, run_with_progress
    from safezone.bench.store import ResultStore
    from safezone.bench.suites import get_suite

    own = Path(args.suite).suffix.lower() in (".yaml", ".yml")
    if own:
        from safezone.bench.suites import load_suite_file

        suite = load_suite_file(args.suite)
    else:
        suite = get_suite(args.suite)
    if args.data:
        if suite.name != "pedestrians":
            raise SafezoneError(f"--data applies to the pedestrians suite, not {suite.name!r}")
        from safezone.bench.suites import pedestrian_suite

        suite = pedestrian_suite(args.data, args.frame_period)
    elif args.frame_period is not None:
        raise SafezoneError("--frame-period applies only with --data")
    episodes = suite.default_episodes if args.episodes is None else args.episodes
    if episodes < 1:
        raise SafezoneError(f"--episodes: must be >= 1, got {episodes}")
    if args.seed < 0:
        raise SafezoneError(f"--seed: must be >= 0, got {args.seed}")
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    if not planners:
        raise SafezoneError("--planners: give at least one planner name")
    tasks = make_tasks(
        suite if (args.data or own) else suite.name,
        planners,
        episodes,
        seed=args.seed,
        perception=args.perception,
        shield=args.shield,
        robot=robot_overrides(args),
    )
    out: Path = args.out
    db = args.db or out / "results.sqlite"
    _freeze_gc()
    t0 = time.perf_counter()
    with ResultStore(db) as store:
        ran, skipped, rows = run_with_progress(
            tasks,
            store,
            workers=args.workers,
            engine=args.engine,
            scheduler=args.scheduler,
            label=escape(suite.name),
            show=not args.quiet,
        )
    report = write_report(rows, out, title=f"safezone bench {suite.name}")
    console.print(markdown_table(aggregate(rows)), highlight=False, markup=False, soft_wrap=True)
    console.print(
        f"{ran} run, {skipped} already in {db}; wrote {report} in {time.perf_counter() - t0:.1f} s",
        highlight=False,
        markup=False,
    )
    return 0


def cmd_plot(args: argparse.Namespace, console: Console) -> int:
    """``safezone plot``."""
    from safezone.bench.report import write_report
    from safezone.bench.store import ResultStore

    if not args.db.is_file():
        raise SafezoneError(f"db: no such results database {str(args.db)!r}")
    with ResultStore(args.db) as store:
        rows = store.rows(suite=args.suite)
    if not rows:
        raise SafezoneError(f"db: no rows{' of suite ' + args.suite if args.suite else ''}")
    report = write_report(rows, args.out or args.db.parent, title="safezone benchmark")
    console.print(f"wrote {report} and its plots", highlight=False, markup=False)
    return 0


def cmd_view(args: argparse.Namespace, console: Console) -> int:
    """``safezone view``."""
    import webbrowser

    page = args.dir / "replay.html" if args.dir.is_dir() else args.dir
    if not page.is_file():
        raise SafezoneError(
            f"dir: no replay.html in {str(args.dir)!r} (write one with 'safezone run --out DIR')"
        )
    url = page.resolve().as_uri()
    opened = webbrowser.open(url)
    console.print(
        f"{'opened' if opened else 'open this in a browser:'} {url}", highlight=False, markup=False
    )
    return 0


def _print_names(console: Console, rows: dict[str, str]) -> int:
    """Print a name → description table (``safezone scenarios`` and ``safezone planners``)."""
    table = Table("name", "description", box=None)
    for name, desc in rows.items():
        table.add_row(name, desc)
    console.print(table)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``safezone`` console script."""
    args = _parser().parse_args(argv)
    console = Console(stderr=False)
    err = Console(stderr=True)
    try:
        if args.command == "run":
            return cmd_run(args, console)
        if args.command == "explore":
            return cmd_explore(args, console)
        if args.command == "bench":
            return cmd_bench(args, console)
        if args.command == "plot":
            return cmd_plot(args, console)
        if args.command == "view":
            return cmd_view(args, console)
        if args.command == "suites":
            from safezone.bench.suites import get_suite, suite_names

            return _print_names(console, {n: get_suite(n).description for n in suite_names()})
        if args.command == "scenarios":
            from safezone.scenario import builtin_descriptions

            return _print_names(console, builtin_descriptions())
        if args.command == "planners":
            from safezone.control import planner_descriptions

            return _print_names(console, planner_descriptions())
    except SafezoneError as exc:
        err.print(f"safezone: error: {exc}", highlight=False, markup=False, soft_wrap=True)
        return EXIT_INPUT
    except KeyboardInterrupt:
        err.print("safezone: interrupted")
        return 130
    return 0  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
