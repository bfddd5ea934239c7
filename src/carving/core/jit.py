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

numba keys its cache on each source file alone, so a compiled function that
inlines code from another module keeps the old code when only that module
changes.  :func:`_purge_stale_cache` therefore stamps the cache directory with
a hash of all the core's sources and empties it when the hash changes.
"""

from __future__ import annotations

import hashlib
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


_CORE_DIR = Path(__file__).resolve().parent
_STAMP = "carving-core-sources.sha256"


def _sources_hash() -> str:
    h = hashlib.sha256()
    for f in sorted(_CORE_DIR.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _locator_subpath() -> str:
    """numba's cache subdirectory for the core's sources (outside the package tree)."""
    from numba.core import caching

    # The class is public in recent numba and private (leading underscore) in older ones.
    names = vars(caching)
    cls = names.get("UserWideCacheLocator") or names["_UserWideCacheLocator"]
    return str(cls.get_suitable_cache_subpath(str(_CORE_DIR / "jit.py")))


def _cache_dirs(location: str) -> list[Path]:
    if location == "package":
        return [_CORE_DIR / "__pycache__"]
    if location == "user":
        return [_user_cache_dir() / _locator_subpath()]
    if location == "env":
        return [Path(os.environ["NUMBA_CACHE_DIR"]) / _locator_subpath()]
    return []


def _purge_stale_cache(location: str) -> None:
    """Delete the core's compiled-code cache if any core source changed since it was written."""
    digest = _sources_hash()
    for d in _cache_dirs(location):
        stamp = d / _STAMP
        try:
            if stamp.is_file() and stamp.read_text().strip() == digest:
                continue
            d.mkdir(parents=True, exist_ok=True)
            for f in list(d.glob("*.nbi")) + list(d.glob("*.nbc")):
                f.unlink(missing_ok=True)
            stamp.write_text(digest + "\n")
        except OSError:
            # A cache we cannot manage is left to numba; correctness is unaffected only
            # if sources did not change, which is the case for installed packages.
            continue


#: Where the compiled core is cached on disk: ``"package"`` (beside the
#: sources), ``"user"`` (numba's user-wide cache directory, used when the
#: package directory is read-only), ``"env"`` (``$NUMBA_CACHE_DIR``) or
#: ``"none"`` (nothing writable: every process compiles afresh).
CACHE_LOCATION = _cache_location()
_purge_stale_cache(CACHE_LOCATION)

_OPTIONS: dict[str, Any] = {
    "cache": CACHE_LOCATION != "none",
    "nogil": True,
    "error_model": "numpy",
}


def jit(func: F) -> F:
    """Compile ``func`` in nopython mode with the core's options."""
    return numba.njit(**_OPTIONS)(func)


def jit_parallel(func: F) -> F:
    """Like :func:`jit`, with ``parallel=True`` for ``prange`` loops over the cores."""
    return numba.njit(parallel=True, **_OPTIONS)(func)
