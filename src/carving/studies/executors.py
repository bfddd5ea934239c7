"""Where chunks are computed: in this process, a local process pool, or a Dask cluster.

Every executor computes the points of a chunk with :func:`carving.studies.chunks.compute_chunk`
(a local pool the last chunks in pieces, :func:`carving.studies.chunks.compute_piece`,
joined again before they are yielded) and yields the chunks' results as they finish
(in any order); the caller writes them.  Whichever executor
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

import contextlib
import math
import multiprocessing
import os
import signal
import threading
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, NamedTuple, Protocol

import numpy as np

from carving.model.errors import ParameterError
from carving.studies.chunks import (
    ChunkPiece,
    ChunkResult,
    compute_chunk,
    compute_piece,
    start_worker,
    warm_up,
)
from carving.studies.study import Study

#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT = 5.0
#: Pieces kept in flight per worker (enough to keep each busy while results are written).
IN_FLIGHT_PER_WORKER = 2
#: The fewest parts of a chunk a pool's last pieces are cut to (see :func:`plan_pieces`).
TAIL_PARTS = 8
#: Seconds a terminated worker is given to end before it is killed.
TERMINATE_TIMEOUT = 5.0


class Executor(Protocol):
    """Computes chunks and yields their results as they finish."""

    def start(self, study: Study, turns: int) -> None:
        """Get ready to compute chunks of ``study`` (a pool starts its workers), while
        the caller writes the store; :meth:`close` undoes it."""
        ...

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in the order they finish."""
        ...

    def close(self) -> None:
        """Release the workers."""
        ...


class InProcess:
    """Every chunk in this process, one after another."""

    def start(self, study: Study, turns: int) -> None:
        """Nothing to start."""

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in order."""
        for c in chunks:
            yield compute_chunk(study, c, turns)

    def close(self) -> None:
        """Nothing to release."""


class Piece(NamedTuple):
    """The points ``start:stop`` of chunk ``chunk`` (see :class:`ChunkPiece`)."""

    chunk: int
    start: int
    stop: int


def plan_pieces(chunks: Sequence[tuple[int, int]], workers: int, smallest: int) -> list[Piece]:
    """The pieces a pool computes ``chunks`` (pairs of chunk and points) in, in order:
    whole chunks while much work remains, then ever smaller parts of the last ones
    (guided self-scheduling: a piece is 1/(2 ``workers``) of the points left, at least
    ``smallest``), so that the workers, each taking the next piece when free, end
    within about one small piece of each other instead of one leaving a core idle
    for most of a chunk.  Each chunk is still written, and recorded, whole.
    """
    # A chunk with no points would get no piece, so it would never be yielded and
    # recorded: a study's chunks always have points.
    assert all(n > 0 for _, n in chunks), "a chunk with no points"
    left = sum(n for _, n in chunks)
    pieces = []
    for chunk, n in chunks:
        start = 0
        while start < n:
            size = min(n - start, max(smallest, math.ceil(left / (2 * workers))))
            if n - start - size < smallest:  # no sliver after it
                size = n - start
            pieces.append(Piece(chunk, start, start + size))
            start += size
            left -= size
    return pieces


class _Joiner:
    """Joins the pieces of each chunk, in any order, into the chunk's result."""

    def __init__(self, sizes: dict[int, int]) -> None:
        self._sizes = sizes
        self._pieces: dict[int, list[ChunkPiece]] = {}

    def add(self, piece: ChunkPiece) -> ChunkResult | None:
        """``piece`` kept; the chunk's result when it was its last piece."""
        got = self._pieces.setdefault(piece.chunk, [])
        got.append(piece)
        if sum(len(next(iter(p.values.values()))) for p in got) < self._sizes[piece.chunk]:
            return None
        del self._pieces[piece.chunk]
        if len(got) == 1:
            return ChunkResult(piece.chunk, got[0].values)
        got.sort(key=lambda p: p.start)
        names = got[0].values
        return ChunkResult(
            piece.chunk, {k: np.concatenate([p.values[k] for p in got]) for k in names}
        )


class LocalPool:
    """A pool of ``workers`` local processes."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        self._study: Study | None = None  # the study the workers were started with

    def start(self, study: Study, turns: int) -> None:
        """Start the workers now, each loading what ``study``'s chunks run
        (:func:`carving.studies.chunks.start_worker`) while the caller writes the store.

        What the workers compile is compiled once here first, when numba's cache lacks
        it (:func:`carving.studies.chunks.warm_up`).  The workers ignore Ctrl-C: it
        reaches every process of a terminal's foreground group, and a worker interrupted
        while it imports prints a traceback; the parent stops them
        (:meth:`close`).
        """
        if self._pool is not None:
            return
        warm_up(study, turns)
        ctx = multiprocessing.get_context("spawn")
        with _children_ignore_interrupts():
            pool = ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=start_worker,
                                       initargs=(study, turns))  # fmt: skip
            self._pool, self._study = pool, study
            # the pool spawns a process for each task submitted while none is idle
            for _ in range(self.workers):
                pool.submit(os.getpid)

    def run(self, study: Study, chunks: Iterable[int], turns: int) -> Iterator[ChunkResult]:
        """The results of ``chunks``, in the order they finish (each chunk computed in
        the pieces of :func:`plan_pieces`)."""
        chunks = list(chunks)
        if not chunks:  # a resumed store with every chunk done: no workers to warm or start
            return
        self.start(study, turns)
        pool = self._pool
        assert pool is not None  # started
        carried = None if study is self._study else study  # the workers hold their own
        sizes = {c: len(study.chunk_points_of(c)) for c in chunks}
        smallest = max(1, study.points_per_chunk // TAIL_PARTS)
        pieces = plan_pieces(list(sizes.items()), self.workers, smallest)
        joiner = _Joiner(sizes)

        def submit(p: Piece) -> Future[ChunkPiece]:
            return pool.submit(compute_piece, carried, p.chunk, p.start, p.stop, turns, False)

        for piece in _bounded(submit, pieces, self.workers * IN_FLIGHT_PER_WORKER):
            result = joiner.add(piece)
            if result is not None:
                yield result

    def close(self) -> None:
        """Stop the processes: terminate them (after the last answer they have nothing
        left to do, but one may still be loading the compiled core when the other has
        computed a small sweep; interrupted, the pieces in flight are dropped), then join
        them and the pool's threads."""
        if self._pool is None:
            return
        pool, self._pool = self._pool, None
        _terminate(pool)
        # A pool left to the interpreter's exit can race its wake-up pipe's closing and
        # print "Exception ignored ... Bad file descriptor": it is joined here.
        pool.shutdown(wait=True, cancel_futures=True)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """End the worker processes of ``pool`` now (SIGTERM, then SIGKILL after
    :data:`TERMINATE_TIMEOUT`).  The pool has no public way to before Python 3.14
    (``terminate_workers``), so its process table is read."""
    processes = list(getattr(pool, "_processes", {}).values())
    for p in processes:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in processes:
        with contextlib.suppress(Exception):
            p.join(TERMINATE_TIMEOUT)
            if p.is_alive():
                p.kill()
                p.join()


@contextlib.contextmanager
def _children_ignore_interrupts() -> Iterator[None]:
    """Processes started inside ignore SIGINT (an ignored signal stays ignored across
    exec, and Python then installs no KeyboardInterrupt handler); this process's own
    SIGINT is held meanwhile in the main thread (blocked, not ignored: Linux keeps a
    blocked signal pending) and raised when it ends.  Only the main thread can change
    either; a SIGINT that the kernel hands to another thread of this process meanwhile
    finds the signal ignored and is lost (the spawn takes milliseconds)."""
    held = (
        threading.current_thread() is threading.main_thread()
        and hasattr(signal, "pthread_sigmask")
        and signal.getsignal(signal.SIGINT) is not None
    )
    if not held:
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _bounded(submit: Any, items: Iterable[Any], most: int) -> Iterator[Any]:
    """Submit ``items`` keeping at most ``most`` in flight; yield results as they finish."""
    pending: set[Future[Any]] = set()
    todo = iter(items)
    for item in todo:
        pending.add(submit(item))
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

    def start(self, study: Study, turns: int) -> None:
        """Nothing to start: the cluster's workers are running."""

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
