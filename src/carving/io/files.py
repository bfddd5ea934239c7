"""Writing results to files atomically and all-or-nothing: JSON, CSV and Parquet.

Every file goes through a :class:`StagedOutputs`: its content is written to a
temporary file in the target's directory and flushed to disk; only when every
output of the command has been written are they renamed over their targets.
A failure (an exception, a full disk, Ctrl-C, SIGTERM) before that point removes
every temporary file and leaves every target as it was.  The command line runs
each command inside :func:`output_transaction`, so that ``--json a.json --csv
b.csv`` writes both files or neither; outside one, each write is its own stage.

Temporary files are unnamed where the system has them (Linux ``O_TMPFILE``,
linked into place with ``linkat``), so that a ``kill -9`` leaves nothing behind.
Elsewhere, and for savers that need a path (matplotlib, :func:`atomic_save`), they
are named ``.NAME.XXXXXXXX.tmp`` (``.NAME.XXXXXXXX.tmp.png`` for a saver) and are
created with SIGINT/SIGTERM blocked, so that an interrupt never leaves an empty one;
stale ones of that pattern, older than :data:`STALE_AFTER_S`, are removed when the
same target is written again.  A target that is a symbolic link is written through
the link (the link stays, its target is replaced).

Large tables are written in chunks with pyarrow's CSV and Parquet writers, so that
memory does not grow with the size of the file.
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import errno
import json
import math
import os
import re
import secrets
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from carving.model.results import RunResult

#: The path that means standard output.
STDOUT = "-"
#: A named temporary file of this module older than this is stale (its writer died) [s].
STALE_AFTER_S = 3600.0
#: Rows per chunk when a table is streamed to CSV or Parquet.
CHUNK_ROWS = 262_144

_RANDOM = r"[a-z0-9_]{8}"


def file_mode() -> int:
    """Permissions for a new file: what ``open()`` would give under the current umask
    (temporary files are created 0600 and changed to this before the rename)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


class OutputError(ValueError):
    """An output file cannot be written where asked (bad directory, name or format)."""

    def __init__(self, parameter: str, requirement: str) -> None:
        self.parameter = parameter
        self.requirement = requirement
        super().__init__(f"{parameter} {requirement}")


def _name_max(directory: Path) -> int:
    try:
        return int(os.pathconf(directory, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def _path_max(directory: Path) -> int:
    try:
        return int(os.pathconf(directory, "PC_PATH_MAX"))
    except (OSError, ValueError, AttributeError):
        return 4096


def resolve_target(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` replaces: the final target of a symbolic link
    (so that the link is kept), else ``path`` itself."""
    p = Path(path)
    if p.is_symlink():
        return Path(os.path.realpath(p))
    return p


def check_output_path(
    name: str, path: str | os.PathLike[str], suffixes: tuple[str, ...] = ()
) -> Path:
    """Validate an output path before any work is done.

    ``"-"`` (standard output) is refused: options that accept it check for it
    before calling this.  The name must fit the file system (``NAME_MAX`` bytes,
    with room for the temporary name), the suffix must be one of ``suffixes`` (if
    given), the directory must exist and be writable, and the path must not be a
    directory.  A symbolic link is checked at its target.
    """
    text = os.fspath(path)
    if text == STDOUT:
        raise OutputError(name, "cannot write to standard output ('-'); give a file name")
    if not text.strip():
        raise OutputError(name, "must be a file name, got an empty one")
    p = Path(text)
    if suffixes and p.suffix.lower() not in suffixes:
        raise OutputError(name, f"must end in {', '.join(suffixes)}, got {text!r}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(name, f"must be in an existing directory, got {text!r}")
    # The temporary file ".NAME.XXXXXXXX.tmp" must fit too; the name is truncated in it
    # only as far as the file system requires, so the limit is that of NAME itself.
    size = len(os.fsencode(p.name))
    limit = _name_max(parent)
    if size > limit:
        raise OutputError(
            name,
            f"file name is {size} bytes, longer than the {limit} this file system allows, "
            f"got {text[:40]!r}...",
        )
    if len(os.fsencode(os.path.abspath(p))) >= _path_max(parent):
        raise OutputError(name, f"path is longer than the system allows, got {text[:40]!r}...")
    target = resolve_target(p)
    parent = target.parent
    if not os.access(parent, os.W_OK):
        raise OutputError(name, f"must be in a writable directory, got {text!r}")
    if target.is_dir():
        raise OutputError(name, f"must be a file, not a directory, got {text!r}")
    return p


# --- temporary files --------------------------------------------------------------------------

#: Named temporary files that exist right now (removed by :func:`remove_temporaries`).
_NAMED_TEMPS: set[str] = set()
_BLOCKED = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Hold SIGINT/SIGTERM while a named temporary file is created and registered (or
    renamed and unregistered), so that an interrupt cannot fall between the two.

    In the main thread the Python handlers are swapped for ones that only note the
    signal (another thread may receive it at the C level, so a signal mask alone would
    not do); the noted signals are handled, in order, once the block is done.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[signal.Signals] = []
    old = {
        s: signal.signal(s, lambda signum, frame: noted.append(signal.Signals(signum)))
        for s in _BLOCKED
    }
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for signum in noted:
            handler = old[signum]
            if callable(handler):
                handler(signum, None)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), signum)


def remove_temporaries() -> None:
    """Remove every named temporary file of this process that still exists (on exit,
    SIGINT and SIGTERM; the writers remove their own on any exception)."""
    for name in list(_NAMED_TEMPS):
        with contextlib.suppress(OSError):
            os.unlink(name)
        _NAMED_TEMPS.discard(name)


atexit.register(remove_temporaries)


def _temp_prefix(target: Path) -> str:
    """``.NAME.``, with NAME shortened (in bytes) so that the temporary name fits."""
    room = _name_max(target.parent) - len(".") - len(".XXXXXXXX.tmp") - len(target.suffix) - 4
    raw = os.fsencode(target.name)[: max(room, 1)]
    return "." + raw.decode("utf-8", "ignore") + "."


def _stale_pattern(target: Path) -> re.Pattern[str]:
    base = re.escape(_temp_prefix(target)[1:-1])
    suffix = re.escape(target.suffix)
    stem = re.escape(target.stem)
    # ours (.NAME.XXXXXXXX.tmp and .NAME.XXXXXXXX.tmp.SUFFIX), and the .STEM.XXXXXXXX.SUFFIX
    # of the earlier versions of this module
    return re.compile(rf"^\.(?:{base}\.{_RANDOM}\.tmp(?:{suffix})?|{stem}\.{_RANDOM}{suffix})$")


def remove_stale_temporaries(
    target: str | os.PathLike[str], older_than_s: float = STALE_AFTER_S
) -> list[Path]:
    """Remove temporary files of writes to ``target`` whose writer died (older than
    ``older_than_s`` seconds); return what was removed."""
    t = Path(target)
    directory = t.parent if str(t.parent) else Path(".")
    pattern = _stale_pattern(t)
    cutoff = time.time() - older_than_s
    removed: list[Path] = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        if not pattern.match(entry.name) or entry.path in _NAMED_TEMPS:
            continue
        with contextlib.suppress(OSError):
            if entry.is_file(follow_symlinks=False) and entry.stat().st_mtime < cutoff:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def _unnamed_temp(directory: Path) -> int | None:
    """An unnamed file in ``directory`` (``O_TMPFILE``), or None where unsupported."""
    flag = getattr(os, "O_TMPFILE", None)
    if flag is None or not os.path.isdir("/proc/self/fd"):
        return None
    try:
        return os.open(directory, flag | os.O_RDWR, 0o600)
    except OSError as err:
        if err.errno in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOENT):
            return None
        raise


def _named_temp(item: _Staged, suffix: str = "") -> int:
    """Create a named temporary file beside ``item.target`` and record it in ``item``
    (and in the registry) with SIGINT/SIGTERM held, so that a signal arriving
    meanwhile finds it recorded and the caller's cleanup removes it; return its fd."""
    target = item.target
    with _signals_blocked():
        fd, name = tempfile.mkstemp(
            prefix=_temp_prefix(target), suffix=".tmp" + suffix, dir=target.parent
        )
        _NAMED_TEMPS.add(name)
        item.name = name
    return fd


def _discard(name: str | None) -> None:
    if name is None:
        return
    with _signals_blocked():
        with contextlib.suppress(OSError):
            os.unlink(name)
        _NAMED_TEMPS.discard(name)


def _rename(name: str, target: Path) -> None:
    with _signals_blocked():
        os.replace(name, target)
        _NAMED_TEMPS.discard(name)


def _random_name(target: Path) -> str:
    letters = "abcdefghijklmnopqrstuvwxyz0123456789_"
    rand = "".join(secrets.choice(letters) for _ in range(8))
    return os.path.join(target.parent, f"{_temp_prefix(target)}{rand}.tmp")


def _link_unnamed(fd: int, target: Path) -> str:
    """Give the unnamed file ``fd`` a temporary name beside ``target`` (``linkat`` with
    ``AT_SYMLINK_FOLLOW`` on /proc/self/fd/FD, which needs no privilege)."""
    proc = os.open("/proc/self/fd", os.O_RDONLY)
    try:
        for _attempt in range(100):
            name = _random_name(target)
            with _signals_blocked():
                try:
                    os.link(str(fd), name, src_dir_fd=proc, follow_symlinks=True)
                except FileExistsError:
                    continue
                _NAMED_TEMPS.add(name)
            return name
        raise FileExistsError(errno.EEXIST, "no free temporary name", str(target))
    finally:
        os.close(proc)


@dataclass
class _Staged:
    """One output written to a temporary file and waiting for its rename."""

    target: Path
    fd: int | None = None  # an unnamed (O_TMPFILE) file, linked at commit
    name: str | None = None  # a named temporary file, renamed at commit

    def commit(self) -> None:
        if self.fd is not None:
            # linkat cannot replace a file: link under a temporary name, then rename.
            self.name = _link_unnamed(self.fd, self.target)
            self.close()
        assert self.name is not None
        _rename(self.name, self.target)
        self.name = None

    def close(self) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = None

    def discard(self) -> None:
        self.close()
        _discard(self.name)
        self.name = None


@dataclass
class StagedOutputs:
    """A set of output files written all or nothing.

    Use it as a context manager; on a normal exit every staged file is renamed over
    its target, on an exception none is and every temporary file is removed::

        with StagedOutputs() as out:
            with out.open("a.json") as f:
                f.write(text)
            out.save("b.png", lambda tmp: fig.savefig(tmp))

    Writing the same target twice keeps the second.  The renames come after every
    file has been written and flushed, so a full disk or an interrupt while writing
    leaves every target as it was.
    """

    _staged: dict[Path, _Staged] = field(default_factory=dict)

    def __enter__(self) -> StagedOutputs:
        return self

    def __exit__(self, kind: object, value: object, tb: object) -> None:
        if kind is None:
            self.commit()
        else:
            self.abort()

    def _add(self, item: _Staged) -> None:
        old = self._staged.pop(item.target, None)
        if old is not None:
            old.discard()
        self._staged[item.target] = item

    @contextlib.contextmanager
    def open(self, path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
        """A file object writing the content of ``path`` (``"w"`` text in UTF-8, or
        ``"wb"``); it is staged when the ``with`` block ends without an exception."""
        target = resolve_target(path)
        remove_stale_temporaries(target)
        item = _Staged(target)
        try:
            item.fd = _unnamed_temp(target.parent)
            fd = os.dup(item.fd) if item.fd is not None else _named_temp(item)
            text = "b" not in mode
            with os.fdopen(
                fd,
                "w" + ("" if text else "b"),
                encoding="utf-8" if text else None,
                newline="" if text else None,
            ) as f:
                yield f
                f.flush()
                os.fsync(f.fileno())
                os.fchmod(f.fileno(), file_mode())
        except BaseException:
            item.discard()
            raise
        self._add(item)

    def save(self, path: str | os.PathLike[str], save: Callable[[str], None]) -> None:
        """Let ``save(tmp_path)`` write ``path``'s content at a temporary path with the
        target's suffix (for savers that need a path, e.g. matplotlib's)."""
        target = resolve_target(path)
        remove_stale_temporaries(target)
        item = _Staged(target)
        try:
            os.close(_named_temp(item, target.suffix))
            assert item.name is not None
            save(item.name)
            with open(item.name, "rb") as f:
                os.fsync(f.fileno())
            os.chmod(item.name, file_mode())
        except BaseException:
            item.discard()
            raise
        self._add(item)

    @property
    def targets(self) -> list[Path]:
        """The files staged so far."""
        return list(self._staged)

    def commit(self) -> None:
        """Rename every staged file over its target (the temporary files of any not
        renamed when a rename fails are removed)."""
        try:
            for item in list(self._staged.values()):
                item.commit()
                del self._staged[item.target]
        finally:
            self.abort()

    def abort(self) -> None:
        """Remove every staged temporary file; no target changes."""
        for item in self._staged.values():
            item.discard()
        self._staged.clear()


_CURRENT: contextvars.ContextVar[StagedOutputs | None] = contextvars.ContextVar(
    "carving_staged_outputs", default=None
)


@contextlib.contextmanager
def output_transaction() -> Iterator[StagedOutputs]:
    """Make every write inside the block part of one :class:`StagedOutputs`: all files
    appear at the end of the block, or (on an exception) none does.  Nested blocks
    join the outer one."""
    current = _CURRENT.get()
    if current is not None:
        yield current
        return
    stage = StagedOutputs()
    token = _CURRENT.set(stage)
    try:
        with stage:
            yield stage
    finally:
        _CURRENT.reset(token)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open ``path`` for an atomic write: the file appears complete when the block
    ends (or, inside :func:`output_transaction`, when the transaction ends).

    On any exception (including KeyboardInterrupt) ``path`` is left untouched and
    no temporary file stays behind.
    """
    with output_transaction() as stage, stage.open(path, mode) as f:
        yield f


def atomic_save(path: str | os.PathLike[str], save: Callable[[str], None]) -> None:
    """Let ``save(tmp_path)`` write a file (e.g. a figure) at a temporary path with the
    target's suffix, then rename it to ``path`` (see :meth:`StagedOutputs.save`)."""
    with output_transaction() as stage:
        stage.save(path, save)


# --- JSON -------------------------------------------------------------------------------------


def finite_or_none(value: Any) -> Any:
    """Recursively replace NaN and ±inf by None and numpy scalars by Python ones."""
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


def _absent(value: Any) -> str | None:
    """Why ``value`` cannot appear in JSON (None when it can)."""
    if value is None:
        return "does not exist for this input"
    if isinstance(value, (float, np.floating)) and not isinstance(value, bool):
        x = float(value)
        if math.isnan(x):
            return "is not defined for this input"
        if math.isinf(x):
            return "is infinite for this input"
    if isinstance(value, (list, tuple, np.ndarray)):
        for v in value:
            why = _absent(v) if not isinstance(v, (Mapping, list, tuple)) else None
            if why is not None:
                return "has an element that " + why
    return None


def standard_json(value: Any, omitted: dict[str, str] | None = None, path: str = "") -> Any:
    """``value`` as plain JSON data without null, NaN or ±inf.

    A mapping entry whose value is None or not finite is left out, and its path
    and reason go into ``omitted`` (e.g. ``{"turns[2].friction_to_drag": "is
    infinite for this input"}``); numpy scalars and arrays become Python ones.
    """
    omitted = {} if omitted is None else omitted
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            where = f"{path}.{k}" if path else str(k)
            # a limit the run does not have is not missing: it was not asked for
            why = "not set" if v is None and path.endswith("limits") else _absent(v)
            if why is not None:
                omitted[where] = why
                continue
            out[str(k)] = standard_json(v, omitted, where)
        return out
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [standard_json(v, omitted, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def dumps_json(data: Mapping[str, Any]) -> str:
    """JSON text of ``data``: entries that do not exist or are not finite are left out
    and listed with their reason under a top-level ``"omitted"`` key."""
    omitted: dict[str, str] = {}
    clean = standard_json(data, omitted)
    if omitted:
        clean.setdefault("omitted", {}).update(omitted)
    return json.dumps(clean, indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush (an OSError such as a full device
    propagates; the command line turns it into a one-line error)."""
    sys.stdout.write(text)
    sys.stdout.flush()


def write_json(data: Mapping[str, Any], path: str | os.PathLike[str]) -> None:
    """Write ``data`` as JSON to ``path`` atomically, or to standard output for ``"-"``."""
    text = dumps_json(data)
    if os.fspath(path) == STDOUT:
        write_stdout(text)
        return
    with atomic_write(path) as f:
        f.write(text)


# --- tables -----------------------------------------------------------------------------------

Columns = Mapping[str, np.ndarray]


def _batch(columns: Columns, schema: Any = None) -> Any:
    """A pyarrow record batch of equal-length columns; NaN and ±inf become nulls
    (empty CSV cells, Parquet nulls)."""
    import pyarrow as pa

    lengths = {len(np.asarray(v)) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"columns must have equal lengths, got {sorted(lengths)}")
    arrays = {}
    for k, v in columns.items():
        a = np.asarray(v)
        mask = ~np.isfinite(a) if a.dtype.kind == "f" else None
        arrays[k] = pa.array(a, mask=mask if mask is not None and mask.any() else None)
    return pa.RecordBatch.from_pydict(arrays, schema=schema)


def chunks_of(columns: Columns, rows: int = CHUNK_ROWS) -> Iterator[dict[str, np.ndarray]]:
    """Equal-length columns cut into chunks of at most ``rows`` rows."""
    n = max((len(np.asarray(v)) for v in columns.values()), default=0)
    for start in range(0, max(n, 1), rows):
        yield {k: np.asarray(v)[start : start + rows] for k, v in columns.items()}


def _stream(chunks: Iterable[Columns], sink: Any, kind: str) -> None:
    """Write record batches of ``chunks`` to the binary file object ``sink``."""
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    writer: Any = None
    schema: Any = None
    try:
        for chunk in chunks:
            batch = _batch(chunk, schema)
            if writer is None:
                schema = batch.schema
                if kind == "csv":
                    options = pcsv.WriteOptions(quoting_style="needed")
                    writer = pcsv.CSVWriter(sink, batch.schema, write_options=options)
                else:
                    writer = pq.ParquetWriter(sink, batch.schema)
            writer.write_batch(batch)
    finally:
        if writer is not None:
            writer.close()


class _TextSink:
    """A binary sink for a text stream without a buffer (e.g. a captured stdout)."""

    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self.closed = False

    def write(self, data: bytes) -> int:
        self.stream.write(bytes(data).decode("utf-8"))
        return len(data)

    def flush(self) -> None:
        self.stream.flush()


def write_table_chunks(chunks: Iterable[Columns], path: str | os.PathLike[str], kind: str) -> None:
    """Stream a table given as chunks of equal-length columns to ``path`` as ``kind``
    (``"csv"``, header row first, or ``"parquet"``); CSV may go to standard output
    (``"-"``).  Memory stays that of one chunk."""
    if kind not in ("csv", "parquet"):
        raise ValueError(f"kind must be 'csv' or 'parquet', got {kind!r}")
    if os.fspath(path) == STDOUT:
        if kind != "csv":
            raise OutputError(
                "--parquet", "cannot write to standard output ('-'); give a file name"
            )
        sys.stdout.flush()
        sink: Any = getattr(sys.stdout, "buffer", None) or _TextSink(sys.stdout)
        _stream(chunks, sink, kind)
        sink.flush()
        return
    with atomic_write(path, "wb") as f:
        _stream(chunks, f, kind)


def write_csv(columns: Columns, path: str | os.PathLike[str]) -> None:
    """Write equal-length columns as CSV (header row first) atomically, or to stdout."""
    write_table_chunks(chunks_of(columns), path, "csv")


def parquet_available() -> bool:
    """True when pyarrow is installed (it is a dependency of carving)."""
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:  # pragma: no cover - pyarrow is a dependency
        return False
    return True


def write_parquet(columns: Columns, path: str | os.PathLike[str]) -> None:
    """Write columns as a Parquet table atomically."""
    write_table_chunks(chunks_of(columns), path, "parquet")


# --- runs -------------------------------------------------------------------------------------


def write_run_json(
    result: RunResult, path: str | os.PathLike[str], extra: Mapping[str, Any] | None = None
) -> None:
    """The run's status, parameters, scales and turn summaries as JSON, and the
    entries of ``extra`` (e.g. the run's specification under ``"spec"``)."""
    write_json({**result.to_dict(), **(extra or {})}, path)


def write_run_csv(result: RunResult, path: str | os.PathLike[str]) -> None:
    """Every sample of every turn as CSV, one row per sample, streamed turn by turn."""
    write_table_chunks(result.column_chunks(CHUNK_ROWS), path, "csv")


def write_run_parquet(result: RunResult, path: str | os.PathLike[str]) -> None:
    """Every sample of every turn as a Parquet table, streamed turn by turn."""
    write_table_chunks(result.column_chunks(CHUNK_ROWS), path, "parquet")
