"""``carving limits``: speed limits, the root structure of ICE and the inclination limits."""

from __future__ import annotations

import argparse
from typing import Any

from carving.analysis.inclination_limits import (
    inclination_for_g_force,
    penetration_limit_mm,
    shear_inclination_limit_deg,
    ski_bending_limit,
    snow_preset,
    snow_shear_constant,
)
from carving.analysis.speed_limits import (
    critical_traverse,
    half_circle_closing_slope_deg,
    ice_roots,
    speed_limits,
)
from carving.cli.common import (
    UsageError,
    add_skier_options,
    add_slope_options,
    build_parameters,
    build_skier,
    check_eta,
    check_outputs,
    check_preset_name,
    is_skier_preset,
    write_text,
)
from carving.io.files import write_json
from carving.model.balance import BalanceLaw
from carving.model.errors import ParameterError, check_range
from carving.model.parameters import (
    MAX_SPEED,
    ModelParameters,
    SkierSki,
    check_sidecut_parameter_with,
    check_skier_value,
)
from carving.model.presets import skier_preset

DESCRIPTION = """Speed limits of carving (paper sec. "SL") and limits on the inclination
(sec. "top-angle") for a skier on a slope: V_sc and V_sc(eta) (eqs. cc1d,
upper-limit-ang), the Upper-C condition (cc2d, cc3d), fully rounded turns (cc4d),
the half-circle window (cc5d) and the slope where it closes, V_sc/V_g (cc6d);
for a speed above V_sc the critical traverse angle and inclination (cc2da); the
roots of ICE at given (a, b) (figure 7); the inclination at which the skis bend
to their length (appendix RBS), at which the g-force reaches --max-g, and at
which the snow shears (eqs. e-cond, Phi-cond)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``carving limits``."""
    p = sub.add_parser(
        "limits",
        help="speed and inclination limits of carving",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--preset", metavar="NAME", help="skier+ski set: SL (default), GS or DH")
    add_slope_options(p, "15")
    add_skier_options(p)
    p.add_argument("--eta", metavar="X", help="angulation ratio η (default 1)")
    v = p.add_mutually_exclusive_group()
    v.add_argument(
        "--speed",
        metavar="X",
        help="a speed above V_sc [V_sc]: where balance is lost (eq. cc2da)",
    )
    v.add_argument("--speed-kmh", metavar="X", help="the same in km/h")
    p.add_argument(
        "--beta",
        metavar="DEG",
        help="traverse angle for the Upper-C speed (default: 54)",
    )
    p.add_argument("--a", metavar="X", help="a = v²/(g R_sc cos α) for the roots")
    p.add_argument("--b", metavar="X", help="b = −cos β tan α for the roots")
    p.add_argument("--max-g", metavar="X", help="g-force limit (default: 3)")
    p.add_argument("--snow", metavar="NAME", help="race-track (default) or sledge")
    p.add_argument("--json", metavar="FILE", help="write the limits as JSON ('-': stdout)")
    p.set_defaults(handler=main, command_name="limits")


def main(args: argparse.Namespace) -> int:
    """Run ``carving limits``."""
    check_outputs(args, {"json": (".json",)})
    check_preset_name(args.preset)
    if args.preset is not None and not is_skier_preset(args.preset):
        raise UsageError(
            "--preset", f"must be a skier+ski set (SL, GS, DH) here, got {args.preset!r}"
        )
    base = skier_preset(args.preset or "SL")
    _check_K_dimensions(args, base)
    skier = build_skier(args, base)
    params = build_parameters(args, ModelParameters(15.0, 0.04, base.sidecut_parameter), skier)
    law = BalanceLaw(1.0 if args.eta is None else check_eta(args.eta))
    sl = speed_limits(params, law)
    scales = skier.scales(params.slope_deg) if skier is not None else None
    data: dict[str, Any] = {
        "slope_deg": params.slope_deg,
        "friction": params.friction,
        "K": params.sidecut_parameter,
        "speed_limits": sl.to_dict(scales),
    }
    beta = 54.0 if args.beta is None else check_range("--beta", args.beta, 0.0, 180.0, unit="deg")
    data["upper_c"] = {"beta_deg": beta, "min_speed": sl.upper_c_speed(beta)}
    if scales is not None:
        data["upper_c"]["min_speed_kmh"] = scales.speed_kmh(sl.upper_c_speed(beta))
    data["half_circle_closes_at_deg"] = half_circle_closing_slope_deg(law)
    speed = None if args.speed is None else _check_speed("speed", args.speed)
    if args.speed_kmh is not None:
        if scales is None:
            raise UsageError("--speed-kmh", "needs the dimensional scales")
        kmh = check_range("--speed-kmh", args.speed_kmh, 0.0, low_open=True, unit="km/h")
        top = MAX_SPEED * scales.carving_speed_kmh
        if kmh > top:
            raise ParameterError("--speed-kmh", f"must be in (0, {top:.6g}] [km/h], got {kmh:.6g}")
        speed = kmh / scales.carving_speed_kmh
    if speed is not None:
        ct = critical_traverse(params, speed, law)
        data["critical_traverse"] = {
            "speed": ct.speed,
            "beta_c_deg": ct.beta_c_deg,
            "phi_c_deg": ct.phi_c_deg,
            "b_c": ct.b_c,
            "xi_c": ct.xi_c,
        }
    if (args.a is None) != (args.b is None):
        raise UsageError("--a", "and --b must be given together")
    if args.a is not None:
        a, b = check_range("a", args.a, 0.0, low_open=True), check_range("b", args.b)
        roots = ice_roots(a, b)
        data["roots"] = {
            "a": a,
            "b": b,
            "count": len(roots),
            "xi": list(roots),
            "R": [1.0 / x for x in roots],
        }
    gmax = 3.0 if args.max_g is None else args.max_g
    phi_g = inclination_for_g_force(params.slope_deg, gmax)
    incl: dict[str, Any] = {"max_g": float(gmax), "phi_at_max_g_deg": phi_g}
    if skier is not None:
        incl["ski_length_m"] = skier.ski_length
        try:
            bend = ski_bending_limit(skier.ski_length, skier.sidecut_radius)
        except ParameterError as err:
            # the skis bend to their length only when they are shorter than the sidecut
            # circle allows; otherwise the limit does not exist: say so, leave it out
            data.setdefault("omitted", {})["inclination_limits.ski_bending"] = (
                f"no ski-bending limit for l_ski = {skier.ski_length:g} m and R_sc = "
                f"{skier.sidecut_radius:g} m: {err.requirement}"
            )
        else:
            incl.update(
                {
                    "ski_bending_psi_max_exact_deg": bend.psi_max_exact_deg,
                    "ski_bending_psi_max_approx_deg": bend.psi_max_approx_deg,
                    "ski_bending_min_radius": bend.min_radius,
                }
            )
        snow = snow_preset(args.snow or "race-track")
        incl.update(
            {
                "snow": snow.name,
                "penetration_limit_mm": penetration_limit_mm(snow),
                "snow_shear_phi_max_deg": shear_inclination_limit_deg(
                    snow, skier.mass, skier.ski_length, params.slope_deg, skier.gravity
                ),
                "snow_shear_constant": snow_shear_constant(
                    snow, skier.mass, skier.ski_length, params.slope_deg, skier.gravity
                ),
            }
        )
    data["inclination_limits"] = incl
    if args.json is not None:
        write_json(data, args.json)
    if args.json != "-":
        write_text(format_limits(data))
    return 0


def _check_K_dimensions(args: argparse.Namespace, base: SkierSki) -> None:
    """--K with one dimension (given or the preset's L_g): the other it implies must be
    in range; the error names --K, the option the user gave."""
    if args.K is None or args.drag_area is not None or args.air_density is not None:
        return
    if args.sidecut_radius is None:
        L = base.drag_length if args.drag_length is None else args.drag_length
        check_sidecut_parameter_with(args.K, drag_length=check_skier_value("drag_length", L))
    elif args.drag_length is None:
        R = check_skier_value("sidecut_radius", args.sidecut_radius)
        check_sidecut_parameter_with(args.K, sidecut_radius=R)


def _check_speed(name: str, value: object) -> float:
    """A speed above 0 and at most :data:`MAX_SPEED` [V_sc]."""
    v = check_range(name, value, 0.0, low_open=True, unit="V_sc")
    if v > MAX_SPEED:
        raise ParameterError(name, f"must be in (0, {MAX_SPEED:g}] [V_sc], got {v:.6g}")
    return v


def format_limits(d: dict[str, Any]) -> str:
    """A readable report of the limits."""
    s = d["speed_limits"]
    k = s.get("V_sc_kmh")

    def kmh(x: float | None) -> str:
        return "" if k is None or x is None else f" ({x * k:.1f} km/h)"

    out = [
        f"alpha = {d['slope_deg']:g} deg, K = {d['K']:.4g}, eta = {s['eta']:g}",
        f"  carving limit V_sc(eta) = {s['carving_limit']:.4f} V_sc{kmh(s['carving_limit'])}",
        f"  fully rounded turns need v > {s['fully_rounded']:.4f} V_sc"
        f"{kmh(s['fully_rounded'])} (eq. cc4d)",
    ]
    w = s["half_circle_window"]
    out.append(
        "  half-circle window (eq. cc5d): "
        + (f"{w[0]:.4f} < v < {w[1]:.4f} V_sc" if w else "closed")
        + f"; it closes at alpha = {d['half_circle_closes_at_deg']:.2f} deg"
    )
    if s["vsc_over_vg"] is not None:
        out.append(f"  V_sc / V_g = {s['vsc_over_vg']:.4f} (eq. cc6d)")
    u = d["upper_c"]
    out.append(
        f"  Upper-C at beta = {u['beta_deg']:g} deg needs v >= {u['min_speed']:.4f} V_sc"
        f"{kmh(u['min_speed'])} (eq. cc2d)"
    )
    if "critical_traverse" in d:
        c = d["critical_traverse"]
        if c["beta_c_deg"] is None:
            where = "no balance exists at any traverse angle"
        else:
            where = f"balance is lost at beta_c = {c['beta_c_deg']:.3f} deg"
        out.append(
            f"  at v = {c['speed']:.4g} V_sc {where}; Phi_c = {c['phi_c_deg']:.3f} deg (eq. cc2da)"
        )
    if "roots" in d:
        r = d["roots"]
        out.append(
            f"  ICE at a = {r['a']:g}, b = {r['b']:g}: {r['count']} root(s) "
            + ", ".join(f"xi = {x:.6g}" for x in r["xi"])
        )
    i = d["inclination_limits"]
    out.append(f"  g-force {i['max_g']:g} is reached at Phi = {i['phi_at_max_g_deg']:.2f} deg")
    if "ski_bending_psi_max_exact_deg" in i:
        out.append(
            f"  skis ({i['ski_length_m']:g} m) bend to their length at Psi = "
            f"{i['ski_bending_psi_max_exact_deg']:.2f} deg (exact), "
            f"{i['ski_bending_psi_max_approx_deg']:.2f} deg (R = R_sc cos Psi)"
        )
    elif "inclination_limits.ski_bending" in d.get("omitted", {}):
        out.append(f"  {d['omitted']['inclination_limits.ski_bending']}")
    if "snow" in i:
        out.append(
            f"  snow ({i['snow']}): penetration < {i['penetration_limit_mm']:.2f} mm, "
            f"Phi < {i['snow_shear_phi_max_deg']:.2f} deg (eqs. e-cond, Phi-cond)"
        )
    return "\n".join(out) + "\n"
