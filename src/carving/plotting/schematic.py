"""Drawing primitives of the schematics: vectors, angle arcs, snow, a skier in the frontal plane.

The schematic figures (:mod:`carving.figures.schematics_slope`,
:mod:`~carving.figures.schematics_balance`, :mod:`~carving.figures.schematics_ski`)
are built from these few functions, so that every vector, angle and surface
looks the same in all of them.  Coordinates are the axes' data coordinates
(equal aspect, no frame); angles are in degrees, counter-clockwise from the
positive horizontal of the drawing.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Arc, Circle, FancyArrowPatch, Polygon

from carving.plotting.palette import GUIDE_COLOUR

Point = tuple[float, float] | np.ndarray

#: Colour of the snow (fill below a surface).
SNOW_COLOUR = "#DCE9F5"
#: Colour of skis in the schematics.
SKI_COLOUR = "0.25"
#: Colour of forces (vectors of force rather than of direction).
FORCE_COLOUR = "#D55E00"


def blank_axes(ax: Axes) -> None:
    """Equal aspect and no frame, ticks or labels: a drawing, not a plot (the axes shrink
    to the drawing, so that a tight bounding box leaves no empty margin)."""
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()


def unit(angle_deg: float) -> np.ndarray:
    """The unit vector at ``angle_deg`` [deg] from the drawing's horizontal."""
    a = np.radians(angle_deg)
    return np.array([np.cos(a), np.sin(a)])


def vector(
    ax: Axes,
    tail: Point,
    delta: Point,
    text: str | None = None,
    *,
    colour: str = "k",
    width: float = 1.0,
    text_at: float = 1.0,
    offset: Point = (0.0, 0.0),
    ha: str = "center",
    va: str = "center",
    style: str = "-|>",
    linestyle: str = "-",
    rotation: float = 0.0,
) -> np.ndarray:
    """An arrow from ``tail`` by ``delta``, labelled ``text`` at ``text_at`` of its length
    (plus ``offset``); returns the head."""
    t = np.asarray(tail, dtype=float)
    head = t + np.asarray(delta, dtype=float)
    ax.add_patch(
        FancyArrowPatch(
            tuple(t),
            tuple(head),
            arrowstyle=style,
            mutation_scale=7.0,
            color=colour,
            linewidth=width,
            linestyle=linestyle,
            shrinkA=0.0,
            shrinkB=0.0,
            zorder=4,
        )
    )
    if text:
        at = t + text_at * np.asarray(delta, dtype=float) + np.asarray(offset, dtype=float)
        ax.text(at[0], at[1], text, color=colour, ha=ha, va=va, rotation=rotation, zorder=5)
    return head


def angle_arc(
    ax: Axes,
    centre: Point,
    radius: float,
    start_deg: float,
    end_deg: float,
    text: str | None = None,
    *,
    text_radius: float = 1.35,
    colour: str = "k",
) -> None:
    """An arc marking the angle from ``start_deg`` to ``end_deg`` at ``centre``, labelled
    ``text`` at ``text_radius`` times the radius on the bisector."""
    lo, hi = sorted((start_deg, end_deg))
    c = np.asarray(centre, dtype=float)
    ax.add_patch(
        Arc(tuple(c), 2 * radius, 2 * radius, theta1=lo, theta2=hi, color=colour, linewidth=0.7)
    )
    if text:
        at = c + text_radius * radius * unit(0.5 * (lo + hi))
        ax.text(at[0], at[1], text, color=colour, ha="center", va="center")


def right_angle(ax: Axes, corner: Point, a_deg: float, b_deg: float, size: float) -> None:
    """The small square marking a right angle at ``corner`` between directions a and b."""
    c = np.asarray(corner, dtype=float)
    p, q = size * unit(a_deg), size * unit(b_deg)
    ax.plot(*np.array([c + p, c + p + q, c + q]).T, color="k", linewidth=0.6)


def guide(ax: Axes, points: Sequence[Point], *, linestyle: str = "--") -> None:
    """A thin construction line through ``points``."""
    xy = np.asarray(points, dtype=float)
    ax.plot(xy[:, 0], xy[:, 1], color=GUIDE_COLOUR, linewidth=0.6, linestyle=linestyle, zorder=1)


def snow(ax: Axes, outline: Sequence[Point] | np.ndarray) -> None:
    """Snow: the polygon ``outline`` filled, its upper boundary drawn."""
    xy = np.asarray(outline, dtype=float)
    ax.add_patch(Polygon(xy, closed=True, facecolor=SNOW_COLOUR, edgecolor="none", zorder=0))


def ski_section(
    ax: Axes, edge: Point, base_deg: float, width: float, thickness: float, *, filled: bool = True
) -> None:
    """A ski's cross-section: a thin rectangle whose base runs from its ``edge`` at
    ``base_deg`` for ``width``, ``thickness`` thick on the side the base faces away from
    (an outline only, unless ``filled``)."""
    e = np.asarray(edge, dtype=float)
    along, up = width * unit(base_deg), thickness * unit(base_deg + 90.0)
    corners = np.array([e, e + along, e + along + up, e + up])
    face = SKI_COLOUR if filled else "none"
    ax.add_patch(Polygon(corners, closed=True, facecolor=face, edgecolor="k", lw=0.6))


def stick_skier(
    ax: Axes,
    joints: Sequence[Point],
    *,
    head_radius: float,
    inside_leg: Sequence[Point] | None = None,
    colour: str = "k",
) -> None:
    """A skier in the frontal plane as a stick figure: ``joints`` are the ankle, knee,
    hip and shoulder of the outside leg and the torso, the head sits above the
    shoulder; ``inside_leg`` (ankle, knee, hip) is drawn lighter."""
    j = np.asarray(joints, dtype=float)
    ax.plot(j[:, 0], j[:, 1], color=colour, linewidth=2.2, solid_capstyle="round", zorder=3)
    top = j[-1] + head_radius * 1.25 * (j[-1] - j[-2]) / np.linalg.norm(j[-1] - j[-2])
    ax.add_patch(Circle(tuple(top), head_radius, facecolor="white", edgecolor=colour, lw=1.4))
    if inside_leg is not None:
        leg = np.asarray(inside_leg, dtype=float)
        ax.plot(leg[:, 0], leg[:, 1], color="0.75", linewidth=2.0, solid_capstyle="round")


def point(ax: Axes, at: Point, text: str | None = None, offset: Point = (0.0, 0.0)) -> None:
    """A dot at ``at``, labelled ``text`` beside it (``offset`` in data units)."""
    p = np.asarray(at, dtype=float)
    ax.plot(p[0], p[1], "o", color="k", markersize=3.0, zorder=6)
    if text:
        q = p + np.asarray(offset, dtype=float)
        ax.text(q[0], q[1], text, ha="center", va="center", zorder=6)


def label(ax: Axes, at: Point, text: str, **kwargs: object) -> None:
    """Text at the point ``at`` (keywords as for ``Axes.text``: ``ha``, ``va``, ``color``, ...)."""
    ax.text(float(at[0]), float(at[1]), text, **kwargs)  # type: ignore[arg-type]
