"""Shared pieces of the command line: the parser, error reporting, skier and slope options.

Errors in what the user typed end the program with one line on standard error
and exit code 2, before anything is computed or written.  The messages are the
Python API's, with the API's parameter names replaced by the option names.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import NoReturn

from carving.io.files import OutputError, check_output_path
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import DEFAULT_AIR_DENSITY, ModelParameters, SkierSki
from carving.model.presets import SKIER_PRESETS, preset_names

#: Exit code for bad input.
EXIT_USAGE = 2

#: API parameter names and the options that set them.
OPTION_NAMES = {
    "slope_deg": "--slope",
    "friction": "--mu",
    "sidecut_parameter": "--K",
    "sidecut_radius": "--sidecut-radius",
    "drag_length": "--drag-length",
    "mass": "--mass",
    "drag_area": "--drag-area",
    "air_density": "--air-density",
    "gravity": "--g",
    "ski_length": "--ski-length",
    "initial_speed": "--v0",
    "initial_traverse_deg": "--beta0",
    "turn_end_deg": "--beta-end",
    "turns": "--turns",
    "steering_deg": "--steering",
    "eta": "--eta",
    "angulation_offset": "--angulation-offset",
    "angulation_offset_deg": "--angulation-offset",
    "root_policy": "--root",
    "max_inclination_deg": "--max-inclination",
    "max_g_force": "--max-g",
    "min_radius": "--min-radius",
    "snow_shear": "--snow-shear",
    "preset": "--preset",
    "rtol": "--rtol",
    "atol": "--atol",
    "samples_per_turn": "--samples",
    "fraction": "--inside-load",
    "stance_width": "--stance-width",
    "edge_to_cm": "--edge-to-cm",
    "snow": "--snow",
    "critical_shear_stress": "--critical-shear",
    "hardness": "--hardness",
    "speed": "--speed",
    "a": "--a",
    "b": "--b",
    "g": "--max-g",
    "traverse_deg": "--beta",
    "critical_inclination_deg": "--phi-c",
    "tolerance": "--tolerance",
}


class UsageError(Exception):
    """Bad input found by the command line itself (option combinations)."""

    def __init__(self, option: str, requirement: str) -> None:
        super().__init__(f"{option} {requirement}")
        self.option = option
        self.requirement = requirement


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line with exit code 2.

    Numeric options are parsed as text and converted by the model's own
    validators, whose messages give the valid range (argparse's "invalid float
    value" would not).
    """

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def option_message(err: ParameterError | OutputError | UsageError) -> str:
    """The error's message with the API parameter named by its option."""
    if isinstance(err, UsageError):
        return str(err)
    name = err.parameter
    return f"{OPTION_NAMES.get(name, name)} {err.requirement}"


def fail(prog: str, message: str) -> int:
    """Print a one-line error for ``prog`` and return the usage exit code."""
    sys.stderr.write(f"{prog}: error: {message}\n")
    return EXIT_USAGE


def add_slope_options(p: argparse.ArgumentParser, slope_default: str = "the preset's") -> None:
    """Options for the slope and the snow friction."""
    g = p.add_argument_group("slope and snow")
    g.add_argument(
        "--slope",
        metavar="DEG",
        help=f"slope angle α in degrees, in (0, 90) (default: {slope_default})",
    )
    g.add_argument(
        "--mu",
        metavar="X",
        help="coefficient of dynamic friction μ, >= 0 (default: 0.04)",
    )


def add_skier_options(p: argparse.ArgumentParser) -> None:
    """Options for the skier and skis (K and the dimensional scales)."""
    g = p.add_argument_group(
        "skier and skis",
        "K = R_sc / L_g sets the dimensionless run; R_sc and L_g = 2m/(C_d A rho) set the scales. "
        "Give --K alone (L_g of the preset, 400 m by default), or --sidecut-radius with "
        "--drag-length or with --mass/--drag-area/--air-density.",
    )
    g.add_argument("--K", metavar="X", help="dynamic sidecut parameter K = R_sc/L_g")
    g.add_argument("--sidecut-radius", metavar="M", help="ski sidecut radius R_sc [m]")
    g.add_argument(
        "--drag-length",
        metavar="M",
        help="aerodynamic length L_g = m/κ [m] (default: 400, the paper's)",
    )
    g.add_argument("--mass", metavar="KG", help="skier mass m [kg] (default: 70)")
    g.add_argument(
        "--drag-area",
        metavar="M2",
        help="drag area C_d·A [m²]; with --mass and --air-density gives L_g",
    )
    g.add_argument("--air-density", metavar="KG/M3", help="air density ρ [kg/m³] (default: 1.2)")
    g.add_argument("--ski-length", metavar="M", help="ski length l_ski [m]")
    g.add_argument("--g", metavar="M/S2", help="gravitational acceleration [m/s²] (default: 9.81)")


def check_preset_name(name: str | None) -> None:
    """Raise if ``name`` is not a preset."""
    if name is None:
        return
    if name.lower() not in {n.lower() for n in preset_names()}:
        raise ParameterError("preset", f"must be one of {', '.join(preset_names())}, got {name!r}")


def is_skier_preset(name: str | None) -> bool:
    """True when ``name`` names a skier+ski set (SL, GS, DH)."""
    return name is not None and name.lower() in {n.lower() for n in SKIER_PRESETS}


def build_skier(args: argparse.Namespace, base: SkierSki | None) -> SkierSki | None:
    """The skier from the options on top of ``base``; None for a run without drag (K = 0)."""
    base = base or SKIER_PRESETS["SL"]()
    R = args.sidecut_radius
    L = args.drag_length
    K = args.K
    mass = (
        base.mass
        if args.mass is None
        else check_range("mass", args.mass, 0.0, low_open=True, unit="kg")
    )
    if args.drag_area is not None or args.air_density is not None:
        if L is not None:
            raise UsageError(
                "--drag-length",
                "cannot be combined with --drag-area/--air-density "
                "(they determine L_g = 2m/(C_d A rho))",
            )
        if args.drag_area is None:
            raise UsageError("--drag-area", "is needed with --air-density to compute L_g")
        rho = DEFAULT_AIR_DENSITY if args.air_density is None else args.air_density
        L = SkierSki.from_drag(base.sidecut_radius, mass, args.drag_area, rho).drag_length
    if K is not None:
        K = check_range("sidecut_parameter", K, 0.0)
        if K == 0.0:
            if R is not None or L is not None:
                raise UsageError(
                    "--K",
                    "= 0 (no drag) cannot be combined with dimensional "
                    "options: L_g = R_sc/K would be infinite",
                )
            return None
        if R is not None and L is not None:
            R = check_range("sidecut_radius", R, 0.0, low_open=True, unit="m")
            L = check_range("drag_length", L, 0.0, low_open=True, unit="m")
            if not math.isclose(R / L, K, rel_tol=1e-9):
                raise UsageError(
                    "--K",
                    f"must equal R_sc/L_g = {R / L:.6g} when --sidecut-radius "
                    f"and L_g are also given, got {K:g}",
                )
        elif R is not None:
            R = check_range("sidecut_radius", R, 0.0, low_open=True, unit="m")
            L = R / K
        else:
            L = base.drag_length if L is None else L
            L = check_range("drag_length", L, 0.0, low_open=True, unit="m")
            R = K * L
    R = base.sidecut_radius if R is None else R
    L = base.drag_length if L is None else L
    changed = (R, L, mass) != (base.sidecut_radius, base.drag_length, base.mass) or any(
        v is not None for v in (args.ski_length, args.g)
    )
    return SkierSki(
        sidecut_radius=R,
        drag_length=L,
        mass=mass,
        ski_length=base.ski_length if args.ski_length is None else args.ski_length,
        gravity=base.gravity if args.g is None else args.g,
        name="custom" if changed else base.name,
        citation="" if changed else base.citation,
    )


def build_parameters(
    args: argparse.Namespace, base: ModelParameters, skier: SkierSki | None
) -> ModelParameters:
    """α, μ and K from the options on top of ``base``, K from the skier."""
    slope = base.slope_deg if args.slope is None else args.slope
    mu = base.friction if args.mu is None else args.mu
    K = 0.0 if skier is None else skier.sidecut_parameter
    return ModelParameters(slope, mu, K)


def check_outputs(args: argparse.Namespace, spec: dict[str, tuple[str, ...]]) -> None:
    """Validate every output path option before any work (``spec``: dest -> suffixes)."""
    for dest, suffixes in spec.items():
        value = getattr(args, dest, None)
        if value is None or (value == "-" and dest in ("json", "csv")):
            continue  # json and csv may go to standard output; a file is needed otherwise
        check_output_path("--" + dest.replace("_", "-"), value, suffixes)
