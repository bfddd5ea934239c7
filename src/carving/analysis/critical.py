"""Critical slopes: where pure carving stops being possible (secs. sidecut-effect, sec:gradient).

Two critical slope angles, both properties of the asymptotic turn of
:mod:`carving.analysis.cycle` for given K, μ, β_fin and transition:

``α_c,t`` (eq. alpha-c)
    the steepest slope on which a run of pure carving can settle into an
    asymptotic turn.  Below it the turn map has a stable fixed point; above it
    every turn ends faster than it started until balance is lost.  Found by
    stepping α up from a slope where the asymptotic turn exists until it does
    not, then bisecting on existence to ``tol_deg`` (default 1e-4°).

``α_c`` (eqs. cr-angle, cr-angle-SL, cr-angle-DH)
    the steepest slope whose asymptotic turn keeps the inclination Φ at or
    below Φ_c (default 70°, where the g-force is about 3).  Found as the root
    of ``Φ_max(α) − Φ_c`` by Brent's method, with Φ_max the maximum of Φ over
    the asymptotic turn (refined on the dense output); bracketing starts from
    the analytic estimate.  A slope with no asymptotic turn counts as above
    Φ_c.  The paper varied α "until Φ peaks within one percent of Φ_c"; here
    α_c is found to ``tol_deg`` (default 1e-6°), so Φ_max(α_c) equals Φ_c to
    about 1e-6° (dΦ_max/dα is 2–4 near Φ_c = 70°).

Accuracy.  Each asymptotic turn comes from end speeds integrated at rtol =
1e-12 and a fixed point converged to 1e-14; the existence test scans 32 start
speeds and refines the edges of the range of completed turns by bisection, so a
fixed point is missed only if it lies in a window narrower than the grid
spacing with no sign change at its ends (none was seen across 3°–30° and
K, μ of the paper).  α_c,t and α_c then carry the bisection/Brent tolerances
above; the truncation error of the integration is below 1e-9° in α.

Bounds.  Every search is bounded: the bracket walks step 1° within the slopes
(0.05°, 60°], the bisections take at most 100 steps, and Brent's method
(:func:`scipy.optimize.brentq` via :mod:`carving.analysis.roots`) raises
:class:`~carving.analysis.roots.ConvergenceError` rather than return an
unconverged guess.  A slope where no turn can start counts as one without an
asymptotic turn.

The analytic estimate (eq. cr-angle) combines ``v² ≈ sin Φ`` (ICE with small α)
with ``dv/dβ = 0`` at the point where v peaks::

    tan α_c = (μ / cos Φ + K) / (sin β − K cos Φ cos β)

with the paper's substitution β ≈ 2 rad and Φ = Ψ ≈ 66° taken from its SL run
at μ = 0.04.  (Carried through, the drag term is ``K v² = K sin Φ`` rather than
``K``; :func:`critical_gradient_analytic` offers both, the paper's by default.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np

from carving.analysis.cycle import (
    CONVERGENCE_TOLERANCE,
    TIGHT,
    AsymptoticTurn,
    asymptotic_turn,
    no_start,
)
from carving.analysis.roots import ConvergenceError, brentq
from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import InitialStateError, ParameterError, check_range
from carving.model.parameters import ModelParameters
from carving.model.setup import RunSetup, SolverOptions, lower_speed_limit, upper_speed_limit
from carving.model.transitions import Transition

#: Φ_c of sec. "sec:gradient": above it the g-force exceeds about 3 [deg].
DEFAULT_CRITICAL_INCLINATION_DEG = 70.0
#: The paper's substitution in eq. cr-angle: β ≈ 2 rad, Ψ ≈ 66°.
ANALYTIC_TRAVERSE = 2.0
ANALYTIC_INCLINATION_DEG = 66.0
#: Largest μ and K a search accepts [-]: far above snow's μ ≈ 0.04 and the K ≤ 0.125
#: of the paper's skis, and small enough that the analytic start is a slope in (0°, 90°).
MAX_FRICTION = 10.0
MAX_SIDECUT_PARAMETER = 10.0
#: The slopes searched [deg]: the bracket walks stay inside this range.
MIN_SEARCH_SLOPE_DEG = 0.05
MAX_SEARCH_SLOPE_DEG = 60.0
_OPEN_DEG: dict[str, Any] = {"low_open": True, "high_open": True, "unit": "deg"}
#: Step of the bracket walks in α [deg].
SLOPE_STEP_DEG = 1.0
#: Most bisection steps of the searches (enough for any tolerance down to 1e-12 deg).
MAX_BISECTIONS = 100


@dataclass(frozen=True)
class SlopeSearch:
    """What runs are searched over: everything but the slope angle.

    Parameters
    ----------
    sidecut_parameter : float
        K [-], in [0, 10].
    friction : float
        μ [-], in [0, 10].
    turn_end_deg : float
        β_fin [deg], in (90, 180) (linked turns; with steering, above 90° + Δβ/2).
    transition : Transition
        Ideal or steered.
    balance : BalanceLaw
        Stacked or angulated.
    root_policy : RootPolicy
        ``PHYSICAL`` or ``SQUARED`` (or their names).
    solver : SolverOptions
        Tolerances of the turn map.
    """

    sidecut_parameter: float
    friction: float
    turn_end_deg: float = 162.0
    transition: Transition = field(default_factory=Transition)
    balance: BalanceLaw = field(default_factory=BalanceLaw)
    root_policy: RootPolicy = RootPolicy.PHYSICAL
    solver: SolverOptions = TIGHT

    def __post_init__(self) -> None:
        for name, kind in (
            ("transition", Transition),
            ("balance", BalanceLaw),
            ("solver", SolverOptions),
        ):
            value = getattr(self, name)
            if not isinstance(value, kind):
                raise ParameterError(name, f"must be a {kind.__name__}, got {type(value).__name__}")
        self.balance.require_constant("the critical-slope search")
        b1 = check_range("turn_end_deg", self.turn_end_deg, 90.0, 180.0, **_OPEN_DEG)
        object.__setattr__(self, "turn_end_deg", b1)
        self.transition.check_turn_end(b1)
        K = check_range("sidecut_parameter", self.sidecut_parameter, 0.0, MAX_SIDECUT_PARAMETER)
        object.__setattr__(self, "sidecut_parameter", K)
        mu = check_range("friction", self.friction, 0.0, MAX_FRICTION)
        object.__setattr__(self, "friction", mu)
        object.__setattr__(self, "root_policy", RootPolicy.parse(self.root_policy))

    def setup(self, slope_deg: float) -> RunSetup:
        """The run on a slope of ``slope_deg`` [deg], in (0, 90) (its initial state is a
        placeholder inside the carving window at the restart angle).

        Raises
        ------
        InitialStateError
            When no turn can start at the restart angle on this slope.
        """
        params = ModelParameters(slope_deg, self.friction, self.sidecut_parameter)
        start = self.transition.restart_deg(self.turn_end_deg)
        return RunSetup(
            parameters=params,
            initial_traverse_deg=start,
            initial_speed=_inside_window(params, self.balance, start),
            turn_end_deg=self.turn_end_deg,
            turns=2,
            transition=self.transition,
            balance=self.balance,
            root_policy=self.root_policy,
            name=f"search alpha = {slope_deg:.6g}",
        )

    def asymptotic(
        self, slope_deg: float, *, guess: float | None = None, with_turn: bool = True
    ) -> AsymptoticTurn:
        """The asymptotic turn on this slope [deg], in (0, 90) (``guess``: a nearby fixed
        point to start from [V_sc]); none when no turn can start there."""
        try:
            setup = self.setup(slope_deg)
        except InitialStateError:
            start = self.transition.restart_deg(self.turn_end_deg)
            return AsymptoticTurn.missing(no_start(start), CONVERGENCE_TOLERANCE)
        return asymptotic_turn(
            setup,
            solver=self.solver,
            grid=32,
            with_turn=with_turn,
            count_turns=False,
            guess=guess,
        )

    def phi_max_deg(self, slope_deg: float) -> float | None:
        """Largest Φ over the asymptotic turn on this slope [deg]; None if it does not exist."""
        a = self.asymptotic(slope_deg)
        return a.turn.summary.phi_max_deg if a.exists and a.turn is not None else None

    def exists(self, slope_deg: float) -> bool:
        """True when the run on this slope settles into an asymptotic turn."""
        return self.asymptotic(slope_deg, with_turn=False).exists


def _check_search(search: object) -> SlopeSearch:
    if not isinstance(search, SlopeSearch):
        raise ParameterError("search", f"must be a SlopeSearch, got {type(search).__name__}")
    return search


def _inside_window(params: ModelParameters, balance: BalanceLaw, beta_deg: float) -> float:
    """A start speed inside the carving window at β [V_sc]: the middle of the lower and
    upper speed limits, or the upper one where they cross (valid under the squared root
    policy only)."""
    lo = lower_speed_limit(params, balance, beta_deg)
    hi = upper_speed_limit(params, balance, beta_deg)
    if not hi > 0.0:
        raise InitialStateError(
            "slope_deg",
            f"= {params.slope_deg:g} deg leaves no speed with a balance at beta = {beta_deg:g} deg",
        )
    return 0.5 * (lo + hi) if hi > lo else hi


def critical_gradient_analytic(
    sidecut_parameter: float,
    friction: float,
    *,
    inclination_deg: float = ANALYTIC_INCLINATION_DEG,
    traverse: float = ANALYTIC_TRAVERSE,
    drag_term: str = "paper",
) -> float:
    """The analytic estimate of α_c [deg] (eq. cr-angle).

    Parameters
    ----------
    sidecut_parameter : float
        K [-], in [0, 10].
    friction : float
        μ [-], in [0, 10].
    inclination_deg : float
        Φ where the speed peaks [deg], in [0, 90); the paper uses Ψ ≈ 66° (= Φ, stacked).
    traverse : float
        β there [rad], in (0, π); the paper uses 2.  The denominator
        ``sin β − K cos Φ cos β`` must be positive (always so for β ≥ π/2).
    drag_term : {"paper", "consistent"}
        ``"paper"``: the numerator ``μ/cos Φ + K`` as printed; ``"consistent"``:
        ``μ/cos Φ + K sin Φ``, which is what ``v² = sin Φ`` gives.

    Returns
    -------
    float
        α_c in [0, 90) [deg].
    """
    K = check_range("sidecut_parameter", sidecut_parameter, 0.0, MAX_SIDECUT_PARAMETER)
    mu = check_range("friction", friction, 0.0, MAX_FRICTION)
    phi = math.radians(
        check_range("inclination_deg", inclination_deg, 0.0, 90.0, high_open=True, unit="deg")
    )
    beta = check_range(
        "traverse", traverse, 0.0, math.pi, low_open=True, high_open=True, unit="rad"
    )
    if drag_term not in ("paper", "consistent"):
        raise ParameterError("drag_term", f"must be 'paper' or 'consistent', got {drag_term!r}")
    drag = K if drag_term == "paper" else K * math.sin(phi)
    num = mu / math.cos(phi) + drag
    den = math.sin(beta) - K * math.cos(phi) * math.cos(beta)
    if not den > 0.0:
        raise ParameterError(
            "traverse",
            f"must make sin(beta) - K cos(Phi) cos(beta) > 0 (here {den:.6g}); any beta in "
            f"[pi/2, pi) does, got {beta:.6g} [rad]",
        )
    return math.degrees(math.atan2(num, den))


def _search_start(search: SlopeSearch, start_deg: float | None) -> float:
    """Where a bracket walk starts [deg]: ``start_deg`` or the analytic α_c, kept in
    [MIN_SEARCH_SLOPE_DEG, MAX_SEARCH_SLOPE_DEG]."""
    if start_deg is None:
        start_deg = critical_gradient_analytic(search.sidecut_parameter, search.friction)
        return min(max(start_deg, 1.0), MAX_SEARCH_SLOPE_DEG)
    return check_range(
        "start_deg", start_deg, MIN_SEARCH_SLOPE_DEG, MAX_SEARCH_SLOPE_DEG, unit="deg"
    )


def _check_tol(tol_deg: object) -> float:
    return check_range("tol_deg", tol_deg, 1e-12, 1.0, unit="deg")


def critical_slope_pure_carving(
    search: SlopeSearch,
    *,
    start_deg: float | None = None,
    tol_deg: float = 1e-4,
    max_deg: float = MAX_SEARCH_SLOPE_DEG,
) -> float | None:
    """α_c,t [deg]: the steepest slope with an asymptotic turn of pure carving (eq. alpha-c).

    Steps α up by 1° from ``start_deg`` (default: the analytic α_c estimate,
    where the asymptotic turn exists) until it no longer exists, then bisects
    to ``tol_deg``.

    Parameters
    ----------
    search : SlopeSearch
        Everything but the slope.
    start_deg : float, optional
        First slope tried [deg], in [0.05, 60].
    tol_deg : float
        Width of the final bracket [deg], in [1e-12, 1].
    max_deg : float
        Steepest slope tried [deg], in [0.05, 60].

    Returns
    -------
    float or None
        α_c,t; None if the asymptotic turn exists at ``max_deg`` or at no slope
        stepped down to from the start (down to 1°).
    """
    _check_search(search)
    tol_deg = _check_tol(tol_deg)
    max_deg = check_range("max_deg", max_deg, MIN_SEARCH_SLOPE_DEG, MAX_SEARCH_SLOPE_DEG)
    a = min(_search_start(search, start_deg), max_deg)
    # Step down to a slope where it does exist (bounded: at most 60 steps of 1°).
    while not search.exists(a):
        if a <= 1.0:
            return None
        a = max(a - SLOPE_STEP_DEG, 1.0)
    b = a + SLOPE_STEP_DEG
    while b <= max_deg and search.exists(b):
        a, b = b, b + SLOPE_STEP_DEG
    if b > max_deg:
        return None
    for _ in range(MAX_BISECTIONS):
        m = 0.5 * (a + b)
        if b - a <= tol_deg or m in (a, b):
            break
        if search.exists(m):
            a = m
        else:
            b = m
    return 0.5 * (a + b)


class CriticalGradient(NamedTuple):
    """α_c and the largest inclination of the asymptotic turn there."""

    alpha_c_deg: float | None
    phi_max_deg: float | None


class _PhiExcess:
    """``Φ_max(α) − Φ_c`` [deg] (``inf`` without an asymptotic turn), memoised per slope.

    Each slope's asymptotic turn starts from the last one found (continuation in α),
    and every value is kept: Brent's method evaluates its last point twice.
    """

    def __init__(self, search: SlopeSearch, phic: float) -> None:
        self.search, self.phic = search, phic
        self.seen: dict[float, float] = {}
        self.last: float | None = None

    def __call__(self, alpha: float) -> float:
        if alpha not in self.seen:
            a = self.search.asymptotic(alpha, guess=self.last)
            if a.exists and a.turn is not None and a.v_end is not None:
                self.last = a.v_end
                self.seen[alpha] = a.turn.summary.phi_max_deg - self.phic
            else:
                self.seen[alpha] = math.inf
        return self.seen[alpha]


def _bracket(f: _PhiExcess, guess: float) -> tuple[float, float, float, float] | None:
    """``(a, f(a), b, f(b))`` with f(a) ≤ 0 < f(b) and b − a = 1°, walking down from
    ``guess`` while above Φ_c (or without an asymptotic turn), up while below; None
    when the walk leaves [MIN_SEARCH_SLOPE_DEG, MAX_SEARCH_SLOPE_DEG]."""
    a, fa = guess, f(guess)
    if fa > 0.0:
        while fa > 0.0:
            b, fb = a, fa
            a -= SLOPE_STEP_DEG
            if a <= MIN_SEARCH_SLOPE_DEG:
                return None
            fa = f(a)
        return a, fa, b, fb
    b, fb = a + SLOPE_STEP_DEG, f(a + SLOPE_STEP_DEG)
    while fb < 0.0:
        a, fa = b, fb
        b += SLOPE_STEP_DEG
        if b > MAX_SEARCH_SLOPE_DEG:
            return None
        fb = f(b)
    return a, fa, b, fb


def critical_gradient(
    search: SlopeSearch,
    critical_inclination_deg: float = DEFAULT_CRITICAL_INCLINATION_DEG,
    *,
    tol_deg: float = 1e-6,
) -> CriticalGradient:
    """α_c [deg]: the steepest slope whose asymptotic turn keeps Φ ≤ Φ_c, and the Φ_max there.

    Parameters
    ----------
    search : SlopeSearch
        Everything but the slope.
    critical_inclination_deg : float
        Φ_c [deg], in (0, 90).
    tol_deg : float
        Tolerance on α_c [deg], in [1e-12, 1].

    Returns
    -------
    CriticalGradient
        ``(None, None)`` when Φ_max stays below Φ_c up to the slope where the
        asymptotic turn ceases to exist (then α_c,t is the binding limit), or
        the search leaves the slopes (0.05°, 60°].
    """
    _check_search(search)
    phic = check_range("critical_inclination_deg", critical_inclination_deg, 0.0, 90.0, **_OPEN_DEG)
    tol_deg = _check_tol(tol_deg)
    f = _PhiExcess(search, phic)
    bracket = _bracket(f, _search_start(search, None))
    if bracket is None:
        return CriticalGradient(None, None)
    a, fa, b, fb = bracket
    # Where the upper end has no asymptotic turn, bisect until it has one.
    for _ in range(MAX_BISECTIONS):
        if not math.isinf(fb):
            break
        m = 0.5 * (a + b)
        if b - a < tol_deg or m in (a, b):
            return CriticalGradient(None, None)
        fm = f(m)
        if fm < 0.0:
            a, fa = m, fm
        else:
            b, fb = m, fm
    else:
        return CriticalGradient(None, None)
    # A slope inside the bracket without an asymptotic turn counts as far above Φ_c.
    root = brentq(lambda x: _finite(f(x)), a, b, fa=fa, fb=fb, xtol=tol_deg, name="alpha_c")
    excess = f(root)
    if math.isinf(excess):
        raise ConvergenceError(
            "alpha_c", f"was not found: the run at the root {root:.10g} deg has no asymptotic turn"
        )
    return CriticalGradient(root, excess + phic)


def _finite(x: float) -> float:
    """Φ_max − Φ_c with "no asymptotic turn" (inf) as 1000° above Φ_c, for Brent's method."""
    return 1e3 if math.isinf(x) else x


@dataclass(frozen=True)
class CriticalSlopes:
    """Critical slopes for one (K, μ)."""

    sidecut_parameter: float
    friction: float
    critical_inclination_deg: float
    alpha_ct_deg: float | None
    alpha_c_deg: float | None
    alpha_c_analytic_deg: float
    phi_max_deg: float | None

    def to_dict(self) -> dict[str, Any]:
        """For files."""
        return {
            "K": self.sidecut_parameter,
            "mu": self.friction,
            "critical_inclination_deg": self.critical_inclination_deg,
            "alpha_ct_deg": self.alpha_ct_deg,
            "alpha_c_deg": self.alpha_c_deg,
            "alpha_c_analytic_deg": self.alpha_c_analytic_deg,
            "phi_max_deg": self.phi_max_deg,
            "tan_alpha_c": None
            if self.alpha_c_deg is None
            else math.tan(math.radians(self.alpha_c_deg)),
        }


def critical_slopes(
    search: SlopeSearch,
    critical_inclination_deg: float = DEFAULT_CRITICAL_INCLINATION_DEG,
    *,
    pure_carving: bool = True,
) -> CriticalSlopes:
    """α_c,t, α_c (numerical and analytic) and Φ_max at α_c for one (K, μ).

    Parameters
    ----------
    search : SlopeSearch
        Everything but the slope.
    critical_inclination_deg : float
        Φ_c [deg], in (0, 90).
    pure_carving : bool
        Also find α_c,t (:func:`critical_slope_pure_carving`).
    """
    alpha_c, phi = critical_gradient(search, critical_inclination_deg)
    act = critical_slope_pure_carving(search, start_deg=alpha_c) if pure_carving else None
    return CriticalSlopes(
        search.sidecut_parameter,
        search.friction,
        float(critical_inclination_deg),
        act,
        alpha_c,
        critical_gradient_analytic(search.sidecut_parameter, search.friction),
        phi,
    )


@dataclass(frozen=True)
class LinearFit:
    """Least-squares line ``tan α_c = slope · μ + intercept`` (eqs. cr-angle-SL, cr-angle-DH)."""

    slope: float
    intercept: float
    rms_residual: float

    def to_dict(self) -> dict[str, float]:
        """For files."""
        return {"slope": self.slope, "intercept": self.intercept, "rms_residual": self.rms_residual}


def fit_tan_alpha(frictions: Sequence[float], alphas_deg: Sequence[float]) -> LinearFit:
    """Fit ``tan α = p μ + q`` by least squares.

    Parameters
    ----------
    frictions : sequence of float
        μ [-], each in [0, 10], at least two distinct values and at most 10000.
    alphas_deg : sequence of float
        α [deg], each in (0, 90), one per μ.
    """
    mu = _numbers("frictions", frictions, 0.0, MAX_FRICTION)
    alphas = _numbers("alphas_deg", alphas_deg, 0.0, 90.0, **_OPEN_DEG)
    if mu.size != alphas.size:
        raise ParameterError(
            "alphas_deg", f"must have one value per friction ({mu.size}), got {alphas.size}"
        )
    if np.unique(mu).size < 2:
        raise ParameterError(
            "frictions", f"needs at least two distinct values for a fit, got {mu.size} value(s)"
        )
    t = np.tan(np.radians(alphas))
    A = np.vstack([mu, np.ones_like(mu)]).T
    (p, q), *_ = np.linalg.lstsq(A, t, rcond=None)
    res = t - (p * mu + q)
    return LinearFit(float(p), float(q), float(np.sqrt(np.mean(res**2))))


#: Most values in a sequence argument (fits, tables).
MAX_VALUES = 10_000


def _numbers(
    name: str, values: object, low: float, high: float, max_count: int = MAX_VALUES, **opts: Any
) -> np.ndarray:
    """``values`` as a 1-d float array, each checked against [low, high] like check_range."""
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence | np.ndarray):
        raise ParameterError(name, f"must be a sequence of numbers, got {type(values).__name__}")
    if len(values) > max_count:
        raise ParameterError(name, f"must have at most {max_count} values, got {len(values)}")
    return np.array(
        [check_range(f"{name}[{i}]", x, low, high, **opts) for i, x in enumerate(values)],
        dtype=float,
    )


@dataclass(frozen=True)
class CriticalTable:
    """α_c over a grid of K and μ, with a line fitted over μ for each K."""

    critical_inclination_deg: float
    rows: tuple[CriticalSlopes, ...]
    fits: dict[float, LinearFit]

    def to_dict(self) -> dict[str, Any]:
        """For files: ``table`` (one object per K, μ) and ``fit`` (per K)."""
        fits = [{"K": K, **f.to_dict()} for K, f in self.fits.items()]
        return {
            "critical_inclination_deg": self.critical_inclination_deg,
            "table": [r.to_dict() for r in self.rows],
            "fit": fits[0] if len(fits) == 1 else fits,
            "fits": fits,
        }


#: Most (K, μ) pairs of one table: each costs about a second.
MAX_TABLE_PAIRS = 400


def critical_table(
    sidecut_parameters: Sequence[float],
    frictions: Sequence[float],
    critical_inclination_deg: float = DEFAULT_CRITICAL_INCLINATION_DEG,
    *,
    pure_carving: bool = False,
    **search_options: Any,
) -> CriticalTable:
    """α_c for every (K, μ) and the fit ``tan α_c = p μ + q`` per K (fig-cgrad).

    Parameters
    ----------
    sidecut_parameters : sequence of float
        K [-], each in [0, 10].
    frictions : sequence of float
        μ [-], each in [0, 10]; at most 400 (K, μ) pairs in all.
    critical_inclination_deg : float
        Φ_c [deg], in (0, 90).
    pure_carving : bool
        Also find α_c,t for each pair.
    **search_options
        Further fields of :class:`SlopeSearch` (turn_end_deg, transition, ...).
    """
    Ks = _numbers("sidecut_parameters", sidecut_parameters, 0.0, MAX_SIDECUT_PARAMETER)
    mus = _numbers("frictions", frictions, 0.0, MAX_FRICTION)
    if Ks.size * mus.size > MAX_TABLE_PAIRS:
        raise ParameterError(
            "frictions",
            f"times sidecut_parameters must be at most {MAX_TABLE_PAIRS} (K, mu) pairs, got "
            f"{Ks.size} x {mus.size}",
        )
    allowed = {f.name for f in fields(SlopeSearch)} - {"sidecut_parameter", "friction"}
    for key in search_options:
        if key not in allowed:
            raise ParameterError(
                key, f"is not a search option; use one of {', '.join(sorted(allowed))}"
            )
    phic = check_range("critical_inclination_deg", critical_inclination_deg, 0.0, 90.0, **_OPEN_DEG)
    rows = []
    fits: dict[float, LinearFit] = {}
    for K in Ks.tolist():
        ks = [
            critical_slopes(SlopeSearch(K, mu, **search_options), phic, pure_carving=pure_carving)
            for mu in mus.tolist()
        ]
        rows.extend(ks)
        good = [r for r in ks if r.alpha_c_deg is not None]
        if len({r.friction for r in good}) >= 2:
            fits[K] = fit_tan_alpha([r.friction for r in good], [r.alpha_c_deg for r in good])  # type: ignore[misc]
    return CriticalTable(phic, tuple(rows), fits)
