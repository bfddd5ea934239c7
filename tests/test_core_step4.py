"""The four-component DOP853 step held in registers (core/dop853.py ``step4``) against the
step on work arrays (``step``) and against a plain evaluation of Hairer's tableau."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from carving.analysis.spec_build import build_run
from carving.core import dop853 as d
from carving.core import system
from carving.core.borrowed import borrowed
from carving.core.system import N_STATE, pack_parameters
from carving.model.spec import RunSpec


# Not cached: numba keys a cache on this file alone, and a cached copy would keep the
# helpers of an older core (the helpers through their module: compiled code finds them
# there once numba is loaded).
@numba.njit(cache=False)
def _both_steps(
    beta: float, y: np.ndarray, h: float, p: np.ndarray, k_arrays: np.ndarray, k_regs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float, float, float, float]:
    """One step from (β, y) by ``step`` and by ``step4``; k rows 0 must hold f(β, y)."""
    cb, sb = math.cos(beta), math.sin(beta)
    n = y.shape[0]
    ytmp, ynew_a, ynew_r = np.empty(n), np.empty(n), np.empty(n)
    ca, sa = d.step(beta, cb, sb, y, h, p, borrowed(k_arrays), ytmp, ynew_a)
    cr, sr = d.step4(beta, cb, sb, y, h, p, borrowed(k_regs), ynew_r)
    return ynew_a, ynew_r, ca, sa, cr, sr


def _parameter_vectors() -> list[np.ndarray]:
    """Plane slopes with and without limits and angulation, a terrain and a schedule: every
    branch of the rates (carving.core.system.state_rates)."""
    vectors = [
        pack_parameters(math.tan(math.radians(15.0)), 0.04, 0.0325),
        pack_parameters(math.tan(math.radians(35.0)), 0.1, 0.07, physical=False),
        pack_parameters(0.3, 0.0, 0.0),
        pack_parameters(0.4, 0.06, 0.03, eta=1.4, offset=0.2, load=0.1, right_turn=False),
        pack_parameters(0.25, 0.05, 0.04, tan_phi_max=2.0, g_max=2.5, R_min=0.2, shear=3.0),
    ]
    for assignments in (
        ["terrain=knoll:height=1.5,length=10,at=4", "slope=12"],
        ["preset=5deg", "angulation_offset=0:0,90:20,180:0"],
    ):
        vectors.append(build_run(RunSpec.from_assignments(assignments)).setup.core_parameters())
    return vectors


def test_the_step_in_registers_gives_the_array_steps_bits() -> None:
    """Over random steps (small and large, past the stop speed, far down a terrain) and every
    kind of parameter vector, step4's stages, solution and end trig equal step's bitwise."""
    rng = np.random.default_rng(853)
    checked = 0
    for p in _parameter_vectors():
        for _ in range(150):
            beta = rng.uniform(0.05, 3.0)
            y = np.array([rng.uniform(-0.01, 2.0), rng.normal(), rng.uniform(0.0, 8.0), 1.0])
            # Steps up to 1.5 rad: the stages past SERIES_MAX / c_s take the library's trig.
            h = float(10.0 ** rng.uniform(-6.0, math.log10(1.5)))
            k_arrays = np.full((d.N_EXTENDED, N_STATE), np.nan)
            system.rhs(beta, y, p, k_arrays[0])
            k_regs = k_arrays.copy()
            ynew_a, ynew_r, ca, sa, cr, sr = _both_steps(beta, y, h, p, k_arrays, k_regs)
            assert ynew_a.tobytes() == ynew_r.tobytes()
            assert k_arrays[: d.N_STAGES + 1].tobytes() == k_regs[: d.N_STAGES + 1].tobytes()
            assert (ca, sa) == (cr, sr)
            checked += np.isfinite(ynew_a).all()
    assert checked > 900  # most steps are finite: the comparison saw real numbers


# The columns of Hairer's DOP853 rows (stage: columns with a non-zero coefficient), summed left
# to right as the literature and scipy write them: a sum of the core associated otherwise
# (a term moved, a bracket added) changes the last bits of some stage, and the test fails.
# (Swapping the first two terms does not: floating-point addition commutes exactly.)
_ROWS = {
    1: [0],
    2: [0, 1],
    3: [0, 2],
    4: [0, 2, 3],
    5: [0, 3, 4],
    6: [0, 3, 4, 5],
    7: [0, 3, 4, 5, 6],
    8: [0, 3, 4, 5, 6, 7],
    9: [0, 3, 4, 5, 6, 7, 8],
    10: [0, 3, 4, 5, 6, 7, 8, 9],
    11: [0, 3, 4, 5, 6, 7, 8, 9, 10],
    12: [0, 5, 6, 7, 8, 9, 10, 11],
}


def _coefficient(s: int, j: int) -> float:
    return float(getattr(d, f"B{j}" if s == 12 else f"A{s}_{j}"))


def _reference_step(
    beta: float, y: np.ndarray, h: float, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A plain Python DOP853 step: each stage's argument summed term by term, left to right,
    cos and sin of the stages as the core takes them (offset_trig; the library's at the
    step's end), the rates from the core's formulas run as Python."""
    cb, sb = math.cos(beta), math.sin(beta)
    c_end, s_end = math.cos(beta + h), math.sin(beta + h)
    k = np.zeros((13, N_STATE))
    k[0] = system.state_rates.py_func(cb, sb, y[0], y[2], p)[:4]
    ynew = np.zeros(N_STATE)
    for s in range(1, 13):
        arg = np.empty(N_STATE)
        for i in range(N_STATE):
            total = _coefficient(s, _ROWS[s][0]) * k[_ROWS[s][0], i]
            for j in _ROWS[s][1:]:
                total = total + _coefficient(s, j) * k[j, i]
            arg[i] = y[i] + h * total
        if s >= 11:
            c, s_ = c_end, s_end
        else:
            c, s_ = d.offset_trig.py_func(cb, sb, beta, d.NODES[s] * h)
        k[s] = system.state_rates.py_func(c, s_, arg[0], arg[2], p)[:4]
        if s == 12:
            ynew = arg
    return ynew, k


@pytest.mark.parametrize("h", [1e-3, 0.05, 0.17, 0.6])
@pytest.mark.parametrize("u0", [1e-9, 0.57**2])
def test_the_compiled_step_sums_its_stages_in_the_tableau_order(h: float, u0: float) -> None:
    """The compiled step (in registers, and on arrays) equals the plain step bit for bit:
    numba contracts no product and sum into a fused multiply-add, so the same operations
    in the same order give the same bits, and another association (almost always) others.

    With u nearly zero a stage's argument ``u + h Σ`` is the sum itself, to the last bit,
    and the rates depend on it: a last bit that moves in a sum shows in the stages (with
    u = 0.57² it is mostly absorbed by the addition of u)."""
    p = pack_parameters(math.tan(math.radians(15.0)), 0.04, 0.0325)
    beta = 0.3 * math.pi
    y = np.array([u0, 0.0, 0.0, 0.0])
    ynew, k = _reference_step(beta, y, h, p)
    k_arrays = np.full((d.N_EXTENDED, N_STATE), np.nan)
    system.rhs(beta, y, p, k_arrays[0])
    assert k_arrays[0].tobytes() == k[0].tobytes()
    k_regs = k_arrays.copy()
    ynew_a, ynew_r, *_ = _both_steps(beta, y, h, p, k_arrays, k_regs)
    for got_y, got_k in ((ynew_a, k_arrays), (ynew_r, k_regs)):
        assert got_y.tobytes() == ynew.tobytes()
        assert got_k[:13].tobytes() == k.tobytes()


@numba.njit(cache=False)
def _rows(yi: float, h: float, ks: np.ndarray) -> np.ndarray:
    """tableau_row for stages 1..12 on the columns of ``ks`` (12, m), element by element."""
    out = np.empty((12, ks.shape[1]))
    for s in range(1, 13):
        for m in range(ks.shape[1]):
            k = ks[:, m]
            out[s - 1, m] = d.tableau_row(
                s, yi, h, k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8], k[9], k[10], k[11]
            )
    return out


def test_every_row_of_the_tableau_is_summed_left_to_right() -> None:
    """Each stage's combination (the one home of the tableau, ``tableau_row``) equals the
    sum written left to right, over random stage values of mixed signs and magnitudes,
    where any other association changes the last bit of most sums."""
    rng = np.random.default_rng(12)
    ks = rng.normal(size=(12, 400)) * 10.0 ** rng.uniform(-3.0, 3.0, (12, 400))
    got = _rows(0.0, 1.0, ks)
    for s in range(1, 13):
        expected = np.zeros(ks.shape[1])
        for m in range(ks.shape[1]):
            total = _coefficient(s, _ROWS[s][0]) * ks[_ROWS[s][0], m]
            for j in _ROWS[s][1:]:
                total = total + _coefficient(s, j) * ks[j, m]
            expected[m] = 0.0 + 1.0 * total
        assert got[s - 1].tobytes() == expected.tobytes(), f"stage {s}"
