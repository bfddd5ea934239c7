"""Evaluation of a stored turn: samples on any β grid and refined extrema.

A turn integrated with ``store=True`` keeps the β and state at every step end
and each step's continuous extension, so the solution is known, to the order
of the extension, at every β of the turn.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.dop853 import dense_state
from carving.core.jit import internal, jit
from carving.core.system import N_STATE, S_U, S_Y, g_force, local_closure

# Columns of the sample table written by :func:`evaluate`.
C_U, C_X, C_Y, C_T, C_R, C_TAN_PSI, C_TAN_PHI, C_G = range(8)
N_COLUMNS = 8

# Quantities whose extrema :func:`extremum` can refine.
MIN_RADIUS = 0
MAX_TAN_PHI = 1
MAX_G_FORCE = 2

_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)


@internal
def _find_step(nodes_beta: np.ndarray, beta: float) -> int:
    """Index of the step whose β-interval contains β (clipped to the turn)."""
    n = nodes_beta.shape[0] - 1
    lo, hi = 0, n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if nodes_beta[mid] <= beta:
            lo = mid
        else:
            hi = mid
    return min(lo, max(n - 1, 0))


@jit
def state_at(
    nodes_beta: np.ndarray, nodes_y: np.ndarray, dense: np.ndarray, beta: float, out: np.ndarray
) -> None:
    """State (first ``out.size`` components) at traverse angle β of the turn."""
    n = nodes_beta.shape[0] - 1
    if n == 0:
        _copy_node(nodes_y, 0, out)
        return
    i = _find_step(nodes_beta, beta)
    h = nodes_beta[i + 1] - nodes_beta[i]
    theta = (beta - nodes_beta[i]) / h if h > 0.0 else 0.0
    theta = min(max(theta, 0.0), 1.0)
    if theta == 1.0:
        _copy_node(nodes_y, i + 1, out)
    elif theta == 0.0:
        _copy_node(nodes_y, i, out)
    else:
        # dense_state fills the first out.size components only.
        dense_state(dense[i], theta, out)


@internal
def _copy_node(nodes_y: np.ndarray, i: int, out: np.ndarray) -> None:
    """The first ``out.size`` components of node i (a loop: see ``turn._copy_1d``)."""
    for j in range(out.shape[0]):
        out[j] = nodes_y[i, j]


@internal
def _quantity(which: int, beta: float, u: float, y_fall: float, p: np.ndarray) -> float:
    """Quantity to maximise: −R, tan Φ or the g-force (R guarded away from zero), at β,
    squared speed u and the turn's own distance down the fall line ``y_fall``."""
    R, rtphi, r_over_cos, _drive, normal = local_closure(
        math.cos(beta), math.sin(beta), u, y_fall, p
    )
    if which == MIN_RADIUS:
        return -R
    if which == MAX_TAN_PHI:
        return rtphi / max(R, 1e-300)
    return g_force(R, r_over_cos, normal)


@internal
def evaluate(
    nodes_beta: np.ndarray,
    nodes_y: np.ndarray,
    dense: np.ndarray,
    p: np.ndarray,
    betas: np.ndarray,
) -> np.ndarray:
    """Samples (one row per β) with columns u, x, y, t, R, tan Ψ, tan Φ, g-force."""
    out = np.empty((betas.shape[0], N_COLUMNS))
    s = np.empty(N_STATE)
    for r in range(betas.shape[0]):
        beta = betas[r]
        state_at(nodes_beta, nodes_y, dense, beta, s)
        R, rtphi, r_over_cos, _drive, normal = local_closure(
            math.cos(beta), math.sin(beta), s[S_U], s[S_Y], p
        )
        Rg = max(R, 1e-300)
        out[r, C_U] = s[0]
        out[r, C_X] = s[1]
        out[r, C_Y] = s[2]
        out[r, C_T] = s[3]
        out[r, C_R] = R
        out[r, C_TAN_PSI] = math.sqrt(max(1.0 - R * R, 0.0)) / Rg
        out[r, C_TAN_PHI] = rtphi / Rg
        out[r, C_G] = g_force(R, r_over_cos, normal)
    return out


@internal
def extremum(
    nodes_beta: np.ndarray, nodes_y: np.ndarray, dense: np.ndarray, p: np.ndarray, which: int
) -> tuple[float, float]:
    """β and value of the maximum of a quantity over the turn (minimum for R).

    The largest value over the step ends brackets the extremum between the
    neighbouring step ends; golden-section search on the continuous extension
    then refines it to about 1e-12 rad.  Returns ``(β, value)`` with the value
    of R itself (not −R) for :data:`MIN_RADIUS`.
    """
    n = nodes_beta.shape[0]
    best = 0
    fbest = -math.inf
    for i in range(n):
        f = _quantity(which, nodes_beta[i], nodes_y[i, S_U], nodes_y[i, S_Y], p)
        if f > fbest:
            fbest = f
            best = i
    if n == 1:
        return nodes_beta[0], (-fbest if which == MIN_RADIUS else fbest)
    lo = nodes_beta[max(best - 1, 0)]
    hi = nodes_beta[min(best + 1, n - 1)]
    s = np.empty(S_Y + 1)  # u, x and y of the state
    x1 = hi - _GOLDEN * (hi - lo)
    x2 = lo + _GOLDEN * (hi - lo)
    state_at(nodes_beta, nodes_y, dense, x1, s)
    f1 = _quantity(which, x1, s[S_U], s[S_Y], p)
    state_at(nodes_beta, nodes_y, dense, x2, s)
    f2 = _quantity(which, x2, s[S_U], s[S_Y], p)
    for _ in range(80):
        if hi - lo <= 1e-12:
            break
        if f1 >= f2:
            hi = x2
            x2, f2 = x1, f1
            x1 = hi - _GOLDEN * (hi - lo)
            state_at(nodes_beta, nodes_y, dense, x1, s)
            f1 = _quantity(which, x1, s[S_U], s[S_Y], p)
        else:
            lo = x1
            x1, f1 = x2, f2
            x2 = lo + _GOLDEN * (hi - lo)
            state_at(nodes_beta, nodes_y, dense, x2, s)
            f2 = _quantity(which, x2, s[S_U], s[S_Y], p)
    if f1 >= f2:
        bx, fx = x1, f1
    else:
        bx, fx = x2, f2
    # The search never evaluates the bracket ends: keep a node if it is better.
    if fbest > fx:
        bx, fx = nodes_beta[best], fbest
    return bx, (-fx if which == MIN_RADIUS else fx)


@jit
def sample_turn(
    nodes_beta: np.ndarray, nodes_y: np.ndarray, dense: np.ndarray, p: np.ndarray, betas: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Everything a run reports of a stored turn, in one compiled call (one entry point
    to compile and load instead of two).

    Returns the sample table of :func:`evaluate` at ``betas`` and the (3, 2) array of the
    extrema of :func:`extremum`: rows :data:`MIN_RADIUS`, :data:`MAX_TAN_PHI` and
    :data:`MAX_G_FORCE`, columns β [rad] and value.
    """
    table = evaluate(nodes_beta, nodes_y, dense, p, betas)
    extrema = np.empty((3, 2))
    for which in range(3):
        extrema[which, 0], extrema[which, 1] = extremum(nodes_beta, nodes_y, dense, p, which)
    return table, extrema
