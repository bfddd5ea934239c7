"""The ballistic flight of a skier who left the snow, with air drag, to the landing.

Plain Python and scipy (the flight is integrated once per run, outside the compiled core).
In metres and seconds, with X the horizontal distance down the fall line, Y across the
slope and Z the elevation, the skier is a point mass under gravity and the drag
``−|v| v / L_g`` of the model (the drag acceleration ``v²/L_g``, eq. Lg)::

    dX/dt = v_X,  dY/dt = v_Y,  dZ/dt = v_Z,  dv/dt = (0, 0, −g) − |v| v / L_g

from the take-off on the profile with the velocity tangent to the snow, until the skier is
back on the profile ``Z = z(X)`` (a terminal event of ``solve_ivp``).  The speed normal to
the snow at the landing, ``v_n``, gives the equivalent fall height ``v_n² / (2 g)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

#: Longest flight followed [s]: far beyond any jump on a ski slope (bounds the work).
MAX_FLIGHT_TIME = 60.0
#: Relative and absolute tolerances of the flight's integration.
FLIGHT_RTOL = 1e-10
FLIGHT_ATOL = 1e-10
#: Points of the flight path kept for plotting.
FLIGHT_SAMPLES = 60


class FlightStart(NamedTuple):
    """The take-off: position [m] and velocity [m/s] in (X, Y, Z)."""

    position: tuple[float, float, float]
    velocity: tuple[float, float, float]


class FlightEnd(NamedTuple):
    """The end of a flight.

    Attributes
    ----------
    landed : bool
        True when the skier is back on the profile; False when the flight left the
        profile's end first (``horizontal`` is then the profile's end).
    time : float
        Time of flight [s].
    position, velocity : tuple of float
        Position [m] and velocity [m/s] in (X, Y, Z) at the end.
    path : ndarray
        Positions along the flight, evenly spaced in time, for plotting.
    """

    landed: bool
    time: float
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    path: np.ndarray  #: positions (X, Y, Z) [m] along the flight, shape (FLIGHT_SAMPLES, 3)


def fly(
    start: FlightStart,
    surface: Callable[[float], float],
    end_x: float,
    gravity: float,
    drag_length: float,
) -> FlightEnd:
    """Follow the flight from ``start`` until the skier is back on ``surface``.

    Parameters
    ----------
    start : FlightStart
        The take-off.
    surface : callable
        Elevation z(X) [m] of the profile at horizontal distance X [m].
    end_x : float
        Horizontal distance of the profile's end [m]: the flight ends there unlanded.
    gravity : float
        g [m/s²].
    drag_length : float
        L_g [m] (inf: no drag).
    """
    from scipy.integrate import solve_ivp

    k = 0.0 if math.isinf(drag_length) else 1.0 / drag_length

    def rhs(_t: float, w: np.ndarray) -> np.ndarray:
        v = w[3:]
        speed = math.sqrt(float(v @ v))
        return np.concatenate((v, [0.0, 0.0, -gravity] - k * speed * v))

    def height(_t: float, w: np.ndarray) -> float:
        return float(w[2] - surface(float(w[0])))

    def beyond(_t: float, w: np.ndarray) -> float:
        return float(end_x - w[0])

    height.terminal = True  # type: ignore[attr-defined]
    height.direction = -1.0  # type: ignore[attr-defined]
    beyond.terminal = True  # type: ignore[attr-defined]
    beyond.direction = -1.0  # type: ignore[attr-defined]
    w0 = np.array([*start.position, *start.velocity], dtype=float)
    # The flight leaves the snow tangentially: the gap grows from zero, so the landing
    # event is watched from the first step on (its direction −1 ignores the start).
    sol = solve_ivp(
        rhs,
        (0.0, MAX_FLIGHT_TIME),
        w0,
        method="DOP853",
        rtol=FLIGHT_RTOL,
        atol=FLIGHT_ATOL,
        events=(height, beyond),
        max_step=0.05,
        dense_output=True,
    )
    landed = sol.t_events[0].size > 0
    if landed or sol.t_events[1].size:  # on the snow, or past the profile's end
        which = 0 if landed else 1
        t_end, w_end = float(sol.t_events[which][0]), sol.y_events[which][0]
    else:  # MAX_FLIGHT_TIME reached
        t_end, w_end = float(sol.t[-1]), sol.y[:, -1]
    path = sol.sol(np.linspace(0.0, t_end, FLIGHT_SAMPLES))[:3].T
    x, y, z, vx, vy, vz = (float(c) for c in w_end)
    return FlightEnd(landed, t_end, (x, y, z), (vx, vy, vz), path)
