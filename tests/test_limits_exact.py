"""Limits end a turn exactly at the limit, and never before (sec. "top-angle").

A turn ended by a limit on the inclination Φ, the g-force, the turn radius R or
the snow shear must end with that quantity *equal* to the limit, and a limit set
just beyond the free turn's extremum must not end it: a limit that fires early is
as wrong as one that fires late.  The limited quantity is computed here from the
end state (β, v) alone, with the paper's formulas written out in this file and
solved in mpmath at 40 digits, not with the package's closure:

* the balance law ``tan Ψ = η tan Φ + A + λ sec Ψ`` (eqs. DICE, ang-1, ang-2 and
  appendix LIS) with ``tan Ψ = sqrt(ξ² − 1)``, ``sec Ψ = ξ = 1/R`` (eq. turn-r) and
  ``tan Φ = v² ξ − cos β tan α`` (eq. turn-phi, dimensionless);
* the g-force ``cos α / cos Φ`` (eq. g-force);
* the snow-shear quantity ``tan²Φ / tan Ψ`` (eqs. shear, hardness; for a stacked
  skier ``tan Φ``, eq. Phi-cond), and the race track's constant
  ``2 S_c² l_ski / (m g H cos α)`` (eq. Phi-cond).
"""

from __future__ import annotations

import json
import math

import mpmath
import pytest

import carving
from carving.analysis.cycle import asymptotic_turn
from carving.analysis.inclination_limits import race_track, snow_shear_constant
from carving.cli.main import main

#: How exactly a turn must end on its limit.
EXACT = 1e-9
#: How far beyond the free turn's extremum the "just outside" limit is (relative).
JUST = 1e-6


def state_at(beta_deg: float, v: float, alpha_deg: float, law: carving.BalanceLaw) -> dict:
    """R, Φ [deg], tan Φ, tan Ψ, g-force and the shear quantity at (β, v), from the
    balance law solved independently (the root with ξ ≥ 1 and a'ξ + b' ≥ 0)."""
    with mpmath.workdps(40):
        ta = mpmath.tan(mpmath.radians(alpha_deg))
        cb = mpmath.cos(mpmath.radians(beta_deg))
        v2 = mpmath.mpf(v) ** 2
        a = law.eta * v2 + law.load
        b = -law.eta * cb * ta + law.offset
        assert a < 1, "the end state must be below the upper speed limit"
        # sqrt(ξ² − 1) = aξ + b squared: (1 − a²) ξ² − 2ab ξ − (1 + b²) = 0, larger root.
        xi = (a * b + mpmath.sqrt(1 + b * b - a * a)) / (1 - a * a)
        assert a * xi + b >= 0 and xi >= 1
        tan_psi = mpmath.sqrt(xi * xi - 1)
        assert abs(tan_psi - (a * xi + b)) < mpmath.mpf(10) ** -30
        tan_phi = v2 * xi - cb * ta
        cos_alpha = mpmath.cos(mpmath.radians(alpha_deg))
        return {
            "R": float(1 / xi),
            "phi_deg": float(mpmath.degrees(mpmath.atan(tan_phi))),
            "tan_phi": float(tan_phi),
            "g": float(cos_alpha * mpmath.sqrt(1 + tan_phi**2)),
            "shear": float(tan_phi**2 / tan_psi),
        }


def paper_shear_constant(S_c: float, H: float, mass: float, ski_length: float, alpha_deg: float):
    """eq. Phi-cond: 2 S_c² l_ski / (m g H cos α), S_c in N/mm², H in N/mm³."""
    S = S_c * 1e6  # N/m²
    hardness = H * 1e9  # N/m³
    return 2.0 * S**2 * ski_length / (mass * 9.81 * hardness * math.cos(math.radians(alpha_deg)))


# --- the free turns the limits are set against --------------------------------------------


def _asymptotic_15deg() -> carving.RunSetup:
    # The 15° SL run's asymptotic turn (sec. mss): Φ, g and 1/R peak just after the fall line.
    base = carving.run_preset("15deg")
    a = asymptotic_turn(base, with_turn=False, count_turns=False)
    return base.with_changes(turns=1, initial_traverse_deg=18.0, initial_speed=a.v_end)


def _angulated_360() -> carving.RunSetup:
    # The angulated 360° turn (sec:angulation, A = tan 30°): Φ ≠ Ψ all along.
    return carving.run_preset("360-angulated")


FREE = {"15deg-asymptotic": _asymptotic_15deg, "360-angulated": _angulated_360}

#: which limit → (Limits field, quantity, Termination, whether the limit is an upper bound)
LIMITS = {
    "inclination": ("max_inclination_deg", "phi_deg", carving.Termination.INCLINATION_LIMIT, True),
    "g_force": ("max_g_force", "g", carving.Termination.G_FORCE_LIMIT, True),
    "radius": ("min_radius", "R", carving.Termination.SKI_BENDING_LIMIT, False),
    "snow_shear": ("snow_shear", "shear", carving.Termination.SNOW_SHEAR_LIMIT, True),
}


@pytest.fixture(scope="module", params=list(FREE))
def free_turn(request):
    setup = FREE[request.param]()
    turn = carving.simulate_run(setup).turns[0]
    assert turn.completed
    alpha = setup.parameters.slope_deg
    s = turn.samples
    states = [
        state_at(math.degrees(b), float(v), alpha, setup.balance)
        for b, v in zip(s.beta, s.v, strict=True)
    ]
    return setup, turn, states


def _extremum(turn: carving.Turn, quantity: str, law: carving.BalanceLaw) -> float:
    """The free turn's extremum of ``quantity``, refined on the dense output by the package."""
    s = turn.summary
    if quantity == "phi_deg":
        return s.phi_max_deg
    if quantity == "g":
        return s.g_max
    if quantity == "R":
        return s.R_min
    # tan²Φ / tan Ψ = t² / (η t + A) with t = tan Φ grows with t (no inside-ski load), so it
    # peaks where Φ does.
    assert law.load == 0.0
    t = math.tan(math.radians(s.phi_max_deg))
    return t * t / (law.eta * t + law.offset)


def _limit_at(setup, turn, states, which, where):
    """A limit for ``which``: halfway between the start and the extremum (``"middle"``),
    a hair inside the extremum (``"inside"``) or a hair outside it (``"outside"``)."""
    field, quantity, _reason, upper = LIMITS[which]
    values = [st[quantity] for st in states]
    sampled = max(values) if upper else min(values)
    peak = _extremum(turn, quantity, setup.balance)
    # The refined extremum lies beyond every sample, and not far.
    if upper:
        assert peak * (1 - 1e-2) < sampled <= peak * (1 + 1e-12)
    else:
        assert peak * (1 - 1e-12) <= sampled < peak * (1 + 1e-2)
    start = values[0]
    sign = 1.0 if upper else -1.0
    value = {
        "middle": start + 0.5 * (peak - start),
        "inside": peak * (1 - sign * JUST),
        "outside": peak * (1 + sign * JUST),
    }[where]
    return field, quantity, value


@pytest.mark.parametrize("which", list(LIMITS))
@pytest.mark.parametrize("where", ["middle", "inside"])
def test_limit_ends_the_turn_exactly_at_the_limit(free_turn, which, where):
    setup, turn, states = free_turn
    field, quantity, value = _limit_at(setup, turn, states, which, where)
    limited = setup.with_changes(limits=carving.Limits(**{field: value}))
    t = carving.simulate_run(limited).turns[0]
    assert t.reason is LIMITS[which][2]
    end = state_at(
        t.summary.beta_end_deg, t.summary.v_end, setup.parameters.slope_deg, setup.balance
    )
    assert end[quantity] == pytest.approx(value, abs=EXACT)
    # Nowhere before the end is the limit passed.
    upper = LIMITS[which][3]
    for b, v in zip(t.samples.beta, t.samples.v, strict=True):
        q = state_at(math.degrees(b), float(v), setup.parameters.slope_deg, setup.balance)[quantity]
        assert (q <= value + EXACT) if upper else (q >= value - EXACT)


@pytest.mark.parametrize("which", list(LIMITS))
def test_limit_just_beyond_the_extremum_lets_the_turn_complete(free_turn, which):
    setup, turn, states = free_turn
    field, _quantity, value = _limit_at(setup, turn, states, which, "outside")
    limited = setup.with_changes(limits=carving.Limits(**{field: value}))
    t = carving.simulate_run(limited).turns[0]
    assert t.completed, f"{which} limit {value!r} fired at β = {t.summary.beta_end_deg}"
    assert t.summary.beta_end_deg == pytest.approx(turn.summary.beta_end_deg, abs=1e-12)


def test_race_track_shear_limit_is_the_papers_and_ends_the_15deg_run_on_it():
    # sec. top-angle: S_c = 0.52 N/mm², H = 0.21 N/mm³, m = 70 kg, l_ski = 1.65 m, α = 15°.
    C = paper_shear_constant(0.52, 0.21, 70.0, 1.65, 15.0)
    assert math.degrees(math.atan(C)) == pytest.approx(81.0, abs=0.5)  # "Φ < 81°"
    assert snow_shear_constant(race_track(), 70.0, 1.65, 15.0) == pytest.approx(C, rel=1e-12)
    r = carving.simulate_run(
        carving.run_preset("15deg").with_changes(limits=carving.Limits(snow_shear=C))
    )
    last = r.last_turn
    assert last.reason is carving.Termination.SNOW_SHEAR_LIMIT
    end = state_at(last.summary.beta_end_deg, last.summary.v_end, 15.0, carving.BalanceLaw())
    assert end["tan_phi"] == pytest.approx(C, abs=EXACT)  # stacked: tan Φ = C


# --- the command line: each limit option ends the turn on its limit -----------------------


def _run_json(capsys, *args: str) -> dict:
    rc = main(["run", *args, "--json", "-", "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    return json.loads(out)


@pytest.mark.parametrize(
    ("options", "quantity", "reason"),
    [
        (["--max-g", "5"], "g", "g_force_limit"),
        (["--max-inclination", "75"], "phi_deg", "inclination_limit"),
        (["--min-radius", "0.2"], "R", "ski_bending_limit"),
        (["--snow", "race-track"], "tan_phi", "snow_shear_limit"),
        (["--max-g", "3", "--angulation-offset", "20"], "g", "g_force_limit"),
    ],
)
def test_cli_limit_options_end_the_turn_on_the_limit(capsys, options, quantity, reason):
    # The 15° run (sec. mss): Φ reaches 83°, g 8.4, R 0.115 after the fall line.
    d = _run_json(capsys, *options)
    last = d["turns"][-1]
    assert last["reason"] == reason
    p = d["parameters"]
    b = p["balance"]
    law = carving.BalanceLaw(b["eta"], b["offset"], b["inside_ski_load"])
    end = state_at(last["beta_end_deg"], last["v_end"], p["slope_deg"], law)
    if quantity == "tan_phi":
        # The preset's SL skier: m = 70 kg, l_ski = 1.65 m, as in sec. top-angle.
        skier = p["skier"]
        assert skier["gravity_ms2"] == 9.81
        limit = paper_shear_constant(
            0.52, 0.21, skier["mass_kg"], skier["ski_length_m"], p["slope_deg"]
        )
    else:
        limit = float(options[1])
    assert end[quantity] == pytest.approx(limit, abs=EXACT)


# --- the batch API: many turns, each ended on its own limit --------------------------------


@pytest.mark.parametrize("which", list(LIMITS))
def test_batch_turns_end_on_their_limits(free_turn, which):
    # carving.simulate_turns (parallel compiled code, one turn per limit value): limits
    # spread between the start and the extremum end on the limit; one just beyond it does not.
    setup, turn, states = free_turn
    field, quantity, middle = _limit_at(setup, turn, states, which, "middle")
    _f, _q, outside = _limit_at(setup, turn, states, which, "outside")
    start = states[0][quantity]
    values = [start + f * (middle - start) for f in (1.2, 1.5, 1.8)] + [middle, outside]
    law = setup.balance
    out = carving.simulate_turns(
        setup.initial_speed,
        slope_deg=setup.parameters.slope_deg,
        friction=setup.parameters.friction,
        sidecut_parameter=setup.parameters.sidecut_parameter,
        initial_traverse_deg=setup.initial_traverse_deg,
        turn_end_deg=setup.turn_end_deg,
        eta=law.eta,
        angulation_offset=law.offset,
        inside_ski_load=law.load,
        **{field: values},
    )
    reasons = list(out.reason)
    assert reasons == [LIMITS[which][2].value] * 4 + ["completed"]
    for value, v, b in zip(values[:4], out.end_speed[:4], out.end_traverse_deg[:4], strict=True):
        end = state_at(float(b), float(v), setup.parameters.slope_deg, law)
        assert end[quantity] == pytest.approx(value, abs=EXACT)
