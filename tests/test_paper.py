"""Regression against every published result of the paper, with a verdict for each.

The numbers and claims live in :mod:`carving.analysis.validation`, one entry per
published value with the paper's section and the number as printed there.  Each
entry is registered with its verdict: reproduced (within the printed precision),
explained discrepancy (the model with the paper's own choice reproduces the
printed number) or not reproduced.  The tests here fail when a verdict changes,
either way, so that the documentation's validation page (built from the same
registry) and the tests cannot drift apart.  The expected values in the other
tests come from the paper's sections or from an independent computation in the
test.
"""

from __future__ import annotations

import math

import pytest

import carving
from carving.analysis.cycle import asymptotic_turn
from carving.analysis.validation import (
    CLAIMS,
    PLOT_RESOLUTION,
    PUBLISHED,
    WITHHELD,
    PublishedValue,
    Verdict,
    asymptotic,
    claim_verdict,
    printed_precision,
    smallest_steering_deg,
)


def _id(p: object) -> str:
    return f"{p.key} [{p.section}]"  # type: ignore[attr-defined]


@pytest.mark.parametrize("value", PUBLISHED, ids=_id)
def test_published_value_keeps_its_verdict(value):
    a = value.assess()
    assert math.isfinite(a.computed), f"{value.key}: computed {a.computed}"
    assert a.verdict is value.verdict, (
        f"{value.key} ({value.section}): paper {value.printed} ± {value.precision:g}, "
        f"computed {a.computed:.6g}, explanation {a.explained}: verdict {a.verdict.value}, "
        f"registered {value.verdict.value}"
    )
    if value.verdict is Verdict.EXPLAINED:
        # An explained discrepancy is a discrepancy: the model's own value is outside the
        # printed precision, and the explanation is a different computation.
        assert abs(a.computed - value.paper) > value.precision
        assert a.explained is not None and a.explained != a.computed


@pytest.mark.parametrize("claim", CLAIMS, ids=_id)
def test_published_claim_keeps_its_verdict(claim):
    holds, evidence = claim.evaluate()
    assert claim_verdict(holds) is claim.verdict, (
        f"{claim.key} ({claim.section}): {claim.statement} -- {evidence}"
    )


@pytest.mark.parametrize(
    ("printed", "precision"),
    [("0.737", 0.0005), ("0.2", 0.05), ("35", 0.5), ("80", 0.5), ("130", 0.5), ("2.3", 0.05)],
)
def test_printed_precision_is_half_the_last_digit(printed, precision):
    assert printed_precision(printed) == pytest.approx(precision, rel=1e-12)


@pytest.mark.parametrize(
    ("computed", "explained", "verdict"),
    [
        (0.73651, None, Verdict.REPRODUCED),  # just inside 0.737 ± 0.0005
        (0.73749, None, Verdict.REPRODUCED),  # on the other side
        (0.73649, None, Verdict.NOT_REPRODUCED),  # just outside, below
        (0.73751, None, Verdict.NOT_REPRODUCED),  # and above
        (0.7376, 0.7372, Verdict.EXPLAINED),
        (0.7376, 0.7380, Verdict.NOT_REPRODUCED),  # an explanation that does not explain
        (math.nan, 0.737, Verdict.EXPLAINED),
        (math.nan, None, Verdict.NOT_REPRODUCED),
        (0.737, 0.9, Verdict.REPRODUCED),  # the model's own value comes first
    ],
)
def test_verdict_rules_on_both_sides(computed, explained, verdict):
    v = PublishedValue(
        "x",
        "s",
        "d",
        "0.737",
        lambda: computed,
        verdict,
        explanation=None if explained is None else (lambda: explained),
    )
    assert v.assess().verdict is verdict


@pytest.mark.parametrize(
    "value", [w for w in WITHHELD if w.critical_inclination_deg is None], ids=lambda w: w.key
)
def test_withheld_pure_carving_slope_is_where_the_asymptotic_turn_ends(value):
    # eq. alpha-c: α_c,t is the steepest slope with an asymptotic turn.  Checked on both
    # sides with a finer scan of the turn map (grid 128) than the search uses (32).
    alpha = value.compute()

    def exists(slope):
        setup = value.search.setup(slope)
        return asymptotic_turn(setup, grid=128, with_turn=False, count_turns=False).exists

    assert exists(alpha - 0.01)
    assert not exists(alpha + 0.01)


@pytest.mark.parametrize(
    "value", [w for w in WITHHELD if w.critical_inclination_deg is not None], ids=lambda w: w.key
)
def test_withheld_critical_gradient_is_where_phi_reaches_phi_c(value):
    # sec:gradient: α_c is the steepest slope whose asymptotic turn keeps Φ ≤ Φ_c = 70°.
    alpha = value.compute()
    phic = value.critical_inclination_deg

    def phi_max(slope):
        a = asymptotic_turn(value.search.setup(slope), count_turns=False)
        return a.turn.summary.phi_max_deg

    assert phi_max(alpha) == pytest.approx(phic, abs=1e-4)
    assert phi_max(alpha - 0.01) < phic < phi_max(alpha + 0.01)


def test_geometric_term_is_the_beta_average():
    # sec. mss, eq. s5: <sin β> over [0.1π, 0.9π] is (cos 0.1π − cos 0.9π)/(0.8π) = 0.757.
    s = asymptotic("15deg").turn.summary
    expected = (math.cos(0.1 * math.pi) - math.cos(0.9 * math.pi)) / (0.8 * math.pi)
    assert s.geometric_term == pytest.approx(expected * math.tan(math.radians(15.0)), rel=1e-12)


def test_geometric_term_time_average_balances_eq_s5():
    # eq. s5 is the average of eq. deq-speed over an asymptotic turn of ideal transitions,
    # whose speed comes back to where it started: over time the three terms cancel exactly.
    s = asymptotic("15deg").turn.summary
    assert s.time_geometric_term - s.time_friction_term - s.time_drag_term == pytest.approx(
        0.0, abs=1e-8
    )


def test_steering_threshold_on_both_sides():
    # sec. "The effect of steering": the smallest Δβ with which the 20° run completes.  Just
    # below it the run loses balance (the speed exceeds V_sc, eq. cc1d); just above it the
    # run completes and settles into an asymptotic turn, and the two thresholds agree.
    d = smallest_steering_deg()
    base = carving.run_preset("20deg-steered-45")
    below = carving.simulate_run(base.with_changes(transition=carving.Transition(d - 1e-3)))
    above = carving.simulate_run(base.with_changes(transition=carving.Transition(d + 1e-3)))
    assert below.status is carving.Termination.NO_BALANCE
    assert above.completed
    assert smallest_steering_deg(settle=True) == pytest.approx(d, abs=1e-3)


def test_converged_turn_count_is_robust_to_the_plot_resolution():
    # sec. mss, fig-r2: turn 4 is the first indistinguishable turn for any plot resolution
    # between turn 4's largest difference and turn 3's, a wide window around 1 %.
    from carving.analysis.validation import _curve_deviations

    dev = _curve_deviations("15deg")
    assert dev[3] < PLOT_RESOLUTION / 3.0
    assert dev[2] > PLOT_RESOLUTION * 3.0


def test_critical_gradient_grows_linearly_with_friction():
    # sec:gradient: "the critical gradient increases linearly with μ" (fig-cgrad).
    from carving.analysis.critical import critical_table

    table = critical_table([0.0325, 0.125], [0.04, 0.07, 0.10])
    for K, fit in table.fits.items():
        rows = [r for r in table.rows if r.sidecut_parameter == K]
        alphas = [r.alpha_c_deg for r in rows]
        assert alphas == sorted(alphas), f"K = {K}: α_c must grow with μ"
        assert fit.slope > 0.0
        assert fit.rms_residual < 0.01 * max(math.tan(math.radians(a)) for a in alphas)
        for r in rows:
            assert r.phi_max_deg == pytest.approx(70.0, abs=1e-4)
    # Larger K (DH) allows steeper slopes than SL (sidecut-effect, weak dependence on R_sc).
    sl = [r.alpha_c_deg for r in table.rows if r.sidecut_parameter == 0.0325]
    dh = [r.alpha_c_deg for r in table.rows if r.sidecut_parameter == 0.125]
    assert all(d > s for s, d in zip(sl, dh, strict=True))
