"""``carving sweep``: a parameter study over a grid, stored chunk by chunk, resumable."""

from __future__ import annotations

import argparse
import contextlib
import re
import shlex
import sys
from collections.abc import Iterator
from typing import Any

from carving.cli.common import UsageError

DESCRIPTION = """Compute one quantity set at every point of a grid of run options and store
it as an xarray Dataset (Zarr by default; NetCDF for --format netcdf or a .nc suffix;
Parquet, one row a point, for .parquet).  Each --vary NAME=start:stop:num (or
NAME=v1,v2,...) adds an axis; the grid is their product.  NAME is any option of
`carving run` (slope, mu, K, sidecut_radius, drag_length, v0, v0_kmh, beta0, beta_end,
steering, eta, angulation_offset, inside_load, root, ...); --set NAME=VALUE fixes one.
--compute says what each point gives:
  run                per-turn summaries of the run (a turn dimension)
  last-turn          the summary of the run's last turn
  asymptotic         the asymptotic turn: exists, v_end, multiplier, turns to converge,
                     Phi max, g max, R min, <v> (also km/h), force-budget terms
  critical           the critical slopes alpha_c,t and alpha_c (and the analytic one)
  critical-steering  the smallest steering angle that lets the runs settle
Where a quantity does not exist it is NaN, with `exists` and `reason` saying why.
The work is cut into chunks, each written when done: rerunning the same command after
an interruption (even kill -9) continues where it stopped.  A study can also be read
from a TOML file (see docs/studies.md); it is stored in the output with the version
and the command."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving sweep``."""
    from carving.studies.points import COMPUTE_KINDS

    p = sub.add_parser(
        "sweep",
        help="a parameter study over a grid (Zarr/NetCDF/Parquet, resumable, local or Dask)",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("study", nargs="?", metavar="STUDY.toml", help="a study file instead of --vary")
    add_study_options(p, COMPUTE_KINDS)
    p.set_defaults(handler=main, command_name="sweep")


def add_study_options(p: argparse.ArgumentParser, kinds: tuple[str, ...]) -> None:
    """The options that sweep and sensitivity share."""
    p.add_argument("--vary", action="append", default=[], metavar="NAME=RANGE",
                   help="a swept option: NAME=start:stop:num or NAME=v1,v2,...")  # fmt: skip
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a fixed option of the run (any of `carving run`'s)")  # fmt: skip
    p.add_argument("--compute", choices=kinds, help="what each point computes "
                   "(default: asymptotic)")  # fmt: skip
    add_run_place_options(p)


def add_run_place_options(p: argparse.ArgumentParser) -> None:
    """Output, overwrite, executor and progress options."""
    p.add_argument(
        "--out", required=True, metavar="STORE", help="the output (.zarr, .nc, .parquet)"
    )
    p.add_argument("--format", choices=("zarr", "netcdf", "parquet"),
                   help="the output's format (default: from the suffix, else zarr)")  # fmt: skip
    p.add_argument("--overwrite", action="store_true",
                   help="replace an output that holds another study")  # fmt: skip
    p.add_argument("--chunk-size", metavar="N",
                   help="points per chunk (default: the grid in about 16 chunks, of 64 to "
                        "4096 points for asymptotic, 256 for run and last-turn, 64 for "
                        "critical)")  # fmt: skip
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="a running dask.distributed scheduler (e.g. tcp://host:8786)")  # fmt: skip
    p.add_argument("--workers", metavar="N",
                   help="local worker processes (default: one per core; 1: here)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")


#: The study's own parameter names and the options of the command that set them.
STUDY_FLAGS = {
    "vary": "--vary",
    "set": "--set",
    "compute": "--compute",
    "chunk_size": "--chunk-size",
    "samples": "--samples",
    "scheduler": "--scheduler",
    "workers": "--workers",
    "store": "--out",
    "study": "STUDY.toml",
}


@contextlib.contextmanager
def named_options(args: argparse.Namespace) -> Iterator[None]:
    """Errors of the study name the command's options (``--vary slope range ...``,
    ``--set mu must be ...``) rather than the study's keys or `carving run`'s flags."""
    from carving.model.errors import ParameterError, ResourceError
    from carving.model.spec_options import OPTION_BY_NAME, OptionError

    study_file = getattr(args, "study", None)
    varied = {v.partition("=")[0].strip() for v in args.vary}

    def given_as(name: str) -> str:
        return f"--vary {name}" if name in varied else f"--set {name}"

    flags = {o.flag: o.name for o in OPTION_BY_NAME.values()}

    def as_given(text: str) -> str:
        # the model names other options as `carving run` flags ("(--beta0)"); here they
        # are given with --set or --vary
        return re.sub(r"(?<![\w-])--[A-Za-z][\w-]*",
                      lambda m: given_as(flags[m[0]]) if m[0] in flags else m[0], text)  # fmt: skip

    try:
        yield
    except ResourceError:
        raise
    except OptionError as err:  # a value of a run option, given with --vary or --set
        if study_file is not None or not err.option:
            raise
        flag = given_as(err.option)
        raise UsageError(flag, as_given(err.render(given_as)[len(flag) + 1 :])) from None
    except ParameterError as err:
        name = err.parameter
        if name in STUDY_FLAGS:
            flag = STUDY_FLAGS[name]
        elif name in OPTION_BY_NAME:  # an axis of the study
            flag = f"{study_file} [vary] {name}" if study_file else f"--vary {name}"
        else:
            raise
        raise UsageError(flag, as_given(err.requirement)) from None


def whole(option: str, value: str | None, low: int, high: int) -> int | None:
    """A whole-number option in [low, high] (None when not given)."""
    if value is None:
        return None
    from carving.model.errors import check_whole

    return int(check_whole(option, value, low, high))


def version() -> str:
    """The package's version."""
    try:
        from importlib.metadata import version as dist_version

        return dist_version("carving")
    except Exception:  # not installed as a distribution (PYTHONPATH=src)
        from carving import __version__

        return str(__version__)


def command_text(name: str, args: argparse.Namespace) -> str:
    """The command line that made a study (its words, quoted for a shell)."""
    words = ["carving", name]
    if getattr(args, "study", None):
        words.append(args.study)
    for v in args.vary:
        words += ["--vary", v]
    for s in args.set:
        words += ["--set", s]
    for flag in ("compute", "chunk_size", "out", "format"):
        value = getattr(args, flag, None)
        if value is not None:
            words += ["--" + flag.replace("_", "-"), str(value)]
    return shlex.join(words)


def execute(study: Any, args: argparse.Namespace, name: str) -> Any:
    """Check everything, then run ``study`` as the options say."""
    from carving.studies.executors import local_workers, make_executor
    from carving.studies.runner import prepare, run_study

    workers = whole("--workers", args.workers, 1, 1024)
    if args.scheduler is not None and workers is not None:
        raise UsageError(
            "--workers", "cannot be combined with --scheduler (the cluster has its own)"
        )
    local_workers(workers)
    target = prepare(study, args.out, args.format, overwrite=args.overwrite)
    executor = make_executor(args.scheduler, workers)
    return run_study(study, target, command=command_text(name, args), version=version(),
                     executor=executor, quiet=args.quiet)  # fmt: skip


def main(args: argparse.Namespace) -> int:
    """Run ``carving sweep``."""
    with named_options(args):
        return _sweep(args)


def _sweep(args: argparse.Namespace) -> int:
    from carving.studies.study import read_study, study_from_options

    chunk = whole("--chunk-size", args.chunk_size, 1, 1_000_000)
    if args.study is not None:
        if args.vary or args.set or args.compute or chunk is not None:
            raise UsageError("STUDY.toml", "cannot be combined with --vary, --set, --compute or "
                             "--chunk-size (put them in the file)")  # fmt: skip
        study = read_study(args.study)
    else:
        study = study_from_options(args.vary, args.set, args.compute or "asymptotic", chunk)
    done = execute(study, args, "sweep")
    sys.stdout.write(
        f"sweep: {study.size} points ({study.compute}) in {done.chunks} chunks, "
        f"{done.resumed} done before, {done.computed} computed -> {args.out}\n"
    )
    return 0
