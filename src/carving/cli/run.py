"""``carving run``: simulate a run, print a summary, write files and plots."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from carving.cli.common import UsageError, check_outputs, write_text
from carving.cli.run_spec import build_from_args
from carving.cli.setup_args import add_run_options
from carving.cli.terrain_report import flight_lines, terrain_lines
from carving.io.files import parquet_available, write_run_csv, write_run_json, write_run_parquet
from carving.io.spec_files import write_spec_toml
from carving.io.terrain_files import write_terrain_csv
from carving.model.results import RunResult, TurnSummary
from carving.model.setup import RunSetup, SolverOptions
from carving.model.simulate import simulate_run

if TYPE_CHECKING:
    from matplotlib.figure import Figure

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
    out.add_argument(
        "--write-terrain",
        metavar="FILE",
        help="write the smoothed --terrain profile as CSV (distance_m, elevation_m, s_m, "
        "slope_deg, curvature_per_m; readable by --terrain)",
    )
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
            "write_terrain": (".csv",),
        },
    )
    on_stdout = [flag for flag, path in _outputs(args) if path == "-"]
    if len(on_stdout) > 1:
        raise UsageError(
            on_stdout[1], f"cannot also go to standard output when {on_stdout[0]} does"
        )
    if args.parquet is not None and not parquet_available():
        raise UsageError(
            "--parquet", "needs pyarrow (a dependency of carving): pip install pyarrow"
        )
    run = build_from_args(args)
    if args.write_terrain is not None and run.built.setup.terrain is None:
        raise UsageError("--write-terrain", "needs --terrain")
    _check_resources(args, run.built.setup, run.built.solver)
    result = simulate_run(run.built.setup, run.built.solver)

    if not args.quiet and not on_stdout:
        write_text(format_run(result))
    if args.save_spec is not None:
        write_spec_toml(run.built.spec, args.save_spec)
    if args.json is not None:
        write_run_json(result, args.json, extra={"spec": run.built.spec.to_mapping()})
    if args.csv is not None:
        write_run_csv(result, args.csv)
    if args.parquet is not None:
        write_run_parquet(result, args.parquet)
    if args.write_terrain is not None and result.setup.terrain is not None:
        write_terrain_csv(result.setup.terrain, args.write_terrain)
    if args.plot or args.trajectory_plot or args.panels_plot:
        from carving.plotting.run import plot_run, plot_trajectory, plot_turn_panels, save_figure

        whole: Callable[[RunResult], Figure] = plot_run
        alone: Callable[[RunResult], Figure] = plot_trajectory
        if result.setup.terrain is not None:  # the trajectory above the profile
            from carving.plotting.terrain import plot_terrain_run

            whole = alone = plot_terrain_run
        for path, draw in (
            (args.plot, whole),
            (args.trajectory_plot, alone),
            (args.panels_plot, plot_turn_panels),
        ):
            if path:
                save_figure(draw(result), path)
    return 0


def _outputs(args: argparse.Namespace) -> list[tuple[str, str | None]]:
    """The text outputs that may go to standard output, by flag."""
    return [("--json", args.json), ("--csv", args.csv), ("--save-spec", args.save_spec)]


def _check_resources(args: argparse.Namespace, setup: RunSetup, solver: SolverOptions) -> None:
    """Refuse a run that would not fit in memory or on disk, before it starts."""
    from carving.io.budget import check_run_resources
    from carving.model.transition_build import PHASE_SAMPLES

    # A finite transition adds the samples of its two phases after each turn.
    extra = 0 if setup.transition.is_instantaneous else 2 * PHASE_SAMPLES
    check_run_resources(
        setup.turns,
        solver.samples_per_turn + extra,
        scales=setup.skier is not None,
        outputs={"csv": args.csv, "parquet": args.parquet, "json": args.json},
        plot=bool(args.plot or args.trajectory_plot or args.panels_plot),
    )


def format_run(result: RunResult) -> str:
    """A readable report: the setup, the scales, a table of the turns with the unit of
    every column (km/h and metres beside V_sc and R_sc when the skier is known), a
    legend of the averages, and the outcome."""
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
    else:
        lines.append("  no skier (K = 0): speeds in V_sc and lengths in R_sc only")
    lines += ["", *_turn_table(result)]
    lines.append(
        "  <v>, <1/R>: the turn's mean speed and mean curvature, averaged over beta "
        "(the paper's mean turn values, eq. s5)"
    )
    singular = [str(t.index) for t in result.turns if t.summary.unbounded]
    if singular:
        lines.append(
            f"  unbounded (turn {', '.join(singular)}): g max and the beta-averages <1/R>, <g> "
            "and friction grow without bound, as the turn radius R -> 0 where balance is "
            "lost (eq. cc1d); the time averages of a turn that started are finite (--json)"
        )
    lines += _transition_table(result)
    lines += terrain_lines(result)
    lines += ["", f"status: {result.status.value}: {result.message}", *flight_lines(result)]
    last = result.turns[-1].summary
    lines.append(
        f"last turn: force budget (eq. s5, beta-averages) geometric {last.geometric_term:.4f}, "
        f"friction {_quantity(last, 'friction_term', '.4f')}, drag {last.drag_term:.4f}"
    )
    return "\n".join(lines) + "\n"


def _turn_table(result: RunResult) -> list[str]:
    """The table of turns: a header of names over their units (``v end`` over
    ``[V_sc]``), a rule and one row a turn."""
    sc = result.scales
    columns: list[tuple[str, str, str]] = [  # name, unit, alignment
        ("turn", "", ">"),
        ("dir", "", "<"),
        ("beta start", "[deg]", ">"),
        ("beta end", "[deg]", ">"),
        ("v start", "[V_sc]", ">"),
        ("v end", "[V_sc]", ">"),
    ]
    if sc is not None:
        columns.append(("v end", "[km/h]", ">"))
    columns.append(("R min", "[R_sc]", ">"))
    if sc is not None:
        columns.append(("R min", "[m]", ">"))
    columns += [
        ("Phi max", "[deg]", ">"),
        ("g max", "[g]", ">"),
        ("<v>", "[V_sc]", ">"),
        ("<1/R>", "[1/R_sc]", ">"),
        ("reason", "", "<"),
    ]
    rows = []
    for t in result.turns:
        s = t.summary
        row = [
            str(t.index),
            t.direction,
            _num(s.beta_start_deg, ".2f"),
            _num(s.beta_end_deg, ".2f"),
            _num(s.v_start, ".4f"),
            _num(s.v_end, ".4f"),
        ]
        if sc is not None:
            row.append(_num(sc.speed_kmh(s.v_end), ".1f"))
        row.append(_num(s.R_min, ".4f"))
        if sc is not None:
            row.append(_num(sc.length_m(s.R_min), ".2f"))
        row += [
            _num(s.phi_max_deg, ".2f"),
            _quantity(s, "g_max", ".3f"),
            _num(s.mean_v, ".3f"),
            _quantity(s, "mean_inv_R", ".3f"),
            t.reason.value,
        ]
        rows.append(row)
    widths = [
        max(len(name), len(unit), *(len(r[i]) for r in rows))
        for i, (name, unit, _) in enumerate(columns)
    ]

    def line(cells: list[str]) -> str:
        return " ".join(
            f"{cell:{c[2]}{w}}" for cell, c, w in zip(cells, columns, widths, strict=True)
        ).rstrip()

    names = line([c[0] for c in columns])
    units = line([c[1] for c in columns])
    return [names, units, "-" * len(names), *(line(r) for r in rows)]


def _transition_table(result: RunResult) -> list[str]:
    """The finite transitions, one row a turn they follow (none: no lines): the straight
    crossover's time and length, the speeds in, at the pivot and out, and the skidded
    phase's time, dissipation and share of the losses of the turn with its transition."""
    rows = [t for t in result.turns if t.transition_after is not None]
    if not rows:
        return []
    out = [
        "",
        "transitions (after turn; docs/transitions.md):",
        "after  cross t  cross s   v in  v pivot  v out  skid t  skid loss  skid share  reason",
        "       [T_sc]   [R_sc]  [V_sc]  [V_sc]  [V_sc]  [T_sc]   [V_sc^2]     [-]",
    ]
    for t in rows:
        s = t.transition_after.summary  # type: ignore[union-attr]
        out.append(
            f"{t.index:>5}  {_num(s.crossover_duration, '.4f'):>7}  "
            f"{_num(s.crossover_length, '.4f'):>7}  {_num(s.v_in, '.4f'):>6}  "
            f"{_num(s.v_pivot, '.4f'):>7}  {_num(s.v_out, '.4f'):>5}  "
            f"{_num(s.skid_duration, '.4f'):>6}  {_num(s.skid_dissipation, '.5f'):>9}  "
            f"{_num(s.skid_share, '.3f'):>10}  {s.reason}"
        )
    return out


def _quantity(summary: TurnSummary, name: str, spec: str) -> str:
    """A turn's quantity ``name`` in format ``spec``, or "unbounded" where it grows
    without bound (``TurnSummary.unbounded``)."""
    if name in summary.unbounded:
        return "unbounded"
    return _num(getattr(summary, name), spec)


def _num(x: float, spec: str) -> str:
    """``x`` in format ``spec``; large values in exponent form, non-finite ones as "-"."""
    if not math.isfinite(x):
        return "-"
    return format(x, spec) if abs(x) < 1e5 else f"{x:.3e}"


__all__ = ["add_parser", "format_run", "main"]
