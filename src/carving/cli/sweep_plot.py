"""``carving sweep-plot``: draw a variable of a study over one or two swept options."""

from __future__ import annotations

import argparse

from carving.cli.common import UsageError, check_outputs

DESCRIPTION = """Draw one variable of a study's output (Zarr, NetCDF or Parquet) as a line over
--x, or as a heat map with contours over --x and --y; every other swept option is fixed
with --sel NAME=VALUE.  Where the variable does not exist (e.g. no asymptotic turn) the
region is shaded and named."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving sweep-plot``."""
    p = sub.add_parser("sweep-plot", help="plot a study's variable (line or heat map)",
                       description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("store", metavar="STORE", help="a study's output")
    p.add_argument("var", metavar="VAR", help="the variable drawn (e.g. v_end_kmh)")
    p.add_argument("--x", metavar="NAME", help="coordinate along x (default: the first)")
    p.add_argument("--y", metavar="NAME", help="coordinate along y: a heat map")
    p.add_argument("--sel", action="append", default=[], metavar="NAME=VALUE",
                   help="fix another coordinate")  # fmt: skip
    p.add_argument("--out", required=True, metavar="FILE", help="the figure (.png, .pdf, .svg)")
    p.set_defaults(handler=main, command_name="sweep-plot")


def main(args: argparse.Namespace) -> int:
    """Run ``carving sweep-plot``."""
    import os

    from carving.model.errors import ParameterError
    from carving.plotting.run import save_figure
    from carving.plotting.sweep import plot_sweep
    from carving.studies.stores import open_results, stored_study

    check_outputs(args, {"out": (".png", ".pdf", ".svg")})
    sel = {}
    for text in args.sel:
        name, eq, value = text.partition("=")
        if not eq or not name.strip():
            raise UsageError("--sel", f"must be NAME=VALUE, got {text!r}")
        if name.strip() in sel:
            raise UsageError("--sel", f"gives {name.strip()} more than once")
        sel[name.strip()] = value.strip()
    if (
        not os.path.exists(args.store)
        or stored_study(__import__("pathlib").Path(args.store)) is None
    ):
        raise UsageError("STORE", f"must be the output of carving sweep, got {args.store!r}")
    ds = open_results(args.store)
    if args.var not in ds.data_vars:
        raise UsageError(
            "VAR", f"must be one of {', '.join(sorted(ds.data_vars))}, got {args.var!r}"
        )
    dims = [d for d in ds[args.var].dims if d not in sel and d != args.y]
    x = args.x or (dims[0] if dims else None)
    if x is None:
        raise UsageError("--x", "is needed: every coordinate is fixed by --sel")
    coords = [str(d) for d in ds[args.var].dims]
    for flag, name in (("--x", x), ("--y", args.y), *(("--sel", n) for n in sel)):
        if name is not None and name not in coords:
            raise UsageError(
                flag, f"must be a coordinate of {args.var} ({', '.join(coords)}), got {name!r}"
            )
    if args.y is not None and args.y == x:
        raise UsageError("--y", f"must differ from --x, got {x!r} twice")
    for flag, name in (("--x", x), ("--y", args.y)):
        if name in sel:
            raise UsageError(flag, f"must not also be fixed by --sel, got {name!r}")
    try:
        fig = plot_sweep(ds, args.var, x, args.y, sel)
    except ParameterError as err:  # a --sel value the store does not hold
        if err.parameter not in sel:
            raise
        raise UsageError(f"--sel {err.parameter}", err.requirement) from None
    save_figure(fig, args.out)
    return 0
