"""Linked turns with finite transitions: the link between turns and runs built on it.

A transition is described to compiled code by a float vector (``TR_*`` indices,
:func:`transition_vector`): the steering angle Δβ, the crossover's duration or length
(0: none) and the lateral resistance C of a skidded phase (inf: the instantaneous pivot
of eqs. str1, str2).  :func:`link_turns` is the turn-to-turn link of every run: with no
crossover and no skid it is :func:`carving.core.batch.start_of_turn` exactly, so that
runs without them are today's to the last bit.  The phases are in
:mod:`carving.core.transition_phase`; the derivations in ``docs/transitions.md``.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.batch import CHUNK, SCHEDULE_CHUNKS, start_of_turn
from carving.core.borrowed import borrowed
from carving.core.events import COMPLETED
from carving.core.jit import internal, jit, jit_parallel
from carving.core.jit import lazy_numba as numba  # numba only when used
from carving.core.system import N_STATE, P_K, P_MU, P_SIGN, P_TAN_ALPHA, S_U
from carving.core.transition_phase import (
    K_A,
    K_B,
    K_DRAG,
    K_FRICTION,
    K_LATERAL,
    K_PATH,
    K_T,
    K_VPAR,
    N_SKID,
    TRANSITION_STOPPED,
    skid_phase,
    straight_segment,
)
from carving.core.turn import integrate_turn_in, turn_work

# --- the transition vector -------------------------------------------------------------
TR_STEERING = 0  #: Δβ [rad]
TR_DURATION = 1  #: duration of the straight crossover [T_sc] (0: none)
TR_LENGTH = 2  #: length of the straight crossover [R_sc] (0: none)
TR_LATERAL = 3  #: lateral resistance C of the skidded phase (inf: instantaneous pivot)
N_TRANSITION = 4

# --- what a link did (the record :func:`link_turns` fills) ---------------------------------
PH_STRAIGHT_T = 0  #: duration of the crossover [T_sc]
PH_STRAIGHT_S = 1  #: its length [R_sc]
PH_STRAIGHT_DX = 2  #: its displacement across the slope [R_sc]
PH_STRAIGHT_DY = 3  #: its displacement down the fall line [R_sc]
PH_U_PIVOT = 4  #: v² at the pivot (the crossover's end) [V_sc²]
PH_SKIDDED = 5  #: 1 when a skidded phase ran, else 0
PH_SKID_T = 6  #: duration of the skidded phase [T_sc]
PH_SKID_S = 7  #: its path length [R_sc]
PH_SKID_DX = 8  #: its displacement across the slope [R_sc]
PH_SKID_DY = 9  #: its displacement down the fall line [R_sc]
PH_SKID_FRICTION = 10  #: work of the friction along the skis [V_sc²]
PH_SKID_LATERAL = 11  #: work of the lateral resistance [V_sc²]
PH_SKID_DRAG = 12  #: work of the drag [V_sc²]
PH_SKID_STEPS = 13  #: steps of the skidded phase
PH_U_START = 14  #: v² at the start of the next turn [V_sc²]
N_PHASE = 15


def transition_vector(
    steering: float, duration: float = 0.0, length: float = 0.0, lateral: float = math.inf
) -> np.ndarray:
    """The transition as compiled code reads it (Δβ [rad], duration [T_sc], length
    [R_sc], lateral resistance C; no validation here)."""
    tr = np.empty(N_TRANSITION)
    tr[TR_STEERING] = steering
    tr[TR_DURATION] = duration
    tr[TR_LENGTH] = length
    tr[TR_LATERAL] = lateral
    return tr


@internal
def _skid_into(
    u: float, beta_skis: float, p: np.ndarray, tr: np.ndarray, rtol: float, atol: float,
    max_steps: int, record: np.ndarray,
) -> tuple[int, float]:  # fmt: skip
    """The skidded phase from v² = u onto skis at β_s, into ``record``; ``(status, u
    at its end)``."""
    state = np.empty(N_SKID)
    status, steps = skid_phase(
        u, tr[TR_STEERING], beta_skis, p[P_TAN_ALPHA], p[P_MU], p[P_K], tr[TR_LATERAL],
        0.0, rtol, atol, max_steps, state,
    )  # fmt: skip
    # The next turn's direction is the opposite of the one that ended (sign −P_SIGN).
    sign = -p[P_SIGN]
    cb, sb = math.cos(beta_skis), math.sin(beta_skis)
    a, b = state[K_A], state[K_B]
    record[PH_SKIDDED] = 1.0
    record[PH_SKID_T] = state[K_T]
    record[PH_SKID_S] = state[K_PATH]
    record[PH_SKID_DX] = -sign * (a * cb + b * sb)
    record[PH_SKID_DY] = a * sb - b * cb
    record[PH_SKID_FRICTION] = state[K_FRICTION]
    record[PH_SKID_LATERAL] = state[K_LATERAL]
    record[PH_SKID_DRAG] = state[K_DRAG]
    record[PH_SKID_STEPS] = steps
    v_par = state[K_VPAR]
    return status, v_par * v_par


@jit
def link_turns(
    i: int,
    beta_ini: float,
    beta_fin: float,
    tr: np.ndarray,
    p: np.ndarray,
    y: np.ndarray,
    rtol: float,
    atol: float,
    max_steps: int,
    record: np.ndarray,
) -> tuple[float, int]:
    """Start turn i (from 0) of a run after the transition that ends turn i − 1.

    ``y`` holds the previous turn's end state (``p`` its parameters) and receives the
    next turn's start state (x, y, t and quadratures zero: each turn is integrated in
    its own frame); ``record`` (length :data:`N_PHASE`) receives what the transition
    did.  The crossover runs straight at β_fin; then the skis pivot by Δβ, at once
    (v → v cos Δβ, eq. str2) or through a skidded phase.  Either way the next turn
    starts at ``β = π − β_fin + Δβ`` (eq. str1).

    Returns ``(β [rad], status)``: ``COMPLETED`` when the next turn can start, else
    the reason the run ends in the transition.
    """
    for j in range(N_PHASE):
        record[j] = 0.0
    u = y[S_U]
    record[PH_U_PIVOT] = u
    if i == 0 or (
        tr[TR_DURATION] <= 0.0 and tr[TR_LENGTH] <= 0.0 and not math.isfinite(tr[TR_LATERAL])
    ):
        beta = start_of_turn(i, beta_ini, beta_fin, tr[TR_STEERING], y)
        record[PH_U_START] = y[S_U]
        return beta, COMPLETED
    along = math.sin(beta_fin) * p[P_TAN_ALPHA] - p[P_MU]
    u, s, t, stopped = straight_segment(u, along, p[P_K], tr[TR_DURATION], tr[TR_LENGTH])
    record[PH_STRAIGHT_T] = t
    record[PH_STRAIGHT_S] = s
    # The direction of motion at β_fin: (−sign cos β, sin β) (eqs. DXDB, DYDB).
    record[PH_STRAIGHT_DX] = -p[P_SIGN] * math.cos(beta_fin) * s
    record[PH_STRAIGHT_DY] = math.sin(beta_fin) * s
    record[PH_U_PIVOT] = u
    y[S_U] = u
    if stopped:
        record[PH_U_START] = 0.0
        return beta_fin, TRANSITION_STOPPED
    steering = tr[TR_STEERING]
    if math.isfinite(tr[TR_LATERAL]) and steering > 0.0:
        beta = math.pi - beta_fin + steering
        status, u = _skid_into(u, beta, p, tr, rtol, atol, max_steps, record)
        for j in range(y.shape[0]):
            y[j] = 0.0
        y[S_U] = u
        record[PH_U_START] = u
        return beta, status
    beta = start_of_turn(i, beta_ini, beta_fin, steering, y)
    record[PH_U_START] = y[S_U]
    return beta, COMPLETED


@internal
def _run_linked_in(
    p: np.ndarray,
    beta_ini: float,
    u_ini: float,
    beta_fin: float,
    tr: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    record: np.ndarray,
) -> tuple[float, int, float, int]:
    """:func:`run_one_linked` in the caller's arrays (``y``: ``N_STATE``; ``work``, ``marg``:
    :func:`carving.core.turn.turn_work`; ``record``: ``N_PHASE``), on views that compiled
    code does not reference-count (as :func:`carving.core.batch.run_in`)."""
    p = borrowed(p)
    tr = borrowed(tr)
    y = borrowed(y)
    work = borrowed(work)
    marg = borrowed(marg)
    record = borrowed(record)
    for j in range(N_STATE):
        y[j] = 0.0
    y[S_U] = u_ini
    beta = beta_ini
    status = COMPLETED
    done = 0
    for i in range(turns):
        beta, status = link_turns(i, beta_ini, beta_fin, tr, p, y, rtol, atol, max_steps, record)
        if status != COMPLETED:
            break
        out = integrate_turn_in(
            p, beta, y, beta_fin, rtol, atol, h_max, max_steps, False, work, marg
        )
        status, beta = out.status, out.beta
        if status != COMPLETED:
            break
        done += 1
    return y[S_U], status, beta, done


@jit
def run_one_linked(
    p: np.ndarray,
    beta_ini: float,
    u_ini: float,
    beta_fin: float,
    tr: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[float, int, float, int]:
    """One run with the transition ``tr``; returns ``(u_end, status, beta_end,
    turns_completed)`` like :func:`carving.core.batch.run_one`, which it equals for an
    instantaneous transition."""
    work, marg = turn_work(N_STATE)
    return _run_linked_in(
        p, beta_ini, u_ini, beta_fin, tr, turns, rtol, atol, h_max, max_steps,
        np.empty(N_STATE), work, marg, np.empty(N_PHASE),
    )  # fmt: skip


@jit_parallel
def _run_many_linked_parallel(
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    transitions: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    m = params.shape[0]
    u_end, beta_end = np.empty(m), np.empty(m)
    status, done = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    for c in numba.prange((m + CHUNK - 1) // CHUNK):
        # One set of work arrays a chunk of CHUNK runs (carving.core.batch._run_chunk).
        y, record = np.empty(N_STATE), np.empty(N_PHASE)
        work, marg = turn_work(N_STATE)
        for i in range(c * CHUNK, min((c + 1) * CHUNK, m)):
            u_end[i], status[i], beta_end[i], done[i] = _run_linked_in(
                params[i], beta_ini[i], u_ini[i], beta_fin[i], transitions[i], turns, rtol,
                atol, h_max, max_steps, y, work, marg, record,
            )  # fmt: skip
    return u_end, status, beta_end, done


def run_many_linked(
    params: np.ndarray,
    beta_ini: np.ndarray,
    u_ini: np.ndarray,
    beta_fin: np.ndarray,
    transitions: np.ndarray,
    turns: int,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`carving.core.batch.run_many` with a transition vector per run (rows of
    ``transitions``, shape ``(m, N_TRANSITION)``), in parallel; the same arrays back."""
    previous = numba.set_parallel_chunksize(SCHEDULE_CHUNKS)
    try:
        return _run_many_linked_parallel(
            params, beta_ini, u_ini, beta_fin, transitions, turns, rtol, atol, h_max, max_steps
        )
    finally:
        numba.set_parallel_chunksize(previous)
