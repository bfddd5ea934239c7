"""Benchmark of an asymptotic-turn sweep: points per second here, in a local pool and on Dask.

Run from the repository root::

    .venv/bin/python benchmarks/sweep.py                 # 400 points each way
    .venv/bin/python benchmarks/sweep.py --points 100000 # the issue's full 100,000
    .venv/bin/python benchmarks/sweep.py --points 100000 --ways pool  # the default way only
    .venv/bin/python benchmarks/sweep.py --quick         # smoke mode, 16 points

What is measured: ``carving sweep --compute asymptotic`` over a slope × friction grid
(slope 6°–14°, μ 0.03–0.09, the default SL run, physical root policy) written to a Zarr
store, through the same chunked machinery as the command (:func:`run_study`), three ways:
in this process (``--workers 1``: the compiled loop on all cores), in a local pool of two
processes (the default on this machine; each worker's compiled loop on one thread), and
on a dask.distributed ``LocalCluster`` of two worker processes (one thread each), with
``--chunk`` points per chunk (default: the command's own default,
:func:`carving.studies.study.default_chunk_points`); ``--ways`` picks some of the three.
Each point builds its run from the specification
(:func:`carving.analysis.spec_build.build_run` without the shortest-spec search) and
each chunk finds its asymptotic turns together in compiled code
(:func:`carving.analysis.cycle_batch.asymptotic_table`).  Each way is measured warm:
the start-up of the processes (spawn, imports, loading the compiled core) is excluded.
Every process that computes chunks first runs :func:`warm_process` (a pool's workers as
their initializer, a cluster's through ``Client.run``): a small chunk through the
parallel and the serial batch kernels, and an asymptotic turn through the per-run
analysis that a chunk hands its undecided points to, so that no code the measured sweep
uses is compiled or loaded while it is timed; then a small sweep of the same grid warms
the store's writing.  The time of 100,000 points is extrapolated from the rate unless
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

from carving.analysis.cycle import TIGHT, TurnMap, asymptotic_turn
from carving.analysis.cycle_batch import asymptotic_table
from carving.analysis.spec_build import build_run
from carving.core import fixed_point as fp
from carving.core.batch import run_many_serial
from carving.studies.chunks import compute_chunk
from carving.studies.executors import DaskCluster, InProcess, LocalPool
from carving.studies.runner import prepare, run_study
from carving.studies.study import study_from_options

#: Points the issue asks to evaluate in under 30 s.
TARGET_POINTS = 100_000
TARGET_SECONDS = 30.0
#: The ways a sweep is measured (``--ways``), by their names in the output.
WAYS = {"one": "local_1", "pool": "local_pool_2", "dask": "dask_2"}


def grid_study(points: int, chunk: int | None = None):  # type: ignore[no-untyped-def]
    """A slope × friction grid of about ``points`` points."""
    n = max(2, round(math.sqrt(points)))
    m = max(1, points // n)
    axes = [f"slope=6:14:{n}", f"mu=0.03:0.09:{m}" if m > 1 else "mu=0.05"]
    return study_from_options(axes, [], "asymptotic", chunk)


def warm_process() -> None:
    """Load in this process everything a chunk of the benchmark's sweeps may run: the
    parallel and the serial batch kernels (a chunk of 16 points each way) and the
    per-run analysis :func:`carving.analysis.cycle.asymptotic_turn` (the points a chunk
    hands on), at the grid's steepest, most slippery corner."""
    small = grid_study(16, chunk=16)
    compute_chunk(small, 0, 1, True)
    compute_chunk(small, 0, 1, False)
    asymptotic_turn(build_run(small.spec(small.size - 1), shortest=False).setup)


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
    parser.add_argument("--chunk", type=int, default=None,
                        help="points per chunk (default: the command's default)")  # fmt: skip
    parser.add_argument("--ways", default="one,pool,dask",
                        help="which to measure, of one (this process), pool, dask")  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="16 points (smoke test)")
    args = parser.parse_args(argv)
    ways = [w.strip() for w in args.ways.split(",") if w.strip()]
    if not ways or any(w not in WAYS for w in ways):
        parser.error(f"--ways: a comma-separated list of {', '.join(WAYS)}, got {args.ways!r}")
    points = 16 if args.quick else args.points
    if not 4 <= points <= 10**7:
        parser.error(f"--points: must be in [4, 10000000], got {points}")
    chunk = max(1, points // 4) if args.quick else args.chunk
    study = grid_study(points, chunk)
    # the same grid, thinned (its corners and a spread of its inside): warms the writing
    warm = grid_study(64, chunk=8)
    where = Path(tempfile.mkdtemp(prefix="carving-bench-sweep-"))
    result: dict[str, float | int | str] = {
        "points": study.size,
        "chunk_points": study.points_per_chunk,
        "chunks": study.n_chunks,
        "machine_cores": _cores(),
        "machine_processor": _processor(),
        "numba_threads": numba.get_num_threads(),
        "load_average_before": " ".join(f"{x:.2f}" for x in os.getloadavg()),
    }
    try:
        warm_process()
        result.update(reference(study, 32 if args.quick else 256))
        if "one" in ways:
            timed_sweep(warm, InProcess(), where, "warm.zarr")
            result["local_1_s"] = _report("local_1", timed_sweep(study, InProcess(), where,
                                                                 "one.zarr"))  # fmt: skip
        if "pool" in ways:
            pool = _WarmPool(2)
            timed_sweep(warm, pool, where, "warm-pool.zarr")
            result["local_pool_2_s"] = _report(
                "local_pool_2", timed_sweep(study, pool, where, "pool.zarr")
            )
            LocalPool.close(pool)
        if "dask" in ways:
            result["dask_2_s"] = _report("dask_2", _dask_sweep(study, warm, where))
    finally:
        shutil.rmtree(where, ignore_errors=True)
    measured = [WAYS[w] for w in WAYS if w in ways]
    for key in measured:
        result[f"{key}_points_per_s"] = study.size / float(result[f"{key}_s"])
    local = [
        float(result[f"{k}_points_per_s"]) for k in ("local_1", "local_pool_2") if k in measured
    ]
    if "dask_2" in measured and "local_pool_2" in measured:
        result["dask_to_local_pool_ratio"] = float(result["dask_2_points_per_s"]) / float(
            result["local_pool_2_points_per_s"]
        )
    if "local_1" in measured and "local_pool_2" in measured:
        result["pool_to_one_process_ratio"] = float(result["local_pool_2_points_per_s"]) / float(
            result["local_1_points_per_s"]
        )
    result["load_average_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    for k, v in result.items():
        print(f"{k:32} {v:.4g}" if isinstance(v, float) else f"{k:32} {v}")
    if local:
        best = max(local)
        result["seconds_for_100000_local"] = TARGET_POINTS / best
        result["best_to_floor_ratio"] = best / float(result["floor_points_per_s_2_cores"])
        seconds = float(result["seconds_for_100000_local"])
        how = "measured" if study.size >= TARGET_POINTS else "extrapolated"
        verdict = "meets" if seconds < TARGET_SECONDS else "misses"
        print(f"100,000 asymptotic turns locally ({how}): {seconds:.3g} s, {verdict} the "
              f"{TARGET_SECONDS:g} s target")  # fmt: skip
    print(json.dumps(result))
    return 0


class _WarmPool(LocalPool):
    """A local pool whose workers run :func:`warm_process` as they start, kept open
    across two sweeps (the first warms the writing)."""

    def start(self, study, turns):  # type: ignore[no-untyped-def]
        """Start the workers once, warmed."""
        if self._pool is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            ctx = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx,
                                             initializer=warm_process)  # fmt: skip

    def close(self) -> None:
        """Keep the processes."""


def _dask_sweep(study, warm, where: Path) -> float:  # type: ignore[no-untyped-def]
    """Seconds of ``study`` on a two-worker LocalCluster whose workers ran
    :func:`warm_process` and a warm-up sweep first."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:  # fmt: skip
        with Client(cluster.scheduler_address) as client:
            client.run(warm_process)
        timed_sweep(warm, DaskCluster(cluster.scheduler_address), where, "warm-dask.zarr")
        return timed_sweep(study, DaskCluster(cluster.scheduler_address), where, "dask.zarr")


def _report(name: str, seconds: float) -> float:
    """``seconds``, also told on stderr as soon as they are known (a long run's progress)."""
    print(f"{name}: {seconds:.3g} s", file=sys.stderr, flush=True)
    return seconds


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
