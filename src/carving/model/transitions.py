"""Transitions between linked turns (secs. "Ideal carving solutions", "The effect of steering")."""

from __future__ import annotations

import math
from dataclasses import dataclass

from carving.model.errors import ParameterError, check_range


@dataclass(frozen=True)
class Transition:
    """Instantaneous transition with steering angle Δβ.

    At the end of a turn (β_fin, v_fin) the next turn starts with
    ``β_ini = (180° − β_fin) + Δβ`` and ``v_ini = v_fin cos Δβ`` (eqs. str1,
    str2), position and time unchanged, direction reversed.  Δβ = 0 is the ideal
    transition ``β → 180° − β``.

    Parameters
    ----------
    steering_deg : float
        Steering angle Δβ [deg], in [0, 90).
    """

    steering_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "steering_deg",
            check_range("steering_deg", self.steering_deg, 0.0, 90.0, high_open=True, unit="deg"),
        )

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
        return "ideal" if self.is_ideal else f"steered, Δβ = {self.steering_deg:g}°"


def ideal_transition() -> Transition:
    """The ideal transition: β → 180° − β, speed unchanged."""
    return Transition(0.0)


def steered_transition(steering_deg: float) -> Transition:
    """A steered (skidded) transition with steering angle Δβ [deg] (eqs. str1, str2)."""
    return Transition(steering_deg)
