"""The closed-form limits of :mod:`carving.analysis` against direct computation.

The speed limits of sec. "SL" (eqs. cc1d-cc6d, cc2da, b-dissapear, xi-dissapear,
upper-limit-ang) are checked against a brute-force root finder of the Ideal Carving
Equation ``sqrt(ξ² − 1) = a'ξ + b'`` (eq. s2; with angulation eq. ang-1).  Writing
``ξ = cosh t`` turns it into ``g(t) = sinh t − a' cosh t − b' = 0``, which is smooth on
``t ≥ 0``; a fine scan finds its sign changes and bisection refines them.  Nothing in the
brute force uses the quadratic the code solves.

The inclination limits of sec. "top-angle" (snow shear, eqs. e-cond and Phi-cond; ski
bending, appendix RBS; g-force, eq. g-force) are recomputed by hand and used as run
limits, and the appendices "angulation-turn-r", "stability" and "LIS" are checked
against finite differences and the samples of simulated runs.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import carving
from carving.analysis.balance_state import (
    balance_state,
    lateral_stability,
    radius_angulation_sensitivity,
)
from carving.analysis.inclination_limits import (
    Snow,
    g_force,
    inclination_for_g_force,
    penetration_limit_mm,
    penetration_mm,
    race_track,
    shear_inclination_limit_deg,
    sidecut_depth,
    ski_bending_limit,
    ski_inclination_for_radius,
    ski_radius_for_inclination,
    sledge_study,
    snow_preset,
    snow_shear_constant,
)
from carving.analysis.speed_limits import (
    critical_traverse,
    half_circle_closing_slope_deg,
    ice_roots,
    merge_point,
    root_count,
    root_count_map,
    speed_limits,
    vsc_over_vg_slalom,
)

SETTINGS = settings(deadline=None, max_examples=30)

#: Scan of t = arccosh ξ for the brute-force roots: ξ up to cosh 50 ≈ 2.6e21.
T_SCAN = np.linspace(0.0, 50.0, 20001)


# --- brute force ------------------------------------------------------------------------------


def _g(t: np.ndarray | float, a: float, b: float) -> np.ndarray | float:
    """sinh t − a cosh t − b, written without cancellation for a near 1."""
    return 0.5 * ((1.0 - a) * np.exp(t) - (1.0 + a) * np.exp(-t)) - b


def brute_roots(a: float, b: float, eta: float = 1.0) -> list[float]:
    """The roots ξ ≥ 1 of sqrt(ξ² − 1) = η(aξ + b), by scan and bisection in t = arccosh ξ."""
    ap, bp = eta * a, eta * b
    g = _g(T_SCAN, ap, bp)
    s = np.sign(g)
    roots = []
    for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
        lo, hi = float(T_SCAN[i]), float(T_SCAN[i + 1])
        glo = _g(lo, ap, bp)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            gm = _g(mid, ap, bp)
            if (gm > 0) == (glo > 0):
                lo, glo = mid, gm
            else:
                hi = mid
        roots.append(math.cosh(0.5 * (lo + hi)))
    return roots


def brute_count_rows(a: float, b: np.ndarray) -> np.ndarray:
    """Number of roots of eq. s2 for one a and many b (sign changes of g over the scan)."""
    g = _g(T_SCAN[None, :], a, b[:, None])
    s = np.sign(g)
    return np.count_nonzero(s[:, :-1] * s[:, 1:] < 0, axis=1)


def mp_squared_roots(a: float, b: float) -> list[float]:
    """Real roots of the squared eq. s2, (1 − a²)ξ² − 2abξ − (1 + b²) = 0, with mpmath."""
    with mpmath.workdps(50):
        A, B = mpmath.mpf(a), mpmath.mpf(b)
        p, q, r = 1 - A**2, -2 * A * B, -(1 + B**2)
        d = mpmath.sqrt(q**2 - 4 * p * r)
        return sorted(float(x) for x in ((-q - d) / (2 * p), (-q + d) / (2 * p)))


def has_balance(a: float, b: float, eta: float = 1.0) -> bool:
    """True when the brute force finds a root."""
    return bool(brute_roots(a, b, eta))


def b_of(slope_deg: float, beta_deg: float) -> float:
    """b = −cos β tan α (eq. s2)."""
    return -math.cos(math.radians(beta_deg)) * math.tan(math.radians(slope_deg))


# --- the root structure (figure 7) ------------------------------------------------------------

A_GRID = np.round(np.arange(1, 61) * 0.05, 10)  # 0.05 ... 3.0, with a = 1 exactly
B_GRID = np.round(np.arange(-60, 61) * 0.05, 10)  # -3 ... 3


def test_brute_force_finds_known_roots():
    """The brute force itself: the fall-line root ξ = 1/sqrt(1 − a²) (sec. interpretation)
    and the two roots of a > 1 from the squared equation solved with mpmath."""
    for a in (0.3, 0.7, 0.95):
        (xi,) = brute_roots(a, 0.0)
        assert xi == pytest.approx(1.0 / math.sqrt(1.0 - a * a), rel=1e-12)
    a, b = 2.0, -1.9
    expected = [x for x in mp_squared_roots(a, b) if x >= 1.0]
    assert len(expected) == 2
    assert brute_roots(a, b) == pytest.approx(expected, rel=1e-12)


def test_root_count_map_matches_brute_force():
    """figure 7: root_count_map over (a, b) equals the number of brute-force roots, and
    both follow the paper's rules (sec. SL): for a < 1 one root iff a + b ≥ 0 (eq. s3);
    for a > 1 one root if a + b < 0, two if −a ≤ b < b_c, none above b_c (b-dissapear).
    Points on the boundaries a + b = 0 and b = b_c are left out (tangencies)."""
    counts = root_count_map(A_GRID[:, None], B_GRID[None, :])
    assert counts.shape == (A_GRID.size, B_GRID.size)
    checked = 0
    for i, a in enumerate(A_GRID):
        brute = brute_count_rows(float(a), B_GRID)
        bc = -math.sqrt(a * a - 1.0) if a > 1.0 else -math.inf
        for j, b in enumerate(B_GRID):
            if abs(a + b) < 1e-9 or abs(b - bc) < 0.01:
                continue
            if a < 1.0:
                paper = 1 if a + b >= 0.0 else 0
            elif a == 1.0:
                paper = 1 if -1.0 < b < 0.0 else 0
            elif a + b < 0.0:
                paper = 1
            else:
                paper = 2 if b < bc else 0
            assert brute[j] == paper, (a, b)
            assert counts[i, j] == paper, (a, b)
            assert root_count(float(a), float(b)) == paper
            checked += 1
    assert checked > 7000


@pytest.mark.parametrize(
    ("a", "b"),
    [(0.2, -0.1), (0.5, 0.4), (0.9, -0.85), (0.99, 2.0), (1.0, -0.5), (1.0, -0.05),
     (1.2, -1.5), (1.2, -0.7), (2.0, -1.9), (2.0, -2.5), (3.0, -2.9)],
)  # fmt: skip
def test_ice_roots_match_brute_force_values(a, b):
    """ice_roots returns exactly the roots of the unsquared eq. s2, ascending."""
    expected = brute_roots(a, b)
    got = ice_roots(a, b)
    assert list(got) == sorted(got)
    assert got == pytest.approx(expected, rel=1e-9)
    for xi in got:
        assert math.sqrt(xi * xi - 1.0) == pytest.approx(a * xi + b, rel=1e-9, abs=1e-12)


def test_ice_roots_rejects_the_counter_inclined_root():
    """Below the lower limit (a < 1, a + b < 0) the squared equation has a root with
    aξ + b < 0 (counter-inclined, eq. s3); it is not a root of eq. s2."""
    a, b = 0.5, -0.8
    squared = mp_squared_roots(a, b)
    assert any(x >= 1.0 and a * x + b < 0.0 for x in squared)
    assert ice_roots(a, b) == ()
    assert root_count(a, b) == 0


def test_root_at_the_lower_limit_is_a_flat_ski():
    """eq. s3 with equality: a + b = 0 gives the root ξ = 1 (R = R_sc, Ψ = Φ = 0)."""
    for a in (0.2, 0.6, 0.9):
        assert ice_roots(a, -a) == pytest.approx((1.0,), abs=1e-9)


def test_ice_roots_validates_a():
    with pytest.raises(carving.ParameterError, match=r"^a must be > 0"):
        ice_roots(0.0, 0.1)
    with pytest.raises(carving.ParameterError, match=r"^a must be > 1"):
        merge_point(0.9)


# --- V_sc and V_sc(η): eqs. cc1d, upper-limit-ang ---------------------------------------------


@pytest.mark.parametrize("slope", [5.0, 15.0, 35.0])
def test_carving_limit_is_vsc(slope):
    """eq. cc1d: the Lower-C (b ≥ 0) has a balance iff a < 1, i.e. v < V_sc; the limit is
    1 in units of V_sc and sqrt(g R_sc cos α) in km/h."""
    params = carving.ModelParameters(slope)
    sl = speed_limits(params)
    assert sl.carving_limit == 1.0
    for beta in (90.0, 120.0, 170.0):
        b = b_of(slope, beta)
        assert has_balance((1.0 - 1e-6) ** 2, b)
        assert not has_balance((1.0 + 1e-6) ** 2, b)
    skier = carving.slalom()
    d = sl.to_dict(skier.scales(slope))
    vsc = math.sqrt(9.81 * 13.0 * math.cos(math.radians(slope))) * 3.6
    assert d["V_sc_kmh"] == pytest.approx(vsc, rel=1e-12)
    assert d["carving_limit_kmh"] == pytest.approx(vsc, rel=1e-12)


@pytest.mark.parametrize("eta", [1.0, 1.2, 1.5, 2.5])
def test_angulated_upper_limit(eta):
    """eq. upper-limit-ang: with a' = ηa (eq. ang-1) the Lower-C root disappears at
    ηv² = 1, so V_sc(η) = V_sc/sqrt(η); the lower limit (cc2d) does not change."""
    params = carving.ModelParameters(15.0)
    law = carving.angulation_ratio(eta)
    limit = 1.0 / math.sqrt(eta)
    sl = speed_limits(params, law)
    assert sl.carving_limit == pytest.approx(limit, rel=1e-15)
    assert sl.to_dict(carving.slalom().scales(15.0))["carving_limit_kmh"] == pytest.approx(
        carving.slalom().scales(15.0).carving_speed_kmh * limit, rel=1e-12
    )
    for beta in (95.0, 120.0, 160.0):
        b = b_of(15.0, beta)
        below, above = limit * (1.0 - 1e-6), limit * (1.0 + 1e-6)
        assert has_balance(below**2, b, eta)
        assert not has_balance(above**2, b, eta)
        assert balance_state(params, below, beta, law).exists
        assert not balance_state(params, above, beta, law).exists
        assert carving.upper_speed_limit(params, law, beta) == pytest.approx(limit, rel=1e-14)
    for beta in (20.0, 54.0, 80.0):
        assert carving.lower_speed_limit(params, law, beta) == pytest.approx(
            carving.lower_speed_limit(params, carving.stacked(), beta), rel=1e-14
        )


# --- Upper-C, fully rounded turns and the half-circle window: eqs. cc2d-cc5d -----------------


@pytest.mark.parametrize("slope", [5.0, 15.0, 30.0])
@pytest.mark.parametrize("beta", [5.0, 30.0, 54.0, 80.0])
def test_upper_c_condition(slope, beta):
    """eq. cc2d: carving the Upper-C at β needs v² ≥ cos β tan α (in units of V_sc²),
    the same bound as lower_speed_limit of the model."""
    params = carving.ModelParameters(slope)
    sl = speed_limits(params)
    v = sl.upper_c_speed(beta)
    assert v**2 == pytest.approx(math.cos(math.radians(beta)) * params.tan_alpha, rel=1e-14)
    assert carving.lower_speed_limit(params, carving.stacked(), beta) == pytest.approx(v)
    b = b_of(slope, beta)
    assert has_balance((v * (1.0 + 1e-6)) ** 2, b)
    assert not has_balance((v * (1.0 - 1e-6)) ** 2, b)
    assert sl.upper_c_speed(180.0 - beta) == 0.0  # Lower-C: any speed will do


@pytest.mark.parametrize("slope", [10.0, 20.0])
@pytest.mark.parametrize("speed", [0.2, 0.35, 0.4])
def test_fall_line_angle_condition(slope, speed):
    """eq. cc3d: at speed v the Upper-C can be carved only where sin γ ≤ v²/tan α,
    γ = |β − 90°|; the Lower-C (β = 90° + γ) at any γ."""
    params = carving.ModelParameters(slope)
    sl = speed_limits(params)
    assert speed**2 < params.tan_alpha
    gamma = sl.max_fall_line_angle_deg(speed)
    assert math.sin(math.radians(gamma)) == pytest.approx(speed**2 / params.tan_alpha)
    assert sl.upper_c_speed(90.0 - gamma) == pytest.approx(speed, rel=1e-9)
    a = speed * speed
    assert has_balance(a, b_of(slope, 90.0 - gamma * (1.0 - 1e-6)))
    assert not has_balance(a, b_of(slope, 90.0 - gamma * (1.0 + 1e-6)))
    for g in (gamma, 60.0, 89.0):
        assert has_balance(a, b_of(slope, 90.0 + g))


@pytest.mark.parametrize("slope", [5.0, 15.0, 30.0, 44.0])
def test_fully_rounded_turns(slope):
    """eq. cc4d: γ can reach 90° (β → 0) only for v > sqrt(g R_sc sin α), i.e.
    v > sqrt(tan α) V_sc; then every γ is carvable."""
    params = carving.ModelParameters(slope)
    sl = speed_limits(params)
    assert sl.fully_rounded == pytest.approx(math.sqrt(params.tan_alpha), rel=1e-15)
    v = sl.fully_rounded
    b0 = b_of(slope, 0.0)
    assert has_balance((v * (1.0 + 1e-6)) ** 2, b0)
    assert not has_balance((v * (1.0 - 1e-6)) ** 2, b0)
    assert sl.max_fall_line_angle_deg(v * (1.0 + 1e-9)) == 90.0
    assert sl.max_fall_line_angle_deg(v * 0.99) < 90.0


def _half_circle_possible(slope: float, speed: float) -> bool:
    """A balance at every β of [0°, 180°] at constant speed (brute force)."""
    a = speed * speed
    return all(has_balance(a, b_of(slope, beta)) for beta in np.linspace(0.0, 180.0, 37))


@pytest.mark.parametrize("slope", [5.0, 15.0, 30.0, 40.0])
def test_half_circle_window(slope):
    """eq. cc5d: a half-circle turn (β from 0 to π) at speed v needs
    sqrt(tan α) < v < 1 (in units of V_sc)."""
    params = carving.ModelParameters(slope)
    window = speed_limits(params).half_circle_window
    assert window is not None
    lo, hi = window
    assert lo == pytest.approx(math.sqrt(params.tan_alpha)) and hi == 1.0
    assert _half_circle_possible(slope, 0.5 * (lo + hi))
    assert _half_circle_possible(slope, lo * (1.0 + 1e-6))
    assert not _half_circle_possible(slope, lo * (1.0 - 1e-6))
    assert not _half_circle_possible(slope, 1.0 + 1e-6)


def test_half_circle_window_closes_at_45_degrees():
    """eq. cc5d: the window collapses for α ≥ 45° (stacked); with angulation η at
    tan α = 1/η, where sqrt(tan α) meets V_sc(η) = 1/sqrt(η)."""
    assert half_circle_closing_slope_deg() == pytest.approx(45.0, abs=1e-12)
    assert speed_limits(carving.ModelParameters(44.9)).half_circle_window is not None
    assert speed_limits(carving.ModelParameters(45.1)).half_circle_window is None
    assert speed_limits(carving.ModelParameters(60.0)).half_circle_window is None
    eta = 1.5
    law = carving.angulation_ratio(eta)
    closes = half_circle_closing_slope_deg(law)
    assert math.tan(math.radians(closes)) == pytest.approx(1.0 / eta)
    assert speed_limits(carving.ModelParameters(closes - 0.1), law).half_circle_window
    assert speed_limits(carving.ModelParameters(closes + 0.1), law).half_circle_window is None
    d = speed_limits(carving.ModelParameters(15.0), law).to_dict()
    assert d["half_circle_closes_at_deg"] == pytest.approx(closes)
    # With an offset A the lower limit falls by A/η and the window closes at tan α = (1 + A)/η.
    law = carving.BalanceLaw(1.2, 0.3)
    closes = half_circle_closing_slope_deg(law)
    assert math.tan(math.radians(closes)) == pytest.approx(1.3 / 1.2)
    assert speed_limits(carving.ModelParameters(closes - 0.1), law).half_circle_window
    assert speed_limits(carving.ModelParameters(closes + 0.1), law).half_circle_window is None


# --- the merge of the two roots and the critical traverse: eqs. b-dissapear, xi-dissapear, cc2da


@pytest.mark.parametrize("a", [1.05, 1.3, 2.0, 3.0])
def test_merge_point(a):
    """eqs. b-dissapear, xi-dissapear: for a > 1 the two roots merge at b_c = −sqrt(a² − 1)
    into the double root ξ_c = a/sqrt(a² − 1); just below b_c there are two roots, just
    above none."""
    bc, xic = merge_point(a)
    assert bc == pytest.approx(-math.sqrt(a * a - 1.0), rel=1e-15)
    assert xic == pytest.approx(a / math.sqrt(a * a - 1.0), rel=1e-15)
    # A tangency: f(ξ) = sqrt(ξ² − 1) − aξ − b and f'(ξ) vanish together (50 digits).
    with mpmath.workdps(50):
        A = mpmath.mpf(a)
        B, X = -mpmath.sqrt(A**2 - 1), A / mpmath.sqrt(A**2 - 1)
        assert abs(mpmath.sqrt(X**2 - 1) - A * X - B) < mpmath.mpf(10) ** -45
        assert abs(X / mpmath.sqrt(X**2 - 1) - A) < mpmath.mpf(10) ** -45
    delta = 1e-4
    below = brute_roots(a, bc - delta)
    assert len(below) == 2
    assert below[0] < xic < below[1]
    assert ice_roots(a, bc - delta) == pytest.approx(below, rel=1e-9)
    assert brute_roots(a, bc + delta) == []
    assert ice_roots(a, bc + delta) == ()
    # At b_c rounded to a double, any roots found stay within ~sqrt(ε) of ξ_c.
    at = ice_roots(a, bc)
    assert len(at) <= 2
    assert at == pytest.approx([xic] * len(at), rel=1e-7)


@pytest.mark.parametrize(("a", "s"), [(1.25, 0.75), (2.125, 1.875), (4.0625, 3.9375)])
def test_double_root_is_returned_once(a, s):
    """eq. xi-dissapear: where b_c = −sqrt(a² − 1) is exact in binary (a² = s² + 1 with
    a, s dyadic), ice_roots returns the double root ξ_c = a/s once."""
    assert merge_point(a) == (-s, a / s)
    assert ice_roots(a, -s) == pytest.approx((a / s,), rel=1e-12)
    assert root_count(a, -s) == 1


@pytest.mark.parametrize(("slope", "speed"), [(35.0, 1.05), (20.0, 1.02), (45.0, 1.1)])
def test_critical_traverse(slope, speed):
    """eq. cc2da: above V_sc balance is lost at cos β_c = cot α sqrt(v⁴ − 1), where
    tan Φ_c = (v⁴ − 1)^(−1/2); before β_c there is a balance, after it none."""
    params = carving.ModelParameters(slope)
    ct = critical_traverse(params, speed)
    q = math.sqrt(speed**4 - 1.0)
    assert ct.beta_c_deg is not None
    assert math.cos(math.radians(ct.beta_c_deg)) == pytest.approx(q / params.tan_alpha)
    assert math.tan(math.radians(ct.phi_c_deg)) == pytest.approx(1.0 / q)
    assert (ct.b_c, ct.xi_c) == pytest.approx(merge_point(speed**2))
    assert b_of(slope, ct.beta_c_deg) == pytest.approx(ct.b_c, rel=1e-12)
    a = speed * speed
    assert len(brute_roots(a, b_of(slope, ct.beta_c_deg - 0.01))) == 2
    assert brute_roots(a, b_of(slope, ct.beta_c_deg + 0.01)) == []
    # Φ at the merge point: tan Φ = a ξ_c + b_c; the balance tends to it as β → β_c.
    assert math.degrees(math.atan(a * ct.xi_c + ct.b_c)) == pytest.approx(ct.phi_c_deg)
    st_ = balance_state(params, speed, ct.beta_c_deg - 1e-7)
    assert st_.exists
    assert st_.phi_deg == pytest.approx(ct.phi_c_deg, abs=0.05)
    assert not balance_state(params, speed, ct.beta_c_deg + 1e-3).exists


def test_no_balance_anywhere_when_critical_traverse_is_none():
    """eq. cc2da: when cot α sqrt(v⁴ − 1) > 1 there is no balance at any β."""
    params = carving.ModelParameters(10.0)
    ct = critical_traverse(params, 1.2)
    assert ct.beta_c_deg is None
    for beta in np.linspace(0.5, 179.5, 60):
        assert brute_roots(1.44, b_of(10.0, float(beta))) == []
    with pytest.raises(carving.ParameterError, match="speed"):
        critical_traverse(params, 0.99)


# --- V_sc / V_g: eqs. cc6d, s4, s4a -----------------------------------------------------------


def test_vsc_over_vg():
    """eq. cc6d: V_sc = V_g sqrt(R_sc/(L_g tan α)); in the dimensionless parameters
    sqrt(K/tan α) = 1/Sr, and the skier's scales agree."""
    for slope, skier in ((5.0, carving.slalom()), (15.0, carving.giant_slalom())):
        params = skier.parameters(slope)
        ratio = speed_limits(params).vsc_over_vg
        assert ratio == pytest.approx(
            math.sqrt(params.sidecut_parameter / params.tan_alpha), rel=1e-14
        )
        assert ratio == pytest.approx(1.0 / params.speed_ratio, rel=1e-14)
        sc = skier.scales(slope)
        assert ratio == pytest.approx(sc.carving_speed / sc.drag_speed, rel=1e-12)
        assert ratio == pytest.approx(
            vsc_over_vg_slalom(skier.sidecut_radius, skier.drag_length, slope), rel=1e-12
        )
    assert speed_limits(carving.ModelParameters(15.0, 0.04, 0.0)).vsc_over_vg is None


def test_slalom_and_downhill_prefactors_and_scaling():
    """eqs. s4, s4a: V_sc ≈ 0.3 V_g for R_sc = 13 m, L_g = 400 m, α = 20°, and ≈ 0.52 V_g
    for 50 m, 700 m, 15°; the ratio scales as R_sc^½ L_g^−½ (tan α)^−½."""
    s4 = vsc_over_vg_slalom(13.0, 400.0, 20.0)
    s4a = vsc_over_vg_slalom(50.0, 700.0, 15.0)
    assert s4 == pytest.approx(0.3, abs=0.005)
    assert s4a == pytest.approx(0.52, abs=0.005)
    t20 = math.tan(math.radians(20.0))
    for R, L, alpha in ((26.0, 400.0, 20.0), (13.0, 100.0, 20.0), (30.0, 250.0, 8.0)):
        law = s4 * math.sqrt(R / 13.0) / math.sqrt(L / 400.0)
        law /= math.sqrt(math.tan(math.radians(alpha)) / t20)
        assert vsc_over_vg_slalom(R, L, alpha) == pytest.approx(law, rel=1e-12)


# --- snow shear: eqs. shear, hardness, e-cond, Phi-cond ----------------------------------------


def test_race_track_snow_limits():
    """sec. top-angle: S_c = 0.52 N/mm², H = 0.21 N/mm³, m = 70 kg, l_ski = 1.65 m,
    α = 15° give e < 5 mm (eq. e-cond) and Φ < 81° (eq. Phi-cond)."""
    snow = race_track()
    e = penetration_limit_mm(snow)
    assert e == pytest.approx(2 * 0.52 / 0.21, rel=1e-14)
    assert 4.9 < e < 5.0
    # eq. Phi-cond in SI units: S_c [N/m²], H [N/m³].
    sc, h = 0.52e6, 0.21e9
    tan_phi = 2 * sc**2 * 1.65 / (70 * 9.81 * h * math.cos(math.radians(15.0)))
    assert snow_shear_constant(snow, 70.0, 1.65, 15.0) == pytest.approx(tan_phi, rel=1e-12)
    phi = shear_inclination_limit_deg(snow, 70.0, 1.65, 15.0)
    assert phi == pytest.approx(math.degrees(math.atan(tan_phi)), rel=1e-12)
    assert phi == pytest.approx(81.0, abs=0.5)


def test_sledge_snow_limit():
    """sec. mss: the snow of the sledge simulations (H = 0.01, S_c = 0.036) allows
    Φ of only about 30°."""
    phi = shear_inclination_limit_deg(sledge_study(), 70.0, 1.65, 15.0)
    assert 29.0 < phi < 34.0
    assert snow_preset("SLEDGE") == sledge_study()
    with pytest.raises(carving.ParameterError, match="race-track, sledge"):
        snow_preset("powder")
    with pytest.raises(carving.ParameterError, match="hardness"):
        Snow(0.5, 0.0)


def test_penetration_at_the_shear_limit_is_the_penetration_limit():
    """eqs. hardness, e-cond, Phi-cond: a stacked skier (Ψ = Φ) at the shear limit
    presses the ski exactly 2 S_c/H into the snow; less inclined, less deep."""
    for snow in (race_track(), sledge_study()):
        C = snow_shear_constant(snow, 70.0, 1.65, 15.0)
        e = penetration_mm(C, snow, 70.0, 1.65, 15.0)
        assert e == pytest.approx(penetration_limit_mm(snow), rel=1e-12)
        assert penetration_mm(0.5 * C, snow, 70.0, 1.65, 15.0) < e


def test_snow_shear_ends_a_run_at_the_limit():
    """The shear limit as a run limit (Limits.snow_shear, eq. Phi-cond): the stacked 15°
    run (Φ reaches 83°) ends with snow_shear_limit where Φ equals the limit angle."""
    snow = race_track()
    C = snow_shear_constant(snow, 70.0, 1.65, 15.0)
    phi_lim = shear_inclination_limit_deg(snow, 70.0, 1.65, 15.0)
    setup = carving.run_preset("15deg").with_changes(limits=carving.Limits(snow_shear=C))
    result = carving.simulate_run(setup)
    assert result.status is carving.Termination.SNOW_SHEAR_LIMIT
    last = result.last_turn
    assert last.reason is carving.Termination.SNOW_SHEAR_LIMIT
    assert last.samples.phi_deg[-1] == pytest.approx(phi_lim, abs=1e-6)
    assert last.summary.phi_max_deg == pytest.approx(phi_lim, abs=1e-6)
    for turn in result.turns:
        assert turn.samples.phi_deg.max() <= phi_lim + 1e-6


# --- ski bending: appendix RBS (eqs. r1, r2a, turn-rr) -----------------------------------------


def test_ski_bending_exact_geometry():
    """appendix RBS: an SL ski (l_ski = 1.65 m, R_sc = 12.7 m) bends to R = l_ski at
    Ψ ≈ 82.4° by the exact eqs. r1, r2a (h_sc = h cos Ψ), and ≈ 82.5° by R = R_sc cos Ψ
    (eq. turn-rr); the paper quotes ≈ 80°."""
    with mpmath.workdps(30):
        half = mpmath.mpf("0.825")
        h_sc = 12.7 * (1 - mpmath.cos(half / 12.7))
        h = 1.65 * (1 - mpmath.cos(half / 1.65))
        exact = float(mpmath.degrees(mpmath.acos(h_sc / h)))
    assert sidecut_depth(12.7, 1.65) == pytest.approx(float(h_sc), rel=1e-12)
    bend = ski_bending_limit(1.65, 12.7)
    assert bend.psi_max_exact_deg == pytest.approx(exact, abs=1e-9)
    assert bend.psi_max_exact_deg == pytest.approx(82.4, abs=0.05)
    assert bend.psi_max_approx_deg == pytest.approx(math.degrees(math.acos(1.65 / 12.7)), abs=1e-12)
    assert bend.psi_max_approx_deg == pytest.approx(82.5, abs=0.05)
    assert bend.min_radius == pytest.approx(1.65 / 12.7, rel=1e-15)


@SETTINGS
@given(
    radius=st.floats(0.02, 0.98),
    sidecut=st.floats(10.0, 50.0),
    ski_length=st.floats(1.5, 2.2),
)
def test_ski_radius_inverts_ski_inclination(radius, sidecut, ski_length):
    """appendix RBS: ski_radius_for_inclination inverts ski_inclination_for_radius over
    radii from a half circle (R = l_ski/π) to R_sc, exactly and approximately."""
    lo = ski_length / math.pi
    R = lo + radius * (sidecut - lo)
    psi = ski_inclination_for_radius(R, sidecut, ski_length)
    assert ski_radius_for_inclination(psi, sidecut, ski_length) == pytest.approx(R, rel=1e-9)
    psi_a = ski_inclination_for_radius(R, sidecut, ski_length, exact=False)
    assert math.cos(math.radians(psi_a)) == pytest.approx(R / sidecut, rel=1e-12)
    assert ski_radius_for_inclination(psi_a, sidecut, ski_length, exact=False) == pytest.approx(
        R, rel=1e-9
    )
    # The exact geometry always needs a little more edging than R = R_sc cos Ψ.
    assert psi < psi_a + 1e-9


def test_ski_inclination_rejects_a_ski_bent_beyond_a_half_circle():
    """appendix RBS, as ski_inclination_for_radius documents: the exact form needs R in
    [l_ski/π, R_sc], where the bent edge is at most a half circle.  A tighter R has no
    inverse (ski_radius_for_inclination refuses the angle it would return)."""
    lo = 1.65 / math.pi
    ski_inclination_for_radius(lo * 1.001, 13.0, 1.65)  # a half circle is fine
    with pytest.raises(carving.ParameterError, match="radius"):
        ski_inclination_for_radius(13.5, 13.0, 1.65)
    with pytest.raises(carving.ParameterError, match="radius"):
        ski_inclination_for_radius(0.6 * lo, 13.0, 1.65)


def test_ski_bending_ends_a_run_at_the_ski_length():
    """sec. top-angle: with Limits(min_radius = l_ski/R_sc) the 15° SL run (R_min ≈ 0.115)
    ends with ski_bending_limit where R = 1.65/13."""
    bend = ski_bending_limit(1.65, 13.0)
    setup = carving.run_preset("15deg").with_changes(
        limits=carving.Limits(min_radius=bend.min_radius)
    )
    result = carving.simulate_run(setup)
    last = result.last_turn
    assert result.status is carving.Termination.SKI_BENDING_LIMIT
    assert last.reason is carving.Termination.SKI_BENDING_LIMIT
    assert last.samples.R[-1] == pytest.approx(1.65 / 13.0, rel=1e-9)
    assert last.summary.R_min == pytest.approx(1.65 / 13.0, rel=1e-9)
    # In the model R = cos Ψ (eq. turn-r), so Ψ there is the approximate bending angle.
    assert last.summary.psi_max_deg == pytest.approx(bend.psi_max_approx_deg, abs=1e-6)


# --- g-force: eq. g-force ---------------------------------------------------------------------


def test_g_force_values():
    """sec. top-angle: at α = 15° the g-force cos α / cos Φ is ≈ 5.6 at Φ = 80° ("almost
    six") and ≈ 2.8 at Φ = 70° ("about three")."""
    c15 = math.cos(math.radians(15.0))
    assert g_force(15.0, 80.0) == pytest.approx(c15 / math.cos(math.radians(80.0)), rel=1e-14)
    assert g_force(15.0, 80.0) == pytest.approx(5.56, abs=0.01)
    assert g_force(15.0, 70.0) == pytest.approx(2.82, abs=0.01)
    assert inclination_for_g_force(15.0, 3.0) == pytest.approx(
        math.degrees(math.acos(c15 / 3.0)), rel=1e-14
    )
    with pytest.raises(carving.ParameterError, match=r"^g must be >= 0\.9659"):
        inclination_for_g_force(15.0, 0.9)


@SETTINGS
@given(slope=st.floats(1.0, 60.0), phi=st.floats(0.0, 85.0))
def test_inclination_for_g_force_inverts_g_force(slope, phi):
    """eq. g-force: inclination_for_g_force is the inverse of g_force."""
    g = g_force(slope, phi)
    assert inclination_for_g_force(slope, g) == pytest.approx(phi, abs=1e-6)


def test_g_force_of_run_samples():
    """eq. Gforce-Fn: every sample's g-force is cos α / cos Φ of its Φ."""
    result = carving.simulate_run(carving.run_preset("15deg").with_changes(turns=3))
    for turn in result.turns:
        s = turn.samples
        expected = [g_force(15.0, p) for p in s.phi_deg]
        np.testing.assert_allclose(s.g_force, expected, rtol=1e-9)


# --- appendix angulation-turn-r ---------------------------------------------------------------

_ANGULATION_CASES = [(0.6, 120.0, 1.3), (0.8, 60.0, 1.2), (0.5, 150.0, 1.5), (0.9, 100.0, 1.1)]


@pytest.mark.parametrize(("speed", "beta", "eta"), _ANGULATION_CASES)
def test_radius_angulation_sensitivity_matches_finite_difference(speed, beta, eta):
    """appendix angulation-turn-r: dR/dη equals a central finite difference of the
    balance radius in η, and dξ/dη = η(aξ + b)²/S(ξ), S = ξ − ηa sqrt(ξ² − 1) (eq. atr-2
    written with the a, b of eq. ang-1)."""
    params = carving.ModelParameters(15.0)
    d = radius_angulation_sensitivity(params, speed, beta, eta)
    h = 1e-5

    def R(e: float) -> float:
        return balance_state(params, speed, beta, carving.angulation_ratio(e)).R

    fd = (R(eta + h) - R(eta - h)) / (2.0 * h)
    assert d == pytest.approx(fd, rel=1e-7)
    xi = 1.0 / R(eta)
    a, b = speed * speed, b_of(15.0, beta)
    S = xi - eta * a * math.sqrt(xi * xi - 1.0)
    assert d == pytest.approx(-eta * (a * xi + b) ** 2 / S / xi**2, rel=1e-9)


@SETTINGS
@given(
    speed=st.floats(0.2, 0.99),
    beta=st.floats(20.0, 170.0),
    eta=st.floats(1.0, 2.0),
)
def test_more_angulation_tightens_the_turn(speed, beta, eta):
    """appendix angulation-turn-r: dR/dη < 0 wherever ηa < 1 and a balance exists."""
    params = carving.ModelParameters(15.0)
    law = carving.angulation_ratio(eta)
    st_ = balance_state(params, speed, beta, law)
    if eta * speed**2 >= 0.98 or not st_.exists or st_.lower_margin < 1e-3:
        return
    assert radius_angulation_sensitivity(params, speed, beta, eta) < 0.0


# --- appendix stability -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def run_15():
    return carving.simulate_run(carving.run_preset("15deg"))


def test_lateral_stability_ratio(run_15):
    """appendix stability, eq. ls-4: δ tan Φ/δ tan Ψ = a sin Ψ₀ for a change of ξ at fixed
    velocity, checked by perturbing ξ in tan Ψ = sqrt(ξ² − 1), tan Φ = aξ + b (eq. ls-0);
    and δΦ/δΨ from the same perturbation."""
    ta = math.tan(math.radians(15.0))
    for turn in run_15.turns[:4]:
        s = turn.samples
        ls = lateral_stability(turn)
        np.testing.assert_allclose(ls.ratio, s.v**2 * np.sin(s.psi), rtol=1e-12)
        a = s.v**2
        b = -np.cos(s.beta) * ta
        xi = 1.0 / s.R
        np.testing.assert_allclose(np.tan(s.phi), a * xi + b, rtol=1e-8, atol=1e-10)
        ok = s.psi_deg > 1.0
        dxi = 1e-7 * xi
        tpsi_p, tpsi_m = np.sqrt((xi + dxi) ** 2 - 1.0), np.sqrt((xi - dxi) ** 2 - 1.0)
        tphi_p, tphi_m = a * (xi + dxi) + b, a * (xi - dxi) + b
        d_tan_ratio = (tphi_p - tphi_m) / (tpsi_p - tpsi_m)
        np.testing.assert_allclose(ls.ratio[ok], d_tan_ratio[ok], rtol=1e-6)
        d_angle_ratio = (np.arctan(tphi_p) - np.arctan(tphi_m)) / (
            np.arctan(tpsi_p) - np.arctan(tpsi_m)
        )
        np.testing.assert_allclose(ls.dphi_dpsi[ok], d_angle_ratio[ok], rtol=1e-5)
        np.testing.assert_allclose(ls.restoring_angulation, 1.0 - ls.dphi_dpsi)


def test_stacked_balance_is_unstable_on_every_sample(run_15):
    """appendix stability, eqs. ls-1, ls-4: with a < 1 (eq. cc1d) δΦ/δΨ < 1 everywhere:
    the stacked balance is unstable on every sample of the run."""
    for turn in run_15.turns:
        ls = lateral_stability(turn)
        assert turn.samples.v.max() < 1.0
        assert np.all(ls.dphi_dpsi < 1.0)
        assert ls.unstable.all()
        assert ls.unstable_fraction == 1.0


# --- appendix LIS: loading the inside ski -----------------------------------------------------


@pytest.mark.parametrize(("fraction", "width", "length"), [(0.3, 0.25, 1.0), (0.6, 0.3, 0.9)])
def test_inside_ski_loading_balance_on_every_sample(fraction, width, length):
    """appendix LIS: with a fraction a of the load on the inside ski, tan Ψ − tan Φ =
    λ/cos Ψ with λ = a w/L, so Φ < Ψ, on every sample of a run."""
    law = carving.inside_ski_loading(fraction, width, length)
    lam = fraction * width / length
    assert law.load == pytest.approx(lam, rel=1e-15)
    result = carving.simulate_run(carving.run_preset("15deg").with_changes(balance=law, turns=6))
    assert result.completed
    for turn in result.turns:
        s = turn.samples
        np.testing.assert_allclose(
            np.tan(s.psi) - np.tan(s.phi), lam / np.cos(s.psi), rtol=1e-9, atol=1e-12
        )
        assert np.all(s.phi < s.psi)


@pytest.mark.parametrize("fraction", [0.0, 0.2, 0.8])
def test_inside_ski_loading_lowers_the_upper_limit(fraction):
    """appendix LIS: since sec Ψ = ξ the load adds λ to a', so the upper limit falls to
    V_sc sqrt(1 − λ) and the lower one to v² ≥ cos β tan α − λ."""
    params = carving.ModelParameters(15.0)
    law = carving.inside_ski_loading(fraction)
    lam = law.load
    upper = math.sqrt(1.0 - lam)
    assert carving.upper_speed_limit(params, law, 120.0) == pytest.approx(upper, rel=1e-14)
    assert speed_limits(params, law).carving_limit == pytest.approx(upper, rel=1e-14)
    for beta in (95.0, 150.0):
        assert balance_state(params, upper * (1 - 1e-6), beta, law).exists
        assert not balance_state(params, upper * (1 + 1e-6), beta, law).exists
    low = math.cos(math.radians(30.0)) * params.tan_alpha - lam
    assert carving.lower_speed_limit(params, law, 30.0) == pytest.approx(
        math.sqrt(low) if low > 0 else 0.0, rel=1e-14
    )
