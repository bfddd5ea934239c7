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

from carving.model.errors import ParameterError, check_choice, check_range
from carving.model.parameters import MAX_ETA

#: Largest angulation offset A = tan Θ(0) [-] (Θ(0) = 89.94°), for the reason of
#: :data:`carving.model.parameters.MAX_ETA`.
MAX_OFFSET = 1e3
#: Largest Θ(0) [deg]: tan 89.94° = 955, just below :data:`MAX_OFFSET` (a round angle, so
#: that its tangent cannot round above the offset's range).
MAX_OFFSET_DEG = 89.94


@dataclass(frozen=True)
class BalanceLaw:
    """The general law ``tan Ψ = η tan Φ + A + λ sec Ψ``.

    Parameters
    ----------
    eta : float
        Angulation ratio η = tan Ψ / tan Φ [-], in [1, 1000] (eq. ang-1).
    offset : float
        Angulation offset A = tan Θ(0) [-], in [0, 1000] (eq. ang-2), Θ the angulation
        angle.
    load : float
        Inside-ski loading term λ = a w / L [-], in [0, 1) (appendix LIS; see
        :func:`inside_ski_loading`).  With ``sec Ψ = ξ`` it adds λ to ``a'``.
    """

    eta: float = 1.0
    offset: float = 0.0
    load: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "eta", check_range("eta", self.eta, 1.0, MAX_ETA))
        object.__setattr__(
            self, "offset", check_range("angulation_offset", self.offset, 0.0, MAX_OFFSET)
        )
        object.__setattr__(
            self, "load", check_range("inside_ski_load", self.load, 0.0, 1.0, high_open=True)
        )

    @property
    def is_stacked(self) -> bool:
        """True for the stacked skier of the Ideal Carving Equation (Φ = Ψ)."""
        return self.eta == 1.0 and self.offset == 0.0 and self.load == 0.0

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
        if self.load != 0.0:
            parts.append(f"inside-ski loading λ = {self.load:.4g}")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, float | str]:
        """Law for files."""
        return {
            "law": self.kind,
            "eta": self.eta,
            "offset": self.offset,
            "offset_deg": self.offset_deg,
            "inside_ski_load": self.load,
        }

    @property
    def kind(self) -> str:
        """``"stacked"`` or the terms present joined by ``+``: ``"ratio"``, ``"offset"``,
        ``"inside-ski"`` (e.g. ``"ratio+offset"``)."""
        if self.is_stacked:
            return "stacked"
        terms = [
            name
            for name, on in (
                ("ratio", self.eta != 1.0),
                ("offset", self.offset != 0.0),
                ("inside-ski", self.load != 0.0),
            )
            if on
        ]
        return "+".join(terms)


def stacked() -> BalanceLaw:
    """The stacked skier of the Ideal Carving Equation: Ψ = Φ (eq. DICE)."""
    return BalanceLaw(1.0, 0.0)


def angulation_ratio(eta: float) -> BalanceLaw:
    """Angulation with constant ratio ``tan Ψ = η tan Φ``, η in [1, 1000] (eq. ang-1)."""
    return BalanceLaw(eta, 0.0)


def angulation_offset(offset: float) -> BalanceLaw:
    """Angulation ``tan Ψ = A + tan Φ`` with A = tan Θ(0) in [0, 1000] (eq. ang-2)."""
    return BalanceLaw(1.0, offset)


def inside_ski_loading(
    fraction: float, stance_width: float = 0.25, edge_to_cm: float = 1.0
) -> BalanceLaw:
    """Balance with part of the load on the inside ski (appendix LIS).

    With a fraction ``a`` of the load on the inside ski, the effective gravity
    points from the centre of mass (CM) to a point a fraction ``a`` of the way
    from the inside edge of the outside ski to that of the inside ski (eq. ap2).
    If the CM lies a distance L from the outside ski's edge along the ski
    normal (at the ski inclination Ψ) and the inside edge is a distance w
    further into the turn along the slope, then in the frontal plane
    ``tan Φ = (L sin Ψ − a w) / (L cos Ψ)``, i.e.

        tan Ψ = tan Φ + λ sec Ψ,   λ = a w / L,

    so that Φ < Ψ, as the paper states.  Since ``sec Ψ = ξ`` this is the
    stacked law with ``a' = v² + λ``: the upper speed limit falls to
    ``V_sc sqrt(1 − λ)`` and the lower one to ``v² ≥ cos β tan α − λ``.

    Parameters
    ----------
    fraction : float
        Fraction a of the load on the inside ski, in [0, 1].
    stance_width : float
        Distance w between the inside edges of the two skis [m], > 0
        (0.25 m is a typical race stance).
    edge_to_cm : float
        Distance L from the outside ski's edge to the CM [m], > 0
        (about 1 m for an adult skier).
    """
    a = check_range("fraction", fraction, 0.0, 1.0)
    w = check_range("stance_width", stance_width, 0.0, low_open=True, unit="m")
    L = check_range("edge_to_cm", edge_to_cm, 0.0, low_open=True, unit="m")
    if not a * w / L < 1.0:
        raise ParameterError(
            "stance_width",
            f"must be < edge_to_cm / fraction = {L / a:.6g} [m] (the loading term "
            f"fraction * stance_width / edge_to_cm must be < 1), got {w:.6g}",
        )
    return BalanceLaw(1.0, 0.0, a * w / L)


def angulation_offset_from_angle(theta0_deg: float) -> BalanceLaw:
    """The offset law with A = tan Θ(0) for an angulation Θ(0) [deg] in [0, 89.94]
    (:data:`MAX_OFFSET_DEG`: tan Θ(0) at most :data:`MAX_OFFSET`)."""
    t = check_range("angulation_offset_deg", theta0_deg, 0.0, MAX_OFFSET_DEG, unit="deg")
    return BalanceLaw(1.0, math.tan(math.radians(t)))


class RootPolicy(Enum):
    """What to do below the lower speed limit, where ``a' + b' < 0``.

    ``PHYSICAL`` (default) ends a turn there and rejects an initial state there.
    ``SQUARED`` follows the root of the squared balance equation, which has the
    skier counter-inclined; the paper's 35° and steered runs need it (they start
    below the lower speed limit, secs. "sslope" and "The effect of steering", yet
    the paper integrates them; see the docs' "Ambiguities" page, "The root policy"),
    and results report the counter-inclined fraction.
    """

    PHYSICAL = "physical"
    SQUARED = "squared"

    @classmethod
    def parse(cls, value: str | RootPolicy) -> RootPolicy:
        """The policy named ``value`` (case-insensitive)."""
        if isinstance(value, RootPolicy):
            return value
        return cls(check_choice("root_policy", str(value), [p.value for p in cls]))
