"""A line through a course: its controls, the run they make, and its gate passages.

The line is a run of the model (:func:`carving.simulate_run`) with one turn a gate
and per-turn controls (:class:`~carving.model.setup.TurnControl`).  A course whose first
gate is passed on its right starts with a left turn; the model's runs start with a
right turn, so such a course is solved as its mirror image and the line mirrored
back (:attr:`CourseFrame.mirrored`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from carving.analysis.spec_build import BuiltRun, build_run
from carving.courses.passage import Crossing, crossing
from carving.model.balance import BalanceLaw
from carving.model.course import Course, heading_to_traverse
from carving.model.errors import ParameterError
from carving.model.parameters import Scales
from carving.model.results import RunResult
from carving.model.schedules import PhaseSchedule, TableSchedule
from carving.model.setup import RunSetup, SolverOptions, TurnControl
from carving.model.simulate import simulate_run
from carving.model.spec import RunSpec

#: β_fin of the last turn [deg]: the finish is crossed before the turn ends, so its end
#: only bounds the run (the last turn may run almost across the slope).
LAST_TURN_END_DEG = 179.0
#: β_ini [deg] a free start's run is built with before the optimiser chooses it.
FREE_START_TRAVERSE_DEG = 54.0
#: Options of the run specification that the course sets itself.
COURSE_OPTIONS = ("preset", "slope", "v0", "v0_kmh", "beta0", "beta_end", "turns", "steering")


class CourseFrame(NamedTuple):
    """How the run's dimensionless frame maps onto the course.

    ``down = start.down_m + y R_sc``; ``across = start.across_m ± x R_sc`` (− when
    mirrored).
    """

    course: Course
    scales: Scales
    mirrored: bool

    def y_of(self, down_m: float) -> float:
        """The run's y [R_sc] of a position ``down_m`` [m]."""
        return (down_m - self.course.start.down_m) / self.scales.sidecut_radius

    def across_m(self, x: float | np.ndarray) -> Any:
        """Across position [m] of the run's x [R_sc]."""
        sign = -1.0 if self.mirrored else 1.0
        return self.course.start.across_m + sign * np.asarray(x) * self.scales.sidecut_radius

    def down_m(self, y: float | np.ndarray) -> Any:
        """Down position [m] of the run's y [R_sc]."""
        return self.course.start.down_m + np.asarray(y) * self.scales.sidecut_radius


class GatePassage(NamedTuple):
    """How the line crosses one gate's line.

    Attributes
    ----------
    reached : bool
        The run got to the gate's line.
    passed : bool
        Reached, and crossed on the correct side (within the gate's width).
    margin_m : float
        Distance past the pole on the correct side [m] (negative: wrong side; the shortfall
        below the remaining run's reach when not reached).
    time_s, speed_kmh : float
        Time since the start [s] and speed [km/h] at the crossing (at the run's end when
        not reached).
    crossing : Crossing or None
        The crossing in the run's frame.
    """

    reached: bool
    passed: bool
    margin_m: float
    time_s: float
    speed_kmh: float
    crossing: Crossing | None


#: Margin [m] within which a gate counts as passed (the optimiser's constraint tolerance).
MARGIN_TOLERANCE_M = 1e-6


def course_frame(course: Course, built: BuiltRun) -> CourseFrame:
    """The frame of ``course`` for the run ``built`` (its skier gives the scales)."""
    skier = built.setup.skier
    if skier is None:
        raise ParameterError("K", "must be positive for a course (the scales need R_sc and L_g)")
    return CourseFrame(course, skier.scales(course.slope_deg), not course.first_turn_right)


def base_run(course: Course, spec: RunSpec | Mapping[str, Any] | None = None) -> BuiltRun:
    """The run of the line's first turn: the course's slope, skier set and start, and the
    options of ``spec`` that the course leaves free (friction, skier, balance, limits,
    solver).  An option the course sets itself (:data:`COURSE_OPTIONS`) is an error."""
    if spec is None:
        spec = RunSpec()
    elif not isinstance(spec, RunSpec):
        spec = RunSpec.from_mapping(spec)
    for name in spec.given:
        if name in COURSE_OPTIONS:
            raise ParameterError(name, "is set by the course (its slope, start and gates)")
        if isinstance(spec.get(name), (PhaseSchedule, TableSchedule)):
            # The line's reports and its angulation search hold η and A per turn.
            raise ParameterError(name, "must be a number for a course (not a schedule)")
    heading = course.start.heading_deg
    if heading is None:
        beta0 = FREE_START_TRAVERSE_DEG  # replaced by the optimiser's choice
    else:  # solved mirrored when the first turn is a left one: the mirror's heading is −h
        beta0 = heading_to_traverse(heading if course.first_turn_right else -heading, True)
    values = {
        **dict(spec.values),
        "preset": course.discipline,
        "slope": course.slope_deg,
        "v0_kmh": course.start.speed_kmh,
        "beta0": beta0,
        "turns": len(course.gates),
    }
    # The course's per-turn controls set the steering afterwards.
    built = build_run(values, check_effect=False)
    _check_course_run(built.setup, spec)
    return built


def _check_course_run(setup: RunSetup, spec: RunSpec) -> None:
    """Refuse what the line's search cannot follow
    (:func:`carving.courses.search.search_line`): a terrain, and a finite transition (its
    crossover, or a skidded phase, which the optimiser's steering would turn on)."""
    setup.check_plane("a course")
    tr = setup.transition
    if tr.skid is not None or not tr.crossover.is_instantaneous:
        names = ("transition_time", "transition_length", "lateral_resistance")
        given = [n for n in names if n in spec.given]
        raise ParameterError(
            given[0] if given else "transition",
            "is not supported by a course: its search links the turns by the "
            "instantaneous transition (eqs. str1, str2)",
        )


@dataclass(frozen=True)
class ControlLayout:
    """Where each turn's controls sit in the optimiser's vector.

    The vector holds β_ini [deg] (when the start's heading is free), β_fin of turns 1..n−1
    [deg], then Δβ of the transitions after them [deg], then (with angulation) η of every
    turn.  The last turn ends at :data:`LAST_TURN_END_DEG` with no transition after it.
    """

    turns: int
    angulation: bool
    free_start: bool = False

    @property
    def size(self) -> int:
        """Length of the vector."""
        return int(self.free_start) + 2 * (self.turns - 1) + (self.turns if self.angulation else 0)

    def setup(self, z: np.ndarray, base: RunSetup) -> RunSetup:
        """The run of vector ``z``."""
        z = np.asarray(z, dtype=float)
        if not self.free_start:
            return base.with_changes(controls=self.controls(z, base))
        return base.with_changes(
            initial_traverse_deg=float(z[0]), controls=self.controls(z[1:], base)
        )

    def controls(self, z: np.ndarray, base: RunSetup) -> tuple[TurnControl, ...]:
        """The per-turn controls of vector ``z`` (without β_ini)."""
        m = self.turns - 1
        ends = [*map(float, z[:m]), LAST_TURN_END_DEG]
        steering = [*map(float, z[m : 2 * m]), 0.0]
        etas = z[2 * m :] if self.angulation else None
        out = []
        for i in range(self.turns):
            law = None
            if etas is not None:
                b = base.balance
                law = BalanceLaw(float(etas[i]), b.offset, b.load)
            out.append(TurnControl(ends[i], steering[i], law))
        return tuple(out)

    def vector(self, controls: tuple[TurnControl, ...], base: RunSetup) -> np.ndarray:
        """The vector of per-turn controls (the inverse of :meth:`controls`)."""
        ends = [c.turn_end_deg for c in controls[:-1]]
        steering = [c.steering_deg for c in controls[:-1]]
        etas = [(c.balance or base.balance).eta for c in controls] if self.angulation else []
        start = [base.initial_traverse_deg] if self.free_start else []
        return np.array([*start, *ends, *steering, *etas], dtype=float)

    def uniform(
        self, beta0_deg: float, turn_end_deg: float, steering_deg: float, eta: float
    ) -> np.ndarray:
        """The vector of a run whose turns all end at the same β_fin with the same Δβ."""
        m = self.turns - 1
        etas = [eta] * self.turns if self.angulation else []
        start = [beta0_deg] if self.free_start else []
        return np.array(start + [turn_end_deg] * m + [steering_deg] * m + etas, dtype=float)


class LineEvaluation(NamedTuple):
    """One line: its run, its gate passages and the time at the finish.

    ``time_s`` is the time at the last gate's line [s]; when the run ends above it, the
    time at the end plus the rest of the way at the end speed (at least 1 m/s), so that
    the optimiser sees a finite, growing cost.
    """

    setup: RunSetup
    result: RunResult
    passages: tuple[GatePassage, ...]
    time_s: float

    @property
    def finished(self) -> bool:
        """The run reached the finish."""
        return self.passages[-1].reached

    @property
    def feasible(self) -> bool:
        """Every gate passed."""
        return all(p.passed for p in self.passages)

    @property
    def margins(self) -> np.ndarray:
        """The gates' margins [m]."""
        return np.array([p.margin_m for p in self.passages])


def passages(frame: CourseFrame, result: RunResult) -> tuple[GatePassage, ...]:
    """How the run ``result`` crosses each gate of the course."""
    sc = frame.scales
    out = []
    for gate in frame.course.gates:
        c = crossing(result, frame.y_of(gate.down_m))
        if c is None:
            last = result.turns[-1].samples
            short = float(frame.down_m(last.y[-1])) - gate.down_m
            out.append(
                GatePassage(
                    False,
                    False,
                    min(short, 0.0) - 1.0,  # as the search's penalty
                    sc.time_s(float(last.t[-1])),
                    sc.speed_kmh(float(last.v[-1])),
                    None,
                )
            )
            continue
        margin = gate.margin(float(frame.across_m(c.x)))
        passed = margin >= -MARGIN_TOLERANCE_M
        out.append(GatePassage(True, passed, margin, sc.time_s(c.t), sc.speed_kmh(c.v), c))
    return tuple(out)


def evaluate(frame: CourseFrame, setup: RunSetup, solver: SolverOptions) -> LineEvaluation:
    """Simulate the line of ``setup`` (per-turn controls) and find its gate passages."""
    result = simulate_run(setup, solver)
    gates = passages(frame, result)
    last = gates[-1]
    time_s = last.time_s
    if not last.reached:
        end = result.turns[-1].samples
        rest = frame.course.gates[-1].down_m - float(frame.down_m(end.y[-1]))
        speed = max(frame.scales.speed_ms(float(end.v[-1])), 1.0)
        time_s += max(rest, 0.0) / speed * math.sqrt(2.0)
    return LineEvaluation(setup, result, gates, time_s)
