"""``carving figures``: every result figure of the paper, as PNG and PDF files."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from carving.cli.common import UsageError
from carving.io.files import OutputError

#: Where the figures go without --out.
DEFAULT_OUT = "figures-out"
#: File formats (those of :data:`carving.figures.FORMATS`; matplotlib is imported only
#: when the command runs).
FORMATS = ("png", "pdf", "svg")
DEFAULT_FORMATS = ("png", "pdf")

DESCRIPTION = """Reproduce the result figures of the paper (Komissarov 2018) from the model:
each is written to DIR as LABEL.png and LABEL.pdf, named by the paper's figure
label (figure6, figure7, fig-tr-r1, fig-r1, ..., fig-r4; --list shows them all
with their captions), with figures.json beside them: the captions, the files
and the data behind each figure (e.g. how each run ended)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving figures``."""
    p = sub.add_parser(
        "figures",
        help="write every result figure of the paper (PNG and PDF)",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default=DEFAULT_OUT,
        help=f"directory to write into, created if missing (default: {DEFAULT_OUT})",
    )
    p.add_argument(
        "--only",
        metavar="NAME",
        action="append",
        help="make only this figure (repeatable), e.g. fig-r3; see --list",
    )
    p.add_argument(
        "--format",
        dest="formats",
        metavar="FMT",
        action="append",
        choices=FORMATS,
        help=f"file format (repeatable): {', '.join(FORMATS)} "
        f"(default: {' and '.join(DEFAULT_FORMATS)})",
    )
    p.add_argument("--dpi", type=int, metavar="N", default=150, help="PNG resolution (default 150)")
    p.add_argument("--list", action="store_true", help="list the figures and their captions")
    p.set_defaults(handler=main, command_name="figures")


def main(args: argparse.Namespace) -> int:
    """Run ``carving figures``."""
    from carving.figures import FIGURES, figure_names, write_figures
    from carving.figures.registry import MANIFEST

    if args.list:
        for label, spec in FIGURES.items():
            runs = f"  [{', '.join(spec.presets)}]" if spec.presets else ""
            sys.stdout.write(f"{label:12s} {spec.caption.split('. ')[0].rstrip('.')}{runs}\n")
        return 0
    only = args.only
    if only is not None:
        names = figure_names()
        for name in only:
            if name not in FIGURES:
                raise UsageError("--only", f"must be one of {', '.join(names)}, got {name!r}")
    if not 1 <= args.dpi <= 2400:
        raise UsageError("--dpi", f"must be in [1, 2400], got {args.dpi}")
    out = prepare_directory(args.out)
    formats = tuple(dict.fromkeys(args.formats)) if args.formats else DEFAULT_FORMATS
    t0 = time.perf_counter()
    written = write_figures(out, only=only, formats=formats, dpi=args.dpi)
    for w in written:
        files = ", ".join(str(p) for p in w.paths)
        sys.stdout.write(f"{w.label:12s} {w.seconds:6.2f} s  {files}\n")
    sys.stdout.write(
        f"{len(written)} figure(s) in {time.perf_counter() - t0:.1f} s; "
        f"captions and data in {out / MANIFEST}\n"
    )
    return 0


def prepare_directory(path: str) -> Path:
    """Create the output directory (with parents) if missing; a one-line error if it
    cannot be created or written to."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError("--out", f"must be a directory, got the file {path!r}")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise OutputError(
            "--out", f"must be a directory that can be created, got {path!r} ({reason.lower()})"
        ) from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise OutputError("--out", f"must be a writable directory, got {path!r}")
    return p
