"""The roots of the Ideal Carving Equation: figures 6 and 7 (sec. "SL").

In the notation of eq. s2, ICE is ``sqrt(ξ² − 1) = aξ + b`` with ``ξ = R_sc/R``,
``a = v²/(g R_sc cos α)`` and ``b = −cos β tan α``; its roots are where the
curve and the line cross.  Figure 6 draws both for ``a > 1`` (none, one or two
roots, depending on b) and ``0 < a < 1`` (one or none); figure 7 shades the
(a, b) plane by the number of roots.

The labels follow the caption of figure 6, which calls the curve
``tan Φ(ξ) = sqrt(ξ² − 1)`` and the line ``tan Ψ(ξ) = aξ + b``.  Eqs. turn-r and
turn-phi give the opposite names (``R = cos Ψ`` makes ``sqrt(ξ² − 1)`` the ski
angle), which is what the rest of the package uses; for the stacked
skier of ICE, Φ = Ψ at a root, so the figure is the same either way.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure

from carving.analysis.speed_limits import ice_roots, merge_point, root_count_map
from carving.figures.base import PaperFigure
from carving.plotting.style import PAGE_WIDTH, styled

#: a and b of the lines in figure 6: (a, [b, ...]) for the left (a > 1) and right (a < 1) panels.
#: Left: b < −a (one root), −a ≤ b < b_c (two), b > b_c (none); right: b ≥ −a (one), b < −a (none).
FIGURE6_LINES: tuple[tuple[float, tuple[float, ...]], ...] = (
    (1.5, (-2.0, -1.3, -0.6)),
    (0.5, (0.4, -0.3, -0.8)),
)

#: Colours of the root-count map (figure 7): no root, one (grey), two (cyan, as the caption).
ROOT_COLOURS = ("white", "0.78", "#7FDBFF")
#: Colours of the lines aξ + b in figure 6 (Okabe & Ito: orange, sky blue, reddish purple).
LINE_COLOURS = ("#E69F00", "#56B4E9", "#CC79A7")


def _roots_text(n: int) -> str:
    return {0: "no root", 1: "one root", 2: "two roots"}[n]


def _ice_panel(ax: Axes, a: float, bs: tuple[float, ...], xi_max: float = 4.0) -> dict[str, Any]:
    xi = np.linspace(1.0, xi_max, 400)
    ax.plot(xi, np.sqrt(xi**2 - 1.0), "k-", linewidth=1.3, label=r"$\tan\Phi=\sqrt{\xi^2-1}$")
    lines = []
    for i, b in enumerate(bs):
        roots = ice_roots(a, b)
        colour = LINE_COLOURS[i % len(LINE_COLOURS)]
        ax.plot(
            xi,
            a * xi + b,
            linestyle="--",
            color=colour,
            linewidth=1.1,
            label=rf"$\tan\Psi={a:g}\,\xi{b:+g}$: {_roots_text(len(roots))}",
        )
        for r in roots:
            ax.plot(r, a * r + b, "o", color=colour, markersize=4, markeredgecolor="k", mew=0.6)
        lines.append({"a": a, "b": b, "roots": list(roots), "count": len(roots)})
    ax.axhline(0.0, color="0.5", linewidth=0.6)
    ax.set_xlim(1.0, xi_max)
    ax.set_xlabel(r"$\xi = R_\mathrm{sc}/R$ [–]")
    ax.set_ylabel(r"$\tan\Phi$, $\tan\Psi$ [–]")
    ax.legend(loc="upper left")
    return {"a": a, "lines": lines}


@styled
def figure6() -> PaperFigure:
    """Figure 6: finding the roots of ICE as the crossings of ``sqrt(ξ² − 1)`` and ``aξ + b``.

    Left panel ``a = 1.5 > 1``: depending on b, one root (``b < −a``), two
    (``−a ≤ b < b_c = −sqrt(a² − 1)``, eq. b-dissapear) or none.  Right panel
    ``a = 0.5 < 1``: one root when ``a + b ≥ 0`` (eq. s3), none otherwise.
    The roots (markers) come from :func:`carving.analysis.speed_limits.ice_roots`.

    Returns
    -------
    PaperFigure
        ``data["panels"]``: for each panel ``a`` and its ``lines`` (``b``,
        ``roots`` ξ, ``count``).
    """
    fig = Figure(figsize=(PAGE_WIDTH, 3.1), layout="constrained")
    left, right = fig.subplots(1, 2)
    panels = []
    for ax, (a, bs), title in zip(
        (left, right), FIGURE6_LINES, (r"$a > 1$", r"$0 < a < 1$"), strict=True
    ):
        panels.append(_ice_panel(ax, a, bs))
        ax.set_title(rf"{title[:-1]}$ ($a = {a:g}$)")
    a_left = FIGURE6_LINES[0][0]
    b_c, xi_c = merge_point(a_left)
    xi = np.linspace(1.0, 4.0, 100)
    left.plot(
        xi,
        a_left * xi + b_c,
        linestyle=":",
        color="0.4",
        linewidth=1.0,
        label=rf"$b = b_\mathrm{{c}} = {b_c:.3f}$: roots merge at $\xi_\mathrm{{c}} = {xi_c:.3f}$",
    )
    left.plot(xi_c, a_left * xi_c + b_c, "x", color="0.3", markeredgewidth=1.0)
    left.legend(loc="upper left")
    return PaperFigure("figure6", fig, {"panels": panels, "merge_point": [b_c, xi_c]})


@styled
def figure7(a_max: float = 2.5, b_range: tuple[float, float] = (-2.5, 1.5)) -> PaperFigure:
    """Figure 7: the parameter space of carving turns, shaded by the number of ICE roots.

    Grey where the root is unique, cyan where there are two, white where there
    is none, from :func:`carving.analysis.speed_limits.root_count_map` on a
    grid; the boundaries ``b = −a`` (eq. s3), ``b = b_c = −sqrt(a² − 1)``
    (eq. b-dissapear) and ``a = 1`` (``v = V_sc``, eq. cc1d) are drawn on top.

    Parameters
    ----------
    a_max : float
        Largest ``a = (v/V_sc)²`` shown [-].
    b_range : tuple of float
        Range of ``b = −cos β tan α`` shown [-].

    Returns
    -------
    PaperFigure
        ``data``: the grid size, the fraction of grid points with 0, 1 and 2
        roots, and ``probes``: the count at a few (a, b) points, one per region.
    """
    a = np.linspace(a_max / 400, a_max, 400)
    b = np.linspace(b_range[0], b_range[1], 400)
    counts = root_count_map(a[None, :], b[:, None])
    fig = Figure(figsize=(4.6, 3.6), layout="constrained")
    ax = fig.subplots()
    cmap = ListedColormap(list(ROOT_COLOURS))
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], cmap.N)
    ax.pcolormesh(a, b, counts, cmap=cmap, norm=norm, shading="nearest", rasterized=True)
    aa = np.linspace(0.0, a_max, 300)
    ax.plot(aa, -aa, "k-", linewidth=0.9, label=r"$b = -a$, eq. (s3)")
    a1 = np.linspace(1.0, a_max, 300)
    ax.plot(
        a1, -np.sqrt(a1**2 - 1.0), "k--", linewidth=0.9, label=r"$b = b_\mathrm{c} = -\sqrt{a^2-1}$"
    )
    ax.axvline(1.0, color="k", linestyle=":", linewidth=0.9, label=r"$a = 1$ ($v = V_\mathrm{sc}$)")
    ax.axhline(0.0, color="0.4", linewidth=0.5)
    text = {"ha": "center", "va": "center"}
    ax.text(0.5, 0.75, "one root", **text)  # type: ignore[arg-type]
    ax.text(1.9, 0.4, "no root", **text)  # type: ignore[arg-type]
    ax.text(1.42, -1.3, "two roots", rotation=-38, fontsize=6.5, ha="center", va="center")
    ax.text(0.35, -1.6, "no root", **text)  # type: ignore[arg-type]
    ax.text(1.75, -2.2, "one root", **text)  # type: ignore[arg-type]
    ax.text(a_max * 0.98, 0.05, "Lower-C ($b > 0$)", ha="right", va="bottom")
    ax.text(a_max * 0.98, -0.05, "Upper-C ($b < 0$)", ha="right", va="top")
    ax.set_xlim(0.0, a_max)
    ax.set_ylim(*b_range)
    ax.set_xlabel(r"$a = v^2/(g R_\mathrm{sc}\cos\alpha)$ [–]")
    ax.set_ylabel(r"$b = -\cos\beta\,\tan\alpha$ [–]")
    ax.legend(loc="lower left", frameon=True, framealpha=0.9, edgecolor="none")
    total = counts.size
    probes = [
        (0.5, 0.5),  # a < 1, b > 0: one
        (0.5, -0.8),  # a < 1, a + b < 0: none
        (1.5, 0.5),  # a > 1, Lower-C: none
        (1.5, -1.3),  # a > 1, −a ≤ b < b_c: two
        (1.5, -2.0),  # a > 1, b < −a: one
    ]
    data = {
        "grid": [int(counts.shape[1]), int(counts.shape[0])],
        "fraction": {str(n): float(np.count_nonzero(counts == n)) / total for n in (0, 1, 2)},
        "probes": [{"a": pa, "b": pb, "count": len(ice_roots(pa, pb))} for pa, pb in probes],
    }
    return PaperFigure("figure7", fig, data)
