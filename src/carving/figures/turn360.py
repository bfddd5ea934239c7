"""The 360° turn with and without angulation: fig-a (sec. "sec:angulation").

α = 5°, v_ini = 0.5 V_g, β_ini = 54°: one turn integrated on to β_ini + 360°;
the skier climbs while 180° < β < 360° and passes the summit of the loop at
β = 360°.  Solid:
angulation by the offset law ``tan Ψ = A + tan Φ`` with A = tan 30° (preset
``360-angulated``), which completes the turn; dashed: no angulation, A = 0
(preset ``360-stacked``, integrated as the paper does under the squared root
policy), whose speed falls to zero just short of the summit.
"""

from __future__ import annotations

from typing import Any

from carving.figures.base import PaperFigure, end_note, turn_data
from carving.model.presets import run_preset
from carving.model.simulate import simulate_run
from carving.plotting.palette import RUN_END_COLOUR, ski_class_colour
from carving.plotting.run import PHI_PANEL, mark_counter_inclined_panel, plot_turn_curves
from carving.plotting.style import styled

#: (preset, legend label, line style) of fig-a, solid with and dashed without angulation.
RUNS: tuple[tuple[str, str, str], ...] = (
    ("360-angulated", r"with angulation, $A = \tan 30^\circ$", "-"),
    ("360-stacked", r"without angulation, $A = 0$", "--"),
)


@styled
def fig_a() -> PaperFigure:
    """fig-a: the attempts at a 360° turn with (solid) and without (dashed) angulation.

    Returns
    -------
    PaperFigure
        ``data[preset]``: ``completed``, the turn's :func:`~carving.figures.base.turn_data`
        (``beta_end_deg`` is where it ended, ``psi_max_deg`` the ski angle's
        peak — the paper's "≈ 67° at β ≈ 130°" — and ``phi_max_deg`` Φ's) and
        ``beta_at_psi_max_deg``.
    """
    fig = None
    data: dict[str, Any] = {}
    for preset, label, style in RUNS:
        result = simulate_run(run_preset(preset))
        skier = result.setup.skier
        colour = ski_class_colour(None if skier is None else skier.name)
        turn = result.turns[0]
        axes = None if fig is None else fig.axes[:4]
        fig = plot_turn_curves(
            [turn], axes, colours=[colour], linestyle=style, label=label, linewidth=1.1
        )
        if not turn.completed:
            s = turn.samples
            fig.axes[1].annotate(
                end_note(turn),
                (s.beta_deg[-1], s.v[-1]),
                xytext=(-110, 18),
                textcoords="offset points",
                color=RUN_END_COLOUR,
                arrowprops={"arrowstyle": "->", "color": RUN_END_COLOUR, "linewidth": 0.6},
            )
        if preset == RUNS[0][0]:
            # The ski angle Ψ of the angulated run: the paper's "≈ 67° at β ≈ 130°".
            fig.axes[2].plot(
                turn.samples.beta_deg,
                turn.samples.psi_deg,
                ":",
                color=colour,
                linewidth=1.0,
                label=r"ski angle $\Psi$, with angulation",
            )
        data[preset] = {
            "completed": result.completed,
            **turn_data(turn),
            "beta_at_psi_max_deg": turn.summary.beta_at_R_min_deg,
        }
    assert fig is not None
    for ax in fig.axes[:4]:
        for b in (180.0, 360.0):
            ax.axvline(b, color="0.6", linewidth=0.5, linestyle=":")
    mark_counter_inclined_panel(fig.axes[PHI_PANEL])
    fig.axes[0].legend(loc="best")
    fig.axes[2].set_ylabel(r"$\Phi$ (and $\Psi$ dotted) [deg]")
    fig.axes[2].legend(loc="upper right")
    return PaperFigure("fig-a", fig, data)
