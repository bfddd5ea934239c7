"""What a run is: its parameters, initial state, turns, transitions, balance and limits."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import InitialStateError, ParameterError, check_range, check_whole
from carving.model.limits import Limits
from carving.model.parameters import ModelParameters, SkierSki
from carving.model.terrain import TerrainProfile
from carving.model.transitions import Transition

#: Most turns a run may have.
MAX_TURNS = 10_000
#: Largest initial speed accepted [V_sc]: far above every upper speed limit of a slope
#: below 90°, and small enough that v² and every square of the closure stay finite.
MAX_SPEED = 1e3
#: Largest friction μ, sidecut parameter K, angulation ratio η and offset A accepted [-]:
#: far beyond any skier (the paper's μ = 0.04, K = 0.0325, η ≤ 3), and small enough that
#: the coefficients a', b' of the closure and their squares stay finite.
MAX_COEFFICIENT = 1e3


@dataclass(frozen=True)
class SolverOptions:
    """Accuracy and output options of the compiled integrator.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerance of the local error per step, on
        (v², x, y, t).  ``rtol`` in [1e-14, 1e-3], ``atol`` in [1e-16, 1e-3].
    max_step_deg : float
        Largest step in β [deg], in (0, 45].  Events are found inside a step
        too (the margins are looked at mid-step where they curve towards zero), so
        this mainly bounds the step on very smooth turns.
    max_steps : int
        Largest number of steps per turn.
    samples_per_turn : int
        Number of samples per turn, evenly spaced in β, at least 2.
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_step_deg: float = 10.0
    max_steps: int = 200_000
    samples_per_turn: int = 201

    def __post_init__(self) -> None:
        object.__setattr__(self, "rtol", check_range("rtol", self.rtol, 1e-14, 1e-3))
        object.__setattr__(self, "atol", check_range("atol", self.atol, 1e-16, 1e-3))
        object.__setattr__(
            self,
            "max_step_deg",
            check_range("max_step_deg", self.max_step_deg, 0.0, 45.0, low_open=True, unit="deg"),
        )
        object.__setattr__(
            self, "max_steps", check_whole("max_steps", self.max_steps, 10, 10_000_000)
        )
        object.__setattr__(
            self,
            "samples_per_turn",
            check_whole("samples_per_turn", self.samples_per_turn, 2, 1_000_000),
        )

    @property
    def max_step(self) -> float:
        """Largest step [rad]."""
        return math.radians(self.max_step_deg)


@dataclass(frozen=True)
class TurnControl:
    """What the skier chooses for one turn of a run: where it ends, the steering of the
    transition that follows it and, optionally, the angulation during it.

    Parameters
    ----------
    turn_end_deg : float
        β_fin of this turn [deg] (checked against the turn's start by :class:`RunSetup`).
    steering_deg : float
        Steering angle Δβ [deg] of the transition at the end of this turn (eqs. str1,
        str2), in [0, 90); unused after the last turn.
    balance : BalanceLaw or None
        The balance law of this turn (angulation, sec. "The effect of angulation");
        None: the run's own.
    """

    turn_end_deg: float
    steering_deg: float = 0.0
    balance: BalanceLaw | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "turn_end_deg",
            check_range("turn_end_deg", self.turn_end_deg, 0.0, 540.0, unit="deg"),
        )
        # Transition checks Δβ's range (one home of that rule).
        object.__setattr__(self, "steering_deg", Transition(self.steering_deg).steering_deg)
        if self.balance is not None and not isinstance(self.balance, BalanceLaw):
            raise ParameterError("balance", "of a turn control must be a BalanceLaw or None")

    @property
    def transition(self) -> Transition:
        """The transition at the end of this turn."""
        return Transition(self.steering_deg)


@dataclass(frozen=True)
class RunSetup:
    """A run of linked carving turns, or a single turn (sec. "Ideal carving solutions").

    The run starts as a right turn at β_ini with speed v_ini and x = y = t = 0.
    Each turn ends at β_fin; the transition starts the next one.  A single turn
    (``turns = 1``) may run past β = 180° up to β_ini + 360°: the 360° turn of
    sec. "The effect of angulation".

    Parameters
    ----------
    parameters : ModelParameters
        α, μ and K.
    initial_traverse_deg : float
        β_ini [deg], in (0, 180).
    initial_speed : float
        v_ini [V_sc], in (0, 1000] (:data:`MAX_SPEED`).
    turn_end_deg : float
        β_fin [deg]: in (β_ini, 180) for linked turns, in (β_ini, β_ini + 360]
        for a single turn.
    turns : int
        Number of turns, in [1, 10000].
    transition : Transition
        Ideal (Δβ = 0) or steered.  The steered restart angle 180° − β_fin + Δβ
        must be below β_fin.
    balance : BalanceLaw
        Stacked, angulation ratio η or angulation offset A (each at most 1000, see
        :class:`BalanceLaw`).  For a run, μ and K must also be at most 1000
        (:data:`MAX_COEFFICIENT`).
    root_policy : RootPolicy
        ``PHYSICAL`` (default) or ``SQUARED``.
    limits : Limits
        Optional limits on Φ, g-force, R and snow shear.
    skier : SkierSki or None
        The skier on skis, for dimensional output; its R_sc/L_g must equal K.
    name : str
        Label of the run (a preset's name).
    controls : tuple of TurnControl
        Per-turn controls (one per turn), e.g. the line through a course; empty (the
        default): every turn ends at ``turn_end_deg``, every transition is
        ``transition`` and every turn has ``balance``, exactly the run without them.
        With controls, ``turn_end_deg`` and the steering of ``transition`` are not used
        (its crossover and skidded phase are: :meth:`transition_after`).
    terrain : TerrainProfile or None
        A slope whose steepness varies down the fall line (docs/terrain.md); the run
        starts at the profile's start, the scales use the run's slope α as α_ref and
        the skier's R_sc converts the profile's metres.  None (the default): the plane.
    flight : bool
        Follow the ballistic flight of a skier who leaves the snow over the terrain to
        the landing (needs ``terrain``).
    """

    parameters: ModelParameters = field(default_factory=lambda: ModelParameters(15.0))
    initial_traverse_deg: float = 54.0
    initial_speed: float = 0.57
    turn_end_deg: float = 162.0
    turns: int = 20
    transition: Transition = field(default_factory=Transition)
    balance: BalanceLaw = field(default_factory=BalanceLaw)
    root_policy: RootPolicy = RootPolicy.PHYSICAL
    limits: Limits = field(default_factory=Limits)
    skier: SkierSki | None = None
    name: str = "custom"
    controls: tuple[TurnControl, ...] = ()
    terrain: TerrainProfile | None = None
    flight: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.parameters, ModelParameters):
            raise ParameterError("parameters", "must be a ModelParameters")
        object.__setattr__(self, "turns", check_whole("turns", self.turns, 1, MAX_TURNS))
        b0 = check_range(
            "initial_traverse_deg",
            self.initial_traverse_deg,
            0.0,
            180.0,
            low_open=True,
            high_open=True,
            unit="deg",
        )
        object.__setattr__(self, "initial_traverse_deg", b0)
        if self.turns == 1:
            b1 = check_range(
                "turn_end_deg", self.turn_end_deg, b0, b0 + 360.0, low_open=True, unit="deg"
            )
        else:
            b1 = check_range(
                "turn_end_deg",
                self.turn_end_deg,
                b0,
                180.0,
                low_open=True,
                high_open=True,
                unit="deg",
            )
        object.__setattr__(self, "turn_end_deg", b1)
        object.__setattr__(
            self,
            "initial_speed",
            check_range("initial_speed", self.initial_speed, 0.0, low_open=True, unit="V_sc"),
        )
        object.__setattr__(self, "root_policy", RootPolicy.parse(self.root_policy))
        if self.turns > 1:
            self.transition.check_turn_end(b1)
        object.__setattr__(self, "controls", tuple(self.controls))
        if self.controls:
            check_controls(self)
        if self.skier is not None:
            self.skier.check_consistent(self.parameters)
        check_terrain(self)
        check_representable(self)
        check_transition_plane(self)
        check_initial_state(self)

    # --- derived quantities ---------------------------------------------------------------
    @property
    def physical(self) -> bool:
        """True under the physical root policy."""
        return self.root_policy is RootPolicy.PHYSICAL

    def turn_end(self, i: int) -> float:
        """β_fin of turn i (from 0) [deg]."""
        return self.controls[i].turn_end_deg if self.controls else self.turn_end_deg

    def steering_after(self, i: int) -> float:
        """Δβ [deg] of the transition at the end of turn i (from 0)."""
        return self.controls[i].steering_deg if self.controls else self.transition.steering_deg

    def transition_after(self, i: int) -> Transition:
        """The transition at the end of turn i (from 0): the run's, with the turn's own
        steering angle when the run has per-turn controls (the crossover and the skidded
        phase are the run's)."""
        if not self.controls:
            return self.transition
        return self.transition.with_steering(self.controls[i].steering_deg)

    @property
    def has_finite_transition(self) -> bool:
        """True when the run's transition, or one after a turn (per-turn steering with a
        skidded phase), is finite: a crossover or a skidded phase (docs/transitions.md)."""
        if not self.transition.is_instantaneous:
            return True
        if not self.controls:  # every transition is the run's: no loop over the turns
            return False
        return not all(self.transition_after(i).is_instantaneous for i in range(self.turns - 1))

    def balance_of(self, i: int) -> BalanceLaw:
        """The balance law of turn i (from 0)."""
        law = self.controls[i].balance if self.controls else None
        return self.balance if law is None else law

    def core_parameters(
        self, right_turn: bool = True, balance: BalanceLaw | None = None
    ) -> np.ndarray:
        """The parameter vector of the compiled core for one turn (with the run's balance
        law, or ``balance``).  A new array on every call (callers may change it)."""
        law = self.balance if balance is None else balance
        if law is not self.balance or self.terrain is not None:
            return self._pack_core_parameters(right_turn, law)
        return self._own_core_parameters(bool(right_turn)).copy()

    def _own_core_parameters(self, right_turn: bool) -> np.ndarray:
        """The parameter vector of the run's own law on a plane, packed once per direction
        and kept: the setup's own check of its initial state packs it, and so does every
        analysis of the run after it (the turn map of an asymptotic sweep's point).  The
        array kept, not a copy: only to be read."""
        cache: dict[bool, np.ndarray] = self.__dict__.setdefault("_core_parameters", {})
        if right_turn not in cache:
            cache[right_turn] = self._pack_core_parameters(right_turn, self.balance)
        return cache[right_turn]

    def _pack_core_parameters(self, right_turn: bool, law: BalanceLaw) -> np.ndarray:
        from carving.core.system import pack_parameters  # the core loads numba: on use only

        p = self.parameters
        t, g, r, c = self.limits.core_values()
        vector = pack_parameters(
            p.tan_alpha,
            p.friction,
            p.sidecut_parameter,
            law.eta,
            law.offset,
            right_turn,
            self.physical,
            t,
            g,
            r,
            c,
            law.load,
            terrain=self.terrain_block(),
        )
        if law.is_scheduled:
            vector = _with_schedule(vector, law)
        return vector

    def terrain_block(self, start: float = 0.0) -> np.ndarray | None:
        """The terrain block of the core's parameters with the turn starting ``start``
        [R_sc] down the profile (None on a plane)."""
        if self.terrain is None:
            return None
        assert self.skier is not None  # check_terrain
        r = self.skier.sidecut_radius
        return self.terrain.core_block(r, start * r)

    def check_plane(self, what: str) -> None:
        """Raise :class:`ParameterError` if the run has a terrain: ``what`` (the batch core:
        asymptotic turns, sweeps of turns, courses) works on a plane slope only."""
        if self.terrain is not None:
            raise ParameterError(
                "terrain",
                f"is not supported by {what}, which works on a plane slope only; simulate "
                "the run instead (simulate_run)",
                ("simulate_run",),
            )

    def check_instantaneous(self, what: str) -> None:
        """Raise :class:`ParameterError` if the run has a finite transition (a crossover or
        a skidded phase): ``what`` links the turns by the instantaneous transition of
        eqs. str1, str2 only (the batch core's ``start_of_turn``)."""
        if self.has_finite_transition:
            names = ("transition_time", "transition_length", "lateral_resistance")
            raise ParameterError(
                "transition",
                f"must be instantaneous for {what}: no crossover and no skidded phase "
                f"({', '.join(names)}); simulate the run instead (simulate_run)",
                (*names, "simulate_run"),
            )

    def with_changes(self, **changes: object) -> RunSetup:
        """A copy with some fields replaced (validated anew)."""
        return replace(self, **changes)  # type: ignore[arg-type]


def _with_schedule(vector: np.ndarray, law: BalanceLaw) -> np.ndarray:
    """The parameter vector with the table of a scheduled balance law appended
    (:mod:`carving.core.schedule`)."""
    from carving.core.schedule import append_schedule, schedule_table
    from carving.core.system import P_SCHEDULE

    return append_schedule(vector, schedule_table(*law.pieces()), P_SCHEDULE)


def _pin_first_segment(p: np.ndarray, beta: float) -> None:
    """Pin in ``p`` the segment of its balance schedule that a turn starting at β [rad]
    steps in, as the integrator does (on a breakpoint: the law after it)."""
    from carving.core.schedule import first_segment, pin_segment
    from carving.core.system import P_SCHEDULE

    s = int(p[P_SCHEDULE])
    pin_segment(p, s, first_segment(p, s, beta)[0])


def _check_limit_args(parameters: object, balance: object, beta_deg: object) -> float:
    """Validate the arguments of the speed limits; β as a float [deg]."""
    if not isinstance(parameters, ModelParameters):
        raise ParameterError(
            "parameters", f"must be a ModelParameters, got {type(parameters).__name__}"
        )
    if not isinstance(balance, BalanceLaw):
        raise ParameterError("balance", f"must be a BalanceLaw, got {type(balance).__name__}")
    return check_range("beta_deg", beta_deg, -720.0, 720.0, unit="deg")


def lower_speed_limit(parameters: ModelParameters, balance: BalanceLaw, beta_deg: float) -> float:
    """Least speed [V_sc] at traverse angle β for which balance needs no counter-inclination.

    From ``a' + b' ≥ 0``: ``v² ≥ cos β tan α − (A + λ)/η`` (eq. cc2d for the
    stacked skier: ``v² ≥ cos β tan α``).  Zero where any speed will do.  β [deg]
    in [-720, 720] (a single turn reaches β_ini + 360°).  For a balance law that varies
    with β, the law at β.
    """
    return _lower_speed_limit(parameters, balance, _check_limit_args(parameters, balance, beta_deg))


def _lower_speed_limit(parameters: ModelParameters, balance: BalanceLaw, beta_deg: float) -> float:
    """:func:`lower_speed_limit` of arguments :func:`_check_limit_args` has passed."""
    balance = balance.at(beta_deg)  # a law that varies with β: the one that holds here
    u = math.cos(math.radians(beta_deg)) * parameters.tan_alpha
    u -= (balance.offset + balance.load) / balance.eta
    return math.sqrt(u) if u > 0.0 else 0.0


def upper_speed_limit(parameters: ModelParameters, balance: BalanceLaw, beta_deg: float) -> float:
    """Greatest speed [V_sc] at traverse angle β for which a balance exists.

    From the upper margin ``1 − a'² + min(b', 0)² ≥ 0`` with ``a' = η v² + λ``:
    ``η v² + λ ≤ sqrt(1 + min(b', 0)²)`` (``v ≤ V_sc(η)`` of eq. upper-limit-ang in
    the Lower-C, eq. cc2da in the Upper-C).  β [deg] in [-720, 720].  For a balance law
    that varies with β, the law at β.
    """
    return _upper_speed_limit(parameters, balance, _check_limit_args(parameters, balance, beta_deg))


def _upper_speed_limit(parameters: ModelParameters, balance: BalanceLaw, beta_deg: float) -> float:
    """:func:`upper_speed_limit` of arguments :func:`_check_limit_args` has passed."""
    balance = balance.at(beta_deg)  # a law that varies with β: the one that holds here
    bp = -balance.eta * math.cos(math.radians(beta_deg)) * parameters.tan_alpha + balance.offset
    m = min(bp, 0.0)
    return math.sqrt(max(math.sqrt(1.0 + m * m) - balance.load, 0.0) / balance.eta)


class SpeedWindow(NamedTuple):
    """The speeds [V_sc] at one traverse angle between which a turn can be carved.

    Attributes
    ----------
    lower : float
        :func:`lower_speed_limit` (0.0 when not asked for).
    upper : float
        :func:`upper_speed_limit`.
    """

    lower: float
    upper: float


def speed_window(
    parameters: ModelParameters, balance: BalanceLaw, beta_deg: float, lower: bool = True
) -> SpeedWindow:
    """Both speed limits [V_sc] at β [deg] (the lower one only when ``lower``), their
    common arguments checked once, with the error either limit would raise."""
    beta = _check_limit_args(parameters, balance, beta_deg)
    upper = _upper_speed_limit(parameters, balance, beta)
    return SpeedWindow(_lower_speed_limit(parameters, balance, beta) if lower else 0.0, upper)


def check_terrain(setup: RunSetup) -> None:
    """Raise :class:`ParameterError` unless a terrain profile can be skied by this run: the
    profile's metres need the skier's sidecut radius."""
    if setup.terrain is None:
        if setup.flight:
            raise ParameterError("flight", "needs a terrain (a plane slope has no take-off)")
        return
    if not isinstance(setup.terrain, TerrainProfile):
        raise ParameterError("terrain", "must be a TerrainProfile or None")
    if setup.skier is None:
        raise ParameterError(
            "terrain", "needs the skier's sidecut radius R_sc (a skier; not with K = 0)"
        )


def check_controls(setup: RunSetup) -> None:
    """Raise :class:`ParameterError` unless the per-turn controls fit the run: one a turn,
    each turn ending after it starts (eq. str1: turn i + 1 starts at 180° − β_fin,i + Δβ_i)
    and linked turns ending below 180°."""
    controls = setup.controls
    if len(controls) != setup.turns:
        raise ParameterError(
            "controls", f"must have one per turn ({setup.turns}), got {len(controls)}"
        )
    start = setup.initial_traverse_deg
    for i, c in enumerate(controls):
        if not isinstance(c, TurnControl):
            raise ParameterError("controls", f"turn {i + 1}: must be a TurnControl")
        high = start + 360.0 if setup.turns == 1 else 180.0
        if not start < c.turn_end_deg < high and not (setup.turns == 1 and c.turn_end_deg == high):
            raise ParameterError(
                "turn_end_deg",
                f"of turn {i + 1} must be in ({start:.6g}, {high:.6g}) [deg] (after the turn's "
                f"start), got {c.turn_end_deg:.6g}",
            )
        start = c.transition.restart_deg(c.turn_end_deg)


def check_transition_plane(setup: RunSetup) -> None:
    """Raise :class:`ParameterError` for finite transitions on a terrain profile: the
    crossover and the skidded phase are derived on the plane slope (docs/transitions.md)."""
    # Per-turn controls set the steering, which makes a skidded phase of the run's.  The
    # run's own transition counts even with one turn (none follows it), so that the
    # refusal does not depend on the number of turns.
    if setup.terrain is not None and setup.has_finite_transition:
        raise ParameterError(
            "terrain",
            "cannot be combined with a finite transition (a transition time or length, or "
            "a skidded phase): finite transitions are modelled on the plane slope only",
        )


def check_representable(setup: RunSetup) -> None:
    """Raise :class:`ParameterError` for a setup whose numbers the compiled core cannot square.

    The setup's own classes check the physics (η ≥ 1, μ ≥ 0, ...); this adds the upper
    ends of :func:`carving.simulate_turns`, beyond which ``a'²`` or ``b'²`` overflow.
    """
    p = setup.parameters
    check_range("initial_speed", setup.initial_speed, 0.0, MAX_SPEED, low_open=True, unit="V_sc")
    check_range("friction", p.friction, 0.0, MAX_COEFFICIENT)
    check_range("sidecut_parameter", p.sidecut_parameter, 0.0, MAX_COEFFICIENT)


def _start_margins(beta: float, u: float, p: np.ndarray) -> list[float]:
    """The margins of :func:`carving.core.events.margins` at the start of a turn.

    Run as plain Python (a formula called from Python), on the vector's numbers as Python
    floats where it is a plane with a constant law (no arrays after it): the same double
    operations in the same order, so the same margins bit for bit, without a numpy scalar
    for every element read and every product (a sweep checks every point's start).
    """
    # Imported as modules, not from the package (``from carving.core import ...`` runs
    # importlib's Python-level fromlist handling on every call): on use only, as above.
    import carving.core.events as events
    import carving.core.system as system

    out = [0.0] * events.N_MARGINS
    vector = p.tolist() if p.shape == (system.N_PARAMETERS,) else p
    events.margins(beta, u, vector, out)  # type: ignore[arg-type]  # read and written by index
    return out


def check_initial_state(setup: RunSetup) -> None:
    """Raise :class:`InitialStateError` if the run cannot start at its initial state."""
    import carving.core.events as core_events  # on use only (see _start_margins)

    law = setup.balance_of(0)
    beta = math.radians(setup.initial_traverse_deg)
    if law.is_scheduled:
        p = setup.core_parameters(True, law)
        _pin_first_segment(p, beta)
    elif law is setup.balance and setup.terrain is None:
        p = setup._own_core_parameters(True)  # only read here: no copy
    else:
        p = setup.core_parameters(True, law)
    v = setup.initial_speed
    out = _start_margins(beta, v * v, p)
    b0 = setup.initial_traverse_deg
    if out[core_events.LOWER_SPEED_LIMIT - 1] < 0.0:
        law_at_start = law.at(b0)
        low = lower_speed_limit(setup.parameters, law_at_start, b0)
        if law_at_start.eta * v * v + law_at_start.load > 1.0:
            # a' > 1 and a' + b' < 0 (only on slopes steeper than 45°): a genuine balance
            # exists on the other root of ICE (sec. lover-c-limit), a jump away from the
            # branch the model follows continuously from the feasible region.
            other = (
                "; above V_sc a tighter balance exists on the other root of ICE (sec. "
                "lover-c-limit), which the model does not switch to"
            )
        else:
            other = ""
        raise InitialStateError(
            "initial_speed",
            f"must be at least the lower speed limit {low:.6g} V_sc at the initial traverse "
            f"angle {b0:g} deg (eq. cc2d), got {v:.6g} V_sc: below it the followed "
            f"root has the skier counter-inclined{other}; use root policy 'squared' "
            f"to follow the squared equation as the paper does",
        )
    if out[core_events.NO_BALANCE - 1] <= core_events.BALANCE_MARGIN_MIN:
        high = upper_speed_limit(setup.parameters, setup.balance_of(0), b0)
        raise InitialStateError(
            "initial_speed",
            f"must be below the upper speed limit {high:.6g} V_sc at the initial traverse "
            f"angle {b0:g} deg (eqs. cc1d, cc2da), got {v:.6g} V_sc: no balance "
            f"exists there",
        )
    checks = (
        (core_events.INCLINATION_LIMIT, "max_inclination_deg", "the inclination"),
        (core_events.G_FORCE_LIMIT, "max_g_force", "the g-force"),
        (core_events.SKI_BENDING_LIMIT, "min_radius", "the turn radius"),
        (core_events.SNOW_SHEAR_LIMIT, "snow_shear", "the snow shear"),
    )
    for code, name, what in checks:
        if out[code - 1] < 0.0:
            raise InitialStateError(
                name,
                f"is already exceeded by {what} at the initial state (beta = {b0:g} deg, "
                f"v = {v:.6g} V_sc); relax the limit or change the initial state",
            )
