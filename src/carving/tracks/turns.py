"""Turns of a measured run: split at the edge changes and summarised like simulated turns.

An edge change is where the curvature of the path on the slope changes sign
(:mod:`carving.tracks.kinematics`).  Noise makes the curvature of a nearly straight
transition flicker about zero, so the split uses

* hysteresis: a new turn begins only once the curvature of the other sign exceeds
  ``hysteresis_per_m`` (default 1/500 m⁻¹, a radius of 500 m); the boundary is put at the
  last zero crossing before that;
* a shortest turn: a turn shorter than ``min_turn_s`` (default 0.6 s) is merged into its
  neighbours (a blip of the other sign disappears; a short piece at an end of the track
  joins the next turn).

Each turn is summarised by :class:`MeasuredTurn` with the model's quantities: the traverse
angle β (from the horizontal towards the fall line, growing through every turn, as in the
paper), speeds, R min, g-force, and the inclination Φ the balance implies, eq. turn-phi:
``tan Φ = a ξ + b`` with ``a ξ = v²/(g R cos α)`` and ``b = −cos β tan α``
(:func:`carving.core.closure.effective_coefficients`), and the g-force it implies,
``cos α / cos Φ`` (eq. g-force, :func:`carving.core.system.radius_times_g`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from carving.core.closure import effective_coefficients
from carving.core.system import radius_times_g
from carving.model.errors import check_range
from carving.model.parameters import KMH_PER_MS
from carving.tracks.errors import TrackError
from carving.tracks.kinematics import Kinematics
from carving.tracks.slope import SlopePlane

#: Default hysteresis of the edge change [1/m].
DEFAULT_HYSTERESIS_PER_M = 1.0 / 500.0
#: Default shortest turn [s].
DEFAULT_MIN_TURN_S = 0.6


@dataclass(frozen=True)
class Segmentation:
    """Where the turns are: ``bounds[i]`` to ``bounds[i + 1]`` (sample indices, end exclusive)
    and each turn's direction (+1 left, −1 right)."""

    bounds: tuple[int, ...]
    signs: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.signs)

    def spans(self) -> Iterator[tuple[int, int, int]]:
        """(first sample, end sample, sign) of each turn."""
        for (a, b), s in zip(itertools.pairwise(self.bounds), self.signs, strict=True):
            yield a, b, s


def _boundaries(curvature: np.ndarray, threshold: float) -> list[int]:
    """Indices where a turn of the other sign starts (hysteresis on the curvature)."""
    sign = np.sign(curvature)
    strong = np.flatnonzero(np.abs(curvature) > threshold)
    if strong.size == 0:
        return []
    state = sign[strong[0]]
    out: list[int] = []
    last_same = int(strong[0])
    for i in range(int(strong[0]), curvature.size):
        if sign[i] == state:
            last_same = i
        elif -state * curvature[i] > threshold:
            out.append(last_same + 1)
            state = -state
            last_same = i
    return out


def segment(
    kin: Kinematics,
    hysteresis_per_m: float = DEFAULT_HYSTERESIS_PER_M,
    min_turn_s: float = DEFAULT_MIN_TURN_S,
    name: str = "track",
) -> Segmentation:
    """Split the track into turns at the edge changes (see the module)."""
    h = check_range("hysteresis_per_m", hysteresis_per_m, 0.0, 1.0, unit="1/m")
    shortest = check_range("min_turn_s", min_turn_s, 0.0, 60.0, unit="s")
    n = len(kin)
    cuts = [0, *_boundaries(kin.curvature, h), n]
    for _ in range(len(cuts)):  # each pass removes at least one boundary
        # a turn lasts until the next one starts (as in the summaries)
        durations = [kin.t[min(b, n - 1)] - kin.t[a] for a, b in itertools.pairwise(cuts)]
        k = int(np.argmin(durations))
        if len(durations) == 1 or durations[k] >= shortest:
            break
        if k == 0:
            del cuts[1]
        elif k == len(durations) - 1:
            del cuts[-2]
        else:
            del cuts[k : k + 2]
    signs = [int(np.sign(np.sum(kin.curvature[a:b])) or 1) for a, b in itertools.pairwise(cuts)]
    # neighbours of one sign (left by merging) are one turn
    merged_cuts, merged_signs = [cuts[0]], list[int]()
    for s, b in zip(signs, cuts[1:], strict=True):
        if merged_signs and merged_signs[-1] == s:
            merged_cuts[-1] = b
        else:
            merged_signs.append(s)
            merged_cuts.append(b)
    if len(merged_signs) < 2:
        raise TrackError(
            name,
            "has no turns: the curvature of the path never changes sign (an edge change) "
            f"beyond the hysteresis of {h:g} 1/m for at least {shortest:g} s",
            options=("hysteresis_per_m", "min_turn_s"),
        )
    return Segmentation(tuple(merged_cuts), tuple(merged_signs))


def traverse_angle(heading: np.ndarray, sign: int) -> np.ndarray:
    """β [rad] of one turn from the heading θ: θ in a left turn, π − θ in a right one,
    shifted by whole turns so that its middle lies in (0, π)."""
    beta = heading if sign > 0 else math.pi - heading
    mid = beta[beta.size // 2]
    return beta - 2.0 * math.pi * math.floor(mid / (2.0 * math.pi))


def implied_inclination(
    speed: np.ndarray,
    curvature: np.ndarray,
    beta: np.ndarray,
    slope_deg: np.ndarray,
    gravity: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Φ [rad] the balance implies (eq. turn-phi) and its g-force cos α / cos Φ [g]
    (eq. g-force), from the measured v [m/s], κ [1/m], β [rad] and α [deg]."""
    alpha = np.radians(slope_deg)
    u = speed**2 / (gravity * np.cos(alpha))  # a in units of a sidecut radius of 1 m
    a, b = effective_coefficients(u, np.cos(beta), np.tan(alpha), 1.0, 0.0, 0.0)
    tan_phi = a * np.abs(curvature) + b
    g = radius_times_g(np.sqrt(1.0 + tan_phi**2), np.cos(alpha))
    return np.arctan(tan_phi), np.asarray(g)


@dataclass(frozen=True)
class MeasuredTurn:
    """Summary of one measured turn (dimensional: m, s, km/h, deg, g).

    ``complete`` is False for the first and last turns, which the track's ends may cut.
    ``v_mean_kmh`` and ``g_mean`` are time averages.  ``phi_max_deg`` is the inclination
    the balance implies (eq. turn-phi); ``slope_deg`` the slope of the plane fitted to the
    turn alone (the local slope).
    """

    index: int
    direction: str
    complete: bool
    start_s: float
    end_s: float
    duration_s: float
    v_start_kmh: float
    v_end_kmh: float
    v_mean_kmh: float
    v_max_kmh: float
    R_min_m: float
    beta_start_deg: float
    beta_end_deg: float
    g_max: float
    g_mean: float
    phi_max_deg: float
    slope_deg: float
    path_length_m: float
    drop_m: float

    def as_dict(self) -> dict[str, object]:
        """The summary as a mapping (its field names)."""
        return dict(self.__dict__)


def local_slope(kin: Kinematics, sl: slice, slope: SlopePlane) -> float:
    """Slope [deg] of the plane fitted to one turn's points alone (the local slope; NaN if
    the turn's points are too few or on a line)."""
    x, y, z = kin.x[sl], kin.y[sl], kin.z[sl]
    design = np.column_stack([np.ones_like(x), x, y])
    if x.size < 4 or np.linalg.matrix_rank(design - design.mean(axis=0), tol=1e-3) < 2:
        return math.nan
    _c, gx, gy = np.linalg.lstsq(design, z, rcond=None)[0]
    # the turn's plane z = c + gx x + gy y has the normal (−gx, −gy, 1) in the slope frame
    normal = -float(gx) * slope.e_x - float(gy) * slope.e_y + slope.normal
    return math.degrees(math.acos(min(1.0, normal[2] / float(np.linalg.norm(normal)))))


def summarise(kin: Kinematics, seg: Segmentation, slope: SlopePlane) -> tuple[MeasuredTurn, ...]:
    """The summary of every turn of a segmented track.

    A turn holds the samples ``a:b`` (its statistics: means, extremes) and ends at the
    sample ``b`` where the next turn starts (the last turn at the last sample): its end
    time, end speed, end β, path length and drop are all taken there, so that one turn's
    end is the next one's start and the turns' lengths and drops add up to the track's.
    """
    turns = []
    last = len(seg) - 1
    n = len(kin)
    for i, (a, b, sign) in enumerate(seg.spans()):
        sl = slice(a, b)
        end = min(b, n - 1)
        beta = traverse_angle(kin.heading[a : end + 1], sign)  # to the end sample
        phi, _g = implied_inclination(
            kin.speed[sl], kin.curvature[sl], beta[: b - a], kin.slope_deg[sl], kin.gravity
        )
        v = kin.speed[sl] * KMH_PER_MS
        turns.append(
            MeasuredTurn(
                index=i + 1,
                direction="left" if sign > 0 else "right",
                complete=0 < i < last,
                start_s=float(kin.t[a]),
                end_s=float(kin.t[end]),
                duration_s=float(kin.t[end] - kin.t[a]),
                v_start_kmh=float(v[0]),
                v_end_kmh=float(kin.speed[end] * KMH_PER_MS),
                v_mean_kmh=float(np.mean(v)),
                v_max_kmh=float(np.max(v)),
                R_min_m=float(1.0 / np.max(np.abs(kin.curvature[sl]))),
                beta_start_deg=math.degrees(float(beta[0])),
                beta_end_deg=math.degrees(float(beta[-1])),
                g_max=float(np.max(kin.g_force[sl])),
                g_mean=float(np.mean(kin.g_force[sl])),
                phi_max_deg=math.degrees(float(np.max(phi))),
                slope_deg=local_slope(kin, sl, slope),
                path_length_m=float(kin.path_length[end] - kin.path_length[a]),
                drop_m=_drop(kin, a, end, slope),
            )
        )
    return tuple(turns)


def _drop(kin: Kinematics, start: int, end: int, slope: SlopePlane) -> float:
    """Height lost [m] from sample ``start`` to sample ``end``."""
    first = np.array([kin.x[start], kin.y[start], kin.z[start]])
    last = np.array([kin.x[end], kin.y[end], kin.z[end]])
    m = np.vstack([slope.e_x, slope.e_y, slope.normal])
    return float((first @ m)[2] - (last @ m)[2])
