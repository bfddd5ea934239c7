"""Terrain whose steepness varies down the fall line: validated profiles and named shapes.

A profile is the elevation ``z`` [m] against the horizontal distance ``X`` [m] down the fall
line, uniform across the slope.  It is smoothed to a cubic spline (continuous ``z''``, hence
continuous curvature), reparametrised by the arc length ``s`` down the profile, and handed to
the compiled core as the slope angle α(s) and its derivative on a uniform grid of ``s``
(:mod:`carving.core.terrain`).  docs/terrain.md derives the equations.

Named shapes (``NAME[:key=value,...]``, lengths in metres, angles in degrees; ``slope``
defaults to the run's slope α)::

    constant:ANGLE                          a plane of slope ANGLE
    gradient:from=A1,to=A2,length=L,at=X    slope changing smoothly from A1 to A2 over L
    knoll:height=H,length=L,at=X,slope=A    a bump of height H and base length L centred at X
    compression:depth=D,length=L,at=X,slope=A   a dip of depth D (a knoll upside down)

Every shape also takes ``total=T``, the horizontal length of the profile.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from carving.model.errors import ParameterError

#: Steepest slope a profile may have anywhere [deg] (a skiable slope; the closure divides
#: by cos α).
MAX_PROFILE_SLOPE_DEG = 75.0
#: Grid step of α(s) handed to the core [m]: the take-off on a 5 m knoll moves by 2e-5 deg
#: from 0.02 to 0.01 m (tests/test_terrain.py has the independent check).
CORE_STEP_M = 0.02
#: Most grid nodes of α(s) (bounds the work and the parameter vector).
MAX_CORE_NODES = 200_001
#: Horizontal sampling of the points of a named shape [m] (its curve is exact).
SHAPE_SAMPLING_M = 0.25
#: A feature's elevation above its base plane and its derivatives: f(x, nu) = d^nu z/dx^nu.
Feature = Callable[[np.ndarray, int], np.ndarray]
#: Profile after a named shape's feature when ``total`` is not given [m]: room for the
#: default run's 20 turns (about 12 m each down the fall line).
DEFAULT_RUNOUT_M = 400.0
#: Least number of points of a profile.
MIN_POINTS = 4
#: Least number of measured points to smooth (scipy's ``make_smoothing_spline`` needs 5).
MIN_SMOOTHED_POINTS = 5
#: Largest distance or elevation of a profile's point [m] (the Earth's size; larger ones
#: overflow the spline's slopes).
MAX_COORDINATE_M = 1e7
#: Most measured points to smooth: choosing the smoothing by generalised cross-validation
#: costs 1-2 ms a point, so this bounds it at about half a minute (a million points took
#: half an hour).  A profile written by ``--write-terrain`` stays within it.
MAX_SMOOTHED_POINTS = 20_000
#: Most points of a profile read from a file.
MAX_POINTS = 1_000_000


class ProfileCurve(NamedTuple):
    """The smoothed profile on a uniform grid of arc length (all in metres, radians).

    Attributes
    ----------
    s : ndarray
        Arc length down the profile from its start [m], uniform steps.
    horizontal : ndarray
        Horizontal distance X(s) [m].
    elevation : ndarray
        Elevation z(s) [m].
    alpha : ndarray
        Slope angle α(s) [rad], positive downhill.
    dalpha : ndarray
        dα/ds [rad/m]; the curvature is κ = −dα/ds (positive in a compression).
    """

    s: np.ndarray
    horizontal: np.ndarray
    elevation: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray


@dataclass(frozen=True)
class TerrainProfile:
    """A slope profile down the fall line, smoothed to continuous curvature.

    Parameters
    ----------
    distance : tuple of float
        Horizontal distance down the fall line [m], strictly increasing.
    elevation : tuple of float
        Elevation [m] at each distance, above the plane of slope ``plane_deg`` through
        the first point.
    name : str
        Where it comes from (a named shape as written, or a file name).
    smoothing : float or None
        ``lam`` of scipy's ``make_smoothing_spline`` (None: chosen by generalised
        cross-validation, for measured points); 0 interpolates the points exactly (named
        shapes, whose points are exact).
    plane_deg : float
        Slope [deg] of a plane the elevations are measured from (0: absolute
        elevations).  Named shapes give their base plane here and only the feature as
        points, so that a plane is exact to rounding.
    feature : callable or None
        The exact elevation above the plane and its derivatives, ``feature(x, nu)``
        (named shapes): used instead of a spline of the points.
    """

    distance: tuple[float, ...]
    elevation: tuple[float, ...]
    name: str = "profile"
    smoothing: float | None = 0.0
    plane_deg: float = 0.0
    feature: Feature | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.distance, dtype=float)
        z = np.asarray(self.elevation, dtype=float)
        if d.ndim != 1 or d.shape != z.shape:
            raise ParameterError("terrain", "needs as many distances as elevations")
        # Measured points are smoothed (every file is): their bounds are the ones to state.
        smoothed = self.smoothing != 0.0
        if not smoothed and not MIN_POINTS <= d.size <= MAX_POINTS:
            raise ParameterError(
                "terrain", f"needs {MIN_POINTS} to {MAX_POINTS} points, got {d.size}"
            )
        if smoothed and not MIN_SMOOTHED_POINTS <= d.size <= MAX_SMOOTHED_POINTS:
            raise ParameterError(
                "terrain",
                f"needs {MIN_SMOOTHED_POINTS} to {MAX_SMOOTHED_POINTS} measured points to smooth, "
                f"got {d.size}",
            )
        if not (np.all(np.abs(d) <= MAX_COORDINATE_M) and np.all(np.abs(z) <= MAX_COORDINATE_M)):
            raise ParameterError(
                "terrain",
                f"distances and elevations must be finite, at most {MAX_COORDINATE_M:g} m in size",
            )
        if not np.all(np.diff(d) > 0.0):
            i = int(np.argmin(np.diff(d) > 0.0)) + 1
            raise ParameterError(
                "terrain",
                f"distances must increase strictly down the fall line, got "
                f"{d[i - 1]:.6g} then {d[i]:.6g} m (point {i + 1})",
            )
        if self.smoothing is not None and not (
            math.isfinite(self.smoothing) and self.smoothing >= 0.0
        ):
            raise ParameterError("terrain smoothing", f"must be ≥ 0, got {self.smoothing}")
        if not (math.isfinite(self.plane_deg) and abs(self.plane_deg) < MAX_PROFILE_SLOPE_DEG):
            raise ParameterError(
                "terrain plane_deg",
                f"must be in (-{MAX_PROFILE_SLOPE_DEG:g}, {MAX_PROFILE_SLOPE_DEG:g}) [deg], "
                f"got {self.plane_deg}",
            )
        object.__setattr__(self, "distance", tuple(float(x) for x in d))
        object.__setattr__(self, "elevation", tuple(float(x) for x in z))
        curve = self.curve  # built once here: a profile that cannot be skied fails now
        steepest = float(np.degrees(np.max(np.abs(curve.alpha))))
        if not steepest < MAX_PROFILE_SLOPE_DEG:
            raise ParameterError(
                "terrain",
                f"must be less steep than {MAX_PROFILE_SLOPE_DEG:g} deg everywhere, got "
                f"{steepest:.4g} deg",
            )

    @functools.cached_property
    def curve(self) -> ProfileCurve:
        """The smoothed profile on a uniform grid of arc length."""
        return _curve(
            np.asarray(self.distance),
            np.asarray(self.elevation),
            self.smoothing,
            math.tan(math.radians(self.plane_deg)),
            self.feature,
        )

    @property
    def length(self) -> float:
        """Arc length of the profile [m]."""
        return float(self.curve.s[-1])

    def at(self, s: np.ndarray | float) -> ProfilePoint:
        """The profile at arc length ``s`` [m] from its start (held at its ends): cubic
        Hermite interpolation between the grid nodes of :attr:`curve` with the exact
        derivatives dX/ds = cos α, dz/ds = −sin α and dα/ds, as the core evaluates α."""
        h = self._hermite
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return ProfilePoint(h[0](s), h[1](s), np.degrees(h[2](s)), -h[2](s, 1))

    def slope_deg_at(self, s: np.ndarray | float) -> np.ndarray:
        """The local slope angle α [deg] at arc length ``s`` [m] (as :meth:`at`)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return np.degrees(self._hermite[2](s))

    @functools.cached_property
    def _hermite(self) -> tuple[Callable[..., np.ndarray], ...]:
        from scipy.interpolate import CubicHermiteSpline

        c = self.curve
        return (
            CubicHermiteSpline(c.s, c.horizontal, np.cos(c.alpha)),
            CubicHermiteSpline(c.s, c.elevation, -np.sin(c.alpha)),
            CubicHermiteSpline(c.s, c.alpha, c.dalpha),
        )

    def core_block(self, sidecut_radius: float, start: float = 0.0) -> np.ndarray:
        """The terrain block of the core's parameter vector (:mod:`carving.core.terrain`)
        in units of the sidecut radius ``sidecut_radius`` [m]; ``start`` [m] is where the
        turn starts on the profile."""
        c = self.curve
        n = c.s.size
        block = np.empty(4 + 2 * n)
        block[0] = start / sidecut_radius
        block[1] = c.s[-1] / sidecut_radius
        block[2] = (c.s[1] - c.s[0]) / sidecut_radius
        block[3] = float(n)
        block[4 : 4 + n] = c.alpha
        block[4 + n :] = c.dalpha * sidecut_radius
        return block


class ProfilePoint(NamedTuple):
    """The profile at some arc lengths: horizontal distance [m], elevation [m], slope
    angle [deg] and curvature κ = −dα/ds [1/m] (positive in a compression)."""

    horizontal: np.ndarray
    elevation: np.ndarray
    slope_deg: np.ndarray
    curvature: np.ndarray


def _spline(d: np.ndarray, z: np.ndarray, smoothing: float | None) -> Callable[..., np.ndarray]:
    """A C² cubic spline of z against d (interpolating for ``smoothing == 0``)."""
    from scipy.interpolate import CubicSpline, make_smoothing_spline

    if smoothing == 0.0:
        return CubicSpline(d, z, bc_type="not-a-knot")
    return make_smoothing_spline(d, z, lam=smoothing)


def _curve(
    d: np.ndarray, z: np.ndarray, smoothing: float | None, plane: float, exact: Feature | None
) -> ProfileCurve:
    """Smooth, reparametrise by arc length and sample on a uniform grid of ``s``; the
    elevation is ``z`` (or ``exact``) above the plane of gradient ``plane`` (tan of its
    slope)."""
    from scipy.interpolate import CubicHermiteSpline

    feature = _spline(d, z, smoothing) if exact is None else exact

    def spl(x: np.ndarray, nu: int = 0) -> np.ndarray:
        plane_part = -plane * (x - d[0]) if nu == 0 else (-plane if nu == 1 else 0.0)
        return feature(x, nu) + plane_part

    # Arc length s(X) on a fine grid by 3-point Gauss–Legendre per interval (error ~ h⁶).
    fine = np.linspace(d[0], d[-1], max(8 * d.size, int((d[-1] - d[0]) / 0.02) + 2))
    fine = fine[: min(fine.size, 4 * MAX_CORE_NODES)]
    fine[-1] = d[-1]
    mid, half = 0.5 * (fine[1:] + fine[:-1]), 0.5 * np.diff(fine)
    nodes, weights = np.polynomial.legendre.leggauss(3)
    speed = [np.sqrt(1.0 + spl(mid + x * half, 1) ** 2) for x in nodes]
    seg = half * sum(w * v for w, v in zip(weights, speed, strict=True))
    s_fine = np.concatenate(([0.0], np.cumsum(seg)))
    slope_fine = spl(fine, 1)
    # X(s) as a cubic Hermite spline with dX/ds = 1/sqrt(1 + z'²).
    x_of_s = CubicHermiteSpline(s_fine, fine, 1.0 / np.sqrt(1.0 + slope_fine**2))
    length = float(s_fine[-1])
    n = min(math.ceil(length / CORE_STEP_M) + 1, MAX_CORE_NODES)
    s = np.linspace(0.0, length, n)
    x = np.clip(x_of_s(s), d[0], d[-1])
    z1, z2 = spl(x, 1), spl(x, 2)
    alpha = np.arctan(-z1)
    # dα/ds = dα/dX · dX/ds = −z''/(1 + z'²) · cos α = −z'' cos³α.
    dalpha = -z2 * np.cos(alpha) ** 3
    return ProfileCurve(s, x, spl(x), alpha, dalpha)


# --- named shapes ---------------------------------------------------------------------------


def _bump(tau: np.ndarray, nu: int) -> np.ndarray:
    """d^nu/dτ^nu of (1 − τ²)³ on |τ| ≤ 1, 0 outside: a C² bump of height 1."""
    inside = np.abs(tau) < 1.0
    t = np.where(inside, tau, 0.0)
    w = 1.0 - t * t
    value = (w**3, -6.0 * t * w * w, 24.0 * t * t * w - 6.0 * w * w)[nu]
    return np.where(inside, value, 0.0)


def _ramp(tau: np.ndarray, nu: int) -> np.ndarray:
    """d^nu/dτ^nu of ∫₀^τ S with S = 6τ⁵ − 15τ⁴ + 10τ³ (C² at both ends) on [0, 1],
    continued straight (slope 1) past τ = 1."""
    t = np.clip(tau, 0.0, 1.0)
    if nu == 0:
        return t**4 * (t * (t - 3.0) + 2.5) + np.maximum(tau - 1.0, 0.0)
    if nu == 1:
        return t**3 * (t * (6.0 * t - 15.0) + 10.0)
    return np.where((tau > 0.0) & (tau < 1.0), 30.0 * t * t * (t - 1.0) ** 2, 0.0)


class _Shape(NamedTuple):
    keys: tuple[str, ...]
    feature: Callable[[Mapping[str, float]], Feature]  #: the feature of given parameters
    plane: str  #: the parameter that is the slope of the base plane


def _gradient(v: Mapping[str, float]) -> Feature:
    """z above the plane of α₁ of a slope whose gradient tan α changes smoothly from
    tan α₁ to tan α₂ over ``length`` from ``at``."""
    dt = math.tan(math.radians(v["to"])) - math.tan(math.radians(v["from"]))
    length, at = v["length"], v["at"]
    return lambda x, nu: -dt * length ** (1 - nu) * _ramp((x - at) / length, nu)


def _knoll(v: Mapping[str, float], sign: float) -> Feature:
    """A bump (sign +1) or dip (−1) of base ``length`` centred at ``at``."""
    size = sign * (v["height"] if sign > 0.0 else v["depth"])
    half, at = 0.5 * v["length"], v["at"]
    return lambda x, nu: size * half ** (-nu) * _bump((x - at) / half, nu)


SHAPES: dict[str, _Shape] = {
    "constant": _Shape(("slope", "total"), lambda v: lambda x, nu: np.zeros_like(x), "slope"),
    "gradient": _Shape(("from", "to", "length", "at", "total"), _gradient, "from"),
    "knoll": _Shape(
        ("height", "length", "at", "slope", "total"), lambda v: _knoll(v, 1.0), "slope"
    ),
    "compression": _Shape(
        ("depth", "length", "at", "slope", "total"), lambda v: _knoll(v, -1.0), "slope"
    ),
}

#: Defaults of the shapes' parameters (``slope`` and ``from`` default to the run's slope).
SHAPE_DEFAULTS: dict[str, float] = {
    "length": 30.0,
    "at": 40.0,
    "height": 1.5,
    "depth": 1.5,
    "total": 0.0,  # 0: at + length + DEFAULT_RUNOUT_M
}

#: Valid range of each parameter (lengths in metres, angles in degrees).
_RANGES: dict[str, tuple[float, float]] = {
    "slope": (-MAX_PROFILE_SLOPE_DEG, MAX_PROFILE_SLOPE_DEG),
    "from": (-MAX_PROFILE_SLOPE_DEG, MAX_PROFILE_SLOPE_DEG),
    "to": (-MAX_PROFILE_SLOPE_DEG, MAX_PROFILE_SLOPE_DEG),
    "length": (0.5, 10_000.0),
    "at": (0.0, 10_000.0),
    "height": (0.0, 100.0),
    "depth": (0.0, 100.0),
    "total": (0.0, 20_000.0),
}


def is_shape(text: str) -> bool:
    """True when ``text`` names a shape (``NAME`` or ``NAME:...``) rather than a file."""
    return text.split(":", 1)[0].strip().lower() in SHAPES


def shape_text_help() -> str:
    """The shapes and their parameters, for help texts."""
    return "; ".join(f"{name}:{','.join(s.keys)}" for name, s in SHAPES.items())


def _parse_shape(text: str, slope_deg: float) -> tuple[str, dict[str, float]]:
    name, colon, rest = text.partition(":")
    name = name.strip().lower()
    shape = SHAPES[name]
    values: dict[str, float] = {}
    for item in (r.strip() for r in rest.split(",")) if colon else ():
        if not item:
            # "knoll:height=1,,length=5" or "knoll:": an empty item is a typo, not a default
            raise ParameterError(
                "terrain",
                f"{name}: has an empty item in {text!r} (write {name} or "
                f"{name}:key=value,key=value with no empty item)",
            )
        key, eq, value = item.partition("=")
        key = key.strip().lower()
        if not eq and name == "constant" and not values:
            key, value = "slope", item
        if key not in shape.keys:
            raise ParameterError(
                "terrain", f"{name} takes {', '.join(shape.keys)}, got {item!r} in {text!r}"
            )
        if key in values:
            raise ParameterError("terrain", f"{name}: gives {key} twice in {text!r}")
        try:
            x = float(value)
        except ValueError:
            raise ParameterError(
                "terrain", f"{name}: {key} must be a number, got {value.strip()!r}"
            ) from None
        low, high = _RANGES[key]
        if not (math.isfinite(x) and low <= x <= high):
            raise ParameterError(
                "terrain", f"{name}: {key} must be in [{low:g}, {high:g}], got {value.strip()}"
            )
        values[key] = x
    defaults = {**SHAPE_DEFAULTS, "slope": slope_deg, "from": slope_deg, "to": slope_deg}
    out = {k: values.get(k, defaults[k]) for k in shape.keys}
    if out["total"] == 0.0:
        out["total"] = out.get("at", 0.0) + out.get("length", 0.0) + DEFAULT_RUNOUT_M
    if "at" in out:
        # A gradient's ramp runs over [at, at + length], a bump over at ± length/2.
        reach, words = (1.0, "at + length") if name == "gradient" else (0.5, "at + length/2")
        end = out["at"] + reach * out["length"]
        if end > out["total"]:
            raise ParameterError(
                "terrain",
                f"{name}: total must be at least the feature's end, {words} = {end:g} m, "
                f"got {out['total']:g}",
            )
    return name, out


@functools.lru_cache(maxsize=64)
def shape_profile(text: str, slope_deg: float) -> TerrainProfile:
    """The profile of a named shape (see the module docstring).

    Parameters
    ----------
    text : str
        ``NAME[:key=value,...]``, e.g. ``knoll:height=2,length=8``.
    slope_deg : float
        The run's slope α [deg], the default of ``slope`` and ``from``/``to``.

    Raises
    ------
    ParameterError
        Naming ``terrain``, the shape's parameter and its range.
    """
    if not is_shape(text):
        raise ParameterError(
            "terrain", f"must be a file or one of {', '.join(SHAPES)}, got {text!r}"
        )
    if not (isinstance(slope_deg, (int, float)) and abs(slope_deg) < 90.0):
        raise ParameterError(  # named as the model's slope, so that front ends name --slope
            "slope_deg", f"must be in (-90, 90) [deg], got {slope_deg}"
        )
    name, values = _parse_shape(text, slope_deg)
    total = values["total"]
    x = np.linspace(0.0, total, int(total / SHAPE_SAMPLING_M) + 1)
    shape = SHAPES[name]
    feature = shape.feature(values)
    plane = values[shape.plane]
    if not abs(plane) < MAX_PROFILE_SLOPE_DEG:  # its default is the run's slope
        raise ParameterError(
            "terrain",
            f"{name}: {shape.plane} (default: the run's slope) must be in "
            f"(-{MAX_PROFILE_SLOPE_DEG:g}, {MAX_PROFILE_SLOPE_DEG:g}) [deg], got {plane:g}",
        )
    return TerrainProfile(
        tuple(x), tuple(feature(x, 0)), name=text, smoothing=0.0, plane_deg=plane, feature=feature
    )
