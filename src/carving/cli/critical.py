"""``carving critical``: critical slopes α_c,t and α_c, numerically and analytically."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from carving.analysis.critical import (
    DEFAULT_CRITICAL_INCLINATION_DEG,
    SlopeSearch,
    critical_slopes,
    fit_tan_alpha,
)
from carving.cli.common import UsageError, check_eta, check_outputs
from carving.io.files import write_json
from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import check_range
from carving.model.parameters import MAX_ETA, check_friction, check_sidecut_parameter
from carving.model.presets import SKIER_PRESETS, slalom
from carving.model.transitions import Transition

DESCRIPTION = """Critical slopes of pure carving for given K and friction mu:
  alpha_ct  the steepest slope on which a run settles into an asymptotic turn
            (eq. alpha-c), by bisection on the existence of the turn map's fixed point;
  alpha_c   the steepest slope whose asymptotic turn keeps Phi <= Phi_c (eq. cr-angle),
            by Brent's method on the Phi maximum of the asymptotic turn;
  and the analytic estimate of eq. cr-angle (beta = 2 rad, Phi = 66 deg).
With several --mu values it prints a table and the least-squares fit
tan alpha_c = slope * mu + intercept (eqs. cr-angle-SL, cr-angle-DH)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving critical``."""
    p = sub.add_parser(
        "critical",
        help="critical slope angles of pure carving",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--preset", metavar="NAME", help="skier+ski set giving K: SL, GS or DH")
    p.add_argument(
        "--K", metavar="X", help="dynamic sidecut parameter, 0 or in [1e-12, 1000] (default 0.0325)"
    )
    p.add_argument(
        "--mu", nargs="+", metavar="X", help="friction coefficient(s), in [0, 10] (default: 0.04)"
    )
    p.add_argument(
        "--phi-c",
        metavar="DEG",
        help=f"critical inclination Phi_c (default: {DEFAULT_CRITICAL_INCLINATION_DEG:g})",
    )
    p.add_argument("--beta-end", metavar="DEG", help="turn end angle (default 162)")
    p.add_argument("--steering", metavar="DEG", help="steering angle (default 0)")
    p.add_argument("--eta", metavar="X", help=f"angulation ratio, in [1, {MAX_ETA:g}] (default 1)")
    p.add_argument("--root", choices=[r.value for r in RootPolicy], help="root policy")
    p.add_argument(
        "--no-pure-carving", action="store_true", help="skip alpha_ct (faster for tables)"
    )
    p.add_argument("--json", metavar="FILE", help="write the result as JSON ('-': stdout)")
    p.add_argument("--slope", metavar="DEG", help="slope of --critical-steering")
    p.add_argument("--critical-steering", action="store_true",
                   help="the smallest steering angle that lets runs on --slope settle")  # fmt: skip
    p.set_defaults(handler=main, command_name="critical")


def main(args: argparse.Namespace) -> int:
    """Run ``carving critical``."""
    check_outputs(args, {"json": (".json",)})
    if args.preset is not None and args.K is not None:
        raise UsageError("--K", "cannot be combined with --preset")
    if args.preset is not None:
        names = {n.lower(): n for n in SKIER_PRESETS}
        if args.preset.lower() not in names:
            raise UsageError(
                "--preset", f"must be one of {', '.join(SKIER_PRESETS)}, got {args.preset!r}"
            )
        K = SKIER_PRESETS[names[args.preset.lower()]]().sidecut_parameter
    else:
        K = slalom().sidecut_parameter if args.K is None else check_sidecut_parameter(args.K)
    mus = [0.04] if args.mu is None else [check_friction(m) for m in args.mu]
    phic = (
        DEFAULT_CRITICAL_INCLINATION_DEG
        if args.phi_c is None
        else check_range(
            "--phi-c", args.phi_c, 0.0, 90.0, low_open=True, high_open=True, unit="deg"
        )
    )
    beta_end = (
        162.0
        if args.beta_end is None
        else check_range(
            "turn_end_deg", args.beta_end, 90.0, 180.0, low_open=True, high_open=True, unit="deg"
        )
    )
    transition = Transition(0.0 if args.steering is None else args.steering)
    transition.check_turn_end(beta_end)
    search_kw: dict[str, Any] = {
        "turn_end_deg": beta_end,
        "transition": transition,
        "balance": BalanceLaw(1.0 if args.eta is None else check_eta(args.eta)),
        "root_policy": RootPolicy.parse(args.root or "physical"),
    }
    if args.critical_steering or args.slope is not None:
        from carving.cli.critical_steering import steering_main

        return steering_main(args, K, mus, search_kw)
    rows = [
        critical_slopes(
            SlopeSearch(K, mu, **search_kw), phic, pure_carving=not args.no_pure_carving
        )
        for mu in mus
    ]
    if len(rows) == 1:
        data: dict[str, Any] = rows[0].to_dict()
    else:
        good = [r for r in rows if r.alpha_c_deg is not None]
        alphas = [float(r.alpha_c_deg) for r in good if r.alpha_c_deg is not None]
        # A fit needs two distinct frictions (--mu 0 0 gives one twice: no fit).
        distinct = len({r.friction for r in good}) >= 2
        fit = fit_tan_alpha([r.friction for r in good], alphas) if distinct else None
        data = {
            "K": K,
            "critical_inclination_deg": phic,
            "table": [r.to_dict() for r in rows],
            "fit": None if fit is None else fit.to_dict(),
        }
    if args.json is not None:
        write_json(data, args.json)
    if args.json != "-":
        sys.stdout.write(format_critical(K, phic, rows, data.get("fit")))
    return 0


def format_critical(K: float, phic: float, rows: list[Any], fit: dict[str, float] | None) -> str:
    """A readable table of critical slopes, the unit of each column under its name.

    (The Φ maximum of the asymptotic turn at α_c is Φ_c by the definition of α_c, so it
    has no column; the JSON keeps it as a check.)
    """
    from carving.cli.common import terminal_text

    def deg(x: float | None) -> str:
        return f"{x:9.4f}" if x is not None else f"{'-':>9}"

    lines = [
        f"critical slopes for K = {K:.4g}, Phi_c = {phic:g} deg",
        f"{'mu':>6} {'alpha_ct':>9} {'alpha_c':>9} {'analytic':>9}",
        f"{'[-]':>6} {'[deg]':>9} {'[deg]':>9} {'[deg]':>9}",
    ]
    for r in rows:
        lines.append(
            f"{r.friction:6.3f} {deg(r.alpha_ct_deg)} {deg(r.alpha_c_deg)} "
            f"{deg(r.alpha_c_analytic_deg)}"
        )
    lines.append(
        "  alpha_ct: steepest slope with an asymptotic turn; alpha_c: steepest whose "
        "asymptotic turn keeps Phi <= Phi_c; analytic: alpha_c by eq. cr-angle"
    )
    if fit is not None:
        lines.append(
            f"fit: tan alpha_c = {fit['slope']:.4f} mu + {fit['intercept']:.4f} "
            f"(rms residual {fit['rms_residual']:.2g})"
        )
    return terminal_text("\n".join(lines) + "\n")
