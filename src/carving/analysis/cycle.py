"""The asymptotic turn: the fixed point of the turn-to-turn map (a limit cycle).

A run of linked turns defines the map ``F: v_fin ↦ v_fin'`` from the speed at
the end of one turn to the speed at the end of the next: the next turn starts
at ``β = 180° − β_fin + Δβ`` with ``v = v_fin cos Δβ`` (eqs. str1, str2) and is
integrated to β_fin.  The turns of a run converge to a turn that repeats itself
(the paper's "asymptotic turn solution", sec. "Flat slope") exactly when the
run's end speeds converge to a stable fixed point ``v* = F(v*)``.

:func:`asymptotic_turn` finds the fixed points directly: it evaluates F on a
grid of speeds over the whole range where the next turn can start (one
parallel batch), brackets every sign change of ``F(v) − v`` — including those
next to the edge of the speeds whose turns complete, which it locates by
bisection — and refines each by Brent's method to about 1e-13 (scipy's
``bisect`` and ``brentq`` through :mod:`carving.analysis.roots`, which raise
instead of returning an unconverged guess).  The
multiplier ``F'(v*)`` comes from a central difference at tight tolerance; the
fixed point is stable when ``|F'(v*)| < 1``, and then the distance to it
shrinks by that factor every turn.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections import Counter
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from carving.analysis.roots import NoRootError, bisect_boundary, brentq
from carving.core.batch import SERIAL_BELOW, run_many, run_many_serial, run_one, start_of_turn
from carving.core.events import COMPLETED
from carving.core.system import N_STATE, S_U
from carving.model.balance import RootPolicy
from carving.model.errors import ParameterError, check_range, check_whole
from carving.model.parameters import Scales
from carving.model.reasons import Termination
from carving.model.results import Turn
from carving.model.setup import (
    MAX_TURNS,
    RunSetup,
    SolverOptions,
    speed_window,
)
from carving.model.simulate import simulate_run

#: Default tolerance of :func:`turns_to_converge`: relative distance of the end speed
#: from the asymptotic one below which two turns are indistinguishable on the paper's plots.
CONVERGENCE_TOLERANCE = 1e-3
#: Solver options used for the fixed point and its multiplier.
TIGHT = SolverOptions(rtol=1e-12, atol=1e-14)
#: Smallest start speed tried under the squared root policy [V_sc].
MIN_START_SPEED = 1e-3
#: Largest end speed the map is evaluated at [V_sc]: far above any carving limit
#: (v ≤ V_sc/sqrt(η) ≤ 1 in the Lower-C), and its square is a representable double.
MAX_MAP_SPEED = 1e6
#: Range of the number of speeds in the scan of :func:`fixed_points`.
MIN_GRID, MAX_GRID = 8, 4096
#: Turns followed by :func:`_reached` to tell which of several stable fixed points a run nears.
REACH_TURNS = 200


class MapStep(NamedTuple):
    """One application of the turn map."""

    v_end: float
    reason: Termination
    beta_end_deg: float


class MapSteps(NamedTuple):
    """The turn map applied to an array of end speeds."""

    v_end: np.ndarray
    codes: np.ndarray
    beta_end_deg: np.ndarray


class TurnLink(NamedTuple):
    """Where the turn after another starts, and how its u = v² relates to the end's."""

    beta_start: float  #: start angle [rad]
    u_factor: float  #: u_start / u_fin (cos² Δβ)


def turn_link(beta_fin: float, steering: float) -> TurnLink:
    """The link between turns, from its one home :func:`carving.core.batch.start_of_turn`
    (eqs. str1, str2): the start angle [rad] of the turn after one ending at ``beta_fin``
    [rad] with steering Δβ [rad], and the factor ``u_start / u_fin`` (cos² Δβ) of u = v²."""
    return _turn_link(
        beta_fin, steering, math.copysign(1.0, beta_fin), math.copysign(1.0, steering)
    )


@functools.lru_cache(maxsize=1024)
def _turn_link(
    beta_fin: float, steering: float, _beta_fin_sign: float, _steering_sign: float
) -> TurnLink:
    """:func:`turn_link`, kept for the next run with the same two angles (the points of a
    sweep share β_fin and Δβ).  A pure function of two floats, keyed also on their signs
    so that -0.0 and 0.0 are not taken for one another; ``lru_cache`` is thread-safe."""
    y = np.zeros(N_STATE)
    y[S_U] = 1.0
    beta = start_of_turn(1, beta_fin, beta_fin, steering, y)
    return TurnLink(float(beta), float(y[S_U]))


@dataclass(frozen=True)
class TurnMap:
    """The turn-to-turn map of a run, ``v_fin ↦ v_fin'`` [V_sc].

    Build it with :meth:`from_setup`; call it on an end speed or use
    :meth:`many` for an array (in parallel).
    """

    core_parameters: np.ndarray
    beta_start: float
    beta_end: float
    steering: float
    solver: SolverOptions
    start_speed_range: tuple[float, float]
    u_factor: float

    @classmethod
    def from_setup(cls, setup: RunSetup, solver: SolverOptions | None = None) -> TurnMap:
        """The map of ``setup``'s linked turns (its initial state is not used)."""
        return cls._of_checked(_check_setup(setup), solver)

    @classmethod
    def _of_checked(cls, setup: RunSetup, solver: SolverOptions | None) -> TurnMap:
        """:meth:`from_setup` of a setup :func:`_check_setup` has passed (checking it
        again costs as much as the rest of the map for a run of many turns)."""
        setup.check_plane("the asymptotic turn (the turn map of the batch core)")
        solver = _solver(solver)
        beta_start, u_factor = turn_link(
            math.radians(setup.turn_end_deg), setup.transition.steering
        )
        lo, hi = speed_window(
            setup.parameters, setup.balance, math.degrees(beta_start),
            lower=setup.root_policy is RootPolicy.PHYSICAL,
        )  # fmt: skip
        return cls(
            core_parameters=setup.core_parameters(True),
            beta_start=beta_start,
            beta_end=math.radians(setup.turn_end_deg),
            steering=setup.transition.steering,
            solver=solver,
            start_speed_range=(max(lo, MIN_START_SPEED), hi),
            u_factor=u_factor,
        )

    def start_speed(self, v_fin: float) -> float:
        """Start speed [V_sc] of the turn after one ending at ``v_fin`` [V_sc]."""
        return v_fin * math.sqrt(self.u_factor)

    @property
    def end_speed_range(self) -> tuple[float, float]:
        """End speeds v_fin [V_sc] from which the next turn can start at all."""
        c = math.sqrt(self.u_factor)
        lo, hi = self.start_speed_range
        return lo / c, hi / c

    def evaluate(self, v_fin: float) -> MapStep:
        """``(v_fin', reason, β_end [deg])`` of the turn after one ending at ``v_fin``
        [V_sc], in [0, 1e6]."""
        v_fin = check_range("v_fin", v_fin, 0.0, MAX_MAP_SPEED, unit="V_sc")
        s = self.solver
        u, code, beta, _n = run_one(
            self.core_parameters,
            self.beta_start,
            v_fin**2 * self.u_factor,
            self.beta_end,
            0.0,
            1,
            s.rtol,
            s.atol,
            s.max_step,
            s.max_steps,
        )
        return MapStep(math.sqrt(max(u, 0.0)), Termination.from_code(code), math.degrees(beta))

    def __call__(self, v_fin: float) -> float:
        """The next end speed, NaN when the next turn does not complete."""
        step = self.evaluate(v_fin)
        return step.v_end if step.reason.completed else math.nan

    def many(self, v_fin: np.ndarray) -> MapSteps:
        """Arrays of next end speeds, termination codes and end angles [deg], in parallel
        (``v_fin``: at most 1e6 end speeds [V_sc], each in [0, 1e6])."""
        try:
            v = np.asarray(v_fin, dtype=float).ravel()
        except (TypeError, ValueError, OverflowError):
            raise ParameterError("v_fin", "must be an array of numbers") from None
        if v.size > MAX_MAP_SPEED or not np.all((v >= 0.0) & (v <= MAX_MAP_SPEED)):
            raise ParameterError("v_fin", "must hold at most 1e6 speeds, each in [0, 1e+06] [V_sc]")
        m = v.shape[0]
        s = self.solver
        kernel = run_many_serial if m < SERIAL_BELOW else run_many
        u, codes, beta, _done = kernel(
            np.tile(self.core_parameters, (m, 1)),
            np.full(m, self.beta_start),
            v**2 * self.u_factor,
            np.full(m, self.beta_end),
            np.zeros(m),
            1,
            s.rtol,
            s.atol,
            s.max_step,
            s.max_steps,
        )
        return MapSteps(np.sqrt(np.maximum(u, 0.0)), codes, np.degrees(beta))


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point ``v* = F(v*)`` of the turn-to-turn map."""

    v_end: float
    multiplier: float

    @property
    def stable(self) -> bool:
        """True when nearby runs converge to it: ``|F'(v*)| < 1``."""
        return abs(self.multiplier) < 1.0


@dataclass(frozen=True, eq=False)
class AsymptoticTurn:
    """The asymptotic turn of a run, or why there is none.

    Attributes
    ----------
    exists : bool
        True when the map has a stable fixed point.
    v_end : float or None
        End speed v* of the asymptotic turn [V_sc].
    v_start : float or None
        Its start speed v* cos Δβ [V_sc].
    multiplier : float or None
        F'(v*): distances to v* shrink by this factor each turn.
    turns_to_converge : int or None
        Turns the setup's run needs to end within ``tolerance`` (relative) of
        v*; None if it never does (it fails first, or the turn does not exist).
    tolerance : float
        The relative tolerance of ``turns_to_converge``.
    reason : Termination or None
        When there is no asymptotic turn: what ends the runs.
    where_deg : float or None
        When there is none: the traverse angle where that happens [deg].
    message : str
        A sentence saying what was found.
    fixed_points : tuple of FixedPoint
        Every fixed point found, stable or not.
    turn : Turn or None
        The asymptotic turn itself, sampled and summarised.
    """

    exists: bool
    v_end: float | None
    v_start: float | None
    multiplier: float | None
    turns_to_converge: int | None
    tolerance: float
    reason: Termination | None
    where_deg: float | None
    message: str
    fixed_points: tuple[FixedPoint, ...]
    turn: Turn | None

    @classmethod
    def missing(
        cls, why: NoAsymptoticTurn, tolerance: float, points: list[FixedPoint] | None = None
    ) -> AsymptoticTurn:
        """The result when there is no asymptotic turn, for the reason ``why``."""
        return cls(
            exists=False,
            v_end=None,
            v_start=None,
            multiplier=None,
            turns_to_converge=None,
            tolerance=tolerance,
            reason=why.reason,
            where_deg=why.where_deg,
            message=why.message,
            fixed_points=tuple(points or ()),
            turn=None,
        )

    def to_dict(self, scales: Scales | None = None) -> dict[str, Any]:
        """For files: exists, v_end, multiplier, turns_to_converge, turn, ..."""
        d: dict[str, Any] = {
            "exists": self.exists,
            "v_end": self.v_end,
            "v_start": self.v_start,
            "multiplier": self.multiplier,
            "stable": None if self.multiplier is None else abs(self.multiplier) < 1.0,
            "turns_to_converge": self.turns_to_converge,
            "tolerance": self.tolerance,
            "reason": None if self.reason is None else self.reason.value,
            "where_deg": self.where_deg,
            "message": self.message,
            "fixed_points": [
                {"v_end": f.v_end, "multiplier": f.multiplier, "stable": f.stable}
                for f in self.fixed_points
            ],
            "turn": None if self.turn is None else self.turn.as_dict(scales),
        }
        if self.turn is not None:
            s = self.turn.summary
            d["force_budget"] = {
                "geometric": s.geometric_term,
                "friction": s.friction_term,
                "drag": s.drag_term,
                "friction_to_drag": s.friction_to_drag,
                "time_geometric": s.time_geometric_term,
                "time_friction": s.time_friction_term,
                "time_drag": s.time_drag_term,
            }
        if scales is not None and self.v_end is not None:
            d["v_end_kmh"] = scales.speed_kmh(self.v_end)
        return d


@dataclass(frozen=True, eq=False)
class MapScan:
    """The scan of the turn map over the speeds where a next turn can start.

    Attributes
    ----------
    v : ndarray
        End speeds scanned [V_sc] (empty when no turn can start).
    f : ndarray
        ``F(v)`` [V_sc] (meaningful where the turn completed).
    codes : ndarray
        Termination codes of the next turns.
    beta_end : ndarray
        Where those turns ended [deg].
    g_sign : int
        Sign of ``F(v) − v`` over the completed turns: +1 all faster, −1 all
        slower, 0 mixed (or none completed).
    """

    v: np.ndarray
    f: np.ndarray
    codes: np.ndarray
    beta_end: np.ndarray
    g_sign: int = 0

    @property
    def completed(self) -> np.ndarray:
        """True where the next turn completed."""
        return self.codes == COMPLETED

    @property
    def completed_any(self) -> bool:
        """True when at least one scanned turn completed."""
        return bool(self.completed.any())


class FixedPointSearch(NamedTuple):
    """What :func:`fixed_points` found: the fixed points (ascending v*) and the scan."""

    points: list[FixedPoint]
    scan: MapScan


def fixed_points(turn_map: TurnMap, grid: int = 64) -> FixedPointSearch:
    """All fixed points of ``turn_map`` over the speeds where a next turn can start.

    Parameters
    ----------
    turn_map : TurnMap
        The map.
    grid : int
        Speeds in the scan, in [8, 4096].

    Returns
    -------
    FixedPointSearch
        The fixed points (ascending v*) and the scan, which says why there are
        none: the sign of ``F(v) − v`` and the failures at both ends.
    """
    if not isinstance(turn_map, TurnMap):
        raise ParameterError("turn_map", f"must be a TurnMap, got {type(turn_map).__name__}")
    grid = check_whole("grid", grid, MIN_GRID, MAX_GRID)
    lo, hi = turn_map.end_speed_range
    # a transition steered to nearly 90 deg keeps almost no speed, so its range of end
    # speeds reaches past the map's domain (1e6 V_sc): the scan stays inside the domain
    hi = min(hi, MAX_MAP_SPEED)
    if not hi > lo:
        empty = np.empty(0)
        return FixedPointSearch([], MapScan(empty, empty, np.empty(0, dtype=int), empty))
    # Stay off the exact limits, where the next turn starts on a margin.
    v = np.linspace(lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo), grid)
    f, codes, beta_end = turn_map.many(v)
    scan = MapScan(v, f, codes, beta_end)
    if not scan.completed_any:
        return FixedPointSearch([], scan)
    pts = _candidates(turn_map, scan)
    found = _sign_changes(turn_map, pts)
    g_values = np.array([q for _x, q in pts if not math.isnan(q)])
    g_sign = int(np.sign(g_values).min() + np.sign(g_values).max()) // 2
    # A fixed point whose neighbours' turns all fail has no multiplier: it cannot be
    # reached by a run (nor classified), so it is not reported.
    points = [FixedPoint(x, m) for x in sorted(set(found)) if _known(m := _multiplier(turn_map, x))]
    return FixedPointSearch(points, MapScan(v, f, codes, beta_end, g_sign))


def _known(multiplier: float) -> bool:
    return not math.isnan(multiplier)


def _candidates(turn_map: TurnMap, scan: MapScan) -> list[tuple[float, float]]:
    """``(v, F(v) − v)`` at the grid and at the refined edges of every run of completed
    turns; NaN marks a gap of failed turns between two runs."""
    v, f, ok = scan.v, scan.f, scan.completed
    n = len(v)

    def completes(x: float) -> bool:
        return turn_map.evaluate(x).reason.completed

    def edge(i: int, j: int) -> tuple[float, float]:
        x = bisect_boundary(completes, float(v[i]), float(v[j]), name="completed-turn edge")
        return x, turn_map(x) - x

    pts: list[tuple[float, float]] = []
    for i in range(n):
        if ok[i]:
            if i > 0 and not ok[i - 1]:
                pts.append(edge(i, i - 1))
            pts.append((float(v[i]), float(f[i] - v[i])))
            if i < n - 1 and not ok[i + 1]:
                pts.append(edge(i, i + 1))
        elif pts and not math.isnan(pts[-1][1]):
            pts.append((float(v[i]), math.nan))
    return pts


def _sign_changes(turn_map: TurnMap, pts: list[tuple[float, float]]) -> list[float]:
    """The roots of ``F(v) − v`` between neighbouring candidates of opposite sign."""

    def g(x: float) -> float:
        return turn_map(x) - x

    found: list[float] = []
    for (xa, ga), (xb, gb) in itertools.pairwise(pts):
        if math.isnan(ga) or math.isnan(gb):
            continue
        if ga == 0.0:
            found.append(xa)
        elif (ga > 0.0) != (gb > 0.0):
            try:
                found.append(brentq(g, xa, xb, fa=ga, fb=gb, xtol=1e-14, name="v_end"))
            except NoRootError:
                # A turn inside the bracket fails: the sign change is across a gap of
                # failed turns, not a fixed point among completed ones.
                continue
    return found


def _multiplier(turn_map: TurnMap, v: float) -> float:
    """F'(v) by central differences (one-sided where a neighbour does not complete)."""
    h = 1e-6 * max(v, 1e-3)
    fp, fm, f0 = turn_map(v + h), turn_map(max(v - h, 0.0)), turn_map(v)
    if not math.isnan(fp) and not math.isnan(fm):
        return (fp - fm) / (2.0 * h)
    if not math.isnan(fp):
        return (fp - f0) / h
    if not math.isnan(fm):
        return (f0 - fm) / h
    return math.nan


def _check_setup(setup: object) -> RunSetup:
    if not isinstance(setup, RunSetup):
        raise ParameterError("setup", f"must be a RunSetup, got {type(setup).__name__}")
    # The map's speed range and its link u_start = u_fin cos² Δβ hold for the
    # instantaneous transition only (docs/transitions.md).
    setup.check_instantaneous("the asymptotic turn")
    return setup


def _solver(solver: object) -> SolverOptions:
    if solver is None:
        return TIGHT
    if not isinstance(solver, SolverOptions):
        raise ParameterError("solver", f"must be a SolverOptions, got {type(solver).__name__}")
    return solver


def _check_tolerance(tolerance: object) -> float:
    return check_range("tolerance", tolerance, 0.0, 0.5, low_open=True, high_open=True)


def _first_end_speed(setup: RunSetup, turn_map: TurnMap) -> float | None:
    """End speed of the run's first turn (from its initial state), None if it fails."""
    s = turn_map.solver
    u, code, _b, _n = run_one(
        turn_map.core_parameters,
        math.radians(setup.initial_traverse_deg),
        setup.initial_speed**2,
        turn_map.beta_end,
        0.0,
        1,
        s.rtol,
        s.atol,
        s.max_step,
        s.max_steps,
    )
    return math.sqrt(u) if code == COMPLETED else None


def turns_to_converge(
    setup: RunSetup,
    v_star: float,
    tolerance: float = CONVERGENCE_TOLERANCE,
    solver: SolverOptions | None = None,
) -> int | None:
    """Turns the run of ``setup`` needs until a turn ends within ``tolerance``
    (relative, in (0, 0.5)) of the asymptotic end speed ``v_star`` [V_sc], in (0, 1e6];
    None if it fails first or needs more than 10000 turns (``MAX_TURNS``)."""
    _check_setup(setup)
    v_star = check_range("v_star", v_star, 0.0, MAX_MAP_SPEED, low_open=True, unit="V_sc")
    tolerance = _check_tolerance(tolerance)
    m = TurnMap.from_setup(setup, solver)
    v = _first_end_speed(setup, m)
    if v is None:
        return None
    for k in range(1, MAX_TURNS + 1):
        if abs(v - v_star) <= tolerance * v_star:
            return k
        step = m.evaluate(min(v, MAX_MAP_SPEED))
        if not step.reason.completed:
            return None
        v = step.v_end
    return None


def asymptotic_turn(
    setup: RunSetup,
    *,
    tolerance: float = CONVERGENCE_TOLERANCE,
    solver: SolverOptions | None = None,
    grid: int = 64,
    with_turn: bool = True,
    count_turns: bool = True,
    guess: float | None = None,
) -> AsymptoticTurn:
    """Find the asymptotic turn of ``setup``'s run directly, as a fixed point of the turn map.

    Parameters
    ----------
    setup : RunSetup
        The run: slope, friction, K, β_fin (< 180°), transition, balance law,
        root policy and limits.  Its initial state is used only for
        ``turns_to_converge``.
    tolerance : float
        Relative tolerance of ``turns_to_converge``, in (0, 0.5).
    solver : SolverOptions, optional
        Tolerances of the map (default rtol 1e-12).
    grid : int
        Speeds in the initial scan, in [8, 4096].
    with_turn : bool
        Also simulate the asymptotic turn with samples and summary.
    count_turns : bool
        Also count the turns the setup's run needs to converge.
    guess : float, optional
        An end speed near the fixed point [V_sc], in (0, 1e6] (e.g. from a nearby
        slope): the map is first bracketed within ±2 % of it, and the full scan is
        used only if that finds no stable fixed point.

    Returns
    -------
    AsymptoticTurn
    """
    tm, tolerance = _prepare(setup, tolerance, solver)
    grid = check_whole("grid", grid, MIN_GRID, MAX_GRID)
    if guess is not None:
        guess = check_range("guess", guess, 0.0, MAX_MAP_SPEED, low_open=True, unit="V_sc")
    points = _near(tm, guess) if guess is not None else []
    stable = [p for p in points if p.stable]
    if not stable:
        points, scan = fixed_points(tm, grid)
        stable = [p for p in points if p.stable]
        if not stable:
            return AsymptoticTurn.missing(_diagnose(setup, tm, points, scan), tolerance, points)
    best = stable[0] if len(stable) == 1 else _reached(setup, tm, stable)
    n = turns_to_converge(setup, best.v_end, tolerance, tm.solver) if count_turns else None
    return AsymptoticTurn(
        exists=True,
        v_end=best.v_end,
        v_start=tm.start_speed(best.v_end),
        multiplier=best.multiplier,
        turns_to_converge=n,
        tolerance=tolerance,
        reason=None,
        where_deg=None,
        message=_found_message(setup, best, n, tolerance, count_turns),
        fixed_points=tuple(points),
        turn=_the_turn(setup, tm, best) if with_turn else None,
    )


def _prepare(
    setup: RunSetup, tolerance: object, solver: SolverOptions | None
) -> tuple[TurnMap, float]:
    """Validate the inputs of :func:`asymptotic_turn`; the turn map and the tolerance."""
    setup = _check_setup(setup)
    tolerance = _check_tolerance(tolerance)
    if setup.turn_end_deg >= 180.0:
        raise ParameterError(
            "turn_end_deg",
            "must be < 180 [deg]: an asymptotic turn needs "
            f"linked turns, got {setup.turn_end_deg:g}",
        )
    if setup.turns == 1:  # a setup of linked turns has checked its own (RunSetup)
        setup.transition.check_turn_end(setup.turn_end_deg)
    return TurnMap._of_checked(setup, solver), tolerance


def _the_turn(setup: RunSetup, tm: TurnMap, best: FixedPoint) -> Turn:
    """The asymptotic turn itself, simulated from v* cos Δβ at the restart angle."""
    return simulate_run(
        setup.with_changes(
            initial_traverse_deg=math.degrees(tm.beta_start),
            initial_speed=tm.start_speed(best.v_end),
            turns=1,
            name=f"{setup.name} (asymptotic turn)",
        ),
        tm.solver,
    ).turns[0]


def _found_message(
    setup: RunSetup, best: FixedPoint, n: int | None, tolerance: float, counted: bool
) -> str:
    if not counted:
        conv = "turns to converge not counted"
    elif n is not None:
        turns = "turn" if n == 1 else "turns"
        conv = (
            f"the run from the initial speed {setup.initial_speed:.4g} V_sc reaches it within "
            f"{tolerance:g} after {n} {turns}"
        )
    else:
        conv = "the run from the given initial state does not reach it"
    return (
        f"asymptotic turn: end speed v* = {best.v_end:.6g} V_sc, multiplier "
        f"F'(v*) = {best.multiplier:.4g} (stable); {conv}"
    )


def _reached(setup: RunSetup, tm: TurnMap, stable: list[FixedPoint]) -> FixedPoint:
    """Of several stable fixed points, the one the setup's run approaches (the lowest if
    the run fails first)."""
    v = _first_end_speed(setup, tm)
    if v is None:
        return stable[0]
    for _ in range(REACH_TURNS):
        nxt = tm(min(v, MAX_MAP_SPEED))
        if math.isnan(nxt):
            return stable[0]
        v = nxt
    return min(stable, key=lambda p: abs(p.v_end - v))


def _near(turn_map: TurnMap, guess: float, width: float = 0.02) -> list[FixedPoint]:
    """A fixed point bracketed within ±``width`` (relative) of ``guess``, or none."""
    lo, hi = guess * (1.0 - width), guess * (1.0 + width)
    elo, ehi = turn_map.end_speed_range
    if not (elo < lo and hi < ehi):
        return []
    ga, gb = turn_map(lo) - lo, turn_map(hi) - hi
    if math.isnan(ga) or math.isnan(gb) or (ga > 0.0) == (gb > 0.0):
        return []
    try:
        x = brentq(lambda v: turn_map(v) - v, lo, hi, fa=ga, fb=gb, xtol=1e-14, name="v_end")
    except NoRootError:
        return []
    m = _multiplier(turn_map, x)
    if math.isnan(turn_map(x)) or not _known(m):
        return []
    return [FixedPoint(x, m)]


class NoAsymptoticTurn(NamedTuple):
    """Why a run has no asymptotic turn: what ends its runs, where, in a sentence."""

    reason: Termination
    where_deg: float | None
    message: str


def _diagnose(
    setup: RunSetup, tm: TurnMap, points: list[FixedPoint], scan: MapScan
) -> NoAsymptoticTurn:
    """Why there is no stable fixed point: which limit ends the runs, and where."""
    start_deg = math.degrees(tm.beta_start)
    if points:
        return NoAsymptoticTurn(
            Termination.COMPLETED,
            None,
            "the turn map has only unstable fixed points ("
            + ", ".join(f"v = {p.v_end:.5g}, multiplier {p.multiplier:.3g}" for p in points)
            + "): runs move away from them",
        )
    if not scan.completed_any:
        return _none_completes(setup, start_deg, scan)
    if scan.g_sign == 0:
        return NoAsymptoticTurn(
            Termination.COMPLETED,
            None,
            "F(v) - v changes sign only across start speeds whose turns do not complete: the "
            "turn map has no fixed point among completed turns",
        )
    v, codes, beta_end, ok = scan.v, scan.codes, scan.beta_end, scan.completed
    if scan.g_sign > 0:
        # Every turn speeds up: runs climb to the fastest completed turn and beyond.
        above = np.nonzero(~ok & (v > v[ok].max()))[0]
        if above.size:
            reason, where = Termination.from_code(int(codes[above[0]])), float(beta_end[above[0]])
        else:
            reason, where = Termination.NO_BALANCE, start_deg
        trend = "every turn ends faster than it started, so the speed grows"
    else:
        below = np.nonzero(~ok & (v < v[ok].min()))[0]
        if below.size:
            reason, where = Termination.from_code(int(codes[below[-1]])), float(beta_end[below[-1]])
        else:
            reason = (
                Termination.LOWER_SPEED_LIMIT
                if setup.root_policy is RootPolicy.PHYSICAL
                else Termination.STOPPED
            )
            where = start_deg
        trend = "every turn ends slower than it started, so the speed falls"
    return NoAsymptoticTurn(
        reason, where, f"{trend} until {reason.message} (at beta = {where:.4g} deg)"
    )


def _none_completes(setup: RunSetup, start_deg: float, scan: MapScan) -> NoAsymptoticTurn:
    """No turn of the scan completes, or no turn can start at all."""
    codes = scan.codes
    if len(codes) == 0:
        return no_start(start_deg)
    common = Counter(int(c) for c in codes).most_common(1)[0][0]
    reason = Termination.from_code(common)
    where = float(np.median(scan.beta_end[codes == common]))
    return NoAsymptoticTurn(
        reason,
        where,
        f"no turn from beta = {start_deg:.4g} to {setup.turn_end_deg:g} "
        f"deg completes at any start speed: {reason.message} (near beta = {where:.4g} deg)",
    )


def no_start(start_deg: float) -> NoAsymptoticTurn:
    """No turn can start at the restart angle β_ini = ``start_deg`` [deg]: the window
    between the lower and upper speed limits there is empty."""
    return NoAsymptoticTurn(
        Termination.NO_BALANCE,
        start_deg,
        f"no turn can start at beta = {start_deg:.4g} deg: the lower speed limit "
        "is not below the upper one",
    )
