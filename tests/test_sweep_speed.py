"""The Python side of a sweep made cheaper (issue 9, target d) without changing a bit.

A study's default chunk size, the chunk writes through Zarr's asynchronous interface and
the core parameters packed once per run: each test compares the fast way with the plain
one (or checks both sides of a bound), so that it fails if they differ.
"""

from __future__ import annotations

import asyncio
import re
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

from carving.analysis.spec_build import build_run
from carving.cli.main import main
from carving.model.balance import BalanceLaw
from carving.model.errors import ParameterError
from carving.model.spec import RunSpec
from carving.model.transitions import Transition
from carving.studies.chunks import ChunkPiece, compute_chunk
from carving.studies.runner import prepare
from carving.studies.stores import create_work_store, dataset_attrs, write_chunk
from carving.studies.study import (
    DEFAULT_CHUNK_POINTS,
    DEFAULT_CHUNKS,
    MOST_DEFAULT_CHUNK_POINTS,
    default_chunk_points,
    study_from_options,
    study_from_toml,
)

# --- the default chunk size ---------------------------------------------------------------------


@pytest.mark.parametrize("compute", sorted(MOST_DEFAULT_CHUNK_POINTS))
def test_the_default_chunk_size_cuts_a_grid_into_about_16_chunks_within_its_bounds(compute):
    most = MOST_DEFAULT_CHUNK_POINTS[compute]
    assert default_chunk_points(1, compute) == DEFAULT_CHUNK_POINTS  # a small grid: the floor
    assert (
        default_chunk_points(DEFAULT_CHUNKS * DEFAULT_CHUNK_POINTS, compute) == DEFAULT_CHUNK_POINTS
    )
    middle = DEFAULT_CHUNKS * (DEFAULT_CHUNK_POINTS + most) // 2
    if most > DEFAULT_CHUNK_POINTS:  # between the bounds: the grid in DEFAULT_CHUNKS chunks
        assert DEFAULT_CHUNK_POINTS < default_chunk_points(middle, compute) < most
        assert -(-middle // default_chunk_points(middle, compute)) == DEFAULT_CHUNKS
    assert default_chunk_points(10**9, compute) == most  # a huge grid: the ceiling


def test_a_study_without_a_chunk_size_records_the_one_chosen_and_rebuilds_it():
    study = study_from_options(["slope=6:14:100", "mu=0.03:0.09:100"], [], "asymptotic")
    assert study.chunk_points == default_chunk_points(10_000, "asymptotic") == 625
    assert study.n_chunks == 17  # blocks of 6 slopes x 100 friction values
    again = study_from_toml(study.to_toml())
    assert again == study and f"chunk_size = {study.chunk_points}" in study.to_toml()
    given = study_from_options(["slope=6:14:100", "mu=0.03:0.09:100"], [], "asymptotic", 64)
    assert given.chunk_points == 64 and given != study


def test_a_store_cut_into_other_chunks_names_the_chunk_size_that_continues_it(tmp_path, capsys):
    out = str(tmp_path / "s.zarr")
    words = ["sweep", "--vary", "slope=10,12", "--compute", "last-turn", "--set", "turns=1",
             "--out", out, "--quiet", "--workers", "1"]  # fmt: skip
    assert main([*words, "--chunk-size", "1"]) == 0
    capsys.readouterr()
    assert main(words) == 2  # the default chunk size (64) is another cut of the same study
    err = capsys.readouterr().err
    assert "chunks of 1 points" in err and "--chunk-size 1" in err
    assert main([*words, "--chunk-size", "1"]) == 0  # as the message says: it continues
    assert "2 done before" in capsys.readouterr().out
    assert main([*words, "--vary", "mu=0.05"]) == 2  # another study: the usual message
    assert "holds another study" in capsys.readouterr().err


# --- the chunk writes -------------------------------------------------------------------------


def _store_files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def test_chunks_written_together_give_the_bytes_of_chunks_written_one_array_at_a_time(tmp_path):
    """The asynchronous writes (all of a chunk's arrays at once) against the plain ones
    (taken inside a running event loop, as in a notebook): the same files, byte for byte."""
    study = study_from_options(["slope=8:12:3", "mu=0.03,0.06"], [], "asymptotic", 2)
    results = [compute_chunk(study, c, 1, parallel=False) for c in range(study.n_chunks)]
    stores = {}
    for way in ("together", "one_by_one"):
        target = prepare(study, str(tmp_path / f"{way}.zarr"), None, overwrite=False)
        create_work_store(study, target, dataset_attrs(study, "test", "0"))
        for r in results:
            if way == "together":
                write_chunk(study, target, r.chunk, r.values)
            else:

                async def in_a_loop(r=r, target=target):  # type: ignore[no-untyped-def]
                    write_chunk(study, target, r.chunk, r.values)

                asyncio.run(in_a_loop())
        stores[way] = _store_files(target.work)
    assert stores["together"].keys() == stores["one_by_one"].keys()
    data = [k for k in stores["together"] if "/c/" in k]
    assert len(data) >= 17  # every variable has a chunk written (the grid's 3 chunks)
    for k in stores["together"]:
        assert stores["together"][k] == stores["one_by_one"][k], k


# --- the core parameters of a run ---------------------------------------------------------------


def test_core_parameters_are_packed_once_and_each_call_gets_its_own_copy():
    setup = build_run(RunSpec.from_mapping({"slope": 11.0, "mu": 0.05}), shortest=False).setup
    fresh = replace(setup)  # a new setup: nothing packed yet
    for right in (True, False):
        first = setup.core_parameters(right)
        assert first.tobytes() == fresh._pack_core_parameters(right, fresh.balance).tobytes()
        first[:] = np.nan  # a caller may change its vector
        assert setup.core_parameters(right).tobytes() == fresh.core_parameters(right).tobytes()
    assert setup.core_parameters(True).tobytes() != setup.core_parameters(False).tobytes()
    # another balance law is packed for itself, not taken from the run's
    other = BalanceLaw(eta=1.5)
    got = setup.core_parameters(True, other)
    assert got.tobytes() == fresh._pack_core_parameters(True, other).tobytes()
    assert got.tobytes() != setup.core_parameters(True).tobytes()


@pytest.mark.parametrize("steering,lateral", [(0.0, None), (5.0, None), (5.0, 0.5)])
def test_a_finite_transition_is_found_with_and_without_per_turn_controls(steering, lateral):
    from carving.model.transitions import SkiddedPivot

    setup = build_run(RunSpec.from_mapping({"slope": 11.0, "turns": 3}), shortest=False).setup
    skid = SkiddedPivot(lateral) if lateral is not None else None
    run = replace(setup, transition=Transition(steering, skid=skid))
    by_turn = all(run.transition_after(i).is_instantaneous for i in range(run.turns - 1))
    expected = not run.transition.is_instantaneous or not by_turn
    assert run.has_finite_transition is expected is (lateral is not None and steering > 0)


# --- a chunk's points built from the axes ---------------------------------------------------------


@pytest.mark.parametrize(
    ("vary", "fixed"),
    [
        (["slope=6:14:7", "mu=0.03:0.09:5"], []),
        (["inside_load=0,0.5,1"], ["stance_width=0.3"]),  # fixed with a partner that is varied
        (["v0_kmh=20,40", "K=0.01,0.05"], ["mu=0.05", "sidecut_radius=14"]),  # K drops R_sc
        (["steering=0,5", "angulation_offset=-0.0,2"], ["eta=upper=1.0,lower=1.5"]),
        (["turns=1,3", "beta_end=150,185"], ["ski_bending=true", "root=squared"]),
    ],
)
def test_a_chunks_specifications_are_those_of_its_points_one_by_one(vary, fixed):
    study = study_from_options(vary, fixed, "asymptotic")
    indices = list(range(study.size))[::-1]  # any order
    fast = study.specs(indices)
    slow = [study.spec(i) for i in indices]
    assert fast == slow
    # the same values, to the type and the sign of zero (repr tells -0.0 from 0.0)
    assert [repr(s.values) for s in fast] == [repr(s.values) for s in slow]
    assert all(not s.partial for s in fast)


def test_a_bad_point_is_refused_by_the_chunks_specifications_with_the_points_own_message():
    fixed = RunSpec.from_assignments(["steering=3"], partial=True)
    make = fixed.updater(["mu", "slope"])
    assert make((0.05, 12.0)) == fixed.updated({"mu": 0.05, "slope": 12.0})
    for values in ((-1.0, 12.0), (0.05, 95.0)):
        with pytest.raises(ParameterError) as fast:
            make(values)
        with pytest.raises(ParameterError) as slow:
            fixed.updated(dict(zip(("mu", "slope"), values, strict=True)))
        assert str(fast.value) == str(slow.value)
    # an option that needs another one is checked at every point, as one by one
    need = RunSpec.from_assignments(["stance_width=0.3"], partial=True).updater(["mu"])
    with pytest.raises(ParameterError) as fast:
        need((0.05,))
    with pytest.raises(ParameterError) as slow:
        RunSpec.from_assignments(["stance_width=0.3"], partial=True).updated({"mu": 0.05})
    assert str(fast.value) == str(slow.value) and "inside_load" in str(fast.value)


def test_a_vector_of_scalars_is_packed_to_the_bits_of_a_row_of_arrays():
    from carving.core.system import pack_parameters

    names = ("tan_alpha", "mu", "K", "eta", "offset", "tan_phi_max", "g_max", "R_min", "load")
    cols = np.random.default_rng(3).uniform(0.01, 2.0, (10, len(names)))
    rows = pack_parameters(**dict(zip(names, cols.T, strict=True)), right_turn=False)
    for k in range(len(cols)):
        scalars = {n: float(x) for n, x in zip(names, cols[k], strict=True)}
        one = pack_parameters(**scalars, right_turn=False)
        assert one.shape == rows[k].shape
        assert np.array_equal(one.view(np.int64), rows[k].view(np.int64))


@pytest.mark.parametrize("value", [3, 0, 10, 11, -1, -(2**53) - 2, 2**60])
def test_a_whole_number_is_checked_as_the_float_it_is(value):
    from carving.model.errors import check_range

    try:
        expected = check_range("n", float(value), 0.0, 10.0)
    except ParameterError as err:
        with pytest.raises(ParameterError, match=re.escape(str(err))):
            check_range("n", value, 0.0, 10.0)
        return
    got = check_range("n", value, 0.0, 10.0)
    assert type(got) is float and got == expected
    with pytest.raises(ParameterError, match="must be a number in"):
        check_range("n", True, 0.0, 10.0)  # a bool is not a number


# --- the workers' kernels compiled once, in the parent -------------------------------------------


def test_the_parent_compiles_the_workers_kernels_only_when_the_cache_lacks_them(monkeypatch):
    from carving.core import jit
    from carving.studies import chunks

    study = study_from_options(["slope=8,12"], [], "asymptotic")
    computed = []
    monkeypatch.setattr(chunks, "_compute_points", lambda s, specs, t, parallel: computed.append(
        (len(specs), parallel)))  # fmt: skip
    monkeypatch.setattr(chunks, "in_extension", lambda name: False)  # no compiled extension
    every = frozenset(chunks.WORKER_KERNELS["asymptotic"]) | {"turn.integrate_turn_in"}
    for cached, expected in ((None, False), (every, False), (frozenset(), True),
                             (every - {"fixed_point.scan_kernel_serial"}, True)):  # fmt: skip
        computed.clear()
        monkeypatch.setattr(jit, "cached_functions", lambda c=cached: c)
        assert chunks.warm_up(study) is expected
        # the first and last points and a run without an asymptotic turn, on one thread
        assert computed == ([(3, False)] if expected else [])


def test_the_parent_compiles_nothing_when_the_extension_holds_the_workers_kernels(monkeypatch):
    """A current compiled extension holds both worker kernels: the workers run them (no
    numba, no cache), so an empty cache is no reason to compute anything first; an
    extension that holds only one of them is (the other is compiled)."""
    from carving.core import jit
    from carving.studies import chunks

    study = study_from_options(["slope=8,12"], [], "asymptotic")
    computed = []
    monkeypatch.setattr(chunks, "_compute_points", lambda s, specs, t, parallel: computed.append(
        (len(specs), parallel)))  # fmt: skip
    monkeypatch.setattr(jit, "cached_functions", frozenset)  # an empty cache
    monkeypatch.setattr(chunks, "in_extension", lambda name: True)
    assert chunks.warm_up(study) is False and computed == []
    monkeypatch.setattr(chunks, "in_extension", lambda name: name.endswith("scan_kernel_serial"))
    assert chunks.warm_up(study) is True and computed == [(3, False)]


def test_the_worker_kernels_are_exports_of_the_compiled_extension():
    """Each worker kernel is an entry point the extension holds, under its own name."""
    from carving.core import aot
    from carving.studies import chunks

    for kernel in chunks.WORKER_KERNELS["asymptotic"]:
        spec = aot.EXPORTS[f"carving.core.{kernel}"]
        assert spec.name == kernel.rsplit(".", 1)[1]


class _FakePool:
    """Stands in for ProcessPoolExecutor: records what the local pool asks of it."""

    calls: ClassVar[list[Any]] = []

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.calls.append("pool")

    def submit(self, fn: Any, *args: Any) -> None:
        self.calls.append("spawn")

    def shutdown(self, wait: bool, cancel_futures: bool) -> None:
        self.calls.append(("shutdown", wait, cancel_futures))


def _pieces_as_answered(submit: Any, pieces: Any, most: int) -> Any:
    """Stands in for the pool's answers: each piece's points, as values."""
    for p in pieces:
        yield ChunkPiece(p.chunk, p.start, {"v": np.arange(p.start, p.stop, dtype=float)})


def test_a_local_pool_warms_up_before_its_workers_start(monkeypatch):
    from carving.studies import executors

    _FakePool.calls = []
    monkeypatch.setattr(executors, "warm_up", lambda study, turns: _FakePool.calls.append("warm"))
    monkeypatch.setattr(executors, "ProcessPoolExecutor", _FakePool)
    monkeypatch.setattr(executors, "_bounded", lambda submit, chunks, most: iter(()))
    study = study_from_options(["slope=8,12"], [], "asymptotic")
    assert list(executors.LocalPool(2).run(study, [0], 1)) == []
    assert _FakePool.calls == ["warm", "pool", "spawn", "spawn"]  # each worker started


def test_a_local_pool_stops_and_joins_its_workers_finished_or_interrupted(monkeypatch):
    # Left to the interpreter's exit, a pool shut down without waiting can race its
    # wake-up pipe and print "Exception ignored ... Bad file descriptor" after a sweep.
    # Its workers are terminated first: interrupted, they ignore Ctrl-C; finished, one
    # may still be loading the compiled core, which the join would wait for.
    from carving.studies import executors

    monkeypatch.setattr(executors, "warm_up", lambda study, turns: False)
    monkeypatch.setattr(executors, "ProcessPoolExecutor", _FakePool)
    monkeypatch.setattr(executors, "_bounded", _pieces_as_answered)
    monkeypatch.setattr(executors, "_terminate", lambda pool: _FakePool.calls.append("terminate"))
    study = study_from_options(["slope=8,12"], [], "asymptotic", 1)
    _FakePool.calls = []
    finished = executors.LocalPool(2)
    assert [r.chunk for r in finished.run(study, [0, 1], 1)] == [0, 1]
    finished.close()
    assert _FakePool.calls[-2:] == ["terminate", ("shutdown", True, True)]
    _FakePool.calls = []
    interrupted = executors.LocalPool(2)
    results = interrupted.run(study, [0, 1], 1)
    assert next(results).chunk == 0
    results.close()  # as when a signal or a failed write ends the loop
    interrupted.close()
    assert _FakePool.calls[-2:] == ["terminate", ("shutdown", True, True)]
    calls = len(_FakePool.calls)
    interrupted.close()  # twice: nothing more
    assert len(_FakePool.calls) == calls


def test_the_cache_lists_what_it_holds_for_the_current_sources_only(tmp_path, monkeypatch):
    from carving.core import jit

    monkeypatch.setattr(jit, "CACHE_LOCATION", "package")
    monkeypatch.setattr(jit, "_cache_dirs", lambda location: [tmp_path])
    assert jit.cached_functions() == frozenset()  # never written
    (tmp_path / "fixed_point.scan_kernel_serial-755.py311.nbi").write_bytes(b"")
    (tmp_path / jit._STAMP).write_text("an older hash\n")
    assert jit.cached_functions() == frozenset()  # stale: purged on the next compile
    (tmp_path / jit._STAMP).write_text(jit.sources_hash() + "\n")
    assert jit.cached_functions() == {"fixed_point.scan_kernel_serial"}
    monkeypatch.setattr(jit, "CACHE_LOCATION", "none")
    assert jit.cached_functions() is None
