"""The balance at one instant, its sensitivity to angulation and its lateral stability.

Appendices "angulation-turn-r" (the effect of angulation on the turn radius)
and "stability" (lateral stability), and the effect of loading the inside ski
(appendix LIS, via :func:`carving.inside_ski_loading`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from carving.core.closure import lower_margin, upper_margin
from carving.core.system import closure_cos, coefficients_cos, g_force, pack_parameters
from carving.model.balance import BalanceLaw
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import ModelParameters
from carving.model.results import Turn

#: Largest speed [V_sc] and |β| [deg] taken: far beyond any balance (v ≤ 1 in the
#: Lower-C) and a single turn (β_ini + 360°), and v² stays a representable double.
MAX_SPEED = 1e6
MAX_TRAVERSE_DEG = 720.0


def _check_state(parameters: object, speed: object, traverse_deg: object) -> tuple[float, float]:
    if not isinstance(parameters, ModelParameters):
        raise ParameterError(
            "parameters", f"must be a ModelParameters, got {type(parameters).__name__}"
        )
    v = check_range("speed", speed, 0.0, MAX_SPEED, low_open=True, unit="V_sc")
    beta = check_range(
        "traverse_deg", traverse_deg, -MAX_TRAVERSE_DEG, MAX_TRAVERSE_DEG, unit="deg"
    )
    return v, beta


@dataclass(frozen=True)
class BalanceState:
    """The closure at one (v, β): radius, inclinations, load and margins.

    Attributes
    ----------
    R : float
        Turn radius [R_sc].
    psi_deg, phi_deg : float
        Ski inclination Ψ and effective-gravity inclination Φ [deg].
    angulation_deg : float
        Θ = Ψ − Φ [deg].
    g_force : float or None
        cos α / cos Φ [g]; None where the closure gives no turn (R ≤ 0, above
        the upper speed limit), where Φ = Ψ = 90° would need an unbounded force.
    lower_margin, upper_margin : float
        ``a' + b'`` and ``1 − a'² + min(b', 0)²``: both ≥ 0 for a physical balance.
    exists : bool
        True when both margins are non-negative (and the upper one positive).
    """

    R: float
    psi_deg: float
    phi_deg: float
    angulation_deg: float
    g_force: float | None
    lower_margin: float
    upper_margin: float

    @property
    def exists(self) -> bool:
        """True when this is a physical balance (no counter-inclination, not past V_sc)."""
        return self.lower_margin >= 0.0 and self.upper_margin > 0.0


def balance_state(
    parameters: ModelParameters,
    speed: float,
    traverse_deg: float,
    balance: BalanceLaw | None = None,
) -> BalanceState:
    """The closure of the model at speed v [V_sc] in (0, 1e6] and traverse angle β [deg]
    in [−720, 720], for a balance law (default stacked)."""
    if balance is not None and not isinstance(balance, BalanceLaw):
        raise ParameterError("balance", f"must be a BalanceLaw, got {type(balance).__name__}")
    v, beta_deg = _check_state(parameters, speed, traverse_deg)
    law = (balance or BalanceLaw()).at(beta_deg)  # a law that varies with β: the one here
    cos_beta = math.cos(math.radians(beta_deg))
    p = pack_parameters(
        parameters.tan_alpha,
        parameters.friction,
        parameters.sidecut_parameter,
        law.eta,
        law.offset,
        load=law.load,
    )
    ap, bp, _b = coefficients_cos(cos_beta, v * v, p)
    R, _b, r_tan_phi, r_over_cos = closure_cos(cos_beta, v * v, p)
    lm, um = lower_margin(ap, bp), upper_margin(ap, bp)
    if R <= 0.0:
        return BalanceState(R, 90.0, 90.0, 0.0, None, lm, um)
    psi = math.degrees(math.acos(min(R, 1.0)))
    phi = math.degrees(math.atan2(r_tan_phi, R))
    g = g_force(R, r_over_cos, math.cos(parameters.slope))
    return BalanceState(R, psi, phi, psi - phi, g, lm, um)


def radius_angulation_sensitivity(
    parameters: ModelParameters, speed: float, traverse_deg: float, eta: float
) -> float:
    """dR/dη [R_sc] of the angulation-ratio law at (v, β) (appendix "angulation-turn-r").

    Differentiating ``sqrt(ξ² − 1) = η (aξ + b)`` gives
    ``dξ/dη = (aξ + b) sqrt(ξ² − 1) / (ξ − ηa sqrt(ξ² − 1))``, so
    ``dR/dη = −R² dξ/dη``.  The denominator is the paper's S(ξ), positive for
    ``ηa < 1``: more angulation, a tighter turn.  (The paper's eq. atr-1
    carries η twice, ``η(a'ξ + b')`` with ``a' = ηa``; this is the equation of
    ang-1 it derives from.)  ``speed`` and ``traverse_deg`` as in :func:`balance_state`,
    η in [1, 1e6]; the state must have a physical balance with ``S(ξ) ≠ 0``.
    """
    law = BalanceLaw(eta, 0.0)
    speed, traverse_deg = _check_state(parameters, speed, traverse_deg)
    st = balance_state(parameters, speed, traverse_deg, law)
    if not st.exists:
        raise ParameterError(
            "speed",
            f"= {speed:.6g} V_sc has no physical balance at beta = {traverse_deg:g} deg "
            "(outside the speed limits of eqs. cc2d, cc2da)",
        )
    xi = 1.0 / st.R
    a = speed * speed
    b = -math.cos(math.radians(traverse_deg)) * parameters.tan_alpha
    s = math.sqrt(max(xi * xi - 1.0, 0.0))
    denominator = xi - law.eta * a * s
    if denominator == 0.0:
        raise ParameterError(
            "speed", f"= {speed:.6g} V_sc makes S(xi) = 0 (eta a = 1): dR/deta is singular"
        )
    dxi = (a * xi + b) * s / denominator
    return -st.R * st.R * dxi


@dataclass(frozen=True, eq=False)
class LateralStability:
    """Lateral stability along a turn (appendix "stability"), one value per sample.

    Attributes
    ----------
    beta_deg : ndarray
        β of the samples [deg].
    ratio : ndarray
        ``δ tan Φ / δ tan Ψ = a sin Ψ₀`` (eq. ls-4) for a change of Ψ at fixed velocity.
    dphi_dpsi : ndarray
        ``δΦ / δΨ = a sin Ψ cos²Φ / cos²Ψ``; the balance is unstable where it is
        below 1 (eq. ls-1), which carving (a < 1) always is for a stacked skier.
    restoring_angulation : ndarray
        ``δψ / δΨ = 1 − δΦ/δΨ``: the change of angulation per unit disturbance
        of Ψ that restores the balance (sec. "Angulated position").
    """

    beta_deg: np.ndarray
    ratio: np.ndarray
    dphi_dpsi: np.ndarray
    restoring_angulation: np.ndarray

    @property
    def unstable(self) -> np.ndarray:
        """True where the balance is unstable (δΦ/δΨ < 1)."""
        return self.dphi_dpsi < 1.0

    @property
    def unstable_fraction(self) -> float:
        """Fraction of the samples where the balance is unstable."""
        return float(np.mean(self.unstable)) if self.unstable.size else 0.0


def lateral_stability(turn: Turn) -> LateralStability:
    """Lateral stability of every sample of a turn (appendix "stability")."""
    if not isinstance(turn, Turn):
        raise ParameterError("turn", f"must be a Turn, got {type(turn).__name__}")
    s = turn.samples
    a = s.v**2
    ratio = a * np.sin(s.psi)
    with np.errstate(divide="ignore", invalid="ignore"):
        dphi = ratio * np.cos(s.phi) ** 2 / np.cos(s.psi) ** 2
    return LateralStability(s.beta_deg, ratio, dphi, 1.0 - dphi)
