"""Writing results to files atomically: JSON, CSV and (with pyarrow) Parquet.

Every writer goes through :func:`atomic_write`: the content is written to a
temporary file in the target's directory, flushed to disk, and renamed over the
target in one step (``os.replace``).  An interrupted run therefore leaves either
the previous file or the complete new one, never a half-written result.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from carving.model.results import RunResult

#: The path that means standard output.
STDOUT = "-"


def file_mode() -> int:
    """Permissions for a new file: what ``open()`` would give under the current umask
    (temporary files are created 0600 and changed to this before the rename)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


class OutputError(ValueError):
    """An output file cannot be written where asked (bad directory or format)."""

    def __init__(self, parameter: str, requirement: str) -> None:
        self.parameter = parameter
        self.requirement = requirement
        super().__init__(f"{parameter} {requirement}")


def check_output_path(name: str, path: str | os.PathLike[str], suffixes: tuple[str, ...]) -> Path:
    """Validate an output path before any work is done: its directory must exist
    and be writable, and its suffix must be one of ``suffixes`` (if given)."""
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        raise OutputError(name, f"must end in {', '.join(suffixes)}, got {str(path)!r}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(name, f"must be in an existing directory, got {str(path)!r}")
    if not os.access(parent, os.W_OK):
        raise OutputError(name, f"must be in a writable directory, got {str(path)!r}")
    if p.is_dir():
        raise OutputError(name, f"must be a file, not a directory, got {str(path)!r}")
    return p


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success rename it to ``path``.

    On any exception (including KeyboardInterrupt) the temporary file is
    removed and ``path`` is left untouched.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        text = "b" not in mode
        encoding = "utf-8" if text else None
        with os.fdopen(fd, mode, encoding=encoding, newline="" if text else None) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, file_mode())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_save(path: str | os.PathLike[str], save: Callable[[str], None]) -> None:
    """Let ``save(tmp_path)`` write a file (e.g. a figure or a Parquet table) at a
    temporary path with the target's suffix, then rename it to ``path``."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        save(tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def finite_or_none(value: Any) -> Any:
    """Recursively replace NaN and ±inf by None and numpy scalars by Python ones,
    so that the JSON written is standard (no NaN tokens)."""
    if isinstance(value, Mapping):
        return {str(k): finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    if isinstance(value, np.ndarray):
        return [finite_or_none(v) for v in value.tolist()]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    return value


def dumps_json(data: Mapping[str, Any]) -> str:
    """JSON text of ``data`` with non-finite numbers as null."""
    return json.dumps(finite_or_none(data), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_json(data: Mapping[str, Any], path: str | os.PathLike[str]) -> None:
    """Write ``data`` as JSON to ``path`` atomically, or to standard output for ``"-"``."""
    text = dumps_json(data)
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_write(path) as f:
        f.write(text)


def _csv_text(columns: Mapping[str, np.ndarray]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = list(columns)
    w.writerow(names)
    cols = [np.asarray(columns[n]) for n in names]
    for row in zip(*cols, strict=True):
        w.writerow([_cell(v) for v in row])
    return buf.getvalue()


def _cell(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        x = float(v)
        return repr(x) if math.isfinite(x) else ""
    return str(v)


def write_csv(columns: Mapping[str, np.ndarray], path: str | os.PathLike[str]) -> None:
    """Write equal-length columns as CSV (header row first) atomically, or to stdout."""
    text = _csv_text(columns)
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_write(path) as f:
        f.write(text)


def parquet_available() -> bool:
    """True when pyarrow is installed."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def write_parquet(columns: Mapping[str, np.ndarray], path: str | os.PathLike[str]) -> None:
    """Write columns as a Parquet table atomically (needs pyarrow)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise OutputError("parquet", "needs pyarrow: pip install 'carving[parquet]'") from None
    table = pa.table({k: np.asarray(v) for k, v in columns.items()})
    atomic_save(path, lambda tmp: pq.write_table(table, tmp))


# --- runs -----------------------------------------------------------------------------------


def write_run_json(
    result: RunResult, path: str | os.PathLike[str], extra: Mapping[str, Any] | None = None
) -> None:
    """The run's status, parameters, scales and turn summaries as JSON, and the
    entries of ``extra`` (e.g. the run's specification under ``"spec"``)."""
    write_json({**result.to_dict(), **(extra or {})}, path)


def write_run_csv(result: RunResult, path: str | os.PathLike[str]) -> None:
    """Every sample of every turn as CSV, one row per sample."""
    write_csv(result.columns(), path)


def write_run_parquet(result: RunResult, path: str | os.PathLike[str]) -> None:
    """Every sample of every turn as a Parquet table."""
    write_parquet(result.columns(), path)
