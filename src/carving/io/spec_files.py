"""Run specifications as TOML files: a flat table of options, read and written atomically.

A file holds the preset and the options that change it, one ``name = value`` a line,
with the names of :data:`carving.model.spec_options.OPTIONS`::

    preset = "15deg"
    slope = 12.0
    turns = 4

It is read with the standard library's ``tomllib`` (``tomli`` before Python 3.11)
and written here: the values are numbers, true/false and names, so the table is
flat and every float is written exactly (``repr``).
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any

from carving.io.files import STDOUT, atomic_write
from carving.model.errors import ParameterError
from carving.model.spec import RunSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


class SpecFileError(ParameterError):
    """A specification file cannot be read or is not TOML (names the file)."""

    def __init__(self, path: str | os.PathLike[str], problem: str) -> None:
        super().__init__("spec", f"must be a readable TOML file, got {str(path)!r} ({problem})")
        self.path = str(path)


#: First line of a written file.
HEADER = "# carving run specification: carving run --spec FILE (options: docs/cli.md)"


def spec_toml(spec: RunSpec) -> str:
    """The TOML text of ``spec``: its preset and options, one a line."""
    lines = [HEADER]
    lines += [f"{name} = {_toml_value(value)}" for name, value in spec.to_mapping().items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)  # finite (the specification checked it): a valid TOML number
    # JSON's escapes (\", \\, \n, \uXXXX) are TOML's basic-string escapes too.
    return json.dumps(str(value))


def parse_spec_toml(text: str) -> RunSpec:
    """The specification of a TOML text (raises :class:`SpecFileError` for bad TOML and
    :class:`carving.model.spec.OptionError` for a bad option)."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SpecFileError("<text>", f"not TOML: {err}") from None
    return RunSpec.from_mapping(table)


def read_spec_toml(path: str | os.PathLike[str]) -> RunSpec:
    """The specification in the TOML file ``path``."""
    try:
        with open(path, "rb") as f:
            table = tomllib.load(f)
    except OSError as err:
        raise SpecFileError(path, err.strerror or type(err).__name__) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise SpecFileError(path, f"not TOML: {err}") from None
    return RunSpec.from_mapping(table)


def write_spec_toml(spec: RunSpec, path: str | os.PathLike[str]) -> None:
    """Write ``spec`` as TOML to ``path`` atomically, or to standard output for ``"-"``."""
    text = spec_toml(spec)
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_write(path) as f:
        f.write(text)
