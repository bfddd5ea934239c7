"""The issue's sweep command as a user runs it: wall and CPU time, load, and a timeline.

Run from the repository root::

    .venv/bin/python benchmarks/sweep_command.py                  # 100,172 points, once
    .venv/bin/python benchmarks/sweep_command.py --points 10000 --repeats 3
    .venv/bin/python benchmarks/sweep_command.py --src /path/to/other/src --src src

What is measured: ``carving sweep --vary slope=6:14:N --vary mu=0.03:0.09:M --compute
asymptotic --out h.zarr --quiet`` (N × M about ``--points``; 317 × 316 = 100,172 by
default, the issue's 100,000 asymptotic turns), started as a new process from an empty
directory, with every start-up cost in it (imports, the store, the pool's workers and
their loading of the compiled core; numba's cache is assumed warm: run it once first
after an edit of the core).  For each run: the wall time, the CPU time of the command
and of every process it waited for (its workers), and the load average before and
after.  The timeline is read from the files the sweep leaves: when the store was
written (the newest ``zarr.json`` in it), when the first and the last chunk were
recorded (the chunk record's files), all in seconds from the start.

``--src DIR`` (repeatable) runs the command with ``PYTHONPATH=DIR``, each in turn, so
that two versions of the sources are measured alternately on a shared machine, whose
load moves the times: compare the ratios of runs made next to each other.  The script
never asserts a time; it reports.  The last line of stdout is one JSON list with every
run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The issue's grid: 317 slopes × 316 friction coefficients.
ISSUE_POINTS = 100_172


def grid_words(points: int) -> list[str]:
    """The ``--vary`` words of a slope × friction grid of about ``points`` points."""
    n = max(2, round(math.sqrt(points)))
    m = max(2, round(points / n))
    return ["--vary", f"slope=6:14:{n}", "--vary", f"mu=0.03:0.09:{m}"]


def run_once(src: str, points: int) -> dict[str, float | str]:
    """One run of the command with ``PYTHONPATH=src``, in a new empty directory."""
    where = Path(tempfile.mkdtemp(prefix="carving-bench-command-"))
    words = ["sweep", *grid_words(points), "--compute", "asymptotic", "--out", "h.zarr",
             "--quiet"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(Path(src).resolve())}
    try:
        load_before = os.getloadavg()
        cpu_before = _children_cpu()
        start_wall = time.time()
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "carving.cli.main", *words], cwd=where, env=env,
                       check=True, stdout=subprocess.DEVNULL)  # fmt: skip
        wall = time.perf_counter() - start
        cpu = _children_cpu() - cpu_before
        load_after = os.getloadavg()
        store = where / "h.zarr"
        stamps = sorted(p.stat().st_mtime for p in (where / ".h.zarr.chunks").iterdir())
        written = max(p.stat().st_mtime for p in store.rglob("zarr.json"))
        return {
            "src": src,
            "points": _points(store),
            "chunks": len(stamps),
            "wall_s": wall,
            "cpu_s": cpu,
            "store_written_at_s": written - start_wall,
            "first_chunk_at_s": stamps[0] - start_wall,
            "last_chunk_at_s": stamps[-1] - start_wall,
            "load_before": " ".join(f"{x:.2f}" for x in load_before),
            "load_after": " ".join(f"{x:.2f}" for x in load_after),
        }
    finally:
        shutil.rmtree(where, ignore_errors=True)


def _children_cpu() -> float:
    """CPU seconds of every process this one has waited for (and their waited children)."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _points(store: Path) -> int:
    """Points of the store's grid (from its ``exists`` array's shape)."""
    meta = json.loads((store / "exists" / "zarr.json").read_text())
    return math.prod(meta["shape"])


def main(argv: list[str] | None = None) -> int:
    """Run the command as asked and print each run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=ISSUE_POINTS, help="points of the grid")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each --src")
    parser.add_argument("--src", action="append", default=[],
                        help="sources to run (PYTHONPATH; repeatable, alternated)")  # fmt: skip
    args = parser.parse_args(argv)
    if not 4 <= args.points <= 10**7:
        parser.error(f"--points: must be in [4, 10000000], got {args.points}")
    if not 1 <= args.repeats <= 100:
        parser.error(f"--repeats: must be in [1, 100], got {args.repeats}")
    sources = args.src or [str(Path(__file__).resolve().parents[1] / "src")]
    runs = []
    for _ in range(args.repeats):
        for src in sources:
            r = run_once(src, args.points)
            runs.append(r)
            print(f"{r['src']}: {r['points']} points, {r['chunks']} chunks: wall "
                  f"{r['wall_s']:.1f} s, CPU {r['cpu_s']:.1f} s; store at "
                  f"{r['store_written_at_s']:.2f} s, first chunk at "
                  f"{r['first_chunk_at_s']:.2f} s, last at {r['last_chunk_at_s']:.2f} s; "
                  f"load {r['load_before']} -> {r['load_after']}", flush=True)  # fmt: skip
    print(json.dumps(runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
