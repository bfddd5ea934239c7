"""The options that describe a run, for ``carving run`` and ``carving cycle``.

They are generated from the run specification's option table
(:data:`carving.model.spec_options.OPTIONS`): each option ``name`` becomes the flag
``--name`` (underscores as dashes) with the table's unit, range and default in its
help.  The values stay text here; the specification converts and checks them.
"""

from __future__ import annotations

import argparse
import re
import textwrap
from collections.abc import Iterable, Mapping

from carving.model.spec_options import OPTION_BY_NAME, OPTIONS, Option

#: Titles and descriptions of the option groups in ``--help``.
GROUPS = {
    "slope": ("slope and snow", None),
    "terrain": (
        "terrain (a slope whose steepness varies down the fall line; docs/terrain.md)",
        "A profile along the fall line, uniform across the slope; the run starts at its "
        "start and the scales use --slope as the reference slope.",
    ),
    "skier": (
        "skier and skis",
        "K = R_sc / L_g sets the dimensionless run; R_sc and L_g = 2m/(C_d A rho) set the "
        "scales. Give --K alone (L_g of the preset, 400 m by default), or --sidecut-radius "
        "with --drag-length or with --mass/--drag-area/--air-density.",
    ),
    "run": ("the run", None),
    "limits": ("limits (a turn ends when one is reached)", None),
    "solver": ("solver", None),
}


def option_help(opt: Option, default: str | None = None) -> str:
    """Help of an option: its symbol and unit, what it sets, valid range and default
    (``default`` replaces the table's)."""
    head = " ".join(x for x in (opt.symbol, f"[{opt.unit}]" if opt.unit else "") if x)
    words = _flags(opt.help)
    if head:
        words = f"{head}: {words}"
    if opt.kind != "bool":
        valid = opt.range_text()
        words += f"; {'in ' if valid[0] in '([' else ''}{valid}"
    shown = opt.default_text() if default is None else default
    if shown != "-" and opt.kind != "bool":
        words += f" (default: {shown})"
    return words.replace("%", "%%")


def _flags(text: str) -> str:
    """``text`` with the options named in backticks shown as their flags."""
    return re.sub(
        r"`(\w+)`",
        lambda m: OPTION_BY_NAME[m[1]].flag if m[1] in OPTION_BY_NAME else m[0],
        text,
    )


def add_option(
    container: argparse._ActionsContainer, opt: Option, default: str | None = None
) -> None:
    """Declare ``opt`` as ``--name`` (a flag for a true/false option); not given: None."""
    if opt.kind == "bool":
        container.add_argument(
            opt.flag, dest=opt.name, action="store_true", default=None, help=option_help(opt)
        )
        return
    metavar = opt.metavar
    if opt.kind == "choice" and not callable(opt.choices):
        metavar = "{" + ",".join(opt.valid_choices()) + "}"
    container.add_argument(opt.flag, dest=opt.name, metavar=metavar, help=option_help(opt, default))


def add_options(
    parser: argparse.ArgumentParser,
    group: str,
    names: Iterable[str] | None = None,
    defaults: Mapping[str, str] | None = None,
) -> None:
    """Declare the options of a table group (or only ``names`` of it) in an argument group."""
    title, description = GROUPS[group]
    # Wrapped here: the commands' raw description formatter keeps group texts as given.
    text = None if description is None else textwrap.fill(description, 76, break_on_hyphens=False)
    g = parser.add_argument_group(title, text)
    wanted = None if names is None else set(names)
    for opt in OPTIONS:
        if opt.group == group and (wanted is None or opt.name in wanted):
            add_option(g, opt, (defaults or {}).get(opt.name))


def add_run_options(p: argparse.ArgumentParser, defaults: Mapping[str, str] | None = None) -> None:
    """Every option of the run specification, ``--spec`` and ``--save-spec``.

    ``defaults`` replaces the shown default of some options (text), for a command whose
    own default differs from a run's.
    """
    from carving.model.presets import RUN_PRESETS

    runs = ", ".join(RUN_PRESETS)
    preset = OPTION_BY_NAME["preset"]
    p.add_argument(
        preset.flag,
        dest=preset.name,
        metavar=preset.metavar,
        help=f"start from a paper run ({runs}) or a skier+ski set (SL, GS, DH) "
        f"(default: {preset.default}); the other options change it",
    )
    p.add_argument(
        "--spec",
        metavar="FILE",
        help="read the run's options from a TOML file (as --save-spec writes it); options "
        "given here too override the file's",
    )
    p.add_argument(
        "--save-spec",
        metavar="FILE",
        help="write the run's options as a TOML file (.toml; '-': standard output): the "
        "preset and the options that change it",
    )
    for group in GROUPS:
        add_options(p, group, defaults=defaults)


def option_reference_markdown() -> str:
    """The option reference of ``docs/cli.md`` (a table per group), from the table."""

    def cell(text: str) -> str:
        return (text or "-").replace("|", "\\|")

    lines = []
    for group, (title, _desc) in {"preset": ("preset", None), **GROUPS}.items():
        lines += [
            f"**{title}**",
            "",
            "| option | key | meaning | symbol | unit | valid | default |",
            "|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| `{o.flag}` | `{o.name}` | {cell(o.help)} | {cell(o.symbol)} | {cell(o.unit)} | "
            f"{cell(o.range_text())} | {cell(o.default_text())} |"
            for o in OPTIONS
            if o.group == group
        ]
        lines.append("")
    return "\n".join(lines)
