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
from typing import Any

from carving.model.errors import ParameterError, check_choice, check_range
from carving.model.parameters import MAX_ETA
from carving.model.schedules import Piece, Schedule, check_schedule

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
    eta_schedule, offset_schedule : Schedule or None
        η or A as a function of β through the turn (:mod:`carving.model.schedules`),
        with values in the ranges of ``eta`` and ``offset``; None (the default): the
        constant ``eta`` or ``offset``.  A scheduled quantity's constant field is not
        used and must keep its default (1 or 0).  Analyses in closed form that need
        one value take the law at a β (:meth:`at`) or refuse a schedule
        (:meth:`require_constant`).
    """

    eta: float = 1.0
    offset: float = 0.0
    load: float = 0.0
    eta_schedule: Schedule | None = None
    offset_schedule: Schedule | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "eta", check_range("eta", self.eta, 1.0, MAX_ETA))
        object.__setattr__(
            self, "offset", check_range("angulation_offset", self.offset, 0.0, MAX_OFFSET)
        )
        object.__setattr__(
            self, "load", check_range("inside_ski_load", self.load, 0.0, 1.0, high_open=True)
        )
        if self.eta_schedule is not None:
            check_schedule("eta", self.eta_schedule, 1.0, MAX_ETA)
            if self.eta != 1.0:
                raise ParameterError("eta", "cannot be given with eta_schedule: give one")
        if self.offset_schedule is not None:
            check_schedule("angulation_offset", self.offset_schedule, 0.0, MAX_OFFSET)
            if self.offset != 0.0:
                raise ParameterError(
                    "angulation_offset", "cannot be given with offset_schedule: give one"
                )

    @property
    def is_scheduled(self) -> bool:
        """True where η or A varies through the turn (a schedule)."""
        return self.eta_schedule is not None or self.offset_schedule is not None

    def at(self, beta_deg: float) -> BalanceLaw:
        """The constant law that holds at traverse angle β [deg] (this law if constant)."""
        if not self.is_scheduled:
            return self
        b = check_range("beta_deg", beta_deg, -720.0, 720.0, unit="deg")
        eta = self.eta if self.eta_schedule is None else self.eta_schedule.value_at(b)
        off = self.offset if self.offset_schedule is None else self.offset_schedule.value_at(b)
        return BalanceLaw(eta, off, self.load)

    def require_constant(self, what: str) -> BalanceLaw:
        """This law, or a :class:`ParameterError` naming the scheduled quantity if
        ``what`` (an analysis in closed form) cannot take a law that varies with β."""
        if self.is_scheduled:
            name = "eta" if self.eta_schedule is not None else "angulation_offset"
            raise ParameterError(
                name, f"is a schedule; {what} needs a constant balance law (give a number)"
            )
        return self

    def pieces(self) -> tuple[list[Piece], list[Piece]]:
        """η and A as linear pieces over β in [0°, 360°] (one piece where constant)."""
        eta = [(0.0, 360.0, self.eta, self.eta)]
        off = [(0.0, 360.0, self.offset, self.offset)]
        return (
            eta if self.eta_schedule is None else self.eta_schedule.pieces(),
            off if self.offset_schedule is None else self.offset_schedule.pieces(),
        )

    @property
    def is_stacked(self) -> bool:
        """True for the stacked skier of the Ideal Carving Equation (Φ = Ψ)."""
        return self.eta == 1.0 and self.offset == 0.0 and self.load == 0.0 and not self.is_scheduled

    @property
    def offset_deg(self) -> float:
        """The angulation at zero inclination, Θ(0) = arctan A [deg]."""
        return math.degrees(math.atan(self.offset))

    def describe(self) -> str:
        """A short human description."""
        if self.is_stacked:
            return "stacked (ICE, Φ = Ψ)"
        parts = []
        if self.eta_schedule is not None:
            parts.append(f"angulation ratio η = {self.eta_schedule.describe()}")
        elif self.eta != 1.0:
            parts.append(f"angulation ratio η = {self.eta:g}")
        if self.offset_schedule is not None:
            deg = self.offset_schedule.mapped(lambda a: math.degrees(math.atan(a)))
            parts.append(f"angulation offset Θ(0) [deg] = {deg.describe()}")
        elif self.offset != 0.0:
            parts.append(f"angulation offset A = {self.offset:.4g} (Θ(0) = {self.offset_deg:.3g}°)")
        if self.load != 0.0:
            parts.append(f"inside-ski loading λ = {self.load:.4g}")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, Any]:
        """Law for files.  A scheduled η or A is written as its text form (``eta``,
        ``offset``, ``offset_deg``), with the schedule itself under ``eta_schedule`` or
        ``offset_schedule`` (A values; :meth:`Schedule.as_dict`)."""
        out: dict[str, Any] = {
            "law": self.kind,
            "eta": self.eta,
            "offset": self.offset,
            "offset_deg": self.offset_deg,
            "inside_ski_load": self.load,
        }
        if self.eta_schedule is not None:
            out["eta"] = self.eta_schedule.text()
            out["eta_schedule"] = self.eta_schedule.as_dict()
        if self.offset_schedule is not None:
            out["offset"] = self.offset_schedule.text()
            deg = self.offset_schedule.mapped(lambda a: math.degrees(math.atan(a)))
            out["offset_deg"] = deg.text()
            out["offset_schedule"] = self.offset_schedule.as_dict()
        return out

    @property
    def kind(self) -> str:
        """``"stacked"`` or the terms present joined by ``+``: ``"ratio"``, ``"offset"``,
        ``"inside-ski"`` (e.g. ``"ratio+offset"``), with ``+schedule`` where η or A
        varies through the turn."""
        if self.is_stacked:
            return "stacked"
        terms = [
            name
            for name, on in (
                ("ratio", self.eta != 1.0 or self.eta_schedule is not None),
                ("offset", self.offset != 0.0 or self.offset_schedule is not None),
                ("inside-ski", self.load != 0.0),
            )
            if on
        ]
        return "+".join(terms) + ("+schedule" if self.is_scheduled else "")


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
