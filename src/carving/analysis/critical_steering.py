"""The critical steering angle: how much steering keeps linked turns settling on a steep slope.

On a slope steeper than the critical slope of pure carving α_c,t (eq. alpha-c) every
carved turn ends faster than it started and no asymptotic turn exists.  Steering the
skis in the transitions (eqs. str1, str2: the next turn starts at
``β = 180° − β_fin + Δβ`` with the speed ``v_fin cos Δβ``) takes speed off every turn
and moves its start up the slope, so from some steering angle on the runs settle into
an asymptotic turn again.  The *critical steering angle* Δβ_c is the smallest steering
angle for which the turn map (:mod:`carving.analysis.cycle`) has a stable fixed point.

Search.  The existence of the asymptotic turn is evaluated at Δβ = 0 (on a slope where
pure carving settles, Δβ_c = 0), then at Δβ = 1°, 2°, 3°, ... (steps of
:data:`STEERING_STEP_DEG`) up to the largest steering angle the turn end allows
(``Δβ < 2 β_fin − 180°``, eq. str1, and below 90°), and the first step where it exists
is refined by bisection on existence (:func:`scipy.optimize.bisect` through
:func:`carving.analysis.roots.bisect_boundary`) to ``tol_deg``.  The search is bounded:
at most 90 steps and one bisection of at most 100 halvings.  It assumes, as the paper's
steered runs show (sec. "steering"), that once steering is enough more steering is too
within a step; the steps make a window of existence narrower than 1° invisible.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from carving.analysis.cycle import AsymptoticTurn, asymptotic_turn
from carving.analysis.roots import bisect_boundary
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import Scales
from carving.model.setup import RunSetup, SolverOptions

#: Step of the walk up in steering angle [deg].
STEERING_STEP_DEG = 1.0
#: Steering angles are searched strictly below this [deg] (eq. str1 needs Δβ < 90°).
MAX_STEERING_DEG = 90.0
#: Margin kept below the largest steering angle a turn end allows [deg].
STEERING_MARGIN_DEG = 1e-6


@dataclass(frozen=True, eq=False)
class CriticalSteering:
    """The critical steering angle Δβ_c of a run, or why there is none.

    Attributes
    ----------
    slope_deg : float
        The slope α [deg].
    steering_c_deg : float or None
        Δβ_c [deg]: the smallest steering angle (to ``tol_deg``) whose linked turns
        settle into an asymptotic turn; 0 when pure carving settles already; None when
        no steering angle below the largest allowed does.
    pure_carving : bool
        True when the run settles without steering (the slope is not too steep for
        pure carving).
    max_steering_deg : float
        The largest steering angle searched [deg].
    tol_deg : float
        Width of the final bracket [deg].
    asymptotic : AsymptoticTurn or None
        The asymptotic turn at Δβ_c (at the upper end of the final bracket, where it
        exists).
    message : str
        A sentence saying what was found.
    """

    slope_deg: float
    steering_c_deg: float | None
    pure_carving: bool
    max_steering_deg: float
    tol_deg: float
    asymptotic: AsymptoticTurn | None
    message: str

    @property
    def exists(self) -> bool:
        """True when some steering angle gives an asymptotic turn."""
        return self.steering_c_deg is not None

    def to_dict(self, scales: Scales | None = None) -> dict[str, Any]:
        """For files: ``steering_c_deg`` and the asymptotic turn it leads to."""
        return {
            "slope_deg": self.slope_deg,
            "steering_c_deg": self.steering_c_deg,
            "exists": self.exists,
            "pure_carving": self.pure_carving,
            "max_steering_deg": self.max_steering_deg,
            "tol_deg": self.tol_deg,
            "message": self.message,
            "asymptotic_turn": None if self.asymptotic is None else self.asymptotic.to_dict(scales),
        }


def max_steering_deg(turn_end_deg: float) -> float:
    """The largest steering angle linked turns ending at β_fin [deg] allow [deg]:
    ``min(2 β_fin − 180°, 90°)`` less a margin (eq. str1: the next turn starts before
    β_fin)."""
    return min(2.0 * turn_end_deg - 180.0, MAX_STEERING_DEG) - STEERING_MARGIN_DEG


def critical_steering(
    setup: RunSetup,
    *,
    solver: SolverOptions | None = None,
    tol_deg: float = 1e-4,
) -> CriticalSteering:
    """Δβ_c [deg]: the smallest steering angle for which ``setup``'s linked turns settle.

    Parameters
    ----------
    setup : RunSetup
        The run: slope, friction, K, β_fin (in (90°, 180°)), balance law, root policy
        and limits; its own steering angle is replaced by the ones searched.
    solver : SolverOptions, optional
        Tolerances of the turn map (default: those of :func:`asymptotic_turn`).
    tol_deg : float
        Width of the final bracket [deg], in [1e-10, 1].

    Returns
    -------
    CriticalSteering
    """
    if not isinstance(setup, RunSetup):
        raise ParameterError("setup", f"must be a RunSetup, got {type(setup).__name__}")
    tol_deg = check_range("tol_deg", tol_deg, 1e-10, 1.0, unit="deg")
    b1 = setup.turn_end_deg
    if not 90.0 < b1 < 180.0:
        raise ParameterError(
            "turn_end_deg", f"must be in (90, 180) [deg] for steered linked turns, got {b1:g}"
        )
    top = max_steering_deg(b1)
    slope = setup.parameters.slope_deg
    cache: dict[float, AsymptoticTurn] = {}

    def turn_at(steering: float) -> AsymptoticTurn:
        if steering not in cache:
            # The run's own transition phases with this Δβ (finite ones are refused by the
            # asymptotic turn, with a message, rather than silently dropped).
            steered = setup.with_changes(transition=setup.transition.with_steering(steering))
            cache[steering] = asymptotic_turn(steered, solver=solver, count_turns=False)
        return cache[steering]

    def exists(steering: float) -> bool:
        return turn_at(steering).exists

    if exists(0.0):
        return CriticalSteering(slope, 0.0, True, top, tol_deg, turn_at(0.0),
                                "pure carving settles into an asymptotic turn: no steering "
                                "is needed")  # fmt: skip
    good = _first_existing(exists, top)
    if good is None:
        return CriticalSteering(
            slope, None, False, top, tol_deg, None,
            f"no steering angle up to {top:.4g} deg gives an asymptotic turn "
            f"(steps of {STEERING_STEP_DEG:g} deg)",
        )  # fmt: skip
    bad = good - STEERING_STEP_DEG if good > STEERING_STEP_DEG else 0.0
    found = bisect_boundary(
        exists, good, bad, rtol=tol_deg / max(good, 1.0), name="critical steering angle"
    )
    return CriticalSteering(
        slope, found, False, top, tol_deg, turn_at(found),
        f"steering of {found:.6g} deg or more in the transitions lets the run settle into an "
        "asymptotic turn",
    )  # fmt: skip


def _first_existing(exists: Any, top: float) -> float | None:
    """The first steering angle of the walk 1°, 2°, ... (and ``top``) where ``exists``."""
    k = 1
    while k * STEERING_STEP_DEG < top:
        if exists(k * STEERING_STEP_DEG):
            return k * STEERING_STEP_DEG
        k += 1
    return top if exists(top) else None
