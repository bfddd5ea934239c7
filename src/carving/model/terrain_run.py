"""What a run over a terrain profile reports besides its turns: the local slope at each
turn's extrema, the take-off of a skier who left the snow and, optionally, the landing."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from carving.model.parameters import Scales
from carving.model.reasons import Termination
from carving.model.results import Turn
from carving.model.setup import RunSetup
from carving.model.terrain import TerrainProfile


@dataclass(frozen=True)
class TurnSlopes:
    """The local slope angle α [deg] of the profile where a turn starts, ends and has its
    extrema (smallest R, largest Φ, largest g-force), and where it starts and ends on
    the profile (arc length s down the profile [m])."""

    slope_start_deg: float
    slope_end_deg: float
    slope_at_R_min_deg: float
    slope_at_phi_max_deg: float
    slope_at_g_max_deg: float
    s_start_m: float
    s_end_m: float

    def as_dict(self) -> dict[str, float]:
        """The slopes for files."""
        return asdict(self)


@dataclass(frozen=True)
class TakeOff:
    """Where and how the skier left the snow (the end of an ``airborne`` turn).

    Attributes
    ----------
    turn : int
        The turn that ended airborne (from 1).
    beta_deg : float
        Traverse angle β at take-off [deg] (the direction on the slope: 0 across, 90
        straight down the fall line).
    s_m, horizontal_m, elevation_m, across_m : float
        Arc length down the profile, horizontal distance, elevation and position across
        the slope [m].
    v, v_ms : float
        Speed [V_sc] and [m/s].
    along_ms, across_ms : float
        Velocity along the profile (v sin β) and across the slope [m/s].
    slope_deg : float
        Local slope angle α [deg].
    pitch_deg : float
        Angle of the velocity below the horizontal [deg].
    """

    turn: int
    beta_deg: float
    s_m: float
    horizontal_m: float
    elevation_m: float
    across_m: float
    v: float
    v_ms: float
    along_ms: float
    across_ms: float
    slope_deg: float
    pitch_deg: float

    def as_dict(self) -> dict[str, Any]:
        """The take-off for files."""
        return asdict(self)

    def velocity(self) -> tuple[float, float, float]:
        """Velocity (X, Y, Z) [m/s]: down the fall line, across, up."""
        a = math.radians(self.slope_deg)
        return (self.along_ms * math.cos(a), self.across_ms, -self.along_ms * math.sin(a))


@dataclass(frozen=True)
class Landing:
    """The end of the flight after a take-off (``--flight``).

    Attributes
    ----------
    landed : bool
        False when the flight passed the profile's end (the numbers are then there).
    time_s : float
        Time of flight [s].
    s_m, horizontal_m, elevation_m, across_m : float
        Where on the profile [m].
    speed_ms : float
        Speed at the landing [m/s].
    normal_speed_ms : float
        Speed normal to the snow at the landing, v_n [m/s].
    fall_height_m : float
        Equivalent fall height v_n² / (2 g) [m].
    slope_deg : float
        Local slope angle α at the landing [deg].
    """

    landed: bool
    time_s: float
    s_m: float
    horizontal_m: float
    elevation_m: float
    across_m: float
    speed_ms: float
    normal_speed_ms: float
    fall_height_m: float
    slope_deg: float
    #: The flight path, (arc length s of the profile below the skier, elevation) [m].
    path: tuple[tuple[float, float], ...] = field(default=(), repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The landing for files (without the path)."""
        d = asdict(self)
        del d["path"]
        return d


def turn_slopes(profile: TerrainProfile, turn: Turn, scales: Scales) -> TurnSlopes:
    """The local slopes of one turn (its position linear in β between its samples, which
    are dense)."""
    smp, sm = turn.samples, turn.summary
    s_m = np.asarray(smp.y) * scales.sidecut_radius
    beta = smp.beta_deg
    marks = (sm.beta_at_R_min_deg, sm.beta_at_phi_max_deg, sm.beta_at_g_max_deg)
    at_marks = np.interp(marks, beta, s_m) if beta.size > 1 else np.full(3, s_m[0])
    start, end, r_min, phi_max, g_max = profile.slope_deg_at(
        np.concatenate(([s_m[0], s_m[-1]], at_marks))
    )
    return TurnSlopes(
        slope_start_deg=float(start),
        slope_end_deg=float(end),
        slope_at_R_min_deg=float(r_min),
        slope_at_phi_max_deg=float(phi_max),
        slope_at_g_max_deg=float(g_max),
        s_start_m=float(s_m[0]),
        s_end_m=float(s_m[-1]),
    )


def geometric_term(
    profile: TerrainProfile, turn: Turn, scales: Scales, slope_ref_deg: float
) -> float:
    """The β-average of the gravity term ``sin β · sin α(s) / cos α_ref`` of eq. s5 over a
    turn on the profile, by Simpson's rule on the turn's samples (even in β); on a plane
    the summary's exact ``tan α (cos β₀ − cos β₁)/Δβ``."""
    smp = turn.samples
    n = smp.beta.size
    if n < 3 or smp.beta[-1] <= smp.beta[0]:
        return turn.summary.geometric_term
    alpha = np.radians(profile.slope_deg_at(np.asarray(smp.y) * scales.sidecut_radius))
    f = np.sin(smp.beta) * np.sin(alpha) / math.cos(math.radians(slope_ref_deg))
    if n % 2 == 0:  # Simpson needs an odd count: the last interval by the trapezoid rule
        return float((_simpson(f[:-1]) * (n - 2) + 0.5 * (f[-2] + f[-1])) / (n - 1))
    return _simpson(f)


def _simpson(f: np.ndarray) -> float:
    """Mean of f over evenly spaced points (an odd number of them) by Simpson's rule."""
    w = np.full(f.size, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    return float(w @ f / (3.0 * (f.size - 1)))


def take_off(profile: TerrainProfile, turn: Turn, scales: Scales) -> TakeOff:
    """The take-off at the end of an airborne ``turn``."""
    smp = turn.samples
    beta = float(smp.beta[-1])
    v = float(smp.v[-1])
    s = float(smp.y[-1]) * scales.sidecut_radius
    here = profile.at(s)
    alpha = math.radians(float(here.slope_deg))
    v_ms = scales.speed_ms(v)
    along = v_ms * math.sin(beta)
    # dx/dt = ∓ v cos β (upper sign: right turns; core/system.py).
    across = (-1.0 if turn.direction == "right" else 1.0) * v_ms * math.cos(beta)
    horizontal = math.hypot(along * math.cos(alpha), across)
    return TakeOff(
        turn=turn.index,
        beta_deg=math.degrees(beta),
        s_m=s,
        horizontal_m=float(here.horizontal),
        elevation_m=float(here.elevation),
        across_m=float(smp.x[-1]) * scales.sidecut_radius,
        v=v,
        v_ms=v_ms,
        along_ms=along,
        across_ms=across,
        slope_deg=float(here.slope_deg),
        pitch_deg=math.degrees(math.atan2(along * math.sin(alpha), horizontal)),
    )


def landing(profile: TerrainProfile, start: TakeOff, scales: Scales) -> Landing:
    """Follow the flight from ``start`` to the landing on the profile (core/flight.py)."""
    from scipy.interpolate import CubicSpline

    from carving.core.flight import FlightStart, fly

    c = profile.curve
    z_of_x = CubicSpline(c.horizontal, c.elevation)

    def surface(x: float) -> float:
        return float(z_of_x(min(max(x, c.horizontal[0]), c.horizontal[-1])))

    end = fly(
        FlightStart((start.horizontal_m, start.across_m, start.elevation_m), start.velocity()),
        surface,
        float(c.horizontal[-1]),
        scales.gravity,
        scales.drag_length,
    )
    x, y, z = end.position
    s = float(np.interp(x, c.horizontal, c.s))
    alpha = float(np.interp(x, c.horizontal, c.alpha))
    vx, vy, vz = end.velocity
    # Normal of the snow, out of it: (sin α, 0, cos α) in (X, Y, Z).
    v_n = max(-(vx * math.sin(alpha) + vz * math.cos(alpha)), 0.0)
    return Landing(
        landed=end.landed,
        time_s=end.time,
        s_m=s,
        horizontal_m=x,
        elevation_m=z,
        across_m=y,
        speed_ms=math.sqrt(vx * vx + vy * vy + vz * vz),
        normal_speed_ms=v_n,
        fall_height_m=v_n * v_n / (2.0 * scales.gravity),
        slope_deg=math.degrees(alpha),
        path=tuple(
            (float(np.interp(px, c.horizontal, c.s)), float(pz)) for px, _py, pz in end.path
        ),
    )


def terrain_outcome(
    setup: RunSetup, turns: list[Turn], scales: Scales | None
) -> tuple[list[Turn], TakeOff | None, Landing | None]:
    """The turns with their local slopes, the take-off and (with ``setup.flight``) the
    landing of a run over ``setup.terrain``."""
    profile = setup.terrain
    if profile is None or scales is None:
        return turns, None, None
    turns = [
        replace(
            t,
            slopes=turn_slopes(profile, t, scales),
            summary=replace(
                t.summary,
                geometric_term=geometric_term(profile, t, scales, setup.parameters.slope_deg),
            ),
        )
        for t in turns
    ]
    last = turns[-1]
    if last.reason is not Termination.AIRBORNE:
        return turns, None, None
    up = take_off(profile, last, scales)
    down = landing(profile, up, scales) if setup.flight else None
    return turns, up, down
