"""Measured runs (carving.tracks): reading, analysis, comparison with the model, bad input.

The test data are honest stand-ins for measured runs (no public track of a carved run is
available offline): runs of the model itself with a skier preset, sampled like a GNSS
receiver with white position noise of published size (carving.tracks.synthetic: 5 cm at
10 Hz for a differential racing receiver, Supej et al. 2020 and Gilgien et al. 2014), and
hand-made tracks of known geometry (circular arcs at constant speed).
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

import carving
from carving.cli.main import main
from carving.model.parameters import ModelParameters
from carving.model.presets import downhill, giant_slalom
from carving.tracks import synthetic
from carving.tracks.analysis import analyse_track
from carving.tracks.errors import TrackError
from carving.tracks.slope import plane

G = 9.81


def _run(skier, slope_deg: float, v0: float, turns: int) -> carving.RunResult:
    setup = carving.RunSetup(
        parameters=ModelParameters(slope_deg, 0.04, skier.sidecut_parameter),
        initial_speed=v0,
        turns=turns,
        skier=skier,
    )
    return carving.simulate_run(setup)


@pytest.fixture(scope="module")
def gs_run() -> carving.RunResult:
    """GS skis (R_sc = 30 m, L_g = 400 m) on 10°, 6 turns: turns of 3-4 s."""
    return _run(giant_slalom(), 10.0, 0.6, 6)


def _truth(run: carving.RunResult) -> list[dict[str, float]]:
    sc = run.scales
    return [
        {
            "R_min_m": sc.length_m(t.summary.R_min),
            "v_mean_kmh": sc.speed_kmh(t.summary.time_mean_v),
            "g_max": t.summary.g_max,
            "duration_s": sc.time_s(t.summary.duration),
        }
        for t in run.turns
    ]


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_10hz_recovers_simulated_turns(gs_run, tmp_path, noise):
    """At 10 Hz with 0 or 5 cm of noise the complete turns' R min, mean v, g max and
    duration are those of the simulated run, within the smoothing's bias and the noise."""
    track = synthetic.synthetic_track(gs_run, 10.0, noise, seed=3)
    path = tmp_path / "run.gpx"
    synthetic.write_gpx(track, path)
    a = analyse_track(path)
    assert len(a.turns) == len(gs_run.turns)
    assert a.slope.slope_deg == pytest.approx(10.0, abs=0.05)
    assert a.slope.fall_line_azimuth_deg == pytest.approx(synthetic.EXAMPLE_AZIMUTH_DEG, abs=0.5)
    truth = _truth(gs_run)
    for measured, true in zip(a.turns[1:-1], truth[1:-1], strict=True):
        assert measured.complete
        assert measured.v_mean_kmh == pytest.approx(true["v_mean_kmh"], rel=0.01)
        assert measured.R_min_m == pytest.approx(true["R_min_m"], rel=0.08)
        assert measured.g_max == pytest.approx(
            true["g_max"], rel=0.08
        )  # the 1 s window flattens the peak
        # a turn ends at a sample: within a step and the shift of the smoothed edge change
        assert measured.duration_s == pytest.approx(true["duration_s"], abs=0.35)
        assert 10.0 < measured.beta_start_deg < 30.0 and 150.0 < measured.beta_end_deg < 170.0


def test_a_turn_ends_where_the_next_starts(gs_run, tmp_path):
    """A turn's end quantities are taken at the sample where the next turn starts (its end
    time): its end speed is the next turn's start speed, and the turns' path lengths and
    drops add up to the whole track's (no sample between two turns is lost)."""
    track = synthetic.synthetic_track(gs_run, 10.0, 0.0, seed=3)
    path = tmp_path / "run.gpx"
    synthetic.write_gpx(track, path)
    a = analyse_track(path)
    k = a.kinematics
    for this, nxt in itertools.pairwise(a.turns):
        assert this.end_s == nxt.start_s
        assert this.v_end_kmh == nxt.v_start_kmh
        j = int(np.searchsorted(k.t, this.end_s))  # the shared sample
        assert this.v_end_kmh == pytest.approx(float(k.speed[j]) * 3.6, rel=1e-12)
    total_length = float(k.path_length[-1] - k.path_length[0])
    assert sum(t.path_length_m for t in a.turns) == pytest.approx(total_length, rel=1e-12)
    frame = np.vstack([a.slope.e_x, a.slope.e_y, a.slope.normal])
    first, last = ((np.array([k.x[i], k.y[i], k.z[i]]) @ frame)[2] for i in (0, -1))
    assert sum(t.drop_m for t in a.turns) == pytest.approx(first - last, rel=1e-9)
    assert a.turns[-1].end_s == float(k.t[-1])


def test_1hz_recovers_speeds_not_radii(tmp_path):
    """A 1 Hz watch-like track (30 cm noise) of DH turns (5 s): the turns and mean speeds
    are found; R and g need more samples per turn than 1 Hz gives (not asserted)."""
    run = _run(downhill(), 12.0, 0.6, 4)
    track = synthetic.synthetic_track(run, 1.0, 0.3, seed=5)
    path = tmp_path / "run.csv"
    synthetic.write_csv(track, path)
    a = analyse_track(path)
    assert len(a.turns) == len(run.turns)
    for measured, true in zip(a.turns[1:-1], _truth(run)[1:-1], strict=True):
        assert measured.v_mean_kmh == pytest.approx(true["v_mean_kmh"], rel=0.03)


def _arcs(radius: float, speed: float, n_arcs: int, rate: float, slope_deg: float) -> np.ndarray:
    """Semicircles of one radius linked down the fall line, bulging left and right
    alternately, run at constant speed: (t, x, y) on the slope."""
    period = math.pi * radius / speed
    t = np.arange(0.0, n_arcs * period, 1.0 / rate)
    k = np.floor(t / period)
    phi = -math.pi / 2 + speed * (t - k * period) / radius
    side = np.where(k % 2 == 0, 1.0, -1.0)
    x = side * radius * np.cos(phi)
    y = (2 * k + 1) * radius + radius * np.sin(phi)
    return np.column_stack([t, x, y])


def test_circular_arcs_give_exact_radius_and_g_force(tmp_path):
    """Arcs of R = 15 m at 12 m/s on a 15° plane: R, v and the g-force at the apex of
    every turn (β = 90°) are exact: g = sqrt(cos²α + (v²/(g R))²) (the force of the snow
    across the motion); the balance implies tan Φ = v²/(g R cos α) there (eq. turn-phi)."""
    R, v, alpha = 15.0, 12.0, 15.0
    txy = _arcs(R, v, 5, 50.0, alpha)
    enu = plane(alpha, 30.0).from_frame(np.column_stack([txy[:, 1], txy[:, 2], 0 * txy[:, 0]]))
    path = tmp_path / "arcs.csv"
    rows = "\n".join(
        f"{t:.4f},{e:.6f},{n:.6f},{u:.6f}" for t, (e, n, u) in zip(txy[:, 0], enu, strict=True)
    )
    path.write_text("time,x,y,z\n" + rows + "\n")
    a = analyse_track(path)
    assert len(a.turns) == 5
    assert a.slope.slope_deg == pytest.approx(alpha, abs=1e-3)
    ca, sa = math.cos(math.radians(alpha)), math.sin(math.radians(alpha))
    g_apex = math.hypot(ca, v * v / (G * R))
    phi_apex = math.degrees(math.atan(v * v / (G * R * ca)))
    assert g_apex > ca  # the check can fail: the turn's own load
    for t in a.turns[1:-1]:
        assert t.R_min_m == pytest.approx(R, rel=0.015)  # the cubic over 0.8 rad of arc: 1.2 %
        assert t.v_mean_kmh == pytest.approx(v * 3.6, rel=1e-3)
        assert t.beta_start_deg == pytest.approx(0.0, abs=5.0)
        assert t.beta_end_deg == pytest.approx(180.0, abs=5.0)
        # the largest g-force of an arc is at its end, where gravity adds: sqrt(ca² + (v²/gR + sa)²)
        assert t.g_max == pytest.approx(
            math.hypot(ca, v * v / (G * R) + sa), rel=0.03
        )  # smoothed join
    # along every interior arc, away from its ends: g = sqrt(cos²α + (v²/(gR) − sin α cos β)²)
    from carving.tracks.turns import implied_inclination, traverse_angle

    k = a.kinematics
    for a0, b0, sign in list(a.segmentation.spans())[1:-1]:
        beta = traverse_angle(k.heading[a0:b0], sign)
        inner = (beta > math.radians(30.0)) & (beta < math.radians(150.0))
        exact = np.hypot(ca, v * v / (G * R) - sa * np.cos(beta[inner]))
        np.testing.assert_allclose(k.g_force[a0:b0][inner], exact, rtol=0.015)
        phi, g_implied = implied_inclination(
            k.speed[a0:b0][inner],
            k.curvature[a0:b0][inner],
            beta[inner],
            k.slope_deg[a0:b0][inner],
            G,
        )
        # the balance's g-force is the measured one: both are the force across the motion
        np.testing.assert_allclose(g_implied, k.g_force[a0:b0][inner], rtol=2e-3)
        at_apex = np.argmin(np.abs(beta[inner] - math.pi / 2))
        assert math.degrees(phi[at_apex]) == pytest.approx(phi_apex, abs=0.5)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _csv(rows) -> str:
    return "time,x,y,z\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n"


@pytest.mark.parametrize(
    ("name", "text", "words"),
    [
        ("no.csv", "a,b\n1,2\n", "is not a track"),
        ("short.csv", _csv([(i, i, 0, -i) for i in range(5)]), "at least 20"),
        (
            "noele.csv",
            "time,lat,lon\n" + "".join(f"{i},47,11\n" for i in range(30)),
            "no elevation",
        ),
        ("dup.csv", _csv([(min(i, 10), i, 0, -i) for i in range(30)]), "duplicated timestamps"),
        ("back.csv", _csv([(i if i != 15 else 3, i, 0, -i) for i in range(30)]), "go backwards"),
        ("line.csv", _csv([(0.1 * i, i, 2 * i, -i) for i in range(40)]), "no turns"),
        ("bad.gpx", "<gpx><trk></gpx", "is not a GPX file"),
        (
            "empty.gpx",
            '<?xml version="1.0"?><gpx version="1.1" creator="x"></gpx>',
            "no track points",
        ),
    ],
)
def test_bad_tracks_get_one_clear_line(tmp_path, capsys, name, text, words):
    path = _write(tmp_path / name, text)
    with pytest.raises(TrackError, match=words):
        analyse_track(path)
    assert main(["track", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and name in lines[0]


def test_arc_without_edge_change_has_no_turns(tmp_path):
    """One arc never changes edge: no turns to analyse."""
    txy = _arcs(15.0, 12.0, 1, 10.0, 15.0)
    enu = plane(15.0, 0.0).from_frame(np.column_stack([txy[:, 1], txy[:, 2], 0 * txy[:, 0]]))
    rows = [(t, *p) for t, p in zip(txy[:, 0], enu, strict=True)]
    path = _write(tmp_path / "one.csv", _csv(rows))
    with pytest.raises(TrackError, match="no turns"):
        analyse_track(path)


@pytest.mark.parametrize(
    ("command", "setting", "words", "flags"),
    [
        ("track", ["--hysteresis", "1"], "has no turns", "(change --hysteresis or --min-turn)"),
        ("track", ["--min-turn", "30"], "has no turns", "(change --hysteresis or --min-turn)"),
        ("track", ["--window", "60"], "is too short for the smoothing window", "(change --window)"),
        ("fit", ["--window", "60"], "is too short for the smoothing window", "(change --window)"),
    ],
)
def test_analysis_errors_name_the_option_to_change(tmp_path, capsys, command, setting, words,
                                                   flags):  # fmt: skip
    """A track that the chosen analysis cannot split or smooth: the one line names the
    file and the options whose values caused it; the API's error lists the settings."""
    gpx = tmp_path / "ex.gpx"
    assert main(["track", "--write-example", str(gpx)]) == 0
    capsys.readouterr()
    assert main([command, str(gpx), *setting]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"carving {command}: error: {gpx.name} {words}"), lines[0]
    assert lines[0].endswith(flags), lines[0]
    from carving.tracks.analysis import TrackOptions

    field = {"--hysteresis": "hysteresis_per_m", "--min-turn": "min_turn_s", "--window": "window_s"}
    with pytest.raises(TrackError) as err:
        analyse_track(gpx, TrackOptions(**{field[setting[0]]: float(setting[1])}))
    assert field[setting[0]] in err.value.options
    assert "--" not in str(err.value)  # the API's message names no command-line option


def test_cli_track_json_csv_plot(tmp_path, capsys):
    gpx = tmp_path / "ex.gpx"
    assert main(["track", "--write-example", str(gpx)]) == 0
    png = tmp_path / "t.png"
    args = ["track", str(gpx), "--sidecut-radius", "30", "--drag-length", "400"]
    assert main([*args, "--json", "-", "--plot", str(png)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["points"] == 208 and data["slope_deg"] == pytest.approx(10.0, abs=0.1)
    for t in data["turns"]:
        assert {"R_min_m", "v_mean_kmh", "g_max", "duration_s"} <= set(t)
    assert len(data["model"]["turns"]) == len(data["turns"])
    assert png.stat().st_size > 10_000
    assert main(["track", str(gpx), "--csv", "-"]) == 0
    assert capsys.readouterr().out.startswith('"t_s","turn",')
    assert main(["track", str(gpx), "--window", "0"]) == 2
    assert "--window" in capsys.readouterr().err
    assert main(["fit", str(gpx), "--json", "-"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert {"mu", "mu_interval", "drag_length_m", "drag_length_interval_m"} <= set(fit)


def _kinematics_with(curvature: np.ndarray, rate: float = 10.0):
    from carving.tracks.kinematics import Kinematics

    n = curvature.size
    z = np.zeros(n)
    return Kinematics(
        np.arange(n) / rate, z, z, z, z + 10.0, z, curvature, z, z, z, z + 1.0, z, z, z + 10.0, G
    )


@pytest.mark.parametrize(("blip_s", "turns"), [(0.5, 2), (0.7, 4)])
def test_short_blips_of_the_other_sign_do_not_split_a_turn(blip_s, turns):
    """A blip of the other curvature shorter than the shortest turn (0.6 s) is merged into
    its turn; one longer than it is a turn of its own (both sides of the bound)."""
    from carving.tracks.turns import segment

    rate = 10.0
    left, right = np.full(40, 0.05), np.full(40, -0.05)
    blip = np.full(round(blip_s * rate), -0.05)
    k = _kinematics_with(np.concatenate([left[:20], blip, left[20:], right]), rate)
    seg = segment(k, min_turn_s=0.6)
    assert len(seg) == turns


def test_hysteresis_ignores_flicker_about_zero():
    """Curvature flickering below the hysteresis (R > 500 m) about zero is no edge change."""
    from carving.tracks.turns import segment

    flicker = 0.001 * np.where(np.arange(40) % 2 == 0, 1.0, -1.0)
    k = _kinematics_with(
        np.concatenate([np.full(40, 0.05), flicker, np.full(40, 0.05), np.full(40, -0.05)])
    )
    assert len(segment(k)) == 2
    assert len(segment(k, hysteresis_per_m=0.0005, min_turn_s=0.0)) > 2


def test_the_track_modules_import_no_optional_dependency_until_used():
    """``carving track`` and ``carving fit`` load gpxpy, fitdecode and pyproj only to read."""
    import subprocess
    import sys

    code = (
        "import sys, carving.cli.track, carving.cli.fit, carving.tracks.analysis; "
        "print(sorted(m for m in ('gpxpy', 'fitdecode', 'pyproj') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_missing_extra_is_named(monkeypatch):
    from carving.model.errors import ParameterError
    from carving.tracks import errors

    def refuse(name: str):
        raise ImportError(name)

    monkeypatch.setattr(errors.importlib, "import_module", refuse)
    with pytest.raises(ParameterError, match=r"pip install -e '\.\[tracks\]'"):
        errors.require("pyproj", "pyproj")


def test_the_fit_report_gives_no_interval_or_correlation_for_a_given_drag_length():
    from carving.cli.fit import format_fit

    data = {"file": "t.gpx", "points": 200, "slope_deg": 10.0, "mu": 0.04,
            "mu_interval": [0.039, 0.041], "drag_length_m": 400.0,
            "drag_length_interval_m": [400.0, 400.0], "confidence": 0.95,
            "rms_residual_ms": 0.4, "correlation_mu_drag_length": 0.0,
            "condition_number": 1.0, "warnings": []}  # fmt: skip
    given = format_fit({**data, "drag_length_fixed": True})
    assert "L_g = 400 m  (given)" in given
    assert "interval 400" not in given and "correlation" not in given
    fitted = format_fit({**data, "drag_length_fixed": False})
    assert "95% interval 400 .. 400 m" in fitted and "correlation(mu, L_g) 0.000" in fitted


def test_the_track_table_says_why_a_turn_has_no_model(tmp_path, capsys):
    """The example is a GS run: SL skis (the default) cannot carve its later turns at their
    entry speeds, above the upper speed limit, and the table says so under its '-'."""
    gpx = tmp_path / "example.gpx"
    assert main(["track", "--write-example", str(gpx)]) == 0
    assert main(["track", str(gpx)]) == 0
    out = capsys.readouterr().out
    assert "      -" in out
    assert "not simulated" in out and "upper speed limit" in out
    assert main(["track", str(gpx), "--sidecut-radius", "30"]) == 0
    assert "not simulated" not in capsys.readouterr().out
