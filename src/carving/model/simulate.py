"""Simulating a run: linked turns integrated by the compiled core, with summaries."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from carving.core import sampling
from carving.core.closure import upper_margin
from carving.core.events import COMPLETED, NO_BALANCE
from carving.core.linked import (
    N_PHASE,
    PH_SKID_DX,
    PH_SKID_DY,
    PH_SKID_T,
    PH_STRAIGHT_DX,
    PH_STRAIGHT_DY,
    PH_STRAIGHT_T,
    link_turns,
)
from carving.core.system import (
    N_FULL,
    P_COS_ALPHA,
    P_K,
    P_MU,
    P_PHYSICAL,
    P_TAN_ALPHA,
    P_TERRAIN,
    Q_DRAG,
    Q_DRAG_TIME,
    Q_FRICTION,
    Q_FRICTION_TIME,
    Q_G,
    Q_G_TIME,
    Q_GEOMETRIC_TIME,
    Q_INV_V,
    Q_PATH,
    Q_V,
    Q_XI,
    S_T,
    S_U,
    S_X,
    S_Y,
    local_coefficients,
)
from carving.core.terrain import T_START
from carving.core.turn import TurnOutcome, integrate_turn, raw_lower_margin
from carving.model.reasons import Termination
from carving.model.results import (
    UNBOUNDED_AT_ZERO_RADIUS,
    UNBOUNDED_AT_ZERO_RADIUS_START,
    RunResult,
    Turn,
    TurnSamples,
    TurnSummary,
)
from carving.model.setup import RunSetup, SolverOptions
from carving.model.terrain_run import terrain_outcome
from carving.model.transition_build import transition_record


def simulate_run(setup: RunSetup, solver: SolverOptions | None = None) -> RunResult:
    """Simulate a run of linked carving turns.

    Parameters
    ----------
    setup : RunSetup
        The run (validated on construction).
    solver : SolverOptions, optional
        Tolerances and sampling; the defaults give about ten significant digits.

    Returns
    -------
    RunResult
        Turns with samples and summaries, and how the run ended; a finite transition
        (``setup.transition``: a crossover, a skidded phase; docs/transitions.md) is in
        ``Turn.transition_after`` of the turn it follows.  Every run is bounded:
        at most ``solver.max_steps`` steps a turn and ``setup.turns`` turns, ending with
        a named reason (``step_limit``, ``step_underflow`` if the solver gives up).

    Examples
    --------
    >>> import carving
    >>> result = carving.simulate_run(carving.run_preset("15deg"))
    >>> result.status.value
    'completed'
    >>> round(result.turns[-1].summary.v_end, 3)  # doctest: +SKIP
    0.97
    """
    solver = solver or SolverOptions()
    params = {True: setup.core_parameters(True), False: setup.core_parameters(False)}
    beta_ini = math.radians(setup.initial_traverse_deg)
    # Each turn is integrated in its own x, y, t (starting at zero) and shifted by where
    # the run is (``origin``): a run's turns are exactly those of simulate_turns.
    state = np.zeros(N_FULL)
    state[S_U] = setup.initial_speed**2
    origin = np.zeros(3)  # x, y, t at the start of the turn
    turns: list[Turn] = []
    record = np.empty(N_PHASE)
    status = Termination.COMPLETED
    p_before = params[True]  # the parameters of the turn before (its direction, sign)
    for i in range(setup.turns):
        right = i % 2 == 0
        law = setup.balance_of(i)
        p = params[right] if law is setup.balance else setup.core_parameters(right, law)
        beta_end = math.radians(setup.turn_end(i))
        if i == 0:
            beta = math.radians(setup.initial_traverse_deg)
        else:
            # The link (eqs. str1, str2, or the finite phases) after the previous turn.
            before = setup.transition_after(i - 1)
            beta, code = link_turns(
                i, beta_ini, math.radians(setup.turn_end(i - 1)), before.core_vector(),
                p_before, state, solver.rtol, solver.atol, solver.max_steps, record,
            )  # fmt: skip
            if not before.is_instantaneous:
                rec = transition_record(turns[-1], before, p_before, record, code, origin, solver)
                turns[-1] = replace(turns[-1], transition_after=rec)
                origin = origin + _displacement(record)
            if code != COMPLETED:
                status = Termination.from_code(code)
                break
        if setup.terrain is not None:
            p = on_profile(p, origin[1])  # where this turn starts down the profile
        out = integrate_turn(
            p,
            beta,
            state,
            beta_end,
            solver.rtol,
            solver.atol,
            solver.max_step,
            solver.max_steps,
            True,
        )
        turn = _build_turn(i + 1, right, p, beta, state, out, solver.samples_per_turn, origin)
        turns.append(turn)
        status = turn.reason
        if not turn.completed:
            break
        state = out.y.copy()
        origin = origin + state[S_X : S_T + 1]
        p_before = p
    scales = setup.skier.scales(setup.parameters.slope_deg) if setup.skier else None
    turns, takeoff, landing = terrain_outcome(setup, turns, scales)
    return RunResult(
        setup=setup,
        solver=solver,
        turns=tuple(turns),
        status=status,
        message=_message(setup, turns, status),
        scales=scales,
        takeoff=takeoff,
        landing=landing,
    )


def _displacement(record: np.ndarray) -> np.ndarray:
    """x, y, t a transition moved the skier by (its crossover and skidded phase)."""
    return np.array(
        [
            record[PH_STRAIGHT_DX] + record[PH_SKID_DX],
            record[PH_STRAIGHT_DY] + record[PH_SKID_DY],
            record[PH_STRAIGHT_T] + record[PH_SKID_T],
        ]
    )


def on_profile(p: np.ndarray, start: float) -> np.ndarray:
    """The parameter vector ``p`` of a terrain run, set in place for a turn starting
    ``start`` [R_sc] down the profile (the run starts at the profile's start; a turn's
    vector is used only until the next turn sets it)."""
    p[int(p[P_TERRAIN]) + T_START] = start
    return p


def _message(setup: RunSetup, turns: list[Turn], status: Termination) -> str:
    last = turns[-1]
    if last.transition_after is not None and not last.transition_after.completed:
        tr = last.transition_after.summary
        return (
            f"the transition after turn {last.index} ({last.direction}) ended the run with "
            f"v = {tr.v_out:.4g} V_sc: {status.message}"
        )
    if last.completed:
        n = len(turns)
        return f"all {n} turn{'s' if n > 1 else ''} completed"
    s = last.summary
    where = (
        f"could not start at beta = {s.beta_start_deg:.2f} deg"
        if s.steps == 0
        else f"ended at beta = {s.beta_end_deg:.2f} deg"
    )
    return (
        f"turn {last.index} ({last.direction}) {where} with v = {s.v_end:.4g} V_sc: "
        f"{last.reason.message}"
    )


def _build_turn(
    index: int,
    right: bool,
    p: np.ndarray,
    beta0: float,
    start: np.ndarray,
    out: TurnOutcome,
    n_samples: int,
    origin: np.ndarray,
) -> Turn:
    """Samples and summary of one integrated turn."""
    span = out.beta - beta0
    grid = np.linspace(beta0, out.beta, n_samples) if span > 0.0 else np.array([beta0])
    table, extrema = sampling.sample_turn(out.nodes_beta, out.nodes_y, out.dense, p, grid)
    unbounded = ends_at_zero_radius(p, out)
    summary = _summary(p, beta0, start, out, table, extrema, unbounded)
    if unbounded:
        # R = 0 at the end (not the rounding left of the root's location), where
        # g = cos α / cos Φ has no value.
        table[-1, sampling.C_R] = 0.0
        table[-1, sampling.C_G] = math.inf
    u = np.maximum(table[:, sampling.C_U], 0.0)
    samples = TurnSamples(
        beta=grid,
        t=table[:, sampling.C_T] + origin[2],
        x=table[:, sampling.C_X] + origin[0],
        y=table[:, sampling.C_Y] + origin[1],
        v=np.sqrt(u),
        R=table[:, sampling.C_R].copy(),
        psi=np.arctan(table[:, sampling.C_TAN_PSI]),
        phi=np.arctan(table[:, sampling.C_TAN_PHI]),
        g_force=table[:, sampling.C_G].copy(),
    )
    return Turn(
        index=index,
        direction="right" if right else "left",
        reason=Termination.from_code(out.status),
        samples=samples,
        summary=summary,
    )


#: The balance margin below which a turn that lost its balance ended on the margin's
#: root (located to about 1e-14 of a step); a turn ended by a balance schedule's jump at
#: a breakpoint (core/turn.py) has a finite margin under the law it ended in.
_ROOT_MARGIN = 1e-9


def ends_at_zero_radius(p: np.ndarray, out: TurnOutcome) -> bool:
    """Whether a turn ended where balance is lost with the turn radius going to zero.

    The balance margin ``1 − a'² + min(b', 0)²`` (eq. cc1d) vanishes in two ways: for
    ``b' < 0`` where the two roots merge, at a finite R, and for ``b' ≥ 0`` where
    ``a' → 1``, where R ≈ (1 − a')/b' → 0 and the g-force ``cos α / cos Φ`` and the
    β-averages of 1/R, g and μ/cos Φ grow without bound (docs/model.md).  This is the
    second case: a turn ended (or could not start) with ``no_balance`` on the margin's
    root with ``b' ≥ 0``.
    """
    if out.status != NO_BALANCE:
        return False
    cb, sb = math.cos(out.beta), math.sin(out.beta)
    ap, bp, *_ = local_coefficients(cb, sb, float(out.y[S_U]), float(out.y[S_Y]), p)
    return bp >= 0.0 and upper_margin(ap, bp) <= _ROOT_MARGIN


def _beta_means(
    p: np.ndarray, beta0: float, start: np.ndarray, out: TurnOutcome, table: np.ndarray
) -> tuple[float, ...]:
    """Means over β of v, 1/R, g and the three terms of the energy balance, and the
    counter-inclined fraction of the turn."""
    end, beta1 = out.y, out.beta
    span = beta1 - beta0
    tan_alpha = float(p[P_TAN_ALPHA])
    if span > 0.0:
        return (
            end[Q_V] / span,
            end[Q_XI] / span,
            end[Q_G] / span,
            end[Q_FRICTION] / span,
            end[Q_DRAG] / span,
            tan_alpha * (math.cos(beta0) - math.cos(beta1)) / span,
            out.counter_inclined / span,
        )
    # A turn that could not start: the mean over a vanishing range is the point value.
    lower = raw_lower_margin(beta0, start[S_U], p)
    return (
        math.sqrt(max(start[S_U], 0.0)),
        1.0 / max(float(table[0, sampling.C_R]), 1e-300),  # R = 0: see ends_at_zero_radius
        table[0, sampling.C_G],
        float(p[P_MU]) * table[0, sampling.C_G] / float(p[P_COS_ALPHA]),
        float(p[P_K]) * start[S_U],
        tan_alpha * math.sin(beta0),
        1.0 if lower < 0.0 and p[P_PHYSICAL] == 0.0 else 0.0,
    )


def _exceeds_extrema(means: tuple[float, ...], r_min: float, g_max: float) -> bool:
    """Whether the β-means of 1/R or g exceed their largest value over the turn, which no
    mean can: the quadratures are summed with the steps' stages, and a stage that probes
    past a boundary of the feasible region (R ≤ 0 there, 1/R guarded to 1e300 in
    ``core.system.rhs_trig``) spoils them, though not the state under error control."""
    _v, mean_xi, mean_g, *_rest = means
    slack = 1.0 + 1e-6
    return bool(mean_xi > slack / max(r_min, 1e-300) or mean_g > slack * g_max)


#: Gauss–Legendre points per step of :func:`_requadrature`.
_GAUSS_POINTS = 8


def _requadrature(
    p: np.ndarray, beta0: float, out: TurnOutcome, means: tuple[float, ...]
) -> tuple[float, ...]:
    """The β-means of 1/R, g and μ/cos Φ again, by Gauss–Legendre quadrature of each step
    on the continuous extension (interior points only), where the integrator's own
    quadratures were spoilt (:func:`_exceeds_extrema`)."""
    nodes = out.nodes_beta
    x, w = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    lo, hi = nodes[:-1, None], nodes[1:, None]
    betas = (0.5 * (hi - lo) * x + 0.5 * (hi + lo)).ravel()
    weights = (0.5 * (hi - lo) * w).ravel()
    table, _extrema = sampling.sample_turn(nodes, out.nodes_y, out.dense, p, betas)
    R = np.maximum(table[:, sampling.C_R], 1e-300)
    g = table[:, sampling.C_G]
    span = out.beta - beta0
    mean_xi = float(weights @ (1.0 / R)) / span
    mean_g = float(weights @ g) / span
    friction = float(p[P_MU]) * mean_g / float(p[P_COS_ALPHA])
    mean_v, _xi, _g, _friction, drag, geometric, counter = means
    return mean_v, mean_xi, mean_g, friction, drag, geometric, counter


def _time_means(
    out: TurnOutcome, duration: float, beta_means: tuple[float, ...]
) -> tuple[float, ...]:
    """Means over time of v, 1/R, g and the three terms of the energy balance."""
    end = out.y
    if duration > 0.0:
        return (
            end[Q_PATH] / duration,
            end[Q_INV_V] / duration,
            end[Q_G_TIME] / duration,
            end[Q_GEOMETRIC_TIME] / duration,
            end[Q_FRICTION_TIME] / duration,
            end[Q_DRAG_TIME] / duration,
        )
    mean_v, mean_xi, mean_g, friction, drag, geometric, _counter = beta_means
    return mean_v, mean_xi, mean_g, geometric, friction, drag


def _summary(
    p: np.ndarray,
    beta0: float,
    start: np.ndarray,
    out: TurnOutcome,
    table: np.ndarray,
    extrema: np.ndarray,
    at_zero_radius: bool = False,
) -> TurnSummary:
    """The summary of one integrated turn; with ``at_zero_radius`` (see
    :func:`ends_at_zero_radius`) the unbounded quantities are ``inf`` and named in
    ``TurnSummary.unbounded``."""
    end, beta1 = out.y, out.beta
    (b_r, r_min), (b_phi, tphi_max), (b_g, g_max) = (
        extrema[sampling.MIN_RADIUS],
        extrema[sampling.MAX_TAN_PHI],
        extrema[sampling.MAX_G_FORCE],
    )
    duration = float(end[S_T] - start[S_T])
    means = _beta_means(p, beta0, start, out, table)
    if not at_zero_radius and _exceeds_extrema(means, r_min, g_max):
        means = _requadrature(p, beta0, out, means)
    mean_v, mean_xi, mean_g, friction, drag, geometric, counter_fraction = means
    t_v, t_xi, t_g, t_geo, t_fr, t_dr = _time_means(out, duration, means)
    unbounded: tuple[str, ...] = ()
    if at_zero_radius:
        unbounded = tuple(UNBOUNDED_AT_ZERO_RADIUS)
        g_max = mean_xi = mean_g = friction = math.inf
        if not duration > 0.0:  # could not start: the time averages are the point values
            unbounded += tuple(UNBOUNDED_AT_ZERO_RADIUS_START)
            t_xi = t_g = t_fr = math.inf
        b_r = b_g = beta1  # R reaches 0 at the end, where g is unbounded
        r_min = 0.0
    return TurnSummary(
        beta_start_deg=math.degrees(beta0),
        beta_end_deg=math.degrees(beta1),
        v_start=math.sqrt(max(start[S_U], 0.0)),
        v_end=math.sqrt(max(end[S_U], 0.0)),
        R_min=float(r_min),
        beta_at_R_min_deg=math.degrees(b_r),
        psi_max_deg=math.degrees(math.acos(min(max(r_min, -1.0), 1.0))),
        beta_at_psi_max_deg=math.degrees(b_r),
        phi_max_deg=math.degrees(math.atan(tphi_max)),
        beta_at_phi_max_deg=math.degrees(b_phi),
        g_max=float(g_max),
        beta_at_g_max_deg=math.degrees(b_g),
        mean_v=float(mean_v),
        mean_inv_R=float(mean_xi),
        mean_g=float(mean_g),
        time_mean_v=float(t_v),
        time_mean_inv_R=float(t_xi),
        time_mean_g=float(t_g),
        duration=duration,
        path_length=float(end[Q_PATH]),
        dx=float(end[S_X] - start[S_X]),
        dy=float(end[S_Y] - start[S_Y]),
        counter_inclined_fraction=float(counter_fraction),
        geometric_term=float(geometric),
        friction_term=float(friction),
        drag_term=float(drag),
        time_geometric_term=float(t_geo),
        time_friction_term=float(t_fr),
        time_drag_term=float(t_dr),
        steps=int(out.n_steps),
        unbounded=unbounded,
    )
