"""The compiled fixed-point kernels (:mod:`carving.core.fixed_point`) against the turn map
of :mod:`carving.analysis.cycle` evaluated point by point.

Small on purpose: these also run with ``NUMBA_DISABLE_JIT=1`` (the core's coverage).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from carving.analysis.cycle import (
    CONVERGENCE_TOLERANCE,
    MAX_MAP_SPEED,
    TurnMap,
    _multiplier,
    turns_to_converge,
)
from carving.analysis.roots import BISECT_MAXITER
from carving.analysis.spec_build import build_run
from carving.core import fixed_point as fp
from carving.model.reasons import Termination
from carving.model.setup import MAX_TURNS
from carving.model.spec import RunSpec


def _setup(**options: object):  # type: ignore[no-untyped-def]
    return build_run(RunSpec.from_mapping(options), shortest=False).setup


def _kernel(setup, tm, parallel=False):  # type: ignore[no-untyped-def]
    s = tm.solver
    runs = np.array(
        [[math.radians(setup.initial_traverse_deg), setup.initial_speed**2, tm.beta_start,
          tm.u_factor, tm.beta_end, math.radians(math.degrees(tm.beta_start))]]
    )  # fmt: skip
    return fp.asymptotic_kernel(
        np.array([tm.core_parameters]), runs, tolerance=CONVERGENCE_TOLERANCE,
        v_cap=MAX_MAP_SPEED, xtol=1e-14, xrtol=4 * 2.220446049250313e-16, max_turns=MAX_TURNS,
        rtol=s.rtol, atol=s.atol, h_max=s.max_step, max_steps=s.max_steps, parallel=parallel,
    )  # fmt: skip


def test_the_kernel_finds_the_fixed_point_of_the_turn_map():
    setup = _setup(slope=10.0)
    tm = TurnMap.from_setup(setup)
    scalars, end, extrema = _kernel(setup, tm)
    row = scalars[0]
    assert row[fp.K_OUTCOME] == fp.FOUND
    v = row[fp.K_V_STAR]
    # F(v*) = v*, evaluated by the map itself, one turn at a time.
    assert abs(tm(v) - v) <= 1e-12 * v
    assert row[fp.K_MULTIPLIER] == pytest.approx(_multiplier(tm, v), rel=1e-6)
    assert 0.0 < abs(row[fp.K_MULTIPLIER]) < 1.0
    assert row[fp.K_TURNS] == turns_to_converge(setup, v, CONVERGENCE_TOLERANCE, tm.solver)
    # The asymptotic turn ends where it started, at v* (the map is one such turn).
    assert row[fp.K_STATUS] == Termination.COMPLETED.code
    assert math.sqrt(end[0, 0]) == pytest.approx(v, rel=1e-12)
    assert row[fp.K_BETA_END] == pytest.approx(tm.beta_end, abs=1e-12)
    r_min, tphi_max, g_max = extrema[0, 0, 1], extrema[0, 1, 1], extrema[0, 2, 1]
    assert 0.0 < r_min < 1.0 and tphi_max > 0.0 and g_max > 1.0


def test_a_run_whose_speed_keeps_growing_is_left_undecided_and_its_scan_has_one_sign():
    setup = _setup(slope=20.0, mu=0.03)  # every turn ends faster: no fixed point
    tm = TurnMap.from_setup(setup)
    scalars, end, _extrema = _kernel(setup, tm)
    assert scalars[0, fp.K_OUTCOME] == fp.UNDECIDED
    assert np.isnan(end).all()
    lo, hi = tm.end_speed_range
    v = np.linspace(lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo), 16)
    s = tm.solver
    f, codes, beta_end, signs = fp.scan_kernel(
        np.array([tm.core_parameters]), np.array([[tm.beta_start, tm.u_factor, tm.beta_end]]),
        v[None, :], v_cap=MAX_MAP_SPEED, max_iter=BISECT_MAXITER, rtol=s.rtol, atol=s.atol,
        h_max=s.max_step, max_steps=s.max_steps,
    )  # fmt: skip
    ref = tm.many(v)
    # The scan is the map's own, to the last bit.
    np.testing.assert_array_equal(codes[0], ref.codes)
    np.testing.assert_array_equal(np.degrees(beta_end[0]), ref.beta_end_deg)
    done = codes[0] == Termination.COMPLETED.code
    assert done.any() and not done.all()
    np.testing.assert_array_equal(f[0][done], ref.v_end[done])
    assert (ref.v_end[done] > v[done]).all()
    assert (signs[0, fp.S_SIGN_MIN], signs[0, fp.S_SIGN_MAX], signs[0, fp.S_CONVERGED]) == (
        1.0,
        1.0,
        1.0,
    )
