"""The ahead-of-time compiled core: which entry points it holds, and whether to use it.

``pip install`` builds the extension module ``carving.core._aot`` (``setup.py``, with
:mod:`carving.core.aot_build`): numba compiles the entry points of the core that a
``carving run`` calls from Python (listed in :data:`EXPORTS`) ahead of time, with a C
compiler, into a module that imports without numba.  Calling one of them then costs
neither numba's import (about 1 s) nor a compile (about 40 s on a first run), and the
module is the same code as numba's JIT compiles (the same functions, compiled by the
same numba with the same options), only compiled before.

The extension is used by :class:`carving.core.jit.Deferred` (the stand-in of every
compiled entry point) when all of these hold:

* it was built (the build is optional: without a C compiler the install still succeeds,
  and numba compiles the core on first use, as before);
* it was built from the core's present sources (the hash of ``core/*.py``,
  :func:`carving.core.jit.sources_hash`, is embedded at build time and compared at its
  first use: after an edit of the core, numba's JIT runs the edited code until the
  extension is rebuilt);
* ``CARVING_AOT`` is not ``0`` (``CARVING_AOT=0`` forces numba's JIT, to compare the two)
  and ``NUMBA_DISABLE_JIT`` is not set (then everything runs as plain Python);
* the call's arguments have exactly the types the export was compiled for (float64
  arrays, C-contiguous, writable; floats, integers and booleans where the signature
  says so).  A compiled module converts its arguments without checking their types, so
  any other call goes to numba's JIT, which compiles a version for those types.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np


class Export(NamedTuple):
    """One entry point of the extension.

    Attributes
    ----------
    name : str
        Its name in ``carving.core._aot``.
    args : tuple of str
        numba's type of each argument, as numba's signature strings write them
        (``f8`` a float, ``i8`` an integer, ``b1`` a boolean, ``f8[::1]``, ``f8[:, ::1]``,
        ... a C-contiguous float64 array of 1, 2, ... dimensions).
    result : str
        numba's type of the result.
    """

    name: str
    args: tuple[str, ...]
    result: str


_V = "f8[::1]"  # a vector (1-D C-contiguous float64 array)
_M = "f8[:, ::1]"  # a matrix
_T = "f8[:, :, ::1]"  # a 3-D array

#: The compiled entry points a ``carving run`` and a worker of an asymptotic sweep's pool
#: call from Python (serial code only:
#: numba cannot compile ``parallel=True`` code ahead of time), by the qualified name of
#: the core's function.  Every argument list is the function's own (the build checks
#: the names against it).
EXPORTS: dict[str, Export] = {
    "carving.core.turn._integrate_turn_entry": Export(
        "integrate_turn",
        (_V, "f8", _V, "f8", "f8", "f8", "f8", "i8", "b1"),
        f"Tuple((i8, f8, {_V}, i8, {_V}, {_M}, {_T}, f8, i8, i8))",
    ),
    "carving.core.sampling.sample_turn": Export(
        "sample_turn", (_V, _M, _T, _V, _V), f"UniTuple({_M}, 2)"
    ),
    "carving.core.linked.link_turns": Export(
        "link_turns", ("i8", "f8", "f8", _V, _V, _V, "f8", "f8", "i8", _V), "Tuple((f8, i8))"
    ),
    "carving.core.transition_phase.skid_phase": Export(
        "skid_phase", ("f8",) * 10 + ("i8", _V), "UniTuple(i8, 2)"
    ),
    # The serial kernels a worker of an asymptotic sweep's pool runs (carving.studies.chunks
    # WORKER_KERNELS): with them here a worker imports no numba and loads no cache.
    "carving.core.fixed_point.asymptotic_kernel_serial": Export(
        "asymptotic_kernel_serial",
        (_M, _M, "f8", "f8", "f8", "f8", "i8", _V, _M, "i8"),
        f"Tuple(({_M}, {_M}, {_T}))",
    ),
    "carving.core.fixed_point.scan_kernel_serial": Export(
        "scan_kernel_serial",
        (_M, _M, _M, "f8", "i8", "f8", "f8", "f8", "i8", _V),
        f"Tuple(({_M}, i8[:, ::1], {_M}, {_M}))",
    ),
}

#: The extension's module name.
MODULE = "carving.core._aot"
#: The export that returns the hash of the sources the extension was built from.
HASH_EXPORT = "sources_hash"


def wanted() -> bool:
    """False when ``CARVING_AOT=0`` forces numba's JIT."""
    return os.environ.get("CARVING_AOT", "").strip() != "0"


class Extension(NamedTuple):
    """What importing the extension found.

    Attributes
    ----------
    module : module or None
        ``carving.core._aot`` when it is present, current and wanted, else None.
    state : str
        ``"used"``, ``"absent"`` (not built), ``"stale"`` (built from other sources),
        ``"off"`` (``CARVING_AOT=0``) or ``"broken"`` (present but not importable).
    """

    module: ModuleType | None
    state: str


_found: Extension | None = None


def extension() -> Extension:
    """The extension, imported and checked once per process (see the module's docstring)."""
    global _found
    if _found is None:
        _found = _load()
    return _found


def _load() -> Extension:
    from carving.core.jit import sources_hash

    if not wanted():
        return Extension(None, "off")
    try:
        module = importlib.import_module(MODULE)
    except ModuleNotFoundError as exc:
        if exc.name != MODULE:
            return Extension(None, "broken")
        return Extension(None, "absent")
    except ImportError:  # built for another Python or numpy, say
        return Extension(None, "broken")
    built_from = getattr(module, HASH_EXPORT, None)
    if built_from is None or built_from() != sources_hash():
        return Extension(None, "stale")
    return Extension(module, "used")


def compiled_function(qualified_name: str) -> Callable[..., Any] | None:
    """The extension's compiled ``qualified_name``, or None when it is not to be used."""
    spec = EXPORTS.get(qualified_name)
    if spec is None:
        return None
    module = extension().module
    return None if module is None else getattr(module, spec.name, None)


def _scalar_types(code: str) -> tuple[type, ...]:
    if code == "f8":
        return (float, int, np.float64)
    if code == "i8":
        return (int, np.int64)
    return (bool, np.bool_)  # b1


def accepts(qualified_name: str, args: tuple[Any, ...]) -> bool:
    """Whether ``args`` have exactly the types the export of ``qualified_name`` takes."""
    spec = EXPORTS[qualified_name]
    if len(args) != len(spec.args):
        return False
    for code, value in zip(spec.args, args, strict=True):
        if "[" in code:
            if not (
                type(value) is np.ndarray
                and value.dtype == np.float64
                and value.ndim == code.count(",") + 1
                and value.flags.c_contiguous
                and value.flags.writeable
                and value.flags.aligned
            ):
                return False
        elif type(value) not in _scalar_types(code):  # exact types: bool is no integer here
            return False
    return True
