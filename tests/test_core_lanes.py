"""The batch core's two lanes (core/batch.py ``run_lanes``, core/dop853.py ``step4x2``)
against the scalar path (``run_one``: core/turn.py ``integrate_turn_in`` one turn at a time)
and against the step on work arrays (``step``), bit for bit."""

from __future__ import annotations

import math

import numba
import numpy as np

from carving.analysis.spec_build import build_run
from carving.core import dop853 as d
from carving.core import system
from carving.core.batch import CHUNK, run_many, run_many_serial, run_one
from carving.core.borrowed import borrowed
from carving.core.events import COMPLETED, STEP_LIMIT
from carving.core.system import N_STATE, pack_parameters
from carving.model.spec import RunSpec


# Not cached: numba keys a cache on this file alone (see tests/test_core_step4.py).
@numba.njit(cache=False)
def _two_lanes(
    beta: np.ndarray, y: np.ndarray, h: np.ndarray, p: np.ndarray, k: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lanes 0 and 1 stepped together by ``step4x2`` and each alone by ``step`` (rows 2, 3
    of ``k`` hold copies of rows 0, 1); the new states (4, n) and end cos, sin (4, 2)."""
    ynew = np.empty((4, N_STATE))
    trig = np.empty((4, 2))
    cs = np.cos(beta)
    sn = np.sin(beta)
    ca, sa, cb, sb = d.step4x2(
        beta[0], cs[0], sn[0], y[0], h[0], p[0], borrowed(k[0]), ynew[0],
        beta[1], cs[1], sn[1], y[1], h[1], p[1], borrowed(k[1]), ynew[1],
    )  # fmt: skip
    trig[0, 0], trig[0, 1], trig[1, 0], trig[1, 1] = ca, sa, cb, sb
    ytmp = np.empty(N_STATE)
    for lane in range(2):
        c, s = d.step(
            beta[lane], cs[lane], sn[lane], y[lane], h[lane], p[lane], borrowed(k[2 + lane]),
            ytmp, ynew[2 + lane],
        )  # fmt: skip
        trig[2 + lane, 0], trig[2 + lane, 1] = c, s
    return ynew, trig, k


def _plane_vectors(rng: np.random.Generator, m: int) -> np.ndarray:
    """m random parameter vectors of plane slopes with constant laws: both root policies,
    both turn directions, angulation, inside-ski load, and limits on about half of them."""
    rows = []
    for _ in range(m):
        limits = {}
        if rng.random() < 0.5:
            limits = {
                "tan_phi_max": rng.uniform(1.0, 4.0),
                "g_max": rng.uniform(1.5, 4.0),
                "R_min": rng.uniform(0.0, 0.4),
                "shear": rng.uniform(1.0, 6.0),
            }
        rows.append(
            pack_parameters(
                math.tan(math.radians(rng.uniform(3.0, 40.0))),
                rng.uniform(0.0, 0.15),
                rng.uniform(0.0, 0.08),
                eta=rng.uniform(0.8, 1.5),
                offset=rng.uniform(-0.1, 0.3),
                load=rng.uniform(0.0, 0.2),
                right_turn=bool(rng.integers(0, 2)),
                physical=bool(rng.integers(0, 2)),
                **limits,
            )
        )
    return np.array(rows)


def test_two_lanes_in_lockstep_give_each_lanes_step_bits() -> None:
    """Over random pairs of steps (different parameters, states and step sizes in the two
    lanes; small and large steps, past the stop speed), each lane of step4x2 gives the
    stages, solution and end trig of the step on work arrays bitwise: a lane's sums
    associated otherwise, or a lane reading the other's inputs, changes some bits."""
    rng = np.random.default_rng(92)
    checked = 0
    for _ in range(400):
        p = _plane_vectors(rng, 2)
        beta = rng.uniform(0.05, 3.0, 2)
        y = np.column_stack(
            [rng.uniform(-0.01, 2.0, 2), rng.normal(size=2), rng.uniform(0, 8, 2), np.ones(2)]
        )
        h = 10.0 ** rng.uniform(-6.0, math.log10(1.5), 2)
        k = np.full((4, d.N_EXTENDED, N_STATE), np.nan)
        for lane in range(2):
            system.rhs(beta[lane], y[lane], p[lane], k[lane, 0])
            k[2 + lane, 0] = k[lane, 0]
        ynew, trig, k = _two_lanes(beta, y, h, p, k)
        rows = d.N_STAGES + 1
        for lane in range(2):
            assert ynew[lane].tobytes() == ynew[2 + lane].tobytes()
            assert k[lane, :rows].tobytes() == k[2 + lane, :rows].tobytes()
            assert trig[lane].tobytes() == trig[2 + lane].tobytes()
        checked += int(np.isfinite(ynew).all())
    assert checked > 300  # most steps are finite: the comparison saw real numbers


def _special_vectors(width: int) -> list[np.ndarray]:
    """A terrain's and an angulation schedule's vectors, zero-padded to ``width``."""
    vectors = []
    for assignments in (
        ["terrain=knoll:height=1.5,length=10,at=4", "slope=12"],
        ["preset=5deg", "angulation_offset=0:0,90:20,180:0"],
    ):
        v = build_run(RunSpec.from_assignments(assignments)).setup.core_parameters()
        vectors.append(v)
    width = max(width, *(v.shape[0] for v in vectors))
    return [np.pad(v, (0, width - v.shape[0])) for v in vectors]


def _scalar(p: np.ndarray, args: tuple) -> list[np.ndarray]:
    """The four outputs of the batch, run by run through the scalar path."""
    bi, u, bf, st, turns, *opts = args
    rows = [run_one(p[i], bi[i], u[i], bf[i], st[i], turns, *opts) for i in range(p.shape[0])]
    return [np.array(column) for column in zip(*rows, strict=True)]


def test_the_lanes_give_the_scalar_paths_bits_over_random_batches() -> None:
    """Random batches (odd and even sizes, across chunk edges, 0 to 4 turns, tolerances and
    step limits that fire, turns that end early, mixed turn lengths, terrain and schedule
    runs in between) give, in both batch loops, run_one's results bit for bit."""
    rng = np.random.default_rng(9)
    codes: set[int] = set()
    sizes = [1, 2, 3, CHUNK - 1, CHUNK + 1, 2 * CHUNK + 3, 5, 7, 40, 57, 9, 64]
    for b, m in enumerate(sizes):
        p = _plane_vectors(rng, m)
        if b % 3 == 2:  # terrain and schedule runs, which run through run_in, among them
            special = _special_vectors(p.shape[1])
            p = np.pad(p, ((0, 0), (0, special[0].shape[0] - p.shape[1])))
            for i in range(m):
                if rng.random() < 0.3:
                    p[i] = special[int(rng.integers(0, 2))]
        beta_ini = rng.uniform(0.1, 0.5 * math.pi, m)
        beta_fin = np.minimum(beta_ini + rng.uniform(0.3, 2.5, m), math.pi - 0.05)
        u_ini = rng.uniform(0.0, 1.5, m) ** 2
        steering = rng.uniform(0.0, 0.15, m) * (rng.random(m) < 0.7)
        turns = int(rng.integers(0, 5))
        opts = (
            10 ** rng.uniform(-12, -6),
            10 ** rng.uniform(-13, -8),
            math.radians(rng.uniform(1, 30)),
            int(rng.integers(3, 300)),
        )
        args = (beta_ini, u_ini, beta_fin, steering, turns, *opts)
        expected = _scalar(p, args)
        for loop in (run_many_serial, run_many):
            for column, reference in zip(loop(p, *args), expected, strict=True):
                assert column.tobytes() == reference.tobytes()
        codes.update(int(c) for c in expected[1])
    # Completed runs, runs ended by events and by the step limit were all compared.
    assert COMPLETED in codes and STEP_LIMIT in codes and len(codes) >= 5
