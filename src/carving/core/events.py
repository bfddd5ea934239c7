"""Terminal events of a turn as margins that must stay non-negative.

Each margin is a smooth function of (β, u) that is positive while the turn can
go on and changes sign where it must end.  The integrator locates a sign change
by root-finding on the dense output of the step in which it happens.

The codes below are the compiled core's termination codes; the model layer maps
them to the :class:`carving.model.reasons.Termination` enumeration.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.closure import lower_margin, upper_margin
from carving.core.jit import formula
from carving.core.system import (
    P_G_MAX,
    P_PHYSICAL,
    P_R_MIN,
    P_SHEAR,
    P_TAN_PHI_MAX,
    P_TERRAIN,
    P_U_STOP,
    local_closure,
    local_coefficients,
    radius_times_g,
)
from carving.core.terrain import terrain_left, terrain_normal

# Termination codes.  The margins use the same numbers as indices (minus one).
COMPLETED = 0
LOWER_SPEED_LIMIT = 1
NO_BALANCE = 2
STOPPED = 3
INCLINATION_LIMIT = 4
G_FORCE_LIMIT = 5
SKI_BENDING_LIMIT = 6
SNOW_SHEAR_LIMIT = 7
AIRBORNE = 8  #: the normal acceleration fell to zero: the skier left the snow
END_OF_TERRAIN = 9  #: the turn reached the end of the terrain profile
STEP_LIMIT = 10  #: the solver gave up: too many steps
STEP_UNDERFLOW = 11  #: the solver gave up: the step size fell below resolution

N_MARGINS = 9  #: margins 0..8 end a turn with code margin + 1

#: A turn cannot start with a balance margin at or below this: on the upper limit the
#: turn radius is zero (R ≈ sqrt(margin)) and the g-force unbounded.
BALANCE_MARGIN_MIN = 1e-12


@formula
def margins(beta: float, u: float, p: np.ndarray, out: np.ndarray) -> None:
    """Evaluate every margin at (β, u) at the start of a turn into ``out``; see
    :func:`margins_local`."""
    margins_local(math.cos(beta), math.sin(beta), u, 0.0, p, out)


@formula
def margins_cos(cos_beta: float, u: float, p: np.ndarray, out: np.ndarray) -> None:
    """:func:`margins` given ``cos β`` of a β in [0, π]."""
    margins_local(cos_beta, math.sqrt(max(1.0 - cos_beta * cos_beta, 0.0)), u, 0.0, p, out)


@formula
def margins_local(
    cb: float, sb: float, u: float, y_fall: float, p: np.ndarray, out: np.ndarray
) -> None:
    """Evaluate every margin into ``out`` (length :data:`N_MARGINS`) at a point of a turn:
    cos β ``cb``, sin β ``sb``, squared speed ``u`` and the turn's own distance down the
    fall line ``y_fall`` [R_sc] (see :func:`carving.core.system.local_coefficients`).

    Disabled limits give the constant 1.0.  The margins, in code order:

    1. lower speed limit ``a' + b'`` (physical policy only; eq. s3);
    2. balance ``1 − a'² + min(b', 0)²`` (upper speed limit; eqs. cc1d, b-dissapear);
    3. stop ``v² − v_stop²``;
    4. inclination ``tan Φ_max · R − |R tan Φ|``;
    5. g-force ``g_max · R − cos α · R/cos Φ`` (g = cos α / cos Φ, eq. g-force; cos α is
       the local ``normal`` where the slope varies);
    6. ski bending ``R − R_min``;
    7. snow shear ``C R sqrt(1 − R²) − (R tan Φ)²`` (tan²Φ ≤ C tan Ψ, eq. Phi-cond
       generalised to an angulated skier; see :mod:`carving.analysis.inclination_limits`).
    8. airborne: the normal acceleration n ≥ 0 [g] on a terrain profile
       (:func:`carving.core.terrain.terrain_normal`; docs/terrain.md);
    9. end of terrain: the distance left to the end of the profile [R_sc].

    Each is multiplied by R where needed so that it stays finite as R → 0.  Called
    from Python, this runs as plain Python (see :func:`carving.core.jit.formula`).
    """
    ap, bp, _a, _b, _drive, _normal = local_coefficients(cb, sb, u, y_fall, p)
    out[0] = lower_margin(ap, bp) if p[P_PHYSICAL] != 0.0 else 1.0
    out[1] = upper_margin(ap, bp)
    out[2] = u - p[P_U_STOP]
    if p[P_TERRAIN] != 0.0:
        out[7] = terrain_normal(sb, u, y_fall, p)
        out[8] = terrain_left(y_fall, p)
    else:
        out[7] = out[8] = 1.0
    tmax = p[P_TAN_PHI_MAX]
    gmax = p[P_G_MAX]
    rmin = p[P_R_MIN]
    c = p[P_SHEAR]
    if not (tmax < math.inf or gmax < math.inf or rmin > 0.0 or c < math.inf):
        # No limit on the closure is set (the usual case): skip the turn radius, which
        # costs two square roots, and set the disabled margins to their constant.
        out[3] = out[4] = out[5] = out[6] = 1.0
        return
    R, rtphi, r_over_cos, _drive, normal = local_closure(cb, sb, u, y_fall, p)
    out[3] = tmax * R - abs(rtphi) if tmax < math.inf else 1.0
    out[4] = gmax * R - radius_times_g(r_over_cos, normal) if gmax < math.inf else 1.0
    out[5] = R - rmin if rmin > 0.0 else 1.0
    if c < math.inf:
        out[6] = c * R * math.sqrt(max(1.0 - R * R, 0.0)) - rtphi * rtphi
    else:
        out[6] = 1.0
