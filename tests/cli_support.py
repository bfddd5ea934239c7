"""Running ``carving`` in-process, for the command-line tests."""

from __future__ import annotations

import pytest

from carving.cli.main import main


def invoke(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[object, str, str]:
    """``carving ARGS`` in-process: (exit code, stdout, stderr)."""
    try:
        rc: object = main([str(a) for a in args])
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err
