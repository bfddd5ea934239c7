"""The Python API's parameter names and the options of the front ends that set them.

The model's errors (:class:`carving.model.errors.ParameterError`) name the parameter as
the Python API does (``initial_speed``).  A front end names it as its user set it: the
web page and run specifications by the option's name (``v0``,
:data:`carving.model.spec_options.OPTIONS`), the command line by its flag (``--v0``,
the option's own flag; the command line adds the flags of its other commands' options).
This module is the one table of the names, so that every front end renames the same.
"""

from __future__ import annotations

from collections.abc import Mapping

#: API parameter names and the run-specification option that sets each one (the
#: option's name in :data:`carving.model.spec_options.OPTIONS`, as in a URL or TOML file).
SPEC_OPTION_OF: Mapping[str, str] = {
    "preset": "preset",
    "slope_deg": "slope",
    "friction": "mu",
    "sidecut_parameter": "K",
    "sidecut_radius": "sidecut_radius",
    "drag_length": "drag_length",
    "mass": "mass",
    "drag_area": "drag_area",
    "air_density": "air_density",
    "gravity": "g",
    "ski_length": "ski_length",
    "terrain": "terrain",
    "flight": "flight",
    "initial_speed": "v0",
    "initial_traverse_deg": "beta0",
    "turn_end_deg": "beta_end",
    "turns": "turns",
    "steering_deg": "steering",
    "lateral_resistance": "lateral_resistance",
    "eta": "eta",
    "angulation_offset": "angulation_offset",
    "angulation_offset_deg": "angulation_offset",
    "fraction": "inside_load",
    "inside_ski_load": "inside_load",
    "stance_width": "stance_width",
    "edge_to_cm": "edge_to_cm",
    "root_policy": "root",
    "max_inclination_deg": "max_inclination",
    "max_g_force": "max_g",
    # the g-force limit of the analyses (speed limits, critical slopes)
    "g": "max_g",
    "min_radius": "min_radius",
    "critical_shear_stress": "critical_shear",
    "hardness": "hardness",
    "snow": "snow",
    "rtol": "rtol",
    "samples_per_turn": "samples",
}


def spec_option_of(parameter: str) -> str:
    """The run option that sets the API ``parameter`` (``initial_speed`` -> ``v0``); the
    name itself when no run option sets it."""
    return SPEC_OPTION_OF.get(parameter, parameter)


__all__ = ["SPEC_OPTION_OF", "spec_option_of"]
