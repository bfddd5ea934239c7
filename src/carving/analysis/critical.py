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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from carving.analysis.cycle import TIGHT, AsymptoticTurn, asymptotic_turn
from carving.analysis.roots import brentq
from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import ModelParameters
from carving.model.setup import RunSetup, SolverOptions
from carving.model.transitions import Transition

#: Φ_c of sec. "sec:gradient": above it the g-force exceeds about 3 [deg].
DEFAULT_CRITICAL_INCLINATION_DEG = 70.0
#: The paper's substitution in eq. cr-angle: β ≈ 2 rad, Ψ ≈ 66°.
ANALYTIC_TRAVERSE = 2.0
ANALYTIC_INCLINATION_DEG = 66.0


@dataclass(frozen=True)
class SlopeSearch:
    """What runs are searched over: everything but the slope angle."""

    sidecut_parameter: float
    friction: float
    turn_end_deg: float = 162.0
    transition: Transition = field(default_factory=Transition)
    balance: BalanceLaw = field(default_factory=BalanceLaw)
    root_policy: RootPolicy = RootPolicy.PHYSICAL
    solver: SolverOptions = TIGHT

    def __post_init__(self) -> None:
        self.transition.check_turn_end(self.turn_end_deg)
        K = check_range("sidecut_parameter", self.sidecut_parameter, 0.0)
        object.__setattr__(self, "sidecut_parameter", K)
        object.__setattr__(self, "friction", check_range("friction", self.friction, 0.0))

    def setup(self, slope_deg: float) -> RunSetup:
        """The run on a slope of ``slope_deg`` (its initial state is a placeholder
        inside the carving window at the restart angle)."""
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
        """The asymptotic turn on this slope (``guess``: a nearby fixed point to start from)."""
        return asymptotic_turn(
            self.setup(slope_deg),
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


def _inside_window(params: ModelParameters, balance: BalanceLaw, beta_deg: float) -> float:
    from carving.model.setup import lower_speed_limit, upper_speed_limit

    lo = lower_speed_limit(params, balance, beta_deg)
    hi = upper_speed_limit(params, balance, beta_deg)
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
        K [-].
    friction : float
        μ [-].
    inclination_deg : float
        Φ where the speed peaks [deg]; the paper uses Ψ ≈ 66° (= Φ, stacked).
    traverse : float
        β there [rad]; the paper uses 2.
    drag_term : {"paper", "consistent"}
        ``"paper"``: the numerator ``μ/cos Φ + K`` as printed; ``"consistent"``:
        ``μ/cos Φ + K sin Φ``, which is what ``v² = sin Φ`` gives.
    """
    K = check_range("sidecut_parameter", sidecut_parameter, 0.0)
    mu = check_range("friction", friction, 0.0)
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
    return math.degrees(math.atan(num / den))


def critical_slope_pure_carving(
    search: SlopeSearch,
    *,
    start_deg: float | None = None,
    tol_deg: float = 1e-4,
    max_deg: float = 60.0,
) -> float | None:
    """α_c,t [deg]: the steepest slope with an asymptotic turn of pure carving (eq. alpha-c).

    Steps α up by 1° from ``start_deg`` (default: the analytic α_c estimate,
    where the asymptotic turn exists) until it no longer exists, then bisects
    to ``tol_deg``.  Returns None if it still exists at ``max_deg``.
    """
    a = (
        start_deg
        if start_deg is not None
        else critical_gradient_analytic(search.sidecut_parameter, search.friction)
    )
    if not search.exists(a):
        # Step down to a slope where it does exist.
        while a > 1.0 and not search.exists(a):
            a -= 1.0
        if not search.exists(a):
            return None
    b = a + 1.0
    while search.exists(b):
        a, b = b, b + 1.0
        if b > max_deg:
            return None
    while b - a > tol_deg:
        m = 0.5 * (a + b)
        if search.exists(m):
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def critical_gradient(
    search: SlopeSearch,
    critical_inclination_deg: float = DEFAULT_CRITICAL_INCLINATION_DEG,
    *,
    tol_deg: float = 1e-6,
) -> tuple[float | None, float | None]:
    """α_c [deg]: the steepest slope whose asymptotic turn keeps Φ ≤ Φ_c, and the Φ_max there.

    Returns ``(None, None)`` when Φ_max stays below Φ_c up to the slope where the
    asymptotic turn ceases to exist (then α_c,t is the binding limit).
    """
    phic = check_range(
        "critical_inclination_deg",
        critical_inclination_deg,
        0.0,
        90.0,
        low_open=True,
        high_open=True,
        unit="deg",
    )

    # Each slope's asymptotic turn starts from the last one found (continuation in α),
    # and every Φ_max is kept: Brent's method evaluates its last point twice.
    seen: dict[float, float] = {}
    last: list[float] = []

    def f(alpha: float) -> float:
        if alpha not in seen:
            a = search.asymptotic(alpha, guess=last[-1] if last else None)
            if a.exists and a.turn is not None and a.v_end is not None:
                last.append(a.v_end)
                seen[alpha] = a.turn.summary.phi_max_deg - phic
            else:
                seen[alpha] = math.inf
        return seen[alpha]

    guess = critical_gradient_analytic(search.sidecut_parameter, search.friction)
    a, fa = guess, f(guess)
    step = 1.0
    # Bracket: walk down while above Φ_c (or without an asymptotic turn), up while below.
    if fa > 0.0:
        b, fb = a, fa
        while fa > 0.0:
            b, fb = a, fa
            a -= step
            if a <= 0.05:
                return None, None
            fa = f(a)
    else:
        b, fb = a + step, f(a + step)
        while fb < 0.0:
            a, fa = b, fb
            b += step
            if b > 60.0:
                return None, None
            fb = f(b)
    # Where the upper end has no asymptotic turn, bisect until it has one.
    while math.isinf(fb):
        m = 0.5 * (a + b)
        if b - a < tol_deg:
            return None, None
        fm = f(m)
        if fm < 0.0:
            a, fa = m, fm
        else:
            b, fb = m, fm
    root = brentq(lambda x: _finite(f(x)), a, b, fa=fa, fb=fb, xtol=tol_deg)
    return root, f(root) + phic


def _finite(x: float) -> float:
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
    """α_c,t, α_c (numerical and analytic) and Φ_max at α_c for one (K, μ)."""
    alpha_c, phi = critical_gradient(search, critical_inclination_deg)
    act = critical_slope_pure_carving(search, start_deg=alpha_c) if pure_carving else None
    return CriticalSlopes(
        search.sidecut_parameter,
        search.friction,
        critical_inclination_deg,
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
    """Fit ``tan α = p μ + q`` by least squares (at least two points)."""
    mu = np.asarray(frictions, dtype=float)
    t = np.tan(np.radians(np.asarray(alphas_deg, dtype=float)))
    if mu.size < 2:
        raise ParameterError("friction", f"needs at least two values for a fit, got {mu.size}")
    A = np.vstack([mu, np.ones_like(mu)]).T
    (p, q), *_ = np.linalg.lstsq(A, t, rcond=None)
    res = t - (p * mu + q)
    return LinearFit(float(p), float(q), float(np.sqrt(np.mean(res**2))))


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


def critical_table(
    sidecut_parameters: Sequence[float],
    frictions: Sequence[float],
    critical_inclination_deg: float = DEFAULT_CRITICAL_INCLINATION_DEG,
    *,
    pure_carving: bool = False,
    **search_options: Any,
) -> CriticalTable:
    """α_c for every (K, μ) and the fit ``tan α_c = p μ + q`` per K (fig-cgrad)."""
    rows = []
    fits: dict[float, LinearFit] = {}
    for K in sidecut_parameters:
        ks = []
        for mu in frictions:
            r = critical_slopes(
                SlopeSearch(K, mu, **search_options),
                critical_inclination_deg,
                pure_carving=pure_carving,
            )
            rows.append(r)
            ks.append(r)
        good = [r for r in ks if r.alpha_c_deg is not None]
        if len(good) >= 2:
            fits[K] = fit_tan_alpha([r.friction for r in good], [r.alpha_c_deg for r in good])  # type: ignore[misc]
    return CriticalTable(critical_inclination_deg, tuple(rows), fits)
