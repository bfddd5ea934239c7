"""The Dormand–Prince 8(5,3) embedded Runge–Kutta pair (DOP853), compiled.

Order 8 with an error estimate that combines embedded results of orders 5 and 3,
12 stages and the first-same-as-last property (P. J. Prince and J. R. Dormand,
"High order embedded Runge-Kutta formulae", J. Comput. Appl. Math. 7, 67-75, 1981;
E. Hairer, S. P. Nørsett and G. Wanner, *Solving Ordinary Differential Equations I*,
2nd ed., Springer 1993, sec. II.10).  Three more stages give a continuous extension
of order 7 (ibid., sec. II.6), stored here as the monomial coefficients of a
polynomial of degree 7 in the fraction θ of the step::

    y(β₀ + θh) = c₀ + θ (c₁ + θ (c₂ + … + θ c₇))

so that a step cut short by an event is described on the kept part by scaling
``c_k`` by θᵏ.  The coefficients are those of Hairer's code DOP853, which scipy's
``DOP853`` uses too; error norm and step-size controller are also the same, which
makes scipy a fair reference for both accuracy and speed.

Why this pair: at the default tolerance (rtol 1e-10) a turn takes about 13 steps of
12 stages instead of the 46 steps of 6 stages of the Dormand–Prince 5(4) pair the
core used before, and every step also costs its event margins and step control
(``benchmarks/core.py`` measures both pairs' step counts through scipy).
"""

from __future__ import annotations

import math

import numpy as np

from carving.core.jit import inlined, internal
from carving.core.system import N_STATE, PLANE, S_U, S_Y, rhs, rhs_trig, state_rates

N_STAGES = 12  #: stages of a step (the right-hand side evaluations of a step)
N_EXTENDED = 16  #: with the FSAL stage and the three stages of the continuous extension
N_DENSE = 8  #: monomial coefficients of the continuous extension (degree 7)
DENSE_STAGES = N_EXTENDED - N_STAGES - 1  #: extra evaluations a continuous extension costs

#: Order of the error estimator (used in the step-size update exponent).
ERROR_ORDER = 7

# --- the tableau (Hairer's DOP853) ---------------------------------------------------------
# Nodes c_s: stages 0..11 of the step, 12 the FSAL stage (c = 1), 13..15 the stages of the
# continuous extension.
C1 = 0.05260015195876773
C2 = 0.0789002279381516
C3 = 0.1183503419072274
C4 = 0.2816496580927726
C5 = 0.3333333333333333
C6 = 0.25
C7 = 0.3076923076923077
C8 = 0.6512820512820513
C9 = 0.6
C10 = 0.8571428571428571
C13 = 0.1
C14 = 0.2
C15 = 0.7777777777777778
#: The nodes of the stages of a step, by stage (0: the start of the step; 11: its end).
NODES = (0.0, C1, C2, C3, C4, C5, C6, C7, C8, C9, C10, 1.0)
# Coupling coefficients a_sj (zero ones left out); row 12 is the weights B.
A1_0 = 0.05260015195876773
A2_0 = 0.0197250569845379
A2_1 = 0.0591751709536137
A3_0 = 0.02958758547680685
A3_2 = 0.08876275643042054
A4_0 = 0.2413651341592667
A4_2 = -0.8845494793282861
A4_3 = 0.924834003261792
A5_0 = 0.037037037037037035
A5_3 = 0.17082860872947386
A5_4 = 0.12546768756682242
A6_0 = 0.037109375
A6_3 = 0.17025221101954405
A6_4 = 0.06021653898045596
A6_5 = -0.017578125
A7_0 = 0.03709200011850479
A7_3 = 0.17038392571223998
A7_4 = 0.10726203044637328
A7_5 = -0.015319437748624402
A7_6 = 0.008273789163814023
A8_0 = 0.6241109587160757
A8_3 = -3.3608926294469414
A8_4 = -0.868219346841726
A8_5 = 27.59209969944671
A8_6 = 20.154067550477894
A8_7 = -43.48988418106996
A9_0 = 0.47766253643826434
A9_3 = -2.4881146199716677
A9_4 = -0.590290826836843
A9_5 = 21.230051448181193
A9_6 = 15.279233632882423
A9_7 = -33.28821096898486
A9_8 = -0.020331201708508627
A10_0 = -0.9371424300859873
A10_3 = 5.186372428844064
A10_4 = 1.0914373489967295
A10_5 = -8.149787010746927
A10_6 = -18.52006565999696
A10_7 = 22.739487099350505
A10_8 = 2.4936055526796523
A10_9 = -3.0467644718982196
A11_0 = 2.273310147516538
A11_3 = -10.53449546673725
A11_4 = -2.0008720582248625
A11_5 = -17.9589318631188
A11_6 = 27.94888452941996
A11_7 = -2.8589982771350235
A11_8 = -8.87285693353063
A11_9 = 12.360567175794303
A11_10 = 0.6433927460157636
A13_0 = 0.056167502283047954
A13_6 = 0.25350021021662483
A13_7 = -0.2462390374708025
A13_8 = -0.12419142326381637
A13_9 = 0.15329179827876568
A13_10 = 0.00820105229563469
A13_11 = 0.007567897660545699
A13_12 = -0.008298
A14_0 = 0.03183464816350214
A14_5 = 0.028300909672366776
A14_6 = 0.053541988307438566
A14_7 = -0.05492374857139099
A14_10 = -0.00010834732869724932
A14_11 = 0.0003825710908356584
A14_12 = -0.00034046500868740456
A14_13 = 0.1413124436746325
A15_0 = -0.42889630158379194
A15_5 = -4.697621415361164
A15_6 = 7.683421196062599
A15_7 = 4.06898981839711
A15_8 = 0.3567271874552811
A15_12 = -0.0013990241651590145
A15_13 = 2.9475147891527724
A15_14 = -9.15095847217987
# Eighth-order weights b_j.
B0 = 0.054293734116568765
B5 = 4.450312892752409
B6 = 1.8915178993145003
B7 = -5.801203960010585
B8 = 0.3111643669578199
B9 = -0.1521609496625161
B10 = 0.20136540080403034
B11 = 0.04471061572777259
# Weights of the fifth- and third-order error estimates (12: the FSAL stage).
E5_0 = 0.01312004499419488
E5_5 = -1.2251564463762044
E5_6 = -0.4957589496572502
E5_7 = 1.6643771824549864
E5_8 = -0.35032884874997366
E5_9 = 0.3341791187130175
E5_10 = 0.08192320648511571
E5_11 = -0.022355307863886294
E3_0 = -0.18980075407240762
E3_5 = 4.450312892752409
E3_6 = 1.8915178993145003
E3_7 = -5.801203960010585
E3_8 = -0.4226823213237919
E3_9 = -0.1521609496625161
E3_10 = 0.20136540080403034
E3_11 = 0.02265179219836082
# Weights of the four higher coefficients of the continuous extension.
D0_0 = -8.428938276109013
D0_5 = 0.5667149535193777
D0_6 = -3.0689499459498917
D0_7 = 2.38466765651207
D0_8 = 2.117034582445028
D0_9 = -0.871391583777973
D0_10 = 2.2404374302607883
D0_11 = 0.6315787787694688
D0_12 = -0.08899033645133331
D0_13 = 18.148505520854727
D0_14 = -9.194632392478356
D0_15 = -4.436036387594894
D1_0 = 10.427508642579134
D1_5 = 242.28349177525817
D1_6 = 165.20045171727028
D1_7 = -374.5467547226902
D1_8 = -22.113666853125306
D1_9 = 7.733432668472264
D1_10 = -30.674084731089398
D1_11 = -9.332130526430229
D1_12 = 15.697238121770845
D1_13 = -31.139403219565178
D1_14 = -9.35292435884448
D1_15 = 35.81684148639408
D2_0 = 19.985053242002433
D2_5 = -387.0373087493518
D2_6 = -189.17813819516758
D2_7 = 527.8081592054236
D2_8 = -11.57390253995963
D2_9 = 6.8812326946963
D2_10 = -1.0006050966910838
D2_11 = 0.7777137798053443
D2_12 = -2.778205752353508
D2_13 = -60.19669523126412
D2_14 = 84.32040550667716
D2_15 = 11.99229113618279
D3_0 = -25.69393346270375
D3_5 = -154.18974869023643
D3_6 = -231.5293791760455
D3_7 = 357.6391179106141
D3_8 = 93.40532418362432
D3_9 = -37.45832313645163
D3_10 = 104.0996495089623
D3_11 = 29.8402934266605
D3_12 = -43.53345659001114
D3_13 = 96.32455395918828
D3_14 = -39.17726167561544
D3_15 = -149.72683625798564


#: Largest step offset [rad] for which :func:`offset_trig` uses its series: the terms
#: left out are below 1e-20 relative there.
SERIES_MAX = 0.25


@internal
def offset_trig(cb: float, sb: float, beta: float, x: float) -> tuple[float, float]:
    """``(cos(β + x), sin(β + x))`` from ``cos β``, ``sin β`` and the offset x [rad].

    For ``0 ≤ x ≤`` :data:`SERIES_MAX` by the angle-addition formulas, with ``cos x − 1``
    and ``sin x`` from their Taylor series (truncated past x¹⁵, which is below 1e-20
    relative for x ≤ 0.25), so that the stages of a step cost no call of cos and sin:
    those calls are most of the cost of one right-hand side.  The result differs from
    the library's cos and sin by a few units in the last place.  Larger offsets call
    them directly.
    """
    if not 0.0 <= x <= SERIES_MAX:
        t = beta + x
        return math.cos(t), math.sin(t)
    x2 = x * x
    sx = x * (
        1.0
        + x2
        * (
            -1.0 / 6.0
            + x2
            * (
                1.0 / 120.0
                + x2
                * (
                    -1.0 / 5040.0
                    + x2 * (1.0 / 362880.0 + x2 * (-1.0 / 39916800.0 + x2 / 6227020800.0))
                )
            )
        )
    )
    cm1 = x2 * (
        -0.5
        + x2
        * (
            1.0 / 24.0
            + x2
            * (
                -1.0 / 720.0
                + x2
                * (
                    1.0 / 40320.0
                    + x2 * (-1.0 / 3628800.0 + x2 * (1.0 / 479001600.0 - x2 / 87178291200.0))
                )
            )
        )
    )
    return cb + (cb * cm1 - sb * sx), sb + (sb * cm1 + cb * sx)


@inlined
def tableau_row(
    s: int,
    yi: float,
    h: float,
    k0: float,
    k1: float,
    k2: float,
    k3: float,
    k4: float,
    k5: float,
    k6: float,
    k7: float,
    k8: float,
    k9: float,
    k10: float,
    k11: float,
) -> float:
    """Component ``y_i + h Σ_j a_sj k_j,i`` of the argument of stage s (1..11) of a DOP853
    step; for s = 12, of the eighth-order solution (``a_12,j = b_j``).

    The one home of the step's tableau: :func:`stage` applies it to the rows of a work
    array, :func:`step4` to values held in registers, both in this order of operations
    (numba contracts no product and sum into a fused multiply-add without ``fastmath``),
    so the two give the same bits.  Called with a constant s, as both do, the branches
    and the arguments a row does not use vanish where the call is inlined.
    """
    if s == 1:
        return yi + h * (A1_0 * k0)
    elif s == 2:
        return yi + h * (A2_0 * k0 + A2_1 * k1)
    elif s == 3:
        return yi + h * (A3_0 * k0 + A3_2 * k2)
    elif s == 4:
        return yi + h * (A4_0 * k0 + A4_2 * k2 + A4_3 * k3)
    elif s == 5:
        return yi + h * (A5_0 * k0 + A5_3 * k3 + A5_4 * k4)
    elif s == 6:
        return yi + h * (A6_0 * k0 + A6_3 * k3 + A6_4 * k4 + A6_5 * k5)
    elif s == 7:
        return yi + h * (A7_0 * k0 + A7_3 * k3 + A7_4 * k4 + A7_5 * k5 + A7_6 * k6)
    elif s == 8:
        return yi + h * (A8_0 * k0 + A8_3 * k3 + A8_4 * k4 + A8_5 * k5 + A8_6 * k6 + A8_7 * k7)
    elif s == 9:
        return yi + h * (
            A9_0 * k0 + A9_3 * k3 + A9_4 * k4 + A9_5 * k5 + A9_6 * k6 + A9_7 * k7 + A9_8 * k8
        )
    elif s == 10:
        return yi + h * (
            A10_0 * k0
            + A10_3 * k3
            + A10_4 * k4
            + A10_5 * k5
            + A10_6 * k6
            + A10_7 * k7
            + A10_8 * k8
            + A10_9 * k9
        )
    elif s == 11:
        return yi + h * (
            A11_0 * k0
            + A11_3 * k3
            + A11_4 * k4
            + A11_5 * k5
            + A11_6 * k6
            + A11_7 * k7
            + A11_8 * k8
            + A11_9 * k9
            + A11_10 * k10
        )
    # s = 12: the eighth-order solution (the weights b_j).
    return yi + h * (
        B0 * k0 + B5 * k5 + B6 * k6 + B7 * k7 + B8 * k8 + B9 * k9 + B10 * k10 + B11 * k11
    )


@inlined
def stage(
    s: int,
    beta: float,
    cb: float,
    sb: float,
    y: np.ndarray,
    h: float,
    p: np.ndarray,
    k: np.ndarray,
    ytmp: np.ndarray,
    ynew: np.ndarray,
    c_end: float,
    s_end: float,
) -> None:
    """Stage ``s`` (1..12) of a DOP853 step of size h from (β, y) in the work array k.

    Stages 1..10 evaluate the right-hand side at ``β + c_s h`` (cos and sin from
    :func:`offset_trig`) into ``k[s]``; stage 11 at ``β + h`` with ``c_end, s_end``
    (``cos(β + h)``, ``sin(β + h)``: the last stage and the FSAL stage are both at c = 1,
    one cos and sin for the two); stage 12 forms the eighth-order solution ``ynew`` and
    evaluates the FSAL stage ``k[12] = f(β + h, ynew)``.
    """
    out = ynew if s == N_STAGES else ytmp
    for i in range(y.shape[0]):
        out[i] = tableau_row(
            s, y[i], h, k[0, i], k[1, i], k[2, i], k[3, i], k[4, i], k[5, i], k[6, i],
            k[7, i], k[8, i], k[9, i], k[10, i], k[11, i],
        )  # fmt: skip
    if s >= N_STAGES - 1:
        c, s_ = c_end, s_end
    else:
        c, s_ = offset_trig(cb, sb, beta, NODES[s] * h)
    rhs_trig(c, s_, out, p, k[s])


@internal
def step(
    beta: float,
    cb: float,
    sb: float,
    y: np.ndarray,
    h: float,
    p: np.ndarray,
    k: np.ndarray,
    ytmp: np.ndarray,
    ynew: np.ndarray,
) -> tuple[float, float]:
    """One DOP853 step of size h from (β, y); returns ``(cos(β + h), sin(β + h))``.

    ``cb`` and ``sb`` are ``cos β`` and ``sin β``; the stages inside the step take
    theirs from :func:`offset_trig`, the end of the step from the library's cos and sin
    (so that nothing accumulates from step to step).  ``k`` is a (16, n) work array
    whose row 0 must hold f(β, y) on entry; on return rows 1..12 hold the other stages,
    with row 12 = f(β + h, ynew) (FSAL).  ``ynew`` receives the eighth-order solution.
    The stages are those of :func:`stage`, in order.
    """
    c_end = math.cos(beta + h)
    s_end = math.sin(beta + h)
    # Twelve calls with constant s: each inlined copy keeps its own row of the tableau.
    stage(1, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(2, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(3, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(4, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(5, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(6, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(7, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(8, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(9, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(10, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(11, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    stage(12, beta, cb, sb, y, h, p, k, ytmp, ynew, c_end, s_end)
    return c_end, s_end


@inlined
def _stage4(
    s: int,
    beta: float,
    cb: float,
    sb: float,
    y: tuple[float, float, float, float],
    h: float,
    p: np.ndarray,
    general: bool | None,
    k0: tuple[float, float, float, float],
    k1: tuple[float, float, float, float],
    k2: tuple[float, float, float, float],
    k3: tuple[float, float, float, float],
    k4: tuple[float, float, float, float],
    k5: tuple[float, float, float, float],
    k6: tuple[float, float, float, float],
    k7: tuple[float, float, float, float],
    k8: tuple[float, float, float, float],
    k9: tuple[float, float, float, float],
    k10: tuple[float, float, float, float],
    k11: tuple[float, float, float, float],
    c_end: float,
    s_end: float,
) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """:func:`stage` on a four-component state held in registers: ``(argument, rates)``
    of stage s, the argument being ``ynew`` for s = 12 (``general``: see
    :data:`carving.core.system.PLANE`)."""
    t = (
        tableau_row(s, y[0], h, k0[0], k1[0], k2[0], k3[0], k4[0], k5[0], k6[0], k7[0],
                    k8[0], k9[0], k10[0], k11[0]),
        tableau_row(s, y[1], h, k0[1], k1[1], k2[1], k3[1], k4[1], k5[1], k6[1], k7[1],
                    k8[1], k9[1], k10[1], k11[1]),
        tableau_row(s, y[2], h, k0[2], k1[2], k2[2], k3[2], k4[2], k5[2], k6[2], k7[2],
                    k8[2], k9[2], k10[2], k11[2]),
        tableau_row(s, y[3], h, k0[3], k1[3], k2[3], k3[3], k4[3], k5[3], k6[3], k7[3],
                    k8[3], k9[3], k10[3], k11[3]),
    )  # fmt: skip
    if s >= N_STAGES - 1:
        c, s_ = c_end, s_end
    else:
        c, s_ = offset_trig(cb, sb, beta, NODES[s] * h)
    du, dx, dy, dt, _R, _roc, _friction, _v, _drive, _normal = state_rates(
        c, s_, t[S_U], t[S_Y], p, general
    )
    return t, (du, dx, dy, dt)


@internal
def step4(
    beta: float,
    cb: float,
    sb: float,
    y: np.ndarray,
    h: float,
    p: np.ndarray,
    k: np.ndarray,
    ynew: np.ndarray,
) -> tuple[float, float]:
    """:func:`step` for the four-component state (``N_STATE``, no quadratures), bit for
    bit, with the stages held in registers: the stages are the same (:func:`tableau_row`,
    :func:`carving.core.system.state_rates`), only written to ``k`` (rows 1..12) and
    ``ynew`` once, at the end, for the error norm, the continuous extension and the next
    step's first stage.

    Parameters
    ----------
    beta, cb, sb : float
        Traverse angle β at the step's start [rad], and cos β, sin β [-].
    y : ndarray
        State (u [V_sc²], x, y [R_sc], t [R_sc/V_sc]) at the step's start.
    h : float
        Step size in β [rad].
    p : ndarray
        Parameter vector (:func:`carving.core.system.pack_parameters`).
    k : ndarray
        The (16, 4) stage array; row 0 holds f(β, y) on entry.
    ynew : ndarray
        Receives the eighth-order solution at β + h.

    Returns
    -------
    tuple of float
        ``(cos(β + h), sin(β + h))``.
    """
    c_end = math.cos(beta + h)
    s_end = math.sin(beta + h)
    y4 = (y[0], y[1], y[2], y[3])
    z = (0.0, 0.0, 0.0, 0.0)  # the rows a stage does not use
    k0 = (k[0, 0], k[0, 1], k[0, 2], k[0, 3])
    a = (beta, cb, sb, y4, h, p, True)
    _, k1 = _stage4(1, *a, k0, z, z, z, z, z, z, z, z, z, z, z, c_end, s_end)
    _, k2 = _stage4(2, *a, k0, k1, z, z, z, z, z, z, z, z, z, z, c_end, s_end)
    _, k3 = _stage4(3, *a, k0, k1, k2, z, z, z, z, z, z, z, z, z, c_end, s_end)
    _, k4 = _stage4(4, *a, k0, k1, k2, k3, z, z, z, z, z, z, z, z, c_end, s_end)
    _, k5 = _stage4(5, *a, k0, k1, k2, k3, k4, z, z, z, z, z, z, z, c_end, s_end)
    _, k6 = _stage4(6, *a, k0, k1, k2, k3, k4, k5, z, z, z, z, z, z, c_end, s_end)
    _, k7 = _stage4(7, *a, k0, k1, k2, k3, k4, k5, k6, z, z, z, z, z, c_end, s_end)
    _, k8 = _stage4(8, *a, k0, k1, k2, k3, k4, k5, k6, k7, z, z, z, z, c_end, s_end)
    _, k9 = _stage4(9, *a, k0, k1, k2, k3, k4, k5, k6, k7, k8, z, z, z, c_end, s_end)
    _, k10 = _stage4(10, *a, k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, z, z, c_end, s_end)
    _, k11 = _stage4(11, *a, k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, z, c_end, s_end)
    yn, k12 = _stage4(12, *a, k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, c_end, s_end)
    _store4(k, ynew, yn, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12)
    return c_end, s_end


@inlined
def _store4(
    k: np.ndarray,
    ynew: np.ndarray,
    yn: tuple[float, float, float, float],
    k1: tuple[float, float, float, float],
    k2: tuple[float, float, float, float],
    k3: tuple[float, float, float, float],
    k4: tuple[float, float, float, float],
    k5: tuple[float, float, float, float],
    k6: tuple[float, float, float, float],
    k7: tuple[float, float, float, float],
    k8: tuple[float, float, float, float],
    k9: tuple[float, float, float, float],
    k10: tuple[float, float, float, float],
    k11: tuple[float, float, float, float],
    k12: tuple[float, float, float, float],
) -> None:
    """Write a step held in registers out: ``ynew`` and rows 1..12 of ``k``."""
    for i in range(N_STATE):
        ynew[i] = yn[i]
        k[1, i] = k1[i]
        k[2, i] = k2[i]
        k[3, i] = k3[i]
        k[4, i] = k4[i]
        k[5, i] = k5[i]
        k[6, i] = k6[i]
        k[7, i] = k7[i]
        k[8, i] = k8[i]
        k[9, i] = k9[i]
        k[10, i] = k10[i]
        k[11, i] = k11[i]
        k[12, i] = k12[i]


@inlined
def step4x2(
    beta_a: float,
    cb_a: float,
    sb_a: float,
    y_a: np.ndarray,
    h_a: float,
    p_a: np.ndarray,
    k_a: np.ndarray,
    ynew_a: np.ndarray,
    beta_b: float,
    cb_b: float,
    sb_b: float,
    y_b: np.ndarray,
    h_b: float,
    p_b: np.ndarray,
    k_b: np.ndarray,
    ynew_b: np.ndarray,
) -> tuple[float, float, float, float]:
    """:func:`step4` of two independent steps ("lanes" a and b) in lockstep: stage s of
    one, then stage s of the other, all in registers.

    Each stage of a step waits for the previous one (its square roots and divisions:
    the stages are latency-bound); two independent chains leave the processor the other
    one to work on meanwhile.  Each lane's operations are those of :func:`step4`, in the
    same order (the same :func:`_stage4`), so each gives :func:`step4`'s bits.  The
    parameters are :func:`step4`'s, once for each lane; both must describe a plane slope
    with a constant balance law (:data:`carving.core.system.PLANE`: the stages are then
    straight-line code; on a terrain or a schedule they would be wrong).  Inlined, so that
    the caller's lanes stay in one block of code.

    Returns
    -------
    tuple of float
        ``(cos(β_a + h_a), sin(β_a + h_a), cos(β_b + h_b), sin(β_b + h_b))``.
    """
    ca = math.cos(beta_a + h_a)
    sa = math.sin(beta_a + h_a)
    cb = math.cos(beta_b + h_b)
    sb = math.sin(beta_b + h_b)
    z = (0.0, 0.0, 0.0, 0.0)  # the rows a stage does not use
    a0 = (k_a[0, 0], k_a[0, 1], k_a[0, 2], k_a[0, 3])
    b0 = (k_b[0, 0], k_b[0, 1], k_b[0, 2], k_b[0, 3])
    a = (beta_a, cb_a, sb_a, (y_a[0], y_a[1], y_a[2], y_a[3]), h_a, p_a, PLANE)
    b = (beta_b, cb_b, sb_b, (y_b[0], y_b[1], y_b[2], y_b[3]), h_b, p_b, PLANE)
    _, a1 = _stage4(1, *a, a0, z, z, z, z, z, z, z, z, z, z, z, ca, sa)
    _, b1 = _stage4(1, *b, b0, z, z, z, z, z, z, z, z, z, z, z, cb, sb)
    _, a2 = _stage4(2, *a, a0, a1, z, z, z, z, z, z, z, z, z, z, ca, sa)
    _, b2 = _stage4(2, *b, b0, b1, z, z, z, z, z, z, z, z, z, z, cb, sb)
    _, a3 = _stage4(3, *a, a0, a1, a2, z, z, z, z, z, z, z, z, z, ca, sa)
    _, b3 = _stage4(3, *b, b0, b1, b2, z, z, z, z, z, z, z, z, z, cb, sb)
    _, a4 = _stage4(4, *a, a0, a1, a2, a3, z, z, z, z, z, z, z, z, ca, sa)
    _, b4 = _stage4(4, *b, b0, b1, b2, b3, z, z, z, z, z, z, z, z, cb, sb)
    _, a5 = _stage4(5, *a, a0, a1, a2, a3, a4, z, z, z, z, z, z, z, ca, sa)
    _, b5 = _stage4(5, *b, b0, b1, b2, b3, b4, z, z, z, z, z, z, z, cb, sb)
    _, a6 = _stage4(6, *a, a0, a1, a2, a3, a4, a5, z, z, z, z, z, z, ca, sa)
    _, b6 = _stage4(6, *b, b0, b1, b2, b3, b4, b5, z, z, z, z, z, z, cb, sb)
    _, a7 = _stage4(7, *a, a0, a1, a2, a3, a4, a5, a6, z, z, z, z, z, ca, sa)
    _, b7 = _stage4(7, *b, b0, b1, b2, b3, b4, b5, b6, z, z, z, z, z, cb, sb)
    _, a8 = _stage4(8, *a, a0, a1, a2, a3, a4, a5, a6, a7, z, z, z, z, ca, sa)
    _, b8 = _stage4(8, *b, b0, b1, b2, b3, b4, b5, b6, b7, z, z, z, z, cb, sb)
    _, a9 = _stage4(9, *a, a0, a1, a2, a3, a4, a5, a6, a7, a8, z, z, z, ca, sa)
    _, b9 = _stage4(9, *b, b0, b1, b2, b3, b4, b5, b6, b7, b8, z, z, z, cb, sb)
    _, a10 = _stage4(10, *a, a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, z, z, ca, sa)
    _, b10 = _stage4(10, *b, b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, z, z, cb, sb)
    _, a11 = _stage4(11, *a, a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, z, ca, sa)
    _, b11 = _stage4(11, *b, b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, z, cb, sb)
    ya, a12 = _stage4(12, *a, a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, ca, sa)
    yb, b12 = _stage4(12, *b, b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, cb, sb)
    _store4(k_a, ynew_a, ya, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12)
    _store4(k_b, ynew_b, yb, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12)
    return ca, sa, cb, sb


@internal
def error_norm(
    y: np.ndarray, ynew: np.ndarray, k: np.ndarray, h: float, rtol: float, atol: float
) -> float:
    """The error norm of DOP853 over the controlled components: a step is accepted when
    this is ≤ 1.

    With ``e₅`` and ``e₃`` the embedded error estimates scaled by ``atol + rtol·max(|y|,
    |ynew|)``, it is ``h ‖e₅‖² / sqrt(n (‖e₅‖² + 0.01 ‖e₃‖²))`` (Hairer, Nørsett &
    Wanner, sec. II.10): of order 8 for small steps, and kept from being too optimistic
    for large ones by the third-order estimate.
    """
    err5 = 0.0
    err3 = 0.0
    for i in range(N_STATE):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = (
            E5_0 * k[0, i]
            + E5_5 * k[5, i]
            + E5_6 * k[6, i]
            + E5_7 * k[7, i]
            + E5_8 * k[8, i]
            + E5_9 * k[9, i]
            + E5_10 * k[10, i]
            + E5_11 * k[11, i]
        )
        a3 = (
            E3_0 * k[0, i]
            + E3_5 * k[5, i]
            + E3_6 * k[6, i]
            + E3_7 * k[7, i]
            + E3_8 * k[8, i]
            + E3_9 * k[9, i]
            + E3_10 * k[10, i]
            + E3_11 * k[11, i]
        )
        err5 += (a5 / sc) ** 2
        err3 += (a3 / sc) ** 2
    if err5 == 0.0 and err3 == 0.0:
        return 0.0
    return abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * N_STATE)


@internal
def dense_coefficients(
    beta: float,
    cb: float,
    sb: float,
    y: np.ndarray,
    ynew: np.ndarray,
    k: np.ndarray,
    h: float,
    p: np.ndarray,
    ytmp: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` (8, n) with the monomial coefficients of the step's continuous extension.

    Evaluates the three extra stages (rows 13..15 of ``k``; :data:`DENSE_STAGES` more
    right-hand sides).  The extension of Hairer's DOP853 is, with ``Δ = ynew − y``,
    ``r₀ = Δ``, ``r₁ = h f₀ − Δ``, ``r₂ = 2Δ − h (f₀ + f₁)`` and ``r₃..r₆`` from the
    weights ``D``::

        y + θ(r₀ + (1 − θ)(r₁ + θ(r₂ + (1 − θ)(r₃ + θ(r₄ + (1 − θ)(r₅ + θ r₆))))))

    expanded here into powers of θ.
    """
    n = y.shape[0]
    for i in range(n):
        ytmp[i] = y[i] + h * (
            A13_0 * k[0, i]
            + A13_6 * k[6, i]
            + A13_7 * k[7, i]
            + A13_8 * k[8, i]
            + A13_9 * k[9, i]
            + A13_10 * k[10, i]
            + A13_11 * k[11, i]
            + A13_12 * k[12, i]
        )
    c, s_ = offset_trig(cb, sb, beta, C13 * h)
    rhs_trig(c, s_, ytmp, p, k[13])
    for i in range(n):
        ytmp[i] = y[i] + h * (
            A14_0 * k[0, i]
            + A14_5 * k[5, i]
            + A14_6 * k[6, i]
            + A14_7 * k[7, i]
            + A14_10 * k[10, i]
            + A14_11 * k[11, i]
            + A14_12 * k[12, i]
            + A14_13 * k[13, i]
        )
    c, s_ = offset_trig(cb, sb, beta, C14 * h)
    rhs_trig(c, s_, ytmp, p, k[14])
    for i in range(n):
        ytmp[i] = y[i] + h * (
            A15_0 * k[0, i]
            + A15_5 * k[5, i]
            + A15_6 * k[6, i]
            + A15_7 * k[7, i]
            + A15_8 * k[8, i]
            + A15_12 * k[12, i]
            + A15_13 * k[13, i]
            + A15_14 * k[14, i]
        )
    c, s_ = offset_trig(cb, sb, beta, C15 * h)
    rhs_trig(c, s_, ytmp, p, k[15])
    for i in range(n):
        dy = ynew[i] - y[i]
        r0 = dy
        r1 = h * k[0, i] - dy
        r2 = 2.0 * dy - h * (k[0, i] + k[N_STAGES, i])
        r3 = h * (
            D0_0 * k[0, i]
            + D0_5 * k[5, i]
            + D0_6 * k[6, i]
            + D0_7 * k[7, i]
            + D0_8 * k[8, i]
            + D0_9 * k[9, i]
            + D0_10 * k[10, i]
            + D0_11 * k[11, i]
            + D0_12 * k[12, i]
            + D0_13 * k[13, i]
            + D0_14 * k[14, i]
            + D0_15 * k[15, i]
        )
        r4 = h * (
            D1_0 * k[0, i]
            + D1_5 * k[5, i]
            + D1_6 * k[6, i]
            + D1_7 * k[7, i]
            + D1_8 * k[8, i]
            + D1_9 * k[9, i]
            + D1_10 * k[10, i]
            + D1_11 * k[11, i]
            + D1_12 * k[12, i]
            + D1_13 * k[13, i]
            + D1_14 * k[14, i]
            + D1_15 * k[15, i]
        )
        r5 = h * (
            D2_0 * k[0, i]
            + D2_5 * k[5, i]
            + D2_6 * k[6, i]
            + D2_7 * k[7, i]
            + D2_8 * k[8, i]
            + D2_9 * k[9, i]
            + D2_10 * k[10, i]
            + D2_11 * k[11, i]
            + D2_12 * k[12, i]
            + D2_13 * k[13, i]
            + D2_14 * k[14, i]
            + D2_15 * k[15, i]
        )
        r6 = h * (
            D3_0 * k[0, i]
            + D3_5 * k[5, i]
            + D3_6 * k[6, i]
            + D3_7 * k[7, i]
            + D3_8 * k[8, i]
            + D3_9 * k[9, i]
            + D3_10 * k[10, i]
            + D3_11 * k[11, i]
            + D3_12 * k[12, i]
            + D3_13 * k[13, i]
            + D3_14 * k[14, i]
            + D3_15 * k[15, i]
        )
        out[0, i] = y[i]
        out[1, i] = r0 + r1
        out[2, i] = r2 + r3 - r1
        out[3, i] = r4 + r5 - r2 - 2.0 * r3
        out[4, i] = r3 + r6 - 2.0 * r4 - 3.0 * r5
        out[5, i] = r4 + 3.0 * r5 - 3.0 * r6
        out[6, i] = 3.0 * r6 - r5
        out[7, i] = -r6


@internal
def truncate_dense(rc: np.ndarray, theta: float) -> None:
    """Re-express the continuous extension in place for the sub-step [0, θ]: θ → θs
    scales the monomial coefficient ``c_k`` by θᵏ, so that a step cut short by an
    event is described exactly on the part that was kept."""
    for i in range(rc.shape[1]):
        scale = 1.0
        for r in range(1, N_DENSE):
            scale *= theta
            rc[r, i] *= scale


@internal
def dense_component(rc: np.ndarray, i: int, theta: float) -> float:
    """Component i of the continuous extension at fraction θ ∈ [0, 1] of the step."""
    v = rc[N_DENSE - 1, i]
    for r in range(N_DENSE - 2, -1, -1):
        v = v * theta + rc[r, i]
    return v


@internal
def dense_state(rc: np.ndarray, theta: float, out: np.ndarray) -> None:
    """The first ``out.size`` components of the continuous extension at fraction θ."""
    for i in range(out.shape[0]):
        out[i] = dense_component(rc, i, theta)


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
    finite-difference estimate of y'' so that the local error of the pair's order
    is about the tolerance.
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
