"""The runs and analyses of a page state, computed once and cached.

Keys are the canonical URL query of a run's shortest specification
(:meth:`carving.model.spec.RunSpec.to_query`), so that the same run reached by different
routes (a slider, a shared link, a pin) is simulated once.  Every computation is bounded:
a run the page would take long to draw is refused with a message (:data:`MAX_SAMPLES`),
and the analyses are those of :mod:`carving.analysis` with their own bounds.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

from carving.analysis.critical import CriticalSlopes, SlopeSearch, critical_slopes
from carving.analysis.cycle import AsymptoticTurn, asymptotic_turn
from carving.analysis.roots import ConvergenceError
from carving.analysis.spec_build import BuiltRun, build_run
from carving.model.errors import ParameterError
from carving.model.results import RunResult
from carving.model.setup import RunSetup, lower_speed_limit, upper_speed_limit
from carving.model.simulate import simulate_run
from carving.model.spec import RunSpec
from carving.web.messages import error_text

#: Most samples (turns × samples per turn) the page simulates for one run: a 500-turn run
#: at the default 201 samples; larger runs are for ``carving run``.
MAX_SAMPLES = 100_500
#: Runs kept in the cache (each about 20 turns × 201 samples × 9 columns of doubles).
CACHE_RUNS = 128


class TooLargeError(ParameterError):
    """A run with more samples than the page draws."""


def check_size(built: BuiltRun) -> None:
    """Refuse a run of more than :data:`MAX_SAMPLES` samples, naming ``turns``."""
    samples = built.setup.turns * built.solver.samples_per_turn
    if samples > MAX_SAMPLES:
        raise TooLargeError(
            "turns",
            f"x samples = {samples} is more than the {MAX_SAMPLES} samples the page draws; "
            "ask for fewer turns or samples (carving run has no such limit)",
        )


def built_of(query: str) -> BuiltRun:
    """The run of a canonical query (see :meth:`RunSpec.to_query`)."""
    return _built(query.lstrip("?"))


@functools.lru_cache(maxsize=CACHE_RUNS)
def _built(query: str) -> BuiltRun:
    return build_run(RunSpec.from_query(query))


def key_of(built: BuiltRun) -> str:
    """The cache key of a run: its shortest specification as a query."""
    return built.spec.to_query()


def run_of(built: BuiltRun) -> RunResult:
    """The simulated run (cached by :func:`key_of`); raises :class:`TooLargeError`."""
    check_size(built)
    return _run(key_of(built))


@functools.lru_cache(maxsize=CACHE_RUNS)
def _run(query: str) -> RunResult:
    built = _built(query)
    return simulate_run(built.setup, built.solver)


class Asymptotic(NamedTuple):
    """The asymptotic turn of a run, or why it could not be computed."""

    turn: AsymptoticTurn | None
    note: str


def asymptotic_of(built: BuiltRun) -> Asymptotic:
    """The asymptotic turn of the run (:func:`carving.analysis.cycle.asymptotic_turn`)."""
    return _asymptotic(key_of(built))


@functools.lru_cache(maxsize=CACHE_RUNS)
def _asymptotic(query: str) -> Asymptotic:
    setup = _built(query).setup
    if setup.turn_end_deg >= 180.0:
        return Asymptotic(None, "not defined for a single turn (beta_end >= 180 deg)")
    try:
        return Asymptotic(asymptotic_turn(setup), "")
    except (ParameterError, ConvergenceError, ArithmeticError) as err:
        return Asymptotic(None, f"could not be found: {error_text(err)}")


class Critical(NamedTuple):
    """The critical slopes α_c,t and α_c of the run's skis and snow, or why none."""

    slopes: CriticalSlopes | None
    note: str


def slope_search(setup: RunSetup) -> SlopeSearch:
    """Everything of ``setup`` but the slope: what the critical slopes depend on."""
    return SlopeSearch(
        sidecut_parameter=setup.parameters.sidecut_parameter,
        friction=setup.parameters.friction,
        turn_end_deg=setup.turn_end_deg,
        transition=setup.transition,
        balance=setup.balance,
        root_policy=setup.root_policy,
    )


def critical_of(built: BuiltRun) -> Critical:
    """α_c,t and α_c (:func:`carving.analysis.critical.critical_slopes`), cached by the
    search (they do not depend on the slope)."""
    setup = built.setup
    if not 90.0 < setup.turn_end_deg < 180.0:
        return Critical(None, "defined for linked turns ending at 90 < beta_end < 180 deg")
    try:
        search = slope_search(setup)
    except ParameterError as err:
        return Critical(None, f"not defined here: {error_text(err)}")
    return _critical(search)


@functools.lru_cache(maxsize=CACHE_RUNS)
def _critical(search: SlopeSearch) -> Critical:
    try:
        return Critical(critical_slopes(search), "")
    except (ParameterError, ConvergenceError, ArithmeticError) as err:
        return Critical(None, f"could not be found: {error_text(err)}")


class SpeedWindow(NamedTuple):
    """The speeds at which a skier can carve at one traverse angle [V_sc]."""

    beta_deg: float
    lower: float
    upper: float

    @property
    def open(self) -> bool:
        """True when some speed carves here."""
        return self.lower < self.upper


def speed_window(setup: RunSetup, beta_deg: float | None = None) -> SpeedWindow:
    """The lower and upper speed limits at β (default the run's start β_ini) (eqs. cc2d,
    cc1d), for the run's slope and balance law."""
    beta = setup.initial_traverse_deg if beta_deg is None else beta_deg
    beta = math.fmod(beta, 360.0)
    lo = lower_speed_limit(setup.parameters, setup.balance, beta)
    hi = upper_speed_limit(setup.parameters, setup.balance, beta)
    return SpeedWindow(beta, lo, hi)


def clear_caches() -> None:
    """Forget every cached run and analysis (for tests and benchmarks)."""
    for cached in (_built, _run, _asymptotic, _critical):
        cached.cache_clear()
