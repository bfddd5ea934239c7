"""Figures of a run: the trajectory on the slope and R, v, Φ, g-force against β.

The functions draw on matplotlib ``Axes`` given by the caller or on a new
``Figure`` (created without pyplot, so no GUI backend and no global state), and
return the figure.  The four-panel figure is the paper's run figure
(e.g. fig-r2): one curve per turn, the first turn starting at β_ini, the others
at 180° − β_fin (+ Δβ).  Every run is drawn in the colour of its ski class
(:mod:`carving.plotting.palette`), and the parts of a turn where the skier is
counter-inclined (Φ < 0, eq. turn-phi) are marked: a band under the
trajectory, a shaded Φ < 0 half of the Φ panel.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from carving.io.files import atomic_save
from carving.model.reasons import Termination
from carving.model.results import RunResult, Turn, TurnSamples
from carving.model.transition_record import PHASE_SKID
from carving.plotting.palette import (
    COUNTER_INCLINED_COLOUR,
    RUN_END_COLOUR,
    SKID_PHASE_COLOUR,
    ski_class_colour,
    turn_shades,
)
from carving.plotting.style import DEFAULT_DPI, PAGE_WIDTH, paper_style, styled

#: Line styles used by :func:`plot_trajectories` for several runs (SL, GS, DH as in fig-tr-comb).
RUN_STYLES = ("-", "--", "-.", ":")
#: Legend text of the counter-inclined band.
COUNTER_INCLINED_LABEL = r"counter-inclined, $\Phi < 0$"

#: The four panels of the paper's run figures: key, axis label, and the samples' quantity.
PANEL_QUANTITIES: tuple[tuple[str, str, Callable[[TurnSamples], np.ndarray]], ...] = (
    ("R", r"$R$ [$R_\mathrm{sc}$]", lambda s: s.R),
    ("v", r"$v$ [$V_\mathrm{sc}$]", lambda s: s.v),
    ("phi", r"$\Phi$ [deg]", lambda s: s.phi_deg),
    ("g", r"g-force [$g$]", lambda s: s.g_force),
)
#: Index of the Φ panel in :data:`PANEL_QUANTITIES`.
PHI_PANEL = 2
#: Legend text of the dots between turns on a trajectory.
TRANSITION_LABEL = "transition between turns"
#: In :func:`plot_run`, the first turns drawn in colour (with the last); those between
#: are drawn thin and grey, so that the transient and the settled turn stand out.
FIRST_TURNS = 3
#: Line styles of the first turns in :func:`plot_run` (the last turn is solid and thicker).
FIRST_TURN_STYLES = ("-", "--", "-.")
#: Colour of the turns between the first and the last in :func:`plot_run`.
MIDDLE_TURNS_COLOUR = "0.75"
#: Short words for how a turn ended, for the notes beside a run's end (×).
END_WORDS: dict[Termination, str] = {
    Termination.NO_BALANCE: "balance lost",
    Termination.STOPPED: "stopped",
    Termination.LOWER_SPEED_LIMIT: "below the lower speed limit",
}
#: Margins around a trajectory's axes, for sizing the figure to the data [in]:
#: left (tick labels and y label), right, bottom (x label), top.
TRAJECTORY_MARGINS = (0.55, 0.08, 0.42, 0.08)


def ski_class(result: RunResult) -> str | None:
    """The ski class of a run (``"SL"``, ``"GS"``, ``"DH"``, or None without a skier)."""
    skier = result.setup.skier
    return None if skier is None else skier.name


def turn_colours(n: int, ski: str | None = None) -> list[tuple[float, ...]]:
    """``n`` shades of the ski class's colour, early turns dark, late turns light."""
    return list(turn_shades(n, ski))


def trajectory_figsize(
    extent: tuple[float, float], width: float = PAGE_WIDTH, legend_height: float = 0.0
) -> tuple[float, float]:
    """Width and height [in] of a figure whose equal-aspect axes fit ``extent`` exactly.

    Parameters
    ----------
    extent : (float, float)
        The data's extent down the fall line (drawn left to right) and across.
    width : float
        Width of the figure [in], e.g. a column (3.4) or a page (7).
    legend_height : float
        Room for a legend above or below the axes [in].
    """
    left, right, bottom, top = TRAJECTORY_MARGINS
    axes_width = width - left - right
    height = axes_width * extent[1] / extent[0] + bottom + top + legend_height
    return width, float(height)


def _mark_counter_inclined(ax: Axes, turns: Sequence[Turn], scale: float, label: bool) -> bool:
    """A band under the parts of the turns where Φ < 0; True when there is any.

    The band is a line collection (not a ``Line2D``), so that the axes' lines stay the
    trajectory's own.
    """
    from matplotlib.collections import LineCollection

    segments = []
    for t in turns:
        s = t.samples
        counter = s.phi < 0.0
        pairs = np.flatnonzero(counter[:-1] & counter[1:])
        xy = np.column_stack([s.y, s.x]) * scale
        segments += [xy[i : i + 2] for i in pairs]
    if not segments:
        return False
    band = LineCollection(
        segments,
        colors=COUNTER_INCLINED_COLOUR,
        linewidths=4.0,
        alpha=0.45,
        capstyle="butt",
        zorder=1,
        label=COUNTER_INCLINED_LABEL if label else None,
    )
    ax.add_collection(band, autolim=False)
    return True


def plot_trajectory(
    result: RunResult,
    ax: Axes | None = None,
    *,
    dimensional: bool = False,
    turns: Sequence[int] | None = None,
    label: str | None = None,
    title: bool = True,
    **line_kwargs: object,
) -> Figure:
    """Draw the trajectory of a run on the slope, the fall line running left to right.

    The line has the colour of the run's ski class; a band marks where the
    skier is counter-inclined (Φ < 0) and dots the transitions between turns.

    Parameters
    ----------
    result : RunResult
        The run.
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    dimensional : bool
        Axes in metres (needs the run's scales) instead of units of R_sc.
    turns : sequence of int, optional
        Turn numbers to draw (from 1); all if omitted.
    label : str, optional
        Legend label of the line.
    title : bool
        Put the run's parameters (:func:`run_title`) above the axes.
    **line_kwargs
        Passed to ``Axes.plot`` (e.g. ``color``, ``linestyle``).
    """
    scale = 1.0
    unit = r"$R_\mathrm{sc}$"
    if dimensional:
        if result.scales is None:
            raise ValueError("dimensional plots need a run whose setup has a skier")
        scale = result.scales.sidecut_radius
        unit = "m"
    chosen = [t for t in result.turns if turns is None or t.index in turns]
    # The fall line runs left to right, as in the paper's (wide) trajectory figures; the
    # line follows the finite transitions between the turns too.
    down = np.concatenate(trajectory_pieces(chosen, "y")) * scale
    across = np.concatenate(trajectory_pieces(chosen, "x")) * scale
    extent = (float(np.ptp(down)) or 1.0, float(np.ptp(across)) or 1.0)
    # A new figure is sized to the data (equal aspect), a page wide, at most 4 in high.
    width, height = trajectory_figsize(extent, PAGE_WIDTH, 0.3 if title else 0.0)
    fig, ax = _figure_and_axes(ax, (width, min(max(height, 1.5), 4.0)))
    kwargs = {"color": ski_class_colour(ski_class(result)), "linewidth": 1.0, **line_kwargs}
    ax.plot(down, across, label=label, zorder=2, **kwargs)  # type: ignore[arg-type]
    labelled = COUNTER_INCLINED_LABEL in [c.get_label() for c in ax.collections]
    _mark_counter_inclined(ax, chosen, scale, label=not labelled)
    _mark_skids(ax, chosen, scale)
    # Mark the transitions between turns.
    ends = [(t.samples.y[-1] * scale, t.samples.x[-1] * scale) for t in chosen[:-1]]
    if ends:
        ey, ex = zip(*ends, strict=True)
        dots = TRANSITION_LABEL not in [ln.get_label() for ln in ax.get_lines()]
        ax.plot(
            ey,
            ex,
            linestyle="none",
            marker="o",
            markersize=2.0,
            color=kwargs["color"],
            label=TRANSITION_LABEL if dots else None,
        )
    ax.set_xlabel(f"$y$, down the fall line [{unit}]")
    ax.set_ylabel(f"$x$ [{unit}]")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(run_title(result))
    return fig


#: Legend label of the skidded phases of finite transitions.
SKID_LABEL = "skidded phase"


def trajectory_pieces(turns: Sequence[Turn], axis: str) -> list[np.ndarray]:
    """The samples of ``axis`` ("x" or "y") of the turns and of the finite transitions
    after them, in order."""
    pieces = []
    for t in turns:
        pieces.append(getattr(t.samples, axis))
        if t.transition_after is not None:
            pieces.append(getattr(t.transition_after.path, axis))
    return pieces


def _mark_skids(ax: Axes, turns: Sequence[Turn], scale: float) -> None:
    """Draw the skidded phases of the transitions over the trajectory, labelled once."""
    labelled = SKID_LABEL in [ln.get_label() for ln in ax.get_lines()]
    for t in turns:
        tr = t.transition_after
        if tr is None or not tr.summary.skidded:
            continue
        skid = tr.path.phase == PHASE_SKID
        ax.plot(
            tr.path.y[skid] * scale,
            tr.path.x[skid] * scale,
            color=SKID_PHASE_COLOUR,
            linewidth=2.2,
            solid_capstyle="butt",
            zorder=3,
            label=None if labelled else SKID_LABEL,
        )
        labelled = True


def plot_trajectories(
    results: Sequence[RunResult],
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    styles: Sequence[str] = RUN_STYLES,
    colours: Sequence[str] | None = None,
    turns: Sequence[int] | None = None,
    dimensional: bool = False,
    title: bool = True,
) -> Figure:
    """Draw the trajectories of several runs on one slope, told apart by line style.

    Parameters
    ----------
    results : sequence of RunResult
        The runs (e.g. SL, GS and DH skis on the same slope, as in fig-tr-comb).
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    labels : sequence of str, optional
        Legend label of each run; the runs' names if omitted.
    styles : sequence of str
        Line style of each run, in order (solid, dashed, dash-dotted, dotted).
    colours : sequence of str, optional
        Colour of each run; the colour of its ski class if omitted.
    turns : sequence of int, optional
        Turn numbers to draw (from 1) in every run; all if omitted.
    dimensional : bool
        Axes in metres instead of units of R_sc (every run needs scales).
    title : bool
        Put the slope and friction above the axes.
    """
    fig, ax = _figure_and_axes(ax, (PAGE_WIDTH, 3.0))
    names = list(labels) if labels is not None else [r.setup.name for r in results]
    for i, (res, name) in enumerate(zip(results, names, strict=True)):
        colour = colours[i % len(colours)] if colours else ski_class_colour(ski_class(res))
        plot_trajectory(
            res,
            ax,
            dimensional=dimensional,
            turns=turns,
            label=name,
            title=False,
            linestyle=styles[i % len(styles)],
            color=colour,
        )
    if results:
        p = results[0].setup.parameters
        if title:
            ax.set_title(rf"$\alpha = {p.slope_deg:g}^\circ$, $\mu = {p.friction:g}$")
        ax.legend(loc="best")
    return fig


def plot_turn_panels(
    result: RunResult,
    axes: Sequence[Axes] | None = None,
    *,
    turns: Sequence[int] | None = None,
    colours: Sequence[tuple[float, ...]] | None = None,
    linestyle: str = "-",
    label: str | None = None,
    title: bool = True,
) -> Figure:
    """Draw R, v, Φ and g-force against β, one curve per turn (the paper's run figures).

    Parameters
    ----------
    result : RunResult
        The run.
    axes : sequence of four Axes, optional
        Panels for R, v, Φ and g-force; a new 2×2 figure if omitted.
    turns : sequence of int, optional
        Turn numbers to draw (from 1); all if omitted.
    colours : sequence of colours, optional
        One per drawn turn; shades of the ski class's colour (first turn
        darkest) if omitted.
    linestyle : str
        Line style of every curve (to tell several runs apart).
    label : str, optional
        Legend label for this run (put on the first curve).
    title : bool
        Put the run's parameters (:func:`run_title`) above the panels.
    """
    chosen = [t for t in result.turns if turns is None or t.index in turns]
    ski = ski_class(result)
    cols = list(colours) if colours is not None else turn_colours(len(chosen), ski)
    fig = plot_turn_curves(chosen, axes, colours=cols, linestyle=linestyle, label=label)
    if axes is None:
        axes = fig.axes[:4]
    container, _root = _containers(axes[0])
    if chosen and len(chosen) > 1 and colours is None:
        _turn_colourbar(container, axes, len(chosen), ski)
    elif label:
        axes[0].legend(loc="best")
    mark_counter_inclined_panel(axes[PHI_PANEL])
    if title:
        container.suptitle(run_title(result))
    return fig


def plot_turn_curves(
    turns: Sequence[Turn],
    axes: Sequence[Axes] | None = None,
    *,
    colours: Sequence[tuple[float, ...] | str] | None = None,
    linestyle: str = "-",
    label: str | None = None,
    linewidth: float = 1.0,
) -> Figure:
    """Draw R, v, Φ and g-force against β for the given turns, one curve each.

    The building block of :func:`plot_turn_panels`, for turns that do not come
    from one run (e.g. the asymptotic turns of several skis, as in fig-comb).
    It draws no colour bar, legend or title (and leaves
    :func:`mark_counter_inclined_panel` to the caller, once every curve is drawn).

    Parameters
    ----------
    turns : sequence of Turn
        The turns to draw.
    axes : sequence of four Axes, optional
        Panels for R [R_sc], v [V_sc], Φ [deg] and g-force [g]; a new 2×2
        figure (a page wide) if omitted.
    colours : sequence of colours, optional
        One per turn; shades of black (first turn darkest) if omitted.
    linestyle : str
        Line style of every curve.
    label : str, optional
        Legend label, put on the first curve.
    linewidth : float
        Line width [pt].
    """
    if axes is None:
        fig = Figure(figsize=(PAGE_WIDTH, 5.0), layout="constrained")
        axes = list(fig.subplots(2, 2).ravel())
    else:
        fig = _containers(axes[0])[1]
    cols = list(colours) if colours is not None else turn_colours(len(turns))
    for ax, (_key, ylabel, get) in zip(axes, PANEL_QUANTITIES, strict=True):
        for i, (t, c) in enumerate(zip(turns, cols, strict=False)):
            ax.plot(
                t.samples.beta_deg,
                get(t.samples),
                color=c,
                linestyle=linestyle,
                linewidth=linewidth,
                label=label if (label and i == 0) else None,
            )
        ax.set_xlabel(r"$\beta$ [deg]")
        ax.set_ylabel(ylabel)
    return fig


def mark_counter_inclined_panel(ax: Axes) -> None:
    """Shade Φ < 0 (counter-inclined) in a Φ panel drawn in full, when its range reaches
    below zero, and draw the line Φ = 0."""
    low, high = ax.get_ylim()
    if low < 0.0:
        ax.axhspan(low, 0.0, color=COUNTER_INCLINED_COLOUR, alpha=0.15, linewidth=0, zorder=0)
        ax.text(0.98, 0.03, COUNTER_INCLINED_LABEL, transform=ax.transAxes, ha="right", va="bottom")
        ax.set_ylim(low, high)
    # Φ = 0 as a line collection, so that the panel's lines stay the turns' curves.
    ax.hlines(0.0, 0.0, 1.0, transform=ax.get_yaxis_transform(), colors="0.5", linewidths=0.5)


@styled
def plot_run(result: RunResult) -> Figure:
    """The trajectory above the four panels of R, v, Φ and g-force, in one figure.

    The panels draw the first :data:`FIRST_TURNS` turns and the last one in colour, with a
    legend, and the turns between thin and grey (see :func:`plot_first_and_last_turns`);
    a run that did not complete has its end marked × with the reason
    (:func:`mark_run_end`, :func:`mark_trajectory_end`).
    """
    fig = Figure(figsize=(PAGE_WIDTH, 7.5), layout="constrained")
    top, bottom = np.asarray(fig.subfigures(2, 1, height_ratios=[0.6, 1.6])).ravel()
    ax = top.subplots()
    plot_trajectory(result, ax, title=False)
    mark_trajectory_end(result, ax, len(result.turns))
    if any(not h.get_label().startswith("_") for h in ax.get_legend_handles_labels()[0]):
        ax.legend(loc="best")
    panels = list(bottom.subplots(2, 2).ravel())
    plot_first_and_last_turns(result, panels)
    mark_counter_inclined_panel(panels[PHI_PANEL])
    mark_run_end(result, panels)
    fig.suptitle(run_title(result))
    return fig


def plot_first_and_last_turns(
    result: RunResult, axes: Sequence[Axes], first: int = FIRST_TURNS
) -> None:
    """Draw R, v, Φ and g-force of every turn, the first ``first`` and the last in colour.

    The first turns get shades of the ski class's colour and line styles
    :data:`FIRST_TURN_STYLES`; the last turn (the one the run settles into) is drawn
    solid and thicker in the class's colour; the turns between are thin grey lines, one
    legend entry for all.  With at most ``first + 1`` turns every turn is in colour.
    """
    turns = list(result.turns)
    ski = ski_class(result)
    n = len(turns)
    shown = min(first, max(n - 1, 0))
    shades = turn_shades(shown + 1, ski)
    for ax, (_key, ylabel, get) in zip(axes, PANEL_QUANTITIES, strict=True):
        for i, t in enumerate(turns):
            style: dict[str, Any]
            if i < shown:
                style = {"color": shades[i], "linestyle": FIRST_TURN_STYLES[i % 3]}
                style |= {"linewidth": 1.0, "label": f"turn {t.index}"}
            elif i == n - 1:
                style = {"color": ski_class_colour(ski), "linewidth": 1.6}
                style |= {"label": f"turn {t.index} (last)", "zorder": 3}
            else:
                a, b = turns[shown].index, turns[-2].index
                middle = f"turn {a}" if a == b else f"turns {a}–{b}"
                label = middle if i == shown else None
                style = {"color": MIDDLE_TURNS_COLOUR, "linewidth": 0.6, "label": label}
                style |= {"zorder": 1}
            ax.plot(t.samples.beta_deg, get(t.samples), **style)
        ax.set_xlabel(r"$\beta$ [deg]")
        ax.set_ylabel(ylabel)
    if turns:
        axes[0].legend(loc="best", fontsize="small")


def end_note(turn: Turn) -> str:
    """How and where a turn ended, typeset: e.g. "turn 2: balance lost at β = 42.1°"."""
    words = END_WORDS.get(turn.reason, turn.reason.value.replace("_", " "))
    return rf"turn {turn.index}: {words} at $\beta = {turn.summary.beta_end_deg:.1f}^\circ$"


def mark_run_end(result: RunResult, axes: Sequence[Axes]) -> None:
    """Mark where a run that did not complete ended, with × on each of the four panels
    and the reason (:func:`end_note`) beside the speed panel's."""
    if result.completed:
        return
    last = result.last_turn
    s = last.samples
    if len(s) == 0:
        return
    for ax, (_key, _label, get) in zip(axes, PANEL_QUANTITIES, strict=True):
        ax.plot(s.beta_deg[-1], get(s)[-1], "x", color=RUN_END_COLOUR, markeredgewidth=1.2)
    axes[1].annotate(
        end_note(last),
        (s.beta_deg[-1], s.v[-1]),
        xytext=(8, -14),
        textcoords="offset points",
        color=RUN_END_COLOUR,
    )


def mark_trajectory_end(result: RunResult, ax: Axes, drawn: int) -> None:
    """Mark with × and the reason where a run that did not complete ended on its
    trajectory, when that turn is among the ``drawn`` first."""
    last = result.last_turn
    if result.completed or last.index > drawn or len(last.samples) == 0:
        return
    y, x = last.samples.y[-1], last.samples.x[-1]
    ax.plot(y, x, "x", color=RUN_END_COLOUR, markeredgewidth=1.2, zorder=3)
    ax.annotate(
        end_note(last),
        (y, x),
        xytext=(-6, -6),
        textcoords="offset points",
        ha="right",
        va="top",
        color=RUN_END_COLOUR,
    )


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = DEFAULT_DPI) -> None:
    """Save a figure atomically in the paper style (TrueType fonts in PDF, tight box);
    the format follows the file's suffix (png, pdf, svg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if fig.canvas is None or not hasattr(fig.canvas, "print_figure"):
        FigureCanvasAgg(fig)
    with paper_style():
        atomic_save(path, lambda tmp: fig.savefig(tmp, dpi=dpi))


def _containers(ax: Axes) -> tuple[Figure | SubFigure, Figure]:
    """The (sub)figure holding ``ax`` and the top-level figure."""
    container = ax.get_figure()
    assert isinstance(container, (Figure, SubFigure))
    root = container.figure
    assert isinstance(root, Figure)
    return container, root


def _figure_and_axes(ax: Axes | None, size: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is None:
        fig = Figure(figsize=size, layout="constrained")
        return fig, fig.subplots()
    return _containers(ax)[1], ax


def _turn_colourbar(fig: Figure | SubFigure, axes: Sequence[Axes], n: int, ski: str | None) -> None:
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm, ListedColormap

    cmap = ListedColormap(turn_colours(n, ski))
    norm = BoundaryNorm(np.arange(0.5, n + 1.5), cmap.N)
    sm = ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=list(axes), shrink=0.6, pad=0.01, aspect=30)
    cb.set_label("turn")
    ticks = sorted({1, n, *range(5, n + 1, 5)}) if n > 6 else list(range(1, n + 1))
    cb.set_ticks(ticks)
    cb.outline.set_linewidth(0.5)


def run_title(result: RunResult) -> str:
    """The run's parameters in one line, typeset: α, μ, K, and Δβ and the balance law when set."""
    st = result.setup
    p = st.parameters
    parts = [
        rf"$\alpha = {p.slope_deg:g}^\circ$",
        rf"$\mu = {p.friction:g}$",
        rf"$K = {p.sidecut_parameter:.4g}$",
    ]
    if not st.transition.is_ideal:
        parts.append(rf"$\Delta\beta = {st.transition.steering_deg:g}^\circ$")
    if st.transition.skid is not None and not st.transition.is_ideal:
        parts.append(rf"skidded, $C = {st.transition.skid.lateral_resistance:g}$")
    crossover = st.transition.crossover
    if crossover.duration > 0.0:
        parts.append(rf"crossover ${crossover.duration:.3g}\,T_\mathrm{{sc}}$")
    elif crossover.length > 0.0:
        parts.append(rf"crossover ${crossover.length:.3g}\,R_\mathrm{{sc}}$")
    if not st.balance.is_stacked:
        parts.append(st.balance.describe())
    return ", ".join(parts)
