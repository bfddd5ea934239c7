"""``carving run``: simulate a run, print a summary, write files and plots."""

from __future__ import annotations

import argparse
import math
import sys

from carving.cli.common import (
    UsageError,
    add_skier_options,
    add_slope_options,
    build_parameters,
    build_skier,
    check_outputs,
    check_preset_name,
    is_skier_preset,
)
from carving.io.files import parquet_available, write_run_csv, write_run_json, write_run_parquet
from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import ParameterError, check_range
from carving.model.limits import Limits
from carving.model.parameters import KMH_PER_MS
from carving.model.presets import DEFAULT_RUN, RUN_PRESETS, run_preset, skier_preset
from carving.model.results import RunResult
from carving.model.setup import RunSetup, SolverOptions
from carving.model.simulate import simulate_run
from carving.model.transitions import Transition

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")

DESCRIPTION = """Simulate a run of linked carving turns (or one turn) and report it.

Without options this runs the paper's 15-degree slalom run (Komissarov 2018,
sec. "Moderately steep slope"): alpha = 15 deg, mu = 0.04, K = 0.0325
(R_sc = 13 m, L_g = 400 m), beta_ini = 54 deg, v_ini = 0.57 V_sc,
beta_fin = 162 deg, 20 turns, and prints a table of the turns.
Speeds are in units of V_sc = sqrt(g R_sc cos alpha), lengths of R_sc,
times of T_sc = R_sc/V_sc; angles on the command line are in degrees."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving run``."""
    runs = ", ".join(RUN_PRESETS)
    p = sub.add_parser(
        "run",
        help="simulate a run and report it",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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
    v.add_argument("--v0", type=float, metavar="X", help="initial speed v_ini [V_sc] (> 0)")
    v.add_argument("--v0-kmh", type=float, metavar="X", help="initial speed v_ini [km/h] (> 0)")
    r.add_argument(
        "--beta0",
        type=float,
        metavar="DEG",
        help="initial traverse angle β_ini in (0, 180) (default: 54)",
    )
    r.add_argument(
        "--beta-end",
        type=float,
        metavar="DEG",
        help="traverse angle β_fin at which each turn ends (default: 162); "
        "in (β_ini, 180) for linked turns, up to β_ini + 360 for one turn",
    )
    r.add_argument(
        "--turns", type=int, metavar="N", help="number of turns, 1 to 10000 (default: 20)"
    )
    r.add_argument(
        "--steering",
        type=float,
        metavar="DEG",
        help="steering angle Δβ of the transitions, in [0, 90) (default: 0, ideal)",
    )
    r.add_argument(
        "--eta",
        type=float,
        metavar="X",
        help="angulation ratio η = tan Ψ / tan Φ >= 1 (eq. ang-1; default: 1)",
    )
    r.add_argument(
        "--angulation-offset",
        type=float,
        metavar="DEG",
        help="angulation offset Θ(0) in [0, 90): tan Ψ = tan Θ(0) + tan Φ (eq. ang-2)",
    )
    r.add_argument(
        "--root",
        choices=[p.value for p in RootPolicy],
        help="root policy below the lower speed limit (default: physical; the paper's "
        "35-degree and steered runs need squared)",
    )
    lim = p.add_argument_group("limits (a turn ends when one is reached)")
    lim.add_argument(
        "--max-inclination", type=float, metavar="DEG", help="largest inclination |Φ| in (0, 90)"
    )
    lim.add_argument("--max-g", type=float, metavar="X", help="largest g-force (> 0)")
    lim.add_argument(
        "--min-radius",
        type=float,
        metavar="X",
        help="smallest turn radius R in (0, 1) [R_sc] (ski bending)",
    )
    out = p.add_argument_group("output")
    out.add_argument("--json", metavar="FILE", help="write the run as JSON ('-': standard output)")
    out.add_argument(
        "--csv", metavar="FILE", help="write every sample as CSV ('-': standard output)"
    )
    out.add_argument(
        "--parquet", metavar="FILE", help="write every sample as Parquet (needs pyarrow)"
    )
    out.add_argument(
        "--plot",
        metavar="FILE",
        help="write the trajectory and the R, v, Φ, g-force panels (.png, .pdf, .svg)",
    )
    out.add_argument("--trajectory-plot", metavar="FILE", help="write the trajectory alone")
    out.add_argument("--panels-plot", metavar="FILE", help="write the four panels alone")
    out.add_argument("--samples", type=int, metavar="N", help="samples per turn (default: 201)")
    out.add_argument("--rtol", type=float, metavar="X", help="relative tolerance (default: 1e-10)")
    out.add_argument("--quiet", action="store_true", help="print no table")
    p.set_defaults(handler=main, command_name="run")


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
    if args.eta is not None or args.angulation_offset is not None:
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
        balance = BalanceLaw(eta, offset)

    limits = base.limits
    if any(x is not None for x in (args.max_inclination, args.max_g, args.min_radius)):
        limits = Limits(
            max_inclination_deg=args.max_inclination
            if args.max_inclination is not None
            else limits.max_inclination_deg,
            max_g_force=args.max_g if args.max_g is not None else limits.max_g_force,
            min_radius=args.min_radius if args.min_radius is not None else limits.min_radius,
            snow_shear=limits.snow_shear,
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
    )
    return all(getattr(args, k) is None for k in keys) and not is_skier_preset(args.preset)


def main(args: argparse.Namespace) -> int:
    """Run ``carving run`` with parsed options; return the exit code."""
    check_outputs(
        args,
        {
            "json": (".json",),
            "csv": (".csv",),
            "parquet": (".parquet",),
            "plot": FIGURE_SUFFIXES,
            "trajectory_plot": FIGURE_SUFFIXES,
            "panels_plot": FIGURE_SUFFIXES,
        },
    )
    if args.json == "-" and args.csv == "-":
        raise UsageError("--csv", "cannot also go to standard output when --json does")
    if args.parquet is not None and not parquet_available():
        raise UsageError("--parquet", "needs pyarrow: pip install 'carving[parquet]'")
    setup, solver = build_setup(args)
    result = simulate_run(setup, solver)

    to_stdout = "-" in (args.json, args.csv)
    if not args.quiet and not to_stdout:
        sys.stdout.write(format_run(result))
    if args.json is not None:
        write_run_json(result, args.json)
    if args.csv is not None:
        write_run_csv(result, args.csv)
    if args.parquet is not None:
        write_run_parquet(result, args.parquet)
    if args.plot or args.trajectory_plot or args.panels_plot:
        from carving.plotting.run import plot_run, plot_trajectory, plot_turn_panels, save_figure

        for path, draw in (
            (args.plot, plot_run),
            (args.trajectory_plot, plot_trajectory),
            (args.panels_plot, plot_turn_panels),
        ):
            if path:
                save_figure(draw(result), path)
    return 0


def format_run(result: RunResult) -> str:
    """A readable report: the setup, the scales, a table of the turns and the outcome."""
    st = result.setup
    p = st.parameters
    lines = [
        f"carving run '{st.name}': alpha = {p.slope_deg:g} deg, mu = {p.friction:g}, "
        f"K = {p.sidecut_parameter:.4g}",
        f"  start beta = {st.initial_traverse_deg:g} deg, v = {st.initial_speed:.4g} V_sc; "
        f"turns end at beta = {st.turn_end_deg:g} deg; {st.turns} turn(s); transition "
        f"{st.transition.describe()}; balance {st.balance.describe()}; root policy "
        f"{st.root_policy.value}",
    ]
    if st.limits.any:
        set_limits = {k: v for k, v in st.limits.as_dict().items() if v is not None}
        lines.append("  limits: " + ", ".join(f"{k} = {v:g}" for k, v in set_limits.items()))
    sc = result.scales
    if sc is not None and st.skier is not None:
        lines.append(
            f"  skier {st.skier.name}: R_sc = {sc.sidecut_radius:g} m, L_g = {sc.drag_length:g} m"
            f" -> V_sc = {sc.carving_speed_kmh:.1f} km/h, T_sc = {sc.carving_time:.3g} s, "
            f"V_g = {sc.drag_speed_kmh:.1f} km/h, V_g/V_sc = {sc.speed_ratio:.3g}"
        )
    head = (
        f"{'turn':>4} {'dir':<5} {'beta start':>10} {'beta end':>8} {'v start':>8} "
        f"{'v end':>7} {'km/h':>6} {'R min':>7} {'Phi max':>7} {'g max':>7} {'<v>':>6} "
        f"{'<1/R>':>6}  reason"
    )
    lines += ["", head, "-" * len(head)]
    for t in result.turns:
        s = t.summary
        kmh = f"{sc.speed_kmh(s.v_end):6.1f}" if sc is not None else f"{'-':>6}"
        lines.append(
            f"{t.index:>4} {t.direction:<5} {s.beta_start_deg:>10.2f} {s.beta_end_deg:>8.2f} "
            f"{s.v_start:>8.4f} {s.v_end:>7.4f} {kmh} {s.R_min:>7.4f} {s.phi_max_deg:>7.2f} "
            f"{_short(s.g_max):>7} {s.mean_v:>6.3f} {_short(s.mean_inv_R):>6}  {t.reason.value}"
        )
    lines += ["", f"status: {result.status.value}: {result.message}"]
    last = result.turns[-1].summary
    lines.append(
        f"last turn: force budget (eq. s5, beta-averages) geometric {last.geometric_term:.4f}, "
        f"friction {last.friction_term:.4f}, drag {last.drag_term:.4f}"
    )
    return "\n".join(lines) + "\n"


def _short(x: float) -> str:
    return f"{x:.3f}" if abs(x) < 1e4 else f"{x:.2e}"


__all__ = ["ParameterError", "add_parser", "build_setup", "format_run", "main"]
