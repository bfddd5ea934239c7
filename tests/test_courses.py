"""The fastest line through a course (carving.courses): its properties, not its numbers."""

from __future__ import annotations

import csv
import json
from dataclasses import replace

import pytest

import carving
from carving.cli.main import main
from carving.courses import CourseInfeasibleError, LineOptions, optimise_line
from carving.courses.files import course_to_toml, read_course_toml
from carving.courses.line import passages
from carving.courses.passage import crossing
from carving.model.course import Course, CourseStart, Gate, generated_course
from carving.model.errors import ParameterError

#: A small budget: evaluations only (no time limit), so that results do not depend on load.
BUDGET = LineOptions(max_evaluations=700, time_limit_s=600.0, starts=1, iterations=25)
#: Margins are met to the optimiser's tolerance [m].
MARGIN_TOL = 1e-6


def _free_run_course(gate_turns: int) -> tuple[Course, carving.RunResult]:
    """A course with gates where the paper's 15° SL run crosses lines below its start (one
    gate a turn, on the run's own line), and that run (its turns ending at 179° like the
    last turn of a line)."""
    base = carving.run_preset("15deg")
    free = carving.simulate_run(base.with_changes(turns=1, turn_end_deg=179.0))
    sc = base.skier.scales(15.0)  # type: ignore[union-attr]
    start = CourseStart(0.0, 0.0, sc.speed_kmh(base.initial_speed), base.initial_traverse_deg - 90)
    # The gate halfway down the first turn, on the line itself (margin 0).
    s = free.turns[0].samples
    y = 0.5 * (s.y[0] + s.y[-1])
    c = crossing(free, y)
    assert c is not None
    gate = Gate(y * sc.sidecut_radius, c.x * sc.sidecut_radius, "left")
    return Course((gate,), start, 15.0, "SL"), free


def test_a_gate_on_the_free_runs_line_costs_nothing() -> None:
    course, free = _free_run_course(1)
    sol = optimise_line(course, options=BUDGET)
    g = sol.gates[0]
    assert g.passed and abs(g.margin_m) < MARGIN_TOL
    # The optimum is the free run itself: the same time at the gate, to rounding.
    frame = sol.frame
    expected = passages(frame, free)[0].time_s
    assert sol.total_time_s == pytest.approx(expected, abs=1e-12)
    # Moved 0.5 m inside the line the gate is missed; the start is fixed, so it is infeasible.
    inner = replace(course.gates[0], across_m=course.gates[0].across_m - 0.5)
    with pytest.raises(CourseInfeasibleError, match="gate 1"):
        optimise_line(course.with_gate(0, inner), options=BUDGET)


@pytest.fixture(scope="module")
def three_gates() -> tuple[Course, carving.courses.CourseSolution]:
    course = generated_course("SL", 3, 10.0, 3.0, 15.0)
    return course, optimise_line(course, options=BUDGET)


def test_the_line_passes_every_gate_and_resimulates(three_gates) -> None:
    course, sol = three_gates
    assert all(g.passed and g.margin_m >= -MARGIN_TOL for g in sol.gates)
    times = [g.time_s for g in sol.gates]
    assert times == sorted(times) and times[-1] == sol.total_time_s
    # The found controls, re-simulated by simulate_run, give the same time.
    again = carving.simulate_run(sol.setup, sol.built.solver)
    assert passages(sol.frame, again)[-1].time_s == pytest.approx(sol.total_time_s, abs=1e-9)
    assert len(sol.setup.controls) == len(course.gates)
    # The free start heads towards the first gate (on the skier's left: negative heading).
    assert -90.0 < sol.start_heading_deg < 0.0
    # Energy dissipated by skidding is zero exactly where the transition does not steer.
    for t in sol.turns:
        assert (t.skid_energy_J > 0.0) == (t.steering_deg > 0.0)


def test_mirror_symmetry(three_gates) -> None:
    course, sol = three_gates
    mirrored = optimise_line(course.mirrored(), options=BUDGET)
    assert mirrored.total_time_s == pytest.approx(sol.total_time_s, abs=1e-9)
    for a, b in zip(sol.gates, mirrored.gates, strict=True):
        assert b.across_m == -a.across_m + 2 * course.start.across_m
        assert b.margin_m == pytest.approx(a.margin_m, abs=1e-9)
    cols, mcols = sol.columns(), mirrored.columns()
    axis = course.start.across_m
    # The mirrored problem's controls agree with the original's to the optimiser's
    # stopping tolerance, not to rounding: the line agrees to 10 nm (1.4e-9 m seen).
    assert mcols["across_m"] == pytest.approx(2 * axis - cols["across_m"], abs=1e-8)
    assert [t.direction for t in mirrored.turns] != [t.direction for t in sol.turns]
    assert mirrored.start_heading_deg == pytest.approx(-sol.start_heading_deg, abs=1e-12)


def test_moving_a_gate_outward_never_shortens_the_time(three_gates) -> None:
    course, sol = three_gates
    g = course.gates[1]
    outward = course.with_gate(1, replace(g, across_m=g.across_m + g.side.sign * 0.5))
    wider = optimise_line(outward, options=BUDGET)
    assert wider.total_time_s >= sol.total_time_s - 1e-6
    assert wider.gates[1].margin_m >= -MARGIN_TOL


def test_an_impossible_course_names_the_gate() -> None:
    # Gate 2 is 40 m across and 5 m below gate 1: no carved line gets round it.
    course = Course(
        (Gate(10.0, -1.5, "left"), Gate(15.0, 40.0, "right"), Gate(25.0, -1.5, "left")),
        CourseStart(0.0, 1.5, 30.0),
    )
    small = LineOptions(max_evaluations=300, time_limit_s=600.0, starts=1, iterations=10)
    with pytest.raises(CourseInfeasibleError, match=r"gate 2 .*cannot be passed"):
        optimise_line(course, options=small)


def test_bad_courses() -> None:
    with pytest.raises(ParameterError, match="side"):
        Gate(10.0, 0.0, "middle")
    with pytest.raises(ParameterError, match="gate 2 down_m"):
        Course((Gate(10.0, -1.0, "left"), Gate(5.0, 1.0, "right")))
    with pytest.raises(ParameterError, match="gate 2 side"):
        Course((Gate(10.0, -1.0, "left"), Gate(20.0, 1.0, "left")))
    with pytest.raises(ParameterError, match="gate_distance_m"):
        generated_course(gate_distance_m=0.0)
    with pytest.raises(ParameterError, match="is set by the course"):
        optimise_line(generated_course(gates=2), {"slope": 20.0}, BUDGET)


def test_toml_round_trip(tmp_path) -> None:
    course = generated_course("GS", 4, 25.0, 8.0, 20.0, 50.0)
    path = tmp_path / "gs.toml"
    path.write_text(course_to_toml(course))
    assert read_course_toml(path) == course


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["--gates", "0"], "--gates"),
        (["--gate-distance", "-1"], "--gate-distance"),
        (["--slope", "95"], "--slope"),
        (["--discipline", "XX"], "--discipline"),
        (["--mu", "-1"], "--mu"),
        (["--max-evaluations", "5"], "--max-evaluations"),
        (["nofile.txt"], "FILE"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, args, flag) -> None:
    rc = main(["course", *args, "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and flag in err, err


def test_bad_course_file(capsys, tmp_path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('[[gates]]\ndown_m = 10\nacross_m = 0\nside = "up"\n')
    rc = main(["course", str(path), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "gate 1" in err and "side" in err


def test_cli_json(capsys, tmp_path) -> None:
    rc = main(
        ["course", "--gates", "2", "--gate-distance", "10", "--gate-offset", "3",
         "--max-evaluations", "300", "--starts", "1", "--json", "-", "--csv",
         str(tmp_path / "line.csv")]
    )  # fmt: skip
    out, err = capsys.readouterr()
    assert rc == 0, err
    data = json.loads(out)
    assert data["total_time_s"] > 0
    assert [set(g) >= {"passed", "time_s", "speed_kmh", "margin_m"} for g in data["gates"]]
    assert all(g["passed"] for g in data["gates"])
    header = next(csv.reader((tmp_path / "line.csv").open()))
    assert header[:5] == ["turn", "t_s", "down_m", "across_m", "v_kmh"]


def test_course_setting_grid_is_bounded_and_reports_each_cell() -> None:
    from carving.courses.setting import MAX_CELLS, course_setting

    small = LineOptions(max_evaluations=200, time_limit_s=600.0, starts=1, iterations=5)
    setting = course_setting([10.0], [2.0, 60.0], gates=2, options=small)
    easy, impossible = setting.cells
    assert easy.feasible and easy.min_gate_speed_kmh <= easy.mean_gate_speed_kmh
    assert easy.R_min_m > 0 and easy.g_max >= 1.0
    # 60 m across and 10 m down: no carved line gets there, and the cell says which gate.
    assert not impossible.feasible and "gate 1" in impossible.message
    assert setting.columns()["gate_offset_m"].tolist() == [2.0, 60.0]
    with pytest.raises(ParameterError, match=str(MAX_CELLS)):
        course_setting([10.0] * 21, [3.0] * 20, options=small)


def test_course_setting_refuses_repeated_values_and_an_unbounded_grid(capsys) -> None:
    """A distance or offset given twice is refused (it would repeat courses), and so is a
    grid whose cells' time limits add up to more than a day: both before any work, with
    one line naming the option.  At the bound itself the grid is accepted (the slope,
    checked next, is what fails)."""
    from carving.courses.setting import MAX_GRID_SECONDS, course_setting

    with pytest.raises(ParameterError, match="has 10 more than once") as err:
        course_setting([10.0, 12.0, 10], [3.0])
    assert err.value.parameter == "gate_distance"
    with pytest.raises(ParameterError, match="has 3 more than once") as err:
        course_setting([10.0], [3.0, 3])
    assert err.value.parameter == "gate_offset"
    cells = 24
    at_bound = LineOptions(time_limit_s=MAX_GRID_SECONDS / cells)
    distances, offsets = [8.0 + i for i in range(6)], [1.0, 2.0, 3.0, 4.0]
    with pytest.raises(ParameterError) as err:  # the grid's budget passed: the slope is next
        course_setting(distances, offsets, slope_deg=95.0, options=at_bound)
    assert err.value.parameter == "slope_deg"
    over = LineOptions(time_limit_s=MAX_GRID_SECONDS / cells * 1.001)
    with pytest.raises(ParameterError, match="more than the 86400 s") as err:
        course_setting(distances, offsets, slope_deg=95.0, options=over)
    assert err.value.parameter == "time_limit_s"
    for argv, start in (
        (["--gate-distance", "8,10,8"], "--gate-distance has 8 more than once"),
        (["--gate-offset", "2,2.0"], "--gate-offset has 2 more than once"),
        (["--gate-distance", "8,9,10,11,12", "--gate-offset", "1,2,3,4,5", "--time-limit",
          "4000"], "--time-limit = 4000 s a course x 25 courses = 100000 s"),
    ):  # fmt: skip
        assert main(["course-setting", *argv, "--quiet"]) == 2
        err_line = capsys.readouterr().err.strip()
        assert err_line.startswith(f"carving course-setting: error: {start}"), err_line
        assert len(err_line.splitlines()) == 1


def test_course_commands_share_their_course_options() -> None:
    """``course`` and ``course-setting`` declare the generated course's options in one
    place: the same options, with the same help apart from the grid's lists."""
    from carving.cli.main import build_parser

    def options(command: str) -> dict[str, str]:
        sub = build_parser(command, all_commands=False)._subparsers._group_actions[0]  # type: ignore[union-attr]
        parser = sub.choices[command]
        return {a.option_strings[0]: a.help for a in parser._actions if a.option_strings}

    one, grid = options("course"), options("course-setting")
    shared = ["--discipline", "--gates", "--gate-distance", "--gate-offset", "--slope",
              "--start-speed"]  # fmt: skip
    assert set(shared) <= set(one) and set(shared) <= set(grid)
    for flag in ("--discipline", "--slope", "--start-speed"):
        assert one[flag] == grid[flag]
    assert grid["--gate-distance"].startswith("vertical gate distances [m], each in (0, 100]")
    assert one["--gate-distance"].startswith("vertical gate distance [m], in (0, 100]")


def test_progress_line_without_a_terminal_prints_a_line_a_stage() -> None:
    import io

    from carving.cli.course_common import ProgressLine

    stream = io.StringIO()
    line = ProgressLine(stream)
    for stage in ("construction", "construction", "SLSQP", "SLSQP", "done"):
        line(f"at {stage}", stage)
    line.close()
    assert stream.getvalue().splitlines() == ["at construction", "at SLSQP", "at done"]


def test_csv_course_with_angulation_and_parquet(capsys, tmp_path) -> None:
    import pyarrow.parquet as pq

    path = tmp_path / "gates.csv"
    path.write_text("down_m,across_m,side\n10,-1.5,left\n20,1.5,right\n")
    rc = main(
        ["course", str(path), "--start-speed", "30", "--angulation", "--max-evaluations", "300",
         "--starts", "1", "--quiet", "--json", str(tmp_path / "s.json"), "--parquet",
         str(tmp_path / "line.parquet")]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 0, err
    data = json.loads((tmp_path / "s.json").read_text())
    assert all(1.0 <= t["eta"] <= 3.0 for t in data["turns"])
    assert all(g["passed"] for g in data["gates"])
    table = pq.read_table(tmp_path / "line.parquet")
    assert {"t_s", "down_m", "across_m", "v_kmh"} <= set(table.column_names)
