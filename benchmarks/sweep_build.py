"""Benchmark of a sweep point's Python cost: building its run and handing it to the kernel.

Run from the repository root::

    .venv/bin/python benchmarks/sweep_build.py                        # this tree, 3600 points
    .venv/bin/python benchmarks/sweep_build.py --src OLD/src --src src --repeats 3
    .venv/bin/python benchmarks/sweep_build.py --quick                # smoke mode, 40 points

What is measured: :func:`carving.studies.points.asymptotic_points` (``parallel=False``, as a
worker of the local pool runs it) on the points of the first chunks of the issue's grid
(``carving sweep --vary slope=6:14:317 --vary mu=0.03:0.09:316 --compute asymptotic``), the
specifications made beforehand by :meth:`carving.studies.study.Study.specs`.  Its time is
split into the compiled kernels (:func:`carving.core.fixed_point.asymptotic_kernel` and
``scan_kernel``, timed by wrapping them) and the rest: building each point's run
(:func:`carving.analysis.spec_build.build_run`, the setup's checks, its parameter vector),
preparing its turn map and reading the table back, all of it Python.  Making the
specifications (``specs``) is timed on its own.

Each ``--src`` is measured in a process of its own (its ``src`` directory first on the path),
the sources alternated ``--repeats`` times in the same run, so that their ratio is measured
under the same load; the fastest pass of the fastest process of each is reported
per point (its parts add up to its total), with the machine and the load average.  Each
process first runs the points once (loading the compiled kernels and the caches of a
worker), then times ``--inner`` passes.  The script never asserts a time.  The
last line of stdout is one JSON object with every number.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

#: The issue's grid (100,172 points).
VARY = ("slope=6:14:317", "mu=0.03:0.09:316")


def measure(points: int, inner: int) -> dict[str, Any]:
    """Time ``asymptotic_points`` on ``points`` points of the grid, in this process."""
    import numpy as np

    from carving.core import fixed_point as fp
    from carving.studies import points as study_points
    from carving.studies.study import study_from_options

    study = study_from_options(list(VARY), [], "asymptotic")
    indices = np.arange(points)
    kernel = [0.0]

    def timed(f: Any) -> Any:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                kernel[0] += time.perf_counter() - t

        return wrapper

    fp.asymptotic_kernel = timed(fp.asymptotic_kernel)  # type: ignore[method-assign]
    fp.scan_kernel = timed(fp.scan_kernel)  # type: ignore[method-assign]
    specs = study.specs(indices)
    study_points.asymptotic_points(specs, parallel=False)  # load kernels and caches
    best: dict[str, float] = {}
    for _ in range(inner):
        t = time.perf_counter()
        specs = study.specs(indices)
        t_specs = time.perf_counter() - t
        kernel[0] = 0.0
        t = time.perf_counter()
        study_points.asymptotic_points(specs, parallel=False)
        total = time.perf_counter() - t
        times = {"specs": t_specs, "total": total, "kernel": kernel[0],
                 "python": total - kernel[0]}  # fmt: skip
        if total < best.get("total", float("inf")):  # the fastest pass, whole
            best = times
    return {f"{k}_us": 1e6 * v / points for k, v in best.items()}


def _child(src: str, points: int, inner: int) -> dict[str, Any]:
    env = {**os.environ, "PYTHONPATH": str(Path(src).resolve())}
    cmd = [sys.executable, __file__, "--child", "--points", str(points), "--inner", str(inner)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--src", action="append", help="a src directory (repeatable; default src)")
    ap.add_argument("--points", type=int, default=3600)
    ap.add_argument("--inner", type=int, default=3, help="timed passes in each process")
    ap.add_argument("--repeats", type=int, default=2, help="processes per source, alternated")
    ap.add_argument("--quick", action="store_true", help="smoke mode: 40 points, once")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.quick:
        args.points, args.inner, args.repeats = 40, 1, 1
    if args.child:
        print(json.dumps(measure(args.points, args.inner)))
        return 0
    # The core benchmark's report helper, so that both name the machine alike.
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from core import cpu_model

    sources = args.src or ["src"]
    if len(set(sources)) != len(sources):
        ap.error("--src: each source directory once")
    load_before = os.getloadavg()
    runs: dict[str, list[dict[str, Any]]] = {s: [] for s in sources}
    for _ in range(args.repeats):
        for src in sources:
            got = _child(src, args.points, args.inner)
            runs[src].append(got)
            print(f"{src}: " + ", ".join(f"{k} {v:.1f}" for k, v in got.items()), flush=True)
    # The fastest process of each source, whole (its parts add up to its total).
    best = {s: min(rs, key=lambda r: r["total_us"]) for s, rs in runs.items()}
    report: dict[str, Any] = {
        "machine": f"{cpu_model()}, {os.cpu_count()} CPUs",
        "python": platform.python_version(),
        "points": args.points,
        "load_before": load_before,
        "load_after": os.getloadavg(),
        "best_us_per_point": best,
        "runs": runs,
    }
    if len(sources) > 1:
        first = best[sources[0]]
        report["ratio_to_first"] = {
            s: {k: first[f"{k}_us"] / b[f"{k}_us"] for k in ("python", "total", "specs")}
            for s, b in best.items()
        }
        for s in sources[1:]:
            r = report["ratio_to_first"][s]
            print(f"{sources[0]} / {s}: python {r['python']:.2f}x, total {r['total']:.2f}x")
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
