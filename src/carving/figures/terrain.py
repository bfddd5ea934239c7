"""Figures of the terrain extension (docs/terrain.md): runs over a varying slope.

terrain-gradient: the default run (15°, slalom skis) as the slope flattens to 8° over 40 m
and the turns slow; terrain-airborne: a slow skier on a 30° slope meets a sharp knoll in the
Upper-C of the first turn, below the lower speed limit (counter-inclined, squared root
policy: the only place a take-off is reachable, docs/terrain.md), leaves the snow and lands.
Each is drawn by :func:`carving.plotting.terrain.plot_terrain_run`.
"""

from __future__ import annotations

from carving.analysis.spec_build import build_run
from carving.figures.base import PaperFigure, run_data
from carving.model.simulate import simulate_run
from carving.plotting.style import styled
from carving.plotting.terrain import plot_terrain_run

#: The run over a change of gradient (options of the run specification).
GRADIENT_RUN = {"turns": 8, "terrain": "gradient:to=8,length=40,at=20"}
#: The run that takes off from a knoll.
AIRBORNE_RUN = {
    "slope": 30.0,
    "v0": 0.3,
    "beta0": 35.0,
    "root": "squared",
    "turns": 2,
    "terrain": "knoll:height=1,length=5,at=3",
    "flight": True,
}


@styled
def terrain_gradient() -> PaperFigure:
    """The default run as the slope flattens from 15° to 8°."""
    result = simulate_run(build_run(GRADIENT_RUN).setup)
    data = run_data(result)
    slopes = result.turns[-1].slopes
    if slopes is not None:
        data["slope_end_deg"] = slopes.slope_end_deg
    return PaperFigure("terrain-gradient", plot_terrain_run(result), data)


@styled
def terrain_airborne() -> PaperFigure:
    """A take-off from a knoll and the flight to the landing."""
    result = simulate_run(build_run(AIRBORNE_RUN).setup)
    data = run_data(result)
    if result.takeoff is not None:
        data["takeoff"] = result.takeoff.as_dict()
    if result.landing is not None:
        data["landing"] = result.landing.as_dict()
    return PaperFigure("terrain-airborne", plot_terrain_run(result), data)
