"""The fixed points of many turn maps, compiled: the asymptotic turns of many runs at once.

The turn map of a run, ``F: v_fin ↦ v_fin'``, is one turn from ``β_start`` with
``u = v_fin² cos² Δβ`` to ``β_fin`` (eqs. str1, str2; :func:`carving.core.batch.run_one`
with one turn, exactly as ``carving.analysis.cycle.TurnMap.evaluate`` calls it).  For
each run, :func:`asymptotic_kernel` does in compiled code what
``carving.analysis.cycle_batch`` needs of it, with no Python between the turns:

1. the run's own orbit ``v₁, v₂ = F(v₁), …`` from its initial state, until Aitken's
   extrapolation of its last three points says it is within the convergence tolerance
   (at most :data:`ORBIT_CAP` points; the turns counted by ``turns_to_converge`` are
   integrated anyway);
2. a secant iteration on ``F(v) − v`` from the orbit's last two steps, to a step
   ``|Δv| ≤ xtol + rtol |v|`` (that last step is not evaluated);
3. the asymptotic turn itself, from ``v* cos Δβ`` with the quadratures of the summary
   and its stored steps, and the extrema of R, tan Φ and the g-force on them
   (:func:`carving.core.sampling.extremum`, as a sampled run computes them);
4. the multiplier ``F'(v*)`` by a central difference of step ``1e-6 max(v*, 1e-3)``
   (one-sided where a neighbour's turn does not complete);
5. ``turns_to_converge``: the first orbit point within ``tolerance`` of v* (the orbit is
   continued if needed, to at most ``max_turns`` turns).

:func:`scan_kernel` is the scan of the map over a grid of end speeds, with the edges of
the runs of completed turns located by bisection (the midpoints of
:func:`scipy.optimize.bisect`, so the edges are those of
``carving.analysis.roots.bisect_boundary``), and the signs of ``F(v) − v`` there: what
decides cheaply that a run has no fixed point at all.

Every run is independent of the others, so the results do not depend on how the runs
are split over threads, processes or chunks.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from carving.core.batch import run_one
from carving.core.events import COMPLETED
from carving.core.jit import internal, jit, jit_parallel
from carving.core.sampling import MAX_G_FORCE, MAX_TAN_PHI, MIN_RADIUS, extremum
from carving.core.system import N_FULL, S_U
from carving.core.turn import integrate_turn_compiled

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
#: Most secant steps on F(v) − v (from the orbit it settles in 3–5; a run that does not
#: settle in these is scanned).
MAX_SECANT_STEPS = 12
#: Relative step of the central difference of F'(v*) (that of the per-run analysis).
DIFFERENCE_STEP = 1e-6

# Columns of the per-run scalars returned by :func:`asymptotic_kernel`.
K_OUTCOME = 0  #: FOUND or UNDECIDED
K_V_STAR = 1  #: v* [V_sc]
K_MULTIPLIER = 2  #: F'(v*)
K_TURNS = 3  #: turns_to_converge
K_BETA_START = 4  #: where the asymptotic turn starts [rad]
K_BETA_END = 5  #: where it ends [rad]
K_STATUS = 6  #: its termination code
K_INTEGRATED = 7  #: turns integrated for the run (the cost)
N_SCALARS = 8

# Columns of the per-run results of :func:`scan_kernel`.
S_SIGN_MIN = 0  #: smallest sign of F(v) − v over the candidates (grid and edges)
S_SIGN_MAX = 1  #: largest sign (both 0 when no turn completes)
S_CONVERGED = 2  #: 1 when every edge bisection converged
N_SCAN = 3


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
) -> float:
    """F(v) [V_sc]: NaN when the next turn does not complete or v is outside [0, v_cap]."""
    if not (v >= 0.0 and v <= v_cap):
        return math.nan
    u, code, _beta, _n = run_one(
        p, beta_start, v * v * u_factor, beta_end, 0.0, 1, rtol, atol, h_max, max_steps
    )
    if code != COMPLETED:
        return math.nan
    return math.sqrt(max(u, 0.0))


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
def _one_run(
    p: np.ndarray,
    beta_ini: float,
    u_ini: float,
    beta_start: float,
    u_factor: float,
    beta_end: float,
    beta_turn: float,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    scalars: np.ndarray,
    end_state: np.ndarray,
    extrema: np.ndarray,
) -> None:
    """The asymptotic turn of one run (module docstring, steps 1–5), into the outputs."""
    scalars[K_OUTCOME] = UNDECIDED
    orbit = np.empty(ORBIT_CAP)
    u, code, _b, _n = run_one(p, beta_ini, u_ini, beta_end, 0.0, 1, rtol, atol, h_max, max_steps)
    integrated = 1
    if code != COMPLETED:
        scalars[K_INTEGRATED] = integrated
        return
    orbit[0] = math.sqrt(max(u, 0.0))
    n = 1
    # 1. The orbit, until it is (by extrapolation) within the tolerance.
    while n < ORBIT_CAP:
        nxt = map_value(p, beta_start, u_factor, beta_end, min(orbit[n - 1], v_cap), v_cap,
                        rtol, atol, h_max, max_steps)  # fmt: skip
        integrated += 1
        if math.isnan(nxt):
            scalars[K_INTEGRATED] = integrated
            return
        orbit[n] = nxt
        n += 1
        if n >= 3 and _aitken_close(orbit[n - 3], orbit[n - 2], orbit[n - 1], tolerance):
            break
    # 2. Secant on g(v) = F(v) − v from the orbit's last two steps.  A step below the
    # tolerance is taken without evaluating F there: the turn from v* (step 3) does.
    x0, x1 = orbit[n - 3], orbit[n - 2]
    g0, g1 = orbit[n - 2] - orbit[n - 3], orbit[n - 1] - orbit[n - 2]
    star = math.nan
    for _ in range(MAX_SECANT_STEPS):
        if g1 == 0.0:
            star = x1
            break
        x2 = x1 - g1 * (x1 - x0) / (g1 - g0)
        if abs(x2 - x1) <= xtol + xrtol * abs(x2):
            star = x2
            break
        f2 = map_value(p, beta_start, u_factor, beta_end, x2, v_cap, rtol, atol, h_max, max_steps)
        integrated += 1
        g2 = f2 - x2
        if not math.isfinite(g2):
            break
        x0, g0 = x1, g1
        x1, g1 = x2, g2
    scalars[K_INTEGRATED] = integrated
    if not (star > 0.0 and star <= v_cap):  # also NaN: not settled
        return
    # 3. The asymptotic turn, from v* cos Δβ, with the quadratures and its stored steps.
    start = star * math.sqrt(u_factor)
    y = np.zeros(N_FULL)
    y[S_U] = start * start
    out = integrate_turn_compiled(p, beta_turn, y, beta_end, rtol, atol, h_max, max_steps, True)
    integrated += 1
    scalars[K_INTEGRATED] = integrated
    if out.status != COMPLETED:
        return
    f_star = math.sqrt(max(out.y[S_U], 0.0))
    # 4. The multiplier.
    h = DIFFERENCE_STEP * max(star, 1e-3)
    fp = map_value(p, beta_start, u_factor, beta_end, star + h, v_cap, rtol, atol, h_max,
                   max_steps)  # fmt: skip
    fm = map_value(p, beta_start, u_factor, beta_end, max(star - h, 0.0), v_cap, rtol, atol,
                   h_max, max_steps)  # fmt: skip
    integrated += 2
    scalars[K_INTEGRATED] = integrated
    if not math.isnan(fp) and not math.isnan(fm):
        mult = (fp - fm) / (2.0 * h)
    elif not math.isnan(fp):
        mult = (fp - f_star) / h
    elif not math.isnan(fm):
        mult = (f_star - fm) / h
    else:
        return
    if not abs(mult) < 1.0:
        return
    # 5. Turns to converge: the first orbit point within the tolerance of v*.
    count = 0
    for k in range(n):
        if abs(orbit[k] - star) <= tolerance * star:
            count = k + 1
            break
    v = orbit[n - 1]
    k = n
    while count == 0 and k < max_turns:
        v = map_value(p, beta_start, u_factor, beta_end, min(v, v_cap), v_cap, rtol, atol,
                      h_max, max_steps)  # fmt: skip
        integrated += 1
        k += 1
        if math.isnan(v):
            break
        if abs(v - star) <= tolerance * star:
            count = k
    scalars[K_INTEGRATED] = integrated
    if count == 0:
        return
    for j in range(N_FULL):
        end_state[j] = out.y[j]
    for which in (MIN_RADIUS, MAX_TAN_PHI, MAX_G_FORCE):
        extrema[which, 0], extrema[which, 1] = extremum(
            out.nodes_beta, out.nodes_y, out.dense, p, which
        )
    scalars[K_OUTCOME] = FOUND
    scalars[K_V_STAR] = star
    scalars[K_MULTIPLIER] = mult
    scalars[K_TURNS] = count
    scalars[K_BETA_START] = beta_turn
    scalars[K_BETA_END] = out.beta
    scalars[K_STATUS] = out.status


@internal
def _outputs(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    scalars = np.full((m, N_SCALARS), np.nan)
    return scalars, np.full((m, N_FULL), np.nan), np.full((m, 3, 2), np.nan)


@internal
def _asymptotic_item(
    i: int,
    params: np.ndarray,
    runs: np.ndarray,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    scalars: np.ndarray,
    ends: np.ndarray,
    extrema: np.ndarray,
) -> None:
    """Run i of :func:`asymptotic_kernel` into row i of the outputs (the body of both loops)."""
    r = runs[i]
    _one_run(
        params[i], r[R_BETA_INI], r[R_U_INI], r[R_BETA_START], r[R_U_FACTOR], r[R_BETA_END],
        r[R_BETA_TURN], tolerance, v_cap, xtol, xrtol, max_turns, rtol, atol, h_max,
        max_steps, scalars[i], ends[i], extrema[i],
    )  # fmt: skip


@jit
def asymptotic_kernel_serial(
    params: np.ndarray,
    runs: np.ndarray,
    tolerance: float,
    v_cap: float,
    xtol: float,
    xrtol: float,
    max_turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`asymptotic_kernel` on one thread (for one worker process of a pool)."""
    scalars, ends, extrema = _outputs(params.shape[0])
    for i in range(params.shape[0]):
        _asymptotic_item(i, params, runs, tolerance, v_cap, xtol, xrtol, max_turns, rtol, atol,
                         h_max, max_steps, scalars, ends, extrema)  # fmt: skip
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
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The parallel loop of :func:`asymptotic_kernel`."""
    scalars, ends, extrema = _outputs(params.shape[0])
    for i in numba.prange(params.shape[0]):
        _asymptotic_item(i, params, runs, tolerance, v_cap, xtol, xrtol, max_turns, rtol, atol,
                         h_max, max_steps, scalars, ends, extrema)  # fmt: skip
    return scalars, ends, extrema


# Columns of the ``runs`` argument of :func:`asymptotic_kernel`.
R_BETA_INI = 0  #: where the run's first turn starts [rad]
R_U_INI = 1  #: its squared initial speed [V_sc²]
R_BETA_START = 2  #: where every later turn starts, π − β_fin + Δβ [rad]
R_U_FACTOR = 3  #: u_start / u_fin = cos² Δβ
R_BETA_END = 4  #: β_fin [rad]
R_BETA_TURN = 5  #: where the asymptotic turn is integrated from [rad] (β_start)
N_RUN_COLUMNS = 6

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
        Absolute and relative step at which the secant iteration has converged.
    max_turns : int
        Most turns of the orbit followed for ``turns_to_converge``.
    rtol, atol, h_max, max_steps
        Solver options of every turn.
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
    args = (params, runs, tolerance, v_cap, xtol, xrtol, max_turns, rtol, atol, h_max, max_steps)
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
                          max_steps)  # fmt: skip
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
    f: np.ndarray,
    codes: np.ndarray,
    ends: np.ndarray,
    out: np.ndarray,
) -> None:
    """The scan of one run's map on the grid ``v`` and the signs at grid and edges."""
    n = v.shape[0]
    for i in range(n):
        u, code, beta, _k = run_one(p, beta_start, v[i] * v[i] * u_factor, beta_end, 0.0, 1,
                                    rtol, atol, h_max, max_steps)  # fmt: skip
        f[i] = math.sqrt(max(u, 0.0))
        codes[i] = code
        ends[i] = beta
    lo, hi = math.inf, -math.inf
    converged = 1.0
    for i in range(n):
        if codes[i] != COMPLETED:
            continue
        s = _sign(f[i] - v[i])
        lo, hi = min(lo, s), max(hi, s)
        for j in (i - 1, i + 1):
            if 0 <= j < n and codes[j] != COMPLETED:
                x, ok = _bisect_edge(p, beta_start, u_factor, beta_end, v[i], v[j], v_cap,
                                     max_iter, rtol, atol, h_max, max_steps)  # fmt: skip
                if not ok:
                    converged = 0.0
                fx = map_value(p, beta_start, u_factor, beta_end, x, v_cap, rtol, atol, h_max,
                               max_steps)  # fmt: skip
                s = _sign(fx - x)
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
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The parallel loop of :func:`scan_kernel`."""
    f, codes, ends, out = _scan_outputs(v.shape[0], v.shape[1])
    for i in numba.prange(v.shape[0]):
        _scan_one(params[i], links[i, 0], links[i, 1], links[i, 2], v[i], v_cap, max_iter,
                  rtol, atol, h_max, max_steps, f[i], codes[i], ends[i], out[i])  # fmt: skip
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
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`scan_kernel` on one thread."""
    f, codes, ends, out = _scan_outputs(v.shape[0], v.shape[1])
    for i in range(v.shape[0]):
        _scan_one(params[i], links[i, 0], links[i, 1], links[i, 2], v[i], v_cap, max_iter,
                  rtol, atol, h_max, max_steps, f[i], codes[i], ends[i], out[i])  # fmt: skip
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
    args = (params, links, v, v_cap, max_iter, rtol, atol, h_max, max_steps)
    if not parallel or params.shape[0] < 2:
        return scan_kernel_serial(*args)
    previous = numba.set_parallel_chunksize(1)
    try:
        return _scan_kernel_parallel(*args)
    finally:
        numba.set_parallel_chunksize(previous)
