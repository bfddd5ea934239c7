"""Build step of the install: the ahead-of-time compiled core (optional).

Everything else about the package is in ``pyproject.toml``.  This adds one extension
module, ``carving.core._aot``: numba compiles the core's entry points that ``carving
run`` calls (``carving.core.aot.EXPORTS``) with the C compiler, so that a run imports no
numba and compiles nothing (``src/carving/core/aot_build.py`` does the work, in a child
process).  The build is optional: when it fails (no C compiler, say) the install goes on
without it, says so in the build's output, and numba compiles the core on first use.
``CARVING_BUILD_AOT=0`` skips it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
COMPILED_CORE = "carving.core._aot"
#: Longest the build may take [s] (it takes about a minute on a 2-core machine).
BUILD_TIMEOUT = 1800


def _child_environment(cache: str) -> dict[str, str]:
    """The build's environment: the package's sources first on the path, numba's cache
    in a temporary directory, the JIT on and its compile notice off."""
    env = dict(os.environ)
    path = [str(HERE / "src"), *filter(None, env.get("PYTHONPATH", "").split(os.pathsep))]
    env["PYTHONPATH"] = os.pathsep.join(path)
    env["NUMBA_CACHE_DIR"] = cache
    env["CARVING_COMPILE_NOTICE"] = "0"
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


class BuildCompiledCore(build_ext):
    """``build_ext`` that builds the compiled core with numba, and never fails for it."""

    def build_extension(self, ext: Extension) -> None:
        if ext.name != COMPILED_CORE:
            super().build_extension(ext)
            return
        if os.environ.get("CARVING_BUILD_AOT", "").strip() == "0":
            self._without("CARVING_BUILD_AOT=0")
            return
        target = Path(self.get_ext_fullpath(ext.name)).resolve()
        # The sources go on the child's path by its own first statement, not only by
        # PYTHONPATH: pip's build environment drops from the path every directory that the
        # installing venv's .pth files name, and a venv that already holds this project
        # (a second `pip install -e .`) names exactly this `src`.
        bootstrap = (
            f"import runpy, sys; sys.path.insert(0, {str(HERE / 'src')!r}); "
            "runpy.run_module('carving.core.aot_build', run_name='__main__', alter_sys=True)"
        )
        command = [sys.executable, "-c", bootstrap, str(target)]
        with tempfile.TemporaryDirectory(prefix="carving-aot-") as cache:
            try:
                proc = subprocess.run(
                    command,
                    env=_child_environment(cache),
                    capture_output=True,
                    text=True,
                    timeout=BUILD_TIMEOUT,
                )
            except (OSError, subprocess.TimeoutExpired) as exc:
                self._without(str(exc))
                return
        if proc.returncode != 0 or not target.is_file():
            lines = (proc.stderr or proc.stdout or "no output").strip().splitlines()
            self._without(lines[-1] if lines else "no output")
            return
        print(f"carving: built the compiled core {target.name}", file=sys.stderr)

    @staticmethod
    def _without(reason: str) -> None:
        print(
            f"carving: the compiled core ({COMPILED_CORE}) was not built ({reason}); the "
            "install goes on without it, and numba compiles the core on first use instead "
            "(about 40 s once, then cached)",
            file=sys.stderr,
        )


setup(
    ext_modules=[Extension(COMPILED_CORE, sources=[], optional=True)],
    cmdclass={"build_ext": BuildCompiledCore},
)
