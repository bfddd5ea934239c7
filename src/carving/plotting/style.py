"""The look of every figure of the package: sizes for a journal's columns and embedded fonts.

:data:`PAPER_STYLE` holds the matplotlib settings (rcParams) of the figures:
8-pt text that stays readable when a figure is printed a column (3.4 in) or a
page (7 in) wide, thin lines, and TrueType (Type 42) fonts embedded in PDF and
PostScript files, as journals ask (matplotlib's default, Type 3, is refused by
many submission systems).  The settings apply only inside :func:`paper_style`
(a context manager) or a function decorated with :func:`styled`: importing the
package changes no global state.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, ParamSpec, TypeVar, cast

#: Width of one column of a two-column journal page [in].
COLUMN_WIDTH = 3.4
#: Width of a whole page of text [in].
PAGE_WIDTH = 7.0
#: Resolution of raster files written by default [dpi] (journals ask for at least 300).
DEFAULT_DPI = 300
#: The resolutions accepted [dpi]: below 72 the smallest text is under a pixel high
#: (FreeType refuses it); memory grows as dpi², about 0.7 GB at 1200 dpi for a
#: page-wide figure, the finest journals ask for (line art).
DPI_RANGE = (72, 1200)

#: matplotlib settings of every figure (see the module's docstring).
PAPER_STYLE: dict[str, Any] = {
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.labelsize": 8.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "legend.fontsize": 7.0,
    "legend.frameon": False,
    "figure.titlesize": 8.0,
    "mathtext.fontset": "dejavusans",
    "axes.linewidth": 0.6,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "lines.linewidth": 1.0,
    "lines.markersize": 4.0,
    "grid.linewidth": 0.4,
    "savefig.dpi": DEFAULT_DPI,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.02,
}

_P = ParamSpec("_P")
_R = TypeVar("_R")


@contextmanager
def paper_style() -> Iterator[None]:
    """Draw and save figures in :data:`PAPER_STYLE` inside this block."""
    import matplotlib

    with matplotlib.rc_context(cast(Any, PAPER_STYLE)):
        yield


def styled(draw: Callable[_P, _R]) -> Callable[_P, _R]:
    """Make ``draw`` create its figure in :data:`PAPER_STYLE` (sizes are fixed when drawn)."""

    @functools.wraps(draw)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with paper_style():
            return draw(*args, **kwargs)

    return wrapper
