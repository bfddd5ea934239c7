"""Smoothing a track: a Savitzky–Golay filter whose window is a time.

The points are first put on a uniform time grid (the median time step) by cubic
interpolation, so that the filter's coefficients are those of equally spaced data; gaps
are reported by :class:`~carving.tracks.read.TrackReport`.  The Savitzky–Golay filter
(``scipy.signal.savgol_filter``) fits a polynomial of degree 3 over a moving window by
least squares and returns its value and derivatives at the window's centre: position,
velocity and acceleration come from the same local fit.  The window is
``window_s`` seconds at any sampling rate (``window_s × rate`` points, made odd), but
never fewer than 5 points, two more than the cubic needs: 0.5 s at 10 Hz gives 5 points,
1 s gives 11; at 1 Hz the window is 5 s.

References
----------
A. Savitzky, M. J. E. Golay, Smoothing and differentiation of data by simplified least
squares procedures, Anal. Chem. 36 (1964) 1627–1639.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from carving.model.errors import check_range
from carving.tracks.errors import TrackError

#: Degree of the local polynomial.
POLYORDER = 3
#: Fewest points in the window.
MIN_WINDOW_POINTS = POLYORDER + 2
#: Default window [s]: a fifth to a third of a carved turn (1.5–5 s), long enough to
#: average centimetre noise at 10 Hz, short enough to keep the turn's peak curvature.
DEFAULT_WINDOW_S = 1.0
#: Accepted windows [s].
WINDOW_RANGE_S = (0.05, 60.0)


@dataclass(frozen=True, eq=False)
class Smoothed:
    """A smoothed track on a uniform time grid.

    Attributes
    ----------
    t : ndarray
        Times [s], uniformly spaced by ``dt``.
    position, velocity, acceleration : ndarray
        (n, 3) east, north, up [m], [m/s], [m/s²].
    dt : float
        Time step [s].
    window_points : int
        Points in the filter's window.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    dt: float
    window_points: int

    @property
    def window_s(self) -> float:
        """The window's length [s] (points − 1 steps)."""
        return (self.window_points - 1) * self.dt


def window_points(window_s: float, step_s: float) -> int:
    """Points of a window of ``window_s`` [s] at time step ``step_s`` [s]: odd, at least 5."""
    n = round(window_s / step_s)
    n += 1 - n % 2
    return max(n, MIN_WINDOW_POINTS)


def smooth(
    t: np.ndarray, position: np.ndarray, window_s: float = DEFAULT_WINDOW_S, name: str = "track"
) -> Smoothed:
    """Resample to the median time step and apply the Savitzky–Golay filter.

    Parameters
    ----------
    t : ndarray
        Times [s], strictly increasing.
    position : ndarray
        (n, 3) positions [m].
    window_s : float
        Window [s], in [0.05, 60].
    """
    from scipy.interpolate import CubicSpline
    from scipy.signal import savgol_filter

    window_s = check_range("window_s", window_s, *WINDOW_RANGE_S, unit="s")
    step = float(np.median(np.diff(t)))
    n = int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    grid = t[0] + step * np.arange(n)
    resampled = CubicSpline(t, position, axis=0)(grid)
    w = window_points(window_s, step)
    if w > n:
        raise TrackError(
            name,
            f"is too short for the smoothing window: {n} samples, the window needs {w} "
            f"({window_s:g} s at {1.0 / step:.3g} Hz)",
            options=("window_s",),
        )
    args = {"window_length": w, "polyorder": POLYORDER, "delta": step, "axis": 0, "mode": "interp"}
    return Smoothed(
        t=grid,
        position=savgol_filter(resampled, deriv=0, **args),
        velocity=savgol_filter(resampled, deriv=1, **args),
        acceleration=savgol_filter(resampled, deriv=2, **args),
        dt=step,
        window_points=w,
    )
