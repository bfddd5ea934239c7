"""Many runs at once: arrays in, arrays out, computed in parallel compiled code."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from carving.core.batch import run_many
from carving.core.linked import (
    N_TRANSITION,
    TR_DURATION,
    TR_LATERAL,
    TR_LENGTH,
    TR_STEERING,
    run_many_linked,
)
from carving.core.system import pack_parameters
from carving.model.balance import RootPolicy
from carving.model.errors import ParameterError, as_real, check_range
from carving.model.reasons import Termination
from carving.model.setup import MAX_COEFFICIENT, MAX_SPEED, MAX_TURNS, SolverOptions
from carving.model.transitions import LATERAL_RESISTANCE_RANGE, MAX_CROSSOVER, Transition

ArrayLike = float | int | np.ndarray | list[float] | tuple[float, ...]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """End states of many runs (arrays of the broadcast shape of the inputs).

    Attributes
    ----------
    end_speed : ndarray
        Speed where each run ended [V_sc].
    end_traverse_deg : ndarray
        Traverse angle where each run ended [deg].
    turns_completed : ndarray of int
        Turns that reached β_fin.
    codes : ndarray of int
        Termination codes of the compiled core (see :class:`Termination`).
    """

    end_speed: np.ndarray
    end_traverse_deg: np.ndarray
    turns_completed: np.ndarray
    codes: np.ndarray

    @property
    def reason(self) -> np.ndarray:
        """Termination names (``"completed"``, ``"no_balance"``, ...) as a string array."""
        # A lookup table indexed by code: codes need not be contiguous.
        names = np.full(max(t.code for t in Termination) + 1, "", dtype=object)
        for t in Termination:
            names[t.code] = t.value
        return names[self.codes].astype(str)

    @property
    def completed(self) -> np.ndarray:
        """True where every turn of the run completed."""
        return self.codes == Termination.COMPLETED.code

    def reasons(self) -> list[Termination]:
        """The termination of each run, flattened, as enumeration members."""
        return [Termination.from_code(int(c)) for c in self.codes.ravel()]


def _check_array(
    name: str,
    x: np.ndarray,
    low: float | None,
    high: float | None,
    low_open: bool,
    high_open: bool,
    unit: str,
) -> None:
    """Validate every element of ``x`` against an interval.

    The first element outside it (or not finite) is passed to
    :func:`carving.model.errors.check_range`, the one home of the message, with its index
    in the name (``initial_speed[3] must be > 0 [V_sc], got -1``).
    """
    bad = ~np.isfinite(x)
    if low is not None:
        bad |= (x <= low) if low_open else (x < low)
    if high is not None:
        bad |= (x >= high) if high_open else (x > high)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f"[{', '.join(map(str, idx))}]" if x.ndim else ""
        check_range(
            f"{name}{where}",
            float(x[idx]),
            low,
            high,
            low_open=low_open,
            high_open=high_open,
            unit=unit,
        )


def _as_array(name: str, value: ArrayLike) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            name, f"must be a number or an array of numbers, got {value!r}"
        ) from None


def _check_transitions(a: dict[str, np.ndarray], skidded: bool) -> None:
    """Validate the crossover and skid arrays (ranges of :class:`Crossover` and
    :class:`SkiddedPivot`, the one home of them)."""
    _check_array("transition_duration", a["transition_duration"], 0.0, MAX_CROSSOVER, False,
                 False, "T_sc")  # fmt: skip
    _check_array("transition_length", a["transition_length"], 0.0, MAX_CROSSOVER, False,
                 False, "R_sc")  # fmt: skip
    both = (a["transition_duration"] > 0.0) & (a["transition_length"] > 0.0)
    if both.any():
        i = tuple(int(j) for j in np.argwhere(both)[0])
        where = f"[{', '.join(map(str, i))}]" if both.ndim else ""
        raise ParameterError(
            f"transition_length{where}",
            "must be 0 where transition_duration is given (one of the two)",
        )
    if skidded:
        lo, hi = LATERAL_RESISTANCE_RANGE
        _check_array("lateral_resistance", a["lateral_resistance"], lo, hi, True, False, "")


def simulate_turns(
    initial_speed: ArrayLike,
    *,
    slope_deg: ArrayLike = 15.0,
    friction: ArrayLike = 0.04,
    sidecut_parameter: ArrayLike = 0.0325,
    initial_traverse_deg: ArrayLike = 54.0,
    turn_end_deg: ArrayLike = 162.0,
    turns: int = 1,
    steering_deg: ArrayLike = 0.0,
    eta: ArrayLike = 1.0,
    angulation_offset: ArrayLike = 0.0,
    inside_ski_load: ArrayLike = 0.0,
    root_policy: str | RootPolicy = RootPolicy.PHYSICAL,
    max_inclination_deg: ArrayLike | None = None,
    max_g_force: ArrayLike | None = None,
    min_radius: ArrayLike | None = None,
    snow_shear: ArrayLike | None = None,
    solver: SolverOptions | None = None,
    transition_duration: ArrayLike = 0.0,
    transition_length: ArrayLike = 0.0,
    lateral_resistance: ArrayLike | None = None,
) -> BatchResult:
    """Simulate many runs, one per element of the broadcast inputs, in parallel.

    Every numeric argument may be a scalar or an array; they broadcast together
    (numpy rules) and each element is one run of ``turns`` linked turns from
    (β_ini, v_ini), with the transition of eqs. str1/str2 between turns.  Only
    the end state is returned; use :func:`carving.simulate_run` for samples.

    Parameters
    ----------
    initial_speed : array_like
        v_ini [V_sc], in (0, 1000] (:data:`carving.model.setup.MAX_SPEED`).
    slope_deg : array_like
        α [deg], in (0, 90).
    friction : array_like
        μ [-], in [0, 1000] (:data:`carving.model.setup.MAX_COEFFICIENT`).
    sidecut_parameter : array_like
        K [-], in [0, 1000].
    initial_traverse_deg : array_like
        β_ini [deg], in (0, 180).
    turn_end_deg : array_like
        β_fin [deg], in (β_ini, 180) (with ``turns = 1``: up to β_ini + 360).
    turns : int
        Turns per run, in [1, 10000].
    steering_deg : array_like
        Steering angle Δβ of the transitions [deg], in [0, 90), with
        180 − β_fin + Δβ < β_fin.
    eta, angulation_offset, inside_ski_load : array_like
        Balance law tan Ψ = η tan Φ + A + λ sec Ψ: η in [1, 1000], A in [0, 1000],
        λ in [0, 1) (see :class:`carving.BalanceLaw`).
    root_policy : {"physical", "squared"}
        See :class:`RootPolicy`.  Under ``"physical"`` an initial state below
        the lower speed limit ends at once with reason ``lower_speed_limit``
        (no exception: the other elements still run).
    max_inclination_deg, max_g_force, min_radius, snow_shear : array_like, optional
        Limits as in :class:`carving.Limits`.
    solver : SolverOptions, optional
        Tolerances (sampling options are ignored).
    transition_duration, transition_length : array_like
        The straight crossover before each pivot (:class:`carving.model.transitions.
        Crossover`): duration [T_sc] or length [R_sc], each in [0, 1000], not both
        non-zero in one element; 0: none.
    lateral_resistance : array_like, optional
        Lateral resistance C of a skidded pivot (:class:`carving.model.transitions.
        SkiddedPivot`), in (0, 1000]; None: the instantaneous pivot of eq. str2.

    Returns
    -------
    BatchResult
        End speeds, end traverse angles, completed turns and reasons (empty arrays for
        empty inputs).  Every run is bounded: at most ``solver.max_steps`` steps a turn,
        ending with a named reason (``step_limit``, ``step_underflow`` if the solver
        gives up).

    Raises
    ------
    ParameterError
        For a value outside its range (the message names the parameter, the element
        and the range), or arrays that do not broadcast.

    Examples
    --------
    >>> import numpy as np, carving
    >>> out = carving.simulate_turns(np.linspace(0.5, 0.9, 5), slope_deg=15)
    >>> out.reason.tolist()
    ['completed', 'completed', 'completed', 'completed', 'completed']
    """
    solver = solver or SolverOptions()
    t = as_real("turns", turns)
    if t != int(t) or not 1 <= t <= MAX_TURNS:
        raise ParameterError("turns", f"must be a whole number in [1, {MAX_TURNS}], got {turns}")
    n_turns = int(t)
    policy = RootPolicy.parse(root_policy)

    raw = {
        "initial_speed": initial_speed,
        "slope_deg": slope_deg,
        "friction": friction,
        "sidecut_parameter": sidecut_parameter,
        "initial_traverse_deg": initial_traverse_deg,
        "turn_end_deg": turn_end_deg,
        "steering_deg": steering_deg,
        "eta": eta,
        "angulation_offset": angulation_offset,
        "inside_ski_load": inside_ski_load,
        "max_inclination_deg": math.inf if max_inclination_deg is None else max_inclination_deg,
        "max_g_force": math.inf if max_g_force is None else max_g_force,
        "min_radius": 0.0 if min_radius is None else min_radius,
        "snow_shear": math.inf if snow_shear is None else snow_shear,
        "transition_duration": transition_duration,
        "transition_length": transition_length,
        "lateral_resistance": math.inf if lateral_resistance is None else lateral_resistance,
    }
    arrays = {k: _as_array(k, v) for k, v in raw.items()}
    try:
        b = np.broadcast_arrays(*arrays.values())
    except ValueError:
        shapes = ", ".join(f"{k}{tuple(v.shape)}" for k, v in arrays.items() if v.ndim)
        raise ParameterError("arrays", f"must broadcast to one shape, got {shapes}") from None
    a = dict(zip(arrays, b, strict=True))
    shape = b[0].shape

    most = MAX_COEFFICIENT
    _check_array("initial_speed", a["initial_speed"], 0.0, MAX_SPEED, True, False, "V_sc")
    _check_array("slope_deg", a["slope_deg"], 0.0, 90.0, True, True, "deg")
    _check_array("friction", a["friction"], 0.0, most, False, False, "")
    _check_array("sidecut_parameter", a["sidecut_parameter"], 0.0, most, False, False, "")
    _check_array("initial_traverse_deg", a["initial_traverse_deg"], 0.0, 180.0, True, True, "deg")
    _check_array("steering_deg", a["steering_deg"], 0.0, 90.0, False, True, "deg")
    _check_array("eta", a["eta"], 1.0, most, False, False, "")
    _check_array("angulation_offset", a["angulation_offset"], 0.0, most, False, False, "")
    _check_array("inside_ski_load", a["inside_ski_load"], 0.0, 1.0, False, True, "")
    _check_transitions(a, lateral_resistance is not None)
    # A limit given (not None) is validated everywhere: 0 or inf is not a way to switch it
    # off element by element, since Limits rejects them too.
    given = {
        "max_inclination_deg": max_inclination_deg,
        "max_g_force": max_g_force,
        "min_radius": min_radius,
        "snow_shear": snow_shear,
    }
    for name, lo, hi, lo_open, hi_open, unit in (
        ("max_inclination_deg", 0.0, 90.0, True, True, "deg"),
        ("max_g_force", 0.0, None, True, False, "g"),
        ("min_radius", 0.0, 1.0, True, True, "R_sc"),
        ("snow_shear", 0.0, None, True, False, ""),
    ):
        if given[name] is not None:
            _check_array(name, a[name], lo, hi, lo_open, hi_open, unit)
    b0 = a["initial_traverse_deg"]
    b1 = a["turn_end_deg"]
    top = b0 + 360.0 if n_turns == 1 else np.full(shape, 180.0)
    bad = ~np.isfinite(b1) | (b1 <= b0) | ((b1 > top) if n_turns == 1 else (b1 >= top))
    if bad.any():
        i = tuple(int(j) for j in np.argwhere(bad)[0])
        where = f"[{', '.join(map(str, i))}]" if b1.ndim else ""
        limit = "initial_traverse_deg + 360" if n_turns == 1 else "180"
        raise ParameterError(
            f"turn_end_deg{where}",
            f"must be in (initial_traverse_deg, {limit}{']' if n_turns == 1 else ')'} [deg] "
            f"for {'a single turn' if n_turns == 1 else 'linked turns'}, "
            f"got {b1[i]:.6g} with initial_traverse_deg = {b0[i]:.6g}",
        )
    if n_turns > 1:
        bad = 180.0 - b1 + a["steering_deg"] >= b1
        if bad.any():
            i = tuple(int(j) for j in np.argwhere(bad)[0])
            where = f"[{', '.join(map(str, i))}]" if b1.ndim else ""
            try:
                Transition(float(a["steering_deg"][i])).check_turn_end(float(b1[i]))
            except ParameterError as err:
                raise ParameterError(f"{err.parameter}{where}", err.requirement) from None

    m = int(np.prod(shape)) if shape else 1
    if m == 0:
        empty = np.empty(shape)
        return BatchResult(empty, empty.copy(), empty.astype(np.int64), empty.astype(np.int64))
    flat = {k: np.ascontiguousarray(v, dtype=float).reshape(m) for k, v in a.items()}
    inc = flat["max_inclination_deg"]
    finite = np.isfinite(inc)
    P = pack_parameters(
        np.tan(np.radians(flat["slope_deg"])),
        flat["friction"],
        flat["sidecut_parameter"],
        flat["eta"],
        flat["angulation_offset"],
        True,
        policy is RootPolicy.PHYSICAL,
        np.where(finite, np.tan(np.radians(np.where(finite, inc, 0.0))), np.inf),
        flat["max_g_force"],
        flat["min_radius"],
        flat["snow_shear"],
        flat["inside_ski_load"],
    ).reshape(m, -1)
    finite = (
        lateral_resistance is not None
        or np.any(flat["transition_duration"] > 0.0)
        or np.any(flat["transition_length"] > 0.0)
    )
    if finite:
        # The finite transitions' batch core (the same link as simulate_run).
        T = np.empty((m, N_TRANSITION))
        T[:, TR_STEERING] = np.radians(flat["steering_deg"])
        T[:, TR_DURATION] = flat["transition_duration"]
        T[:, TR_LENGTH] = flat["transition_length"]
        T[:, TR_LATERAL] = flat["lateral_resistance"]
        u_end, codes, beta_end, done = run_many_linked(
            P,
            np.radians(flat["initial_traverse_deg"]),
            flat["initial_speed"] ** 2,
            np.radians(flat["turn_end_deg"]),
            T,
            n_turns,
            solver.rtol,
            solver.atol,
            solver.max_step,
            solver.max_steps,
        )
    else:
        u_end, codes, beta_end, done = run_many(
            P,
            np.radians(flat["initial_traverse_deg"]),
            flat["initial_speed"] ** 2,
            np.radians(flat["turn_end_deg"]),
            np.radians(flat["steering_deg"]),
            n_turns,
            solver.rtol,
            solver.atol,
            solver.max_step,
            solver.max_steps,
        )
    return BatchResult(
        end_speed=np.sqrt(np.maximum(u_end, 0.0)).reshape(shape),
        end_traverse_deg=np.degrees(beta_end).reshape(shape),
        turns_completed=done.reshape(shape),
        codes=codes.reshape(shape),
    )
