"""The fast paths of many points: runs built without the shortest specification, and the
asymptotic turns of many runs at once (:mod:`carving.analysis.cycle_batch`).

The references are the point-by-point API: :func:`carving.analysis.spec_build.build_run`
with its default and :func:`carving.analysis.cycle.asymptotic_turn`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from carving.analysis import cycle_batch
from carving.analysis.cycle import asymptotic_turn
from carving.analysis.cycle_batch import asymptotic_table, asymptotic_turns
from carving.analysis.spec_build import build_run
from carving.core import fixed_point as fp
from carving.model.errors import ParameterError
from carving.model.spec import RunSpec
from carving.studies.points import INVALID_POINT, asymptotic_points, compute_point

SPECS: list[dict[str, Any]] = [
    {},
    {"preset": "5deg"},
    {"preset": "35deg", "slope": 35.0, "root": "squared"},  # the preset's own run
    {"preset": "35deg", "slope": 35.0, "turns": 20, "mu": 0.05},
    {"preset": "GS", "slope": 12.0},
    {"sidecut_radius": 30.0, "drag_length": 350.0},
    {"v0_kmh": 30.0},
    {"steering": 10.0, "root": "squared"},
    {"eta": 1.1, "angulation_offset": 10.0},
    {"inside_load": 0.3, "stance_width": 0.3, "edge_to_cm": 0.9},
    {"ski_bending": True},
    {"snow": "race-track"},
    {"rtol": 1e-8, "samples": 51},
]


@pytest.mark.parametrize("mapping", SPECS, ids=lambda m: ",".join(m) or "default")
def test_build_without_the_shortest_spec_gives_the_identical_run(mapping):
    spec = RunSpec.from_mapping(mapping)
    fast = build_run(spec, shortest=False)
    full = build_run(spec)
    assert fast.setup == full.setup
    assert fast.setup.name == full.setup.name
    assert fast.solver == full.solver
    assert fast.spec == spec


#: A slope × friction grid across the existence boundary on both sides: at μ = 0.09 the
#: gentle slopes end at the lower speed limit, at μ = 0.03 the steep ones lose balance.
GRID = [{"slope": a, "mu": m} for a in (6.0, 8.0, 10.0, 14.0, 17.0, 20.0) for m in (0.03, 0.09)]
EXTRA = [{"slope": 10.0, "steering": 5.0}, {"slope": 10.0, "root": "squared"}]
SUMMARY = ("phi_max_deg", "g_max", "R_min", "mean_v", "geometric_term", "friction_term",
           "drag_term")  # fmt: skip


def _close(a: float, b: float, rel: float) -> bool:
    return math.isclose(a, b, rel_tol=rel, abs_tol=rel)


@pytest.fixture(scope="module")
def grid_setups():  # type: ignore[no-untyped-def]
    return [build_run(RunSpec.from_mapping(m), shortest=False).setup for m in GRID + EXTRA]


@pytest.fixture(scope="module")
def grid_reference(grid_setups):  # type: ignore[no-untyped-def]
    return [asymptotic_turn(s) for s in grid_setups]


def _same_as_reference(b: Any, r: Any) -> None:
    """An asymptotic turn of the batch path against the per-run analysis' one."""
    assert b.exists == r.exists
    if not r.exists:
        assert (b.reason, b.where_deg, b.message) == (r.reason, r.where_deg, r.message)
        return
    assert b.v_end is not None and r.v_end is not None and b.v_start is not None
    assert b.multiplier is not None and r.multiplier is not None and r.v_start is not None
    # cycle.py refines v* to about 1e-13 and F'(v*) by a difference of step 1e-6 v*.
    assert _close(b.v_end, r.v_end, 1e-12)
    assert _close(b.v_start, r.v_start, 1e-12)
    assert _close(b.multiplier, r.multiplier, 1e-6)
    assert b.turns_to_converge == r.turns_to_converge
    assert b.turn is not None and r.turn is not None
    for name in SUMMARY:
        assert _close(getattr(b.turn.summary, name), getattr(r.turn.summary, name), 1e-9)


@pytest.mark.slow
def test_batch_asymptotic_turns_are_the_point_by_point_ones(
    monkeypatch, grid_setups, grid_reference
):
    handed_on: list[int] = []

    def per_point(setup, **kw):  # type: ignore[no-untyped-def]
        handed_on.append(grid_setups.index(setup))
        return asymptotic_turn(setup, **kw)

    monkeypatch.setattr(cycle_batch, "asymptotic_turn", per_point)
    batch = asymptotic_turns(grid_setups)
    # Both sides of the boundary are in the grid, and every run was decided by the
    # compiled iteration or its scan, none handed on to the per-point analysis.
    assert any(r.exists for r in grid_reference) and not all(r.exists for r in grid_reference)
    assert handed_on == []
    for b, r in zip(batch, grid_reference, strict=True):
        _same_as_reference(b, r)


def test_the_table_holds_the_point_by_point_values(grid_setups, grid_reference):
    """The arrays of a study (no sampled turn) against the per-run analysis; and the same
    bits on one thread as on all cores, and for a run alone as in a chunk."""
    table = asymptotic_table(grid_setups)
    assert table.accepted.all() and table.handed_on == ()
    tight_only: list[bool] = []
    for i, r in enumerate(grid_reference):
        assert bool(table.exists[i]) == r.exists
        if not r.exists:
            assert r.reason is not None and table.reason[i] == r.reason.code
            assert math.isnan(table.v_end[i]) and math.isnan(table.g_max[i])
            continue
        assert r.v_end is not None and r.multiplier is not None and r.turn is not None
        assert table.reason[i] == 0
        assert _close(table.v_end[i], r.v_end, 1e-12)
        assert _close(table.multiplier[i], r.multiplier, 1e-6)
        assert table.turns_to_converge[i] == r.turns_to_converge
        # The orbit up to the count, the estimate's secant steps (2-4) and the orbit's
        # overshoot at the loose options; at the tight ones the multiplier's pair and the
        # turn itself, and the tight orbit where the loose one lies on the count's margin.
        n = r.turns_to_converge
        tight = table.tight_turns_integrated[i]
        assert n <= table.turns_integrated[i] - tight <= n + 8
        assert tight == 3 or 3 + n <= tight <= 3 + n + 1
        tight_only.append(tight == 3)
        for name in SUMMARY:
            assert _close(getattr(table, name)[i], getattr(r.turn.summary, name), 1e-9), name
    assert sum(tight_only) >= len(tight_only) - 1
    serial = asymptotic_table(grid_setups, parallel=False)
    alone = [asymptotic_table([s], parallel=False) for s in grid_setups[:3]]
    for name in ("exists", "reason", "v_end", "multiplier", "turns_to_converge", *SUMMARY):
        np.testing.assert_array_equal(getattr(serial, name), getattr(table, name))
        for i, one in enumerate(alone):
            np.testing.assert_array_equal(getattr(one, name)[0], getattr(table, name)[i])


def test_a_run_whose_scan_changes_sign_is_handed_to_the_per_run_analysis(
    monkeypatch, grid_setups, grid_reference
):
    """Where the compiled iteration does not settle and the scan of F(v) − v is not of one
    sign, the per-run analysis decides (here forced: every scan reported mixed)."""
    real = fp.scan_kernel

    def mixed(*args, **kw):  # type: ignore[no-untyped-def]
        f, codes, ends, signs = real(*args, **kw)
        signs[:, fp.S_SIGN_MIN], signs[:, fp.S_SIGN_MAX] = -1.0, 1.0
        return f, codes, ends, signs

    monkeypatch.setattr(fp, "scan_kernel", mixed)
    missing = [i for i, r in enumerate(grid_reference) if not r.exists]
    table = asymptotic_table(grid_setups)
    assert table.handed_on == tuple(missing)
    batch = asymptotic_turns([grid_setups[i] for i in missing])
    for b, i in zip(batch, missing, strict=True):
        _same_as_reference(b, grid_reference[i])


def test_batch_asymptotic_turns_refuse_what_the_point_analysis_refuses():
    one_turn = build_run(RunSpec.from_mapping({"turns": 1, "beta_end": 200.0})).setup
    with pytest.raises(ParameterError, match="turn_end_deg"):
        asymptotic_turns([one_turn])
    assert asymptotic_turns([]) == []


def test_a_chunk_of_asymptotic_points_gives_the_point_by_point_values():
    """Together or one by one: the same values, and invalid_point where the options make
    no run (beta_end not above beta0) or the analysis refuses the run (a single turn)."""
    specs = [
        RunSpec.from_mapping(m)
        for m in ({"slope": 10.0}, {"slope": 20.0, "mu": 0.03}, {"beta0": 170.0, "beta_end": 160.0})
    ]
    refused = RunSpec.from_mapping({"turns": 1, "beta_end": 200.0})
    for chunk in (specs, [*specs, refused]):
        together = asymptotic_points(chunk)
        for got, spec in zip(together, chunk, strict=True):
            ref = compute_point("asymptotic", spec)
            assert got.keys() == ref.keys()
            for k, x in ref.items():
                assert got[k] == pytest.approx(x, rel=1e-6, nan_ok=True), k
    assert [p["reason"] for p in together][2:] == [INVALID_POINT, INVALID_POINT]
    assert together[0]["exists"] and not together[1]["exists"]
