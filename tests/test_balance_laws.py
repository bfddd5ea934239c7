"""Speed limits and critical traverse for every balance law, against root-finding.

The balance law ``tan Ψ = η tan Φ + A + λ sec Ψ`` (eqs. ang-1, ang-2, appendix
LIS) turns the Ideal Carving Equation into ``sqrt(ξ² − 1) = a'ξ + b'`` with
``a' = ηv² + λ`` and ``b' = ηb + A``; the closed-form limits of sec. "SL" must
follow the law, and agree with a direct search for where the roots appear,
merge and vanish.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import carving
from carving.analysis.cycle import asymptotic_turn
from carving.analysis.speed_limits import critical_traverse, ice_roots, speed_limits

LAWS = [
    carving.BalanceLaw(),
    carving.BalanceLaw(1.5, 0.0),
    carving.BalanceLaw(1.0, 0.3),
    carving.BalanceLaw(1.3, 0.2, 0.05),
]


def _roots(params, law, v, beta_deg):
    b = -math.cos(math.radians(beta_deg)) * params.tan_alpha
    return ice_roots(law.eta * v * v + law.load, law.eta * b + law.offset)


@pytest.mark.parametrize("law", LAWS, ids=lambda law: law.kind)
def test_critical_traverse_is_where_the_roots_merge(law):
    # eq. cc2da generalised: just below β_c two roots, just above none (a steep slope,
    # so that β_c exists for the offset laws too).
    params = carving.ModelParameters(35.0)
    limit = math.sqrt((1.0 - law.load) / law.eta)
    v = 1.02 * limit
    ct = critical_traverse(params, v, law)
    assert ct.beta_c_deg is not None
    assert len(_roots(params, law, v, ct.beta_c_deg - 1e-4)) == 2
    assert len(_roots(params, law, v, ct.beta_c_deg + 1e-4)) == 0
    # At the merge, tan Φ = v² ξ_c − cos β_c tan α.
    tphi = v * v * ct.xi_c - math.cos(math.radians(ct.beta_c_deg)) * params.tan_alpha
    assert math.degrees(math.atan(tphi)) == pytest.approx(ct.phi_c_deg, abs=1e-9)
    with pytest.raises(carving.ParameterError, match="carving limit"):
        critical_traverse(params, 0.99 * limit, law)


def test_stacked_critical_traverse_is_the_papers_formula():
    # eq. cc2da: cos β_c = cot α sqrt(v⁴ − 1), tan Φ_c = (v⁴ − 1)^(−1/2).
    params = carving.ModelParameters(35.0)
    v = 1.05
    ct = critical_traverse(params, v)
    q = math.sqrt(v**4 - 1.0)
    assert math.cos(math.radians(ct.beta_c_deg)) == pytest.approx(q / params.tan_alpha)
    assert math.tan(math.radians(ct.phi_c_deg)) == pytest.approx(1.0 / q)


@pytest.mark.parametrize("law", LAWS, ids=lambda law: law.kind)
def test_speed_limits_follow_the_law(law):
    params = carving.ModelParameters(15.0)
    sl = speed_limits(params, law)
    for beta in (10.0, 30.0, 60.0):
        v = sl.upper_c_speed(beta)
        if v > 0.0:
            assert len(_roots(params, law, 1.001 * v, beta)) >= 1
            assert len(_roots(params, law, 0.999 * v, beta)) == 0
    # In the Lower-C the root vanishes at the carving limit (eq. upper-limit-ang).
    assert len(_roots(params, law, 0.999 * sl.carving_limit, 120.0)) == 1
    assert len(_roots(params, law, 1.001 * sl.carving_limit, 120.0)) == 0
    assert sl.fully_rounded == pytest.approx(sl.upper_c_speed(0.0))


def test_inside_ski_loading_term_must_stay_below_one():
    with pytest.raises(carving.ParameterError, match="stance_width"):
        carving.inside_ski_loading(1.0, stance_width=1.5, edge_to_cm=1.0)
    assert carving.inside_ski_loading(0.3, 0.25, 1.0).load == pytest.approx(0.075)


def test_asymptotic_turn_rejects_a_restart_beyond_the_turn_end():
    setup = carving.RunSetup(initial_traverse_deg=30.0, turn_end_deg=80.0, turns=1)
    with pytest.raises(carving.ParameterError, match=r"^turn_end_deg must be in \(90, 180\)"):
        asymptotic_turn(setup)


def test_steep_slope_message_names_the_other_root():
    # sec. lover-c-limit: for a' > 1 and a' + b' < 0 a genuine root exists on the other
    # branch (only on slopes steeper than 45°); the message must not claim there is none.
    with pytest.raises(carving.InitialStateError, match="other root"):
        carving.RunSetup(
            carving.ModelParameters(60.0),
            initial_traverse_deg=10.0,
            initial_speed=1.1,
            turn_end_deg=80.0,
            turns=1,
        )


def test_batch_limits_given_are_validated_everywhere():
    for kwargs, name in (
        ({"min_radius": [0.2, 0.0]}, "min_radius[1]"),
        ({"max_g_force": [3.0, np.inf]}, "max_g_force[1]"),
    ):
        with pytest.raises(carving.ParameterError, match=rf"^{re_escape(name)} must be"):
            carving.simulate_turns([0.6, 0.6], **kwargs)


def re_escape(s: str) -> str:
    import re

    return re.escape(s)
