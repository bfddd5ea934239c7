"""Many runs at once, in parallel over the cores.

Each element is a run of ``turns`` linked turns: the first starts at
(β_ini, v_ini); each next one at ``β = π − β_fin + Δβ`` with ``v = v_fin cos Δβ``
(eqs. str1, str2; Δβ = 0 is the ideal transition; :func:`start_of_turn`, which
:func:`carving.simulate_run` uses too).  Only the state at the end is kept, so
nothing is stored per step.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.borrowed import borrowed
from carving.core.events import COMPLETED
from carving.core.jit import formula, internal, jit, jit_parallel
from carving.core.jit import lazy_numba as numba  # numba only when used
from carving.core.system import N_STATE, S_U
from carving.core.turn import integrate_turn_in, turn_work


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
    both batch loops), in one set of work arrays."""
    y = np.empty(N_STATE)
    work, marg = turn_work(N_STATE)
    for i in range(c * CHUNK, min((c + 1) * CHUNK, params.shape[0])):
        u_end[i], status[i], beta_end[i], done[i] = run_in(
            params[i], beta_ini[i], u_ini[i], beta_fin[i], steering[i], turns, rtol, atol,
            h_max, max_steps, y, work, marg,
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
