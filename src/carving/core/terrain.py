"""A slope whose steepness varies down the fall line, evaluated inside the compiled core.

The surface is a cylinder uniform across the slope (developable), so a turn lives on the
unrolled surface: ``s`` is the arc length down the profile and ``x`` the distance across
it, both in units of the sidecut radius R_sc; the state's ``y`` is ``s`` minus where the
turn starts on the profile.  With the profile's slope angle α(s) and its curvature
``κ(s) = −dα/ds`` (positive in a compression, where the slope flattens and the snow presses
the skier harder; negative over a crest), the acceleration pressing the skier into the snow
is, in units of g (docs/terrain.md derives it)::

    n = cos α(s) + κ u cos α_ref sin²β            (u = v² [V_sc²], κ [1/R_sc])

and the closure ``tan Φ = a ξ + b`` and the speed equation take::

    a = u cos α_ref / n,   b = −cos β sin α(s) / n,   drive = sin α(s) / cos α_ref

(the plane: ``n = cos α``, ``a = u``, ``b = −cos β tan α``, ``drive = tan α``).  The speed
scale is ``V_sc = sqrt(g R_sc cos α_ref)`` with α_ref the run's slope α (``P_COS_ALPHA``).

Layout of the terrain block of the parameter vector, from ``k = p[P_TERRAIN]``::

    p[k + 0]             where the turn starts on the profile, s_0 [R_sc]
    p[k + 1]             length of the profile L [R_sc] (it starts at s = 0)
    p[k + 2]             grid step h [R_sc] of the nodes s_i = i h
    p[k + 3]             number of nodes N
    p[k + 4 + i]         α(s_i) [rad]
    p[k + 4 + N + i]     dα/ds(s_i) [rad/R_sc]

Between nodes α is the cubic Hermite interpolant of those values and slopes, so α is C¹
and κ continuous; a uniform grid gives the interval by one division.  Beyond the ends the
profile is held at its end values (a continuous extension for a step straddling an end:
the end-of-terrain margin stops every turn there).
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.jit import formula

T_START = 0  #: offset of the turn's start on the profile s_0 [R_sc]
T_LENGTH = 1  #: length of the profile [R_sc]
T_STEP = 2  #: grid step [R_sc]
T_NODES = 3  #: number of nodes
T_ARRAYS = 4  #: where the arrays of α and dα/ds start
#: Least normal acceleration [g] the closure divides by.  At and beyond take-off (n ≤ 0)
#: the closure is continued with this value so that a step straddling the take-off stays
#: finite; the airborne margin itself uses the unclamped n.
NORMAL_FLOOR = 1e-9
# Indices of carving.core.system's parameter vector this module reads (system imports this
# module, so they are repeated here; tests/test_terrain_core.py checks they agree).
_P_COS_ALPHA = 1  #: cos α_ref, the slope of the scales
_P_TERRAIN = 14  #: where the terrain block starts


@formula
def slope_at(s: float, p: np.ndarray) -> tuple[float, float]:
    """``(α, dα/ds)`` of the profile at arc length ``s`` [R_sc] from its start."""
    k = int(p[_P_TERRAIN])
    length = p[k + T_LENGTH]
    h = p[k + T_STEP]
    n = int(p[k + T_NODES])
    s = min(max(s, 0.0), length)
    i = min(int(s / h), n - 2)
    t = s / h - i
    base = k + T_ARRAYS
    a0 = p[base + i]
    a1 = p[base + i + 1]
    d0 = p[base + n + i] * h
    d1 = p[base + n + i + 1] * h
    t2 = t * t
    t3 = t2 * t
    alpha = (
        (2.0 * t3 - 3.0 * t2 + 1.0) * a0
        + (t3 - 2.0 * t2 + t) * d0
        + (-2.0 * t3 + 3.0 * t2) * a1
        + (t3 - t2) * d1
    )
    dalpha = (
        (6.0 * t2 - 6.0 * t) * a0
        + (3.0 * t2 - 4.0 * t + 1.0) * d0
        + (-6.0 * t2 + 6.0 * t) * a1
        + (3.0 * t2 - 2.0 * t) * d1
    ) / h
    return alpha, dalpha


@formula
def terrain_normal(sb: float, u: float, y_fall: float, p: np.ndarray) -> float:
    """The normal acceleration ``n = cos α + κ u cos α_ref sin²β`` [g] (unclamped) at the
    turn's own distance ``y_fall`` [R_sc] down the fall line; see the module docstring."""
    k = int(p[_P_TERRAIN])
    alpha, dalpha = slope_at(p[k + T_START] + y_fall, p)
    return math.cos(alpha) - dalpha * u * p[_P_COS_ALPHA] * sb * sb


@formula
def terrain_point(
    cb: float, sb: float, u: float, y_fall: float, p: np.ndarray
) -> tuple[float, float, float, float]:
    """``(a, tan_eff, drive, normal)`` of the closure on the profile: ``a = u cos α_ref/n``,
    ``tan_eff = sin α / n`` (so that ``b = −cos β tan_eff``), ``drive = sin α / cos α_ref``
    and the normal acceleration n [g] (at least :data:`NORMAL_FLOOR`)."""
    k = int(p[_P_TERRAIN])
    alpha, dalpha = slope_at(p[k + T_START] + y_fall, p)
    c_ref = p[_P_COS_ALPHA]
    n = max(math.cos(alpha) - dalpha * u * c_ref * sb * sb, NORMAL_FLOOR)
    sa = math.sin(alpha)
    return u * c_ref / n, sa / n, sa / c_ref, n


@formula
def terrain_left(y_fall: float, p: np.ndarray) -> float:
    """Distance [R_sc] left to the end of the profile at the turn's own ``y_fall``."""
    k = int(p[_P_TERRAIN])
    return p[k + T_LENGTH] - (p[k + T_START] + y_fall)
