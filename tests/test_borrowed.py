"""Views without numba's reference count (carving.core.borrowed) and the batch loops on them."""

from __future__ import annotations

import math

import numpy as np

from carving.core.batch import CHUNK, run_many, run_many_serial, run_one
from carving.core.borrowed import borrowed
from carving.core.jit import jit
from carving.core.system import pack_parameters


@jit
def _write_through(a: np.ndarray) -> float:
    """Writes through a borrowed view and a row cut from it; returns what the owner reads."""
    v = borrowed(a)
    v[0, 1] = 7.0
    row = v[1]
    row[0] = -3.0
    return a[0, 1] + a[1, 0]


def test_a_borrowed_view_is_the_same_memory() -> None:
    a = np.zeros((2, 2))
    assert _write_through(a) == 4.0
    assert a.tolist() == [[0.0, 7.0], [-3.0, 0.0]]
    assert borrowed(a) is a  # from Python: the array itself


def test_batch_loops_equal_run_one_bitwise_across_chunk_edges() -> None:
    """Runs that share a chunk's work arrays (and runs past a chunk's end) give run_one's
    results bit for bit, whatever ran before them in the same arrays."""
    m = 2 * CHUNK + 3
    rng = np.random.default_rng(9)
    slope = rng.uniform(8.0, 30.0, m)
    p = pack_parameters(np.tan(np.radians(slope)), 0.04, 0.0325).reshape(m, -1)
    beta_ini = np.full(m, 0.3 * math.pi)
    beta_fin = np.full(m, 0.9 * math.pi)
    u_ini = rng.uniform(0.05, 1.2, m) ** 2  # some end early (events), some complete
    steering = rng.uniform(0.0, 0.1, m)
    opts = (1e-10, 1e-12, math.radians(10.0), 10_000)
    serial = run_many_serial(p, beta_ini, u_ini, beta_fin, steering, 3, *opts)
    parallel = run_many(p, beta_ini, u_ini, beta_fin, steering, 3, *opts)
    single = [
        run_one(p[i], beta_ini[i], u_ini[i], beta_fin[i], steering[i], 3, *opts) for i in range(m)
    ]
    for out in (serial, parallel):
        for column, expected in zip(out, zip(*single, strict=True), strict=True):
            assert np.array_equal(column, np.array(expected))
    codes = serial[1]
    assert (codes == 0).any() and (codes != 0).any()  # both kinds of run were exercised
