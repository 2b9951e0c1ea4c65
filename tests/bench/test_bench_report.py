"""Report tables: fault columns, planner labels, declared speeds, per-scene breakdowns."""

from __future__ import annotations

from safezone.bench.report import aggregate, declared_speeds, group_tables, markdown_table


def _row(episode: int, outcome: str, at_fault=None, shield=False, suite="pedestrians"):  # type: ignore[no-untyped-def]
    return {
        "suite": suite,
        "planner": "orca",
        "planner_config": {"shield": True} if shield else {},
        "perception": "perfect",
        "episode": episode,
        "success": outcome == "success",
        "collision": outcome == "collision",
        "timeout": outcome == "timeout",
        "at_fault": at_fault,
        "time_s": 10.0,
        "path_length_m": 10.0,
        "cost_J": 1.0,
        "min_clearance_m": 0.1,
        "discomfort_s": 0.0,
        "plan_ms": [1.0],
        "plan_cpu_ms": [1.0],
        "max_speeds": {"static": 0.0, "nondeterministic": 2.36, "deterministic": None},
    }


def test_collisions_split_at_fault_and_not():
    rows = [
        _row(0, "collision", True),
        _row(1, "collision", True),
        _row(2, "collision", False),
        _row(3, "success"),
        _row(4, "timeout"),
    ]
    (s,) = aggregate(rows)
    assert (s["at_fault"], s["not_at_fault"]) == (2, 1)
    assert s["collision"] == 0.6
    table = markdown_table([s])
    assert "collisions at fault" in table and "| 2 | 1 |" in table


def test_a_collision_without_its_fault_leaves_both_columns_unknown():
    (s,) = aggregate([_row(0, "collision", None), _row(1, "collision", True)])
    assert s["at_fault"] is None and s["not_at_fault"] is None
    assert "| – | – |" in markdown_table([s])


def test_shielded_rows_are_their_own_planner_and_scenes_are_broken_down():
    rows = [_row(i, "collision", True) for i in range(3)] + [
        _row(i, "success", shield=True) for i in range(3)
    ]
    names = sorted(s["planner"] for s in aggregate(rows))
    assert names == ["orca", "orca +shield"]
    lines = group_tables(rows)
    assert [ln for ln in lines if ln.startswith("**")] == ["**eth**", "**hotel**", "**univ**"]
    assert "people 2.36 m/s" in declared_speeds(rows)
    assert group_tables([{**r, "suite": "runaway"} for r in rows]) == []
