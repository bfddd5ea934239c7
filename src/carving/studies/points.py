"""What a study computes at each point: the quantities, their units, and the computations.

Each kind of computation (``--compute``) has a table of :class:`Variable` (name, unit,
long name) and a function from a run specification to those quantities, through the
package's public analyses: :func:`carving.simulate_run` (``run``, ``last-turn``),
:func:`carving.analysis.cycle.asymptotic_turn` (``asymptotic``),
:func:`carving.analysis.critical.critical_slopes` (``critical``) and
:func:`carving.analysis.critical_steering.critical_steering` (``critical-steering``).

A quantity that does not exist at a point (no asymptotic turn, no critical slope) is
NaN, the standard missing value of xarray, with the variables ``exists`` and
``reason`` (a termination code, named by the ``flag_meanings`` attribute) saying why.
A point whose options do not make a run at all (e.g. β_fin not above β_ini) has the
reason ``invalid_point``.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from carving.analysis.spec_build import BuiltRun, build_run
from carving.model.errors import ParameterError
from carving.model.parameters import Scales
from carving.model.reasons import Termination
from carving.model.results import TurnSummary
from carving.model.spec import RunSpec

if TYPE_CHECKING:
    from carving.analysis.cycle import AsymptoticTurn

#: Reason code of a point whose options make no run (outside the core's codes).
INVALID_POINT = 100
#: Reason codes and their names (``flag_values``/``flag_meanings`` of ``reason``).
REASONS: dict[int, str] = {t.code: t.value for t in Termination} | {INVALID_POINT: "invalid_point"}

#: The kinds of computation, in the order of ``--compute``'s help.
COMPUTE_KINDS = ("run", "last-turn", "asymptotic", "critical", "critical-steering")
#: Name of the turn dimension of ``--compute run``.
TURN_DIM = "turn"


@dataclass(frozen=True)
class Variable:
    """One stored quantity.

    Attributes
    ----------
    name : str
        Its name in the Dataset.
    unit : str
        Its unit (``V_sc`` etc.; empty: dimensionless).
    long_name : str
        What it is, in words.
    dtype : str
        ``"f8"``, ``"bool"`` or ``"i2"``.
    per_turn : bool
        True when it has the turn dimension (``--compute run``).
    """

    name: str
    unit: str
    long_name: str
    dtype: str = "f8"
    per_turn: bool = False

    @property
    def missing(self) -> Any:
        """Its value where it does not exist."""
        return {"f8": math.nan, "bool": False, "i2": INVALID_POINT}[self.dtype]

    def attrs(self) -> dict[str, Any]:
        """Attributes in the Dataset: units, long_name (and the reason codes)."""
        out: dict[str, Any] = {"units": self.unit or "1", "long_name": self.long_name}
        if self.name == "reason":
            out["flag_values"] = list(REASONS)
            out["flag_meanings"] = " ".join(REASONS.values())
        return out


def _v(name: str, unit: str, long_name: str, dtype: str = "f8") -> Variable:
    return Variable(name, unit, long_name, dtype)


_REASON = _v("reason", "", "how the runs end (completed: they settle)", "i2")
_EXISTS = _v("exists", "", "the asymptotic turn exists", "bool")
#: Summary quantities of a turn (``--compute last-turn`` and the asymptotic turn).
_SUMMARY = (
    _v("v_end", "V_sc", "speed at the end of the turn"),
    _v("v_end_kmh", "km/h", "speed at the end of the turn"),
    _v("phi_max_deg", "deg", "largest inclination angle Phi over the turn"),
    _v("g_max", "g", "largest g-force over the turn"),
    _v("R_min", "R_sc", "smallest turn radius"),
    _v("R_min_m", "m", "smallest turn radius"),
    _v("mean_v", "V_sc", "mean speed <v> over the traverse angle"),
    _v("mean_v_kmh", "km/h", "mean speed <v> over the traverse angle"),
    _v("geometric_term", "", "geometric term of the force budget (eq. s5)"),
    _v("friction_term", "", "friction term of the force budget (eq. s5)"),
    _v("drag_term", "", "drag term of the force budget (eq. s5)"),
)

VARIABLES: dict[str, tuple[Variable, ...]] = {
    "run": (
        _v("reason", "", "how the run ended", "i2"),
        _v("turns_completed", "", "turns that reached the end angle beta_fin"),
        *(Variable(v.name, v.unit, v.long_name, per_turn=True) for v in _SUMMARY[:8]),
    ),
    "last-turn": (
        _v("reason", "", "how the run ended", "i2"),
        _v("turns_completed", "", "turns that reached the end angle beta_fin"),
        *_SUMMARY,
    ),
    "asymptotic": (
        _EXISTS,
        _REASON,
        _SUMMARY[0],
        _SUMMARY[1],
        _v("multiplier", "", "multiplier F'(v*) of the turn map at the asymptotic turn"),
        _v("turns_to_converge", "", "turns the run needs to end within 1e-3 of v*"),
        *_SUMMARY[2:],
    ),
    "critical": (
        _v("reason", "", "invalid_point where the options make no run", "i2"),
        _v("alpha_ct_deg", "deg", "critical slope of pure carving alpha_c,t (eq. alpha-c)"),
        _v("alpha_c_deg", "deg", "critical slope alpha_c where Phi_max = Phi_c (eq. cr-angle)"),
        _v("alpha_c_analytic_deg", "deg", "analytic estimate of alpha_c (eq. cr-angle)"),
        _v("phi_max_deg", "deg", "largest inclination of the asymptotic turn at alpha_c"),
    ),
    "critical-steering": (
        _v("exists", "", "some steering angle gives an asymptotic turn", "bool"),
        _v("reason", "", "invalid_point where the options make no run", "i2"),
        _v("steering_c_deg", "deg", "critical steering angle: the smallest that settles"),
        _v("pure_carving", "", "the run settles without steering", "bool"),
        *(_SUMMARY[i] for i in (0, 1, 2, 3, 7)),
    ),
}


def variables(kind: str) -> tuple[Variable, ...]:
    """The variables of ``--compute kind``."""
    return VARIABLES[kind]


Values = dict[str, Any]


class _SummaryRow(NamedTuple):
    """The summary quantities of a turn the sweep stores (a TurnSummary's names)."""

    v_end: float
    phi_max_deg: float
    g_max: float
    R_min: float
    mean_v: float
    geometric_term: float
    friction_term: float
    drag_term: float


def _summary_values(s: TurnSummary | _SummaryRow, scales: Scales | None) -> Values:
    kmh = (lambda v: scales.speed_kmh(v)) if scales is not None else (lambda v: math.nan)
    metres = scales.sidecut_radius if scales is not None else math.nan
    return {
        "v_end": s.v_end,
        "v_end_kmh": kmh(s.v_end),
        "phi_max_deg": s.phi_max_deg,
        "g_max": s.g_max,
        "R_min": s.R_min,
        "R_min_m": s.R_min * metres,
        "mean_v": s.mean_v,
        "mean_v_kmh": kmh(s.mean_v),
        "geometric_term": s.geometric_term,
        "friction_term": s.friction_term,
        "drag_term": s.drag_term,
    }


def _scales(built: BuiltRun) -> Scales | None:
    skier = built.setup.skier
    return None if skier is None else skier.scales(built.setup.parameters.slope_deg)


def _cached_scales(built: BuiltRun, cache: dict[tuple[Any, float], Scales | None]) -> Scales | None:
    """:func:`_scales` of ``built``, kept in ``cache`` by skier and slope."""
    key = (built.setup.skier, built.setup.parameters.slope_deg)
    if key not in cache:
        cache[key] = _scales(built)
    return cache[key]


def _last_turn(built: BuiltRun, turns: int) -> Values:
    from carving.model.simulate import simulate_run

    r = simulate_run(built.setup, built.solver)
    done = sum(t.completed for t in r.turns)
    return {"reason": r.status.code, "turns_completed": float(done),
            **_summary_values(r.last_turn.summary, r.scales)}  # fmt: skip


def _run(built: BuiltRun, turns: int) -> Values:
    from carving.model.simulate import simulate_run

    r = simulate_run(built.setup, built.solver)
    per_turn = {v.name: np.full(turns, math.nan) for v in VARIABLES["run"] if v.per_turn}
    for i, turn in enumerate(r.turns[:turns]):
        for k, x in _summary_values(turn.summary, r.scales).items():
            if k in per_turn:
                per_turn[k][i] = x
    done = sum(t.completed for t in r.turns)
    return {"reason": r.status.code, "turns_completed": float(done), **per_turn}


def _asymptotic(built: BuiltRun, turns: int) -> Values:
    from carving.analysis.cycle import asymptotic_turn

    return _asymptotic_values(built, asymptotic_turn(built.setup))


def _asymptotic_values(built: BuiltRun, a: AsymptoticTurn) -> Values:
    if not a.exists or a.turn is None or a.v_end is None:
        code = a.reason.code if a.reason is not None else Termination.COMPLETED.code
        return {"exists": False, "reason": code}
    scales = _scales(built)
    n = a.turns_to_converge
    return {
        "exists": True,
        "reason": Termination.COMPLETED.code,
        **_summary_values(a.turn.summary, scales),
        "v_end": a.v_end,
        "v_end_kmh": scales.speed_kmh(a.v_end) if scales is not None else math.nan,
        "multiplier": a.multiplier,
        "turns_to_converge": math.nan if n is None else float(n),
    }


def _critical(built: BuiltRun, turns: int) -> Values:
    from carving.analysis.critical import SlopeSearch, critical_slopes

    s = built.setup
    search = SlopeSearch(
        s.parameters.sidecut_parameter,
        s.parameters.friction,
        turn_end_deg=s.turn_end_deg,
        transition=s.transition,
        balance=s.balance,
        root_policy=s.root_policy,
    )
    c = critical_slopes(search)
    return {
        "reason": Termination.COMPLETED.code,
        "alpha_ct_deg": _nan(c.alpha_ct_deg),
        "alpha_c_deg": _nan(c.alpha_c_deg),
        "alpha_c_analytic_deg": c.alpha_c_analytic_deg,
        "phi_max_deg": _nan(c.phi_max_deg),
    }


def _critical_steering(built: BuiltRun, turns: int) -> Values:
    from carving.analysis.critical_steering import critical_steering

    c = critical_steering(built.setup)
    out: Values = {
        "exists": c.exists,
        "reason": Termination.COMPLETED.code,
        "pure_carving": c.pure_carving,
        "steering_c_deg": _nan(c.steering_c_deg),
    }
    a = c.asymptotic
    if a is not None and a.turn is not None:
        values = _summary_values(a.turn.summary, _scales(built))
        out.update({k: values[k] for k in ("v_end", "v_end_kmh", "phi_max_deg", "g_max",
                                           "mean_v_kmh")})  # fmt: skip
    return out


def _nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


_COMPUTE: dict[str, Callable[[BuiltRun, int], Values]] = {
    "run": _run,
    "last-turn": _last_turn,
    "asymptotic": _asymptotic,
    "critical": _critical,
    "critical-steering": _critical_steering,
}


def point_spec(fixed: RunSpec, values: Mapping[str, Any]) -> RunSpec:
    """The specification of one point: the fixed options with the swept ones on top."""
    return fixed.updated(dict(values))


def asymptotic_points(specs: Sequence[RunSpec], *, parallel: bool = True) -> list[Values]:
    """The quantities of ``--compute asymptotic`` for many runs, their asymptotic turns
    computed together in compiled code (:func:`carving.analysis.cycle_batch.asymptotic_table`):
    the values :func:`compute_point` gives, to the tolerance of the asymptotic turn
    (``parallel``: use the cores; False in a worker of a process pool)."""
    from carving.analysis.cycle_batch import asymptotic_table

    out: list[Values] = [{"reason": INVALID_POINT} for _ in specs]
    built: list[tuple[int, BuiltRun]] = []
    for i, spec in enumerate(specs):
        with contextlib.suppress(ParameterError):  # an invalid point keeps its reason
            built.append((i, build_run(spec, shortest=False)))
    table = asymptotic_table([b.setup for _i, b in built], parallel=parallel)
    scales: dict[tuple[Any, float], Scales | None] = {}  # a grid repeats skier and slope
    # The table's columns as lists: the same numbers as Python floats, ints and bools,
    # without a numpy scalar made for every entry read.
    accepted, exists, reason = (c.tolist() for c in (table.accepted, table.exists, table.reason))
    summary = [table.v_end.tolist(), *(getattr(table, name).tolist() for name in table.SUMMARY)]
    rows = list(zip(*summary, strict=True))
    multiplier, turns = table.multiplier.tolist(), table.turns_to_converge.tolist()
    completed = Termination.COMPLETED.code
    for k, (i, b) in enumerate(built):
        if not accepted[k]:
            continue  # the analysis refuses the run (e.g. beta_end >= 180)
        if not exists[k]:
            out[i] = {"exists": False, "reason": reason[k]}
            continue
        row = _SummaryRow(*rows[k])
        out[i] = {
            "exists": True,
            "reason": completed,
            **_summary_values(row, _cached_scales(b, scales)),
            "multiplier": multiplier[k],
            "turns_to_converge": turns[k],
        }
    return out


def compute_point(kind: str, spec: RunSpec, turns: int = 1) -> Values:
    """The quantities of ``--compute kind`` for the run ``spec`` (``turns``: length of
    the turn dimension of ``run``).  Missing quantities are absent from the result; a
    point whose options make no run gives only ``reason = invalid_point``."""
    try:
        built = build_run(spec, shortest=False)
    except ParameterError:
        return {"reason": INVALID_POINT}
    try:
        return _COMPUTE[kind](built, turns)
    except ParameterError:
        # e.g. a setup an analysis refuses (beta_end >= 180 for an asymptotic turn)
        return {"reason": INVALID_POINT}
