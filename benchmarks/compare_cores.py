"""The batch core of two source trees timed against each other, alternately, on this machine.

Run from the repository root, with the other tree exported from git::

    mkdir -p /tmp/old && git archive <commit> src | tar -x -C /tmp/old
    .venv/bin/python benchmarks/compare_cores.py /tmp/old/src src --rounds 3

Each round runs one fresh process per tree, in turn (the first call of each loads its
numba cache or compiles; it is not timed).  A process times 10,000 turns of the 15° run
of ``benchmarks/core.py`` (v₀ = linspace(0.5, 0.95)) through
:func:`carving.core.batch.run_many_serial` (thread CPU time and wall time: on a shared
machine the CPU time of one thread is the steadier measure of the code) and through
:func:`carving.core.batch.run_many` on all threads (wall time), ``--repeats`` times, and
reports its best and median, with the load average.  It also checks that both trees
give the same end speeds, bit for bit.  The script never asserts a time; it reports.
The last line of stdout is one JSON object with every number.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

#: What one process measures (argv: repeats, the .npy file for its end speeds).
CHILD = r"""
import json, math, os, statistics, sys, time
import numpy as np
from carving.core.batch import run_many, run_many_serial
from carving.core.system import pack_parameters
m = 10_000
p = pack_parameters(math.tan(math.radians(15.0)), 0.04, 0.0325)
args = (np.tile(p, (m, 1)), np.full(m, 0.3 * math.pi), np.linspace(0.5, 0.95, m) ** 2,
        np.full(m, 0.9 * math.pi), np.zeros(m), 1, 1e-10, 1e-12, math.radians(10.0), 10_000)
np.save(sys.argv[2], run_many_serial(*args)[0])
run_many(*args)
t = {"serial_cpu": [], "serial_wall": [], "parallel_wall": []}
for _ in range(int(sys.argv[1])):
    w, c = time.perf_counter(), time.thread_time()
    run_many_serial(*args)
    t["serial_cpu"].append(time.thread_time() - c)
    t["serial_wall"].append(time.perf_counter() - w)
    w = time.perf_counter()
    run_many(*args)
    t["parallel_wall"].append(time.perf_counter() - w)
out = {k: {"best": min(v), "median": statistics.median(v)} for k, v in t.items()}
print(json.dumps({"load": os.getloadavg()[0], **out}))
"""


def measure(src: Path, repeats: int, speeds: Path) -> dict[str, Any]:
    """One fresh process on the tree ``src``; its JSON line."""
    env = {**os.environ, "PYTHONPATH": str(src.resolve())}
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(repeats), str(speeds)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or [""])[-1]
        raise SystemExit(f"compare_cores.py: the core in {src} failed: {last}")
    line: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return line


def main(argv: list[str] | None = None) -> int:
    """Alternate the two trees, print each process's numbers, then the medians' ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path, help="the src directory of the reference tree")
    parser.add_argument("new", type=Path, help="the src directory of the tree measured")
    parser.add_argument("--rounds", type=int, default=3, help="processes per tree")
    parser.add_argument("--repeats", type=int, default=3, help="timings per process")
    args = parser.parse_args(argv)
    for src in (args.old, args.new):
        if not (src / "carving" / "core" / "batch.py").is_file():
            parser.error(f"{src} is not a src directory of carving (no carving/core/batch.py)")
    if args.rounds < 1 or args.repeats < 1:
        parser.error("--rounds and --repeats must be at least 1")
    runs: dict[str, list[dict[str, Any]]] = {"old": [], "new": []}
    with tempfile.TemporaryDirectory() as tmp:
        files = {k: Path(tmp) / f"{k}.npy" for k in runs}
        for _ in range(args.rounds):
            for key, src in (("old", args.old), ("new", args.new)):
                runs[key].append(measure(src, args.repeats, files[key]))
                print(key, json.dumps(runs[key][-1]))
        import numpy as np

        same = bool(np.array_equal(np.load(files["old"]), np.load(files["new"])))
    result: dict[str, Any] = {"rounds": args.rounds, "bitwise_same_end_speeds": same}
    for what in ("serial_cpu", "serial_wall", "parallel_wall"):
        medians = {k: statistics.median(r[what]["median"] for r in runs[k]) for k in runs}
        for key, value in medians.items():
            result[f"{key}_{what}_median_s"] = value
        result[f"{what}_old_over_new"] = medians["old"] / medians["new"]
    loads = [r["load"] for rs in runs.values() for r in rs]
    result["load_range"] = [min(loads), max(loads)]
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
