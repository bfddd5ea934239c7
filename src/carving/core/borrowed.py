"""Views of arrays that compiled code does not reference-count.

numba counts the references to every array it allocates, and compiled code increments
and decrements that count (atomic operations) wherever an array is handed to a function
that it does not inline or is sliced into a view.  A turn does this several times for
every evaluation of its right-hand side: about a thousand atomic operations a turn,
about a third of its cost on one thread (``perf`` on ``run_many_serial``).  In the
parallel loops it is worse, since every thread counts the references to the same
parameter array and the count's cache line moves between the cores at each one.

:func:`borrowed` returns a view of the same memory without a reference count (numba's
own arrays from raw pointers, ``numba.carray``, are the same), so that the counting on
it and on every view cut from it costs nothing.  The view does not keep its array
alive: it may only be used while its owner is, for example passed down into a call
while the caller holds the array.

numba learns the compiled form when it is loaded (:func:`carving.core.jit.on_numba_load`),
so importing this module imports no numba.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np

from carving.core.jit import on_numba_load


def borrowed(a: np.ndarray) -> np.ndarray:
    """``a`` itself when called from Python (or with ``NUMBA_DISABLE_JIT=1``); in compiled
    code a view of ``a`` that numba does not reference-count (see the module docstring)."""
    return a


def _register(numba: ModuleType) -> None:
    """Teach numba the compiled form of :func:`borrowed` (when numba is loaded)."""
    from numba.core import types
    from numba.extending import intrinsic, overload

    @intrinsic
    def _without_count(typingctx: Any, a: Any) -> Any:
        """The view of :func:`borrowed`: the array's data, shape and strides, no owner."""
        if not isinstance(a, types.Array):
            return None

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            src = context.make_array(sig.args[0])(context, builder, args[0])
            view = context.make_array(sig.return_type)(context, builder)
            context.populate_array(
                view,
                data=src.data,
                shape=src.shape,
                strides=src.strides,
                itemsize=src.itemsize,
                meminfo=None,
                parent=None,
            )
            return view._getvalue()

        return a(a), codegen

    @overload(borrowed)
    def _borrowed_compiled(a: Any) -> Any:
        def view(a: Any) -> Any:  # numba wants the overload's parameters, annotations too
            return _without_count(a)  # type: ignore[call-arg]  # numba supplies the context

        return view


on_numba_load(_register)
