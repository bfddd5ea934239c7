"""The approximate similarity of carving runs: SL, GS and DH skis on 13° (sec. "sidecut-effect").

fig-tr-comb draws the trajectories of the three runs in the asymptotic regime
and fig-comb the R, v, Φ and g-force of their asymptotic turns, SL solid, GS
dashed and DH dash-dotted, as in the paper's captions.  The asymptotic turns
are found directly, as fixed points of the turn-to-turn map
(:func:`carving.analysis.cycle.asymptotic_turn`); K = 13/400, 30/400 and 50/400
(the GS value 0.075, not the 0.0875 the paper prints: see the docs' page
"Where the paper is ambiguous").  Each ski class has its colour of
:mod:`carving.plotting.palette` and its caption's line style.
"""

from __future__ import annotations

from typing import Any

from carving.analysis.cycle import AsymptoticTurn, asymptotic_turn
from carving.figures.base import PaperFigure, trajectory_axes, turn_data
from carving.model.presets import run_preset
from carving.model.results import RunResult
from carving.model.simulate import simulate_run
from carving.plotting.palette import ski_class_colour, ski_class_style
from carving.plotting.run import (
    PHI_PANEL,
    mark_counter_inclined_panel,
    plot_trajectories,
    plot_turn_curves,
)
from carving.plotting.style import PAGE_WIDTH, styled

#: The three runs of fig-tr-comb and fig-comb, in the captions' order.
SKIS = ("SL", "GS", "DH")
#: The section of slope drawn in fig-tr-comb, in asymptotic DH turns.
DH_TURNS_SHOWN = 4


def asymptotic_turns() -> dict[str, AsymptoticTurn]:
    """The asymptotic turns of the 13° runs with SL, GS and DH skis (presets ``13deg-*``)."""
    return {ski: asymptotic_turn(run_preset(f"13deg-{ski}")) for ski in SKIS}


def _label(ski: str) -> str:
    K = run_preset(f"13deg-{ski}").parameters.sidecut_parameter
    return rf"{ski} ($K = {K:.4g}$)"


@styled
def fig_tr_comb() -> PaperFigure:
    """fig-tr-comb: the trajectories on the 13° slope with SL, GS and DH skis, asymptotic regime.

    Each run starts from its asymptotic turn (β = 180° − β_fin at the fixed-point
    speed), so every turn drawn is that turn; the same section of slope,
    :data:`DH_TURNS_SHOWN` DH turns long, is shown for the three skis.

    Returns
    -------
    PaperFigure
        ``data[ski]``: ``turns_drawn``, ``turn_length`` Δy and ``turn_width``
        Δx of one turn [R_sc], and ``v_end`` [V_sc].
    """
    cycles = asymptotic_turns()
    runs: list[RunResult] = []
    data: dict[str, Any] = {}
    dh = cycles["DH"].turn
    assert dh is not None
    y_max = DH_TURNS_SHOWN * dh.summary.dy
    for ski in SKIS:
        a = cycles[ski]
        assert a.turn is not None and a.v_start is not None
        s = a.turn.summary
        setup = run_preset(f"13deg-{ski}").with_changes(
            initial_traverse_deg=s.beta_start_deg,
            initial_speed=a.v_start,
            turns=max(1, int(y_max / s.dy + 1e-6)),
            name=f"13deg-{ski} (asymptotic regime)",
        )
        res = simulate_run(setup)
        runs.append(res)
        data[ski] = {
            "K": setup.parameters.sidecut_parameter,
            "turns_drawn": len(res.turns),
            "turn_length": s.dy,
            "turn_width": abs(s.dx),
            "v_end": a.v_end,
        }
    x0 = min(float(t.samples.x.min()) for r in runs for t in r.turns)
    x1 = max(float(t.samples.x.max()) for r in runs for t in r.turns)
    m = 0.06 * (x1 - x0)
    fig, ax = trajectory_axes((-m, y_max + m), (x0 - m, x1 + m), PAGE_WIDTH, legend_height=0.2)
    plot_trajectories(
        runs,
        ax,
        labels=[_label(s) for s in SKIS],
        styles=[ski_class_style(s) for s in SKIS],
        colours=[ski_class_colour(s) for s in SKIS],
        title=False,
    )
    ax.set_xlim(-m, y_max + m)
    ax.set_ylim(x0 - m, x1 + m)
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=4, borderaxespad=0.1)
    data["section_y_max"] = y_max
    data["size_in"] = [float(x) for x in fig.get_size_inches()]
    return PaperFigure("fig-tr-comb", fig, data)


@styled
def fig_comb() -> PaperFigure:
    """fig-comb: R, v, Φ and g-force of the asymptotic turns on 13°, SL solid, GS dashed,
    DH dash-dotted.

    Returns
    -------
    PaperFigure
        ``data[ski]``: :func:`~carving.figures.base.turn_data` of the asymptotic
        turn with ``K``, ``v_end`` and the ``multiplier`` of the fixed point;
        ``data["order"]`` the skis in order.
    """
    cycles = asymptotic_turns()
    fig = None
    data: dict[str, Any] = {"order": list(SKIS)}
    for ski in SKIS:
        style, colour = ski_class_style(ski), ski_class_colour(ski)
        a = cycles[ski]
        assert a.turn is not None
        axes = None if fig is None else fig.axes[:4]
        fig = plot_turn_curves(
            [a.turn], axes, colours=[colour], linestyle=style, label=_label(ski), linewidth=1.4
        )
        data[ski] = {
            **turn_data(a.turn),
            "K": run_preset(f"13deg-{ski}").parameters.sidecut_parameter,
            "v_end": a.v_end,
            "multiplier": a.multiplier,
        }
    assert fig is not None
    mark_counter_inclined_panel(fig.axes[PHI_PANEL])
    fig.axes[0].legend(loc="best")
    return PaperFigure("fig-comb", fig, data)
