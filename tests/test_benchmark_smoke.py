"""Smoke tests of ``benchmarks/core.py`` and ``benchmarks/critical.py``: they run, and
their last line is the promised JSON.

Times depend on the machine and its load, so they are only checked for being
positive numbers; the accuracy figure is deterministic and is checked.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("scipy")

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "core.py"

TIME_KEYS = ("batch_10k_seconds",)
RATIO_KEYS = ("turn_speedup_vs_rk45", "turn_speedup_vs_dop853", "batch_speedup_vs_rk45_loop")
REQUIRED_KEYS = (*RATIO_KEYS, *TIME_KEYS, "max_rel_error_vs_dop853")


@pytest.fixture(scope="module")
def report() -> dict:
    """The JSON line of one quick run of the benchmark."""
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--json-only"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines, f"no output; stderr:\n{proc.stderr}"
    # --json-only: the JSON object is the only line, and in every mode the last one.
    assert len(lines) == 1, proc.stdout
    return json.loads(lines[-1])


@pytest.mark.slow
def test_keys_present_and_finite(report: dict) -> None:
    for key in REQUIRED_KEYS:
        assert key in report, key
        value = report[key]
        assert isinstance(value, (int, float)) and not isinstance(value, bool), (key, value)
        assert math.isfinite(value), (key, value)


@pytest.mark.slow
def test_times_and_ratios_positive(report: dict) -> None:
    for key in (*TIME_KEYS, *RATIO_KEYS, "turn_compiled_seconds", "turn_rk45_seconds"):
        assert report[key] > 0.0, (key, report[key])


@pytest.mark.slow
def test_accuracy_against_dop853(report: dict) -> None:
    # Both integrators at rtol = atol = 1e-13 on the same right-hand side: the end
    # speeds of the 15° turns agree far below the tolerance asked of the model.
    assert report["accuracy_same_endings"] is True
    assert report["max_rel_error_vs_dop853"] < 1e-9


@pytest.mark.slow
def test_quick_mode_skips_startup(report: dict) -> None:
    assert report["quick"] is True
    assert report["second_run_seconds"] is None
    assert report["machine"]["cpu_count"] >= 1


# --- benchmarks/critical.py -------------------------------------------------------------------
CRITICAL_SCRIPT = ROOT / "benchmarks" / "critical.py"
CRITICAL_KEYS = (
    "critical_table_seconds",
    "reference_seconds_scaled",
    "speedup_vs_scipy",
    "max_abs_alpha_diff_vs_reference_deg",
)
#: carving and the scipy reference each find α_c by Brent's method to 1e-6°, so two
#: correct searches agree to 2e-6°; this leaves room above that (the benchmark's
#: AGREEMENT_TOL_DEG).  They take the same steps, so in practice they agree to ~1e-13°.
ALPHA_AGREEMENT_DEG = 1e-5


@pytest.fixture(scope="module")
def critical_report() -> dict:
    """The JSON line of one quick run of the critical-gradient benchmark."""
    proc = subprocess.run(
        [sys.executable, str(CRITICAL_SCRIPT), "--quick", "--json-only"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    return json.loads(lines[-1])


@pytest.mark.slow
def test_critical_benchmark_report(critical_report: dict) -> None:
    r = critical_report
    for key in CRITICAL_KEYS:
        value = r.get(key)
        assert isinstance(value, (int, float)) and not isinstance(value, bool), (key, value)
        assert math.isfinite(value), (key, value)
    # Times and the ratio are only checked for being positive: they depend on the machine.
    for key in ("critical_table_seconds", "reference_seconds_scaled", "speedup_vs_scipy"):
        assert r[key] > 0.0, (key, r[key])
    assert r["reference_entries_run"] >= 1
    # The six α_c of fig-cgrad lie between the paper's gentle and steep slopes, and
    # each Φ_max at α_c is Φ_c = 70° (α_c is found to 1e-6°, so Φ_max to well below 1e-3°).
    alphas = r["alpha_c_deg"]
    assert len(alphas) == 6, alphas
    for alpha in alphas:
        assert isinstance(alpha, float) and 5.0 < alpha < 30.0, alphas
    assert all(abs(phi - 70.0) < 1e-3 for phi in r["phi_max_deg"]), r["phi_max_deg"]
    assert len(r["fits"]) == 2
    for fit in r["fits"]:
        assert all(math.isfinite(fit[k]) for k in ("slope", "intercept")), fit
    # Same search, same equations: the reference's α_c matches carving's.
    assert 0.0 <= r["max_abs_alpha_diff_vs_reference_deg"] < ALPHA_AGREEMENT_DEG
