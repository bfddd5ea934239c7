"""Shared pieces of the command line: the parser, error reporting, skier and slope options.

Errors in what the user typed end the program with one line on standard error
and exit code 2, before anything is computed or written.  The messages are the
Python API's, with the API's parameter names replaced by the option names.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from carving.cli.setup_args import add_options
from carving.io.files import OutputError, check_output_path
from carving.model.errors import ParameterError, check_range
from carving.model.option_names import SPEC_OPTION_OF
from carving.model.parameters import MAX_ETA, ModelParameters, SkierSki
from carving.model.presets import SKIER_PRESETS, preset_names
from carving.model.schedules import is_schedule_text
from carving.model.spec import RunSpec
from carving.model.spec_options import OPTION_BY_NAME, OptionError, replace_word
from carving.model.spec_skier import (
    DIMENSIONAL_OPTIONS,
    parameters_from_options,
    skier_from_options,
)

#: Exit code for bad input.
EXIT_USAGE = 2

#: API parameter names set by command-line options that are not run options (those of
#: ``carving limits``, ``carving critical`` and the solver's budget), by their flags.
COMMAND_LINE_FLAG_OF: dict[str, str] = {
    "snow_shear": "--snow-shear",
    "atol": "--atol",
    "max_evaluations": "--max-evaluations",
    "time_limit_s": "--time-limit",
    "speed": "--speed",
    "a": "--a",
    "b": "--b",
    "traverse_deg": "--beta",
    "critical_inclination_deg": "--phi-c",
    "tolerance": "--tolerance",
    "spec": "--spec",
}

#: API parameter names and the options that set them (the table's home is
#: :mod:`carving.model.option_names`, which the web page uses too).
OPTION_NAMES = {
    **{api: OPTION_BY_NAME[option].flag for api, option in SPEC_OPTION_OF.items()},
    **COMMAND_LINE_FLAG_OF,
}


class UsageError(Exception):
    """Bad input found by the command line itself (option combinations)."""

    def __init__(self, option: str, requirement: str) -> None:
        super().__init__(f"{option} {requirement}")
        self.option = option
        self.requirement = requirement


#: The rule for text on the terminal (tables, reports, help, errors): ASCII only, the
#: paper's symbols spelt as the tables spell them (``alpha``, ``Phi``, ``<v>``), so that
#: every terminal and pipe shows the same text whatever its encoding.  Files (JSON, CSV,
#: figures) keep Unicode.
ASCII_SPELLING = {
    "α": "alpha", "β": "beta", "γ": "gamma", "Δ": "Delta", "η": "eta", "μ": "mu",
    "ξ": "xi", "Φ": "Phi", "φ": "phi", "Ψ": "Psi", "ψ": "psi", "τ": "tau",
    "Θ": "Theta", "θ": "theta", "κ": "kappa", "λ": "lambda", "ρ": "rho", "σ": "sigma",
    "°": " deg", "²": "^2", "³": "^3", "√": "sqrt", "−": "-", "–": "-", "—": "-",
    "⟨": "<", "⟩": ">", "≈": "~", "≤": "<=", "≥": ">=", "≠": "!=", "×": "x",
    "→": "->", "←": "<-", "·": "*", "…": "...", "±": "+-", "∞": "inf",
    "’": "'", "‘": "'", "“": '"', "”": '"', "\u00a0": " ",
}  # fmt: skip
_ASCII_TABLE = str.maketrans(ASCII_SPELLING)


def terminal_text(text: str) -> str:
    """``text`` as the terminal shows it: the symbols of :data:`ASCII_SPELLING` spelt
    out, and any other non-ASCII character escaped (``\\u...``)."""
    spelt = text.translate(_ASCII_TABLE)
    return spelt.encode("ascii", "backslashreplace").decode("ascii")


def write_text(text: str) -> None:
    """Write a report to standard output in :func:`terminal_text`."""
    sys.stdout.write(terminal_text(text))


#: A negative number, also in exponent form, or a signed inf/nan: a value, not a flag.
#: (argparse's own pattern knows only ``-5`` and ``-0.5``, so ``--slope -1e308`` would be
#: "expected one argument".)
NEGATIVE_NUMBER = re.compile(
    r"^-(\d+\.?\d*([eE][-+]?\d+)?|\.\d+([eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE
)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line with exit code 2.

    Numeric options are parsed as text and converted by the model's own
    validators, whose messages give the valid range (argparse's "invalid float
    value" would not).  Every negative number is a value (``--slope -1e308``).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse consults this attribute to tell negative numbers from flags.
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        line = f"{self.prog}: error: {message} (see {self.prog} --help)\n"
        self.exit(EXIT_USAGE, terminal_text(line))

    def format_help(self) -> str:
        return terminal_text(super().format_help())

    def format_usage(self) -> str:
        return terminal_text(super().format_usage())

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        ns, extra = super().parse_known_args(args, namespace)
        for action in self._actions:
            # "--preset=--" leaves an empty list where one value belongs (argparse drops "--").
            # (Append actions hold lists by design.)
            single = action.nargs is None and type(action) is argparse._StoreAction
            if single and isinstance(getattr(ns, action.dest, None), list):
                self.error(f"argument {'/'.join(action.option_strings)}: expected one argument")
        return ns, extra


def option_message(err: ParameterError | OutputError | UsageError) -> str:
    """The error's message with the API parameter named by its option."""
    if isinstance(err, UsageError):
        return str(err)
    if isinstance(err, OptionError):
        return err.render(_flag)
    name = err.parameter
    text = err.requirement
    # The model names other parameters (spec names) and API functions: show them as the
    # command line's options and commands.
    for other in sorted(getattr(err, "mentions", ()), key=len, reverse=True):
        text = replace_word(text, other, _mention(other))
    message = f"{OPTION_NAMES.get(name) or _flag(name)} {text}"
    settings = getattr(err, "options", ())  # a track's analysis settings (TrackError)
    if settings:
        flags = " or ".join(TRACK_OPTION_NAMES.get(s, s) for s in settings)
        message += f" (change {flags})"
    return message


#: The options of ``carving track`` and ``carving fit`` that set the analysis of a track,
#: by the fields of :class:`carving.tracks.analysis.TrackOptions` they set.
TRACK_OPTION_NAMES = {
    "window_s": "--window",
    "hysteresis_per_m": "--hysteresis",
    "min_turn_s": "--min-turn",
}


def _flag(name: str) -> str:
    return OPTION_BY_NAME[name].flag if name in OPTION_BY_NAME else name


#: The API functions that model messages point to, as the command that does the same.
COMMAND_OF = {"simulate_run": "carving run"}


def _mention(name: str) -> str:
    """A name in a model message as the command line says it: a flag or a command."""
    return COMMAND_OF.get(name) or OPTION_NAMES.get(name) or _flag(name)


def check_eta(value: object) -> float:
    """The angulation ratio η of the command line: in [1, :data:`MAX_ETA`].  These
    analyses are in closed form for a constant law: a schedule is refused by name."""
    if isinstance(value, str) and is_schedule_text(value):
        raise ParameterError(
            "eta",
            f"must be a number here: the critical slopes and speed limits are in closed form "
            f"for a constant balance law (a schedule, {value!r}, is for carving run)",
        )
    return check_range("eta", value, 1.0, MAX_ETA)


def fail(prog: str, message: str) -> int:
    """Print a one-line error for ``prog`` and return the usage exit code."""
    sys.stderr.write(terminal_text(f"{prog}: error: {message}\n"))
    return EXIT_USAGE


def add_slope_options(p: argparse.ArgumentParser, slope_default: str | None = None) -> None:
    """Options for the slope and the snow friction (``--slope``, ``--mu``)."""
    add_options(p, "slope", defaults=None if slope_default is None else {"slope": slope_default})


def add_skier_options(p: argparse.ArgumentParser) -> None:
    """Options for the skier and skis (K and the dimensional scales)."""
    add_options(p, "skier")


def check_preset_name(name: str | None) -> None:
    """Raise if ``name`` is not a preset."""
    if name is None:
        return
    names = preset_names()
    if not isinstance(name, str) or name.lower() not in {n.lower() for n in names}:
        raise ParameterError("preset", f"must be one of {', '.join(names)}, got {name!r}")


def is_skier_preset(name: str | None) -> bool:
    """True when ``name`` names a skier+ski set (SL, GS, DH)."""
    return isinstance(name, str) and name.lower() in {n.lower() for n in SKIER_PRESETS}


def _given(args: argparse.Namespace, names: Sequence[str]) -> dict[str, Any]:
    """The options ``names`` given on the command line, converted and checked."""
    given = {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}
    return dict(RunSpec(None, tuple(given.items())).values)


def build_skier(args: argparse.Namespace, base: SkierSki | None) -> SkierSki | None:
    """The skier from the options on top of ``base``; None for a run without drag (K = 0)."""
    values = _given(args, ("K", *DIMENSIONAL_OPTIONS))
    return skier_from_options(values, base or SKIER_PRESETS["SL"]())


def build_parameters(
    args: argparse.Namespace, base: ModelParameters, skier: SkierSki | None
) -> ModelParameters:
    """α, μ and K from the options on top of ``base``, K from the skier."""
    return parameters_from_options(_given(args, ("slope", "mu")), base, skier)


def check_outputs(args: argparse.Namespace, spec: dict[str, tuple[str, ...]]) -> None:
    """Validate every output path option before any work (``spec``: dest -> suffixes)."""
    for dest, suffixes in spec.items():
        value = getattr(args, dest, None)
        if value is None or (value == "-" and dest in ("json", "csv", "save_spec")):
            continue  # these may go to standard output; a file is needed otherwise
        check_output_path("--" + dest.replace("_", "-"), value, suffixes)
