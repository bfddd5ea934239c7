"""The dimensionless system of a carving turn, with the traverse angle β as clock.

State (units: speed ``V_sc``, length ``R_sc``, time ``T_sc``)::

    y[0] = u = v²   squared speed
    y[1] = x        across the slope
    y[2] = y        down the fall line
    y[3] = t        time

Equations (paper, eqs. DVDB, DXDB, DYDB, dbdt), written for ``u = v²`` so that
the speed equation stays smooth down to ``v = 0``::

    du/dβ = 2 [ R sin β tan α − μ R/cos Φ − K u R ]
    dx/dβ = ∓ R cos β        (upper sign: right turns)
    dy/dβ =   R sin β
    dt/dβ =   R / v

with ``R/cos Φ = sqrt(R² + (u + bR)²)`` (eq. f-normal: the normal force is
``m g cos α / cos Φ``), finite even as ``R → 0``.  With ``μ = K = 0`` the
quantity ``u/2 − y tan α`` is a linear invariant, which every Runge–Kutta
method conserves to rounding.

Optional quadrature components ``y[4:]`` integrate the turn averages of the
summary (see the ``Q_*`` indices); they take no part in step-size control, so
that a run's trajectory does not depend on whether summaries are requested.

Parameters are passed to compiled code as one float64 vector; the ``P_*``
constants index it.  :func:`pack_parameters` builds it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np

from carving.core.closure import effective_coefficients, radius
from carving.core.jit import formula, inlined, jit
from carving.core.schedule import scheduled_balance
from carving.core.terrain import terrain_point

ArrayLike = float | np.ndarray

# --- parameter vector layout -----------------------------------------------------------------
P_TAN_ALPHA = 0  #: tan α
P_COS_ALPHA = 1  #: cos α
P_MU = 2  #: μ, coefficient of dynamic friction
P_K = 3  #: K = R_sc / L_g, dynamic sidecut parameter
P_ETA = 4  #: η, angulation ratio (1: stacked)
P_OFFSET = 5  #: A, angulation offset (0: stacked)
P_SIGN = 6  #: +1 for a right turn, −1 for a left turn (sign of −dx/dβ / (R cos β))
P_PHYSICAL = 7  #: 1 for the physical root policy (lower limit ends a turn), 0 for squared
P_TAN_PHI_MAX = 8  #: limit on |tan Φ| (inf: none)
P_G_MAX = 9  #: limit on the g-force (inf: none)
P_R_MIN = 10  #: limit on the turn radius from below, R ≥ R_min [R_sc] (0: none)
P_SHEAR = 11  #: snow-shear constant C of tan²Φ ≤ C tan Ψ (inf: none)
P_U_STOP = 12  #: squared speed below which the skier counts as stopped
P_LOAD = 13  #: λ, inside-ski loading term of tan Ψ = η tan Φ + A + λ sec Ψ (0: none)
#: Index in p where the arrays of a terrain profile start (0: a plane slope).  A vector with
#: a terrain or a balance schedule is longer than :data:`N_PARAMETERS`: the arrays follow.
P_TERRAIN = 14
#: Index in p where the table of a balance schedule starts (0: constant η and A).
P_SCHEDULE = 15
N_PARAMETERS = 16

# --- state layout ------------------------------------------------------------------------------
S_U = 0
S_X = 1
S_Y = 2
S_T = 3
N_STATE = 4  #: components under step-size control

# Quadratures (integrals over β of the turn, from the start of the turn).
Q_V = 4  #: ∫ v dβ
Q_XI = 5  #: ∫ 1/R dβ
Q_G = 6  #: ∫ g dβ
Q_FRICTION = 7  #: ∫ μ/cos Φ dβ
Q_DRAG = 8  #: ∫ K v² dβ
Q_PATH = 9  #: ∫ R dβ, the path length
Q_INV_V = 10  #: ∫ 1/v dβ = ∫ (1/R) dt
Q_G_TIME = 11  #: ∫ g R/v dβ = ∫ g dt
Q_GEOMETRIC_TIME = 12  #: ∫ sin β tan α dt
Q_FRICTION_TIME = 13  #: ∫ μ/cos Φ dt
Q_DRAG_TIME = 14  #: ∫ K v² dt
N_FULL = 15  #: state plus quadratures

#: Speed [V_sc] below which a turn ends as "stopped" (about 1 mm/s for slalom skis).
STOP_SPEED = 1.0e-4


def pack_parameters(
    tan_alpha: ArrayLike,
    mu: ArrayLike,
    K: ArrayLike,
    eta: ArrayLike = 1.0,
    offset: ArrayLike = 0.0,
    right_turn: bool = True,
    physical: bool = True,
    tan_phi_max: ArrayLike = math.inf,
    g_max: ArrayLike = math.inf,
    R_min: ArrayLike = 0.0,
    shear: ArrayLike = math.inf,
    load: ArrayLike = 0.0,
    terrain: np.ndarray | None = None,
) -> np.ndarray:
    """Build the parameter vector the compiled core reads (no validation here).

    Scalars give one vector of length :data:`N_PARAMETERS`; arrays broadcast
    together and give one row per element, shape ``(..., N_PARAMETERS)``.

    Parameters
    ----------
    tan_alpha : float or ndarray
        tan α of the slope angle α [-].
    mu : float or ndarray
        Coefficient of dynamic friction μ [-].
    K : float or ndarray
        Dynamic sidecut parameter K = R_sc/L_g [-].
    eta, offset : float or ndarray
        Balance law tan Ψ = η tan Φ + A [-].
    right_turn : bool
        Direction of the turn (sign of dx/dβ).
    physical : bool
        Root policy: True ends a turn at the lower speed limit.
    tan_phi_max, g_max, R_min, shear : float or ndarray
        Optional limits: |tan Φ| ≤ tan_phi_max, g-force ≤ g_max, R ≥ R_min [R_sc],
        tan²Φ ≤ shear · tan Ψ.  ``inf`` (or 0 for ``R_min``) disables a limit.
    load : float or ndarray
        Inside-ski loading term λ of the balance law (appendix LIS) [-].
    terrain : ndarray or None
        The terrain block (:mod:`carving.core.terrain`), appended after the parameters of
        a single vector; None: a plane slope.
    """
    values = (tan_alpha, mu, K, eta, offset, tan_phi_max, g_max, R_min, shear, load)
    if set(map(type, values)) == {float}:
        return _packed_run(cast("tuple[float, ...]", values), right_turn, physical, terrain)
    cols = tuple(np.asarray(c, dtype=float) for c in values)
    if any(c.ndim for c in cols):  # one vector of scalars (a run's) needs no broadcasting
        cols = tuple(np.broadcast_arrays(*cols))
    p = np.empty((*cols[0].shape, N_PARAMETERS))
    for slot, value in _slot_values(cols, right_turn, physical, np.sqrt):
        p[..., slot] = value
    if terrain is not None:
        p = np.concatenate((p, terrain))
        p[P_TERRAIN] = float(N_PARAMETERS)
    return p


def _slot_values(
    values: tuple[Any, ...], right_turn: bool, physical: bool, sqrt: Callable[[Any], Any]
) -> tuple[tuple[int, Any], ...]:
    """Each slot of the parameter vector with its value (floats or arrays alike), the
    one place that lays the vector out: ``P_TERRAIN`` and ``P_SCHEDULE`` are 0 (a plane,
    a constant law); ``sqrt`` is ``math.sqrt`` or ``np.sqrt`` (both correctly rounded)."""
    ta, mu, K, eta, offset, tmax, gmax, rmin, c, lam = values
    return (
        (P_TAN_ALPHA, ta),
        (P_COS_ALPHA, 1.0 / sqrt(1.0 + ta * ta)),
        (P_MU, mu),
        (P_K, K),
        (P_ETA, eta),
        (P_OFFSET, offset),
        (P_SIGN, 1.0 if right_turn else -1.0),
        (P_PHYSICAL, 1.0 if physical else 0.0),
        (P_TAN_PHI_MAX, tmax),
        (P_G_MAX, gmax),
        (P_R_MIN, rmin),
        (P_SHEAR, c),
        (P_U_STOP, STOP_SPEED * STOP_SPEED),
        (P_LOAD, lam),
        (P_TERRAIN, 0.0),
        (P_SCHEDULE, 0.0),
    )


def _packed_run(
    values: tuple[float, ...], right_turn: bool, physical: bool, terrain: np.ndarray | None
) -> np.ndarray:
    """:func:`pack_parameters` of one run (every value a float): the same doubles (the
    same correctly rounded square root) set in a list, which spares the ten array
    conversions of the general path (a RunSetup packs its vector, a sweep once a point)."""
    row = [0.0] * N_PARAMETERS
    for slot, value in _slot_values(values, right_turn, physical, math.sqrt):
        row[slot] = value
    if terrain is None:
        return np.array(row)
    row[P_TERRAIN] = float(N_PARAMETERS)
    return np.concatenate((row, terrain))


@formula
def coefficients(beta: float, u: float, p: np.ndarray) -> tuple[float, float, float]:
    """``(a', b', b)`` of the balance law at traverse angle β and squared speed u.

    ``b = −cos β tan α``; the law ``tan Ψ = η tan Φ + A + λ sec Ψ`` becomes
    ``sqrt(ξ² − 1) = a'ξ + b'`` with ``a' = η u + λ`` and ``b' = η b + A``
    (:func:`carving.core.closure.effective_coefficients`).
    """
    return coefficients_cos(math.cos(beta), u, p)


@formula
def coefficients_cos(cos_beta: float, u: float, p: np.ndarray) -> tuple[float, float, float]:
    """:func:`coefficients` given ``cos β``."""
    ap, bp = effective_coefficients(u, cos_beta, p[P_TAN_ALPHA], p[P_ETA], p[P_OFFSET], p[P_LOAD])
    return ap, bp, -cos_beta * p[P_TAN_ALPHA]


#: The ``general`` argument of :func:`local_coefficients`, :func:`local_closure` and
#: :func:`state_rates` that promises a plane slope with a constant balance law (``P_TERRAIN``
#: and ``P_SCHEDULE`` 0): compiled code specialised on it (``None`` has a type of its own)
#: leaves out the tests of those two slots, which then change nothing (the same bits), so
#: that the stages of two turns in lockstep (:func:`carving.core.dop853.step4x2`) are
#: straight-line code the processor can overlap.
PLANE = None


@formula
def local_coefficients(
    cb: float, sb: float, u: float, y_fall: float, p: np.ndarray, general: bool | None = True
) -> tuple[float, float, float, float, float, float]:
    """``(a', b', a, b, drive, normal)`` at a point of a turn: the closure's coefficients
    where the slope and the balance law may vary along the turn.

    ``cb``, ``sb`` are cos β and sin β, ``u`` the squared speed and ``y_fall`` the turn's
    own distance down the fall line [R_sc] (the state's ``y``).  ``a`` and ``b`` are the
    coefficients of ``tan Φ = a ξ + b``, ``drive`` the gravity term of the speed equation
    per ``sin β`` (tan α on a plane) and ``normal`` the acceleration pressing the skier
    into the snow [g] (cos α on a plane; the g-force is ``normal / cos Φ``).  On a plane
    slope with a constant balance law these are :func:`coefficients_cos` with
    ``a = u``, ``drive = tan α`` and ``normal = cos α``, bit for bit.
    """
    eta = p[P_ETA]
    offset = p[P_OFFSET]
    if general is not None and p[P_SCHEDULE] != 0.0:
        # Angulation that varies through the turn (carving.core.schedule).
        eta, offset = scheduled_balance(cb, sb, p, int(p[P_SCHEDULE]))
    a = u
    ta = p[P_TAN_ALPHA]
    drive = ta
    normal = p[P_COS_ALPHA]
    if general is not None and p[P_TERRAIN] != 0.0:
        # A profile varying down the fall line (carving.core.terrain, docs/terrain.md).
        a, ta, drive, normal = terrain_point(cb, sb, u, y_fall, p)
    ap, bp = effective_coefficients(a, cb, ta, eta, offset, p[P_LOAD])
    return ap, bp, a, -cb * ta, drive, normal


@formula
def local_closure(
    cb: float, sb: float, u: float, y_fall: float, p: np.ndarray, general: bool | None = True
) -> tuple[float, float, float, float, float]:
    """``(R, R tan Φ, R / cos Φ, drive, normal)`` at a point of a turn
    (see :func:`local_coefficients` and :func:`closure_cos`; ``general``: :data:`PLANE`)."""
    ap, bp, a, b, drive, normal = local_coefficients(cb, sb, u, y_fall, p, general)
    R = radius(ap, bp)
    rtphi = a + b * R
    return R, rtphi, math.sqrt(R * R + rtphi * rtphi), drive, normal


@formula
def closure_cos(cos_beta: float, u: float, p: np.ndarray) -> tuple[float, float, float, float]:
    """``(R, b, R tan Φ, R / cos Φ)`` given ``cos β`` and the squared speed u.

    ``R tan Φ = u + b R`` (eq. turn-phi times R) and ``R / cos Φ = sqrt(R² + (R tan Φ)²)``
    stay finite as ``R → 0``, where tan Φ and 1/cos Φ do not.
    """
    ap, bp, b = coefficients_cos(cos_beta, u, p)
    R = radius(ap, bp)
    rtphi = u + b * R
    return R, b, rtphi, math.sqrt(R * R + rtphi * rtphi)


@formula
def closure_at(beta: float, u: float, p: np.ndarray) -> tuple[float, float, float, float]:
    """``(R, b, R tan Φ, R / cos Φ)`` at traverse angle β and squared speed u."""
    return closure_cos(math.cos(beta), u, p)


@formula
def radius_times_g(r_over_cos: float, cos_alpha: float) -> float:
    """``R g = cos α · R / cos Φ`` [R_sc · g]: the g-force ``g = cos α / cos Φ`` (eq. g-force,
    the normal force ``m g cos α / cos Φ``) times R, finite as ``R → 0``.  Where the slope
    varies, ``cos α`` is the local ``normal`` of :func:`local_coefficients`."""
    return cos_alpha * r_over_cos


@formula
def g_force(R: float, r_over_cos: float, cos_alpha: float) -> float:
    """The g-force ``cos α / cos Φ`` [g] from R and ``R / cos Φ`` (R guarded away from 0)."""
    return radius_times_g(r_over_cos, cos_alpha) / max(R, 1e-300)


@jit
def rhs(beta: float, y: np.ndarray, p: np.ndarray, dy: np.ndarray) -> None:
    """Write dy/dβ of the system (and of the quadratures, if ``y`` has them) into ``dy``."""
    rhs_trig(math.cos(beta), math.sin(beta), y, p, dy)


@inlined
def state_rates(
    cb: float, sb: float, u: float, y_fall: float, p: np.ndarray, general: bool | None = True
) -> tuple[float, float, float, float, float, float, float, float, float, float]:
    """dβ-rates of the four controlled components at a point of a turn, with the parts the
    quadratures reuse: ``(du, dx, dy, dt, R, r_over_cos, friction, v, drive, normal)``
    (see :func:`local_closure`).

    The rates depend on the state only through u and the turn's own distance down the
    fall line ``y_fall``; this is the one home of the equations of motion (eqs. DVDB,
    DXDB, DYDB, dbdt), which :func:`rhs_trig` writes into an array and the four-component
    step of :mod:`carving.core.dop853` keeps in registers.  ``general``: see :data:`PLANE`.
    """
    R, _rtphi, r_over_cos, drive, normal = local_closure(cb, sb, u, y_fall, p, general)
    mu = p[P_MU]
    K = p[P_K]
    # The friction term is μ N / (m g cos α cos Φ) times R; on a plane N = m g cos α, the
    # ratio normal / cos α is 1.0 exactly and its division is left out (the same bits).
    friction = mu * r_over_cos
    if general is not None and p[P_TERRAIN] != 0.0:
        friction = friction * (normal / p[P_COS_ALPHA])
    du = 2.0 * (R * sb * drive - friction - K * u * R)
    dx = -p[P_SIGN] * R * cb
    dy = R * sb
    # Past the stop the speed is clamped so that a step straddling it stays finite.
    v = math.sqrt(max(u, 0.25 * p[P_U_STOP]))
    return du, dx, dy, R / v, R, r_over_cos, friction, v, drive, normal


@inlined
def rhs_trig(cb: float, sb: float, y: np.ndarray, p: np.ndarray, dy: np.ndarray) -> None:
    """:func:`rhs` given ``cos β`` and ``sin β`` (the integrator reuses them across stages)."""
    u = y[S_U]
    du, dx, dyf, dt, R, r_over_cos, friction, v, drive, normal = state_rates(cb, sb, u, y[S_Y], p)
    dy[S_U] = du
    dy[S_X] = dx
    dy[S_Y] = dyf
    dy[S_T] = dt
    if y.shape[0] > N_STATE:
        # R can reach zero at the upper speed limit; the guard keeps stage values finite
        # (the quadratures take no part in step control).
        K = p[P_K]
        Rg = max(R, 1e-300)
        xi = 1.0 / Rg
        rg = radius_times_g(r_over_cos, normal)
        dy[Q_V] = v
        dy[Q_XI] = xi
        dy[Q_G] = rg * xi
        dy[Q_FRICTION] = friction * xi
        dy[Q_DRAG] = K * u
        dy[Q_PATH] = R
        dy[Q_INV_V] = 1.0 / v
        dy[Q_G_TIME] = rg / v
        dy[Q_GEOMETRIC_TIME] = sb * drive * R / v
        dy[Q_FRICTION_TIME] = friction / v
        dy[Q_DRAG_TIME] = K * u * R / v
