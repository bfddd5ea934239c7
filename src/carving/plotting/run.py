"""Figures of a run: the trajectory on the slope and R, v, Φ, g-force against β.

The functions draw on matplotlib ``Axes`` given by the caller or on a new
``Figure`` (created without pyplot, so no GUI backend and no global state), and
return the figure.  The four-panel figure is the paper's run figure
(e.g. fig-r2): one curve per turn, the first turn starting at β_ini, the others
at 180° − β_fin (+ Δβ).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Colormap
from matplotlib.figure import Figure, SubFigure

from carving.io.files import atomic_save
from carving.model.results import RunResult, Turn, TurnSamples

#: Line styles used by :func:`plot_trajectories` for several runs (SL, GS, DH as in fig-tr-comb).
RUN_STYLES = ("-", "--", "-.", ":")

#: The four panels of the paper's run figures: key, axis label, and the samples' quantity.
PANEL_QUANTITIES: tuple[tuple[str, str, Callable[[TurnSamples], np.ndarray]], ...] = (
    ("R", r"$R$ [$R_{sc}$]", lambda s: s.R),
    ("v", r"$v$ [$V_{sc}$]", lambda s: s.v),
    ("phi", r"$\Phi$ [deg]", lambda s: s.phi_deg),
    ("g", r"g-force $F_n$ [g]", lambda s: s.g_force),
)


def turn_colours(n: int, cmap: str | Colormap = "viridis") -> list[tuple[float, ...]]:
    """``n`` colours from a sequential colour map, early turns dark, late turns light."""
    from matplotlib import colormaps

    cm = colormaps[cmap] if isinstance(cmap, str) else cmap
    return [tuple(cm(x)) for x in np.linspace(0.0, 0.9, max(n, 1))]


def plot_trajectory(
    result: RunResult,
    ax: Axes | None = None,
    *,
    dimensional: bool = False,
    turns: Sequence[int] | None = None,
    label: str | None = None,
    **line_kwargs: object,
) -> Figure:
    """Draw the trajectory of a run on the slope, the fall line running left to right.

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
    **line_kwargs
        Passed to ``Axes.plot`` (e.g. ``color``, ``linestyle``).
    """
    fig, ax = _figure_and_axes(ax, (8.0, 4.5))
    scale = 1.0
    unit = "R_sc"
    if dimensional:
        if result.scales is None:
            raise ValueError("dimensional plots need a run whose setup has a skier")
        scale = result.scales.sidecut_radius
        unit = "m"
    chosen = [t for t in result.turns if turns is None or t.index in turns]
    # The fall line runs left to right, as in the paper's (wide) trajectory figures.
    down = np.concatenate([t.samples.y for t in chosen]) * scale
    across = np.concatenate([t.samples.x for t in chosen]) * scale
    kwargs = {"color": "k", "linewidth": 1.2, **line_kwargs}
    ax.plot(down, across, label=label, **kwargs)  # type: ignore[arg-type]
    # Mark the transitions between turns.
    ends = [(t.samples.y[-1] * scale, t.samples.x[-1] * scale) for t in chosen[:-1]]
    if ends:
        ey, ex = zip(*ends, strict=True)
        ax.plot(ey, ex, linestyle="none", marker="o", markersize=2.5, color=kwargs["color"])
    tex_unit = r"$R_{sc}$" if unit == "R_sc" else unit
    ax.set_xlabel(f"$y$, down the fall line [{tex_unit}]")
    ax.set_ylabel(f"$x$, across the slope [{tex_unit}]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(run_title(result))
    return fig


def plot_trajectories(
    results: Sequence[RunResult],
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    styles: Sequence[str] = RUN_STYLES,
    colours: Sequence[str] | None = None,
    turns: Sequence[int] | None = None,
    dimensional: bool = False,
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
        Colour of each run; black if omitted.
    turns : sequence of int, optional
        Turn numbers to draw (from 1) in every run; all if omitted.
    dimensional : bool
        Axes in metres instead of units of R_sc (every run needs scales).
    """
    fig, ax = _figure_and_axes(ax, (10.0, 4.5))
    names = list(labels) if labels is not None else [r.setup.name for r in results]
    for i, (res, name) in enumerate(zip(results, names, strict=True)):
        plot_trajectory(
            res,
            ax,
            dimensional=dimensional,
            turns=turns,
            label=name,
            linestyle=styles[i % len(styles)],
            color=colours[i % len(colours)] if colours else "k",
        )
    if results:
        p = results[0].setup.parameters
        ax.set_title(f"α = {p.slope_deg:g}°, μ = {p.friction:g}")
        ax.legend(loc="best", fontsize="small")
    return fig


def plot_turn_panels(
    result: RunResult,
    axes: Sequence[Axes] | None = None,
    *,
    turns: Sequence[int] | None = None,
    colours: Sequence[tuple[float, ...]] | None = None,
    linestyle: str = "-",
    label: str | None = None,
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
        One per drawn turn; a sequential colour map (first turn darkest) if omitted.
    linestyle : str
        Line style of every curve (to tell several runs apart).
    label : str, optional
        Legend label for this run (put on the first curve).
    """
    chosen = [t for t in result.turns if turns is None or t.index in turns]
    fig = plot_turn_curves(chosen, axes, colours=colours, linestyle=linestyle, label=label)
    if axes is None:
        axes = fig.axes[:4]
    container, _root = _containers(axes[0])
    if chosen and len(chosen) > 1 and colours is None:
        _turn_colourbar(container, axes, len(chosen))
    elif label:
        axes[0].legend(loc="best", fontsize="small")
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
    It draws no colour bar, legend or title.

    Parameters
    ----------
    turns : sequence of Turn
        The turns to draw.
    axes : sequence of four Axes, optional
        Panels for R [R_sc], v [V_sc], Φ [deg] and g-force [g]; a new 2×2
        figure if omitted.
    colours : sequence of colours, optional
        One per turn; a sequential colour map (first turn darkest) if omitted.
    linestyle : str
        Line style of every curve.
    label : str, optional
        Legend label, put on the first curve.
    linewidth : float
        Line width [pt].
    """
    if axes is None:
        fig = Figure(figsize=(9.0, 7.0), layout="constrained")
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
        ax.grid(True, alpha=0.3)
    return fig


def plot_run(result: RunResult) -> Figure:
    """The trajectory above the four panels of :func:`plot_turn_panels`, in one figure."""
    fig = Figure(figsize=(10.0, 10.0), layout="constrained")
    top, bottom = np.asarray(fig.subfigures(2, 1, height_ratios=[0.6, 1.6])).ravel()
    plot_trajectory(result, top.subplots())
    panels = list(bottom.subplots(2, 2).ravel())
    plot_turn_panels(result, panels)
    bottom.suptitle("")
    fig.suptitle(f"{result.setup.name}: {result.message}", fontsize="medium")
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> None:
    """Save a figure atomically; the format follows the file's suffix (png, pdf, svg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if fig.canvas is None or not hasattr(fig.canvas, "print_figure"):
        FigureCanvasAgg(fig)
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


def _turn_colourbar(fig: Figure | SubFigure, axes: Sequence[Axes], n: int) -> None:
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm, ListedColormap

    cmap = ListedColormap(turn_colours(n))
    norm = BoundaryNorm(np.arange(0.5, n + 1.5), cmap.N)
    sm = ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=list(axes), shrink=0.8, pad=0.02)
    cb.set_label("turn")
    ticks = sorted({1, n, *range(5, n + 1, 5)}) if n > 6 else list(range(1, n + 1))
    cb.set_ticks(ticks)


def run_title(result: RunResult) -> str:
    """The run's parameters in one line: α, μ, K, and Δβ and the balance law when set."""
    st = result.setup
    p = st.parameters
    parts = [
        f"α = {p.slope_deg:g}°",
        f"μ = {p.friction:g}",
        f"K = {p.sidecut_parameter:.4g}",
    ]
    if not st.transition.is_ideal:
        parts.append(f"Δβ = {st.transition.steering_deg:g}°")
    if not st.balance.is_stacked:
        parts.append(st.balance.describe())
    return ", ".join(parts)
