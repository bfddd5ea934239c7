"""Schematics of the balance in the frontal plane: canting, inclination and angulation.

In the frontal plane (normal to the velocity u) the slope is the horizontal
line, its normal k points up and the inside of the turn is to the left.  The
ski, inclined at Ψ to the slope (its base normal n at Ψ to k), rests on the
platform it cuts in the snow, against the platform's inside wall; the
effective gravity F_g,eff acts at the skier's centre of mass (CM) at the
angle Φ to −k (eqs. turn-phi, m12).  Its components normal and parallel to
the platform are balanced by the platform's and the wall's reactions:

- canting (sec. "Rsc"): Ψ < Φ (no balance: the skis slip), Ψ = Φ (the
  platform alone balances) and Ψ > Φ (platform and wall balance);
- inclination: the stacked skier, Ψ = Φ, at a Lower-C sample of the 5° run;
- angulation (sec. "sec:angulation"): an angulated skier, Ψ > Φ, at the
  sample of the 360° turn (offset law ``tan Ψ = A + tan Φ``, A = tan 30°) where
  Φ is nearest 30°.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from carving.figures.base import PaperFigure
from carving.model.presets import run_preset
from carving.model.results import Turn
from carving.model.simulate import simulate_run
from carving.plotting.schematic import (
    FORCE_COLOUR,
    Point,
    angle_arc,
    blank_axes,
    guide,
    point,
    ski_section,
    snow,
    stick_skier,
    unit,
    vector,
)
from carving.plotting.style import COLUMN_WIDTH, PAGE_WIDTH, styled

#: The three cases of the canting figure: (Ψ, Φ) [deg].
CANTING_CASES: tuple[tuple[float, float], ...] = ((35.0, 50.0), (50.0, 50.0), (65.0, 50.0))
#: The sample of the stacked run drawn in the inclination figure: preset, turn, β [deg].
INCLINATION_SAMPLE = ("5deg", 20, 135.0)
#: The angulated run and the Φ [deg] whose nearest sample the angulation figure draws.
ANGULATION_SAMPLE = ("360-angulated", 30.0)
#: Ski width and thickness in the drawings (the depth of the platform is 1).
SKI_WIDTH, SKI_THICKNESS = 1.0, 0.16


def _sample(turn: Turn, index: int) -> dict[str, float]:
    s = turn.samples
    return {
        "beta_deg": float(s.beta_deg[index]),
        "psi_deg": float(s.psi_deg[index]),
        "phi_deg": float(s.phi_deg[index]),
        "v": float(s.v[index]),
        "R": float(s.R[index]),
    }


def platform_reactions(psi_deg: float, phi_deg: float) -> dict[str, float]:
    """The snow's reactions to a unit effective gravity on a ski at Ψ, the skier at Φ.

    The effective gravity (unit strength, at Φ to −k) has the component
    ``cos(Ψ − Φ)`` normal to the platform, balanced by the platform, and
    ``sin(Ψ − Φ)`` along it towards the wall; the wall balances it when
    positive (Ψ > Φ), and when negative (Ψ < Φ) nothing does: the ski slips.

    Returns
    -------
    dict
        ``platform`` and ``wall`` (the reactions' strengths [F_g,eff]) and
        ``unbalanced`` (the strength left over [F_g,eff]).
    """
    theta = math.radians(psi_deg - phi_deg)
    along = math.sin(theta)
    return {
        "platform": math.cos(theta),
        "wall": max(along, 0.0),
        "unbalanced": max(-along, 0.0) + 0.0,  # + 0.0: no -0.0
    }


def _contact(ax: Axes, psi_deg: float, phi_deg: float, labels: str = "canting") -> dict[str, Any]:
    """The ski on its platform, F_g,eff and the reactions (a panel of canting or angulation)."""
    psi = math.radians(psi_deg)
    depth = 1.0
    corner = np.array([0.0, -depth])
    t, n = unit(psi_deg), unit(psi_deg + 90.0)
    top_platform = corner + depth / math.sin(psi) * t
    top_wall = corner + depth / math.cos(psi) * n
    w = 2.6
    outline: list[Point] = [(-w, 0.0), top_wall, corner, top_platform, (w, 0.0)]
    snow(ax, [*outline, (w, -1.5), (-w, -1.5)])
    ax.plot(*np.array(outline).T, color="k", lw=0.8)
    ski_section(ax, corner, psi_deg, SKI_WIDTH, SKI_THICKNESS)
    guide(ax, [corner, corner + np.array([1.9, 0.0])])
    angle_arc(ax, corner, 0.75, 0.0, psi_deg, r"$\Psi$", text_radius=1.3)
    top = SKI_THICKNESS * n  # from the base to the top of the ski
    down = unit(phi_deg - 90.0)  # the direction of F_g,eff
    L = 1.2
    head = corner + 0.35 * SKI_WIDTH * t + top
    tail = head - L * down
    vector(
        ax,
        tail,
        L * down,
        r"$\mathbf{F}_\mathrm{g,eff}$",
        colour=FORCE_COLOUR,
        text_at=0.0,
        offset=(0.0, 0.08),
        ha="center",
        va="bottom",
    )
    guide(ax, [tail, tail + np.array([0.0, -0.8])])
    angle_arc(ax, tail, 0.5, 270.0, 270.0 + phi_deg, r"$\Phi$", text_radius=1.45)
    r = platform_reactions(psi_deg, phi_deg)
    name = r"$\mathbf{F}_\mathrm{n}$" if labels == "canting" else r"$\mathbf{F}_\mathrm{n,p}$"
    vector(
        ax,
        corner + 0.75 * SKI_WIDTH * t + top,
        L * r["platform"] * n,
        name,
        text_at=0.6,
        offset=(0.08, 0.0),
        ha="left",
        va="center",
    )
    if r["wall"] > 0.0:
        side = corner + 0.5 * top
        length = max(L * r["wall"], 0.35)
        vector(
            ax,
            side - length * t,
            length * t,
            r"$\mathbf{F}_\mathrm{n,w}$",
            text_at=0.0,
            offset=(-0.05, 0.0),
            ha="right",
            va="center",
        )
    if r["unbalanced"] > 0.0:
        outer = corner + SKI_WIDTH * t + 0.5 * top
        vector(
            ax,
            outer,
            0.8 * t,
            "side-slip",
            colour="0.35",
            linestyle="--",
            text_at=1.0,
            offset=(0.08, 0.0),
            ha="left",
        )
    if labels == "angulation":
        # F_g,eff = F_∥ + F_⊥: along the platform (towards the wall) and normal to it.
        f = L * down
        par = float(np.dot(f, t)) * t
        vector(
            ax,
            tail,
            par,
            r"$\mathbf{F}_\parallel$",
            colour=FORCE_COLOUR,
            text_at=0.5,
            offset=(-0.05, 0.05),
            ha="right",
            va="bottom",
            linestyle="--",
            width=0.8,
        )
        vector(
            ax,
            tail + par,
            f - par,
            r"$\mathbf{F}_\perp$",
            colour=FORCE_COLOUR,
            text_at=0.5,
            offset=(-0.14, 0.0),
            ha="right",
            linestyle="--",
            width=0.8,
        )
    blank_axes(ax)
    return {"psi_deg": psi_deg, "phi_deg": phi_deg, **r}


@styled
def canting() -> PaperFigure:
    """canting: ski–snow contact and the force balance for Ψ < Φ, Ψ = Φ and Ψ > Φ.

    Returns
    -------
    PaperFigure
        ``data["cases"]``: per panel Ψ and Φ [deg] and the reactions of
        :func:`platform_reactions` (``unbalanced`` > 0 only for Ψ < Φ).
    """
    fig = Figure(figsize=(PAGE_WIDTH, 2.0), layout="constrained")
    cases = []
    for ax, (psi, phi) in zip(fig.subplots(1, 3), CANTING_CASES, strict=True):
        cases.append(_contact(ax, psi, phi))
        relation = "<" if psi < phi else ("=" if psi == phi else ">")
        ax.set_title(rf"$\Psi {relation} \Phi$")
    return PaperFigure("canting", fig, {"cases": cases})


def _stacked_skier(ax: Axes, phi_deg: float) -> dict[str, Any]:
    """The stacked skier at Φ, balanced on the inside edge of the outside ski."""
    edge = np.array([0.0, 0.0])
    body = unit(90.0 + phi_deg)
    across = unit(phi_deg)  # along the ski base, to the outside of the turn
    snow(ax, [(-1.4, 0.0), (1.0, 0.0), (1.0, -0.15), (-1.4, -0.15)])
    ax.plot([-1.4, 1.0], [0.0, 0.0], color="k", linewidth=0.8)
    ski_section(ax, edge, phi_deg, 0.11, 0.025)
    # The body on the line from the edge to CM (stacked), drawn light under the forces.
    joints = [edge + h * body for h in (0.02, 0.28, 0.5, 0.8)]
    inside_foot = edge + np.array([-0.26, 0.0])
    knee = 0.5 * (inside_foot + joints[2]) + 0.1 * across
    stick_skier(
        ax, joints, head_radius=0.055, inside_leg=[inside_foot, knee, joints[2]], colour="0.6"
    )
    ski_section(ax, inside_foot - 0.02 * across, phi_deg, 0.11, 0.025)
    cm = edge + 0.55 * body
    point(ax, cm, "CM", offset=(-0.11, 0.0))
    guide(ax, [edge, cm])
    vector(
        ax,
        cm,
        -0.3 * body,
        r"$\mathbf{F}_\mathrm{g,eff}$",
        colour=FORCE_COLOUR,
        text_at=0.5,
        offset=(-0.06, 0.0),
        ha="right",
    )
    vector(
        ax,
        edge,
        0.26 * body,
        r"$\mathbf{F}_\mathrm{n}$",
        text_at=0.9,
        offset=(0.05, 0.0),
        ha="left",
    )
    guide(ax, [edge, edge + np.array([0.0, 0.75])])
    angle_arc(ax, edge, 0.32, 90.0, 90.0 + phi_deg, r"$\Phi$", text_radius=1.35)
    ax.text(0.95, -0.05, "slope", ha="right", va="top")
    vector(ax, (0.75, 0.1), (0.0, 0.25), r"$\mathbf{k}$", text_at=1.2)
    blank_axes(ax)
    return {"cm": cm.tolist(), "edge": edge.tolist()}


@styled
def inclination() -> PaperFigure:
    """inclination: the frontal-plane balance of a stacked skier, in the Lower-C.

    F_g,eff, applied at CM, and F_n, applied at the inside edge of the outside
    ski, act along the line from CM to the edge, at Φ to the slope normal k;
    the ski base is normal to that line (Ψ = Φ).  Φ is the 5° run's at
    β = 135° of its twentieth turn.

    Returns
    -------
    PaperFigure
        ``data``: the run's ``preset``, ``turn`` and the sample (``beta_deg``,
        ``psi_deg``, ``phi_deg``, ``v``, ``R``).
    """
    preset, index, beta_deg = INCLINATION_SAMPLE
    turn = simulate_run(run_preset(preset)).turns[index - 1]
    k = int(np.argmin(np.abs(turn.samples.beta_deg - beta_deg)))
    sample = _sample(turn, k)
    fig = Figure(figsize=(COLUMN_WIDTH, 2.6), layout="constrained")
    ax = fig.subplots()
    _stacked_skier(ax, sample["phi_deg"])
    return PaperFigure("inclination", fig, {"preset": preset, "turn": index, **sample})


def _angulated_skier(ax: Axes, psi_deg: float, phi_deg: float) -> dict[str, Any]:
    """A skier angulated at the hip: legs at Ψ, the line from the edge to CM at Φ < Ψ."""
    edge = np.array([0.0, 0.0])
    legs, line = unit(90.0 + psi_deg), unit(90.0 + phi_deg)
    snow(ax, [(-1.2, 0.0), (1.0, 0.0), (1.0, -0.15), (-1.2, -0.15)])
    ax.plot([-1.2, 1.0], [0.0, 0.0], color="k", linewidth=0.8)
    ski_section(ax, edge, psi_deg, 0.2, 0.025)
    guide(ax, [edge, edge + np.array([0.45, 0.0])])
    angle_arc(ax, edge, 0.3, 0.0, psi_deg, r"$\Psi$", text_radius=1.3)
    hip = edge + 0.45 * legs
    # CM on the line at Φ, a fifth of the body's height above the hip along the torso.
    off = abs(float(line[0] * hip[1] - line[1] * hip[0]))  # the hip's distance from the line
    d = max(0.2, 1.1 * off)
    s = float(np.dot(line, hip)) + math.sqrt(d * d - off * off)
    cm = s * line
    torso = (cm - hip) / np.linalg.norm(cm - hip)
    joints = [edge + 0.03 * legs, edge + 0.25 * legs, hip, hip + 0.36 * torso]
    stick_skier(ax, joints, head_radius=0.055)
    point(ax, cm, "CM", offset=(0.1, 0.06))
    guide(ax, [edge, cm + 0.1 * line])
    guide(ax, [edge, edge + np.array([0.0, 0.8])])
    angle_arc(ax, edge, 0.25, 90.0, 90.0 + phi_deg, r"$\Phi$", text_radius=1.35)
    blank_axes(ax)
    return {"cm": cm.tolist(), "hip": hip.tolist()}


@styled
def angulation() -> PaperFigure:
    """angulation: inclination and angulation.

    Left: angulated at the hip, the skis are inclined at Ψ, more than the
    skier (the line from the edge to CM) at Φ.  Right: because Ψ > Φ,
    F_g,eff has a component F_⊥ normal to the platform and F_∥ along it,
    pressing the ski into the platform's wall, whose reaction F_n,w balances
    it.  Ψ and Φ are the 360° turn's (with angulation) where Φ is nearest 30°.

    Returns
    -------
    PaperFigure
        ``data``: the ``preset``, the sample (``beta_deg``, ``psi_deg``,
        ``phi_deg``, ``v``, ``R``), ``theta_deg`` = Ψ − Φ and the reactions.
    """
    preset, phi_target = ANGULATION_SAMPLE
    turn = simulate_run(run_preset(preset)).turns[0]
    k = int(np.argmin(np.abs(turn.samples.phi_deg - phi_target)))
    sample = _sample(turn, k)
    fig = Figure(figsize=(PAGE_WIDTH, 2.8), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=[1.0, 1.4])
    _angulated_skier(left, sample["psi_deg"], sample["phi_deg"])
    reactions = _contact(right, sample["psi_deg"], sample["phi_deg"], labels="angulation")
    data = {
        "preset": preset,
        **sample,
        "theta_deg": sample["psi_deg"] - sample["phi_deg"],
        "reactions": reactions,
    }
    return PaperFigure("angulation", fig, data)
