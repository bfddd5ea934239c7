"""Figures of the finite transitions (issue 10 §2, §4; docs/transitions.md).

``ext-crossover``: the paper's 15° slalom run with the instantaneous transition and with
straight crossovers of 0.2 s and 0.4 s: trajectories and the speed against time.
``ext-skid``: the paper's steered run (20°, Δβ = 45°) with the instantaneous pivot of
eq. str2 and with skidded phases of lateral resistance C = 0.5 and 2: trajectories (the
skidded phases marked) and the speed against time.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from carving.figures.base import FigureSpec, PaperFigure
from carving.model.presets import run_preset
from carving.model.results import RunResult
from carving.model.simulate import simulate_run
from carving.model.transitions import Crossover, SkiddedPivot, Transition
from carving.plotting.palette import RUN_END_COLOUR, ski_class_colour
from carving.plotting.run import plot_trajectory, trajectory_pieces
from carving.plotting.style import PAGE_WIDTH, styled

#: Turns of the runs drawn.
TURNS = 8
#: Durations of the crossovers of ``ext-crossover`` [s].
CROSSOVER_SECONDS = (0.2, 0.4)
#: Lateral resistances of ``ext-skid`` [-].
LATERAL_RESISTANCES = (0.5, 2.0)
#: Line styles of the runs compared, the paper's first.
STYLES = ("-", "--", ":")


@styled
def _compare(runs: list[tuple[str, RunResult]], colours: list[str]) -> Figure:
    """Trajectories (top, the fall line left to right) and the speed against time through
    the turns and the transitions (bottom)."""
    fig = Figure(figsize=(PAGE_WIDTH, 4.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, height_ratios=(1.4, 1.0))
    for (label, r), style, colour in zip(runs, STYLES, colours, strict=False):
        plot_trajectory(r, top, title=False, label=label, linestyle=style, color=colour)
        t = np.concatenate(trajectory_pieces(r.turns, "t"))
        v = np.concatenate(trajectory_pieces(r.turns, "v"))
        bottom.plot(t, v, linestyle=style, color=colour, label=label, linewidth=1.0)
    _unlabel_duplicates(top)
    top.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    bottom.set_xlabel(r"$t$ [$T_\mathrm{sc}$]")
    bottom.set_ylabel(r"$v$ [$V_\mathrm{sc}$]")
    bottom.legend(loc="lower right", fontsize="small")
    return fig


def _unlabel_duplicates(ax: Axes) -> None:
    """Keep one legend entry per label (each run draws its transition dots)."""
    seen: set[str] = set()
    for line in ax.get_lines():
        label = str(line.get_label())
        if label in seen:
            line.set_label("_" + label)
        seen.add(label)


def _data(runs: list[tuple[str, RunResult]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for label, r in runs:
        t = r.turns[0].transition_after
        out[label] = {
            "status": r.status.value,
            "end_speeds": [float(v) for v in r.end_speeds()],
            "y_end": float(np.concatenate(trajectory_pieces(r.turns, "y"))[-1]),
        }
        if t is not None:
            out[label]["first_transition"] = {
                k: v for k, v in t.summary.as_dict().items() if isinstance(v, (int, float))
            }
    return out


def ext_crossover() -> PaperFigure:
    """Finite versus instantaneous transitions on the 15° slalom run."""
    base = run_preset("15deg").with_changes(turns=TURNS)
    scales = base.skier.scales(base.parameters.slope_deg)  # type: ignore[union-attr]
    runs = [("instantaneous (paper)", simulate_run(base))]
    for seconds in CROSSOVER_SECONDS:
        crossover = Crossover(duration=seconds / scales.carving_time)
        setup = base.with_changes(transition=Transition(0.0, crossover))
        runs.append((f"crossover {seconds:g} s", simulate_run(setup)))
    colours = [ski_class_colour("SL"), RUN_END_COLOUR, ski_class_colour("DH")]
    return PaperFigure("ext-crossover", _compare(runs, colours), _data(runs))


def ext_skid() -> PaperFigure:
    """Skidded versus instantaneous steering on the 20° steered run (Δβ = 45°)."""
    base = run_preset("20deg-steered-45").with_changes(turns=TURNS)
    steering = base.transition.steering_deg
    runs = [("instantaneous pivot (eq. str2)", simulate_run(base))]
    for c in LATERAL_RESISTANCES:
        setup = base.with_changes(transition=Transition(steering, skid=SkiddedPivot(c)))
        runs.append((f"skidded, $C = {c:g}$", simulate_run(setup)))
    colours = [ski_class_colour("SL"), RUN_END_COLOUR, ski_class_colour("DH")]
    return PaperFigure("ext-skid", _compare(runs, colours), _data(runs))


#: The gallery entries of these figures (kind "extension": not the paper's).
TRANSITION_FIGURES = (
    FigureSpec(
        "ext-crossover",
        "Finite versus instantaneous transitions: the 15° slalom run (μ = 0.04, K = 0.0325, "
        "β_fin = 162°) with the paper's instantaneous transition and with straight "
        "crossovers of 0.2 s and 0.4 s on flat skis. Top: the first 8 turns (the dots mark "
        "the ends of the turns; the straight segments follow them). Bottom: the speed "
        "against time through the turns and the crossovers.",
        "Finite transitions (docs/transitions.md)",
        ("15deg",),
        ext_crossover,
        "The trajectory is continuous in direction through each crossover (no steering).",
        kind="extension",
    ),
    FigureSpec(
        "ext-skid",
        "Skidded versus instantaneous steering: the steered run (α = 20°, Δβ = 45°) with "
        "the instantaneous pivot of eq. str2 and with skidded phases of lateral resistance "
        "C = 0.5 and 2 (thick light blue: the skidded phases). Top: the first 8 turns. "
        "Bottom: the speed against time through the turns and the transitions.",
        "A skidded phase (docs/transitions.md)",
        ("20deg-steered-45",),
        ext_skid,
        "Under the squared root policy, as the paper's steered run; as C grows the runs "
        "approach the instantaneous pivot. A weak lateral resistance dissipates less than "
        "the pivot of eq. str2: the slide is long and gravity does work on it.",
        kind="extension",
    ),
)
