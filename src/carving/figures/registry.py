"""Every figure of the paper by its label, and writing them to files.

:data:`FIGURES` maps the paper's ``\\label`` of each figure, the eight
schematics (kind ``"schematic"``) and the fifteen result figures (kind
``"result"``), to a :class:`~carving.figures.base.FigureSpec`: the paper's
caption, the runs it is drawn from and the function that draws it.  :func:`write_figures` draws them
and saves each as ``LABEL.png`` and ``LABEL.pdf`` (atomically), with
``figures.json`` beside them: the captions, the files and the data behind each
figure.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from carving.figures.base import FigureSpec, PaperFigure
from carving.figures.critical import fig_cgrad
from carving.figures.ice import figure6, figure7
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
from carving.figures.transitions import TRANSITION_FIGURES
from carving.figures.turn360 import fig_a
from carving.io.files import write_json
from carving.model.errors import ParameterError
from carving.plotting.run import save_figure
from carving.plotting.style import DEFAULT_DPI, DPI_RANGE

_FIG_R1_CAPTION = (
    "Evolution of R(β), v(β), Φ(β) and F_n for the flat-slope run (α = 5°) during the "
    "first 20 turns. In each of these plots, there are 20 curves which show the evolution "
    "of these variables during each turn. Each such curve (except the one corresponding to "
    "the first turn which originates at β = 0.3π) originates at β = 0.1π (the turn "
    "initiation point) and terminated at β = 0.9π (the turn completion point). The "
    "transition between turns is a jump from the termination point of the previous turn to "
    "the initiation point of the next turn. In the R-panel this transition is a jump to the "
    "lower curve and in the v-, Φ- and F_n-panels to the upper curve."
)

_SCHEMATICS = (
    FigureSpec(
        "figure1",
        "Geometry of the slope. Left panel: The vertical section of the slope along the fall "
        "line. Right panel: The slope as seen at an angle from above. The curved line in the "
        "middle is the skier trajectory.",
        "mmodel (The mathematical model)",
        ("15deg",),
        figure1,
        "The section is drawn at α = 25° for legibility; the trajectory is the first turns "
        "of the 15° run.",
        kind="schematic",
    ),
    FigureSpec(
        "figure2",
        "The unit velocity vector u, its infinitesimal variation du and the local "
        "centripetal unit vector c.",
        "bdc (Basic dynamics of alpine skiing)",
        ("15deg",),
        figure2,
        "u and c from eqs. m4 and m9 at β ≈ 60° of the 15° run's second (left) turn; du is "
        "taken over 25° of β so that it shows.",
        kind="schematic",
    ),
    FigureSpec(
        "figure3",
        "The centripetal unit vector c for left and right turns.",
        "bdc (Basic dynamics of alpine skiing)",
        ("15deg",),
        figure3,
        "u and c (eqs. m4, m9) at β = 30°, 90°, 150° of the 15° run's second (left) and "
        "third (right) turns, seen from above with the fall line down the page.",
        kind="schematic",
    ),
    FigureSpec(
        "figure4",
        "Upper-C and Lower-C sections of the right and left turns.",
        "bdc (Basic dynamics of alpine skiing)",
        ("15deg",),
        figure4,
        "Turns 2 to 4 of the 15° run: Upper-C (β < 90°) dashed, Lower-C (β > 90°) solid.",
        kind="schematic",
    ),
    FigureSpec(
        "canting",
        "Ski-snow contact and the force balance. Left: The inclination angle of the ski is "
        "smaller than the inclination angle of the effective gravity; the normal reaction "
        "force cannot balance the effective gravity. Centre: The inclination angles are the "
        "same; the normal reaction force is aligned with the effective gravity and can "
        "balance it. Right: The inclination angle of the ski is higher; the combined normal "
        "reaction force from the platform and its wall can balance the effective gravity.",
        "Rsc (Turn radius)",
        (),
        canting,
        "Φ = 50°; Ψ = 35°, 50° and 65°. The reactions are the components of F_g,eff normal "
        "and parallel to the platform.",
        kind="schematic",
    ),
    FigureSpec(
        "inclination",
        "Balance of a stacked (un-angulated) skier in the frontal plane. The normal reaction "
        "force balances the effective gravity force and introduces zero torque because it "
        "points directly at the skier's centre of mass (CM). This configuration corresponds "
        "to the Lower-C part of the turn.",
        "Rsc (Turn radius)",
        ("5deg",),
        inclination,
        "Φ of the 5° run at β = 135° of its twentieth turn.",
        kind="schematic",
    ),
    FigureSpec(
        "angulation",
        "Inclination and angulation. Left panel: Because of the angulation at the hip, the "
        "inclination angle of the skis Ψ is higher than the inclination angle of the skier "
        "Φ. Right panel: Because Ψ > Φ the effective gravity has not only the component "
        "normal to the platform cut in the snow by the ski (F_⊥) but also the component "
        "parallel to the platform and pushing the ski into the platform wall (F_∥). The wall "
        "reacts with the force F_n,w, balancing F_∥.",
        "sec:angulation (The effect of angulation)",
        ("360-angulated",),
        angulation,
        "Ψ and Φ of the 360° turn with angulation (tan Ψ = tan 30° + tan Φ) where Φ is "
        "nearest 30°.",
        kind="schematic",
    ),
    FigureSpec(
        "figure5",
        "Left panel: Shaped ski, its sidecut h_sc and sidecut radius R_sc. The dashed line "
        "shows the ski tip which is not important for determining R_sc. Right panel: The "
        "same ski with the edge BDF pressed against a hard flat surface at the inclination "
        "angle Ψ as seen in projection on the plane normal to the ski at its waist. In this "
        "projection, DGB is a right angle triangle.",
        "RBS (appendix: Edge radius of flexed skis)",
        ("15deg",),
        figure5,
        "The SL ski (R_sc = 13 m, 1.65 m long), widths ×4; Ψ of the 15° run at β ≈ 60° of "
        "its fifth turn, where the run's R equals cos Ψ (eq. turn-rr).",
        kind="schematic",
    ),
)

_RESULTS = (
    FigureSpec(
        "figure6",
        "Finding roots of the ideal carving equation (ICE). The solid line shows "
        "tan Φ(ξ) = sqrt(ξ² − 1) and the dashed lines tan Ψ(ξ) = aξ + b. The roots of ICE "
        "are given by the intersection points of the curves. Left panel: the case a > 1. "
        "Depending on the value of b, one can have none, one or two roots. Right panel: "
        "the case 0 < a < 1. Now one can have either one root or none.",
        "SL (Speed limits imposed by the Ideal Carving Equation)",
        (),
        figure6,
        "a = 1.5 (left) and 0.5 (right); the names of the curves follow the caption, "
        "which swaps Φ and Ψ relative to eqs. turn-r and turn-phi (the same at a root).",
    ),
    FigureSpec(
        "figure7",
        "The parameter space of carving turn. The regions where ICE has solutions are "
        "shaded, in grey where the solution is unique and in cyan where there are two "
        "solutions.",
        "SL (Speed limits imposed by the Ideal Carving Equation)",
        (),
        figure7,
        "Root counts from carving.analysis.speed_limits.root_count_map on a 400 × 400 grid.",
    ),
    FigureSpec(
        "fig-tr-r1",
        "The first few turns of the flat-slope run (α = 5°).",
        "Flat slope",
        ("5deg",),
        fig_tr_r1,
        "The first 6 turns; the fall line runs left to right.",
    ),
    FigureSpec("fig-r1", _FIG_R1_CAPTION, "Flat slope", ("5deg",), fig_r1),
    FigureSpec(
        "fig-tr-r2",
        "The first few turns for the moderately steep slope (α = 15°).",
        "mss (Moderately steep slope)",
        ("15deg", "5deg"),
        fig_tr_r2,
        "The turns on the same section of slope as fig-tr-r1, as the text says.",
    ),
    FigureSpec(
        "fig-r2",
        "The same as in figure fig-r1 but for the moderately steep slope (α = 15°).",
        "mss (Moderately steep slope)",
        ("15deg",),
        fig_r2,
    ),
    FigureSpec(
        "fig-tr-r3",
        "The trajectory of ideal carving run for the steep slope (α = 35°).",
        "sslope (Steep slope)",
        ("35deg",),
        fig_tr_r3,
        "Integrated under the squared root policy, as the paper does (see the docs' page "
        "'Where the paper is ambiguous').",
    ),
    FigureSpec(
        "fig-r3",
        "The same as in figure fig-r1 but for the steep slope (α = 35°).",
        "sslope (Steep slope)",
        ("35deg",),
        fig_r3,
        "× marks where the second turn loses balance, in its Upper-C.",
    ),
    FigureSpec(
        "fig-tr-comb",
        "The trajectories of ideal carving runs on the α = 13° slope with SL (solid), "
        "GS (dashed) and DH (dash-dotted) skis.",
        "sidecut-effect (The approximate similarity of carving runs)",
        ("13deg-SL", "13deg-GS", "13deg-DH"),
        fig_tr_comb,
        "In the asymptotic regime, as the text says: each run starts on its asymptotic "
        "turn. GS uses K = 30/400 = 0.075 (the paper prints 0.0875).",
    ),
    FigureSpec(
        "fig-comb",
        "The asymptotic turn parameters for ideal carving runs on the α = 13° slope with "
        "SL (solid), GS (dashed) and DH (dash-dotted) skis.",
        "sidecut-effect (The approximate similarity of carving runs)",
        ("13deg-SL", "13deg-GS", "13deg-DH"),
        fig_comb,
        "The asymptotic turns are the fixed points of the turn-to-turn map.",
    ),
    FigureSpec(
        "fig-cgrad",
        "The critical slope gradient as a function of the friction coefficient for "
        "Φ_c = 70°. The solid lines show the analytic predictions based on equation "
        "(cr-angle). The markers show the numerical data and the dashed lines their fit "
        "by the approximations (cr-angle-SL, cr-angle-DH).",
        "sec:gradient (The snow friction and the critical gradient)",
        (),
        fig_cgrad,
        "SL (K = 0.0325) and DH (K = 0.125); μ = 0.04, 0.07, 0.10. The paper's fitted "
        "coefficients are withheld in our copy: these are computed.",
    ),
    FigureSpec(
        "fig-tr-a",
        "The trajectory of ideal carving run for the steep slope (α = 20°) and steered "
        "turn initiation with Δβ = 30°.",
        "sec:angulation (The effect of angulation)",
        ("20deg-steered-30",),
        fig_tr_a,
        "The first 6 turns, under the squared root policy.",
    ),
    FigureSpec(
        "fig-a",
        "The attempts at 360° turn with (solid lines) and without (dashed lines) angulation.",
        "sec:angulation (The effect of angulation)",
        ("360-angulated", "360-stacked"),
        fig_a,
        "Without angulation under the squared root policy, as the paper does; the "
        "paper's peak '≈ 67° at β ≈ 130°' is the ski angle Ψ (Φ peaks lower).",
    ),
    FigureSpec(
        "fig-tr-r4",
        "The trajectory of ideal carving run for the steep slope (α = 20°) and steered "
        "turn initiation with Δβ = 45°.",
        "The effect of steering",
        ("20deg-steered-45",),
        fig_tr_r4,
        "The first 8 turns, under the squared root policy.",
    ),
    FigureSpec(
        "fig-r4",
        "The same as in figure fig-r1 but for the steep slope (α = 20°) and steered turn "
        "initiation with Δβ = 45°.",
        "The effect of steering",
        ("20deg-steered-45",),
        fig_r4,
    ),
)

#: The labels of the paper's figures in the order the paper shows them.
PAPER_ORDER = (
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "canting",
    "inclination",
    "figure6",
    "figure7",
    "fig-tr-r1",
    "fig-r1",
    "fig-tr-r2",
    "fig-r2",
    "fig-tr-r3",
    "fig-r3",
    "fig-tr-comb",
    "fig-comb",
    "fig-cgrad",
    "angulation",
    "fig-tr-a",
    "fig-a",
    "fig-tr-r4",
    "fig-r4",
    "figure5",
)

#: Figures of the model's extensions beyond the paper (kind ``"extension"``), after the
#: paper's own, one entry each.
_EXTENSIONS = (
    FigureSpec(
        "terrain-gradient",
        "The paper's 15° run (SL skis) over a slope that flattens smoothly to 8° over 40 m: "
        "the trajectory on the unrolled slope above the profile, with the local slope α(s).",
        "Terrain (docs/terrain.md)",
        (),
        terrain_gradient,
        kind="extension",
    ),
    FigureSpec(
        "terrain-airborne",
        "A slow skier (SL, 0.3 V_sc) on a 30° slope meets a 1 m high, 5 m long knoll in the "
        "Upper-C of the first turn, below the lower speed limit (squared root policy): the "
        "pressure on the snow falls to zero over the crest, the skier takes off (▲) and the "
        "flight with air drag lands further down (▼).",
        "Terrain (docs/terrain.md)",
        (),
        terrain_airborne,
        kind="extension",
    ),
    FigureSpec(
        "ext-angulation-phases",
        "Angulation per phase of the turn: R, v, Φ and the g-force against β in the last of "
        "six turns of the 5° run, for a stacked skier (η = 1), a constant angulation ratio "
        "η = 1.5 and a law per phase, stacked in the Upper-C and η = 1.5 in the Lower-C. At "
        "the fall line (β = 90°) the per-phase law switches: R and Φ jump at the same speed "
        "from the stacked closure to the angulated one.",
        "The effect of angulation (extension: angulation that varies through the turn)",
        ("5deg",),
        ext_angulation_phases,
        "Not a figure of the paper: the paper names angulation that varies through the "
        "phases of the turn as an extension. See the docs' Angulation schedules page.",
        kind="extension",
    ),
)

_BY_LABEL = {spec.label: spec for spec in (*_SCHEMATICS, *_RESULTS)}
#: The paper's figures, schematics and results, in the paper's order, by label, then the
#: extensions' figures.
FIGURES: dict[str, FigureSpec] = {label: _BY_LABEL[label] for label in PAPER_ORDER} | {
    spec.label: spec for spec in (*_EXTENSIONS, *TRANSITION_FIGURES)
}

#: File formats written by default.
DEFAULT_FORMATS = ("png", "pdf")
#: Formats :func:`write_figures` accepts.
FORMATS = ("png", "pdf", "svg")
#: Name of the manifest written beside the figures.
MANIFEST = "figures.json"
#: The kinds of figure, in the order the manifest and the gallery list them.
KINDS = ("schematic", "result", "extension")
#: The paper the figures come from, as the manifest names it.
PAPER = "Komissarov 2018, Modelling of carving turns in alpine skiing, doi:10.31236/osf.io/u4ryc"


def figure_names(kind: str | None = None) -> list[str]:
    """The labels of the paper's figures of ``kind`` (all if None), in the paper's order."""
    return [label for label, spec in FIGURES.items() if kind is None or spec.kind == kind]


def check_figure_names(names: Iterable[str]) -> list[str]:
    """The labels in ``names``, or a ParameterError ``only`` listing the valid ones."""
    out = []
    for name in names:
        if name not in FIGURES:
            raise ParameterError("only", f"must be one of {', '.join(FIGURES)}, got {name!r}")
        out.append(name)
    return out


def check_dpi(dpi: int) -> int:
    """``dpi`` if within :data:`~carving.plotting.style.DPI_RANGE`, else a ParameterError."""
    low, high = DPI_RANGE
    if not isinstance(dpi, int) or isinstance(dpi, bool) or not low <= dpi <= high:
        raise ParameterError(
            "dpi",
            f"must be an integer in [{low}, {high}] (raster memory grows as dpi²), got {dpi!r}",
        )
    return dpi


def draw_figure(label: str) -> PaperFigure:
    """Draw the figure called ``label`` (see :data:`FIGURES`)."""
    return FIGURES[check_figure_names([label])[0]].draw()


@dataclass(frozen=True)
class WrittenFigure:
    """A figure written by :func:`write_figures`.

    Attributes
    ----------
    label : str
        The paper's label.
    paths : tuple of Path
        The files written, one per format.
    data : dict
        The data behind the figure (:attr:`PaperFigure.data`).
    seconds : float
        Time taken to compute, draw and save it [s].
    """

    label: str
    paths: tuple[Path, ...]
    data: dict[str, Any]
    seconds: float


def write_figures(
    out_dir: str | os.PathLike[str],
    only: Sequence[str] | None = None,
    formats: Sequence[str] = DEFAULT_FORMATS,
    *,
    dpi: int = DEFAULT_DPI,
    manifest: bool = True,
) -> list[WrittenFigure]:
    """Draw the paper's figures and save them in ``out_dir`` as ``LABEL.FORMAT``.

    Parameters
    ----------
    out_dir : path
        Directory to write into; created (with its parents) if missing.
    only : sequence of str, optional
        Labels of the figures to make (default: all of :data:`FIGURES`).
    formats : sequence of str
        File formats, from :data:`FORMATS`.
    dpi : int
        Resolution of raster formats [dots per inch], within
        :data:`~carving.plotting.style.DPI_RANGE`.
    manifest : bool
        Also write ``figures.json``: each figure's caption, files and data.
        With ``only``, the entries of the figures made replace their old ones
        in an existing ``figures.json`` and the others are kept.

    Returns
    -------
    list of WrittenFigure
        In the paper's order.

    Raises
    ------
    ParameterError
        For an unknown label (``only``), format (``formats``) or a resolution
        out of range (``dpi``), before anything is drawn or written.
    """
    labels = figure_names() if only is None else check_figure_names(only)
    for fmt in formats:
        if fmt not in FORMATS:
            raise ParameterError("formats", f"must be among {', '.join(FORMATS)}, got {fmt!r}")
    check_dpi(dpi)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for label in labels:
        t0 = time.perf_counter()
        pf = FIGURES[label].draw()
        paths = []
        for fmt in formats:
            path = out / f"{label}.{fmt}"
            save_figure(pf.figure, path, dpi=dpi)
            paths.append(path)
        written.append(WrittenFigure(label, tuple(paths), pf.data, time.perf_counter() - t0))
    if manifest:
        entries = {w.label: manifest_entry(w) for w in written}
        if only is not None:
            entries = {**previous_entries(out / MANIFEST), **entries}
        ordered = [entries[label] for label in FIGURES if label in entries]
        write_json({"paper": PAPER, "figures": ordered}, out / MANIFEST)
    return written


def manifest_entry(w: WrittenFigure) -> dict[str, Any]:
    """The entry of a written figure in ``figures.json``."""
    spec = FIGURES[w.label]
    return {
        "label": w.label,
        "kind": spec.kind,
        "caption": spec.caption,
        "section": spec.section,
        "presets": list(spec.presets),
        "note": spec.note,
        "files": [p.name for p in w.paths],
        "data": w.data,
    }


def previous_entries(path: Path) -> dict[str, dict[str, Any]]:
    """The entries of an existing ``figures.json`` by label, those of figures still in
    :data:`FIGURES` (none if the file is missing or is not a manifest)."""
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    figures = old.get("figures") if isinstance(old, dict) else None
    if not isinstance(figures, list):
        return {}
    return {
        f["label"]: f
        for f in figures
        if isinstance(f, dict) and isinstance(f.get("label"), str) and f["label"] in FIGURES
    }
