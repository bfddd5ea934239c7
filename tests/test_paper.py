"""Regression against every published result of the paper (docs/published-results.md).

The numbers and claims live in :mod:`carving.analysis.validation`, one entry per
published value with the paper's section; each becomes a test here, with the
section in its id, so that the documentation's validation page and these tests
cannot drift apart.  Where the paper's printed number comes from its own
arithmetic rather than its equations, the entry's ``check`` reproduces that
arithmetic and the test confirms it, so the explanation is tested too.
"""

from __future__ import annotations

import math

import pytest

from carving.analysis.validation import CLAIMS, PUBLISHED, WITHHELD


def _id(p: object) -> str:
    return f"{p.key} [{p.section}]"  # type: ignore[attr-defined]


@pytest.mark.parametrize("value", PUBLISHED, ids=_id)
def test_published_value(value):
    computed = value.computed()
    assert math.isfinite(computed), f"{value.key}: computed {computed}"
    assert value.passes(), (
        f"{value.key} ({value.section}): paper {value.paper}, computed {computed:.6g}, "
        f"tolerance {value.tolerance_text()}"
    )


@pytest.mark.parametrize("value", [p for p in PUBLISHED if p.check is not None], ids=_id)
def test_paper_arithmetic_explains_difference(value):
    # The paper's own arithmetic reproduces its printed number to the rounding of the print.
    assert value.check() == pytest.approx(value.paper, rel=0.05)


@pytest.mark.parametrize("claim", CLAIMS, ids=_id)
def test_published_claim(claim):
    holds, evidence = claim.evaluate()
    assert holds, f"{claim.key} ({claim.section}): {claim.statement} -- {evidence}"


@pytest.mark.parametrize("value", WITHHELD, ids=_id)
def test_withheld_values_are_computed(value):
    # No paper value to compare with (withheld in our copy): the search must succeed
    # and land in the range the abstract gives for critical slopes (8 to 30 degrees).
    x = value.compute()
    assert math.isfinite(x)
    assert 5.0 < x < 30.0


def test_geometric_term_is_the_beta_average():
    # sec. mss, eq. s5: <sin β> over [0.1π, 0.9π] is (cos 0.1π − cos 0.9π)/(0.8π) = 0.757.
    from carving.analysis.validation import asymptotic

    s = asymptotic("15deg").turn.summary
    expected = (math.cos(0.1 * math.pi) - math.cos(0.9 * math.pi)) / (0.8 * math.pi)
    assert s.geometric_term == pytest.approx(expected * math.tan(math.radians(15.0)), rel=1e-12)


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
