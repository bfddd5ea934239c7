"""What a finite transition between two turns did: its numbers and its sampled path.

Energies are per unit mass in ``V_sc²`` (``m V_sc²`` = ``m g R_sc cos α`` for the
skier's mass m); the dissipation of a phase is the work of friction, lateral
resistance and drag, which equals its loss of kinetic plus potential energy
``(v_in² − v_out²)/2 + Δy tan α`` (``docs/transitions.md``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from carving.model.parameters import Scales
from carving.model.reasons import Termination

#: Phase labels of the samples of a transition's path.
PHASE_STRAIGHT = "straight"
PHASE_SKID = "skid"


@dataclass(frozen=True, eq=False)
class TransitionPath:
    """A transition's path sampled in its phases (arrays of equal length).

    Attributes
    ----------
    beta : ndarray
        Traverse angle of the velocity [rad]: β_fin on the crossover (the turn's own
        convention), ``β_s − δ`` in the skidded phase (the next turn's; δ the angle
        between the velocity and the skis, falling to 0).
    t : ndarray
        Time since the start of the run [T_sc].
    x, y : ndarray
        Position on the slope [R_sc].
    v : ndarray
        Speed [V_sc].
    phase : ndarray of str
        ``"straight"`` or ``"skid"`` for each sample.
    """

    beta: np.ndarray
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    v: np.ndarray
    phase: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            getattr(self, f.name).setflags(write=False)

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass(frozen=True)
class TransitionSummary:
    """The numbers of the transition after a turn.

    Attributes
    ----------
    reason : str
        ``completed``, or why the run ended in it (``stopped_in_transition``,
        ``skid_not_arrested``, ``step_limit``).
    steering_deg : float
        Δβ [deg].
    v_in, v_pivot, v_out : float
        Speed at the end of the turn, at the pivot (the end of the crossover) and at
        the start of the next turn [V_sc].
    crossover_duration, crossover_length : float
        Time [T_sc] and length [R_sc] of the straight crossover (0: none).
    crossover_dx, crossover_dy : float
        Its displacement across the slope and down the fall line [R_sc].
    crossover_dissipation : float
        Work of friction and drag on it [V_sc²].
    skidded : bool
        True when the pivot was a skidded phase.
    skid_duration, skid_length, skid_dx, skid_dy : float
        Time [T_sc], path length and displacement [R_sc] of the skidded phase.
    skid_friction_work, skid_lateral_work, skid_drag_work : float
        Work of the friction along the skis, of the lateral resistance and of the drag
        in it [V_sc²].
    skid_dissipation : float
        Their sum [V_sc²].
    pivot_dissipation : float
        What the pivot dissipated: the skidded phase's dissipation, or ``v_pivot²
        sin² Δβ / 2`` for the instantaneous pivot (eq. str2) [V_sc²].
    turn_dissipation : float
        What the carving turn before dissipated (friction and drag) [V_sc²].
    skid_share : float
        The skidded phase's share of the losses of the turn and its transition,
        ``skid_dissipation / (turn + crossover + pivot dissipation)`` [-].
    skid_steps : int
        Integrator steps of the skidded phase.
    """

    reason: str
    steering_deg: float
    v_in: float
    v_pivot: float
    v_out: float
    crossover_duration: float
    crossover_length: float
    crossover_dx: float
    crossover_dy: float
    crossover_dissipation: float
    skidded: bool
    skid_duration: float
    skid_length: float
    skid_dx: float
    skid_dy: float
    skid_friction_work: float
    skid_lateral_work: float
    skid_drag_work: float
    skid_dissipation: float
    pivot_dissipation: float
    turn_dissipation: float
    skid_share: float
    skid_steps: int

    @property
    def duration(self) -> float:
        """Time of the whole transition [T_sc]."""
        return self.crossover_duration + self.skid_duration

    @property
    def termination(self) -> Termination:
        """:attr:`reason` as the enumeration."""
        return Termination(self.reason)

    def as_dict(self, scales: Scales | None = None, mass: float | None = None) -> dict[str, Any]:
        """The summary as a flat dict with ``transition_`` keys, and dimensional twins
        (s, m, km/h; J with the skier's ``mass`` [kg]) when ``scales`` is given."""
        d = {f"transition_{k}": v for k, v in asdict(self).items()}
        if scales is not None:
            for key in ("v_in", "v_pivot", "v_out"):
                d[f"transition_{key}_kmh"] = scales.speed_kmh(getattr(self, key))
            for key in ("crossover_duration", "skid_duration"):
                d[f"transition_{key}_s"] = scales.time_s(getattr(self, key))
            for key in ("crossover_length", "skid_length", "crossover_dx", "crossover_dy",
                        "skid_dx", "skid_dy"):  # fmt: skip
                d[f"transition_{key}_m"] = scales.length_m(getattr(self, key))
            if mass is not None:
                joules = mass * scales.carving_speed**2
                for key in ("crossover_dissipation", "skid_dissipation", "pivot_dissipation"):
                    d[f"transition_{key}_J"] = joules * getattr(self, key)
        return d


@dataclass(frozen=True, eq=False)
class TransitionRecord:
    """The transition after a turn: its summary and its sampled path."""

    summary: TransitionSummary
    path: TransitionPath

    @property
    def completed(self) -> bool:
        """True when the next turn could start."""
        return self.summary.reason == Termination.COMPLETED.value


def dissipation(u_in: float, u_out: float, dy: float, tan_alpha: float) -> float:
    """Energy dissipated over a stretch [V_sc²]: the loss of kinetic plus potential
    energy, ``(u_in − u_out)/2 + dy tan α`` (dy down the fall line [R_sc])."""
    return 0.5 * (u_in - u_out) + dy * tan_alpha


def share(part: float, whole: float) -> float:
    """``part / whole``, 0 when there is nothing to share."""
    return part / whole if whole > 0.0 and math.isfinite(whole) else 0.0
