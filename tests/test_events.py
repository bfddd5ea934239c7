"""Event location: limits crossed inside a single step, and starts on a limit.

A limit on Φ, the g-force or R is often reached at an interior extremum of the
turn (Φ and g peak, R has a trough, just after the fall line: sec. mss), so the
margin may be positive at both ends of a step and negative in between.  These
tests put the limit a hair below the extremum and require it to be found at any
tolerance the solver accepts.
"""

from __future__ import annotations

import pytest

import carving
from carving.analysis.cycle import asymptotic_turn


@pytest.fixture(scope="module")
def asymptotic_15():
    a = asymptotic_turn(carving.run_preset("15deg"))
    base = carving.run_preset("15deg").with_changes(
        turns=1, initial_traverse_deg=18.0, initial_speed=a.v_end
    )
    return base, a.turn.summary


@pytest.mark.parametrize("rtol", [1e-12, 1e-8, 1e-6, 1e-4, 1e-3])
@pytest.mark.parametrize("which", ["inclination", "g_force", "radius"])
def test_limit_just_inside_the_peak_is_found(asymptotic_15, rtol, which):
    base, s = asymptotic_15
    limits, reason = {
        "inclination": (
            carving.Limits(max_inclination_deg=s.phi_max_deg - 1e-4),
            carving.Termination.INCLINATION_LIMIT,
        ),
        "g_force": (
            carving.Limits(max_g_force=s.g_max * (1 - 1e-5)),
            carving.Termination.G_FORCE_LIMIT,
        ),
        "radius": (
            carving.Limits(min_radius=s.R_min * (1 + 1e-5)),
            carving.Termination.SKI_BENDING_LIMIT,
        ),
    }[which]
    r = carving.simulate_run(base.with_changes(limits=limits), carving.SolverOptions(rtol=rtol))
    t = r.turns[0]
    assert t.reason is reason
    # The turn ends before the extremum (β ≈ 109.7°), where the limit is first reached.
    assert t.summary.beta_end_deg < s.beta_at_phi_max_deg
    if which == "inclination":
        assert t.summary.phi_max_deg <= limits.max_inclination_deg + 1e-9
    elif which == "g_force":
        assert t.summary.g_max <= limits.max_g_force * (1 + 1e-12)
    else:
        assert t.summary.R_min >= limits.min_radius * (1 - 1e-12)


def test_limit_above_the_peak_lets_the_turn_complete(asymptotic_15):
    base, s = asymptotic_15
    r = carving.simulate_run(
        base.with_changes(limits=carving.Limits(max_inclination_deg=s.phi_max_deg + 1e-4))
    )
    assert r.completed


@pytest.mark.parametrize("beta", [90.0, 100.0, 120.0])
def test_start_on_the_upper_limit_is_rejected(beta):
    # sec. interpretation: at v = V_sc in the Lower-C, R = 0 and no turn exists.
    p = carving.ModelParameters(15.0)
    v = carving.upper_speed_limit(p, carving.BalanceLaw(), beta)
    with pytest.raises(carving.InitialStateError, match="upper speed limit"):
        carving.RunSetup(p, initial_traverse_deg=beta, initial_speed=v, turn_end_deg=170.0, turns=1)
