"""Schematics of the slope and of a turn's vectors: figures 1 to 4 (sec. "bdc").

Drawn from the model's own definitions and a computed run (the 15° run,
preset ``15deg``, SL skis): the slope coordinates ``{x, y, z}`` with ``y`` down
the fall line and the vertical ``s = −sin α j + cos α k`` (figure 1), the unit
velocity ``u = ∓cos β i + sin β j`` (eq. m4) and the centripetal unit vector
``c = ±sin β i + cos β j`` (eq. m9; upper signs for right turns) at samples of
the run's turns (figures 2 and 3), and the turns' Upper-C (0 < β < 90°) and
Lower-C (90° < β < 180°) sections (figure 4).

The plan views look at the slope from above, the fall line pointing down the
page: then ``i`` points to the left of the page (``{i, j, k}`` is right-handed
with ``k`` towards the reader), and a right turn curves to the skier's right.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from carving.figures.base import PaperFigure
from carving.model.presets import run_preset
from carving.model.results import RunResult, Turn
from carving.model.simulate import simulate_run
from carving.plotting.palette import GUIDE_COLOUR, ski_class_colour
from carving.plotting.schematic import (
    FORCE_COLOUR,
    angle_arc,
    blank_axes,
    guide,
    label,
    point,
    right_angle,
    snow,
    vector,
)
from carving.plotting.style import COLUMN_WIDTH, PAGE_WIDTH, styled

#: The run the schematics are drawn from (α = 15°, the paper's moderately steep slope).
SCHEMATIC_RUN = "15deg"
#: Slope angle of the vertical section of figure 1 [deg], steeper than the run's for legibility.
SECTION_SLOPE_DEG = 25.0
#: The traverse angles [deg] at which figure 3 draws u and c.
VECTOR_BETAS_DEG = (30.0, 90.0, 150.0)
#: Colour of the direction vectors u (c is black).
U_COLOUR = "#0072B2"


def direction_vectors(beta: float, direction: str) -> tuple[np.ndarray, np.ndarray]:
    """The unit velocity ``u`` (eq. m4) and the centripetal unit vector ``c`` (eq. m9).

    Parameters
    ----------
    beta : float
        Traverse angle β [rad].
    direction : str
        ``"right"`` or ``"left"`` (the upper and lower signs of eqs. m4, m9).

    Returns
    -------
    (ndarray, ndarray)
        ``u`` and ``c`` as ``(x, y)`` components on the slope [-].
    """
    sign = 1.0 if direction == "right" else -1.0
    u = np.array([-sign * math.cos(beta), math.sin(beta)])
    c = np.array([sign * math.sin(beta), math.cos(beta)])
    return u, c


def plan(xy: np.ndarray) -> np.ndarray:
    """Slope coordinates (x, y) → the page of a plan view from above (fall line down)."""
    return np.stack([-np.asarray(xy[0]), -np.asarray(xy[1])])


def _run() -> RunResult:
    return simulate_run(run_preset(SCHEMATIC_RUN))


def _sample_at(turn: Turn, beta_deg: float) -> int:
    return int(np.argmin(np.abs(turn.samples.beta_deg - beta_deg)))


def _turn_line(ax: Axes, turn: Turn, **kwargs: Any) -> None:
    s = turn.samples
    ax.plot(*plan(np.array([s.x, s.y])), **{"color": "k", "linewidth": 1.0, **kwargs})


def _axes_glyph(ax: Axes, at: tuple[float, float], size: float) -> None:
    """The slope's unit vectors i and j in a plan view (i to the left, j down the page)."""
    vector(ax, at, plan(np.array([size, 0.0])), r"$\mathbf{i}$", colour=GUIDE_COLOUR, text_at=1.25)
    vector(ax, at, plan(np.array([0.0, size])), r"$\mathbf{j}$", colour=GUIDE_COLOUR, text_at=1.25)


# --- figure 1 ------------------------------------------------------------------------------


def _section_panel(ax: Axes, alpha_deg: float) -> dict[str, float]:
    """The vertical section along the fall line: slope at α, j, k, s and g (downhill left)."""
    a = math.radians(alpha_deg)
    down = np.array([-math.cos(a), -math.sin(a)])  # j in the section
    normal = np.array([-math.sin(a), math.cos(a)])  # k
    top = np.array([0.0, 0.0])
    low = top + 3.0 * down
    snow(ax, [top, low, (low[0], top[1] - 1.6), (top[0], top[1] - 1.6)])
    ax.plot(*np.array([top, low]).T, color="k", linewidth=1.0)
    guide(ax, [low, low + np.array([3.2 * math.cos(a), 0.0])])
    angle_arc(ax, low, 0.8, 0.0, alpha_deg, r"$\alpha$", text_radius=1.3)
    p = top + 1.2 * down
    vector(ax, p, 0.8 * down, r"$\mathbf{j}$", text_at=1.0, offset=(0.0, 0.16))
    vector(ax, p, 0.8 * normal, r"$\mathbf{k}$", text_at=1.15)
    vector(ax, p, (0.0, 0.8), r"$\mathbf{s}$", text_at=1.15)
    q = p + 1.0 * normal + (0.55, 0.0)
    g_label = r"$\mathbf{g} = -g\mathbf{s}$"
    vector(
        ax, q, (0.0, -0.7), g_label, colour=FORCE_COLOUR, text_at=0.5, offset=(0.08, 0.0), ha="left"
    )
    label(
        ax,
        (top + 2.3 * down + 0.12 * normal),
        "fall line",
        rotation=alpha_deg,
        ha="center",
        va="bottom",
    )
    blank_axes(ax)
    return {"alpha_deg": alpha_deg}


#: The oblique view of figure 1: azimuth of the viewer (180° looks up the fall line) and
#: the elevation of the line of sight above the horizontal [deg].
VIEW_AZIMUTH_DEG, VIEW_ELEVATION_DEG = 215.0, 40.0


def _oblique(x: np.ndarray, y: np.ndarray, alpha: float) -> np.ndarray:
    """Slope coordinates → an orthographic view from above the slope (see :data:`VIEW_AZIMUTH_DEG`).

    A point (x, y) of the slope is at ``E = x`` across, ``N = y cos α`` downhill
    and ``U = −y sin α`` up; the page shows ``E cos φ − N sin φ`` across and
    ``U cos θ + (E sin φ + N cos φ) sin θ`` up.
    """
    phi, theta = math.radians(VIEW_AZIMUTH_DEG), math.radians(VIEW_ELEVATION_DEG)
    east, north, up = (
        np.asarray(x),
        np.asarray(y) * math.cos(alpha),
        -np.asarray(y) * math.sin(alpha),
    )
    away = east * math.sin(phi) + north * math.cos(phi)
    return np.stack(
        [
            east * math.cos(phi) - north * math.sin(phi),
            up * math.cos(theta) + away * math.sin(theta),
        ]
    )


def _oblique_vector(v: tuple[float, float, float], alpha: float) -> np.ndarray:
    """A vector (x, y, z) in slope coordinates, as drawn by :func:`_oblique`."""
    x, y, z = v
    # z (along k) moves a point by z sin α downhill (N) and z cos α up (U).
    base = _oblique(np.array([x]), np.array([y]), alpha)[:, 0]
    phi, theta = math.radians(VIEW_AZIMUTH_DEG), math.radians(VIEW_ELEVATION_DEG)
    north, up = z * math.sin(alpha), z * math.cos(alpha)
    lift = np.array(
        [-north * math.sin(phi), up * math.cos(theta) + north * math.cos(phi) * math.sin(theta)]
    )
    return base + lift


def _oblique_panel(ax: Axes, result: RunResult) -> dict[str, Any]:
    """The slope seen at an angle from above, with the run's first turns on it."""
    a = math.radians(result.setup.parameters.slope_deg)
    turns = result.turns[:4]
    y = np.concatenate([t.samples.y for t in turns])
    x = np.concatenate([t.samples.x for t in turns])
    w = 1.6 * float(np.abs(x).max())
    y0, y1 = -0.4, float(y.max()) + 0.3
    corners = _oblique(np.array([-w, w, w, -w]), np.array([y0, y0, y1, y1]), a)
    snow(ax, corners.T)
    ax.plot(*np.append(corners, corners[:, :1], axis=1), color="k", linewidth=0.7)
    ax.plot(*_oblique(x, y, a), color=ski_class_colour("SL"), linewidth=1.0)
    corner = _oblique(np.array([w]), np.array([y0]), a)[:, 0]
    origin = corner + 0.25 * (_oblique(np.array([-w]), np.array([y0 + 0.5]), a)[:, 0] - corner)
    L = 0.5
    for v, text in (
        ((L, 0.0, 0.0), r"$\mathbf{i}$"),
        ((0.0, L, 0.0), r"$\mathbf{j}$"),
        ((0.0, 0.0, L), r"$\mathbf{k}$"),
    ):
        d = _oblique_vector(v, a)
        vector(ax, origin, d, text, text_at=1.25)
    vector(
        ax,
        _oblique(np.array([w]), np.array([0.35 * y1]), a)[:, 0] + (0.08, 0.0),
        _oblique_vector((0.0, 0.6, 0.0), a),
        "fall line",
        colour=GUIDE_COLOUR,
        text_at=0.5,
        offset=(0.1, 0.05),
        ha="left",
    )
    blank_axes(ax)
    return {"slope_deg": result.setup.parameters.slope_deg, "turns_drawn": len(turns)}


@styled
def figure1() -> PaperFigure:
    """figure1: the geometry of the slope: its vertical section and an oblique view.

    Left: the section along the fall line, the slope at α to the horizontal,
    the slope's unit vectors j (down the fall line) and k (normal), the
    vertical ``s = −sin α j + cos α k`` and ``g = −g s``.  Right: the slope as
    seen at an angle from above, with the first turns of the 15° run.
    """
    fig = Figure(figsize=(PAGE_WIDTH, 2.6), layout="constrained")
    left, right = fig.subplots(1, 2)
    data = {
        "section": _section_panel(left, SECTION_SLOPE_DEG),
        "view": _oblique_panel(right, _run()),
    }
    return PaperFigure("figure1", fig, data)


# --- figure 2 ------------------------------------------------------------------------------


@styled
def figure2(beta_deg: float = 60.0, dbeta_deg: float = 25.0) -> PaperFigure:
    """figure2: the unit velocity u, its variation du and the centripetal unit vector c.

    At the sample of the 15° run's second turn (a left turn) nearest ``beta_deg``
    and a later one ``dbeta_deg`` on: u and u + du (eq. m4) drawn from the same
    point, du between their tips, and c (eq. m9) towards the centre of
    curvature, at the turn's radius R from the trajectory.

    Returns
    -------
    PaperFigure
        ``data``: ``direction``, ``beta_deg`` of both samples, ``u``, ``c`` and
        ``du`` as (x, y), ``u_dot_c``, ``R`` [R_sc] and ``du_angle_to_c_deg``.
    """
    turn = _run().turns[1]
    s = turn.samples
    i, j = _sample_at(turn, beta_deg), _sample_at(turn, beta_deg + dbeta_deg)
    u, c = direction_vectors(float(s.beta[i]), turn.direction)
    u2, _c2 = direction_vectors(float(s.beta[j]), turn.direction)
    du = u2 - u
    radius = float(s.R[i])
    p = np.array([s.x[i], s.y[i]])
    centre = p + radius * c
    fig = Figure(figsize=(COLUMN_WIDTH, 2.9), layout="constrained")
    ax = fig.subplots()
    lo, hi = _sample_at(turn, beta_deg - 35.0), _sample_at(turn, beta_deg + dbeta_deg + 25.0)
    ax.plot(*plan(np.array([s.x[lo:hi], s.y[lo:hi]])), color="k", linewidth=1.0)
    L = 0.45 * radius
    P = plan(p)
    point(ax, P)
    tip_u = vector(
        ax,
        P,
        L * plan(u),
        r"$\mathbf{u}$",
        colour=U_COLOUR,
        text_at=0.6,
        offset=(-0.03, 0.0),
        ha="right",
    )
    tip_u2 = vector(
        ax,
        P,
        L * plan(u2),
        r"$\mathbf{u} + d\mathbf{u}$",
        colour=U_COLOUR,
        text_at=0.55,
        offset=(0.03, 0.0),
        ha="left",
    )
    vector(ax, tip_u, tip_u2 - tip_u, r"$d\mathbf{u}$", text_at=0.5, offset=(0.0, -0.03), va="top")
    vector(ax, P, 0.8 * L * plan(c), r"$\mathbf{c}$", text_at=1.15)
    C = plan(centre)
    guide(ax, [P, C])
    point(ax, C, "centre of curvature", offset=(0.0, -0.05 * radius))
    label(ax, (0.5 * (P + C) + (0.04 * radius, 0.0)), r"$R$", ha="left", va="center")
    right_angle(
        ax,
        P,
        math.degrees(math.atan2(*plan(u)[::-1])),
        math.degrees(math.atan2(*plan(c)[::-1])),
        0.05 * radius,
    )
    blank_axes(ax)
    angle = math.degrees(math.acos(float(np.dot(du, c)) / float(np.linalg.norm(du))))
    data = {
        "preset": SCHEMATIC_RUN,
        "turn": turn.index,
        "direction": turn.direction,
        "beta_deg": [float(s.beta_deg[i]), float(s.beta_deg[j])],
        "u": u.tolist(),
        "c": c.tolist(),
        "du": du.tolist(),
        "u_dot_c": float(np.dot(u, c)),
        "R": radius,
        "du_angle_to_c_deg": angle,
    }
    return PaperFigure("figure2", fig, data)


# --- figure 3 ------------------------------------------------------------------------------


def _vectors_panel(ax: Axes, turn: Turn) -> list[dict[str, Any]]:
    s = turn.samples
    _turn_line(ax, turn, color="0.55")
    scale = 0.22 * float(np.ptp(s.x))
    out = []
    for b in VECTOR_BETAS_DEG:
        i = _sample_at(turn, b)
        u, c = direction_vectors(float(s.beta[i]), turn.direction)
        P = plan(np.array([s.x[i], s.y[i]]))
        point(ax, P)
        vector(ax, P, scale * plan(u), r"$\mathbf{u}$", colour=U_COLOUR, text_at=1.3)
        vector(ax, P, scale * plan(c), r"$\mathbf{c}$", text_at=0.6, offset=0.3 * scale * plan(u))
        outside = -plan(c)
        label(
            ax,
            (P + 0.25 * scale * outside),
            rf"$\beta = {s.beta_deg[i]:.0f}^\circ$",
            ha="left" if outside[0] > 0 else "right",
            va="bottom" if outside[1] > 0.5 else "center",
        )
        out.append({"beta_deg": float(s.beta_deg[i]), "u": u.tolist(), "c": c.tolist()})
    ax.set_title(f"{turn.direction} turn")
    blank_axes(ax)
    return out


@styled
def figure3() -> PaperFigure:
    """figure3: the centripetal unit vector c for left and right turns.

    A right turn (the 15° run's third) and a left turn (its second), with u and
    c (eqs. m4, m9) at β = 30°, 90° and 150°: c points to the inside of the
    turn, to the skier's right in a right turn.

    Returns
    -------
    PaperFigure
        ``data[direction]``: the ``beta_deg``, ``u`` and ``c`` of each point.
    """
    result = _run()
    fig = Figure(figsize=(0.8 * PAGE_WIDTH, 3.0), layout="constrained")
    left, right = fig.subplots(1, 2)
    data: dict[str, Any] = {}
    for ax, turn in ((left, result.turns[1]), (right, result.turns[2])):
        data[turn.direction] = _vectors_panel(ax, turn)
    _x0, x1 = left.get_xlim()
    y0, _y1 = left.get_ylim()
    _axes_glyph(left, (x1, y0 + 0.2), 0.1)
    return PaperFigure("figure3", fig, data)


# --- figure 4 ------------------------------------------------------------------------------


@styled
def figure4() -> PaperFigure:
    """figure4: the Upper-C (0 < β < 90°) and Lower-C (90° < β < 180°) sections of right
    and left turns, on three turns of the 15° run.

    Returns
    -------
    PaperFigure
        ``data["turns"]``: per turn its ``direction`` and the β ranges [deg]
        of its ``upper_c`` and ``lower_c`` sections.
    """
    result = _run()
    turns = result.turns[1:4]
    fig = Figure(figsize=(COLUMN_WIDTH, 4.2), layout="constrained")
    ax = fig.subplots()
    colour = ski_class_colour("SL")
    info = []
    for turn in turns:
        s = turn.samples
        upper = s.beta_deg <= 90.0
        lower = s.beta_deg >= 90.0
        ax.plot(
            *plan(np.array([s.x[upper], s.y[upper]])), color=colour, linewidth=0.9, linestyle="--"
        )
        ax.plot(*plan(np.array([s.x[lower], s.y[lower]])), color=colour, linewidth=2.0)
        k = _sample_at(turn, 90.0)
        P = plan(np.array([s.x[k], s.y[k]]))
        point(ax, P)
        for b_deg, text in (
            (45.0, "Upper-C"),
            (135.0, "Lower-C"),
            (90.0, f"{turn.direction} turn"),
        ):
            m = _sample_at(turn, b_deg)
            _u, c = direction_vectors(float(s.beta[m]), turn.direction)
            out = -plan(c)  # the outside of the turn, on the page
            Q = plan(np.array([s.x[m], s.y[m]])) + (0.14 if b_deg == 90.0 else 0.05) * out
            label(
                ax,
                Q,
                text,
                ha="left" if out[0] > 0 else "right",
                va="center",
                color="0.3" if b_deg == 90.0 else "k",
            )
        info.append(
            {
                "index": turn.index,
                "direction": turn.direction,
                "upper_c": [float(s.beta_deg[upper].min()), float(s.beta_deg[upper].max())],
                "lower_c": [float(s.beta_deg[lower].min()), float(s.beta_deg[lower].max())],
            }
        )
    x0, x1 = ax.get_xlim()
    y_top = ax.get_ylim()[1]
    vector(
        ax,
        (x1 + 0.1, y_top - 0.1),
        (0.0, -0.6),
        "fall line",
        colour=GUIDE_COLOUR,
        text_at=0.5,
        offset=(0.05, 0.0),
        ha="left",
        rotation=-90,
    )
    ax.text(x0, y_top, r"dots: $\beta = 90^\circ$", ha="left", va="top")
    blank_axes(ax)
    return PaperFigure("figure4", fig, {"preset": SCHEMATIC_RUN, "turns": info})
