"""Why a turn or a run ended: an enumeration with a human message."""

from __future__ import annotations

from enum import Enum
from functools import cache


class Termination(Enum):
    """How a turn (and hence a run) ended.

    The value is the name used in files (JSON, CSV) and on the command line.
    """

    COMPLETED = "completed"
    LOWER_SPEED_LIMIT = "lower_speed_limit"
    NO_BALANCE = "no_balance"
    STOPPED = "stopped"
    INCLINATION_LIMIT = "inclination_limit"
    G_FORCE_LIMIT = "g_force_limit"
    SKI_BENDING_LIMIT = "ski_bending_limit"
    SNOW_SHEAR_LIMIT = "snow_shear_limit"
    AIRBORNE = "airborne"
    END_OF_TERRAIN = "end_of_terrain"
    STEP_LIMIT = "step_limit"
    STEP_UNDERFLOW = "step_underflow"
    STOPPED_IN_TRANSITION = "stopped_in_transition"
    SKID_NOT_ARRESTED = "skid_not_arrested"

    @property
    def code(self) -> int:
        """The compiled core's code for this reason."""
        return _codes()[self]

    @classmethod
    def from_code(cls, code: int) -> Termination:
        """The reason for a compiled core's termination code."""
        return _reasons()[int(code)]

    @property
    def message(self) -> str:
        """One sentence saying what happened, in the paper's terms."""
        return _MESSAGES[self]

    @property
    def completed(self) -> bool:
        """True when the turn reached its end angle β_fin."""
        return self is Termination.COMPLETED


@cache
def _codes() -> dict[Termination, int]:
    """The compiled core's code of each reason (imported on first use: listing or
    naming reasons compiles and loads nothing)."""
    from carving.core import events, transition_phase

    return {
        Termination.COMPLETED: events.COMPLETED,
        Termination.LOWER_SPEED_LIMIT: events.LOWER_SPEED_LIMIT,
        Termination.NO_BALANCE: events.NO_BALANCE,
        Termination.STOPPED: events.STOPPED,
        Termination.INCLINATION_LIMIT: events.INCLINATION_LIMIT,
        Termination.G_FORCE_LIMIT: events.G_FORCE_LIMIT,
        Termination.SKI_BENDING_LIMIT: events.SKI_BENDING_LIMIT,
        Termination.SNOW_SHEAR_LIMIT: events.SNOW_SHEAR_LIMIT,
        Termination.AIRBORNE: events.AIRBORNE,
        Termination.END_OF_TERRAIN: events.END_OF_TERRAIN,
        Termination.STEP_LIMIT: events.STEP_LIMIT,
        Termination.STEP_UNDERFLOW: events.STEP_UNDERFLOW,
        Termination.STOPPED_IN_TRANSITION: transition_phase.TRANSITION_STOPPED,
        Termination.SKID_NOT_ARRESTED: transition_phase.SKID_NOT_ARRESTED,
    }


@cache
def _reasons() -> dict[int, Termination]:
    """The reason of each code of the compiled core."""
    return {v: k for k, v in _codes().items()}


_MESSAGES = {
    Termination.COMPLETED: "the turn reached its end angle",
    Termination.LOWER_SPEED_LIMIT: (
        "the speed fell below the lower speed limit (eq. cc2d): balance would need the "
        "skier counter-inclined"
    ),
    Termination.NO_BALANCE: (
        "no balance exists: the Ideal Carving Equation has no root at this speed and angle "
        "(for a stacked skier on a plane, after the speed exceeded V_sc: eqs. cc1d, cc2da)"
    ),
    Termination.STOPPED: "the skier stopped: the speed fell to zero",
    Termination.INCLINATION_LIMIT: "the inclination Φ reached the set maximum",
    Termination.G_FORCE_LIMIT: "the g-force reached the set maximum",
    Termination.SKI_BENDING_LIMIT: "the turn radius fell to the smallest the skis can bend to",
    Termination.SNOW_SHEAR_LIMIT: "the shear stress on the snow reached its critical value",
    Termination.AIRBORNE: (
        "the skier left the snow: over a crest the normal acceleration (gravity's normal "
        "component plus the curvature term) fell to zero (docs/terrain.md)"
    ),
    Termination.END_OF_TERRAIN: "the turn reached the end of the terrain profile",
    Termination.STEP_LIMIT: "the solver stopped: the step limit was reached",
    Termination.STEP_UNDERFLOW: "the solver stopped: the step size fell below resolution",
    Termination.STOPPED_IN_TRANSITION: (
        "the skier stopped in the transition (the straight crossover or, along the skis, "
        "the skidded phase) before the next turn could start"
    ),
    Termination.SKID_NOT_ARRESTED: (
        "the skidded phase cannot end: gravity across the pivoted skis exceeds the snow's "
        "lateral resistance, so the sideways slide is never arrested"
    ),
}
