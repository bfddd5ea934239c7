"""Where chunks are computed: in this process, a local process pool, or a Dask cluster.

Every executor runs :func:`carving.studies.chunks.compute_chunk` and yields the
results as they finish (in any order); the caller writes them.  Whichever executor
computed a chunk, its arrays are the same.

* :class:`InProcess` (``--workers 1``): one chunk after another, here.
* :class:`LocalPool` (default): a :class:`concurrent.futures.ProcessPoolExecutor` with
  one process per core (started with ``spawn``: the compiled core's threads do not
  survive a ``fork``).  Each worker runs the compiled loops on one thread: the pool
  already uses every core, and a pool of n processes with n threads each would ask for
  n² (the chunks' arrays are the same either way).
* :class:`DaskCluster` (``--scheduler ADDRESS``): an existing dask.distributed cluster
  (``dask scheduler`` and ``dask worker ADDRESS``, see docs/studies.md); the workers
  need this package installed.  As in the pool, each task runs the compiled loops on
  one thread (a worker's cores are shared by its threads and by the other workers).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from carving.model.errors import ParameterError
from carving.studies.chunks import ChunkResult, compute_chunk, warm_up
from carving.studies.study import Study

#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT = 5.0
#: Chunks kept in flight per worker (enough to keep each busy while results are written).
IN_FLIGHT_PER_WORKER = 2


class Executor(Protocol):
    """Computes chunks and yields their results as they finish."""

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in the order they finish."""
        ...

    def close(self) -> None:
        """Release the workers."""
        ...


class InProcess:
    """Every chunk in this process, one after another."""

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in order."""
        for c in chunks:
            yield compute_chunk(study, c, turns)

    def close(self) -> None:
        """Nothing to release."""


class LocalPool:
    """A pool of ``workers`` local processes."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        self._drained = False  # every chunk submitted has been answered

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in the order they finish."""
        chunks = list(chunks)
        if not chunks:  # a resumed store with every chunk done: no workers to warm or start
            self._drained = True
            return
        if self._pool is None:
            # What the workers compile, compiled once here (each would compile it anew).
            warm_up(study, turns)
            ctx = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx)
        pool = self._pool
        self._drained = False
        yield from _bounded(
            lambda c: pool.submit(compute_chunk, study, c, turns, False),
            chunks,
            self.workers * IN_FLIGHT_PER_WORKER,
        )
        self._drained = True

    def close(self) -> None:
        """Stop the processes (chunks in flight are dropped)."""
        if self._pool is not None:
            # After the last answer the idle workers are joined: a pool left to the
            # interpreter's exit can race its wake-up pipe's closing and print
            # "Exception ignored ... Bad file descriptor".  Interrupted, nothing waits.
            self._pool.shutdown(wait=self._drained, cancel_futures=True)
            self._pool = None


def _bounded(submit: Any, chunks: Iterable[int], most: int) -> Iterator[ChunkResult]:
    """Submit chunks keeping at most ``most`` in flight; yield results as they finish."""
    pending: set[Future[ChunkResult]] = set()
    todo = iter(chunks)
    for c in todo:
        pending.add(submit(c))
        if len(pending) >= most:
            break
    while pending:
        done, pending = wait(pending, return_when=FIRST_COMPLETED)
        for f in done:
            yield f.result()
            nxt = next(todo, None)
            if nxt is not None:
                pending.add(submit(nxt))


class DaskCluster:
    """The workers of a running dask.distributed scheduler at ``address``."""

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise ParameterError(
                "scheduler", "needs dask.distributed: pip install -e '.[studies]'"
            ) from None
        try:
            self._client = Client(address, timeout=timeout)
        except ValueError as err:  # dask's address parsing ("missing port number")
            raise ParameterError(
                "scheduler", f"must be an address such as tcp://host:8786, got {address!r} ({err})"
            ) from None
        except (OSError, TimeoutError) as err:
            raise ParameterError(
                "scheduler", f"cannot reach a dask scheduler at {address!r} ({err})"
            ) from None

    @property
    def workers(self) -> int:
        """Workers of the cluster."""
        return max(1, len(self._client.scheduler_info().get("workers", {})))

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in the order they finish."""
        from distributed import as_completed

        futures = [
            self._client.submit(compute_chunk, study, c, turns, False, pure=False, key=f"chunk-{c}")
            for c in chunks
        ]
        for f in as_completed(futures):
            yield f.result()

    def close(self) -> None:
        """Disconnect (the cluster keeps running)."""
        self._client.close()


def local_workers(requested: int | None) -> int:
    """Worker processes of the local executor: ``requested``, else one per core."""
    if requested is None:
        return max(1, os.cpu_count() or 1)
    if isinstance(requested, bool) or not 1 <= requested <= 1024:
        raise ParameterError("workers", f"must be a whole number in [1, 1024], got {requested!r}")
    return requested


def make_executor(scheduler: str | None, workers: int | None) -> Executor:
    """The executor of ``--scheduler`` / ``--workers``."""
    if scheduler is not None:
        return DaskCluster(scheduler)
    n = local_workers(workers)
    return InProcess() if n == 1 else LocalPool(n)
