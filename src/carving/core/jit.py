"""Compilation settings for the numeric core.

Every compiled function of the core goes through :func:`jit` (a compiled entry point
that Python calls) or :func:`formula` (a small formula that compiled code inlines and
Python calls as plain Python, compiling nothing) so that the options are the same
everywhere:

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

The entry points a ``carving run`` calls are also compiled ahead of time, when the
package is installed, into the extension module ``carving.core._aot``
(:mod:`carving.core.aot`, built by ``setup.py`` with :mod:`carving.core.aot_build`):
a stand-in (:class:`Deferred`) calls the extension's version when it was built from
the present sources and the arguments have the types it was compiled for, so a run
neither imports numba nor compiles anything.  ``CARVING_AOT=0`` switches the extension
off.  Everything else (and everything, without the extension) is numba's JIT:

Compilation is lazy: a function is compiled on its first call, for the argument
types of that call, so a command compiles only what it uses, and a later command
that uses other parts (the batch core of a sweep, say) compiles those on its own
first use.  Whenever a process compiles (a cache miss), its first compile writes one
line to standard error saying so and roughly how long a run's parts take
(:data:`COMPILE_SECONDS`, measured on a 2-core machine), and why the compiled extension
did not spare it (not built, or older than the sources) where that is the case; a
process that loads everything from the cache says nothing.  A call from compiled code
compiles its callee for the arguments' plain types (:func:`_plain_types_dispatcher`),
so that constants passed as arguments do not compile a function once per value.
``CARVING_COMPILE_NOTICE=0`` silences the line.  With ``NUMBA_DISABLE_JIT=1``
nothing is compiled and everything runs as plain Python (slowly), which is how the
core's line coverage is measured.

Start-up: numba itself is imported only when compiled code is first called (or an
attribute of a compiled function is read), not when the core's modules are imported:
:func:`jit`, :func:`internal` and :func:`jit_parallel` return a stand-in
(:class:`Deferred`) until then, and :func:`formula` registers its functions with
numba then.  So a command that evaluates the core's formulas in Python (``carving
presets``, ``carving limits``, the checks of a setup) never imports numba (about 1 s).
At that first call :func:`load_numba` imports numba, purges a stale cache, creates
every compiled function defined so far and puts it in place of its stand-in in the
modules of the package (compiled callers look their callees up there when they are
compiled).  (Only where the package's directory is read-only does finding numba's
user-wide cache directory import numba at once.)

numba's import probes for the ``coverage`` package (about 0.15 s), which it uses only
with ``NUMBA_JIT_COVERAGE=1``; the probe is skipped otherwise (unless coverage is
already running).  numba's CPU target, set up on the first compiled call of a process
(also when everything comes from the cache), imports ``numba.np.arraymath``, which
probes for BLAS by importing ``scipy.linalg`` when scipy is installed (about 0.6 s;
the core uses no BLAS).  :func:`_import_arraymath_without_blas_probe` imports that
module with the probe skipped, and then sets numba's flag to what the probe would
have found, so that numba code elsewhere in the process behaves as before.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar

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


def sources_hash() -> str:
    """SHA-256 of the core's sources (every ``core/*.py``, names and contents): the key of
    the compiled-code cache and of the ahead-of-time compiled extension."""
    h = hashlib.sha256()
    for f in sorted(_CORE_DIR.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


_sources_hash = sources_hash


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
    digest = sources_hash()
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

#: False under ``NUMBA_DISABLE_JIT=1``: every compiled function is then plain Python.
JIT_ENABLED = os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0")
_JIT_ENABLED = JIT_ENABLED

_OPTIONS: dict[str, Any] = {
    "cache": CACHE_LOCATION != "none",
    "nogil": True,
    "error_model": "numpy",
}


#: Options of the functions only compiled code calls: no wrappers to call them from
#: Python or C, which are a good part of a small function's compile.
_INTERNAL: dict[str, Any] = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}


_UNKNOWN = object()  # a stand-in's extension function, before its first call


class _AotFunction:
    """An entry point of the ahead-of-time compiled extension and its argument check."""

    def __init__(self, qualified_name: str, function: Callable[..., Any]) -> None:
        self.qualified_name = qualified_name
        self.function = function

    def accepts(self, args: tuple[Any, ...]) -> bool:
        from carving.core import aot

        return aot.accepts(self.qualified_name, args)


def _aot_function(qualified_name: str) -> _AotFunction | None:
    """The extension's compiled ``qualified_name`` (:mod:`carving.core.aot`), or None."""
    from carving.core import aot

    function = aot.compiled_function(qualified_name)
    return None if function is None else _AotFunction(qualified_name, function)


class Deferred:
    """Stands in for a compiled function until numba is loaded (:func:`load_numba`).

    Calling it runs the ahead-of-time compiled extension's version when there is one
    for this function and these argument types (:mod:`carving.core.aot`), without
    numba; otherwise, and on reading any attribute numba's dispatchers have
    (``py_func``, ``signatures``, ...), it loads numba and forwards to the compiled
    function.  Loading also replaces the stand-in by the compiled function in the
    package's modules (from then on, numba's JIT runs everything in the process).
    """

    def __init__(self, func: Callable[..., Any], options: dict[str, Any]) -> None:
        functools.update_wrapper(self, func)
        self._func = func
        self._options = options
        self._compiled: Any = None
        self._aot: Any = _UNKNOWN

    def compiled(self) -> Any:
        """The compiled function (numba's dispatcher), loading numba if need be."""
        if self._compiled is None:
            load_numba()
        return self._compiled

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if self._aot is _UNKNOWN:
            self._aot = _aot_function(f"{self._func.__module__}.{self._func.__qualname__}")
        if self._aot is not None and not kwargs and self._aot.accepts(args):
            return self._aot.function(*args)
        return self.compiled()(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name in ("_func", "_options", "_compiled", "_aot"):
            raise AttributeError(name)
        return getattr(self.compiled(), name)

    def __repr__(self) -> str:
        return f"<compiled on first use: {self._func.__module__}.{self._func.__qualname__}>"


_numba: ModuleType | None = None
_DEFERRED: list[Deferred] = []
_FORMULAS: list[Callable[..., Any]] = []

#: Callables given numba when it is loaded (before anything is compiled): the core's
#: extensions of numba itself (``core/borrowed.py``), registered only when numba is used.
_ON_LOAD: list[Callable[[ModuleType], None]] = []


def on_numba_load(register: Callable[[ModuleType], None]) -> None:
    """Call ``register(numba)`` when numba is loaded (at once if it already is), so that a
    module extending numba (an ``@intrinsic``, an ``@overload``) need not import it."""
    if _numba is not None:
        register(_numba)
    else:
        _ON_LOAD.append(register)


_DISPATCHER_CLASSES: dict[type, type] = {}


def _plain_types_dispatcher(base: type) -> type:
    """numba's dispatcher class ``base``, changed in one thing: a call from compiled code
    compiles the function for the arguments' plain types (``int64``, not the literal
    ``Literal[int](0)`` of a constant such as ``S_U`` or of a counter's start value).

    numba compiles a callee for each distinct argument type it sees, and types a
    constant argument as its literal value: ``dense_component(rc, S_U, theta)``,
    ``dense_component(rc, S_Y, theta)`` and ``dense_component(rc, j, theta)`` were three
    compiles of one function, and ``_grown(..., n_steps)`` two (``n_steps`` is the literal
    0 where type inference first meets it).  With plain types each compiles once; the
    compiled code is the same (LLVM still sees the constants where it inlines).
    """
    if base not in _DISPATCHER_CLASSES:
        from numba.core import types

        def get_call_template(self: Any, args: tuple[Any, ...], kws: dict[str, Any]) -> Any:
            plain_args = tuple(types.unliteral(a) for a in args)
            plain_kws = {k: types.unliteral(v) for k, v in kws.items()}
            return base.get_call_template(self, plain_args, plain_kws)  # type: ignore[attr-defined]

        _DISPATCHER_CLASSES[base] = type(
            base.__name__, (base,), {"get_call_template": get_call_template}
        )
    return _DISPATCHER_CLASSES[base]


def _njit(numba: ModuleType, func: Callable[..., Any], options: dict[str, Any]) -> Any:
    """``numba.njit(**options)(func)``, with :func:`_plain_types_dispatcher`'s typing."""
    dispatcher = numba.njit(**options)(func)
    if not hasattr(dispatcher, "py_func"):  # NUMBA_DISABLE_JIT=1: the function itself
        return dispatcher
    dispatcher.__class__ = _plain_types_dispatcher(type(dispatcher))
    return dispatcher


def _compile_later(func: F, options: dict[str, Any]) -> F:
    if _numba is not None:
        return _njit(_numba, func, options)
    stand_in = Deferred(func, options)
    _DEFERRED.append(stand_in)
    return stand_in  # type: ignore[return-value]


def jit(func: F) -> F:
    """Compile ``func`` in nopython mode with the core's options (an entry point)."""
    if not _JIT_ENABLED:
        return func
    return _compile_later(func, _OPTIONS)


def internal(func: F) -> F:
    """Like :func:`jit`, for a helper that only compiled code calls (not callable from
    Python): it is compiled without the wrappers that a call from Python needs."""
    if not _JIT_ENABLED:
        return func
    return _compile_later(func, {**_OPTIONS, **_INTERNAL})


#: Options of the few small functions that the hot loops call many times per step: LLVM
#: inlines them at every call site (``forceinline``: the ``alwaysinline`` attribute), so a
#: call passes no array by its seven fields and the caller's loads and checks of the
#: parameters are shared.  numba compiles what they call with the same flag (it inherits
#: the caller's flags), so the formulas they call are inlined too.
_INLINED: dict[str, Any] = {**_OPTIONS, **_INTERNAL, "forceinline": True}


def inlined(func: F) -> F:
    """Like :func:`internal`, for a small function of the hot loops: inlined by LLVM into
    every compiled caller (see :data:`_INLINED`)."""
    if not _JIT_ENABLED:
        return func
    return _compile_later(func, _INLINED)


def jit_parallel(func: F) -> F:
    """Like :func:`jit`, with ``parallel=True`` for ``prange`` loops over the cores."""
    if not _JIT_ENABLED:
        return func
    return _compile_later(func, {"parallel": True, **_OPTIONS})


def _register_formula(func: Callable[..., Any]) -> None:
    from numba.extending import register_jitable

    register_jitable(error_model=_OPTIONS["error_model"], **_INTERNAL)(func)


def formula(func: F) -> F:
    """Register ``func`` for compiled callers and leave it plain Python for Python callers.

    Compiled code that calls ``func`` compiles it into itself (and caches it there);
    a call from Python runs the Python source, so an analysis that evaluates a formula
    of the core at one point compiles and loads nothing (not even numba).
    """
    if _numba is not None:
        _register_formula(func)
    else:
        _FORMULAS.append(func)
    return func


def _import_numba_without_coverage_probe() -> ModuleType:
    """``import numba``, without its import of ``coverage`` where numba would not use it
    (``NUMBA_JIT_COVERAGE`` unset and coverage not running): the ``None`` entry in
    :data:`sys.modules` makes that import fail at once, and is removed afterwards."""
    skip = "coverage" not in sys.modules and os.environ.get("NUMBA_JIT_COVERAGE", "0") in (
        "",
        "0",
    )
    if skip:
        sys.modules["coverage"] = None  # type: ignore[assignment]
    try:
        import numba
    finally:
        if skip and sys.modules.get("coverage", "") is None:
            del sys.modules["coverage"]
    return numba


class _LazyNumba:
    """Stands in for the ``numba`` module in a core module that uses numba's API
    (``numba.prange`` in compiled code, ``numba.set_parallel_chunksize`` from Python):
    ``from carving.core.jit import lazy_numba as numba`` imports nothing, so that a run
    through the ahead-of-time compiled extension never imports numba.  Reading an
    attribute imports numba; :func:`load_numba` puts numba itself in its place before
    anything is compiled (compiled code must see the module)."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(_numba or _import_numba_without_coverage_probe(), name)

    def __repr__(self) -> str:
        return "<numba, imported on first use>"


_LAZY_NUMBA = _LazyNumba()
#: See :class:`_LazyNumba` (numba itself once :func:`load_numba` ran).
lazy_numba: Any = _LAZY_NUMBA


def _put_in_place(replaced: dict[int, Any], numba: ModuleType) -> None:
    """Replace every stand-in held in a module of the package by its compiled function,
    and :data:`lazy_numba` by numba itself (here too, for modules imported later)."""
    proxy = _LAZY_NUMBA  # compared with, never replaced (this module's names change too)
    for name, module in list(sys.modules.items()):
        if module is None or not name.startswith("carving"):
            continue
        space = vars(module)
        for key, value in list(space.items()):
            if isinstance(value, Deferred) and id(value) in replaced:
                space[key] = replaced[id(value)]
            elif value is proxy and key != "_LAZY_NUMBA":
                space[key] = numba


def load_numba() -> ModuleType:
    """Import and set up numba (once): the compile notice, the BLAS probe skipped, every
    formula registered and every compiled function created in place of its stand-in."""
    global _numba
    if _numba is not None:
        return _numba
    numba = _import_numba_without_coverage_probe()
    from numba.core import event

    # before any compiled function exists (numba's cache subdirectory needs numba itself)
    _purge_stale_cache(CACHE_LOCATION)

    event.register("numba:compile", _compile_notice_listener())
    _import_arraymath_without_blas_probe()
    _numba = numba
    for register in _ON_LOAD:
        register(numba)
    _ON_LOAD.clear()
    for func in _FORMULAS:
        _register_formula(func)
    _FORMULAS.clear()
    replaced: dict[int, Any] = {}
    for stand_in in _DEFERRED:
        stand_in._compiled = _njit(numba, stand_in._func, stand_in._options)
        replaced[id(stand_in)] = stand_in._compiled
    _DEFERRED.clear()
    _put_in_place(replaced, numba)
    return numba


#: Rough duration of a first compile of the README's main job (``carving run``) by numba's
#: JIT on a 2-core machine, for the notice (``benchmarks/startup.py`` measures it).
COMPILE_SECONDS = 40


def _notice_wanted() -> bool:
    """False only when ``CARVING_COMPILE_NOTICE=0`` silences the notice."""
    return os.environ.get("CARVING_COMPILE_NOTICE", "").strip() != "0"


#: Why numba compiles what the ahead-of-time compiled extension holds, by the
#: extension's state (:class:`carving.core.aot.Extension`); none when it is used (numba
#: compiles only what it does not hold) or switched off (``CARVING_AOT=0``).
_EXTENSION_NOTE = {
    "absent": "; the install built no compiled core (see the installation docs)",
    "stale": "; the compiled core is older than the core's sources: reinstall to rebuild it",
    "broken": "; the compiled core does not import: reinstall to rebuild it",
}


def compile_notice() -> str:
    """The line written to standard error when a process compiles the core (with numba's
    JIT: what the ahead-of-time compiled extension holds is never compiled at run time)."""
    from carving.core import aot

    if CACHE_LOCATION == "none":
        later = "no cache directory is writable, so every run compiles (set NUMBA_CACHE_DIR)"
    else:
        later = "later runs load them from the cache"
    note = _EXTENSION_NOTE.get(aot.extension().state, "")
    return (
        f"carving: compiling the numeric core's parts this command uses, each once, on its "
        f"first use (about {COMPILE_SECONDS} s for a run{note}); {later}"
    )


def _compile_notice_listener() -> Any:
    """A numba event listener that writes :func:`compile_notice` to standard error at the
    first compile (cache miss) of a core function in this process.  numba raises the
    ``numba:compile`` event only when it compiles, never when it loads from the cache."""
    from numba.core import event

    class CompileNotice(event.Listener):
        done = False

        def on_start(self, ev: Any) -> None:
            if self.done:
                return
            func = getattr(ev.data.get("dispatcher"), "py_func", None)
            if not getattr(func, "__module__", "").startswith("carving."):
                return
            self.done = True
            if not _notice_wanted():
                return
            with contextlib.suppress(AttributeError, ValueError, OSError):  # no usable stderr
                sys.stderr.write(compile_notice() + "\n")
                sys.stderr.flush()

        def on_end(self, ev: Any) -> None:
            pass

    return CompileNotice()


_BLAS_PROBE = "scipy.linalg.cython_blas"


def _import_arraymath_without_blas_probe() -> None:
    """Import ``numba.np.arraymath`` without its import of ``scipy.linalg``.

    numba's CPU target imports the module on the first compiled call; at import it
    sets ``_HAVE_BLAS`` by importing ``scipy.linalg.cython_blas`` (and so all of
    ``scipy.linalg``, about 0.6 s on a 2-core machine), which only decides whether
    ``np.dot``-based inner products of numba code use BLAS.  A ``None`` entry in
    :data:`sys.modules` makes that import fail at once for the duration of the import
    (the entry is removed afterwards); the flag is then set to whether scipy is
    installed, which is what the probe finds on a working installation.
    """
    if not _JIT_ENABLED or "numba.np.arraymath" in sys.modules or _BLAS_PROBE in sys.modules:
        return
    sys.modules[_BLAS_PROBE] = None  # type: ignore[assignment]
    try:
        import numba.np.arraymath as arraymath
    finally:
        if sys.modules.get(_BLAS_PROBE, "") is None:
            del sys.modules[_BLAS_PROBE]
    if hasattr(arraymath, "_HAVE_BLAS"):
        arraymath._HAVE_BLAS = importlib.util.find_spec("scipy") is not None


def cached_functions() -> frozenset[str] | None:
    """The core functions (``"module.function"``, e.g. ``"fixed_point.scan_kernel_serial"``)
    that numba's cache holds compiled for the core's current sources: empty when the cache
    is older than the sources (it is purged on the next compile) or was never written;
    None when nothing is cached (:data:`CACHE_LOCATION` ``"none"``).  Reads file names
    only: nothing is imported or loaded."""
    if CACHE_LOCATION == "none" or not JIT_ENABLED:
        return None
    digest = sources_hash()
    names: set[str] = set()
    for d in _cache_dirs(CACHE_LOCATION):
        stamp = d / _STAMP
        with contextlib.suppress(OSError):
            if stamp.is_file() and stamp.read_text().strip() == digest:
                names.update(f.name.split("-", 1)[0] for f in d.glob("*.nbi"))
    return frozenset(names)
