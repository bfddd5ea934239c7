"""What a paper figure is: the matplotlib figure, the data behind it, and its registry entry.

Every figure function of :mod:`carving.figures` returns a :class:`PaperFigure`:
the :class:`~matplotlib.figure.Figure` (drawn without pyplot) and a small dict
of the numbers that say what it shows (for a run: its turns, how it ended and
where), so that a test or a reader can check the figure against the paper's
caption and text without looking at pixels.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from carving.model.results import RunResult, Turn
from carving.plotting.run import END_WORDS, end_note, trajectory_figsize  # noqa: F401 (re-exported)


@dataclass(frozen=True, eq=False)
class PaperFigure:
    """A reproduced figure of the paper.

    Attributes
    ----------
    label : str
        The paper's ``\\label`` of the figure, e.g. ``"fig-r3"``.
    figure : Figure
        The drawing.
    data : dict
        The numbers behind it (plain floats, ints, strings and lists), e.g. for
        a run figure the number of turns, the last turn's end reason and β.
    """

    label: str
    figure: Figure
    data: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class FigureSpec:
    """A figure of the paper and the function that reproduces it.

    Attributes
    ----------
    label : str
        The paper's ``\\label`` (also the output file's stem).
    caption : str
        The paper's caption.
    section : str
        The section of the paper that discusses the figure.
    presets : tuple of str
        The paper runs (:data:`carving.RUN_PRESETS`) it is drawn from.
    draw : callable
        ``draw() -> PaperFigure``.
    note : str
        How the reproduction is made, where the paper leaves a choice.
    kind : str
        ``"result"`` (a figure of the model's results), ``"schematic"`` (a
        drawing of the model's geometry and forces) or ``"extension"`` (a figure of an
        extension of the model beyond the paper).
    """

    label: str
    caption: str
    section: str
    presets: tuple[str, ...]
    draw: Callable[[], PaperFigure]
    note: str = ""
    kind: str = "result"


def trajectory_axes(
    down: tuple[float, float],
    across: tuple[float, float],
    width: float,
    legend_height: float = 0.0,
) -> tuple[Figure, Axes]:
    """A new figure with one equal-aspect axes sized to a section of slope.

    Parameters
    ----------
    down, across : (float, float)
        The section shown [R_sc]: y down the fall line (drawn left to right)
        and x across the slope.
    width : float
        Width of the figure [in]: :data:`~carving.plotting.style.PAGE_WIDTH`
        or :data:`~carving.plotting.style.COLUMN_WIDTH`.
    legend_height : float
        Room for a legend above the axes [in].
    """
    extent = (down[1] - down[0], across[1] - across[0])
    fig = Figure(figsize=trajectory_figsize(extent, width, legend_height), layout="constrained")
    ax = fig.subplots()
    ax.set_xlim(*down)
    ax.set_ylim(*across)
    ax.set_aspect("equal", adjustable="box")
    return fig, ax


def data_section(
    turns: Sequence[Turn], margin: float = 0.08
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The section of slope the turns cover [R_sc], ``(y0, y1), (x0, x1)``, with a margin
    of ``margin`` times the width across the slope on every side."""
    y0 = min(float(t.samples.y.min()) for t in turns)
    y1 = max(float(t.samples.y.max()) for t in turns)
    x0 = min(float(t.samples.x.min()) for t in turns)
    x1 = max(float(t.samples.x.max()) for t in turns)
    m = margin * (x1 - x0)
    return (y0 - m, y1 + m), (x0 - m, x1 + m)


#: Short words for how a turn ended, for the notes on the figures.
def turn_data(turn: Turn) -> dict[str, Any]:
    """The numbers of one turn that a figure's reader checks (angles [deg], speeds [V_sc])."""
    s = turn.summary
    return {
        "index": turn.index,
        "direction": turn.direction,
        "reason": turn.reason.value,
        "beta_start_deg": s.beta_start_deg,
        "beta_end_deg": s.beta_end_deg,
        "v_start": s.v_start,
        "v_end": s.v_end,
        "R_min": s.R_min,
        "psi_max_deg": s.psi_max_deg,
        "phi_max_deg": s.phi_max_deg,
        "beta_at_phi_max_deg": s.beta_at_phi_max_deg,
        "g_max": s.g_max,
        "mean_v": s.mean_v,
        "mean_inv_R": s.mean_inv_R,
        "dy": s.dy,
    }


def run_data(result: RunResult, drawn: int | None = None) -> dict[str, Any]:
    """The numbers of a run that a figure's reader checks.

    Parameters
    ----------
    result : RunResult
        The run.
    drawn : int, optional
        Number of turns drawn (default: all).

    Returns
    -------
    dict
        ``preset``, ``slope_deg``, ``turns`` (simulated), ``turns_drawn``,
        ``status``, ``completed``, ``last_turn`` (index), ``end_reason``,
        ``end_beta_deg``, ``end_speed`` [V_sc], ``end_speeds`` (per turn),
        ``settled`` (:func:`speeds_settle`) and ``last`` (:func:`turn_data` of
        the last turn).
    """
    last = result.last_turn
    return {
        "preset": result.setup.name,
        "slope_deg": result.setup.parameters.slope_deg,
        "turns": len(result.turns),
        "turns_drawn": len(result.turns) if drawn is None else drawn,
        "status": result.status.value,
        "completed": result.completed,
        "last_turn": last.index,
        "end_reason": last.reason.value,
        "end_beta_deg": last.summary.beta_end_deg,
        "end_speed": last.summary.v_end,
        "end_speeds": [float(v) for v in result.end_speeds()],
        "settled": speeds_settle(result.end_speeds()),
        "last": turn_data(last),
    }


def speeds_settle(
    end_speeds: Sequence[float] | np.ndarray, last: int = 3, rtol: float = 1e-3
) -> bool:
    """True when the last ``last`` end speeds [V_sc] agree to ``rtol``: the run has
    settled into its asymptotic turn."""
    v = np.asarray(end_speeds, dtype=float)[-last:]
    return bool(v.size == last and np.ptp(v) <= rtol * float(np.abs(v).max()))
