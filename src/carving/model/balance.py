"""Balance laws: how the ski inclination Ψ follows the skier's inclination Φ.

Every law here has the form ``tan Ψ = η tan Φ + A`` and reaches the compiled
core as the two numbers (η, A).  With ``tan Ψ = sqrt(ξ² − 1)`` (eq. turn-r) and
``tan Φ = aξ + b`` (eq. turn-phi) it closes the equations of motion.

The root policy says what to do where the balance exists only with the skier
counter-inclined (below the lower speed limit of eq. cc2d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from carving.model.errors import check_choice, check_range


@dataclass(frozen=True)
class BalanceLaw:
    """The general law ``tan Ψ = η tan Φ + A``.

    Parameters
    ----------
    eta : float
        Angulation ratio η = tan Ψ / tan Φ [-], ≥ 1 (eq. ang-1).
    offset : float
        Angulation offset A = tan Θ(0) [-], ≥ 0 (eq. ang-2), Θ the angulation angle.
    """

    eta: float = 1.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "eta", check_range("eta", self.eta, 1.0))
        object.__setattr__(self, "offset", check_range("angulation_offset", self.offset, 0.0))

    @property
    def is_stacked(self) -> bool:
        """True for the stacked skier of the Ideal Carving Equation (Φ = Ψ)."""
        return self.eta == 1.0 and self.offset == 0.0

    @property
    def offset_deg(self) -> float:
        """The angulation at zero inclination, Θ(0) = arctan A [deg]."""
        return math.degrees(math.atan(self.offset))

    def describe(self) -> str:
        """A short human description."""
        if self.is_stacked:
            return "stacked (ICE, Φ = Ψ)"
        parts = []
        if self.eta != 1.0:
            parts.append(f"angulation ratio η = {self.eta:g}")
        if self.offset != 0.0:
            parts.append(f"angulation offset A = {self.offset:.4g} (Θ(0) = {self.offset_deg:.3g}°)")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, float | str]:
        """Law for files."""
        return {
            "law": self.kind,
            "eta": self.eta,
            "offset": self.offset,
            "offset_deg": self.offset_deg,
        }

    @property
    def kind(self) -> str:
        """``"stacked"``, ``"ratio"``, ``"offset"`` or ``"ratio+offset"``."""
        if self.is_stacked:
            return "stacked"
        if self.offset == 0.0:
            return "ratio"
        if self.eta == 1.0:
            return "offset"
        return "ratio+offset"


def stacked() -> BalanceLaw:
    """The stacked skier of the Ideal Carving Equation: Ψ = Φ (eq. DICE)."""
    return BalanceLaw(1.0, 0.0)


def angulation_ratio(eta: float) -> BalanceLaw:
    """Angulation with constant ratio ``tan Ψ = η tan Φ``, η ≥ 1 (eq. ang-1)."""
    return BalanceLaw(eta, 0.0)


def angulation_offset(offset: float) -> BalanceLaw:
    """Angulation ``tan Ψ = A + tan Φ`` with A = tan Θ(0) ≥ 0 (eq. ang-2)."""
    return BalanceLaw(1.0, offset)


def angulation_offset_from_angle(theta0_deg: float) -> BalanceLaw:
    """The offset law with A = tan Θ(0) for an angulation Θ(0) in [0, 90) [deg]."""
    t = check_range("angulation_offset_deg", theta0_deg, 0.0, 90.0, high_open=True, unit="deg")
    return BalanceLaw(1.0, math.tan(math.radians(t)))


class RootPolicy(Enum):
    """What to do below the lower speed limit, where ``a' + b' < 0``.

    ``PHYSICAL`` (default) ends a turn there and rejects an initial state there.
    ``SQUARED`` follows the root of the squared balance equation, which has the
    skier counter-inclined; the paper's 35° and steered runs need it
    (SPEC.md sec. 2), and results report the counter-inclined fraction.
    """

    PHYSICAL = "physical"
    SQUARED = "squared"

    @classmethod
    def parse(cls, value: str | RootPolicy) -> RootPolicy:
        """The policy named ``value`` (case-insensitive)."""
        if isinstance(value, RootPolicy):
            return value
        return cls(check_choice("root_policy", str(value), [p.value for p in cls]))
