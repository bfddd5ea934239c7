"""The model API (``carving.model``, re-exported by ``carving``): validation, scales,
terminations and the dictionary form of results.

Every bad input must raise :class:`carving.ParameterError` (a ``ValueError``) with a one-line
message that names the parameter and the valid range.  The scales are checked against the
numbers of the paper's sec. "estimates" (eq. i8 and the slalom variant below it, eqs. s4,
s4a and cc6d).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import carving
from carving.core import events, transition_phase
from carving.model.balance import MAX_OFFSET_DEG as MAX_THETA
from carving.model.presets import lind_sanders_downhill

# --- validation ----------------------------------------------------------------------------------


def check_error(exc_info, parameter, valid_range):
    """The error is a one-line ParameterError naming the parameter and the valid range."""
    err = exc_info.value
    assert isinstance(err, ValueError)
    assert isinstance(err, carving.ParameterError)
    msg = str(err)
    assert "\n" not in msg
    assert msg.startswith(parameter), msg
    assert err.parameter == parameter
    assert valid_range in msg, msg


def setup_with(**changes):
    """RunSetup of the paper's 15° run with some fields changed."""
    fields = {"parameters": carving.ModelParameters(15.0)}
    fields.update(changes)
    return carving.RunSetup(**fields)


BAD_INPUTS = [
    # (label, callable, parameter, valid range as printed)
    ("slope 0", lambda: carving.ModelParameters(0.0), "slope_deg", "(0, 90) [deg]"),
    ("slope 90", lambda: carving.ModelParameters(90.0), "slope_deg", "(0, 90) [deg]"),
    ("slope 95", lambda: carving.ModelParameters(95.0), "slope_deg", "(0, 90) [deg]"),
    ("slope -5", lambda: carving.ModelParameters(-5.0), "slope_deg", "(0, 90) [deg]"),
    ("friction < 0", lambda: carving.ModelParameters(15.0, -0.01), "friction", ">= 0"),
    (
        "K < 0",
        lambda: carving.ModelParameters(15.0, 0.04, -0.1),
        "sidecut_parameter",
        ">= 0",
    ),
    ("R_sc = 0", lambda: carving.SkierSki(0.0), "sidecut_radius", "> 0 [m]"),
    ("R_sc < 0", lambda: carving.SkierSki(-13.0), "sidecut_radius", "> 0 [m]"),
    ("L_g = 0", lambda: carving.SkierSki(13.0, drag_length=0.0), "drag_length", "> 0 [m]"),
    ("L_g < 0", lambda: carving.SkierSki(13.0, drag_length=-400.0), "drag_length", "> 0 [m]"),
    ("mass = 0", lambda: carving.SkierSki(13.0, mass=0.0), "mass", "> 0 [kg]"),
    ("mass < 0", lambda: carving.SkierSki(13.0, mass=-70.0), "mass", "> 0 [kg]"),
    (
        "drag area 0",
        lambda: carving.SkierSki.from_drag(13.0, 80.0, 0.0),
        "drag_area",
        "> 0 [m^2]",
    ),
    (
        "drag area < 0",
        lambda: carving.SkierSki.from_drag(13.0, 80.0, -0.2),
        "drag_area",
        "> 0 [m^2]",
    ),
    (
        "air density 0",
        lambda: carving.SkierSki.from_drag(13.0, 80.0, 0.2, air_density=0.0),
        "air_density",
        "> 0 [kg/m^3]",
    ),
    (
        "air density < 0",
        lambda: carving.SkierSki.from_drag(13.0, 80.0, 0.2, air_density=-1.2),
        "air_density",
        "> 0 [kg/m^3]",
    ),
    ("v_ini = 0", lambda: setup_with(initial_speed=0.0), "initial_speed", "> 0"),
    ("v_ini < 0", lambda: setup_with(initial_speed=-0.5), "initial_speed", "> 0"),
    (
        "beta_ini = 0",
        lambda: setup_with(initial_traverse_deg=0.0),
        "initial_traverse_deg",
        "(0, 180) [deg]",
    ),
    (
        "beta_ini = 180",
        lambda: setup_with(initial_traverse_deg=180.0),
        "initial_traverse_deg",
        "(0, 180) [deg]",
    ),
    (
        "beta_fin < beta_ini",
        lambda: setup_with(turn_end_deg=50.0),
        "turn_end_deg",
        "(54, 180) [deg]",
    ),
    (
        "beta_fin = beta_ini",
        lambda: setup_with(turn_end_deg=54.0),
        "turn_end_deg",
        "(54, 180) [deg]",
    ),
    (
        "linked beta_fin = 180",
        lambda: setup_with(turn_end_deg=180.0),
        "turn_end_deg",
        "(54, 180) [deg]",
    ),
    (
        "single beta_fin > beta_ini + 360",
        lambda: setup_with(turn_end_deg=414.5, turns=1),
        "turn_end_deg",
        "(54, 414] [deg]",
    ),
    (
        "steered restart >= beta_fin",
        lambda: setup_with(turn_end_deg=120.0, transition=carving.Transition(60.0), turns=2),
        "steering_deg",
        "in [0, 60) [deg]",
    ),
    ("turns 0", lambda: setup_with(turns=0), "turns", "[1, 10000]"),
    ("turns -3", lambda: setup_with(turns=-3), "turns", "[1, 10000]"),
    ("turns 10001", lambda: setup_with(turns=10001), "turns", "[1, 10000]"),
    ("steering < 0", lambda: carving.Transition(-1.0), "steering_deg", "[0, 90) [deg]"),
    ("steering 90", lambda: carving.Transition(90.0), "steering_deg", "[0, 90) [deg]"),
    ("steered_transition", lambda: carving.steered_transition(95.0), "steering_deg", "[0, 90)"),
    ("eta < 1", lambda: carving.BalanceLaw(eta=0.99), "eta", "[1, 1000]"),
    ("eta > 1000", lambda: carving.BalanceLaw(eta=1001.0), "eta", "[1, 1000]"),
    ("angulation_ratio < 1", lambda: carving.angulation_ratio(0.5), "eta", "[1, 1000]"),
    ("offset < 0", lambda: carving.BalanceLaw(offset=-0.1), "angulation_offset", "[0, 1000]"),
    ("offset > 1000", lambda: carving.BalanceLaw(offset=1001.0), "angulation_offset", "[0, 1000]"),
    (
        "angulation_offset < 0",
        lambda: carving.angulation_offset(-1.0),
        "angulation_offset",
        "[0, 1000]",
    ),
    (
        "inside-ski load 1",
        lambda: carving.BalanceLaw(load=1.0),
        "inside_ski_load",
        "[0, 1)",
    ),
    (
        "offset angle 90",
        lambda: carving.angulation_offset_from_angle(90.0),
        "angulation_offset_deg",
        "[0, 89.94] [deg]",
    ),
    (
        "max inclination 0",
        lambda: carving.Limits(max_inclination_deg=0.0),
        "max_inclination_deg",
        "(0, 90) [deg]",
    ),
    (
        "max inclination 90",
        lambda: carving.Limits(max_inclination_deg=90.0),
        "max_inclination_deg",
        "(0, 90) [deg]",
    ),
    ("max g 0", lambda: carving.Limits(max_g_force=0.0), "max_g_force", "> 0 [g]"),
    ("max g < 0", lambda: carving.Limits(max_g_force=-2.0), "max_g_force", "> 0 [g]"),
    ("min radius 0", lambda: carving.Limits(min_radius=0.0), "min_radius", "(0, 1) [R_sc]"),
    ("min radius 1", lambda: carving.Limits(min_radius=1.0), "min_radius", "(0, 1) [R_sc]"),
    ("snow shear 0", lambda: carving.Limits(snow_shear=0.0), "snow_shear", "> 0"),
    ("snow shear < 0", lambda: carving.Limits(snow_shear=-1.0), "snow_shear", "> 0"),
    (
        "root policy",
        lambda: setup_with(root_policy="bogus"),
        "root_policy",
        "physical, squared",
    ),
    ("RootPolicy.parse", lambda: carving.RootPolicy.parse("paper"), "root_policy", "physical"),
    ("solver rtol", lambda: carving.SolverOptions(rtol=0.0), "rtol", "[1e-14, 0.001]"),
    ("preset", lambda: carving.run_preset("no-such-run"), "preset", "15deg"),
]


@pytest.mark.parametrize(
    ("make", "parameter", "valid_range"),
    [b[1:] for b in BAD_INPUTS],
    ids=[b[0] for b in BAD_INPUTS],
)
def test_bad_input_raises_parameter_error(make, parameter, valid_range):
    with pytest.raises(carving.ParameterError) as exc_info:
        make()
    check_error(exc_info, parameter, valid_range)


NON_FINITE = [
    ("slope nan", lambda: carving.ModelParameters(math.nan), "slope_deg", "(0, 90)"),
    ("friction nan", lambda: carving.ModelParameters(15.0, math.nan), "friction", ">= 0"),
    ("friction inf", lambda: carving.ModelParameters(15.0, math.inf), "friction", ">= 0"),
    (
        "K inf",
        lambda: carving.ModelParameters(15.0, 0.04, math.inf),
        "sidecut_parameter",
        ">= 0",
    ),
    ("v_ini inf", lambda: setup_with(initial_speed=math.inf), "initial_speed", "> 0"),
]


def test_non_finite_input_raises_parameter_error_with_range():
    """NaN and ±inf are bad inputs too: the message still names the parameter and the
    valid range (as check_range's docstring promises), not only "must be finite"."""
    missing = []
    for label, make, parameter, valid_range in NON_FINITE:
        with pytest.raises(carving.ParameterError) as exc_info:
            make()
        assert exc_info.value.parameter == parameter, label
        assert "finite" in str(exc_info.value), label
        if valid_range not in str(exc_info.value):
            missing.append(f"{label}: {exc_info.value}")
    assert not missing, "messages without the valid range: " + "; ".join(missing)


def test_non_number_raises_parameter_error():
    with pytest.raises(carving.ParameterError, match=r"^friction must be a number"):
        carving.ModelParameters(15.0, "a lot")  # type: ignore[arg-type]
    with pytest.raises(carving.ParameterError, match=r"^turns must be a whole number"):
        setup_with(turns=2.5)
    with pytest.raises(carving.ParameterError, match=r"^slope_deg"):
        carving.ModelParameters(True)  # type: ignore[arg-type]


def test_valid_edges_are_accepted():
    """The edges of the valid ranges that are included are accepted."""
    assert carving.ModelParameters(15.0, 0.0, 0.0).speed_ratio == math.inf
    assert setup_with(turn_end_deg=414.0, turns=1).turn_end_deg == 414.0  # β_ini + 360°
    assert setup_with(turn_end_deg=300.0, turns=1).turns == 1
    # The steered restart 180 − β_fin + Δβ must stay below β_fin only when a next turn exists.
    assert setup_with(turn_end_deg=120.0, transition=carving.Transition(60.0), turns=1)
    assert setup_with(turn_end_deg=120.0, transition=carving.Transition(59.9), turns=2)
    assert setup_with(turns=10000).turns == 10000
    assert carving.Transition(0.0).is_ideal
    assert carving.BalanceLaw(1.0, 0.0).is_stacked
    assert carving.angulation_offset_from_angle(0.0).offset == 0.0
    assert carving.RootPolicy.parse("SQUARED") is carving.RootPolicy.SQUARED
    # The upper ends of the balance law's ranges are included; one ulp beyond is refused.
    assert carving.BalanceLaw(1e3, 1e3).eta == 1e3
    theta = carving.angulation_offset_from_angle(MAX_THETA).offset_deg
    assert theta == pytest.approx(MAX_THETA, abs=1e-12)
    for kwargs, name in (
        ({"eta": math.nextafter(1e3, 2e3)}, "eta"),
        ({"offset": math.nextafter(1e3, 2e3)}, "angulation_offset"),
    ):
        with pytest.raises(carving.ParameterError, match=f"^{name} must be in"):
            carving.BalanceLaw(**kwargs)
    # The speed limits take β over two full turns either way, and nothing beyond.
    p, law = carving.ModelParameters(15.0), carving.BalanceLaw()
    assert carving.lower_speed_limit(p, law, 720.0) == carving.lower_speed_limit(p, law, 0.0)
    assert carving.upper_speed_limit(p, law, -720.0) == carving.upper_speed_limit(p, law, 0.0)
    with pytest.raises(carving.ParameterError, match=r"^beta_deg must be in \[-720, 720\]"):
        carving.upper_speed_limit(p, law, math.nextafter(720.0, 800.0))


def test_initial_state_below_lower_speed_limit():
    """Under the physical policy a start with a + b < 0 (below eq. cc2d) is rejected with
    an InitialStateError giving the limit sqrt(cos β tan α) and pointing to 'squared'."""
    params = carving.ModelParameters(35.0)
    limit = math.sqrt(math.cos(math.radians(54.0)) * params.tan_alpha)
    assert carving.lower_speed_limit(params, carving.stacked(), 54.0) == pytest.approx(limit)
    with pytest.raises(carving.InitialStateError) as exc_info:
        carving.RunSetup(parameters=params, initial_speed=0.46)
    err = exc_info.value
    assert isinstance(err, carving.ParameterError) and isinstance(err, ValueError)
    msg = str(err)
    assert "\n" not in msg
    assert err.parameter == "initial_speed"
    assert f"{limit:.6g}" in msg
    assert "squared" in msg
    # The paper's own behaviour is available (sec. sslope; docs/ambiguities.md, "The root policy").
    setup = carving.RunSetup(parameters=params, initial_speed=0.46, root_policy="squared")
    assert setup.root_policy is carving.RootPolicy.SQUARED


def test_initial_state_above_upper_speed_limit():
    """Above the upper limit (eqs. cc1d, cc2da) no balance exists at the start."""
    params = carving.ModelParameters(15.0)
    high = carving.upper_speed_limit(params, carving.stacked(), 54.0)
    with pytest.raises(carving.InitialStateError) as exc_info:
        carving.RunSetup(parameters=params, initial_speed=1.01 * high)
    assert f"{high:.6g}" in str(exc_info.value)


def test_initial_state_beyond_a_limit():
    with pytest.raises(carving.InitialStateError) as exc_info:
        setup_with(limits=carving.Limits(max_inclination_deg=5.0))
    assert exc_info.value.parameter == "max_inclination_deg"


def test_skier_must_match_K():
    with pytest.raises(carving.ParameterError) as exc_info:
        carving.RunSetup(
            parameters=carving.ModelParameters(15.0, 0.04, 0.075), skier=carving.slalom()
        )
    assert exc_info.value.parameter == "sidecut_parameter"
    assert "0.0325" in str(exc_info.value)


BATCH_BAD = [
    (
        "speed",
        {"initial_speed": [0.5, -0.1]},
        "initial_speed[1]",
        "(0, 1000] [V_sc]",
    ),
    (
        "speed 2-d",
        {"initial_speed": [[0.5, 0.6], [0.7, math.nan]]},
        "initial_speed[1, 1]",
        "(0, 1000] [V_sc]",
    ),
    ("slope", {"initial_speed": 0.5, "slope_deg": [15.0, 95.0]}, "slope_deg[1]", "(0, 90)"),
    ("friction", {"initial_speed": 0.5, "friction": [0.04, -1.0]}, "friction[1]", "[0, 1000]"),
    (
        "K",
        {"initial_speed": 0.5, "sidecut_parameter": [0.0, 0.1, math.inf]},
        "sidecut_parameter[2]",
        "[0, 1000]",
    ),
    (
        "beta_ini",
        {"initial_speed": 0.5, "initial_traverse_deg": [54.0, 0.0]},
        "initial_traverse_deg[1]",
        "(0, 180)",
    ),
    (
        "beta_fin single",
        {"initial_speed": 0.5, "turn_end_deg": [162.0, 40.0]},
        "turn_end_deg[1]",
        "(initial_traverse_deg, initial_traverse_deg + 360]",
    ),
    (
        "beta_fin linked",
        {"initial_speed": 0.5, "turn_end_deg": [162.0, 180.0], "turns": 3},
        "turn_end_deg[1]",
        "(initial_traverse_deg, 180)",
    ),
    (
        "steering",
        {"initial_speed": 0.5, "steering_deg": [0.0, 90.0]},
        "steering_deg[1]",
        "[0, 90)",
    ),
    (
        "steered restart",
        {"initial_speed": 0.5, "turn_end_deg": [162, 120], "steering_deg": [0, 60], "turns": 2},
        "steering_deg[1]",
        "in [0, 60) [deg]",
    ),
    ("eta", {"initial_speed": 0.5, "eta": [1.0, 0.5]}, "eta[1]", "[1, 1000]"),
    (
        "inside-ski load",
        {"initial_speed": 0.5, "inside_ski_load": [0.0, 1.0]},
        "inside_ski_load[1]",
        "[0, 1)",
    ),
    (
        "offset",
        {"initial_speed": 0.5, "angulation_offset": [0.0, -1.0]},
        "angulation_offset[1]",
        "[0, 1000]",
    ),
    (
        "inclination",
        {"initial_speed": 0.5, "max_inclination_deg": [60.0, 95.0]},
        "max_inclination_deg[1]",
        "(0, 90)",
    ),
    ("g", {"initial_speed": 0.5, "max_g_force": [3.0, 0.0]}, "max_g_force[1]", "> 0"),
    ("radius", {"initial_speed": 0.5, "min_radius": [0.5, 1.5]}, "min_radius[1]", "(0, 1)"),
    ("shear", {"initial_speed": 0.5, "snow_shear": [1.0, -1.0]}, "snow_shear[1]", "> 0"),
    ("turns 0", {"initial_speed": 0.5, "turns": 0}, "turns", "[1, 10000]"),
    ("turns big", {"initial_speed": 0.5, "turns": 10001}, "turns", "[1, 10000]"),
    ("policy", {"initial_speed": 0.5, "root_policy": "x"}, "root_policy", "physical, squared"),
    (
        "shapes",
        {"initial_speed": [0.5, 0.6], "slope_deg": [10.0, 15.0, 20.0]},
        "arrays",
        "broadcast",
    ),
]


@pytest.mark.parametrize(
    ("kwargs", "parameter", "valid_range"),
    [b[1:] for b in BATCH_BAD],
    ids=[b[0] for b in BATCH_BAD],
)
def test_simulate_turns_validation_names_parameter_and_index(kwargs, parameter, valid_range):
    kwargs = dict(kwargs)
    speed = kwargs.pop("initial_speed")
    with pytest.raises(carving.ParameterError) as exc_info:
        carving.simulate_turns(speed, **kwargs)
    check_error(exc_info, parameter, valid_range)


def test_simulate_turns_below_lower_limit_is_a_result_not_an_error():
    """Under the physical policy a batch element below the lower limit ends at once."""
    out = carving.simulate_turns([0.3, 0.8], slope_deg=35.0)
    assert out.reasons()[0] is carving.Termination.LOWER_SPEED_LIMIT
    assert out.reason[0] == "lower_speed_limit"
    assert out.turns_completed[0] == 0
    assert out.end_speed[0] == pytest.approx(0.3, rel=1e-15)
    assert out.end_traverse_deg[0] == pytest.approx(54.0)


# --- scales (sec. estimates) ---------------------------------------------------------------------


def test_lind_sanders_downhill_scales():
    """C_d = 0.5, A = 0.4 m², m = 80 kg, ρ = 1.2 kg/m³ at 15°: V_g = 148 km/h, T_g = 16 s,
    L_g = 0.667 km (sec. estimates, eq. i8)."""
    skier = lind_sanders_downhill()
    assert skier.drag_length == pytest.approx(2 * 80.0 / (0.5 * 0.4 * 1.2), rel=1e-15)
    s = skier.scales(15.0)
    assert s.drag_length == pytest.approx(667.0, abs=0.5)
    assert s.drag_speed_kmh == pytest.approx(148.0, abs=0.5)
    assert s.drag_time == pytest.approx(16.0, abs=0.5)
    assert s.drag_length == pytest.approx(s.drag_speed * s.drag_time, rel=1e-14)  # eq. Lg
    # eq. i8: V_g ∝ sqrt(sin α), T_g ∝ 1/sqrt(sin α), L_g independent of α.
    for alpha in (5.0, 25.0, 40.0):
        t = skier.scales(alpha)
        ratio = math.sqrt(math.sin(math.radians(alpha)) / math.sin(math.radians(15.0)))
        assert t.drag_speed == pytest.approx(s.drag_speed * ratio, rel=1e-14)
        assert t.drag_time == pytest.approx(s.drag_time / ratio, rel=1e-14)
        assert t.drag_length == s.drag_length


def test_slalom_scales_of_sec_estimates():
    """The lighter slalom skier with m/κ about half as large: 104 km/h, 11 s, 0.333 km
    (sec. "Skiing with turns", below eq. i8)."""
    s = carving.SkierSki(13.0, drag_length=1000.0 / 3.0).scales(15.0)
    # eq. Vg with m/κ = L_g: sqrt(g L_g sin α) = 104.7 km/h; the paper prints 104 (the
    # validation report lists it as not reproduced: 104.7 rounds to 105).
    vg = 3.6 * math.sqrt(9.81 * (1000.0 / 3.0) * math.sin(math.radians(15.0)))
    assert s.drag_speed_kmh == pytest.approx(vg, rel=1e-12)
    assert s.drag_time == pytest.approx(11.0, abs=0.5)
    assert s.drag_length == pytest.approx(333.0, abs=0.5)


def test_carving_speed_relative_to_drag_speed():
    """V_sc = V_g (R_sc/(L_g tan α))^(1/2) (eq. cc6d): 0.3 V_g for SL at 20° (eq. s4) and
    0.52 V_g for DH (R_sc = 50 m, L_g = 700 m) at 15° (eq. s4a); Sr = V_g/V_sc (sec. d-eqs)."""
    for skier, alpha, expected in (
        (carving.slalom(), 20.0, 0.3),
        (carving.SkierSki(50.0, 700.0), 15.0, 0.52),
    ):
        s = skier.scales(alpha)
        cc6d = math.sqrt(skier.sidecut_radius / (skier.drag_length * math.tan(math.radians(alpha))))
        assert s.carving_speed / s.drag_speed == pytest.approx(cc6d, rel=1e-13)
        assert s.carving_speed / s.drag_speed == pytest.approx(expected, abs=0.005)
        assert s.speed_ratio == pytest.approx(skier.parameters(alpha).speed_ratio, rel=1e-13)
        assert s.carving_speed == pytest.approx(
            math.sqrt(s.gravity * skier.sidecut_radius * math.cos(math.radians(alpha))), rel=1e-15
        )  # eq. cc1d


def test_paper_sidecut_parameters():
    """K = R_sc / L_g with L_g = 400 m: 0.0325 (SL), 0.075 (GS; the paper prints 0.0875),
    0.125 (DH) (sec. sidecut-effect, eq. alpha-c)."""
    assert carving.slalom().sidecut_parameter == pytest.approx(0.0325, rel=1e-15)
    assert carving.giant_slalom().sidecut_parameter == pytest.approx(0.075, rel=1e-15)
    assert carving.downhill().sidecut_parameter == pytest.approx(0.125, rel=1e-15)
    assert {k: v().name for k, v in carving.SKIER_PRESETS.items()} == {
        "SL": "SL",
        "GS": "GS",
        "DH": "DH",
    }
    assert carving.skier_preset("gs").sidecut_radius == 30.0


def test_minimum_slope_and_saturation_speed():
    """α_min = arctan μ = 2.3° for μ = 0.04; v_s/V_g = sqrt(1 − μ cot α) (eq. i7)."""
    p = carving.ModelParameters(15.0)
    assert p.minimum_slope_deg == pytest.approx(2.3, abs=0.05)
    assert p.saturation_speed_over_vg == pytest.approx(math.sqrt(1 - 0.04 / p.tan_alpha))
    assert p.saturation_speed == pytest.approx(p.speed_ratio * p.saturation_speed_over_vg)
    assert carving.ModelParameters(2.0).saturation_speed is None


# --- terminations --------------------------------------------------------------------------------


def test_termination_values_and_codes():
    assert [t.value for t in carving.Termination] == [
        "completed",
        "lower_speed_limit",
        "no_balance",
        "stopped",
        "inclination_limit",
        "g_force_limit",
        "ski_bending_limit",
        "snow_shear_limit",
        "airborne",
        "end_of_terrain",
        "step_limit",
        "step_underflow",
        "stopped_in_transition",
        "skid_not_arrested",
    ]
    expected_codes = {
        "COMPLETED": events.COMPLETED,
        "LOWER_SPEED_LIMIT": events.LOWER_SPEED_LIMIT,
        "NO_BALANCE": events.NO_BALANCE,
        "STOPPED": events.STOPPED,
        "INCLINATION_LIMIT": events.INCLINATION_LIMIT,
        "G_FORCE_LIMIT": events.G_FORCE_LIMIT,
        "SKI_BENDING_LIMIT": events.SKI_BENDING_LIMIT,
        "SNOW_SHEAR_LIMIT": events.SNOW_SHEAR_LIMIT,
        "AIRBORNE": events.AIRBORNE,
        "END_OF_TERRAIN": events.END_OF_TERRAIN,
        "STEP_LIMIT": events.STEP_LIMIT,
        "STEP_UNDERFLOW": events.STEP_UNDERFLOW,
        "STOPPED_IN_TRANSITION": transition_phase.TRANSITION_STOPPED,
        "SKID_NOT_ARRESTED": transition_phase.SKID_NOT_ARRESTED,
    }
    assert {t.name: t.code for t in carving.Termination} == expected_codes
    assert len(set(expected_codes.values())) == len(expected_codes)
    for t in carving.Termination:
        assert carving.Termination.from_code(t.code) is t
        assert carving.Termination(t.value) is t
        assert t.completed is (t is carving.Termination.COMPLETED)


def test_termination_messages():
    messages = {t: t.message for t in carving.Termination}
    for t, m in messages.items():
        assert isinstance(m, str) and m, t
        assert "\n" not in m
    assert len(set(messages.values())) == len(messages)
    assert "cc2d" in messages[carving.Termination.LOWER_SPEED_LIMIT]
    assert "cc1d" in messages[carving.Termination.NO_BALANCE]
    assert "V_sc" in messages[carving.Termination.NO_BALANCE]


def test_run_message_names_reason():
    result = carving.simulate_run(carving.run_preset("35deg"))
    assert result.status is carving.Termination.NO_BALANCE
    assert result.message.startswith("turn 2 (left) ended at beta = ")
    assert result.message.endswith(carving.Termination.NO_BALANCE.message)
    done = carving.simulate_run(carving.run_preset("15deg"))
    assert done.message == "all 20 turns completed"


# --- RunResult.to_dict ---------------------------------------------------------------------------

TURN_KEYS = {
    "index",
    "direction",
    "beta_start_deg",
    "beta_end_deg",
    "v_start",
    "v_end",
    "R_min",
    "beta_at_R_min_deg",
    "phi_max_deg",
    "beta_at_phi_max_deg",
    "psi_max_deg",
    "g_max",
    "mean_v",
    "mean_inv_R",
    "mean_g",
    "time_mean_v",
    "duration",
    "dx",
    "dy",
    "counter_inclined_fraction",
    "reason",
    "completed",
}
DIMENSIONAL_KEYS = {
    "v_start_kmh",
    "v_end_kmh",
    "mean_v_kmh",
    "time_mean_v_kmh",
    "R_min_m",
    "path_length_m",
    "dx_m",
    "dy_m",
    "duration_s",
    "mean_inv_R_per_m",
}


@pytest.fixture(scope="module")
def preset_dicts():
    return {
        name: carving.simulate_run(carving.run_preset(name)).to_dict()
        for name in carving.RUN_PRESETS
    }


def test_to_dict_has_every_key(preset_dicts):
    d = preset_dicts["15deg"]
    assert {"status", "message", "parameters", "scales", "turns"} <= set(d)
    assert d["status"] == "completed"
    assert d["message"] == "all 20 turns completed"
    params = d["parameters"]
    assert params["slope_deg"] == 15.0 and params["friction"] == 0.04
    assert params["K"] == pytest.approx(0.0325)
    assert params["initial_speed"] == 0.57 and params["turns"] == 20
    assert params["skier"]["name"] == "SL"
    assert {"L_g_m", "V_g_kmh", "T_g_s", "V_sc_kmh", "R_sc_m", "Sr"} <= set(d["scales"])
    assert len(d["turns"]) == 20
    for i, turn in enumerate(d["turns"]):
        assert set(turn) >= TURN_KEYS, TURN_KEYS - set(turn)
        assert set(turn) >= DIMENSIONAL_KEYS, DIMENSIONAL_KEYS - set(turn)
        assert turn["index"] == i + 1
        assert turn["direction"] == ("right" if i % 2 == 0 else "left")
        assert turn["reason"] == "completed" and turn["completed"] is True
        s = d["scales"]
        assert turn["v_end_kmh"] == pytest.approx(turn["v_end"] * s["V_sc_kmh"], rel=1e-14)
        assert turn["dy_m"] == pytest.approx(turn["dy"] * s["R_sc_m"], rel=1e-14)
        assert turn["duration_s"] == pytest.approx(turn["duration"] * s["T_sc_s"], rel=1e-14)


def test_to_dict_without_skier_has_no_dimensional_keys():
    setup = carving.RunSetup(parameters=carving.ModelParameters(15.0), turns=2)
    d = carving.simulate_run(setup).to_dict()
    assert "skier" not in d["parameters"]
    assert d["scales"]["V_sc"] == 1.0 and "V_g_kmh" not in d["scales"]
    for turn in d["turns"]:
        assert set(turn) >= TURN_KEYS
        assert not (DIMENSIONAL_KEYS & set(turn))


def _walk(obj, path="$"):
    """Yield (path, value) for every leaf of a nested dict/list."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk(v, f"{path}.{k}")
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            yield from _walk(v, f"{path}[{i}]")
    else:
        yield path, obj


@pytest.mark.parametrize("name", list(carving.RUN_PRESETS))
def test_to_dict_is_finite_for_every_preset(preset_dicts, name):
    """No NaN or inf anywhere in to_dict(); it is plain JSON."""
    d = preset_dicts[name]
    for path, value in _walk(d):
        if isinstance(value, float | np.floating):
            assert math.isfinite(value), path
        else:
            assert value is None or isinstance(value, str | bool | int), (path, type(value))
    json.dumps(d, allow_nan=False)
    assert d["parameters"]["name"] == name
    assert d["status"] in {t.value for t in carving.Termination}
    for turn in d["turns"]:
        assert set(turn) >= TURN_KEYS
        assert re.fullmatch(r"right|left", turn["direction"])
