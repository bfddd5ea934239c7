"""Every figure of the paper, each drawn by a short function of the public API.

Each figure is a function named after the paper's ``\\label`` (``fig-r3`` is
:func:`fig_r3`, ``canting`` is :func:`canting`) that returns a
:class:`PaperFigure`: a matplotlib ``Figure`` (drawn without pyplot, in the
journal style of :mod:`carving.plotting.style`) and a dict of the numbers
behind it.  :data:`FIGURES` lists them with the paper's captions, the eight
schematics (``kind="schematic"``: figure1 to figure5, canting, inclination,
angulation) and the fifteen result figures; :func:`write_figures` saves them
as PNG (300 dpi) and PDF (TrueType fonts) (``carving figures --out DIR`` on
the command line)::

    from carving.figures import fig_r3, write_figures
    pf = fig_r3()
    pf.data["end_reason"], pf.data["end_beta_deg"]   # ('no_balance', 42.06...)
    pf.figure.savefig("fig-r3.png")
    write_figures("figures-out", only=["figure7"])

Modules: :mod:`~carving.figures.ice` (figures 6, 7: ICE roots),
:mod:`~carving.figures.runs` (the runs at 5°, 15°, 35° and the steered 20°
runs), :mod:`~carving.figures.sidecut` (SL, GS, DH on 13°),
:mod:`~carving.figures.critical` (fig-cgrad), :mod:`~carving.figures.turn360`
(fig-a, the 360° turn); the schematics in
:mod:`~carving.figures.schematics_slope` (figures 1 to 4: the slope, u, c,
Upper-C and Lower-C), :mod:`~carving.figures.schematics_balance` (canting,
inclination, angulation) and :mod:`~carving.figures.schematics_ski` (figure 5,
the sidecut).
"""

from carving.figures.base import FigureSpec, PaperFigure
from carving.figures.critical import fig_cgrad
from carving.figures.ice import figure6, figure7
from carving.figures.registry import (
    DEFAULT_FORMATS,
    FIGURES,
    FORMATS,
    WrittenFigure,
    check_figure_names,
    draw_figure,
    figure_names,
    write_figures,
)
from carving.figures.runs import (
    fig_r1,
    fig_r2,
    fig_r3,
    fig_r4,
    fig_tr_a,
    fig_tr_r1,
    fig_tr_r2,
    fig_tr_r3,
    fig_tr_r4,
)
from carving.figures.schedules import ext_angulation_phases
from carving.figures.schematics_balance import angulation, canting, inclination
from carving.figures.schematics_ski import figure5
from carving.figures.schematics_slope import figure1, figure2, figure3, figure4
from carving.figures.sidecut import fig_comb, fig_tr_comb
from carving.figures.terrain import terrain_airborne, terrain_gradient
from carving.figures.transitions import ext_crossover, ext_skid
from carving.figures.turn360 import fig_a

__all__ = [
    "DEFAULT_FORMATS",
    "FIGURES",
    "FORMATS",
    "FigureSpec",
    "PaperFigure",
    "WrittenFigure",
    "angulation",
    "canting",
    "check_figure_names",
    "draw_figure",
    "ext_angulation_phases",
    "ext_crossover",
    "ext_skid",
    "fig_a",
    "fig_cgrad",
    "fig_comb",
    "fig_r1",
    "fig_r2",
    "fig_r3",
    "fig_r4",
    "fig_tr_a",
    "fig_tr_comb",
    "fig_tr_r1",
    "fig_tr_r2",
    "fig_tr_r3",
    "fig_tr_r4",
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "figure5",
    "figure6",
    "figure7",
    "figure_names",
    "inclination",
    "terrain_airborne",
    "terrain_gradient",
    "write_figures",
]
