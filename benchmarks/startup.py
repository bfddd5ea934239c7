"""Start-up cost of the README's main job: the first run and a warm run, on both paths.

Both paths of the compiled core are measured in the same session, each in fresh processes
of the running interpreter:

* the **compiled core** (``carving.core._aot``, built by ``pip install``: numba compiled
  the run's entry points ahead of time, so a run neither imports numba nor compiles);
* **numba's JIT** (``CARVING_AOT=0``: numba compiles the core on first use and caches it;
  what every install without the compiled core does).

What is measured:

1. **cold**: ``carving run --plot PNG`` (the README's main job) with an empty numba cache
   (``NUMBA_CACHE_DIR`` pointed at a new temporary directory) and an empty matplotlib
   cache (``MPLCONFIGDIR`` likewise), as on a fresh install.  Wall-clock and CPU time
   (user + system of the child), and for the JIT whether the one-line compile notice came
   first on standard error (it is written whenever a process compiles).
2. **warm**: ``carving run`` (table only) with that now-filled cache, the median of
   several runs, on both paths; whether the compiled core's warm run imported numba
   (it should not); likewise ``carving presets`` and ``carving limits``, which call no
   compiled code and import no numba (checked: ``numba_imported_by_presets_or_limits``).
3. **warm without scipy**: the JIT's warm ``carving run`` with scipy hidden from the
   process.  Left out (null) when the run needs scipy.
4. **numba's floor**, what any command that calls numba's compiled code pays before its
   own work: ``import numba``, and ``import carving.core.jit`` (numba as the core sets it
   up) plus the first call of a one-line cached ``numba.njit`` function (numba's CPU
   target set up, one function loaded from its cache), and the same with numba set up as
   the core does it (``carving.core.jit.load_numba``: numba's probes of coverage and BLAS
   skipped).
5. **references**, measured in the same session and interleaved with the warm runs:
   ``python -c pass`` and ``python -c "import numpy"``.  Every time is also given as a
   ratio to the numpy import, which carries most of the machine's speed and load.

The machine (CPU model, cores, load average) and the compiled core's state (``used``,
``absent``: not built, ``stale``: built from other sources; then its rows are n/a) are
printed with the results: on a shared or busy machine the wall-clock times are inflated
and the CPU times are the better guide.  With ``--json-only`` the last (only) line is a
JSON object; ``--quick`` runs fewer repeats.

Run: ``.venv/bin/python benchmarks/startup.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
NOTICE = "carving: compiling the numeric core"
#: numba's floor: a one-line cached function, called once (``{cache}`` is its directory).
NUMBA_FLOOR = "import sys; sys.path.insert(0, {cache!r}); import numba_floor; numba_floor.f(1.0)"
NUMBA_FLOOR_MODULE = "import numba\n\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\n"
#: The same with numba set up as the core does it (its coverage and BLAS probes skipped).
CORE_FLOOR = (
    "import sys; sys.path.insert(0, {cache!r}); from carving.core import jit; jit.load_numba(); "
    "import numba_floor; numba_floor.f(1.0)"
)
#: ``carving run`` with scipy hidden (``import scipy`` then raises ImportError).
WITHOUT_SCIPY = (
    "import sys; sys.modules['scipy'] = None; "
    "from carving.cli.main import main; sys.exit(main(['run']))"
)
NUMPY_LABEL = 'reference: python -c "import numpy"'
#: ``carving presets`` and ``carving limits`` in one process; prints whether numba was imported.
LIGHT_COMMANDS = (
    "import contextlib, io, sys; from carving.cli.main import main\n"
    "with contextlib.redirect_stdout(io.StringIO()):\n"
    "    main(['presets']); main(['limits'])\n"
    "print('numba' in sys.modules)"
)


def machine() -> dict[str, Any]:
    """CPU model, core count, load average and the software that the times depend on."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = -1.0  # not available
    try:
        import scipy  # noqa: F401  (numba imports scipy.linalg at start-up when present)

        has_scipy = True
    except ImportError:
        has_scipy = False
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "load_average_1min": load,
        "python": platform.python_version(),
        "scipy_installed": has_scipy,
    }


def timed(args: list[str], env: dict[str, str]) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall-clock and CPU seconds (user + system) of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(args, env=env, capture_output=True, text=True, check=False, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed:\n{proc.stderr}")
    return wall, cpu, proc


def _median_times(args: list[str], env: dict[str, str], repeats: int) -> tuple[float, float]:
    """Median wall-clock and CPU seconds of ``repeats`` fresh processes."""
    runs = [timed(args, env)[:2] for _ in range(repeats)]
    return statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)


#: The compiled core's state in a fresh process, and whether its run imported numba.
STATE = "from carving.core import aot; print(aot.extension().state)"
RUN_IMPORTS_NUMBA = (
    "import sys; from carving.cli.main import main; main(['run', '--quiet']); "
    "print('numba' in sys.modules)"
)


def _cold(carving: list[str], env: dict[str, str], tmp: Path, name: str) -> dict[str, Any]:
    """The README's main job with empty numba and matplotlib caches (``tmp/name``)."""
    env = {
        **env,
        "NUMBA_CACHE_DIR": str(tmp / name / "numba"),
        "MPLCONFIGDIR": str(tmp / name / "mpl"),
    }
    png = str(tmp / name / "carving-run.png")
    wall, cpu, proc = timed([*carving, "--plot", png], env)
    first_line = proc.stderr.splitlines()[0] if proc.stderr else ""
    return {"wall": wall, "cpu": cpu, "notice_first": first_line.startswith(NOTICE), "env": env}


def measure(repeats: int) -> dict[str, Any]:
    """Cold and warm ``carving run`` on both paths, and the references, in fresh processes."""
    py = sys.executable
    carving = [py, "-m", "carving.cli.main", "run"]
    with tempfile.TemporaryDirectory(prefix="carving-startup-") as tmp_name:
        tmp = Path(tmp_name)
        base = dict(os.environ)
        for name in ("NUMBA_DISABLE_JIT", "CARVING_COMPILE_NOTICE", "CARVING_AOT"):
            base.pop(name, None)
        state = subprocess.run(
            [py, "-c", STATE], env=base, capture_output=True, text=True, check=True
        ).stdout.strip()
        aot_used = state == "used"
        cold_jit = _cold(carving, {**base, "CARVING_AOT": "0"}, tmp, "jit")
        cold_aot = _cold(carving, base, tmp, "aot") if aot_used else None
        env = cold_jit["env"]  # the JIT's cache, now filled
        aot_env = cold_aot["env"] if cold_aot else None
        floor = tmp / "numba_floor.py"
        floor.write_text(NUMBA_FLOOR_MODULE)
        floor_call = [py, "-c", NUMBA_FLOOR.format(cache=tmp_name)]
        timed(floor_call, env)  # compiles the one-line function into the cache
        warm, warm_cpu, warm_aot, warm_aot_cpu = [], [], [], []
        numpy_import, bare = [], []
        no_scipy: list[float] | None = []
        for _ in range(repeats):
            w, c, _p = timed(carving, env)
            warm.append(w)
            warm_cpu.append(c)
            if aot_env is not None:
                w, c, _p = timed(carving, aot_env)
                warm_aot.append(w)
                warm_aot_cpu.append(c)
            if no_scipy is not None:
                try:
                    no_scipy.append(timed([py, "-c", WITHOUT_SCIPY], env)[0])
                except RuntimeError:
                    no_scipy = None
            numpy_import.append(timed([py, "-c", "import numpy"], env)[0])
            bare.append(timed([py, "-c", "pass"], env)[0])
        aot_numba = None
        if aot_env is not None:
            aot_numba = timed([py, "-c", RUN_IMPORTS_NUMBA], aot_env)[2].stdout.strip() == "True"
        presets = _median_times([py, "-m", "carving.cli.main", "presets"], env, repeats)
        limits = _median_times([py, "-m", "carving.cli.main", "limits"], env, repeats)
        light = subprocess.run([py, "-c", LIGHT_COMMANDS], env=env, capture_output=True, text=True)
        numba_import = _median_times([py, "-c", "import numba"], env, repeats)
        numba_call = _median_times(floor_call, env, repeats)
        core_call = _median_times([py, "-c", CORE_FLOOR.format(cache=tmp_name)], env, repeats)
    ref = statistics.median(numpy_import)

    def median(values: list[float]) -> float | None:
        return statistics.median(values) if values else None

    return {
        "machine": machine(),
        "compiled_core": state,
        "aot_cold_run_plot_seconds": cold_aot["wall"] if cold_aot else None,
        "aot_cold_run_plot_cpu_seconds": cold_aot["cpu"] if cold_aot else None,
        "aot_warm_run_seconds": median(warm_aot),
        "aot_warm_run_cpu_seconds": median(warm_aot_cpu),
        "aot_warm_run_imports_numba": aot_numba,
        "cold_run_plot_seconds": cold_jit["wall"],
        "cold_run_plot_cpu_seconds": cold_jit["cpu"],
        "cold_notice_first_on_stderr": cold_jit["notice_first"],
        "warm_run_seconds": statistics.median(warm),
        "warm_run_cpu_seconds": statistics.median(warm_cpu),
        "warm_run_without_scipy_seconds": median(no_scipy or []),
        "warm_presets_seconds": presets[0],
        "warm_presets_cpu_seconds": presets[1],
        "warm_limits_seconds": limits[0],
        "warm_limits_cpu_seconds": limits[1],
        "numba_imported_by_presets_or_limits": light.stdout.strip() != "False",
        "import_numba_seconds": numba_import[0],
        "import_numba_cpu_seconds": numba_import[1],
        "numba_first_cached_call_seconds": numba_call[0],
        "numba_first_cached_call_cpu_seconds": numba_call[1],
        "core_numba_first_cached_call_seconds": core_call[0],
        "core_numba_first_cached_call_cpu_seconds": core_call[1],
        "python_pass_seconds": statistics.median(bare),
        "import_numpy_seconds": ref,
        "cold_over_import_numpy": cold_jit["wall"] / ref,
        "warm_over_import_numpy": statistics.median(warm) / ref,
        "repeats": repeats,
    }


def _fmt(seconds: float | None) -> str:
    return f"{seconds:>10.2f}" if seconds is not None else f"{'n/a':>10}"


def _row(label: str, wall: float | None, cpu: float | None = None, ref: float = 0.0) -> str:
    ratio = f"{wall / ref:>10.1f}" if ref and wall is not None else ""
    cpu_text = _fmt(cpu) if cpu is not None or wall is None else ""
    return f"{label:<48}{_fmt(wall)}{cpu_text}{ratio}"


def report(r: dict[str, Any]) -> str:
    """A short human-readable table."""
    m = r["machine"]
    ref = r["import_numpy_seconds"]
    rows = [
        f"machine: {m['cpu']}, {m['cores']} cores, load average {m['load_average_1min']:.2f}, "
        f"Python {m['python']}, scipy installed: {m['scipy_installed']}",
        f"compiled core (carving.core._aot): {r['compiled_core']}",
        f"{'measurement':<48}{'wall [s]':>10}{'CPU [s]':>10}{'/ numpy':>10}",
        _row(
            "compiled core, cold: run --plot (empty caches)",
            r["aot_cold_run_plot_seconds"],
            r["aot_cold_run_plot_cpu_seconds"],
            ref,
        ),
        _row(
            "compiled core, warm: carving run (median)",
            r["aot_warm_run_seconds"],
            r["aot_warm_run_cpu_seconds"],
            ref,
        ),
        _row(
            "numba's JIT, cold: run --plot (empty caches)",
            r["cold_run_plot_seconds"],
            r["cold_run_plot_cpu_seconds"],
            ref,
        ),
        _row(
            "numba's JIT, warm: carving run (median)",
            r["warm_run_seconds"],
            r["warm_run_cpu_seconds"],
            ref,
        ),
        _row("numba's JIT, warm, scipy hidden (median)", r["warm_run_without_scipy_seconds"]),
        _row(
            "warm: carving presets (median)",
            r["warm_presets_seconds"],
            r["warm_presets_cpu_seconds"],
        ),
        _row(
            "warm: carving limits (median)", r["warm_limits_seconds"], r["warm_limits_cpu_seconds"]
        ),
        _row("numba floor: import numba", r["import_numba_seconds"], r["import_numba_cpu_seconds"]),
        _row(
            "numba floor: + first cached njit call",
            r["numba_first_cached_call_seconds"],
            r["numba_first_cached_call_cpu_seconds"],
        ),
        _row(
            "numba floor as the core sets numba up",
            r["core_numba_first_cached_call_seconds"],
            r["core_numba_first_cached_call_cpu_seconds"],
        ),
        f"{NUMPY_LABEL:<48}{r['import_numpy_seconds']:>10.3f}",
        f"{'reference: python -c pass':<48}{r['python_pass_seconds']:>10.3f}",
        f"JIT's compile notice first on stderr: {r['cold_notice_first_on_stderr']}; numba "
        f"imported by the compiled core's run: {r['aot_warm_run_imports_numba']}, by presets "
        f"or limits: {r['numba_imported_by_presets_or_limits']}",
    ]
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Run the measurements and print them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 warm repeats instead of 7")
    parser.add_argument("--json-only", action="store_true", help="print only the JSON line")
    args = parser.parse_args(argv)
    results = measure(3 if args.quick else 7)
    if not args.json_only:
        print(report(results))
    print(json.dumps(results, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
