"""Leftovers of issue 7 (output a reader can use; no crash, hang or silent no-op on any
input): unbounded quantities at a loss of balance, options that need another option,
terrain with transitions, the terrain shape syntax, the course search on a terrain, and
model-layer messages that name parameters rather than command-line flags."""

from __future__ import annotations

import ast
import csv
import io
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import carving
from carving.model.results import UNBOUNDED_AT_ZERO_RADIUS
from cli_support import invoke

#: A turn on a plane whose angulation ratio grows through the turn (η from 1 to 2): the
#: skier reaches a' = η v² = 1 past the fall line (b' > 0), where R → 0 and balance is
#: lost (eq. cc1d).
ZERO_RADIUS_END = ("--slope", "15", "--eta", "0:1,180:2", "--turns", "1")
#: A turn that loses balance before the fall line (b' < 0), where the two roots merge at
#: a finite R: g is finite there.
FINITE_RADIUS_END = ("--slope", "20", "--v0", "0.6", "--turns", "3")


def numbers(value: Any) -> list[float]:
    """Every number in parsed JSON."""
    if isinstance(value, dict):
        return [x for v in value.values() for x in numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in numbers(v)]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)]
    return []


def run_of(*args: str) -> carving.RunResult:
    from carving.cli.main import build_parser
    from carving.cli.run_spec import build_from_args

    ns = build_parser("run", all_commands=False).parse_args(["run", *args])
    built = build_from_args(ns).built
    return carving.simulate_run(built.setup, built.solver)


# --- 1. a loss of balance where R -> 0 -------------------------------------------------------


def test_zero_radius_end_reports_unbounded_quantities_not_huge_numbers(capsys):
    rc, out, err = invoke(capsys, "run", *ZERO_RADIUS_END, "--json", "-")
    assert rc == 0, err
    d = json.loads(out)
    turn = d["turns"][0]
    assert turn["reason"] == "no_balance"
    # the old code printed g max ~ 1e299 and <1/R> ~ 1e296 here
    assert max(abs(x) for x in numbers(d)) < 1e6
    for key in UNBOUNDED_AT_ZERO_RADIUS:
        assert key not in turn
        assert d["omitted"][f"turns[0].{key}"].startswith("unbounded:")
    assert "turns[0].mean_inv_R_per_m" in d["omitted"]
    assert turn["R_min"] == 0.0 and turn["beta_at_R_min_deg"] == turn["beta_end_deg"]
    # the time averages exist (dt = R dβ / v removes the 1/R)
    assert 0.0 < turn["time_mean_g"] < 100.0 and 0.0 < turn["time_mean_inv_R"] < 100.0


def test_zero_radius_end_in_the_table_and_the_csv(capsys):
    rc, out, err = invoke(capsys, "run", *ZERO_RADIUS_END)
    assert rc == 0, err
    row = next(ln for ln in out.splitlines() if ln.strip().startswith("1 right"))
    assert row.count("unbounded") == 2  # g max and <1/R>
    assert "e+29" not in out and "inf" not in out.replace("information", "")
    assert "friction unbounded" in out
    rc, out, err = invoke(capsys, "run", *ZERO_RADIUS_END, "--samples", "21", "--csv", "-")
    assert rc == 0, err
    rows = list(csv.DictReader(io.StringIO(out)))
    assert rows[-1]["g_force"] == "" and float(rows[-1]["R"]) == 0.0
    assert all(float(r["g_force"]) < 1e6 for r in rows[:-1])


def test_g_grows_without_bound_towards_the_zero_radius_end():
    """The model's g-force diverges as R -> 0 (not a numerical artefact): sampled more
    finely towards the end, the last finite sample's g keeps growing, as 1/R."""
    coarse = run_of(*ZERO_RADIUS_END, "--samples", "21").turns[0]
    fine = run_of(*ZERO_RADIUS_END, "--samples", "2001").turns[0]
    assert coarse.summary.unbounded == fine.summary.unbounded == tuple(UNBOUNDED_AT_ZERO_RADIUS)
    assert math.isinf(fine.summary.g_max) and math.isinf(fine.samples.g_force[-1])
    g_coarse, g_fine = coarse.samples.g_force[-2], fine.samples.g_force[-2]
    assert g_fine > 10.0 * g_coarse
    # R g = cos α R / cos Φ stays finite: g ~ 1/R
    rg = fine.samples.R[-2] * g_fine
    assert 0.1 < rg < 10.0


def test_finite_radius_loss_of_balance_keeps_its_g_max():
    """The other side: balance lost before the fall line (b' < 0) at a finite R, where
    g at the end is the value the event gives on the dense output."""
    turn = run_of(*FINITE_RADIUS_END, "--samples", "101").turns[-1]
    s = turn.summary
    assert turn.reason.value == "no_balance" and s.unbounded == ()
    assert s.R_min > 0.01 and math.isfinite(s.g_max) and s.g_max < 100.0
    assert s.g_max == pytest.approx(float(np.max(turn.samples.g_force)), rel=1e-6)
    assert s.beta_at_g_max_deg == pytest.approx(s.beta_end_deg, abs=1e-6)


# --- 2. options the run would ignore -----------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (("--lateral-resistance", "0.5", "--turns", "2"), ("--lateral-resistance", "--steering")),
        (("--steering", "0", "--lateral-resistance", "2"), ("--lateral-resistance", "--steering")),
        (("--steering", "10", "--turns", "1"), ("--steering", "--turns")),
        (("--transition-time", "0.2", "--turns", "1"), ("--transition-time", "--turns")),
        (("--transition-length", "2", "--turns", "1"), ("--transition-length", "--turns")),
        (("--inside-load", "0", "--stance-width", "0.3"), ("--stance-width", "--inside-load")),
    ],
)
def test_an_option_the_run_ignores_is_refused_naming_both(capsys, args, named):
    rc, out, err = invoke(capsys, "run", *args, "--samples", "11", "--quiet")
    assert rc == 2 and out == ""
    line = err.strip()
    assert "\n" not in line and "has no effect" in line
    assert line.startswith(f"carving run: error: {named[0]} ")
    assert named[1] in line


@pytest.mark.parametrize(
    "args",
    [
        # the other side of each rule: the same options where they have an effect
        ("--lateral-resistance", "0.5", "--steering", "20", "--turns", "2"),
        ("--preset", "20deg-steered-45", "--lateral-resistance", "0.5", "--turns", "2"),
        ("--steering", "10", "--turns", "2"),
        ("--transition-time", "0.2", "--turns", "2"),
        ("--inside-load", "0.3", "--stance-width", "0.3", "--turns", "2"),
        # a preset's own steering with one turn is not an option the user gave
        ("--preset", "20deg-steered-45", "--turns", "1"),
        # an option at its default asks for nothing the run could ignore
        ("--steering", "0", "--turns", "1"),
        ("--inside-load", "0", "--stance-width", "0.25"),
    ],
)
def test_the_same_options_are_accepted_where_they_act(capsys, args):
    rc, _out, err = invoke(capsys, "run", *args, "--samples", "11", "--quiet")
    assert rc == 0, err


def test_the_lateral_resistance_changes_the_run_where_it_is_accepted():
    """Accepted means it acts: the skidded pivot moves the next turn's start."""
    plain = run_of("--steering", "20", "--turns", "2", "--samples", "11")
    skid = run_of(
        "--steering", "20", "--turns", "2", "--samples", "11", "--lateral-resistance", "1"
    )
    assert skid.turns[0].transition_after is not None and plain.turns[0].transition_after is None
    assert skid.turns[1].samples.y[0] != plain.turns[1].samples.y[0]


def test_ineffective_options_through_the_specification_name_the_parameters():
    from carving.analysis.spec_build import build_run
    from carving.model.spec_options import OptionError

    with pytest.raises(OptionError) as exc:
        build_run({"lateral_resistance": 0.5, "turns": 2})
    assert exc.value.option == "lateral_resistance" and "steering = 0" in str(exc.value)
    assert "--" not in str(exc.value)


# --- 3. a terrain with finite transitions, whatever the number of turns --------------------


@pytest.mark.parametrize("turns", ["1", "2"])
@pytest.mark.parametrize(
    "transition",
    [("--transition-time", "0.2"), ("--steering", "10", "--lateral-resistance", "0.5")],
)
def test_terrain_with_a_finite_transition_is_refused_for_any_number_of_turns(
    capsys, turns, transition
):
    rc, _out, err = invoke(
        capsys, "run", "--terrain", "knoll:height=1", *transition, "--turns", turns, "--quiet"
    )
    assert rc == 2
    assert err.startswith("carving run: error: --terrain cannot be combined with a finite")


def test_terrain_with_one_turn_and_no_transition_runs(capsys):
    rc, _out, err = invoke(capsys, "run", "--terrain", "knoll:height=1", "--turns", "1", "--quiet")
    assert rc == 0, err


# --- 4. the terrain shape syntax -----------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    ["knoll:at=10,,height=2", "knoll:height=1,", "knoll:,height=1", "gradient:,", "knoll:"],
)
def test_a_shape_with_an_empty_item_is_refused(capsys, text):
    rc, out, err = invoke(capsys, "run", "--terrain", text, "--turns", "1", "--quiet")
    assert rc == 2 and out == ""
    assert err.strip() == (
        f"carving run: error: --terrain {text.split(':')[0]}: has an empty item in {text!r} "
        f"(write {text.split(':')[0]} or {text.split(':')[0]}:key=value,key=value with no "
        "empty item)"
    )


def test_a_shape_giving_a_parameter_twice_is_refused():
    from carving.model.errors import ParameterError
    from carving.model.terrain import shape_profile

    with pytest.raises(ParameterError, match="gives height twice"):
        shape_profile("knoll:height=1,height=2", 15.0)


def test_the_same_shapes_without_empty_items_are_accepted():
    from carving.model.terrain import shape_profile

    a = shape_profile("knoll:at=10,height=2", 15.0)
    b = shape_profile("knoll: at = 10 , height=2", 15.0)
    assert a.length == b.length and np.array_equal(a.at(30.0).elevation, b.at(30.0).elevation)
    assert shape_profile("knoll", 15.0).length > 0.0


# --- 5. the course search on a plane with instantaneous transitions --------------------------


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"terrain": "knoll:height=1"}, "terrain"),
        ({"transition_time": 0.2}, "transition_time"),
        ({"lateral_resistance": 0.5}, "lateral_resistance"),
    ],
)
def test_a_course_refuses_what_its_search_cannot_follow(options, named):
    from carving.courses import LineOptions, optimise_line
    from carving.model.course import generated_course
    from carving.model.errors import ParameterError

    small = LineOptions(max_evaluations=10, time_limit_s=60.0, starts=1, iterations=1)
    with pytest.raises(ParameterError) as exc:
        optimise_line(generated_course(gates=2), options, small)
    assert exc.value.parameter == named and "not supported by a course" in str(exc.value)


def test_search_line_refuses_a_terrain_and_a_finite_transition():
    """search_line from Python: the old code followed a terrain run's first turn on the
    profile's start and dropped the crossover, disagreeing with simulate_run."""
    from carving.courses.line import base_run, course_frame
    from carving.courses.search import search_line
    from carving.model.course import generated_course
    from carving.model.errors import ParameterError
    from carving.model.setup import TurnControl
    from carving.model.terrain import shape_profile
    from carving.model.transitions import Crossover, Transition

    course = generated_course(gates=2)
    built = base_run(course)
    frame = course_frame(course, built)
    controls = tuple(TurnControl(turn_end_deg=150.0 if i == 0 else 179.0) for i in range(2))
    line = built.setup.with_changes(controls=controls)
    assert search_line(frame, line, built.solver).margins.shape == (2,)  # a plane: fine
    hilly = line.with_changes(terrain=shape_profile("knoll:height=1", course.slope_deg))
    with pytest.raises(ParameterError, match="terrain is not supported by the course search"):
        search_line(frame, hilly, built.solver)
    straight = line.with_changes(transition=Transition(0.0, Crossover(duration=0.1)))
    with pytest.raises(ParameterError, match="transition must be instantaneous"):
        search_line(frame, straight, built.solver)


# --- 6. model-layer messages name parameters; the command line shows its flags ---------------


def _message_strings(path: Path) -> list[tuple[int, str]]:
    """The string literals of a module (f-string parts too), without its docstrings."""
    tree = ast.parse(path.read_text())
    docstrings = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        first = body[0] if isinstance(body, list) and body else None
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
            docstrings.add(id(first.value))
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
        and id(node) not in docstrings
    ]  # fmt: skip


def test_model_and_analysis_messages_carry_no_command_line_flags():
    src = Path(carving.__file__).parent
    found = [
        f"{path.relative_to(src)}:{line}: {text!r}"
        for layer in ("model", "analysis")
        for path in sorted((src / layer).glob("*.py"))
        for line, text in _message_strings(path)
        if re.search(r"(?<![\w-])--[a-z]", text)
    ]
    assert not found, found


def test_a_model_message_names_the_parameters_and_the_cli_its_flags(capsys):
    from carving.analysis.cycle import asymptotic_turn
    from carving.analysis.spec_build import build_run
    from carving.model.errors import ParameterError

    with pytest.raises(ParameterError) as exc:
        asymptotic_turn(build_run({"transition_time": 0.2}).setup)
    text = str(exc.value)
    assert "--" not in text and "transition_time, transition_length" in text
    assert exc.value.mentions[:3] == ("transition_time", "transition_length", "lateral_resistance")
    rc, _out, err = invoke(capsys, "cycle", "--transition-time", "0.2", "--json", "-")
    assert rc == 2
    assert "(--transition-time, --transition-length, --lateral-resistance)" in err
    assert "instead (carving run)" in err
    rc, _out, err = invoke(capsys, "cycle", "--terrain", "knoll", "--json", "-")
    assert rc == 2 and err.startswith("carving cycle: error: --terrain is not supported")


# --- 7. regressions found by fuzzing the merged options ----------------------------------------


def test_critical_with_one_friction_given_twice_has_no_fit(capsys):
    """`critical --mu 0 0` gave exit 2 "frictions needs at least two distinct values",
    naming no option: the same friction twice is a table without a fit."""
    rc, out, err = invoke(capsys, "critical", "--mu", "0", "0", "--no-pure-carving", "--json", "-")
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["table"]) == 2 and "fit" not in d
    assert d["omitted"]["fit"] == "does not exist for this input"


def test_a_turn_that_cannot_start_beyond_the_zero_radius_limit_has_no_huge_time_means(capsys):
    """Found by fuzzing: after a crossover, turn 2 could not start (a' > 1 with b' > 0) and
    its time averages, the point values at R = 0, were printed as 1e300."""
    rc, out, err = invoke(
        capsys, "run", "--beta-end=102", "--eta=upper=1.2238,lower=1.25", "--steering=13.5",
        "--transition-time=1.01", "--turns=2", "--samples=11", "--json=-",
    )  # fmt: skip
    assert rc == 0, err
    d = json.loads(out)
    turn = d["turns"][1]
    assert turn["steps"] == 0 and turn["reason"] == "no_balance"
    assert max(abs(x) for x in numbers(d)) < 1e6
    for key in ("time_mean_inv_R", "time_mean_g", "time_friction_term", "g_max"):
        assert d["omitted"][f"turns[1].{key}"].startswith("unbounded:")


def test_beta_means_spoilt_by_a_stage_past_the_boundary_are_computed_again():
    """Found by fuzzing: a turn ended by the ski-bending limit next to an angulation
    table's steep piece printed <1/R> = 4e295 (a step's stage had probed R <= 0, where the
    integrator's quadrature guards 1/R to 1e300).  The means are now within their bounds
    and agree with an independent trapezoidal rule on the turn's samples."""
    args = ("--eta=129.8:1.18228,130.8:1.51,274.5:1.65762,291.3:1.29", "--ski-bending",
            "--turns=1", "--beta-end=160", "--rtol=5.57e-05")  # fmt: skip
    turn = run_of(*args, "--samples", "20001").turns[0]
    s, samples = turn.summary, turn.samples
    assert turn.reason.value == "ski_bending_limit"
    assert s.mean_inv_R <= 1.0 / s.R_min and s.mean_g <= s.g_max
    span = samples.beta[-1] - samples.beta[0]
    assert s.mean_inv_R == pytest.approx(
        np.trapezoid(1.0 / samples.R, samples.beta) / span, rel=1e-5
    )
    assert s.mean_g == pytest.approx(np.trapezoid(samples.g_force, samples.beta) / span, rel=1e-5)
    assert s.friction_term == pytest.approx(0.04 * s.mean_g / math.cos(math.radians(15.0)))
