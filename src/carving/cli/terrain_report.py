"""The lines ``carving run`` adds for a run over a terrain profile: the profile, the local
slope at each turn's extrema, the take-off and the landing."""

from __future__ import annotations

from carving.model.results import RunResult


def terrain_lines(result: RunResult) -> list[str]:
    """The profile and the local slope α at each turn's start, extrema and end (empty on
    a plane)."""
    profile = result.setup.terrain
    if profile is None:
        return []
    lines = [
        "",
        f"terrain {profile.name}: {profile.length:.1f} m down the profile (reference slope "
        f"alpha_ref = {result.setup.parameters.slope_deg:g} deg)",
        "turn  s start  s end  local slope alpha [deg]:  start  at R min  at Phi max  "
        "at g max    end",
        "         [m]    [m]",
    ]
    for t in result.turns:
        s = t.slopes
        if s is None:
            continue
        lines.append(
            f"{t.index:4d} {s.s_start_m:8.2f} {s.s_end_m:6.2f} {'':25}{s.slope_start_deg:6.2f}"
            f"  {s.slope_at_R_min_deg:8.2f}  {s.slope_at_phi_max_deg:10.2f}  "
            f"{s.slope_at_g_max_deg:8.2f} {s.slope_end_deg:6.2f}"
        )
    return lines


def flight_lines(result: RunResult) -> list[str]:
    """The take-off and the landing, if the skier left the snow."""
    up, down = result.takeoff, result.landing
    if up is None:
        return []
    lines = [
        f"take-off: turn {up.turn} at s = {up.s_m:.3f} m down the profile (slope "
        f"{up.slope_deg:.2f} deg), {up.across_m:.3f} m across; v = {up.v_ms:.3f} m/s at "
        f"beta = {up.beta_deg:.2f} deg, {up.pitch_deg:.2f} deg below the horizontal"
    ]
    if down is None:
        lines.append("  (--flight follows the flight to the landing)")
    elif down.landed:
        lines.append(
            f"landing: after {down.time_s:.3f} s at s = {down.s_m:.3f} m (slope "
            f"{down.slope_deg:.2f} deg), v = {down.speed_ms:.3f} m/s, normal to the snow "
            f"v_n = {down.normal_speed_ms:.3f} m/s: equivalent fall height "
            f"{down.fall_height_m:.3f} m"
        )
    else:
        lines.append(
            f"flight: passed the end of the profile after {down.time_s:.3f} s without landing"
        )
    return lines
