"""Running a study: check everything, create or resume its store, compute the chunks.

:func:`run_study` is the one entry of the command line's ``sweep`` and ``sensitivity``:

1. before any work: the output path, the resources (:mod:`carving.studies.stores`),
   the points at the grid's corners, and an existing store (the same study resumes,
   another is refused unless ``overwrite``);
2. the chunks the record lacks are computed by the executor and written as they finish;
3. NetCDF and Parquet outputs are written from the finished work store.
"""

from __future__ import annotations

from dataclasses import dataclass

from carving.io.files import OutputError
from carving.studies.executors import Executor, InProcess
from carving.studies.progress import Progress
from carving.studies.stores import (
    ChunkWriter,
    Target,
    check_resources,
    check_target,
    chunks_done,
    create_work_store,
    dataset_attrs,
    finish,
    remove_store,
    stored_study,
)
from carving.studies.study import Study


@dataclass(frozen=True)
class StudyRun:
    """What :func:`run_study` did.

    Attributes
    ----------
    target : Target
        Where the results are.
    chunks : int
        Chunks of the study.
    resumed : int
        Chunks already done before this run.
    computed : int
        Chunks computed by this run.
    """

    target: Target
    chunks: int
    resumed: int
    computed: int


def prepare(study: Study, out: str, fmt: str | None, *, overwrite: bool) -> Target:
    """Every check before work; returns the target (an existing store is kept only when
    it holds this study)."""
    target = check_target(out, fmt)
    check_resources(study, target)
    study.check_points()
    mine = study.to_toml()
    for p in (target.path, target.work):
        if not p.exists():
            continue
        theirs = stored_study(p)
        if theirs == mine:
            continue
        if not overwrite:
            chunks = _other_chunk_size(theirs, mine)
            if chunks is not None:  # e.g. a store made before the default chunk size changed
                raise OutputError(
                    "--out",
                    f"{str(p)!r} holds this study cut into chunks of {chunks} points; give "
                    f"--chunk-size {chunks} to continue it, or --overwrite to start again",
                )
            what = "another study" if theirs is not None else "something that is not a study"
            raise OutputError(
                "--out",
                f"{str(p)!r} holds {what}; give --overwrite to replace it, or another --out",
            )
        remove_store(target)
        break
    return target


def _other_chunk_size(theirs: str | None, mine: str) -> int | None:
    """The chunk size of the stored study ``theirs`` when it is ``mine`` cut differently
    (the canonical TOML's ``chunk_size = N`` line is all that differs), else None."""

    def split(text: str) -> tuple[list[str], list[str]]:
        lines = text.splitlines()
        size = [line for line in lines if line.startswith("chunk_size = ")]
        return [line for line in lines if not line.startswith("chunk_size = ")], size

    if theirs is None:
        return None
    (rest, size), (my_rest, _) = split(theirs), split(mine)
    if rest != my_rest or len(size) != 1:
        return None
    text = size[0].removeprefix("chunk_size = ")
    return int(text) if text.isdigit() else None


def run_study(
    study: Study,
    target: Target,
    *,
    command: str,
    version: str,
    executor: Executor | None = None,
    quiet: bool = True,
) -> StudyRun:
    """Compute the chunks of ``study`` not yet recorded in ``target``'s work store.

    A new store is written while the executor starts (a local pool's workers spawn,
    import and load the compiled core meanwhile); a resumed store with nothing left to
    compute starts nothing.  So a local pool's warm-up (a compile where numba's cache
    lacks the kernels) comes before the store: an output path that cannot be written is
    refused before both (the command checks it first), and a store that fails to be
    written all the same stops the started workers.
    """
    if target.format != "zarr" and target.path.exists() and not target.work.exists():
        return StudyRun(target, study.n_chunks, study.n_chunks, 0)  # finished before
    fresh = not target.work.exists()
    done = set() if fresh else chunks_done(target)
    todo = [c for c in range(study.n_chunks) if c not in done]
    executor = executor or InProcess()
    turns = study.turns
    bar = None
    try:
        if todo:
            executor.start(study, turns)
        if fresh:
            create_work_store(study, target, dataset_attrs(study, command, version))
        points_done = sum(len(study.chunk_points_of(c)) for c in done) if done else 0
        bar = Progress(study.size, points_done, quiet=quiet)
        with ChunkWriter(study, target) as writer:
            for result in executor.run(study, todo, turns):
                writer.write(result.chunk, result.values)
                bar.advance(len(next(iter(result.values.values()))))
    finally:
        if bar is not None:
            bar.close()
        executor.close()
    finish(study, target)
    return StudyRun(target, study.n_chunks, len(done), len(todo))
