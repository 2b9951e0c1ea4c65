"""Run a suite with several planners, locally or on a Dask cluster, into a results store.

Work is split into tasks of one (episode, planner). A task carries only the episode's
identity; the worker regenerates the episode from it (suites are seeded generators), so
every planner sees the same episode wherever it runs. Results come back to the driving
process, which writes each row to the store as it arrives: an interrupted run loses at
most the tasks in flight, and a rerun skips every row already stored.

Engines: ``local`` (worker processes of this machine; one worker runs in-process) and
``dask`` (Dask distributed: a scheduler address, or a local cluster when none is given).
Dask was chosen over Ray because it installs in about 35 MB against Ray's 260 MB, needs no
daemon of its own, and its ``Client.submit``/``as_completed`` map one to one onto tasks.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from safezone.bench.store import ResultStore, row_key
from safezone.bench.suites import EpisodeSpec, get_suite
from safezone.control.base import make_planner
from safezone.errors import SafezoneError

ENGINES = ("local", "dask")
#: Values of ``make_tasks(shield=...)``.
SHIELD_CHOICES = ("default", "on", "off", "both")


@dataclass(frozen=True)
class Task:
    """One episode of a suite with one planner."""

    suite: str
    seed: int
    index: int
    planner: str
    config_json: str
    perception: str = "perfect"

    @property
    def config(self) -> dict[str, Any]:
        """The planner's keyword arguments."""
        return json.loads(self.config_json)  # type: ignore[no-any-return]

    @property
    def key(self) -> str:
        """Row key in the store."""
        return row_key(
            self.suite,
            self.seed,
            self.index,
            self.planner,
            _full_config(self.planner, self.config_json),
            self.perception,
            get_suite(self.suite).version,
        )


@lru_cache(maxsize=64)
def _full_config(planner: str, config_json: str) -> dict[str, Any]:
    """A planner's whole configuration (defaults filled in), as it is stored."""
    return make_planner(planner, **json.loads(config_json)).config()


@lru_cache(maxsize=4)
def _episode(suite: str, seed: int, index: int) -> EpisodeSpec:
    return get_suite(suite).episode(index, seed)


def run_task(task: Task) -> dict[str, Any]:
    """Run one task; returns the row to store (summary metrics and identity)."""
    from safezone.metrics.summary import summarize
    from safezone.sim.simulator import Simulator

    t0 = time.perf_counter()
    ep = _episode(task.suite, task.seed, task.index)
    scenario = ep.scenario()
    planner = make_planner(task.planner, **task.config)
    episode = Simulator(scenario, planner, seed=ep.sim_seed, perception=task.perception).run()
    summary = summarize(episode)
    config = summary.pop("planner_config")
    row = {
        **summary,
        "suite": task.suite,
        "seed": task.seed,
        "episode": task.index,
        "planner_config": config,
        "n_objects": len(scenario.world.objects),
        "suite_version": get_suite(task.suite).version,
        "plan_ms": [round(float(x), 4) for x in episode.plan_ms],
        "plan_cpu_ms": [round(float(x), 4) for x in episode.plan_cpu_ms],
        "wall_s": time.perf_counter() - t0,
    }
    row["key"] = row_key(
        task.suite,
        task.seed,
        task.index,
        task.planner,
        config,
        task.perception,
        get_suite(task.suite).version,
    )
    return row


def make_tasks(
    suite: str,
    planners: Sequence[str],
    episodes: int,
    seed: int = 0,
    perception: str = "perfect",
    configs: dict[str, dict[str, Any]] | None = None,
    shield: str = "default",
) -> list[Task]:
    """The tasks of a run, episode by episode (so that a worker reuses a generated one).

    ``shield``: ``"default"`` (each planner's own default), ``"on"``, ``"off"``, or
    ``"both"`` (each planner with and without the passive-safety shield).
    """
    get_suite(suite)  # validates the name
    if shield not in SHIELD_CHOICES:
        raise SafezoneError(f"shield: one of {', '.join(SHIELD_CHOICES)}, got {shield!r}")
    configs = configs or {}
    flags = {"default": [None], "on": [True], "off": [False], "both": [False, True]}[shield]
    variants: list[tuple[str, dict[str, Any]]] = []
    for p in planners:
        base = dict(configs.get(p, {}))
        for f in flags:
            cfg = base if f is None else {**base, "shield": f}
            make_planner(p, **cfg)  # validates names and parameters now
            variants.append((p, cfg))
    return [
        Task(suite, int(seed), i, p, json.dumps(cfg, sort_keys=True), perception)
        for i in range(int(episodes))
        for p, cfg in variants
    ]


Progress = Callable[[dict[str, Any]], None]


def run_benchmark(
    tasks: Sequence[Task],
    store: ResultStore,
    workers: int = 1,
    engine: str = "local",
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> tuple[int, int]:
    """Run the tasks not yet in ``store``; returns ``(ran, skipped)``.

    Parameters
    ----------
    tasks
        From :func:`make_tasks`.
    store
        Where rows go (each written as it arrives).
    workers
        Worker processes (``local``), or local-cluster workers (``dask`` with no scheduler).
    engine
        ``"local"`` or ``"dask"``.
    scheduler
        Address of a Dask scheduler (``tcp://host:8786``) for ``engine="dask"``.
    progress
        Called with each new row.
    """
    if engine not in ENGINES:
        raise SafezoneError(f"unknown engine {engine!r}; valid: {', '.join(ENGINES)}")
    if int(workers) < 1:
        raise SafezoneError(f"workers must be >= 1, got {workers}")
    with store.writing():
        done = store.keys()
        todo = [t for t in tasks if t.key not in done]
        skipped = len(tasks) - len(todo)
        for row in _execute(todo, int(workers), engine, scheduler):
            store.add(row)
            if progress is not None:
                progress(row)
    return len(todo), skipped


def _execute(
    tasks: Sequence[Task], workers: int, engine: str, scheduler: str | None
) -> Iterator[dict[str, Any]]:
    if not tasks:
        return
    if engine == "dask":
        yield from _dask(tasks, workers, scheduler)
        return
    if workers == 1:
        for t in tasks:
            yield run_task(t)
        return
    import multiprocessing as mp

    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_worker_start,
        initargs=(os.getpid(),),
    ) as pool:
        futures: list[Future[dict[str, Any]]] = [pool.submit(run_task, t) for t in tasks]
        try:
            for f in as_completed(futures):
                yield f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _worker_start(parent: int) -> None:
    """In each worker process: end when the benchmark's process ends, however it ends (a
    killed parent would otherwise leave its workers running their episodes for nobody),
    and keep the garbage collector's pauses out of the planning times: what is imported
    by now is frozen (never scanned again)."""
    import gc
    import threading

    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    gc.freeze()


def _watch_parent(parent: int, period: float = 0.5) -> None:
    while True:
        time.sleep(period)
        if os.getppid() != parent:
            os._exit(1)


def _dask(tasks: Sequence[Task], workers: int, scheduler: str | None) -> Iterator[dict[str, Any]]:
    from distributed import Client, LocalCluster
    from distributed import as_completed as dask_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = client.map(run_task, list(tasks), pure=False)
        for f in dask_completed(futures):
            yield f.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def success_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a rate ``k/n`` (95 % by default)."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (float(max(0.0, centre - half)), float(min(1.0, centre + half)))


def run_with_progress(
    tasks: Sequence[Task],
    store: ResultStore,
    workers: int = 1,
    engine: str = "local",
    scheduler: str | None = None,
    label: str = "bench",
    show: bool = True,
) -> tuple[int, int, list[dict[str, Any]]]:
    """:func:`run_benchmark` with a progress bar; returns ``(ran, skipped, rows)``, the
    rows being those of ``tasks`` (old and new) as the store holds them."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    keys = {t.key for t in tasks}
    columns = (TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, transient=True, disable=not show) as prog:
        bar = prog.add_task(label, total=len(tasks))
        prog.update(bar, completed=len(store.keys() & keys))
        ran, skipped = run_benchmark(
            tasks,
            store,
            workers=workers,
            engine=engine,
            scheduler=scheduler,
            progress=lambda row: prog.advance(bar),
        )
    rows = [r for r in store.rows() if r["key"] in keys]
    return ran, skipped, rows
