"""What a run needs in memory and on disk, estimated before it starts.

A run keeps every sample of every turn (:class:`~carving.model.results.TurnSamples`,
nine float64 arrays), so its memory grows as turns × samples per turn; its CSV and
Parquet files grow the same way.  :func:`check_run_resources` compares the estimates
with the memory available and the free space where each file goes, and refuses a
request that cannot fit with a :class:`~carving.model.errors.ResourceError` that
says how much it needs and what to lower.  The per-sample sizes below were measured
on this package's own output (see ``tests/test_io.py``) and are rounded up.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from carving.model.errors import ResourceError
from carving.model.results import SAMPLE_COLUMNS

#: Bytes of memory per sample held by a run: its nine float64 arrays, with room for
#: the copies made while a turn is sampled and summarised.
MEMORY_PER_SAMPLE = 8 * len(SAMPLE_COLUMNS) * 2
#: Bytes of memory per sample drawn in a figure (matplotlib's paths and transforms).
PLOT_MEMORY_PER_SAMPLE = 400
#: Fixed memory of the interpreter, numpy, numba and a chunk of a streamed table [bytes].
BASE_MEMORY = 400 * 2**20
#: Bytes per CSV row: 17 numbers in shortest round-trip form and the separators (with
#: the dimensional columns; 11 numbers without).
CSV_ROW = {True: 330, False: 220}
#: Bytes per Parquet row, uncompressed (float64 columns; compression only helps).
PARQUET_ROW = {True: 8 * 17, False: 8 * 11}
#: Bytes of JSON per turn (its summary).
JSON_TURN = 3000
#: Use at most this fraction of the memory available.
MEMORY_FRACTION = 0.8


def gib(n: float) -> str:
    """A byte count for people: ``"1.5 GiB"``, ``"300 MiB"``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 2**10:.3g} KiB"


def available_memory() -> int | None:
    """Memory the process can still use [bytes]: ``MemAvailable`` of /proc/meminfo
    (or the free pages), capped by the address-space limit; None when unknown."""
    found: int | None = None
    with contextlib.suppress(OSError, ValueError), open("/proc/meminfo", encoding="ascii") as f:
        for line in f:
            if line.startswith("MemAvailable:"):
                found = int(line.split()[1]) * 1024
                break
    if found is None:
        with contextlib.suppress(ValueError, OSError, AttributeError):
            found = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    with contextlib.suppress(ImportError, ValueError, OSError):
        import resource

        soft, _hard = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            found = soft if found is None else min(found, soft)
    return found


@dataclass(frozen=True)
class RunSize:
    """Estimated needs of a run [bytes].

    Attributes
    ----------
    samples : int
        Samples in all (turns × samples per turn).
    memory : int
        Memory of the run and its outputs.
    csv, parquet, json : int
        Size of each file.
    """

    samples: int
    memory: int
    csv: int
    parquet: int
    json: int


def run_size(turns: int, samples_per_turn: int, *, scales: bool, plot: bool = False) -> RunSize:
    """What a run of ``turns`` turns of ``samples_per_turn`` samples needs."""
    n = int(turns) * int(samples_per_turn)
    memory = BASE_MEMORY + n * (MEMORY_PER_SAMPLE + (PLOT_MEMORY_PER_SAMPLE if plot else 0))
    return RunSize(
        samples=n,
        memory=memory,
        csv=n * CSV_ROW[scales],
        parquet=n * PARQUET_ROW[scales],
        json=int(turns) * JSON_TURN,
    )


def _free_space(path: str | os.PathLike[str]) -> int | None:
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    try:
        return shutil.disk_usage(directory).free
    except OSError:
        return None


LOWER = ("samples_per_turn", "turns")


def check_run_resources(
    turns: int,
    samples_per_turn: int,
    *,
    scales: bool,
    outputs: Mapping[str, str | os.PathLike[str] | None] | None = None,
    plot: bool = False,
) -> RunSize:
    """Refuse a run that would not fit in memory, or whose files would not fit on disk.

    Parameters
    ----------
    turns, samples_per_turn : int
        The size of the run.
    scales : bool
        Whether the run has a skier (the files then carry dimensional columns).
    outputs : mapping, optional
        ``{"csv" | "parquet" | "json": path or None}``; ``"-"`` (standard output)
        needs no disk here.
    plot : bool
        Whether the samples are also drawn.

    Raises
    ------
    ResourceError
        Naming ``samples_per_turn`` and ``turns``, with what is needed and what is there.
    """
    size = run_size(turns, samples_per_turn, scales=scales, plot=plot)
    have = available_memory()
    if have is not None and size.memory > MEMORY_FRACTION * have:
        raise ResourceError(
            LOWER,
            f"about {gib(size.memory)} of memory ({turns} turns x {samples_per_turn} samples)",
            f"{gib(have)} available",
        )
    need: dict[str, int] = {}
    for kind, path in (outputs or {}).items():
        if path is None or os.fspath(path) == "-":
            continue
        free = _free_space(path)
        bytes_needed = getattr(size, kind)
        # several files on one file system share its free space
        key = str(Path(os.fspath(path)).resolve().parent)
        need[key] = need.get(key, 0) + bytes_needed
        if free is not None and need[key] > free:
            raise ResourceError(
                LOWER,
                f"about {gib(need[key])} of disk for its files ({turns} turns x "
                f"{samples_per_turn} samples)",
                f"{gib(free)} free in {key}",
            )
    return size
