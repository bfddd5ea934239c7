"""Every published number of the paper the project reproduces, beside what the code computes.

Each :class:`PublishedValue` names the number, the paper's section, the number
exactly as the paper prints it, and a function that computes it from the model
now.  Its **verdict** is one of three (:class:`Verdict`):

reproduced
    the computed value lies within the printed precision of the paper's number:
    half a unit in its last printed digit (``0.737`` → ±0.0005, ``35`` → ±0.5,
    ``80`` → ±0.5; every printed digit counts, trailing zeros too, because the
    paper prints angles to the degree: 81°, 67°, 70°).
explained discrepancy
    it does not, but the model run with the paper's own (inconsistent) choice
    reproduces the printed number to that precision: the entry's
    ``explanation`` computes the number with the model, e.g. the model's mean
    speed converted with the paper's mix of scales.
not reproduced
    neither; the note says what the model finds instead and why.

Each entry also records the verdict it had when it was registered, so that
``tests/test_paper.py`` fails when a verdict changes (a row that starts to be
reproduced deserves a look as much as one that stops).  :data:`CLAIMS` holds
the paper's statements without a number, with their evidence; :data:`WITHHELD`
the results our copy of the paper withholds, with what the code computes.  The
documentation's validation page is generated from the same registry.

Runs use μ = 0.04, K = 0.0325, β_ini = 0.3π, β_fin = 0.9π unless stated
(section "Ideal carving solutions"; the presets of :data:`carving.RUN_PRESETS`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np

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
from carving.analysis.roots import bisect_boundary
from carving.analysis.speed_limits import vsc_over_vg_slalom
from carving.model.balance import RootPolicy
from carving.model.parameters import ModelParameters, SkierSki
from carving.model.presets import lind_sanders_downhill, run_preset
from carving.model.results import RunResult, Turn, TurnSamples, TurnSummary
from carving.model.setup import SolverOptions
from carving.model.simulate import simulate_run
from carving.model.transitions import Transition


class Verdict(Enum):
    """How a published number or statement compares with the model."""

    REPRODUCED = "reproduced"
    EXPLAINED = "explained discrepancy"
    NOT_REPRODUCED = "not reproduced"


def printed_precision(printed: str) -> float:
    """Half a unit in the last digit of a number as printed: ``"0.737"`` → 0.0005.

    Every printed digit counts, including the trailing zeros of an integer
    (``"80"`` → 0.5).
    """
    decimals = len(printed.partition(".")[2])
    return 0.5 * 10.0**-decimals


@dataclass(frozen=True)
class Assessment:
    """A published value as the model computes it now.

    Attributes
    ----------
    computed : float
        The value the model computes.
    explained : float or None
        The value the entry's explanation computes (None: no explanation).
    verdict : Verdict
        Reproduced, explained discrepancy or not reproduced.
    """

    computed: float
    explained: float | None
    verdict: Verdict


@dataclass(frozen=True)
class PublishedValue:
    """One published number and how the model compares with it.

    Attributes
    ----------
    key : str
        Short identifier (used as the test id).
    section : str
        The paper's section (its ``\\label``) or equation where the number appears.
    description : str
        What the number is.
    printed : str
        The number exactly as the paper prints it (it sets the precision).
    compute : callable
        Computes the value from the model.
    verdict : Verdict
        The verdict the entry had when it was registered (the tests check it).
    unit : str
        Unit of the value.
    note : str
        How the paper states it and what the model finds; for an explained
        discrepancy, what the explanation computes.
    explanation : callable or None
        Computes the paper's number with the model and the paper's own choice
        (of scales, of averaging, of reading a criterion).
    detail : callable or None
        Further evidence computed by the model, as a sentence for the page.
    """

    key: str
    section: str
    description: str
    printed: str
    compute: Callable[[], float]
    verdict: Verdict
    unit: str = ""
    note: str = ""
    explanation: Callable[[], float] | None = None
    detail: Callable[[], str] | None = None

    @property
    def paper(self) -> float:
        """The value printed in the paper."""
        return float(self.printed)

    @property
    def precision(self) -> float:
        """Half a unit in the paper's last printed digit."""
        return printed_precision(self.printed)

    def computed(self) -> float:
        """The value the code computes now."""
        return float(self.compute())

    def assess(self) -> Assessment:
        """Compute the value (and the explanation) and give the verdict."""
        c = self.computed()
        within = functools.partial(math.isclose, self.paper, rel_tol=0.0, abs_tol=self.precision)
        e = None if self.explanation is None else float(self.explanation())
        if math.isfinite(c) and within(c):
            verdict = Verdict.REPRODUCED
        elif e is not None and math.isfinite(e) and within(e):
            verdict = Verdict.EXPLAINED
        else:
            verdict = Verdict.NOT_REPRODUCED
        return Assessment(c, e, verdict)

    def tolerance_text(self) -> str:
        """The printed precision as text, e.g. ``±0.0005`` or ``±0.5 km/h``."""
        return f"±{self.precision:g}" + (f" {self.unit}" if self.unit else "")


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
    verdict : Verdict
        The verdict registered (reproduced when it holds, not reproduced when not).
    """

    key: str
    section: str
    statement: str
    evaluate: Callable[[], tuple[bool, str]]
    verdict: Verdict = Verdict.REPRODUCED


# --- the runs behind the numbers (computed once per process) ---------------------------------


@functools.cache
def run(name: str) -> RunResult:
    """The paper's run ``name`` (see :data:`carving.RUN_PRESETS`)."""
    return simulate_run(run_preset(name))


@functools.cache
def asymptotic(name: str) -> AsymptoticTurn:
    """The asymptotic turn of the paper's run ``name``."""
    return asymptotic_turn(run_preset(name))


def _turn(name: str) -> Turn:
    a = asymptotic(name)
    assert a.turn is not None, f"no asymptotic turn for {name}"
    return a.turn


def _summary(name: str) -> TurnSummary:
    return _turn(name).summary


def _radius_at_start(name: str) -> float:
    return float(_turn(name).samples.R[0])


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


def _vsc_over_vg(slope: float) -> float:
    """V_sc/V_g = sqrt(K/tan α) for the paper's K = 13/400 (eq. cc6d)."""
    return 1.0 / _p(slope).speed_ratio


def _vsc_over_vg_eq_s4(slope: float) -> float:
    """V_sc/V_g from eq. s4 as printed: its rounded prefactor 0.3 at 20°, scaled to ``slope``
    by the model's V_sc/V_g (the prefactor is the model's 0.2988 at 20°)."""
    return 0.3 * _vsc_over_vg(slope) / _vsc_over_vg(20.0)


def _v_kmh_paper_scales(name: str) -> float:
    """⟨v⟩ of the model's asymptotic turn in km/h with the paper's scales ("Using
    equations (i9, cc6d)", sec. "Flat slope"): V_sc/V_g for L_g = 400 m (K = 13/400)
    times V_g of eq. i9 as printed (104 km/h at 15°), which is for L_g = 333 m."""
    slope = run_preset(name).parameters.slope_deg
    vg_eq_i9 = 104.0 * math.sqrt(math.sin(math.radians(slope)) / math.sin(math.radians(15.0)))
    return _summary(name).mean_v * _vsc_over_vg(slope) * vg_eq_i9


def _metres(run_name: str, length: float) -> float:
    skier = run_preset(run_name).skier
    assert skier is not None
    return skier.scales(run_preset(run_name).parameters.slope_deg).length_m(length)


@functools.cache
def _critical_gradient_turn() -> Turn:
    """The asymptotic turn at α_c of SL skis at μ = 0.04 (Φ peaks at Φ_c = 70°), sampled
    finely: the run sec. "sec:gradient" reads β ≈ 2 and Ψ ≈ 66° off."""
    search = SlopeSearch(0.0325, 0.04)
    alpha, _phi = critical_gradient(search)
    assert alpha is not None
    a = search.asymptotic(alpha, with_turn=False)
    assert a.v_start is not None
    setup = search.setup(alpha).with_changes(initial_speed=a.v_start, turns=1)
    return simulate_run(
        setup, SolverOptions(rtol=1e-12, atol=1e-14, samples_per_turn=20_001)
    ).turns[0]


def _at_speed_peak(quantity: str) -> float:
    """β [rad] or Ψ [deg] where v peaks in :func:`_critical_gradient_turn`."""
    s = _critical_gradient_turn().samples
    i = int(np.argmax(s.v))
    return float(s.beta[i]) if quantity == "beta" else math.degrees(float(s.psi[i]))


#: Smallest difference from the asymptotic turn visible on the paper's figure panels, as a
#: fraction of the panel's range (about a line width on a panel a few centimetres tall).
PLOT_RESOLUTION = 0.01


def _curve_deviations(name: str) -> list[float]:
    """For each turn of run ``name``: the largest difference of its R, v, Φ and g-force
    curves (against β) from the asymptotic turn's, as a fraction of each panel's range
    over the run's turns (how the paper's fig-r1 .. fig-r4 draw them)."""
    turns = run(name).turns
    ref = _turn(name).samples

    def curves(s: TurnSamples) -> tuple[np.ndarray, ...]:
        return (s.R, s.v, s.phi, s.g_force)

    ranges = [
        max(float(c.max()) for c in q) - min(float(c.min()) for c in q)
        for q in zip(*(curves(t.samples) for t in turns), strict=True)
    ]
    out = []
    for t in turns:
        b = t.samples.beta
        dev = 0.0
        for mine, theirs, span in zip(curves(t.samples), curves(ref), ranges, strict=True):
            d = np.abs(mine - np.interp(b, ref.beta, theirs)).max()
            dev = max(dev, float(d) / span)
        out.append(dev)
    return out


def _first_indistinguishable_turn(name: str) -> float:
    """The first turn of run ``name`` whose curves all lie within :data:`PLOT_RESOLUTION`
    of the asymptotic turn's (NaN if none does)."""
    for i, d in enumerate(_curve_deviations(name)):
        if d <= PLOT_RESOLUTION:
            return float(i + 1)
    return math.nan


def _convergence_detail() -> str:
    dev = _curve_deviations("15deg")
    a = asymptotic("15deg")
    return (
        "largest curve difference from the asymptotic turn, per turn: "
        + ", ".join(f"{d:.2g}" for d in dev[:5])
        + f" of the panel range; end speeds within 0.1 % of v* = {a.v_end:.4f} after "
        f"{a.turns_to_converge} turns"
    )


@functools.cache
def smallest_steering_deg(settle: bool = False) -> float:
    """Smallest steering angle Δβ [deg] with which the paper's 20° run completes its 20
    turns (``settle``: has an asymptotic turn), by bisection between Δβ = 0 (pure
    carving, which fails: sec. "The effect of steering") and the paper's 45°."""
    setup = run_preset("20deg-steered-45")

    def ok(d: float) -> bool:
        changed = setup.with_changes(transition=Transition(d))
        if settle:
            return asymptotic_turn(changed, with_turn=False, count_turns=False).exists
        return simulate_run(changed).completed

    return bisect_boundary(ok, 45.0, 0.0)


def _steering_detail() -> str:
    a = asymptotic("20deg-steered-45")
    s = _summary("20deg-steered-45")
    just = asymptotic_turn(
        run_preset("20deg-steered-45").with_changes(
            transition=Transition(smallest_steering_deg() + 0.05)
        ),
        count_turns=False,
    )
    assert just.turn is not None
    j = just.turn.summary
    return (
        f"the run settles into an asymptotic turn from Δβ = {smallest_steering_deg(True):.4f}°; "
        f"just above it (Δβ + 0.05°) the asymptotic turn peaks at Φ = {j.phi_max_deg:.1f}°, "
        f"g = {j.g_max:.1f}, R_min = {j.R_min:.3f}; at Δβ = 45° at Φ = {s.phi_max_deg:.1f}°, "
        f"g = {s.g_max:.2f} (multiplier {a.multiplier:.3f})"
    )


R, E, N = Verdict.REPRODUCED, Verdict.EXPLAINED, Verdict.NOT_REPRODUCED

PUBLISHED: tuple[PublishedValue, ...] = (
    # sec. "estimates" (fall-line gliding and scales)
    PublishedValue(
        "downhill-Lg",
        "flg, eq. i8",
        "L_g of the Lind & Sanders downhill skier",
        "0.667",
        lambda: lind_sanders_downhill().drag_length / 1000.0,
        R,
        unit="km",
    ),
    PublishedValue(
        "downhill-Vg",
        "flg, eq. i8",
        "V_g at 15° (downhill skier)",
        "148",
        lambda: lind_sanders_downhill().scales(15.0).drag_speed_kmh,
        R,
        unit="km/h",
    ),
    PublishedValue(
        "downhill-Tg",
        "flg, eq. i8",
        "T_g at 15° (downhill skier)",
        "16",
        lambda: lind_sanders_downhill().scales(15.0).drag_time,
        R,
        unit="s",
    ),
    PublishedValue(
        "slalom-Lg",
        "swt, eq. i9",
        "L_g of a slalom skier (m/κ half the downhill)",
        "0.333",
        lambda: _slalom_skier().drag_length / 1000.0,
        R,
        unit="km",
    ),
    PublishedValue(
        "slalom-Vg",
        "swt, eq. i9",
        "V_g at 15° (slalom skier)",
        "104",
        lambda: _slalom_skier().scales(15.0).drag_speed_kmh,
        N,
        unit="km/h",
        note="halving m/κ divides V_g by √2: 148.1/√2 = 104.7 km/h, which prints as 105; "
        "the paper's 104 is truncated (its own 148/√2 = 104.65 rounds to 105 too)",
    ),
    PublishedValue(
        "ganslern-Vg",
        "swt, eq. i8",
        "increase of V_g from 15° to the Ganslern's mean 19° [%]",
        "12",
        lambda: (
            100.0
            * (
                _slalom_skier().scales(19.0).drag_speed / _slalom_skier().scales(15.0).drag_speed
                - 1.0
            )
        ),
        R,
        unit="%",
    ),
    PublishedValue(
        "slalom-Tg",
        "swt, eq. i9",
        "T_g at 15° (slalom skier)",
        "11",
        lambda: _slalom_skier().scales(15.0).drag_time,
        R,
        unit="s",
    ),
    PublishedValue(
        "alpha-min",
        "flg, eq. i7",
        "α_min = arctan μ for μ = 0.04",
        "2.3",
        lambda: _p(5.0).minimum_slope_deg,
        R,
        unit="deg",
    ),
    # sec. "top-angle"
    PublishedValue(
        "g-80deg",
        "top-angle, eq. g-force",
        'g-force at α = 15°, Φ = 80° ("almost as high as six")',
        "6",
        lambda: g_force(15.0, 80.0),
        R,
        unit="g",
    ),
    PublishedValue(
        "g-70deg",
        "top-angle, eq. g-force",
        'g-force at α = 15°, Φ = 70° ("about three")',
        "3",
        lambda: g_force(15.0, 70.0),
        R,
        unit="g",
    ),
    PublishedValue(
        "snow-penetration",
        "top-angle, eq. e-cond",
        "largest penetration, race track (S_c = 0.52, H = 0.21)",
        "5",
        lambda: penetration_limit_mm(race_track()),
        R,
        unit="mm",
    ),
    PublishedValue(
        "snow-phi-race",
        "top-angle, eq. Phi-cond",
        "largest Φ, race track, m = 70 kg, l_ski = 1.65 m, α = 15°",
        "81",
        lambda: shear_inclination_limit_deg(race_track(), 70.0, 1.65, 15.0),
        R,
        unit="deg",
    ),
    PublishedValue(
        "snow-phi-sledge",
        "mss, eq. Phi-cond",
        "critical Φ of the sledge study's snow (H = 0.01, S_c = 0.036)",
        "30",
        lambda: shear_inclination_limit_deg(sledge_study(), 70.0, 1.65, 15.0),
        N,
        unit="deg",
        note='"Φ_c ≈ 30°"; eq. Phi-cond with the race-track example\'s m = 70 kg, '
        "l_ski = 1.65 m and the run's α = 15° gives 32.8°; the paper does not say which "
        "skier (or sledge) it used",
    ),
    PublishedValue(
        "ski-bending",
        "top-angle, appendix RBS",
        "Ψ at which an SL ski (1.65 m, R_sc = 12.7 m) bends to its length",
        "80",
        lambda: ski_bending_limit(1.65, 12.7).psi_max_exact_deg,
        N,
        unit="deg",
        note="the exact eqs. r1, r2a give 82.4° (R = R_sc cos Ψ, eq. turn-rr, gives 82.5°, "
        "and with the approximate eq. r2 for h_sc still 82.4°); no reading of "
        "appendix RBS found gives 80°",
    ),
    # sec. "SL"
    PublishedValue(
        "vsc-vg-SL",
        "interpretation, eq. s4",
        "V_sc/V_g for R_sc = 13 m, L_g = 400 m, α = 20°",
        "0.3",
        lambda: vsc_over_vg_slalom(13.0, 400.0, 20.0),
        R,
    ),
    PublishedValue(
        "vsc-vg-DH",
        "interpretation, eq. s4a",
        "V_sc/V_g for R_sc = 50 m, L_g = 700 m, α = 15°",
        "0.52",
        lambda: vsc_over_vg_slalom(50.0, 700.0, 15.0),
        R,
    ),
    # sec. "Flat slope" (5°)
    PublishedValue(
        "5deg-saturation",
        "Flat slope, eq. saturation-speed",
        "fall-line saturation speed v_s/V_g at 5°",
        "0.737",
        lambda: _p(5.0).saturation_speed_over_vg or math.nan,
        R,
    ),
    PublishedValue(
        "5deg-vsc-vg",
        "Flat slope, eq. s4",
        "V_sc/V_g at 5°",
        "0.612",
        lambda: _vsc_over_vg(5.0),
        E,
        note="sqrt(K/tan α) (eq. cc6d) is 0.6095; the paper scales eq. s4, whose prefactor "
        "0.3 is the model's 0.2988 rounded: explanation = 0.3 × the model's V_sc/V_g at 5° "
        "over that at 20°",
        explanation=lambda: _vsc_over_vg_eq_s4(5.0),
    ),
    PublishedValue(
        "5deg-mean-v",
        "Flat slope",
        "⟨v⟩ of the asymptotic turn at 5°",
        "0.75",
        lambda: _summary("5deg").mean_v,
        R,
        unit="V_sc",
    ),
    PublishedValue(
        "5deg-mean-inv-R",
        "Flat slope",
        "⟨1/R⟩ of the asymptotic turn at 5°",
        "1.2",
        lambda: _summary("5deg").mean_inv_R,
        R,
        unit="1/R_sc",
    ),
    PublishedValue(
        "5deg-dimensional-v",
        "Flat slope, eqs. i9, cc6d",
        "⟨v⟩ at 5° in km/h",
        "27",
        lambda: _kmh("5deg", _summary("5deg").mean_v),
        E,
        unit="km/h",
        note="V_sc = sqrt(g R_sc cos α) = 40.6 km/h for R_sc = 13 m, so ⟨v⟩ = 30.2 km/h. "
        "Explanation: the model's ⟨v⟩ with the paper's scales, V_sc/V_g for L_g = 400 m "
        "times V_g of eq. i9 (104 km/h at 15°), which is for L_g = 333 m",
        explanation=lambda: _v_kmh_paper_scales("5deg"),
    ),
    # sec. "mss" (15°)
    PublishedValue(
        "15deg-saturation",
        "mss, eq. saturation-speed",
        "v_s/V_g at 15°",
        "0.922",
        lambda: _p(15.0).saturation_speed_over_vg or math.nan,
        R,
    ),
    PublishedValue(
        "15deg-vsc-vg",
        "mss, eq. s4",
        "V_sc/V_g at 15°",
        "0.35",
        lambda: _vsc_over_vg(15.0),
        R,
    ),
    PublishedValue(
        "15deg-converged",
        "mss, fig-r2",
        'the turn from which the curves "become indistinguishable"',
        "4",
        lambda: float(asymptotic("15deg").turns_to_converge or math.nan),
        E,
        unit="turns",
        note="computed: the turn whose end speed first lies within 0.1 % of the asymptotic "
        "one (what `carving cycle` reports). Explanation: the paper counts curves, and the "
        "turn after it is the first whose whole curve (it starts where that one ends) lies "
        f"within {100 * PLOT_RESOLUTION:g} % of the panel range of the asymptotic turn",
        explanation=lambda: _first_indistinguishable_turn("15deg"),
        detail=_convergence_detail,
    ),
    PublishedValue(
        "15deg-R-start",
        "mss",
        "R at the initiation of the asymptotic turn",
        "0.6",
        lambda: _radius_at_start("15deg"),
        R,
        unit="R_sc",
    ),
    PublishedValue(
        "15deg-R-min",
        "mss",
        "R soon after the fall line (the minimum)",
        "0.12",
        lambda: _summary("15deg").R_min,
        R,
        unit="R_sc",
    ),
    PublishedValue(
        "15deg-R-min-m",
        "mss",
        'that minimum for R_sc = 13 m ("approximately 1.6m (one SL ski length)")',
        "1.6",
        lambda: _metres("15deg", _summary("15deg").R_min),
        N,
        unit="m",
        note="the model's R_min = 0.1154 R_sc is 1.50 m; the paper scales its rounded 0.12 "
        "(0.12 × 13 m = 1.56 m)",
    ),
    PublishedValue(
        "15deg-inv-R-start",
        "mss",
        '"the lowest value of 1/R ≈ 1.6 found at the start of the turn"',
        "1.6",
        lambda: 1.0 / float(_turn("15deg").samples.R.max()),
        R,
        unit="1/R_sc",
    ),
    PublishedValue(
        "15deg-friction-start",
        "mss",
        'the friction term there ("μ/R ≈ 0.06")',
        "0.06",
        lambda: 0.04 / float(_turn("15deg").samples.R.max()),
        R,
    ),
    PublishedValue(
        "15deg-mean-v",
        "mss",
        "⟨v⟩ of the asymptotic turn",
        "1",
        lambda: _summary("15deg").mean_v,
        R,
        unit="V_sc",
    ),
    PublishedValue(
        "15deg-mean-inv-R",
        "mss",
        "⟨1/R⟩ of the asymptotic turn",
        "5",
        lambda: _summary("15deg").mean_inv_R,
        N,
        unit="1/R_sc",
        note="read off fig-r2; the β-average (the paper's ⟨⟩ of eq. s5) is 5.55 and the "
        "time average, with which eq. s5 balances exactly, 3.82",
    ),
    PublishedValue(
        "15deg-phi-lower-c",
        "mss",
        "Φ in the Lower-C (its maximum)",
        "80",
        lambda: _summary("15deg").phi_max_deg,
        N,
        unit="deg",
        note='"Φ ≈ 80° in the lower-C", read off fig-r2; the model\'s Φ peaks at 83.4° '
        "just after the fall line",
    ),
    PublishedValue(
        "15deg-geometric",
        "mss, eq. s5",
        "geometric term ⟨sin β⟩ tan α",
        "0.213",
        lambda: _summary("15deg").geometric_term,
        N,
        note="the β-average of sin β over the turn, [0.1π, 0.9π], is 0.757, so the term is "
        "0.2028; the paper's ⟨sin β⟩ = 0.796 is 2/(0.8π), the integral over [0, π]: a slip "
        "in the paper's arithmetic, not in the model",
    ),
    PublishedValue(
        "15deg-friction",
        "mss, eq. s5",
        "friction term μ⟨1/R⟩",
        "0.2",
        lambda: _summary("15deg").friction_term,
        R,
    ),
    PublishedValue(
        "15deg-drag",
        "mss, eq. s5",
        "drag term K⟨v²⟩",
        "0.03",
        lambda: _summary("15deg").drag_term,
        R,
    ),
    PublishedValue(
        "15deg-friction-to-drag",
        "Conclusions, mss",
        'friction over drag in the 15° run ("dominates the drag on average by the factor of 3")',
        "3",
        lambda: _summary("15deg").friction_to_drag,
        N,
        note="the β-averages of eq. s5 give 7.0 (the paper's own terms there, 0.2 and 0.03, "
        "6.7); the time averages (the explanation tried) 4.9",
        explanation=lambda: _summary("15deg").time_friction_term / _summary("15deg").time_drag_term,
    ),
    PublishedValue(
        "15deg-dimensional-v",
        "mss",
        "⟨v⟩ at 15° in km/h",
        "35",
        lambda: _kmh("15deg", _summary("15deg").mean_v),
        N,
        unit="km/h",
        note="V_sc = 40.0 km/h for R_sc = 13 m, so ⟨v⟩ = 39.4 km/h; the paper's scales "
        "(V_sc/V_g for L_g = 400 m times V_g of eq. i9, for L_g = 333 m), which explain the "
        "27 km/h at 5°, give 35.7 km/h here, still 0.7 km/h above the printed 35",
        explanation=lambda: _v_kmh_paper_scales("15deg"),
    ),
    # sec. "sslope" (35°)
    PublishedValue(
        "35deg-vsc-vg",
        "sslope",
        "V_sc/V_g at 35°",
        "0.2",
        lambda: _vsc_over_vg(35.0),
        R,
    ),
    # sec. "sec:gradient"
    PublishedValue(
        "alpha-c-v-peak-beta",
        "sec:gradient, eq. cr-angle",
        "β where v peaks in the run whose Φ peaks at Φ_c = 70° (SL, μ = 0.04)",
        "2",
        lambda: _at_speed_peak("beta"),
        R,
        unit="rad",
    ),
    PublishedValue(
        "alpha-c-v-peak-psi",
        "sec:gradient, eq. cr-angle",
        "Ψ there",
        "66",
        lambda: _at_speed_peak("psi"),
        N,
        unit="deg",
        note="the paper substitutes β ≈ 2, Ψ ≈ 66° into eq. cr-angle; in the model's "
        "asymptotic turn at α_c, Ψ = Φ is 68.5° where v peaks (Φ then peaks at 70°, β = 2.46)",
    ),
    # sec. "The effect of steering" (20°)
    PublishedValue(
        "20deg-steering",
        "The effect of steering",
        'steering angle Δβ that "is just enough to avoid the singularity" at 20°: the '
        "smallest with which the run completes its 20 turns",
        "45",
        smallest_steering_deg,
        N,
        unit="deg",
        note="bisection on Δβ with simulate_run. Below this angle every turn ends faster than "
        "it started until no balance exists (V_sc is exceeded); the paper itself runs this "
        "slope with Δβ = 30° (fig-tr-a). Δβ = 45° rather brings the asymptotic turn near the "
        "practical limits of sec. top-angle (g ≈ 3, Φ_c = 70°)",
        detail=_steering_detail,
    ),
    # sec. "sec:angulation" (360° turn)
    PublishedValue(
        "360-peak-angle",
        "sec:angulation",
        'peak inclination Φ of the angulated run ("≈67°")',
        "67",
        lambda: run("360-angulated").turns[0].summary.phi_max_deg,
        N,
        unit="deg",
        note="Φ peaks at 59.1°; the ski angle Ψ (the explanation: the paper's Φ panel "
        "showing Ψ) peaks at 66.0°, still 1° short",
        explanation=lambda: run("360-angulated").turns[0].summary.psi_max_deg,
    ),
    PublishedValue(
        "360-peak-beta",
        "sec:angulation",
        'β of that peak ("when β ≈ 130°")',
        "130",
        lambda: run("360-angulated").turns[0].summary.beta_at_R_min_deg,
        N,
        unit="deg",
        note="Ψ and Φ peak (and R is least) at β = 131.0°, 0.98° after the paper's 130°",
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
    return (
        abs(m) < 0.1,
        f"multiplier {m:.4f}: each turn removes {100 * (1 - abs(m)):.0f} % of the distance to v*",
    )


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


@functools.cache
def _withheld_values() -> dict[str, float]:
    return {w.key: w.compute() for w in WITHHELD}


def _claim_critical_range() -> tuple[bool, str]:
    # The paper's set of critical slopes: α_c,t of SL, GS (K = 0.075) and DH skis at
    # μ = 0.04, and α_c (Φ_c = 70°) of SL and DH at μ = 0.04 and 0.10; "8°–20°" as printed
    # covers [7.5°, 20.5°).
    values = {k: v for k, v in _withheld_values().items() if k != "alpha-ct-GS-printed"}
    outside = [f"{k} {v:.2f}°" for k, v in values.items() if not 7.5 <= v < 20.5]
    lo, hi = min(values.values()), max(values.values())
    evidence = f"the critical slopes range from {lo:.2f}° to {hi:.2f}°"
    if outside:
        evidence += "; outside 8°–20°: " + ", ".join(outside)
    return not outside, evidence


CLAIMS: tuple[PublishedClaim, ...] = (
    PublishedClaim(
        "critical-range",
        "abstract, Conclusions",
        "pure carving is possible only on relatively flat slopes, with the critical slope "
        "angle in the range of 8°–20°",
        _claim_critical_range,
        Verdict.NOT_REPRODUCED,
    ),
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


@dataclass(frozen=True)
class WithheldValue:
    """A result the paper reports but our copy withholds: what the code computes.

    Attributes
    ----------
    key, section, description : str
        Identifier, the paper's equation or section, and what the value is.
    search : SlopeSearch
        The runs searched over (K, μ, β_fin, ...).
    critical_inclination_deg : float or None
        None for α_c,t (eq. alpha-c: the steepest slope with an asymptotic turn);
        Φ_c [deg] for α_c (sec. "sec:gradient": the steepest slope whose
        asymptotic turn keeps Φ ≤ Φ_c).
    unit : str
        Unit of the value.
    """

    key: str
    section: str
    description: str
    search: SlopeSearch
    critical_inclination_deg: float | None = None
    unit: str = "deg"

    def compute(self) -> float:
        """The critical slope [deg] (NaN when the search finds none)."""
        if self.critical_inclination_deg is None:
            r = critical_slope_pure_carving(self.search)
        else:
            r, _phi = critical_gradient(self.search, self.critical_inclination_deg)
        return math.nan if r is None else r


def _pure(key: str, what: str, K: float) -> WithheldValue:
    return WithheldValue(key, "eq. alpha-c", f"α_c,t for {what}", SlopeSearch(K, 0.04))


def _phi70(key: str, what: str, K: float, mu: float) -> WithheldValue:
    return WithheldValue(
        key, "sec:gradient", f"α_c (Φ_c = 70°), {what}, μ = {mu:.2f}", SlopeSearch(K, mu), 70.0
    )


WITHHELD: tuple[WithheldValue, ...] = (
    _pure("alpha-ct-SL", "SL skis (K = 0.0325)", 0.0325),
    _pure("alpha-ct-GS", "GS skis (K = 30/400 = 0.075)", 0.075),
    _pure("alpha-ct-GS-printed", "K = 0.0875 (as printed)", 0.0875),
    _pure("alpha-ct-DH", "DH skis (K = 0.125)", 0.125),
    _phi70("alpha-c-SL-0.04", "SL", 0.0325, 0.04),
    _phi70("alpha-c-SL-0.10", "SL", 0.0325, 0.10),
    _phi70("alpha-c-DH-0.04", "DH", 0.125, 0.04),
    _phi70("alpha-c-DH-0.10", "DH", 0.125, 0.10),
)


def claim_verdict(holds: bool) -> Verdict:
    """The verdict of a statement: reproduced when the model bears it out."""
    return Verdict.REPRODUCED if holds else Verdict.NOT_REPRODUCED


def claim_rows() -> list[dict[str, object]]:
    """Every qualitative claim with the evidence, its verdict and whether that is the
    registered one (``status``: pass or fail)."""
    rows: list[dict[str, object]] = []
    for c in CLAIMS:
        holds, evidence = c.evaluate()
        verdict = claim_verdict(holds)
        rows.append(
            {
                "key": c.key,
                "section": c.section,
                "statement": c.statement,
                "evidence": evidence,
                "verdict": verdict.value,
                "registered": c.verdict.value,
                "status": "pass" if verdict is c.verdict else "fail",
            }
        )
    return rows


def validation_rows() -> list[dict[str, object]]:
    """Every published value with the computed value, the printed precision, the
    explanation's value, the verdict and whether that is the registered one (``status``)."""
    rows: list[dict[str, object]] = []
    for p in PUBLISHED:
        a = p.assess()
        rows.append(
            {
                "key": p.key,
                "section": p.section,
                "description": p.description,
                "paper": p.printed,
                "computed": a.computed,
                "explained": a.explained,
                "unit": p.unit,
                "tolerance": p.tolerance_text(),
                "verdict": a.verdict.value,
                "registered": p.verdict.value,
                "status": "pass" if a.verdict is p.verdict else "fail",
                "note": p.note,
                "detail": p.detail() if p.detail is not None else "",
            }
        )
    return rows
