"""Speed limits imposed by the Ideal Carving Equation and its root structure (sec. "SL").

In the notation of eq. s2, ``sqrt(ξ² − 1) = aξ + b`` with ``ξ = R_sc/R``,
``a = v²/(g R_sc cos α)`` (v² in units of V_sc²) and ``b = −cos β tan α``:

* ``a < 1`` (``v < V_sc``, eq. cc1d): one root if ``a + b ≥ 0`` (eq. s3), none otherwise;
* ``a > 1``: one root if ``a + b < 0``, two if ``−a ≤ b < b_c = −sqrt(a² − 1)``
  (eq. b-dissapear), none above ``b_c``, so never in the Lower-C.

For an angulated skier ``a`` and ``b`` become ``a' = ηa`` and ``b' = ηb`` (eq.
ang-1), so the upper limit falls to ``V_sc(η) = V_sc/sqrt(η)`` (eq.
upper-limit-ang) and the lower one is unchanged.  All speeds here are in units
of V_sc unless named ``_kmh``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from carving.core.closure import effective_coefficients, squared_roots
from carving.model.balance import BalanceLaw
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import ModelParameters, Scales
from carving.model.setup import lower_speed_limit, upper_speed_limit

#: Largest |a| and |b| of the roots' functions: their squares stay representable doubles.
MAX_COEFFICIENT = 1e150
#: Largest speed the analyses take [V_sc]: far above the carving limit (v ≤ 1 in the
#: Lower-C, v⁴ − 1 below ``tan² α`` in the Upper-C), and v⁴ η² stays representable.
MAX_SPEED = 1e6


def _law(balance: object) -> BalanceLaw:
    if balance is None:
        return BalanceLaw()
    if not isinstance(balance, BalanceLaw):
        raise ParameterError("balance", f"must be a BalanceLaw, got {type(balance).__name__}")
    return balance.require_constant("the speed limits in closed form")


def _params(parameters: object) -> ModelParameters:
    if not isinstance(parameters, ModelParameters):
        raise ParameterError(
            "parameters", f"must be a ModelParameters, got {type(parameters).__name__}"
        )
    return parameters


def ice_roots(a: float, b: float) -> tuple[float, ...]:
    """The roots ξ ≥ 1 of ``sqrt(ξ² − 1) = aξ + b`` (eq. s2), ascending.

    Parameters
    ----------
    a : float
        ``a = v²/(g R_sc cos α)`` [-], in (0, 1e150] (or a' = ηa for an angulated skier).
    b : float
        ``b = −cos β tan α`` [-] (or b'), in [−1e150, 1e150].

    Returns
    -------
    tuple of float
        None, one or two roots; a double root (``b = b_c``) is returned once.
    """
    a = check_range("a", a, 0.0, MAX_COEFFICIENT, low_open=True)
    b = check_range("b", b, -MAX_COEFFICIENT, MAX_COEFFICIENT)
    if a == 1.0:
        # The quadratic degenerates: ξ = −(1 + b²)/(2b).
        if b >= 0.0:
            return ()
        xi = -(1.0 + b * b) / (2.0 * b)
        return (xi,) if a * xi + b >= 0.0 and xi >= 1.0 else ()
    x1, x2 = squared_roots(a, b)
    roots = []
    for x in (x1, x2):
        if math.isfinite(x) and x >= 1.0 - 1e-12 and a * x + b >= -1e-12 * max(1.0, abs(b)):
            roots.append(max(x, 1.0))
    roots.sort()
    if len(roots) == 2 and math.isclose(roots[0], roots[1], rel_tol=1e-9):
        roots = roots[:1]
    return tuple(roots)


def root_count(a: float, b: float) -> int:
    """Number of roots of ICE at (a, b): 0, 1 or 2 (the map of figure 7); the ranges
    of :func:`ice_roots`."""
    return len(ice_roots(a, b))


def root_count_map(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`root_count` over a grid (``a`` and ``b`` broadcast together).

    The regions of figure 7 in closed form: for ``a < 1`` one root where
    ``a + b ≥ 0``; for ``a > 1`` one where ``a + b < 0`` and two where
    ``−a ≤ b < b_c``; none elsewhere.  Points within 1e-9 of a boundary are
    counted by :func:`root_count` itself, so the two always agree.

    Parameters
    ----------
    a, b : array_like
        Finite values, |a|, |b| ≤ 1e150, broadcastable together, at most 1e7 points.
    """
    aa, bb = _grid(a, b)
    bc = -np.sqrt(np.maximum(aa * aa - 1.0, 0.0))
    low = aa + bb >= 0.0
    out = np.where(aa < 1.0, low.astype(int), np.where(~low, 1, np.where(bb < bc, 2, 0)))
    out = np.where(aa > 0.0, out, 0)
    near = (aa > 0.0) & (
        (np.abs(aa - 1.0) < 1e-9)
        | (np.abs(aa + bb) < 1e-9)
        | ((aa > 1.0) & (np.abs(bb - bc) < 1e-9))
    )
    for idx in zip(*np.nonzero(near), strict=True):
        out[idx] = root_count(float(aa[idx]), float(bb[idx]))
    return out.astype(int)


#: Most points of a :func:`root_count_map`.
MAX_MAP_POINTS = 10_000_000


def _grid(a: object, b: object) -> tuple[np.ndarray, np.ndarray]:
    """``a`` and ``b`` as float arrays broadcast together, validated."""
    try:
        aa, bb = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    except (TypeError, ValueError, OverflowError) as err:
        raise ParameterError(
            "a", f"and b must be arrays of numbers that broadcast together ({err})"
        ) from None
    if aa.size > MAX_MAP_POINTS:
        raise ParameterError("a", f"and b must give at most {MAX_MAP_POINTS} points, got {aa.size}")
    for name, x in (("a", aa), ("b", bb)):
        if not np.all(np.abs(x) <= MAX_COEFFICIENT):
            raise ParameterError(name, "must hold finite numbers in [-1e+150, 1e+150]")
    return aa, bb


class MergePoint(NamedTuple):
    """Where the two roots of ``a > 1`` merge: ``b_c`` and the double root ``ξ_c``."""

    b_c: float
    xi_c: float


def merge_point(a: float) -> MergePoint:
    """``(b_c, ξ_c)`` where the two roots of ``a > 1`` merge (eqs. b-dissapear,
    xi-dissapear), for ``a`` in (1, 1e150]."""
    a = check_range("a", a, 1.0, MAX_COEFFICIENT, low_open=True)
    s = math.sqrt(a * a - 1.0)
    return MergePoint(-s, a / s)


@dataclass(frozen=True)
class CriticalTraverse:
    """Where balance is lost in the Upper-C for a speed above V_sc (eq. cc2da).

    Attributes
    ----------
    speed : float
        v [V_sc], > 1.
    beta_c_deg : float or None
        β_c with ``cos β_c = cot α sqrt(v⁴ − 1)`` [deg]; None when
        ``cot α sqrt(v⁴ − 1) > 1``: no balance anywhere in the turn.
    phi_c_deg : float
        Φ_c with ``tan Φ_c = (v⁴ − 1)^(−1/2)`` [deg].
    b_c, xi_c : float
        The merge point (eqs. b-dissapear, xi-dissapear).
    """

    speed: float
    beta_c_deg: float | None
    phi_c_deg: float
    b_c: float
    xi_c: float


def critical_traverse(
    parameters: ModelParameters, speed: float, balance: BalanceLaw | None = None
) -> CriticalTraverse:
    """The critical traverse angle β_c and inclination Φ_c at a speed above the carving
    limit (eq. cc2da; for an angulated skier with a' = ηv² + λ, b' = ηb + A).

    For the stacked skier ``cos β_c = cot α sqrt(v⁴ − 1)`` and
    ``tan Φ_c = (v⁴ − 1)^(−1/2)``.  In general the roots merge at
    ``b' = −sqrt(a'² − 1)``, so ``cos β_c = (sqrt(a'² − 1) + A) / (η tan α)``, with
    ``ξ_c = a'/sqrt(a'² − 1)`` and ``tan Φ_c = v² ξ_c − cos β_c tan α``.

    Parameters
    ----------
    parameters : ModelParameters
        The slope α (and μ, K, unused here).
    speed : float
        v [V_sc], above the carving limit V_sc(η)/V_sc = sqrt((1 − λ)/η) and ≤ 1e6.
    balance : BalanceLaw, optional
        Default stacked.
    """
    parameters = _params(parameters)
    law = _law(balance)
    v = check_range("speed", speed, 0.0, MAX_SPEED, low_open=True, unit="V_sc")
    limit = math.sqrt(max(1.0 - law.load, 0.0) / law.eta)
    if not v > limit:
        raise ParameterError(
            "speed", f"must be > {limit:.6g} [V_sc], the carving limit V_sc(eta), got {v:.6g}"
        )
    ap, _bp = effective_coefficients(  # a' does not depend on β
        v * v, 0.0, parameters.tan_alpha, law.eta, law.offset, law.load
    )
    b_c, xi_c = merge_point(ap)
    q = math.sqrt(ap * ap - 1.0)
    c = (q + law.offset) / (law.eta * parameters.tan_alpha)
    tphi = v * v * xi_c - min(c, 1.0) * parameters.tan_alpha
    beta_c = math.degrees(math.acos(c)) if c <= 1.0 else None
    return CriticalTraverse(v, beta_c, math.degrees(math.atan(tphi)), b_c, xi_c)


@dataclass(frozen=True)
class SpeedLimits:
    """The speed limits of carving on a slope for a balance law (sec. "SL") [V_sc].

    Attributes
    ----------
    slope_deg : float
        α [deg].
    balance : BalanceLaw
        The law the limits are for (stacked: η = 1, A = λ = 0).
    carving_limit : float
        Upper limit in the Lower-C, V_sc(η)/V_sc = sqrt((1 − λ)/η) (eqs. cc1d,
        upper-limit-ang).
    fully_rounded : float
        Least speed that carves at β = 0 (γ = 90°, eq. cc4d): sqrt(tan α − (A + λ)/η),
        i.e. sqrt(g R_sc sin α)/V_sc for the stacked skier.
    half_circle_window : tuple of float or None
        ``(fully_rounded, carving_limit)``: the speeds allowing a half-circle turn
        from β = 0 to π (eq. cc5d); None when it is closed.
    vsc_over_vg : float or None
        V_sc/V_g = sqrt(K/tan α) (eq. cc6d); None without drag (K = 0).
    """

    slope_deg: float
    balance: BalanceLaw
    carving_limit: float
    fully_rounded: float
    half_circle_window: tuple[float, float] | None
    vsc_over_vg: float | None

    @property
    def eta(self) -> float:
        """The angulation ratio η of the law."""
        return self.balance.eta

    def upper_c_speed(self, beta_deg: float) -> float:
        """Least speed that carves at traverse angle β [deg] (eqs. cc2d, cc3d) [V_sc]:
        ``v² ≥ cos β tan α − (A + λ)/η``; zero where any speed will do.  β in the
        range of :func:`carving.lower_speed_limit`."""
        return lower_speed_limit(ModelParameters(self.slope_deg), self.balance, beta_deg)

    def max_fall_line_angle_deg(self, speed: float) -> float:
        """Largest γ = |β − 90°| carvable in the Upper-C at speed v [V_sc] (eq. cc3d) [deg]:
        ``sin γ ≤ (v² + (A + λ)/η) / tan α``; ``speed`` in [0, 1e6]."""
        law = self.balance
        speed = check_range("speed", speed, 0.0, MAX_SPEED, unit="V_sc")
        u = speed * speed + (law.offset + law.load) / law.eta
        s = u / math.tan(math.radians(self.slope_deg))
        return 90.0 if s >= 1.0 else math.degrees(math.asin(s))

    def to_dict(self, scales: Scales | None = None) -> dict[str, Any]:
        """For files, with km/h twins when ``scales`` is given."""
        if scales is not None and not isinstance(scales, Scales):
            raise ParameterError("scales", f"must be a Scales, got {type(scales).__name__}")
        d: dict[str, Any] = {
            "slope_deg": self.slope_deg,
            "eta": self.balance.eta,
            "balance": self.balance.as_dict(),
            "carving_limit": self.carving_limit,
            "fully_rounded": self.fully_rounded,
            "half_circle_window": None
            if self.half_circle_window is None
            else list(self.half_circle_window),
            "half_circle_closes_at_deg": half_circle_closing_slope_deg(self.balance),
            "vsc_over_vg": self.vsc_over_vg,
            "upper_c_speed_at_54deg": self.upper_c_speed(54.0),
            "upper_c_speed_at_18deg": self.upper_c_speed(18.0),
        }
        if scales is not None:
            k = scales.carving_speed_kmh
            d["V_sc_kmh"] = k
            d["V_g_kmh"] = scales.drag_speed_kmh
            d["carving_limit_kmh"] = self.carving_limit * k
            d["fully_rounded_kmh"] = self.fully_rounded * k
            d["half_circle_window_kmh"] = (
                None
                if self.half_circle_window is None
                else [x * k for x in self.half_circle_window]
            )
        return d


def half_circle_closing_slope_deg(balance: BalanceLaw | None = None) -> float:
    """Slope at which the half-circle window of eq. cc5d closes [deg]:
    ``tan α = (1 + A)/η`` (45° for a stacked skier; λ cancels)."""
    law = _law(balance)
    return math.degrees(math.atan((1.0 + law.offset) / law.eta))


def speed_limits(parameters: ModelParameters, balance: BalanceLaw | None = None) -> SpeedLimits:
    """The speed limits for the slope of ``parameters`` and a balance law (default stacked)."""
    parameters = _params(parameters)
    law = _law(balance)
    upper = upper_speed_limit(parameters, law, 180.0)
    rounded = lower_speed_limit(parameters, law, 0.0)
    K = parameters.sidecut_parameter
    return SpeedLimits(
        slope_deg=parameters.slope_deg,
        balance=law,
        carving_limit=upper,
        fully_rounded=rounded,
        half_circle_window=(rounded, upper) if rounded < upper else None,
        vsc_over_vg=math.sqrt(K / parameters.tan_alpha) if K > 0.0 else None,
    )


def vsc_over_vg_slalom(
    sidecut_radius: float = 13.0, drag_length: float = 400.0, slope_deg: float = 20.0
) -> float:
    """V_sc/V_g = sqrt(R_sc/(L_g tan α)) (eq. cc6d), e.g. 0.3 for the SL values of eq. s4.

    Parameters
    ----------
    sidecut_radius : float
        R_sc [m], in [1e-3, 1e4].
    drag_length : float
        L_g [m], in [1e-3, 1e6].
    slope_deg : float
        α [deg], in [0.01, 89.99].
    """
    rsc = check_range("sidecut_radius", sidecut_radius, 1e-3, 1e4, unit="m")
    lg = check_range("drag_length", drag_length, 1e-3, 1e6, unit="m")
    alpha = check_range("slope_deg", slope_deg, 0.01, 89.99, unit="deg")
    return math.sqrt(rsc / (lg * math.tan(math.radians(alpha))))
