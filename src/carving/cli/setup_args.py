"""Options that describe a run, shared by ``carving run`` and ``carving cycle``."""

from __future__ import annotations

import argparse
import math

from carving.analysis.inclination_limits import (
    Snow,
    ski_bending_limit,
    snow_preset,
    snow_shear_constant,
)
from carving.cli.common import (
    UsageError,
    add_skier_options,
    add_slope_options,
    build_parameters,
    build_skier,
    check_preset_name,
    is_skier_preset,
)
from carving.model.balance import BalanceLaw, RootPolicy, inside_ski_loading
from carving.model.errors import check_range
from carving.model.limits import Limits
from carving.model.parameters import KMH_PER_MS
from carving.model.presets import DEFAULT_RUN, RUN_PRESETS, run_preset, skier_preset
from carving.model.setup import RunSetup, SolverOptions
from carving.model.transitions import Transition


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The preset, slope, skier, run, balance and limit options."""
    runs = ", ".join(RUN_PRESETS)
    p.add_argument(
        "--preset",
        metavar="NAME",
        help=f"start from a paper run ({runs}) or a skier+ski set (SL, GS, DH) "
        f"(default: {DEFAULT_RUN}); other options override it",
    )
    add_slope_options(p, "15")
    add_skier_options(p)
    r = p.add_argument_group("the run")
    v = r.add_mutually_exclusive_group()
    v.add_argument("--v0", metavar="X", help="initial speed v_ini [V_sc] (> 0)")
    v.add_argument("--v0-kmh", metavar="X", help="initial speed v_ini [km/h] (> 0)")
    r.add_argument(
        "--beta0",
        metavar="DEG",
        help="initial traverse angle β_ini in (0, 180) (default: 54)",
    )
    r.add_argument(
        "--beta-end",
        metavar="DEG",
        help="traverse angle β_fin at which each turn ends (default: 162); "
        "in (β_ini, 180) for linked turns, up to β_ini + 360 for one turn",
    )
    r.add_argument("--turns", metavar="N", help="number of turns, 1 to 10000 (default: 20)")
    r.add_argument(
        "--steering",
        metavar="DEG",
        help="steering angle Δβ of the transitions, in [0, 90) (default: 0, ideal)",
    )
    r.add_argument(
        "--eta",
        metavar="X",
        help="angulation ratio η = tan Ψ / tan Φ >= 1 (eq. ang-1; default: 1)",
    )
    r.add_argument(
        "--angulation-offset",
        metavar="DEG",
        help="angulation offset Θ(0) in [0, 90): tan Ψ = tan Θ(0) + tan Φ (eq. ang-2)",
    )
    r.add_argument(
        "--inside-load",
        metavar="A",
        help="fraction of the load on the inside ski, in [0, 1] (appendix LIS)",
    )
    r.add_argument(
        "--stance-width",
        metavar="M",
        help="distance between the skis' inside edges [m] (default: 0.25)",
    )
    r.add_argument(
        "--edge-to-cm",
        metavar="M",
        help="distance from the outside ski's edge to the CM [m] (default: 1.0)",
    )
    r.add_argument(
        "--root",
        choices=[p.value for p in RootPolicy],
        help="root policy below the lower speed limit (default: physical; the paper's "
        "35-degree and steered runs need squared)",
    )
    lim = p.add_argument_group("limits (a turn ends when one is reached)")
    lim.add_argument("--max-inclination", metavar="DEG", help="largest inclination |Φ| in (0, 90)")
    lim.add_argument("--max-g", metavar="X", help="largest g-force (> 0)")
    lim.add_argument(
        "--min-radius",
        metavar="X",
        help="smallest turn radius R in (0, 1) [R_sc] (ski bending)",
    )
    lim.add_argument(
        "--ski-bending",
        action="store_true",
        help="end a turn when R falls to the ski length (--ski-length; appendix RBS)",
    )
    lim.add_argument(
        "--snow",
        metavar="NAME",
        help="end a turn when the snow shears (eq. Phi-cond): race-track or sledge",
    )
    lim.add_argument(
        "--critical-shear",
        metavar="N/MM2",
        help="snow critical shear stress S_c, with --hardness, instead of --snow",
    )
    lim.add_argument("--hardness", metavar="N/MM3", help="snow hardness H")


def build_setup(args: argparse.Namespace) -> tuple[RunSetup, SolverOptions]:
    """The run and solver options the options describe (validated; raises on bad input)."""
    check_preset_name(args.preset)
    if args.preset is not None and not is_skier_preset(args.preset):
        base = run_preset(args.preset)
        base_skier = base.skier
    else:
        base = run_preset(DEFAULT_RUN)
        base_skier = skier_preset(args.preset) if args.preset is not None else base.skier
    skier = build_skier(args, base_skier)
    params = build_parameters(args, base.parameters, skier)

    if args.v0_kmh is not None:
        kmh = check_range("--v0-kmh", args.v0_kmh, 0.0, low_open=True, unit="km/h")
        if skier is None:
            raise UsageError("--v0-kmh", "needs the dimensional scales; with --K 0 give --v0")
        v0 = kmh / KMH_PER_MS / skier.scales(params.slope_deg).carving_speed
    else:
        v0 = base.initial_speed if args.v0 is None else args.v0

    balance = base.balance
    if any(x is not None for x in (args.eta, args.angulation_offset, args.inside_load)):
        eta = balance.eta if args.eta is None else args.eta
        offset = balance.offset
        if args.angulation_offset is not None:
            deg = check_range(
                "angulation_offset_deg",
                args.angulation_offset,
                0.0,
                90.0,
                high_open=True,
                unit="deg",
            )
            offset = math.tan(math.radians(deg))
        load = balance.load
        if args.inside_load is not None:
            options = {
                k: v
                for k, v in (("stance_width", args.stance_width), ("edge_to_cm", args.edge_to_cm))
                if v is not None
            }
            load = inside_ski_loading(args.inside_load, **options).load
        elif args.stance_width is not None or args.edge_to_cm is not None:
            raise UsageError("--inside-load", "is needed with --stance-width/--edge-to-cm")
        balance = BalanceLaw(eta, offset, load)

    limits = base.limits
    snow = _snow(args)
    bend = args.ski_bending
    if (
        bend
        or snow is not None
        or any(x is not None for x in (args.max_inclination, args.max_g, args.min_radius))
    ):
        if skier is None and (bend or snow is not None):
            raise UsageError("--ski-bending/--snow", "need the skier's dimensions; not with --K 0")
        min_radius = limits.min_radius if args.min_radius is None else args.min_radius
        if bend:
            assert skier is not None
            if args.min_radius is not None:
                raise UsageError("--ski-bending", "cannot be combined with --min-radius")
            min_radius = ski_bending_limit(skier.ski_length, skier.sidecut_radius).min_radius
            if not min_radius < 1.0:
                raise UsageError(
                    "--ski-bending",
                    f"needs a ski shorter than R_sc, got l_ski = "
                    f"{skier.ski_length:g} m and R_sc = {skier.sidecut_radius:g} m",
                )
        shear = limits.snow_shear
        if snow is not None:
            assert skier is not None
            shear = snow_shear_constant(
                snow, skier.mass, skier.ski_length, params.slope_deg, skier.gravity
            )
        limits = Limits(
            max_inclination_deg=limits.max_inclination_deg
            if args.max_inclination is None
            else args.max_inclination,
            max_g_force=limits.max_g_force if args.max_g is None else args.max_g,
            min_radius=min_radius,
            snow_shear=shear,
        )
    setup = RunSetup(
        parameters=params,
        initial_traverse_deg=base.initial_traverse_deg if args.beta0 is None else args.beta0,
        initial_speed=v0,
        turn_end_deg=base.turn_end_deg if args.beta_end is None else args.beta_end,
        turns=base.turns if args.turns is None else args.turns,
        transition=base.transition if args.steering is None else Transition(args.steering),
        balance=balance,
        root_policy=base.root_policy if args.root is None else RootPolicy.parse(args.root),
        limits=limits,
        skier=skier,
        name=base.name if _unchanged(args) else "custom",
    )
    solver = SolverOptions(
        rtol=SolverOptions.rtol if args.rtol is None else args.rtol,
        samples_per_turn=SolverOptions.samples_per_turn if args.samples is None else args.samples,
    )
    return setup, solver


def _unchanged(args: argparse.Namespace) -> bool:
    keys = (
        "slope",
        "mu",
        "K",
        "sidecut_radius",
        "drag_length",
        "mass",
        "drag_area",
        "air_density",
        "g",
        "ski_length",
        "v0",
        "v0_kmh",
        "beta0",
        "beta_end",
        "turns",
        "steering",
        "eta",
        "angulation_offset",
        "root",
        "max_inclination",
        "max_g",
        "min_radius",
        "inside_load",
        "stance_width",
        "edge_to_cm",
        "snow",
        "critical_shear",
        "hardness",
    )
    unchanged = all(getattr(args, k) is None for k in keys) and not args.ski_bending
    return unchanged and not is_skier_preset(args.preset)


def _snow(args: argparse.Namespace) -> Snow | None:
    """The snow of ``--snow`` or ``--critical-shear``/``--hardness``, or None."""
    if args.critical_shear is not None or args.hardness is not None:
        if args.snow is not None:
            raise UsageError("--snow", "cannot be combined with --critical-shear/--hardness")
        if args.critical_shear is None or args.hardness is None:
            raise UsageError("--critical-shear", "and --hardness must be given together")
        return Snow(args.critical_shear, args.hardness)
    if args.snow is None:
        return None
    return snow_preset(args.snow)
