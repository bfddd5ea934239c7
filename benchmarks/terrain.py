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
* ``gradient``: ``gradient:to=10,length=40,at=20`` (the slope flattens under the run);

and ``core_ratio``: the compiled integration of the first turn alone (``integrate_turn``,
dense output kept), on ``constant:total=800`` against the plane.

The machine may be shared (it says so: the load average), so only the ratios measured in
the same run are meaningful.  The script never asserts a time; the last line of stdout is
one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import time

import numpy as np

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


def core_turn(p: np.ndarray, setup: carving.RunSetup, n: int) -> float:
    """Seconds per compiled integration of the run's first turn with parameters ``p``."""
    from carving.core.system import N_FULL, S_U
    from carving.core.turn import integrate_turn

    solver = carving.SolverOptions()
    y0 = np.zeros(N_FULL)
    y0[S_U] = setup.initial_speed**2
    b0, b1 = math.radians(setup.initial_traverse_deg), math.radians(setup.turn_end_deg)
    t0 = time.perf_counter()
    for _ in range(n):
        integrate_turn(p, b0, y0, b1, solver.rtol, solver.atol, solver.max_step,
                       solver.max_steps, True)  # fmt: skip
    return (time.perf_counter() - t0) / n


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
    terrain = plane.with_changes(terrain=shape_profile(CASES["constant"], 15.0))
    p_plane, p_terrain = plane.core_parameters(True), terrain.core_parameters(True)
    n = 20 if args.quick else 200
    core_turn(p_plane, plane, 2)
    core_turn(p_terrain, plane, 2)
    c_plane = [core_turn(p_plane, plane, n) for _ in range(repeat)]
    c_terrain = [core_turn(p_terrain, plane, n) for _ in range(repeat)]
    report["core_plane_turn_ms"] = 1e3 * statistics.median(c_plane)
    report["core_terrain_turn_ms"] = 1e3 * statistics.median(c_terrain)
    report["core_ratio"] = statistics.median(c_terrain) / statistics.median(c_plane)
    if not args.json_only:
        print(
            f"core      first turn, integrate_turn only     plane "
            f"{report['core_plane_turn_ms']:.3f} ms, terrain {report['core_terrain_turn_ms']:.3f}"
            f" ms: ratio {report['core_ratio']:.2f}"
        )
    print(json.dumps(report))


if __name__ == "__main__":
    main()
