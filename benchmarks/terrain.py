"""Benchmark of terrain runs: the cost per turn over a profile, as a ratio to the plane.

Run from the repository root::

    .venv/bin/python benchmarks/terrain.py              # 5 repeats of each run
    .venv/bin/python benchmarks/terrain.py --quick      # 1 repeat
    .venv/bin/python benchmarks/terrain.py --json-only

Each case simulates the default run's turns (the paper's 15° run, 20 turns) on a profile
and, in the same process and interleaved, on the plane, and reports the ratio of the
median time per turn (``simulate_run``, samples and summaries included).  The cases:

* ``constant``: ``constant:total=800``, the terrain branch of the compiled core with the
  same trajectory as the plane (the cost of evaluating α(s) and κ(s));
* ``gradient``: ``gradient:to=10,length=40,at=20`` (the slope flattens under the run).

The machine may be shared (it says so: the load average), so only the ratios measured in
the same run are meaningful.  The script never asserts a time; the last line of stdout is
one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import carving
from carving.analysis.spec_build import build_run
from carving.model.terrain import shape_profile

CASES = {
    "constant": "constant:total=800",
    "gradient": "gradient:to=10,length=40,at=20",
}


def machine() -> dict[str, object]:
    """Where the numbers were measured."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "load_average_1min": load[0],
    }


def per_turn(setup: carving.RunSetup) -> float:
    """Seconds per turn of one simulation of ``setup``."""
    t0 = time.perf_counter()
    result = carving.simulate_run(setup)
    return (time.perf_counter() - t0) / len(result.turns)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one repeat")
    parser.add_argument("--repeat", type=int, default=5, help="repeats of each run")
    parser.add_argument("--json-only", action="store_true", help="print the JSON line only")
    args = parser.parse_args()
    repeat = 1 if args.quick else max(args.repeat, 1)
    plane = build_run({}).setup
    report: dict[str, object] = {"machine": machine(), "repeat": repeat}
    for name, text in CASES.items():
        terrain = plane.with_changes(terrain=shape_profile(text, plane.parameters.slope_deg))
        per_turn(plane)  # warm the compiled core and the caches up
        per_turn(terrain)
        t_plane, t_terrain = [], []
        for _ in range(repeat):  # interleaved, so that a change of load hits both
            t_plane.append(per_turn(plane))
            t_terrain.append(per_turn(terrain))
        report[f"{name}_plane_turn_ms"] = 1e3 * statistics.median(t_plane)
        report[f"{name}_terrain_turn_ms"] = 1e3 * statistics.median(t_terrain)
        report[f"{name}_ratio"] = statistics.median(t_terrain) / statistics.median(t_plane)
        if not args.json_only:
            print(
                f"{name:9s} {text:34s} plane {report[f'{name}_plane_turn_ms']:.2f} ms/turn, "
                f"terrain {report[f'{name}_terrain_turn_ms']:.2f} ms/turn: ratio "
                f"{report[f'{name}_ratio']:.2f}"
            )
    print(json.dumps(report))


if __name__ == "__main__":
    main()
