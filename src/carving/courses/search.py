"""The lean line evaluation of the optimiser's search: the run's turns and gate crossings
straight from the compiled integrator's steps and continuous extension, without the
samples and summaries that :func:`carving.simulate_run` builds for a report.

It follows :func:`carving.simulate_run` turn by turn (the same turn-to-turn link,
:func:`carving.core.batch.start_of_turn`, and the same integrator calls), so its crossings
agree with those found on the report's samples to the interpolation's error (~1e-10).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from carving.core.batch import start_of_turn
from carving.core.events import COMPLETED
from carving.core.sampling import state_at
from carving.core.system import N_FULL, N_STATE, S_T, S_U, S_X, S_Y
from carving.core.turn import TurnOutcome, integrate_turn
from carving.courses.line import MARGIN_TOLERANCE_M, CourseFrame
from carving.model.setup import RunSetup, SolverOptions


class SearchLine(NamedTuple):
    """Time at the finish [s] (with the same penalty as :class:`LineEvaluation` when the
    run ends above it) and the gates' margins [m]."""

    time_s: float
    margins: np.ndarray
    crossing_deg: np.ndarray  #: β [deg] where each gate's line is crossed (nan: not reached)

    @property
    def feasible(self) -> bool:
        """Every gate passed."""
        return bool(np.all(self.margins >= -MARGIN_TOLERANCE_M))


def _cross(out: TurnOutcome, y_rel: float) -> tuple[float, float, float]:
    """x, t (in the turn's frame) and β where the turn's y reaches ``y_rel``, on the
    integrator's continuous extension of the step that contains it."""
    nodes_beta, nodes_y, dense = out.nodes_beta, out.nodes_y, out.dense
    i = int(np.searchsorted(nodes_y[:, S_Y], y_rel, side="left"))
    i = min(max(i, 1), nodes_y.shape[0] - 1) - 1
    buf = np.empty(N_STATE)

    def y_at(beta: float) -> float:
        state_at(nodes_beta, nodes_y, dense, beta, buf)
        return float(buf[S_Y]) - y_rel

    a, b = float(nodes_beta[i]), float(nodes_beta[i + 1])
    if y_at(a) >= 0.0:
        beta = a
    elif y_at(b) <= 0.0:
        beta = b
    else:
        beta = brentq(y_at, a, b, xtol=1e-15)
    state_at(nodes_beta, nodes_y, dense, beta, buf)
    return float(buf[S_X]), float(buf[S_T]), float(beta)


#: Most turns a :class:`TurnCache` holds (each some 10 kB of steps and dense output).
CACHE_TURNS = 3000


class TurnCache:
    """Integrated turns by the controls that fix them (the start and the controls of the
    turns up to this one), so that lines sharing their first turns (finite differences of a
    later control, the gate-by-gate construction) integrate only the turns that differ.
    For one course, skier and solver."""

    def __init__(self, size: int = CACHE_TURNS) -> None:
        self.size = size
        self.turns: dict[tuple[object, ...], TurnOutcome] = {}
        self.hits = 0

    def get(self, key: tuple[object, ...]) -> TurnOutcome | None:
        out = self.turns.get(key)
        self.hits += out is not None
        return out

    def put(self, key: tuple[object, ...], out: TurnOutcome) -> None:
        if len(self.turns) >= self.size:
            self.turns.clear()
        self.turns[key] = out


def search_line(
    frame: CourseFrame, setup: RunSetup, solver: SolverOptions, cache: TurnCache | None = None
) -> SearchLine:
    """The finish time and gate margins of the line of ``setup`` (per-turn controls);
    with ``cache``, turns already integrated for the same start and controls are reused.

    Raises
    ------
    ParameterError
        For a setup with a terrain or a finite transition: the search links the turns as
        :func:`carving.simulate_run` does for a plane slope and the instantaneous
        transition only (``start_of_turn``), and would otherwise disagree with the
        report's run.
    """
    setup.check_plane("the course search")
    setup.check_instantaneous("the course search")
    sc = frame.scales
    gates = frame.course.gates
    targets = [frame.y_of(g.down_m) for g in gates]
    margins = np.empty(len(gates))
    betas = np.full(len(gates), math.nan)
    state = np.zeros(N_FULL)  # with the quadratures, as simulate_run integrates it
    state[S_U] = setup.initial_speed**2
    origin = np.zeros(3)
    beta_ini = math.radians(setup.initial_traverse_deg)
    previous_end, steering = 0.0, 0.0
    k = 0  # next gate
    reach = t_end = 0.0
    shared = {True: setup.core_parameters(True), False: setup.core_parameters(False)}
    key: tuple[object, ...] = (setup.initial_traverse_deg, setup.initial_speed)
    steering_deg = 0.0
    for i in range(setup.turns):
        control = setup.controls[i]
        end = math.radians(control.turn_end_deg)
        key = (*key, steering_deg, control.turn_end_deg, control.balance)
        hit = cache.get(key) if cache is not None else None
        if hit is None:
            beta = start_of_turn(i, beta_ini, previous_end, steering, state)
            right = i % 2 == 0
            p = (
                shared[right]
                if control.balance is None
                else setup.core_parameters(right, control.balance)
            )
            out = integrate_turn(
                p, beta, state, end, solver.rtol, solver.atol, solver.max_step, solver.max_steps,
                True,
            )  # fmt: skip
            if cache is not None:
                cache.put(key, out)
        else:
            out = hit
        steering_deg = control.steering_deg
        reach = origin[1] + float(out.y[S_Y])
        t_end = origin[2] + float(out.y[S_T])
        while k < len(gates) and targets[k] <= reach and out.n_steps > 0:
            x, t, b = _cross(out, targets[k] - origin[1])
            margins[k] = gates[k].margin(float(frame.across_m(origin[0] + x)))
            betas[k] = math.degrees(b)
            if k == len(gates) - 1:
                return SearchLine(sc.time_s(origin[2] + t), margins, betas)
            k += 1
        if out.status != COMPLETED:
            break
        state = out.y.copy()
        origin = origin + state[S_X : S_T + 1]
        previous_end, steering = end, control.transition.steering
    # Ended above the finish: the rest of the way at the end speed, and the gates not
    # reached short by how far above them the run ended (and 1 m more).
    for j in range(k, len(gates)):
        margins[j] = -max(targets[j] - reach, 0.0) * sc.sidecut_radius - 1.0
    speed = max(sc.speed_ms(math.sqrt(max(float(out.y[S_U]), 0.0))), 1.0)
    rest = max(targets[-1] - reach, 0.0) * sc.sidecut_radius
    return SearchLine(sc.time_s(t_end) + math.sqrt(2.0) * rest / speed, margins, betas)
