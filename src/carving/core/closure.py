"""The closure of the model: the balance laws and the Ideal Carving Equation.

With ``ξ = 1/R`` (R in units of the sidecut radius), ``a = v²`` (v in units of
``V_sc``) and ``b = −cos β tan α``, the ski inclination Ψ and the inclination Φ
of the effective gravity are (paper, eqs. turn-r and turn-phi)::

    tan Ψ = sqrt(ξ² − 1),        tan Φ = a ξ + b.

Each balance law of the paper is ``tan Ψ = η tan Φ + A``: the stacked skier of
the Ideal Carving Equation (eq. DICE, ``η = 1, A = 0``), the angulation ratio
(eq. ang-1, ``A = 0``) and the angulation offset (eq. ang-2, ``η = 1``).  All
are ``sqrt(ξ² − 1) = a' ξ + b'`` with ``a' = η a`` and ``b' = η b + A``.

The root followed along a run is (``D = 1 + b'² − a'²``)::

    R = 1/ξ = (sqrt(D) − a' b') / (1 + b'²)

which is the textbook ``ξ = (a'b' + sqrt D)/(1 − a'²)`` rationalised: it has no
0/0 at ``a' = 1`` and, written for R rather than ξ, stays finite where the turn
radius goes to zero.  It solves the unsquared equation only where

* the lower margin ``a' + b' ≥ 0`` (lower speed limit, eqs. s3 and cc2d);
  below it the root belongs to the squared equation and has the skier
  counter-inclined (``a'ξ + b' < 0``).  For ``a' < 1`` no other root exists
  there; for ``a' > 1`` (reachable only on slopes steeper than 45°) the other
  root of the quadratic is a genuine balance (sec. lover-c-limit), but a jump
  away from this branch, and the model does not switch to it;
* the upper margin ``1 − a'² + min(b', 0)² > 0`` (upper speed limit, eqs. cc1d,
  b-dissapear): it vanishes where the two roots of ``a' > 1`` merge
  (``b' = b_c = −sqrt(a'² − 1)``) and, for ``b' ≥ 0``, where ``a' → 1`` and
  ``R → 0``.  Above it no balance exists.

Outside the feasible region :func:`radius` returns a continuous extension
(``D`` clamped at zero), so that an integration step may straddle a boundary
and the crossing be located on the step's dense output.

All functions here take and return plain floats.  They are :func:`carving.core.jit.formula`
functions: compiled into the compiled code that calls them, and plain Python when called
from Python, so that a caller outside the compiled core compiles nothing.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.jit import formula


@formula
def effective_coefficients(
    u: float, cos_beta: float, tan_alpha: float, eta: float, offset: float, load: float
) -> tuple[float, float]:
    """The coefficients ``(a', b')`` of the balance law ``sqrt(ξ² − 1) = a'ξ + b'``.

    ``a' = η a + λ`` and ``b' = η b + A`` with ``a = v²`` and ``b = −cos β tan α``.
    This is the one place where the balance law is reduced to ``(a', b')``.

    Parameters
    ----------
    u : float
        Squared speed ``a = v²`` [V_sc²].
    cos_beta : float
        cos β of the traverse angle β [-].
    tan_alpha : float
        ``tan α`` of the slope angle α [-].
    eta : float
        Angulation ratio η = tan Ψ / tan Φ (eq. ang-1) [-], 1 for a stacked skier.
    offset : float
        Angulation offset A = tan Θ(0) (eq. ang-2) [-], 0 for a stacked skier.
    load : float
        Inside-ski loading term λ (appendix LIS) [-], 0 when only the outside ski is loaded.
    """
    b = -cos_beta * tan_alpha
    # η = 1 (a stacked skier, the usual case) multiplies exactly, so leaving the product
    # out changes no bit; it shortens the chain from u to R in every stage of a step.
    a_eta = u if eta == 1.0 else eta * u
    return a_eta + load, eta * b + offset


@formula
def radius(ap: float, bp: float) -> float:
    """The turn radius ``R = 1/ξ`` of the root followed along a run [R_sc].

    Parameters
    ----------
    ap, bp : float
        The coefficients ``a'`` and ``b'`` of :func:`effective_coefficients`.

    Returns
    -------
    float
        ``(sqrt(max(D, 0)) − a'b') / (1 + b'²)`` with ``D = 1 + b'² − a'²``.
        Inside the feasible region (both margins non-negative) this is the
        root with the larger R; outside it is a continuous extension that is
        zero or negative above the upper limit with ``b' ≥ 0``.
    """
    d = 1.0 + bp * bp - ap * ap
    s = math.sqrt(d) if d > 0.0 else 0.0
    return (s - ap * bp) / (1.0 + bp * bp)


@formula
def lower_margin(ap: float, bp: float) -> float:
    """Lower speed-limit margin ``a' + b'`` (eqs. s3, cc2d): negative means the
    balance exists only with the skier counter-inclined."""
    return ap + bp


@formula
def upper_margin(ap: float, bp: float) -> float:
    """Upper speed-limit margin ``1 − a'² + min(b', 0)²`` (eqs. cc1d, b-dissapear).

    Zero where balance is lost: at ``b' = b_c = −sqrt(a'² − 1)`` for ``b' < 0``,
    and at ``a' = 1`` for ``b' ≥ 0``.  Negative beyond.  The function is
    continuously differentiable, so a crossing is a clean event.
    """
    m = bp if bp < 0.0 else 0.0
    return 1.0 - ap * ap + m * m


@formula
def squared_roots(ap: float, bp: float) -> tuple[float, float]:
    """Both roots ``ξ`` of the squared equation ``ξ² − 1 = (a'ξ + b')²``.

    Returns ``(ξ_followed, ξ_other)``: the root of :func:`radius` and the other
    root of the quadratic ``(1 − a'²)ξ² − 2a'b'ξ − (1 + b'²) = 0``.  The other
    root is NaN where ``D < 0`` (no real roots), and is ``inf`` at ``a' = 1``.
    Where ``a' > 1`` and ``b_c > b' > −a'`` both roots solve the unsquared
    equation (the two-root region of figure 7); elsewhere at most one does.
    """
    d = 1.0 + bp * bp - ap * ap
    if d < 0.0:
        return math.nan, math.nan
    s = math.sqrt(d)
    followed = (1.0 + bp * bp) / (s - ap * bp)
    denom = 1.0 - ap * ap
    # The other root is (a'b' − sqrt D)/(1 − a'²) = −(1 + b'²)/(sqrt D + a'b').
    q = s + ap * bp
    other = -(1.0 + bp * bp) / q if q != 0.0 else (math.inf if denom <= 0.0 else -math.inf)
    return followed, other


def balance_radius(
    speed: np.ndarray | float,
    traverse: np.ndarray | float,
    tan_alpha: float,
    eta: float = 1.0,
    offset: float = 0.0,
    load: float = 0.0,
) -> np.ndarray:
    """Turn radius R [R_sc] from speed v [V_sc] and traverse angle β [rad], elementwise,
    for the balance law ``tan Ψ = η tan Φ + A + λ sec Ψ``.

    The value is the followed root (the closure of the model) where it exists
    and the continuous extension elsewhere; see the module docstring.  This is a
    plain Python loop over :func:`radius` (a few microseconds an element): it
    compiles nothing and works with ``NUMBA_DISABLE_JIT=1``.
    """
    v, beta = np.broadcast_arrays(np.asarray(speed, dtype=float), np.asarray(traverse, dtype=float))
    out = np.empty(v.shape)
    for i in np.ndindex(v.shape):
        vi = float(v[i])
        ap, bp = effective_coefficients(
            vi * vi, math.cos(float(beta[i])), tan_alpha, eta, offset, load
        )
        out[i] = radius(ap, bp)
    return out
