"""Smoke test of ``benchmarks/sweep_build.py`` (40 points, two processes of two timed
passes): it runs, splits the time of a chunk's points into the kernels and the Python
around them, and its last line is the promised JSON.

Times depend on the machine and its load: they are only checked for being positive and
for adding up (kernel + python = total), never against a number.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "sweep_build.py"


def test_a_short_run_reports_its_fastest_pass_whole() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    cmd = [sys.executable, str(SCRIPT), "--points", "40", "--inner", "2"]
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
                          check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert (
        report["points"] == 40 and len(report["runs"]["src"]) == 2 and "CPUs" in report["machine"]
    )
    best = report["best_us_per_point"]["src"]
    assert all(best[k] > 0.0 for k in ("specs_us", "total_us", "kernel_us", "python_us"))
    assert abs(best["kernel_us"] + best["python_us"] - best["total_us"]) < 1e-6 * best["total_us"]
