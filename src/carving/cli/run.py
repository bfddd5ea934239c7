"""``carving run``: simulate a run, print a summary, write files and plots."""

from __future__ import annotations

import argparse
import sys

from carving.cli.common import UsageError, check_outputs
from carving.cli.run_spec import build_from_args
from carving.cli.setup_args import add_run_options
from carving.io.files import parquet_available, write_run_csv, write_run_json, write_run_parquet
from carving.io.spec_files import write_spec_toml
from carving.model.results import RunResult
from carving.model.simulate import simulate_run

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
    p = sub.add_parser(
        "run",
        help="simulate a run and report it",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_run_options(p)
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
    out.add_argument("--quiet", action="store_true", help="print no table")
    p.set_defaults(handler=main, command_name="run")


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
            "save_spec": (".toml",),
        },
    )
    on_stdout = [flag for flag, path in _outputs(args) if path == "-"]
    if len(on_stdout) > 1:
        raise UsageError(
            on_stdout[1], f"cannot also go to standard output when {on_stdout[0]} does"
        )
    if args.parquet is not None and not parquet_available():
        raise UsageError("--parquet", "needs pyarrow: pip install 'carving[parquet]'")
    run = build_from_args(args)
    result = simulate_run(run.built.setup, run.built.solver)

    if not args.quiet and not on_stdout:
        sys.stdout.write(format_run(result))
    if args.save_spec is not None:
        write_spec_toml(run.built.spec, args.save_spec)
    if args.json is not None:
        write_run_json(result, args.json, extra={"spec": run.built.spec.to_mapping()})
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


def _outputs(args: argparse.Namespace) -> list[tuple[str, str | None]]:
    """The text outputs that may go to standard output, by flag."""
    return [("--json", args.json), ("--csv", args.csv), ("--save-spec", args.save_spec)]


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


__all__ = ["add_parser", "format_run", "main"]
