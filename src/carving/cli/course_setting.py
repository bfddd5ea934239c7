"""``carving course-setting``: how gate distance and offset change the fastest line."""

from __future__ import annotations

import argparse
from typing import Any

from carving.cli.common import UsageError, check_outputs
from carving.cli.course_common import (
    ProgressLine,
    add_budget_options,
    add_course_run_options,
    add_generated_course_options,
    course_error,
    float_option,
    given_run_options,
    int_option,
    line_options,
    write_outputs,
)

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")

DESCRIPTION = """Sweep vertical gate distance and lateral gate offset of a regular course
and report how the fastest line's speed at the gates, time, least radius,
greatest inclination Phi and g-force change.  Each cell is optimised as by
`carving course` (its budget per cell).  See docs/courses.md."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving course-setting``."""
    p = sub.add_parser(
        "course-setting",
        help="sweep gate distance and offset: speed, time, R, Phi, g of the fastest line",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    g = p.add_argument_group("course setting")
    add_generated_course_options(g, gates=6, distance="8,10,12", offset="2,3,4", grid=True)
    add_course_run_options(p)
    add_budget_options(p)
    out = p.add_argument_group("output")
    out.add_argument("--json", metavar="FILE", help="write the grid as JSON ('-': stdout)")
    out.add_argument("--csv", metavar="FILE", help="write the grid as CSV ('-': stdout)")
    out.add_argument("--parquet", metavar="FILE", help="write the grid as Parquet")
    out.add_argument("--plot", metavar="FILE", help="plot the grid (.png, .pdf, .svg)")
    p.set_defaults(handler=main, command_name="course-setting")


def _list(text: str, flag: str) -> list[float]:
    values = [float_option(part.strip(), flag, 0.0) for part in text.split(",") if part.strip()]
    if not values:
        raise UsageError(flag, "needs one or more numbers separated by commas")
    return values


def main(args: argparse.Namespace) -> int:
    """Run ``carving course-setting``; return the exit code."""
    check_outputs(
        args,
        {"json": (".json",), "csv": (".csv",), "parquet": (".parquet",), "plot": FIGURE_SUFFIXES},
    )
    on_stdout = [f for f, v in (("--json", args.json), ("--csv", args.csv)) if v == "-"]
    if len(on_stdout) > 1:
        raise UsageError(
            on_stdout[1], f"cannot also go to standard output when {on_stdout[0]} does"
        )
    distances = _list(args.gate_distance, "--gate-distance")
    offsets = _list(args.gate_offset, "--gate-offset")
    options = line_options(args)
    from carving.courses.line import base_run
    from carving.courses.setting import course_setting
    from carving.model.course import generated_course
    from carving.model.errors import ParameterError
    from carving.model.spec import RunSpec
    from carving.model.spec_options import OptionError

    discipline = args.discipline or "SL"
    gates = int_option(args.gates, "--gates", 6)
    slope = float_option(args.slope, "--slope", 15.0)
    speed = float_option(args.start_speed, "--start-speed", 30.0)
    try:
        spec = RunSpec().updated(given_run_options(args))
        for d in distances:
            for o in offsets:
                base_run(generated_course(discipline, gates, d, o, slope, speed), spec)
    except OptionError as err:
        raise course_error(err, err.option or "spec") from None
    except ParameterError as err:
        raise course_error(err) from None
    line = ProgressLine(quiet=args.quiet)

    def progress(cell: int, cells: int, p: Any) -> None:
        line(
            f"carving course-setting: course {cell}/{cells}, {p.stage}, {p.evaluations} runs",
            f"{cell}",
        )

    try:
        setting = course_setting(
            distances, offsets, discipline, gates, slope, speed, spec, options, progress
        )
    except ParameterError as err:
        raise course_error(err) from None
    finally:
        line.close()

    def figure() -> Any:
        from carving.plotting.course import plot_course_setting  # matplotlib only when plotting

        return plot_course_setting(setting)

    write_outputs(args, lambda: format_setting(setting), setting.to_dict, setting.columns, figure)
    return 0


def format_setting(setting: Any) -> str:
    """The grid as a table."""
    lines = [
        f"carving course-setting: {setting.discipline}, {setting.gates} gates, slope "
        f"{setting.slope_deg:g} deg, start {setting.start_speed_kmh:g} km/h",
        "",
        f"{'dist':>5} {'offset':>6} {'time/gate':>9} {'v gates':>7} {'R min':>6} {'Phi max':>7} "
        f"{'g max':>5} {'steer':>5}",
        f"{'[m]':>5} {'[m]':>6} {'[s]':>9} {'[km/h]':>7} {'[m]':>6} {'[deg]':>7} {'[g]':>5} "
        f"{'[deg]':>5}",
    ]
    for c in setting.cells:
        head = f"{c.gate_distance_m:>5g} {c.gate_offset_m:>6g}"
        if not c.feasible:
            lines.append(f"{head} no line passes: {c.message}")
            continue
        lines.append(
            f"{head} {c.time_per_gate_s:>9.3f} {c.mean_gate_speed_kmh:>7.1f} {c.R_min_m:>6.2f} "
            f"{c.phi_max_deg:>7.2f} {c.g_max:>5.2f} {c.mean_steering_deg:>5.1f}"
        )
    return "\n".join(lines) + "\n"


__all__ = ["add_parser", "format_setting", "main"]
