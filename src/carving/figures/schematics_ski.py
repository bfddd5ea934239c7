"""Schematic of the sidecut geometry: figure5 (appendix "RBS", eqs. r1–r4, turn-rr).

Left: the shaped ski seen from above, its running edge BDF an arc of radius
R_sc between the contact points B and F, and its sidecut h_sc, the distance
of the waist D from the chord BF: ``h_sc = R_sc (1 − cos δ)`` with
``δ = l/R_sc`` (eq. r1), for the SL ski of the paper (R_sc = 13 m, 1.65 m
long); widths are exaggerated, or the 2.6 cm sidecut would not show.
Right: the same ski on edge at the inclination Ψ, pressed against a flat
surface, in projection on the plane normal to the ski at its waist: in the
right-angled triangle DGB, ``h_sc = h cos Ψ`` and so ``R = R_sc cos Ψ``
(eq. turn-rr) — the closure of the model, checked here on a sample of a run.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from carving.figures.base import PaperFigure
from carving.model.presets import run_preset, slalom
from carving.model.simulate import simulate_run
from carving.plotting.schematic import (
    SKI_COLOUR,
    angle_arc,
    blank_axes,
    guide,
    label,
    point,
    right_angle,
    ski_section,
    snow,
    vector,
)
from carving.plotting.style import PAGE_WIDTH, styled

#: How much the ski's widths are exaggerated in the plan view.
WIDTH_EXAGGERATION = 4.0
#: The ski's width at the waist [m] (a typical SL ski's 66 mm).
WAIST_WIDTH = 0.066
#: The run, turn and β [deg] whose sample gives the Ψ of the right panel.
PRESSED_SAMPLE = ("15deg", 5, 60.0)


def sidecut_depth(sidecut_radius: float, half_length: float) -> float:
    """The sidecut ``h_sc = R_sc (1 − cos δ)``, ``δ = l/R_sc`` (eq. r1) [m]."""
    return sidecut_radius * (1.0 - math.cos(half_length / sidecut_radius))


def _plan_panel(ax: Axes) -> dict[str, float]:
    ski = slalom()
    R_sc, hl = ski.sidecut_radius, 0.5 * ski.ski_length
    h_sc = sidecut_depth(R_sc, hl)
    k = WIDTH_EXAGGERATION
    x = np.linspace(-hl, hl, 201)
    width_half = 0.5 * WAIST_WIDTH + (R_sc - np.sqrt(R_sc**2 - x**2))  # the edges: arcs of R_sc
    end = 0.5 * WAIST_WIDTH + h_sc
    tip_x = np.linspace(hl, hl + 0.16, 40)
    tip = end * np.sqrt(np.clip(1.0 - ((tip_x - hl) / 0.16) ** 2, 0.0, 1.0))
    for sign in (1.0, -1.0):
        ax.plot(x, sign * k * width_half, color=SKI_COLOUR, linewidth=1.2)
        ax.plot(tip_x, sign * k * tip, color=SKI_COLOUR, linewidth=1.0, linestyle="--")
    ax.plot([-hl, -hl], [-k * end, k * end], color=SKI_COLOUR, linewidth=1.2)
    edge = -k * width_half  # the lower edge: B, D, F
    B, D, F = (-hl, float(edge[0])), (0.0, float(edge[100])), (hl, float(edge[-1]))
    guide(ax, [B, F])
    for p, name, dy in ((B, "B", -0.06), (D, "D", 0.06), (F, "F", -0.06)):
        point(ax, p, name, offset=(0.0, dy))
    vector(ax, (0.0, B[1]), (0.0, D[1] - B[1]), None, style="<|-|>", width=0.7)
    ax.text(0.03, 0.5 * (B[1] + D[1]), r"$h_\mathrm{sc}$", ha="left", va="center")
    ax.text(
        0.0,
        -k * end - 0.14,
        rf"edge BDF: an arc of radius $R_\mathrm{{sc}} = {R_sc:g}$ m,"
        rf" $2l = {2 * hl:g}$ m; widths $\times{k:g}$",
        ha="center",
        va="top",
    )
    blank_axes(ax)
    return {"R_sc_m": R_sc, "half_length_m": hl, "h_sc_m": h_sc, "delta_rad": hl / R_sc}


def _pressed_panel(ax: Axes, psi_deg: float) -> dict[str, float]:
    psi = math.radians(psi_deg)
    h = 1.0
    B, D = np.array([0.0, 0.0]), np.array([h, 0.0])
    base = np.array([math.cos(psi), math.sin(psi)])
    G = h * math.cos(psi) * base
    snow(ax, [(-0.35, 0.0), (1.35, 0.0), (1.35, -0.18), (-0.35, -0.18)])
    ax.plot([-0.35, 1.35], [0.0, 0.0], color="k", linewidth=0.8)
    # The ski at the ends of its edge, B (and F behind it), and at its waist, pressed down.
    ski_section(ax, B, psi_deg, 0.95, -0.07, filled=False)
    ski_section(ax, D, psi_deg, 0.55, -0.07, filled=False)
    guide(ax, [G, D])
    right_angle(ax, G, psi_deg + 180.0, math.degrees(math.atan2(*(D - G)[::-1])), 0.05)
    for p, name, off in ((B, "B", (-0.05, 0.06)), (D, "D", (0.06, 0.06)), (G, "G", (-0.05, 0.06))):
        point(ax, p, name, offset=off)
    ax.text(0.5 * h, -0.04, r"$h$", ha="center", va="top")
    label(
        ax,
        (0.5 * G + 0.06 * np.array([-base[1], base[0]])),
        r"$h_\mathrm{sc}$",
        ha="right",
        va="bottom",
    )
    angle_arc(ax, B, 0.22, 0.0, psi_deg, r"$\Psi$", text_radius=1.4)
    blank_axes(ax)
    return {
        "psi_deg": psi_deg,
        "h": h,
        "h_sc": float(np.linalg.norm(G - B)),
        "DG_dot_BG": float(np.dot(D - G, G - B)),
    }


@styled
def figure5() -> PaperFigure:
    """figure5: the shaped ski, its sidecut h_sc and R_sc; pressed on edge at Ψ, h_sc = h cos Ψ.

    Returns
    -------
    PaperFigure
        ``data["plan"]``: R_sc, l, h_sc [m] and δ [rad] of the SL ski;
        ``data["pressed"]``: Ψ [deg], h, h_sc (drawing units) and the dot
        product of DG and BG (zero: the right angle at G); ``data["sample"]``:
        the run sample's Ψ [deg], ``R`` [R_sc] and ``cos_psi``.
    """
    preset, index, beta_deg = PRESSED_SAMPLE
    turn = simulate_run(run_preset(preset)).turns[index - 1]
    s = turn.samples
    k = int(np.argmin(np.abs(s.beta_deg - beta_deg)))
    sample: dict[str, Any] = {
        "preset": preset,
        "turn": index,
        "beta_deg": float(s.beta_deg[k]),
        "psi_deg": float(s.psi_deg[k]),
        "R": float(s.R[k]),
        "cos_psi": math.cos(float(s.psi[k])),
    }
    fig = Figure(figsize=(PAGE_WIDTH, 2.3), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=[1.6, 1.0])
    data = {
        "plan": _plan_panel(left),
        "pressed": _pressed_panel(right, sample["psi_deg"]),
        "sample": sample,
    }
    return PaperFigure("figure5", fig, data)
