"""File input and output: atomic writes (a temporary file beside the target, then a
rename) and bounded reads of user files."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a reader never sees a half-written file)."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: a temporary file beside it, then a rename."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | Path, data: Any, indent: int | None = 2) -> None:
    """Write ``data`` as JSON to ``path`` atomically (NaN/inf are written as null)."""
    write_text_atomic(path, json.dumps(_clean(data), indent=indent, allow_nan=False) + "\n")


def _clean(x: Any) -> Any:
    if isinstance(x, float):
        return x if x == x and x not in (float("inf"), float("-inf")) else None
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


#: Largest scenario (YAML) file read, bytes.
MAX_SCENARIO_BYTES = 16 * 2**20
#: Largest map (Moving AI ``.map``, ``.scen``) file read, bytes.
MAX_MAP_BYTES = 64 * 2**20


def read_text_limited(path: str | Path, limit: int, what: str = "file") -> str:
    """The UTF-8 text of a *regular* file of at most ``limit`` bytes.

    A FIFO, a device (``/dev/zero``), a directory, a file larger than ``limit`` (also one
    that grows while it is read) or one that is not UTF-8 text (a binary) is refused with
    a :class:`~safezone.errors.ScenarioError` naming the path: it is never read into
    memory, and reading never blocks.
    """
    import stat

    from safezone.errors import ScenarioError

    src = str(path)
    try:
        st = os.stat(src)
    except FileNotFoundError:
        raise ScenarioError("no such file", source=src) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read the {what} ({exc.strerror})", source=src) from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise ScenarioError(f"cannot read the {what}: {kind}", source=src)
    if st.st_size > limit:
        raise ScenarioError(
            f"the {what} is {st.st_size / 2**20:.1f} MB; the limit is {limit / 2**20:.0f} MB",
            source=src,
        )
    try:
        fd = os.open(src, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise ScenarioError(f"cannot read the {what} ({exc.strerror})", source=src) from None
    if len(data) > limit:
        raise ScenarioError(f"the {what} is over the limit of {limit / 2**20:.0f} MB", source=src)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"the {what} is not UTF-8 text (byte {exc.start}: a binary file?)", source=src
        ) from None
