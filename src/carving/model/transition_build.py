"""The record of a finite transition from what the compiled link did, with its path.

:func:`carving.core.linked.link_turns` computes a transition and fills a vector of
numbers (``PH_*``); :func:`transition_record` turns it into a
:class:`~carving.model.transition_record.TransitionRecord` and samples the path of its
phases with the same formulas (the closed form of the crossover, the skid integrator
stopped on its way), so that the samples end exactly where the link ended.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.events import COMPLETED
from carving.core.linked import (
    PH_SKID_DRAG,
    PH_SKID_DX,
    PH_SKID_DY,
    PH_SKID_FRICTION,
    PH_SKID_LATERAL,
    PH_SKID_S,
    PH_SKID_STEPS,
    PH_SKID_T,
    PH_SKIDDED,
    PH_STRAIGHT_DX,
    PH_STRAIGHT_DY,
    PH_STRAIGHT_S,
    PH_STRAIGHT_T,
    PH_U_PIVOT,
    PH_U_START,
)
from carving.core.system import P_K, P_MU, P_SIGN, P_TAN_ALPHA
from carving.core.transition_phase import (
    K_A,
    K_B,
    K_T,
    K_VPAR,
    N_SKID,
    skid_phase,
    straight_after_time,
)
from carving.model.reasons import Termination
from carving.model.results import Turn
from carving.model.setup import SolverOptions
from carving.model.transition_record import (
    PHASE_SKID,
    PHASE_STRAIGHT,
    TransitionPath,
    TransitionRecord,
    TransitionSummary,
    dissipation,
    share,
)
from carving.model.transitions import Transition

#: Samples of each phase of a transition's path.
PHASE_SAMPLES = 17


def transition_record(
    turn: Turn,
    transition: Transition,
    p: np.ndarray,
    record: np.ndarray,
    code: int,
    origin: np.ndarray,
    solver: SolverOptions,
) -> TransitionRecord:
    """The record of the transition after ``turn`` (its core parameters ``p``) that the
    link wrote into ``record`` with status ``code``; ``origin`` is x, y, t at the turn's
    end [R_sc, R_sc, T_sc] (before the transition); ``solver`` the tolerances the link used."""
    s = turn.summary
    tan_alpha = float(p[P_TAN_ALPHA])
    u_in = s.v_end**2
    beta_fin = math.radians(s.beta_end_deg)
    u_pivot, u_out = float(record[PH_U_PIVOT]), float(record[PH_U_START])
    skidded = bool(record[PH_SKIDDED])
    crossover_loss = dissipation(u_in, u_pivot, float(record[PH_STRAIGHT_DY]), tan_alpha)
    skid_work = float(record[PH_SKID_FRICTION] + record[PH_SKID_LATERAL] + record[PH_SKID_DRAG])
    if skidded:
        pivot_loss = skid_work
    elif code == COMPLETED:
        pivot_loss = 0.5 * (u_pivot - u_out)  # v² sin² Δβ / 2 (eq. str2)
    else:
        pivot_loss = 0.0
    turn_loss = dissipation(s.v_start**2, u_in, s.dy, tan_alpha)
    summary = TransitionSummary(
        reason=Termination.from_code(code).value,
        steering_deg=transition.steering_deg,
        v_in=s.v_end,
        v_pivot=math.sqrt(max(u_pivot, 0.0)),
        v_out=math.sqrt(max(u_out, 0.0)),
        crossover_duration=float(record[PH_STRAIGHT_T]),
        crossover_length=float(record[PH_STRAIGHT_S]),
        crossover_dx=float(record[PH_STRAIGHT_DX]),
        crossover_dy=float(record[PH_STRAIGHT_DY]),
        crossover_dissipation=crossover_loss,
        skidded=skidded,
        skid_duration=float(record[PH_SKID_T]),
        skid_length=float(record[PH_SKID_S]),
        skid_dx=float(record[PH_SKID_DX]),
        skid_dy=float(record[PH_SKID_DY]),
        skid_friction_work=float(record[PH_SKID_FRICTION]),
        skid_lateral_work=float(record[PH_SKID_LATERAL]),
        skid_drag_work=float(record[PH_SKID_DRAG]),
        skid_dissipation=skid_work,
        pivot_dissipation=pivot_loss,
        turn_dissipation=turn_loss,
        skid_share=share(skid_work, turn_loss + crossover_loss + pivot_loss),
        skid_steps=int(record[PH_SKID_STEPS]),
    )
    path = _path(summary, transition, p, beta_fin, u_in, origin, solver)
    return TransitionRecord(summary, path)


def _path(
    s: TransitionSummary,
    transition: Transition,
    p: np.ndarray,
    beta_fin: float,
    u_in: float,
    origin: np.ndarray,
    solver: SolverOptions,
) -> TransitionPath:
    """The transition's path: the crossover sampled evenly in time, then the skidded
    phase sampled evenly in the speed across the skis."""
    parts: list[tuple[np.ndarray, ...]] = []
    sign = float(p[P_SIGN])
    if s.crossover_duration > 0.0:
        along = math.sin(beta_fin) * float(p[P_TAN_ALPHA]) - float(p[P_MU])
        times = np.linspace(0.0, s.crossover_duration, PHASE_SAMPLES)
        states = [straight_after_time(u_in, along, float(p[P_K]), float(t)) for t in times]
        u = np.array([st[0] for st in states])
        dist = np.array([st[1] for st in states])
        parts.append(
            (
                np.full(PHASE_SAMPLES, beta_fin),
                origin[2] + times,
                origin[0] - sign * math.cos(beta_fin) * dist,
                origin[1] + math.sin(beta_fin) * dist,
                np.sqrt(np.maximum(u, 0.0)),
                np.full(PHASE_SAMPLES, PHASE_STRAIGHT),
            )
        )
    if s.skidded:
        start = origin + np.array([s.crossover_dx, s.crossover_dy, s.crossover_duration])
        parts.append(_skid_samples(s, transition, p, beta_fin, start, solver))
    if not parts:
        empty = np.empty(0)
        return TransitionPath(empty, empty, empty, empty, empty, np.empty(0, dtype=str))
    return TransitionPath(*(np.concatenate([part[k] for part in parts]) for k in range(6)))


def _skid_samples(
    s: TransitionSummary,
    transition: Transition,
    p: np.ndarray,
    beta_fin: float,
    start: np.ndarray,
    solver: SolverOptions,
) -> tuple[np.ndarray, ...]:
    """Samples of the skidded phase from ``start`` (x, y, t), each integrated from the
    phase's start to its speed across the skis (the last: the phase's end)."""
    assert transition.skid is not None
    u = s.v_pivot**2
    steering = transition.steering
    beta_skis = math.pi - beta_fin + steering
    w0 = s.v_pivot * math.sin(steering)
    sign = -float(p[P_SIGN])  # the next turn's direction
    cb, sb = math.cos(beta_skis), math.sin(beta_skis)
    out = np.empty(N_SKID)
    rows = []
    for w_end in np.linspace(w0, 0.0, PHASE_SAMPLES):
        skid_phase(
            u, steering, beta_skis, float(p[P_TAN_ALPHA]), float(p[P_MU]), float(p[P_K]),
            transition.skid.lateral_resistance, float(w_end), solver.rtol, solver.atol,
            solver.max_steps, out,
        )  # fmt: skip
        a, b = out[K_A], out[K_B]
        w = float(w_end) if out[K_VPAR] > 0.0 else 0.0
        rows.append(
            (
                beta_skis - math.atan2(w, out[K_VPAR]),
                start[2] + out[K_T],
                start[0] - sign * (a * cb + b * sb),
                start[1] + a * sb - b * cb,
                math.hypot(out[K_VPAR], w),
            )
        )
    arr = np.array(rows)
    return (*(arr[:, k] for k in range(5)), np.full(len(rows), PHASE_SKID))
