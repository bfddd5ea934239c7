"""Compilation settings for the numeric core.

Every compiled function of the core goes through :func:`jit` so that the
options are the same everywhere:

* ``cache=True`` when some cache directory is writable.  numba writes its
  cache next to the source (``__pycache__``) and falls back to a user-wide
  directory (``~/.cache/numba`` or ``$NUMBA_CACHE_DIR``) when the package is
  installed read-only.  When neither can be written, compilation still works,
  only without a disk cache (:data:`CACHE_LOCATION` says which case applies).
* ``error_model="numpy"``: a division by zero gives ``inf`` instead of raising,
  which keeps the hot loops free of Python exception checks.  The core never
  relies on such a value; every division is guarded where it can happen.
* ``fastmath`` stays off: the results are compared with high-precision
  references and reordering floating-point operations would blur them.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])


def _writable(directory: Path) -> bool:
    """Return True when a file can be created in ``directory`` (made if missing)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError:
        return False
    return True


def _user_cache_dir() -> Path:
    """The user-wide directory numba falls back to, as numba itself computes it."""
    from numba.misc.appdirs import AppDirs

    return Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)


def _cache_location() -> str:
    """Where compiled code is cached: ``"env"``, ``"package"``, ``"user"`` or ``"none"``."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return "env" if _writable(Path(os.environ["NUMBA_CACHE_DIR"])) else "none"
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return "none"
    if _writable(Path(__file__).resolve().parent / "__pycache__"):
        return "package"
    if _writable(_user_cache_dir()):
        return "user"
    return "none"


#: Where the compiled core is cached on disk: ``"package"`` (beside the
#: sources), ``"user"`` (numba's user-wide cache directory, used when the
#: package directory is read-only), ``"env"`` (``$NUMBA_CACHE_DIR``) or
#: ``"none"`` (nothing writable: every process compiles afresh).
CACHE_LOCATION = _cache_location()

_OPTIONS: dict[str, Any] = {
    "cache": CACHE_LOCATION != "none",
    "nogil": True,
    "error_model": "numpy",
}


def jit(func: F) -> F:
    """Compile ``func`` in nopython mode with the core's options."""
    return numba.njit(**_OPTIONS)(func)  # type: ignore[no-any-return]


def jit_parallel(func: F) -> F:
    """Like :func:`jit`, with ``parallel=True`` for ``prange`` loops over the cores."""
    return numba.njit(parallel=True, **_OPTIONS)(func)  # type: ignore[no-any-return]
