"""Angulation that varies through the turn: ext-angulation-phases (an extension of the model).

The paper's 5° run (preset ``5deg``, sec. "Flat slope") with three balance laws: the
stacked skier (η = 1, eq. DICE), a constant angulation ratio η = 1.5 (eq. ang-1), and the
law per phase that is stacked in the Upper-C and angulated with η = 1.5 in the Lower-C
(``--eta upper=1,lower=1.5``; :mod:`carving.model.schedules`).  The panels show the last
of six turns: the per-phase law follows the stacked curve up to the fall line, where R
and Φ jump at the same speed onto the angulated law's closure, and it carves the Lower-C
as the angulated skier does.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from carving.figures.base import PaperFigure, turn_data
from carving.model.balance import BalanceLaw
from carving.model.presets import run_preset
from carving.model.schedules import FALL_LINE_DEG, PhaseSchedule
from carving.model.simulate import simulate_run
from carving.plotting.palette import GUIDE_COLOUR, OTHER_SKI_COLOUR, ski_class_colour
from carving.plotting.run import plot_turn_curves
from carving.plotting.style import styled

#: The preset, the number of turns and the Lower-C's angulation ratio of the figure.
PRESET = "5deg"
TURNS = 6
ETA_LOWER = 1.5

#: (key, balance law, legend label, line style, colour) of the three runs.
LAWS: tuple[tuple[str, BalanceLaw, str, str, str], ...] = (
    ("stacked", BalanceLaw(), r"stacked, $\eta = 1$", "--", OTHER_SKI_COLOUR),
    ("constant", BalanceLaw(ETA_LOWER), rf"$\eta = {ETA_LOWER:g}$ throughout", ":", GUIDE_COLOUR),
    (
        "per_phase",
        BalanceLaw(eta_schedule=PhaseSchedule(1.0, ETA_LOWER)),
        rf"per phase: $\eta = 1$ (Upper-C), ${ETA_LOWER:g}$ (Lower-C)",
        "-",
        ski_class_colour("SL"),
    ),
)


@styled
def ext_angulation_phases() -> PaperFigure:
    """ext-angulation-phases: R, v, Φ and g-force against β of the last of six turns of the
    5° run, stacked, angulated (η = 1.5) and per phase (stacked Upper-C, η = 1.5 Lower-C).

    Returns
    -------
    PaperFigure
        ``data[key]`` for ``stacked``, ``constant`` and ``per_phase``: ``completed`` and the
        last turn's :func:`~carving.figures.base.turn_data`; ``data["switch"]``: the speed
        v at the fall line of the per-phase turn [V_sc] and R just before and after the
        switch [R_sc], ``sqrt(1 − η² v⁴)`` with each phase's η (at β = 90° the closure
        has b = 0, so ``R = sqrt(1 − a'²)`` with ``a' = η v²``).
    """
    fig = None
    data: dict[str, Any] = {}
    base = run_preset(PRESET).with_changes(turns=TURNS)
    for key, law, label, style, colour in LAWS:
        result = simulate_run(base.with_changes(balance=law))
        turn = result.turns[-1]
        axes = None if fig is None else fig.axes[:4]
        width = 1.5 if key == "per_phase" else 1.1
        fig = plot_turn_curves(
            [turn], axes, colours=[colour], linestyle=style, label=label, linewidth=width
        )
        data[key] = {"completed": result.completed, **turn_data(turn)}
        if key == "per_phase":
            s = turn.samples
            v = float(np.interp(math.radians(FALL_LINE_DEG), s.beta, s.v))
            data["switch"] = {
                "v": v,
                "R_upper": math.sqrt(1.0 - v**4),
                "R_lower": math.sqrt(1.0 - (ETA_LOWER * v * v) ** 2),
            }
    assert fig is not None
    for ax in fig.axes[:4]:
        ax.axvline(FALL_LINE_DEG, color=GUIDE_COLOUR, linewidth=0.5, linestyle=":")
    switch = data["switch"]
    fig.axes[0].annotate(
        "fall line: the law switches",
        (FALL_LINE_DEG, 0.5 * (switch["R_upper"] + switch["R_lower"])),
        xytext=(18, 4),
        textcoords="offset points",
        fontsize="small",
        color=GUIDE_COLOUR,
        arrowprops={"arrowstyle": "->", "color": GUIDE_COLOUR, "linewidth": 0.6},
    )
    fig.axes[3].legend(loc="upper left", fontsize="small")
    return PaperFigure("ext-angulation-phases", fig, data)
