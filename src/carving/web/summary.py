"""The summary panel's numbers: how the run ended, its speeds, its asymptotic turn and the
critical slopes, each dimensionless with its dimensional value beside (km/h, m, s, g).

Each section is a title and rows of (quantity, dimensionless value, dimensional value);
the page's script draws them as tables (``carving.web.callbacks.APPLY_SCRIPT``; the
critical slopes' section is Markdown, :func:`carving.web.layout.section_table`).  Numbers
come from the analyses (:mod:`carving.analysis.cycle`, :mod:`carving.analysis.critical`,
the speed limits of :mod:`carving.model.setup`); nothing is recomputed here.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from carving.model.parameters import Scales
from carving.model.results import RunResult
from carving.web.runs import Asymptotic, Critical, SpeedWindow


class Row(NamedTuple):
    """One quantity: its name, its value in the model's units, and in everyday units."""

    quantity: str
    value: str
    dimensional: str = ""


class Section(NamedTuple):
    """A titled group of rows, with an optional sentence under the title."""

    title: str
    rows: tuple[Row, ...]
    note: str = ""


def _num(x: float | None, spec: str = ".4g") -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return format(x, spec)


def _speed(quantity: str, v: float | None, sc: Scales | None) -> Row:
    """A speed [V_sc] with km/h beside it when the run has a skier."""
    kmh = "" if sc is None or v is None else f"{sc.speed_kmh(v):.1f} km/h"
    return Row(quantity, f"{_num(v)} V_sc", kmh)


def outcome_section(result: RunResult) -> Section:
    """How the run ended (in words), its last speed, duration and distance."""
    sc = result.scales
    last = result.turns[-1]
    columns = result.turns[-1].samples
    t_end = float(columns.t[-1]) if len(columns) else math.nan
    y_end = float(columns.y[-1]) if len(columns) else math.nan
    done = sum(1 for t in result.turns if t.completed)
    rows = [
        Row("termination", result.status.value.replace("_", " ")),
        Row("turns completed", f"{done} of {result.setup.turns}"),
        _speed("final speed", last.summary.v_end, sc),
        Row(
            "run time",
            f"{_num(t_end)} T_sc",
            "" if sc is None else f"{_num(sc.time_s(t_end), '.1f')} s",
        ),
        Row(
            "distance down the fall line",
            f"{_num(y_end)} R_sc",
            "" if sc is None else f"{_num(sc.length_m(y_end), '.1f')} m",
        ),
        Row("largest g-force", f"{_num(max(t.summary.g_max for t in result.turns), '.3g')} g"),
    ]
    words = result.message
    if not result.completed:
        words += "."
    return Section("How the run ended", tuple(rows), words[0].upper() + words[1:])


def speeds_section(result: RunResult, window: SpeedWindow) -> Section:
    """V_sc and the carving speed window at the start β_ini (eqs. cc1d, cc2d)."""
    sc = result.scales
    st = result.setup
    rows = [
        Row(
            "V_sc = sqrt(g R_sc cos α)",
            "1 V_sc",
            "" if sc is None else f"{sc.carving_speed_kmh:.1f} km/h",
        ),
        _speed("start speed v_ini", st.initial_speed, sc),
        _speed(f"lower speed limit at β = {window.beta_deg:g}°", window.lower, sc),
        _speed(f"upper speed limit at β = {window.beta_deg:g}°", window.upper, sc),
    ]
    if sc is not None:
        rows.append(Row("T_sc = R_sc / V_sc", "1 T_sc", f"{sc.carving_time:.3g} s"))
        rows.append(Row("R_sc", "1 R_sc", f"{sc.sidecut_radius:g} m"))
    note = (
        f"The skier carves at β = {window.beta_deg:g}° between "
        f"{window.lower:.3g} and {window.upper:.3g} V_sc."
        if window.open
        else f"No speed carves at β = {window.beta_deg:g}°: the window is closed."
    )
    return Section("Speeds", tuple(rows), note)


def asymptotic_section(asym: Asymptotic, sc: Scales | None) -> Section:
    """The asymptotic turn (fixed point of the turn map): v_end, multiplier, turns to
    converge and the force budget of eq. s5, or why there is none."""
    a = asym.turn
    if a is None:
        return Section("Asymptotic turn", (), f"The asymptotic turn is {asym.note}.")
    if not a.exists:
        return Section("Asymptotic turn", (), f"There is none: {a.message}.")
    rows = [
        _speed("end speed v*", a.v_end, sc),
        Row(
            "multiplier F'(v*)", _num(a.multiplier), "stable" if abs(a.multiplier or 0) < 1 else ""
        ),
        Row(
            "turns to converge",
            "-" if a.turns_to_converge is None else str(a.turns_to_converge),
            f"within {a.tolerance:g}",
        ),
    ]
    if a.turn is not None:
        s = a.turn.summary
        rows += [
            Row("force budget: geometric ⟨sin β⟩ tan α", _num(s.geometric_term)),
            Row("force budget: friction ⟨μ / cos Φ⟩", _num(s.friction_term)),
            Row("force budget: drag K⟨v²⟩", _num(s.drag_term)),
            Row("largest inclination Φ", f"{_num(s.phi_max_deg, '.3g')}°"),
        ]
    return Section("Asymptotic turn", tuple(rows), a.message[0].upper() + a.message[1:] + ".")


def critical_section(critical: Critical) -> Section:
    """α_c,t and α_c (numerical and the paper's analytic estimate) for these skis and snow."""
    c = critical.slopes
    if c is None:
        return Section("Critical slopes", (), f"α_c,t and α_c are {critical.note}.")

    def deg(x: float | None) -> str:
        return "none" if x is None else f"{x:.3f}°"

    rows = (
        Row("α_c,t: steepest slope with an asymptotic turn", deg(c.alpha_ct_deg)),
        Row(f"α_c: steepest slope with Φ ≤ {c.critical_inclination_deg:g}°", deg(c.alpha_c_deg)),
        Row("α_c, analytic estimate (eq. cr-angle)", deg(c.alpha_c_analytic_deg)),
    )
    return Section(
        "Critical slopes", rows, f"For K = {c.sidecut_parameter:.4g} and μ = {c.friction:.4g}."
    )


def extensions_section(result: RunResult) -> Section | None:
    """The run's finite transitions between turns (docs/transitions.md) and its take-off
    and landing over a terrain profile (docs/terrain.md); None when it has neither."""
    sc = result.scales
    rows: list[Row] = []
    done = [t.transition_after for t in result.turns if t.transition_after is not None]
    if done:
        total = sum(tr.summary.duration for tr in done)
        rows.append(Row("finite transitions", f"{len(done)}"))
        rows.append(Row("time in them", f"{_num(total)} T_sc",
                        "" if sc is None else f"{_num(sc.time_s(total), '.2f')} s"))  # fmt: skip
        skids = sum(1 for tr in done if tr.summary.skidded)
        if skids:
            rows.append(Row("skidded pivots", f"{skids}"))
    off, land = result.takeoff, result.landing
    if off is not None:
        rows.append(Row("take-off (turn, s)", f"turn {off.turn}", f"s = {off.s_m:.2f} m"))
        rows.append(_speed("speed at take-off", off.v, sc))
        rows.append(Row("pitch at take-off", f"{off.pitch_deg:.1f}° below the horizontal"))
    if land is not None:
        where = "landing (s)" if land.landed else "flight passed the profile's end (s)"
        rows.append(Row(where, f"{land.time_s:.2f} s of flight", f"s = {land.s_m:.2f} m"))
        rows.append(Row("fall height of the landing", "", f"{_num(land.fall_height_m, '.3g')} m"))
    if not rows:
        return None
    return Section("Transitions and flight", tuple(rows))
