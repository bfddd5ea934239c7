"""The closure of the model (``carving.core.closure``) against mpmath at 50 digits.

The balance laws of the paper (ICE, eq. DICE; angulation, eqs. ang-1 and ang-2) are all
``sqrt(ξ² − 1) = a'ξ + b'`` with ``a' = η a``, ``b' = η b + A``, ``ξ = 1/R`` (docs/model.md,
"The closure").
The references here solve that equation afresh in 50-digit arithmetic from the exact binary
values of ``a'`` and ``b'``: both roots of the squared quadratic, keeping those that solve the
unsquared equation (``ξ ≥ 1`` and ``a'ξ + b' ≥ 0``), and the one with the larger R.

Accuracy is judged against the conditioning of the problem: where R depends sensitively on
``a'`` and ``b'`` (near the double root of eq. xi-dissapear, or near ``a' = 1`` where
``R → 0``) no float64 algorithm can be accurate to 1e-13 relative, so the bound there is
a small multiple of ``eps · (1 + cond)``, ``cond`` the relative condition number of R.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from carving.core.closure import (
    balance_radius,
    effective_coefficients,
    lower_margin,
    radius,
    squared_roots,
    upper_margin,
)

EPS = 2.0**-52
MPF = mpmath.mpf
#: Slack for the 50-digit reference's own rounding when testing ξ ≥ 1 and a'ξ + b' ≥ 0.
MP_SLACK = MPF("1e-40")


@pytest.fixture(autouse=True, scope="module")
def _fifty_digits():
    """Run every test of this module with mpmath at 50 significant digits."""
    old = mpmath.mp.dps
    mpmath.mp.dps = 50
    yield
    mpmath.mp.dps = old


# --- 50-digit references -------------------------------------------------------------------------


def mp_squared_roots(ap: float, bp: float) -> list:
    """All real roots ξ of ``(1 − a'²)ξ² − 2a'b'ξ − (1 + b'²) = 0``, ascending."""
    a, b = MPF(ap), MPF(bp)
    d = 1 + b * b - a * a
    if d < 0:
        return []
    if a == 1:  # the quadratic degenerates to a linear equation
        return [] if b == 0 else [-(1 + b * b) / (2 * b)]
    s = mpmath.sqrt(d)
    c = 1 - a * a
    return sorted({(a * b + s) / c, (a * b - s) / c})


def mp_solves_unsquared(ap: float, bp: float, xi) -> bool:
    """True when ξ solves ``sqrt(ξ² − 1) = a'ξ + b'`` (not only its square)."""
    return xi >= 1 - MP_SLACK and MPF(ap) * xi + MPF(bp) >= -MP_SLACK


def mp_valid_roots(ap: float, bp: float) -> list:
    """Roots of the unsquared equation, ascending in ξ."""
    return [x for x in mp_squared_roots(ap, bp) if mp_solves_unsquared(ap, bp, x)]


def mp_radius(ap: float, bp: float):
    """R = 1/ξ of the valid root with the larger R (the root the run follows)."""
    valid = mp_valid_roots(ap, bp)
    assert valid, f"no balance at a' = {ap!r}, b' = {bp!r}"
    return 1 / valid[0]


def mp_condition(ap: float, bp: float, xi):
    """Relative condition number of R(a', b') at the root ξ (implicit differentiation).

    With ``F = sqrt(ξ² − 1) − a'ξ − b'``: ``∂ξ/∂a' = ξ/F_ξ`` and ``∂ξ/∂b' = 1/F_ξ``, so
    ``cond = (|a'| + |b'|/ξ) / |F_ξ|``; zero at ξ = 1 where ``F_ξ`` is infinite.
    """
    a, b = MPF(ap), MPF(bp)
    if xi <= 1:
        return MPF(0)
    return (abs(a) + abs(b) / xi) / abs(mp_dF(ap, xi))


def mp_dF(ap: float, xi):
    """``∂F/∂ξ = ξ/sqrt(ξ² − 1) − a'``, written without cancellation for a' ≈ 1, ξ ≫ 1:
    ``[1/(ξ + sqrt(ξ² − 1)) + (1 − a') sqrt(ξ² − 1)] / sqrt(ξ² − 1)``."""
    t = mpmath.sqrt(xi * xi - 1)
    return (1 / (xi + t) + (1 - MPF(ap)) * t) / t


def mp_quadratic_condition(ap: float, bp: float, xi):
    """Relative condition number of a root ξ of the squared quadratic Q(ξ; a', b') = 0."""
    a, b = MPF(ap), MPF(bp)
    q_xi = 2 * (1 - a * a) * xi - 2 * a * b
    q_a = -2 * a * xi * xi - 2 * b * xi
    q_b = -2 * a * xi + 2 * b
    return (abs(a * q_a) + abs(b * q_b)) / abs(xi * q_xi)


def feasible(ap: float, bp: float) -> bool:
    """Both margins hold: the followed root is a balance (docs/model.md, "The root and its
    margins")."""
    return lower_margin(ap, bp) >= 0.0 and upper_margin(ap, bp) > 0.0


def radius_error_bound(ap: float, bp: float, R_ref) -> float:
    """Allowed |R − R_ref|: 1e-13 relative where well conditioned, 32 eps (1 + cond) beyond."""
    cond = float(mp_condition(ap, bp, 1 / R_ref))
    return max(1e-13, 32.0 * EPS * (1.0 + cond)) * float(R_ref)


def textbook_radius(ap: float, bp: float) -> float:
    """1/ξ from the textbook root ``ξ = (a'b' + sqrt D)/(1 − a'²)`` in float64 (0/0 at a' = 1)."""
    with np.errstate(all="ignore"):
        d = np.float64(1.0 + bp * bp - ap * ap)
        xi = (np.float64(ap * bp) + np.sqrt(d)) / np.float64(1.0 - ap * ap)
        return float(np.float64(1.0) / xi)


# --- samples -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def physical_samples() -> list[tuple[float, float]]:
    """(a', b') from random speed, traverse angle, slope, η and A, where both margins hold."""
    rng = np.random.default_rng(20180)
    n = 3000
    v = rng.uniform(0.05, 1.5, n)
    beta = rng.uniform(0.0, math.pi, n)
    tan_alpha = np.tan(np.radians(rng.uniform(1.0, 50.0, n)))
    eta = np.where(rng.random(n) < 0.5, 1.0, rng.uniform(1.0, 3.0, n))
    offset = np.where(rng.random(n) < 0.5, 0.0, rng.uniform(0.0, 1.0, n))
    out = []
    for i in range(n):
        ap, bp = effective_coefficients(
            v[i] ** 2, math.cos(beta[i]), tan_alpha[i], eta[i], offset[i], 0.0
        )
        if feasible(ap, bp):
            out.append((ap, bp))
    assert len(out) > 1000
    return out


@pytest.fixture(scope="module")
def two_root_samples() -> list[tuple[float, float]]:
    """(a', b') in the two-root region a' > 1, −a' < b' < b_c (figure 7, cyan)."""
    rng = np.random.default_rng(7)
    out = []
    for _ in range(500):
        ap = float(rng.uniform(1.001, 4.0))
        bc = -math.sqrt(ap * ap - 1.0)
        bp = float(-ap + rng.uniform(1e-6, 1.0 - 1e-6) * (bc + ap))
        out.append((ap, bp))
    return out


# --- (a) residual of the unsquared equation ------------------------------------------------------


def test_residual_of_balance_equation_is_tiny(physical_samples, two_root_samples):
    """sqrt(ξ² − 1) = a'ξ + b' (eq. s2 with a', b') holds at ξ = 1/radius(a', b').

    The residual is measured in 50 digits against the size of its terms plus its
    sensitivity ``ξ |∂F/∂ξ|`` to the last bit of R (which is large near ξ = 1).
    """
    worst = 0.0
    for ap, bp in physical_samples + two_root_samples:
        R = radius(ap, bp)
        assert 0.0 < R <= 1.0, (ap, bp, R)
        xi = 1 / MPF(R)
        a, b = MPF(ap), MPF(bp)
        tan_psi = mpmath.sqrt(xi * xi - 1)
        res = tan_psi - a * xi - b
        scale = abs(a * xi) + abs(b) + tan_psi
        sens = xi * abs(mp_dF(ap, xi)) if tan_psi > 0 else mpmath.inf
        ratio = float(abs(res) / (EPS * (scale + sens)))
        worst = max(worst, ratio)
        assert ratio <= 8.0, (ap, bp, R, float(res))
    assert worst > 0.0  # the check saw real rounding, not identically zero residuals


# --- (b) agreement with a 50-digit solve ---------------------------------------------------------


def test_radius_matches_mpmath_solve(physical_samples, two_root_samples):
    """radius(a', b') is the 50-digit root with the larger R to ~1e-13 relative."""
    well_conditioned = 0
    for ap, bp in physical_samples + two_root_samples:
        R_ref = mp_radius(ap, bp)
        err = abs(MPF(radius(ap, bp)) - R_ref)
        assert err <= radius_error_bound(ap, bp, R_ref), (ap, bp, float(R_ref), float(err))
        if float(mp_condition(ap, bp, 1 / R_ref)) < 100.0:
            well_conditioned += 1
            assert err <= 1e-13 * R_ref, (ap, bp)
    assert well_conditioned > 0.8 * len(physical_samples)


@settings(max_examples=300)
@given(
    ap=st.floats(min_value=0.0, max_value=4.0, allow_nan=False),
    bp=st.floats(min_value=-4.0, max_value=4.0, allow_nan=False),
)
def test_radius_matches_mpmath_solve_hypothesis(ap, bp):
    """The same comparison on (a', b') chosen by hypothesis, boundaries included."""
    assume(feasible(ap, bp))
    R_ref = mp_radius(ap, bp)
    err = abs(MPF(radius(ap, bp)) - R_ref)
    assert err <= radius_error_bound(ap, bp, R_ref)


# --- (c) continuity through a' = 1 ---------------------------------------------------------------


@pytest.mark.parametrize("bp", [-0.95, -0.7, -0.2])
def test_branch_continuous_through_a_equal_one_upper_c(bp):
    """For b' < 0 the followed root is smooth through a' = 1, where the textbook form
    (a'b' + sqrt D)/(1 − a'²) is 0/0 (docs/model.md, "The root and its margins"); the code
    stays accurate there.

    At a' = 1 exactly the squared equation is linear, ξ = −(1 + b'²)/(2b').
    """
    exact = -2.0 * bp / (1.0 + bp * bp)
    assert not math.isclose(textbook_radius(1.0, bp), exact, rel_tol=1e-3)  # nan, 0 or inf
    offsets = np.concatenate([-np.logspace(-2, -16, 60), [0.0], np.logspace(-16, -2, 60)])
    aps = 1.0 + offsets
    Rs = np.array([radius(float(a), bp) for a in aps])
    for a, R in zip(aps, Rs, strict=True):
        a = float(a)
        assert feasible(a, bp)
        R_ref = mp_radius(a, bp)
        assert abs(MPF(R) - R_ref) <= 1e-13 * R_ref, (a, bp, R, float(R_ref))
    assert radius(1.0, bp) == pytest.approx(exact, rel=1e-15)
    # No jump: the steps of R are bounded by the slope |dR/da'| at a' = 1 times the step in a'.
    slope = abs(mpmath.diff(lambda a: 1 / mp_followed_xi(a, bp), MPF(1)))
    jumps = np.abs(np.diff(Rs))
    allowed = 2.0 * float(slope) * np.abs(np.diff(aps)) + 4.0 * EPS
    assert np.all(jumps <= allowed)


def mp_followed_xi(a, bp: float):
    """ξ of the followed root for an mpmath a' (smooth in a' across 1 for b' < 0)."""
    b = MPF(bp)
    s = mpmath.sqrt(1 + b * b - a * a)
    return (1 + b * b) / (s - a * b)


@pytest.mark.parametrize("bp", [0.0, 1e-3, 0.2, 0.7, 1.3])
def test_branch_continuous_through_a_equal_one_lower_c(bp):
    """For b' ≥ 0 (Lower-C) R → 0 continuously as a' → 1 (sec. interpretation: "the turn
    becomes very tight, formally R → 0"), and the extension beyond is ≤ 0, with no jump."""
    below = 1.0 - np.logspace(-2, -15, 80)
    Rs = np.array([radius(float(a), bp) for a in below])
    assert np.all(Rs > 0.0)
    assert np.all(np.diff(Rs) < 0.0)  # R decreases monotonically towards the limit
    for a, R in zip(below, Rs, strict=True):
        R_ref = mp_radius(float(a), bp)
        assert abs(MPF(R) - R_ref) <= radius_error_bound(float(a), bp, R_ref)
    # At a' = 1 the true R is 0; |dR/da'| ≈ 1/b' there, so rounding of a' alone allows eps/b'.
    tol = 4.0 * EPS * (1.0 + (1.0 / bp if bp > 0.0 else 0.0))
    assert abs(radius(1.0, bp)) <= tol
    above = 1.0 + np.logspace(-15, -2, 80)
    assert all(radius(float(a), bp) <= tol for a in above)
    # Continuity at a' = 1: the values on either side approach the same limit, zero.
    assert abs(radius(1.0 - 1e-15, bp)) < 1e-7
    assert abs(radius(1.0 + 1e-15, bp)) < 1e-7


def test_fall_line_radius_is_sqrt_one_minus_a_squared():
    """At the fall line b = 0 (sec. interpretation): ξ = 1/sqrt(1 − a²) → ∞ as a → 1."""
    for a in np.concatenate([np.linspace(0.0, 0.99, 100), 1.0 - np.logspace(-3, -12, 10)]):
        a = float(a)
        ref = mpmath.sqrt(1 - MPF(a) ** 2)
        assert abs(MPF(radius(a, 0.0)) - ref) <= radius_error_bound(a, 0.0, ref)


# --- (d) feasibility boundaries ------------------------------------------------------------------


@pytest.mark.parametrize("ap", [1.05, 1.2, 1.5, 2.0, 3.0, 5.0])
def test_upper_margin_vanishes_at_b_critical(ap):
    """For a' > 1 the upper margin changes sign at b' = b_c = −sqrt(a'² − 1)
    (eq. b-dissapear), where the two roots merge into ξ_c = a'/sqrt(a'² − 1)
    (eq. xi-dissapear)."""
    bc_mp = -mpmath.sqrt(MPF(ap) ** 2 - 1)
    bc = float(bc_mp)
    assert abs(upper_margin(ap, bc)) <= 8.0 * EPS * ap * ap
    delta = 1e-9 * abs(bc)
    assert upper_margin(ap, bc - delta) > 0.0  # b' < b_c: two roots, balance exists
    assert upper_margin(ap, bc + delta) < 0.0  # b' > b_c: no balance
    # The sign change, found by bisection in float64, is at b_c to rounding.
    lo, hi = bc - 0.1, bc + 0.1
    assert upper_margin(ap, lo) > 0.0 > upper_margin(ap, hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if upper_margin(ap, mid) > 0.0:
            lo = mid
        else:
            hi = mid
    assert abs(lo - bc) <= 1e-14 * ap * ap / abs(bc)
    # At the double root R = 1/ξ_c; R has a square-root singularity in b' there,
    # so only ~sqrt(eps) accuracy is possible with b' rounded to float.
    xi_c = MPF(ap) / mpmath.sqrt(MPF(ap) ** 2 - 1)
    assert float(abs(radius(ap, bc) * xi_c - 1)) < 1e-6
    # Just inside, both roots straddle ξ_c, and their mean a'b'/(1 − a'²) tends to ξ_c.
    bp = bc - 1e-10 * abs(bc)
    xi_f, xi_o = squared_roots(ap, bp)
    assert xi_f < float(xi_c) < xi_o
    assert float(abs(xi_f / xi_c - 1)) < 1e-4
    assert float(abs(xi_o / xi_c - 1)) < 1e-4
    mean_ref = MPF(ap) * MPF(bp) / (1 - MPF(ap) ** 2)
    assert float(abs((MPF(xi_f) + MPF(xi_o)) / 2 / mean_ref - 1)) < 1e-9
    assert float(abs(mean_ref / xi_c - 1)) < 1e-9


@pytest.mark.parametrize("bp", [0.0, 0.05, 0.5, 1.0, 2.0])
def test_upper_margin_vanishes_at_a_equal_one_in_lower_c(bp):
    """For b' ≥ 0 the upper margin is 1 − a'²: zero exactly at a' = 1 (eq. cc1d, v = V_sc),
    positive below and negative above, and R → 0 on approach."""
    assert upper_margin(1.0, bp) == 0.0
    for d in np.logspace(-15, -1, 15):
        assert upper_margin(1.0 - d, bp) > 0.0
        assert upper_margin(1.0 + d, bp) < 0.0
    Rs = [radius(1.0 - d, bp) for d in np.logspace(-1, -14, 14)]
    assert all(r > 0.0 for r in Rs)
    assert Rs[-1] < 1e-6
    assert np.all(np.diff(Rs) < 0.0)


def test_lower_margin_zero_gives_unit_radius():
    """On the lower limit a' + b' = 0 (eq. s3) the root is ξ = 1: R = 1 exactly, flat skis."""
    rng = np.random.default_rng(3)
    aps = np.concatenate([rng.uniform(0.0, 5.0, 2000), [0.0, 0.3, 0.5, 1.0, 1.5, 2.0]])
    for ap in aps:
        ap = float(ap)
        assert lower_margin(ap, -ap) == 0.0
        assert radius(ap, -ap) == 1.0, ap


@pytest.mark.parametrize("ap", [0.1, 0.5, 0.9, 0.999])
def test_below_lower_limit_followed_root_is_counter_inclined(ap):
    """For a' < 1 and a' + b' < 0 (below eq. s3) the followed root solves only the squared
    equation: a'ξ + b' < 0, the skier counter-inclined (docs/ambiguities.md, "The root policy")."""
    for m in (1e-6, 1e-3, 0.1, 0.5):
        bp = -ap - m
        assert lower_margin(ap, bp) < 0.0
        xi = 1 / MPF(radius(ap, bp))
        assert MPF(ap) * xi + MPF(bp) < 0
        assert mp_valid_roots(ap, bp) == []  # no balance at all (sec. "The case a < 1")


@pytest.mark.parametrize("ap", [1.1, 1.5, 3.0])
def test_above_upper_speed_below_lower_limit_only_other_root_balances(ap):
    """For a' > 1 and a' + b' < 0 the paper finds one and only one root (sec. lover-c-limit);
    it is the *other* root of the quadratic, the followed branch being counter-inclined
    there, which is why the lower margin ends a turn even above V_sc."""
    for m in (1e-6, 1e-2, 0.5):
        bp = -ap - m
        valid = mp_valid_roots(ap, bp)
        assert len(valid) == 1
        xi_f, xi_o = squared_roots(ap, bp)
        assert float(abs(MPF(xi_o) / valid[0] - 1)) < 1e-12
        assert MPF(ap) * MPF(xi_f) + MPF(bp) < 0


# --- (e) both roots of the squared equation ------------------------------------------------------


def test_squared_roots_are_the_roots_of_the_quadratic(physical_samples, two_root_samples):
    """squared_roots returns both roots of (1 − a'²)ξ² − 2a'b'ξ − (1 + b'²) = 0, the
    followed one first (= 1/radius)."""
    for ap, bp in physical_samples + two_root_samples:
        xi_f, xi_o = squared_roots(ap, bp)
        roots = mp_squared_roots(ap, bp)
        assert len(roots) == 2
        ref_f = 1 / mp_radius(ap, bp)
        ref_o = roots[1] if abs(roots[0] - ref_f) < abs(roots[1] - ref_f) else roots[0]
        assert ref_o != ref_f
        for xi, ref in ((xi_f, ref_f), (xi_o, ref_o)):
            cond = float(mp_quadratic_condition(ap, bp, ref))
            rel = float(abs(MPF(xi) / ref - 1))
            assert rel <= max(1e-13, 32 * EPS * (1 + cond)), (ap, bp, xi, float(ref))
        assert xi_f * radius(ap, bp) == pytest.approx(1.0, rel=4 * EPS)


def test_both_roots_balance_in_two_root_region(two_root_samples):
    """For a' > 1 and −a' < b' < b_c both roots solve the unsquared equation (figure 7, cyan);
    the followed root is the one with the larger R."""
    for ap, bp in two_root_samples:
        xi_f, xi_o = squared_roots(ap, bp)
        assert 1.0 <= xi_f < xi_o
        valid = mp_valid_roots(ap, bp)
        assert len(valid) == 2
        a, b = MPF(ap), MPF(bp)
        for xi, ref in ((xi_f, valid[0]), (xi_o, valid[1])):
            x = MPF(xi)
            assert a * x + b > 0  # the skier inclined into the turn, tan Φ > 0
            res = mpmath.sqrt(x * x - 1) - a * x - b
            sens = x * abs(mp_dF(ap, x))
            cond = mp_condition(ap, bp, ref)
            assert abs(res) <= 64 * EPS * (a * x + abs(b) + sens * (1 + cond))


def test_squared_roots_outside_two_root_region():
    """At most one root balances elsewhere; NaN without real roots; ∞ at a' = 1, b' < 0."""
    # a' < 1: the other root is negative, only the followed one can balance.
    for ap, bp in [(0.5, -0.3), (0.5, 0.4), (0.9, 2.0), (0.2, -0.1)]:
        xi_f, xi_o = squared_roots(ap, bp)
        assert xi_o < 0.0 < 1.0 <= xi_f
        assert len(mp_valid_roots(ap, bp)) == 1
    # D < 0: no real roots.
    for ap, bp in [(2.0, -1.0), (1.5, 0.5), (3.0, 0.0)]:
        assert 1.0 + bp * bp - ap * ap < 0.0
        xi_f, xi_o = squared_roots(ap, bp)
        assert math.isnan(xi_f) and math.isnan(xi_o)
        assert mp_squared_roots(ap, bp) == []
    # a' = 1, b' < 0: the quadratic is linear, its second root is at infinity.
    xi_f, xi_o = squared_roots(1.0, -0.5)
    assert xi_o == math.inf
    assert xi_f == pytest.approx((1 + 0.25) / 1.0, rel=1e-15)


# --- (f) array version ---------------------------------------------------------------------------


def test_balance_radius_equals_radius_elementwise():
    """balance_radius equals the scalar radius element by element."""
    rng = np.random.default_rng(11)
    v = rng.uniform(0.0, 1.4, (40, 25))
    beta = rng.uniform(0.0, 2.0 * math.pi, (40, 25))
    for tan_alpha, eta, offset in [(math.tan(math.radians(15.0)), 1.0, 0.0), (0.7, 1.5, 0.3)]:
        out = balance_radius(v, beta, tan_alpha, eta, offset)
        assert out.shape == v.shape
        ap = eta * np.square(v)
        bp = eta * (-np.cos(beta) * tan_alpha) + offset
        expected = np.array(
            [radius(float(a), float(b)) for a, b in zip(ap.ravel(), bp.ravel(), strict=True)]
        )
        np.testing.assert_allclose(out.ravel(), expected, rtol=1e-13, atol=1e-15)
        # and exactly the scalar path (the same formula, element by element)
        scalar = np.array(
            [
                radius(
                    *effective_coefficients(
                        float(x) * float(x), math.cos(float(y)), tan_alpha, eta, offset, 0.0
                    )
                )
                for x, y in zip(v.ravel(), beta.ravel(), strict=True)
            ]
        )
        np.testing.assert_array_equal(out.ravel(), scalar)
    # Scalars broadcast to a 0-d array; broadcasting follows numpy.
    beta0 = 0.3 * math.pi
    r0 = balance_radius(0.57, beta0, math.tan(math.radians(15.0)))
    assert r0.shape == ()
    ap, bp = effective_coefficients(
        0.57 * 0.57, math.cos(beta0), math.tan(math.radians(15.0)), 1.0, 0.0, 0.0
    )
    assert float(r0) == pytest.approx(radius(ap, bp), rel=1e-15)
    row = balance_radius(np.array([0.3, 0.6, 0.9]), np.array([[0.5], [1.5]]), 0.3)
    assert row.shape == (2, 3)
