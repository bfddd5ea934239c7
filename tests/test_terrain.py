"""Terrain whose steepness varies down the fall line (docs/terrain.md, issue 10 §1).

The checks: a constant profile through the spline path reproduces the plane; with
μ = K = 0 the energy v²/2 + g z(s) is conserved along a curved profile; the take-off agrees
with an independent integration of the same equations; the loss of balance comes before
take-off where the docs say it does; results do not depend on the profile's sampling.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import carving
from carving.analysis.spec_build import build_run
from carving.core import system, terrain
from carving.model.reasons import Termination
from carving.model.terrain import TerrainProfile, shape_profile

#: The airborne case of the gallery: a slow skier on a 30° slope, counter-inclined in the
#: Upper-C (squared root policy), meets a sharp knoll (see docs/terrain.md).
AIRBORNE = {"slope": 30, "v0": 0.45, "beta0": 35, "root": "squared", "turns": 2}
KNOLL = "knoll:height=1,length=5,at=2"


def _run(options: dict[str, object], shape: str | None = None) -> carving.RunResult:
    setup = build_run(options).setup
    if shape is not None:
        setup = setup.with_changes(terrain=shape_profile(shape, setup.parameters.slope_deg))
    return carving.simulate_run(setup)


def _normal(result: carving.RunResult, turn: carving.Turn) -> np.ndarray:
    """n = cos α + κ u cos α_ref sin²β [g] at the samples, from the profile itself."""
    st = result.setup
    assert st.terrain is not None and result.scales is not None
    r = result.scales.sidecut_radius
    here = st.terrain.at(turn.samples.y * r)
    c_ref = math.cos(math.radians(st.parameters.slope_deg))
    u = turn.samples.v**2
    return (
        np.cos(np.radians(here.slope_deg))
        + here.curvature * r * u * c_ref * np.sin(turn.samples.beta) ** 2
    )


def test_core_reads_the_parameter_layout_of_system():
    assert terrain._P_TERRAIN == system.P_TERRAIN
    assert terrain._P_COS_ALPHA == system.P_COS_ALPHA


def test_constant_profile_reproduces_the_plane():
    """Through the spline and the compiled terrain branch (not the plane shortcut), a
    profile of the run's own slope gives the plane's run to 1e-12."""
    base = build_run({"turns": 8}).setup
    plane = carving.simulate_run(base)
    prof = shape_profile("constant:total=600", base.parameters.slope_deg)
    on = carving.simulate_run(base.with_changes(terrain=prof))
    p = base.with_changes(terrain=prof).core_parameters()
    assert p[system.P_TERRAIN] == system.N_PARAMETERS  # the terrain branch is taken
    assert on.status is plane.status is Termination.COMPLETED
    for a, b in zip(plane.turns, on.turns, strict=True):
        for key in ("x", "y", "v", "R", "g_force", "t"):
            np.testing.assert_allclose(
                getattr(b.samples, key), getattr(a.samples, key), rtol=1e-12, atol=1e-12
            )
        assert b.summary.v_end == pytest.approx(a.summary.v_end, rel=1e-12, abs=1e-12)
        assert b.summary.geometric_term == pytest.approx(a.summary.geometric_term, rel=1e-6)
        assert b.slopes is not None and b.slopes.slope_at_g_max_deg == pytest.approx(15.0)


def test_energy_is_conserved_without_friction_and_drag():
    """μ = K = 0: v²/2 + g z(s) is constant along a profile that steepens and flattens
    (the compiled core on its own: a run with K = 0 has no skier to scale a profile)."""
    from carving.core import sampling
    from carving.core.turn import integrate_turn

    r_sc, slope = 13.0, 15.0
    prof = shape_profile("gradient:from=15,to=24,length=12,at=3", slope)
    c_ref = math.cos(math.radians(slope))
    start = 0.0
    for right, beta0, v0 in ((True, 54.0, 0.5), (False, 18.0, 0.4), (True, 30.0, 0.45)):
        p = system.pack_parameters(
            math.tan(math.radians(slope)), 0.0, 0.0, right_turn=right,
            physical=False, terrain=prof.core_block(r_sc, start * r_sc),
        )  # fmt: skip
        y = np.zeros(system.N_FULL)
        y[system.S_U] = v0**2
        out = integrate_turn(p, math.radians(beta0), y, math.radians(162.0), 1e-11, 1e-13,
                             math.radians(5.0), 100_000, True)  # fmt: skip
        assert out.status in (0, Termination.NO_BALANCE.code)
        grid = np.linspace(math.radians(beta0), out.beta, 301)
        table, _ = sampling.sample_turn(out.nodes_beta, out.nodes_y, out.dense, p, grid)
        u = table[:, sampling.C_U]
        z = prof.at((start + table[:, sampling.C_Y]) * r_sc).elevation / (r_sc * c_ref)
        energy = 0.5 * u + z  # v²/2 + g z in units of V_sc² = g R_sc cos α_ref
        assert np.ptp(energy) < 1e-9 * np.max(u)
        start += float(out.y[system.S_Y])
    # The slope really changed under the turns.
    assert prof.at(start * r_sc).slope_deg - slope > 5.0


def test_take_off_agrees_with_an_independent_integration():
    """The take-off on a knoll, against scipy's solve_ivp of the same equations written
    in the horizontal distance X with the knoll's closed-form shape."""
    from scipy.integrate import solve_ivp

    res = _run(AIRBORNE, KNOLL)
    assert res.status is Termination.AIRBORNE
    up = res.takeoff
    assert up is not None
    st, sc = res.setup, res.scales
    assert sc is not None
    p = st.parameters
    r_sc = sc.sidecut_radius
    c_ref = math.cos(math.radians(p.slope_deg))
    t0 = math.tan(math.radians(p.slope_deg))
    height, length, centre = 1.0, 5.0, 2.0

    def shape(x: float) -> tuple[float, float]:
        """z'(X), z''(X) of z = −X tan α₀ + H (1 − τ²)³, τ = 2(X − X₀)/L."""
        tau = 2.0 * (x - centre) / length
        if abs(tau) >= 1.0:
            return -t0, 0.0
        w = 1.0 - tau * tau
        dtau = 2.0 / length
        return (
            -t0 - 6.0 * height * tau * w * w * dtau,
            height * (24.0 * tau * tau * w - 6.0 * w * w) * dtau**2,
        )

    def local(beta: float, w: np.ndarray) -> tuple[float, float, float, float]:
        u, x = w
        z1, z2 = shape(x)
        alpha = math.atan(-z1)
        kappa = z2 * math.cos(alpha) ** 3 * r_sc  # κ = −dα/ds [1/R_sc]
        n = math.cos(alpha) + kappa * u * c_ref * math.sin(beta) ** 2
        a = u * c_ref / n
        b = -math.cos(beta) * math.sin(alpha) / n
        # The branch the squared policy follows, textbook form ξ = (ab + √D)/(1 − a²).
        xi = (a * b + math.sqrt(1.0 + b * b - a * a)) / (1.0 - a * a)
        return alpha, n, a * xi + b, 1.0 / xi

    def rhs(beta: float, w: np.ndarray) -> list[float]:
        alpha, n, tan_phi, R = local(beta, w)
        friction = p.friction * n / c_ref * R * math.sqrt(1.0 + tan_phi**2)
        du = 2.0 * (
            R * math.sin(beta) * math.sin(alpha) / c_ref - friction - p.sidecut_parameter * w[0] * R
        )
        return [du, r_sc * R * math.sin(beta) * math.cos(alpha)]

    def airborne(beta: float, w: np.ndarray) -> float:
        return local(beta, w)[1]

    airborne.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs,
        (math.radians(st.initial_traverse_deg), math.radians(170.0)),
        [st.initial_speed**2, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
        events=airborne,
    )
    assert sol.t_events[0].size == 1
    beta_ref = math.degrees(sol.t_events[0][0])
    u_ref, x_ref = sol.y_events[0][0]
    # To the core's grid of α(s) (0.02 m; its convergence is in model/terrain.py).
    assert up.beta_deg == pytest.approx(beta_ref, abs=1e-4)
    assert up.v == pytest.approx(math.sqrt(u_ref), rel=1e-6)
    assert up.horizontal_m == pytest.approx(x_ref, abs=2e-5)
    # Over the crest: the profile is convex there (κ < 0).
    assert st.terrain is not None and st.terrain.at(up.s_m).curvature < -0.3


def test_airborne_bound_both_sides():
    """Where n reaches zero the turn ends airborne with n = 0 there; a lower knoll keeps
    n > 0 all through the same turn."""
    res = _run(AIRBORNE, KNOLL)
    turn = res.turns[-1]
    assert turn.reason is Termination.AIRBORNE
    n = _normal(res, turn)
    assert abs(n[-1]) < 1e-7 and np.all(n[:-1] > 0.0)
    low = _run(AIRBORNE, "knoll:height=0.3,length=5,at=2")
    assert low.status is not Termination.AIRBORNE
    first = low.turns[0]
    assert first.summary.beta_end_deg > turn.summary.beta_end_deg
    assert np.min(_normal(low, first)) > 0.0


def test_balance_is_lost_before_take_off_above_the_lower_limit():
    """Stacked skier, physical policy, over a crest: the upper speed limit a'² = 1 +
    min(b', 0)² with a' = u cos α_ref / n and b' = −cos β sin α / n ends the turn where
    n = sqrt(u² cos²α_ref − min(−cos β sin α, 0)²) > 0, before any take-off
    (docs/terrain.md)."""
    res = _run({"turns": 8}, "knoll:height=1,length=8,at=38")
    assert res.status is Termination.NO_BALANCE
    turn = res.turns[-1]
    assert turn.samples.y[-1] * res.setup.skier.sidecut_radius > 30.0  # on the knoll
    n_end = _normal(res, turn)[-1]
    c_ref = math.cos(math.radians(res.setup.parameters.slope_deg))
    u = turn.summary.v_end**2
    alpha = math.radians(turn.slopes.slope_end_deg)
    m = min(-math.cos(turn.samples.beta[-1]) * math.sin(alpha), 0.0)
    assert n_end > 0.1
    assert n_end == pytest.approx(math.sqrt((u * c_ref) ** 2 - m * m), rel=1e-9)


def test_results_do_not_depend_on_the_profile_sampling(tmp_path):
    """The same shape written at two densities: the runs agree to the smoothing."""
    from carving.io.terrain_files import read_terrain

    def z(x: np.ndarray) -> np.ndarray:  # a compression: the slope flattens from 15° to 12°
        w = (x - 50.0) / 10.0
        return -np.tan(np.radians(15.0)) * x + 0.3 * (np.log(np.cosh(w)) + w)

    runs = []
    for step in (0.5, 2.0):
        x = np.arange(0.0, 200.0 + step / 2, step)
        path = tmp_path / f"p{step}.csv"
        path.write_text(
            "distance_m,elevation_m\n"
            + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(x, z(x), strict=True))
        )
        prof = read_terrain(path)
        setup = build_run({"turns": 6}).setup.with_changes(terrain=prof)
        runs.append(carving.simulate_run(setup))
    a, b = runs
    assert a.status is b.status
    assert a.status is Termination.COMPLETED and len(a.turns) == len(b.turns) == 6
    for ta, tb in zip(a.turns, b.turns, strict=True):
        assert tb.summary.v_end == pytest.approx(ta.summary.v_end, rel=1e-4)
        assert tb.summary.dy == pytest.approx(ta.summary.dy, rel=1e-4)


def test_end_of_terrain_ends_the_run():
    res = _run({"turns": 20}, "constant:total=20")
    assert res.status is Termination.END_OF_TERRAIN
    last = res.turns[-1]
    assert last.samples.y[-1] * 13.0 == pytest.approx(res.setup.terrain.length, abs=1e-6)


def test_flight_lands_where_a_closed_form_says():
    """No drag, a flat surface 2 m below a horizontal take-off: t = √(2h/g), v_n = √(2gh),
    the equivalent fall height is h."""
    from carving.core.flight import FlightStart, fly

    g, h = 9.81, 2.0
    end = fly(FlightStart((0.0, 0.0, h), (5.0, 1.0, 0.0)), lambda _x: 0.0, 1e3, g, math.inf)
    assert end.landed
    assert end.time == pytest.approx(math.sqrt(2 * h / g), rel=1e-9)
    assert end.position[0] == pytest.approx(5.0 * end.time, rel=1e-9)
    assert -end.velocity[2] == pytest.approx(math.sqrt(2 * g * h), rel=1e-9)


def test_flight_after_the_knoll():
    res = _run({**AIRBORNE, "flight": True, "terrain": KNOLL})
    up, down = res.takeoff, res.landing
    assert up is not None and down is not None and down.landed
    assert down.s_m > up.s_m and down.time_s > 0.0
    assert down.fall_height_m == pytest.approx(
        down.normal_speed_ms**2 / (2.0 * res.scales.gravity), rel=1e-12
    )
    d = res.to_dict()
    assert d["takeoff"]["turn"] == 1 and d["landing"]["landed"] is True
    assert res.columns()["slope_deg"].size == sum(len(t.samples) for t in res.turns)


def test_profile_validation():
    with pytest.raises(carving.ParameterError, match="increase strictly"):
        TerrainProfile((0.0, 1.0, 1.0, 2.0, 3.0), (0.0, -1.0, -2.0, -3.0, -4.0))
    with pytest.raises(carving.ParameterError, match="points"):
        TerrainProfile((0.0, 1.0), (0.0, -1.0))
    with pytest.raises(carving.ParameterError, match="less steep than 75"):
        TerrainProfile((0.0, 1.0, 2.0, 3.0, 4.0), (0.0, -5.0, -10.0, -15.0, -20.0))
    with pytest.raises(carving.ParameterError, match="knoll: height must be in"):
        shape_profile("knoll:height=-1", 15.0)
    with pytest.raises(carving.ParameterError, match="takes"):
        shape_profile("gradient:slope=3", 15.0)
    with pytest.raises(carving.ParameterError, match="must be a number"):
        shape_profile("constant:abc", 15.0)


def test_batch_core_refuses_a_terrain():
    from carving.analysis.cycle import TurnMap

    setup = build_run({"terrain": "knoll"}).setup
    with pytest.raises(carving.ParameterError, match="plane slope only"):
        TurnMap.from_setup(setup)


def test_gallery_figures_show_the_profile_and_the_take_off():
    from carving.figures import terrain_airborne, terrain_gradient

    air = terrain_airborne()
    assert air.data["end_reason"] == "airborne"
    assert air.data["takeoff"]["turn"] == 1 and air.data["landing"]["landed"] is True
    labels = [ax.get_xlabel() for ax in air.figure.axes] + [
        ax.get_ylabel() for ax in air.figure.axes
    ]
    assert all("[" in text for text in labels if text)  # units on every axis
    grad = terrain_gradient()
    assert grad.data["slope_end_deg"] == pytest.approx(8.0, abs=1e-6)
