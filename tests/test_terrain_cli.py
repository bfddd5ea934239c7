"""``carving run --terrain``: files, shapes, outputs and one-line errors (docs/terrain.md)."""

from __future__ import annotations

import csv
import json

import pytest

from carving.io.terrain_files import read_terrain
from cli_support import invoke

AIRBORNE = ("--slope", 30, "--v0", 0.3, "--beta0", 35, "--root", "squared", "--turns", 2)


def test_json_and_csv_report_the_take_off_landing_and_local_slope(capsys, tmp_path):
    js, cs = tmp_path / "run.json", tmp_path / "run.csv"
    rc, out, err = invoke(
        capsys, "run", *AIRBORNE, "--terrain", "knoll:height=1,length=5,at=3", "--flight",
        "--json", js, "--csv", cs,
    )  # fmt: skip
    assert rc == 0, err
    assert "take-off: turn 1" in out and "landing: after" in out and "airborne" in out
    d = json.loads(js.read_text())
    assert d["status"] == "airborne"
    assert d["parameters"]["terrain"]["flight"] is True
    assert d["takeoff"]["turn"] == 1 and d["landing"]["landed"] is True
    assert d["landing"]["fall_height_m"] >= 0.0
    assert {"slope_at_R_min_deg", "slope_at_g_max_deg", "s_end_m"} <= set(d["turns"][0])
    with cs.open() as f:
        header = next(csv.reader(f))
    assert {"slope_deg", "elevation_m", "horizontal_m"} <= set(header)


def test_write_terrain_reads_back(capsys, tmp_path):
    path = tmp_path / "dip.csv"
    rc, _out, err = invoke(
        capsys, "run", "--terrain", "compression:depth=1,length=12,at=30", "--turns", 2,
        "--write-terrain", path, "--quiet",
    )  # fmt: skip
    assert rc == 0, err
    prof = read_terrain(path)
    assert prof.length > 100.0
    rc, out, err = invoke(capsys, "run", "--terrain", path, "--turns", 2)
    assert rc == 0, err
    assert "terrain dip.csv" in out


def test_gpx_elevations_make_a_profile(tmp_path):
    pytest.importorskip("gpxpy")
    # A track straight south, 1 m between points, dropping 0.27 m a metre (15°).
    point = '<trkpt lat="{:.10f}" lon="7.0"><ele>{:.4f}</ele></trkpt>'
    lines = [point.format(46.0 - i / 111_195.0, 1000.0 - 0.268 * i) for i in range(60)]
    path = tmp_path / "run.gpx"
    path.write_text(
        '<?xml version="1.0"?><gpx version="1.1" creator="test"><trk><trkseg>'
        + "".join(lines)
        + "</trkseg></trk></gpx>"
    )
    prof = read_terrain(path)
    assert prof.distance[-1] == pytest.approx(59.0, rel=1e-3)
    assert float(prof.at(30.0).slope_deg) == pytest.approx(15.0, abs=0.05)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("distance_m,elevation_m\n0,0\n1,-1\n2,abc\n3,-3\n", "line 4, column elevation_m: must"),
        ("distance_m,elevation_m\n0,0\n2,-1\n1,-2\n3,-3\n", "line 4, column distance_m: distan"),
        ("x,y\n0,0\n", "line 1: the header must name the columns distance_m, elevation_m"),
        ("distance_m,elevation_m\n0,0\n1\n", "line 3: needs 2 columns"),
        ("distance_m,elevation_m\n0,0\n1,-1\n", "to 20000 measured points to smooth, got 2"),
        # Four points: one fewer than the smoothing spline needs (no traceback).
        ("distance_m,elevation_m\n0,0\n10,-2\n20,-4\n30,-6\n", "needs 5 to 20000 measured points"),
        ("", "is empty"),
    ],
)  # fmt: skip
def test_bad_csv_names_the_file_line_and_column(capsys, tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    rc, _out, err = invoke(capsys, "run", "--terrain", path)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--terrain" in lines[0] and "bad.csv" in lines[0], err
    assert message in lines[0], err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--terrain", "knoll:height=500"), "knoll: height must be in [0, 100]"),
        (("--terrain", "knoll:size=1"), "knoll takes height, length, at, slope, total"),
        (("--terrain", "nowhere.csv"), "nowhere.csv: cannot be read"),
        (("--terrain", "profile.txt"), "must be a .csv or .gpx file"),
        # a misspelt shape is told the shapes there are
        (("--terrain", "knol"), "or a named shape (constant, gradient, knoll, compression)"),
        (("--terrain", "knoll", "--K", 0), "needs the skier's sidecut radius"),
        (("--flight",), "--terrain is needed with --flight"),
        (("--write-terrain", "x.csv"), "--write-terrain needs --terrain"),
        (("--terrain", "constant:80"), "constant: slope must be in [-75, 75]"),
        # The feature must fit on the profile: a bump ends at at + length/2, a gradient's
        # ramp at at + length (both sides of the bound: see the test below).
        (("--terrain", "knoll:length=5,at=3,total=5"), "end, at + length/2 = 5.5 m, got 5"),
        (("--terrain", "gradient:to=8,length=40,at=20,total=50"), "at + length = 60 m, got 50"),
    ],
)
def test_bad_terrain_options_get_one_line(capsys, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    rc, _out, err = invoke(capsys, "run", *args)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err


def test_end_of_terrain_is_a_named_reason(capsys):
    rc, out, err = invoke(capsys, "run", "--terrain", "constant:total=25", "--json", "-")
    assert rc == 0, err
    d = json.loads(out)
    assert d["status"] == "end_of_terrain"


def test_the_batch_core_refuses_a_terrain(capsys):
    rc, _out, err = invoke(capsys, "cycle", "--terrain", "knoll")
    assert rc == 2
    assert "plane slope only" in err and len(err.strip().splitlines()) == 1


def test_the_terrain_plot_keys_its_marks_and_shades_the_snow_to_the_axes():
    """The airborne run's plot: the counter-inclined band of its Upper-C (squared root
    policy) is in the trajectory panel's legend, and the shaded snow under the profile
    reaches the bottom of its axes (no white strip)."""
    import matplotlib

    matplotlib.use("Agg")
    import carving
    from carving.analysis.spec_build import build_run
    from carving.plotting.run import COUNTER_INCLINED_LABEL
    from carving.plotting.terrain import plot_terrain_run

    spec = {"slope": 30, "v0": 0.3, "beta0": 35, "root": "squared", "turns": 2,
            "terrain": "knoll:height=1,length=5,at=3"}  # fmt: skip
    result = carving.simulate_run(build_run(spec).setup)
    assert result.takeoff is not None
    top, bottom = plot_terrain_run(result).axes[:2]
    legend = top.get_legend()
    assert legend is not None
    assert COUNTER_INCLINED_LABEL in [t.get_text() for t in legend.get_texts()]
    snow = bottom.collections[0].get_paths()[0].vertices[:, 1]
    assert bottom.get_ylim()[0] == pytest.approx(float(snow.min()))


def test_a_feature_that_just_fits_its_profile_is_accepted():
    from carving.model.terrain import shape_profile

    assert shape_profile("knoll:length=5,at=3,total=5.5", 30.0).distance[-1] == pytest.approx(5.5)
    ramp = shape_profile("gradient:to=8,length=40,at=20,total=60", 15.0)
    assert float(ramp.slope_deg_at(ramp.length)) == pytest.approx(8.0, abs=1e-6)
