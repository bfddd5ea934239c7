"""The asymptotic turn (:mod:`carving.analysis.cycle`) and the critical slopes
(:mod:`carving.analysis.critical`).

The asymptotic turn of the paper (secs. "Flat slope", "mss", "The effect of steering")
is the fixed point ``v* = F(v*)`` of the turn-to-turn map.  The fixed point found
directly is checked against the map itself, against long simulated runs, and its
multiplier against finite differences of the map and the ratio of successive distances
to v* along a run.  The critical slopes of secs. "sidecut-effect" (eq. alpha-c) and
"sec:gradient" (eq. cr-angle) are checked against their definitions: existence of the
asymptotic turn, and Φ_max = Φ_c.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import carving
from carving.analysis.critical import (
    ANALYTIC_INCLINATION_DEG,
    ANALYTIC_TRAVERSE,
    SlopeSearch,
    critical_gradient,
    critical_gradient_analytic,
    critical_slopes,
    fit_tan_alpha,
)
from carving.analysis.cycle import (
    TIGHT,
    AsymptoticTurn,
    TurnMap,
    asymptotic_turn,
    turns_to_converge,
)


@pytest.fixture(scope="module")
def cycles() -> dict[str, AsymptoticTurn]:
    """Asymptotic turns of the paper's runs, computed once."""
    names = ("5deg", "15deg", "20deg-steered-45", "13deg-SL", "13deg-GS", "13deg-DH")
    return {n: asymptotic_turn(carving.run_preset(n)) for n in names}


def _run(name: str, turns: int, **changes: object) -> carving.RunResult:
    setup = carving.run_preset(name).with_changes(turns=turns, **changes)
    return carving.simulate_run(setup, TIGHT)


# --- the fixed point --------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["5deg", "15deg", "20deg-steered-45", "13deg-DH"])
def test_fixed_point_of_the_turn_map(cycles, name):
    """The asymptotic turn solves F(v*) = v* to 1e-11, is stable (|F'| < 1), and its own
    turn (simulated from v* cos Δβ at 180° − β_fin + Δβ) ends at v*."""
    a = cycles[name]
    setup = carving.run_preset(name)
    assert a.exists and a.v_end is not None and a.multiplier is not None
    F = TurnMap.from_setup(setup)
    assert abs(F(a.v_end) - a.v_end) < 1e-11
    assert abs(a.multiplier) < 1.0
    steer = setup.transition.steering
    assert a.v_start == pytest.approx(a.v_end * math.cos(steer), rel=1e-15)
    assert a.turn is not None and a.turn.completed
    s = a.turn.summary
    assert s.beta_start_deg == pytest.approx(setup.transition.restart_deg(setup.turn_end_deg))
    assert s.beta_end_deg == pytest.approx(setup.turn_end_deg)
    assert s.v_start == pytest.approx(a.v_start, rel=1e-12)
    assert s.v_end == pytest.approx(a.v_end, rel=1e-9)


@pytest.mark.parametrize(("name", "turns"), [("15deg", 200), ("5deg", 200)])
def test_fixed_point_is_where_a_long_run_ends(cycles, name, turns):
    """secs. "Flat slope", "mss": a long run ends at the asymptotic speed, to ~1e-9;
    at 5° the multiplier ≈ 0.74 needs about 70 turns for that, 200 are plenty."""
    a = cycles[name]
    result = carving.simulate_run(carving.run_preset(name).with_changes(turns=turns))
    assert result.completed
    assert result.final_speed == pytest.approx(a.v_end, abs=1e-9)
    assert a.multiplier is not None
    assert abs(a.multiplier) ** turns * 1.0 < 1e-9


@pytest.mark.parametrize("name", ["5deg", "15deg", "20deg-steered-45"])
def test_multiplier_is_the_slope_of_the_map(cycles, name):
    """The multiplier F'(v*) agrees with a central finite difference of the map."""
    a = cycles[name]
    F = TurnMap.from_setup(carving.run_preset(name))
    h = 1e-5
    slope = (F(a.v_end + h) - F(a.v_end - h)) / (2.0 * h)
    assert a.multiplier == pytest.approx(slope, rel=1e-6, abs=1e-8)


def test_multiplier_is_the_contraction_along_a_run(cycles):
    """sec. "Flat slope": along the 5° run the distance to v* shrinks by the multiplier
    each turn, ever more exactly as the run nears v*."""
    a = cycles["5deg"]
    d = np.abs(_run("5deg", 45).end_speeds() - a.v_end)
    ratios = d[1:] / d[:-1]
    deviation = np.abs(ratios - a.multiplier)
    assert deviation[5] > deviation[35]
    assert np.all(deviation[28:40] < 3e-6)
    # The fast 15° run: distances shrink by ≈ 0.017 each turn (sec. mss).
    b = cycles["15deg"]
    d = np.abs(_run("15deg", 8).end_speeds() - b.v_end)
    ratios = d[1:] / d[:-1]
    assert ratios[2:5] == pytest.approx([b.multiplier] * 3, abs=2e-4)


@pytest.mark.parametrize(("name", "tolerance"), [("5deg", 1e-3), ("15deg", 1e-3), ("5deg", 1e-6)])
def test_turns_to_converge_matches_the_run(cycles, name, tolerance):
    """turns_to_converge is the first turn of the run that ends within the tolerance
    (relative) of v*."""
    v_star = cycles[name].v_end
    n = turns_to_converge(carving.run_preset(name), v_star, tolerance)
    assert n is not None
    ends = _run(name, n + 2).end_speeds()
    close = np.abs(ends - v_star) <= tolerance * v_star
    assert close[n - 1]
    assert not close[: n - 1].any()
    assert cycles[name].turns_to_converge == turns_to_converge(
        carving.run_preset(name), v_star, 1e-3
    )


def test_steered_transitions_give_a_fixed_point(cycles):
    """sec. "The effect of steering": with Δβ = 45° (eqs. str1, str2) the 20° run
    converges to an asymptotic turn, which a long run reaches; each turn starts at
    v* cos Δβ."""
    a = cycles["20deg-steered-45"]
    assert a.exists and a.v_end is not None
    result = carving.simulate_run(carving.run_preset("20deg-steered-45").with_changes(turns=60))
    assert result.final_speed == pytest.approx(a.v_end, abs=1e-9)
    starts = [t.summary.v_start for t in result.turns[1:]]
    ends = [t.summary.v_end for t in result.turns[:-1]]
    assert starts == pytest.approx([v * math.cos(math.radians(45.0)) for v in ends], rel=1e-12)
    # Another steering angle on the 15° slope.
    b = asymptotic_turn(carving.run_preset("15deg").with_changes(transition=carving.Transition(20)))
    assert b.exists
    F = TurnMap.from_setup(
        carving.run_preset("15deg").with_changes(transition=carving.Transition(20))
    )
    assert abs(F(b.v_end) - b.v_end) < 1e-11


@pytest.mark.parametrize(
    "law",
    [
        carving.angulation_ratio(1.2),
        carving.angulation_offset(math.tan(math.radians(10.0))),
        carving.inside_ski_loading(0.3),
        carving.BalanceLaw(1.1, 0.1, 0.05),
    ],
    ids=["ratio", "offset", "inside-ski", "combined"],
)
def test_every_balance_law_gives_a_fixed_point(law):
    """Angulation ratio (eq. ang-1), offset (eq. ang-2) and inside-ski loading (appendix
    LIS) runs on a 10° slope settle into an asymptotic turn, which a long run reaches."""
    setup = carving.run_preset("15deg").with_changes(
        parameters=carving.ModelParameters(10.0), balance=law
    )
    a = asymptotic_turn(setup, with_turn=False)
    assert a.exists and a.v_end is not None
    assert abs(TurnMap.from_setup(setup)(a.v_end) - a.v_end) < 1e-11
    result = carving.simulate_run(setup.with_changes(turns=80))
    assert result.final_speed == pytest.approx(a.v_end, abs=1e-9)


def test_no_asymptotic_turn_on_the_steep_slope():
    """sec. "sslope": at 35° every turn ends faster than it started until no balance
    exists (eq. cc2da), in the Upper-C (β < 90°)."""
    a = asymptotic_turn(carving.run_preset("35deg"))
    assert not a.exists
    assert a.v_end is None and a.multiplier is None and a.turn is None
    assert a.reason is carving.Termination.NO_BALANCE
    assert a.where_deg is not None and a.where_deg < 90.0
    assert "no balance" in a.message
    d = a.to_dict()
    assert d["exists"] is False and d["turn"] is None and "force_budget" not in d


def test_pure_carving_at_20_degrees_has_no_asymptotic_turn():
    """sec. "The effect of steering": without steering the 20° run cannot settle."""
    setup = carving.run_preset("20deg-steered-45").with_changes(transition=carving.Transition(0))
    a = asymptotic_turn(setup, with_turn=False)
    assert not a.exists
    assert a.reason is not None and not a.reason.completed


def test_to_dict(cycles):
    """to_dict carries exists, v_end, multiplier, turns_to_converge, the turn's summary
    (the keys of Turn.as_dict) and the force budget of eq. s5; km/h with scales."""
    a = cycles["15deg"]
    scales = carving.slalom().scales(15.0)
    d = a.to_dict(scales)
    for key in ("exists", "v_end", "multiplier", "turns_to_converge", "turn", "force_budget"):
        assert key in d
    assert d["exists"] is True
    assert d["v_end"] == a.v_end and d["multiplier"] == a.multiplier
    assert d["turns_to_converge"] == a.turns_to_converge
    assert d["v_end_kmh"] == pytest.approx(scales.speed_kmh(a.v_end))
    summary_keys = {f.name for f in dataclasses.fields(carving.TurnSummary)} - {"unbounded"}
    assert summary_keys | {"index", "direction", "reason", "completed"} <= set(d["turn"])
    assert d["turn"]["v_end_kmh"] == pytest.approx(scales.speed_kmh(a.turn.summary.v_end))
    s = a.turn.summary
    fb = d["force_budget"]
    assert fb["geometric"] == s.geometric_term
    assert fb["friction"] == s.friction_term
    assert fb["drag"] == s.drag_term
    # eq. s5 integrated in time: the terms balance the change of speed over the turn.
    assert fb["time_geometric"] - fb["time_friction"] - fb["time_drag"] == pytest.approx(
        (s.v_end - s.v_start) / s.duration, abs=1e-9
    )
    assert "v_end_kmh" not in a.to_dict()


def test_larger_sidecut_parameter_gives_longer_gentler_turns(cycles):
    """sec. "sidecut-effect" at 13°: larger K (SL → GS → DH) gives longer, smoother turns
    (Δy, R_min grow), smaller Φ_max and g_max, and a lower speed in units of V_sc."""
    s = [cycles[n].turn.summary for n in ("13deg-SL", "13deg-GS", "13deg-DH")]
    for key in ("dy", "R_min"):
        values = [getattr(x, key) for x in s]
        assert values == sorted(values) and len(set(values)) == 3, key
    for key in ("phi_max_deg", "g_max", "mean_v", "v_end"):
        values = [getattr(x, key) for x in s]
        assert values == sorted(values, reverse=True) and len(set(values)) == 3, key


# --- critical slopes --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def critical_sl() -> dict[float, object]:
    """Critical slopes of SL skis (K = 0.0325) at the three μ of sec. sec:gradient."""
    return {mu: critical_slopes(SlopeSearch(0.0325, mu)) for mu in (0.04, 0.07, 0.10)}


def test_higher_friction_allows_steeper_slopes(critical_sl):
    """sec. sec:gradient: a higher μ means a lower saturation speed and so steeper
    critical slopes, α_c and α_c,t; and α_c,t > α_c (a turn that exists may still
    exceed Φ_c = 70°)."""
    rows = [critical_sl[mu] for mu in (0.04, 0.07, 0.10)]
    ac = [r.alpha_c_deg for r in rows]
    act = [r.alpha_ct_deg for r in rows]
    assert None not in ac and None not in act
    assert ac == sorted(ac) and len(set(ac)) == 3
    assert act == sorted(act) and len(set(act)) == 3
    for r in rows:
        assert r.alpha_ct_deg > r.alpha_c_deg
        assert r.critical_inclination_deg == 70.0


def test_critical_gradient_is_linear_in_friction(critical_sl):
    """eq. cr-angle-SL: tan α_c is well fitted by a line in μ; fit_tan_alpha is the
    least-squares line (checked against numpy.polyfit)."""
    mus = [0.04, 0.07, 0.10]
    alphas = [critical_sl[mu].alpha_c_deg for mu in mus]
    fit = fit_tan_alpha(mus, alphas)
    tans = np.tan(np.radians(alphas))
    p, q = np.polyfit(mus, tans, 1)
    assert (fit.slope, fit.intercept) == pytest.approx((p, q), rel=1e-10)
    assert fit.slope > 0.0
    assert fit.rms_residual < 0.01 * tans.max()
    assert fit.rms_residual == pytest.approx(
        float(np.sqrt(np.mean((tans - (p * np.array(mus) + q)) ** 2))), rel=1e-6, abs=1e-15
    )
    with pytest.raises(carving.ParameterError, match="at least two"):
        fit_tan_alpha([0.04], [10.0])


def test_phi_max_at_the_critical_gradient_is_phi_c(critical_sl):
    """sec. sec:gradient: at α_c the asymptotic turn peaks at Φ_c = 70° (to 1e-4°, not
    the paper's one percent), checked again with a fresh asymptotic turn there."""
    search = SlopeSearch(0.0325, 0.04)
    for r in critical_sl.values():
        assert r.phi_max_deg == pytest.approx(70.0, abs=1e-4)
    alpha, phi = critical_gradient(search, 70.0)
    assert phi == pytest.approx(70.0, abs=1e-4)
    fresh = asymptotic_turn(search.setup(alpha))
    assert fresh.turn.summary.phi_max_deg == pytest.approx(70.0, abs=1e-4)
    # A larger Φ_c allows a steeper slope.
    steeper, phi75 = critical_gradient(search, 75.0)
    assert steeper > alpha
    assert phi75 == pytest.approx(75.0, abs=1e-4)


def test_analytic_critical_gradient_by_hand():
    """eq. cr-angle with the paper's β ≈ 2 rad and Ψ ≈ 66°:
    tan α_c = (μ/cos Φ + K)/(sin β − K cos Φ cos β); its tan is exactly linear in μ."""
    assert ANALYTIC_TRAVERSE == 2.0 and ANALYTIC_INCLINATION_DEG == 66.0
    c = math.cos(math.radians(66.0))
    for K, mu in ((0.0325, 0.04), (0.0325, 0.10), (0.125, 0.07)):
        t = (mu / c + K) / (math.sin(2.0) - K * c * math.cos(2.0))
        assert critical_gradient_analytic(K, mu) == pytest.approx(
            math.degrees(math.atan(t)), rel=1e-14
        )
        s = math.sin(math.radians(66.0))
        t2 = (mu / c + K * s) / (math.sin(2.0) - K * c * math.cos(2.0))
        assert critical_gradient_analytic(K, mu, drag_term="consistent") == pytest.approx(
            math.degrees(math.atan(t2)), rel=1e-14
        )
    mus = [0.02, 0.05, 0.08, 0.11]
    fit = fit_tan_alpha(mus, [critical_gradient_analytic(0.0325, m) for m in mus])
    assert fit.rms_residual < 1e-14
    assert fit.slope == pytest.approx(1.0 / (c * (math.sin(2.0) - 0.0325 * c * math.cos(2.0))))
    with pytest.raises(carving.ParameterError, match="drag_term"):
        critical_gradient_analytic(0.0325, 0.04, drag_term="other")


def test_existence_flips_at_the_critical_slope_of_pure_carving(critical_sl):
    """eq. alpha-c: the asymptotic turn of pure carving exists just below α_c,t and not
    just above (α_c,t is found to 1e-4°)."""
    search = SlopeSearch(0.0325, 0.04)
    act = critical_sl[0.04].alpha_ct_deg
    assert search.exists(act - 1e-3)
    assert not search.exists(act + 1e-3)
    assert search.phi_max_deg(act + 1e-3) is None
    below = search.phi_max_deg(act - 1e-3)
    assert below is not None and below > 70.0


def test_a_slope_where_no_turn_can_start_has_no_asymptotic_turn():
    """Where the carving window at the restart angle closes (to rounding: η = 1000, the
    largest accepted, on an 89.999° slope, where the lower and upper speed limits of
    eqs. cc2d, cc2da meet), the search reports no asymptotic turn, with no balance at the
    restart angle, instead of failing to build the run."""
    search = SlopeSearch(0.0325, 0.04, balance=carving.BalanceLaw(1e3))
    a = search.asymptotic(89.999)
    assert not a.exists and a.turn is None
    assert a.reason is carving.Termination.NO_BALANCE
    assert a.where_deg == pytest.approx(180.0 - 162.0)
    assert "no turn can start" in a.message
    # A few degrees lower the window is open, and every start fails for want of balance.
    b = search.asymptotic(80.0)
    assert not b.exists and "no turn can start" not in b.message


def test_found_message_is_in_words(cycles):
    """The sentence shown beside an asymptotic turn (``carving cycle``, the web summary)
    names quantities in words and the paper's symbols, not the code's names (v_end,
    v_ini), and gives the count of turns the run needs."""
    setup = carving.run_preset("15deg")
    a = cycles["15deg"]
    assert a.turns_to_converge is not None
    for internal in ("v_end", "v_ini", "turn(s)"):
        assert internal not in a.message, a.message
    assert f"end speed v* = {a.v_end:.6g} V_sc" in a.message
    assert f"from the initial speed {setup.initial_speed:.4g} V_sc" in a.message
    n = a.turns_to_converge
    assert a.message.endswith(f"after {n} {'turn' if n == 1 else 'turns'}"), a.message
