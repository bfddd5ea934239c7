"""Figures of a study's results: a line over one swept option or a heat map over two.

:func:`plot_sweep` draws one variable of a sweep's Dataset
(:mod:`carving.studies.stores`) over one coordinate (a line) or two (a heat map with
labelled contours), the other coordinates fixed by a selection.  Where the variable
does not exist (``exists`` false, or NaN: e.g. no asymptotic turn) the region is
shaded and named in the legend.  Axis labels carry the option's symbol and unit.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from carving.model.errors import ParameterError
from carving.model.spec_options import OPTION_BY_NAME
from carving.plotting.palette import SKI_CLASS_COLOURS
from carving.plotting.style import COLUMN_WIDTH, styled

#: Colour of the line (the SL class's blue, the package's first colour).
LINE_COLOUR = SKI_CLASS_COLOURS["SL"]
#: Colour of the region where the quantity does not exist.
MISSING_COLOUR = "0.82"
#: Colour map of heat maps (perceptually uniform, readable in greyscale).
HEAT_MAP = "viridis"
#: Contour lines of a heat map.
CONTOURS = 8


def axis_label(ds: Any, name: str) -> str:
    """``"slope angle α [deg]"``: the option's words, symbol and unit (or the variable's)."""
    option = OPTION_BY_NAME.get(name)
    if option is not None:
        symbol = f" {typeset(option.symbol)}" if option.symbol else ""
        unit = f" [{option.unit}]" if option.unit else ""
        return f"{_words(option.help)}{symbol}{unit}"
    attrs = ds[name].attrs
    units = attrs.get("units", "1")
    return f"{attrs.get('long_name', name)}" + ("" if units in ("1", "") else f" [{units}]")


#: Where an option's help stops being a name (the rest is a formula, a reference or a note).
_HELP_ENDS = (" (", ";", ",", ":", " |", " in km/h", " R_sc/", " tan ")


def _words(text: str) -> str:
    """The leading words of an option's help: ``"dynamic sidecut parameter"``."""
    cut = min((i for end in _HELP_ENDS if (i := text.find(end)) > 0), default=len(text))
    return text[:cut]


def typeset(symbol: str) -> str:
    """The table's plain symbol with its subscript typeset: ``R_sc`` → ``R$_\\mathrm{sc}$``."""
    base, _, sub = symbol.partition("_")
    sub, space, rest = sub.partition(" ")  # C_d A: only "d" is the subscript
    return f"{base}$_\\mathrm{{{sub}}}${space}{rest}" if sub else symbol


def fixed_label(name: str, value: str) -> str:
    """``"μ = 0.08"``: a fixed coordinate by its symbol (or its name) and value."""
    option = OPTION_BY_NAME.get(name)
    symbol = typeset(option.symbol) if option is not None and option.symbol else name
    unit = f" {option.unit}" if option is not None and option.unit else ""
    return f"{symbol} = {value}{unit}"


def missing_label(ds: Any) -> str:
    """Name of the shaded region."""
    if "exists" in ds.data_vars and ds.attrs.get("compute") == "critical-steering":
        return "no steering angle settles"
    if "exists" in ds.data_vars:
        return "no asymptotic turn"
    return "not defined"


def select(ds: Any, var: str, dims: tuple[str, ...], sel: Mapping[str, Any]) -> Any:
    """``ds[var]`` (and ``exists``) with every coordinate but ``dims`` fixed by ``sel``."""
    if var not in ds.data_vars:
        raise ParameterError(
            "VAR", f"must be one of {', '.join(sorted(ds.data_vars))}, got {var!r}"
        )
    da = ds[var]
    for name in (*dims, *sel):
        if name not in da.dims:
            raise ParameterError(name, f"is not a coordinate of {var}; its coordinates: "
                                 f"{', '.join(map(str, da.dims))}")  # fmt: skip
    chosen = {}
    for name, value in sel.items():
        coord = ds[name]
        if coord.dtype.kind in "fi":
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise ParameterError(name, f"takes a number, got {value!r}") from None
            if not math.isfinite(x):
                raise ParameterError(name, f"takes a finite number, got {value!r}")
            i = int(np.argmin(np.abs(coord.values - x)))
            if not np.isclose(coord.values[i], x, rtol=1e-9, atol=1e-12):
                raise ParameterError(
                    name,
                    f"has no value {value}; its values: "
                    f"{', '.join(f'{v:g}' for v in coord.values[:12])}",
                )
            chosen[name] = i
        else:
            hits = np.nonzero(coord.values == str(value))[0]
            if not hits.size:
                raise ParameterError(name, f"has no value {value!r}; its values: "
                                     f"{', '.join(map(str, coord.values))}")  # fmt: skip
            chosen[name] = int(hits[0])
    out = ds.isel(chosen)
    left = [d for d in out[var].dims if d not in dims and out.sizes[d] > 1]
    if left:
        raise ParameterError("sel", f"must fix {', '.join(left)} (e.g. --sel {left[0]}=VALUE)")
    return out.squeeze(drop=False)


@styled
def plot_sweep(
    ds: Any, var: str, x: str, y: str | None = None, sel: Mapping[str, Any] | None = None
) -> Figure:
    """A line of ``var`` over ``x``, or a heat map over ``x`` and ``y`` (with contours).

    Parameters
    ----------
    ds : xarray.Dataset
        A study's results.
    var : str
        The variable drawn.
    x, y : str
        Its coordinates along the axes.
    sel : mapping, optional
        Values of the other coordinates.
    """
    dims = (x,) if y is None else (x, y)
    if y is not None and x == y:
        raise ParameterError("y", f"must differ from --x, got {y!r} twice")
    part = select(ds, var, dims, sel or {})
    values = np.asarray(part[var].transpose(*dims).values, dtype=float)
    exists = np.isfinite(values)
    if "exists" in part.data_vars and part["exists"].dims == part[var].dims:
        exists &= np.asarray(part["exists"].transpose(*dims).values, dtype=bool)
    fig = Figure(figsize=(COLUMN_WIDTH, 0.78 * COLUMN_WIDTH), layout="constrained")
    ax = fig.subplots()
    label = _wrapped(axis_label(ds, var))
    handles = []
    if y is None:
        xs = np.asarray(part[x].values)
        ax.plot(xs, np.where(exists, values, np.nan), color=LINE_COLOUR, marker="o", ms=2.5,
                label=label)  # fmt: skip
        for lo, hi in _missing_spans(xs, exists):
            ax.axvspan(lo, hi, color=MISSING_COLOUR, lw=0, zorder=0)
        ax.set_ylabel(label)
    else:
        xs, ys = np.asarray(part[x].values), np.asarray(part[y].values)
        grid = np.where(exists, values, np.nan).T  # rows: y
        mesh = ax.pcolormesh(xs, ys, grid, shading="nearest", cmap=HEAT_MAP)
        fig.colorbar(mesh, ax=ax, label=label)
        # Contours of a coarse grid (fewer than 4 values an axis) are interpolation noise.
        if np.isfinite(grid).sum() >= 4 and xs.size >= 4 and ys.size >= 4:
            cs = ax.contour(xs, ys, grid, levels=CONTOURS, colors="k", linewidths=0.5)
            ax.clabel(cs, fontsize=6, fmt="%.3g")
        if not exists.all():
            missing = np.ma.masked_where(exists.T, np.ones_like(grid))
            ax.pcolormesh(xs, ys, missing, shading="nearest", cmap=ListedColormap([MISSING_COLOUR]))
        ax.set_ylabel(axis_label(ds, y))
    if not exists.all():
        handles.append(Patch(facecolor=MISSING_COLOUR, label=missing_label(ds)))
        ax.legend(handles=handles, loc="best")
    ax.set_xlabel(axis_label(ds, x))
    fixed = [fixed_label(str(k), _fmt(part[k].values)) for k in part.coords
             if k not in dims and part[k].ndim == 0]  # fmt: skip
    if fixed:
        ax.set_title(", ".join(fixed))
    return fig


#: Longest line of an axis label at column width (longer labels wrap onto a second line).
LABEL_WIDTH = 38


def _wrapped(label: str) -> str:
    """``label`` on lines of at most :data:`LABEL_WIDTH` characters."""
    return "\n".join(textwrap.wrap(label, LABEL_WIDTH)) or label


def _fmt(value: Any) -> str:
    v = value.item() if hasattr(value, "item") else value
    return f"{v:g}" if isinstance(v, float) else str(v)


def _missing_spans(xs: np.ndarray, exists: np.ndarray) -> list[tuple[float, float]]:
    """x ranges (half-way to the neighbours) where the quantity does not exist."""
    if xs.size == 0 or xs.dtype.kind not in "fi":
        return []
    edges = np.concatenate([[xs[0]], 0.5 * (xs[1:] + xs[:-1]), [xs[-1]]])
    spans, start = [], None
    for i, ok in enumerate(exists):
        if not ok and start is None:
            start = edges[i]
        if ok and start is not None:
            spans.append((float(start), float(edges[i])))
            start = None
    if start is not None:
        spans.append((float(start), float(edges[-1])))
    return spans
