"""The ahead-of-time compiled core (``carving.core._aot``, built by ``pip install``).

A run through the extension imports no numba and gives the same numbers as numba's JIT
(``CARVING_AOT=0``), to the last bit, for presets, terrain, finite transitions and
angulation schedules; a call the extension was not compiled for, a stale extension and
``NUMBA_DISABLE_JIT=1`` all fall back to what ran before.  In CI (``CI=true``) the
extension must have been built: the tests that need it fail instead of skipping.
"""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from carving.core import aot, jit

#: The runs compared: ``carving run`` options as ``RunSpec`` assignments (presets, a
#: terrain profile, finite transitions, a skidded phase, an angulation schedule).
CASES = {
    "15deg": ["turns=6"],
    "SL": ["preset=SL", "turns=4"],
    "35deg": ["preset=35deg", "turns=4"],
    "360-angulated": ["preset=360-angulated"],
    "terrain": ["terrain=knoll:height=1.5,length=10,at=40", "slope=12", "turns=8"],
    "crossover": ["transition_time=0.2", "turns=4"],
    "skidded": ["lateral_resistance=5", "steering=20", "turns=4"],
    "schedule": ["eta=upper=2,lower=1.5", "turns=4"],
}

#: Runs every case and writes every number of its result to an .npz file; prints the
#: extension's state and whether numba was imported.
DUMP = """
import json, sys
import numpy as np
from dataclasses import astuple
from carving.analysis.spec_build import build_run
from carving.model.simulate import simulate_run
from carving.model.spec import RunSpec
cases = json.loads(sys.argv[2])
arrays = {}

def numbers(record):
    return np.array([v for v in astuple(record) if isinstance(v, (int, float))], dtype=float)

for name, assignments in cases.items():
    built = build_run(RunSpec.from_assignments(assignments))
    result = simulate_run(built.setup, built.solver)
    for turn in result.turns:
        key = f"{name}/{turn.index}"
        for field, value in vars(turn.samples).items():
            arrays[f"{key}/{field}"] = np.asarray(value)
        arrays[f"{key}/summary"] = numbers(turn.summary)
        if turn.transition_after is not None:
            arrays[f"{key}/transition"] = numbers(turn.transition_after.summary)
np.savez(sys.argv[1], **arrays)
from carving.core import aot
print(json.dumps({"state": aot.extension().state, "numba": "numba" in sys.modules}))
"""


def _environment(**settings: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_DISABLE_JIT", "CARVING_AOT")}
    env["CARVING_COMPILE_NOTICE"] = "0"
    env.update(settings)
    return env


def _python(code: str, *args: str, **settings: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        env=_environment(**settings),
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )


def _extension_state() -> str:
    """The extension's state in a fresh process with this environment."""
    proc = _python("from carving.core import aot; print(aot.extension().state)")
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


@pytest.fixture(scope="module")
def built() -> None:
    """Skips (outside CI) or fails (in CI) unless the extension is built and current."""
    state = _extension_state()
    if state == "used":
        return
    message = f"the compiled core is {state} (pip install -e . builds it; a C compiler is needed)"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message + ": CI must build it")
    pytest.skip(message)


def test_every_export_is_a_compiled_entry_point_with_its_own_arguments():
    """The table of exports names the core's compiled entry points (numba's ``jit``, not
    the helpers only compiled code calls) and gives each of their parameters a type that
    agrees with its annotation."""
    kinds = {"float": ("f8",), "int": ("i8",), "bool": ("b1",), "np.ndarray": ("f8[",)}
    for qualified, spec in aot.EXPORTS.items():
        module, name = qualified.rsplit(".", 1)
        func = getattr(__import__(module, fromlist=[name]), name)
        # with NUMBA_DISABLE_JIT=1 (the coverage step) every entry point is plain Python
        compiled = isinstance(func, jit.Deferred) or hasattr(func, "py_func")
        assert compiled or not jit.JIT_ENABLED, qualified
        py_func = getattr(func, "_func", None) or getattr(func, "py_func", func)
        assert "no_cpython_wrapper" not in getattr(func, "_options", {}), qualified
        params = list(inspect.signature(py_func).parameters.values())
        assert len(params) == len(spec.args), qualified
        for param, code in zip(params, spec.args, strict=True):
            assert code.startswith(kinds[str(param.annotation)]), (qualified, param.name)


def test_only_the_exact_argument_types_go_to_the_extension():
    """A compiled module converts its arguments without checking them, so anything but
    the exported types (another dtype or layout, a read-only array, a bool for an int,
    a missing argument) must go to numba's JIT instead."""
    name = "carving.core.sampling.sample_turn"
    good = (np.zeros(3), np.zeros((3, 15)), np.zeros((2, 8, 15)), np.zeros(40), np.zeros(5))
    assert aot.accepts(name, good)
    assert not aot.accepts(name, good[:4])
    assert not aot.accepts(name, (good[0].astype(np.float32), *good[1:]))
    assert not aot.accepts(name, (np.arange(3), *good[1:]))
    assert not aot.accepts(name, (good[0], np.asfortranarray(np.zeros((3, 2))), *good[2:]))
    assert not aot.accepts(name, (good[0], good[1][:, ::2], *good[2:]))
    frozen = np.zeros(3)
    frozen.flags.writeable = False
    assert not aot.accepts(name, (frozen, *good[1:]))
    assert not aot.accepts(name, (list(good[0]), *good[1:]))
    link = "carving.core.linked.link_turns"
    v = np.zeros(4)
    args = (1, 0.9, 2.8, v, v, v, 1e-10, 1e-12, 100, v)
    assert aot.accepts(link, args)
    assert aot.accepts(link, (np.int64(1), np.float64(0.9), 3, *args[3:]))  # 3: a float
    assert not aot.accepts(link, (True, *args[1:]))  # a bool is not the integer i
    assert not aot.accepts(link, (1.0, *args[1:]))  # nor a float
    assert not aot.accepts(link, (*args[:8], 100.0, v))


def test_a_stale_extension_is_not_used(monkeypatch):
    """An extension built from other sources than the core's (an edit after installing)
    is left alone, and the compile notice says why numba compiles."""
    monkeypatch.setattr(aot, "_found", None)
    monkeypatch.delenv("CARVING_AOT", raising=False)
    if aot._load().state != "used":
        pytest.skip("no current extension to make stale")
    monkeypatch.setattr(jit, "sources_hash", lambda: "0" * 64)
    assert aot.extension().state == "stale"
    assert aot.compiled_function("carving.core.sampling.sample_turn") is None
    assert "older than the core's sources" in jit.compile_notice()


def test_carving_aot_0_switches_it_off(monkeypatch):
    monkeypatch.setattr(aot, "_found", None)
    monkeypatch.setenv("CARVING_AOT", "0")
    assert aot.extension() == aot.Extension(None, "off")
    assert aot.compiled_function("carving.core.turn._integrate_turn_entry") is None
    assert "compiled core" not in jit.compile_notice()


def test_an_absent_extension_is_named_in_the_compile_notice(monkeypatch):
    monkeypatch.setattr(aot, "MODULE", "carving.core._no_such_module")
    monkeypatch.setattr(aot, "_found", None)
    monkeypatch.delenv("CARVING_AOT", raising=False)
    assert aot.extension().state == "absent"
    assert "built no compiled core" in jit.compile_notice()


@pytest.mark.slow
def _aot_and_jit(
    tmp_path: Path, script: str, args: tuple[tuple[str, ...], tuple[str, ...]]
) -> list[tuple[Any, Any]]:
    """``script`` run through the extension with ``args[0]``, then through numba's JIT
    (``CARVING_AOT=0``) with ``args[1]``, each writing its arrays to an .npz file: for
    each, what it printed last (JSON) and its arrays."""
    results = []
    for mode, extra, settings in (("aot", args[0], {}), ("jit", args[1], {"CARVING_AOT": "0"})):
        out = tmp_path / f"{mode}.npz"
        proc = _python(script, str(out), *extra, **settings)
        assert proc.returncode == 0, proc.stderr
        results.append((json.loads(proc.stdout.strip().splitlines()[-1]), np.load(out)))
    return results


def test_extension_and_jit_give_the_same_numbers(built, tmp_path):
    """Every sample, summary and transition of the runs of CASES is the same to the last
    bit through the extension and through numba's JIT: the same functions compiled by
    the same numba with the same options (no fastmath: no reordering of operations,
    no fused multiply-adds), only at different times."""
    (aot_info, aot_arrays), (jit_info, jit_arrays) = _aot_and_jit(
        tmp_path, DUMP, ((json.dumps(CASES),), (json.dumps(CASES),))
    )
    assert aot_info == {"state": "used", "numba": False}
    assert jit_info == {"state": "off", "numba": True}
    assert sorted(aot_arrays.files) == sorted(jit_arrays.files)
    assert {k.split("/")[0] for k in aot_arrays.files} == set(CASES)
    assert any(k.endswith("/transition") for k in aot_arrays.files)
    differ = [k for k in aot_arrays.files if not np.array_equal(aot_arrays[k], jit_arrays[k], True)]
    assert differ == []


#: A sweep's grid with asymptotic turns, runs without one (μ = 0: the scan kernel decides
#: them) and points the analysis refuses (β_fin = 180°), computed as a pool's worker
#: computes it (started by ``start_worker``, then its points on one thread: the serial
#: kernels) or, with ``parallel``, by the kernels' parallel loops; writes every variable
#: to an .npz file and prints the extension's state and whether numba was imported.
SWEEP_DUMP = """
import json, sys
import numpy as np
from carving.studies import chunks
from carving.studies.study import study_from_options
vary = json.loads(sys.argv[2])
parallel = sys.argv[3] == "parallel"
study = study_from_options(vary, [], "asymptotic")
if not parallel:
    chunks.start_worker(study)
specs = [*study.specs(range(study.size)), chunks.NO_ASYMPTOTIC_TURN]
np.savez(sys.argv[1], **chunks._compute_points(study, specs, 1, parallel))
from carving.core import aot
print(json.dumps({"state": aot.extension().state, "numba": "numba" in sys.modules}))
"""
SWEEP_GRID = ["slope=6,11,16", "mu=0,0.05", "beta_end=150,180"]


@pytest.mark.slow
def test_a_sweep_worker_runs_the_extension_alone_and_its_numbers_are_the_jits(built, tmp_path):
    """A worker of an asymptotic sweep's pool (its start and its points) imports no numba
    when the extension is current, and its store's every variable is, to the last bit,
    what numba's JIT gives (``CARVING_AOT=0``: what a stale or absent extension falls
    back to; its parallel loops, which give the serial loops' bits,
    tests/test_core_python_paths.py)."""
    grid = json.dumps(SWEEP_GRID)
    (aot_info, aot_arrays), (jit_info, jit_arrays) = _aot_and_jit(
        tmp_path, SWEEP_DUMP, ((grid, "serial"), (grid, "parallel"))
    )
    assert aot_info == {"state": "used", "numba": False}
    assert jit_info == {"state": "off", "numba": True}
    assert sorted(aot_arrays.files) == sorted(jit_arrays.files)
    exists, reason = aot_arrays["exists"], aot_arrays["reason"]
    assert exists.any() and not exists.all()  # found, and decided by the scan
    assert (reason == 100).any()  # refused points (beta_end = 180)
    differ = [k for k in aot_arrays.files if not np.array_equal(aot_arrays[k], jit_arrays[k], True)]
    assert differ == []


RUN_CHECK = """
import sys
from typing import Any
from carving.cli.main import main
code = main(sys.argv[1:])
print(code, 'numba' in sys.modules)
"""


@pytest.mark.parametrize(
    "options",
    [
        ["--plot", "{tmp}/carving-run.png"],
        ["--transition-time", "0.2", "--lateral-resistance", "5", "--steering", "20"],
        ["--eta", "upper=2,lower=1.5", "--terrain", "gradient:to=8,length=40,at=20"],
    ],
    ids=["readme", "transitions", "schedule-terrain"],
)
def test_a_run_imports_no_numba(built, options, tmp_path):
    """``carving run`` (the README's main job, and with transitions, a schedule, a terrain)
    runs on the extension alone: numba is never imported, nothing is compiled."""
    args = ["run", "--quiet", *(o.format(tmp=tmp_path) for o in options)]
    proc = _python(RUN_CHECK, *args, CARVING_COMPILE_NOTICE="1")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["0", "False"], proc.stderr
    assert "compiling" not in proc.stderr


def test_disabled_jit_runs_plain_python_without_the_extension():
    """``NUMBA_DISABLE_JIT=1`` (how the core's coverage is measured) runs the core as
    plain Python: the extension is not even imported."""
    code = (
        "import sys, carving\n"
        "r = carving.simulate_run(carving.RunSetup(turns=1))\n"
        "from carving.core import turn\n"
        "print(r.status.value, 'carving.core._aot' in sys.modules,"
        " type(turn._integrate_turn_entry).__name__)\n"
    )
    proc = _python(code, NUMBA_DISABLE_JIT="1")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["completed", "False", "function"]


def test_the_build_without_a_compiler_leaves_the_install_working(tmp_path):
    """With no usable C compiler the build step says so and builds nothing, and does not
    fail (the extension is optional): the install goes on, and numba compiles on use."""
    pytest.importorskip("setuptools")  # in every venv of Python 3.11; pip's build env has it
    root = Path(__file__).resolve().parents[1]
    env = _environment(CC=str(tmp_path / "no-such-compiler"))
    proc = subprocess.run(
        [sys.executable, str(root / "setup.py"), "-q", "build_ext",
         "--build-lib", str(tmp_path / "lib"), "--build-temp", str(tmp_path / "temp")],
        cwd=root, env=env, capture_output=True, text=True, timeout=900, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "the compiled core (carving.core._aot) was not built" in proc.stderr
    assert not list((tmp_path / "lib").rglob("_aot*"))
