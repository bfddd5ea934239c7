"""Integration of one carving turn, with event location on the dense output.

:func:`integrate_turn` advances the system of :mod:`carving.core.system` in the
traverse angle β from the start of a turn to its end with the Dormand–Prince
8(5,3) pair of :mod:`carving.core.dop853` and adaptive steps.  After every accepted
step it evaluates the margins of :mod:`carving.core.events` at the step's end
and, where a margin curves towards zero inside the step, at mid-step and at its
interior minimum; where one has become negative it finds the first crossing
with Brent's method on the step's continuous extension and ends the turn there.
The turn end β_fin itself is not searched for: the last step is cut to land on
it exactly.  So are the breakpoints of a balance schedule (:mod:`carving.core.schedule`),
where the law jumps or has a kink: the step is cut to end on one, and the integration
restarts there with the next segment's law (margins checked anew, the next step screened).

With the squared root policy it also measures, by the same root-finding, the
β-length of the turn during which the skier is counter-inclined (lower margin
``a' + b' < 0``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from carving.core.borrowed import borrowed
from carving.core.closure import lower_margin
from carving.core.dop853 import (
    DENSE_STAGES,
    ERROR_ORDER,
    N_DENSE,
    N_EXTENDED,
    N_STAGES,
    dense_coefficients,
    dense_component,
    dense_state,
    error_norm,
    initial_step,
    step,
    step4,
    truncate_dense,
)
from carving.core.events import (
    BALANCE_MARGIN_MIN,
    COMPLETED,
    N_MARGINS,
    NO_BALANCE,
    STEP_LIMIT,
    STEP_UNDERFLOW,
    margins_local,
)
from carving.core.jit import formula, inlined, internal, jit
from carving.core.schedule import (
    first_segment,
    lands_on_breakpoints,
    next_segment,
    pin_segment,
    segment_end,
)
from carving.core.system import (
    N_STATE,
    P_PHYSICAL,
    P_SCHEDULE,
    S_U,
    S_Y,
    local_coefficients,
    rhs,
)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ROOT_XTOL = 1e-14  #: tolerance in θ (fraction of a step) of event location


@formula
def raw_lower_margin(beta: float, u: float, p: np.ndarray) -> float:
    """``a' + b'`` at the start of a turn regardless of the root policy (for
    counter-inclination); see :func:`raw_lower_margin_local`."""
    return raw_lower_margin_local(math.cos(beta), math.sin(beta), u, 0.0, p)


@formula
def raw_lower_margin_local(cb: float, sb: float, u: float, y_fall: float, p: np.ndarray) -> float:
    """``a' + b'`` at a point of a turn (cos β, sin β, u and the turn's own distance down
    the fall line, :func:`carving.core.system.local_coefficients`)."""
    ap, bp, _a, _b, _drive, _normal = local_coefficients(cb, sb, u, y_fall, p)
    return lower_margin(ap, bp)


@internal
def _dense_point(
    beta: float, h: float, rc: np.ndarray, theta: float
) -> tuple[float, float, float, float]:
    """``(cos β, sin β, u, y)`` at fraction θ of a step on its continuous extension."""
    b = beta + theta * h
    return (
        math.cos(b),
        math.sin(b),
        dense_component(rc, S_U, theta),
        dense_component(rc, S_Y, theta),
    )


@internal
def _event_value(
    j: int, beta: float, h: float, rc: np.ndarray, theta: float, p: np.ndarray, scratch: np.ndarray
) -> float:
    """Margin j at fraction θ of the step; j = −1 is the raw lower margin."""
    cb, sb, u, yf = _dense_point(beta, h, rc, theta)
    if j < 0:
        return raw_lower_margin_local(cb, sb, u, yf, p)
    margins_local(cb, sb, u, yf, p, scratch)
    return scratch[j]


@internal
def _locate(
    j: int,
    beta: float,
    h: float,
    rc: np.ndarray,
    p: np.ndarray,
    ta: float,
    tb: float,
    fa: float,
    fb: float,
    scratch: np.ndarray,
) -> float:
    """Root θ ∈ [ta, tb] of margin j along the continuous extension (Brent's method).

    ``fa`` and ``fb`` are the margin at ``ta`` and ``tb`` and have opposite
    signs, ``fa ≥ 0``.  Returns the end of the final bracket on the side where
    the margin is still non-negative, so the state returned is feasible.
    """
    a, b, c = ta, tb, ta
    f_a, f_b, f_c = fa, fb, fa
    d = b - a
    e = d
    for _ in range(200):
        if (f_b > 0.0 and f_c > 0.0) or (f_b < 0.0 and f_c < 0.0):
            c, f_c = a, f_a
            d = b - a
            e = d
        if abs(f_c) < abs(f_b):
            a, b, c = b, c, b
            f_a, f_b, f_c = f_b, f_c, f_b
        tol = 2.0 * 2.2e-16 * abs(b) + 0.5 * ROOT_XTOL
        m = 0.5 * (c - b)
        if abs(m) <= tol or f_b == 0.0:
            break
        if abs(e) >= tol and abs(f_a) > abs(f_b):
            s = f_b / f_a
            if a == c:
                pp = 2.0 * m * s
                q = 1.0 - s
            else:
                q = f_a / f_c
                r = f_b / f_c
                pp = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if pp > 0.0:
                q = -q
            else:
                pp = -pp
            if 2.0 * pp < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = pp / q
            else:
                d = m
                e = d
        else:
            d = m
            e = d
        a, f_a = b, f_b
        if abs(d) > tol:
            b += d
        else:
            b += tol if m > 0.0 else -tol
        b = min(max(b, ta), tb)
        f_b = _event_value(j, beta, h, rc, b, p, scratch)
    # Return the bracket end on the feasible side.
    if f_b >= 0.0:
        return b
    return c


@internal
def _dips(m_prev: float, m0: float, m1: float, h_prev: float, h: float) -> bool:
    """Whether the parabola through a margin at the last three step ends (β − h_prev, β,
    β + h) has its minimum inside the current step, below half the smaller end value."""
    if m_prev == m0 and m0 == m1:
        return False  # constant, as is every disabled limit: no divisions needed
    # The sign of the curvature c2 is that of its numerator (h + h_prev > 0): a parabola
    # that is not convex is ruled out before the third division (the same decisions).
    curvature = (m1 - m0) / h + (m_prev - m0) / h_prev
    if curvature <= 0.0:
        return False
    c2 = curvature / (h + h_prev)
    if c2 <= 0.0:
        return False
    c1 = (m1 - m0) / h - c2 * h
    xv = -0.5 * c1 / c2
    if not 0.0 < xv < h:
        return False
    return m0 + xv * (c1 + c2 * xv) < 0.5 * min(m0, m1)


@internal
def _interior_minimum(
    j: int,
    beta: float,
    h: float,
    rc: np.ndarray,
    p: np.ndarray,
    guess: float,
    scratch: np.ndarray,
) -> tuple[float, float]:
    """θ and value of the minimum of margin j inside a step, by golden-section search
    on the continuous extension over ``guess ± 0.25``."""
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    lo = max(guess - 0.25, 0.0)
    hi = min(guess + 0.25, 1.0)
    x1 = hi - g * (hi - lo)
    x2 = lo + g * (hi - lo)
    f1 = _event_value(j, beta, h, rc, x1, p, scratch)
    f2 = _event_value(j, beta, h, rc, x2, p, scratch)
    for _ in range(60):
        if f1 < 0.0 or f2 < 0.0 or hi - lo <= ROOT_XTOL:
            break
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = _event_value(j, beta, h, rc, x1, p, scratch)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = _event_value(j, beta, h, rc, x2, p, scratch)
    # Any point below zero will do: the crossing is then bracketed by [0, that point].
    return (x1, f1) if f1 <= f2 else (x2, f2)


@internal
def _lower_crossing(
    beta: float, h: float, rc: np.ndarray, p: np.ndarray, tb: float, rising: bool
) -> float:
    """θ ∈ [0, tb] where the raw lower margin changes sign inside a step (bisection).

    Used only to measure the counter-inclined part of a turn, never to end one.
    """
    lo, hi = 0.0, tb
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        cb, sb, u, yf = _dense_point(beta, h, rc, mid)
        negative = raw_lower_margin_local(cb, sb, u, yf, p) < 0.0
        if negative == rising:
            lo = mid
        else:
            hi = mid
        if hi - lo <= ROOT_XTOL:
            break
    return 0.5 * (lo + hi)


class TurnOutcome(NamedTuple):
    """What :func:`integrate_turn` returns (a named tuple, so compiled code can build it).

    Attributes
    ----------
    status : int
        A termination code of :mod:`carving.core.events`.
    beta : float
        Traverse angle where the turn ended [rad].
    y : ndarray
        State there.
    n_steps : int
        Accepted steps.
    nodes_beta, nodes_y, dense : ndarray
        With ``store``: β and state at the ``n_steps + 1`` step ends, and the
        (n_steps, 8, n) coefficients of the continuous extensions
        (:mod:`carving.core.dop853`); empty otherwise.
    counter_inclined : float
        β-length of the turn with ``a' + b' < 0`` [rad].
    n_rhs, n_rejected : int
        Right-hand-side evaluations and rejected steps.
    """

    status: int
    beta: float
    y: np.ndarray
    n_steps: int
    nodes_beta: np.ndarray
    nodes_y: np.ndarray
    dense: np.ndarray
    counter_inclined: float
    n_rhs: int
    n_rejected: int


# Element-wise copies: numba's slice assignment checks shapes with a formatted error
# message, and compiling that formatting costs several seconds on the first run.
@internal
def _copy_1d(dst: np.ndarray, src: np.ndarray) -> None:
    for i in range(src.shape[0]):
        dst[i] = src[i]


@internal
def _copy_row(a: np.ndarray, dst: int, src: int) -> None:
    """Row ``src`` of the 2-D ``a`` into its row ``dst``, cutting no views: compiled code
    counts the references to each view it cuts (a call each way), once a step here."""
    for i in range(a.shape[1]):
        a[dst, i] = a[src, i]


@internal
def _copy_2d(dst: np.ndarray, src: np.ndarray) -> None:
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@internal
def _start_event(beta: float, y: np.ndarray, p: np.ndarray, m_start: np.ndarray) -> int:
    """Code of the first margin already violated at the start (COMPLETED if none).

    On the upper limit itself (zero balance margin: R = 0 or a double root) there is no
    turn.  A margin that is NaN (parameters beyond what float64 represents) counts as
    violated, so such a turn ends at once instead of stepping on NaN.
    """
    margins_local(math.cos(beta), math.sin(beta), y[S_U], y[S_Y], p, m_start)
    for j in range(N_MARGINS):
        if not m_start[j] >= 0.0 or (j == NO_BALANCE - 1 and m_start[j] <= BALANCE_MARGIN_MIN):
            return j + 1
    return COMPLETED


@internal
def _needs_screen(
    m_prev: np.ndarray, m_start: np.ndarray, m_end: np.ndarray, h_prev: float, h: float
) -> bool:
    """Whether a step is looked at mid-step: always the first one, and any step where the
    parabola through a margin at the last three step ends dips inside it."""
    if h_prev == 0.0:
        return True
    for j in range(N_MARGINS):  # noqa: SIM110 - numba compiles no generator for any()
        if _dips(m_prev[j], m_start[j], m_end[j], h_prev, h):
            return True
    return False


@internal
def _first_event(
    beta: float,
    h: float,
    rc: np.ndarray,
    p: np.ndarray,
    screen: bool,
    m_start: np.ndarray,
    m_mid: np.ndarray,
    m_end: np.ndarray,
    scratch: np.ndarray,
) -> tuple[float, int]:
    """θ and code of the earliest event inside an accepted step (θ = 2, COMPLETED: none).

    A margin that is negative at the step's end is bracketed at once.  One that dips
    below zero and recovers within the step (an interior peak of Φ or g, a trough of R)
    is caught, on a screened step, by its value at mid-step, or, where the parabola
    through the three values of this step dips deep enough, by a golden-section search
    for the minimum.
    """
    if screen:
        cb, sb, u, yf = _dense_point(beta, h, rc, 0.5)
        margins_local(cb, sb, u, yf, p, m_mid)
    theta_event = 2.0
    code = COMPLETED
    for j in range(N_MARGINS):
        m0, mh, m1 = m_start[j], m_mid[j], m_end[j]
        tb, fb = 2.0, 0.0
        if screen and mh < 0.0:
            tb, fb = 0.5, mh
        elif m1 < 0.0:
            tb, fb = 1.0, m1
        elif screen:
            c1 = 4.0 * mh - 3.0 * m0 - m1
            c2 = 2.0 * (m0 + m1) - 4.0 * mh
            if c2 > 0.0:
                tv = -0.5 * c1 / c2
                if 0.0 < tv < 1.0 and m0 + tv * (c1 + c2 * tv) < 0.25 * min(m0, m1):
                    tmin, fmin = _interior_minimum(j, beta, h, rc, p, tv, scratch)
                    if fmin < 0.0:
                        tb, fb = tmin, fmin
        if tb <= 1.0:
            th = _locate(j, beta, h, rc, p, 0.0, tb, m0, fb, scratch)
            if th < theta_event:
                theta_event = th
                code = j + 1
    return theta_event, code


@internal
def _counter_inclined_part(
    beta: float,
    h: float,
    rc: np.ndarray,
    p: np.ndarray,
    theta_stop: float,
    low0: float,
    low1: float,
) -> float:
    """β-length inside a step of the part with ``a' + b' < 0``, given the raw lower margin
    at the step's start (``low0``) and where the step stops (``low1``)."""
    if low0 < 0.0 and low1 < 0.0:
        return theta_stop * h
    if (low0 < 0.0) != (low1 < 0.0):
        th = _lower_crossing(beta, h, rc, p, theta_stop, low0 < 0.0)
        return th * h if low0 < 0.0 else (theta_stop - th) * h
    return 0.0


@internal
def _grown(
    nodes_beta: np.ndarray, nodes_y: np.ndarray, dense: np.ndarray, n_steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Copies of the stored steps with twice the room."""
    cap = 2 * dense.shape[0]
    n = nodes_y.shape[1]
    nb = np.empty(cap + 1)
    ny = np.empty((cap + 1, n))
    nd = np.empty((cap, N_DENSE, n))
    _copy_1d(nb, nodes_beta[: n_steps + 1])
    _copy_2d(ny, nodes_y[: n_steps + 1])
    for i in range(n_steps):
        _copy_2d(nd[i], dense[i])
    return nb, ny, nd


@internal
def _step_factor(err: float, previous_rejected: bool) -> float:
    """Factor of the next step size after an accepted step with error norm ``err``."""
    factor = SAFETY * err ** (-1.0 / (ERROR_ORDER + 1)) if err > 0.0 else MAX_FACTOR
    factor = min(MAX_FACTOR, max(MIN_FACTOR, factor))
    if previous_rejected:
        factor = min(factor, 1.0)
    return factor


#: Relative margin of the short cuts of :func:`_next_step`: an error norm this much below
#: a threshold moves ``SAFETY · err^(−1/8)`` 0.13 % past the clamp it is compared with,
#: far more than the few units in the last place by which ``pow`` and the products round.
SHORT_CUT_MARGIN = 0.99
#: Error norm below which ``SAFETY · err^(−1/8) > 1`` for certain (after a rejected step
#: the factor is then 1).
ERR_FACTOR_ONE = SHORT_CUT_MARGIN * SAFETY ** (ERROR_ORDER + 1)


@inlined
def _next_step(h: float, err: float, previous_rejected: bool, h_max: float) -> float:
    """The next step size after an accepted step of size h with error norm ``err``:
    ``min(h · _step_factor(err, previous_rejected), h_max)``, bit for bit.

    Most steps of a turn run at the largest step, and there the factor's power (a call
    of ``pow``, on the path from one step to the next) decides nothing: where the
    factor surely exceeds ``h_max / h`` (``err ≤ (SAFETY h / h_max)⁸`` with a margin,
    :data:`SHORT_CUT_MARGIN`) the step is ``h_max``, and after a rejected step where it
    surely exceeds 1 (then clamped to 1) the step stays h.  Only the other steps
    compute the power.  Both tests are one comparison, so that the next step's stages
    need not wait for the error norm where the branch is predicted.
    """
    if previous_rejected:
        if err <= ERR_FACTOR_ONE:
            return min(h * 1.0, h_max)
    elif h * MAX_FACTOR >= h_max:
        # SAFETY · err^(−1/8) ≥ h_max / h  ⟺  err ≤ (SAFETY h / h_max)⁸; and the clamp
        # at MAX_FACTOR still gives at least h_max (h · MAX_FACTOR ≥ h_max).
        q = SAFETY * h / h_max
        q2 = q * q
        q4 = q2 * q2
        if err <= SHORT_CUT_MARGIN * (q4 * q4):
            return h_max
    return min(h * _step_factor(err, previous_rejected), h_max)


#: Rows of the work array of a turn (:func:`turn_work`): the stages, the continuous
#: extension, and two states.
N_WORK = N_EXTENDED + N_DENSE + 2
#: Rows of the margins' work array: at the step's end, scratch, at its start, mid-step,
#: at the previous step's start.
N_MARGIN_ROWS = 5


@internal
def turn_work(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The work arrays of a turn with an n-component state: ``(work, margins)`` of shapes
    ``(N_WORK, n)`` and ``(N_MARGIN_ROWS, N_MARGINS)`` (contents undefined)."""
    return np.empty((N_WORK, n)), np.empty((N_MARGIN_ROWS, N_MARGINS))


@internal
def integrate_turn_compiled(
    p: np.ndarray,
    beta0: float,
    y0: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    store: bool,
) -> TurnOutcome:
    """Integrate one turn from β₀ to ``beta_end`` or to the first event.

    The work is bounded: at most ``max_steps`` accepted steps (then ``STEP_LIMIT``), and
    the rejected steps between two accepted ones shrink the step geometrically until it
    falls below the resolution of β (then ``STEP_UNDERFLOW``).

    Parameters
    ----------
    p : ndarray
        Parameter vector (:func:`carving.core.system.pack_parameters`).
    beta0 : float
        Traverse angle at the start of the turn [rad].
    y0 : ndarray
        State at the start: 4 components (u, x, y, t), or 15 with quadratures
        (which should start at zero).
    beta_end : float
        Traverse angle at which the turn is complete, β_fin [rad], > β₀.
    rtol, atol : float
        Relative and absolute tolerances of the local error.
    h_max : float
        Largest step [rad].
    max_steps : int
        Largest number of accepted steps.
    store : bool
        Keep the nodes and continuous extensions of all steps (for sampling).

    Returns
    -------
    TurnOutcome
        Termination code, end state, step counts and (with ``store``) the stored steps.
    """
    work, marg = turn_work(y0.shape[0])
    return integrate_turn_in(
        p, beta0, y0.copy(), beta_end, rtol, atol, h_max, max_steps, store, work, marg
    )


# --- A turn in progress, one step at a time ------------------------------------------------
# The loop of a turn is split into three parts over the turn's state (one row of floats,
# :data:`N_TURN`): :func:`turn_begin` (the checks at the start and the first step size),
# :func:`turn_before_step` (the step size cut to land on β_fin or a breakpoint) and
# :func:`turn_after_step` (error norm, acceptance, events, the next step size).  The step
# itself lies between the last two, so that a driver may take the steps of several turns
# together (the two lanes of the batch core, :func:`carving.core.batch.run_lanes`) while each turn
# keeps its own decisions: every turn is the same sequence of operations whichever way it
# is driven, so it gives the same bits.  Counts and flags are held as floats (exact).
T_BETA = 0  #: β at the start of the next step [rad]
T_H = 1  #: the step to try; after turn_before_step, the step taken [rad]
T_H_PREV = 2  #: the previous accepted step (0: none, the next step is screened) [rad]
T_COS = 3  #: cos β at the start of the next step
T_SIN = 4  #: sin β at the start of the next step
T_STEPS = 5  #: accepted steps
T_RHS = 6  #: right-hand-side evaluations
T_REJECTED = 7  #: rejected steps
T_COUNTER = 8  #: β-length with a' + b' < 0 so far [rad]
T_LOW0 = 9  #: raw lower margin at the start of the next step
T_TRACK = 10  #: 1 where the counter-inclined part is measured (the squared root policy)
T_PREVIOUS_REJECTED = 11  #: 1 after a rejected step
T_STATUS = 12  #: termination code once the turn has ended
T_LAST = 13  #: 1 when the step taken lands on β_fin
T_AT_BREAK = 14  #: 1 when the step taken lands on a breakpoint of a balance schedule
T_H_WANTED = 15  #: the step before the cut to a breakpoint [rad]
T_SEGMENT = 16  #: segment of the balance schedule stepped in
T_BASE = 17  #: its base (carving.core.schedule.first_segment)
T_NEXT_BREAK = 18  #: the next breakpoint (inf: none) [rad]
T_BREAK_TOL = 19  #: a breakpoint this close to β_fin is the turn's end itself [rad]
N_TURN = 20  #: length of a turn's state

#: Flags of :func:`turn_after_step`: the step was accepted; the turn has ended.
ACCEPTED = 1
ENDED = 2


@internal
def turn_begin(
    ts: np.ndarray,
    p: np.ndarray,
    beta: float,
    y: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    work: np.ndarray,
    marg: np.ndarray,
    segment: int,
    base: float,
    next_break: float,
) -> bool:
    """Start a turn at β with the state ``y``: fill its state ``ts`` (:data:`N_TURN`).

    Checks the margins at the start, evaluates f(β, y) into row 0 of the stages and
    estimates the first step.  ``segment``, ``base`` and ``next_break`` are the balance
    schedule's (0, 0 and inf without one).  Returns whether the turn steps: False when
    it ended at its start (the code is ``ts[T_STATUS]``).
    """
    k = work[0:N_EXTENDED]
    ytmp = work[N_EXTENDED + N_DENSE]
    for j in range(N_TURN):
        ts[j] = 0.0
    ts[T_BETA] = beta
    ts[T_SEGMENT] = segment
    ts[T_BASE] = base
    ts[T_NEXT_BREAK] = next_break
    ts[T_BREAK_TOL] = 1e-12 * max(1.0, abs(beta_end))
    status = _start_event(beta, y, p, marg[2])
    ts[T_STATUS] = status
    if status != COMPLETED:
        return False
    ts[T_LOW0] = raw_lower_margin_local(math.cos(beta), math.sin(beta), y[S_U], y[S_Y], p)
    ts[T_TRACK] = 1.0 if p[P_PHYSICAL] == 0.0 else 0.0
    rhs(beta, y, p, k[0])
    h = initial_step(beta, y, k[0], 1.0, p, rtol, atol, ytmp, k[1])
    ts[T_RHS] = 2.0
    ts[T_H] = min(h, h_max)
    # cos β and sin β at the start of the step: the stages take theirs from these.
    ts[T_COS] = math.cos(beta)
    ts[T_SIN] = math.sin(beta)
    return True


@inlined
def turn_before_step(ts: np.ndarray, beta_end: float, max_steps: int) -> bool:
    """Cut the next step of a turn to land on β_fin or on the next breakpoint of a balance
    schedule (``ts[T_H]`` is then the step to take).  Returns whether it steps: False when
    it has taken ``max_steps`` steps (the code is then ``STEP_LIMIT``)."""
    if ts[T_STEPS] >= max_steps:
        ts[T_STATUS] = STEP_LIMIT
        return False
    beta = ts[T_BETA]
    h = ts[T_H]
    remaining = beta_end - beta
    last = h >= remaining * (1.0 - 1e-12)
    if last:
        h = remaining
    # Cut the step to land on the next breakpoint of a balance schedule, as on β_fin.
    ts[T_H_WANTED] = h
    at_break = False
    next_break = ts[T_NEXT_BREAK]
    if next_break < beta_end - ts[T_BREAK_TOL]:
        to_break = next_break - beta
        if h >= to_break * (1.0 - 1e-12):
            h = to_break
            at_break = True
            last = False
    ts[T_H] = h
    ts[T_LAST] = 1.0 if last else 0.0
    ts[T_AT_BREAK] = 1.0 if at_break else 0.0
    return True


@inlined
def turn_after_step(
    ts: np.ndarray,
    p: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    cos_end: float,
    sin_end: float,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    store: bool,
) -> int:
    """Judge the step just taken (its stages in ``work``, its end state in ``ynew``, cos and
    sin of its end β given): reject it and shrink the next one, or accept it, locate the
    earliest event inside it (see :func:`_first_event`), advance ``y`` and β, and choose
    the next step.  With ``store`` (or where an event or a screen needs it) the step's
    continuous extension is left in ``work``.  Returns the flags :data:`ACCEPTED` and
    :data:`ENDED` (the code is then ``ts[T_STATUS]``).
    """
    k = work[0:N_EXTENDED]
    rc = work[N_EXTENDED : N_EXTENDED + N_DENSE]
    ytmp = work[N_EXTENDED + N_DENSE]
    ynew = work[N_EXTENDED + N_DENSE + 1]
    m_end = marg[0]
    scratch = marg[1]
    m_start = marg[2]
    m_mid = marg[3]
    m_prev = marg[4]
    beta = ts[T_BETA]
    h = ts[T_H]
    ts[T_RHS] += N_STAGES
    err = error_norm(y, ynew, k, h, rtol, atol)
    if not err <= 1.0:  # also catches NaN
        factor = MIN_FACTOR
        if err < math.inf:
            factor = max(MIN_FACTOR, SAFETY * err ** (-1.0 / (ERROR_ORDER + 1)))
        h *= factor
        ts[T_H] = h
        ts[T_REJECTED] += 1.0
        ts[T_PREVIOUS_REJECTED] = 1.0
        if not h >= 1e-13 * max(1.0, abs(beta)):  # also catches a NaN step
            ts[T_STATUS] = STEP_UNDERFLOW
            return ENDED
        return 0

    # Accepted step: locate the earliest event inside it (see _first_event).
    cb = ts[T_COS]
    sb = ts[T_SIN]
    last = ts[T_LAST] != 0.0
    at_break = ts[T_AT_BREAK] != 0.0
    beta_new = beta_end if last else (ts[T_NEXT_BREAK] if at_break else beta + h)
    margins_local(cos_end, sin_end, ynew[S_U], ynew[S_Y], p, m_end)
    screen = _needs_screen(m_prev, m_start, m_end, ts[T_H_PREV], h)
    need_rc = store or screen
    for j in range(N_MARGINS):
        need_rc = need_rc or m_end[j] < 0.0
    if need_rc:
        dense_coefficients(beta, cb, sb, y, ynew, k, h, p, ytmp, rc)
        ts[T_RHS] += DENSE_STAGES
    theta_event, code = 2.0, COMPLETED
    if need_rc:
        theta_event, code = _first_event(beta, h, rc, p, screen, m_start, m_mid, m_end, scratch)
    theta_stop = min(theta_event, 1.0)

    if ts[T_TRACK] != 0.0:
        low0 = ts[T_LOW0]
        if theta_stop < 1.0:
            low1 = _event_value(-1, beta, h, rc, theta_stop, p, scratch)
        else:
            low1 = raw_lower_margin_local(cos_end, sin_end, ynew[S_U], ynew[S_Y], p)
        if (low0 < 0.0) != (low1 < 0.0) and not need_rc:
            dense_coefficients(beta, cb, sb, y, ynew, k, h, p, ytmp, rc)
            ts[T_RHS] += DENSE_STAGES
        ts[T_COUNTER] += _counter_inclined_part(beta, h, rc, p, theta_stop, low0, low1)
        ts[T_LOW0] = low1

    if code != COMPLETED:
        dense_state(rc, theta_event, ynew)
        truncate_dense(rc, theta_event)
        beta_new = beta + theta_event * h
        ts[T_STATUS] = code
    ts[T_STEPS] += 1.0
    _copy_1d(y, ynew)
    ts[T_BETA] = beta_new
    if code != COMPLETED or last:
        return ACCEPTED | ENDED
    _copy_row(k, 0, N_STAGES)
    ts[T_COS] = cos_end
    ts[T_SIN] = sin_end
    _copy_1d(m_prev, m_start)
    _copy_1d(m_start, m_end)
    ts[T_H_PREV] = h
    ts[T_H] = _next_step(h, err, ts[T_PREVIOUS_REJECTED] != 0.0, h_max)
    ts[T_PREVIOUS_REJECTED] = 0.0
    if at_break and not _onto_next_segment(ts, p, y, work, marg, rtol, atol, h_max):
        return ACCEPTED | ENDED
    return ACCEPTED


@internal
def _onto_next_segment(
    ts: np.ndarray,
    p: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    marg: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
) -> bool:
    """On a breakpoint: step on with the next segment's law.  Returns whether the turn
    goes on (False: no balance with the new law here, the code in ``ts[T_STATUS]``).

    Where the law jumps (a per-phase switch) R jumps too: the margins are checked anew
    with the new law, and a law with no balance here ends the turn here; the derivative
    is evaluated anew and the next step screened (h_prev = 0), its size no larger than
    the step wanted before the cut or the start-up estimate here.
    """
    k = work[0:N_EXTENDED]
    ytmp = work[N_EXTENDED + N_DENSE]
    beta = ts[T_BETA]
    sched = int(p[P_SCHEDULE])
    seg, base = next_segment(p, sched, int(ts[T_SEGMENT]), ts[T_BASE])
    pin_segment(p, sched, seg)
    ts[T_SEGMENT] = seg
    ts[T_BASE] = base
    ts[T_NEXT_BREAK] = segment_end(p, sched, seg, base)
    status = _start_event(beta, y, p, marg[2])
    ts[T_STATUS] = status
    if status != COMPLETED:
        return False
    ts[T_LOW0] = raw_lower_margin_local(ts[T_COS], ts[T_SIN], y[S_U], y[S_Y], p)
    rhs(beta, y, p, k[0])
    h_start = initial_step(beta, y, k[0], 1.0, p, rtol, atol, ytmp, k[1])
    ts[T_RHS] += 2.0
    ts[T_H] = min(ts[T_H_WANTED], h_start, h_max)
    ts[T_H_PREV] = 0.0
    return True


@internal
def integrate_turn_in(
    p: np.ndarray,
    beta0: float,
    y: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    store: bool,
    work: np.ndarray,
    marg: np.ndarray,
) -> TurnOutcome:
    """:func:`integrate_turn_compiled` in the caller's arrays: ``y`` holds the state at the
    start and is advanced in place (the outcome's ``y`` is it), ``work`` and ``marg`` are
    the work arrays of :func:`turn_work`.

    A caller that integrates many turns allocates these once and hands them in as
    views that compiled code does not reference-count (:mod:`carving.core.borrowed`):
    numba's reference counts are atomic operations, and in the parallel loops the
    threads would otherwise contend for the count of the shared parameter array.
    """
    n = y.shape[0]
    k = work[0:N_EXTENDED]
    rc = work[N_EXTENDED : N_EXTENDED + N_DENSE]
    ytmp = work[N_EXTENDED + N_DENSE]
    ynew = work[N_EXTENDED + N_DENSE + 1]
    # The turn's state, on a view without a reference count (carving.core.borrowed): the
    # outcome is read from ``own``, which keeps the array alive to the end.
    own = np.empty(N_TURN)
    ts = borrowed(own)

    if store:
        cap = 64
        nodes_beta = np.empty(cap + 1)
        nodes_y = np.empty((cap + 1, n))
        dense = np.empty((cap, N_DENSE, n))
        nodes_beta[0] = beta0
        _copy_1d(nodes_y[0], y)
    else:
        # Nothing is stored: views of the work array, of the shapes the outcome slices
        # (one node, no step: contents undefined, as they were), stand in for the three
        # arrays, so that a turn of a batch allocates nothing.
        nodes_beta = work[0, :1]
        nodes_y = work[:1]
        dense = work[:0].reshape((0, N_DENSE, n))

    # A balance schedule (carving.core.schedule): the integrator works on its own copy of
    # p, in which it pins the segment of the law it steps in, and lands on every
    # breakpoint where the law jumps or has a kink.
    sched = int(p[P_SCHEDULE])
    seg, base = 0, 0.0
    next_break = math.inf
    if sched != 0:
        p = p.copy()
        if lands_on_breakpoints(p, sched):
            seg, base = first_segment(p, sched, beta0)
            pin_segment(p, sched, seg)
            next_break = segment_end(p, sched, seg, base)

    if not turn_begin(
        ts, p, beta0, y, beta_end, rtol, atol, h_max, work, marg, seg, base, next_break
    ):
        return TurnOutcome(
            int(own[T_STATUS]), beta0, y, 0, nodes_beta[:1], nodes_y[:1], dense[:0], 0.0, 0, 0
        )
    while turn_before_step(ts, beta_end, max_steps):
        beta, h, cb, sb = ts[T_BETA], ts[T_H], ts[T_COS], ts[T_SIN]
        if n == N_STATE:  # no quadratures: the stages in registers (the same bits)
            cos_end, sin_end = step4(beta, cb, sb, y, h, p, k, ynew)
        else:
            cos_end, sin_end = step(beta, cb, sb, y, h, p, k, ytmp, ynew)
        flags = turn_after_step(
            ts, p, y, work, marg, cos_end, sin_end, beta_end, rtol, atol, h_max, store
        )
        if store and flags & ACCEPTED:
            n_steps = int(ts[T_STEPS])
            if n_steps > dense.shape[0]:
                nodes_beta, nodes_y, dense = _grown(nodes_beta, nodes_y, dense, n_steps - 1)
            _copy_2d(dense[n_steps - 1], rc)
            nodes_beta[n_steps] = ts[T_BETA]
            _copy_1d(nodes_y[n_steps], y)
        if flags & ENDED:
            break

    n_steps = int(own[T_STEPS])
    kept = n_steps if store else -1
    return TurnOutcome(
        int(own[T_STATUS]),
        own[T_BETA],
        y,
        n_steps,
        nodes_beta[: kept + 1],
        nodes_y[: kept + 1],
        dense[: max(kept, 0)],
        own[T_COUNTER],
        int(own[T_RHS]),
        int(own[T_REJECTED]),
    )


@jit
def _integrate_turn_entry(
    p: np.ndarray,
    beta0: float,
    y0: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    store: bool,
) -> tuple:
    # The Python entry point hands back a plain tuple: numba builds a named tuple by
    # calling its class, Python code in which a signal handler that raises (Ctrl-C,
    # SIGTERM) can leave numba with a half-built result and crash the process.
    o = integrate_turn_compiled(p, beta0, y0, beta_end, rtol, atol, h_max, max_steps, store)
    return (
        o.status,
        o.beta,
        o.y,
        o.n_steps,
        o.nodes_beta,
        o.nodes_y,
        o.dense,
        o.counter_inclined,
        o.n_rhs,
        o.n_rejected,
    )


def integrate_turn(
    p: np.ndarray,
    beta0: float,
    y0: np.ndarray,
    beta_end: float,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    store: bool,
) -> TurnOutcome:
    """Integrate one turn from β₀ to ``beta_end`` or to the first event (from Python).

    The same as :func:`integrate_turn_compiled`, which compiled code calls, with the
    same parameters; the result is a :class:`TurnOutcome`.
    """
    return TurnOutcome(
        *_integrate_turn_entry(p, beta0, y0, beta_end, rtol, atol, h_max, max_steps, store)
    )
