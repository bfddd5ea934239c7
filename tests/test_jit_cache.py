"""Where the compiled core is cached, and that a stale cache is purged.

numba caches compiled code beside the sources, falls back to a user-wide
directory when the package is read-only, and keys each cache file on its own
source file only; :mod:`carving.core.jit` decides the location and empties the
core's cache when any core source changes.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from carving.core import aot, jit


def test_location_prefers_the_package_then_the_user_directory(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    monkeypatch.setattr(jit, "_writable", lambda d: True)
    assert jit._cache_location() == "package"
    pkg = jit._CORE_DIR / "__pycache__"
    monkeypatch.setattr(jit, "_writable", lambda d: Path(d) != pkg)
    assert jit._cache_location() == "user"
    monkeypatch.setattr(jit, "_writable", lambda d: False)
    assert jit._cache_location() == "none"


def test_user_cache_directory_is_outside_the_package():
    (d,) = jit._cache_dirs("user")
    assert jit._CORE_DIR not in d.parents
    assert d.name == jit._locator_subpath()


def test_environment_cache_directory_is_used(tmp_path, monkeypatch):
    """With an empty cache the first run compiles, says so once on standard error, and
    fills $NUMBA_CACHE_DIR; the next run loads it and says nothing.  (numba's JIT: the
    ahead-of-time compiled core, which would spare the run's compile, is switched off.)"""
    monkeypatch.setenv("CARVING_AOT", "0")
    monkeypatch.setattr(aot, "_found", None)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    env.pop("NUMBA_DISABLE_JIT", None)
    env.pop("CARVING_COMPILE_NOTICE", None)  # the notice is on by default, not only on a TTY
    code = (
        "import carving\n"
        "from carving.core.jit import CACHE_LOCATION\n"
        "r = carving.simulate_turns([0.6], slope_deg=15)\n"
        "print(CACHE_LOCATION, r.reason[0])\n"
    )

    def run() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
        )

    out = run()
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["env", "completed"]
    notices = [line for line in out.stderr.splitlines() if "compiling the numeric core" in line]
    assert len(notices) == 1, out.stderr
    assert notices[0] == jit.compile_notice(), out.stderr
    files = list(tmp_path.rglob("*.nbi"))
    assert files, "no cache index written"
    stamps = list(tmp_path.rglob(jit._STAMP))
    assert len(stamps) == 1 and stamps[0].read_text().strip() == jit._sources_hash()
    again = run()
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr
    # Parts no earlier process used are compiled on their own first use, and say so: the
    # notice's "each once, on its first use" (a run's sampler, not used by the batch core).
    code = "import carving\nprint(carving.simulate_run(carving.RunSetup(turns=1)).status)\n"
    other = run()
    assert other.returncode == 0, other.stderr
    assert [ln for ln in other.stderr.splitlines() if "compiling" in ln] == [jit.compile_notice()]
    assert "first use" in jit.compile_notice() and "once" in jit.compile_notice()


def test_compile_notice_unless_silenced(monkeypatch):
    """The notice is written wherever standard error goes (a file, a pipe, a terminal);
    only CARVING_COMPILE_NOTICE=0 silences it."""
    monkeypatch.setenv("CARVING_COMPILE_NOTICE", "0")
    assert not jit._notice_wanted()
    monkeypatch.setenv("CARVING_COMPILE_NOTICE", "1")
    assert jit._notice_wanted()
    monkeypatch.delenv("CARVING_COMPILE_NOTICE")
    monkeypatch.setattr(sys, "stderr", open(os.devnull, "w"))  # noqa: SIM115 - closed by GC
    assert jit._notice_wanted()
    line = jit.compile_notice()
    assert "\n" not in line and f"about {jit.COMPILE_SECONDS} s" in line


def test_blas_probe_is_skipped_and_restored():
    """Loading the core does not import scipy.linalg (numba's BLAS probe), leaves no
    placeholder in sys.modules, and sets numba's BLAS flag to what the probe finds."""
    code = (
        "import sys, importlib.util\n"
        "import carving.core.jit\n"
        "carving.core.jit.load_numba()\n"
        "import numba.np.arraymath as a\n"
        "print('scipy.linalg' in sys.modules, 'scipy.linalg.cython_blas' in sys.modules,"
        " a._HAVE_BLAS == (importlib.util.find_spec('scipy') is not None))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False", "True"]


def test_stale_cache_is_purged(tmp_path, monkeypatch):
    monkeypatch.setattr(jit, "_cache_dirs", lambda location: [tmp_path])
    (tmp_path / "closure.radius-72.py311.nbi").write_text("old")
    (tmp_path / "closure.radius-72.py311.1.nbc").write_text("old")
    (tmp_path / "unrelated.txt").write_text("keep")
    (tmp_path / jit._STAMP).write_text("not the hash of the sources\n")
    jit._purge_stale_cache("package")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([jit._STAMP, "unrelated.txt"])
    assert (tmp_path / jit._STAMP).read_text().strip() == jit._sources_hash()
    # An up-to-date cache is left alone.
    (tmp_path / "a.nbi").write_text("new")
    jit._purge_stale_cache("package")
    assert (tmp_path / "a.nbi").exists()


@pytest.mark.parametrize("name", ["jit.py", "closure.py"])
def test_sources_hash_changes_with_any_core_file(name, tmp_path, monkeypatch):
    copy = tmp_path / "core"
    copy.mkdir()
    for f in jit._CORE_DIR.glob("*.py"):
        (copy / f.name).write_bytes(f.read_bytes())
    monkeypatch.setattr(jit, "_CORE_DIR", copy)
    before = jit._sources_hash()
    (copy / name).write_text((copy / name).read_text() + "\n# changed\n")
    assert jit._sources_hash() != before


def test_numba_is_loaded_on_first_use_and_stand_ins_are_replaced():
    """Importing the core imports no numba (nor coverage, which numba would probe); the
    first call of a compiled function loads numba, and then every module of the core
    holds numba's compiled functions, not the stand-ins (compiled callers find their
    callees there), and a formula stays plain Python."""
    code = (
        "import sys\n"
        "import carving.core.turn as turn, carving.core.system as system\n"
        "from carving.core.jit import Deferred\n"
        "print('numba' in sys.modules, isinstance(turn.integrate_turn_compiled, Deferred))\n"
        "import carving.core.jit\n"
        "carving.core.jit.load_numba()\n"
        "print('numba' in sys.modules, 'coverage' in sys.modules)\n"
        "import carving\n"
        "r = carving.simulate_turns([0.6], slope_deg=15)\n"
        "from numba.core.dispatcher import Dispatcher\n"
        "mods = [m for n, m in sys.modules.items() if n.startswith('carving.core.')]\n"
        "left = [k for m in mods for k, v in vars(m).items() if isinstance(v, Deferred)]\n"
        "print(left, r.reason[0],\n"
        "      isinstance(turn.integrate_turn_compiled, Dispatcher),\n"
        "      type(system.coefficients).__name__)\n"
    )
    drop = ("NUMBA_DISABLE_JIT", "NUMBA_JIT_COVERAGE")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    first, loaded, last = out.stdout.strip().splitlines()
    assert first.split() == ["False", "True"]
    assert loaded.split() == ["True", "False"]
    assert last.split() == ["[]", "completed", "True", "function"], last
