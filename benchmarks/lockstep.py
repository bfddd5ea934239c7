"""Whether two turns stepped in lockstep cost less than two turns one after the other.

Run from the repository root::

    .venv/bin/python benchmarks/lockstep.py            # about 20 s after the first compile
    .venv/bin/python benchmarks/lockstep.py --rounds 1 # one timing of each

A stage of the DOP853 step (:func:`carving.core.dop853._stage4`) waits for the previous
stage's du/dβ: the stage combination, then a square root, a division and another square
root of the closure (``perf annotate`` puts most samples of ``step4`` on the instructions
after them).  Two independent turns whose stages alternate in one function leave the
processor a second chain to work on while one waits.  This script times, for fixed steps of
the paper's 15° run (the chains are dependent from step to step, as in a turn):

* ``sequential``: two turns, one after the other, through :func:`carving.core.dop853.step4`;
* ``interleaved``: the same two turns through :func:`carving.core.dop853.step4x2`, stage s
  of one, then of the other, all in registers (the same stage function, so the same
  operations and the same bits per turn).

It checks that both give the same end states, bit for bit, and prints the time per step of
one turn and the ratio, measured in the same process.  It never asserts a time.  The last
line of stdout is one JSON object.  (The batch core steps two runs this way:
:func:`carving.core.batch.run_lanes`.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

try:
    import carving  # noqa: F401
except ImportError:  # not installed: run against the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numba

from carving.core import dop853
from carving.core.jit import load_numba
from carving.core.system import N_STATE, pack_parameters, rhs

load_numba()  # the core's compiled functions in place, for the kernels below
_step4 = dop853.step4
_step4x2 = dop853.step4x2


@numba.njit(cache=False)
def interleaved(
    steps: int, beta: np.ndarray, y: np.ndarray, h: float, p: np.ndarray, k0: np.ndarray
) -> np.ndarray:
    """The same two turns stepped together through ``step4x2``; their end states."""
    ks = np.empty((2, dop853.N_EXTENDED, N_STATE))
    ys = np.empty((2, N_STATE))
    yn = np.empty((2, N_STATE))
    for lane in range(2):
        for i in range(N_STATE):
            ys[lane, i] = y[lane, i]
            ks[lane, 0, i] = k0[lane, i]
    ba, bb = beta[0], beta[1]
    ca, sa, cb, sb = math.cos(ba), math.sin(ba), math.cos(bb), math.sin(bb)
    for _ in range(steps):
        ca, sa, cb, sb = _step4x2(
            ba, ca, sa, ys[0], h, p, ks[0], yn[0], bb, cb, sb, ys[1], h, p, ks[1], yn[1]
        )
        for lane in range(2):
            for i in range(N_STATE):
                ys[lane, i] = yn[lane, i]
                ks[lane, 0, i] = ks[lane, dop853.N_STAGES, i]
        ba += h
        bb += h
    return ys.copy()


@numba.njit(cache=False)
def sequential(
    steps: int, beta: np.ndarray, y: np.ndarray, h: float, p: np.ndarray, k0: np.ndarray
) -> np.ndarray:
    """The same two turns one after the other through ``step4``; their end states."""
    out = np.empty((2, N_STATE))
    k = np.empty((dop853.N_EXTENDED, N_STATE))
    yl = np.empty(N_STATE)
    ynew = np.empty(N_STATE)
    for lane in range(2):
        b = beta[lane]
        for i in range(N_STATE):
            yl[i] = y[lane, i]
            k[0, i] = k0[lane, i]
        c, s = math.cos(b), math.sin(b)
        for _ in range(steps):
            c, s = _step4(b, c, s, yl, h, p, k, ynew)
            for i in range(N_STATE):
                yl[i] = ynew[i]
                k[0, i] = k[dop853.N_STAGES, i]
            b += h
        for i in range(N_STATE):
            out[lane, i] = yl[i]
    return out


def main(argv: list[str] | None = None) -> int:
    """Time both kernels alternately; print the table, then the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=4, help="timings of each (best kept)")
    parser.add_argument("--steps", type=int, default=20_000, help="steps of each turn a timing")
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.steps < 1:
        parser.error("--rounds and --steps must be at least 1")
    p = pack_parameters(math.tan(math.radians(15.0)), 0.04, 0.0325)
    beta = np.array([0.95, 0.97])
    y = np.zeros((2, N_STATE))
    y[:, 0] = (0.33, 0.36)
    h = 1e-4  # fixed steps that keep both turns in the carving range for --steps steps
    k0 = np.empty((2, N_STATE))
    for lane in range(2):
        rhs(beta[lane], y[lane], p, k0[lane])
    ends = [kernel(50, beta, y, h, p, k0).tobytes() for kernel in (sequential, interleaved)]
    same = ends[0] == ends[1]
    best = {"sequential": math.inf, "interleaved": math.inf}
    for _ in range(args.rounds):
        for name, kernel in (("sequential", sequential), ("interleaved", interleaved)):
            start = time.thread_time()
            kernel(args.steps, beta, y, h, p, k0)
            best[name] = min(best[name], (time.thread_time() - start) / (2 * args.steps))
    result: dict[str, Any] = {
        "seconds_per_turn_step_sequential": best["sequential"],
        "seconds_per_turn_step_interleaved": best["interleaved"],
        "interleaved_speedup": best["sequential"] / best["interleaved"],
        "bitwise_same_end_states": same,
        "load_average": list(os.getloadavg()),
    }
    print(
        f"one turn's step: {best['sequential'] * 1e9:.0f} ns one turn after the other, "
        f"{best['interleaved'] * 1e9:.0f} ns two turns in lockstep "
        f"({result['interleaved_speedup']:.2f}x); bitwise the same: {same}; "
        f"load {result['load_average']}"
    )
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
