"""The work of one chunk: its points computed, in the arrays the store expects.

:func:`compute_chunk` is what every executor runs (in this process, in a local process
pool or on a dask.distributed worker): a pure function of the study and the chunk's
index, so that a chunk gives the same arrays wherever it is computed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from carving.studies.points import asymptotic_points, compute_point, variables
from carving.studies.study import Study


class ChunkResult(NamedTuple):
    """The arrays of one chunk (``values[name]``: one row per point, C order)."""

    chunk: int
    values: dict[str, np.ndarray]


def compute_chunk(study: Study, chunk: int, turns: int = 1, parallel: bool = True) -> ChunkResult:
    """Compute every point of chunk ``chunk`` of ``study`` (``turns``: the turn axis of
    ``--compute run``; ``parallel``: the compiled loops use the cores, False for a worker
    of a pool, whose cores are the pool's).  The arrays do not depend on ``parallel``."""
    indices = study.chunk_points_of(chunk)
    table = variables(study.compute)
    n = len(indices)
    out: dict[str, np.ndarray] = {}
    for v in table:
        shape = (n, turns) if v.per_turn else (n,)
        dtype = {"f8": np.float64, "bool": np.bool_, "i2": np.int16}[v.dtype]
        out[v.name] = np.full(shape, v.missing, dtype=dtype)
    if study.compute == "asymptotic":
        # The chunk's asymptotic turns are computed together, in the parallel batch core.
        points = asymptotic_points([study.spec(int(index)) for index in indices], parallel=parallel)
    else:
        points = [compute_point(study.compute, study.spec(int(i)), turns) for i in indices]
    for row, got in enumerate(points):
        for v in table:
            if v.name in got:
                out[v.name][row] = got[v.name]
    return ChunkResult(chunk, out)
