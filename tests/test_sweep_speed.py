"""The Python side of a sweep made cheaper (issue 9, target d) without changing a bit.

A study's default chunk size, the chunk writes through Zarr's asynchronous interface and
the core parameters packed once per run: each test compares the fast way with the plain
one (or checks both sides of a bound), so that it fails if they differ.
"""

from __future__ import annotations

import asyncio
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from carving.analysis.spec_build import build_run
from carving.cli.main import main
from carving.model.balance import BalanceLaw
from carving.model.spec import RunSpec
from carving.model.transitions import Transition
from carving.studies.chunks import compute_chunk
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
