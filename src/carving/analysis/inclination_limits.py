"""Limits on the inclination: ski bending, g-force and snow shear (sec. "top-angle").

* Ski bending (appendix RBS).  A ski of length ``l_ski = 2l`` whose edge is an
  arc of radius R_sc has sidecut depth ``h_sc = R_sc (1 − cos(l/R_sc))`` (eq. r1).
  Put on edge at Ψ and pressed flat it bends to radius R with
  ``h = R (1 − cos(l/R))`` (eq. r2a) and ``h_sc = h cos Ψ``.  For small l/R this
  gives ``R = R_sc cos Ψ`` (eq. turn-rr); :func:`ski_inclination_for_radius`
  evaluates both.  A ski can hardly bend tighter than its own length.
* g-force: ``g = cos α / cos Φ`` (eq. g-force).
* Snow shear: the snow fractures when ``S = F_n,c/(l_ski e)`` (eq. shear)
  exceeds S_c, with the penetration ``e`` set by ``F_n,k = H l_ski e²/(2 tan Ψ)``
  (eq. hardness).  For a stacked skier this gives ``e < 2 S_c/H`` (eq. e-cond)
  and ``tan Φ < 2 S_c² l_ski / (m g H cos α)`` (eq. Phi-cond).  With angulation
  the same two equations give ``tan²Φ / tan Ψ < 2 S_c² l_ski / (m g H cos α)``;
  the constant on the right is what :class:`carving.Limits` takes as ``snow_shear``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from carving.analysis.roots import brentq
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import STANDARD_GRAVITY

#: Ratio of the paper's units for S_c [N/mm²] and H [N/mm³] to SI.
_MM = 1e-3
#: Ranges the limits accept (far beyond skiing, and every formula stays a finite double):
#: S_c [N/mm²] and H [N/mm³]; mass m [kg]; ski length l_ski [m]; sidecut radius R_sc [m];
#: gravity g [m/s²]; tan Ψ [-].
STRENGTH_RANGE = (1e-6, 1e3)
MASS_RANGE = (1.0, 1e3)
SKI_LENGTH_RANGE = (0.01, 10.0)
SIDECUT_RADIUS_RANGE = (0.01, 1e4)
GRAVITY_RANGE = (1e-3, 1e3)
MAX_TAN_PSI = 1e150
_OPEN = {"low_open": True, "high_open": True}


def _slope(slope_deg: object) -> float:
    """α [rad] from α [deg] in (0, 90)."""
    return math.radians(check_range("slope_deg", slope_deg, 0.0, 90.0, **_OPEN, unit="deg"))


def _skier(mass: object, ski_length: object, gravity: object) -> tuple[float, float, float]:
    m = check_range("mass", mass, *MASS_RANGE, unit="kg")
    lski = check_range("ski_length", ski_length, *SKI_LENGTH_RANGE, unit="m")
    g = check_range("gravity", gravity, *GRAVITY_RANGE, unit="m/s^2")
    return m, lski, g


def _snow(snow: object) -> Snow:
    if not isinstance(snow, Snow):
        raise ParameterError("snow", f"must be a Snow, got {type(snow).__name__}")
    return snow


def _ski(sidecut_radius: object, ski_length: object) -> tuple[float, float]:
    """R_sc and l_ski [m], validated; the sidecut must be an arc of at most a half circle
    over the ski (R_sc > l_ski/π), as the geometry of appendix RBS assumes."""
    rsc = check_range("sidecut_radius", sidecut_radius, *SIDECUT_RADIUS_RANGE, unit="m")
    lski = check_range("ski_length", ski_length, *SKI_LENGTH_RANGE, unit="m")
    if not rsc > lski / math.pi:
        raise ParameterError(
            "sidecut_radius",
            f"must be > ski_length/pi = {lski / math.pi:.6g} [m] (a sidecut arc of at most a "
            f"half circle), got {rsc:.6g}",
        )
    return rsc, lski


@dataclass(frozen=True)
class Snow:
    """Snow strength for the shear limit.

    Parameters
    ----------
    critical_shear_stress : float
        S_c [N/mm²], in [1e-6, 1e3].
    hardness : float
        H [N/mm³], in [1e-6, 1e3].
    name : str
        Label.
    citation : str
        Where the values come from.
    """

    critical_shear_stress: float
    hardness: float
    name: str = "custom"
    citation: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        s_c = check_range(
            "critical_shear_stress", self.critical_shear_stress, *STRENGTH_RANGE, unit="N/mm^2"
        )
        object.__setattr__(self, "critical_shear_stress", s_c)
        h = check_range("hardness", self.hardness, *STRENGTH_RANGE, unit="N/mm^3")
        object.__setattr__(self, "hardness", h)


def race_track() -> Snow:
    """A well-prepared race track: S_c ≈ 0.52 N/mm², H ≈ 0.21 N/mm³ (sec. "top-angle",
    after Mössner et al. 2013, the paper's [M13])."""
    return Snow(0.52, 0.21, "race-track", "Komissarov 2018 sec. top-angle, after [M13]")


def sledge_study() -> Snow:
    """The snow of the sledge simulations: H = 0.01 N/mm³, S_c = 0.036 N/mm² (sec. "mss",
    after Mössner et al. 2008, 2009, the paper's [M08, M09])."""
    return Snow(0.036, 0.01, "sledge", "Komissarov 2018 sec. mss, after [M08, M09]")


SNOW_PRESETS = {"race-track": race_track, "sledge": sledge_study}


def snow_preset(name: str) -> Snow:
    """The snow called ``name`` ("race-track" or "sledge", any case)."""
    for key, build in SNOW_PRESETS.items():
        if isinstance(name, str) and key == name.lower():
            return build()
    raise ParameterError("snow", f"must be one of {', '.join(SNOW_PRESETS)}, got {name!r}")


def penetration_limit_mm(snow: Snow) -> float:
    """Largest penetration that carves without fracturing the snow, 2 S_c / H [mm] (eq. e-cond)."""
    snow = _snow(snow)
    return 2.0 * snow.critical_shear_stress / snow.hardness


def snow_shear_constant(
    snow: Snow,
    mass: float,
    ski_length: float,
    slope_deg: float,
    gravity: float = STANDARD_GRAVITY,
) -> float:
    """``C = 2 S_c² l_ski / (m g H cos α)`` [-] of the shear condition ``tan²Φ ≤ C tan Ψ``.

    Parameters
    ----------
    snow : Snow
        S_c and H.
    mass : float
        Skier mass m [kg], in [1, 1000].
    ski_length : float
        l_ski [m], in [0.01, 10].
    slope_deg : float
        α [deg], in (0, 90).
    gravity : float
        g [m/s²], in [1e-3, 1e3].
    """
    snow = _snow(snow)
    m, lski, gravity = _skier(mass, ski_length, gravity)
    a = _slope(slope_deg)
    s_c = snow.critical_shear_stress / _MM**2  # N/m²
    h = snow.hardness / _MM**3  # N/m³
    return 2.0 * s_c**2 * lski / (m * gravity * h * math.cos(a))


def shear_inclination_limit_deg(
    snow: Snow,
    mass: float,
    ski_length: float,
    slope_deg: float,
    gravity: float = STANDARD_GRAVITY,
) -> float:
    """Largest Φ of a stacked skier before the snow fractures [deg] (eq. Phi-cond); the
    arguments of :func:`snow_shear_constant`."""
    return math.degrees(math.atan(snow_shear_constant(snow, mass, ski_length, slope_deg, gravity)))


def penetration_mm(
    tan_psi: float,
    snow: Snow,
    mass: float,
    ski_length: float,
    slope_deg: float,
    gravity: float = STANDARD_GRAVITY,
) -> float:
    """Penetration depth e = sqrt(2 m g cos α tan Ψ / (H l_ski)) [mm] (eqs. m8, hardness).

    ``tan_psi`` tan Ψ in [0, 1e150]; the other arguments as in :func:`snow_shear_constant`.
    """
    t = check_range("tan_psi", tan_psi, 0.0, MAX_TAN_PSI)
    snow = _snow(snow)
    m, lski, g = _skier(mass, ski_length, gravity)
    a = _slope(slope_deg)
    h = snow.hardness / _MM**3
    return math.sqrt(2.0 * m * g * math.cos(a) * t / (h * lski)) / _MM


def g_force(slope_deg: float, inclination_deg: float) -> float:
    """g-force cos α / cos Φ [g] (eq. g-force), α in (0, 90) and Φ in (−90, 90) [deg]."""
    check_range("slope_deg", slope_deg, 0.0, 90.0, **_OPEN, unit="deg")
    check_range("inclination_deg", inclination_deg, -90.0, 90.0, **_OPEN, unit="deg")
    return math.cos(math.radians(slope_deg)) / math.cos(math.radians(inclination_deg))


def inclination_for_g_force(slope_deg: float, g: float) -> float:
    """Φ at which the g-force reaches ``g`` [deg]: cos Φ = cos α / g, for α in (0, 90)
    [deg] and a finite ``g`` ≥ cos α (the g-force at Φ = 0) [g]."""
    cos_alpha = math.cos(_slope(slope_deg))
    g = check_range("g", g, cos_alpha, unit="g")
    return math.degrees(math.acos(cos_alpha / g))


def sidecut_depth(sidecut_radius: float, ski_length: float) -> float:
    """h_sc = R_sc (1 − cos(l/R_sc)) with l = l_ski/2 [m] (eq. r1).

    ``sidecut_radius`` R_sc [m], in [0.01, 1e4] and above l_ski/π; ``ski_length`` l_ski
    [m], in [0.01, 10].
    """
    sidecut_radius, ski_length = _ski(sidecut_radius, ski_length)
    l_half = 0.5 * ski_length
    return sidecut_radius * (1.0 - math.cos(l_half / sidecut_radius))


def ski_inclination_for_radius(
    radius: float, sidecut_radius: float, ski_length: float, *, exact: bool = True
) -> float:
    """Ski inclination Ψ [deg] that bends the ski to a turn radius R [m] (appendix RBS).

    Exact: ``cos Ψ = h_sc / h`` with eqs. r1 and r2a; approximate: ``cos Ψ = R / R_sc``
    (eq. turn-rr).  R must be in ``[l_ski/π, R_sc]`` for the exact form, where the
    bent edge is at most a half circle; finite and > 0 for the approximate one.
    ``sidecut_radius`` and ``ski_length`` as in :func:`sidecut_depth`.
    """
    R = check_range("radius", radius, 0.0, low_open=True, unit="m")
    rsc, lski = _ski(sidecut_radius, ski_length)
    if not exact:
        return math.degrees(math.acos(min(R / rsc, 1.0)))
    l_half = 0.5 * lski
    if lski / math.pi > R or rsc < R:
        raise ParameterError(
            "radius",
            f"must be in [{lski / math.pi:.4g}, {rsc:g}] [m] for the exact ski geometry, got {R:g}",
        )
    h = R * (1.0 - math.cos(l_half / R))
    return math.degrees(math.acos(min(sidecut_depth(rsc, lski) / h, 1.0)))


def ski_radius_for_inclination(
    inclination_deg: float, sidecut_radius: float, ski_length: float, *, exact: bool = True
) -> float:
    """Turn radius R [m] of a ski on edge at Ψ = ``inclination_deg`` in [0, 90) [deg]
    (appendix RBS; the inverse of :func:`ski_inclination_for_radius`).  ``sidecut_radius``
    and ``ski_length`` as in :func:`sidecut_depth`."""
    psi = math.radians(
        check_range("inclination_deg", inclination_deg, 0.0, 90.0, high_open=True, unit="deg")
    )
    sidecut_radius, ski_length = _ski(sidecut_radius, ski_length)
    if not exact:
        return sidecut_radius * math.cos(psi)
    target = sidecut_depth(sidecut_radius, ski_length) / math.cos(psi)
    l_half = 0.5 * ski_length
    # At R = l_ski/π the edge is a half circle and h = l_ski/π, the largest depth the
    # exact geometry describes (h grows monotonically as R shrinks down to there).
    lo = ski_length / math.pi
    if target > lo:
        psi_max = math.degrees(math.acos(sidecut_depth(sidecut_radius, ski_length) / lo))
        raise ParameterError(
            "inclination_deg",
            f"must be < {psi_max:.4g} [deg]: beyond it the ski would bend past a half circle, "
            f"got {math.degrees(psi):.6g}",
        )

    def f(R: float) -> float:
        return R * (1.0 - math.cos(l_half / R)) - target

    return brentq(f, lo, sidecut_radius, xtol=1e-13, name="radius")


@dataclass(frozen=True)
class SkiBending:
    """The inclination at which a ski bends to its own length (sec. "top-angle")."""

    ski_length: float
    sidecut_radius: float
    min_radius_m: float
    psi_max_exact_deg: float
    psi_max_approx_deg: float

    @property
    def min_radius(self) -> float:
        """Smallest turn radius in units of R_sc, for :class:`carving.Limits`."""
        return self.min_radius_m / self.sidecut_radius


def ski_bending_limit(
    ski_length: float, sidecut_radius: float, min_radius: float | None = None
) -> SkiBending:
    """Ψ at which the ski bends to ``min_radius`` [m] (default: its length), exact and
    approximate (eqs. r1, r2a, turn-rr).  ``min_radius`` in [l_ski/π, R_sc]; the others
    as in :func:`sidecut_depth`."""
    sidecut_radius, ski_length = _ski(sidecut_radius, ski_length)
    if min_radius is None:
        R = ski_length
    else:
        R = check_range("min_radius", min_radius, ski_length / math.pi, sidecut_radius, unit="m")
    return SkiBending(
        ski_length,
        sidecut_radius,
        R,
        ski_inclination_for_radius(R, sidecut_radius, ski_length, exact=True),
        ski_inclination_for_radius(R, sidecut_radius, ski_length, exact=False),
    )
