"""The Dormand–Prince 5(4) embedded Runge–Kutta pair, compiled.

Order 5 with an embedded order-4 error estimate and the first-same-as-last
property (J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta
formulae", J. Comput. Appl. Math. 6, 19-26, 1980).  Its continuous extension
of order 4 is the one given by E. Hairer, S. P. Nørsett and G. Wanner,
*Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993, sec. II.6:

    y(β₀ + θh) = r₁ + θ (r₂ + (1 − θ)(r₃ + θ (r₄ + (1 − θ) r₅)))

The tableau is the same as that of scipy's ``RK45``, which makes scipy a fair
reference for both accuracy and speed.
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.jit import internal
from carving.core.system import N_STATE, rhs, rhs_trig

# Nodes c_i and coupling coefficients a_ij.
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0
A64, A65 = 49.0 / 176.0, -5103.0 / 18656.0
# Fifth-order weights (also row 7 of the tableau: FSAL).
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
# Error weights: fifth-order minus fourth-order weights.
E1 = 71.0 / 57600.0
E3 = -71.0 / 16695.0
E4 = 71.0 / 1920.0
E5 = -17253.0 / 339200.0
E6 = 22.0 / 525.0
E7 = -1.0 / 40.0
# Continuous extension (Hairer, Nørsett & Wanner).
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0

#: Order of the error estimator (used in the step-size update exponent).
ERROR_ORDER = 4


@internal
def step(
    beta: float,
    y: np.ndarray,
    h: float,
    p: np.ndarray,
    k: np.ndarray,
    ytmp: np.ndarray,
    ynew: np.ndarray,
) -> float:
    """One Dormand–Prince step of size h from (β, y); returns cos(β + h).

    ``k`` is a (7, n) work array whose row 0 must hold f(β, y) on entry; on
    return rows 1..6 hold the other stages, with row 6 = f(β + h, ynew) (FSAL).
    ``ynew`` receives the fifth-order solution.
    """
    n = y.shape[0]
    for i in range(n):
        ytmp[i] = y[i] + h * A21 * k[0, i]
    rhs(beta + C2 * h, ytmp, p, k[1])
    for i in range(n):
        ytmp[i] = y[i] + h * (A31 * k[0, i] + A32 * k[1, i])
    rhs(beta + C3 * h, ytmp, p, k[2])
    for i in range(n):
        ytmp[i] = y[i] + h * (A41 * k[0, i] + A42 * k[1, i] + A43 * k[2, i])
    rhs(beta + C4 * h, ytmp, p, k[3])
    for i in range(n):
        ytmp[i] = y[i] + h * (A51 * k[0, i] + A52 * k[1, i] + A53 * k[2, i] + A54 * k[3, i])
    rhs(beta + C5 * h, ytmp, p, k[4])
    for i in range(n):
        ytmp[i] = y[i] + h * (
            A61 * k[0, i] + A62 * k[1, i] + A63 * k[2, i] + A64 * k[3, i] + A65 * k[4, i]
        )
    # Stages 6 and 7 (FSAL) are both at β + h: one cos/sin for the two.
    c_end = math.cos(beta + h)
    s_end = math.sin(beta + h)
    rhs_trig(c_end, s_end, ytmp, p, k[5])
    for i in range(n):
        ynew[i] = y[i] + h * (
            B1 * k[0, i] + B3 * k[2, i] + B4 * k[3, i] + B5 * k[4, i] + B6 * k[5, i]
        )
    rhs_trig(c_end, s_end, ynew, p, k[6])
    return c_end


@internal
def error_norm(
    y: np.ndarray, ynew: np.ndarray, k: np.ndarray, h: float, rtol: float, atol: float
) -> float:
    """RMS of the embedded error estimate over the controlled components, scaled
    by ``atol + rtol·max(|y|, |ynew|)``: a step is accepted when this is ≤ 1."""
    acc = 0.0
    for i in range(N_STATE):
        e = h * (
            E1 * k[0, i] + E3 * k[2, i] + E4 * k[3, i] + E5 * k[4, i] + E6 * k[5, i] + E7 * k[6, i]
        )
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        acc += (e / sc) ** 2
    return math.sqrt(acc / N_STATE)


@internal
def dense_coefficients(
    y: np.ndarray, ynew: np.ndarray, k: np.ndarray, h: float, out: np.ndarray
) -> None:
    """Fill ``out`` (5, n) with the coefficients r₁..r₅ of the continuous extension."""
    n = y.shape[0]
    for i in range(n):
        dy = ynew[i] - y[i]
        bspl = h * k[0, i] - dy
        out[0, i] = y[i]
        out[1, i] = dy
        out[2, i] = bspl
        out[3, i] = dy - h * k[6, i] - bspl
        out[4, i] = h * (
            D1 * k[0, i] + D3 * k[2, i] + D4 * k[3, i] + D5 * k[4, i] + D6 * k[5, i] + D7 * k[6, i]
        )


@internal
def truncate_dense(rc: np.ndarray, theta: float) -> None:
    """Re-express the continuous extension in place for the sub-step [0, θ].

    The extension is a quartic in θ, ``r₁ + θ(r₂ + (1 − θ)(r₃ + θ(r₄ + (1 − θ) r₅)))``,
    whose monomial coefficients are ``c₀ = r₁, c₁ = r₂ + r₃, c₂ = r₄ + r₅ − r₃,
    c₃ = −r₄ − 2r₅, c₄ = r₅``.  Substituting θ → θs scales ``c_k`` by θᵏ; inverting
    the same relations gives the coefficients of the sub-step, so that a step cut
    short by an event is described exactly on the part that was kept.
    """
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    for i in range(rc.shape[1]):
        r1, r2, r3, r4, r5 = rc[0, i], rc[1, i], rc[2, i], rc[3, i], rc[4, i]
        d1 = (r2 + r3) * theta
        d2 = (r4 + r5 - r3) * t2
        d3 = (-r4 - 2.0 * r5) * t3
        d4 = r5 * t4
        n5 = d4
        n4 = -d3 - 2.0 * n5
        n3 = n4 + n5 - d2
        rc[0, i] = r1
        rc[1, i] = d1 - n3
        rc[2, i] = n3
        rc[3, i] = n4
        rc[4, i] = n5


@internal
def dense_component(rc: np.ndarray, i: int, theta: float) -> float:
    """Component i of the continuous extension at fraction θ ∈ [0, 1] of the step."""
    t1 = 1.0 - theta
    return rc[0, i] + theta * (rc[1, i] + t1 * (rc[2, i] + theta * (rc[3, i] + t1 * rc[4, i])))


@internal
def dense_state(rc: np.ndarray, theta: float, out: np.ndarray) -> None:
    """All components of the continuous extension at fraction θ of the step."""
    t1 = 1.0 - theta
    for i in range(out.shape[0]):
        out[i] = rc[0, i] + theta * (
            rc[1, i] + t1 * (rc[2, i] + theta * (rc[3, i] + t1 * rc[4, i]))
        )


@internal
def initial_step(
    beta: float,
    y: np.ndarray,
    f0: np.ndarray,
    direction: float,
    p: np.ndarray,
    rtol: float,
    atol: float,
    work: np.ndarray,
    f1: np.ndarray,
) -> float:
    """A first step size from the size of y, f and an estimate of the second derivative.

    The heuristic of Hairer, Nørsett & Wanner (sec. II.4): take h₀ so that an
    explicit Euler step changes y by 1 % of its scale, then correct it with a
    finite-difference estimate of y'' so that the local error of order 5 is
    about the tolerance.
    """
    d0 = 0.0
    d1 = 0.0
    for i in range(N_STATE):
        sc = atol + rtol * abs(y[i])
        d0 += (y[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / N_STATE)
    d1 = math.sqrt(d1 / N_STATE)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    for i in range(y.shape[0]):
        work[i] = y[i] + direction * h0 * f0[i]
    rhs(beta + direction * h0, work, p, f1)
    d2 = 0.0
    for i in range(N_STATE):
        sc = atol + rtol * abs(y[i])
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / N_STATE) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (ERROR_ORDER + 1))
    return min(100.0 * h0, h1)
