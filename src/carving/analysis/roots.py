"""Scalar root finding for the analyses, by scipy's bracketing solvers.

Both functions wrap :mod:`scipy.optimize` (imported on first use, so that
commands which find no roots do not pay for importing scipy), check that the
solver converged, and raise :class:`ConvergenceError` instead of returning a
last guess when it did not.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from carving.model.errors import ParameterError

#: Iterations allowed to Brent's method; it needs about 10-40 on the analyses' functions.
BRENT_MAXITER = 200
#: Iterations allowed to bisection: enough to halve any bracket of doubles to adjacent floats.
BISECT_MAXITER = 1100


class ConvergenceError(ParameterError):
    """A root finder did not converge or was given no sign change.

    ``parameter`` names the quantity searched for (or the input whose
    tolerance the search could not meet), so that the message reads like the
    package's other errors, e.g. ``slope_deg: Brent's method did not converge ...``.
    """


class NoRootError(ConvergenceError):
    """The function has no sign change over the bracket, or is not finite inside it."""


def brentq(
    f: Callable[[float], float],
    a: float,
    b: float,
    *,
    fa: float | None = None,
    fb: float | None = None,
    xtol: float = 1e-14,
    rtol: float = 4.0 * 2.220446049250313e-16,
    maxiter: int = BRENT_MAXITER,
    name: str = "root",
) -> float:
    """A root of ``f`` in [a, b] by Brent's method (:func:`scipy.optimize.brentq`).

    Parameters
    ----------
    f : callable
        Continuous on [a, b]; ``f(a)`` and ``f(b)`` must differ in sign.
    a, b : float
        The bracket.
    fa, fb : float, optional
        ``f(a)`` and ``f(b)`` when already known (saves two evaluations).
    xtol, rtol : float
        The root is found to ``|x − x*| ≤ xtol + rtol |x*|``.
    maxiter : int
        Most iterations.
    name : str
        The quantity searched for, named in a :class:`ConvergenceError`.

    Returns
    -------
    float
        The root.

    Raises
    ------
    NoRootError
        When ``f`` does not change sign over [a, b] or is not finite at an
        evaluated point.
    ConvergenceError
        When the solver has not converged after ``maxiter`` iterations.
    """
    from scipy.optimize import brentq as scipy_brentq

    known = {a: f(a) if fa is None else fa, b: f(b) if fb is None else fb}
    fa, fb = known[a], known[b]
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if not (math.isfinite(fa) and math.isfinite(fb)) or (fa > 0.0) == (fb > 0.0):
        raise NoRootError(
            name,
            f"has no bracket in [{a:.10g}, {b:.10g}]: the function is {fa:.6g} and {fb:.6g} "
            "at its ends (no sign change)",
        )

    def checked(x: float) -> float:
        y = known[x] if x in known else f(x)
        if not math.isfinite(y):
            raise NoRootError(
                name, f"cannot be found: the function is {y} at {x:.10g} inside its bracket"
            )
        return y

    root, info = scipy_brentq(
        checked, a, b, xtol=xtol, rtol=rtol, maxiter=maxiter, full_output=True, disp=False
    )
    if not info.converged:
        raise ConvergenceError(
            name,
            f"was not found: Brent's method did not converge in {maxiter} iterations "
            f"({info.flag}); last bracket near {root:.10g}",
        )
    return float(root)


def bisect_boundary(
    inside: Callable[[float], bool],
    good: float,
    bad: float,
    *,
    rtol: float = 4.0 * 2.220446049250313e-16,
    name: str = "boundary",
) -> float:
    """The last point where ``inside`` holds, between ``good`` (where it does) and ``bad``.

    Bisection (:func:`scipy.optimize.bisect`) on the sign ``+1`` inside and ``−1``
    outside, to a bracket of about ``rtol |x|`` (adjacent doubles by default);
    the point returned is the innermost one at which ``inside`` was seen to hold,
    so it can be evaluated safely by the caller.

    The caller has seen ``inside(good)`` hold and ``inside(bad)`` fail; neither
    is evaluated again.

    Raises
    ------
    ConvergenceError
        When bisection did not converge.
    """
    from scipy.optimize import bisect

    best = [good]
    known = {good: True, bad: False}

    def sign(x: float) -> float:
        ok = known[x] if x in known else bool(inside(x))
        if ok and abs(x - bad) < abs(best[0] - bad):
            best[0] = x
        return 1.0 if ok else -1.0

    tiny = math.ulp(max(abs(good), abs(bad)))
    _x, info = bisect(
        sign,
        min(good, bad),
        max(good, bad),
        xtol=tiny,
        rtol=rtol,
        maxiter=BISECT_MAXITER,
        full_output=True,
        disp=False,
    )
    if not info.converged:
        raise ConvergenceError(
            name, f"was not found: bisection did not converge in {BISECT_MAXITER} iterations"
        )
    return best[0]
