"""``carving figures``: every figure of the paper, as PNG and PDF files.

While it writes, SIGTERM (and SIGHUP) raise :class:`SystemExit` and SIGINT
:class:`KeyboardInterrupt`, so that the atomic writer's clean-up runs: a killed
run leaves the previous files or the new ones, and no temporary file.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

from carving.cli.common import UsageError, write_text
from carving.io.files import OutputError
from carving.plotting.style import DEFAULT_DPI, DPI_RANGE

#: Where the figures go without --out.
DEFAULT_OUT = "figures-out"
#: File formats (those of :data:`carving.figures.FORMATS`; matplotlib is imported only
#: when the command runs).
FORMATS = ("png", "pdf", "svg")
DEFAULT_FORMATS = ("png", "pdf")

DESCRIPTION = f"""Draw the figures of the paper (Komissarov 2018) from the model: the eight
schematics (figure1 to figure5, canting, inclination, angulation) and the result
figures (figure6, figure7, fig-tr-r1, fig-r1, ..., fig-r4), then the figures of the
model's extensions (terrain-gradient, terrain-airborne, ext-crossover, ext-skid,
ext-angulation-phases); --list shows them all with their captions.  Each is
written to DIR as LABEL.png ({DEFAULT_DPI} dpi) and LABEL.pdf (TrueType fonts
embedded), with figures.json beside them: the captions, the files and the data
behind each figure (e.g. how each run ended).  With --only, the entries of the
figures made are updated in an existing figures.json."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving figures``."""
    p = sub.add_parser(
        "figures",
        help="write every figure of the paper (PNG and PDF)",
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
    p.add_argument(
        "--dpi",
        type=int,
        metavar="N",
        default=DEFAULT_DPI,
        help=f"PNG resolution, in [{DPI_RANGE[0]}, {DPI_RANGE[1]}] (default {DEFAULT_DPI})",
    )
    p.add_argument("--list", action="store_true", help="list the figures and their captions")
    p.set_defaults(handler=main, command_name="figures")


def main(args: argparse.Namespace) -> int:
    """Run ``carving figures``."""
    with signals_end_cleanly():
        return _main(args)


def _main(args: argparse.Namespace) -> int:
    low, high = DPI_RANGE
    if not low <= args.dpi <= high:
        raise UsageError(
            "--dpi", f"must be in [{low}, {high}] (memory grows as dpi²), got {args.dpi}"
        )
    from carving.figures import FIGURES, figure_names, write_figures
    from carving.figures.registry import MANIFEST

    if args.list:
        for label, spec in FIGURES.items():
            runs = f"  [{', '.join(spec.presets)}]" if spec.presets else ""
            # The caption's first sentence: a full stop before a capital ("eq. str2" and
            # "e.g. that" go on), in the terminal's spelling.
            first = re.split(r"\. (?=[A-Z])", spec.caption)[0].rstrip(".")
            write_text(f"{label:12s} {first}{runs}\n")
        return 0
    only = list(dict.fromkeys(args.only)) if args.only is not None else None
    if only is not None:
        names = figure_names()
        for name in only:
            if name not in FIGURES:
                raise UsageError("--only", f"must be one of {', '.join(names)}, got {name!r}")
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


def _as_signal(signum: int) -> BaseException:
    """What a signal raises inside :func:`signals_end_cleanly`."""
    return KeyboardInterrupt() if signum == signal.SIGINT else SystemExit(128 + signum)


@contextlib.contextmanager
def signals_end_cleanly() -> Iterator[None]:
    """Inside this block SIGTERM and SIGHUP raise SystemExit(128 + signal) and SIGINT
    KeyboardInterrupt, so that the writers' ``finally`` clauses remove their temporary
    files; the previous handlers are restored on leaving.  A signal that is ignored
    stays ignored; outside the main thread, where handlers cannot be set, a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    wanted = [signal.SIGINT, signal.SIGTERM]
    if hasattr(signal, "SIGHUP"):
        wanted.append(signal.SIGHUP)
    received: list[int] = []

    def handle(signum: int, _frame: FrameType | None) -> None:
        received.append(signum)
        raise _as_signal(signum)

    # A signal the caller ignores (nohup, a background job) stays ignored.
    previous = {
        sig: signal.signal(sig, handle)
        for sig in wanted
        if signal.getsignal(sig) is not signal.SIG_IGN
    }
    try:
        yield
    except Exception as err:
        # Extension code may catch the exception a signal raised and raise another
        # (matplotlib's pybind11 bindings turn it into a TypeError that drops the cause).
        if received:
            raise _as_signal(received[0]) from err
        raise
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
