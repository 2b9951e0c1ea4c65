"""The runner and the results store: every planner on the same episodes, resume after a
kill (each episode exactly once, no half-written rows), the report."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from safezone.bench.report import aggregate, write_report
from safezone.bench.runner import make_tasks, run_benchmark, run_task, success_interval
from safezone.bench.store import ResultStore
from safezone.errors import SafezoneError
from safezone.metrics.summary import FAULT_FIELDS


def test_tasks_share_episodes_across_planners_and_rows_are_complete(tmp_path):
    tasks = make_tasks("runaway", ["shortest-path", "orca"], 2, seed=5, perception="perfect")
    assert len(tasks) == 4
    with ResultStore(tmp_path / "r.sqlite") as store:
        ran, skipped = run_benchmark(tasks, store)
        assert (ran, skipped) == (4, 0)
        rows = store.rows()
        assert len(rows) == 4
        for r in rows:
            assert r["suite"] == "runaway" and r["seed"] == 5 and r["perception"] == "perfect"
            assert r["steps"] == len(r["plan_ms"]) == len(r["plan_cpu_ms"])
            assert r["n_objects"] >= 2
        by_ep = {}
        for r in rows:
            by_ep.setdefault(r["episode"], set()).add(r["scenario"])
        assert all(len(s) == 1 for s in by_ep.values())  # same scenario for both planners
        again = run_benchmark(tasks, store)
        assert again == (0, 4)


def _older_store(db, row, dropped):  # type: ignore[no-untyped-def]
    """A store holding ``row``, as an earlier version without the ``dropped`` columns
    wrote it."""
    with ResultStore(db) as store:
        store.add(row)
    conn = sqlite3.connect(db)
    for c in dropped:
        conn.execute(f"ALTER TABLE episodes DROP COLUMN {c}")
    conn.commit()
    conn.close()


def test_a_store_from_before_the_cpu_times_is_resumed_not_refused(tmp_path):
    db = tmp_path / "old.sqlite"
    tasks = make_tasks("runaway", ["shortest-path"], 2, seed=5, perception="perfect")
    old = run_task(tasks[0])
    new_cols = ("plan_cpu_ms_median", "plan_cpu_ms_p99", "plan_cpu_ms")
    # Make it the earlier version's file: the same table without the CPU-time columns.
    _older_store(db, old, new_cols)
    with ResultStore(db) as store:
        ran, skipped = run_benchmark(tasks, store)
        assert (ran, skipped) == (1, 1)
        rows = {r["episode"]: r for r in store.rows()}
    assert rows[0]["plan_cpu_ms"] == [] and rows[0]["plan_cpu_ms_p99"] is None
    assert len(rows[1]["plan_cpu_ms"]) == rows[1]["steps"]
    stats = aggregate(list(rows.values()))
    assert stats[0]["plan_cpu_ms_p99"] is not None and stats[0]["plan_ms_p99"] is not None


def test_a_task_is_reproducible():
    t = make_tasks("runaway", ["shortest-path"], 1, seed=1, perception="perfect")[0]
    a, b = run_task(t), run_task(t)
    for k in ("success", "collision", "time_s", "path_length_m", "key"):
        assert a[k] == b[k]


def test_bad_names_and_counts_are_refused():
    with pytest.raises(SafezoneError, match="planner"):
        make_tasks("runaway", ["nope"], 1, perception="perfect")
    with pytest.raises(SafezoneError, match="workers"):
        run_benchmark([], None, workers=0)  # type: ignore[arg-type]
    with pytest.raises(SafezoneError, match="engine"):
        run_benchmark([], None, engine="ray")  # type: ignore[arg-type]


def test_wilson_interval():
    lo, hi = success_interval(43, 100)
    assert lo < 0.43 < hi and hi - lo == pytest.approx(0.19, abs=0.01)
    assert success_interval(10, 10)[1] == 1.0


def test_killed_benchmark_resumes_with_every_episode_exactly_once(tmp_path):
    db = tmp_path / "r.sqlite"
    cmd = _bench_cmd(db, tmp_path, episodes=12, planner="shortest-path")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for_rows(db, 2, proc)
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with ResultStore(db) as store:
        first = store.rows()
    assert 1 <= len(first) <= 12
    assert all(r["steps"] == len(r["plan_ms"]) for r in first)  # whole rows only
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    with ResultStore(db) as store:
        rows = store.rows()
    assert sorted(r["episode"] for r in rows) == list(range(12))
    assert f"{12 - len(first)} run, {len(first)} already" in out.stdout


def test_dask_engine_on_a_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    tasks = make_tasks("runaway", ["shortest-path"], 2, seed=0, perception="perfect")
    with ResultStore(tmp_path / "d.sqlite") as store:
        assert run_benchmark(tasks, store, workers=1, engine="dask") == (2, 0)
        assert len(store.rows()) == 2


def test_report_has_a_table_per_suite_and_plots(tmp_path):
    tasks = make_tasks("runaway", ["shortest-path", "orca"], 2, seed=0, perception="perfect")
    rows = [run_task(t) for t in tasks]
    for r in rows:
        r["perception"] = "perfect"
    stats = aggregate(rows)
    assert {s["planner"] for s in stats} == {"shortest-path", "orca"}
    path = write_report(rows, tmp_path)
    text = path.read_text()
    assert "## runaway" in text and "| orca |" in text
    for name in ("success", "time-vs-success", "latency"):
        png = tmp_path / f"runaway-{name}.png"
        assert png.stat().st_size > 1000


def test_a_store_from_before_fault_accounting_is_migrated(tmp_path):
    db = tmp_path / "old.sqlite"
    # shortest-path on runaway: movers aimed at the robot, which it drives into.
    tasks = make_tasks("runaway", ["shortest-path"], 3, seed=0, perception="perfect")
    rows_run = [run_task(t) for t in tasks]
    hit = [r for r in rows_run if r["collision"]]
    assert hit and all(r["at_fault"] is not None for r in hit)
    _older_store(db, rows_run[0], (*FAULT_FIELDS, "shielded_steps", "max_speeds"))
    with ResultStore(db) as store:
        ran, skipped = run_benchmark(tasks, store)
        assert (ran, skipped) == (2, 1)
        rows = {r["episode"]: r for r in store.rows()}
    assert rows[0]["at_fault"] is None and rows[0]["max_speeds"] is None
    new = [rows[i] for i in (1, 2) if rows[i]["collision"]]
    assert all(r["at_fault"] is not None for r in new)
    stats = aggregate([rows[i] for i in (1, 2)])[0]
    assert stats["at_fault"] + stats["not_at_fault"] == len(new)
    # An old collision row without its fault leaves the two columns unknown ("–").
    if rows[0]["collision"]:
        assert aggregate(list(rows.values()))[0]["at_fault"] is None


def test_tasks_with_and_without_the_shield():
    both = make_tasks("runaway", ["orca", "safezone"], 2, shield="both", perception="perfect")
    assert len(both) == 8 and len({t.key for t in both}) == 8
    cfgs = {(t.planner, t.config_json) for t in both}
    assert ("orca", '{"shield": true}') in cfgs and ("safezone", '{"shield": false}') in cfgs
    default = make_tasks("runaway", ["orca", "safezone"], 1, perception="perfect")
    keys = {t.key for t in both}
    assert all(t.key in keys for t in default)  # the defaults are one of the two
    with pytest.raises(SafezoneError, match="shield"):
        make_tasks("runaway", ["orca"], 1, shield="sometimes", perception="perfect")


def _bench_cmd(db, out, workers=1, episodes=40, planner="safezone"):  # type: ignore[no-untyped-def]
    return [
        sys.executable,
        "-m",
        "safezone.cli",
        "bench",
        "runaway",
        "--planners",
        planner,
        "--episodes",
        str(episodes),
        "--workers",
        str(workers),
        "--db",
        str(db),
        "--out",
        str(out),
        "--quiet",
    ]


def _wait_for_rows(db, n, proc, timeout=120.0):  # type: ignore[no-untyped-def]
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
        if db.exists():
            try:
                with sqlite3.connect(db, timeout=5) as c:
                    if c.execute("SELECT COUNT(*) FROM episodes").fetchone()[0] >= n:
                        return
            except sqlite3.OperationalError:
                pass


def test_a_second_benchmark_on_the_same_database_refuses_while_the_first_runs(tmp_path):
    db = tmp_path / "r.sqlite"
    first = subprocess.Popen(
        _bench_cmd(db, tmp_path), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        _wait_for_rows(db, 1, first)
        assert first.poll() is None, "the first run ended too soon to test"
        second = subprocess.run(
            _bench_cmd(db, tmp_path), capture_output=True, text=True, timeout=120
        )
        assert second.returncode == 2
        assert "being written by another benchmark" in second.stderr
        assert f"pid {first.pid}" in second.stderr and "Traceback" not in second.stderr
    finally:
        first.kill()
        first.wait()
    # The lock died with its process: a rerun resumes.
    again = subprocess.run(
        _bench_cmd(db, tmp_path, episodes=2, planner="shortest-path"),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert again.returncode == 0, again.stderr


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="Linux /proc needed")
def test_killing_the_benchmark_ends_its_workers(tmp_path):
    db = tmp_path / "r.sqlite"
    proc = subprocess.Popen(
        _bench_cmd(db, tmp_path, workers=2, episodes=60),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _wait_for_rows(db, 1, proc)
    workers = _children(proc.pid)
    assert len(workers) >= 2, workers  # the two workers (and the resource tracker)
    proc.kill()
    proc.wait()
    deadline = time.time() + 15
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    assert not any(_alive(w) for w in workers), [w for w in workers if _alive(w)]
