"""Every published number of the paper the project reproduces, beside what the code computes.

Each :class:`PublishedValue` names the number, the paper's section, the value
printed there, a function that computes it from the model now, and a
tolerance that reflects how the paper states it ("≈ 0.75" read off a figure is
not "0.737" from a formula).  Where the paper's own arithmetic differs from its
equations, the entry says why in ``note`` and carries a ``check`` that
reproduces the paper's number from the paper's arithmetic, so the explanation
itself is tested.  The regression tests (``tests/test_paper.py``) and the
documentation's validation page are both generated from :data:`PUBLISHED`.

Runs use μ = 0.04, K = 0.0325, β_ini = 0.3π, β_fin = 0.9π unless stated
(docs/published-results.md).  Withheld results (α_c,t for SL/GS/DH and the coefficients of
eqs. cr-angle-SL, cr-angle-DH) are listed in :data:`WITHHELD` with what the
code computes, and no paper value.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

from carving.analysis.critical import SlopeSearch, critical_gradient, critical_slope_pure_carving
from carving.analysis.cycle import AsymptoticTurn, asymptotic_turn
from carving.analysis.inclination_limits import (
    g_force,
    penetration_limit_mm,
    race_track,
    shear_inclination_limit_deg,
    ski_bending_limit,
    sledge_study,
)
from carving.analysis.speed_limits import vsc_over_vg_slalom
from carving.model.balance import RootPolicy
from carving.model.parameters import ModelParameters, SkierSki
from carving.model.presets import lind_sanders_downhill, run_preset
from carving.model.results import RunResult
from carving.model.simulate import simulate_run
from carving.model.transitions import Transition


@dataclass(frozen=True)
class PublishedValue:
    """One published number and how the code reproduces it.

    Attributes
    ----------
    key : str
        Short identifier (used as the test id).
    section : str
        The paper's section (its ``\\label``) or equation where the number appears.
    description : str
        What the number is.
    paper : float
        The value printed in the paper.
    compute : callable
        Computes the value from the model.
    tolerance : float
        Largest accepted difference.
    relative : bool
        Whether ``tolerance`` is relative to ``paper``.
    unit : str
        Unit of the value.
    note : str
        How the paper states it, or why it differs.
    check : callable or None
        For a number the paper gets by its own arithmetic: reproduces the printed
        value from that arithmetic (to the rounding of the print, 5 %).
    """

    key: str
    section: str
    description: str
    paper: float
    compute: Callable[[], float]
    tolerance: float
    relative: bool = False
    unit: str = ""
    note: str = ""
    check: Callable[[], float] | None = None

    def computed(self) -> float:
        """The value the code computes now."""
        return float(self.compute())

    def difference(self) -> float:
        """Computed minus paper (relative to paper when ``relative``)."""
        d = self.computed() - self.paper
        return d / abs(self.paper) if self.relative else d

    def passes(self) -> bool:
        """True when the computed value is within the tolerance of the paper's."""
        return abs(self.difference()) <= self.tolerance

    def tolerance_text(self) -> str:
        """The tolerance as text, e.g. ``±0.02`` or ``±5 %``."""
        if self.relative:
            return f"±{100 * self.tolerance:g} %"
        return f"±{self.tolerance:g}" + (f" {self.unit}" if self.unit else "")


@dataclass(frozen=True)
class PublishedClaim:
    """A statement of the paper without a number, and the evidence the code gives for it.

    Attributes
    ----------
    key, section : str
        Identifier and the paper's section.
    statement : str
        What the paper says.
    evaluate : callable
        Returns ``(holds, evidence)``: whether the model bears the statement out,
        and the numbers that show it.
    """

    key: str
    section: str
    statement: str
    evaluate: Callable[[], tuple[bool, str]]


# --- the runs behind the numbers (computed once per process) ---------------------------------


@functools.cache
def run(name: str) -> RunResult:
    """The paper's run ``name`` (see :data:`carving.RUN_PRESETS`)."""
    return simulate_run(run_preset(name))


@functools.cache
def asymptotic(name: str) -> AsymptoticTurn:
    """The asymptotic turn of the paper's run ``name``."""
    return asymptotic_turn(run_preset(name))


def _summary(name: str):  # type: ignore[no-untyped-def]
    a = asymptotic(name)
    assert a.turn is not None, f"no asymptotic turn for {name}"
    return a.turn.summary


def _radius_at_start(name: str) -> float:
    a = asymptotic(name)
    assert a.turn is not None
    return float(a.turn.samples.R[0])


def _kmh(run_name: str, v: float) -> float:
    skier = run_preset(run_name).skier
    assert skier is not None
    return skier.scales(run_preset(run_name).parameters.slope_deg).speed_kmh(v)


def _slalom_skier() -> SkierSki:
    # "m/κ can be about twice as low" as the downhill skier's (eq. i9).
    ls = lind_sanders_downhill()
    return SkierSki(13.0, ls.drag_length / 2.0, mass=ls.mass / 2.0)


def _p(slope: float) -> ModelParameters:
    return ModelParameters(slope, 0.04, 0.0325)


def _sin_beta_paper() -> float:
    # The paper's <sin β> = 0.796 is 2/(0.8π): the integral of sin β over [0, π], not over
    # [0.1π, 0.9π] as written.
    return 2.0 / (0.8 * math.pi)


PUBLISHED: tuple[PublishedValue, ...] = (
    # sec. "estimates" (fall-line gliding and scales)
    PublishedValue(
        "downhill-Lg",
        "flg, eq. i8",
        "L_g of the Lind & Sanders downhill skier",
        0.667,
        lambda: lind_sanders_downhill().drag_length / 1000.0,
        0.0005,
        unit="km",
    ),
    PublishedValue(
        "downhill-Vg",
        "flg, eq. i8",
        "V_g at 15° (downhill skier)",
        148.0,
        lambda: lind_sanders_downhill().scales(15.0).drag_speed_kmh,
        0.5,
        unit="km/h",
    ),
    PublishedValue(
        "downhill-Tg",
        "flg, eq. i8",
        "T_g at 15° (downhill skier)",
        16.0,
        lambda: lind_sanders_downhill().scales(15.0).drag_time,
        0.5,
        unit="s",
        note="printed to two digits (16.2 s)",
    ),
    PublishedValue(
        "slalom-Lg",
        "swt, eq. i9",
        "L_g of a slalom skier (m/κ half the downhill)",
        0.333,
        lambda: _slalom_skier().drag_length / 1000.0,
        0.0005,
        unit="km",
    ),
    PublishedValue(
        "slalom-Vg",
        "swt, eq. i9",
        "V_g at 15° (slalom skier)",
        104.0,
        lambda: _slalom_skier().scales(15.0).drag_speed_kmh,
        1.0,
        unit="km/h",
    ),
    PublishedValue(
        "slalom-Tg",
        "swt, eq. i9",
        "T_g at 15° (slalom skier)",
        11.0,
        lambda: _slalom_skier().scales(15.0).drag_time,
        0.5,
        unit="s",
    ),
    PublishedValue(
        "alpha-min",
        "flg, eq. i7",
        "α_min = arctan μ for μ = 0.04",
        2.3,
        lambda: _p(5.0).minimum_slope_deg,
        0.05,
        unit="deg",
    ),
    # sec. "top-angle"
    PublishedValue(
        "g-80deg",
        "top-angle",
        'g-force at α = 15°, Φ = 80° ("almost six")',
        6.0,
        lambda: g_force(15.0, 80.0),
        0.5,
        unit="g",
        note="the formula gives 5.56",
    ),
    PublishedValue(
        "g-70deg",
        "top-angle",
        "g-force at α = 15°, Φ = 70°",
        3.0,
        lambda: g_force(15.0, 70.0),
        0.2,
        unit="g",
        note="the formula gives 2.82",
    ),
    PublishedValue(
        "snow-penetration",
        "top-angle, eq. e-cond",
        "largest penetration, race track (S_c = 0.52, H = 0.21)",
        5.0,
        lambda: penetration_limit_mm(race_track()),
        0.1,
        unit="mm",
    ),
    PublishedValue(
        "snow-phi-race",
        "top-angle, eq. Phi-cond",
        "largest Φ, race track, m = 70 kg, l_ski = 1.65 m, α = 15°",
        81.0,
        lambda: shear_inclination_limit_deg(race_track(), 70.0, 1.65, 15.0),
        0.5,
        unit="deg",
    ),
    PublishedValue(
        "snow-phi-sledge",
        "mss, eq. Phi-cond",
        "critical Φ of the sledge study's snow (H = 0.01, S_c = 0.036)",
        30.0,
        lambda: shear_inclination_limit_deg(sledge_study(), 70.0, 1.65, 15.0),
        3.0,
        unit="deg",
        note='"≈30°"; the formula gives 32.8° with m = 70 kg, l_ski = 1.65 m, α = 15°',
    ),
    PublishedValue(
        "ski-bending",
        "top-angle, appendix RBS",
        "Ψ at which an SL ski (1.65 m, R_sc = 12.7 m) bends to its length",
        80.0,
        lambda: ski_bending_limit(1.65, 12.7).psi_max_exact_deg,
        3.0,
        unit="deg",
        note="the paper quotes ≈80°; its exact formulas (r1, r2a) give 82.4° "
        "(and R = R_sc cos Ψ gives 82.5°)",
    ),
    # sec. "SL"
    PublishedValue(
        "vsc-vg-SL",
        "interpretation, eq. s4",
        "V_sc/V_g for R_sc = 13 m, L_g = 400 m, α = 20°",
        0.3,
        lambda: vsc_over_vg_slalom(13.0, 400.0, 20.0),
        0.005,
    ),
    PublishedValue(
        "vsc-vg-DH",
        "interpretation, eq. s4a",
        "V_sc/V_g for R_sc = 50 m, L_g = 700 m, α = 15°",
        0.52,
        lambda: vsc_over_vg_slalom(50.0, 700.0, 15.0),
        0.005,
    ),
    # sec. "Flat slope" (5°)
    PublishedValue(
        "5deg-saturation",
        "Flat slope, eq. saturation-speed",
        "fall-line saturation speed v_s/V_g at 5°",
        0.737,
        lambda: _p(5.0).saturation_speed_over_vg or math.nan,
        0.0005,
    ),
    PublishedValue(
        "5deg-vsc-vg",
        "Flat slope, eq. s4",
        "V_sc/V_g at 5°",
        0.612,
        lambda: 1.0 / _p(5.0).speed_ratio,
        0.01,
        relative=True,
        note="the paper scales eq. s4's rounded prefactor 0.3; sqrt(K/tan α) = 0.6095",
    ),
    PublishedValue(
        "5deg-mean-v",
        "Flat slope",
        "⟨v⟩ of the asymptotic turn at 5°",
        0.75,
        lambda: _summary("5deg").mean_v,
        0.01,
        unit="V_sc",
    ),
    PublishedValue(
        "5deg-mean-inv-R",
        "Flat slope",
        "⟨1/R⟩ of the asymptotic turn at 5°",
        1.2,
        lambda: _summary("5deg").mean_inv_R,
        0.05,
        unit="1/R_sc",
    ),
    PublishedValue(
        "5deg-dimensional-v",
        "Flat slope",
        "⟨v⟩ at 5° in km/h",
        27.0,
        lambda: _kmh("5deg", _summary("5deg").mean_v),
        4.0,
        unit="km/h",
        note="V_sc = sqrt(g R_sc cos α) = 40.6 km/h for R_sc = 13 m, so ⟨v⟩ = 30 km/h; "
        "the paper's 27 km/h takes V_g from eq. i9 (L_g = 333 m) with V_sc/V_g from "
        "L_g = 400 m",
        check=lambda: (
            0.75
            * 0.612
            * 104.0
            * math.sqrt(math.sin(math.radians(5.0)) / math.sin(math.radians(15.0)))
        ),
    ),
    # sec. "mss" (15°)
    PublishedValue(
        "15deg-saturation",
        "mss, eq. saturation-speed",
        "v_s/V_g at 15°",
        0.922,
        lambda: _p(15.0).saturation_speed_over_vg or math.nan,
        0.0005,
    ),
    PublishedValue(
        "15deg-vsc-vg",
        "mss, eq. s4",
        "V_sc/V_g at 15°",
        0.35,
        lambda: 1.0 / _p(15.0).speed_ratio,
        0.005,
    ),
    PublishedValue(
        "15deg-converged",
        "mss",
        "turns until the run is indistinguishable from the asymptotic turn",
        4.0,
        lambda: float(asymptotic("15deg").turns_to_converge or math.nan),
        1.0,
        unit="turns",
        note='"from the fourth turn"; within 0.1 % of v* after 3',
    ),
    PublishedValue(
        "15deg-R-start",
        "mss",
        "R at the initiation of the asymptotic turn",
        0.6,
        lambda: _radius_at_start("15deg"),
        0.05,
        unit="R_sc",
    ),
    PublishedValue(
        "15deg-R-min",
        "mss",
        "R soon after the fall line (the minimum)",
        0.12,
        lambda: _summary("15deg").R_min,
        0.01,
        unit="R_sc",
    ),
    PublishedValue(
        "15deg-mean-inv-R",
        "mss",
        "⟨1/R⟩ of the asymptotic turn",
        5.0,
        lambda: _summary("15deg").mean_inv_R,
        0.15,
        relative=True,
        unit="1/R_sc",
        note="read off fig-r2; the β-average is 5.55",
    ),
    PublishedValue(
        "15deg-phi-lower-c",
        "mss",
        "Φ in the Lower-C (its maximum)",
        80.0,
        lambda: _summary("15deg").phi_max_deg,
        4.0,
        unit="deg",
        note='"≈80°"; the maximum is 83.4°',
    ),
    PublishedValue(
        "15deg-geometric",
        "mss, eq. s5",
        "geometric term ⟨sin β⟩ tan α",
        0.213,
        lambda: _summary("15deg").geometric_term,
        0.06,
        relative=True,
        note="the β-average of sin β over [0.1π, 0.9π] is 0.757, so the term is "
        "0.2028; the paper's ⟨sin β⟩ = 0.796 is 2/(0.8π), the integral over [0, π]",
        check=lambda: _sin_beta_paper() * math.tan(math.radians(15.0)),
    ),
    PublishedValue(
        "15deg-friction",
        "mss, eq. s5",
        "friction term μ⟨1/R⟩",
        0.2,
        lambda: _summary("15deg").friction_term,
        0.03,
    ),
    PublishedValue(
        "15deg-drag",
        "mss, eq. s5",
        "drag term K⟨v²⟩",
        0.03,
        lambda: _summary("15deg").drag_term,
        0.005,
    ),
    PublishedValue(
        "15deg-dimensional-v",
        "mss",
        "⟨v⟩ at 15° in km/h",
        35.0,
        lambda: _kmh("15deg", _summary("15deg").mean_v),
        5.0,
        unit="km/h",
        note="V_sc = 40.0 km/h for R_sc = 13 m, so ⟨v⟩ = 39.4 km/h; the paper's 35 "
        "km/h is ⟨v⟩ × 0.35 V_g with V_g = 104 km/h from eq. i9 (L_g = 333 m)",
        check=lambda: 0.97 * 0.35 * 104.0,
    ),
    # sec. "sslope" (35°)
    PublishedValue(
        "35deg-vsc-vg", "sslope", "V_sc/V_g at 35°", 0.2, lambda: 1.0 / _p(35.0).speed_ratio, 0.02
    ),
    # sec. "The effect of steering" (20°, Δβ = 45°)
    # sec. "sec:angulation" (360° turn)
    PublishedValue(
        "360-peak-angle",
        "sec:angulation",
        'peak inclination of the angulated run ("≈67°")',
        67.0,
        lambda: run("360-angulated").turns[0].summary.psi_max_deg,
        2.0,
        unit="deg",
        note="this is the ski angle Ψ (66.0°); Φ peaks at 59.1°",
    ),
    PublishedValue(
        "360-peak-beta",
        "sec:angulation",
        'β of that peak ("β ≈ 130°")',
        130.0,
        lambda: run("360-angulated").turns[0].summary.beta_at_R_min_deg,
        5.0,
        unit="deg",
    ),
)


def _claim_5deg_slow() -> tuple[bool, str]:
    a = asymptotic("5deg")
    n, m = a.turns_to_converge, a.multiplier
    assert n is not None and m is not None
    return n >= 10 and m > 0.5, f"multiplier {m:.3f}; {n} turns to come within 0.1 % of v*"


def _claim_5deg_radius() -> tuple[bool, str]:
    r = run("5deg")
    lo = min(t.summary.R_min for t in r.turns)
    return lo > 0.7, f"R stays in [{lo:.3f}, 1] over all 20 turns"


def _claim_5deg_below_vsc() -> tuple[bool, str]:
    a = asymptotic("5deg")
    assert a.turn is not None
    vmax = float(a.turn.samples.v.max())
    return vmax < 1.0, f"largest v of the asymptotic turn {vmax:.4f} V_sc"


def _claim_15deg_fast() -> tuple[bool, str]:
    a = asymptotic("15deg")
    m = a.multiplier
    assert m is not None
    return abs(m) < 0.1, f"multiplier {m:.4f}: each turn removes 98 % of the distance to v*"


def _claim_15deg_just_below() -> tuple[bool, str]:
    a = asymptotic("15deg")
    assert a.turn is not None
    vmax = float(a.turn.samples.v.max())
    return 0.95 < vmax < 1.0, f"largest v {vmax:.4f} V_sc, ⟨v⟩ = {a.turn.summary.mean_v:.4f}"


def _claim_15deg_friction_vs_drag() -> tuple[bool, str]:
    s = _summary("15deg")
    return s.friction_term > 3.0 * s.drag_term, (
        f"friction/drag = {s.friction_to_drag:.2f} (β-averages), "
        f"{s.time_friction_term / s.time_drag_term:.2f} (time averages); the conclusions' "
        '"factor of 3" is closest to the time average'
    )


def _claim_35deg() -> tuple[bool, str]:
    r = run("35deg")
    last = r.turns[-1]
    s = last.summary
    ok = last.index == 2 and last.reason.value == "no_balance" and s.beta_end_deg < 90.0
    first = r.turns[0].summary
    return ok, (
        f"turn {last.index} ends with {last.reason.value} at β = {s.beta_end_deg:.2f}° "
        f"(Upper-C), R = {last.samples.R[-1]:.3f}, Φ = {last.samples.phi_deg[-1]:.1f}°; "
        f"turn 1 peaks at Φ = {first.phi_max_deg:.1f}°, g = {first.g_max:.1f}"
    )


def _claim_steered() -> tuple[bool, str]:
    a = asymptotic("20deg-steered-45")
    assert a.turn is not None and a.multiplier is not None
    s = a.turn.summary
    ok = a.exists and abs(a.multiplier) < 1.0 and (a.turns_to_converge or 99) <= 6
    return ok, (
        f"v* = {a.v_end:.4f}, multiplier {a.multiplier:.3f}, {a.turns_to_converge} turns; "
        f"Φ_max = {s.phi_max_deg:.1f}°, g_max = {s.g_max:.2f}, R_min = {s.R_min:.3f}"
    )


def _claim_ideal_20deg() -> tuple[bool, str]:
    ideal = run_preset("20deg-steered-45").with_changes(transition=Transition(0.0))
    a = asymptotic_turn(ideal, with_turn=False)
    return not a.exists, f"without steering at 20°: {a.message}"


def _claim_sidecut() -> tuple[bool, str]:
    s = [_summary(n) for n in ("13deg-SL", "13deg-GS", "13deg-DH")]
    phis = [x.phi_max_deg for x in s]
    gs = [x.g_max for x in s]
    dys = [x.dy for x in s]
    ok = phis[0] > phis[1] > phis[2] and gs[0] > gs[1] > gs[2] and dys[0] < dys[1] < dys[2]
    return ok, (
        "SL/GS/DH: Φ_max "
        + "/".join(f"{x:.1f}" for x in phis)
        + "°, g_max "
        + "/".join(f"{x:.2f}" for x in gs)
        + ", turn length Δy "
        + "/".join(f"{x:.3f}" for x in dys)
        + " R_sc"
    )


def _claim_360_stacked() -> tuple[bool, str]:
    t = run("360-stacked").turns[0]
    phys = simulate_run(run_preset("360-stacked").with_changes(root_policy=RootPolicy.PHYSICAL))
    b = t.summary.beta_end_deg
    return t.reason.value == "stopped" and 300.0 < b < 360.0, (
        f"squared policy: the speed falls to zero at β = {b:.2f}°, short of the summit at 360°; "
        f"physical policy: the lower speed limit ends it at β = "
        f"{phys.turns[0].summary.beta_end_deg:.1f}°"
    )


def _claim_360_angulated() -> tuple[bool, str]:
    r = run("360-angulated")
    s = r.turns[0].summary
    return r.completed, (
        f"completes β = 54° → 414° with v = {s.v_end:.3f} V_sc left; Ψ peaks at "
        f"{s.psi_max_deg:.1f}° (β = {s.beta_at_R_min_deg:.0f}°), Φ at {s.phi_max_deg:.1f}°"
    )


def _claim_angulation_tighter() -> tuple[bool, str]:
    a = run("360-angulated").turns[0].summary
    b = run("360-stacked").turns[0].summary
    return a.R_min < b.R_min and a.g_max > b.g_max, (
        f"R_min {a.R_min:.3f} with angulation vs {b.R_min:.3f} without; g_max {a.g_max:.2f} "
        f"vs {b.g_max:.2f}"
    )


CLAIMS: tuple[PublishedClaim, ...] = (
    PublishedClaim(
        "5deg-slow", "Flat slope", "slow convergence to an asymptotic turn", _claim_5deg_slow
    ),
    PublishedClaim(
        "5deg-radius", "Flat slope", "the turn radius does not vary much", _claim_5deg_radius
    ),
    PublishedClaim(
        "5deg-below-vsc",
        "Flat slope",
        "the speed of the asymptotic solution remains everywhere below V_sc",
        _claim_5deg_below_vsc,
    ),
    PublishedClaim("15deg-fast", "mss", "the solution converges very quickly", _claim_15deg_fast),
    PublishedClaim(
        "15deg-below-vsc", "mss", "the speed remains just below V_sc", _claim_15deg_just_below
    ),
    PublishedClaim(
        "15deg-friction",
        "mss, Conclusions",
        "snow friction, not drag, limits the speed",
        _claim_15deg_friction_vs_drag,
    ),
    PublishedClaim(
        "35deg-singular",
        "sslope",
        "singular before the fall line of the second turn, with R still large and "
        "Φ small; extreme Φ and g in the first turn",
        _claim_35deg,
    ),
    PublishedClaim(
        "20deg-steered",
        "The effect of steering",
        "with Δβ = 45° the run quickly converges to an asymptotic turn at "
        "more-or-less realistic levels",
        _claim_steered,
    ),
    PublishedClaim(
        "20deg-needs-steering",
        "The effect of steering",
        "on this slope pure carving cannot settle into an asymptotic turn",
        _claim_ideal_20deg,
    ),
    PublishedClaim(
        "13deg-sidecut",
        "sidecut-effect",
        "larger K: longer, smoother turns with smaller Φ and g-force",
        _claim_sidecut,
    ),
    PublishedClaim(
        "360-stacked",
        "sec:angulation",
        "without angulation the 360° turn stops on approach to the summit as the "
        "speed drops to zero",
        _claim_360_stacked,
    ),
    PublishedClaim(
        "360-angulated",
        "sec:angulation",
        "with A = tan 30° the skier reaches the summit and completes the turn",
        _claim_360_angulated,
    ),
    PublishedClaim(
        "360-tighter",
        "sec:angulation",
        "with angulation the turn is much tighter and the g-force higher",
        _claim_angulation_tighter,
    ),
)


def by_key(key: str) -> PublishedValue:
    """The published value called ``key``."""
    for p in PUBLISHED:
        if p.key == key:
            return p
    raise KeyError(key)


@dataclass(frozen=True)
class WithheldValue:
    """A result the paper reports but our copy withholds: what the code computes."""

    key: str
    section: str
    description: str
    compute: Callable[[], float]
    unit: str = "deg"


def _act(K: float) -> float:
    r = critical_slope_pure_carving(SlopeSearch(K, 0.04))
    return math.nan if r is None else r


def _ac(K: float, mu: float) -> float:
    r, _phi = critical_gradient(SlopeSearch(K, mu))
    return math.nan if r is None else r


WITHHELD: tuple[WithheldValue, ...] = (
    WithheldValue(
        "alpha-ct-SL", "eq. alpha-c", "α_c,t for SL skis (K = 0.0325)", lambda: _act(0.0325)
    ),
    WithheldValue(
        "alpha-ct-GS", "eq. alpha-c", "α_c,t for GS skis (K = 30/400 = 0.075)", lambda: _act(0.075)
    ),
    WithheldValue(
        "alpha-ct-GS-printed",
        "eq. alpha-c",
        "α_c,t for K = 0.0875 (as printed)",
        lambda: _act(0.0875),
    ),
    WithheldValue(
        "alpha-ct-DH", "eq. alpha-c", "α_c,t for DH skis (K = 0.125)", lambda: _act(0.125)
    ),
    WithheldValue(
        "alpha-c-SL-0.04",
        "sec:gradient",
        "α_c (Φ_c = 70°), SL, μ = 0.04",
        lambda: _ac(0.0325, 0.04),
    ),
    WithheldValue(
        "alpha-c-SL-0.10",
        "sec:gradient",
        "α_c (Φ_c = 70°), SL, μ = 0.10",
        lambda: _ac(0.0325, 0.10),
    ),
    WithheldValue(
        "alpha-c-DH-0.04", "sec:gradient", "α_c (Φ_c = 70°), DH, μ = 0.04", lambda: _ac(0.125, 0.04)
    ),
    WithheldValue(
        "alpha-c-DH-0.10", "sec:gradient", "α_c (Φ_c = 70°), DH, μ = 0.10", lambda: _ac(0.125, 0.10)
    ),
)


def claim_rows() -> list[dict[str, object]]:
    """Every qualitative claim with the evidence and whether it holds."""
    rows: list[dict[str, object]] = []
    for c in CLAIMS:
        holds, evidence = c.evaluate()
        rows.append(
            {
                "key": c.key,
                "section": c.section,
                "statement": c.statement,
                "evidence": evidence,
                "status": "pass" if holds else "fail",
            }
        )
    return rows


def validation_rows() -> list[dict[str, object]]:
    """Every published value with the computed value, difference, tolerance and status."""
    rows: list[dict[str, object]] = []
    for p in PUBLISHED:
        c = p.computed()
        rows.append(
            {
                "key": p.key,
                "section": p.section,
                "description": p.description,
                "paper": p.paper,
                "computed": c,
                "unit": p.unit,
                "tolerance": p.tolerance_text(),
                "status": "pass" if p.passes() else "fail",
                "note": p.note,
            }
        )
    return rows
