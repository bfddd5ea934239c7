"""Figures of a run over a terrain profile: the trajectory above the profile it runs on.

The trajectory is drawn on the unrolled slope (distance s down the profile, left to right,
and x across it), in metres, and below it, on the same s, the profile's elevation with
the part the run covers in the colour of the skis, the local slope angle α(s) on a twin
axis, and a take-off, its flight and its landing where the skier left the snow.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from carving.model.results import RunResult
from carving.plotting.palette import (
    FLIGHT_COLOUR,
    RUN_END_COLOUR,
    TERRAIN_COLOUR,
    ski_class_colour,
)
from carving.plotting.run import end_note, plot_trajectory, run_title, ski_class
from carving.plotting.style import PAGE_WIDTH

#: Profile shown before and after the part the run covers [m].
PROFILE_MARGIN_M = 5.0


def plot_profile(result: RunResult, ax: Axes) -> None:
    """Draw the profile under the run: elevation z(s) [m] against the arc length s [m],
    the local slope α(s) [deg] on a twin axis, the take-off and the flight."""
    profile, sc = result.setup.terrain, result.scales
    if profile is None or sc is None:
        raise ValueError("a profile plot needs a run over a terrain (with a skier)")
    s_run = np.concatenate([t.samples.y for t in result.turns]) * sc.sidecut_radius
    lo = max(float(s_run.min()) - PROFILE_MARGIN_M, 0.0)
    hi = min(float(s_run.max()) + PROFILE_MARGIN_M, profile.length)
    if result.landing is not None:
        hi = min(max(hi, result.landing.s_m + PROFILE_MARGIN_M), profile.length)
    s = np.linspace(lo, hi, 600)
    here = profile.at(s)
    floor = float(here.elevation.min()) - 1.0
    ax.fill_between(s, here.elevation, floor, color=TERRAIN_COLOUR, alpha=0.35, linewidth=0)
    ax.plot(s, here.elevation, color=TERRAIN_COLOUR, linewidth=1.0, label="profile")
    run = np.linspace(float(s_run.min()), float(s_run.max()), 300)
    ax.plot(run, profile.at(run).elevation, color=ski_class_colour(ski_class(result)),
            linewidth=2.0, label="skied")  # fmt: skip
    up, down = result.takeoff, result.landing
    if up is not None:
        ax.plot([up.s_m], [up.elevation_m], marker="^", color=FLIGHT_COLOUR, linestyle="none",
                markersize=5, label="take-off")  # fmt: skip
    if down is not None and down.path:
        ps, pz = zip(*down.path, strict=True)
        ax.plot(ps, pz, color=FLIGHT_COLOUR, linestyle="--", linewidth=1.0, label="flight")
        if down.landed:
            ax.plot([down.s_m], [down.elevation_m], marker="v", color=FLIGHT_COLOUR,
                    linestyle="none", markersize=5, label="landing")  # fmt: skip
    ax.set_xlim(lo, hi)
    # The snow reaches the axes' bottom (no white strip under the shaded ground).
    ax.set_ylim(bottom=floor)
    ax.set_xlabel(r"$s$, down the profile [m]")
    ax.set_ylabel(r"elevation $z$ [m]")
    twin = ax.twinx()
    twin.plot(s, here.slope_deg, color="0.2", linewidth=0.8, linestyle=":", label=r"slope $\alpha$")
    twin.set_ylabel(r"slope $\alpha$ [deg]")
    lines = ax.get_legend_handles_labels()
    extra = twin.get_legend_handles_labels()
    ax.legend(lines[0] + extra[0], lines[1] + extra[1], loc="best", fontsize="small")


def _mark_end(result: RunResult, ax: Axes) -> None:
    """Mark where a run that did not complete ended on its trajectory [m]: ▲ for a
    take-off, × for any other reason, with :func:`end_note`."""
    last = result.last_turn
    if result.completed or len(last.samples) == 0 or result.scales is None:
        return
    r = result.scales.sidecut_radius
    y, x = last.samples.y[-1] * r, last.samples.x[-1] * r
    airborne = result.takeoff is not None
    colour = FLIGHT_COLOUR if airborne else RUN_END_COLOUR
    ax.plot(y, x, "^" if airborne else "x", color=colour, markeredgewidth=1.2, zorder=3)
    ax.annotate(end_note(last), (y, x), xytext=(6, 6), textcoords="offset points",
                color=RUN_END_COLOUR)  # fmt: skip


def plot_terrain_run(result: RunResult) -> Figure:
    """The trajectory on the unrolled slope [m] above the profile it runs on (shared s)."""
    fig = Figure(figsize=(PAGE_WIDTH, 4.6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[1.0, 1.1])
    plot_trajectory(result, top, dimensional=True, title=False)
    top.set_aspect("auto")
    _mark_end(result, top)
    top.set_xlabel("")
    top.set_ylabel(r"$x$, across [m]")
    # The trajectory's marks (the counter-inclined band, the transitions) need a key.
    if top.get_legend_handles_labels()[0]:
        top.legend(loc="best", fontsize="small")
    plot_profile(result, bottom)
    assert result.setup.terrain is not None  # plot_profile checked
    fig.suptitle(f"{run_title(result)}; terrain {result.setup.terrain.name}")
    return fig
