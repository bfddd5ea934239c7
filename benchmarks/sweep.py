"""Benchmark of an asymptotic-turn sweep: points per second here, in a local pool and on Dask.

Run from the repository root::

    .venv/bin/python benchmarks/sweep.py                 # 400 points each way
    .venv/bin/python benchmarks/sweep.py --points 100000 # the issue's full 100,000
    .venv/bin/python benchmarks/sweep.py --quick         # smoke mode, 16 points

What is measured: ``carving sweep --compute asymptotic`` over a slope × friction grid
(slope 6°–14°, μ 0.03–0.09, the default SL run, physical root policy) written to a Zarr
store, through the same chunked machinery as the command (:func:`run_study`), three ways:
in this process (``--workers 1``: the compiled loop on all cores), in a local pool of two
processes (the default on this machine; each worker's compiled loop on one thread), and
on a dask.distributed ``LocalCluster`` of two worker processes (one thread each), with
``--chunk`` points per chunk (default 256).  Each point builds its run from the
specification (:func:`carving.analysis.spec_build.build_run` without the shortest-spec
search) and each chunk finds its asymptotic turns together in compiled code
(:func:`carving.analysis.cycle_batch.asymptotic_table`).  The start-up of the pools
(process spawn, loading the compiled core) is excluded: each is warmed with one small
sweep first.  The time of 100,000 points is extrapolated from the rate unless
``--points 100000`` is given.

A reference is measured in the same run, on a sample of the grid's points, one thread:
what one turn of the turn map costs at the analysis' tight tolerances
(:data:`carving.analysis.cycle.TIGHT`, through :func:`carving.core.batch.run_many_serial`),
how many turns a point integrates (``turns_integrated``), and what building a point's
run costs; from them, the rate two fully used cores would reach (``floor``) and the
share of it the sweeps reach.  The machine, its load average before and after, and the
numba threads are reported.  The script never asserts a time; it reports.
The last line of stdout is one JSON object with every number.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from carving.analysis.cycle import TIGHT, TurnMap
from carving.analysis.cycle_batch import asymptotic_table
from carving.analysis.spec_build import build_run
from carving.core import fixed_point as fp
from carving.core.batch import run_many_serial
from carving.studies.executors import DaskCluster, InProcess, LocalPool
from carving.studies.runner import prepare, run_study
from carving.studies.study import study_from_options

#: Points the issue asks to evaluate in under 30 s.
TARGET_POINTS = 100_000
TARGET_SECONDS = 30.0


def grid_study(points: int, chunk: int):  # type: ignore[no-untyped-def]
    """A slope × friction grid of about ``points`` points."""
    n = max(2, round(math.sqrt(points)))
    m = max(1, points // n)
    axes = [f"slope=6:14:{n}", f"mu=0.03:0.09:{m}" if m > 1 else "mu=0.05"]
    return study_from_options(axes, [], "asymptotic", chunk)


def timed_sweep(study, executor, where: Path, name: str) -> float:  # type: ignore[no-untyped-def]
    """Seconds to compute and store ``study`` with ``executor``."""
    out = where / name
    target = prepare(study, str(out), None, overwrite=True)
    start = time.perf_counter()
    run_study(study, target, command="benchmark", version="0", executor=executor, quiet=True)
    return time.perf_counter() - start


def reference(study, sample: int) -> dict[str, float]:  # type: ignore[no-untyped-def]
    """Per-point costs on one thread, on ``sample`` points spread over the grid."""
    index = np.unique(np.linspace(0, study.size - 1, sample).round().astype(int))
    specs = [study.spec(int(i)) for i in index]
    start = time.perf_counter()
    setups = [build_run(spec, shortest=False).setup for spec in specs]
    build = (time.perf_counter() - start) / len(specs)
    asymptotic_table(setups[:2], parallel=False)  # loads the compiled code
    start = time.perf_counter()
    table = asymptotic_table(setups, parallel=False)
    solve = (time.perf_counter() - start) / len(specs)
    # One turn of each point's map from its asymptotic end speed (where there is one).
    maps = [TurnMap.from_setup(s) for s, ok in zip(setups, table.exists, strict=True) if ok]
    v = table.v_end[table.exists]
    m = len(maps)
    args = (
        np.array([t.core_parameters for t in maps]),
        np.array([t.beta_start for t in maps]),
        v**2 * np.array([t.u_factor for t in maps]),
        np.array([t.beta_end for t in maps]),
        np.zeros(m),
        1,
        TIGHT.rtol,
        TIGHT.atol,
        TIGHT.max_step,
        TIGHT.max_steps,
    )
    run_many_serial(*args)
    turn = min(_timed(lambda: run_many_serial(*args)) for _ in range(5)) / m
    # The same turns at the loose options of the kernel's orbit (core/fixed_point.py LOOSE).
    loose = (*args[:6], *(float(x) for x in fp.LOOSE[fp.L_ORBIT]), TIGHT.max_steps)
    loose_turn = min(_timed(lambda: run_many_serial(*loose)) for _ in range(5)) / m
    per_point = float(np.mean(table.turns_integrated[table.exists]))
    return {
        "reference_points": len(specs),
        "reference_exist_fraction": float(np.mean(table.exists)),
        "reference_handed_on": len(table.handed_on),
        "tight_turn_us": turn * 1e6,
        "turns_per_point": per_point,
        "tight_turns_per_point": float(np.mean(table.tight_turns_integrated[table.exists])),
        "loose_turn_us": loose_turn * 1e6,
        "build_ms_per_point": build * 1e3,
        "solve_ms_per_point_1thread": solve * 1e3,
        "floor_points_per_s_2_cores": 2.0 / (build + solve),
    }


def _timed(fn) -> float:  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the rates and their ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=400, help="points of each sweep")
    parser.add_argument("--chunk", type=int, default=256, help="points per chunk")
    parser.add_argument("--quick", action="store_true", help="16 points (smoke test)")
    args = parser.parse_args(argv)
    points = 16 if args.quick else args.points
    study = grid_study(points, chunk=max(1, min(args.chunk, points // 4)))
    warm = grid_study(4, chunk=2)
    where = Path(tempfile.mkdtemp(prefix="carving-bench-sweep-"))
    result: dict[str, float | int | str] = {
        "points": study.size,
        "chunk_points": study.chunk_points,
        "machine_cores": _cores(),
        "machine_processor": _processor(),
        "numba_threads": numba.get_num_threads(),
        "load_average_before": " ".join(f"{x:.2f}" for x in os.getloadavg()),
    }
    try:
        timed_sweep(warm, InProcess(), where, "warm.zarr")
        result.update(reference(study, 32 if args.quick else 256))
        result["local_1_s"] = timed_sweep(study, InProcess(), where, "one.zarr")

        class WarmPool(LocalPool):
            """A pool kept open across two sweeps (the first warms it)."""

            def close(self) -> None:
                """Keep the processes."""

        pool = WarmPool(2)
        timed_sweep(warm, pool, where, "warm-pool.zarr")
        result["local_pool_2_s"] = timed_sweep(study, pool, where, "pool.zarr")
        LocalPool.close(pool)
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:  # fmt: skip
            timed_sweep(warm, DaskCluster(cluster.scheduler_address), where, "warm-dask.zarr")
            result["dask_2_s"] = timed_sweep(
                study, DaskCluster(cluster.scheduler_address), where, "dask.zarr"
            )
    finally:
        shutil.rmtree(where, ignore_errors=True)
    for key in ("local_1", "local_pool_2", "dask_2"):
        result[f"{key}_points_per_s"] = study.size / float(result[f"{key}_s"])
    best = max(float(result[f"{k}_points_per_s"]) for k in ("local_1", "local_pool_2"))
    result["dask_to_local_pool_ratio"] = float(result["dask_2_points_per_s"]) / float(
        result["local_pool_2_points_per_s"]
    )
    result["pool_to_one_process_ratio"] = float(result["local_pool_2_points_per_s"]) / float(
        result["local_1_points_per_s"]
    )
    result["seconds_for_100000_local"] = TARGET_POINTS / best
    result["best_to_floor_ratio"] = best / float(result["floor_points_per_s_2_cores"])
    result["load_average_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    for k, v in result.items():
        print(f"{k:32} {v:.4g}" if isinstance(v, float) else f"{k:32} {v}")
    verdict = "meets" if float(result["seconds_for_100000_local"]) < TARGET_SECONDS else "misses"
    print(f"100,000 asymptotic turns locally: {verdict} the {TARGET_SECONDS:g} s target")
    print(json.dumps(result))
    return 0


def _cores() -> int:
    return os.cpu_count() or 1


def _processor() -> str:
    """The CPU's model name (from /proc/cpuinfo on Linux), else what platform knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


if __name__ == "__main__":
    sys.exit(main())
