"""Balance laws whose angulation varies through the turn (issue 10 §3).

The schedules of ``carving.model.schedules`` make the angulation ratio η (eq. ang-1) and
the offset A (eq. ang-2) functions of β; the compiled core evaluates them
(``carving.core.schedule``) and the integrator lands on every breakpoint.  The tests
check the extension against the model it extends (a constant schedule is today's law bit
for bit; η = 1, A = 0 in both phases is the stacked Ideal Carving Equation, eq. DICE),
the switch against an independent composition of two constant-law turns, and the
evaluation against an independent interpolation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import carving
from carving.core.closure import balance_radius
from carving.core.events import COMPLETED, NO_BALANCE
from carving.core.schedule import (
    schedule_table,
    scheduled_balance,
    stack_parameter_rows,
)
from carving.core.system import N_FULL, P_SCHEDULE, S_U
from carving.core.turn import integrate_turn
from carving.model.balance import MAX_OFFSET, BalanceLaw
from carving.model.errors import ParameterError
from carving.model.parameters import MAX_ETA
from carving.model.schedules import (
    MAX_KNOTS,
    PhaseSchedule,
    TableSchedule,
    parse_schedule,
)
from carving.model.setup import lower_speed_limit, upper_speed_limit

HALF_PI = math.pi / 2


def _run(law: BalanceLaw, turns: int = 3, **changes: object) -> carving.RunResult:
    setup = carving.run_preset("15deg").with_changes(balance=law, turns=turns, **changes)
    return carving.simulate_run(setup)


def _samples(result: carving.RunResult) -> np.ndarray:
    return np.concatenate(
        [np.column_stack([t.samples.beta, t.samples.v, t.samples.R, t.samples.x, t.samples.y,
                          t.samples.t]) for t in result.turns]
    )  # fmt: skip


def _turn(law: BalanceLaw, beta0_deg: float, beta1_deg: float, v0: float, slope: float = 15.0):
    """One right turn of the 15° run's skier from (β₀, v₀) to β₁, with stored steps."""
    setup = carving.run_preset("15deg").with_changes(
        parameters=carving.ModelParameters(slope, 0.04, 0.0325), balance=law
    )
    p = setup.core_parameters(True)
    y = np.zeros(N_FULL)
    y[S_U] = v0 * v0
    return p, integrate_turn(
        p, math.radians(beta0_deg), y, math.radians(beta1_deg), 1e-10, 1e-12,
        math.radians(10.0), 200_000, True,
    )  # fmt: skip


# --- reduction to the model it extends ---------------------------------------------------------


@pytest.mark.parametrize(
    "law",
    [
        BalanceLaw(eta_schedule=PhaseSchedule(1.3, 1.3)),
        BalanceLaw(eta_schedule=TableSchedule((0.0, 90.0, 180.0), (1.3, 1.3, 1.3))),
        BalanceLaw(eta_schedule=TableSchedule((40.0,), (1.3,))),
    ],
    ids=["phases", "table", "one-knot"],
)
def test_constant_schedule_is_the_constant_law_bit_for_bit(law: BalanceLaw) -> None:
    constant = _run(BalanceLaw(1.3))
    scheduled = _run(law)
    assert scheduled.status == constant.status
    assert np.array_equal(_samples(scheduled), _samples(constant))


def test_constant_offset_schedule_is_the_constant_law_bit_for_bit() -> None:
    a = math.tan(math.radians(5.0))
    constant = _run(BalanceLaw(1.2, a))
    scheduled = _run(BalanceLaw(1.2, offset_schedule=PhaseSchedule(a, a)))
    assert np.array_equal(_samples(scheduled), _samples(constant))


def test_stacked_in_both_phases_is_the_ideal_carving_equation() -> None:
    """η = 1 and A = 0 in both phases: the stacked skier of eq. DICE, bit for bit."""
    law = BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.0), offset_schedule=PhaseSchedule(0, 0))
    stacked = _run(carving.stacked(), turns=4)
    assert np.array_equal(_samples(_run(law, turns=4)), _samples(stacked))
    # and the radius is the ICE root at every sample (eq. DICE: a' = v², b' = −cos β tan α)
    s = _run(law, turns=1).turns[0].samples
    ice = balance_radius(s.v, s.beta, math.tan(math.radians(15.0)))
    np.testing.assert_allclose(s.R, ice, rtol=1e-13)


# --- the per-phase switch --------------------------------------------------------------------


def test_switch_is_located_exactly_and_r_jumps_to_each_phase_closure() -> None:
    eta_u, eta_l = 1.0, 1.25
    law = BalanceLaw(eta_schedule=PhaseSchedule(eta_u, eta_l))
    p, out = _turn(law, 54.0, 162.0, 0.57)
    assert out.status == COMPLETED
    nodes = list(out.nodes_beta)
    assert HALF_PI in nodes  # a step ends on β = π/2 exactly
    i = nodes.index(HALF_PI)
    v = math.sqrt(out.nodes_y[i, S_U])
    ta = math.tan(math.radians(15.0))
    r_upper = float(balance_radius(v, HALF_PI, ta, eta=eta_u))
    r_lower = float(balance_radius(v, HALF_PI, ta, eta=eta_l))
    assert r_lower < r_upper  # more angulation, a tighter turn (eq. ang-1)
    # The model's samples on either side of the switch: each phase's closure.
    setup = carving.run_preset("15deg").with_changes(balance=law, turns=1)
    from carving.core.sampling import C_R, C_U, sample_turn

    eps = 1e-9
    table, _ = sample_turn(
        out.nodes_beta, out.nodes_y, out.dense, p, np.array([HALF_PI - eps, HALF_PI + eps])
    )
    assert setup.balance.is_scheduled
    for row, eta in ((0, eta_u), (1, eta_l)):
        beta = HALF_PI + (eps if row else -eps)
        expected = balance_radius(math.sqrt(table[row, C_U]), beta, ta, eta=eta)
        assert table[row, C_R] == pytest.approx(float(expected), rel=1e-12)
    assert table[0, C_R] == pytest.approx(r_upper, rel=1e-7)
    assert table[1, C_R] == pytest.approx(r_lower, rel=1e-7)


def test_switch_equals_two_constant_law_turns_joined_at_the_fall_line() -> None:
    """An independent composition: the Upper-C with η_u to β = 90°, then the Lower-C with
    η_l from that state.  Landing exactly on the switch makes the scheduled turn the same
    to the integrator's tolerance (a step straddling it would be off by far more)."""
    eta_u, eta_l = 1.0, 1.25
    _, whole = _turn(BalanceLaw(eta_schedule=PhaseSchedule(eta_u, eta_l)), 54.0, 162.0, 0.57)
    _, upper = _turn(BalanceLaw(eta_u), 54.0, 90.0, 0.57)
    setup = carving.run_preset("15deg").with_changes(balance=BalanceLaw(eta_l))
    y = upper.y.copy()
    lower = integrate_turn(
        setup.core_parameters(True), HALF_PI, y, math.radians(162.0), 1e-10, 1e-12,
        math.radians(10.0), 200_000, True,
    )  # fmt: skip
    assert upper.beta == HALF_PI and lower.status == COMPLETED
    # the Upper-C is the same integration, step for step
    i = list(whole.nodes_beta).index(HALF_PI)
    assert np.array_equal(whole.nodes_y[i], upper.y)
    # the Lower-C continues from the Upper-C's end state (x, y, t included)
    np.testing.assert_allclose(whole.y[:4], lower.y[:4], rtol=1e-9)


def test_no_balance_under_the_next_phase_ends_the_turn_on_the_switch() -> None:
    """A Lower-C law whose upper speed limit V_sc(η) = 1/sqrt(η) (eq. upper-limit-ang) is
    below the speed at the fall line ends the turn there, for want of balance."""
    _, out = _turn(BalanceLaw(eta_schedule=PhaseSchedule(1.0, 2.0)), 54.0, 162.0, 0.85)
    assert out.status == NO_BALANCE
    assert out.beta == HALF_PI
    assert math.sqrt(out.y[S_U]) > 1.0 / math.sqrt(2.0)


def test_run_reports_the_end_on_the_switch_with_the_law_it_ended_in() -> None:
    result = _run(BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.2)), turns=3)
    last = result.turns[-1]
    assert last.reason.value == "no_balance"
    assert last.samples.beta[-1] == pytest.approx(HALF_PI, abs=1e-15)
    # the end is reported with the Upper-C law (a balance exists there): R > 0, finite g
    assert last.samples.R[-1] > 0.1
    assert last.summary.g_max < 10.0


def test_single_turn_of_360_deg_lands_on_both_phase_switches() -> None:
    """The 360° turn of sec. "The effect of angulation" (preset 360-angulated, A of
    Θ(0) = 30°), with A per phase: the Lower-C lies between 90° and 270°."""
    base = carving.run_preset("360-angulated")
    a = base.balance.offset
    law = BalanceLaw(offset_schedule=PhaseSchedule(a, 1.2 * a))
    result = carving.simulate_run(base.with_changes(balance=law))
    p = base.core_parameters(True, law)
    y = np.zeros(N_FULL)
    y[S_U] = base.initial_speed**2
    out = integrate_turn(
        p, math.radians(54.0), y, math.radians(414.0), 1e-10, 1e-12, math.radians(10.0),
        200_000, True,
    )  # fmt: skip
    assert out.status == COMPLETED and result.status.value == "completed"
    nodes = list(out.nodes_beta)
    assert HALF_PI in nodes and 3 * HALF_PI in nodes
    assert result.turns[0].samples.beta[-1] == pytest.approx(math.radians(414.0))


# --- tables ------------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.0, 360.0), min_size=1, max_size=8, unique=True),
    st.lists(st.floats(1.0, 3.0), min_size=8, max_size=8),
    st.lists(st.floats(0.0, 2.0), min_size=8, max_size=8),
    st.floats(0.0, 359.999),
)
def test_table_evaluation_matches_an_independent_interpolation(
    betas: list[float], etas: list[float], offsets: list[float], beta_deg: float
) -> None:
    b = tuple(sorted(betas))
    eta = TableSchedule(b, tuple(etas[: len(b)]))
    off = TableSchedule(b[::-1][::-1], tuple(offsets[: len(b)]))
    law = BalanceLaw(eta_schedule=eta, offset_schedule=off)
    p = carving.run_preset("15deg").with_changes(balance=law).core_parameters(True)
    r = math.radians(beta_deg)
    got = scheduled_balance(math.cos(r), math.sin(r), p, int(p[P_SCHEDULE]))
    # independently: linear between the knots, held beyond them (numpy's interp)
    expect = (np.interp(beta_deg, b, etas[: len(b)]), np.interp(beta_deg, b, offsets[: len(b)]))
    assert got == pytest.approx(expect, rel=1e-9, abs=1e-9)


def test_run_with_a_table_follows_the_closure_with_the_interpolated_eta() -> None:
    knots = ((0.0, 60.0, 100.0, 180.0), (1.0, 1.0, 1.3, 1.1))
    law = BalanceLaw(eta_schedule=TableSchedule(*knots))
    _, out = _turn(law, 54.0, 162.0, 0.57)
    assert out.status == COMPLETED
    for knot in (60.0, 100.0):  # the kinks are landed on
        assert math.radians(knot) in list(out.nodes_beta)
    s = _run(law, turns=1).turns[0].samples
    eta = np.interp(np.degrees(s.beta), *knots)
    ta = math.tan(math.radians(15.0))
    expected = [
        float(balance_radius(v, b, ta, eta=e)) for v, b, e in zip(s.v, s.beta, eta, strict=True)
    ]
    np.testing.assert_allclose(s.R, expected, rtol=1e-9)


def test_table_pieces_merge_where_the_law_is_one_line() -> None:
    """Collinear knots and constant stretches need no breakpoint; a kink does."""
    straight = schedule_table(TableSchedule((0.0, 90.0, 180.0), (1.0, 1.5, 2.0)).pieces(),
                              [(0.0, 360.0, 0.0, 0.0)])  # fmt: skip
    kinked = schedule_table(TableSchedule((0.0, 90.0, 180.0), (1.0, 1.5, 1.5)).pieces(),
                            [(0.0, 360.0, 0.0, 0.0)])  # fmt: skip
    assert straight[0] == 2  # [0°, 180°] and the held end [180°, 360°]
    assert kinked[0] == 2  # [0°, 90°] and the held 1.5 from 90° on


def test_parameter_rows_of_different_lengths_stack_for_the_batch_core() -> None:
    setup = carving.run_preset("15deg")
    plain = setup.core_parameters(True)
    sched = setup.core_parameters(True, BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.2)))
    rows = stack_parameter_rows([plain, sched])
    assert rows.shape == (2, sched.shape[0])
    assert np.array_equal(rows[0, : plain.shape[0]], plain)
    assert np.array_equal(rows[1], sched)


def test_asymptotic_turn_takes_a_schedule() -> None:
    """The turn map of analysis/cycle.py runs the batch core with the schedule's table."""
    from carving.analysis.cycle import asymptotic_turn

    law = BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.1))
    base = carving.run_preset("5deg").with_changes(balance=law)
    a = asymptotic_turn(base)
    c = asymptotic_turn(base.with_changes(balance=BalanceLaw(1.0)))
    assert a.exists and c.exists and a.v_start is not None and a.v_end is not None
    assert a.v_end != pytest.approx(c.v_end, rel=1e-3)  # the Upper-C angulation matters
    # the fixed point is one of the run's own turns (simulate_run, not the batch core)
    one = carving.simulate_run(
        base.with_changes(turns=1, initial_traverse_deg=180.0 - base.turn_end_deg,
                          initial_speed=a.v_start)
    )  # fmt: skip
    assert one.turns[0].summary.v_end == pytest.approx(a.v_end, rel=1e-6)


# --- closed forms ------------------------------------------------------------------------------


def test_speed_limits_at_a_beta_use_the_law_there() -> None:
    params = carving.ModelParameters(15.0)
    law = BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.5))
    for beta, eta in ((60.0, 1.0), (90.0, 1.0), (91.0, 1.5), (150.0, 1.5)):
        assert upper_speed_limit(params, law, beta) == upper_speed_limit(
            params, BalanceLaw(eta), beta
        )
        assert lower_speed_limit(params, law, beta) == lower_speed_limit(
            params, BalanceLaw(eta), beta
        )


def test_closed_form_analyses_refuse_a_schedule() -> None:
    from carving.analysis.critical import SlopeSearch
    from carving.analysis.speed_limits import speed_limits

    law = BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.5))
    with pytest.raises(ParameterError, match="eta is a schedule; the speed limits"):
        speed_limits(carving.ModelParameters(15.0), law)
    with pytest.raises(ParameterError, match="critical-slope search needs a constant"):
        SlopeSearch(0.0325, 0.04, balance=law)
    assert speed_limits(carving.ModelParameters(15.0), BalanceLaw(1.5)).eta == 1.5


# --- bad schedules -----------------------------------------------------------------------------


def test_law_ranges_both_sides() -> None:
    BalanceLaw(eta_schedule=PhaseSchedule(1.0, MAX_ETA))
    BalanceLaw(offset_schedule=TableSchedule((0.0, 90.0), (0.0, MAX_OFFSET)))
    with pytest.raises(ParameterError, match=r"eta schedule values must be in \[1, 1000\]"):
        BalanceLaw(eta_schedule=PhaseSchedule(0.999, 1.2))
    with pytest.raises(ParameterError, match="eta schedule values"):
        BalanceLaw(eta_schedule=PhaseSchedule(1.0, MAX_ETA * 1.001))
    with pytest.raises(ParameterError, match="angulation_offset schedule values"):
        BalanceLaw(offset_schedule=PhaseSchedule(-1e-9, 0.0))
    with pytest.raises(ParameterError, match="cannot be given with eta_schedule"):
        BalanceLaw(1.2, eta_schedule=PhaseSchedule(1.0, 1.2))


def test_knots_both_sides() -> None:
    TableSchedule(tuple(float(i) for i in range(MAX_KNOTS)), (1.0,) * MAX_KNOTS)
    TableSchedule((0.0, 360.0), (1.0, 2.0))
    with pytest.raises(ParameterError, match=f"1 to {MAX_KNOTS} knots, got {MAX_KNOTS + 1}"):
        TableSchedule(tuple(float(i) for i in range(MAX_KNOTS + 1)), (1.0,) * (MAX_KNOTS + 1))
    with pytest.raises(ParameterError, match="1 to 64 knots, got 0"):
        TableSchedule((), ())
    with pytest.raises(ParameterError, match=r"must increase.*got 90 then 45"):
        TableSchedule((0.0, 90.0, 45.0), (1.0, 1.0, 1.0))
    with pytest.raises(ParameterError, match=r"must increase.*got 90 then 90"):
        TableSchedule((0.0, 90.0, 90.0), (1.0, 1.0, 1.0))
    with pytest.raises(ParameterError, match=r"beta must be in \[0, 360\].*got -1"):
        TableSchedule((-1.0, 90.0), (1.0, 1.0))
    with pytest.raises(ParameterError, match=r"beta must be in \[0, 360\].*got 360.5"):
        TableSchedule((0.0, 360.5), (1.0, 1.0))
    with pytest.raises(ParameterError, match="must be finite"):
        TableSchedule((0.0, 90.0), (1.0, math.nan))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("upper=1", "needs both upper= and lower="),
        ("upper=1,upper=2", "gives upper twice"),
        ("upper=1,middle=2", "per phase must be upper=X,lower=Y"),
        ("0:1,90", "knot '90' has no ':'"),
        ("0:1,x:2", "'x:2' is not a number"),
        ("0:1,90:inf", "must be finite"),
    ],
)
def test_bad_text(text: str, message: str) -> None:
    with pytest.raises(ParameterError, match=message) as err:
        parse_schedule("eta", text)
    assert str(err.value).startswith("eta ")
    assert "\n" not in str(err.value)


def test_text_round_trips() -> None:
    for s in (PhaseSchedule(1.0, 1.5), TableSchedule((0.0, 90.5, 180.0), (1.0, 1.4, 1.1 / 3))):
        assert parse_schedule("eta", s.text()) == s
    assert PhaseSchedule(1.0, 2.0).value_at(90.0) == 1.0  # the law the skier comes from
    assert PhaseSchedule(1.0, 2.0).value_at(90.000001) == 2.0
    assert PhaseSchedule(1.0, 2.0).value_at(270.0) == 2.0
    assert PhaseSchedule(1.0, 2.0).value_at(270.000001) == 1.0
    assert PhaseSchedule(1.0, 2.0).value_at(450.0) == 1.0  # β modulo 360°


# --- the gallery figure ------------------------------------------------------------------------


def test_fall_line_closure_in_closed_form() -> None:
    """At β = 90° the closure has b = −cos β tan α = 0, so R = sqrt(1 − a'²) with
    a' = η v² (the radius formula of carving.core.closure at b' = 0): the jump of R at a
    per-phase switch of η, as the docs state it."""
    for eta, v in ((1.0, 0.69), (1.5, 0.69), (1.2, 0.5)):
        expected = math.sqrt(1.0 - (eta * v * v) ** 2)
        got = float(balance_radius(v, HALF_PI, math.tan(math.radians(15.0)), eta=eta))
        assert got == pytest.approx(expected, rel=1e-12)


@pytest.mark.slow
def test_gallery_figure_of_angulation_per_phase() -> None:
    from carving.figures import FIGURES, ext_angulation_phases

    assert FIGURES["ext-angulation-phases"].kind == "extension"
    pf = ext_angulation_phases()
    d = pf.data
    assert all(d[k]["completed"] for k in ("stacked", "constant", "per_phase"))
    switch = d["switch"]
    assert switch["R_lower"] < switch["R_upper"]
    # the per-phase turn's samples next to the fall line: each phase's closure there
    turn = carving.simulate_run(
        carving.run_preset("5deg").with_changes(
            turns=6, balance=BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.5))
        )
    ).turns[-1]
    s = turn.samples
    below = np.flatnonzero(s.beta < HALF_PI)[-1]
    above = np.flatnonzero(s.beta > HALF_PI)[0]
    assert s.R[below] == pytest.approx(switch["R_upper"], abs=5e-3)
    assert s.R[above] == pytest.approx(switch["R_lower"], abs=5e-3)
    # the Lower-C of the per-phase turn is angulated: its Φ peak is the η = 1.5 run's
    # side of the stacked one
    assert d["per_phase"]["phi_max_deg"] > d["stacked"]["phi_max_deg"]
    # what docs/angulation-schedules.md says of the figure: the Lower-C is as tight as the
    # angulated run's (tighter, being faster), and after six turns the per-phase run is
    # slower than the stacked one and faster than the angulated one
    assert d["per_phase"]["R_min"] < d["constant"]["R_min"] < d["stacked"]["R_min"]
    assert d["constant"]["v_end"] < d["per_phase"]["v_end"] < d["stacked"]["v_end"]


@pytest.mark.slow
def test_benchmark_of_the_extensions_runs_and_reports_ratios() -> None:
    """benchmarks/schedules.py --quick: its last line is the JSON promised; ratios only
    checked for being positive numbers (times depend on the machine and its load)."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "schedules.py"), "--quick", "--json-only"],
        cwd=root, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("schedule_constant", "schedule_phases", "schedule_table"):
        assert report[f"{key}_cost_ratio"] > 0.0
    steps = report["schedule_steps"]
    # a constant schedule takes the constant law's steps; a switch adds the landing step
    assert steps["schedule_constant"] == steps["constant"]
    assert steps["schedule_phases"]["steps"] > steps["constant"]["steps"]
