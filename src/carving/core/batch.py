"""Many runs at once, in parallel over the cores.

Each element is a run of ``turns`` linked turns: the first starts at
(β_ini, v_ini); each next one at ``β = π − β_fin + Δβ`` with ``v = v_fin cos Δβ``
(eqs. str1, str2; Δβ = 0 is the ideal transition; :func:`start_of_turn`, which
:func:`carving.simulate_run` uses too).  Only the state at the end is kept, so
nothing is stored per step.

The batch loops take two runs at a time and step their turns in lockstep (the "lanes",
:func:`run_lanes`): a step of a turn (:func:`carving.core.dop853.step4`) is a chain of
twelve stages, each waiting for the square roots and divisions of the one before, so
the processor idles while one turn steps.  Two turns in progress, each with its own
state (:data:`carving.core.turn.N_TURN`), work arrays and run, take their steps together
(:func:`carving.core.dop853.step4x2`, which interleaves the two chains); each lane then
judges its own step (:func:`carving.core.turn.turn_after_step`: rejection, events, the
next step size).  When a lane's turn ends it starts the run's next turn, or the next run;
when no run is left for one lane the other finishes alone.  Every turn goes through the
functions of :func:`carving.core.turn.integrate_turn_in` and every lane's step is
:func:`~carving.core.dop853.step4`'s operations in the same order, so each run gives the
bits :func:`run_in` gives.  A run with a balance schedule (which pins segments in its own
copy of the parameters) or on a terrain runs through :func:`run_in` itself.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.borrowed import borrowed
from carving.core.dop853 import N_DENSE, N_EXTENDED, step4, step4x2
from carving.core.events import COMPLETED, N_MARGINS
from carving.core.jit import formula, internal, jit, jit_parallel
from carving.core.jit import lazy_numba as numba  # numba only when used
from carving.core.system import N_STATE, P_SCHEDULE, P_TERRAIN, S_U
from carving.core.turn import (
    ENDED,
    N_MARGIN_ROWS,
    N_TURN,
    N_WORK,
    T_BETA,
    T_COS,
    T_H,
    T_SIN,
    T_STATUS,
    integrate_turn_in,
    turn_after_step,
    turn_before_step,
    turn_begin,
    turn_work,
)


@formula
def start_of_turn(
    i: int, beta_ini: float, beta_fin: float, steering: float, y: np.ndarray
) -> float:
    """Traverse angle [rad] at which turn i (from 0) of a run starts; sets its state in ``y``.

    Turn 0 starts at β_ini with the state given.  Each later one starts where the
    transition puts it (eqs. str1, str2): at ``β = π − β_fin + Δβ`` with
    ``v = v_fin cos Δβ``, i.e. ``u = v² `` scaled by ``cos² Δβ``, from ``y`` holding the
    previous turn's end state.  Every turn is integrated in its own x, y, t (and
    quadratures) from zero, so its steps do not depend on where on the slope it starts.
    This is the one home of the turn-to-turn link of every run.
    """
    for j in range(1, y.shape[0]):
        y[j] = 0.0
    if i == 0:
        return beta_ini
    y[S_U] *= math.cos(steering) ** 2
    return math.pi - beta_fin + steering


@internal
def run_in(
    p: np.ndarray,
    beta_ini: float,
    u_ini: float,
    beta_fin: float,
    steering: float,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
) -> tuple[float, int, float, int]:
    """:func:`run_one` in the caller's arrays: ``y`` (``N_STATE``) receives the end state,
    ``work`` and ``marg`` are the turn's work arrays (:func:`carving.core.turn.turn_work`).

    The turns run on views of the arguments that compiled code does not reference-count
    (:func:`carving.core.borrowed.borrowed`; the caller holds the arrays for the call).
    """
    p = borrowed(p)
    y = borrowed(y)
    work = borrowed(work)
    marg = borrowed(marg)
    for j in range(N_STATE):
        y[j] = 0.0
    y[S_U] = u_ini
    beta = beta_ini
    status = COMPLETED
    done = 0
    for i in range(turns):
        beta = start_of_turn(i, beta_ini, beta_fin, steering, y)
        out = integrate_turn_in(
            p, beta, y, beta_fin, rtol, atol, h_max, max_steps, False, work, marg
        )
        status, beta = out.status, out.beta
        if status != COMPLETED:
            break
        done += 1
    return y[S_U], status, beta, done


@jit
def run_one(
    p: np.ndarray,
    beta_ini: float,
    u_ini: float,
    beta_fin: float,
    steering: float,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[float, int, float, int]:
    """One run; returns ``(u_end, status, beta_end, turns_completed)``."""
    work, marg = turn_work(N_STATE)
    return run_in(
        p, beta_ini, u_ini, beta_fin, steering, turns, rtol, atol, h_max, max_steps,
        np.empty(N_STATE), work, marg,
    )  # fmt: skip


@internal
def _outputs(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arrays for m end states: v², termination code, β at the end, completed turns."""
    return np.empty(m), np.empty(m, dtype=np.int64), np.empty(m), np.empty(m, dtype=np.int64)


#: Below this many runs :func:`run_many_serial` is faster than the parallel loop: each
#: parallel call waits for its slowest thread, which on a shared machine costs more than
#: a few dozen turns.
SERIAL_BELOW = 256

#: Runs in a chunk of the batch loops: a thread takes a chunk at a time (numba's dynamic
#: scheduling) and integrates its runs in one set of work arrays.
CHUNK = 16


# --- Two runs at a time in lockstep (the lanes) ------------------------------------------
#: The row of a lane's work array (:func:`carving.core.turn.turn_work`) that holds the
#: step's end state ``ynew``.
_YNEW = N_EXTENDED + N_DENSE + 1


@internal
def _plane(p: np.ndarray) -> bool:
    """Whether a run's parameters describe a plane slope with a constant balance law (what
    :func:`carving.core.dop853.step4x2` takes: :data:`carving.core.system.PLANE`)."""
    return p[P_TERRAIN] == 0.0 and p[P_SCHEDULE] == 0.0


@internal
def _finish(
    i: int,
    st: int,
    beta: float,
    n_done: int,
    y: np.ndarray,
    u_end: np.ndarray,
    status: np.ndarray,
    beta_end: np.ndarray,
    done: np.ndarray,
) -> None:
    """The outputs of run i, as :func:`run_in` returns them."""
    u_end[i] = y[S_U]
    status[i] = st
    beta_end[i] = beta
    done[i] = n_done


@internal
def _advance(
    i: int,
    n_done: int,
    nxt: int,
    hi: int,
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    steering: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    u_end: np.ndarray,
    status: np.ndarray,
    beta_end: np.ndarray,
    done: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    ts: np.ndarray,
) -> tuple[int, int, int]:
    """Give a lane its next turn: ``(run, turns done in it, next run to take)``, run −1
    when none is left.

    ``i`` is the lane's run (−1: none yet) whose turn in ``ts`` has just ended.  The run
    goes on with its next turn (:func:`start_of_turn`) if that one
    completed and turns are left; otherwise its outputs are written and the lane takes the
    next run, ``nxt``.  Turns that end at their start are passed over the same way.  Runs
    on a terrain or with a balance schedule (not :func:`_plane`) are run on the spot,
    through :func:`run_in`, in the lane's arrays.
    """
    while True:
        if i >= 0:
            st = int(ts[T_STATUS])
            if st == COMPLETED:
                n_done += 1
            if st != COMPLETED or n_done == turns:
                _finish(i, st, ts[T_BETA], n_done, y, u_end, status, beta_end, done)
                i = -1
        if i < 0:
            while nxt < hi and not _plane(params[nxt]):
                u_end[nxt], status[nxt], beta_end[nxt], done[nxt] = run_in(
                    params[nxt], beta_ini[nxt], u_ini[nxt], beta_fin[nxt], steering[nxt],
                    turns, rtol, atol, h_max, max_steps, y, work, marg,
                )  # fmt: skip
                nxt += 1
            if nxt >= hi:
                return -1, 0, nxt
            i, n_done, nxt = nxt, 0, nxt + 1
            for j in range(N_STATE):
                y[j] = 0.0
            y[S_U] = u_ini[i]
            if turns <= 0:
                _finish(i, COMPLETED, beta_ini[i], 0, y, u_end, status, beta_end, done)
                i = -1
                continue
        beta = start_of_turn(n_done, beta_ini[i], beta_fin[i], steering[i], y)
        if turn_begin(
            ts, params[i], beta, y, beta_fin[i], rtol, atol, h_max, work, marg, 0, 0.0, np.inf
        ):
            return i, n_done, nxt


@internal
def _step_alone(
    ts: np.ndarray,
    p: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> bool:
    """One step of one lane on its own (:func:`carving.core.dop853.step4`); whether its
    turn has ended."""
    if not turn_before_step(ts, beta_end, max_steps):
        return True
    return _take_step(ts, p, y, work, marg, beta_end, rtol, atol, h_max)


@internal
def _take_step(
    ts: np.ndarray,
    p: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
) -> bool:
    """The step :func:`carving.core.turn.turn_before_step` has just cut, taken by one lane
    on its own and judged; whether its turn has ended."""
    k = work[0:N_EXTENDED]
    cos_end, sin_end = step4(ts[T_BETA], ts[T_COS], ts[T_SIN], y, ts[T_H], p, k, work[_YNEW])
    flags = turn_after_step(
        ts, p, y, work, marg, cos_end, sin_end, beta_end, rtol, atol, h_max, False
    )
    return flags & ENDED != 0


@internal
def run_lanes(
    lo: int,
    hi: int,
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    steering: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    u_end: np.ndarray,
    status: np.ndarray,
    beta_end: np.ndarray,
    done: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    ts: np.ndarray,
) -> None:
    """Runs ``lo`` to ``hi − 1`` of a batch into the outputs, two at a time in lockstep.

    The arguments are those of :func:`carving.core.batch.run_many` and its outputs, then
    the two lanes' arrays, each with a leading axis of 2: states ``y`` (2, ``N_STATE``),
    work arrays ``work`` and ``marg`` (:func:`carving.core.turn.turn_work`) and turn
    states ``ts`` (2, :data:`carving.core.turn.N_TURN`).  The caller holds all of them for
    the call: the lanes work on views that compiled code does not reference-count
    (:mod:`carving.core.borrowed`).
    """
    params = borrowed(params)
    ya, yb = borrowed(y[0]), borrowed(y[1])
    wa, wb = borrowed(work[0]), borrowed(work[1])
    ma, mb = borrowed(marg[0]), borrowed(marg[1])
    sa, sb = borrowed(ts[0]), borrowed(ts[1])
    ka, kb = wa[0:N_EXTENDED], wb[0:N_EXTENDED]
    na, nb = wa[_YNEW], wb[_YNEW]
    # The arguments every call of _advance shares (one star-unpacked tuple).
    batch = (params, beta_ini, u_ini, beta_fin, steering, turns, rtol, atol, h_max, max_steps,
             u_end, status, beta_end, done)  # fmt: skip
    ia, da, nxt = _advance(-1, 0, lo, hi, *batch, ya, wa, ma, sa)
    ib, db, nxt = _advance(-1, 0, nxt, hi, *batch, yb, wb, mb, sb)
    while ia >= 0 and ib >= 0:
        pa, pb = params[ia], params[ib]
        ea = not turn_before_step(sa, beta_fin[ia], max_steps)
        eb = not turn_before_step(sb, beta_fin[ib], max_steps)
        if not ea and not eb:
            c_a, s_a, c_b, s_b = step4x2(
                sa[T_BETA], sa[T_COS], sa[T_SIN], ya, sa[T_H], pa, ka, na,
                sb[T_BETA], sb[T_COS], sb[T_SIN], yb, sb[T_H], pb, kb, nb,
            )  # fmt: skip
            fa = turn_after_step(
                sa, pa, ya, wa, ma, c_a, s_a, beta_fin[ia], rtol, atol, h_max, False
            )
            fb = turn_after_step(
                sb, pb, yb, wb, mb, c_b, s_b, beta_fin[ib], rtol, atol, h_max, False
            )
            ea = fa & ENDED != 0
            eb = fb & ENDED != 0
        # One lane has just ended at its step limit: the other takes the step it has cut
        # (cutting it again could move its bookkeeping) alone, this once.
        elif not ea:
            ea = _take_step(sa, pa, ya, wa, ma, beta_fin[ia], rtol, atol, h_max)
        elif not eb:
            eb = _take_step(sb, pb, yb, wb, mb, beta_fin[ib], rtol, atol, h_max)
        if ea:
            ia, da, nxt = _advance(ia, da, nxt, hi, *batch, ya, wa, ma, sa)
        if eb:
            ib, db, nxt = _advance(ib, db, nxt, hi, *batch, yb, wb, mb, sb)
    # No run left for one lane: the other finishes its runs alone.
    while ia >= 0:
        if _step_alone(sa, params[ia], ya, wa, ma, beta_fin[ia], rtol, atol, h_max, max_steps):
            ia, da, nxt = _advance(ia, da, nxt, hi, *batch, ya, wa, ma, sa)
    while ib >= 0:
        if _step_alone(sb, params[ib], yb, wb, mb, beta_fin[ib], rtol, atol, h_max, max_steps):
            ib, db, nxt = _advance(ib, db, nxt, hi, *batch, yb, wb, mb, sb)


@internal
def _run_chunk(
    c: int,
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    steering: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    u_end: np.ndarray,
    status: np.ndarray,
    beta_end: np.ndarray,
    done: np.ndarray,
) -> None:
    """Runs ``c·CHUNK`` to ``(c + 1)·CHUNK − 1`` of a batch into the outputs (the body of
    both batch loops), two at a time (:func:`run_lanes`) in one set of work arrays."""
    run_lanes(
        c * CHUNK, min((c + 1) * CHUNK, params.shape[0]), params, beta_ini, u_ini, beta_fin,
        steering, turns, rtol, atol, h_max, max_steps, u_end, status, beta_end, done,
        np.empty((2, N_STATE)), np.empty((2, N_WORK, N_STATE)),
        np.empty((2, N_MARGIN_ROWS, N_MARGINS)), np.empty((2, N_TURN)),
    )  # fmt: skip


@internal
def _chunks(m: int) -> int:
    """Chunks of :data:`CHUNK` runs that m runs make."""
    return (m + CHUNK - 1) // CHUNK


@jit
def run_many_serial(
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    steering: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`run_many` on one thread, for small batches."""
    u_end, status, beta_end, done = _outputs(params.shape[0])
    for c in range(_chunks(params.shape[0])):
        _run_chunk(
            c, params, beta_ini, u_ini, beta_fin, steering, turns, rtol, atol, h_max,
            max_steps, u_end, status, beta_end, done,
        )  # fmt: skip
    return u_end, status, beta_end, done


@jit_parallel
def _run_many_parallel(
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    steering: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The parallel loop of :func:`run_many`."""
    u_end, status, beta_end, done = _outputs(params.shape[0])
    for c in numba.prange(_chunks(params.shape[0])):
        _run_chunk(
            c, params, beta_ini, u_ini, beta_fin, steering, turns, rtol, atol, h_max,
            max_steps, u_end, status, beta_end, done,
        )  # fmt: skip
    return u_end, status, beta_end, done


#: Chunks a thread takes at a time in :func:`run_many` (numba's dynamic scheduling; 0:
#: numba's default, one equal block of chunks per thread).
SCHEDULE_CHUNKS = 1


def run_many(
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    steering: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run every row of ``params`` with its own initial state, in parallel.

    Returns arrays of the squared end speed, the termination code, the
    traverse angle where the run ended [rad] and the number of completed turns.

    The loop is scheduled dynamically, one chunk of :data:`CHUNK` runs at a time: runs
    differ in cost (events, turns that end early), and on a shared machine a thread may
    be descheduled for a while; with numba's default split into one equal block per
    thread, the whole call would wait for that thread's block.  (The chunk size is set
    here, from Python: numba cannot cache a function that sets it.)
    """
    previous = numba.set_parallel_chunksize(SCHEDULE_CHUNKS)
    try:
        return _run_many_parallel(
            params, beta_ini, u_ini, beta_fin, steering, turns, rtol, atol, h_max, max_steps
        )
    finally:
        numba.set_parallel_chunksize(previous)
