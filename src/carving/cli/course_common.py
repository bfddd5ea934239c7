"""What ``carving course`` and ``carving course-setting`` share: the run options a course
leaves free, the optimiser's budget and the progress line."""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

from carving.cli.common import UsageError
from carving.cli.setup_args import add_option, add_options
from carving.model.errors import ParameterError
from carving.model.spec_options import OPTION_BY_NAME

#: Run options a course leaves to the user (the course sets slope, start and turns).
RUN_OPTIONS = ("mu", "eta", "angulation_offset", "root")


def add_generated_course_options(
    g: argparse._ArgumentGroup, *, gates: int, distance: str, offset: str, grid: bool
) -> None:
    """The options of a generated course (discipline, gates, distance, offset, slope and
    start speed), one home for ``course`` and ``course-setting``: with ``grid`` the gate
    distance and offset take comma-separated lists (the axes of the grid)."""
    many, metavar = ("s", "M,M,...") if grid else ("", "M")
    each = "each " if grid else ""
    g.add_argument("--discipline", metavar="{SL,GS}", help="skier+ski set (default: SL)")
    g.add_argument("--gates", metavar="N", help=f"number of gates, in [1, 200] (default: {gates})")
    g.add_argument(
        "--gate-distance", metavar=metavar, default=distance if grid else None,
        help=f"vertical gate distance{many} [m], {each}in (0, 100] (default: {distance})",
    )  # fmt: skip
    g.add_argument(
        "--gate-offset", metavar=metavar, default=offset if grid else None,
        help=f"lateral gate offset{many} [m], {each}in [0, 100] (default: {offset})",
    )  # fmt: skip
    g.add_argument("--slope", metavar="DEG", help="slope angle [deg], in (0, 90) (default: 15)")
    g.add_argument(
        "--start-speed", metavar="KMH", help="start speed [km/h], in (0, 200] (default: 30)"
    )


#: Option names of the course API's parameters where they are not the parameter's name.
COURSE_FLAGS = {
    "gate_distance_m": "--gate-distance",
    "gate_offset_m": "--gate-offset",
    "slope_deg": "--slope",
    "speed_kmh": "--start-speed",
    "v0_kmh": "--start-speed",  # the course start speed is the run's v0
    "discipline": "--discipline",
    "time_limit_s": "--time-limit",
}


def flag_of(parameter: str) -> str:
    """The option of the course commands that sets the API's ``parameter``."""
    return COURSE_FLAGS.get(parameter, "--" + parameter.replace("_", "-"))


#: A hint of the model naming a flag of `carving run` in parentheses ("(--beta0)",
#: "(--root squared)"): the course commands may not have that option.
_RUN_FLAG_HINT = re.compile(r" \(--[A-Za-z][\w-]*(?: [\w.]+)?\)")


def course_error(err: ParameterError, parameter: str | None = None) -> UsageError:
    """The one-line error of the course commands for the API's ``err``: the option of
    ``parameter`` (default: the error's), and the requirement without the hints that name
    `carving run`'s flags."""
    flag = flag_of(parameter or err.parameter)
    return UsageError(flag, _RUN_FLAG_HINT.sub("", err.requirement))


def float_option(text: str | None, flag: str, default: float) -> float:
    """A finite number given as ``flag`` (``default`` when not given)."""
    if text is None:
        return default
    try:
        x = float(text)
    except ValueError:
        raise UsageError(flag, f"must be a number, got {text!r}") from None
    if not math.isfinite(x):
        raise UsageError(flag, f"must be finite, got {text!r}")
    return x


def int_option(text: str | None, flag: str, default: int) -> int:
    """A whole number given as ``flag`` (``default`` when not given)."""
    if text is None:
        return default
    try:
        return int(text)
    except ValueError:
        raise UsageError(flag, f"must be a whole number, got {text!r}") from None


def add_course_run_options(p: argparse.ArgumentParser) -> None:
    """The skier, friction, balance, limit and solver options of the run specification."""
    g = p.add_argument_group("run (the run specification's options a course leaves free)")
    for name in RUN_OPTIONS:
        add_option(g, OPTION_BY_NAME[name])
    for group in ("skier", "limits", "solver"):
        add_options(p, group)


def add_budget_options(p: argparse.ArgumentParser) -> None:
    """The optimiser's budget and choices."""
    g = p.add_argument_group("optimiser")
    g.add_argument(
        "--max-evaluations", type=str, default="4000", metavar="N",
        help="most runs simulated per course, in [10, 1000000] (default: 4000)",
    )  # fmt: skip
    g.add_argument(
        "--time-limit", type=str, default="60", metavar="S",
        help="most seconds per course, in (0, 86400] (default: 60)",
    )  # fmt: skip
    g.add_argument(
        "--starts", type=str, default="2", metavar="N",
        help="starts of the optimiser, in [1, 20] (default: 2)",
    )  # fmt: skip
    g.add_argument(
        "--angulation", action="store_true",
        help="optimise each turn's angulation ratio eta too (in [1, 3])",
    )  # fmt: skip
    g.add_argument("--quiet", action="store_true", help="print no table and no progress line")


def given_run_options(args: argparse.Namespace) -> dict[str, Any]:
    """The run options given (as text, for the run specification to parse)."""
    names = [*RUN_OPTIONS] + [
        o.name for o in OPTION_BY_NAME.values() if o.group in ("skier", "limits", "solver")
    ]
    return {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}


def line_options(args: argparse.Namespace) -> Any:
    """The :class:`~carving.courses.LineOptions` of the options."""
    from carving.courses import LineOptions
    from carving.model.errors import ParameterError

    try:
        return LineOptions(
            max_evaluations=_number(args.max_evaluations, "--max-evaluations", int),
            time_limit_s=_number(args.time_limit, "--time-limit", float),
            starts=_number(args.starts, "--starts", int),
            angulation=bool(args.angulation),
        )
    except ParameterError as err:
        raise course_error(err) from None


def _number(text: str, flag: str, kind: type) -> Any:
    try:
        return kind(text)
    except ValueError:
        raise UsageError(
            flag, f"must be a {'whole ' if kind is int else ''}number, got {text!r}"
        ) from None


class ProgressLine:
    """One line on standard error while optimising: rewritten in place on a terminal,
    and otherwise a line at each stage (so that logs stay short)."""

    def __init__(self, stream: TextIO | None = None, quiet: bool = False) -> None:
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.last_stage = ""
        self.last_time = 0.0
        self.shown = False

    def __call__(self, text: str, stage: str) -> None:
        if self.quiet:
            return
        if self.tty:
            now = time.monotonic()
            if now - self.last_time < 0.2 and stage == self.last_stage:
                return
            self.last_time = now
            self.stream.write("\r\x1b[K" + text)
            self.shown = True
        elif stage != self.last_stage:
            self.stream.write(text + "\n")
        self.last_stage = stage
        self.stream.flush()

    def close(self) -> None:
        """End the line on a terminal."""
        if self.tty and self.shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()


def write_outputs(
    args: argparse.Namespace,
    report: Callable[[], str],
    mapping: Callable[[], dict[str, Any]],
    columns: Callable[[], dict[str, Any]],
    figure: Callable[[], Any],
) -> None:
    """Print the report (unless quiet, or a file goes to standard output) and write the
    ``--json``/``--csv``/``--parquet``/``--plot`` files asked for (one home for the two course
    commands; ``cli.main`` makes them one transaction)."""
    from carving.io.files import write_csv, write_json, write_parquet

    on_stdout = "-" in (args.json, args.csv)
    if not args.quiet and not on_stdout:
        sys.stdout.write(report())
    if args.json is not None:
        write_json(mapping(), args.json)
    if args.csv is not None:
        write_csv(columns(), args.csv)
    if args.parquet is not None:
        write_parquet(columns(), args.parquet)
    if args.plot is not None:
        from carving.plotting.run import save_figure

        save_figure(figure(), args.plot)
