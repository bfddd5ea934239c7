"""One colour per ski class, and the marks every figure shares.

The ski classes of the paper (SL, GS, DH: sidecut radii 13, 30 and 50 m,
sec. "sidecut-effect") keep the same colour in every figure of the package:
the trajectories, the turn panels (a light-to-dark ramp of the class's colour,
one shade per turn) and the critical-gradient plot.  The colours are from the
Okabe & Ito palette, told apart by readers with colour-vision deficiency and
in greyscale print (they differ in lightness too).
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LinearSegmentedColormap, to_rgb

#: Colour of each ski class (Okabe & Ito: blue, bluish green, vermillion).
SKI_CLASS_COLOURS: dict[str, str] = {"SL": "#0072B2", "GS": "#009E73", "DH": "#D55E00"}
#: Colour of a run whose skis are none of the paper's classes.
OTHER_SKI_COLOUR = "#000000"
#: Line style of each ski class, as in the captions of fig-tr-comb and fig-comb.
SKI_CLASS_STYLES: dict[str, str] = {"SL": "-", "GS": "--", "DH": "-."}
#: Colour of the band marking where the skier is counter-inclined (Φ < 0).
COUNTER_INCLINED_COLOUR = "#CC79A7"
#: Colour of where a run lost balance or stopped (× marks and their notes).
RUN_END_COLOUR = "#000000"
#: Colour of construction lines in the schematics (axes, arcs, guides).
GUIDE_COLOUR = "0.45"
#: Colour of a measured track overlaid on the web explorer's runs (Okabe & Ito orange:
#: none of the ski classes' colours, nor the black of other skis and run ends).
TRACK_OVERLAY_COLOUR = "#E69F00"
#: Colour of the skidded phases of finite transitions on a trajectory (Okabe & Ito
#: reddish purple is the counter-inclined band's; sky blue is free).
SKID_PHASE_COLOUR = "#56B4E9"
#: Colour of the ground of a terrain profile (docs/terrain.md).
TERRAIN_COLOUR = "0.6"
#: Colour of a take-off, its flight and its landing: the skidded phases' sky blue (the
#: parts of a run off the carving edge; a run over a terrain has no skidded phase).
FLIGHT_COLOUR = SKID_PHASE_COLOUR


def ski_class_colour(ski_class: str | None) -> str:
    """The colour of the ski class ``"SL"``, ``"GS"`` or ``"DH"`` (black for any other)."""
    return SKI_CLASS_COLOURS.get(ski_class or "", OTHER_SKI_COLOUR)


def ski_class_style(ski_class: str | None) -> str:
    """The line style of a ski class (solid for SL and any other class)."""
    return SKI_CLASS_STYLES.get(ski_class or "", "-")


def turn_shades(n: int, ski_class: str | None = None) -> list[tuple[float, float, float]]:
    """``n`` shades of the ski class's colour, the first turn darkest and the last lightest."""
    base = np.array(to_rgb(ski_class_colour(ski_class)))
    dark = 0.45 * base
    light = base + 0.6 * (1.0 - base)
    cmap = LinearSegmentedColormap.from_list("turns", [tuple(dark), tuple(base), tuple(light)])
    return [tuple(cmap(x)[:3]) for x in np.linspace(0.0, 1.0, max(n, 1))]
