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
from carving.core.batch import run_one
from carving.model.reasons import Termination
from carving.model.setup import MAX_TURNS
from carving.model.spec import RunSpec


def _setup(**options: object):  # type: ignore[no-untyped-def]
    return build_run(RunSpec.from_mapping(options), shortest=False).setup


def _kernel(setup, tm, parallel=False, tolerance=CONVERGENCE_TOLERANCE):  # type: ignore[no-untyped-def]
    s = tm.solver
    runs = np.array(
        [[math.radians(setup.initial_traverse_deg), setup.initial_speed**2, tm.beta_start,
          tm.u_factor, tm.beta_end, math.radians(math.degrees(tm.beta_start))]]
    )  # fmt: skip
    return fp.asymptotic_kernel(
        np.array([tm.core_parameters]), runs, tolerance=tolerance,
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


def _orbit(setup, tm, turns, rtol, atol, h_max):  # type: ignore[no-untyped-def]
    """The run's end speeds, one turn at a time through the map, at the options given."""
    u, _code, _b, _n = run_one(tm.core_parameters, math.radians(setup.initial_traverse_deg),
                               setup.initial_speed**2, tm.beta_end, 0.0, 1, rtol, atol, h_max,
                               tm.solver.max_steps)  # fmt: skip
    v = [math.sqrt(u)]
    for _ in range(turns - 1):
        u, _code, _b, _n = run_one(tm.core_parameters, tm.beta_start, v[-1] ** 2 * tm.u_factor,
                                   tm.beta_end, 0.0, 1, rtol, atol, h_max,
                                   tm.solver.max_steps)  # fmt: skip
        v.append(math.sqrt(u))
    return np.array(v)


def test_the_count_is_the_tight_orbits_where_the_loose_orbit_is_on_the_margin():
    """The orbit is integrated at the loose options, but ``turns_to_converge`` is the
    tight orbit's: with the tolerance put between a tight and a loose orbit point, the
    two orbits count differently, and the kernel counts on the tight orbit."""
    setup = _setup(slope=10.0)
    tm = TurnMap.from_setup(setup)
    row = _kernel(setup, tm)[0][0]
    v, n = row[fp.K_V_STAR], int(row[fp.K_TURNS])
    assert row[fp.K_TIGHT] == 3  # the pair and the asymptotic turn: the count was loose
    s = tm.solver
    tight = _orbit(setup, tm, n, s.rtol, s.atol, s.max_step)
    loose = _orbit(setup, tm, n, *fp.LOOSE[fp.L_ORBIT])
    d_tight, d_loose = abs(tight[-1] - v), abs(loose[-1] - v)
    assert 0.0 < abs(d_tight - d_loose) < 1e-7 * v
    tolerance = 0.5 * (d_tight + d_loose) / v
    reference = turns_to_converge(setup, v, tolerance, s)
    assert reference == (n if d_tight < d_loose else n + 1)
    row = _kernel(setup, tm, tolerance=tolerance)[0][0]
    assert row[fp.K_OUTCOME] == fp.FOUND and row[fp.K_TURNS] == reference
    assert row[fp.K_TIGHT] >= 3 + n  # the tight orbit was integrated for the count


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
    # With the grid first at the loose options: the same outcomes and signs, and the tight
    # values at the points next to the edge (where the diagnosis reads its reason and angle).
    lf, lcodes, lbeta, lsigns = fp.scan_kernel(
        np.array([tm.core_parameters]), np.array([[tm.beta_start, tm.u_factor, tm.beta_end]]),
        v[None, :], v_cap=MAX_MAP_SPEED, max_iter=BISECT_MAXITER, rtol=s.rtol, atol=s.atol,
        h_max=s.max_step, max_steps=s.max_steps, loose=fp.LOOSE[fp.L_ORBIT],
    )  # fmt: skip
    np.testing.assert_array_equal(lcodes, codes)
    np.testing.assert_array_equal(lsigns, signs)
    edge = np.nonzero(np.diff(done))[0]
    for i in (*edge, *(edge + 1)):
        assert (lf[0, i], lbeta[0, i]) == (f[0, i], beta_end[0, i])
    assert (lf[0, done] != f[0, done]).any()  # the others are the loose turns'
    np.testing.assert_allclose(lf[0, done], f[0, done], rtol=1e-7)


@pytest.mark.parametrize(
    "options",
    [{"slope": 10.0}, {"slope": 14.0, "mu": 0.09}, {"slope": 14.0, "mu": 0.03},
     {"steering": 10.0, "root": "squared"}, {"eta": 1.3, "slope": 8.0}],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()),
)  # fmt: skip
def test_the_loose_turns_are_as_accurate_as_the_kernels_margins_assume(options):
    """What the count's margin and the estimate rely on (fixed_point.COUNT_MARGIN, CENTER):
    a loose orbit turn ends within a tenth of the margin (relative) of the tight turn, an
    estimate's turn within 1e-9, over the speeds an orbit passes near v* (±20 %, where
    the tight turns complete)."""
    setup = _setup(**options)
    tm = TurnMap.from_setup(setup)
    row = _kernel(setup, tm)[0][0]
    assert row[fp.K_OUTCOME] == fp.FOUND
    v_star = row[fp.K_V_STAR]
    s = tm.solver
    v = v_star * np.linspace(0.8, 1.2, 17)
    tight = _orbit_step(tm, v, s.rtol, s.atol, s.max_step)
    done = ~np.isnan(tight)
    assert done.sum() >= 5
    for which, bound in ((fp.L_ORBIT, 0.1 * fp.COUNT_MARGIN), (fp.L_ESTIMATE, 1e-9)):
        loose = _orbit_step(tm, v[done], *fp.LOOSE[which])
        assert np.all(np.abs(loose - tight[done]) <= bound * v_star), which
        assert np.any(loose != tight[done])  # they are other turns


def _orbit_step(tm, v, rtol, atol, h_max):  # type: ignore[no-untyped-def]
    """F(v) of each speed of ``v`` through the map, at the options given (NaN: the turn
    does not complete)."""
    out = []
    for x in v:
        u, code, _b, _n = run_one(tm.core_parameters, tm.beta_start, x**2 * tm.u_factor,
                                  tm.beta_end, 0.0, 1, rtol, atol, h_max,
                                  tm.solver.max_steps)  # fmt: skip
        out.append(math.sqrt(u) if code == Termination.COMPLETED.code else math.nan)
    return np.array(out)


@pytest.mark.parametrize(
    "options",
    [{"slope": 20.0, "mu": 0.03}, {"slope": 6.0, "mu": 0.09},
     {"slope": 40.0, "steering": 10.0, "root": "squared"}],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()),
)  # fmt: skip
def test_the_edges_bisected_coarsely_give_the_full_bisections_signs(options):
    """With the loose grid the scan decides the sign of F(v) − v at an edge from a bracket
    of relative width 1e-6 (fixed_point._edge_sign): the signs at the edges, with the
    grid's, are those of the edges bisected to the last bit, run by run."""
    setup = _setup(**options)
    tm = TurnMap.from_setup(setup)
    lo, hi = tm.end_speed_range
    hi = min(hi, MAX_MAP_SPEED)
    v = np.linspace(lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo), 12)
    s = tm.solver
    args = (np.array([tm.core_parameters]), np.array([[tm.beta_start, tm.u_factor,
            tm.beta_end]]), v[None, :])  # fmt: skip
    options_ = dict(v_cap=MAX_MAP_SPEED, max_iter=BISECT_MAXITER, rtol=s.rtol, atol=s.atol,
                    h_max=s.max_step, max_steps=s.max_steps)  # fmt: skip
    _f, codes, _b, signs = fp.scan_kernel(*args, **options_)
    done = codes[0] == Termination.COMPLETED.code
    assert done.any() and not done.all()  # there is an edge
    _lf, lcodes, _lb, lsigns = fp.scan_kernel(*args, loose=fp.LOOSE[fp.L_ORBIT], **options_)
    np.testing.assert_array_equal(lcodes, codes)
    np.testing.assert_array_equal(lsigns, signs)


def test_an_edge_whose_sign_differs_from_its_grid_neighbours_keeps_it():
    """A bracket from a speed just on one side of v* to a failing speed on the other: the
    sign of F(v) − v at the edge is not that of the speed it is bisected from, and the
    coarse bracket gives the full bisection's sign (a shortcut that took the neighbour's
    sign would not)."""
    setup = _setup(slope=14.0, mu=0.03)  # v* ≈ 0.979, turns from 0.997 up fail
    tm = TurnMap.from_setup(setup)
    v_star = _kernel(setup, tm)[0][0, fp.K_V_STAR]
    lo, hi = tm.end_speed_range
    grid = np.linspace(lo + 1e-9 * (hi - lo), min(hi, MAX_MAP_SPEED) - 1e-9 * (hi - lo), 64)
    failed = grid[tm.many(grid).codes != Termination.COMPLETED.code]
    bad = failed[np.argmin(np.abs(failed - v_star))]
    good = v_star * (1.0 - 1e-3 if bad > v_star else 1.0 + 1e-3)
    s = tm.solver
    args = (np.array([tm.core_parameters]), np.array([[tm.beta_start, tm.u_factor,
            tm.beta_end]]), np.array([[min(good, bad), max(good, bad)]]))  # fmt: skip
    options = dict(v_cap=MAX_MAP_SPEED, max_iter=BISECT_MAXITER, rtol=s.rtol, atol=s.atol,
                   h_max=s.max_step, max_steps=s.max_steps)  # fmt: skip
    signs = fp.scan_kernel(*args, **options)[3]
    loose = fp.scan_kernel(*args, loose=fp.LOOSE[fp.L_ORBIT], **options)[3]
    assert tuple(signs[0]) == (-1.0, 1.0, 1.0)  # the grid's sign and the edge's differ
    np.testing.assert_array_equal(loose, signs)
