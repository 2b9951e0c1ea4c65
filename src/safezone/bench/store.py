"""The results store: an SQLite database, one row per (episode, planner) in ``episodes``.

Each row is written in its own transaction, so a killed benchmark leaves only whole rows
and a rerun skips what is already there (the key is the episode's identity, the planner,
its configuration and the perception used). Only the process that drives a benchmark
writes; workers return rows to it; a second benchmark on the same file refuses while the
first runs (:meth:`ResultStore.writing`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sqlite3
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from safezone.errors import SafezoneError

#: Columns of ``episodes`` besides ``key``, in order, with their SQL types.
COLUMNS: tuple[tuple[str, str], ...] = (
    ("suite", "TEXT NOT NULL"),
    ("seed", "INTEGER NOT NULL"),
    ("episode", "INTEGER NOT NULL"),
    ("planner", "TEXT NOT NULL"),
    ("planner_config", "TEXT NOT NULL"),
    ("perception", "TEXT NOT NULL"),
    ("scenario", "TEXT"),
    ("success", "INTEGER"),
    ("collision", "INTEGER"),
    ("timeout", "INTEGER"),
    ("collided_with", "TEXT"),
    ("steps", "INTEGER"),
    ("time_s", "REAL"),
    ("path_length_m", "REAL"),
    ("shortest_path_m", "REAL"),
    ("cost_J", "REAL"),
    ("min_clearance_m", "REAL"),
    ("discomfort_s", "REAL"),
    ("plan_ms_median", "REAL"),
    ("plan_ms_p99", "REAL"),
    ("n_objects", "INTEGER"),
    ("plan_ms", "TEXT"),
    ("wall_s", "REAL"),
    ("plan_cpu_ms_median", "REAL"),
    ("plan_cpu_ms_p99", "REAL"),
    ("plan_cpu_ms", "TEXT"),
    ("at_fault", "INTEGER"),
    ("robot_speed_at_contact_mps", "REAL"),
    ("object_speed_at_contact_mps", "REAL"),
    ("object_max_speed_mps", "REAL"),
    ("object_over_speed", "INTEGER"),
    ("appeared_in_contact", "INTEGER"),
    ("shielded_steps", "INTEGER"),
    ("max_speeds", "TEXT"),
    ("suite_version", "INTEGER"),
    ("invalid_commands", "INTEGER"),
    ("shortest_path_exact", "INTEGER"),
    ("kinematics", "TEXT"),
    ("robot", "TEXT"),
)


def row_key(
    suite: str,
    seed: int,
    episode: int,
    planner: str,
    config: dict[str, Any],
    perception: str,
    suite_version: int = 1,
    robot: dict[str, Any] | None = None,
) -> str:
    """The identity of one result row (a suite's version enters it from 2 on, and the
    robot fields a run overrides (kinematics) when there are any, so that the keys of rows
    stored before either existed stay valid)."""
    ident: list[Any] = [suite, int(seed), int(episode), planner, config, perception]
    if int(suite_version) != 1:
        ident.append(int(suite_version))
    if robot:
        ident.append({"robot": robot})
    text = json.dumps(ident, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()


class ResultStore:
    """An SQLite file of benchmark results.

    Parameters
    ----------
    path
        The database file (created with its folder if missing).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._conn = sqlite3.connect(self.path, timeout=60.0)
        self._conn.execute("PRAGMA journal_mode=WAL")
        self._conn.execute("PRAGMA synchronous=FULL")
        cols = ", ".join(f"{n} {t}" for n, t in COLUMNS)
        with self._conn:
            self._conn.execute(
                f"CREATE TABLE IF NOT EXISTS episodes (key TEXT PRIMARY KEY, {cols})"
            )
            # A store written by an earlier version lacks the newer columns: add them
            # (empty in its old rows), so that it is resumed rather than refused.
            have = {r[1] for r in self._conn.execute("PRAGMA table_info(episodes)")}
            for n, t in COLUMNS:
                if n not in have:
                    self._conn.execute(f"ALTER TABLE episodes ADD COLUMN {n} {t.split()[0]}")

    def close(self) -> None:
        """Close the database."""
        self._conn.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextlib.contextmanager
    def writing(self) -> Iterator[None]:
        """Hold the database for one benchmark run: a second run on the same file refuses
        at once (rather than both running every episode). The lock is the operating
        system's on ``<db>.lock`` (``fcntl.flock``), so it ends with its process however
        that process ends; where ``fcntl`` is missing (Windows) nothing is locked."""
        try:
            import fcntl
        except ImportError:  # pragma: no cover (Windows)
            yield
            return
        lock_path = self.path.with_name(self.path.name + ".lock")
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                raise SafezoneError(
                    f"db: {str(self.path)!r} is being written by another benchmark (pid "
                    f"{holder}); wait for it to finish, or give another --db"
                ) from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            yield
        finally:
            os.close(fd)  # (releases the lock)

    def keys(self) -> set[str]:
        """Keys of the rows already stored."""
        return {k for (k,) in self._conn.execute("SELECT key FROM episodes")}

    def add(self, row: dict[str, Any]) -> bool:
        """Store one row atomically; False if its key was already there."""
        names = ["key"] + [n for n, _ in COLUMNS]
        values = [_sql(row.get(n)) for n in names]
        with self._conn:
            cur = self._conn.execute(
                f"INSERT OR IGNORE INTO episodes ({', '.join(names)}) "
                f"VALUES ({', '.join('?' * len(names))})",
                values,
            )
        return cur.rowcount == 1

    def rows(
        self,
        suite: str | None = None,
        planners: Iterable[str] | None = None,
        stale: bool = False,
    ) -> list[dict[str, Any]]:
        """Stored rows (optionally of one suite and some planners), as dicts.

        Rows of an earlier version of a registered suite (other episodes than it draws
        now) are left out unless ``stale``.
        """
        sql, args = "SELECT * FROM episodes", []
        where = []
        if suite is not None:
            where.append("suite = ?")
            args.append(suite)
        if planners is not None:
            names = list(planners)
            where.append(f"planner IN ({', '.join('?' * len(names))})")
            args.extend(names)
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY suite, planner, seed, episode"
        cur = self._conn.execute(sql, args)
        cols = [c[0] for c in cur.description]
        out = []
        versions: dict[str, int | None] = {}
        for values in cur:
            r = dict(zip(cols, values, strict=True))
            r["planner_config"] = json.loads(r["planner_config"])
            for series in ("plan_ms", "plan_cpu_ms"):
                r[series] = json.loads(r[series]) if r[series] else []
            r["max_speeds"] = json.loads(r["max_speeds"]) if r["max_speeds"] else None
            for b in ("success", "collision", "timeout"):
                r[b] = bool(r[b])
            for b in (
                "at_fault",
                "object_over_speed",
                "appeared_in_contact",
                "shortest_path_exact",
            ):
                r[b] = None if r[b] is None else bool(r[b])
            r["suite_version"] = r["suite_version"] or 1
            if r["suite"] not in versions:
                versions[r["suite"]] = _current_version(r["suite"])
            now = versions[r["suite"]]
            if not stale and now is not None and r["suite_version"] != now:
                continue
            out.append(r)
        return out


def _current_version(suite: str) -> int | None:
    """The registered suite's version (None for a suite not registered here)."""
    from safezone.bench.suites import get_suite  # (the suites import the scenarios: lazily)
    from safezone.errors import UnknownNameError

    try:
        return get_suite(suite).version
    except UnknownNameError:
        return None


def _sql(v: Any) -> Any:
    if isinstance(v, dict | list):
        return json.dumps(v, sort_keys=True)
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float) and v != v:
        return None
    return v
