"""What angulation schedules cost per turn, as ratios to the constant law in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/schedules.py              # full run, about 20 s
    .venv/bin/python benchmarks/schedules.py --quick      # smoke mode, a few seconds
    .venv/bin/python benchmarks/schedules.py --json-only  # only the JSON line

Each section times one turn of the paper's 15° run (Komissarov 2018, sec. "Moderately
steep slope": α = 15°, μ = 0.04, K = 0.0325, from β = 54° with v = 0.57 V_sc to
β = 162°) through the compiled scalar entry point :func:`carving.core.batch.run_one`,
with an extension and without it, interleaved in the same rounds, and reports the ratio
of the best CPU times of this process (noise only ever adds time, so the minimum is the
most reproducible figure; CPU time leaves out the waits for a core on a shared machine,
and only ratios measured in one run mean anything).  The script
never asserts a time.  The last line of stdout is one JSON object with every number.

Sections (one function each, so that each extension adds its own):

* :func:`bench_schedule`: balance laws whose angulation varies through the turn
  (``carving.model.schedules``): a constant schedule (the evaluation's own cost), a
  law per phase (one switch, landed on) and a table with knots inside the turn.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

try:
    import carving
except ImportError:  # not installed: run against the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import carving

from carving.core.batch import run_one
from carving.core.system import N_FULL, S_U
from carving.core.turn import integrate_turn
from carving.model.balance import BalanceLaw
from carving.model.schedules import PhaseSchedule, TableSchedule

#: The turn timed: the 15° run's first turn.
BETA0_DEG, BETA1_DEG, V0 = 54.0, 162.0, 0.57
RTOL, ATOL, MAX_STEP_DEG, MAX_STEPS = 1e-10, 1e-12, 10.0, 200_000


def _turn_timer(p: np.ndarray) -> Callable[[], object]:
    b0, b1 = math.radians(BETA0_DEG), math.radians(BETA1_DEG)
    h = math.radians(MAX_STEP_DEG)

    def once() -> object:
        return run_one(p, b0, V0 * V0, b1, 0.0, 1, RTOL, ATOL, h, MAX_STEPS)

    return once


def _steps(p: np.ndarray) -> dict[str, int]:
    """Accepted steps and right-hand-side evaluations of the turn (store=False)."""
    y = np.zeros(N_FULL)
    y[S_U] = V0 * V0
    o = integrate_turn(
        p, math.radians(BETA0_DEG), y, math.radians(BETA1_DEG), RTOL, ATOL,
        math.radians(MAX_STEP_DEG), MAX_STEPS, False,
    )  # fmt: skip
    return {"steps": int(o.n_steps), "rhs": int(o.n_rhs), "status": int(o.status)}


def interleaved_best(timers: dict[str, Callable[[], object]], quick: bool) -> dict[str, float]:
    """Best time of one call [s] of each timer, measured in interleaved rounds."""
    for fn in timers.values():
        fn()  # compiled and warm
    number = 20 if quick else 200
    rounds = 3 if quick else 15
    best = dict.fromkeys(timers, math.inf)
    for _ in range(rounds):
        for name, fn in timers.items():
            # CPU time of this process: on a shared machine the wall time also counts
            # the time the process waits for a core, which swamps a turn's 0.1 ms.
            t = timeit.Timer(fn, timer=time.process_time).timeit(number=number) / number
            best[name] = min(best[name], t)
    return best


def bench_schedule(quick: bool) -> dict[str, Any]:
    """The cost per turn of a balance schedule against the constant law η = 1."""
    setup = carving.run_preset("15deg")
    laws = {
        "constant": BalanceLaw(),
        "schedule_constant": BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.0)),
        "schedule_phases": BalanceLaw(eta_schedule=PhaseSchedule(1.0, 1.1)),
        "schedule_table": BalanceLaw(
            eta_schedule=TableSchedule((0.0, 60.0, 120.0, 180.0), (1.0, 1.1, 1.2, 1.0))
        ),
    }
    params = {k: setup.core_parameters(True, law) for k, law in laws.items()}
    best = interleaved_best({k: _turn_timer(p) for k, p in params.items()}, quick)
    out: dict[str, Any] = {"schedule_turn_constant_seconds": best["constant"]}
    for k in laws:
        if k != "constant":
            out[f"{k}_cost_ratio"] = best[k] / best["constant"]
    out["schedule_steps"] = {k: _steps(p) for k, p in params.items()}
    out["schedule_laws"] = {k: law.describe() for k, law in laws.items()}
    return out


#: The sections, in the order they run and print.
SECTIONS: tuple[tuple[str, Callable[[bool], dict[str, Any]]], ...] = (
    ("balance schedules", bench_schedule),
)


def cpu_model() -> str:
    """The processor's name (Linux), else what the platform module knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, Any]:
    """What the numbers were measured on: Python, the platform, the CPU and its load."""
    load = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return {"python": platform.python_version(), "platform": platform.platform(),
            "cpu": cpu_model(), "cpus": os.cpu_count(), "load_average": load}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few rounds (smoke test)")
    parser.add_argument("--json-only", action="store_true", help="print only the JSON line")
    args = parser.parse_args(argv)
    report: dict[str, Any] = {"machine": machine(), "quick": args.quick}
    if not args.json_only:
        m = report["machine"]
        print(f"machine: {m['cpu']}, {m['cpus']} CPUs, load average {m['load_average']}")
    for title, section in SECTIONS:
        r = section(args.quick)
        report.update(r)
        if not args.json_only:
            print(f"== {title}")
            for k, v in r.items():
                if isinstance(v, float):
                    print(f"  {k:40s} {v:.4g}")
                else:
                    print(f"  {k:40s} {v}")
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
