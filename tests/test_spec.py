"""The run specification: the option table, round trips, messages from every entry point.

A run is described by a preset and named options (:mod:`carving.model.spec`); one
function turns that into a RunSetup (:func:`carving.analysis.spec_build.build_run`).
These tests check that every way of writing a specification (mapping, TOML file, URL
query, ``NAME=VALUE`` pairs, command line) describes the same run, that a saved
specification rebuilds it exactly, and that every bad value gets the same one-line
message naming the option and its valid range wherever it was written.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import traceback
import urllib.parse
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import carving
from carving.analysis.inclination_limits import SNOW_PRESETS
from carving.analysis.spec_build import build_run, preset_values
from carving.cli.main import build_parser, main
from carving.cli.setup_args import option_reference_markdown
from carving.io.spec_files import (
    SpecFileError,
    parse_spec_toml,
    read_spec_toml,
    spec_toml,
    write_spec_toml,
)
from carving.model.balance import inside_ski_loading
from carving.model.parameters import DEFAULT_AIR_DENSITY
from carving.model.presets import RUN_PRESETS, preset_names
from carving.model.setup import SolverOptions
from carving.model.spec import (
    DEFAULT_PRESET,
    OPTION_BY_NAME,
    OPTIONS,
    SNOW_NAMES,
    OptionError,
    RunSpec,
)

ROOT = Path(__file__).resolve().parents[1]


def invoke(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[object, str, str]:
    """``carving ARGS`` in-process: (exit code, stdout, stderr); an escaping exception is
    returned as the exit code so that the assertion shows it."""
    try:
        rc: object = main([str(a) for a in args])
    except SystemExit as exc:
        rc = exc.code
    except BaseException as exc:
        rc = f"uncaught {type(exc).__name__}: {exc}\n{traceback.format_exc()}"
    out, err = capsys.readouterr()
    return rc, out, err


def end_speeds(setup: carving.RunSetup, solver: SolverOptions) -> list[float]:
    return [float(v) for v in carving.simulate_run(setup, solver).end_speeds()]


# --- the table ---------------------------------------------------------------------------------


def test_table_defaults_are_the_default_runs_values():
    """Each default in the table is the value the default run (the paper's 15° run) or the
    model's function gives the option; options without a default are off in that run."""
    values = preset_values(DEFAULT_PRESET)
    stance = inspect.signature(inside_ski_loading).parameters
    elsewhere = {
        "preset": DEFAULT_PRESET,
        "air_density": DEFAULT_AIR_DENSITY,
        "stance_width": stance["stance_width"].default,
        "edge_to_cm": stance["edge_to_cm"].default,
    }
    for opt in OPTIONS:
        expected = elsewhere.get(opt.name, values.get(opt.name))
        assert opt.default == expected, opt.name
    assert values["rtol"] == SolverOptions().rtol
    assert values["samples"] == SolverOptions().samples_per_turn


def test_table_names_every_run_option_of_the_command_line():
    """The options of `carving run` and `carving cycle` are the table's (same names as the
    Python mapping keys, with dashes), plus the outputs."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "==SUPPRESS==" or a.choices)
    for command in ("run", "cycle"):
        dests = {a.dest for a in sub.choices[command]._actions}
        missing = [o.name for o in OPTIONS if o.name not in dests]
        assert not missing, (command, missing)
        flags = {s for a in sub.choices[command]._actions for s in a.option_strings}
        assert {o.flag for o in OPTIONS} <= flags


def test_snow_names_are_the_snow_presets():
    assert tuple(SNOW_PRESETS) == SNOW_NAMES


def test_snow_strength_range_is_the_analysis_layers():
    """The table's S_c and H ranges are those the snow-shear analysis accepts."""
    from carving.analysis.inclination_limits import STRENGTH_RANGE
    from carving.model.spec_options import SNOW_STRENGTH_RANGE

    assert SNOW_STRENGTH_RANGE == STRENGTH_RANGE


def test_docs_option_reference_is_the_table():
    """docs/cli.md's "Run options" section is generated from the table, so it cannot drift:
    regenerate it with `python -c "from carving.cli.setup_args import
    option_reference_markdown as f; print(f())"`."""
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    start, end = "<!-- run-options:start -->\n", "<!-- run-options:end -->"
    assert start in text and end in text
    section = text.split(start, 1)[1].split(end, 1)[0]
    assert section.strip() == option_reference_markdown().strip()


# --- round trips -------------------------------------------------------------------------------

#: One valid, non-default value for every option (and the options it needs).
EXAMPLES: list[dict[str, Any]] = [
    {"preset": "5deg"},
    {"preset": "GS", "slope": 12.0},
    {"mu": 0.06},
    {"K": 0.05},
    {"K": 0.0, "turns": 2},
    {"sidecut_radius": 30.0, "drag_length": 350.0},
    {"mass": 80.0, "drag_area": 0.2, "air_density": 1.1},
    {"g": 9.7, "ski_length": 1.8},
    {"v0": 0.65},
    {"v0_kmh": 30.0},
    {"beta0": 60.0, "beta_end": 150.0, "turns": 3},
    {"turns": 1, "beta_end": 300.0, "v0": 0.9},
    {"steering": 10.0, "root": "squared"},
    {"transition_time": 0.3},
    {"transition_length": 2.5, "steering": 20.0, "lateral_resistance": 0.8, "root": "squared"},
    {"eta": 1.1, "angulation_offset": 10.0},
    {"inside_load": 0.3, "stance_width": 0.3, "edge_to_cm": 0.9},
    {"max_inclination": 75.0, "max_g": 4.0},
    {"min_radius": 0.2},
    {"ski_bending": True},
    {"snow": "race-track"},
    {"critical_shear": 0.5, "hardness": 0.2},
    {"rtol": 1e-8, "samples": 51},
    {"terrain": "knoll:height=1,length=6,at=30", "flight": True, "turns": 3},
]


def test_examples_cover_every_option():
    used = {k for m in EXAMPLES for k in m}
    assert used == set(OPTION_BY_NAME)


@pytest.mark.parametrize("mapping", EXAMPLES, ids=lambda m: ",".join(m))
def test_round_trips_give_identical_setups(mapping, tmp_path):
    """options -> specification -> mapping -> specification; TOML written and read; URL
    query; NAME=VALUE pairs: the same specification and an identical RunSetup."""
    spec = RunSpec.from_mapping(mapping)
    built = build_run(spec)
    path = tmp_path / "run.toml"
    write_spec_toml(spec, path)
    copies = {
        "mapping": RunSpec.from_mapping(spec.to_mapping()),
        "toml": read_spec_toml(path),
        "query": RunSpec.from_query(spec.to_query()),
        "pairs": RunSpec.from_assignments(spec.to_assignments()),
        "strings": RunSpec.from_mapping({k: str(v) for k, v in mapping.items()}),
    }
    for how, copy in copies.items():
        assert copy == spec, how
        assert build_run(copy) == built, how
    assert build_run(built.spec)[:2] == built[:2]


def test_saved_specification_holds_only_what_differs_from_the_preset():
    """Options equal to the preset's value are left out, and the run keeps the preset's
    name; an option that changes the run makes it "custom"."""
    built = build_run({"preset": "35deg", "slope": 35.0, "turns": 20, "mu": 0.05})
    assert built.spec.to_mapping() == {"preset": "35deg", "mu": 0.05}
    assert built.setup.name == "custom"
    same = build_run({"preset": "35deg", "slope": 35.0, "root": "squared"})
    assert same.spec.to_mapping() == {"preset": "35deg"}
    assert same.setup == carving.run_preset("35deg")


def test_the_toml_file_is_a_flat_table_read_by_tomllib(tmp_path):
    spec = RunSpec.from_mapping({"preset": "GS", "slope": 12.5, "turns": 4, "ski_bending": True})
    text = spec_toml(spec)
    assert 'preset = "GS"' in text and "slope = 12.5" in text and "ski_bending = true" in text
    assert parse_spec_toml(text) == spec


def test_string_values_are_converted_with_the_options_type():
    text = {"slope": " 12 ", "turns": "3", "ski_bending": "yes", "root": "SQUARED"}
    spec = RunSpec.from_mapping(text)
    assert spec.to_mapping() == {
        "preset": DEFAULT_PRESET, "slope": 12.0, "turns": 3, "root": "squared", "ski_bending": True,
    }  # fmt: skip
    assert RunSpec.from_query("?preset=dh&turns=2").preset == "DH"


def test_updated_replaces_alternatives():
    """An option given on top (the command line on a file) drops its alternatives."""
    base = RunSpec.from_mapping({"v0": 0.6, "snow": "sledge", "drag_length": 300.0})
    new = base.updated({"v0_kmh": 30, "critical_shear": 0.5, "hardness": 0.2, "preset": "5deg"})
    assert new.to_mapping() == {
        "preset": "5deg", "drag_length": 300.0, "v0_kmh": 30.0, "critical_shear": 0.5,
        "hardness": 0.2,
    }  # fmt: skip


# --- every bad value from every entry point ----------------------------------------------------


def _bad_values(opt) -> list[tuple[Any, str]]:
    """(bad value, a part of the valid range the message must show)."""
    if opt.kind == "bool":
        return [("maybe", "true or false")]
    if opt.kind == "choice":
        return [("no-such-name", "one of " + ", ".join(opt.valid_choices()))]
    if opt.kind == "text":
        return [("  ", "non-empty line of text")]
    shown = opt.range_text() if not opt.range_note else f"> {opt.low:g}"
    cases: list[tuple[Any, str]] = [("abc", shown), (math.nan, shown)]
    if opt.low is not None:
        cases.append((opt.low - 1.0 if opt.low_open is False else opt.low, shown))
    if opt.high is not None:
        cases.append((opt.high if opt.high_open else opt.high + 1.0, shown))
    if opt.kind == "int":
        cases.append((2.5, shown))
    return cases


BAD = [(o, v, shown) for o in OPTIONS for v, shown in _bad_values(o)]
BAD_IDS = [f"{o.name}={v}" for o, v, _ in BAD]


def _toml_literal(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return json.dumps(value)


@pytest.mark.parametrize(("opt", "value", "shown"), BAD, ids=BAD_IDS)
def test_bad_value_gets_one_line_naming_the_option_everywhere(capsys, tmp_path, opt, value, shown):
    """The same message from a mapping, a TOML file, a URL query and the command line (there
    with the flag, or with the file and key for a value in --spec)."""
    with pytest.raises(OptionError) as mapping_err:
        RunSpec.from_mapping({opt.name: value})
    message = str(mapping_err.value)
    assert message.startswith(f"{opt.name} ") and shown in message and "\n" not in message

    with pytest.raises(OptionError) as toml_err:
        parse_spec_toml(f"{opt.name} = {_toml_literal(value)}\n")
    assert str(toml_err.value) == message

    text = "nan" if isinstance(value, float) and math.isnan(value) else str(value)
    with pytest.raises(OptionError) as query_err:
        RunSpec.from_query(urllib.parse.urlencode({opt.name: text}))
    assert str(query_err.value) == message
    cli = [opt.flag] if opt.kind == "bool" else [opt.flag, text]
    if opt.kind == "bool":  # a flag takes no value: the file is the only place to write it
        cli = []
    expected = message.replace(opt.name, opt.flag, 1)
    for args in ([cli] if cli else []) + [None]:
        if args is None:
            path = tmp_path / "bad.toml"
            path.write_text(f"{opt.name} = {_toml_literal(value)}\n", encoding="utf-8")
            args, expected = ["--spec", path], f"--spec {path}: {message}"
        for command in ("run", "cycle"):
            rc, out, err = invoke(capsys, command, *args)
            assert rc == 2, err
            assert err.splitlines() == [f"carving {command}: error: {expected}"]
            assert out == ""


def test_a_partial_spec_may_lack_what_an_option_needs_and_its_points_may_not():
    # The fixed options of a study: stance_width needs inside_load, which the study varies.
    fixed = RunSpec.from_assignments(["stance_width=0.3"], partial=True)
    assert fixed.get("stance_width") == 0.3
    point = fixed.updated({"inside_load": 0.2})
    assert (point.get("inside_load"), point.get("stance_width")) == (0.2, 0.3)
    with pytest.raises(OptionError, match="inside_load is needed with stance_width"):
        fixed.updated({"slope": 12})
    with pytest.raises(OptionError, match="inside_load is needed with stance_width"):
        RunSpec.from_assignments(["stance_width=0.3"])
    # options that exclude each other stay refused in a part
    with pytest.raises(OptionError, match="v0 cannot be combined with v0_kmh"):
        RunSpec.from_mapping({"v0": 0.5, "v0_kmh": 30}, partial=True)
    assert RunSpec.from_mapping({"slope": 12}, partial=True) == RunSpec.from_mapping({"slope": 12})


COMBINATIONS = [
    ({"v0": 0.5, "v0_kmh": 30}, "v0 cannot be combined with v0_kmh", ["--v0", "--v0-kmh"]),
    ({"drag_length": 400, "drag_area": 0.2}, "drag_length cannot be combined with drag_area",
     ["--drag-length", "--drag-area"]),
    ({"snow": "sledge", "critical_shear": 0.5, "hardness": 0.2},
     "snow cannot be combined with critical_shear/hardness", ["--snow", "--critical-shear"]),
    ({"min_radius": 0.2, "ski_bending": True}, "min_radius cannot be combined with ski_bending",
     ["--min-radius", "--ski-bending"]),
    ({"stance_width": 0.3}, "inside_load is needed with stance_width", ["--inside-load"]),
    ({"air_density": 1.0}, "drag_area is needed with air_density", ["--drag-area"]),
    ({"critical_shear": 0.5}, "hardness is needed with critical_shear", ["--hardness"]),
    ({"K": 0, "mass": 80}, "K = 0 (no drag) cannot be combined with mass", ["--K", "--mass"]),
    ({"K": 0, "ski_bending": True}, "ski_bending needs the skier's dimensions; not with K = 0",
     ["--ski-bending", "--K"]),
    ({"K": 0, "v0_kmh": 30}, "v0_kmh needs the dimensional scales; with K = 0 give v0",
     ["--v0-kmh", "--K", "--v0"]),
    ({"K": 0.05, "sidecut_radius": 13, "drag_length": 400}, "K must equal R_sc/L_g = 0.0325",
     ["--K", "--sidecut-radius", "--drag-length"]),
    # a value derived from an option is reported against that option
    ({"K": 1e308}, "K must be in [0, 1000]", ["--K"]),
    ({"K": 1e3, "drag_length": 1e308}, "K = 1000 gives R_sc = K L_g = inf m", ["--K"]),
    ({"K": 1e-308, "sidecut_radius": 13}, "K = 1e-308 gives L_g = R_sc/K = inf m", ["--K"]),
    ({"drag_area": 1e-308},
     "drag_area = 1e-308 m^2 with mass = 70 kg and air_density = 1.2 kg/m^3 gives L_g = 2m/"
     "(C_d A rho) = inf m",
     ["--drag-area"]),
    ({"v0_kmh": 1e308}, "v0_kmh = 1e+308 km/h: v_ini", ["--v0-kmh"]),
    ({"drag_length": 1e-308}, "drag_length = 1e-308 gives K = R_sc/L_g = inf", ["--drag-length"]),
    ({"inside_load": 1, "edge_to_cm": 0.2}, "edge_to_cm must be > inside_load * stance_width = "
     "0.25 [m]", ["--edge-to-cm", "--inside-load", "--stance-width"]),
    ({"inside_load": 1, "stance_width": 1}, "stance_width must be < edge_to_cm / inside_load = 1 "
     "[m]", ["--stance-width", "--inside-load"]),
    ({"critical_shear": 1e300, "hardness": 0.2}, "critical_shear must be in [1e-06, 1000] "
     "[N/mm^2]", ["--critical-shear"]),
    ({"ski_bending": True, "sidecut_radius": 1.0}, "ski_bending needs a ski shorter than R_sc",
     ["--ski-bending"]),
    ({"beta_end": 200}, "beta_end must be in (54, 180)", ["--beta-end"]),
    ({"beta_end": 120, "steering": 60}, "steering must be in [0, 60)", ["--steering"]),
    ({"slope": 35, "v0": 0.3}, "v0 must be at least the lower speed limit", ["--v0"]),
    ({"max_inclination": 5}, "max_inclination is already exceeded", ["--max-inclination"]),
]  # fmt: skip


@pytest.mark.parametrize(
    ("mapping", "start", "flags"), COMBINATIONS, ids=[c[1] for c in COMBINATIONS]
)
def test_options_that_do_not_go_together_are_named(capsys, mapping, start, flags):
    """Combinations are refused with one line naming the options as the user wrote them."""
    with pytest.raises(OptionError) as err:
        build_run(mapping)
    assert str(err.value).startswith(start), str(err.value)
    cli = []
    for k, v in mapping.items():
        cli += [OPTION_BY_NAME[k].flag] if v is True else [OPTION_BY_NAME[k].flag, str(v)]
    rc, _out, stderr = invoke(capsys, "run", *cli)
    assert rc == 2 and len(stderr.splitlines()) == 1, stderr
    line = stderr.splitlines()[0]
    assert line.startswith(f"carving run: error: {flags[0]} "), line
    assert all(f in line for f in flags), line


def test_unknown_and_repeated_names():
    with pytest.raises(OptionError, match=r"^unknown option 'slop'; valid: preset, slope, mu"):
        RunSpec.from_mapping({"slop": 12})
    with pytest.raises(OptionError, match=r"^unknown option 'x'"):
        parse_spec_toml("x = 1\n")
    with pytest.raises(OptionError, match=r"^slope is given more than once"):
        RunSpec.from_query("slope=12&slope=13")
    with pytest.raises(carving.ParameterError, match=r"^set must be NAME=VALUE"):
        RunSpec.from_assignments(["slope"])


# --- the command line ---------------------------------------------------------------------------


@pytest.mark.parametrize("preset", preset_names())
def test_the_command_line_and_the_specification_give_identical_runs(capsys, preset):
    """For every preset: `carving run --preset NAME` and build_run({"preset": NAME}) give the
    same end speeds (two turns where the preset links turns), and the run's JSON holds the
    specification that rebuilds it."""
    turns = 2 if preset not in RUN_PRESETS or RUN_PRESETS[preset].setup().turns > 1 else 1
    built = build_run({"preset": preset, "turns": turns})
    rc, out, err = invoke(capsys, "run", "--preset", preset, "--turns", turns, "--json", "-")
    assert rc == 0, err
    d = json.loads(out)
    assert [t["v_end"] for t in d["turns"]] == end_speeds(built.setup, built.solver)
    assert d["spec"] == built.spec.to_mapping()
    assert build_run(d["spec"]) == built


def test_save_spec_and_spec_rebuild_the_run(capsys, tmp_path):
    """--save-spec writes the run's options (only what differs from the preset); --spec reads
    them back, the same run; options given too override the file's."""
    path = tmp_path / "run.toml"
    args = ["--preset", "GS", "--slope", "12", "--turns", "3", "--v0-kmh", "40", "--max-g", "4"]
    rc, out1, err = invoke(capsys, "run", *args, "--save-spec", path, "--json", tmp_path / "a.json")
    assert rc == 0, err
    assert sorted(os.listdir(tmp_path)) == ["a.json", "run.toml"]
    assert read_spec_toml(path).to_mapping() == {
        "preset": "GS", "slope": 12.0, "v0_kmh": 40.0, "turns": 3, "max_g": 4.0,
    }  # fmt: skip
    rc, out2, err = invoke(capsys, "run", "--spec", path)
    assert rc == 0, err
    assert out2 == out1
    more = ["--turns", "2", "--v0", "0.5", "--json", "-"]
    rc, out, err = invoke(capsys, "run", "--spec", path, *more)
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["turns"]) == 2 and d["turns"][0]["v_start"] == 0.5
    assert d["spec"] == {"preset": "GS", "slope": 12.0, "v0": 0.5, "turns": 2, "max_g": 4.0}


def test_cycle_reads_a_spec(capsys, tmp_path):
    path = tmp_path / "run.toml"
    path.write_text('preset = "5deg"\nmu = 0.05\n', encoding="utf-8")
    rc, out, err = invoke(capsys, "cycle", "--spec", path, "--json", "-")
    assert rc == 0, err
    via_file = json.loads(out)
    rc, out, err = invoke(capsys, "cycle", "--preset", "5deg", "--mu", "0.05", "--json", "-")
    assert rc == 0, err
    assert json.loads(out) == via_file
    assert via_file["spec"] == {"preset": "5deg", "mu": 0.05}


def test_spec_file_errors(capsys, tmp_path):
    """A missing file, a file that is not TOML, and a bad key: one line naming --spec."""
    bad = tmp_path / "bad.toml"
    bad.write_text("slope = = 3\n", encoding="utf-8")
    cases = [
        (tmp_path / "missing.toml", "--spec must be a readable TOML file", "No such file"),
        (bad, "--spec must be a readable TOML file", "not TOML"),
    ]
    for path, start, detail in cases:
        rc, out, err = invoke(capsys, "run", "--spec", path)
        assert rc == 2 and len(err.splitlines()) == 1, err
        assert start in err and detail in err and out == ""
    with pytest.raises(SpecFileError):
        read_spec_toml(tmp_path / "missing.toml")
    bad.write_text('preset = "15deg"\nbeta_end = 200.0\n', encoding="utf-8")
    rc, _out, err = invoke(capsys, "run", "--spec", bad)
    assert rc == 2
    assert len(err.splitlines()) == 1
    assert err.startswith(f"carving run: error: --spec {bad}: beta_end must be in (54, 180) [deg]")


def test_save_spec_is_checked_before_the_run(capsys, tmp_path):
    rc, _out, err = invoke(capsys, "run", "--save-spec", tmp_path / "run.txt")
    assert rc == 2 and "--save-spec must end in .toml" in err
    rc, _out, err = invoke(capsys, "run", "--save-spec", "-", "--json", "-")
    assert rc == 2 and "--save-spec cannot also go to standard output" in err
    assert os.listdir(tmp_path) == []


NEGATIVE = [
    ("run", ["--slope", "-1e308"], "--slope must be in (0, 90)"),
    ("run", ["--mu", "-1E-3"], "--mu must be in [0, 10]"),
    ("run", ["--v0", "-.5e2"], "--v0 must be in (0, 1000]"),
    ("cycle", ["--K", "-inf"], "--K must be a finite number in [0, 1000]"),
    ("critical", ["--mu", "0.04", "-1e308"], "--mu must be >= 0"),
    ("limits", ["--slope", "-1e308"], "--slope must be in (0, 90)"),
]


@pytest.mark.parametrize(("command", "args", "message"), NEGATIVE, ids=lambda x: str(x))
def test_negative_numbers_are_values_in_every_command(capsys, command, args, message):
    """`--slope -1e308` is a value out of range, not a missing one."""
    rc, _out, err = invoke(capsys, command, *args)
    assert rc == 2
    assert err.splitlines()[0].startswith(f"carving {command}: error: {message}"), err


@pytest.mark.parametrize("command", ["run", "cycle", "limits", "critical"])
def test_an_empty_value_is_a_missing_value(capsys, command):
    """`--preset=--` (argparse drops the "--") is a one-line usage error, not a traceback."""
    rc, out, err = invoke(capsys, command, "--preset=--")
    assert rc == 2 and out == ""
    assert len(err.splitlines()) == 1 and "--preset: expected one argument" in err


# --- a property over random specifications ------------------------------------------------------

#: Everyday values of each option for the property test (within the valid ranges).
TYPICAL: dict[str, st.SearchStrategy[Any]] = {
    "slope": st.floats(1.0, 40.0),
    "mu": st.floats(0.0, 0.2),
    "K": st.floats(0.0, 0.2),
    "sidecut_radius": st.floats(5.0, 60.0),
    "drag_length": st.floats(100.0, 1000.0),
    "mass": st.floats(40.0, 120.0),
    "drag_area": st.floats(0.1, 1.0),
    "air_density": st.floats(0.8, 1.4),
    "g": st.floats(9.0, 10.0),
    "ski_length": st.floats(1.2, 2.2),
    "v0": st.floats(0.1, 1.0),
    "v0_kmh": st.floats(5.0, 100.0),
    "beta0": st.floats(10.0, 170.0),
    "beta_end": st.floats(95.0, 179.0),
    "turns": st.integers(1, 3),
    "steering": st.floats(0.0, 40.0),
    "transition_time": st.floats(0.0, 1.0),
    "transition_length": st.floats(0.0, 10.0),
    "lateral_resistance": st.floats(0.05, 5.0),
    "eta": st.floats(1.0, 2.0),
    "angulation_offset": st.floats(0.0, 45.0),
    "inside_load": st.floats(0.0, 1.0),
    "stance_width": st.floats(0.1, 0.4),
    "edge_to_cm": st.floats(0.8, 1.2),
    "root": st.sampled_from(["physical", "squared"]),
    "max_inclination": st.floats(10.0, 89.0),
    "max_g": st.floats(1.0, 5.0),
    "min_radius": st.floats(0.05, 0.95),
    "ski_bending": st.booleans(),
    "snow": st.sampled_from(SNOW_NAMES),
    "critical_shear": st.floats(0.01, 1.0),
    "hardness": st.floats(0.005, 0.5),
    "rtol": st.floats(1e-12, 1e-6),
    "samples": st.integers(2, 500),
    "terrain": st.sampled_from(["knoll", "constant:12", "gradient:to=10,length=20"]),
    "flight": st.booleans(),
}


def test_typical_values_cover_every_option():
    assert set(TYPICAL) == set(OPTION_BY_NAME) - {"preset"}


@st.composite
def mappings(draw: st.DrawFn) -> dict[str, Any]:
    names = draw(st.lists(st.sampled_from(sorted(TYPICAL)), max_size=6, unique=True))
    m: dict[str, Any] = {"preset": draw(st.sampled_from(preset_names()))}
    for name in names:
        value = draw(TYPICAL[name])
        m[name] = OPTION_BY_NAME[name].format(value) if draw(st.booleans()) else value
    return m


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mappings())
def test_random_specifications_round_trip_or_name_an_option(mapping):
    """Any mapping of valid values either builds a run, whose specification round-trips
    through a mapping, TOML and a URL to an identical setup and whose shortest form rebuilds
    it exactly, or is refused with one line naming one of its options."""
    try:
        spec = RunSpec.from_mapping(mapping)
        built = build_run(spec)
    except OptionError as err:
        line = str(err)
        assert "\n" not in line
        assert err.option in mapping or err.option in OPTION_BY_NAME, line
        assert line.startswith(f"{err.option} "), line
        return
    for copy in (
        RunSpec.from_mapping(spec.to_mapping()),
        parse_spec_toml(spec_toml(spec)),
        RunSpec.from_query(spec.to_query()),
    ):
        assert copy == spec
        assert build_run(copy) == built
    assert build_run(built.spec) == built
    assert set(built.spec.given) <= set(spec.given)
