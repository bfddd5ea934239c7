"""Property tests of simulated runs, with setups drawn by hypothesis.

Each property follows from the equations of sec. d-eqs (eqs. DVDB, DXDB, DYDB, dbdt) and
must hold for any parameters: an energy invariant without dissipation, the mirror symmetry
of right and left turns, the scaling of dimensional results, the monotonicity of time, the
range of the turn radius, the closure of the force budget of eq. s5, and the agreement of
the batch path (``simulate_turns``) with the run path (``simulate_run``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import carving
from carving.core import sampling
from carving.core.system import N_FULL, S_U, pack_parameters
from carving.core.turn import integrate_turn
from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.setup import lower_speed_limit, upper_speed_limit

SOLVER = carving.SolverOptions()
SETTINGS = settings(max_examples=40, deadline=None)


@st.composite
def run_setups(
    draw,
    friction=None,
    sidecut=None,
    policy=RootPolicy.PHYSICAL,
    max_turns=4,
    steering=True,
    angulation=True,
):
    """A valid RunSetup whose initial state lies between the speed limits at β_ini."""
    slope = draw(st.floats(3.0, 30.0))
    mu = draw(st.floats(0.0, 0.1)) if friction is None else friction
    # K is 0 (no drag) or at least 1e-12 (ModelParameters' representable range)
    K = draw(st.one_of(st.just(0.0), st.floats(1e-12, 0.15))) if sidecut is None else sidecut
    b0 = draw(st.floats(30.0, 85.0))
    b1 = draw(st.floats(110.0, 170.0))
    turns = draw(st.integers(1, max_turns))
    dbeta = draw(st.sampled_from([0.0, 0.0, 10.0, 30.0])) if steering else 0.0
    if angulation:
        eta = draw(st.sampled_from([1.0, 1.0, 1.3, 2.0]))
        offset = draw(st.sampled_from([0.0, 0.0, 0.2, math.tan(math.radians(30.0))]))
        load = draw(st.sampled_from([0.0, 0.0, 0.0, 0.1]))  # inside-ski loading, appendix LIS
    else:
        eta, offset, load = 1.0, 0.0, 0.0
    params = carving.ModelParameters(slope, mu, K)
    balance = BalanceLaw(eta, offset, load)
    lo = lower_speed_limit(params, balance, b0) if policy is RootPolicy.PHYSICAL else 0.0
    hi = upper_speed_limit(params, balance, b0)
    v0 = lo + draw(st.floats(0.05, 0.95)) * (hi - lo)
    return carving.RunSetup(
        parameters=params,
        initial_traverse_deg=b0,
        initial_speed=v0,
        turn_end_deg=b1,
        turns=turns,
        transition=carving.Transition(dbeta),
        balance=balance,
        root_policy=policy,
    )


# --- energy --------------------------------------------------------------------------------------


@SETTINGS
@given(setup=run_setups(friction=0.0, sidecut=0.0, steering=False, max_turns=3))
def test_energy_conserved_without_friction_and_drag(setup):
    """With μ = K = 0, eq. DVDB and DYDB give d(v²/2 − y tan α)/dβ = 0: the invariant holds
    on every sample of every turn, across ideal transitions (speed and position kept)."""
    result = carving.simulate_run(setup)
    tan_alpha = setup.parameters.tan_alpha
    e0 = 0.5 * setup.initial_speed**2
    for turn in result.turns:
        s = turn.samples
        energy = 0.5 * s.v**2 - s.y * tan_alpha
        np.testing.assert_allclose(energy, e0, rtol=0, atol=1e-9)


# --- mirror symmetry -----------------------------------------------------------------------------


@SETTINGS
@given(setup=run_setups(max_turns=1))
def test_left_turn_mirrors_right_turn(setup):
    """Turn 1 of a run (a right turn) and the same turn with the left-turn parameter vector
    (eq. DXDB, lower sign): x mirrored, u, y, t and the turn's end identical."""
    result = carving.simulate_run(setup)
    right = result.turns[0]
    beta0 = math.radians(setup.initial_traverse_deg)
    y0 = np.zeros(N_FULL)
    y0[S_U] = setup.initial_speed**2
    p_left = setup.core_parameters(right_turn=False)
    out = integrate_turn(
        p_left,
        beta0,
        y0,
        math.radians(setup.turn_end_deg),
        SOLVER.rtol,
        SOLVER.atol,
        SOLVER.max_step,
        SOLVER.max_steps,
        True,
    )
    status, beta1, _end, _n, nodes_beta, nodes_y, dense, *_ = out
    assert carving.Termination.from_code(status) is right.reason
    assert beta1 == right.samples.beta[-1]
    table, _extrema = sampling.sample_turn(nodes_beta, nodes_y, dense, p_left, right.samples.beta)
    s = right.samples
    np.testing.assert_array_equal(table[:, sampling.C_X], -s.x)
    np.testing.assert_array_equal(table[:, sampling.C_Y], s.y)
    np.testing.assert_array_equal(table[:, sampling.C_T], s.t)
    np.testing.assert_array_equal(np.sqrt(np.maximum(table[:, sampling.C_U], 0.0)), s.v)
    np.testing.assert_array_equal(table[:, sampling.C_R], s.R)


def test_second_turn_of_run_is_a_mirrored_right_turn():
    """In a run, turn 2 (left) covers −dx of the same turn integrated as a right turn."""
    setup = carving.run_preset("15deg").with_changes(turns=2)
    result = carving.simulate_run(setup)
    left = result.turns[1]
    assert left.direction == "left"
    y0 = np.zeros(N_FULL)
    y0[S_U] = left.summary.v_start**2
    out = integrate_turn(
        setup.core_parameters(right_turn=True),
        math.radians(left.summary.beta_start_deg),
        y0,
        math.radians(setup.turn_end_deg),
        SOLVER.rtol,
        SOLVER.atol,
        SOLVER.max_step,
        SOLVER.max_steps,
        False,
    )
    assert math.sqrt(out[2][S_U]) == pytest.approx(left.summary.v_end, rel=1e-9)
    assert out[2][1] == pytest.approx(-left.summary.dx, rel=1e-9)
    assert out[2][2] == pytest.approx(left.summary.dy, rel=1e-9)


# --- scaling -------------------------------------------------------------------------------------


@SETTINGS
@given(
    slope=st.floats(5.0, 25.0),
    radius=st.floats(8.0, 60.0),
    drag_length=st.floats(200.0, 1000.0),
    power=st.sampled_from([-2, -1, 1, 2, 3]),
    gravity=st.floats(9.7, 9.9),
    mass=st.floats(40.0, 110.0),
)
def test_dimensionless_turns_depend_only_on_alpha_mu_K(
    slope, radius, drag_length, power, gravity, mass
):
    """Two skiers with the same K = R_sc/L_g (sec. d-eqs, eq. K-number) ski identical
    dimensionless runs; lengths scale with R_sc, speeds with sqrt(g R_sc), times with
    sqrt(R_sc/g) (V_sc = sqrt(g R_sc cos α), T_sc = R_sc/V_sc; eqs. Vg, Tg, Lg)."""
    c = 2.0**power  # a power of two keeps K = R_sc/L_g bitwise equal
    a = carving.SkierSki(radius, drag_length, mass=70.0)
    b = carving.SkierSki(c * radius, c * drag_length, mass=mass, gravity=gravity)
    assert a.sidecut_parameter == b.sidecut_parameter
    runs = []
    for skier in (a, b):
        params = skier.parameters(slope)
        v0 = 0.5 * upper_speed_limit(params, BalanceLaw(), 54.0) + 0.5 * lower_speed_limit(
            params, BalanceLaw(), 54.0
        )
        setup = carving.RunSetup(parameters=params, initial_speed=v0, turns=2, skier=skier)
        runs.append(carving.simulate_run(setup))
    ra, rb = runs
    assert ra.status is rb.status
    ca, cb = ra.columns(), rb.columns()
    for key in ("beta_deg", "t", "x", "y", "v", "R", "psi_deg", "phi_deg", "g_force"):
        np.testing.assert_array_equal(ca[key], cb[key])
    length = c
    speed = math.sqrt(c * gravity / a.gravity)
    time = math.sqrt(c * a.gravity / gravity)
    for key, ratio in (("x_m", length), ("y_m", length), ("R_m", length)):
        np.testing.assert_allclose(cb[key], ratio * ca[key], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cb["v_kmh"], speed * ca["v_kmh"], rtol=1e-12)
    np.testing.assert_allclose(cb["t_s"], time * ca["t_s"], rtol=1e-12)
    sa, sb = ra.scales, rb.scales
    assert sb.sidecut_radius == pytest.approx(length * sa.sidecut_radius, rel=1e-14)
    assert sb.drag_length == pytest.approx(length * sa.drag_length, rel=1e-14)
    assert sb.carving_speed == pytest.approx(speed * sa.carving_speed, rel=1e-12)
    assert sb.drag_speed == pytest.approx(speed * sa.drag_speed, rel=1e-12)
    assert sb.carving_time == pytest.approx(time * sa.carving_time, rel=1e-12)
    assert sb.drag_time == pytest.approx(time * sa.drag_time, rel=1e-12)
    assert sb.speed_ratio == pytest.approx(sa.speed_ratio, rel=1e-12)
    for ta, tb in zip(ra.to_dict()["turns"], rb.to_dict()["turns"], strict=True):
        for key in ("dx_m", "dy_m", "path_length_m", "R_min_m"):
            assert tb[key] == pytest.approx(length * ta[key], rel=1e-12, abs=1e-12)
        for key in ("v_start_kmh", "v_end_kmh", "mean_v_kmh", "time_mean_v_kmh"):
            assert tb[key] == pytest.approx(speed * ta[key], rel=1e-12)
        assert tb["duration_s"] == pytest.approx(time * ta["duration_s"], rel=1e-12)
        assert tb["mean_inv_R_per_m"] == pytest.approx(ta["mean_inv_R_per_m"] / length, rel=1e-12)


@SETTINGS
@given(slope=st.floats(5.0, 25.0), radius=st.floats(8.0, 60.0), c=st.floats(0.3, 3.0))
def test_same_K_from_any_scale_gives_the_same_turns(slope, radius, c):
    """With an arbitrary scale factor K may differ in its last bit; the turns still agree
    to far below the integration tolerance."""
    a = carving.SkierSki(radius, 400.0)
    b = carving.SkierSki(c * radius, c * 400.0)
    assert b.sidecut_parameter == pytest.approx(a.sidecut_parameter, rel=4e-16)
    va, vb = (
        carving.simulate_run(
            carving.RunSetup(parameters=s.parameters(slope), initial_speed=0.6, turns=1, skier=s)
        )
        for s in (a, b)
    )
    assert va.status is vb.status
    np.testing.assert_allclose(vb.columns()["v"], va.columns()["v"], rtol=1e-8)
    np.testing.assert_allclose(
        vb.columns()["x_m"], c * va.columns()["x_m"], rtol=1e-8, atol=1e-8 * radius
    )


# --- time, radius --------------------------------------------------------------------------------


def _all_preset_runs():
    return {name: carving.simulate_run(carving.run_preset(name)) for name in carving.RUN_PRESETS}


@pytest.fixture(scope="module")
def preset_runs():
    return _all_preset_runs()


def assert_time_increases(result):
    """t strictly increasing within every turn (dt/dβ = R/v > 0, eq. dbdt) and continuous
    from turn to turn (the transition is instantaneous)."""
    assert result.turns[0].samples.t[0] == 0.0
    previous_end = None
    for turn in result.turns:
        t = turn.samples.t
        if len(t) > 1:
            assert np.all(np.diff(t) > 0.0), turn.index
        if previous_end is not None:
            assert t[0] == previous_end
        previous_end = t[-1]


#: A turn that ends at the lower speed limit in its 23rd step (found by hypothesis).
LOWER_LIMIT_TURN = carving.RunSetup(
    parameters=carving.ModelParameters(3.0, 0.09829569541115002, 0.0),
    initial_traverse_deg=30.0,
    initial_speed=0.31147519928927536,
    turn_end_deg=110.0,
    turns=1,
)


@SETTINGS
@given(setup=run_setups(), squared=st.booleans())
@example(setup=LOWER_LIMIT_TURN, squared=False)
def test_time_increases_strictly(setup, squared):
    if squared:
        setup = setup.with_changes(root_policy=RootPolicy.SQUARED)
    assert_time_increases(carving.simulate_run(setup))


def test_time_increases_strictly_in_presets(preset_runs):
    for result in preset_runs.values():
        assert_time_increases(result)


def assert_radius_in_unit_interval(result):
    """0 < R ≤ 1 on every sample of every completed turn: R = cos Ψ (eq. turn-r)."""
    checked = 0
    for turn in result.turns:
        if turn.completed:
            R = turn.samples.R
            assert np.all(R > 0.0) and np.all(R <= 1.0), (turn.index, R.min(), R.max())
            assert 0.0 < turn.summary.R_min <= 1.0
            checked += 1
    return checked


@SETTINGS
@given(setup=run_setups())
def test_radius_in_unit_interval(setup):
    assert setup.root_policy is RootPolicy.PHYSICAL
    assert_radius_in_unit_interval(carving.simulate_run(setup))


def test_radius_in_unit_interval_in_presets(preset_runs):
    checked = sum(assert_radius_in_unit_interval(r) for r in preset_runs.values())
    assert checked > 100


# --- force budget --------------------------------------------------------------------------------


def assert_force_budget_closes(result):
    """⟨sin β tan α⟩_t − ⟨μ/cos Φ⟩_t − ⟨K v²⟩_t = Δv/Δt: eq. deq-speed integrated over
    the turn, the time-averaged version of the budget of eq. s5 (TurnSummary fields)."""
    checked = 0
    for turn in result.turns:
        s = turn.summary
        if not turn.completed:
            continue
        budget = s.time_geometric_term - s.time_friction_term - s.time_drag_term
        assert budget == pytest.approx((s.v_end - s.v_start) / s.duration, abs=1e-8)
        checked += 1
    return checked


@SETTINGS
@given(setup=run_setups())
def test_force_budget_closes(setup):
    assert_force_budget_closes(carving.simulate_run(setup))


def test_force_budget_closes_in_presets(preset_runs):
    assert sum(assert_force_budget_closes(r) for r in preset_runs.values()) > 100


# --- batch path == run path ----------------------------------------------------------------------


def batch_of(setup, **extra):
    """simulate_turns with the arguments of a RunSetup."""
    p = setup.parameters
    return carving.simulate_turns(
        setup.initial_speed,
        slope_deg=p.slope_deg,
        friction=p.friction,
        sidecut_parameter=p.sidecut_parameter,
        initial_traverse_deg=setup.initial_traverse_deg,
        turn_end_deg=setup.turn_end_deg,
        turns=setup.turns,
        steering_deg=setup.transition.steering_deg,
        eta=setup.balance.eta,
        angulation_offset=setup.balance.offset,
        inside_ski_load=setup.balance.load,
        root_policy=setup.root_policy,
        **extra,
    )


def assert_batch_equals_run(setup, **limits):
    run = carving.simulate_run(setup)
    batch = batch_of(setup, **limits)
    completed = sum(t.completed for t in run.turns)
    assert batch.reasons() == [run.status]
    assert int(batch.turns_completed) == completed
    assert float(batch.end_speed) == pytest.approx(run.final_speed, rel=0, abs=1e-12)
    assert float(batch.end_traverse_deg) == pytest.approx(
        run.last_turn.summary.beta_end_deg, abs=1e-9
    )


@SETTINGS
@given(setup=run_setups(max_turns=1), inclination=st.sampled_from([None, 60.0, 75.0]))
def test_batch_equals_run_single_turn(setup, inclination):
    """simulate_turns and simulate_run agree on the end of a single turn to 1e-12."""
    if inclination is not None:
        try:
            setup = setup.with_changes(limits=carving.Limits(max_inclination_deg=inclination))
        except carving.InitialStateError:
            assume(False)  # the limit is exceeded already at the start
    assert_batch_equals_run(setup, max_inclination_deg=inclination)


def test_batch_equals_run_presets():
    """The paper's runs (up to 20 linked turns each) end at the same speed by both paths,
    to 1e-12, as single turns do."""
    differences = {}
    for name in carving.RUN_PRESETS:
        setup = carving.run_preset(name)
        run = carving.simulate_run(setup)
        batch = batch_of(setup)
        assert batch.reasons() == [run.status], name
        assert int(batch.turns_completed) == sum(t.completed for t in run.turns), name
        differences[name] = abs(float(batch.end_speed) - run.final_speed)
    bad = {k: f"{v:.2e}" for k, v in differences.items() if not v <= 1e-12}
    assert not bad, f"|v_end(simulate_turns) - v_end(simulate_run)| > 1e-12 for {bad}"


def test_turn_end_speed_independent_of_start_position():
    """The equations do not involve x, y or t, so a turn's speed cannot depend on where on the
    slope it starts — beyond the integration tolerance, which scales the error control of
    x, y and t by their size."""
    p = pack_parameters(math.tan(math.radians(15.0)), 0.04, 13.0 / 400.0)
    ends = []
    for offset in (0.0, 1.0, 100.0, 1e4):
        y0 = np.array([0.57**2, offset, offset, offset])
        out = integrate_turn(
            p, 0.3 * math.pi, y0, 0.9 * math.pi, SOLVER.rtol, SOLVER.atol, SOLVER.max_step,
            SOLVER.max_steps, False,
        )  # fmt: skip
        ends.append(out[2][S_U])
    assert np.ptp(ends) <= 10 * SOLVER.rtol * max(ends)
