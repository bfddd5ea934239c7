"""Finite transitions: the straight crossover (docs/transitions.md, issue 10 §2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import carving
from carving.analysis.spec_build import build_run
from carving.core.linked import run_many_linked, run_one_linked
from carving.core.transition_phase import straight_after_length, straight_after_time
from carving.model.errors import ParameterError
from carving.model.reasons import Termination
from carving.model.simulate import simulate_run
from carving.model.spec_options import OptionError
from carving.model.transitions import MAX_CROSSOVER, Crossover, SkiddedPivot, Transition


def _reference(u0: float, along: float, K: float, duration: float) -> tuple[float, float, float]:
    """dv/dt = A − K v², ds/dt = v by scipy at tight tolerance, to the stop if any."""

    def stop(_t: float, z: np.ndarray) -> float:
        return float(z[0])

    stop.terminal = True  # type: ignore[attr-defined]
    stop.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(
        lambda _t, z: [along - K * z[0] * abs(z[0]), z[0]],
        (0.0, duration),
        [math.sqrt(u0), 0.0],
        rtol=1e-13,
        atol=1e-15,
        events=stop,
    )
    return sol.y[0, -1] ** 2, sol.y[1, -1], sol.t[-1]


CASES = [
    (0.5, 0.2, 0.03, 2.0),  # accelerating towards the terminal speed (tanh)
    (2.0, 0.2, 0.5, 1.0),  # above the terminal speed, slowing towards it (coth)
    (0.5, -0.2, 0.03, 0.5),  # slowing (tan), not stopping
    (0.5, -0.2, 0.03, 20.0),  # stopping inside the segment
    (0.5, 0.0, 0.03, 3.0),  # drag alone
    (0.5, 0.2, 0.0, 2.0),  # no drag, accelerating
    (0.5, -0.2, 0.0, 5.0),  # no drag, stopping
    (0.0, 0.1, 0.1, 1.0),  # from rest
    (0.3, 0.1, 1e-14, 1.0),  # vanishing drag
]


@pytest.mark.parametrize(("u0", "along", "K", "duration"), CASES)
def test_closed_form_matches_an_independent_integration(
    u0: float, along: float, K: float, duration: float
) -> None:
    u, s, t, stopped = straight_after_time(u0, along, K, duration)
    u_ref, s_ref, t_ref = _reference(u0, along, K, duration)
    assert u == pytest.approx(u_ref, rel=1e-9, abs=1e-12)
    assert s == pytest.approx(s_ref, rel=1e-9, abs=1e-12)
    assert t == pytest.approx(t_ref, rel=1e-9, abs=1e-12)
    assert stopped == (t < duration)
    # The length form gives the same segment back: the same end speed and duration.
    u2, s2, t2, stopped2 = straight_after_length(u0, along, K, s)
    assert u2 == pytest.approx(u, rel=1e-9, abs=1e-12)
    assert t2 == pytest.approx(t, rel=1e-9, abs=1e-12)
    assert s2 == pytest.approx(s, rel=1e-12, abs=1e-15)
    assert stopped2 == stopped


@settings(max_examples=60, deadline=None)
@given(
    u0=st.floats(0.0, 4.0),
    along=st.floats(-1.0, 1.0),
    K=st.one_of(st.just(0.0), st.floats(1e-9, 2.0)),
    duration=st.floats(0.0, 20.0),
)
def test_time_and_length_forms_agree(u0: float, along: float, K: float, duration: float) -> None:
    """The segment found by its duration, given by its length, takes that duration back
    (two independent closed forms: v(t), s(t) and u(s), t(s)); everything finite."""
    u, s, t, stopped = straight_after_time(u0, along, K, duration)
    assert all(math.isfinite(x) and x >= 0.0 for x in (u, s, t))
    u2, s2, t2, stopped2 = straight_after_length(u0, along, K, s)
    assert all(math.isfinite(x) and x >= 0.0 for x in (u2, s2, t2))
    assert u2 == pytest.approx(u, rel=1e-7, abs=1e-9)
    if not stopped and s > 1e-6:
        assert t2 == pytest.approx(t, rel=1e-6, abs=1e-9)
    if stopped:
        assert stopped2 or u2 < 1e-9


def test_no_nan_at_the_edges() -> None:
    for args in [(0.0, 0.0, 0.0, 1.0), (0.0, -1.0, 1.0, 1.0), (1.0, 0.0, 0.0, 0.0),
                 (1.0, 1e3, 1e3, 1e3), (1e6, -1e3, 1e3, 1e3), (1.0, 1.0, 1e-300, 1e3)]:  # fmt: skip
        for f in (straight_after_time, straight_after_length):
            assert all(math.isfinite(x) for x in f(*args)[:3]), (f, args)


def test_energy_is_conserved_without_friction_and_drag() -> None:
    """μ = K = 0: v²/2 − y tan α is constant along the crossover (docs/transitions.md)."""
    tan_a, beta = math.tan(math.radians(5)), math.radians(150)
    u, s, _t, _stopped = straight_after_time(0.49, math.sin(beta) * tan_a, 0.0, 0.7)
    assert 0.5 * u - s * math.sin(beta) * tan_a == pytest.approx(0.5 * 0.49, rel=1e-14)
    setup = carving.RunSetup(
        carving.ModelParameters(5.0, 0.0, 0.0),
        initial_speed=0.3,
        turns=3,
        transition=Transition(0.0, Crossover(duration=0.5)),
    )
    r = simulate_run(setup)
    assert r.completed
    energy = [0.5 * t.samples.v**2 - t.samples.y * tan_a for t in r.turns]
    e0 = energy[0][0]
    for e in energy:
        assert np.allclose(e, e0, rtol=0, atol=1e-9)
    for t in r.turns[:-1]:
        assert t.transition_after is not None
        p = t.transition_after.path
        assert np.allclose(0.5 * p.v**2 - p.y * tan_a, e0, rtol=0, atol=1e-9)


def test_a_vanishing_crossover_is_todays_run() -> None:
    base = carving.run_preset("15deg")
    today = simulate_run(base)
    zero = simulate_run(base.with_changes(transition=Transition(0.0, Crossover(duration=0.0))))
    assert [t.summary for t in zero.turns] == [t.summary for t in today.turns]
    for dur, length in ((1e-14, 0.0), (0.0, 1e-14)):  # 19 transitions: < 1e-12 in all
        tiny = simulate_run(base.with_changes(transition=Transition(0.0, Crossover(dur, length))))
        assert len(tiny.turns) == len(today.turns)
        for a, b in zip(tiny.turns, today.turns, strict=True):
            for name in ("v", "x", "y", "t", "R"):
                assert np.allclose(getattr(a.samples, name), getattr(b.samples, name),
                                   rtol=0, atol=1e-12)  # fmt: skip


def test_the_trajectory_is_continuous_and_straight_through_the_crossover() -> None:
    setup = carving.run_preset("15deg").with_changes(
        turns=3, transition=Transition(0.0, Crossover(length=0.4))
    )
    r = simulate_run(setup)
    for t, nxt in zip(r.turns, r.turns[1:], strict=False):
        tr = t.transition_after
        assert tr is not None
        s = tr.summary
        assert s.crossover_length == pytest.approx(0.4, rel=1e-14)
        assert math.hypot(s.crossover_dx, s.crossover_dy) == pytest.approx(0.4, rel=1e-12)
        # The next turn starts where the segment ends, at the same speed (no steering).
        assert nxt.samples.x[0] == pytest.approx(t.samples.x[-1] + s.crossover_dx, abs=1e-12)
        assert nxt.samples.y[0] == pytest.approx(t.samples.y[-1] + s.crossover_dy, abs=1e-12)
        assert nxt.samples.t[0] == pytest.approx(t.samples.t[-1] + s.crossover_duration)
        assert nxt.summary.v_start == pytest.approx(s.v_out, rel=1e-14)
        # Straight: the segment's direction is the turn's end direction (β_fin).
        b = math.radians(t.summary.beta_end_deg)
        sign = 1.0 if t.direction == "right" else -1.0
        assert math.atan2(s.crossover_dy, s.crossover_dx) == pytest.approx(
            math.atan2(math.sin(b), -sign * math.cos(b))
        )


def test_steering_pivots_at_the_end_of_the_crossover() -> None:
    setup = carving.run_preset("20deg-steered-45").with_changes(
        turns=3, transition=Transition(45.0, Crossover(duration=0.2))
    )
    r = simulate_run(setup)
    s = r.turns[0].transition_after.summary  # type: ignore[union-attr]
    assert s.v_out == pytest.approx(s.v_pivot * math.cos(math.radians(45.0)), rel=1e-14)
    assert s.v_pivot != pytest.approx(s.v_in)
    assert r.turns[1].summary.beta_start_deg == pytest.approx(180 - 162 + 45)


def test_the_skier_may_stop_in_the_crossover() -> None:
    # μ = 0.1 > sin β_fin tan α = 0.083 at 15°: the crossover slows the skier to a stop.
    setup = carving.RunSetup(
        carving.ModelParameters(15.0, 0.1, 0.0325),
        turns=3,
        transition=Transition(0.0, Crossover(duration=50.0)),
    )
    r = simulate_run(setup)
    assert r.status is Termination.STOPPED_IN_TRANSITION
    tr = r.turns[-1].transition_after
    assert tr is not None and tr.summary.v_out == 0.0
    assert tr.summary.crossover_duration < 50.0
    assert "transition" in r.message
    d = r.to_dict()
    assert d["status"] == "stopped_in_transition"
    assert d["turns"][-1]["transition_reason"] == "stopped_in_transition"


def test_the_batch_core_gives_the_runs_results() -> None:
    setup = carving.run_preset("20deg-steered-45").with_changes(
        turns=5, transition=Transition(45.0, Crossover(duration=0.2), SkiddedPivot(2.0))
    )
    solver = carving.SolverOptions()
    r = simulate_run(setup, solver)
    p = setup.core_parameters(True)
    args = (math.radians(54.0), setup.initial_speed**2, math.radians(162.0))
    u, code, _beta, done = run_one_linked(
        p, *args, setup.transition.core_vector(), 5, solver.rtol, solver.atol, solver.max_step,
        solver.max_steps,
    )  # fmt: skip
    assert done == 5 and code == 0
    assert math.sqrt(u) == pytest.approx(r.final_speed, rel=1e-12)
    many = run_many_linked(
        np.tile(p, (3, 1)), *(np.full(3, a) for a in args),
        np.tile(setup.transition.core_vector(), (3, 1)), 5, solver.rtol, solver.atol,
        solver.max_step, solver.max_steps,
    )  # fmt: skip
    assert np.allclose(np.sqrt(many[0]), r.final_speed, rtol=1e-12, atol=0)


def test_simulate_turns_gives_the_runs_results() -> None:
    from carving.model.batch import simulate_turns

    setups = [
        carving.run_preset("20deg-steered-45").with_changes(
            turns=4, transition=Transition(45.0, Crossover(duration=d), SkiddedPivot(c))
        )
        for d, c in ((0.0, 0.7), (0.3, 3.0))
    ]
    out = simulate_turns(
        1 / 3, slope_deg=20.0, turns=4, steering_deg=45.0, root_policy="squared",
        transition_duration=[0.0, 0.3], lateral_resistance=[0.7, 3.0],
    )  # fmt: skip
    for k, setup in enumerate(setups):
        r = simulate_run(setup)
        assert out.end_speed[k] == pytest.approx(r.final_speed, rel=1e-12)
        assert out.reason[k] == r.status.value
    plain = simulate_turns(0.57, turns=3)
    assert plain.end_speed == simulate_run(carving.run_preset("15deg").with_changes(
        turns=3)).final_speed  # fmt: skip
    with pytest.raises(ParameterError, match="transition_duration"):
        simulate_turns(0.57, transition_duration=-1.0)
    with pytest.raises(ParameterError, match=r"transition_length\[1\]"):
        simulate_turns(0.57, transition_duration=[0.1, 0.1], transition_length=[0.0, 0.2])
    with pytest.raises(ParameterError, match="lateral_resistance"):
        simulate_turns(0.57, lateral_resistance=0.0)


def test_the_asymptotic_turn_refuses_finite_transitions() -> None:
    from carving.analysis.cycle import asymptotic_turn

    setup = carving.run_preset("15deg").with_changes(
        transition=Transition(0.0, Crossover(duration=0.1))
    )
    with pytest.raises(ParameterError, match="transition must be instantaneous"):
        asymptotic_turn(setup)


def test_bad_crossovers_are_refused_on_both_sides_of_each_bound() -> None:
    assert Crossover(duration=0.0).is_instantaneous
    assert Crossover(duration=MAX_CROSSOVER).duration == MAX_CROSSOVER
    for bad in (-1e-9, MAX_CROSSOVER * (1 + 1e-9), math.nan, math.inf):
        with pytest.raises(ParameterError, match="duration must be"):
            Crossover(duration=bad)
        with pytest.raises(ParameterError, match="length must be"):
            Crossover(length=bad)
    with pytest.raises(ParameterError, match="one of the two"):
        Crossover(duration=0.1, length=0.1)


def test_the_specification_takes_seconds_and_metres() -> None:
    built = build_run({"transition_time": 0.25})
    scales = built.setup.skier.scales(15.0)  # type: ignore[union-attr]
    assert built.setup.transition.crossover.duration * scales.carving_time == pytest.approx(0.25)
    built = build_run({"transition_length": 3.0})
    assert built.setup.transition.crossover.length * 13.0 == pytest.approx(3.0)
    assert build_run({"transition_time": 60.0}).setup.transition.crossover.duration > 0
    assert build_run({"transition_time": 0.0}).spec.to_mapping() == build_run({}).spec.to_mapping()
    for bad, option in (({"transition_time": -0.1}, "transition_time"),
                        ({"transition_time": 60.001}, "transition_time"),
                        ({"transition_length": -1}, "transition_length"),
                        ({"transition_length": 1000.1}, "transition_length"),
                        ({"transition_time": 0.2, "K": 0}, "transition_time")):  # fmt: skip
        with pytest.raises(OptionError) as err:
            build_run(bad)
        assert err.value.option == option
    with pytest.raises(OptionError):
        build_run({"transition_time": 0.2, "transition_length": 1.0})


def test_command_line_errors_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    from carving.cli.main import main

    for argv in (["run", "--transition-time", "-1"], ["run", "--transition-length", "x"],
                 ["run", "--transition-time", "0.2", "--transition-length", "1"]):  # fmt: skip
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "--transition-" in err


def test_the_json_states_the_unit_of_the_transitions_energies() -> None:
    """A run's JSON names the unit of every number it holds: the crossover's dissipation is
    an energy per unit mass [V_sc²] (docs/transitions.md), with its twin in joules."""
    result = simulate_run(build_run({"transition_time": 0.3, "turns": 2}).setup)
    d = result.to_dict()
    assert d["units"]["energy"] == "V_sc^2 (per unit mass)"
    turn = d["turns"][0]
    assert turn["transition_crossover_dissipation"] > 0.0
    assert turn["transition_crossover_dissipation_J"] > turn["transition_crossover_dissipation"]
