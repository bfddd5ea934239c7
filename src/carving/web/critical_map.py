"""The map of the critical slope α_c over friction × sidecut radius, for the current skier.

For a skier of drag length L_g, each sidecut radius R_sc gives K = R_sc / L_g; each
(μ, R_sc) point of the grid is one :func:`carving.analysis.critical.critical_gradient`
search (sec. "sec:gradient", eq. cr-angle) for the run's turn end, transition, balance
law and root policy.  A map takes seconds, so it is computed on demand in a background
thread: the page polls :func:`job_status` for its progress.  Finished maps are cached
by everything they depend on, so a second request (any page, any client) is immediate.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from carving.analysis.critical import SlopeSearch, critical_gradient
from carving.analysis.roots import ConvergenceError
from carving.model.errors import ParameterError
from carving.web.messages import error_text

#: The frictions of the map [-]: snow's μ ≈ 0.02-0.12 (sec. "estimates").
FRICTIONS = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12)
#: The sidecut radii of the map [m]: from slalom (13 m) to downhill (50 m) skis.
RADII = (10.0, 13.0, 20.0, 30.0, 40.0, 50.0)
#: Tolerance of each α_c on the map [deg]: far below what a contour shows.
MAP_TOLERANCE_DEG = 1e-3
#: Most maps kept.
MAX_MAPS = 32


class MapKey(NamedTuple):
    """What a map depends on: the skier's L_g, the grid, and the search but K and μ."""

    drag_length: float
    frictions: tuple[float, ...]
    radii: tuple[float, ...]
    search: SlopeSearch


@dataclass
class MapJob:
    """A map being computed, or done.

    Attributes
    ----------
    key : MapKey
    done : int
        Grid points finished.
    alpha_c : ndarray
        α_c [deg] by (radius, friction); NaN where there is none (yet).
    error : str
        Why the map failed, in words (empty when it did not).
    """

    key: MapKey
    done: int = 0
    alpha_c: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    error: str = ""

    @property
    def total(self) -> int:
        """Grid points of the map."""
        return len(self.key.frictions) * len(self.key.radii)

    @property
    def finished(self) -> bool:
        """True when every point is done (or the job failed)."""
        return self.done >= self.total or bool(self.error)


_JOBS: dict[MapKey, MapJob] = {}
_LOCK = threading.Lock()


def map_key(
    search: SlopeSearch,
    drag_length: float,
    frictions: tuple[float, ...] = FRICTIONS,
    radii: tuple[float, ...] = RADII,
) -> MapKey:
    """The key of a map for ``search`` (its K and μ are the grid's, so they are dropped)."""
    return MapKey(
        drag_length, frictions, radii, replace(search, sidecut_parameter=0.0, friction=0.0)
    )


def start(key: MapKey) -> MapJob:
    """The map of ``key``: the finished one, the one being computed, or a new one started
    in a background thread."""
    with _LOCK:
        job = _JOBS.get(key)
        if job is not None and not job.error:
            return job
        if len(_JOBS) >= MAX_MAPS:
            for old in [k for k, j in _JOBS.items() if j.finished][: len(_JOBS) - MAX_MAPS + 1]:
                del _JOBS[old]
        job = MapJob(key, alpha_c=np.full((len(key.radii), len(key.frictions)), np.nan))
        _JOBS[key] = job
    threading.Thread(target=_compute, args=(job,), daemon=True, name="alpha-c-map").start()
    return job


def job_status(key: MapKey) -> MapJob | None:
    """The map of ``key`` if one was started."""
    with _LOCK:
        return _JOBS.get(key)


def _compute(job: MapJob) -> None:
    key = job.key
    try:
        for i, radius in enumerate(key.radii):
            for j, mu in enumerate(key.frictions):
                search = replace(
                    key.search, sidecut_parameter=radius / key.drag_length, friction=mu
                )
                found = critical_gradient(search, tol_deg=MAP_TOLERANCE_DEG).alpha_c_deg
                job.alpha_c[i, j] = math.nan if found is None else found
                job.done += 1
    except (ParameterError, ConvergenceError, ArithmeticError) as err:
        job.error = f"the map could not be computed: {error_text(err)}"
