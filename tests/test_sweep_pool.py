"""The fixed costs of a local sweep (issue 9, target d): the work store written through
Zarr alone, the pool's workers started while it is written, the last chunks shared.

Each test compares the new way with a reference it does not share code with (xarray's
own writing of the Dataset, a chunk computed whole, a run without the pool) or checks
what a user sees (one line, no process or temporary file left behind).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from carving.cli.main import main
from carving.io.files import OutputError
from carving.model.spec_options import OPTION_BY_NAME
from carving.studies.chunks import compute_chunk, compute_piece
from carving.studies.executors import TAIL_PARTS, LocalPool, _Joiner, plan_pieces
from carving.studies.points import TURN_DIM, variables
from carving.studies.runner import prepare, run_study
from carving.studies.sensitivity import (
    parse_bounds,
    problem_of,
    sensitivity_study,
    sobol_indices,
    sobol_sample,
)
from carving.studies.stores import create_work_store, dataset_attrs, open_results
from carving.studies.study import Study, study_from_options

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _store_files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


# --- the work store ------------------------------------------------------------------------------


def _xarray_template(study: Study, attrs: dict[str, Any]) -> xr.Dataset:
    """The Dataset a work store holds before any chunk, built as xarray users build one:
    coordinates with units and long names, data variables of dask arrays full of their
    missing value, chunked as the study's chunks."""
    import dask.array as da

    def described(name: str) -> dict[str, str]:
        opt = OPTION_BY_NAME.get(name)
        if opt is None:
            return {"units": "1", "long_name": "index of the sampled point"}
        return {"units": opt.unit or "1", "long_name": opt.help}

    coords = {name: xr.Variable(dims, values, described(name))
              for name, (dims, values) in study.design.coords().items()}  # fmt: skip
    if study.compute == "run":
        coords[TURN_DIM] = xr.Variable((TURN_DIM,), np.arange(1, study.turns + 1),
                                       {"units": "1", "long_name": "turn number"})  # fmt: skip
    data = {}
    for v in variables(study.compute):
        dims = (*study.design.dims, TURN_DIM) if v.per_turn else study.design.dims
        shape = (*study.design.shape, study.turns) if v.per_turn else study.design.shape
        chunks = (*study.chunk_shape, study.turns) if v.per_turn else study.chunk_shape
        dtype = {"f8": np.float64, "bool": np.bool_, "i2": np.int16}[v.dtype]
        data[v.name] = xr.Variable(dims, da.full(shape, v.missing, dtype=dtype, chunks=chunks),
                                   v.attrs())  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _xarray_store(study: Study, attrs: dict[str, Any], path: Path) -> None:
    """The work store as ``Dataset.to_zarr(compute=False)`` writes it."""
    encoding = {}
    for v in variables(study.compute):
        chunks = (*study.chunk_shape, study.turns) if v.per_turn else study.chunk_shape
        encoding[v.name] = {"chunks": chunks, "fill_value": np.nan if v.dtype == "f8" else None}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fixed-length text (a choice axis) in Zarr 3
        _xarray_template(study, attrs).to_zarr(path, mode="w", compute=False, encoding=encoding,
                                               consolidated=False)  # fmt: skip


STUDIES = {
    "asymptotic grid": (["slope=6:14:31", "mu=0.03:0.09:29"], [], "asymptotic", None),
    "text, whole-number and boolean axes": (
        ["root=physical,squared", "turns=2,3", "ski_bending=false,true", "slope=8:12:3"],
        ["K=0.03", "mu=0.05"],
        "last-turn",
        2,
    ),
    "turn dimension": (["slope=8,12", "v0_kmh=30:40:3"], ["turns=3"], "run", None),
    "critical": (["mu=0.04,0.06"], [], "critical", None),
    "three axes, partial chunks": (
        ["slope=6:14:9", "mu=0.03:0.09:7", "K=0.03,0.035"],
        [],
        "asymptotic",
        20,
    ),
}


@pytest.mark.parametrize("name", [*STUDIES, "sensitivity sample"])
def test_the_work_store_has_the_files_xarray_writes_for_its_dataset(tmp_path, name):
    """Written through Zarr alone, the empty work store is the one xarray writes for the
    Dataset it describes: every file (metadata and coordinates) the same, byte for byte."""
    if name == "sensitivity sample":  # a sample: options as coordinates along `point`
        bounds = [parse_bounds("slope=8:14"), parse_bounds("mu=0.02:0.1")]
        study = sensitivity_study(bounds, ["turns=1"], "last-turn", 8)
    else:
        study = study_from_options(*STUDIES[name])
    attrs = dataset_attrs(study, "carving sweep --vary ...", "1.2.3")
    target = prepare(study, str(tmp_path / "ours.zarr"), None, overwrite=False)
    create_work_store(study, target, attrs)
    _xarray_store(study, attrs, tmp_path / "xarray.zarr")
    ours, theirs = _store_files(target.work), _store_files(tmp_path / "xarray.zarr")
    assert ours.keys() == theirs.keys()
    assert any("/c/" in k for k in ours)  # the coordinates' values are among the files
    for k in ours:
        assert ours[k] == theirs[k], k
    if name == "sensitivity sample":
        assert b'"coordinates": "mu slope"' in ours["v_end/zarr.json"]


# --- the last chunks shared: pieces ---------------------------------------------------------------


@pytest.mark.parametrize("workers", [1, 2, 3, 8])
@pytest.mark.parametrize("sizes", [[3792] * 26 + [1580], [64] * 5, [7], [100, 3, 100]])
def test_the_pieces_cover_each_chunk_once_in_order_and_shrink_only_at_the_end(sizes, workers):
    smallest = max(1, max(sizes) // TAIL_PARTS)
    chunks = list(enumerate(sizes))
    pieces = plan_pieces(chunks, workers, smallest)
    for chunk, n in chunks:  # every point of every chunk, once, in order
        mine = [p for p in pieces if p.chunk == chunk]
        assert [p.start for p in mine] == [0] + [p.stop for p in mine[:-1]]
        assert mine[-1].stop == n
        assert all(p.stop - p.start >= min(smallest, n) for p in mine)  # no sliver
    assert [p.chunk for p in pieces] == sorted(p.chunk for p in pieces)
    planned = [p.stop - p.start for p in pieces]
    left = sum(sizes)
    for p, size in zip(pieces, planned, strict=True):
        if p.start == 0 and left >= 2 * workers * sizes[p.chunk]:
            assert size == sizes[p.chunk]  # whole chunks while much is left
        left -= size
    if len(sizes) > 2 * workers and sizes[-1] > 2 * smallest:
        assert planned[-1] < sizes[-1]  # a long sweep ends in pieces smaller than a chunk
        assert planned[-1] <= 2 * smallest


def test_a_chunk_computed_in_pieces_is_the_chunk_computed_whole_bit_for_bit():
    """A point's values do not depend on the points computed with it: the pieces of a
    chunk, computed apart and joined in any order, give the chunk's arrays."""
    study = study_from_options(["slope=6:20:5", "mu=0.0:0.09:7"], [], "asymptotic", 35)
    whole = compute_chunk(study, 0, 1, parallel=False)
    pieces = [
        compute_piece(study, 0, a, b, 1, parallel=False) for a, b in ((20, 35), (0, 9), (9, 20))
    ]
    joiner = _Joiner({0: 35})
    assert joiner.add(pieces[0]) is None and joiner.add(pieces[1]) is None
    joined = joiner.add(pieces[2])
    assert joined is not None and joined.chunk == 0
    assert not whole.values["exists"].all() and whole.values["exists"].any()  # both kinds
    assert joined.values.keys() == whole.values.keys()
    for k, v in whole.values.items():
        assert joined.values[k].tobytes() == v.tobytes(), k


# --- the pool started while the store is written ------------------------------------------------


def test_a_failure_while_the_store_is_written_stops_the_workers_started_meanwhile(
    tmp_path, monkeypatch
):
    from carving.studies import runner

    study = study_from_options(["slope=8,12", "mu=0.04,0.06"], [], "asymptotic", 2)
    target = prepare(study, str(tmp_path / "s.zarr"), None, overwrite=False)
    before = set(multiprocessing.active_children())
    seen = []

    def failing_store(*args: Any) -> None:
        seen.append(set(multiprocessing.active_children()) - before)
        raise OutputError("--out", "cannot be written (the test's failure)")

    monkeypatch.setattr(runner, "create_work_store", failing_store)
    with pytest.raises(OutputError, match="the test's failure"):
        run_study(study, target, command="test", version="0", executor=LocalPool(2))
    assert len(seen[0]) == 2  # the workers were running while the store was written
    assert set(multiprocessing.active_children()) == before  # and were stopped
    assert not any(tmp_path.iterdir())


def test_bad_input_is_refused_before_any_worker_is_started(tmp_path, monkeypatch, capsys):
    from carving.studies import executors

    started = []
    monkeypatch.setattr(executors, "ProcessPoolExecutor", lambda *a, **k: started.append(a))
    out = str(tmp_path / "s.zarr")
    assert main(["sweep", "--vary", "slope=8,12", "--out", out, "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    for words in (["--vary", "slope=8,13"], ["--vary", "slope=8,12", "--set", "mu=-1"]):
        assert main(["sweep", *words, "--out", out, "--workers", "2", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "error:" in err, err
    assert started == []


def _group_alive(pgid: int) -> list[str]:
    """The processes of process group ``pgid`` that still run (not zombies), as text."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(stat.parent.name)
    return alive


def _interrupted(words: list[str], when: Any) -> subprocess.CompletedProcess[str]:
    """Run ``carving`` with ``words`` in a process group of its own; send the group a
    SIGINT (a terminal's Ctrl-C reaches every process of its foreground group) as soon
    as ``when()`` holds; the command's exit code and output."""
    env = {**os.environ, "PYTHONPATH": SRC}
    cmd = [sys.executable, "-m", "carving.cli.main", *words]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and not when():
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    deadline = time.monotonic() + 10
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _group_alive(proc.pid) == [], "a process of the sweep was left running"
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_ctrl_c_while_the_workers_start_or_compute_ends_cleanly_and_the_rerun_finishes(tmp_path):
    words = ["sweep", "--vary", "slope=8:14:15", "--vary", "mu=0.03:0.09:30", "--set",
             "turns=3", "--compute", "last-turn", "--chunk-size", "30", "--workers", "2",
             "--quiet"]  # fmt: skip
    store, record = tmp_path / "s.zarr", tmp_path / ".s.zarr.chunks"
    for when in (store.exists, lambda: len(list(record.glob("[0-9]*"))) >= 1):
        got = _interrupted([*words, "--out", str(store)], when)
        # 130, or ended by SIGINT itself when it came as the interpreter shut down (as
        # tests/test_io.py's start-up interrupt allows): a shell reports both as 130
        assert got.returncode in (130, -signal.SIGINT), got.stderr
        assert got.stderr.splitlines() == [
            "carving sweep: interrupted; no file was left half-written"
        ], got.stderr
        assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    done = len(list(record.glob("[0-9]*")))
    assert 0 < done < 15
    again = subprocess.run([sys.executable, "-m", "carving.cli.main", *words, "--out",
                            str(store)], env={**os.environ, "PYTHONPATH": SRC},
                           capture_output=True, text=True, check=True)  # fmt: skip
    assert f"{done} done before" in again.stdout
    whole = tmp_path / "whole.zarr"
    assert main([*words[:-3], "--workers", "1", "--quiet", "--out", str(whole)]) == 0
    a, b = open_results(store), open_results(whole)
    for k in b.data_vars:
        assert a[k].values.tobytes() == b[k].values.tobytes(), k


# --- sensitivity: the bootstrap's seed -----------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 3])
def test_the_confidence_intervals_are_those_of_the_seed_run_after_run(seed):
    """Seed 0 (the command's default) gave other intervals on each run: SALib seeds its
    bootstrap only for a true seed.  Each seed now gives the intervals of its own number,
    run after run, as SALib gives them for that number where it does seed."""
    from SALib.analyze import sobol

    bounds = [parse_bounds("slope=8:14"), parse_bounds("mu=0.02:0.1")]
    x = sobol_sample(bounds, 64, seed=1)
    y = np.sin(x[:, 0]) + 3.0 * x[:, 1] ** 2 + x[:, 0] * x[:, 1]
    problem = problem_of(bounds)
    first, again = sobol_indices(problem, y, seed=seed), sobol_indices(problem, y, seed=seed)
    assert first == again
    assert first.first_conf != sobol_indices(problem, y, seed=seed + 1).first_conf
    if seed:  # where SALib seeds, its own intervals for the number
        r = sobol.analyze(problem, y, calc_second_order=False, conf_level=0.95, seed=seed)
        assert first.first_conf == tuple(float(c) for c in r["S1_conf"])


# --- the chunk writer ----------------------------------------------------------------------------


def test_a_chunk_write_cut_by_ctrl_c_leaves_no_chunk_recorded_and_prints_nothing(
    tmp_path, monkeypatch, capfd, caplog
):
    """Ctrl-C in the middle of a chunk's writes leaves them pending on the writer's loop;
    closing the writer cancels and awaits them (before, they failed against its stopped
    threads, and asyncio printed their tracebacks after the command's one line)."""
    import asyncio

    from carving.studies import stores

    study = study_from_options(["slope=8:12:3", "mu=0.03,0.06"], [], "asymptotic", 2)
    target = prepare(study, str(tmp_path / "s.zarr"), None, overwrite=False)
    create_work_store(study, target, dataset_attrs(study, "test", "0"))
    result = compute_chunk(study, 1, 1, parallel=False)

    started = []

    async def cut(arrays: Any, writes: Any) -> None:
        for k, (region, arr) in writes.items():
            started.append(asyncio.ensure_future(arrays[k].setitem(region, arr)))
        await asyncio.sleep(0)
        raise KeyboardInterrupt

    writer = stores.ChunkWriter(study, target)
    monkeypatch.setattr(stores, "_set_together", cut)
    with pytest.raises(KeyboardInterrupt) as interrupt:
        writer.write(1, result.values)
    del interrupt  # its traceback holds the writes' task
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        writer.close()
        started.clear()
        import gc

        gc.collect()  # a task destroyed while pending says so as it is collected
    assert capfd.readouterr().err == ""
    assert [r.getMessage() for r in caplog.records if r.name == "asyncio"] == []
    assert [str(w.message) for w in caught] == []
    assert stores.chunks_done(target) == set()
