"""Benchmark of the compiled fixed-point kernel alone: CPU per point, turns per point.

Run from the repository root::

    .venv/bin/python benchmarks/fixed_point.py                # 2500 points, 3 repeats
    .venv/bin/python benchmarks/fixed_point.py --points 10000 --repeats 2
    .venv/bin/python benchmarks/fixed_point.py --quick        # smoke mode, 36 points

What is measured: the asymptotic turns of a slope × friction grid (slope 6°–14°,
μ 0.03–0.09, the default SL run; the grid of ``benchmarks/sweep.py`` and of the issue's
``carving sweep --vary slope=6:14:317 --vary mu=0.03:0.09:316``), on one thread, with
every run built beforehand (no Python per point inside the timing):

* ``kernel``: :func:`carving.core.fixed_point.asymptotic_kernel` over every run (the
  orbit, the estimate, the tight turns and the count of each), its points per second,
  and the turns it integrates a point (all, and at the tight options);
* ``scan``: :func:`carving.core.fixed_point.scan_kernel` over the runs the kernel leaves
  undecided (those with no asymptotic turn), on the grid the per-run analysis scans;
* ``table``: :func:`carving.analysis.cycle_batch.asymptotic_table` of the same runs (the
  kernel, the scan and the Python around them that a sweep's chunk runs);
* one turn of the turn map at v* at the tight options (:data:`carving.analysis.cycle.TIGHT`)
  and at the loose options of the kernel's orbit (``LOOSE``), in µs.

Each figure is the best of ``--repeats`` (the machine is shared: the best is the least
disturbed).  CPU time of the process is reported as well as wall time.  The script never
asserts a time; it reports.  The last line of stdout is one JSON object with every number.
To compare two versions of the kernel, run the script from each tree in the same shell
command (``PYTHONPATH=<tree>/src``), alternately.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from carving.analysis import cycle_batch
from carving.analysis.cycle import MAX_MAP_SPEED, TIGHT, TurnMap
from carving.analysis.roots import BISECT_MAXITER
from carving.analysis.spec_build import build_run
from carving.core import fixed_point as fp
from carving.core.batch import run_many_serial
from carving.model.setup import MAX_TURNS
from carving.model.spec import RunSpec


def grid_setups(points: int):  # type: ignore[no-untyped-def]
    """The runs of a slope × friction grid of about ``points`` points."""
    n = max(2, round(math.sqrt(points)))
    m = max(2, points // n)
    return [
        build_run(RunSpec.from_mapping({"slope": float(a), "mu": float(mu)}), shortest=False).setup
        for a in np.linspace(6.0, 14.0, n)
        for mu in np.linspace(0.03, 0.09, m)
    ]


def kernel_arrays(setups):  # type: ignore[no-untyped-def]
    """The kernel's ``params`` and ``runs`` of the runs (as ``cycle_batch`` builds them)."""
    maps = [TurnMap.from_setup(s) for s in setups]
    params = np.array([m.core_parameters for m in maps])
    runs = np.array(
        [
            (math.radians(s.initial_traverse_deg), s.initial_speed**2, m.beta_start, m.u_factor,
             m.beta_end, math.radians(math.degrees(m.beta_start)))
            for s, m in zip(setups, maps, strict=True)
        ]
    )  # fmt: skip
    return maps, params, runs


def _kernel(params, runs):  # type: ignore[no-untyped-def]
    return fp.asymptotic_kernel(
        params, runs, tolerance=1e-3, v_cap=MAX_MAP_SPEED, xtol=cycle_batch.XTOL,
        xrtol=cycle_batch.RTOL, max_turns=MAX_TURNS, rtol=TIGHT.rtol, atol=TIGHT.atol,
        h_max=TIGHT.max_step, max_steps=TIGHT.max_steps, parallel=False,
    )  # fmt: skip


def _scan(maps, params, undecided):  # type: ignore[no-untyped-def]
    grids = []
    for k in undecided:
        lo, hi = maps[k].end_speed_range
        hi = min(hi, MAX_MAP_SPEED)
        grids.append(np.linspace(lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo),
                                 cycle_batch.SCAN_GRID))  # fmt: skip
    links = np.array([(maps[k].beta_start, maps[k].u_factor, maps[k].beta_end) for k in undecided])
    return fp.scan_kernel(
        np.ascontiguousarray(params[undecided]), links, np.array(grids), v_cap=MAX_MAP_SPEED,
        max_iter=BISECT_MAXITER, rtol=TIGHT.rtol, atol=TIGHT.atol, h_max=TIGHT.max_step,
        max_steps=TIGHT.max_steps, loose=fp.LOOSE[fp.L_ORBIT], parallel=False,
    )  # fmt: skip


def _best(fn, repeats: int) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Least wall and CPU seconds of ``repeats`` calls of ``fn``."""
    wall, cpu = math.inf, math.inf
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - w0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def _turn_us(maps, params, v, options, repeats: int) -> float:  # type: ignore[no-untyped-def]
    """µs of one turn of each map from v* at the options (rtol, atol, h_max)."""
    m = len(maps)
    args = (params, np.array([t.beta_start for t in maps]), v**2 * np.array([t.u_factor
            for t in maps]), np.array([t.beta_end for t in maps]), np.zeros(m), 1,
            *(float(x) for x in options), TIGHT.max_steps)  # fmt: skip
    run_many_serial(*args)
    return _best(lambda: run_many_serial(*args), repeats)[1] / m * 1e6


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print what it measured."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=2500, help="points of the grid")
    parser.add_argument("--repeats", type=int, default=3, help="timings of each part")
    parser.add_argument("--quick", action="store_true", help="36 points, one repeat")
    args = parser.parse_args(argv)
    points, repeats = (36, 1) if args.quick else (args.points, args.repeats)
    if not 4 <= points <= 10**6:
        parser.error(f"--points: must be in [4, 1000000], got {points}")
    if not 1 <= repeats <= 100:
        parser.error(f"--repeats: must be in [1, 100], got {repeats}")
    load_before = os.getloadavg()
    setups = grid_setups(points)
    maps, params, runs = kernel_arrays(setups)
    _kernel(params[:2], runs[:2])  # loads the compiled code
    scalars = _kernel(params, runs)[0]
    undecided = np.nonzero(scalars[:, fp.K_OUTCOME] != fp.FOUND)[0]
    found = ~np.isin(np.arange(len(setups)), undecided)
    if undecided.size:
        _scan(maps, params, undecided[:1])
    cycle_batch.asymptotic_table(setups[:2], parallel=False)
    n = len(setups)
    kernel_wall, kernel_cpu = _best(lambda: _kernel(params, runs), repeats)
    _scan_wall, scan_cpu = (
        _best(lambda: _scan(maps, params, undecided), repeats) if undecided.size else (0.0, 0.0)
    )
    _table_wall, table_cpu = _best(lambda: cycle_batch.asymptotic_table(setups, parallel=False),
                                  repeats)  # fmt: skip
    fmaps = [m for m, ok in zip(maps, found, strict=True) if ok]
    v = scalars[found, fp.K_V_STAR]
    tight_us = _turn_us(fmaps, params[found], v, (TIGHT.rtol, TIGHT.atol, TIGHT.max_step), repeats)
    loose_us = _turn_us(fmaps, params[found], v, fp.LOOSE[fp.L_ORBIT], repeats)
    result = {
        "points": n,
        "found_fraction": float(found.mean()),
        "turns_per_point": float(scalars[:, fp.K_INTEGRATED].mean()),
        "tight_turns_per_point": float(scalars[:, fp.K_TIGHT].mean()),
        "turns_per_found_point": float(scalars[found, fp.K_INTEGRATED].mean()),
        "tight_turns_per_found_point": float(scalars[found, fp.K_TIGHT].mean()),
        "kernel_us_per_point_cpu": kernel_cpu / n * 1e6,
        "kernel_us_per_point_wall": kernel_wall / n * 1e6,
        "kernel_points_per_s_cpu": n / kernel_cpu,
        "scan_us_per_point_cpu": scan_cpu / n * 1e6,
        "kernel_and_scan_points_per_s_cpu": n / (kernel_cpu + scan_cpu),
        "table_us_per_point_cpu": table_cpu / n * 1e6,
        "table_points_per_s_cpu": n / table_cpu,
        "tight_turn_us": tight_us,
        "loose_turn_us": loose_us,
        "load_average_before": " ".join(f"{x:.2f}" for x in load_before),
        "load_average_after": " ".join(f"{x:.2f}" for x in os.getloadavg()),
    }
    for k, val in result.items():
        print(f"{k:34} {val:.4g}" if isinstance(val, float) else f"{k:34} {val}")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
