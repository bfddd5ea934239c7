"""Building the ahead-of-time compiled core, ``carving.core._aot`` (run by ``setup.py``).

numba's ``numba.pycc`` compiles, with a C compiler, each entry point of
:data:`carving.core.aot.EXPORTS` for the types listed there, together with everything
it calls, into one extension module that imports without numba.  Each export is a
forwarder that calls the core's own compiled function (numba's dispatcher, created with
the core's options: ``error_model="numpy"``, no fastmath), so the extension runs the
code numba's JIT compiles, compiled before instead of on first use.  The module also
exports :data:`carving.core.aot.HASH_EXPORT`, the hash of the core's sources it was
built from, which :mod:`carving.core.aot` compares with the installed sources.

Run as ``python -m carving.core.aot_build OUTPUT_FILE`` with the package's sources on
the path (``setup.py`` does this in a child process, so that a failed build leaves the
install to go on without the extension).  The build takes about as long as a first
``carving run`` took with numba's JIT (it compiles the same code), plus the C compiler.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from carving.core.aot import EXPORTS, HASH_EXPORT


def _forwarder(target: Any, name: str) -> Callable[..., Any]:
    """A Python function ``name(a, b, ...)`` that returns ``target(a, b, ...)``, with the
    parameters of ``target``'s own Python function (numba compiles it for the export)."""
    params = list(inspect.signature(target.py_func).parameters)
    arglist = ", ".join(params)
    source = f"def {name}({arglist}):\n    return target({arglist})\n"
    space: dict[str, Any] = {"target": target}
    # A generated two-line function: numba needs a Python function with the exact
    # parameters (it cannot compile a *args forwarder for a fixed signature).
    exec(compile(source, f"<carving.core._aot.{name}>", "exec"), space)
    forwarder: Callable[..., Any] = space[name]
    return forwarder


def _hash_function(digest: str) -> Callable[[], str]:
    def sources_hash() -> str:
        return digest

    return sources_hash


def build(output: Path) -> Path:
    """Compile the extension into the file ``output`` (its name fixes the module's name:
    ``_aot`` with the interpreter's extension suffix); return its path."""
    from carving.core import jit

    if not jit.JIT_ENABLED:
        raise RuntimeError("NUMBA_DISABLE_JIT is set: nothing can be compiled")
    jit.load_numba()  # the core's functions below are created as numba's dispatchers
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba.pycc's pending-deprecation warning
        from numba.pycc import CC

    cc = CC(output.name.split(".", 1)[0], source_module=__name__)
    cc.output_dir = str(output.parent)
    cc.output_file = output.name
    for qualified, spec in EXPORTS.items():
        module_name, func_name = qualified.rsplit(".", 1)
        target = getattr(importlib.import_module(module_name), func_name)
        if len(inspect.signature(target.py_func).parameters) != len(spec.args):
            raise RuntimeError(f"{qualified}: its parameters do not match EXPORTS")
        signature = f"{spec.result}({', '.join(spec.args)})"
        cc.export(spec.name, signature)(_forwarder(target, spec.name))
    cc.export(HASH_EXPORT, "unicode_type()")(_hash_function(jit.sources_hash()))
    output.parent.mkdir(parents=True, exist_ok=True)
    cc.compile()
    return output


def main(argv: list[str] | None = None) -> int:
    """``python -m carving.core.aot_build OUTPUT_FILE``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        sys.stderr.write("usage: python -m carving.core.aot_build OUTPUT_FILE\n")
        return 2
    built = build(Path(args[0]).resolve())
    sys.stdout.write(f"{built}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
