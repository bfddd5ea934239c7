"""The work of one chunk: its points computed, in the arrays the store expects.

:func:`compute_chunk` is what every executor runs (in this process, in a local process
pool or on a dask.distributed worker): a pure function of the study and the chunk's
index, so that a chunk gives the same arrays wherever it is computed.
"""

from __future__ import annotations

import contextlib
from typing import NamedTuple

import numpy as np

from carving.model.spec import RunSpec
from carving.studies.points import asymptotic_points, compute_point, variables
from carving.studies.study import Study

#: The compiled functions a pool's worker runs for a kind of computation (numba's names,
#: as :func:`carving.core.jit.cached_functions` lists them, in the package
#: ``carving.core``): the serial batch kernels.  The compiled extension holds them too
#: (:data:`carving.core.aot.EXPORTS`): when it is current, a worker imports no numba.
WORKER_KERNELS = {
    "asymptotic": ("fixed_point.asymptotic_kernel_serial", "fixed_point.scan_kernel_serial"),
}
#: A run without an asymptotic turn (on a frictionless slope its speed grows until no
#: balance exists): the batch iteration hands it to the scan of its turn map, whose
#: kernel :func:`warm_up` so compiles too.
NO_ASYMPTOTIC_TURN = RunSpec.from_mapping({"slope": 4.0, "mu": 0.0, "root": "squared"})


class ChunkResult(NamedTuple):
    """The arrays of one chunk (``values[name]``: one row per point, C order)."""

    chunk: int
    values: dict[str, np.ndarray]


class ChunkPiece(NamedTuple):
    """The arrays of the points ``start`` to ``start + len`` of one chunk (its points in
    C order, as :meth:`~carving.studies.study.Study.chunk_points_of` lists them)."""

    chunk: int
    start: int
    values: dict[str, np.ndarray]


def compute_chunk(study: Study, chunk: int, turns: int = 1, parallel: bool = True) -> ChunkResult:
    """Compute every point of chunk ``chunk`` of ``study`` (``turns``: the turn axis of
    ``--compute run``; ``parallel``: the compiled loops use the cores, False for a worker
    of a pool, whose cores are the pool's).  The arrays do not depend on ``parallel``."""
    indices = study.chunk_points_of(chunk)
    return ChunkResult(chunk, _compute_points(study, study.specs(indices), turns, parallel))


def compute_piece(
    study: Study | None, chunk: int, start: int, stop: int, turns: int = 1, parallel: bool = True
) -> ChunkPiece:
    """Compute the points ``start:stop`` of chunk ``chunk`` (as :func:`compute_chunk`
    does: a point's values do not depend on the others computed with it).  ``study``
    None: the study this process was started with (:func:`start_worker`)."""
    if study is None:
        study = _WORKER["study"]
    indices = study.chunk_points_of(chunk)[start:stop]
    return ChunkPiece(chunk, start, _compute_points(study, study.specs(indices), turns, parallel))


#: What a pool's worker was started with (:func:`start_worker`): ``"study"``.
_WORKER: dict[str, Study] = {}


def start_worker(study: Study, turns: int = 1) -> None:
    """Start a pool's worker on ``study``: keep the study (its tasks need not carry it)
    and load what its chunks run (numba's cache of the worker kernels, the modules),
    while the parent writes the store, so that the first chunk does not wait for them.

    A warm-up that fails is left to fail again, with its message, in the chunk that
    computes the same points: it raises nothing here (an exception in a pool's
    initializer would break the pool and print a traceback).
    """
    _WORKER["study"] = study
    if study.compute != "asymptotic":
        # run and last-turn call the compiled core's ahead-of-time entry points (nothing
        # to load); a point of the critical searches costs seconds, too much to spend
        # twice: their first chunk loads what they run
        return
    with contextlib.suppress(Exception):
        _compute_points(study, [*study.specs([0]), NO_ASYMPTOTIC_TURN], turns, parallel=False)


def _compute_points(
    study: Study, specs: list[RunSpec], turns: int, parallel: bool
) -> dict[str, np.ndarray]:
    """The arrays of the points ``specs`` of ``study``."""
    table = variables(study.compute)
    n = len(specs)
    if study.compute == "asymptotic":
        # The chunk's asymptotic turns are computed together, in the parallel batch core.
        points = asymptotic_points(specs, parallel=parallel)
    else:
        points = [compute_point(study.compute, spec, turns) for spec in specs]
    out: dict[str, np.ndarray] = {}
    for v in table:
        dtype = _DTYPES[v.dtype]
        column: np.ndarray
        if v.per_turn:
            column = np.full((n, turns), v.missing, dtype=dtype)
            for row, got in enumerate(points):
                if v.name in got:
                    column[row] = got[v.name]
        else:
            # one conversion of the whole column: the values a row at a time would give
            missing, name = v.missing, v.name
            column = np.array([got.get(name, missing) for got in points], dtype=dtype)
        out[v.name] = column
    return out


#: numpy's type of each :attr:`~carving.studies.points.Variable.dtype`.
_DTYPES = {"f8": np.float64, "bool": np.bool_, "i2": np.int16}


def in_extension(kernel: str) -> bool:
    """Whether the compiled extension holds the worker kernel ``kernel`` (a name of
    :data:`WORKER_KERNELS`) and is current (:func:`carving.core.aot.compiled_function`)."""
    from carving.core.aot import compiled_function

    return compiled_function(f"carving.core.{kernel}") is not None


def warm_up(study: Study, turns: int = 1) -> bool:
    """Compile here, once, what the workers of a local pool will run on ``study``'s chunks
    when numba's cache does not hold it (the first sweep after an install or an edit of
    the core), so that each worker loads it from the cache instead of compiling it too.

    A few of the study's own points (its first and its last) and, for ``asymptotic``,
    :data:`NO_ASYMPTOTIC_TURN` are computed as a worker computes them (one thread); the
    compile notice is written as for any first compile.  numba writes each cache file
    whole (a temporary file renamed into place), so a worker that starts while another
    process writes the cache reads either the old index or the new one, never a torn
    file.  Returns True when it computed anything: False when the compiled extension
    (current) or the cache already holds every worker kernel (loading them here too
    would only delay the workers), or when there is no cache to fill.
    """
    from carving.core.jit import cached_functions

    wanted = WORKER_KERNELS.get(study.compute, ())
    if wanted and all(in_extension(name) for name in wanted):
        return False  # the workers run the extension's kernels: nothing to compile
    cached = cached_functions()
    if cached is None:
        return False
    if cached and all(name in cached for name in wanted):
        return False
    specs = study.specs(sorted({0, study.size - 1}))
    if study.compute == "asymptotic":
        specs.append(NO_ASYMPTOTIC_TURN)
    _compute_points(study, specs, turns, parallel=False)
    return True
