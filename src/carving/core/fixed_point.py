"""The fixed points of many turn maps, compiled: the asymptotic turns of many runs at once.

The turn map of a run, ``F: v_fin ↦ v_fin'``, is one turn from ``β_start`` with
``u = v_fin² cos² Δβ`` to ``β_fin`` (eqs. str1, str2; :func:`carving.core.batch.run_one`
with one turn, exactly as ``carving.analysis.cycle.TurnMap.evaluate`` calls it).  For
each run, :func:`asymptotic_kernel` does in compiled code what
``carving.analysis.cycle_batch`` needs of it, with no Python between the turns.  Only
the turns that fix v* and F'(v*) are integrated at the analysis' tight tolerances (the
``rtol``, ``atol``, ``h_max`` given); the turns that only need to tell whether a speed is
within the convergence tolerance (1e-3) of v*, or bring the iteration near v*, are
integrated at the looser :data:`LOOSE` options (about a third of the cost of a tight turn):

1. the run's own orbit ``v₁, v₂ = F(v₁), …`` from its initial state, at the orbit's
   options, until Aitken's extrapolation of its last three points says it is within the
   convergence tolerance (at most :data:`ORBIT_CAP` points);
2. an estimate of v* by a secant iteration on ``F(v) − v`` from the orbit's last two
   steps, at the estimate's options, to a step of :data:`ESTIMATE_STEP` (relative);
3. the tight pair ``F(v_e ± h)`` about the estimate v_e, ``h = PAIR_STEP v_e``: their
   central difference is the multiplier ``F'`` (about v_e, which is within
   :data:`CENTER` of v*; else it is taken about v* itself, as the per-run analysis takes
   it, with step ``1e-6 max(v*, 1e-3)``), and their mean is ``F(v_e)`` to ``O(h²)``;
4. Newton's iteration on ``F(v) − v`` with that slope, from v_e, each step one tight turn
   from ``v cos Δβ`` with the quadratures of the summary and its stored steps, to a step
   ``|Δv| ≤ xtol + xrtol |v|`` (that last step is not evaluated: v* is where it lands,
   and the last turn integrated, within that step of v*, is the asymptotic turn); the
   extrema of R, tan Φ and the g-force on its steps (:func:`carving.core.sampling.extremum`,
   as a sampled run computes them);
5. ``turns_to_converge``: the first point of the orbit (continued if needed, to at most
   ``max_turns`` turns) within ``tolerance`` of v*.  The count is the per-run analysis'
   count on the tight orbit: a loose orbit point differs from the tight one by far less
   than the margin of :data:`COUNT_MARGIN`, so only where a point up to the count lies
   within that margin of the tolerance, or the loose orbit fails, is the orbit integrated
   again at the tight options and counted as the per-run analysis counts it.

:func:`scan_kernel` is the scan of the map over a grid of end speeds, with the edges of
the runs of completed turns located by bisection (the midpoints of
:func:`scipy.optimize.bisect`, so the edges are those of
``carving.analysis.roots.bisect_boundary``), and the signs of ``F(v) − v`` there: what
decides cheaply that a run has no fixed point at all.  Its grid is integrated at the
loose options first, and again at the tight ones where a point decides the scan (next
to an edge, or with ``F(v) − v`` near 0).  An edge is bisected at the tight options to
a bracket of relative width :data:`EDGE_WIDTH` first; where ``F(v) − v`` keeps its sign
across it by a wide margin, that is the sign at the edge, else the edge is bisected on
to the last bit as the per-run analysis bisects it.
So the outcomes, the grid's signs and the points the per-run diagnosis reads its reason
and angle from are the per-run analysis' own; an edge's sign is too wherever ``F(v) − v``
does not cross zero within the last relative 1e-6 of the edge's bracket against the
margin :data:`EDGE_SIGN_MARGIN` (a sign that turned there would be missed).

Every run is independent of the others, so the results do not depend on how the runs
are split over threads, processes or chunks.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.batch import run_in
from carving.core.borrowed import borrowed
from carving.core.events import COMPLETED
from carving.core.jit import internal, jit, jit_parallel
from carving.core.jit import lazy_numba as numba  # numba only when used
from carving.core.sampling import MAX_G_FORCE, MAX_TAN_PHI, MIN_RADIUS, extremum
from carving.core.system import N_FULL, N_STATE, S_U
from carving.core.turn import integrate_turn_in, turn_work

#: Outcome of a run in :func:`asymptotic_kernel`: a stable fixed point that its orbit
#: reaches was found.
FOUND = 0
#: The iteration found none (the orbit fails, the secant does not settle, the fixed point
#: is unstable or not reached): the caller decides with the full scan of the map.
UNDECIDED = 1

#: Most orbit points followed before the secant iteration starts (a run that settles
#: slowly is counted by continuing its orbit afterwards; one that never settles is
#: given up early, for the scan).
ORBIT_CAP = 16
#: Most secant steps on F(v) − v (from the orbit it settles in 2–4; a run that does not
#: settle in these is scanned).
MAX_SECANT_STEPS = 12
#: Most Newton steps from the estimate (one or two: the estimate is within about 1e-9).
MAX_NEWTON_STEPS = 4
#: Relative step of the central difference of F'(v*) about v* (that of the per-run analysis).
DIFFERENCE_STEP = 1e-6
#: Relative step at which the estimating secant (step 2) stops.
ESTIMATE_STEP = 1e-8
#: Relative half-width h / v_e of the tight pair (step 3): small enough that their mean
#: is F(v_e) to well below the final step (|F''| h² / 2), large enough that their
#: difference quotient is F' to about 1e-9 (the tight turns agree to about 1e-16).
PAIR_STEP = 3e-8
#: Largest |v_e − v*| / v* at which the pair's difference quotient is the multiplier
#: (it is F' at v_e: it differs from F'(v*) by about |F''| |v_e − v*|).
CENTER = 1e-8
#: Relative |F(v) − v| / v below which the sign of a loose grid point of the scan is
#: taken from a tight turn (the loose turns' end speeds differ by about 1e-8).
SIGN_MARGIN = 1e-5
#: Relative width of the bracket to which an edge of the scan is bisected before the sign
#: of F(v) − v at it is decided (:func:`_edge_sign`; about 14 turns from neighbouring grid
#: speeds, where bisecting to the last bit takes about 46).
EDGE_WIDTH = 1e-6
#: How much larger than its change over one bracket's width ``|F(v) − v|`` must be at the
#: inner end of the bracket for its sign to be the edge's (:func:`_edge_sign`).
EDGE_SIGN_MARGIN = 100.0
#: The loose orbit's points differ from the tight orbit's by the errors of its turns
#: (about 1e-8 each, relative), which the map carries on shrunk by |F'| each turn: by
#: about 1e-8 / (1 − |F'(v*)|) in all.  Where a loose point up to the count lies within
#: ``COUNT_MARGIN / (1 − |F'(v*)|)`` (relative to v*) of the count's tolerance, the count
#: is made on the tight orbit.  Over the 390 runs with an asymptotic turn of the sweep
#: benchmark's grid (benchmarks/sweep.py, 400 points) the largest difference was 3.6e-8
#: at |F'| ≤ 0.81, 1/150 of the margin there.
COUNT_MARGIN = 1e-6

# Rows of :data:`LOOSE` (the ``loose`` argument of :func:`asymptotic_kernel`) and the
# columns of every row of solver options.
L_ORBIT = 0  #: the orbit (steps 1 and 5)
L_ESTIMATE = 1  #: the estimating secant (step 2)
O_RTOL, O_ATOL, O_H_MAX = 0, 1, 2
#: The loose solver options: rtol, atol and the largest step [rad].  The orbit's turns
#: differ from the tight ones by at most about 4e-8 (relative) and cost about 0.3 of one;
#: the estimate's are accurate to about 4e-10, so that v_e is within about 1e-9 of v*.
#: Each atol is a tenth of its rtol: the speed's error is the rtol's (u = v² is of order
#: 0.1–1 V_sc²), and a smaller atol only makes the controller resolve x, y and t (which
#: start at 0 and do not enter the map) more finely: with atol = rtol / 100 the turns took
#: 15 % (orbit) and 11 % (estimate) more right-hand sides for the same end speeds
#: (benchmarks/fixed_point.py's grid, the largest differences from the tight turns 2.6e-8
#: and 3.6e-10; tests/test_fixed_point.py bounds them).
LOOSE = np.array([[1e-6, 1e-7, math.radians(45.0)], [1e-8, 1e-9, math.radians(45.0)]])

# Columns of the per-run scalars returned by :func:`asymptotic_kernel`.
K_OUTCOME = 0  #: FOUND or UNDECIDED
K_V_STAR = 1  #: v* [V_sc]
K_MULTIPLIER = 2  #: F'(v*)
K_TURNS = 3  #: turns_to_converge
K_BETA_START = 4  #: where the asymptotic turn starts [rad]
K_BETA_END = 5  #: where it ends [rad]
K_STATUS = 6  #: its termination code
K_INTEGRATED = 7  #: turns integrated for the run (the cost)
K_TIGHT = 8  #: of which at the tight options
N_SCALARS = 9

# Columns of the per-run results of :func:`scan_kernel`.
S_SIGN_MIN = 0  #: smallest sign of F(v) − v over the candidates (grid and edges)
S_SIGN_MAX = 1  #: largest sign (both 0 when no turn completes)
S_CONVERGED = 2  #: 1 when every edge bisection converged
N_SCAN = 3

# Columns of the ``runs`` argument of :func:`asymptotic_kernel`.
R_BETA_INI = 0  #: where the run's first turn starts [rad]
R_U_INI = 1  #: its squared initial speed [V_sc²]
R_BETA_START = 2  #: where every later turn starts, π − β_fin + Δβ [rad]
R_U_FACTOR = 3  #: u_start / u_fin = cos² Δβ
R_BETA_END = 4  #: β_fin [rad]
R_BETA_TURN = 5  #: where the asymptotic turn is integrated from [rad] (β_start)
N_RUN_COLUMNS = 6


@internal
def work_set() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arrays one turn of the map is integrated in: its state (``N_STATE``) and the
    work arrays of :func:`carving.core.turn.turn_work`.  A kernel allocates them once and
    integrates every turn of its maps in them (:func:`carving.core.batch.run_in`), instead
    of allocating them anew for each turn (:func:`carving.core.batch.run_one`): the same
    turns, to the last bit, without the allocations."""
    work, marg = turn_work(N_STATE)
    return np.empty(N_STATE), work, marg


@internal
def borrowed_set(
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arrays of a work set as views that compiled code does not reference-count
    (:func:`carving.core.borrowed.borrowed`; the caller holds the work set)."""
    y, work, marg = ws
    return borrowed(y), borrowed(work), borrowed(marg)


@internal
def run_work() -> tuple[
    tuple[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray
]:
    """The arrays :func:`_one_run` works in: the work set of the map's turns
    (:func:`work_set`), that of the asymptotic turn with its quadratures (state of
    ``N_FULL``) and the orbit.  Every entry is written before it is read, so one set
    serves any number of runs in turn (the serial kernel allocates one for all)."""
    work, marg = turn_work(N_FULL)
    return work_set(), (np.empty(N_FULL), work, marg), np.empty(ORBIT_CAP)


@internal
def _turn(
    p: np.ndarray,
    beta_ini: float,
    u_ini: float,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[float, int, float, int]:
    """One turn from (β_ini, u_ini) to ``beta_end`` in the work set ``ws``: what
    :func:`carving.core.batch.run_one` returns for one turn."""
    y, work, marg = ws
    return run_in(p, beta_ini, u_ini, beta_end, 0.0, 1, rtol, atol, h_max, max_steps, y, work,
                  marg)  # fmt: skip


@internal
def map_value(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    v: float,
    v_cap: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> float:
    """F(v) [V_sc]: NaN when the next turn does not complete or v is outside [0, v_cap]."""
    if not (v >= 0.0 and v <= v_cap):
        return math.nan
    u, code, _beta, _n = _turn(p, beta_start, v * v * u_factor, beta_end, rtol, atol, h_max,
                               max_steps, ws)  # fmt: skip
    if code != COMPLETED:
        return math.nan
    return math.sqrt(max(u, 0.0))


@internal
def _next(
    p: np.ndarray,
    r: np.ndarray,
    v: float,
    v_cap: float,
    o: np.ndarray,
    max_steps: int,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> float:
    """F(v) of the run ``r`` (a row of ``runs``) at the solver options ``o``."""
    return map_value(p, r[R_BETA_START], r[R_U_FACTOR], r[R_BETA_END], v, v_cap, o[O_RTOL],
                     o[O_ATOL], o[O_H_MAX], max_steps, ws)  # fmt: skip


@internal
def _spent(scalars: np.ndarray, turns: int, tight: int) -> None:
    """Count ``turns`` more turns integrated for a run, ``tight`` of them tight."""
    scalars[K_INTEGRATED] += turns
    scalars[K_TIGHT] += tight


@internal
def _aitken_close(x0: float, x1: float, x2: float, tolerance: float) -> bool:
    """True when Aitken's extrapolation of three orbit points puts the last within
    tolerance of the limit (or the orbit has stopped moving)."""
    d1 = x2 - x1
    dd = d1 - (x1 - x0)
    if d1 == 0.0:
        return True
    if dd == 0.0:
        return False
    limit = x2 - d1 * d1 / dd
    return abs(x2 - limit) <= tolerance * abs(limit)


@internal
def _orbit(
    p: np.ndarray,
    r: np.ndarray,
    tolerance: float,
    v_cap: float,
    o: np.ndarray,
    max_steps: int,
    orbit: np.ndarray,
    scalars: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> int:
    """Step 1 at the options ``o``: the orbit into ``orbit`` until Aitken's extrapolation
    puts it within ``tolerance``; its number of points (0 when a turn fails)."""
    u, code, _b, _n = _turn(p, r[R_BETA_INI], r[R_U_INI], r[R_BETA_END], o[O_RTOL], o[O_ATOL],
                            o[O_H_MAX], max_steps, ws)  # fmt: skip
    _spent(scalars, 1, 0)
    if code != COMPLETED:
        return 0
    orbit[0] = math.sqrt(max(u, 0.0))
    n = 1
    while n < ORBIT_CAP:
        nxt = _next(p, r, min(orbit[n - 1], v_cap), v_cap, o, max_steps, ws)
        _spent(scalars, 1, 0)
        if math.isnan(nxt):
            return 0
        orbit[n] = nxt
        n += 1
        if n >= 3 and _aitken_close(orbit[n - 3], orbit[n - 2], orbit[n - 1], tolerance):
            break
    return n


@internal
def _estimate(
    p: np.ndarray,
    r: np.ndarray,
    orbit: np.ndarray,
    n: int,
    v_cap: float,
    o: np.ndarray,
    max_steps: int,
    scalars: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> float:
    """Step 2 at the options ``o``: the secant on g(v) = F(v) − v from the orbit's last
    two steps to a step of :data:`ESTIMATE_STEP` (NaN when it does not settle)."""
    x0, x1 = orbit[n - 3], orbit[n - 2]
    g0, g1 = orbit[n - 2] - orbit[n - 3], orbit[n - 1] - orbit[n - 2]
    for _ in range(MAX_SECANT_STEPS):
        if g1 == 0.0:
            return x1
        x2 = x1 - g1 * (x1 - x0) / (g1 - g0)
        if abs(x2 - x1) <= ESTIMATE_STEP * abs(x2):
            return x2
        g2 = _next(p, r, x2, v_cap, o, max_steps, ws) - x2
        _spent(scalars, 1, 0)
        if not math.isfinite(g2):
            break
        x0, g0 = x1, g1
        x1, g1 = x2, g2
    return math.nan


@internal
def _multiplier_at(
    p: np.ndarray,
    r: np.ndarray,
    star: float,
    f_star: float,
    v_cap: float,
    tight: np.ndarray,
    max_steps: int,
    scalars: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> float:
    """F'(v*) by the per-run analysis' central difference about v* (one-sided where a
    neighbour's turn does not complete; NaN where neither does)."""
    h = DIFFERENCE_STEP * max(star, 1e-3)
    fp = _next(p, r, star + h, v_cap, tight, max_steps, ws)
    fm = _next(p, r, max(star - h, 0.0), v_cap, tight, max_steps, ws)
    _spent(scalars, 2, 2)
    if not math.isnan(fp) and not math.isnan(fm):
        return (fp - fm) / (2.0 * h)
    if not math.isnan(fp):
        return (fp - f_star) / h
    if not math.isnan(fm):
        return (f_star - fm) / h
    return math.nan


@internal
def _tight_count(
    p: np.ndarray,
    r: np.ndarray,
    star: float,
    tolerance: float,
    v_cap: float,
    max_turns: int,
    tight: np.ndarray,
    max_steps: int,
    scalars: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> int:
    """``turns_to_converge`` on the tight orbit, as the per-run analysis counts it (0: the
    run fails first or needs more than ``max_turns``)."""
    u, code, _b, _n = _turn(p, r[R_BETA_INI], r[R_U_INI], r[R_BETA_END], tight[O_RTOL],
                            tight[O_ATOL], tight[O_H_MAX], max_steps, ws)  # fmt: skip
    _spent(scalars, 1, 1)
    if code != COMPLETED:
        return 0
    v = math.sqrt(u)
    for k in range(1, max_turns + 1):
        if abs(v - star) <= tolerance * star:
            return k
        v = _next(p, r, min(v, v_cap), v_cap, tight, max_steps, ws)
        _spent(scalars, 1, 1)
        if math.isnan(v):
            return 0
    return 0


@internal
def _count(
    p: np.ndarray,
    r: np.ndarray,
    orbit: np.ndarray,
    n: int,
    star: float,
    tolerance: float,
    margin: float,
    v_cap: float,
    max_turns: int,
    o: np.ndarray,
    tight: np.ndarray,
    max_steps: int,
    scalars: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> int:
    """Step 5: ``turns_to_converge`` on the loose orbit (continued at the options ``o``),
    or on the tight one where a point up to the count is within ``margin`` (relative) of
    the tolerance or the loose orbit fails (0: the run does not converge)."""
    v = orbit[0]
    for k in range(max_turns):
        if k >= n:
            v = _next(p, r, min(v, v_cap), v_cap, o, max_steps, ws)
            _spent(scalars, 1, 0)
            if math.isnan(v):
                return _tight_count(p, r, star, tolerance, v_cap, max_turns, tight,
                                    max_steps, scalars, ws)  # fmt: skip
        else:
            v = orbit[k]
        d = abs(v - star)
        if abs(d - tolerance * star) <= margin * star:
            return _tight_count(p, r, star, tolerance, v_cap, max_turns, tight, max_steps,
                                scalars, ws)  # fmt: skip
        if d <= tolerance * star:
            return k + 1
    return 0


@internal
def _one_run(
    p: np.ndarray,
    r: np.ndarray,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    tight: np.ndarray,
    loose: np.ndarray,
    max_steps: int,
    scalars: np.ndarray,
    end_state: np.ndarray,
    extrema: np.ndarray,
    work: tuple[
        tuple[np.ndarray, np.ndarray, np.ndarray],
        tuple[np.ndarray, np.ndarray, np.ndarray],
        np.ndarray,
    ],
) -> None:
    """The asymptotic turn of the run ``r`` (module docstring, steps 1–5), into the
    outputs, in the arrays ``work`` (:func:`run_work`)."""
    # The caller holds every array for the call: views without reference counts (numba's
    # counts are atomic operations, a few thousand a run on the arrays it hands down, and
    # the threads of the parallel loop would contend for the counts of the shared arrays).
    p = borrowed(p)
    r = borrowed(r)
    tight = borrowed(tight)
    loose = borrowed(loose)
    scalars = borrowed(scalars)
    end_state = borrowed(end_state)
    extrema = borrowed(extrema)
    map_work, full_work, orbit = work
    ws = borrowed_set(map_work)
    y, turn_w, turn_marg = borrowed_set(full_work)
    orbit = borrowed(orbit)
    scalars[K_OUTCOME] = UNDECIDED
    scalars[K_INTEGRATED] = 0.0
    scalars[K_TIGHT] = 0.0
    n = _orbit(p, r, tolerance, v_cap, loose[L_ORBIT], max_steps, orbit, scalars, ws)
    if n == 0:
        return
    est = _estimate(p, r, orbit, n, v_cap, loose[L_ESTIMATE], max_steps, scalars, ws)
    if not (est > 0.0 and est <= v_cap):  # also NaN: not settled
        return
    # 3. The tight pair about the estimate: the slope and F(v_e) to O(h²).
    h = PAIR_STEP * est
    fa = _next(p, r, est - h, v_cap, tight, max_steps, ws)
    fb = _next(p, r, est + h, v_cap, tight, max_steps, ws)
    _spent(scalars, 2, 2)
    if math.isnan(fa) or math.isnan(fb):
        return
    mult = (fb - fa) / (2.0 * h)
    if not abs(mult) < 1.0:
        return
    # 4. Newton with that slope; each step the turn from v cos Δβ with its quadratures.
    x = est - (0.5 * (fa + fb) - est) / (mult - 1.0)
    star = math.nan
    f_x = math.nan
    c = math.sqrt(r[R_U_FACTOR])
    for _ in range(MAX_NEWTON_STEPS):
        if not (x > 0.0 and x <= v_cap):
            return
        start = x * c
        for j in range(N_FULL):
            y[j] = 0.0
        y[S_U] = start * start
        out = integrate_turn_in(p, r[R_BETA_TURN], y, r[R_BETA_END], tight[O_RTOL],
                                tight[O_ATOL], tight[O_H_MAX], max_steps, True, turn_w,
                                turn_marg)  # fmt: skip
        _spent(scalars, 1, 1)
        if out.status != COMPLETED:
            return
        f_x = math.sqrt(max(out.y[S_U], 0.0))
        x_new = x - (f_x - x) / (mult - 1.0)
        if abs(x_new - x) <= xtol + xrtol * abs(x_new):
            star = x_new
            break
        x = x_new
    if not (star > 0.0 and star <= v_cap):  # also NaN: not settled
        return
    if abs(est - star) > CENTER * star:
        mult = _multiplier_at(p, r, star, f_x, v_cap, tight, max_steps, scalars, ws)
        if not abs(mult) < 1.0:
            return
    margin = COUNT_MARGIN / (1.0 - abs(mult))
    count = _count(p, r, orbit, n, star, tolerance, margin, v_cap, max_turns, loose[L_ORBIT],
                   tight, max_steps, scalars, ws)  # fmt: skip
    if count == 0:
        return
    for j in range(N_FULL):
        end_state[j] = out.y[j]
    _extrema(out.nodes_beta, out.nodes_y, out.dense, p, extrema)
    scalars[K_OUTCOME] = FOUND
    scalars[K_V_STAR] = star
    scalars[K_MULTIPLIER] = mult
    scalars[K_TURNS] = count
    scalars[K_BETA_START] = r[R_BETA_TURN]
    scalars[K_BETA_END] = out.beta
    scalars[K_STATUS] = out.status


@internal
def _extrema(
    nodes_beta: np.ndarray, nodes_y: np.ndarray, dense: np.ndarray, p: np.ndarray,
    extrema: np.ndarray,
) -> None:  # fmt: skip
    """The extrema of R, tan Φ and the g-force on a stored turn's steps into ``extrema``
    (:func:`carving.core.sampling.extremum`), on views without reference counts (the
    caller holds the turn's arrays)."""
    nodes_beta = borrowed(nodes_beta)
    nodes_y = borrowed(nodes_y)
    dense = borrowed(dense)
    for which in (MIN_RADIUS, MAX_TAN_PHI, MAX_G_FORCE):
        extrema[which, 0], extrema[which, 1] = extremum(nodes_beta, nodes_y, dense, p, which)


@internal
def _outputs(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    scalars = np.full((m, N_SCALARS), np.nan)
    return scalars, np.full((m, N_FULL), np.nan), np.full((m, 3, 2), np.nan)


@jit
def asymptotic_kernel_serial(
    params: np.ndarray,
    runs: np.ndarray,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    tight: np.ndarray,
    loose: np.ndarray,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`asymptotic_kernel` on one thread (for one worker process of a pool)."""
    scalars, ends, extrema = _outputs(params.shape[0])
    work = run_work()  # one set for every run, in turn
    for i in range(params.shape[0]):
        _one_run(params[i], runs[i], tolerance, v_cap, xtol, xrtol, max_turns, tight, loose,
                 max_steps, scalars[i], ends[i], extrema[i], work)  # fmt: skip
    return scalars, ends, extrema


@jit_parallel
def _asymptotic_kernel_parallel(
    params: np.ndarray,
    runs: np.ndarray,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    tight: np.ndarray,
    loose: np.ndarray,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The parallel loop of :func:`asymptotic_kernel`."""
    scalars, ends, extrema = _outputs(params.shape[0])
    for i in numba.prange(params.shape[0]):
        _one_run(params[i], runs[i], tolerance, v_cap, xtol, xrtol, max_turns, tight, loose,
                 max_steps, scalars[i], ends[i], extrema[i], run_work())  # fmt: skip
    return scalars, ends, extrema


#: Runs a thread takes at a time in the parallel loops (runs differ a lot in cost).
CHUNK = 4


def asymptotic_kernel(
    params: np.ndarray,
    runs: np.ndarray,
    *,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    loose: np.ndarray | None = None,
    parallel: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The asymptotic turns of many runs (module docstring), in parallel over the cores.

    Parameters
    ----------
    params : ndarray, shape (m, N_PARAMETERS)
        Parameter vectors of the runs' right turns.
    runs : ndarray, shape (m, N_RUN_COLUMNS)
        Per run: the ``R_*`` columns.
    tolerance : float
        Relative tolerance of ``turns_to_converge``.
    v_cap : float
        Largest end speed the map is evaluated at [V_sc].
    xtol, xrtol : float
        Absolute and relative step at which Newton's iteration has converged.
    max_turns : int
        Most turns of the orbit followed for ``turns_to_converge``.
    rtol, atol, h_max, max_steps
        The tight solver options: of the turns that fix v* and F'(v*), of the asymptotic
        turn and of a count on the tight orbit (``max_steps`` also of the loose turns).
    loose : ndarray, shape (2, 3), optional
        The loose solver options (rtol, atol, h_max [rad]) of the orbit and of the
        estimate (:data:`LOOSE` by default).
    parallel : bool
        False: one thread (a worker process of a pool, where the cores are the pool's).

    Returns
    -------
    scalars : ndarray, shape (m, N_SCALARS)
        The ``K_*`` columns (NaN where not reached).
    end_state : ndarray, shape (m, N_FULL)
        The asymptotic turn's end state with its quadratures.
    extrema : ndarray, shape (m, 3, 2)
        β [rad] and value of the smallest R, the largest tan Φ and the largest g-force.
    """
    tight = np.array([rtol, atol, h_max], dtype=float)
    options = LOOSE if loose is None else np.ascontiguousarray(loose, dtype=float)
    args = (params, runs, tolerance, v_cap, xtol, xrtol, max_turns, tight, options, max_steps)
    if not parallel or params.shape[0] < 2:
        return asymptotic_kernel_serial(*args)
    previous = numba.set_parallel_chunksize(CHUNK)
    try:
        return _asymptotic_kernel_parallel(*args)
    finally:
        numba.set_parallel_chunksize(previous)


@internal
def _bisect_edge(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    good: float,
    bad: float,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[float, bool]:
    """The last end speed whose next turn completes, between ``good`` (completes) and
    ``bad`` (fails), and whether the bisection converged: the midpoints and stopping
    rule of :func:`scipy.optimize.bisect` to a bracket of one ulp plus 4 ε |x|, keeping
    the innermost speed seen to complete (``carving.analysis.roots.bisect_boundary``)."""
    xa, xb = min(good, bad), max(good, bad)
    fa = 1.0 if xa == good else -1.0
    best = good
    tiny = np.nextafter(max(abs(good), abs(bad)), math.inf) - max(abs(good), abs(bad))
    xrtol = 4.0 * 2.220446049250313e-16
    dm = xb - xa
    for _ in range(max_iter):
        dm *= 0.5
        xm = xa + dm
        if xm == good:
            ok = True
        elif xm == bad:
            ok = False
        else:
            f = map_value(p, beta_start, u_factor, beta_end, xm, v_cap, rtol, atol, h_max,
                          max_steps, ws)  # fmt: skip
            ok = not math.isnan(f)
        if ok and abs(xm - bad) < abs(best - bad):
            best = xm
        fm = 1.0 if ok else -1.0
        if fm * fa >= 0.0:
            xa = xm
        if abs(dm) < tiny + xrtol * abs(xm):
            return best, True
    return best, False


@internal
def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@internal
def _edge_sign_tight(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    good: float,
    bad: float,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[float, bool]:
    """The sign of F(x) − x at the edge x between ``good`` and ``bad`` as the per-run
    analysis finds it: the edge bisected at the options given (:func:`_bisect_edge`)."""
    x, ok = _bisect_edge(p, beta_start, u_factor, beta_end, good, bad, v_cap, max_iter, rtol,
                         atol, h_max, max_steps, ws)  # fmt: skip
    fx = map_value(p, beta_start, u_factor, beta_end, x, v_cap, rtol, atol, h_max, max_steps, ws)
    return _sign(fx - x), ok


@internal
def _edge_sign(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    good: float,
    bad: float,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[float, bool]:
    """:func:`_edge_sign_tight` from a coarser bisection where that decides the sign.

    The edge is bisected (at the tight options) only to a bracket ``[a, b]`` of relative
    width :data:`EDGE_WIDTH`, ``a`` on the side of ``good``: the turn from ``a``
    completes, the one from ``b`` fails.  The point the full bisection ends at is inside
    that bracket (it follows the one edge between two neighbouring grid speeds, where the
    turns from one side complete and the others fail), so the sign of ``F − v`` there is
    that at ``a`` when the line through ``F − v`` at ``a`` and at ``a − (b − a)``, one
    width further inside, keeps that sign with a wide margin (:data:`EDGE_SIGN_MARGIN`)
    across the bracket.  Otherwise the edge is bisected on as the per-run analysis
    bisects it (:func:`_edge_sign_tight`).  (The loose turns do not serve here: next to
    some edges their outcomes differ from the tight ones far from the tight edge.)"""
    lo, hi = good, bad
    f_lo = math.nan
    for _ in range(max_iter):
        if abs(hi - lo) <= EDGE_WIDTH * max(abs(lo), abs(hi)):
            break
        mid = 0.5 * (lo + hi)
        f = map_value(p, beta_start, u_factor, beta_end, mid, v_cap, rtol, atol, h_max,
                      max_steps, ws)  # fmt: skip
        if math.isnan(f):
            hi = mid
        else:
            lo, f_lo = mid, f
    inner = lo - (hi - lo)
    if not math.isnan(f_lo) and (inner - good) * (lo - good) > 0.0:  # inside the interval
        f_in = map_value(p, beta_start, u_factor, beta_end, inner, v_cap, rtol, atol, h_max,
                         max_steps, ws)  # fmt: skip
        g_lo, g_in = f_lo - lo, f_in - inner
        reach = abs(g_lo - g_in)  # the change of F − v over one bracket's width
        if abs(g_lo) > EDGE_SIGN_MARGIN * reach and _sign(g_lo) == _sign(g_in):
            return _sign(g_lo), True
    return _edge_sign_tight(p, beta_start, u_factor, beta_end, good, bad, v_cap, max_iter,
                            rtol, atol, h_max, max_steps, ws)  # fmt: skip


@internal
def _scan_point(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    v: np.ndarray,
    i: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    f: np.ndarray,
    codes: np.ndarray,
    ends: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """The map at the grid speed ``v[i]`` into ``f``, ``codes`` and ``ends``."""
    u, code, beta, _k = _turn(p, beta_start, v[i] * v[i] * u_factor, beta_end, rtol, atol,
                              h_max, max_steps, ws)  # fmt: skip
    f[i] = math.sqrt(max(u, 0.0))
    codes[i] = code
    ends[i] = beta


@internal
def _settle_grid(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    v: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    f: np.ndarray,
    codes: np.ndarray,
    ends: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Integrate again at the tight options the loose grid's points that decide the
    scan: next to a change between completed and failed turns (where the edges are
    bisected from and the diagnosis reads its reason and angle), completed ones where
    ``|F(v) − v|`` is within :data:`SIGN_MARGIN` (relative) of 0, and every point when
    none completed or a point integrated again changes between completed and failed.
    Elsewhere a loose turn has the tight one's outcome and sign of ``F(v) − v``: its end
    speed differs by about 1e-8 (relative), and a change of outcome needs an edge."""
    n = v.shape[0]
    done = codes == COMPLETED
    none_done = not done.any()
    again = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        near_edge = (i > 0 and done[i - 1] != done[i]) or (i < n - 1 and done[i + 1] != done[i])
        unclear = done[i] and abs(f[i] - v[i]) <= SIGN_MARGIN * v[i]
        again[i] = near_edge or unclear or none_done
    changed = False
    for i in range(n):
        if again[i]:
            _scan_point(p, beta_start, u_factor, beta_end, v, i, rtol, atol, h_max, max_steps,
                        f, codes, ends, ws)  # fmt: skip
            changed = changed or (codes[i] == COMPLETED) != done[i]
    if changed:
        for i in range(n):
            if not again[i]:
                _scan_point(p, beta_start, u_factor, beta_end, v, i, rtol, atol, h_max,
                            max_steps, f, codes, ends, ws)  # fmt: skip


@internal
def _scan_one(
    p: np.ndarray,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    v: np.ndarray,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    loose: np.ndarray,
    f: np.ndarray,
    codes: np.ndarray,
    ends: np.ndarray,
    out: np.ndarray,
    work: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """The scan of one run's map on the grid ``v`` and the signs at grid and edges (when
    the three ``loose`` options are given: the grid first at them, :func:`_settle_grid`,
    and the edges' signs from coarse brackets where they decide, :func:`_edge_sign`), in
    the work set ``work`` (:func:`work_set`)."""
    n = v.shape[0]
    # the caller holds every array (see _one_run)
    p = borrowed(p)
    v = borrowed(v)
    loose = borrowed(loose)
    f = borrowed(f)
    codes = borrowed(codes)
    ends = borrowed(ends)
    out = borrowed(out)
    ws = borrowed_set(work)
    if loose.shape[0] == 3:
        for i in range(n):
            _scan_point(p, beta_start, u_factor, beta_end, v, i, loose[O_RTOL], loose[O_ATOL],
                        loose[O_H_MAX], max_steps, f, codes, ends, ws)  # fmt: skip
        _settle_grid(p, beta_start, u_factor, beta_end, v, rtol, atol, h_max, max_steps, f,
                     codes, ends, ws)  # fmt: skip
    else:
        for i in range(n):
            _scan_point(p, beta_start, u_factor, beta_end, v, i, rtol, atol, h_max, max_steps,
                        f, codes, ends, ws)  # fmt: skip
    lo, hi = math.inf, -math.inf
    converged = 1.0
    for i in range(n):
        if codes[i] != COMPLETED:
            continue
        s = _sign(f[i] - v[i])
        lo, hi = min(lo, s), max(hi, s)
        for j in (i - 1, i + 1):
            if 0 <= j < n and codes[j] != COMPLETED:
                if loose.shape[0] == 3:
                    s, ok = _edge_sign(p, beta_start, u_factor, beta_end, v[i], v[j], v_cap,
                                       max_iter, rtol, atol, h_max, max_steps, ws)  # fmt: skip
                else:
                    s, ok = _edge_sign_tight(p, beta_start, u_factor, beta_end, v[i], v[j],
                                             v_cap, max_iter, rtol, atol, h_max, max_steps,
                                             ws)  # fmt: skip
                if not ok:
                    converged = 0.0
                lo, hi = min(lo, s), max(hi, s)
    if lo > hi:  # nothing completed
        lo, hi = 0.0, 0.0
    out[S_SIGN_MIN] = lo
    out[S_SIGN_MAX] = hi
    out[S_CONVERGED] = converged


@internal
def _scan_outputs(m: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arrays of the scans of m runs on n speeds: F(v), codes, end angles, the signs."""
    f = np.empty((m, n))
    codes = np.empty((m, n), dtype=np.int64)
    return f, codes, np.empty((m, n)), np.empty((m, N_SCAN))


@jit_parallel
def _scan_kernel_parallel(
    params: np.ndarray,
    links: np.ndarray,
    v: np.ndarray,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    loose: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The parallel loop of :func:`scan_kernel`."""
    f, codes, ends, out = _scan_outputs(v.shape[0], v.shape[1])
    for i in numba.prange(v.shape[0]):
        _scan_one(params[i], links[i, 0], links[i, 1], links[i, 2], v[i], v_cap, max_iter,
                  rtol, atol, h_max, max_steps, loose, f[i], codes[i], ends[i], out[i],
                  work_set())  # fmt: skip
    return f, codes, ends, out


@jit
def scan_kernel_serial(
    params: np.ndarray,
    links: np.ndarray,
    v: np.ndarray,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    loose: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`scan_kernel` on one thread."""
    f, codes, ends, out = _scan_outputs(v.shape[0], v.shape[1])
    work = work_set()  # one set for every run, in turn
    for i in range(v.shape[0]):
        _scan_one(params[i], links[i, 0], links[i, 1], links[i, 2], v[i], v_cap, max_iter,
                  rtol, atol, h_max, max_steps, loose, f[i], codes[i], ends[i], out[i],
                  work)  # fmt: skip
    return f, codes, ends, out


def scan_kernel(
    params: np.ndarray,
    links: np.ndarray,
    v: np.ndarray,
    *,
    v_cap: float,
    max_iter: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    loose: np.ndarray | None = None,
    parallel: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The turn maps of m runs scanned on grids of end speeds, with their edges.

    Parameters
    ----------
    params : ndarray, shape (m, N_PARAMETERS)
        Parameter vectors.
    links : ndarray, shape (m, 3)
        Per run: β_start [rad], u_start / u_fin (cos² Δβ), β_fin [rad].
    v : ndarray, shape (m, n)
        End speeds scanned [V_sc].
    v_cap, max_iter
        Largest speed the map is evaluated at; most bisection steps of an edge.
    rtol, atol, h_max, max_steps
        Solver options.
    loose : ndarray, shape (3,), optional
        Loose solver options (rtol, atol, h_max [rad]) at which the grid is scanned first:
        then only the points that decide the scan are integrated at ``rtol``, ``atol``,
        ``h_max`` (:func:`_settle_grid`), the others keep their loose values; and the
        sign at an edge is decided from a coarser bracket where it can be
        (:func:`_edge_sign`).  By default every turn is integrated at ``rtol``, ``atol``,
        ``h_max`` and every edge bisected to the last bit.
    parallel : bool
        False: one thread.

    Returns
    -------
    f, codes, beta_end : ndarray, shape (m, n)
        ``F(v)`` (meaningful where completed), termination codes, end angles [rad].
    signs : ndarray, shape (m, N_SCAN)
        The ``S_*`` columns: the smallest and largest sign of ``F(v) − v`` over the grid's
        completed turns and the edges of their runs, and whether every edge converged.
    """
    grid = np.empty(0) if loose is None else np.ascontiguousarray(loose, dtype=float)
    args = (params, links, v, v_cap, max_iter, rtol, atol, h_max, max_steps, grid)
    if not parallel or params.shape[0] < 2:
        return scan_kernel_serial(*args)
    previous = numba.set_parallel_chunksize(1)
    try:
        return _scan_kernel_parallel(*args)
    finally:
        numba.set_parallel_chunksize(previous)
