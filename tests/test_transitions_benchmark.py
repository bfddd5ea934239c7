"""Smoke test of ``benchmarks/extensions.py`` (the transitions' section): it runs and
reports every number as JSON; no time is asserted."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_extensions_benchmark_reports_the_transitions() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "extensions.py"), "--quick"],
        capture_output=True, text=True, env=env, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout.strip().splitlines()[-1])
    tr = data["transitions"]
    assert set(tr["ratio_to_instantaneous"]) == {
        "instantaneous", "crossover", "skidded", "crossover+skidded", "run_one (today's link)",
    }  # fmt: skip
    assert all(tr["completed"].values())
    # The instantaneous link through either entry point is the same run.
    assert tr["end_speed"]["instantaneous"] == tr["end_speed"]["run_one (today's link)"]
    assert tr["skid_phase_steps"] > 0 and tr["turn_steps"] > 0
