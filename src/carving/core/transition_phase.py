"""The phases of a finite transition between turns: a straight crossover and a skid.

Units are the model's (speed ``V_sc``, length ``R_sc``, time ``T_sc``, acceleration
``V_sc²/R_sc = g cos α``, energy per unit mass ``V_sc²``).  Derivations:
``docs/transitions.md``.

Straight crossover (flat skis, straight path at the traverse angle β where the turn
ended).  Along the path act gravity, the flat-ski friction ``μ g cos α`` and drag::

    dv/dt = A − K v²,      A = sin β tan α − μ,

and ``u = v²`` obeys ``du/ds = 2 (A − K u)`` along the path length s, linear in u.
Both have closed forms (tanh for A > 0, tan for A < 0, rational for A = 0; linear in
t for K = 0), evaluated here in forms without cancellation as K → 0 or t → 0 and
without overflow for long segments.  With A < 0 the skier may stop inside it.

Skidded phase (after the pivot by Δβ): the skis keep their direction β_s while the
skier slides; with ``v_∥`` along the skis and ``w`` across them (towards the outside
of the new turn)::

    dv_∥/dt = sin β_s tan α − μ − K v v_∥
    dw/dt   = −(C + cos β_s tan α) − K v w

(C: the lateral resistance, a Coulomb coefficient of the normal force across the
skis).  When ``D = C + cos β_s tan α > 0`` w falls strictly, so w itself is the clock:
the phase ends exactly at w = 0, where the velocity is aligned with the skis.  When
D ≤ 0 gravity across the skis is not held and the slide is never arrested.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.events import COMPLETED, STEP_LIMIT
from carving.core.jit import formula, internal, jit

#: Termination code: the skier stopped in a transition phase (straight or skidded).
TRANSITION_STOPPED = 20
#: Termination code: the lateral resistance cannot hold gravity across the skis.
SKID_NOT_ARRESTED = 21

# --- the skid state (independent variable σ = w₀ − w) --------------------------------
K_VPAR = 0  #: v_∥, speed along the skis [V_sc]
K_T = 1  #: time [T_sc]
K_A = 2  #: distance along the skis [R_sc]
K_B = 3  #: distance across the skis, outwards [R_sc]
K_FRICTION = 4  #: work of the friction along the skis [V_sc²]
K_LATERAL = 5  #: work of the lateral resistance [V_sc²]
K_DRAG = 6  #: work of the drag [V_sc²]
K_PATH = 7  #: path length [R_sc]
N_SKID = 8
N_SKID_CONTROLLED = 4  #: components under step-size control

#: Most halvings of a step that locates the stop along the skis (v_∥ = 0).
LOCATE_ITERATIONS = 80


@formula
def _log_cosh_plus(x: float, r: float) -> float:
    """``ln(cosh x + r sinh x)`` for x ≥ 0, r ≥ 0, accurate as x → 0, finite for large x."""
    if x < 1.0:
        sh = math.sinh(0.5 * x)
        return math.log1p(2.0 * sh * sh + r * math.sinh(x))
    return x + math.log(0.5 * (1.0 + r) + 0.5 * (1.0 - r) * math.exp(-2.0 * x))


#: |A| below which the acceleration along the path counts as zero [g cos α]: far below
#: any slope's sin β tan α − μ that is not zero, and above the subnormal numbers, whose few
#: digits the closed forms would divide by.
NEGLIGIBLE_ALONG = 1e-300


@formula
def _ratio(f: float, x: float) -> float:
    """``f / x`` for f = tanh x, tan x, sinh x, sin x, atan x or artanh x: 1 at x = 0."""
    return f / x if x != 0.0 else 1.0


@formula
def straight_after_time(
    u0: float, along: float, K: float, duration: float
) -> tuple[float, float, float, bool]:
    """A straight segment of given duration: ``(u, s, t, stopped)``.

    Parameters
    ----------
    u0 : float
        v² at its start [V_sc²], ≥ 0.
    along : float
        A = sin β tan α − μ, the acceleration along the path without drag [g cos α].
    K : float
        Drag coefficient K [-], ≥ 0.
    duration : float
        Duration [T_sc], ≥ 0.

    Returns
    -------
    tuple of (float, float, float, bool)
        u = v² at the end, the length s [R_sc] and the time t [T_sc] travelled, and
        whether the skier stopped (then t < duration).

    Notes
    -----
    With ``x = τ t`` (τ = sqrt(|A| K)) the closed forms are written with ``w tanh x =
    A t (tanh x / x)`` and ``(v0/w) tanh x = v0 K t (tanh x / x)`` (w = sqrt(|A|/K)), so
    that they stay exact as A → 0 or K → 0, where w or τ vanish.
    """
    v0 = math.sqrt(max(u0, 0.0))
    t = duration
    if abs(along) < NEGLIGIBLE_ALONG:
        along = 0.0
    if v0 == 0.0 and along <= 0.0:
        return 0.0, 0.0, 0.0, True
    if K == 0.0:
        if along < 0.0 and v0 + along * t <= 0.0:
            return 0.0, -0.5 * u0 / along, -v0 / along, True
        v = v0 + along * t
        return v * v, t * (v0 + 0.5 * along * t), t, False
    if along == 0.0:
        v = v0 / (1.0 + K * v0 * t)
        return v * v, math.log1p(K * v0 * t) / K, t, False
    tau = math.sqrt(abs(along) * K)
    x = tau * t
    if along > 0.0:
        g = _ratio(math.tanh(x), x)
        v = (v0 + along * t * g) / (1.0 + v0 * K * t * g)
        if x < 1.0:
            sh = math.sinh(0.5 * x)
            q = 2.0 * sh * sh + v0 * K * t * _ratio(math.sinh(x), x)
            return v * v, math.log1p(q) / K, t, False
        r = v0 * math.sqrt(K / along)
        return v * v, _log_cosh_plus(x, r) / K, t, False
    w = math.sqrt(-along / K)
    theta = math.atan(v0 / w)
    if x >= theta:
        r = v0 / w
        return 0.0, math.log1p(r * r) / (2.0 * K), theta / tau, True
    h = _ratio(math.tan(x), x)
    v = max((v0 + along * t * h) / (1.0 + v0 * K * t * h), 0.0)
    sh = math.sin(0.5 * x)
    q = -2.0 * sh * sh + v0 * K * t * _ratio(math.sin(x), x)
    return v * v, math.log1p(q) / K, t, False


@formula
def straight_after_length(
    u0: float, along: float, K: float, length: float
) -> tuple[float, float, float, bool]:
    """A straight segment of given length: ``(u, s, t, stopped)`` as in
    :func:`straight_after_time` (s < ``length`` when the skier stops)."""
    v0 = math.sqrt(max(u0, 0.0))
    s = length
    if abs(along) < NEGLIGIBLE_ALONG:
        along = 0.0
    if v0 == 0.0 and along <= 0.0:
        return 0.0, 0.0, 0.0, True
    stopped = False
    if along < 0.0:
        s_stop = math.log1p(K * u0 / -along) / (2.0 * K) if K > 0.0 else -0.5 * u0 / along
        if s >= s_stop:
            s = s_stop
            stopped = True
    if stopped:
        u = 0.0
    elif K == 0.0:
        u = max(u0 + 2.0 * along * s, 0.0)
    else:
        e = math.expm1(-2.0 * K * s)  # e^{-2Ks} − 1, in (−1, 0]
        u = max(u0 * (1.0 + e) - along * (e / K), 0.0)
    v = math.sqrt(u)
    return u, s, _time_over(v0, v, u0, u, along, K, s), stopped


@formula
def _time_over(v0: float, v: float, u0: float, u: float, along: float, K: float, s: float) -> float:
    """Time [T_sc] to cover the length s from speed v0 to v (closed forms of ∫ ds / v)."""
    if s == 0.0:
        return 0.0
    if v0 + v == 0.0:
        # From rest (v0 = 0, so A > 0) with both speeds below what a float holds: drag is
        # nil at such speeds and s = A t²/2.
        return math.sqrt(2.0 * s / along)
    if K == 0.0:
        return 2.0 * s / (v0 + v)  # uniform acceleration: the mean of the end speeds
    if along == 0.0:
        return math.expm1(K * s) / (K * v0)
    w2 = abs(along) / K
    dv = (u - u0) / (v + v0)  # v − v0, without cancellation
    if along > 0.0:
        # v = w tanh(τ t + artanh(v0/w)): t = artanh(d)/τ, d = w (v − v0)/(w² − v v0),
        # written as (artanh d / d)(v − v0)/((w² − v v0) K), exact as w → 0.
        den = w2 - v * v0
        w = math.sqrt(w2)
        if den != 0.0 and abs(w * dv) <= 0.5 * abs(den):
            d = w * dv / den
            return _ratio(math.atanh(d), d) * dv / (den * K)
        # Near the terminal speed: t = (K s + ln((w + v)/(w + v0))) / τ.
        return (K * s + math.log1p(dv / (w + v0))) / (w * K)
    # v = w tan(atan(v0/w) − τ t): t = atan(D)/τ, D = w (v0 − v)/(w² + v v0).
    den = w2 + v * v0
    d = math.sqrt(w2) * -dv / den
    return _ratio(math.atan(d), d) * -dv / (den * K)


@formula
def straight_segment(
    u0: float, along: float, K: float, duration: float, length: float
) -> tuple[float, float, float, bool]:
    """The crossover of given duration (``duration`` > 0) or length (else): ``(u, s, t,
    stopped)``; both zero gives the instantaneous transition (nothing changes)."""
    if duration > 0.0:
        return straight_after_time(u0, along, K, duration)
    if length > 0.0:
        return straight_after_length(u0, along, K, length)
    return u0, 0.0, 0.0, False


# --- the skidded phase ----------------------------------------------------------------
@internal
def _skid_rates(
    sigma: float,
    y: np.ndarray,
    w0: float,
    g_par: float,
    D: float,
    mu: float,
    C: float,
    K: float,
    dy: np.ndarray,
) -> None:
    """dy/dσ of the skid state at σ = w₀ − w (see the module docstring)."""
    w = max(w0 - sigma, 0.0)
    vp = y[K_VPAR]
    v = math.sqrt(vp * vp + w * w)
    dt = 1.0 / (D + K * v * w)  # dt/dσ = −dt/dw, > 0
    dy[K_VPAR] = (g_par - mu - K * v * vp) * dt
    dy[K_T] = dt
    dy[K_A] = vp * dt
    dy[K_B] = w * dt
    dy[K_FRICTION] = mu * vp * dt
    dy[K_LATERAL] = C * w * dt
    dy[K_DRAG] = K * v * v * v * dt
    dy[K_PATH] = v * dt


@internal
def _rk4(
    sigma: float,
    y: np.ndarray,
    h: float,
    w0: float,
    g_par: float,
    D: float,
    mu: float,
    C: float,
    K: float,
    k: np.ndarray,
    out: np.ndarray,
) -> None:
    """One classical Runge–Kutta step of size h from (σ, y) into ``out`` (k: 5 × N
    scratch: the four stages and a stage state)."""
    tmp = k[4]
    _skid_rates(sigma, y, w0, g_par, D, mu, C, K, k[0])
    for j in range(N_SKID):
        tmp[j] = y[j] + 0.5 * h * k[0, j]
    _skid_rates(sigma + 0.5 * h, tmp, w0, g_par, D, mu, C, K, k[1])
    for j in range(N_SKID):
        tmp[j] = y[j] + 0.5 * h * k[1, j]
    _skid_rates(sigma + 0.5 * h, tmp, w0, g_par, D, mu, C, K, k[2])
    for j in range(N_SKID):
        tmp[j] = y[j] + h * k[2, j]
    _skid_rates(sigma + h, tmp, w0, g_par, D, mu, C, K, k[3])
    for j in range(N_SKID):
        out[j] = y[j] + h / 6.0 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])


@internal
def _doubled_step(
    sigma: float,
    y: np.ndarray,
    h: float,
    w0: float,
    g_par: float,
    D: float,
    mu: float,
    C: float,
    K: float,
    k: np.ndarray,
    out: np.ndarray,
    rtol: float,
    atol: float,
) -> float:
    """Two half steps of RK4 into ``out`` (Richardson-corrected, order 5); returns the
    error norm against one full step (≤ 1: accept).  ``k``: 7 × N scratch."""
    full = k[5]
    half = k[6]
    _rk4(sigma, y, h, w0, g_par, D, mu, C, K, k, full)
    _rk4(sigma, y, 0.5 * h, w0, g_par, D, mu, C, K, k, half)
    _rk4(sigma + 0.5 * h, half, 0.5 * h, w0, g_par, D, mu, C, K, k, out)
    err = 0.0
    for j in range(N_SKID):
        diff = (out[j] - full[j]) / 15.0
        out[j] += diff
        if j < N_SKID_CONTROLLED:
            scale = atol + rtol * max(abs(y[j]), abs(out[j]))
            err = max(err, abs(diff) / scale)
    return err


@jit
def skid_phase(
    u: float,
    steering: float,
    beta_skis: float,
    tan_alpha: float,
    mu: float,
    K: float,
    C: float,
    w_end: float,
    rtol: float,
    atol: float,
    max_steps: int,
    out: np.ndarray,
) -> tuple[int, int]:
    """Integrate the skidded phase after a pivot by Δβ, from its start to w = ``w_end``.

    Parameters
    ----------
    u : float
        v² at the pivot [V_sc²].
    steering : float
        Δβ [rad], the angle between the skis and the velocity at the pivot, in [0, π/2).
    beta_skis : float
        β_s, the skis' traverse angle [rad] (``π − β_fin + Δβ``).
    tan_alpha, mu, K : float
        tan α, μ and K of the slope and skier.
    C : float
        Lateral resistance [-], > 0.
    w_end : float
        Speed across the skis where to stop [V_sc]: 0 for the whole phase, more for a
        sample on its way (clipped to [0, w₀]).
    rtol, atol : float
        Tolerances of the step control (on v_∥, t and the two distances).
    max_steps : int
        Most steps.
    out : ndarray
        Receives the state at the end (length :data:`N_SKID`, ``K_*`` indices).

    Returns
    -------
    status, steps : int
        ``COMPLETED`` (aligned at w = w_end), :data:`TRANSITION_STOPPED` (v_∥ fell to
        zero first: located to rounding), :data:`SKID_NOT_ARRESTED` (D ≤ 0: nothing
        integrated) or ``STEP_LIMIT``; and the steps taken.
    """
    v = math.sqrt(max(u, 0.0))
    w0 = v * math.sin(steering)
    for j in range(N_SKID):
        out[j] = 0.0
    out[K_VPAR] = v * math.cos(steering)
    D = C + math.cos(beta_skis) * tan_alpha
    if w0 > 0.0 and D <= 0.0:
        return SKID_NOT_ARRESTED, 0
    if v == 0.0:
        return TRANSITION_STOPPED, 0
    g_par = math.sin(beta_skis) * tan_alpha
    span = w0 - min(max(w_end, 0.0), w0)
    k = np.empty((7, N_SKID))
    trial = np.empty(N_SKID)
    sigma = 0.0
    h = span
    steps = 0
    while sigma < span:
        if steps >= max_steps:
            return STEP_LIMIT, steps
        last = h >= span - sigma
        if last:
            h = span - sigma
        err = _doubled_step(sigma, out, h, w0, g_par, D, mu, C, K, k, trial, rtol, atol)
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-0.2))
            continue
        if trial[K_VPAR] <= 0.0:
            # Stopped along the skis inside this step: bisect the step for v_∥ = 0.
            lo, hi = 0.0, h
            for _ in range(LOCATE_ITERATIONS):
                mid = 0.5 * (lo + hi)
                _doubled_step(sigma, out, mid, w0, g_par, D, mu, C, K, k, trial, rtol, atol)
                if trial[K_VPAR] > 0.0:
                    lo = mid
                else:
                    hi = mid
                if hi - lo <= 1e-15 * max(hi, 1e-300):
                    break
            _doubled_step(sigma, out, lo, w0, g_par, D, mu, C, K, k, trial, rtol, atol)
            for j in range(N_SKID):
                out[j] = trial[j]
            out[K_VPAR] = 0.0
            return TRANSITION_STOPPED, steps + 1
        for j in range(N_SKID):
            out[j] = trial[j]
        sigma = span if last else sigma + h
        steps += 1
        h *= min(4.0, 0.9 * max(err, 1e-10) ** (-0.2))
    return COMPLETED, steps
