"""The plotly figures of the page: the trajectory, the four turn panels and the α_c map.

Figures are plain plotly.js dictionaries with arrays as base64 typed arrays: built without
plotly's validation and sent without number formatting, so that a 20-turn run redraws
within a fraction of a second.

Every figure takes the runs to show (the current one first, then the pinned ones), each
in its own colour from :mod:`carving.plotting.palette` (its ski class's colour where no
other run shown has it) with a legend; units are on every axis.  A figure's
``layout.datarevision`` holds the cache keys of the runs it shows (joined by ``|``), so
that a test (or a user's script) can tell which state a figure draws.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from carving.model.results import RunResult, Turn
from carving.model.transition_record import PHASE_SKID
from carving.plotting.palette import (
    FLIGHT_COLOUR,
    OTHER_SKI_COLOUR,
    RUN_END_COLOUR,
    SKI_CLASS_COLOURS,
    SKID_PHASE_COLOUR,
)

#: Most points drawn per run in a view: a run with more is thinned for drawing (the files
#: keep every sample).  A 20-turn run keeps about 30 points a turn, its extrema among them
#: (:func:`display_index`): smooth at a view's 1000 px, and every point fewer is less for
#: plotly.js to compute and draw on each change (a third of the points drawn with 1000).
MAX_POINTS = 600
#: The columns whose least and greatest sample of each turn are always drawn, so that
#: thinning never hides an extremum (the least R, the greatest g-force, the widest
#: point across the slope): the panels' quantities and the trajectory's coordinates.
KEPT_EXTREMA = ("R", "v", "phi_deg", "g_force", "x", "y")
#: Points kept for each turn's extrema at most.
EXTREMA_PER_TURN = 2 * len(KEPT_EXTREMA)
#: Line dash of the current run and of the pinned ones, in order.
DASHES = ("solid", "dash", "dot", "dashdot")
#: The colours runs are given: the ski classes' and the one for other skis.
COLOURS = (*SKI_CLASS_COLOURS.values(), OTHER_SKI_COLOUR)
FONT = {"family": "DejaVu Sans, Arial, sans-serif", "size": 13}
#: Between the keys of the runs in ``layout.datarevision``.
KEY_SEPARATOR = "|"
#: The figures' background: plain white, axes lines and no grid (set by ``_axis``), as in
#: the package's matplotlib figures.
BACKGROUND = "white"


class RunView(NamedTuple):
    """A run as the page draws it."""

    key: str
    label: str
    result: RunResult
    colour: str
    dash: str


def run_colours(results: Sequence[RunResult]) -> list[str]:
    """One colour per run: its ski class's where free, else the first free one."""
    taken: list[str] = []
    for res in results:
        skier = res.setup.skier
        own = SKI_CLASS_COLOURS.get(skier.name if skier is not None else "", OTHER_SKI_COLOUR)
        if own in taken:
            own = next((c for c in COLOURS if c not in taken), own)
        taken.append(own)
    return taken


def views(entries: Sequence[tuple[str, str, RunResult]]) -> list[RunView]:
    """The runs ``(key, label, result)`` with their colours and dashes."""
    colours = run_colours([r for _, _, r in entries])
    return [
        RunView(key, label, res, colours[i], DASHES[i % len(DASHES)])
        for i, (key, label, res) in enumerate(entries)
    ]


def _stride(turns: Sequence[Turn]) -> int:
    """Every how many samples a run is drawn: at most :data:`MAX_POINTS` points with the
    turns' extrema, keeping at least half of them for the evenly spaced samples."""
    budget = max(MAX_POINTS // 2, MAX_POINTS - EXTREMA_PER_TURN * len(turns))
    return max(1, math.ceil(sum(len(t.samples) for t in turns) / budget))


def display_index(turn: Turn, stride: int) -> np.ndarray:
    """The samples of ``turn`` drawn when a run is thinned by ``stride``: every
    ``stride``-th, the last, and the least and greatest of each of :data:`KEPT_EXTREMA`
    (so the drawn extrema are the run's own), in order."""
    n = len(turn.samples)
    if stride <= 1 or n == 0:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[::stride] = True
    keep[-1] = True
    for column in KEPT_EXTREMA:
        values = getattr(turn.samples, column)
        if np.isfinite(values).all():  # the common case: argmin is much faster than nanargmin
            keep[values.argmin()] = keep[values.argmax()] = True
        elif np.isfinite(values).any():
            keep[np.nanargmin(values)] = keep[np.nanargmax(values)] = True
    return np.flatnonzero(keep)


def typed(values: np.ndarray) -> dict[str, str]:
    """An array as plotly.js's typed-array spec (base64 of float32, NaN for gaps): a
    quarter of the size of JSON numbers and no parsing in the browser."""
    a = np.ascontiguousarray(values, dtype="<f4")
    spec = {"dtype": "f4", "bdata": base64.b64encode(a.tobytes()).decode("ascii")}
    if a.ndim == 2:
        spec["shape"] = f"{a.shape[0]},{a.shape[1]}"
    return spec


def _kept(turns: Sequence[Turn], stride: int) -> list[np.ndarray]:
    """:func:`display_index` of each turn."""
    return [display_index(t, stride) for t in turns]


def _joined(turns: Sequence[Turn], column: str, kept: Sequence[np.ndarray]) -> np.ndarray:
    """A column of every turn at its samples ``kept`` (:func:`_kept`), turns separated by
    NaN (a gap)."""
    parts = []
    for t, index in zip(turns, kept, strict=True):
        values = np.asarray(getattr(t.samples, column), dtype=float)
        if len(values):
            parts.append(np.append(values[index], np.nan))
    return np.concatenate(parts) if parts else np.array([])


def _hover(
    result: RunResult, turns: Sequence[Turn], kept: Sequence[np.ndarray]
) -> tuple[np.ndarray, str]:
    """Custom data and the hover template: turn, β, v, R, Φ, g (dimensional beside)."""
    sc = result.scales
    cols = ["beta_deg", "v", "R", "phi_deg", "g_force"]
    data = [_joined(turns, c, kept) for c in cols]
    index = np.concatenate(
        [np.append(np.full(len(k), t.index), np.nan) for t, k in zip(turns, kept, strict=True)]
    )
    template = (
        "turn %{customdata[0]:.0f}<br>β = %{customdata[1]:.1f}°<br>v = %{customdata[2]:.3f} V_sc"
    )
    extra: list[np.ndarray] = []
    if sc is not None:
        extra = [data[1] * sc.carving_speed_kmh, data[2] * sc.sidecut_radius]
        template += " (%{customdata[6]:.1f} km/h)<br>R = %{customdata[3]:.3f} R_sc"
        template += " (%{customdata[7]:.1f} m)"
    else:
        template += "<br>R = %{customdata[3]:.3f} R_sc"
    template += "<br>Φ = %{customdata[4]:.1f}°<br>g-force = %{customdata[5]:.2f} g"
    return np.column_stack([index, *data, *extra]), template + "<extra>%{fullData.name}</extra>"


def _positions(
    result: RunResult, turns: Sequence[Turn], kept: Sequence[np.ndarray]
) -> tuple[Any, Any, str]:
    """Plot coordinates: down the fall line (the run's y) across the page, the run's x
    up the page, in metres (R_sc without a skier)."""
    x, y = _joined(turns, "x", kept), _joined(turns, "y", kept)
    sc = result.scales
    if sc is None:
        return y, x, "R_sc"
    return y * sc.sidecut_radius, x * sc.sidecut_radius, "m"


#: Legend entries of a run's finite transitions (flat skis between the turns, drawn
#: dotted in the run's colour) and of their skidded phases.
TRANSITION_NAME = "transitions between turns (flat skis)"
SKID_NAME = "skidded phase of the transitions"


def _transition_joined(
    turns: Sequence[Turn], column: str, stride: int, skid: bool = False, phases: bool = False
) -> np.ndarray:
    """A column (``x``, ``y``, ``v`` or ``beta_deg``) of the finite transitions after the
    turns, thinned by ``stride`` (each keeps its ends), transitions separated by NaN; only
    the skidded phases' samples when ``skid``; with ``phases``, a NaN between a
    transition's crossover and its skidded phase too (against β they lie apart: the
    crossover at the turn's β_fin, the skid at the next turn's β)."""
    parts = []
    for t in turns:
        tr = t.transition_after
        if tr is None or not len(tr.path):
            continue
        path = tr.path
        values = np.degrees(path.beta) if column == "beta_deg" else getattr(path, column)
        keep = np.zeros(len(path), bool)
        keep[::stride] = True
        keep[-1] = True
        if skid:
            keep &= path.phase == PHASE_SKID
        if not keep.any():
            continue
        kept, phase = np.asarray(values, float)[keep], path.phase[keep]
        if phases:
            cut = np.nonzero(phase[1:] != phase[:-1])[0] + 1
            kept = np.insert(kept, cut, np.nan)
        parts.append(np.append(kept, np.nan))
    return np.concatenate(parts) if parts else np.array([])


def _transition_traces(run: RunView, stride: int, first: bool) -> list[dict[str, Any]]:
    """The run's finite transitions on the trajectory (dotted in its colour) and their
    skidded phases (bold, in the skidded phases' colour); none for instantaneous ones."""
    res = run.result
    scale = 1.0 if res.scales is None else res.scales.sidecut_radius
    traces: list[dict[str, Any]] = []
    for skid, name, line in (
        (False, TRANSITION_NAME, {"color": run.colour, "dash": "dot", "width": 1.5}),
        (True, SKID_NAME, {"color": SKID_PHASE_COLOUR, "width": 3.0}),
    ):
        x = _transition_joined(res.turns, "x", stride, skid)
        if not np.isfinite(x).any():
            continue
        y = _transition_joined(res.turns, "y", stride, skid)
        v = _transition_joined(res.turns, "v", stride, skid)
        traces.append({
            "type": "scatter", "x": typed(y * scale), "y": typed(x * scale), "mode": "lines",
            "name": name, "line": line, "legendgroup": f"{run.key}:{name}",
            "showlegend": first, "customdata": typed(v),
            "hovertemplate": f"{name}<br>v = %{{customdata:.3f}} V_sc<extra>{run.label}</extra>",
        })  # fmt: skip
    return traces


def _flight_traces(res: RunResult, first: bool) -> list[dict[str, Any]]:
    """A terrain run's take-off (where the skier left the snow) and, with the flight
    followed, the landing, joined by a dashed line (drawn straight: seen from above, a
    flight under gravity alone keeps its direction)."""
    off, land = res.takeoff, res.landing
    if off is None:
        return []
    kmh = off.v_ms * 3.6
    points = [(off.s_m, off.across_m, f"take-off in turn {off.turn}: s = {off.s_m:.2f} m, "
               f"{kmh:.1f} km/h, {off.pitch_deg:.1f}° below the horizontal")]  # fmt: skip
    if land is not None:
        where = "landing" if land.landed else "the profile's end (no landing on it)"
        points.append((land.s_m, land.across_m, f"{where}: s = {land.s_m:.2f} m after "
                       f"{land.time_s:.2f} s, fall height {land.fall_height_m:.2f} m"))  # fmt: skip
    return [{
        "type": "scatter", "x": [p[0] for p in points], "y": [p[1] for p in points],
        "mode": "lines+markers", "name": "airborne: take-off" + (" to landing" if land else ""),
        "line": {"color": FLIGHT_COLOUR, "dash": "dash", "width": 2.0},
        "marker": {"symbol": ["triangle-up", "triangle-down"][: len(points)], "size": 11,
                   "color": FLIGHT_COLOUR, "line": {"color": "black", "width": 1}},
        "hovertext": [p[2] for p in points], "hoverinfo": "text", "showlegend": first,
        "legendgroup": "flight",
    }]  # fmt: skip


#: Characters of legend text that fit one legend row (a view is about 1000 px wide).
LEGEND_ROW_CHARS = 110
#: Height of a legend row [px].
LEGEND_ROW_PX = 25


def legend_margin(names: Sequence[str]) -> int:
    """The top margin [px] that holds a horizontal legend of these entries.

    The margins are fixed (``margin.autoexpand`` off): a legend that pushed the margin
    would make plotly.js draw the whole figure twice on every change.
    """
    # plotly.js starts a new row when the next entry does not fit whole: pack them so
    rows, used = 1, 0
    for name in names:
        width = len(name) + 8  # the line sample and spacing of each entry
        if used and used + width > LEGEND_ROW_CHARS:
            rows, used = rows + 1, 0
        used += width
    return 16 + LEGEND_ROW_PX * rows


def _legend_names(traces: Sequence[dict[str, Any]]) -> list[str]:
    return [str(t.get("name", "")) for t in traces if t.get("showlegend", True)]


def fit_legend(figure: dict[str, Any]) -> dict[str, Any]:
    """Set ``figure``'s top margin to hold its legend (after every trace is added)."""
    layout = figure["layout"]
    layout["margin"]["t"] = legend_margin(_legend_names(figure["data"]))
    return figure


def _layout(keys: Sequence[str], height: int, **more: Any) -> dict[str, Any]:
    return {
        "paper_bgcolor": BACKGROUND,
        "plot_bgcolor": BACKGROUND,
        "font": FONT,
        "height": height,
        "margin": {"l": 70, "r": 20, "t": 40, "b": 55, "autoexpand": False},
        "legend": {"orientation": "h", "y": 1.02, "yanchor": "bottom", "x": 0.0},
        # The runs drawn.  As datarevision (edit type "calc"), a new run recomputes the
        # traces but does not redraw the whole figure as a change of "meta" would.
        "datarevision": KEY_SEPARATOR.join(keys),
        "uirevision": "keep",  # zoom and pan survive an update
        "hovermode": "closest",
        **more,
    }


def _axis(title: str, **more: Any) -> dict[str, Any]:
    # The type, the tick labels' angle and at most 6 ticks are given: plotly.js would
    # otherwise guess the type from the data and measure every tick label for a better
    # angle on every change (most of a redraw's time).  Tick labels may overflow (they
    # never do here: the margins hold them): plotly.js's default, "hide past div",
    # measures every tick label on every change, each measurement a forced layout of the
    # page (a tenth of a change's CPU in the browser, measured with a CPU profile).
    return {"title": {"text": title}, "type": "linear", "tickangle": 0, "nticks": 6,
            "ticklabeloverflow": "allow", "showline": True, "ticks": "outside",
            "mirror": False, "zeroline": False, "showgrid": False, **more}  # fmt: skip


def trajectory_figure(runs: Sequence[RunView]) -> dict[str, Any]:
    """The runs on the slope, seen from above, in metres (R_sc without a skier), drawn to
    scale with the fall line (marked) across the page, left to right; the turn where each
    run ends is drawn bold and its end marked with ×, and hovering shows β, v, R, Φ and g
    at each point."""
    traces: list[dict[str, Any]] = []
    unit = "m"
    shown: set[str] = set()  # the legend entries of transitions and flights already given
    for i, run in enumerate(runs):
        res = run.result
        stride = _stride(res.turns)
        kept = _kept(res.turns, stride)
        x, y, unit = _positions(res, res.turns, kept)
        data, template = _hover(res, res.turns, kept)
        traces.append({
            "type": "scatter", "x": typed(x), "y": typed(y), "mode": "lines", "name": run.label,
            "line": {"color": run.colour, "dash": run.dash, "width": 2.0 if i == 0 else 1.5},
            "customdata": typed(data), "hovertemplate": template, "legendgroup": run.key,
        })  # fmt: skip
        last = [res.turns[-1]]
        every = _kept(last, 1)
        lx, ly, _ = _positions(res, last, every)
        ldata, ltemplate = _hover(res, last, every)
        traces.append({
            "type": "scatter", "x": typed(lx), "y": typed(ly), "mode": "lines",
            "name": f"{run.label}: turn {last[0].index}, where the run ends",
            "line": {"color": run.colour, "width": 5.0}, "opacity": 0.55,
            "customdata": typed(ldata), "hovertemplate": ltemplate, "legendgroup": run.key,
            "showlegend": i == 0,
        })  # fmt: skip
        finite = np.isfinite(lx)
        if finite.any():
            end = int(np.nonzero(finite)[0][-1])
            traces.append({
                "type": "scatter", "x": [float(lx[end])], "y": [float(ly[end])],
                "mode": "markers", "name": f"end: {res.status.value}",
                "marker": {"symbol": "x", "size": 11, "color": RUN_END_COLOUR},
                "legendgroup": run.key, "showlegend": False,
                "hovertext": [f"{run.label}: {res.message}"], "hoverinfo": "text",
            })  # fmt: skip
        for extra in (*_transition_traces(run, stride, True), *_flight_traces(res, True)):
            extra["showlegend"] = extra["name"] not in shown
            shown.add(extra["name"])
            traces.append(extra)
    layout = _layout(
        [r.key for r in runs], 460,
        xaxis=_axis(f"y, down the fall line [{unit}]"),
        yaxis=_axis(f"x, across the slope [{unit}]", scaleanchor="x", scaleratio=1.0),
        # The arrow is a character: plotly.js measures a drawn arrow's path on every change.
        annotations=[{
            "xref": "paper", "yref": "paper", "x": 0.02, "y": 0.04, "showarrow": False,
            "text": "fall line ⟶", "font": {"color": "#555"}, "xanchor": "left",
        }],
        shapes=[{
            "type": "line", "xref": "paper", "x0": 0, "x1": 1, "yref": "y", "y0": 0, "y1": 0,
            "line": {"color": "#999", "dash": "dot", "width": 1},
        }],
    )  # fmt: skip
    return fit_legend({"data": traces, "layout": layout})


#: The panels against β: (column, axis title).
PANELS = (
    ("R", "R [R_sc]"),
    ("v", "v [V_sc]"),
    ("phi_deg", "Φ [deg]"),
    ("g_force", "g-force [g]"),
)
#: Where each panel sits, top to bottom: its y domain.  The four panels share one β axis
#: at the bottom: five axes to draw on every change instead of eight (and no axes to
#: keep matched), which is most of what plotly.js spends on a redraw.
_ROWS = ((0.79, 1.0), (0.53, 0.74), (0.26, 0.47), (0.0, 0.21))
#: Height of the panels' figure [px]: four rows of about 110 px.
PANELS_HEIGHT = 640


def panel_axes(k: int) -> dict[str, str]:
    """The axes of panel ``k`` (0 to 3, :data:`PANELS`' order): the shared β axis and
    the panel's own y axis."""
    return {"xaxis": "x", "yaxis": f"y{k + 1}"}


def panels_figure(runs: Sequence[RunView]) -> dict[str, Any]:
    """R, v, Φ and the g-force against β, stacked on one β axis, every turn of every run
    (the turn where a run ends drawn bold)."""
    traces: list[dict[str, Any]] = []
    for run in runs:
        res = run.result
        stride = _stride(res.turns)
        kept = _kept(res.turns, stride)
        beta = typed(_joined(res.turns, "beta_deg", kept))
        last = [res.turns[-1]]
        every = _kept(last, 1)
        lbeta = typed(_joined(last, "beta_deg", every))
        for k, (column, title) in enumerate(PANELS):
            on = panel_axes(k)
            quantity = title.split(" [")[0]
            hover = f"β = %{{x:.1f}}°<br>{quantity} = %{{y:.4g}}<extra>%{{fullData.name}}</extra>"
            traces.append({
                "type": "scatter", "x": beta, "y": typed(_joined(res.turns, column, kept)),
                "mode": "lines", "name": run.label, "hovertemplate": hover,
                "line": {"color": run.colour, "dash": run.dash, "width": 1.2},
                "legendgroup": run.key, "showlegend": k == 0, **on,
            })  # fmt: skip
            traces.append({
                "type": "scatter", "x": lbeta, "y": typed(_joined(last, column, every)),
                "mode": "lines", "name": f"{run.label}: turn {last[0].index}",
                "line": {"color": run.colour, "width": 3.5}, "opacity": 0.6,
                "hovertemplate": hover, "legendgroup": run.key, "showlegend": False, **on,
            })  # fmt: skip
        tv = _transition_joined(res.turns, "v", stride, phases=True)
        if np.isfinite(tv).any():  # the speed on the flat skis between the turns
            tb = _transition_joined(res.turns, "beta_deg", stride, phases=True)
            traces.append({
                "type": "scatter", "x": typed(tb),
                "y": typed(tv), "mode": "lines", "name": TRANSITION_NAME,
                "line": {"color": run.colour, "dash": "dot", "width": 1.2},
                "hovertemplate": f"{TRANSITION_NAME}<br>β = %{{x:.1f}}°<br>v = %{{y:.4g}} V_sc"
                                 f"<extra>{run.label}</extra>",
                "legendgroup": f"{run.key}:{TRANSITION_NAME}", "showlegend": False,
                **panel_axes(1),
            })  # fmt: skip
    axes: dict[str, Any] = {"xaxis": _axis("β [deg]", anchor="y4")}
    for k, (domain, (_column, title)) in enumerate(zip(_ROWS, PANELS, strict=True)):
        # at most 4 ticks on a row 110 px high: plotly.js redraws every tick on a change
        axes[f"yaxis{k + 1}"] = _axis(title, domain=list(domain), anchor="x", nticks=4)
    layout = _layout([r.key for r in runs], PANELS_HEIGHT, **axes)
    return fit_legend({"data": traces, "layout": layout})


def message_figure(text: str, height: int = 420) -> dict[str, Any]:
    """A figure that says, in words, why there is nothing to draw."""
    return {
        "data": [],
        "layout": _layout(
            [], height,
            xaxis={"visible": False}, yaxis={"visible": False},
            annotations=[{
                "x": 0.5, "y": 0.5, "xref": "paper", "yref": "paper", "showarrow": False,
                "text": _wrap(text), "font": {"size": 15, "color": "#8B0000"},
            }],
        ),
    }  # fmt: skip


def _wrap(text: str, width: int = 70) -> str:
    words, lines, line = text.split(), [], ""
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = f"{line} {w}".strip()
    lines.append(line)
    return "<br>".join(lines)


def map_figure(
    frictions: Sequence[float],
    radii: Sequence[float],
    alpha_c: np.ndarray,
    current: tuple[float, float] | None,
    title: str,
) -> dict[str, Any]:
    """α_c [deg] over friction μ × sidecut radius R_sc [m] (empty cells: no α_c, the
    asymptotic turn stays below Φ_c until it ceases to exist), the current point marked."""
    z = [[None if not math.isfinite(v) else float(v) for v in row] for row in alpha_c]
    traces: list[dict[str, Any]] = [{
        "type": "contour", "x": list(frictions), "y": list(radii), "z": z,
        "colorscale": "Viridis", "name": "α_c",
        "contours": {"showlabels": True, "labelfont": {"color": "white"}},
        "colorbar": {"title": {"text": "α_c [deg]"}},
        "hovertemplate": "μ = %{x:.3f}<br>R_sc = %{y:.1f} m<br>α_c = %{z:.2f}°<extra></extra>",
    }]  # fmt: skip
    if current is not None:
        traces.append({
            "type": "scatter", "x": [current[0]], "y": [current[1]], "mode": "markers",
            "name": "this run's skis and snow",
            "marker": {"symbol": "star", "size": 16, "color": "white",
                       "line": {"color": "black", "width": 1.5}},
        })  # fmt: skip
    layout = _layout(
        [], 460, title={"text": title, "font": {"size": 13}},
        # drawn once per map: room for the colour bar and the title found by plotly.js
        margin={"l": 70, "r": 20, "t": 60, "b": 55, "autoexpand": True},
        xaxis=_axis("friction μ [-]"), yaxis=_axis("sidecut radius R_sc [m]"),
    )  # fmt: skip
    return {"data": traces, "layout": layout}
