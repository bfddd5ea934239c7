"""What the model's extensions (issue 10) cost per turn, as ratios to the plain turn.

Run from the repository root::

    .venv/bin/python benchmarks/extensions.py            # about 20 s
    .venv/bin/python benchmarks/extensions.py --quick    # smoke mode, a few seconds

Each extension has its own section (a function ``bench_<name>(quick) -> dict``, listed in
:data:`SECTIONS`), which times runs with the extension and the same runs without it in one
interleaved measurement, so that the ratio is robust against the load of a shared machine.

``transitions`` (docs/transitions.md): the paper's steered run (20°, Δβ = 45°, 20 turns,
the batch core :func:`carving.core.linked.run_one_linked`) with the instantaneous
transition of eqs. str1, str2 (the reference), with a straight crossover of 0.2 T_sc, with a
skidded phase (C = 0.5, the default) and with both; and the instantaneous transition through
:func:`carving.core.batch.run_one` (the link of today's runs), which must cost the same.

Times are the best of several repeats; the script never asserts a time.  The last line of
stdout is one JSON object with every number.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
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
from carving.core.linked import run_one_linked, transition_vector
from carving.core.system import N_STATE, P_K, P_MU, P_TAN_ALPHA, S_U
from carving.core.transition_phase import N_SKID, skid_phase
from carving.core.turn import integrate_turn


def measure(
    fns: dict[str, Callable[[], object]], repeat: int, number: int
) -> dict[str, tuple[float, float]]:
    """Best and median seconds per call of each function, the repeats interleaved."""
    timers = {name: timeit.Timer(fn) for name, fn in fns.items()}
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeat):
        for name, t in timers.items():
            times[name].append(t.timeit(number) / number)
    return {name: (min(ts), statistics.median(ts)) for name, ts in times.items()}


# --- transitions ------------------------------------------------------------------------------
def bench_transitions(quick: bool) -> dict[str, Any]:
    """Cost per turn of the finite transitions against the instantaneous one."""
    setup = carving.run_preset("20deg-steered-45")
    solver = carving.SolverOptions()
    p = setup.core_parameters(True)
    turns = setup.turns
    steer = math.radians(setup.transition.steering_deg)
    start = (math.radians(setup.initial_traverse_deg), setup.initial_speed**2,
             math.radians(setup.turn_end_deg))  # fmt: skip
    tol = (solver.rtol, solver.atol, solver.max_step, solver.max_steps)
    crossover = 0.2  # T_sc
    variants = {
        "instantaneous": transition_vector(steer),
        "crossover": transition_vector(steer, crossover),
        "skidded": transition_vector(steer, 0.0, 0.0, 0.5),
        "crossover+skidded": transition_vector(steer, crossover, 0.0, 0.5),
    }
    fns: dict[str, Callable[[], object]] = {
        name: (lambda tr=tr: run_one_linked(p, *start, tr, turns, *tol))
        for name, tr in variants.items()
    }
    fns["run_one (today's link)"] = lambda: run_one(p, *start, steer, turns, *tol)
    ends = {name: fn() for name, fn in fns.items()}  # compiles, and the outcome of each
    repeat, number = (3, 5) if quick else (15, 40)
    timed = measure(fns, repeat, number)
    ref = timed["instantaneous"][0]
    # A load-independent measure too: the steps of one skidded phase (each step costs 12
    # evaluations of its right-hand side: RK4 with step doubling) and of one carving turn
    # (12 stages of DOP853 per step).
    out = np.empty(N_SKID)
    _status, skid_steps = skid_phase(
        0.8**2, steer, math.pi - start[2] + steer, float(p[P_TAN_ALPHA]), float(p[P_MU]),
        float(p[P_K]), 0.5, 0.0, solver.rtol, solver.atol, solver.max_steps, out,
    )  # fmt: skip
    y = np.zeros(N_STATE)
    y[S_U] = 0.8**2
    turn = integrate_turn(p, math.pi - start[2] + steer, y, start[2], *tol, False)
    return {
        "run": "20deg-steered-45 (alpha = 20 deg, steering 45 deg), batch core",
        "turns": turns,
        "crossover_T_sc": crossover,
        "lateral_resistance": 0.5,
        "per_turn_s": {k: v[0] / turns for k, v in timed.items()},
        "median_per_turn_s": {k: v[1] / turns for k, v in timed.items()},
        "ratio_to_instantaneous": {k: v[0] / ref for k, v in timed.items()},
        "end_speed": {k: math.sqrt(max(float(e[0]), 0.0)) for k, e in ends.items()},  # type: ignore[index]
        "completed": {k: int(e[3]) == turns for k, e in ends.items()},  # type: ignore[index]
        "skid_phase_steps": int(skid_steps),
        "skid_phase_rhs": 12 * int(skid_steps),
        "turn_steps": int(turn.n_steps),
        "turn_rhs": int(turn.n_rhs),
    }


#: The sections, by name (one per extension; each its own function).
SECTIONS: dict[str, Callable[[bool], dict[str, Any]]] = {"transitions": bench_transitions}


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        load = None
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "carving": carving.__version__,
        "load_average": load,
    }


def table(results: dict[str, Any]) -> str:
    """The sections as readable lines."""
    lines = []
    tr = results.get("transitions")
    if tr is not None:
        lines.append(f"transitions: {tr['run']}, {tr['turns']} turns")
        for name, ratio in tr["ratio_to_instantaneous"].items():
            us = tr["per_turn_s"][name] * 1e6
            lines.append(f"  {name:<24} {us:8.1f} us/turn  x{ratio:5.2f}")
        lines.append(
            f"  one skidded phase: {tr['skid_phase_steps']} steps, {tr['skid_phase_rhs']} "
            f"right-hand sides; one carving turn: {tr['turn_steps']} steps, "
            f"{tr['turn_rhs']} right-hand sides"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke mode: few repeats")
    parser.add_argument("--only", choices=sorted(SECTIONS), action="append")
    args = parser.parse_args(argv)
    results: dict[str, Any] = {"machine": machine()}
    for name, bench in SECTIONS.items():
        if args.only is None or name in args.only:
            results[name] = bench(args.quick)
    results["machine"]["load_average_after"] = machine()["load_average"]
    print(table(results))
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
