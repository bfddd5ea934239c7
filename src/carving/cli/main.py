"""The ``carving`` command: subcommands, their error handling and signals.

Start-up is light: this module imports only the standard library, installs the
handling of Ctrl-C (SIGINT) and SIGTERM first, and then imports the one
subcommand module that was asked for (so ``carving --help`` imports no numerical
code).  Every command runs inside one output transaction (all its files appear,
or none), and every way it can end gives one line on standard error at most:

* bad input: ``carving CMD: error: --option ...``, exit 2, before any work;
* a failed write (full disk, standard output to a full device): exit 1, every
  target left as it was;
* Ctrl-C: exit 130; SIGTERM: exit 143; temporary files removed in both cases.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
from collections.abc import Iterator, Sequence
from types import FrameType, ModuleType
from typing import NoReturn

#: Exit code for bad input (the same as :data:`carving.cli.common.EXIT_USAGE`).
EXIT_USAGE = 2
#: Exit code when writing an output failed.
EXIT_OUTPUT = 1
#: Exit codes after SIGINT and SIGTERM (128 + the signal number, as shells report them).
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143

#: Subcommands: the module that implements each (with ``add_parser(subparsers)``) and
#: its one-line help, so that the list needs no import.
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("carving.cli.run", "simulate a run and report it"),
    "cycle": ("carving.cli.cycle", "the asymptotic turn of a run (fixed point of the turn map)"),
    "critical": ("carving.cli.critical", "critical slope angles of pure carving"),
    "limits": ("carving.cli.limits", "speed and inclination limits of carving"),
    "figures": ("carving.cli.figures", "draw the paper's figures"),
    "presets": ("carving.cli.presets", "list the presets"),
    "track": ("carving.cli.track", "analyse a measured run (GPX, FIT, CSV) beside the model"),
    "fit": ("carving.cli.fit", "fit friction mu and drag length L_g to a measured run"),
    "course": ("carving.cli.course", "the fastest carved line through a course of gates"),
    "course-setting": ("carving.cli.course_setting", "sweep gate distance and offset of a course"),
    "serve": ("carving.cli.serve", "start the web explorer (a local page)"),
    "sweep": ("carving.cli.sweep", "a parameter study over a grid, resumable, local or on Dask"),
    "sensitivity": ("carving.cli.sensitivity", "Sobol sensitivity indices of a result (SALib)"),
    "sweep-plot": ("carving.cli.sweep_plot", "plot a variable of a sweep: line or heat map"),
}

DESCRIPTION = (
    "Simulate and analyse carving turns in alpine skiing "
    "(Komissarov's model, doi:10.31236/osf.io/u4ryc)."
)


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM, so that writers remove their temporary
    files on the way out (like KeyboardInterrupt for SIGINT)."""


#: The signals received while a command runs ("interrupted", "terminated"), oldest
#: first.  Compiled and extension code may catch the exception a signal raises and
#: raise another (numba a SystemError, pybind11 in matplotlib a TypeError that drops
#: the cause); this record tells such an exception from a bug.
RECEIVED: list[str] = []


class _TopParser(argparse.ArgumentParser):
    """The top-level parser: one-line errors with exit code 2, like the subcommands'."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("carving")
    except Exception:  # not installed as a distribution (e.g. PYTHONPATH=src)
        from carving import __version__

        return str(__version__)


def _chosen_command(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (the first word that is not an option)."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def command_module(name: str) -> ModuleType:
    """The module implementing subcommand ``name``."""
    return importlib.import_module(COMMANDS[name][0])


def build_parser(
    command: str | None = None, *, all_commands: bool = True
) -> argparse.ArgumentParser:
    """The parser of the ``carving`` command.

    With ``all_commands`` every subcommand is fully registered (for documentation);
    otherwise only ``command`` is, and the others appear in the list by name and
    help only, so that their modules are not imported.
    """
    from carving.cli.common import Parser

    parser = _TopParser(prog="carving", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"carving {_version()}")
    sub = parser.add_subparsers(title="commands", metavar="COMMAND", parser_class=Parser)
    for name, (_module, help_text) in COMMANDS.items():
        if all_commands or name == command:
            command_module(name).add_parser(sub)
        else:
            sub.add_parser(name, help=help_text)
    return parser


def _light_parser() -> argparse.ArgumentParser:
    """The top-level parser without any subcommand module (for ``carving --help``)."""
    parser = _TopParser(prog="carving", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"carving {_version()}")
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")
    for name, (_module, help_text) in COMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


@contextlib.contextmanager
def _signal_handling() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated`; SIGINT keeps raising KeyboardInterrupt.
    Restored on exit (the command may run in-process, e.g. in tests)."""

    def terminate(signum: int, frame: FrameType | None) -> None:
        RECEIVED.append("terminated")
        raise Terminated

    def interrupt(signum: int, frame: FrameType | None) -> None:
        RECEIVED.append("interrupted")
        raise KeyboardInterrupt

    RECEIVED.clear()
    try:
        old_term = signal.signal(signal.SIGTERM, terminate)
        # an inherited "ignore" (a background job, nohup) is respected
        ignored = signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        old_int = signal.signal(signal.SIGINT, signal.SIG_IGN if ignored else interrupt)
    except ValueError:  # not the main thread: signals stay as they are
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)


def _remove_temporaries() -> None:
    files = sys.modules.get("carving.io.files")
    if files is not None:
        files.remove_temporaries()


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so that the interpreter's final flush of a
    broken or full stream cannot print a second error."""
    with contextlib.suppress(Exception):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _output_failure(prog: str, err: OSError) -> int:
    where = f" {err.filename}" if getattr(err, "filename", None) else " standard output"
    reason = err.strerror or str(err)
    sys.stderr.write(f"{prog}: error: cannot write{where}: {reason}; no file was changed\n")
    return EXIT_OUTPUT


def _run(argv: list[str]) -> int:
    command = _chosen_command(argv)
    if command is None:
        parser = _light_parser()
        parser.parse_args(argv)  # --help, --version or an error exit here
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    prog = f"carving {command}"
    from carving.cli.common import OPTION_NAMES, UsageError, fail, option_message, terminal_text
    from carving.io.files import OutputError, output_transaction
    from carving.model.errors import ParameterError, ResourceError

    args, extra = build_parser(command, all_commands=False).parse_known_args(argv)
    if extra:  # named by the command, whose --help lists what it takes
        sys.stderr.write(
            terminal_text(
                f"{prog}: error: unrecognized arguments: {' '.join(extra)} (see {prog} --help)\n"
            )
        )
        return EXIT_USAGE
    try:
        with output_transaction() as stage:
            code = int(args.handler(args))
            sys.stdout.flush()  # a full device fails here, before the files are renamed
            written = stage.targets
        report_written(prog, written)
        return code
    except ResourceError as err:
        return fail(prog, err.cli_message(OPTION_NAMES))
    except (ParameterError, OutputError, UsageError) as err:
        return fail(prog, option_message(err))
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except OSError as err:
        _silence_stdout()
        return _output_failure(prog, err)
    except MemoryError:
        sys.stderr.write(
            f"{prog}: error: out of memory; ask for less (fewer --turns or --samples)\n"
        )
        return EXIT_OUTPUT


#: Up to this many files written by a command are named one a line; more are counted.
NAMED_OUTPUTS = 4


def _shown(path: os.PathLike[str] | str) -> str:
    """``path`` relative to the working directory when it lies below it, else absolute."""
    rel = os.path.relpath(path)
    return str(path) if rel.startswith(os.pardir) else rel


def report_written(prog: str, paths: Sequence[os.PathLike[str] | str]) -> None:
    """Confirm on standard error the files a command wrote (standard output is not a
    file and is not reported): ``carving run: wrote run.json``, one line a file, or one
    line with the count and the directory when there are more than
    :data:`NAMED_OUTPUTS`."""
    if not paths:
        return
    if len(paths) <= NAMED_OUTPUTS:
        lines = [f"{prog}: wrote {_shown(p)}\n" for p in paths]
    else:
        where = os.path.commonpath([os.path.dirname(os.path.abspath(p)) for p in paths])
        lines = [f"{prog}: wrote {len(paths)} files in {_shown(where) or os.curdir}\n"]
    sys.stderr.write("".join(lines))


def _signal_cause(err: BaseException) -> str | None:
    """ "interrupted" or "terminated" when ``err`` was caused by SIGINT or SIGTERM: found
    in its chain of causes, or else the first signal received while the command ran."""
    seen: BaseException | None = err
    for _ in range(20):
        if seen is None:
            break
        if isinstance(seen, KeyboardInterrupt):
            return "interrupted"
        if isinstance(seen, Terminated):
            return "terminated"
        seen = seen.__cause__ or seen.__context__
    return RECEIVED[0] if RECEIVED else None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``carving`` command; returns the exit code."""
    words = list(sys.argv[1:] if argv is None else argv)
    prog = "carving" if _chosen_command(words) is None else f"carving {_chosen_command(words)}"
    try:
        with _signal_handling():
            try:
                return _run(words)
            except Exception as err:  # a signal wrapped by compiled code, or a bug
                cause = _signal_cause(err)
                if cause is None:
                    raise
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                _remove_temporaries()
                sys.stderr.write(f"{prog}: {cause}; no file was left half-written\n")
                return EXIT_INTERRUPTED if cause == "interrupted" else EXIT_TERMINATED
            except KeyboardInterrupt:
                signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C is ignored
                _remove_temporaries()
                sys.stderr.write(f"{prog}: interrupted; no file was left half-written\n")
                return EXIT_INTERRUPTED
            except Terminated:
                _remove_temporaries()
                sys.stderr.write(f"{prog}: terminated; no file was left half-written\n")
                return EXIT_TERMINATED
    except (KeyboardInterrupt, Terminated):  # in the handlers above: stop quietly
        _remove_temporaries()
        # the first signal decides the exit code, as in the handlers
        return EXIT_TERMINATED if RECEIVED[:1] == ["terminated"] else EXIT_INTERRUPTED


def console_main() -> NoReturn:  # pragma: no cover - the installed script
    """``sys.exit(main())``."""
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
