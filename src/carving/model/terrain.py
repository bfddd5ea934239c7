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
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from carving.model.errors import ParameterError

#: Steepest slope a profile may have anywhere [deg] (a skiable slope; the closure divides
#: by cos α).
MAX_PROFILE_SLOPE_DEG = 75.0
#: Grid step of α(s) handed to the core [m] (the cubic Hermite error is ~ h⁴ α'''' / 384).
CORE_STEP_M = 0.1
#: Most grid nodes of α(s) (bounds the work and the parameter vector).
MAX_CORE_NODES = 200_001
#: Horizontal sampling of a named shape before its spline [m].
SHAPE_SAMPLING_M = 0.05
#: Least number of points of a profile.
MIN_POINTS = 4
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
    """

    distance: tuple[float, ...]
    elevation: tuple[float, ...]
    name: str = "profile"
    smoothing: float | None = 0.0
    plane_deg: float = 0.0

    def __post_init__(self) -> None:
        d = np.asarray(self.distance, dtype=float)
        z = np.asarray(self.elevation, dtype=float)
        if d.ndim != 1 or d.shape != z.shape:
            raise ParameterError("terrain", "needs as many distances as elevations")
        if not MIN_POINTS <= d.size <= MAX_POINTS:
            raise ParameterError(
                "terrain", f"needs {MIN_POINTS} to {MAX_POINTS} points, got {d.size}"
            )
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(z))):
            raise ParameterError("terrain", "distances and elevations must be finite")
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
        )

    @property
    def length(self) -> float:
        """Arc length of the profile [m]."""
        return float(self.curve.s[-1])

    def at(self, s: np.ndarray | float) -> ProfilePoint:
        """The profile at arc length ``s`` [m] from its start (linear between grid nodes
        of the curve, which are 0.1 m apart)."""
        c = self.curve
        s = np.clip(np.asarray(s, dtype=float), 0.0, c.s[-1])
        return ProfilePoint(
            np.interp(s, c.s, c.horizontal),
            np.interp(s, c.s, c.elevation),
            np.degrees(np.interp(s, c.s, c.alpha)),
            -np.interp(s, c.s, c.dalpha),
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
        return CubicSpline(d, z, bc_type="not-a-knot")  # type: ignore[no-any-return]
    return make_smoothing_spline(d, z, lam=smoothing)  # type: ignore[no-any-return]


def _curve(
    d: np.ndarray, z: np.ndarray, smoothing: float | None, plane: float
) -> ProfileCurve:
    """Smooth, reparametrise by arc length and sample on a uniform grid of ``s``; the
    elevation is ``z`` above the plane of gradient ``plane`` (tan of its slope)."""
    from scipy.interpolate import CubicHermiteSpline

    feature = _spline(d, z, smoothing)

    def spl(x: np.ndarray, nu: int = 0) -> np.ndarray:
        plane_part = -plane * (x - d[0]) if nu == 0 else (-plane if nu == 1 else 0.0)
        return feature(x, nu) + plane_part  # type: ignore[no-any-return]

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
    n = min(int(math.ceil(length / CORE_STEP_M)) + 1, MAX_CORE_NODES)
    s = np.linspace(0.0, length, n)
    x = np.clip(x_of_s(s), d[0], d[-1])
    z1, z2 = spl(x, 1), spl(x, 2)
    alpha = np.arctan(-z1)
    # dα/ds = dα/dX · dX/ds = −z''/(1 + z'²) · cos α = −z'' cos³α.
    dalpha = -z2 * np.cos(alpha) ** 3
    return ProfileCurve(s, x, spl(x), alpha, dalpha)


# --- named shapes ---------------------------------------------------------------------------
def _smootherstep(t: np.ndarray) -> np.ndarray:
    """6t⁵ − 15t⁴ + 10t³ on [0, 1] (C² at both ends), 0 before and 1 after."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def _bump(x: np.ndarray, centre: float, length: float) -> np.ndarray:
    """(1 − τ²)³ with τ = 2(x − centre)/length on |τ| ≤ 1, else 0: a C² bump of height 1."""
    tau = np.clip(2.0 * (x - centre) / length, -1.0, 1.0)
    return (1.0 - tau * tau) ** 3


class _Shape(NamedTuple):
    keys: tuple[str, ...]
    elevation: Callable[[np.ndarray, Mapping[str, float]], np.ndarray]


def _gradient(x: np.ndarray, v: Mapping[str, float]) -> np.ndarray:
    """z above the plane of α₁ of a slope whose gradient tan α changes smoothly from
    tan α₁ to tan α₂."""
    t1, t2 = math.tan(math.radians(v["from"])), math.tan(math.radians(v["to"]))
    length, at = v["length"], v["at"]
    tau = np.clip((x - at) / length, 0.0, 1.0)
    # ∫₀^τ smootherstep = τ⁶ − 3τ⁵ + 5τ⁴/2, then a straight continuation past the end.
    ramp = length * tau**4 * (tau * (tau - 3.0) + 2.5) + np.maximum(x - at - length, 0.0)
    return -(t2 - t1) * ramp  # above the plane of slope α₁


def _knoll(x: np.ndarray, v: Mapping[str, float], sign: float) -> np.ndarray:
    """A bump (sign +1) or dip (−1) above the plane of the shape's ``slope``."""
    size = v["height"] if sign > 0.0 else v["depth"]
    return sign * size * _bump(x, v["at"], v["length"])


SHAPES: dict[str, _Shape] = {
    "constant": _Shape(("slope", "total"), lambda x, v: np.zeros_like(x)),
    "gradient": _Shape(("from", "to", "length", "at", "total"), _gradient),
    "knoll": _Shape(
        ("height", "length", "at", "slope", "total"), lambda x, v: _knoll(x, v, 1.0)
    ),
    "compression": _Shape(
        ("depth", "length", "at", "slope", "total"), lambda x, v: _knoll(x, v, -1.0)
    ),
}

#: Defaults of the shapes' parameters (``slope`` and ``from`` default to the run's slope).
SHAPE_DEFAULTS: dict[str, float] = {
    "length": 30.0,
    "at": 40.0,
    "height": 1.5,
    "depth": 1.5,
    "total": 0.0,  # 0: at + length + 150 m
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
    name, _, rest = text.partition(":")
    name = name.strip().lower()
    shape = SHAPES[name]
    values: dict[str, float] = {}
    for item in filter(None, (r.strip() for r in rest.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip().lower()
        if not eq and name == "constant" and not values:
            key, value = "slope", item
        if key not in shape.keys:
            raise ParameterError(
                "terrain", f"{name} takes {', '.join(shape.keys)}, got {item!r} in {text!r}"
            )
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
        out["total"] = out.get("at", 0.0) + out.get("length", 0.0) + 150.0
    if "at" in out and out["at"] + 0.5 * out.get("length", 0.0) > out["total"]:
        raise ParameterError("terrain", f"{name}: the feature must end before total = {out['total']:g} m")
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
    name, values = _parse_shape(text, slope_deg)
    total = values["total"]
    x = np.linspace(0.0, total, int(total / SHAPE_SAMPLING_M) + 1)
    z = SHAPES[name].elevation(x, values)
    plane = values["from"] if name == "gradient" else values["slope"]
    return TerrainProfile(tuple(x), tuple(z), name=text, smoothing=0.0, plane_deg=plane)
