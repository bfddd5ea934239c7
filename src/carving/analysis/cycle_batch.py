"""The asymptotic turns of many runs at once: the fixed points of their turn maps, compiled.

:func:`asymptotic_turns` gives, for a sequence of runs, what
:func:`carving.analysis.cycle.asymptotic_turn` gives for each (same definitions, same
tight solver options); :func:`asymptotic_table` gives the same as arrays, the quantities
a study stores.  Both run the whole iteration of every run in compiled code, in parallel
over the runs (:func:`carving.core.fixed_point.asymptotic_kernel`):

1. the run's own orbit ``v₁, v₂ = F(v₁), …`` of the turn map F (eqs. str1, str2; the left
   turn is the mirror image of the right one, so one map serves both), until it is
   within the convergence tolerance by Aitken's extrapolation, and a secant iteration on
   ``F(v) − v`` from its last two steps to an estimate of v* within about 1e-9, both at
   loose tolerances (:data:`carving.core.fixed_point.LOOSE`: they only bring the
   iteration near v*);
2. at the tight tolerances of the per-run analysis, a pair of turns about the estimate,
   whose central difference is the multiplier ``F'(v*)`` (as the per-run analysis'
   central difference, to about 1e-8), and Newton's iteration with that slope to the
   tolerance ``|Δv| ≤ 1e-14 + 4 ε v`` of the per-run Brent refinement, whose last turn,
   within that step of v*, is the asymptotic turn itself: with the quadratures of its
   summary and the extrema of R, Φ and the g-force on its stored steps, what
   :func:`carving.model.simulate.simulate_run` computes for it;
3. ``turns_to_converge``, the same count as :func:`carving.analysis.cycle.turns_to_converge`:
   made on the loose orbit where no point of it lies within a margin of the count's
   tolerance (the margin is far wider than the loose turns' errors), else on the tight
   orbit as that function makes it.

A run whose orbit fails, whose iteration does not settle, whose fixed point is not stable
(``|F'(v*)| ≥ 1``) or is not reached is scanned as :func:`carving.analysis.cycle.fixed_points`
scans it (the same grid and the signs at the same edges, in compiled code,
:func:`carving.core.fixed_point.scan_kernel`): when ``F(v) − v`` has one sign over the
scan, or no turn completes, the map has no fixed point and the reason is
:func:`carving.analysis.cycle`'s own diagnosis of that scan.  Only a run whose scan changes
sign is handed to :func:`carving.analysis.cycle.asymptotic_turn` itself.  So every result
is that function's, to its tolerance; ``fixed_points`` holds just the asymptotic one where
the iteration found it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from carving.analysis.cycle import (
    CONVERGENCE_TOLERANCE,
    MAX_MAP_SPEED,
    AsymptoticTurn,
    FixedPoint,
    MapScan,
    TurnMap,
    _diagnose,
    _found_message,
    _prepare,
    _the_turn,
    asymptotic_turn,
)
from carving.analysis.roots import BISECT_MAXITER
from carving.core import fixed_point as fp
from carving.core.events import COMPLETED
from carving.core.schedule import stack_parameter_rows
from carving.core.system import P_TAN_ALPHA, Q_DRAG, Q_FRICTION, Q_V
from carving.model.errors import ParameterError
from carving.model.reasons import Termination
from carving.model.setup import MAX_TURNS, RunSetup

#: Absolute and relative step below which the secant iteration has converged (those of
#: the per-run Brent refinement, :func:`carving.analysis.roots.brentq`).
XTOL, RTOL = 1e-14, 4.0 * 2.220446049250313e-16
#: Speeds in the scan of a run the iteration did not settle (that of ``asymptotic_turn``).
SCAN_GRID = 64


@dataclass(frozen=True, eq=False)
class AsymptoticTable:
    """The asymptotic turns of n runs as arrays (NaN where a quantity does not exist).

    Attributes
    ----------
    accepted : ndarray of bool
        False for a run :func:`carving.analysis.cycle.asymptotic_turn` refuses (β_fin ≥ 180°);
        its other entries are missing.
    exists : ndarray of bool
        The asymptotic turn exists.
    reason : ndarray of int
        A termination code: what ends the runs where there is none (0 where there is one).
    v_end, v_start : ndarray
        End speed v* and start speed v* cos Δβ of the asymptotic turn [V_sc].
    multiplier : ndarray
        F'(v*).
    turns_to_converge : ndarray
        Turns the run needs to end within the tolerance of v* (NaN: it never does).
    phi_max_deg, g_max, R_min, mean_v, geometric_term, friction_term, drag_term : ndarray
        The summary of the asymptotic turn (:class:`carving.model.results.TurnSummary`).
    turns_integrated : ndarray
        Turns integrated for each run by the compiled iteration (its cost; 0 where the run
        was handed to the per-run analysis).
    tight_turns_integrated : ndarray
        Of those, the turns at the tight tolerances (the others are the orbit's and the
        estimate's, :data:`carving.core.fixed_point.LOOSE`).
    handed_on : tuple of int
        The runs handed to :func:`carving.analysis.cycle.asymptotic_turn`.
    """

    accepted: np.ndarray
    exists: np.ndarray
    reason: np.ndarray
    v_end: np.ndarray
    v_start: np.ndarray
    multiplier: np.ndarray
    turns_to_converge: np.ndarray
    phi_max_deg: np.ndarray
    g_max: np.ndarray
    R_min: np.ndarray
    mean_v: np.ndarray
    geometric_term: np.ndarray
    friction_term: np.ndarray
    drag_term: np.ndarray
    turns_integrated: np.ndarray
    tight_turns_integrated: np.ndarray
    handed_on: tuple[int, ...] = field(default=())

    #: The summary quantities, in :class:`carving.model.results.TurnSummary`'s names.
    SUMMARY = ("phi_max_deg", "g_max", "R_min", "mean_v", "geometric_term", "friction_term",
               "drag_term")  # fmt: skip


@dataclass(frozen=True, eq=False)
class _Solved:
    """The compiled iteration's results and the decisions about the other runs."""

    maps: list[TurnMap]
    rows: np.ndarray  # index into setups of each accepted run
    tolerance: float
    scalars: np.ndarray
    ends: np.ndarray
    extrema: np.ndarray
    params: np.ndarray
    missing: dict[int, AsymptoticTurn]  # decided by the scan: no fixed point
    handed_on: list[int]


class _Solver(NamedTuple):
    """The solver options of the maps, as the kernels take them."""

    rtol: float
    atol: float
    h_max: float
    max_steps: int


def _solver_args(maps: list[TurnMap]) -> _Solver:
    s = maps[0].solver
    return _Solver(s.rtol, s.atol, s.max_step, s.max_steps)


def _solve(
    setups: Sequence[RunSetup], tolerance: float, *, refuse: bool, parallel: bool
) -> _Solved:
    """Prepare every run (refusing as ``asymptotic_turn`` does, or skipping the refused),
    run the compiled iteration, and decide the runs it did not settle."""
    maps: list[TurnMap] = []
    rows: list[int] = []
    tol = tolerance
    for i, s in enumerate(setups):
        try:
            tm, tol = _prepare(s, tolerance, None)
        except ParameterError:
            if refuse:
                raise
            continue
        maps.append(tm)
        rows.append(i)
    n = len(maps)
    empty = np.empty((0, 0))
    if n == 0:
        return _Solved(maps, np.array(rows, dtype=np.int64), tol, empty, empty, empty, empty,
                       {}, [])  # fmt: skip
    params = stack_parameter_rows([m.core_parameters for m in maps])
    # As the per-run analysis builds them, to the last bit: the first turn from the
    # setup's state, the asymptotic turn from the start angle through degrees (a
    # RunSetup's initial traverse angle).  One array from the rows' floats at the end.
    runs = np.array(
        [
            (
                math.radians(setups[i].initial_traverse_deg),
                setups[i].initial_speed ** 2,
                m.beta_start,
                m.u_factor,
                m.beta_end,
                math.radians(math.degrees(m.beta_start)),
            )
            for i, m in zip(rows, maps, strict=True)
        ],
        dtype=np.float64,
    )
    assert runs.shape == (n, fp.N_RUN_COLUMNS)
    solver = _solver_args(maps)
    scalars, ends, extrema = fp.asymptotic_kernel(
        params, runs, tolerance=tol, v_cap=MAX_MAP_SPEED, xtol=XTOL, xrtol=RTOL,
        max_turns=MAX_TURNS, parallel=parallel, rtol=solver.rtol, atol=solver.atol,
        h_max=solver.h_max, max_steps=solver.max_steps,
    )  # fmt: skip
    undecided = np.nonzero(scalars[:, fp.K_OUTCOME] != fp.FOUND)[0]
    missing, handed_on = _decide(setups, rows, maps, params, undecided, tol, parallel)
    return _Solved(maps, np.array(rows, dtype=np.int64), tol, scalars, ends, extrema, params,
                   missing, handed_on)  # fmt: skip


def _decide(
    setups: Sequence[RunSetup],
    rows: list[int],
    maps: list[TurnMap],
    params: np.ndarray,
    undecided: np.ndarray,
    tolerance: float,
    parallel: bool,
) -> tuple[dict[int, AsymptoticTurn], list[int]]:
    """Scan the maps of the runs ``undecided`` (positions among the accepted): those
    without a fixed point get their reason; the others are to be handed on."""
    missing: dict[int, AsymptoticTurn] = {}
    handed_on: list[int] = []
    grids: list[tuple[int, np.ndarray]] = []
    for k in undecided:
        lo, hi = maps[k].end_speed_range
        hi = min(hi, MAX_MAP_SPEED)  # as fixed_points scans it
        if not hi > lo:
            e = np.empty(0)
            scan = MapScan(e, e, np.empty(0, dtype=int), e)
            why = _diagnose(setups[rows[k]], maps[k], [], scan)
            missing[int(k)] = AsymptoticTurn.missing(why, tolerance)
            continue
        grids.append((int(k), np.linspace(lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo), SCAN_GRID)))
    if not grids:
        return missing, handed_on
    ks = np.array([k for k, _v in grids])
    v = np.array([g for _k, g in grids])
    links = np.array([(maps[k].beta_start, maps[k].u_factor, maps[k].beta_end) for k in ks])
    solver = _solver_args(maps)
    f, codes, beta_end, signs = fp.scan_kernel(
        np.ascontiguousarray(params[ks]), links, v, v_cap=MAX_MAP_SPEED,
        max_iter=BISECT_MAXITER, parallel=parallel, rtol=solver.rtol, atol=solver.atol,
        h_max=solver.h_max, max_steps=solver.max_steps, loose=fp.LOOSE[fp.L_ORBIT],
    )  # fmt: skip
    for j, k in enumerate(ks):
        lo_sign, hi_sign = signs[j, fp.S_SIGN_MIN], signs[j, fp.S_SIGN_MAX]
        done = codes[j] == COMPLETED
        one_sign = lo_sign == hi_sign and lo_sign != 0.0
        if signs[j, fp.S_CONVERGED] != 1.0 or (done.any() and not one_sign):
            handed_on.append(int(k))
            continue
        scan = MapScan(v[j], f[j], codes[j], np.degrees(beta_end[j]),
                       int(lo_sign) if done.any() else 0)  # fmt: skip
        why = _diagnose(setups[rows[k]], maps[k], [], scan)
        missing[int(k)] = AsymptoticTurn.missing(why, tolerance)
    return missing, handed_on


def accepts(setup: RunSetup) -> bool:
    """True when :func:`asymptotic_turns` (and :func:`carving.analysis.cycle.asymptotic_turn`)
    take the run ``setup`` (linked turns ending before 180°)."""
    try:
        _prepare(setup, CONVERGENCE_TOLERANCE, None)
    except ParameterError:
        return False
    return True


def asymptotic_turns(
    setups: Sequence[RunSetup],
    *,
    tolerance: float = CONVERGENCE_TOLERANCE,
    with_turn: bool = True,
    parallel: bool = True,
) -> list[AsymptoticTurn]:
    """The asymptotic turn of each run of ``setups``, computed together in parallel.

    Parameters
    ----------
    setups : sequence of RunSetup
        The runs (each as for :func:`carving.analysis.cycle.asymptotic_turn`: β_fin < 180°).
    tolerance : float
        Relative tolerance of ``turns_to_converge``, in (0, 0.5).
    with_turn : bool
        Also simulate each asymptotic turn with samples and summary.
    parallel : bool
        Use the cores (False: one thread, e.g. in a worker of a process pool).

    Returns
    -------
    list of AsymptoticTurn
        One per run, in order: what ``asymptotic_turn(setup, tolerance=tolerance,
        with_turn=with_turn)`` gives, to its tolerance.

    Raises
    ------
    ParameterError
        For a run :func:`carving.analysis.cycle.asymptotic_turn` refuses (the first one).
    """
    solved = _solve(setups, tolerance, refuse=True, parallel=parallel)
    out: list[AsymptoticTurn] = []
    for k, tm in enumerate(solved.maps):
        setup = setups[k]
        if k in solved.missing:
            out.append(solved.missing[k])
            continue
        if k in solved.handed_on:
            out.append(asymptotic_turn(setup, tolerance=solved.tolerance, with_turn=with_turn))
            continue
        row = solved.scalars[k]
        best = FixedPoint(float(row[fp.K_V_STAR]), float(row[fp.K_MULTIPLIER]))
        n_k = int(row[fp.K_TURNS])
        out.append(
            AsymptoticTurn(
                exists=True,
                v_end=best.v_end,
                v_start=tm.start_speed(best.v_end),
                multiplier=best.multiplier,
                turns_to_converge=n_k,
                tolerance=solved.tolerance,
                reason=None,
                where_deg=None,
                message=_found_message(setup, best, n_k, solved.tolerance, True),
                fixed_points=(best,),
                turn=_the_turn(setup, tm, best) if with_turn else None,
            )
        )
    return out


def asymptotic_table(
    setups: Sequence[RunSetup],
    *,
    tolerance: float = CONVERGENCE_TOLERANCE,
    parallel: bool = True,
) -> AsymptoticTable:
    """The asymptotic turns of ``setups`` as arrays: existence, reason, v*, multiplier,
    turns to converge and the summary of the turn, with no sampled turn.

    The same numbers as :func:`asymptotic_turns` (and, to its tolerance,
    :func:`carving.analysis.cycle.asymptotic_turn`); a run that analysis refuses is not
    ``accepted`` (instead of raising).  The summary of a found turn is computed from its
    quadratures and stored steps as :func:`carving.model.simulate.simulate_run` computes
    it (means over β are the quadratures over the β-span; the geometric term is
    ``tan α (cos β₀ − cos β₁) / (β₁ − β₀)``, eq. s5).
    """
    solved = _solve(setups, tolerance, refuse=False, parallel=parallel)
    n = len(setups)
    table = _empty_table(n)
    rows = solved.rows
    table.accepted[rows] = True
    if rows.size == 0:
        return table
    sc = solved.scalars
    found = sc[:, fp.K_OUTCOME] == fp.FOUND
    at = rows[found]
    star = sc[found, fp.K_V_STAR]
    table.exists[at] = True
    table.reason[at] = Termination.COMPLETED.code
    table.v_end[at] = star
    table.v_start[at] = star * np.sqrt(np.array([m.u_factor for m in solved.maps]))[found]
    table.multiplier[at] = sc[found, fp.K_MULTIPLIER]
    table.turns_to_converge[at] = sc[found, fp.K_TURNS]
    table.turns_integrated[rows] = sc[:, fp.K_INTEGRATED]
    table.tight_turns_integrated[rows] = sc[:, fp.K_TIGHT]
    b0, b1 = sc[found, fp.K_BETA_START], sc[found, fp.K_BETA_END]
    span = b1 - b0
    end = solved.ends[found]
    ext = solved.extrema[found]
    table.R_min[at] = ext[:, 0, 1]
    table.phi_max_deg[at] = np.degrees(np.arctan(ext[:, 1, 1]))
    table.g_max[at] = ext[:, 2, 1]
    table.mean_v[at] = end[:, Q_V] / span
    table.friction_term[at] = end[:, Q_FRICTION] / span
    table.drag_term[at] = end[:, Q_DRAG] / span
    tan_alpha = solved.params[found, P_TAN_ALPHA]
    table.geometric_term[at] = tan_alpha * (np.cos(b0) - np.cos(b1)) / span
    for k, a in solved.missing.items():
        i = int(rows[k])
        table.reason[i] = (a.reason or Termination.COMPLETED).code
    for k in solved.handed_on:
        i = int(rows[k])
        table.turns_integrated[i] = 0
        table.tight_turns_integrated[i] = 0
        _fill(table, i, asymptotic_turn(setups[i], tolerance=solved.tolerance))
    return _with_handed_on(table, tuple(int(rows[k]) for k in solved.handed_on))


def _empty_table(n: int) -> AsymptoticTable:
    def nan() -> np.ndarray:
        return np.full(n, np.nan)

    return AsymptoticTable(
        accepted=np.zeros(n, dtype=bool),
        exists=np.zeros(n, dtype=bool),
        reason=np.zeros(n, dtype=np.int64),
        v_end=nan(),
        v_start=nan(),
        multiplier=nan(),
        turns_to_converge=nan(),
        phi_max_deg=nan(),
        g_max=nan(),
        R_min=nan(),
        mean_v=nan(),
        geometric_term=nan(),
        friction_term=nan(),
        drag_term=nan(),
        turns_integrated=np.zeros(n),
        tight_turns_integrated=np.zeros(n),
    )


def _fill(table: AsymptoticTable, i: int, a: AsymptoticTurn) -> None:
    """Row i of ``table`` from the per-run analysis' result."""
    if not a.exists or a.turn is None or a.v_end is None:
        table.reason[i] = (a.reason or Termination.COMPLETED).code
        return
    table.exists[i] = True
    table.reason[i] = Termination.COMPLETED.code
    table.v_end[i] = a.v_end
    table.v_start[i] = math.nan if a.v_start is None else a.v_start
    table.multiplier[i] = math.nan if a.multiplier is None else a.multiplier
    n = a.turns_to_converge
    table.turns_to_converge[i] = math.nan if n is None else n
    for name in AsymptoticTable.SUMMARY:
        getattr(table, name)[i] = getattr(a.turn.summary, name)


def _with_handed_on(table: AsymptoticTable, handed_on: tuple[int, ...]) -> AsymptoticTable:
    return replace(table, handed_on=handed_on)
