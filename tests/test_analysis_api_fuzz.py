"""Every public function of the analyses and the model's strategy objects, called with
arbitrary input (numbers of any size, inf, NaN, strings, lists, None): each returns a
result whose numbers are all finite, or raises the package's own error
(:class:`carving.ParameterError`, of which the root finders' ConvergenceError is one).
Never a TypeError, a math domain error, a ZeroDivisionError, a NaN or a hang: the
searches are bounded (issue 7, sec. 5).
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import carving
from carving.analysis import balance_state as bs
from carving.analysis import critical, cycle, roots
from carving.analysis import inclination_limits as il
from carving.analysis import speed_limits as sl
from carving.model import balance, presets, setup, transitions

FUZZ = settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
FEW = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Numbers of every size and kind, and the non-numbers a caller may pass by mistake.
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.sampled_from([0.0, -0.0, 1.0, 90.0, 180.0, 1e-320, 5e-324, 1e308, -1e308]),
    st.integers(min_value=-(10**400), max_value=10**400),
)
junk = st.one_of(
    numbers,
    st.text(max_size=4),
    st.lists(st.floats(), max_size=2),
    st.none(),
    st.booleans(),
)
anything = st.one_of(numbers, junk)
params = st.builds(
    carving.ModelParameters,
    st.floats(min_value=0.01, max_value=89.99),
    st.floats(min_value=0.0, max_value=2.0),
    # K is 0 (no drag) or at least 1e-12 (ModelParameters' range)
    st.one_of(st.just(0.0), st.floats(min_value=1e-12, max_value=2.0)),
)
laws = st.builds(
    carving.BalanceLaw,
    st.floats(min_value=1.0, max_value=1e3),
    st.floats(min_value=0.0, max_value=1e3),
    st.floats(min_value=0.0, max_value=0.999),
)


def finite(x: object) -> bool:
    """True when every number inside ``x`` (tuples, lists, dicts, dataclasses, arrays) is finite."""
    if isinstance(x, bool | str | enum.Enum) or x is None:
        return True
    if isinstance(x, int | float):
        return math.isfinite(x)
    if isinstance(x, np.ndarray):
        return x.dtype.kind not in "fc" or bool(np.all(np.isfinite(x)))
    if isinstance(x, dict):
        return all(finite(v) for v in x.values())
    if isinstance(x, tuple | list):
        return all(finite(v) for v in x)
    if dataclasses.is_dataclass(x):
        return all(finite(getattr(x, f.name)) for f in dataclasses.fields(x))
    return True


def outcome(fn, *args, **kwargs) -> object:
    """Call ``fn``; the result must be finite, or the error the package's own."""
    try:
        result = fn(*args, **kwargs)
    except carving.ParameterError as err:
        text = str(err)
        assert "\n" not in text and text.startswith(err.parameter)
        return err
    assert finite(result), (fn, args, kwargs, result)
    return result


# --- ICE roots and speed limits --------------------------------------------------------------


@FUZZ
@given(a=anything, b=anything)
def test_ice_roots_and_merge_point(a, b):
    outcome(sl.ice_roots, a, b)
    outcome(sl.root_count, a, b)
    outcome(sl.merge_point, a)
    outcome(sl.root_count_map, [a, 0.5], b)


@FUZZ
@given(p=params, law=laws, speed=anything, beta=anything)
def test_speed_limits(p, law, speed, beta):
    outcome(sl.critical_traverse, p, speed, law)
    outcome(setup.lower_speed_limit, p, law, beta)
    outcome(setup.upper_speed_limit, p, law, beta)
    limits = outcome(sl.speed_limits, p, law)
    assert isinstance(limits, sl.SpeedLimits)
    outcome(limits.upper_c_speed, beta)
    outcome(limits.max_fall_line_angle_deg, speed)
    outcome(limits.to_dict)
    outcome(limits.to_dict, carving.slalom().scales(p.slope_deg))
    outcome(sl.half_circle_closing_slope_deg, law)


@FUZZ
@given(x=junk, y=anything, z=anything)
def test_speed_limit_arguments_of_the_wrong_kind(x, y, z):
    outcome(sl.speed_limits, x)
    outcome(sl.critical_traverse, x, y)
    outcome(sl.half_circle_closing_slope_deg, x)
    outcome(setup.lower_speed_limit, x, carving.BalanceLaw(), y)
    outcome(setup.upper_speed_limit, carving.ModelParameters(10.0), x, y)
    outcome(sl.vsc_over_vg_slalom, x, y, z)


# --- inclination limits ------------------------------------------------------------------------


@FUZZ
@given(s_c=anything, h=anything, m=anything, length=anything, slope=anything, g=anything)
def test_snow_limits(s_c, h, m, length, slope, g):
    snow = outcome(il.Snow, s_c, h)
    if not isinstance(snow, il.Snow):
        snow = il.race_track()
    outcome(il.penetration_limit_mm, snow)
    outcome(il.snow_shear_constant, snow, m, length, slope, g)
    outcome(il.shear_inclination_limit_deg, snow, m, length, slope, g)
    outcome(il.penetration_mm, h, snow, m, length, slope, g)
    outcome(il.snow_preset, s_c)
    outcome(il.snow_shear_constant, s_c, 70.0, 1.65, 15.0)


@FUZZ
@given(a=anything, b=anything, c=anything, exact=st.booleans())
def test_g_force_and_ski_bending(a, b, c, exact):
    outcome(il.g_force, a, b)
    outcome(il.inclination_for_g_force, a, b)
    outcome(il.sidecut_depth, a, b)
    outcome(il.ski_inclination_for_radius, a, b, c, exact=exact)
    outcome(il.ski_radius_for_inclination, a, b, c, exact=exact)
    outcome(il.ski_bending_limit, a, b, c)
    outcome(il.ski_bending_limit, 1.65, 13.0, a)
    outcome(il.ski_radius_for_inclination, a, 13.0, 1.65, exact=exact)


def test_issue_examples_of_the_inclination_limits():
    """issue 7, sec. 5: inclination_for_g_force(-inf, 3) and (95, 3) are refused."""
    for slope in (-math.inf, 95.0, 90.0, 0.0):
        with pytest.raises(carving.ParameterError, match=r"slope_deg must be .*\(0, 90\)"):
            il.inclination_for_g_force(slope, 3.0)
    assert il.inclination_for_g_force(0.5, 3.0) == pytest.approx(
        math.degrees(math.acos(math.cos(math.radians(0.5)) / 3.0)), rel=1e-15
    )


# --- balance at one instant ------------------------------------------------------------------


@FUZZ
@given(p=params, law=laws, speed=anything, beta=anything, eta=anything)
def test_balance_state(p, law, speed, beta, eta):
    outcome(bs.balance_state, p, speed, beta, law)
    outcome(bs.radius_angulation_sensitivity, p, speed, beta, eta)
    outcome(bs.lateral_stability, speed)


# --- the model's strategy objects ------------------------------------------------------------


@FUZZ
@given(x=anything, y=anything, z=anything)
def test_balance_laws_transitions_limits_and_presets(x, y, z):
    outcome(balance.BalanceLaw, x, y, z)
    outcome(balance.angulation_ratio, x)
    outcome(balance.angulation_offset, x)
    outcome(balance.angulation_offset_from_angle, x)
    outcome(balance.inside_ski_loading, x, y, z)
    outcome(balance.RootPolicy.parse, x)
    outcome(carving.Limits, x, y, z, x)
    t = outcome(transitions.Transition, x)
    t = t if isinstance(t, transitions.Transition) else transitions.Transition(10.0)
    outcome(t.restart_deg, y)
    outcome(t.check_turn_end, y)
    outcome(transitions.steered_transition, x)
    outcome(presets.run_preset, x)
    outcome(presets.skier_preset, x)
    outcome(presets.lind_sanders_downhill, x)


# --- critical slopes and asymptotic turns: the cheap, validating edges -----------------------


@FUZZ
@given(K=anything, mu=anything, end=anything, phi=anything, beta=anything)
def test_slope_search_and_analytic_estimate(K, mu, end, phi, beta):
    outcome(critical.SlopeSearch, K, mu, turn_end_deg=end)
    outcome(critical.SlopeSearch, 0.0325, 0.04, root_policy=K, balance=mu, transition=end)
    outcome(critical.critical_gradient_analytic, K, mu, inclination_deg=phi, traverse=beta)
    outcome(critical.fit_tan_alpha, [K, mu, 0.1], [phi, beta, 10.0])
    outcome(critical.fit_tan_alpha, K, mu)


def test_issue_examples_of_the_critical_search():
    """issue 7, sec. 5: SlopeSearch(..., turn_end_deg=[1.0]) and lower_speed_limit(p, law,
    '15'-like junk) raise ParameterError; upper_speed_limit(p, law, inf) too."""
    with pytest.raises(carving.ParameterError, match=r"turn_end_deg must be .*\(90, 180\)"):
        critical.SlopeSearch(0.0325, 0.04, turn_end_deg=[1.0])  # type: ignore[arg-type]
    p, law = carving.ModelParameters(15.0), carving.BalanceLaw()
    for bad in ([15.0], "fifteen", math.inf, math.nan):
        with pytest.raises(carving.ParameterError, match="beta_deg must be"):
            setup.upper_speed_limit(p, law, bad)  # type: ignore[arg-type]
        with pytest.raises(carving.ParameterError, match="beta_deg must be"):
            setup.lower_speed_limit(p, law, bad)  # type: ignore[arg-type]


@FEW
@given(tolerance=anything, grid=anything, guess=anything)
def test_asymptotic_turn_arguments(tolerance, grid, guess):
    s = carving.run_preset("15deg")
    outcome(cycle.asymptotic_turn, s, tolerance=tolerance, with_turn=False, count_turns=False)
    outcome(cycle.asymptotic_turn, s, grid=grid, with_turn=False, count_turns=False)
    outcome(cycle.asymptotic_turn, s, guess=guess, with_turn=False, count_turns=False)
    outcome(cycle.asymptotic_turn, tolerance)
    outcome(cycle.turns_to_converge, s, guess, tolerance)
    tm = cycle.TurnMap.from_setup(s)
    outcome(tm.evaluate, guess)
    outcome(tm.many, [guess, 0.5])
    outcome(cycle.fixed_points, tm, grid)


@FEW
@given(phic=anything, tol=anything, start=anything)
def test_critical_search_arguments(phic, tol, start):
    """Arguments are checked before any search starts (a bad one costs nothing)."""
    search = critical.SlopeSearch(0.0325, 0.04)
    for fn, kwargs in (
        (critical.critical_gradient, {"tol_deg": [tol]}),
        (critical.critical_slope_pure_carving, {"start_deg": [start]}),
    ):
        with pytest.raises(carving.ParameterError):
            fn(search, **kwargs)
    with pytest.raises(carving.ParameterError):
        critical.critical_gradient(search, [phic])
    outcome(critical.critical_slopes, phic)
    outcome(critical.critical_table, [phic], [0.04], 70.0, bad_option=1)
    outcome(critical.critical_table, phic, [0.04])


@pytest.mark.parametrize(
    "search",
    [
        critical.SlopeSearch(0.0325, 0.04, balance=carving.BalanceLaw(1e3)),
        critical.SlopeSearch(0.0325, 0.04, balance=carving.BalanceLaw(1.0, 1e3)),
        critical.SlopeSearch(10.0, 10.0),
        critical.SlopeSearch(0.0, 0.0, root_policy="squared"),
        critical.SlopeSearch(0.0325, 0.04, turn_end_deg=179.999, transition=carving.Transition(89)),
    ],
    ids=["eta-max", "offset-max", "K-mu-max", "no-friction-no-drag", "steering-max"],
)
def test_critical_slopes_end_at_the_edges_of_the_ranges(search):
    """The searches end, with a finite answer or None, at the extremes of every range
    (issue 7: η up to 1e308 used to hang critical_slopes; now η ≤ 1000)."""
    result = outcome(critical.critical_slopes, search)
    assert isinstance(result, critical.CriticalSlopes)


def test_eta_beyond_its_range_is_refused_by_name():
    with pytest.raises(carving.ParameterError, match=r"eta must be .*\[1, 1000\]"):
        carving.BalanceLaw(1e308)


def test_root_finders_raise_the_package_error():
    """The scipy wrappers: no sign change, a NaN inside the bracket and too few iterations
    each raise ConvergenceError (a ParameterError) naming the quantity, never a guess."""
    with pytest.raises(roots.NoRootError, match=r"^x has no bracket"):
        roots.brentq(lambda x: x * x + 1.0, -1.0, 1.0, name="x")
    with pytest.raises(roots.NoRootError, match=r"^x cannot be found"):
        roots.brentq(lambda x: math.nan if abs(x) < 0.5 else x, -1.0, 2.0, name="x")
    with pytest.raises(roots.ConvergenceError, match="did not converge in 2 iterations"):
        roots.brentq(lambda x: x**3 - 2.0, 0.0, 2.0, maxiter=2, name="x")
    assert issubclass(roots.ConvergenceError, carving.ParameterError)
    # Converged: the cube root of 2 to the tolerance asked.
    assert roots.brentq(lambda x: x**3 - 2.0, 0.0, 2.0, xtol=1e-15) == pytest.approx(
        2.0 ** (1.0 / 3.0), abs=3e-15
    )
    # The boundary of a condition: the last point where it holds, within a few ulps.
    edge = roots.bisect_boundary(lambda x: x <= math.pi, 0.0, 4.0)
    assert edge <= math.pi and math.pi - edge <= 4 * math.ulp(math.pi)
