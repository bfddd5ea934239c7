"""Scalar root-finding used by the analyses (no scipy needed at run time)."""

from __future__ import annotations

import math
from collections.abc import Callable


class NoBracketError(ValueError):
    """The function does not change sign over the interval given."""


def brentq(
    f: Callable[[float], float],
    a: float,
    b: float,
    *,
    fa: float | None = None,
    fb: float | None = None,
    xtol: float = 1e-14,
    rtol: float = 4.0 * 2.2e-16,
    maxiter: int = 200,
) -> float:
    """A root of ``f`` in [a, b] by Brent's method (inverse quadratic interpolation
    safeguarded by bisection).  ``f(a)`` and ``f(b)`` must differ in sign.

    Converges to ``|x − x*| ≤ xtol + rtol |x*|``.
    """
    fa = f(a) if fa is None else fa
    fb = f(b) if fb is None else fb
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        raise NoBracketError(f"f({a:g}) = {fa:g} and f({b:g}) = {fb:g} have the same sign")
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if (fb > 0.0) == (fc > 0.0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * rtol * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p, q = 2.0 * m * s, 1.0 - s
            else:
                q, r = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol else math.copysign(tol, m)
        fb = f(b)
    return b


def bisect_boundary(
    inside: Callable[[float], bool], good: float, bad: float, *, iterations: int = 50
) -> tuple[float, float]:
    """Narrow the boundary between where ``inside`` holds (at ``good``) and where it
    does not (at ``bad``); return the final ``(good, bad)`` pair."""
    for _ in range(iterations):
        mid = 0.5 * (good + bad)
        if mid in (good, bad):
            break
        if inside(mid):
            good = mid
        else:
            bad = mid
    return good, bad
