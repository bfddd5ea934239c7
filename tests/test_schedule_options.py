"""Balance schedules in the front ends: the run specification (command line, TOML files,
URLs), the outputs, and the analyses that need a constant law (issue 10 §3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import carving
from carving.analysis.spec_build import build_run
from carving.cli.main import main
from carving.io.spec_files import parse_spec_toml, spec_toml
from carving.model.errors import ParameterError
from carving.model.schedules import PhaseSchedule, TableSchedule
from carving.model.spec import RunSpec
from carving.model.spec_options import OPTION_BY_NAME, OptionError


def _invoke(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[object, str, str]:
    try:
        rc: object = main(list(args))
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def test_options_accept_a_number_or_a_schedule() -> None:
    eta = OPTION_BY_NAME["eta"]
    assert eta.parse("1.3") == 1.3
    assert eta.parse("upper=1,lower=1.5") == PhaseSchedule(1.0, 1.5)
    assert eta.parse(" Upper = 1 , LOWER=1.5 ") == PhaseSchedule(1.0, 1.5)
    assert eta.parse("0:1,90:1.4,180:1") == TableSchedule((0.0, 90.0, 180.0), (1.0, 1.4, 1.0))
    assert eta.parse({"upper": 1.0, "lower": 2.0}) == PhaseSchedule(1.0, 2.0)  # TOML table
    assert eta.parse([[0, 1.0], [90, 1.2]]) == TableSchedule((0.0, 90.0), (1.0, 1.2))
    assert "or a schedule" in eta.help
    # the option's range holds for every value: Θ(0) in [0, 89.94] deg
    offset = OPTION_BY_NAME["angulation_offset"]
    assert offset.parse("upper=0,lower=89.94") == PhaseSchedule(0.0, 89.94)
    with pytest.raises(OptionError, match=r"angulation_offset schedule values must be in"):
        offset.parse("upper=0,lower=89.95")
    with pytest.raises(OptionError, match=r"eta schedule values must be in \[1, 1000\]"):
        eta.parse("0:1,90:0.99")
    with pytest.raises(OptionError, match="or a schedule: upper=X,lower=Y"):
        eta.parse("fast")
    with pytest.raises(OptionError, match="per phase must be a table of upper and lower"):
        eta.parse({"upper": 1.0})


def test_the_specification_round_trips_schedules_through_urls_toml_and_assignments() -> None:
    spec = RunSpec.from_assignments(
        ["eta=upper=1,lower=1.25", "angulation_offset=0:0,90:12.5,180:0", "turns=2"]
    )
    assert RunSpec.from_query(spec.to_query()) == spec
    assert parse_spec_toml(spec_toml(spec)) == spec
    assert RunSpec.from_assignments(spec.to_assignments()) == spec
    assert RunSpec.from_mapping(spec.to_mapping()) == spec
    assert spec.to_mapping()["eta"] == "upper=1.0,lower=1.25"  # plain data for files
    toml = "eta = {upper = 1.0, lower = 1.25}\nangulation_offset = [[0, 0], [90, 12.5], [180, 0]]"
    assert parse_spec_toml(toml + "\nturns = 2") == spec


def test_build_run_turns_the_offset_schedule_in_degrees_into_a() -> None:
    built = build_run(RunSpec.from_assignments(["angulation_offset=upper=0,lower=30"]))
    law = built.setup.balance
    assert law.offset_schedule == PhaseSchedule(0.0, math.tan(math.radians(30.0)))
    assert law.eta_schedule is None and law.offset == 0.0
    assert "angulation_offset" in built.spec  # the shortest spec keeps it
    # a number replaces a preset's schedule and the other way round
    assert build_run(RunSpec.from_assignments(["eta=1.2"])).setup.balance.eta == 1.2


def test_run_command_writes_the_schedule(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    path = tmp_path / "run.json"
    rc, out, err = _invoke(
        capsys, "run", "--eta", "upper=1,lower=1.1", "--turns", "2", "--json", str(path),
        "--csv", str(tmp_path / "run.csv"), "--parquet", str(tmp_path / "run.parquet"),
    )  # fmt: skip
    assert rc == 0, err
    assert "1 (Upper-C), 1.1 (Lower-C)" in out
    data = json.loads(path.read_text())
    balance = data["parameters"]["balance"]
    assert balance["eta"] == "upper=1.0,lower=1.1"
    assert balance["eta_schedule"] == {"kind": "phases", "upper": 1.0, "lower": 1.1}
    assert balance["law"] == "ratio+schedule"
    assert data["spec"]["eta"] == "upper=1.0,lower=1.1"


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("run", "--eta", "upper=0.5,lower=1"), "--eta schedule values must be in [1, 1000]"),
        (("run", "--eta", "90:1,0:1.2"), "--eta knot 2: beta must increase"),
        (("run", "--angulation-offset", "upper=1"), "--angulation-offset per phase needs both"),
        (("limits", "--eta", "upper=1,lower=2"), "--eta must be a number here"),
        (("critical", "--eta", "0:1,90:2"), "--eta must be a number here"),
    ],
)
def test_bad_schedules_on_the_command_line(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], words: str
) -> None:
    rc, _out, err = _invoke(capsys, *args)
    assert rc == 2
    assert words in err
    assert err.count("\n") == 1


def test_help_documents_the_syntax(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _err = _invoke(capsys, "run", "--help")
    assert rc == 0
    assert "upper=X,lower=Y" in out and "BETA:X" in out


def test_web_controls_and_speed_window_with_a_schedule() -> None:
    from carving.web.runs import critical_of, speed_window
    from carving.web.state import resolve_search, shown_values

    query = "eta=upper%3D1%2Clower%3D1.5"
    shown = shown_values(resolve_search(query))
    assert shown["eta"] == "upper=1,lower=1.5"  # the text box shows it as typed
    built = build_run(RunSpec.from_query(query))
    assert built.setup.balance.eta_schedule == PhaseSchedule(1.0, 1.5)
    # the speed window is the law's at the stated β (54°: the Upper-C's η = 1)
    constant = build_run(RunSpec.from_query("eta=1")).setup
    assert speed_window(built.setup) == speed_window(constant)
    critical = critical_of(built)
    assert critical.slopes is None and "needs a constant balance law" in critical.note


def test_courses_and_the_array_api_refuse_a_schedule() -> None:
    from carving.courses.line import base_run
    from carving.model.course import Course, CourseStart, Gate

    course = Course((Gate(10.0, -1.0, "left"),), CourseStart(), 15.0, "SL")
    spec = RunSpec.from_assignments(["eta=upper=1,lower=1.2"])
    with pytest.raises(ParameterError, match="eta must be a number for a course"):
        base_run(course, spec)
    with pytest.raises(ParameterError, match="eta must be a number or an array of numbers"):
        carving.simulate_turns(0.6, slope_deg=15.0, eta=PhaseSchedule(1.0, 1.2))  # type: ignore[arg-type]


def test_sample_tables_hold_the_angulation_at_each_sample() -> None:
    """CSV/Parquet columns ``eta`` and ``angulation_offset_deg`` of a scheduled run: the
    law at each sample, which its Ψ and Φ obey (tan Ψ = η tan Φ + A, eqs. ang-1, ang-2)."""
    spec = RunSpec.from_assignments(
        ["preset=5deg", "eta=upper=1,lower=1.2", "angulation_offset=0:0,90:10,180:5", "turns=2"]
    )
    result = carving.simulate_run(build_run(spec).setup)
    cols = result.columns()
    upper = cols["beta_deg"] <= 90.0
    assert set(cols["eta"][upper]) == {1.0} and set(cols["eta"][~upper]) == {1.2}
    # the law is linear in A = tan Θ(0) between the knots (given as Θ(0) in degrees)
    a = np.interp(cols["beta_deg"], [0.0, 90.0, 180.0], np.tan(np.radians([0.0, 10.0, 5.0])))
    np.testing.assert_allclose(
        cols["angulation_offset_deg"], np.degrees(np.arctan(a)), rtol=1e-12, atol=1e-12
    )
    tan_psi = np.tan(np.radians(cols["psi_deg"]))
    law = cols["eta"] * np.tan(np.radians(cols["phi_deg"])) + a
    np.testing.assert_allclose(tan_psi, law, rtol=1e-9)
    # a run with a constant law writes the columns it always did
    plain = carving.simulate_run(build_run(RunSpec.from_assignments(["turns=1"])).setup)
    assert "eta" not in plain.columns()
