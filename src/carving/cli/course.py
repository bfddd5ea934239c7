"""``carving course``: the fastest carved line through a course of gates."""

from __future__ import annotations

import argparse
import math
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

DESCRIPTION = """Find the fastest line the model allows through a course of gates.

The course is a file (TOML with the start and gates, or CSV of gates: down_m,
across_m, side[, width_m]) or generated from course-setting parameters
(--discipline, --gates, --gate-distance, --gate-offset, --slope).  Distances
are in metres along the fall line (down) and across the slope (positive to
the skier's right looking downhill).  The controls of each turn are where it
ends (the edge change, beta_fin) and the steering angle at the transition
after it (optionally the angulation); SLSQP (scipy) finds the ones that pass
every gate on its side in the least time.  A gate no line can pass is an
error naming the gate and why.  See docs/courses.md."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving course``."""
    p = sub.add_parser(
        "course",
        help="the fastest carved line through a course of gates",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", nargs="?", metavar="FILE", help="the course (.toml or .csv)")
    g = p.add_argument_group("generated course (without FILE) and the start")
    add_generated_course_options(g, gates=10, distance="10", offset="3", grid=False)
    add_course_run_options(p)
    add_budget_options(p)
    out = p.add_argument_group("output")
    out.add_argument("--json", metavar="FILE", help="write the solution as JSON ('-': stdout)")
    out.add_argument("--csv", metavar="FILE", help="write the line's samples as CSV ('-': stdout)")
    out.add_argument("--parquet", metavar="FILE", help="write the line's samples as Parquet")
    out.add_argument(
        "--plot", metavar="FILE", help="write the course and the panels (.png, .pdf, .svg)"
    )
    p.set_defaults(handler=main, command_name="course")


GENERATED = ("gates", "gate_distance", "gate_offset")


def read_course(args: argparse.Namespace) -> Any:
    """The course of FILE or of the course-setting options."""
    from carving.courses.files import CourseFileError, read_course_csv, read_course_toml
    from carving.model.course import CourseStart, generated_course
    from carving.model.errors import ParameterError

    slope = float_option(args.slope, "--slope", 15.0)
    speed = float_option(args.start_speed, "--start-speed", 30.0)
    discipline = args.discipline or "SL"
    if args.file is None:
        try:
            return generated_course(
                discipline,
                int_option(args.gates, "--gates", 10),
                float_option(args.gate_distance, "--gate-distance", 10.0),
                float_option(args.gate_offset, "--gate-offset", 3.0),
                slope,
                speed,
            )
        except ParameterError as err:
            raise course_error(err) from None
    for name in GENERATED:
        if getattr(args, name) is not None:
            raise UsageError("--" + name.replace("_", "-"), "is for a generated course, not FILE")
    try:
        if args.file.endswith(".toml"):
            for flag, value in (("--slope", args.slope), ("--start-speed", args.start_speed)):
                if value is not None:
                    raise UsageError(flag, "is set by the TOML file")
            course = read_course_toml(args.file)
            if args.discipline is not None:
                from dataclasses import replace

                course = replace(course, discipline=discipline)
            return course
        if args.file.endswith(".csv"):
            return read_course_csv(args.file, CourseStart(0.0, 0.0, speed), slope, discipline)
    except CourseFileError as err:
        raise UsageError("FILE", f"{err.parameter}: {err.requirement}") from None
    except ParameterError as err:
        raise course_error(err) from None
    raise UsageError("FILE", f"must end in .toml or .csv, got {args.file!r}")


def main(args: argparse.Namespace) -> int:
    """Run ``carving course``; return the exit code."""
    check_outputs(
        args,
        {"json": (".json",), "csv": (".csv",), "parquet": (".parquet",), "plot": FIGURE_SUFFIXES},
    )
    on_stdout = [f for f, v in (("--json", args.json), ("--csv", args.csv)) if v == "-"]
    if len(on_stdout) > 1:
        raise UsageError(
            on_stdout[1], f"cannot also go to standard output when {on_stdout[0]} does"
        )
    course = read_course(args)
    options = line_options(args)
    from carving.courses import optimise_line
    from carving.courses.line import base_run
    from carving.model.spec import RunSpec
    from carving.model.spec_options import OptionError

    try:
        spec = RunSpec().updated(given_run_options(args))
        base_run(course, spec)  # bad options fail here, before any optimising
    except OptionError as err:
        raise course_error(err, err.option or "spec") from None
    line = ProgressLine(quiet=args.quiet)

    def progress(p: Any) -> None:
        # Until a line passes every gate there is no best time (inf internally).
        best = f"{p.best_time_s:.3f} s" if math.isfinite(p.best_time_s) else "none yet"
        line(
            f"carving course: {p.stage}, start {p.start}/{p.starts}, {p.evaluations} runs, "
            f"best {best}, {p.elapsed_s:.1f} s elapsed",
            p.stage,
        )

    try:
        solution = optimise_line(course, spec, options, progress)
    finally:
        line.close()

    def figure() -> Any:
        from carving.plotting.course import plot_course  # matplotlib only when plotting

        return plot_course(solution)

    write_outputs(
        args, lambda: format_solution(solution), solution.to_dict, solution.columns, figure
    )
    return 0


def format_solution(solution: Any) -> str:
    """The gates and turns of a solution as tables."""
    c = solution.frame.course
    lines = [
        f"carving course '{c.name}': {c.discipline}, slope {c.slope_deg:g} deg, "
        f"{len(c.gates)} gates; total {solution.total_time_s:.3f} s "
        f"({solution.evaluations} runs)",
        "",
        f"{'gate':>4} {'side':<5} {'down':>7} {'across':>7} {'passed':<6} {'time':>7} "
        f"{'speed':>6} {'margin':>7}",
        f"{'':>4} {'':<5} {'[m]':>7} {'[m]':>7} {'':<6} {'[s]':>7} {'[km/h]':>6} {'[m]':>7}",
    ]
    for g in solution.gates:
        lines.append(
            f"{g.index:>4} {g.side:<5} {g.down_m:>7.2f} {g.across_m:>7.2f} "
            f"{'yes' if g.passed else 'NO':<6} {g.time_s:>7.3f} {g.speed_kmh:>6.1f} "
            f"{g.margin_m:>7.3f}"
        )
    lines += [
        "",
        f"{'turn':>4} {'dir':<5} {'beta_fin':>8} {'steer':>6} {'R min':>6} {'Phi max':>7} "
        f"{'g max':>5} {'skid':>6}  limited by",
        f"{'':>4} {'':<5} {'[deg]':>8} {'[deg]':>6} {'[m]':>6} {'[deg]':>7} {'[g]':>5} {'[J]':>6}",
    ]
    for t in solution.turns:
        lines.append(
            f"{t.index:>4} {t.direction:<5} {t.turn_end_deg:>8.2f} {t.steering_deg:>6.2f} "
            f"{t.R_min_m:>6.2f} {t.phi_max_deg:>7.2f} {t.g_max:>5.2f} {t.skid_energy_J:>6.0f}  "
            f"{t.limited_by}"
        )
    return "\n".join(lines) + "\n"


__all__ = ["add_parser", "format_solution", "main", "read_course"]
