"""The run a command line describes: its options (and ``--spec`` file) as a run specification.

An error names the option where the user wrote it: ``--sidecut-radius`` for a flag,
``--spec run.toml: sidecut_radius`` for a key of the file.
"""

from __future__ import annotations

import argparse
from typing import NamedTuple

from carving.analysis.spec_build import BuiltRun, build_run
from carving.cli.common import UsageError
from carving.io.spec_files import SpecFileError, read_spec_toml
from carving.io.terrain_files import TerrainFileError, read_terrain_option
from carving.model.spec import RunSpec
from carving.model.spec_options import OPTION_BY_NAME, OPTIONS, OptionError


class CommandRun(NamedTuple):
    """The specification the command line gives (file and options) and its run."""

    spec: RunSpec
    built: BuiltRun


def given_options(args: argparse.Namespace) -> dict[str, object]:
    """The run options given on the command line (text, or True for a flag)."""
    return {
        o.name: getattr(args, o.name) for o in OPTIONS if getattr(args, o.name, None) is not None
    }


def build_from_args(args: argparse.Namespace) -> CommandRun:
    """The specification of ``--spec`` (if given) with the options on top, and its run.

    Raises
    ------
    UsageError
        One line naming the option: its flag, or ``--spec FILE: key`` for a key of the file.
    """
    given = given_options(args)
    path = getattr(args, "spec", None)
    if path is None:
        base, in_file = RunSpec(), set()
    else:
        base = _read(path)
        in_file = {"preset", *base.given} - set(given)
    try:
        spec = base.updated(given)
        return CommandRun(spec, build_run(spec, terrain=read_terrain_option(spec)))
    except TerrainFileError as err:
        raise UsageError("--terrain", err.requirement) from None
    except OptionError as err:
        if not err.option:  # an unknown name: not possible on the command line itself
            raise UsageError("--spec", err.requirement) from None

        def mention(name: str) -> str:
            return name if name in in_file else _flag(name)

        shown = f"--spec {path}: {err.option}" if err.option in in_file else _flag(err.option)
        raise UsageError(shown, err.render(lambda _name: "", mention).lstrip()) from None


def _read(path: str) -> RunSpec:
    try:
        return read_spec_toml(path)
    except SpecFileError as err:
        raise UsageError("--spec", err.requirement) from None
    except OptionError as err:
        raise UsageError("--spec", f"{path}: {err.render(str)}") from None


def _flag(name: str) -> str:
    return OPTION_BY_NAME[name].flag if name in OPTION_BY_NAME else name
