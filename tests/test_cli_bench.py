"""The benchmark commands of the CLI: bench, plot, suites, view."""

from __future__ import annotations

from safezone.bench.suites import suite_names
from safezone.cli import EXIT_INPUT, main


def test_suites_lists_every_suite(capsys):
    assert main(["suites"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in suite_names())


def test_bench_then_plot_from_the_database(tmp_path, capsys):
    db = tmp_path / "r.sqlite"
    code = main(
        [
            "bench",
            "runaway",
            "--planners",
            "shortest-path",
            "--episodes",
            "2",
            "--db",
            str(db),
            "--out",
            str(tmp_path / "a"),
            "--quiet",
        ]
    )
    assert code == 0 and db.is_file()
    assert "| shortest-path |" in capsys.readouterr().out
    assert main(["plot", str(db), "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "b" / "report.md").is_file()
    assert (tmp_path / "b" / "runaway-success.png").stat().st_size > 1000


def test_bad_bench_and_view_arguments_exit_2(tmp_path, capsys):
    assert main(["bench", "nope", "--out", str(tmp_path)]) == EXIT_INPUT
    assert "crowdnav-circle" in capsys.readouterr().err  # the valid names are listed
    assert main(["bench", "runaway", "--planners", "nope", "--out", str(tmp_path)]) == EXIT_INPUT
    assert main(["bench", "runaway", "--episodes", "0", "--out", str(tmp_path)]) == EXIT_INPUT
    assert main(["plot", str(tmp_path / "missing.sqlite")]) == EXIT_INPUT
    assert main(["view", str(tmp_path)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert "Traceback" not in err and "replay.html" in err


def test_bench_records_the_perception(tmp_path):
    from safezone.bench.store import ResultStore

    db = tmp_path / "r.sqlite"
    args = ["bench", "runaway", "--planners", "shortest-path", "--episodes", "1"]
    args += ["--db", str(db), "--out", str(tmp_path / "a"), "--quiet"]
    assert main([*args, "--perception", "perfect"]) == 0
    assert main(args) == 0  # lidar, the default: another row, not a resumed one
    with ResultStore(db) as store:
        assert sorted(r["perception"] for r in store.rows()) == ["lidar", "perfect"]
