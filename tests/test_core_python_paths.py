"""Paths of the compiled core that the model's tests seldom take, called directly with small
inputs (fast also as plain Python, ``NUMBA_DISABLE_JIT=1``, where CI measures the core's
line coverage).  Each checks what the model says there: a bound on both sides, a closed
form, an agreement with another entry point or with an independent computation.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

import carving
from carving.core import batch, linked, sampling, schedule, system, transition_phase, turn
from carving.core.events import (
    COMPLETED,
    LOWER_SPEED_LIMIT,
    N_MARGINS,
    NO_BALANCE,
    STEP_LIMIT,
    margins,
    margins_cos,
)
from carving.core.flight import MAX_FLIGHT_TIME, FlightStart, fly
from carving.model.reasons import Termination
from carving.model.setup import lower_speed_limit, upper_speed_limit
from carving.model.transitions import Crossover, Transition

#: An angulated skier with an offset, so that a' = η u + λ and b' = η b + A are not the
#: stacked skier's (eqs. ang-1, ang-2).
LAW = carving.BalanceLaw(1.2, math.tan(math.radians(5.0)))
SLOPE = 15.0
TOL = (1e-10, 1e-12, math.radians(10.0))  # rtol, atol, h_max


def _setup(**changes: object) -> carving.RunSetup:
    return carving.run_preset("15deg").with_changes(balance=LAW, **changes)


def _start(v: float) -> np.ndarray:
    y = np.zeros(system.N_FULL)
    y[system.S_U] = v * v
    return y


def _turn(p: np.ndarray, beta0_deg: float, v: float, max_steps: int = 100_000):
    return turn.integrate_turn(
        p, math.radians(beta0_deg), _start(v), math.radians(162.0), *TOL, max_steps, True
    )


# --- the margins at the start of a turn, against the model's closed-form speed limits ----------


@pytest.mark.parametrize("beta_deg", [10.0, 30.0, 54.0])
def test_lower_margin_changes_sign_at_the_lower_speed_limit(beta_deg: float) -> None:
    """a' + b' = 0 at v² = cos β tan α − A/η (eq. cc2d, angulated): negative just below,
    positive just above, in both the turn's formula and the margins of its events."""
    p = _setup().core_parameters(True)
    v = lower_speed_limit(carving.ModelParameters(SLOPE, 0.04, 0.0325), LAW, beta_deg)
    assert v > 0.0
    out = np.empty(N_MARGINS)
    beta = math.radians(beta_deg)
    for factor, sign in ((1 - 1e-6, -1.0), (1 + 1e-6, 1.0)):
        u = (v * factor) ** 2
        assert sign * turn.raw_lower_margin(beta, u, p) > 0.0
        margins(beta, u, p, out)
        assert sign * out[LOWER_SPEED_LIMIT - 1] > 0.0
        given_cos = np.empty(N_MARGINS)  # the same margins from cos β alone (β in [0, π])
        margins_cos(math.cos(beta), u, p, given_cos)
        np.testing.assert_allclose(given_cos, out, rtol=1e-14, atol=1e-15)
    ap, bp, b = system.coefficients(beta, v * v, p)
    assert b == pytest.approx(-math.cos(beta) * math.tan(math.radians(SLOPE)), rel=1e-15)
    assert ap + bp == pytest.approx(0.0, abs=1e-14)


def test_a_turn_that_cannot_start_ends_where_it_starts() -> None:
    """Just above the upper speed limit at β₀ there is no balance (eq. cc2da): the turn
    ends at once, with no step, and its one sample is the start; just below, it runs."""
    p = _setup().core_parameters(True)
    params = carving.ModelParameters(SLOPE, 0.04, 0.0325)
    v_max = upper_speed_limit(params, LAW, 54.0)
    above = _turn(p, 54.0, v_max * (1 + 1e-6))
    assert above.status == NO_BALANCE and above.n_steps == 0
    assert above.beta == math.radians(54.0) and above.y[system.S_U] == (v_max * (1 + 1e-6)) ** 2
    below = _turn(p, 54.0, v_max * (1 - 1e-3))
    assert below.n_steps > 0 and below.beta > math.radians(54.0)
    # The samples of a turn of no step: the start state; the least radius is there.
    p_stacked = carving.run_preset("15deg").core_parameters(True)
    still = _turn(p_stacked, 54.0, 2.0)
    assert still.status == NO_BALANCE and still.nodes_beta.shape == (1,)
    table, extrema = sampling.sample_turn(
        still.nodes_beta, still.nodes_y, still.dense, p_stacked, np.array([math.radians(54.0)])
    )
    assert table[0, sampling.C_U] == 4.0 and table[0, sampling.C_X] == 0.0
    assert tuple(extrema[sampling.MIN_RADIUS]) == (math.radians(54.0), table[0, sampling.C_R])


def test_the_step_limit_stops_on_the_step_of_the_unlimited_turn() -> None:
    """The solver gives up after max_steps accepted steps, in the state the unlimited turn
    had after as many steps (the steps do not depend on the limit)."""
    p = _setup().core_parameters(True)
    free = _turn(p, 54.0, 0.57)
    assert free.status == COMPLETED and free.n_steps > 3
    limited = _turn(p, 54.0, 0.57, max_steps=3)
    assert limited.status == STEP_LIMIT and limited.n_steps == 3
    assert limited.beta == free.nodes_beta[3]
    np.testing.assert_array_equal(limited.y, free.nodes_y[3])


# --- runs with finite transitions -----------------------------------------------------------


def _linked(setup: carving.RunSetup) -> tuple[float, int, float, int]:
    solver = carving.SolverOptions()
    return linked.run_one_linked(
        setup.core_parameters(True), math.radians(setup.initial_traverse_deg),
        setup.initial_speed**2, math.radians(setup.turn_end_deg),
        setup.transition.core_vector(), setup.turns, solver.rtol, solver.atol,
        solver.max_step, solver.max_steps,
    )  # fmt: skip


def test_the_batch_run_stops_in_the_crossover_where_the_run_does() -> None:
    """μ = 0.1 > sin β_fin tan α at 15°: the crossover after the first turn stops the
    skier, in the batch core as in the run."""
    setup = carving.RunSetup(
        carving.ModelParameters(SLOPE, 0.1, 0.0325),
        turns=3,
        transition=Transition(0.0, Crossover(duration=50.0)),
    )
    run = carving.simulate_run(setup)
    assert run.status is Termination.STOPPED_IN_TRANSITION
    u, status, _beta, done = _linked(setup)
    assert status == Termination.STOPPED_IN_TRANSITION.code
    assert done == len(run.turns) and u == 0.0


def test_a_batch_run_that_loses_balance_in_a_turn_is_the_run() -> None:
    """35° under the squared policy (sec. sslope) loses balance in a turn: the linked batch
    core ends there as the run does, with a crossover; without one it is the plain batch
    core exactly."""
    paper = carving.run_preset("35deg").with_changes(turns=4)
    solver = carving.SolverOptions()
    plain = batch.run_one(
        paper.core_parameters(True), math.radians(paper.initial_traverse_deg),
        paper.initial_speed**2, math.radians(paper.turn_end_deg), 0.0, paper.turns,
        solver.rtol, solver.atol, solver.max_step, solver.max_steps,
    )  # fmt: skip
    assert _linked(paper) == plain
    assert plain[1] == NO_BALANCE
    setup = paper.with_changes(transition=Transition(0.0, Crossover(duration=0.2)))
    run = carving.simulate_run(setup)
    assert run.status is Termination.NO_BALANCE
    u, status, _beta, done = _linked(setup)
    assert status == NO_BALANCE and done == len(run.turns) - 1
    assert math.sqrt(u) == pytest.approx(run.final_speed, rel=1e-12)


# --- the phases of a transition ------------------------------------------------------------


@pytest.mark.parametrize("x", [1e-9, 0.01, 0.5, 0.999, 1.0, 3.0, 40.0])
@pytest.mark.parametrize("r", [0.0, 0.3, 1.0, 4.0])
def test_log_cosh_plus_against_mpmath(x: float, r: float) -> None:
    """ln(cosh x + r sinh x) on both sides of its switch of form at x = 1."""
    with mpmath.workdps(40):
        ref = float(mpmath.log(mpmath.cosh(x) + r * mpmath.sinh(x)))
    assert transition_phase._log_cosh_plus(x, r) == pytest.approx(ref, rel=1e-14, abs=1e-300)


@pytest.mark.parametrize("K", [0.0, 1.0])
def test_a_crossover_from_rest_below_the_smallest_speed_takes_its_time(K: float) -> None:
    """From rest under A = 2e-251: after t = 1, v = A t and u = v² underflow to zero, yet
    the length form gives the time back from s = A t²/2 (it divided by v0 + v = 0; found
    by hypothesis in tests/test_transitions_finite.py)."""
    along = 2.0965566066557917e-251
    u, s, t, stopped = transition_phase.straight_after_time(0.0, along, K, 1.0)
    assert (u, t, stopped) == (0.0, 1.0, False)
    assert s == pytest.approx(0.5 * along, rel=1e-12)
    u2, s2, t2, stopped2 = transition_phase.straight_after_length(0.0, along, K, s)
    assert (u2, s2, stopped2) == (0.0, s, False)
    assert t2 == pytest.approx(1.0, rel=1e-12)


def test_a_skid_from_rest_stops_at_once_and_a_bounded_skid_says_so() -> None:
    out = np.empty(transition_phase.N_SKID)
    args = (math.radians(45.0), math.radians(63.0), math.tan(math.radians(20.0)), 0.04, 0.03, 2.0)
    status, steps = transition_phase.skid_phase(0.0, *args, 0.0, 1e-10, 1e-12, 1000, out)
    assert (status, steps) == (transition_phase.TRANSITION_STOPPED, 0)
    assert not out.any()
    whole, n_whole = transition_phase.skid_phase(0.64, *args, 0.0, 1e-12, 1e-14, 10_000, out)
    assert whole == COMPLETED and n_whole > 2
    cut = transition_phase.skid_phase(0.64, *args, 0.0, 1e-12, 1e-14, 2, out)
    assert cut == (STEP_LIMIT, 2)


# --- balance schedules ---------------------------------------------------------------------


def test_a_pinned_segment_evaluates_its_ends_on_its_own_line() -> None:
    """η from 1 at β = 0 up to 1.5 at 180° and back to 1 at 360° (a table): pinned, the last
    segment gives its end value at β = 2π (which atan2 reports as just below 0), and the
    first its start value at β just below 0; unpinned, β just below 0 is the last segment's."""
    table = schedule.schedule_table(
        [(0.0, 180.0, 1.0, 1.5), (180.0, 360.0, 1.5, 1.0)], [(0.0, 360.0, 0.0, 0.0)]
    )
    assert table[0] == 2  # two segments: a kink at 180°
    p = np.concatenate([np.zeros(3), table])
    s = 3
    tiny = 1e-9
    cb, sb = math.cos(tiny), -math.sin(tiny)  # β = −1e-9 ≡ 2π − 1e-9
    eta_free, _ = schedule.scheduled_balance(cb, sb, p, s)
    assert eta_free == pytest.approx(1.0 + 0.5 * tiny / math.pi, rel=1e-12)
    schedule.pin_segment(p, s, 1)
    assert schedule.scheduled_balance(cb, sb, p, s)[0] == pytest.approx(eta_free, rel=1e-12)
    assert schedule.scheduled_balance(1.0, 0.0, p, s)[0] == pytest.approx(1.0, abs=1e-15)
    schedule.pin_segment(p, s, 0)
    # on the first segment's line, extended below its start: η < 1
    assert schedule.scheduled_balance(cb, sb, p, s)[0] == pytest.approx(
        1.0 - 0.5 * tiny / math.pi, rel=1e-12
    )


def test_a_turn_starting_just_below_zero_steps_in_the_first_segment() -> None:
    """β = −2e-323 is 0 to the last bits: its revolution starts at 0 and its segment is the
    first, although β − 2π⌊β/2π⌋ rounds to 2π there."""
    table = schedule.schedule_table([(0.0, 90.0, 1.0, 1.0), (90.0, 360.0, 1.3, 1.3)],
                                    [(0.0, 360.0, 0.0, 0.0)])  # fmt: skip
    tiny = -2e-323
    assert tiny - 2 * math.pi * math.floor(tiny / (2 * math.pi)) == 2 * math.pi
    assert schedule.first_segment(table, 0, tiny) == (0, 0.0)
    assert schedule.first_segment(table, 0, 0.0) == (0, 0.0)
    assert schedule.first_segment(table, 0, math.radians(90.0)) == (1, 0.0)  # the one starting
    k, base = schedule.first_segment(table, 0, math.radians(400.0))
    assert (k, base) == (0, 2 * math.pi)


def test_a_schedule_with_a_gap_is_refused() -> None:
    with pytest.raises(ValueError, match="no piece covers"):
        schedule.schedule_table([(0.0, 90.0, 1.0, 1.0), (100.0, 360.0, 1.0, 1.0)],
                                [(0.0, 360.0, 0.0, 0.0)])  # fmt: skip


# --- the flight ------------------------------------------------------------------------------


def test_a_flight_that_never_lands_ends_after_the_longest_flight() -> None:
    """No drag, no surface within reach: the flight is followed for MAX_FLIGHT_TIME and
    ends unlanded where the parabola says."""
    g = 9.81
    end = fly(FlightStart((0.0, 0.0, 0.0), (3.0, 0.5, 2.0)), lambda _x: -1e9, 1e9, g, math.inf)
    assert not end.landed
    t = MAX_FLIGHT_TIME
    assert end.time == t
    assert end.position[0] == pytest.approx(3.0 * t, rel=1e-9)
    assert end.position[1] == pytest.approx(0.5 * t, rel=1e-9)
    assert end.position[2] == pytest.approx(2.0 * t - 0.5 * g * t * t, rel=1e-9)
    assert end.velocity[2] == pytest.approx(2.0 - g * t, rel=1e-9)
    assert end.path.shape[1] == 3


# --- the fixed-point kernels: the parallel loops are the serial ones ------------------------


def test_the_parallel_asymptotic_kernel_is_the_serial_one_run_by_run() -> None:
    """Two runs, one with a fixed point (10°) and one whose first turn has no balance (its
    start far above the upper speed limit): the loop over the cores gives the serial
    results bit for bit, and the second run is left undecided after its one turn."""
    from carving.analysis.cycle import CONVERGENCE_TOLERANCE, MAX_MAP_SPEED, TurnMap
    from carving.analysis.spec_build import build_run
    from carving.core import fixed_point as fp
    from carving.model.setup import MAX_TURNS

    setup = build_run({"slope": 10.0}).setup
    tm = TurnMap.from_setup(setup)
    s = tm.solver
    row = [math.radians(setup.initial_traverse_deg), setup.initial_speed**2, tm.beta_start,
           tm.u_factor, tm.beta_end, tm.beta_start]  # fmt: skip
    runs = np.array([row, [row[0], 4.0, *row[2:]]])
    params = np.array([tm.core_parameters] * 2)
    options = dict(
        tolerance=CONVERGENCE_TOLERANCE, v_cap=MAX_MAP_SPEED, xtol=1e-14, xrtol=1e-15,
        max_turns=MAX_TURNS, rtol=s.rtol, atol=s.atol, h_max=s.max_step, max_steps=s.max_steps,
    )  # fmt: skip
    serial = fp.asymptotic_kernel(params, runs, parallel=False, **options)
    parallel = fp.asymptotic_kernel(params, runs, parallel=True, **options)
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(a, b)
    scalars = serial[0]
    assert scalars[0, fp.K_OUTCOME] == fp.FOUND
    assert abs(tm(scalars[0, fp.K_V_STAR]) - scalars[0, fp.K_V_STAR]) <= 1e-12
    assert scalars[1, fp.K_OUTCOME] == fp.UNDECIDED and scalars[1, fp.K_INTEGRATED] == 1


def test_the_parallel_scan_is_the_serial_one_and_the_maps_own() -> None:
    from carving.analysis.cycle import MAX_MAP_SPEED, TurnMap
    from carving.analysis.roots import BISECT_MAXITER
    from carving.analysis.spec_build import build_run
    from carving.core import fixed_point as fp

    # Speeds inside each map's range of end speeds (no edge to bisect: that is slow as
    # plain Python; tests/test_fixed_point.py bisects them).
    maps = [TurnMap.from_setup(build_run({"slope": a}).setup) for a in (10.0, 12.0)]
    s = maps[0].solver
    v = np.array([[0.5, 0.6], [0.55, 0.65]])
    args = (
        np.array([tm.core_parameters for tm in maps]),
        np.array([[tm.beta_start, tm.u_factor, tm.beta_end] for tm in maps]),
        v,
    )
    options = dict(v_cap=MAX_MAP_SPEED, max_iter=BISECT_MAXITER, rtol=s.rtol, atol=s.atol,
                   h_max=s.max_step, max_steps=s.max_steps)  # fmt: skip
    serial = fp.scan_kernel(*args, parallel=False, **options)
    parallel = fp.scan_kernel(*args, parallel=True, **options)
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(a, b)
    f, codes, _beta_end, _signs = serial
    for k, tm in enumerate(maps):
        ref = tm.many(v[k])
        np.testing.assert_array_equal(codes[k], ref.codes)
        assert (codes[k] == COMPLETED).all()
        np.testing.assert_array_equal(f[k], ref.v_end)
