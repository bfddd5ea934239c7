"""The ``carving`` command: subcommands and their error handling."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from carving import __version__
from carving.cli import critical, cycle, figures, limits, presets, run
from carving.cli.common import EXIT_USAGE, Parser, UsageError, fail, option_message
from carving.io.files import OutputError
from carving.model.errors import ParameterError

#: Subcommand modules; each has ``add_parser(subparsers)``.
COMMANDS = [run, cycle, critical, limits, figures, presets]


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``carving`` command with every subcommand."""
    parser = Parser(
        prog="carving",
        description="Simulate and analyse carving turns in alpine skiing "
        "(Komissarov's model, doi:10.31236/osf.io/u4ryc).",
    )
    parser.add_argument("--version", action="version", version=f"carving {__version__}")
    sub = parser.add_subparsers(title="commands", metavar="COMMAND", parser_class=Parser)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``carving`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "handler"):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    prog = f"carving {args.command_name}" if hasattr(args, "command_name") else "carving"
    try:
        return int(args.handler(args))
    except (ParameterError, OutputError, UsageError) as err:
        return fail(prog, option_message(err))
    except KeyboardInterrupt:
        sys.stderr.write(f"{prog}: interrupted; no file was left half-written\n")
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
