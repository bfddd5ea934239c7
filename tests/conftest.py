"""Shared fixtures: scipy references on the compiled right-hand side, and test constants.

The reference solutions wrap :func:`carving.core.system.rhs` (the compiled right-hand side,
eqs. DVDB, DXDB, DYDB, dbdt of the paper) in a Python function and integrate it with
scipy's DOP853 at ``rtol = atol = 1e-13``: the same equations, an independent integrator.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest
from hypothesis import settings
from scipy.integrate import solve_ivp

from carving.core.system import N_STATE, rhs

# Compiled functions are slow on their first call only; no example may be timed.
settings.register_profile("carving", deadline=None)
settings.load_profile("carving")

#: Tolerances of the scipy reference solutions.
REFERENCE_TOL = 1e-13


def _wrap(p: np.ndarray, n: int) -> Callable[[float, np.ndarray], np.ndarray]:
    """The compiled right-hand side as a scipy ``fun(β, y)`` on the first ``n`` components.

    With ``n < 4`` the missing components (time) are padded with zeros: the speed and
    position do not depend on them.
    """

    def fun(beta: float, y: np.ndarray) -> np.ndarray:
        full = np.zeros(N_STATE)
        full[:n] = y
        dy = np.empty(N_STATE)
        rhs(float(beta), full, p, dy)
        return dy[:n]

    return fun


def reference_solution(
    p: np.ndarray,
    beta0: float,
    y0: Sequence[float],
    beta1: float,
    *,
    events: Callable[[float, np.ndarray], float] | None = None,
    dense: bool = False,
    n: int = N_STATE,
):  # type: ignore[no-untyped-def]
    """DOP853 solution of one turn at rtol = atol = 1e-13 (scipy ``OdeResult``).

    ``events`` is a scalar function ``g(β, y)``; it is made terminal.
    """
    ev = None
    if events is not None:

        def ev(beta: float, y: np.ndarray) -> float:
            return events(beta, y)

        ev.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        _wrap(p, n),
        (beta0, beta1),
        np.asarray(y0, dtype=float)[:n],
        method="DOP853",
        rtol=REFERENCE_TOL,
        atol=REFERENCE_TOL,
        dense_output=dense,
        events=ev,
    )
    assert sol.success, sol.message
    return sol


@pytest.fixture(scope="session")
def dop853() -> Callable[..., object]:
    """The DOP853 reference integrator of :func:`reference_solution`."""
    return reference_solution
