"""Files of the current run, as ``carving run`` writes them: JSON, CSV and its TOML spec.

Each file is written by the command line's own writers (:func:`carving.io.files.write_run_json`
with the specification under ``"spec"``, :func:`carving.io.files.write_run_csv`,
:func:`carving.io.spec_files.write_spec_toml`) into a temporary directory and served
from there, so that a download equals ``carving run --json/--csv/--save-spec`` for the
same options byte for byte, but for a few comment lines that open the CSV (see below).
The file name holds the run's options (``carving_preset=GS_slope=12.json``), and every
file holds them inside too: the JSON under ``"spec"``, the TOML file is them, and the CSV
opens with them as comment lines (:func:`csv_preamble`)::

    # carving 0.9.0: every sample of a run, in the table after these comment lines ...
    # preset = "GS"
    # slope = 12.0
    "turn","direction","beta_deg",...

``pandas.read_csv(path, comment="#")`` reads the table, and the comment lines without
their ``# `` are the run's TOML specification (``carving run --spec FILE`` runs it again;
:func:`csv_parameters` reads them).

The files are served at ``/download/run.json?QUERY`` (``.csv``, ``.toml``), QUERY being
the page's own URL query, so a download link can be shared like the page.
"""

from __future__ import annotations

import contextvars
import re
import tempfile
from pathlib import Path
from typing import NamedTuple

from carving.analysis.spec_build import BuiltRun
from carving.io.files import write_run_csv, write_run_json
from carving.io.spec_files import parse_spec_toml, spec_toml, write_spec_toml
from carving.model.spec import RunSpec
from carving.web.runs import run_of

#: The kinds of file, with their media types.
KINDS = {"json": "application/json", "csv": "text/csv", "toml": "application/toml"}
#: Longest file name offered [characters] (file systems allow 255 bytes).
MAX_NAME_CHARS = 150
#: What opens a comment line of a CSV download.
COMMENT = "# "


class RunFile(NamedTuple):
    """A file of a run: its suggested name, media type and content."""

    name: str
    media_type: str
    content: bytes


def file_name(built: BuiltRun, kind: str) -> str:
    """``carving_NAME=VALUE_..._NAME=VALUE.KIND``: the run's options in a file name
    (characters other than letters, digits, ``.=-+`` become ``-``; a long name is cut)."""
    words = "_".join(built.spec.to_assignments())
    safe = re.sub(r"[^A-Za-z0-9.=+\-_]", "-", words)
    stem = f"carving_{safe}"[: MAX_NAME_CHARS - len(kind) - 1]
    return f"{stem}.{kind}"


def csv_preamble(built: BuiltRun) -> bytes:
    """The comment lines that open a CSV download: what the file is and how to read it,
    then the run's TOML specification (:func:`carving.io.spec_files.spec_toml`), each
    line behind ``# ``."""
    from carving.web.app import package_version  # the app imports this module

    head = (
        f"carving {package_version()}: every sample of a run, in the table after these "
        'comment lines (pandas: read_csv(FILE, comment="#")); the lines below, without '
        '"# ", are the run\'s parameters:'
    )
    lines = [head, *spec_toml(built.spec).splitlines()]
    return "".join(f"{COMMENT}{line}\n" for line in lines).encode()


def csv_parameters(content: bytes | str) -> RunSpec:
    """The run specification in the comment lines that open a CSV download.

    Raises
    ------
    carving.io.spec_files.SpecFileError
        When they are not a valid specification.
    """
    text = content.decode() if isinstance(content, bytes) else content
    comments = []
    for line in text.splitlines():
        if not line.startswith(COMMENT.rstrip()):
            break  # the table begins
        comments.append(line[len(COMMENT) :])
    return parse_spec_toml("\n".join(comments[1:]) + "\n")


def run_file(built: BuiltRun, kind: str) -> RunFile:
    """The ``kind`` file (``json``, ``csv`` or ``toml``) of the run ``built``.

    Raises
    ------
    KeyError
        For another kind.
    carving.web.runs.TooLargeError
        For a run larger than the page simulates.
    """
    media = KINDS[kind]
    # In a fresh context: a write inside the server's own output transaction (the command
    # line runs every command in one) would wait for the server to exit.
    return contextvars.Context().run(_written, built, kind, media)


def _written(built: BuiltRun, kind: str, media: str) -> RunFile:
    with tempfile.TemporaryDirectory(prefix="carving-web-") as tmp:
        path = Path(tmp) / f"run.{kind}"
        if kind == "toml":
            write_spec_toml(built.spec, path)
        else:
            result = run_of(built)
            if kind == "json":
                write_run_json(result, path, extra={"spec": built.spec.to_mapping()})
            else:
                write_run_csv(result, path)
        content = path.read_bytes()
        if kind == "csv":
            content = csv_preamble(built) + content
        return RunFile(file_name(built, kind), media, content)
