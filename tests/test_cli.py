"""The ``carving`` command line: every option of the contract, the outputs, and bad input.

Most tests call :func:`carving.cli.main.main` in-process (fast: the compiled core is
loaded once); a few run the installed ``carving`` script in a subprocess to check the
real exit codes and that no traceback reaches the user.

The contract (README "Command line"): bad input gets exit code 2 and exactly one line on
standard error naming the option and its valid range, and nothing is written.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np
import pytest

import carving
from carving.analysis.cycle import asymptotic_turn
from carving.analysis.inclination_limits import race_track, snow_shear_constant
from carving.cli.main import main

CARVING = Path(sys.executable).with_name("carving")


def invoke(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[object, str, str]:
    """Run ``carving ARGS`` in-process: ``(exit code, stdout, stderr)``.

    An exception escaping ``main`` is returned as the exit code ``"uncaught: ..."`` so
    that the assertion on the code names it.
    """
    try:
        rc: object = main([str(a) for a in args])
    except SystemExit as exc:
        rc = exc.code
    except BaseException as exc:  # reported as a failing exit code
        rc = f"uncaught {type(exc).__name__}: {exc}\n{traceback.format_exc()}"
    out, err = capsys.readouterr()
    return rc, out, err


def run_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    """``carving run ARGS --json -`` parsed (exit code 0 required, standard JSON)."""
    rc, out, err = invoke(capsys, "run", *args, "--json", "-")
    assert rc == 0, err
    return json.loads(out, parse_constant=_no_constant)


def _no_constant(name: str) -> None:
    raise AssertionError(f"JSON contains {name}")


#: How the compile notice begins (written once by a process that compiles the core).
COMPILE = "carving: compiling the numeric core"


def script(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the installed ``carving`` script."""
    exe = [str(CARVING)] if CARVING.exists() else [sys.executable, "-m", "carving.cli.main"]
    return subprocess.run([*exe, *args], capture_output=True, text=True, timeout=300, check=False)


# --- carving run: defaults and outputs -------------------------------------------------------


def test_run_without_options_prints_the_15_degree_table():
    """`carving run` alone: the paper's 15° run (sec. mss), a table of its 20 turns, exit 0."""
    proc = script("run")
    assert proc.returncode == 0, proc.stderr
    # nothing on standard error but, with an empty cache, the one-line compile notice
    assert [ln for ln in proc.stderr.splitlines() if not ln.startswith(COMPILE)] == []
    out = proc.stdout
    assert "alpha = 15 deg" in out and "mu = 0.04" in out and "K = 0.0325" in out
    rows = [line.split() for line in out.splitlines() if line[:4].strip().isdigit()]
    assert [int(r[0]) for r in rows] == list(range(1, 21))
    assert [r[1] for r in rows] == ["right", "left"] * 10
    assert all(r[-1] == "completed" for r in rows)
    assert "status: completed" in out
    result = carving.simulate_run(carving.run_preset("15deg"))
    assert float(rows[-1][5]) == pytest.approx(result.final_speed, abs=5e-5)


def test_no_command_exits_2():
    proc = script()
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("argv", "prog"),
    [
        (["course", "--discipline", "SL", "--terrain", "knoll"], "carving course"),
        (["run", "--bogus", "1"], "carving run"),
        (["--bogus"], "carving"),
    ],
)
def test_an_unknown_option_is_named_with_the_command_it_was_given_to(capsys, argv, prog):
    try:
        code = main(argv)
    except SystemExit as exit_:  # no command: the light top-level parser exits itself
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"{prog}: error: unrecognized arguments: --"), err
    assert err.endswith(f"(see {prog} --help)\n"), err


def test_module_entry_point():
    proc = subprocess.run(
        [sys.executable, "-m", "carving.cli.main", "presets"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "15deg" in proc.stdout and "SL" in proc.stdout


TURN_KEYS = [
    "index", "direction", "beta_start_deg", "beta_end_deg", "v_start", "v_end", "R_min",
    "beta_at_R_min_deg", "phi_max_deg", "beta_at_phi_max_deg", "psi_max_deg", "g_max",
    "mean_v", "mean_inv_R", "mean_g", "time_mean_v", "duration", "dx", "dy",
    "counter_inclined_fraction", "reason", "completed",
    "v_start_kmh", "v_end_kmh", "mean_v_kmh", "time_mean_v_kmh", "R_min_m", "dx_m", "dy_m",
    "duration_s",
]  # fmt: skip


def test_run_json_to_stdout(capsys):
    """--json -: status, message, parameters, scales and one object per turn with every
    key of the contract; the numbers are the API's."""
    d = run_json(capsys)
    for key in ("status", "message", "parameters", "scales", "turns"):
        assert key in d
    assert d["status"] == "completed"
    assert d["parameters"]["name"] == "15deg"
    assert d["scales"]["V_sc_kmh"] == pytest.approx(carving.slalom().scales(15.0).carving_speed_kmh)
    assert len(d["turns"]) == 20
    for turn in d["turns"]:
        missing = [k for k in TURN_KEYS if k not in turn]
        assert not missing
    result = carving.simulate_run(carving.run_preset("15deg"))
    assert [t["v_end"] for t in d["turns"]] == pytest.approx(list(result.end_speeds()), rel=1e-12)
    assert d["turns"][3]["phi_max_deg"] == pytest.approx(result.turns[3].summary.phi_max_deg)


def test_run_writes_csv_json_parquet(capsys, tmp_path):
    """--json, --csv and --parquet write complete files: the CSV a header and one row per
    sample of every turn, the same samples as the Parquet table."""
    pq = pytest.importorskip("pyarrow.parquet")
    paths = {k: tmp_path / f"run.{k}" for k in ("json", "csv", "parquet")}
    rc, out, err = invoke(
        capsys, "run", "--turns", "4", "--samples", "51",
        *(x for k, p in paths.items() for x in (f"--{k}", str(p))),
    )  # fmt: skip
    assert rc == 0, err
    assert "status: completed" in out
    assert sorted(os.listdir(tmp_path)) == ["run.csv", "run.json", "run.parquet"]
    d = json.loads(paths["json"].read_text(encoding="utf-8"))
    assert len(d["turns"]) == 4
    with paths["csv"].open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    for col in ("turn", "direction", "beta_deg", "t", "x", "y", "v", "R", "psi_deg",
                "phi_deg", "g_force", "v_kmh"):  # fmt: skip
        assert col in header
    assert len(body) == 4 * 51
    assert all(len(r) == len(header) for r in body)
    table = pq.read_table(paths["parquet"])
    assert table.num_rows == 4 * 51
    assert table.column_names == header
    v = [float(r[header.index("v")]) for r in body]
    assert v == pytest.approx(table.column("v").to_pylist(), rel=1e-15)
    ends = [float(r[header.index("v")]) for r in body[50::51]]
    assert ends == pytest.approx([t["v_end"] for t in d["turns"]], rel=1e-12)


def test_run_csv_to_stdout(capsys):
    rc, out, err = invoke(capsys, "run", "--turns", "2", "--samples", "11", "--csv", "-")
    assert rc == 0, err
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0][:3] == ["turn", "direction", "beta_deg"]
    assert len(rows) == 1 + 2 * 11


def test_run_writes_plots(capsys, tmp_path):
    """--plot, --trajectory-plot and --panels-plot write figures in the suffix's format."""
    png, svg, pdf = tmp_path / "run.png", tmp_path / "panels.svg", tmp_path / "traj.pdf"
    rc, _out, err = invoke(
        capsys, "run", "--turns", "3", "--quiet", "--plot", png, "--panels-plot", svg,
        "--trajectory-plot", pdf,
    )  # fmt: skip
    assert rc == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in svg.read_bytes()[:2000]
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert sorted(os.listdir(tmp_path)) == ["panels.svg", "run.png", "traj.pdf"]


def test_written_files_are_confirmed_on_stderr(capsys, tmp_path, monkeypatch):
    """Every file a command writes is named on standard error ("wrote FILE"), relative to
    the working directory; standard output is not a file and is not reported; more
    files than NAMED_OUTPUTS are counted in one line."""
    monkeypatch.chdir(tmp_path)
    rc, _out, err = invoke(capsys, "run", "--turns", "2", "--quiet", "--json", "a.json",
                           "--csv", str(tmp_path / "b.csv"))  # fmt: skip
    assert rc == 0, err
    assert _without_notice(err) == ["carving run: wrote a.json", "carving run: wrote b.csv"]
    rc, out, err = invoke(capsys, "presets", "--json", "-")
    assert rc == 0 and json.loads(out) and _without_notice(err) == []
    rc, _out, err = invoke(capsys, "cycle", "--json", "c.json")
    assert rc == 0 and _without_notice(err) == ["carving cycle: wrote c.json"]
    from carving.cli.main import NAMED_OUTPUTS, report_written

    report_written("carving x", [tmp_path / f"f{i}.png" for i in range(NAMED_OUTPUTS + 1)])
    assert capsys.readouterr().err == f"carving x: wrote {NAMED_OUTPUTS + 1} files in .\n"


def _without_notice(err: str) -> list[str]:
    return [line for line in err.splitlines() if not line.startswith(COMPILE)]


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "--turns", "2", "--eta", "1.2"],
        ["run", "--help"],
        ["limits", "--help"],
        ["limits", "--a", "2", "--b", "-1.9"],
        ["cycle", "--preset", "5deg"],
        ["critical", "--no-pure-carving"],
        ["presets"],
        ["run", "--slope", "95"],
    ],
)
def test_terminal_text_is_ascii(capsys, argv):
    """The terminal rule: reports, help and errors are ASCII, the paper's symbols spelt
    out (alpha, Phi, <v>), whatever the terminal's encoding."""
    rc, out, err = invoke(capsys, *argv)
    assert rc in (0, 2), err
    assert out.isascii() and err.isascii(), (out, err)


def test_terminal_spelling():
    from carving.cli.common import terminal_text

    assert terminal_text("Φ = Ψ, α ≥ 15°, ⟨v⟩") == "Phi = Psi, alpha >= 15 deg, <v>"
    assert terminal_text("ж") == "\\u0436"  # any other character is escaped, not dropped


def test_terminal_spelling_of_option_symbols():
    """The symbols of the run options' help and of the balance law's description (Θ(0),
    κ, ρ, λ) are spelt out, not escaped: ``--help`` and the run's header read as text."""
    from carving.cli.common import terminal_text
    from carving.model.balance import angulation_offset_from_angle

    assert terminal_text("Θ(0), m/κ, ρ, λ") == "Theta(0), m/kappa, rho, lambda"
    assert "\\u" not in terminal_text(angulation_offset_from_angle(10.0).describe())


# --- every option of the contract ------------------------------------------------------------


@pytest.mark.parametrize("name", list(carving.RUN_PRESETS))
def test_run_presets(capsys, name):
    """--preset NAME runs the paper's run NAME (sec. and figure in carving presets)."""
    d = run_json(capsys, "--preset", name)
    setup = carving.run_preset(name)
    p = d["parameters"]
    assert p["name"] == name
    assert p["slope_deg"] == setup.parameters.slope_deg
    assert p["K"] == setup.parameters.sidecut_parameter
    assert p["initial_speed"] == setup.initial_speed
    assert p["turn_end_deg"] == setup.turn_end_deg
    assert p["steering_deg"] == setup.transition.steering_deg
    assert p["root_policy"] == setup.root_policy.value
    result = carving.simulate_run(setup)
    assert d["status"] == result.status.value
    assert len(d["turns"]) == len(result.turns)


@pytest.mark.parametrize("name", list(carving.SKIER_PRESETS))
def test_skier_presets(capsys, name):
    """--preset SL/GS/DH sets K = R_sc/L_g and the scales of that skier."""
    skier = carving.skier_preset(name)
    d = run_json(capsys, "--preset", name, "--slope", "12", "--turns", "3")
    assert d["parameters"]["K"] == pytest.approx(skier.sidecut_parameter)
    assert d["parameters"]["skier"]["name"] == name
    assert d["scales"]["R_sc_m"] == skier.sidecut_radius
    assert d["parameters"]["slope_deg"] == 12.0
    assert len(d["turns"]) == 3


def _kmh(d: dict) -> float:
    return d["parameters"]["initial_speed"] * d["scales"]["V_sc_kmh"]


OPTION_CASES = [
    ("slope", ["--slope", "12"], lambda d: d["parameters"]["slope_deg"] == 12.0),
    ("mu", ["--mu", "0.06"], lambda d: d["parameters"]["friction"] == 0.06),
    (
        "K",
        ["--K", "0.05"],
        lambda d: d["parameters"]["K"] == 0.05 and d["scales"]["R_sc_m"] == pytest.approx(20.0),
    ),
    (
        "K 0",
        ["--K", "0", "--turns", "2"],
        lambda d: d["parameters"]["K"] == 0.0 and "V_sc_kmh" not in d["scales"],
    ),
    (
        "sidecut radius and drag length",
        ["--sidecut-radius", "30", "--drag-length", "400"],
        lambda d: (
            d["parameters"]["K"] == pytest.approx(0.075)
            and d["parameters"]["skier"]["sidecut_radius_m"] == 30.0
        ),
    ),
    (
        "mass, drag area, air density",
        ["--mass", "80", "--drag-area", "0.2", "--air-density", "1.2"],
        lambda d: (
            d["parameters"]["skier"]["drag_length_m"] == pytest.approx(2 * 80 / 0.24)
            and d["parameters"]["K"] == pytest.approx(13.0 * 0.24 / 160.0)
            and d["parameters"]["skier"]["mass_kg"] == 80.0
        ),
    ),
    (
        "v0",
        ["--v0", "0.65"],
        lambda d: d["parameters"]["initial_speed"] == 0.65 and d["turns"][0]["v_start"] == 0.65,
    ),
    ("v0 km/h", ["--v0-kmh", "30"], lambda d: _kmh(d) == pytest.approx(30.0, rel=1e-12)),
    (
        "beta0, beta-end, turns",
        ["--beta0", "60", "--beta-end", "150", "--turns", "3"],
        lambda d: (
            len(d["turns"]) == 3
            and d["turns"][0]["beta_start_deg"] == pytest.approx(60.0)
            and d["turns"][1]["beta_start_deg"] == pytest.approx(30.0)
            and all(t["beta_end_deg"] == pytest.approx(150.0) for t in d["turns"])
        ),
    ),
    (
        "single turn past 180",
        ["--turns", "1", "--beta-end", "300", "--v0", "0.9"],
        lambda d: len(d["turns"]) == 1 and d["parameters"]["turn_end_deg"] == 300.0,
    ),
    (
        "steering",
        ["--steering", "10", "--turns", "3"],
        lambda d: (
            d["parameters"]["steering_deg"] == 10.0
            and d["turns"][1]["beta_start_deg"] == pytest.approx(28.0)
            and d["turns"][1]["v_start"]
            == pytest.approx(d["turns"][0]["v_end"] * math.cos(math.radians(10.0)))
        ),
    ),
    ("eta", ["--eta", "1.1"], lambda d: d["parameters"]["balance"]["eta"] == 1.1),
    (
        "angulation offset",
        ["--angulation-offset", "10"],
        lambda d: (
            d["parameters"]["balance"]["offset"] == pytest.approx(math.tan(math.radians(10)))
            and d["parameters"]["balance"]["offset_deg"] == pytest.approx(10.0)
        ),
    ),
    (
        "inside load",
        ["--inside-load", "0.3"],
        lambda d: d["parameters"]["balance"]["inside_ski_load"] == pytest.approx(0.3 * 0.25),
    ),
    (
        "inside load with stance",
        ["--inside-load", "0.3", "--stance-width", "0.3", "--edge-to-cm", "0.9"],
        lambda d: d["parameters"]["balance"]["inside_ski_load"] == pytest.approx(0.1),
    ),
    ("root", ["--root", "squared"], lambda d: d["parameters"]["root_policy"] == "squared"),
    (
        "max inclination",
        ["--max-inclination", "75"],
        lambda d: (
            d["parameters"]["limits"]["max_inclination_deg"] == 75.0
            and max(t["phi_max_deg"] for t in d["turns"]) <= 75.0 + 1e-6
        ),
    ),
    (
        "max g",
        ["--max-g", "4"],
        lambda d: (
            d["parameters"]["limits"]["max_g_force"] == 4.0
            and max(t["g_max"] for t in d["turns"]) <= 4.0 + 1e-6
        ),
    ),
    (
        "min radius",
        ["--min-radius", "0.2"],
        lambda d: (
            d["parameters"]["limits"]["min_radius"] == 0.2
            and min(t["R_min"] for t in d["turns"]) >= 0.2 - 1e-9
        ),
    ),
    (
        "ski bending",
        ["--ski-bending"],
        lambda d: d["parameters"]["limits"]["min_radius"] == pytest.approx(1.65 / 13.0),
    ),
    (
        "snow",
        ["--snow", "race-track"],
        lambda d: (
            d["parameters"]["limits"]["snow_shear"]
            == pytest.approx(snow_shear_constant(race_track(), 70.0, 1.65, 15.0))
        ),
    ),
    (
        "snow from shear stress and hardness",
        ["--critical-shear", "0.52", "--hardness", "0.21"],
        lambda d: (
            d["parameters"]["limits"]["snow_shear"]
            == pytest.approx(snow_shear_constant(race_track(), 70.0, 1.65, 15.0))
        ),
    ),
    (
        "README example",
        ["--slope", "12", "--preset", "GS", "--turns", "10"],
        lambda d: d["parameters"]["K"] == pytest.approx(0.075) and len(d["turns"]) == 10,
    ),
]


@pytest.mark.parametrize(
    ("args", "check"), [c[1:] for c in OPTION_CASES], ids=[c[0] for c in OPTION_CASES]
)
def test_run_options(capsys, args, check):
    d = run_json(capsys, *args)
    assert check(d), json.dumps(d["parameters"])


REASON_CASES = [
    ([], "completed"),
    (["--preset", "360-stacked", "--root", "physical"], "lower_speed_limit"),
    (["--preset", "35deg"], "no_balance"),
    (["--preset", "360-stacked"], "stopped"),
    (["--max-inclination", "70"], "inclination_limit"),
    (["--max-g", "3"], "g_force_limit"),
    (["--ski-bending"], "ski_bending_limit"),
    (["--snow", "race-track"], "snow_shear_limit"),
]


@pytest.mark.parametrize(("args", "reason"), REASON_CASES, ids=[c[1] for c in REASON_CASES])
def test_run_reasons(capsys, args, reason):
    """Every way a run ends shows in the JSON (status, last turn) and in the table."""
    d = run_json(capsys, *args)
    assert d["status"] == reason
    assert d["turns"][-1]["reason"] == reason
    assert d["completed"] is (reason == "completed")
    rc, out, _err = invoke(capsys, "run", *args)
    assert rc == 0
    assert f"status: {reason}" in out


# --- bad input --------------------------------------------------------------------------------

BAD_RUN_INPUTS = [
    # (id, arguments, the option named, the valid range shown)
    ("slope 0", ["--slope", "0"], "--slope", "(0, 90)"),
    ("slope 90", ["--slope", "90"], "--slope", "(0, 90)"),
    ("slope -5", ["--slope", "-5"], "--slope", "(0, 90)"),
    ("slope nan", ["--slope", "nan"], "--slope", "(0, 90)"),
    ("slope inf", ["--slope", "inf"], "--slope", "(0, 90)"),
    ("mu < 0", ["--mu", "-0.1"], "--mu", "[0, 10]"),
    ("mu nan", ["--mu", "nan"], "--mu", "[0, 10]"),
    ("mu inf", ["--mu", "inf"], "--mu", "[0, 10]"),
    ("K < 0", ["--K", "-0.01"], "--K", "[0, 1000]"),
    ("K nan", ["--K", "nan"], "--K", "[0, 1000]"),
    ("K inf", ["--K", "inf"], "--K", "[0, 1000]"),
    ("K inconsistent", ["--K", "0.05", "--sidecut-radius", "13", "--drag-length", "400"],
     "--K", "0.0325"),
    ("mass 0", ["--mass", "0"], "--mass", "> 0"),
    ("mass < 0", ["--mass", "-70"], "--mass", "> 0"),
    ("mass nan", ["--mass", "nan"], "--mass", "> 0"),
    ("drag area 0", ["--drag-area", "0"], "--drag-area", "> 0"),
    ("drag area < 0", ["--drag-area", "-0.2"], "--drag-area", "> 0"),
    ("drag area inf", ["--drag-area", "inf"], "--drag-area", "> 0"),
    ("density 0", ["--drag-area", "0.2", "--air-density", "0"], "--air-density", "> 0"),
    ("density < 0", ["--drag-area", "0.2", "--air-density", "-1.2"], "--air-density", "> 0"),
    ("density nan", ["--drag-area", "0.2", "--air-density", "nan"], "--air-density", "> 0"),
    ("R_sc 0", ["--sidecut-radius", "0"], "--sidecut-radius", "> 0"),
    ("R_sc < 0", ["--sidecut-radius", "-13"], "--sidecut-radius", "> 0"),
    ("R_sc < 0 with L_g", ["--sidecut-radius", "-13", "--drag-length", "400"],
     "--sidecut-radius", "> 0"),
    ("R_sc nan", ["--sidecut-radius", "nan"], "--sidecut-radius", "> 0"),
    ("R_sc inf", ["--sidecut-radius", "inf"], "--sidecut-radius", "> 0"),
    ("L_g < 0", ["--drag-length", "-400"], "--drag-length", "> 0"),
    ("v0 0", ["--v0", "0"], "--v0", "(0, 1000]"),
    ("v0 < 0", ["--v0", "-0.5"], "--v0", "(0, 1000]"),
    ("v0 nan", ["--v0", "nan"], "--v0", "(0, 1000]"),
    ("v0 km/h 0", ["--v0-kmh", "0"], "--v0-kmh", "> 0"),
    ("v0 km/h < 0", ["--v0-kmh", "-30"], "--v0-kmh", "> 0"),
    ("beta0 0", ["--beta0", "0"], "--beta0", "(0, 180)"),
    ("beta0 180", ["--beta0", "180"], "--beta0", "(0, 180)"),
    ("beta_fin < beta_ini", ["--beta0", "100", "--beta-end", "90"], "--beta-end", "(100, 180)"),
    ("beta_fin = beta_ini", ["--beta0", "100", "--beta-end", "100"], "--beta-end", "(100, 180)"),
    ("beta_fin 180", ["--beta-end", "180"], "--beta-end", "(54, 180)"),
    ("beta_fin > 180", ["--beta-end", "200"], "--beta-end", "(54, 180)"),
    ("single beta_fin", ["--turns", "1", "--beta-end", "415"], "--beta-end", "(54, 414]"),
    ("steered restart", ["--beta-end", "120", "--steering", "60"], "--steering", "in [0, 60)"),
    ("steered restart 2", ["--beta-end", "100", "--steering", "30"], "--steering", "in [0, 20)"),
    (
        "linked turns ending in the Upper-C",
        ["--beta0", "30", "--beta-end", "80"],
        "--beta-end",
        "in (90, 180)",
    ),
    ("turns 0", ["--turns", "0"], "--turns", "[1, 10000]"),
    ("turns < 0", ["--turns", "-3"], "--turns", "[1, 10000]"),
    ("turns 10001", ["--turns", "10001"], "--turns", "[1, 10000]"),
    ("steering < 0", ["--steering", "-1"], "--steering", "[0, 90)"),
    ("steering 90", ["--steering", "90"], "--steering", "[0, 90)"),
    ("eta < 1", ["--eta", "0.9"], "--eta", "[1, 1000]"),
    ("eta nan", ["--eta", "nan"], "--eta", "[1, 1000]"),
    ("offset < 0", ["--angulation-offset", "-5"], "--angulation-offset", "[0, 89.94]"),
    ("offset 90", ["--angulation-offset", "90"], "--angulation-offset", "[0, 89.94]"),
    ("max inclination 0", ["--max-inclination", "0"], "--max-inclination", "(0, 90)"),
    ("max inclination < 0", ["--max-inclination", "-5"], "--max-inclination", "(0, 90)"),
    ("max inclination 90", ["--max-inclination", "90"], "--max-inclination", "(0, 90)"),
    ("max g 0", ["--max-g", "0"], "--max-g", "> 0"),
    ("max g < 0", ["--max-g", "-3"], "--max-g", "> 0"),
    ("min radius 0", ["--min-radius", "0"], "--min-radius", "(0, 1)"),
    ("min radius 1", ["--min-radius", "1"], "--min-radius", "(0, 1)"),
    ("inside load < 0", ["--inside-load", "-0.1"], "--inside-load", "[0, 1]"),
    ("inside load > 1", ["--inside-load", "1.5"], "--inside-load", "[0, 1]"),
    ("stance width 0", ["--inside-load", "0.3", "--stance-width", "0"], "--stance-width", "> 0"),
    ("edge to CM < 0", ["--inside-load", "0.3", "--edge-to-cm", "-1"], "--edge-to-cm", "> 0"),
    ("unknown preset", ["--preset", "no-such-run"], "--preset", "15deg"),
    ("unknown policy", ["--root", "paper"], "--root", "squared"),
    ("unknown snow", ["--snow", "powder"], "--snow", "race-track"),
    ("shear stress < 0", ["--critical-shear", "-1", "--hardness", "0.2"], "--critical-shear",
     "[1e-06, 1000]"),
    ("hardness 0", ["--critical-shear", "0.5", "--hardness", "0"], "--hardness", "[1e-06, 1000]"),
    ("samples 1", ["--samples", "1"], "--samples", "[2, 1000000]"),
    ("rtol 0", ["--rtol", "0"], "--rtol", "[1e-14, 0.001]"),
    ("json suffix", ["--json", "out.txt"], "--json", ".json"),
    ("plot suffix", ["--plot", "out.gif"], "--plot", ".png"),
    ("json and csv on stdout", ["--json", "-", "--csv", "-"], "--csv", "standard output"),
]  # fmt: skip

NON_NUMERIC = [
    ("slope", ["--slope", "steep"], "--slope", "(0, 90)"),
    ("mu", ["--mu", "a-lot"], "--mu", "[0, 10]"),
    ("turns", ["--turns", "2.5"], "--turns", "[1, 10000]"),
]


def check_bad_input(capsys, tmp_path, command, args, option, valid_range):
    """Exit code 2, one line on stderr naming ``option`` and ``valid_range``, nothing on
    stdout and no file (nor temporary file) in the output directory."""
    outputs = ["--json", str(tmp_path / "out.json")]
    if command == "run":
        outputs += ["--csv", str(tmp_path / "out.csv")]
    if any(a in ("--json", "--csv") for a in args):
        outputs = []
    rc, out, err = invoke(capsys, command, *args, *outputs)
    assert rc == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert option in lines[0], lines[0]
    assert valid_range in lines[0], lines[0]
    assert out == ""
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("args", "option", "valid_range"),
    [c[1:] for c in BAD_RUN_INPUTS],
    ids=[c[0] for c in BAD_RUN_INPUTS],
)
def test_run_bad_input(capsys, tmp_path, args, option, valid_range):
    check_bad_input(capsys, tmp_path, "run", args, option, valid_range)


@pytest.mark.parametrize(
    ("args", "option", "valid_range"), [c[1:] for c in NON_NUMERIC], ids=[c[0] for c in NON_NUMERIC]
)
def test_run_non_numeric_value(capsys, tmp_path, args, option, valid_range):
    """A value that is not a number is bad input like any other: the message names the
    option and its valid range, not only the expected type."""
    check_bad_input(capsys, tmp_path, "run", args, option, valid_range)


BAD_OTHER_INPUTS = [
    ("cycle slope", "cycle", ["--slope", "95"], "--slope", "(0, 90)"),
    ("cycle tolerance", "cycle", ["--tolerance", "0.7"], "--tolerance", "(0, 0.5)"),
    ("cycle turns", "cycle", ["--turns", "0"], "--turns", "[1, 10000]"),
    ("critical mu", "critical", ["--mu", "0.04", "-0.1"], "--mu", ">= 0"),
    ("critical K", "critical", ["--K", "-1"], "--K", ">= 0"),
    ("critical phi_c", "critical", ["--phi-c", "95"], "--phi-c", "(0, 90)"),
    ("critical preset", "critical", ["--preset", "15deg"], "--preset", "SL, GS, DH"),
    ("critical beta_fin", "critical", ["--beta-end", "200"], "--beta-end", "(90, 180)"),
    ("critical eta", "critical", ["--eta", "0.5"], "--eta", "[1, 1000]"),
    ("limits slope", "limits", ["--slope", "0"], "--slope", "(0, 90)"),
    ("limits beta", "limits", ["--beta", "200"], "--beta", "[0, 180]"),
    ("limits preset", "limits", ["--preset", "15deg"], "--preset", "SL, GS, DH"),
    ("limits speed", "limits", ["--speed", "0.5"], "--speed", "> 1"),
    ("limits a", "limits", ["--a", "-1", "--b", "0"], "--a", "> 0"),
    ("limits max g", "limits", ["--max-g", "0.5"], "--max-g", "0.9659"),
    ("limits eta", "limits", ["--eta", "0.5"], "--eta", "[1, 1000]"),
]


@pytest.mark.parametrize(
    ("command", "args", "option", "valid_range"),
    [c[1:] for c in BAD_OTHER_INPUTS],
    ids=[c[0] for c in BAD_OTHER_INPUTS],
)
def test_other_commands_bad_input(capsys, tmp_path, command, args, option, valid_range):
    check_bad_input(capsys, tmp_path, command, args, option, valid_range)


def test_output_directory_must_exist(capsys, tmp_path):
    missing = tmp_path / "no-such-dir" / "out.json"
    for command in ("run", "cycle", "limits", "critical"):
        rc, _out, err = invoke(capsys, command, "--json", missing)
        assert rc == 2, (command, err)
        assert len(err.splitlines()) == 1 and "--json" in err and "existing directory" in err
    assert os.listdir(tmp_path) == []


def test_presets_output_directory_must_exist(capsys, tmp_path):
    """`carving presets --json` into a missing directory is bad input too (exit 2)."""
    rc, _out, err = invoke(capsys, "presets", "--json", tmp_path / "no-such-dir" / "p.json")
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and "--json" in err


def test_initial_state_below_the_lower_limit(capsys, tmp_path):
    """Under the physical policy a start below the lower speed limit (eq. cc2d) is refused
    with the limit's value and the hint to use the squared policy; --root squared runs it."""
    params = carving.ModelParameters(35.0)
    limit = carving.lower_speed_limit(params, carving.stacked(), 54.0)
    out = tmp_path / "out.json"
    rc, stdout, err = invoke(capsys, "run", "--slope", "35", "--v0", "0.3", "--json", out)
    assert rc == 2
    assert len(err.splitlines()) == 1
    assert "--v0" in err and "squared" in err and f"{limit:.6g}" in err
    assert stdout == "" and not out.exists()
    d = run_json(capsys, "--slope", "35", "--v0", "0.3", "--root", "squared")
    assert d["parameters"]["root_policy"] == "squared"
    assert d["turns"][0]["counter_inclined_fraction"] > 0.0


def test_initial_state_above_the_upper_limit(capsys):
    rc, _out, err = invoke(capsys, "run", "--v0", "1.2")
    assert rc == 2
    assert "--v0" in err and "upper speed limit" in err


def test_bad_input_in_a_subprocess(tmp_path):
    """The real script: exit code 2, one line, no traceback, no file."""
    out = tmp_path / "out.json"
    for args in (["run", "--slope", "95"], ["run", "--mu", "nan"], ["run", "--turns", "x"]):
        proc = script(*args, "--json", str(out))
        assert proc.returncode == 2, (args, proc.stderr)
        assert len(proc.stderr.splitlines()) == 1, proc.stderr
        assert "Traceback" not in proc.stderr
        assert proc.stdout == ""
    assert os.listdir(tmp_path) == []


def test_presets_bad_output_in_a_subprocess(tmp_path):
    proc = script("presets", "--json", str(tmp_path / "missing" / "p.json"))
    assert "Traceback" not in proc.stderr
    assert proc.returncode == 2


# --- the other commands ----------------------------------------------------------------------


def test_cycle_json(capsys):
    """`carving cycle --json -`: the asymptotic turn of the 15° run (the API's numbers)."""
    rc, out, err = invoke(capsys, "cycle", "--json", "-")
    assert rc == 0, err
    d = json.loads(out, parse_constant=_no_constant)
    for key in ("exists", "v_end", "multiplier", "turns_to_converge", "turn", "force_budget"):
        assert key in d
    a = asymptotic_turn(carving.run_preset("15deg"))
    assert d["exists"] is True
    assert d["v_end"] == pytest.approx(a.v_end, rel=1e-12)
    assert d["multiplier"] == pytest.approx(a.multiplier, rel=1e-6)
    assert d["turns_to_converge"] == a.turns_to_converge
    assert d["turn"]["v_end"] == pytest.approx(a.v_end, rel=1e-9)
    assert d["v_end_kmh"] == pytest.approx(carving.slalom().scales(15.0).speed_kmh(a.v_end))


def test_cycle_text_and_no_asymptotic_turn(capsys):
    rc, out, _err = invoke(capsys, "cycle", "--preset", "5deg")
    assert rc == 0
    assert "asymptotic turn" in out and "multiplier" in out
    rc, out, _err = invoke(capsys, "cycle", "--preset", "35deg", "--json", "-")
    assert rc == 0
    d = json.loads(out)
    assert d["exists"] is False and d["reason"] == "no_balance" and d["where_deg"] < 90.0
    assert "turn" not in d and d["omitted"]["turn"] == "does not exist for this input"


def test_critical_one_friction(capsys):
    """`carving critical`: α_c,t, α_c (numerical, analytic) and Φ_max = Φ_c at α_c."""
    rc, out, err = invoke(capsys, "critical", "--json", "-")
    assert rc == 0, err
    d = json.loads(out, parse_constant=_no_constant)
    for key in ("alpha_ct_deg", "alpha_c_deg", "alpha_c_analytic_deg", "phi_max_deg"):
        assert isinstance(d[key], float), key
    assert d["K"] == 0.0325 and d["mu"] == 0.04
    assert d["phi_max_deg"] == pytest.approx(70.0, abs=1e-4)
    assert d["alpha_ct_deg"] > d["alpha_c_deg"] > 0.0
    rc, out, _err = invoke(capsys, "critical", "--preset", "DH", "--no-pure-carving")
    assert rc == 0
    assert "K = 0.125" in out
    names, units = out.splitlines()[1:3]
    assert names.split() == ["mu", "alpha_ct", "alpha_c", "analytic"]  # no Phi_max = Phi_c
    assert units.split() == ["[-]", "[deg]", "[deg]", "[deg]"]


def test_critical_several_frictions(capsys):
    """`carving critical --mu ...`: a table and the fit tan α_c = slope μ + intercept."""
    rc, out, err = invoke(
        capsys, "critical", "--mu", "0.04", "0.07", "0.10", "--no-pure-carving", "--json", "-"
    )
    assert rc == 0, err
    d = json.loads(out, parse_constant=_no_constant)
    assert [r["mu"] for r in d["table"]] == [0.04, 0.07, 0.10]
    alphas = [r["alpha_c_deg"] for r in d["table"]]
    assert alphas == sorted(alphas)
    tans = np.tan(np.radians(alphas))
    slope, intercept = np.polyfit([0.04, 0.07, 0.10], tans, 1)
    assert d["fit"]["slope"] == pytest.approx(slope, rel=1e-9)
    assert d["fit"]["intercept"] == pytest.approx(intercept, rel=1e-9)
    rc, out, _err = invoke(capsys, "critical", "--mu", "0.04", "0.07", "--no-pure-carving")
    assert rc == 0
    assert "fit: tan alpha_c" in out
    assert len([line for line in out.splitlines() if line.strip().startswith("0.0")]) == 2


def test_limits_json(capsys):
    """`carving limits --json -`: speed limits (cc1d, cc4d, cc5d, cc6d), the Upper-C
    speed (cc2d), critical traverse (cc2da), ICE roots and inclination limits."""
    rc, out, err = invoke(
        capsys, "limits", "--slope", "35", "--speed", "1.05", "--a", "2", "--b", "-1.9",
        "--json", "-",
    )  # fmt: skip
    assert rc == 0, err
    d = json.loads(out, parse_constant=_no_constant)
    ta = math.tan(math.radians(35.0))
    sl = d["speed_limits"]
    assert sl["carving_limit"] == 1.0
    assert sl["fully_rounded"] == pytest.approx(math.sqrt(ta))
    assert sl["half_circle_window"] == pytest.approx([math.sqrt(ta), 1.0])
    assert sl["vsc_over_vg"] == pytest.approx(math.sqrt(0.0325 / ta))
    assert d["half_circle_closes_at_deg"] == pytest.approx(45.0)
    assert d["upper_c"]["min_speed"] == pytest.approx(math.sqrt(math.cos(math.radians(54)) * ta))
    ct = d["critical_traverse"]
    assert math.cos(math.radians(ct["beta_c_deg"])) == pytest.approx(math.sqrt(1.05**4 - 1) / ta)
    assert d["roots"]["count"] == 2
    incl = d["inclination_limits"]
    # appendix RBS, eqs. r1, r2a, for the SL ski (l_ski = 1.65 m, R_sc = 13 m) bent to R = l_ski.
    h_sc, h = 13.0 * (1 - math.cos(0.825 / 13.0)), 1.65 * (1 - math.cos(0.825 / 1.65))
    bent = math.degrees(math.acos(h_sc / h))
    assert incl["ski_bending_psi_max_exact_deg"] == pytest.approx(bent, abs=1e-9)
    assert incl["snow_shear_phi_max_deg"] > 80.0
    rc, out, _err = invoke(capsys, "limits")
    assert rc == 0 and "V_sc" in out


def test_presets(capsys):
    rc, out, err = invoke(capsys, "presets")
    assert rc == 0, err
    for name in [*carving.SKIER_PRESETS, *carving.RUN_PRESETS]:
        assert name in out
    rc, out, err = invoke(capsys, "presets", "--json", "-")
    assert rc == 0, err
    d = json.loads(out)
    assert [s["name"] for s in d["skiers"]] == list(carving.SKIER_PRESETS)
    assert [r["name"] for r in d["runs"]] == list(carving.RUN_PRESETS)
    gs = d["skiers"][1]
    assert gs["K"] == pytest.approx(30.0 / 400.0)


@pytest.mark.parametrize(
    ("args", "limit"),
    [
        (("--slope", "35", "--v0", "0.3"), "must be at least the lower speed limit"),
        (("--v0", "5", "--beta0", "60"), "must be below the upper speed limit"),
    ],
)
def test_initial_state_errors_name_the_options(capsys, args, limit):
    """A start outside the speed limits is refused with one line that names the options
    the user typed (--v0, the speed; --beta0, the angle the limit is taken at) and the
    value given, not the code's names (initial_speed, beta)."""
    rc, _out, err = invoke(capsys, "run", *args)
    assert rc == 2 and len(err.splitlines()) == 1, err
    line = err.strip()
    assert line.startswith(f"carving run: error: --v0 {limit} "), line
    beta0 = args[args.index("--beta0") + 1] if "--beta0" in args else "54"
    assert f"at the initial traverse angle {beta0} deg" in line, line
    assert f"got {args[args.index('--v0') + 1]} V_sc" in line, line
    for internal in ("initial_speed", "beta =", "v_ini"):
        assert internal not in line, line
