"""Transitions between linked turns (secs. "Ideal carving solutions", "The effect of steering").

The paper's transition is instantaneous: the next turn starts where the last one ended
(eqs. str1, str2).  Two optional phases make it finite (``docs/transitions.md``): a
:class:`Crossover`, a straight run on flat skis of given duration or length before the
pivot, and a :class:`SkiddedPivot`, a sideways slide on the pivoted skis, resisted by
the snow, instead of the instantaneous loss of the speed across them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from carving.model.errors import ParameterError, check_range

if TYPE_CHECKING:
    import numpy as np

#: Longest crossover accepted, in duration [T_sc] and in length [R_sc]: far beyond any
#: transition between turns (tenths of a second, a few metres), small enough that the
#: closed forms stay finite.
MAX_CROSSOVER = 1e3
#: Valid range of the lateral resistance C of a skidded phase [-]: (0, 1000].
LATERAL_RESISTANCE_RANGE = (0.0, 1e3)
#: The lateral resistance of :class:`SkiddedPivot` when none is given [-]: a ski
#: scraping sideways over prepared snow meets a resistance of the order of its normal
#: force (C = 1 decelerates the slide by g cos α, a hockey stop); 0.5 is the middle of
#: the order of magnitude, between μ-like gliding (C → μ) and a ploughing edge (C ≳ 1).
DEFAULT_LATERAL_RESISTANCE = 0.5


@dataclass(frozen=True)
class Crossover:
    """A straight crossover between turns: flat skis, a straight path in the direction
    the turn ended, only gravity along it, the flat-ski friction μ g cos α and drag.

    Give its duration or its length (not both); both zero (the default) is the paper's
    instantaneous transition.

    Parameters
    ----------
    duration : float
        Duration [T_sc], in [0, 1000] (:data:`MAX_CROSSOVER`).
    length : float
        Length along the path [R_sc], in [0, 1000].
    """

    duration: float = 0.0
    length: float = 0.0

    def __post_init__(self) -> None:
        d = check_range("duration", self.duration, 0.0, MAX_CROSSOVER, unit="T_sc")
        s = check_range("length", self.length, 0.0, MAX_CROSSOVER, unit="R_sc")
        if d > 0.0 and s > 0.0:
            raise ParameterError(
                "length", f"must be 0 when duration is given (one of the two), got {s:g}"
            )
        object.__setattr__(self, "duration", d)
        object.__setattr__(self, "length", s)

    @property
    def is_instantaneous(self) -> bool:
        """True when the crossover takes no time (the paper's transition)."""
        return self.duration == 0.0 and self.length == 0.0

    def describe(self) -> str:
        """A short human description."""
        if self.duration > 0.0:
            return f"straight crossover of {self.duration:g} T_sc"
        return f"straight crossover of {self.length:g} R_sc" if self.length > 0.0 else ""


@dataclass(frozen=True)
class SkiddedPivot:
    """The pivot by Δβ as a skidded phase: the skis keep their direction while the skier
    slides sideways; the snow's lateral resistance, a Coulomb force ``C N`` across the
    skis (N the normal force), turns the velocity towards them and dissipates energy
    until it is aligned and carving resumes.  As C → ∞ it is the instantaneous pivot of
    eq. str2 (v → v cos Δβ).

    Parameters
    ----------
    lateral_resistance : float
        C [-], in (0, 1000] (:data:`LATERAL_RESISTANCE_RANGE`); default
        :data:`DEFAULT_LATERAL_RESISTANCE`.
    """

    lateral_resistance: float = DEFAULT_LATERAL_RESISTANCE

    def __post_init__(self) -> None:
        lo, hi = LATERAL_RESISTANCE_RANGE
        object.__setattr__(
            self,
            "lateral_resistance",
            check_range("lateral_resistance", self.lateral_resistance, lo, hi, low_open=True),
        )


@dataclass(frozen=True)
class Transition:
    """Transition with steering angle Δβ, instantaneous unless given finite phases.

    At the end of a turn (β_fin, v_fin) the next turn starts with
    ``β_ini = (180° − β_fin) + Δβ`` and ``v_ini = v_fin cos Δβ`` (eqs. str1,
    str2), position and time unchanged, direction reversed.  Δβ = 0 is the ideal
    transition ``β → 180° − β``.

    With a ``crossover`` the skier first runs straight on flat skis, and the pivot
    happens at its end; with ``skid`` the pivot is a skidded phase instead of the
    instantaneous loss of eq. str2.  Both move the skier and take time; the next turn
    still starts at ``β_ini = (180° − β_fin) + Δβ``.

    Parameters
    ----------
    steering_deg : float
        Steering angle Δβ [deg], in [0, 90).
    crossover : Crossover
        The straight phase before the pivot (default: none).
    skid : SkiddedPivot or None
        The skidded phase of the pivot; None (default): instantaneous (eq. str2).
    """

    steering_deg: float = 0.0
    crossover: Crossover = field(default_factory=Crossover)
    skid: SkiddedPivot | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "steering_deg",
            check_range("steering_deg", self.steering_deg, 0.0, 90.0, high_open=True, unit="deg"),
        )
        if not isinstance(self.crossover, Crossover):
            raise ParameterError("crossover", "must be a Crossover")
        if self.skid is not None and not isinstance(self.skid, SkiddedPivot):
            raise ParameterError("skid", "must be a SkiddedPivot or None")

    @property
    def is_instantaneous(self) -> bool:
        """True for the paper's transition: no crossover and an instantaneous pivot
        (a skidded phase without steering is instantaneous too)."""
        return self.crossover.is_instantaneous and (self.skid is None or self.steering_deg == 0)

    def with_steering(self, steering_deg: float) -> Transition:
        """The same phases with another steering angle Δβ [deg] (per-turn controls)."""
        return Transition(steering_deg, self.crossover, self.skid)

    def core_vector(self) -> np.ndarray:
        """The transition vector of the compiled core (:mod:`carving.core.linked`)."""
        from carving.core.linked import transition_vector  # the core loads numba: on use

        lateral = math.inf if self.skid is None else self.skid.lateral_resistance
        c = self.crossover
        return transition_vector(self.steering, c.duration, c.length, lateral)

    @property
    def steering(self) -> float:
        """Δβ [rad]."""
        return math.radians(self.steering_deg)

    @property
    def is_ideal(self) -> bool:
        """True for the ideal transition (Δβ = 0)."""
        return self.steering_deg == 0.0

    def restart_deg(self, turn_end_deg: float) -> float:
        """β_ini of the next turn [deg] for a turn ending at β_fin = ``turn_end_deg`` [deg],
        in [0, 540] (a single turn ends by β_ini + 360°)."""
        b1 = check_range("turn_end_deg", turn_end_deg, 0.0, 540.0, unit="deg")
        return 180.0 - b1 + self.steering_deg

    def check_turn_end(self, turn_end_deg: float) -> None:
        """Raise unless the next turn starts before β_fin: ``180° − β_fin + Δβ < β_fin``,
        i.e. ``β_fin > 90° + Δβ/2`` (eq. str1).  The message blames β_fin when it is in
        the Upper-C or the transition is ideal, and the steering angle otherwise.
        ``turn_end_deg`` [deg] must be a number in [0, 540]."""
        b1 = check_range("turn_end_deg", turn_end_deg, 0.0, 540.0, unit="deg")
        if self.restart_deg(b1) < b1:
            return
        low = 90.0 + 0.5 * self.steering_deg
        if self.is_ideal or b1 <= 90.0:
            raise ParameterError(
                "turn_end_deg",
                f"must be in ({low:.6g}, 180) [deg] for linked turns with steering "
                f"{self.steering_deg:g} deg (the next turn starts at 180 - beta_fin + "
                f"steering, which must be below beta_fin), got {b1:.6g}",
            )
        raise ParameterError(
            "steering_deg",
            f"must be in [0, {2.0 * b1 - 180.0:.6g}) [deg] for beta_fin = {b1:g} deg (the next "
            f"turn starts at 180 - beta_fin + steering, which must be below beta_fin), got "
            f"{self.steering_deg:.6g}",
        )

    def speed_factor(self) -> float:
        """v_ini / v_fin = cos Δβ [-]."""
        return math.cos(self.steering)

    def describe(self) -> str:
        """A short human description."""
        text = "ideal" if self.is_ideal else f"steered, Δβ = {self.steering_deg:g}°"
        if self.skid is not None and not self.is_ideal:
            text += f" (skidded, lateral resistance {self.skid.lateral_resistance:g})"
        extra = self.crossover.describe()
        return f"{text}, {extra}" if extra else text


def ideal_transition() -> Transition:
    """The ideal transition: β → 180° − β, speed unchanged."""
    return Transition(0.0)


def steered_transition(steering_deg: float) -> Transition:
    """A steered (skidded) transition with steering angle Δβ [deg] (eqs. str1, str2)."""
    return Transition(steering_deg)
