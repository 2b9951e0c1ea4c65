"""Hostile scenario and map files (each made here by the test): one line, exit 2, fast,
bounded memory; never a traceback, never a hang."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from safezone.cli import main

ROBOT = "robot: {start: [0, 0], goal: [3, 0]}\nbounds: [-5, -5, 5, 5]\n"


def _bomb() -> str:
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i, name in enumerate("bcdefghi"):
        prev = "abcdefghi"[i]
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    # the bomb under an unknown field and under a wrongly typed one
    return "\n".join(lines) + "\n" + ROBOT + "name: *i\n"


def _objects(n: int, shape: str) -> str:
    obj = f"  - {{shape: {shape}, position: [1, 1]}}\n"
    return ROBOT + "objects:\n" + obj * n


def _cases(tmp_path):  # type: ignore[no-untyped-def]
    big_poly = ", ".join(f"[{i}, {i % 7}]" for i in range(200_000))
    waypoints = ", ".join(f"[{i * 1e-3}, 0]" for i in range(1_000_000 // 10)) * 10
    ring = "{type: disc, radius: 0.2, resolution: 1024}"
    return {
        "anchor bomb": (_bomb(), "values"),
        "deep nesting": (ROBOT + "objects: " + "[" * 50_000 + "]" * 50_000 + "\n", "nest"),
        # (deep, but within what the YAML parser takes: our own limit, naming the field)
        "70 levels": (ROBOT + "objects: " + "[" * 70 + "]" * 70 + "\n", "'objects': the document"),
        "5000-digit number": (ROBOT + "dt: " + "9" * 5000 + "\n", "dt"),
        "200k vertices": (
            ROBOT + "objects:\n  - shape: {type: polygon, vertices: [" + big_poly + "]}\n",
            "limit",
        ),
        "1e6 objects": (_objects(1_000_000, "{type: disc, radius: 0.1}"), "limit"),
        "1M waypoints": (
            ROBOT
            + "objects:\n  - shape: {type: disc, radius: 0.1}\n"
            + "    motion: {type: waypoints, speed: 1, points: ["
            + waypoints
            + "]}\n",
            "limit",
        ),
        "5000 movers as 1024-gons": (_objects(5_000, ring), "vertices together"),
        "binary map": (ROBOT.replace("bounds: [-5, -5, 5, 5]\n", "map: {file: ls.bin}\n"), "UTF-8"),
        "huge map": (ROBOT.replace("bounds: [-5, -5, 5, 5]\n", "map: {file: big.map}\n"), "limit"),
        "device map": (
            ROBOT.replace("bounds: [-5, -5, 5, 5]\n", "map: {file: /dev/zero}\n"),
            "not a regular file",
        ),
    }


@pytest.fixture()
def hostile(tmp_path):  # type: ignore[no-untyped-def]
    (tmp_path / "ls.bin").write_bytes(bytes(range(256)) * 64)
    (tmp_path / "big.map").write_text(
        "type octile\nheight 3000\nwidth 3000\nmap\n" + "." * 3000 + "\n"
    )
    return tmp_path


@pytest.mark.parametrize(
    "case",
    [
        "anchor bomb",
        "deep nesting",
        "70 levels",
        "5000-digit number",
        "200k vertices",
        "1e6 objects",
        "1M waypoints",
        "5000 movers as 1024-gons",
        "binary map",
        "huge map",
        "device map",
    ],
)
def test_a_hostile_file_is_one_line_exit_2_within_2_s(hostile, case, capsys):
    text, match = _cases(hostile)[case]
    f = hostile / "s.yaml"
    f.write_text(text)
    t0 = time.process_time()
    assert main(["run", str(f), "--out", str(hostile / "out"), "--quiet"]) == 2
    assert time.process_time() - t0 < 2.0
    err = capsys.readouterr().err.strip()
    assert err.startswith("safezone: error:") and len(err.splitlines()) == 1, err
    assert "Traceback" not in err and match in err, err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
@pytest.mark.parametrize("where", ["scenario", "map"])
def test_a_fifo_is_refused_not_waited_on(tmp_path, where, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    if where == "scenario":
        path = fifo
    else:
        path = tmp_path / "s.yaml"
        path.write_text(ROBOT.replace("bounds: [-5, -5, 5, 5]\n", f"map: {{file: {fifo}}}\n"))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "not a regular file" in capsys.readouterr().err


def test_markup_in_a_name_is_printed_as_it_is(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("name: '[/bold]'\ntime_limit: 1\n" + ROBOT)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--no-animation"]) == 0
    assert "[/bold]" in capsys.readouterr().out


# The child's own peak resident memory (VmHWM starts afresh at exec, unlike ru_maxrss,
# which keeps the forking test process's).
_MEASURED = (
    "import sys\n"
    "from safezone.cli import main\n"
    "rc = main(sys.argv[1:])\n"
    "hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')][0]\n"
    "print('MAXRSS', hwm.split()[1], file=sys.stderr)\n"
    "sys.exit(rc)\n"
)


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="Linux /proc needed")
def test_the_bomb_and_dev_zero_stay_small_in_memory(tmp_path):
    cases = _cases(tmp_path)
    for name in ("anchor bomb", "device map"):
        f = tmp_path / f"{name.replace(' ', '_')}.yaml"
        f.write_text(cases[name][0])
        proc = subprocess.run(
            [sys.executable, "-c", _MEASURED, "run", str(f), "--quiet"],
            capture_output=True,
            text=True,
            timeout=60,
            cwd=tmp_path,
        )
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        peak_kb = int(proc.stderr.split("MAXRSS")[1].split()[0])
        assert peak_kb < 200_000, (name, peak_kb)  # kB: the interpreter and its libraries
