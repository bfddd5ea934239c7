"""Course setting: how gate distance and offset change the fastest line.

Each cell of a (vertical gate distance × lateral offset) grid is a regular course
(:func:`carving.model.course.generated_course`) whose fastest line is found by
:func:`optimise_line`.  The loop is bounded by the grid's size, each cell's budget and
the whole grid's time (:data:`MAX_GRID_SECONDS`).  It is a sweep of its own for now; it
belongs on the sweep machinery (``carving.studies``) once that exists, which would add
parallel cells and resumable results.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from carving.courses.optimise import CourseInfeasibleError, LineOptions, Progress, optimise_line
from carving.model.course import generated_course
from carving.model.errors import ParameterError, check_whole
from carving.model.spec import RunSpec

#: Most cells of a course-setting grid.
MAX_CELLS = 400
#: Most seconds the whole grid may take (cells × each cell's time limit): a day.
MAX_GRID_SECONDS = 86400.0


@dataclass(frozen=True)
class SettingCell:
    """One course of the grid and its fastest line (nan where no line passes).

    Attributes
    ----------
    gate_distance_m, gate_offset_m : float
        The course setting [m].
    feasible : bool
        A line passes every gate.
    total_time_s : float
        Time to the last gate [s].
    time_per_gate_s : float
        Mean time between gates [s].
    mean_gate_speed_kmh, min_gate_speed_kmh, max_gate_speed_kmh : float
        Speed at the gates [km/h].
    R_min_m, phi_max_deg, g_max : float
        Extremes over the turns: least radius [m], greatest Φ [deg], greatest g-force [g].
    mean_steering_deg : float
        Mean steering angle of the transitions [deg].
    skid_energy_J : float
        Energy dissipated by skidding in the transitions [J].
    evaluations : int
        Runs the optimiser simulated.
    message : str
        Why no line passes (empty when one does).
    """

    gate_distance_m: float
    gate_offset_m: float
    feasible: bool
    total_time_s: float
    time_per_gate_s: float
    mean_gate_speed_kmh: float
    min_gate_speed_kmh: float
    max_gate_speed_kmh: float
    R_min_m: float
    phi_max_deg: float
    g_max: float
    mean_steering_deg: float
    skid_energy_J: float
    evaluations: int
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        """For files."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class CourseSetting:
    """The grid: cells in order of gate distance, then offset."""

    discipline: str
    gates: int
    slope_deg: float
    start_speed_kmh: float
    cells: tuple[SettingCell, ...]

    def columns(self) -> dict[str, np.ndarray]:
        """One column per field of :class:`SettingCell` (for CSV/Parquet)."""
        names = [k for k in SettingCell.__dataclass_fields__ if k != "message"]
        cols = {k: np.array([getattr(c, k) for c in self.cells]) for k in names}
        cols["message"] = np.array([c.message for c in self.cells], dtype=object)
        return cols

    def to_dict(self) -> dict[str, Any]:
        """For files."""
        return {
            "discipline": self.discipline,
            "gates": self.gates,
            "slope_deg": self.slope_deg,
            "start_speed_kmh": self.start_speed_kmh,
            "cells": [c.as_dict() for c in self.cells],
            "units": {"length": "m", "time": "s", "speed": "km/h", "angle": "deg"},
        }


def course_setting(
    distances_m: Sequence[float],
    offsets_m: Sequence[float],
    discipline: str = "SL",
    gates: int = 6,
    slope_deg: float = 15.0,
    start_speed_kmh: float = 30.0,
    spec: RunSpec | Mapping[str, Any] | None = None,
    options: LineOptions | None = None,
    progress: Callable[[int, int, Progress | None], None] | None = None,
) -> CourseSetting:
    """The fastest line of each regular course of the grid.

    Parameters
    ----------
    distances_m, offsets_m : sequences of float
        Vertical gate distances and lateral offsets [m] (ranges of
        :func:`~carving.model.course.generated_course`); at most :data:`MAX_CELLS` cells.
    discipline, gates, slope_deg, start_speed_kmh
        As in :func:`~carving.model.course.generated_course`.
    spec, options
        As in :func:`optimise_line` (``options`` is each cell's budget).
    progress : callable, optional
        ``progress(cell, cells, optimiser_progress)``.
    """
    check_whole("gates", gates, 1, 200)
    if not distances_m or not offsets_m:
        raise ParameterError("gate_distance", "needs one or more distances and offsets")
    cells_total = len(distances_m) * len(offsets_m)
    if cells_total > MAX_CELLS:
        raise ParameterError(
            "gate_distance", f"x offsets must be at most {MAX_CELLS} cells, got {cells_total}"
        )
    _check_distinct("gate_distance", distances_m)
    _check_distinct("gate_offset", offsets_m)
    _check_grid_budget(options or LineOptions(), cells_total)
    courses = [
        generated_course(discipline, gates, d, o, slope_deg, start_speed_kmh)
        for d in distances_m
        for o in offsets_m
    ]  # all validated before any work
    cells = []
    for n, course in enumerate(courses):
        d = course.gates[0].down_m - course.start.down_m
        o = abs(course.gates[0].across_m - course.start.across_m)

        def report(p: Progress, n: int = n) -> None:
            if progress is not None:
                progress(n + 1, cells_total, p)

        try:
            sol = optimise_line(course, spec, options, report)
        except CourseInfeasibleError as err:
            cells.append(_infeasible(d, o, str(err)))
            continue
        speeds = np.array([g.speed_kmh for g in sol.gates])
        turns = sol.turns
        cells.append(
            SettingCell(
                d,
                o,
                True,
                sol.total_time_s,
                sol.total_time_s / len(sol.gates),
                float(speeds.mean()),
                float(speeds.min()),
                float(speeds.max()),
                min(t.R_min_m for t in turns),
                max(t.phi_max_deg for t in turns),
                max(t.g_max for t in turns),
                float(np.mean([t.steering_deg for t in turns[:-1]])) if len(turns) > 1 else 0.0,
                sum(t.skid_energy_J for t in turns),
                sol.evaluations,
            )
        )
    return CourseSetting(str(discipline).upper(), gates, slope_deg, start_speed_kmh, tuple(cells))


def _check_distinct(name: str, values: Sequence[float]) -> None:
    """Refuse a value given twice (the grid would compute the same courses again)."""
    seen: set[float] = set()
    for v in values:
        x = float(v)
        if x in seen:
            raise ParameterError(name, f"has {x:g} more than once: give each value once")
        seen.add(x)


def _check_grid_budget(options: LineOptions, cells: int) -> None:
    """Refuse a grid whose cells' time limits add up to more than :data:`MAX_GRID_SECONDS`."""
    total = cells * options.time_limit_s
    if total > MAX_GRID_SECONDS:
        raise ParameterError(
            "time_limit_s",
            f"= {options.time_limit_s:g} s a course x {cells} courses = {total:g} s, more "
            f"than the {MAX_GRID_SECONDS:g} s (a day) a grid may take: lower it or give "
            f"fewer distances or offsets",
        )


def _infeasible(d: float, o: float, message: str) -> SettingCell:
    nan = float("nan")
    return SettingCell(d, o, False, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, 0, message)
