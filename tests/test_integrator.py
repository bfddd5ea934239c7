"""The compiled Dormand–Prince 8(5,3) integrator (``carving.core.turn``) against scipy.

The reference integrates the *same* compiled right-hand side (eqs. DVDB, DXDB, DYDB and
dbdt of the paper, sec. d-eqs, written for u = v²) with scipy's DOP853 at
rtol = atol = 1e-13 (see ``conftest.py``), so every difference measured here is an
integration error of the code under test: end states, convergence order, dense output,
event location, and the independence of the trajectory from the quadratures.  Since the
compiled pair has the tableau of DOP853, one test also compares it with scipy's RK45
(another tableau) at the same tight tolerance.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

import carving
from carving.core import events
from carving.core import turn as turn_core
from carving.core.closure import upper_margin
from carving.core.sampling import state_at
from carving.core.system import N_FULL, N_STATE, STOP_SPEED, closure_at, pack_parameters
from carving.core.turn import integrate_turn

DEFAULT = carving.SolverOptions()
#: The paper's runs: μ = 0.04, K = 13/400, β from 0.3π to 0.9π (sec. "Ideal carving solutions").
PAPER_MU = 0.04
PAPER_K = 13.0 / 400.0
BETA_INI = 0.3 * math.pi
BETA_FIN = 0.9 * math.pi

#: (label, slope [deg], η, A, λ, v_ini): the 15° run's first turn and a few others.
CASES = [
    ("15deg", 15.0, 1.0, 0.0, 0.0, 0.57),
    ("5deg", 5.0, 1.0, 0.0, 0.0, 0.49),
    ("20deg-eta1.5", 20.0, 1.5, 0.0, 0.0, 0.6),
    ("20deg-A0.3", 20.0, 1.0, 0.3, 0.0, 0.6),
    ("20deg-eta1.5-A0.3", 20.0, 1.5, 0.3, 0.0, 0.5),
    ("15deg-inside-ski-0.1", 15.0, 1.0, 0.0, 0.1, 0.57),
]


def params(slope_deg, eta=1.0, offset=0.0, **kw):
    """Parameter vector of the paper's μ and K on a slope."""
    return pack_parameters(math.tan(math.radians(slope_deg)), PAPER_MU, PAPER_K, eta, offset, **kw)


def initial(v0, n=N_STATE):
    y = np.zeros(n)
    y[0] = v0 * v0
    return y


def run_core(p, y0, rtol=DEFAULT.rtol, atol=DEFAULT.atol, h_max=DEFAULT.max_step, store=False):
    """One turn from β = 0.3π to 0.9π with the compiled integrator."""
    return integrate_turn(p, BETA_INI, y0, BETA_FIN, rtol, atol, h_max, 200_000, store)


@pytest.fixture(scope="module")
def reference_15(dop853):
    """Dense DOP853 solution of the 15° run's first turn."""
    return dop853(params(15.0), BETA_INI, initial(0.57), BETA_FIN, dense=True)


# --- end states ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("label", "slope", "eta", "offset", "load", "v0"), CASES, ids=[c[0] for c in CASES]
)
def test_end_state_matches_dop853(dop853, label, slope, eta, offset, load, v0):
    """End state (u, x, y, t) of a completed turn within 1e-10 of DOP853 at default tolerance
    (each component relative to its largest magnitude along the turn: x crosses zero)."""
    p = params(slope, eta, offset, load=load)
    ref = dop853(p, BETA_INI, initial(v0), BETA_FIN)
    scale = np.max(np.abs(ref.y), axis=1)
    status, beta, y, n_steps, *_ = run_core(p, initial(v0))
    assert status == events.COMPLETED
    assert beta == BETA_FIN
    assert n_steps > 10
    np.testing.assert_array_less(np.abs(y - ref.y[:, -1]), 1e-10 * scale)
    # Tighter tolerances track the reference more closely still.
    y_tight = run_core(p, initial(v0), rtol=1e-12, atol=1e-14)[2]
    np.testing.assert_array_less(np.abs(y_tight - ref.y[:, -1]), 1e-11 * scale)


def test_first_turn_of_15deg_run_matches_dop853(reference_15):
    """The model API's 15° run (sec. mss): turn 1 ends at the DOP853 speed, place and time."""
    turn = carving.simulate_run(carving.run_preset("15deg")).turns[0]
    u, x, y, t = reference_15.y[:, -1]
    s = turn.summary
    assert s.v_end == pytest.approx(math.sqrt(u), rel=1e-10)
    assert s.dx == pytest.approx(x, abs=1e-10)
    assert s.dy == pytest.approx(y, rel=1e-10)
    assert s.duration == pytest.approx(t, rel=1e-10)


# --- convergence ---------------------------------------------------------------------------------


def end_speed_errors(p, v0, beta0, beta1, ref, rtols, h_max):
    """(steps, |v_end − v_ref|) of the compiled integrator at each rtol (atol = rtol/100)."""
    v_ref = math.sqrt(ref.y[0, -1])
    steps, errors = [], []
    for rtol in rtols:
        status, _b, y, n, *_ = integrate_turn(
            p, beta0, initial(v0), beta1, rtol, 1e-2 * rtol, h_max, 200_000, False
        )
        assert status == events.COMPLETED
        steps.append(n)
        errors.append(abs(math.sqrt(y[0]) - v_ref))
    return np.array(steps), np.array(errors)


def test_end_state_matches_rk45_at_tight_tolerance(rk45_reference_15):
    """At rtol 1e-12 the end state agrees with scipy's RK45 (a different tableau, the
    Dormand–Prince 5(4) pair) at rtol = atol = 1e-13 to 1e-10 of each component's scale,
    so that the DOP853 references of this file do not share an error with the pair."""
    ref = rk45_reference_15
    scale = np.max(np.abs(ref.y), axis=1)
    y = run_core(params(15.0), initial(0.57), rtol=1e-12, atol=1e-14)[2]
    np.testing.assert_array_less(np.abs(y - ref.y[:, -1]), 1e-10 * scale)


@pytest.fixture(scope="module")
def rk45_reference_15():
    from scipy.integrate import solve_ivp

    from carving.core.system import rhs

    p = params(15.0)

    def fun(beta, y):
        dy = np.empty(N_STATE)
        rhs(float(beta), y, p, dy)
        return dy

    sol = solve_ivp(fun, (BETA_INI, BETA_FIN), initial(0.57), method="RK45", rtol=1e-13, atol=1e-13)
    assert sol.success
    return sol


def test_convergence_with_tolerance_is_eighth_order(reference_15):
    """Error of the end speed vs rtol from 1e-3 to 1e-10 falls roughly monotonically, and
    against the number of steps at least as fast as an 8th-order method's.

    ``h_max = π`` so that the step size is set by the tolerance alone.  So few steps
    (4 to 12) are still pre-asymptotic, where the cost of the first and the cut last
    step makes the curve steeper than its asymptote (here about −13); a 5th-order pair
    gives −5 to −6 here.
    """
    rtols = 10.0 ** -np.arange(3.0, 10.01, 0.5)
    steps, errors = end_speed_errors(
        params(15.0), 0.57, BETA_INI, BETA_FIN, reference_15, rtols, math.pi
    )
    assert np.all(np.diff(steps) >= 0)
    assert np.all(errors[1:] <= 4.0 * errors[:-1])  # roughly monotone
    assert errors[-1] < 1e-5 * errors[0]
    assert np.all(errors <= 10.0 * rtols)  # tolerance proportionality
    big = steps >= 6
    assert big.sum() >= 6
    slope = np.polyfit(np.log(steps[big]), np.log(errors[big]), 1)[0]
    assert -15.0 <= slope <= -7.0, slope


def test_convergence_of_360_degree_turn(dop853):
    """The same on the long, angulated 360° turn (sec. angulation, A = tan 30°), with more
    steps (5 to 21): slope about −10."""
    K = PAPER_K
    p = pack_parameters(math.tan(math.radians(5.0)), PAPER_MU, K, 1.0, math.tan(math.radians(30)))
    v0 = 0.5 * math.sqrt(math.tan(math.radians(5.0)) / K)  # 0.5 V_g
    b0, b1 = math.radians(54.0), math.radians(54.0 + 360.0)
    ref = dop853(p, b0, initial(v0), b1)
    rtols = 10.0 ** -np.arange(3.0, 10.01, 0.5)
    steps, errors = end_speed_errors(p, v0, b0, b1, ref, rtols, math.pi)
    assert errors[-1] < 1e-5 * errors[0]
    assert np.all(errors[1:] <= 5.0 * errors[:-1])
    big = steps >= 10
    assert big.sum() >= 5
    slope = np.polyfit(np.log(steps[big]), np.log(errors[big]), 1)[0]
    assert -14.0 <= slope <= -7.0, slope


def test_fixed_step_global_error_is_eighth_order(reference_15):
    """With every step accepted and equal to h_max, the global error falls at least like
    h⁸ (here about h⁹), and not like h¹¹: the pair is of order 8, no more."""
    p = params(15.0)
    v_ref = math.sqrt(reference_15.y[0, -1])
    ns = np.array([3, 4, 6, 8])
    errors = []
    for n in ns:
        h = (BETA_FIN - BETA_INI) / n
        status, _b, y, n_steps, *_rest, n_rejected = run_core(
            p, initial(0.57), rtol=1.0, atol=1.0, h_max=h * (1 + 1e-9)
        )
        assert status == events.COMPLETED
        assert n_rejected == 0
        assert n <= n_steps <= n + 1
        errors.append(abs(math.sqrt(y[0]) - v_ref))
    orders = np.log(np.array(errors[:-1]) / np.array(errors[1:])) / np.log(ns[1:] / ns[:-1])
    assert np.all((orders > 7.5) & (orders < 10.5)), orders


# --- dense output --------------------------------------------------------------------------------


def dense_errors(out, sol, fractions=(0.25, 0.5, 0.75), steps=None):
    """Largest |state_at − DOP853 dense| at the given fractions of each step, per component."""
    nodes_beta, nodes_y, dense = out[4], out[5], out[6]
    s = np.empty(N_STATE)
    worst = np.zeros(N_STATE)
    idx = range(len(nodes_beta) - 1) if steps is None else steps
    for i in idx:
        h = nodes_beta[i + 1] - nodes_beta[i]
        for f in fractions:
            beta = nodes_beta[i] + f * h
            state_at(nodes_beta, nodes_y, dense, beta, s)
            worst = np.maximum(worst, np.abs(s - sol.sol(beta)))
    return worst


def test_dense_output_matches_dop853(reference_15):
    """state_at between step ends agrees with a tight DOP853 dense solution to 1e-8."""
    out = run_core(params(15.0), initial(0.57), store=True)
    assert out[0] == events.COMPLETED
    assert out[4][0] == BETA_INI and out[4][-1] == BETA_FIN
    assert len(out[4]) == out[3] + 1
    worst = dense_errors(out, reference_15)
    assert np.all(worst < 1e-8), worst
    # At the step ends state_at returns the stored nodes themselves.
    s = np.empty(N_STATE)
    for b, y in zip(out[4], out[5], strict=True):
        state_at(out[4], out[5], out[6], b, s)
        np.testing.assert_array_equal(s, y[:N_STATE])


def test_dense_output_error_shrinks_with_order_seven_to_eight(reference_15):
    """Under step refinement (fixed steps, all accepted) the dense-output error at the
    step midpoints falls like h⁷–h⁸ (continuous extension of order 7, Hairer et al.)."""
    p = params(15.0)
    hs = [0.8, 0.4, 0.2]
    worst = []
    for h in hs:
        out = run_core(p, initial(0.57), rtol=1e-2, atol=1e-2, h_max=h, store=True)
        assert out[0] == events.COMPLETED and out[9] == 0
        worst.append(dense_errors(out, reference_15, fractions=(0.5,)).max())
    orders = np.log2(np.array(worst[:-1]) / np.array(worst[1:]))
    assert np.all((orders > 6.5) & (orders < 9.0)), orders


def test_dense_output_in_event_step(dop853):
    """In the last step of a turn ended by an event the dense output still follows the
    solution: the step's continuous extension is evaluated on the truncated interval."""
    p = params(15.0, tan_phi_max=math.tan(math.radians(60.0)))
    out = run_core(p, initial(0.57), store=True)
    assert out[0] == events.INCLINATION_LIMIT
    sol = dop853(p, BETA_INI, initial(0.57), BETA_FIN, dense=True)
    last = len(out[4]) - 2
    assert dense_errors(out, sol, steps=range(last)).max() < 1e-8
    worst = dense_errors(out, sol, steps=[last])
    assert np.all(worst < 1e-8), worst


# --- event location ------------------------------------------------------------------------------


def tan_phi_of(p, beta, u):
    """tan Φ = u/R − cos β tan α (eq. turn-phi), via the compiled closure."""
    R, _b, rtphi, _ = closure_at(beta, u, p)
    return rtphi / R


@pytest.fixture(scope="module")
def limited_run():
    """The 15° run with Φ limited to 60°: the first turn ends at the limit (sec. top-angle)."""
    setup = carving.run_preset("15deg").with_changes(
        limits=carving.Limits(max_inclination_deg=60.0), name="15deg-phi60"
    )
    return carving.simulate_run(setup)


def test_inclination_limit_located(limited_run, dop853):
    """The turn ends where Φ = 60° to 1e-9, at the β where DOP853 finds the crossing."""
    assert limited_run.status is carving.Termination.INCLINATION_LIMIT
    assert len(limited_run.turns) == 1
    turn = limited_run.turns[0]
    assert turn.reason is carving.Termination.INCLINATION_LIMIT
    assert abs(turn.samples.phi[-1] - math.radians(60.0)) < 1e-9
    p = params(15.0)
    t60 = math.tan(math.radians(60.0))
    ref = dop853(
        p, BETA_INI, initial(0.57), BETA_FIN, events=lambda b, y: t60 - tan_phi_of(p, b, y[0])
    )
    beta_ref = ref.t_events[0][0]
    assert turn.samples.beta[-1] == pytest.approx(beta_ref, abs=1e-9)
    assert turn.summary.beta_end_deg == pytest.approx(math.degrees(beta_ref), abs=1e-7)


def test_inclination_never_exceeds_limit(limited_run, dop853):
    """Neither the samples nor the refined maximum of Φ pass the limit that ended the turn."""
    turn = limited_run.turns[0]
    # The reference: along the DOP853 solution Φ stays below 60° up to the event.
    p = params(15.0)
    sol = dop853(p, BETA_INI, initial(0.57), BETA_FIN, dense=True)
    betas = np.linspace(BETA_INI, turn.samples.beta[-1], 2001)
    tphi = [tan_phi_of(p, b, sol.sol(b)[0]) for b in betas]
    assert max(tphi) <= math.tan(math.radians(60.0)) * (1 + 1e-9)
    assert np.max(turn.samples.phi_deg) <= 60.0 + 1e-9
    assert turn.summary.phi_max_deg <= 60.0 + 1e-9


def test_no_balance_at_35_degrees_located(dop853):
    """35° under the squared policy (sec. sslope): the first turn starts counter-inclined
    (a + b ≈ −0.20, docs/ambiguities.md, "The root policy") yet completes; balance is lost
    before the fall line of the second turn, where the upper margin is ~0 (eqs. b-dissapear,
    cc2da)."""
    setup = carving.run_preset("35deg")
    tan_alpha = setup.parameters.tan_alpha
    with pytest.raises(carving.InitialStateError, match="lower speed limit"):
        setup.with_changes(root_policy=carving.RootPolicy.PHYSICAL)
    result = carving.simulate_run(setup)
    assert result.status is carving.Termination.NO_BALANCE
    assert [t.reason for t in result.turns] == [
        carving.Termination.COMPLETED,
        carving.Termination.NO_BALANCE,
    ]
    assert result.turns[0].summary.counter_inclined_fraction > 0.0
    last = result.turns[1]
    beta_end = last.samples.beta[-1]
    assert beta_end < math.pi / 2
    u = last.samples.v[-1] ** 2  # v = sqrt(u): squaring it back costs an ulp or two
    m = upper_margin(u, -math.cos(beta_end) * tan_alpha)
    assert -1e-14 <= m < 1e-9
    # The same two turns by DOP853: turn 1 complete, turn 2 until the margin vanishes.
    p = pack_parameters(tan_alpha, PAPER_MU, PAPER_K, physical=False)
    ref1 = dop853(p, BETA_INI, initial(0.46), BETA_FIN)
    assert math.sqrt(ref1.y[0, -1]) == pytest.approx(result.turns[0].summary.v_end, rel=1e-10)
    y2 = ref1.y[:, -1].copy()
    ref2 = dop853(
        p,
        math.pi - BETA_FIN,
        y2,
        BETA_FIN,
        events=lambda b, y: upper_margin(y[0], -math.cos(b) * tan_alpha),
    )
    assert beta_end == pytest.approx(ref2.t_events[0][0], abs=1e-8)


def test_turn_ends_stopped(dop853):
    """With friction above tan α (α < α_min = arctan μ, eq. i7) a Lower-C turn slows to a
    stop; the turn ends 'stopped' at v = STOP_SPEED, where DOP853 finds u = v_stop²."""
    setup = carving.RunSetup(
        parameters=carving.ModelParameters(5.0, 0.5, PAPER_K),
        initial_traverse_deg=100.0,
        initial_speed=0.3,
        turn_end_deg=170.0,
        turns=1,
    )
    result = carving.simulate_run(setup)
    assert result.status is carving.Termination.STOPPED
    turn = result.turns[0]
    assert turn.summary.v_end == pytest.approx(STOP_SPEED, rel=1e-6)
    p = setup.core_parameters()
    u_stop = STOP_SPEED**2
    ref = dop853(
        p,
        math.radians(100.0),
        initial(0.3),
        math.radians(170.0),
        events=lambda b, y: y[0] - u_stop,
        n=3,  # time is singular (dt/dβ = R/v) at the stop; u, x, y do not need it
    )
    assert turn.samples.beta[-1] == pytest.approx(ref.t_events[0][0], abs=1e-9)
    assert turn.summary.dy == pytest.approx(ref.y_events[0][0][2], rel=1e-9)


# --- quadratures take no part in step control ----------------------------------------------------


@pytest.mark.parametrize(
    ("slope", "v0", "kwargs"),
    [
        (15.0, 0.57, {}),
        (15.0, 0.57, {"tan_phi_max": math.tan(math.radians(60.0))}),
        (35.0, 0.46, {"physical": False}),
        (20.0, 0.5, {"eta": 1.5, "offset": 0.3}),
    ],
)
def test_quadratures_do_not_change_trajectory(slope, v0, kwargs):
    """integrate_turn with 4 and with 15 state components gives the same turn, bitwise."""
    p = params(slope, **kwargs)
    short = run_core(p, initial(v0, N_STATE), store=True)
    full = run_core(p, initial(v0, N_FULL), store=True)
    assert short[0] == full[0]
    assert short[1] == full[1]
    np.testing.assert_array_equal(short[2], full[2][:N_STATE])
    assert short[3] == full[3]  # steps
    np.testing.assert_array_equal(short[4], full[4])
    np.testing.assert_array_equal(short[5], full[5][:, :N_STATE])
    np.testing.assert_array_equal(short[6], full[6][:, :, :N_STATE])
    assert short[7] == full[7]  # counter-inclined β-length
    assert short[8:] == full[8:]  # rhs evaluations and rejected steps
    assert np.all(np.isfinite(full[2]))


# Not cached: numba keys a cache on this file alone, and a cached copy would keep the
# helpers of an older core.
@numba.njit(cache=False)
def _next_steps(
    h: np.ndarray, err: np.ndarray, rejected: np.ndarray, h_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """The integrator's next step sizes, by its short cuts and by the factor in full (the
    helpers through their module: compiled code finds them there once numba is loaded)."""
    fast = np.empty(h.shape[0])
    full = np.empty(h.shape[0])
    for i in range(h.shape[0]):
        fast[i] = turn_core._next_step(h[i], err[i], rejected[i], h_max)
        full[i] = min(h[i] * turn_core._step_factor(err[i], rejected[i]), h_max)
    return fast, full


def test_the_step_size_short_cuts_give_the_full_controller_bit_for_bit() -> None:
    """``_next_step`` leaves out ``pow`` where the clamps or h_max decide; the step sizes must
    be those of ``min(h · factor, h_max)`` exactly, on both sides of each short cut's
    threshold (error norms from 2 % below to 1 % above where the factor reaches h_max / h, 1
    and the clamp at 10: the short cuts start 1 % below) and at random."""
    rng = np.random.default_rng(11)
    h_max = math.radians(10.0)
    m = 20_000
    h = h_max * np.concatenate(
        (rng.uniform(0.0, 1.0, m), np.ones(m // 4), np.full(m // 4, 1.0 / turn_core.MAX_FACTOR))
    )
    n = h.shape[0]
    edges = np.stack(
        (
            (turn_core.SAFETY * h / h_max) ** 8,
            np.full(n, turn_core.SAFETY**8),
            np.full(n, (turn_core.SAFETY / turn_core.MAX_FACTOR) ** 8),
        )
    )
    near = edges[rng.integers(0, 3, n), np.arange(n)] * rng.uniform(0.98, 1.01, n)
    err = np.where(rng.random(n) < 0.5, near, 10.0 ** rng.uniform(-20.0, 0.0, n))
    err[:8] = 0.0  # a step with no error at all
    rejected = rng.random(n) < 0.3
    fast, full = _next_steps(h, err, rejected, h_max)
    assert np.array_equal(fast, full)
    assert (fast == h_max).any() and (fast < h_max).any()  # both outcomes were exercised
