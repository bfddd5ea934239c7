"""Results of a run: per-turn samples and summaries, and the run as a whole.

All quantities are dimensionless (speeds in V_sc, lengths in R_sc, times in
T_sc, angles in radians in the sample arrays and degrees in the summaries)
unless their name carries a unit suffix (``_kmh``, ``_m``, ``_s``).  The
dimensional twins need the skier's scales, which a run has when its setup has
a :class:`~carving.model.parameters.SkierSki`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from carving.model.parameters import Scales
from carving.model.reasons import Termination
from carving.model.setup import RunSetup, SolverOptions
from carving.model.transition_record import TransitionRecord

if TYPE_CHECKING:
    from carving.model.terrain_run import Landing, TakeOff, TurnSlopes


def _scheduled_columns(
    parts: Sequence[tuple[Turn, dict[str, np.ndarray], str]], laws: dict[int, Any]
) -> dict[str, np.ndarray]:
    """The angulation held at each sample where a balance law varies through the turn:
    η and Θ(0) = arctan A [deg] (columns ``eta`` and ``angulation_offset_deg``); empty
    (NaN) on the flat skis of a transition's samples."""
    eta, theta = [], []
    for t, c, phase in parts:
        if phase != "carving":
            eta.append(np.full(len(c["t"]), math.nan))
            theta.append(np.full(len(c["t"]), math.nan))
            continue
        at = [laws[t.index].at(float(b)) for b in c["beta_deg"]]
        eta.append(np.array([a.eta for a in at]))
        theta.append(np.array([a.offset_deg for a in at]))
    return {"eta": np.concatenate(eta), "angulation_offset_deg": np.concatenate(theta)}


#: Columns of the sample table, with their units.
SAMPLE_COLUMNS: dict[str, str] = {
    "beta_deg": "traverse angle β [deg]",
    "t": "time [T_sc]",
    "x": "position across the slope [R_sc]",
    "y": "position down the fall line [R_sc]",
    "v": "speed [V_sc]",
    "R": "turn radius [R_sc]",
    "psi_deg": "ski inclination Ψ [deg]",
    "phi_deg": "inclination of the effective gravity Φ [deg]",
    "g_force": "g-force cos α / cos Φ [g]",
}


@dataclass(frozen=True, eq=False)
class TurnSamples:
    """A turn sampled evenly in β (arrays of equal length).

    Attributes
    ----------
    beta : ndarray
        Traverse angle β [rad].
    t : ndarray
        Time since the start of the run [T_sc].
    x, y : ndarray
        Position on the slope, y down the fall line [R_sc].
    v : ndarray
        Speed [V_sc].
    R : ndarray
        Turn radius [R_sc].
    psi : ndarray
        Ski inclination Ψ [rad] (eq. turn-r: R = cos Ψ).
    phi : ndarray
        Inclination of the effective gravity Φ [rad] (eq. turn-phi); negative
        when the skier is counter-inclined.
    g_force : ndarray
        cos α / cos Φ [g] (eq. g-force).
    """

    beta: np.ndarray
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    v: np.ndarray
    R: np.ndarray
    psi: np.ndarray
    phi: np.ndarray
    g_force: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            getattr(self, f.name).setflags(write=False)

    def __len__(self) -> int:
        return int(self.beta.shape[0])

    @property
    def beta_deg(self) -> np.ndarray:
        """β [deg]."""
        return np.degrees(self.beta)

    @property
    def psi_deg(self) -> np.ndarray:
        """Ψ [deg]."""
        return np.degrees(self.psi)

    @property
    def phi_deg(self) -> np.ndarray:
        """Φ [deg]."""
        return np.degrees(self.phi)

    def columns(self) -> dict[str, np.ndarray]:
        """The samples as named columns (see :data:`SAMPLE_COLUMNS`)."""
        return {
            "beta_deg": self.beta_deg,
            "t": self.t,
            "x": self.x,
            "y": self.y,
            "v": self.v,
            "R": self.R,
            "psi_deg": self.psi_deg,
            "phi_deg": self.phi_deg,
            "g_force": self.g_force,
        }


#: Where a turn's quantities grow without bound: the end of a turn at a loss of balance
#: on the branch where the turn radius goes to zero (a' -> 1 with b' >= 0).
_ZERO_RADIUS_END = (
    "the turn radius R -> 0 where balance is lost at the end of the turn (the upper speed "
    "limit, eq. cc1d)"
)


def _diverges(time_twin: str) -> str:
    return f"unbounded: its beta-average diverges as {_ZERO_RADIUS_END}; {time_twin} is finite"


#: Why each quantity of :class:`TurnSummary` that can grow without bound has no value.
UNBOUNDED_AT_ZERO_RADIUS: dict[str, str] = {
    "g_max": "unbounded: the g-force cos alpha / cos Phi grows without bound as "
    + _ZERO_RADIUS_END,
    "mean_inv_R": _diverges("time_mean_inv_R"),
    "mean_g": _diverges("time_mean_g"),
    "friction_term": _diverges("time_friction_term"),
}
#: The same for the time averages of a turn that could not start there (no duration: its
#: averages are the values at its one point).
_AT_ZERO_RADIUS_START = (
    "unbounded: the turn could not start, and its value at that point grows without bound "
    "as " + _ZERO_RADIUS_END
)
UNBOUNDED_AT_ZERO_RADIUS_START: dict[str, str] = {
    name: _AT_ZERO_RADIUS_START for name in ("time_mean_inv_R", "time_mean_g", "time_friction_term")
}


@dataclass(frozen=True)
class TurnSummary:
    """What a turn did, in numbers.

    Averages ``mean_*`` are over β, the paper's "mean turn value" ⟨·⟩ of
    eq. s5; ``time_mean_*`` are over time.  ``geometric_term``,
    ``friction_term`` and ``drag_term`` are the three terms of eq. s5,
    ⟨sin β⟩ tan α, ⟨μ / cos Φ⟩ (μ⟨1/R⟩ for a stacked skier) and K⟨v²⟩; their
    ``time_`` versions are time averages, for which
    ``time_geometric_term − time_friction_term − time_drag_term = (v_end − v_start) / duration``
    holds to the accuracy of the integration (eq. deq-speed integrated over the turn;
    the quadratures share the steps of the state but not its error control).

    Attributes
    ----------
    beta_start_deg, beta_end_deg : float
        β at the start and end of the turn [deg].
    v_start, v_end : float
        Speed at the start and end [V_sc].
    R_min : float
        Smallest turn radius [R_sc]; ``beta_at_R_min_deg`` where [deg].
    psi_max_deg : float
        Largest ski inclination Ψ [deg]; ``beta_at_psi_max_deg`` where (the β of
        R_min, since R = cos Ψ).
    phi_max_deg : float
        Largest inclination Φ [deg]; ``beta_at_phi_max_deg`` where.
    g_max : float
        Largest g-force [g]; ``beta_at_g_max_deg`` where.
    mean_v, mean_inv_R, mean_g : float
        ⟨v⟩ [V_sc], ⟨1/R⟩ [1/R_sc], ⟨g⟩ [g] over β.
    time_mean_v, time_mean_inv_R, time_mean_g : float
        The same averaged over time.
    duration : float
        Time taken [T_sc].
    path_length : float
        Distance travelled along the trajectory [R_sc].
    dx, dy : float
        Displacement across the slope and down the fall line [R_sc].
    counter_inclined_fraction : float
        Fraction of the turn's β-range with the skier counter-inclined
        (``a' + b' < 0``; only under the squared root policy) [-].
    steps : int
        Integrator steps taken.
    unbounded : tuple of str
        The quantities that grow without bound over the turn, whose value is ``inf``
        (:data:`UNBOUNDED_AT_ZERO_RADIUS`): a turn that ends where balance is lost with
        the turn radius going to zero (``a' → 1`` with ``b' ≥ 0``, eq. cc1d) has an
        unbounded g-force and divergent β-averages of 1/R, g and μ/cos Φ (R falls
        linearly to zero in β, so their integrals over β grow like log(1/R)); the time
        averages stay finite.  Empty for every other turn.
    """

    beta_start_deg: float
    beta_end_deg: float
    v_start: float
    v_end: float
    R_min: float
    beta_at_R_min_deg: float
    psi_max_deg: float
    beta_at_psi_max_deg: float
    phi_max_deg: float
    beta_at_phi_max_deg: float
    g_max: float
    beta_at_g_max_deg: float
    mean_v: float
    mean_inv_R: float
    mean_g: float
    time_mean_v: float
    time_mean_inv_R: float
    time_mean_g: float
    duration: float
    path_length: float
    dx: float
    dy: float
    counter_inclined_fraction: float
    geometric_term: float
    friction_term: float
    drag_term: float
    time_geometric_term: float
    time_friction_term: float
    time_drag_term: float
    steps: int
    unbounded: tuple[str, ...] = ()

    @property
    def friction_to_drag(self) -> float:
        """Ratio of the friction and drag terms of eq. s5 (inf without drag)."""
        return self.friction_term / self.drag_term if self.drag_term > 0.0 else math.inf

    def omissions(self, scales: Scales | None = None) -> dict[str, str]:
        """Why each key that :meth:`as_dict` leaves out has no value (unbounded ones)."""
        why = {**UNBOUNDED_AT_ZERO_RADIUS, **UNBOUNDED_AT_ZERO_RADIUS_START}
        out = {name: why[name] for name in self.unbounded}
        if scales is not None and "mean_inv_R" in self.unbounded:
            out["mean_inv_R_per_m"] = UNBOUNDED_AT_ZERO_RADIUS["mean_inv_R"]
        return out

    def as_dict(self, scales: Scales | None = None) -> dict[str, Any]:
        """The summary as a flat dict, with dimensional twins when ``scales`` is given;
        the unbounded quantities are left out (:meth:`omissions` says why)."""
        d: dict[str, Any] = asdict(self)
        del d["unbounded"]
        if scales is not None:
            for key in ("v_start", "v_end", "mean_v", "time_mean_v"):
                d[f"{key}_kmh"] = scales.speed_kmh(d[key])
                d[f"{key}_ms"] = scales.speed_ms(d[key])
            for key in ("R_min", "path_length", "dx", "dy"):
                d[f"{key}_m"] = scales.length_m(d[key])
            d["duration_s"] = scales.time_s(d["duration"])
            d["mean_inv_R_per_m"] = d["mean_inv_R"] / scales.sidecut_radius
        for key in self.omissions(scales):
            del d[key]
        return d


@dataclass(frozen=True, eq=False)
class Turn:
    """One turn of a run.

    Attributes
    ----------
    index : int
        Turn number, from 1.
    direction : str
        ``"right"`` or ``"left"``.
    reason : Termination
        How the turn ended.
    samples : TurnSamples
        The turn sampled evenly in β.
    summary : TurnSummary
        The turn's numbers.
    transition_after : TransitionRecord or None
        The finite transition that follows the turn (crossover, skidded phase); None
        when the transition is instantaneous or the turn is the run's last.
    """

    index: int
    direction: str
    reason: Termination
    samples: TurnSamples
    summary: TurnSummary
    transition_after: TransitionRecord | None = None
    #: The local slopes of a turn over a terrain profile (None on a plane).
    slopes: TurnSlopes | None = None

    @property
    def completed(self) -> bool:
        """True when the turn reached β_fin."""
        return self.reason.completed

    def as_dict(self, scales: Scales | None = None, mass: float | None = None) -> dict[str, Any]:
        """The turn's summary for files, with index, direction and reason, and the
        ``transition_*`` numbers of a finite transition after it."""
        d: dict[str, Any] = {"index": self.index, "direction": self.direction}
        d.update(self.summary.as_dict(scales))
        d["reason"] = self.reason.value
        d["completed"] = self.completed
        if self.transition_after is not None:
            d.update(self.transition_after.summary.as_dict(scales, mass))
        if self.slopes is not None:
            d.update(self.slopes.as_dict())
        return d


@dataclass(frozen=True, eq=False)
class RunResult:
    """A simulated run.

    Attributes
    ----------
    setup : RunSetup
        What was run.
    solver : SolverOptions
        How it was integrated.
    turns : tuple of Turn
        The turns, in order.  A run that cannot start its next turn ends with a
        zero-length turn carrying the reason.
    status : Termination
        ``COMPLETED`` when every turn completed, else the reason of the last turn, or of
        the finite transition after it (``stopped_in_transition``, ``skid_not_arrested``).
    message : str
        A sentence saying how the run ended.
    scales : Scales or None
        The skier's scales on this slope, when the setup has a skier.
    """

    setup: RunSetup
    solver: SolverOptions
    turns: tuple[Turn, ...]
    status: Termination
    message: str
    scales: Scales | None
    #: Where the skier left the snow (a run over a terrain profile ending ``airborne``).
    takeoff: TakeOff | None = None
    #: The end of the flight after the take-off (``RunSetup.flight``).
    landing: Landing | None = None

    @property
    def completed(self) -> bool:
        """True when every turn completed."""
        return self.status.completed

    @property
    def last_turn(self) -> Turn:
        """The last turn simulated."""
        return self.turns[-1]

    @property
    def final_speed(self) -> float:
        """Speed at the end of the run [V_sc]."""
        return self.turns[-1].summary.v_end

    def end_speeds(self) -> np.ndarray:
        """Speed at the end of each turn [V_sc]."""
        return np.array([t.summary.v_end for t in self.turns])

    def columns(self) -> dict[str, np.ndarray]:
        """All samples of all turns as columns, with ``turn`` and ``direction`` first,
        and dimensional twins when the run has scales."""
        return self._columns_of(self.turns)

    def column_chunks(self, max_rows: int) -> Iterator[dict[str, np.ndarray]]:
        """The columns of :meth:`columns`, in chunks of whole turns of about
        ``max_rows`` rows (at least one turn each), for writers that stream."""
        group: list[Turn] = []
        rows = 0
        for turn in self.turns:
            after = turn.transition_after
            n = len(turn.samples) + (len(after.path) if after is not None else 0)
            if group and rows + n > max_rows:
                yield self._columns_of(group)
                group, rows = [], 0
            group.append(turn)
            rows += n
        if group or not self.turns:
            yield self._columns_of(group)

    def _columns_of(self, turns: Sequence[Turn]) -> dict[str, np.ndarray]:
        # A run with finite transitions has their samples too, after the turn they
        # follow, told apart by a ``phase`` column (TRANSITION_COLUMNS).
        finite = not self.setup.transition.is_instantaneous
        parts: list[tuple[Turn, dict[str, np.ndarray], str]] = []
        for t in turns:
            parts.append((t, t.samples.columns(), "carving"))
            if finite and t.transition_after is not None and len(t.transition_after.path):
                parts.append((t, self._transition_columns(t), ""))
        cols: dict[str, np.ndarray] = {
            "turn": np.concatenate(
                [np.full(len(c["t"]), t.index) for t, c, _ in parts] or [np.array([], int)]
            ),
            "direction": np.concatenate(
                [np.full(len(c["t"]), t.direction) for t, c, _ in parts] or [np.array([], str)]
            ),
        }
        if finite:
            cols["phase"] = np.concatenate(
                [np.full(len(c["t"]), ph) if ph else c["phase"] for _, c, ph in parts]
                or [np.array([], str)]
            )
        for key in SAMPLE_COLUMNS:
            cols[key] = np.concatenate([c[key] for _, c, _ in parts] or [np.array([])])
        if self.scales is not None:
            s = self.scales
            cols["t_s"] = cols["t"] * s.carving_time
            cols["x_m"] = cols["x"] * s.sidecut_radius
            cols["y_m"] = cols["y"] * s.sidecut_radius
            cols["v_ms"] = cols["v"] * s.carving_speed
            cols["v_kmh"] = cols["v"] * s.carving_speed_kmh
            cols["R_m"] = cols["R"] * s.sidecut_radius
            if self.setup.terrain is not None:
                # The run starts at the profile's start: y is the arc length down it.
                here = self.setup.terrain.at(cols["y_m"])
                cols["horizontal_m"] = here.horizontal
                cols["elevation_m"] = here.elevation
                cols["slope_deg"] = here.slope_deg
        laws = {t.index: self.setup.balance_of(t.index - 1) for t in turns}
        if any(law.is_scheduled for law in laws.values()):
            cols.update(_scheduled_columns(parts, laws))
        return cols

    def _transition_columns(self, turn: Turn) -> dict[str, np.ndarray]:
        """The sample columns of the transition after ``turn``: flat skis (Ψ = 0, the
        normal force m g cos α: g-force cos α); R and Φ are the carving turn's and have
        no value there (NaN: empty cells)."""
        assert turn.transition_after is not None
        path = turn.transition_after.path
        n = len(path)
        nan = np.full(n, math.nan)
        return {
            "phase": path.phase,
            "beta_deg": np.degrees(path.beta),
            "t": path.t,
            "x": path.x,
            "y": path.y,
            "v": path.v,
            "R": nan,
            "psi_deg": np.zeros(n),
            "phi_deg": nan.copy(),
            "g_force": np.full(n, math.cos(math.radians(self.setup.parameters.slope_deg))),
        }

    def to_dict(self) -> dict[str, Any]:
        """The run for files: status, message, parameters, scales and turn summaries."""
        st = self.setup
        p = st.parameters
        params: dict[str, Any] = {
            "name": st.name,
            "slope_deg": p.slope_deg,
            "friction": p.friction,
            "K": p.sidecut_parameter,
            "initial_traverse_deg": st.initial_traverse_deg,
            "initial_speed": st.initial_speed,
            "turn_end_deg": st.turn_end_deg,
            "turns": st.turns,
            "steering_deg": st.transition.steering_deg,
            "transition": _transition_dict(st),
            "balance": st.balance.as_dict(),
            "root_policy": st.root_policy.value,
            "limits": st.limits.as_dict(),
        }
        if st.skier is not None:
            params["skier"] = {
                "name": st.skier.name,
                "sidecut_radius_m": st.skier.sidecut_radius,
                "drag_length_m": st.skier.drag_length,
                "mass_kg": st.skier.mass,
                "ski_length_m": st.skier.ski_length,
                "gravity_ms2": st.skier.gravity,
                "citation": st.skier.citation,
            }
        scales: dict[str, Any] = {
            "V_sc": 1.0,
            "R_sc": 1.0,
            "T_sc": 1.0,
        }
        omitted: dict[str, str] = {}
        if math.isfinite(p.speed_ratio):
            scales["Sr"] = p.speed_ratio
        else:
            omitted["scales.Sr"] = "V_g/V_sc is infinite without drag (K = 0)"
        if self.scales is not None:
            scales.update(self.scales.as_dict())
        data: dict[str, Any] = {
            "status": self.status.value,
            "message": self.message,
            "completed": self.completed,
            "parameters": params,
            "scales": scales,
            "solver": {
                "method": "Dormand-Prince 8(5,3) (DOP853), compiled",
                "rtol": self.solver.rtol,
                "atol": self.solver.atol,
                "max_step_deg": self.solver.max_step_deg,
            },
            "units": {
                "speed": "V_sc",
                "length": "R_sc",
                "time": "T_sc",
                "angle": "deg",
                "g_force": "g",
                # The transitions' works and dissipations (their _J twins are in joules).
                "energy": "V_sc^2 (per unit mass)",
            },
            "turns": [
                t.as_dict(self.scales, st.skier.mass if st.skier else None) for t in self.turns
            ],
        }
        if st.terrain is not None:
            params["terrain"] = {
                "name": st.terrain.name,
                "length_m": st.terrain.length,
                "flight": st.flight,
            }
        if self.takeoff is not None:
            data["takeoff"] = self.takeoff.as_dict()
        if self.landing is not None:
            data["landing"] = self.landing.as_dict()
        for i, t in enumerate(self.turns):
            for key, why in t.summary.omissions(self.scales).items():
                omitted[f"turns[{i}].{key}"] = why
        if omitted:
            data["omitted"] = omitted
        return data


def _transition_dict(setup: RunSetup) -> dict[str, Any]:
    """The run's transition phases for files (docs/transitions.md)."""
    tr = setup.transition
    d: dict[str, Any] = {
        "crossover_duration": tr.crossover.duration,
        "crossover_length": tr.crossover.length,
        "skidded": tr.skid is not None,
    }
    if tr.skid is not None:
        d["lateral_resistance"] = tr.skid.lateral_resistance
    return d
