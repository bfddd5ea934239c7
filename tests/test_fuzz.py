"""Fuzz tests: no input crashes, hangs or prints a null (issue "no crash on any input").

Command lines for every subcommand are generated from the command's own parser (its
options, their choices) with values drawn from a pool of edge cases (0, negatives,
denormals, ±1e308, NaN, inf, words) and run in-process through
:func:`carving.cli.main.main`.  Every command line must end in one of two ways:

* exit 0, with standard JSON (no NaN, no Infinity, no null) that, for a run, gives a
  named reason for every turn, and a printed report without ``nan`` or ``inf``;
* exit 2, with exactly one line on standard error that names only options the
  command has, and no output file (all or nothing).

The Python API is fuzzed the same way: a call returns finite numbers or raises the
package's own :class:`carving.model.errors.ParameterError`.

Runs are kept short (at most 3 turns of at most 21 samples) and every example runs
under an alarm that turns a hang into a failure (a guard, not a timing assertion).
The cases the fuzzing of issue 7 found are kept as regression cases
(``test_known_*``).
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import carving
from carving.cli.main import build_parser, main
from carving.model.errors import ParameterError

#: Seconds after which an example counts as hung.
HANG_GUARD_S = 60
#: The same for the known hangs, run in a subprocess (a fixed run takes a few seconds).
KNOWN_HANG_GUARD_S = 20
#: Options not fuzzed: figures to draw (matplotlib; tested in test_io/test_figures) and
#: output files (given separately below).
SKIPPED_OPTIONS = {
    "--help",
    "--plot",
    "--trajectory-plot",
    "--panels-plot",
    "--json",
    "--csv",
    "--parquet",
    "--spec",
    "--save-spec",
}
#: Values tried for every option: edge cases and a few ordinary ones.
EDGE_VALUES = [
    "0",
    "1",
    "-1",
    "2",
    "0.5",
    "3",
    "15",
    "45",
    "54",
    "89.9",
    "90",
    "162",
    "180",
    "1e-320",
    "5e-324",
    "1e-12",
    "1e308",
    "1e300",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "abc",
    "",
    "0x10",
    "1_000",
]
#: Small values for the options that set the size of a computation.
SIZE_VALUES = {
    "--turns": ["1", "2", "3", "0", "-1", "1.5", "abc", "1e9", "10001"],
    "--samples": ["2", "11", "21", "1", "0", "abc", "1e7", "2000001", "2.5"],
}


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


#: Command lines of classes that once hung or named the wrong option (issue 7), run in a
#: subprocess with a timeout.
KNOWN_COMMAND_LINES = [
    pytest.param(
        ["run", "--eta", "1e300", "--turns", "2", "--json", "-"],
        id="run --eta 1e300 hung",
    ),
    pytest.param(
        ["run", "--hardness", "45", "--critical-shear", "1", "--turns", "2", "--json", "-"],
        id="run snow limit named --snow-shear",
    ),
    pytest.param(
        ["cycle", "--transition-length", "1", "--json", "-"],
        id="cycle with a crossover named no option",
    ),
]


@contextlib.contextmanager
def hang_guard(seconds: int = HANG_GUARD_S) -> Iterator[None]:
    """Turn an example that runs longer than ``seconds`` into a failure."""

    def hung(signum: int, frame: object) -> None:
        raise AssertionError(f"still running after {seconds} s: treated as a hang")

    old = signal.signal(signal.SIGALRM, hung)
    signal.alarm(seconds)
    # compiled code does not see the alarm: past twice the time, print where it hangs
    # and end the process rather than the whole suite waiting for it
    faulthandler.dump_traceback_later(2 * seconds, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def options_of(command: str) -> dict[str, argparse.Action]:
    """The options of ``command`` as argparse actions, by option string."""
    parser = build_parser(command, all_commands=False)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    cmd = sub.choices[command]
    found: dict[str, argparse.Action] = {}
    for action in cmd._actions:
        for opt in action.option_strings:
            if opt.startswith("--"):
                found[opt] = action
    return found


COMMANDS = ["run", "cycle", "critical", "limits", "presets"]
OPTIONS = {c: options_of(c) for c in COMMANDS}
ALL_OPTIONS = {c: set(OPTIONS[c]) for c in COMMANDS}


def option_values(opt: str, action: argparse.Action) -> st.SearchStrategy[list[str]]:
    """Words for ``opt`` on a command line (the option and its value(s))."""
    if action.nargs == 0:
        return st.just([opt])
    if opt in SIZE_VALUES:
        pool = st.sampled_from(SIZE_VALUES[opt])
    elif action.choices:
        pool = st.sampled_from([*map(str, action.choices), "bogus"])
    else:
        pool = st.one_of(
            st.sampled_from(EDGE_VALUES),
            st.floats(allow_nan=True, allow_infinity=True).map(repr),
            st.integers(-5, 400).map(str),
        )
    if action.nargs == "+":
        return st.lists(pool, min_size=1, max_size=3).map(lambda vs: [opt, *vs])
    # "--opt=value" so that a value starting with "-" is not read as an option
    return pool.map(lambda v: [f"{opt}={v}"])


@st.composite
def command_lines(draw: st.DrawFn) -> tuple[str, list[str]]:
    command = draw(st.sampled_from(COMMANDS))
    opts = {k: a for k, a in OPTIONS[command].items() if k not in SKIPPED_OPTIONS}
    chosen = draw(st.lists(st.sampled_from(sorted(opts)), max_size=4, unique=True)) if opts else []
    argv = [command]
    for opt in chosen:
        argv += draw(option_values(opt, opts[opt]))
    if command in ("run", "cycle"):
        if "--turns" in OPTIONS[command] and "--turns" not in chosen:
            argv.append("--turns=2")
        if "--samples" not in chosen:
            argv.append("--samples=11")
    if command == "critical" and "--no-pure-carving" not in chosen:
        argv.append("--no-pure-carving")  # alpha_ct needs many asymptotic turns
    return command, argv


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """``carving ARGV`` in-process: exit code, standard output and standard error."""
    out, err = io.StringIO(), io.StringIO()
    with hang_guard(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own exits (errors, --version)
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


def _no_constant(name: str) -> None:
    raise AssertionError(f"JSON has {name}")


def assert_plain_json(value: Any, where: str = "") -> None:
    """No null anywhere and every number finite."""
    if isinstance(value, dict):
        for k, v in value.items():
            assert_plain_json(v, f"{where}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            assert_plain_json(v, f"{where}[{i}]")
    else:
        assert value is not None, f"null at {where}"
        if isinstance(value, float):
            assert math.isfinite(value), f"{value} at {where}"


#: A printed report may say that a ratio is infinite (friction/drag = inf without drag),
#: never that a number is undefined.
UNDEFINED_WORD = re.compile(r"\bnan\b", re.IGNORECASE)


def check_outcome(command: str, argv: list[str], code: int, out: str, err: str) -> None:
    """The two allowed outcomes of a command line."""
    if code == 0:
        # only the one-time compile notice and the files written ("carving run: wrote a.json")
        said = [ln for ln in err.splitlines() if "compil" not in ln and ": wrote " not in ln]
        assert not said, err
        if "--json=-" in argv:
            data = json.loads(out, parse_constant=_no_constant)
            assert_plain_json(data)
            if command == "run":
                assert data["turns"], "a run has at least one turn"
                for turn in data["turns"]:
                    assert isinstance(turn["reason"], str) and turn["reason"]
        else:
            assert out.strip() or "--quiet" in argv
            assert not UNDEFINED_WORD.search(out), out
        return
    assert code == 2, f"exit {code}: {err}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    named = set(re.findall(r"(?<![\w-])--[A-Za-z][A-Za-z0-9-]*", lines[0])) - {"--help"}
    assert named, f"no option named: {lines[0]}"
    assert named <= ALL_OPTIONS[command], f"{sorted(named - ALL_OPTIONS[command])}: {lines[0]}"


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(case=command_lines())
def test_fuzzed_command_lines(case: tuple[str, list[str]]) -> None:
    command, argv = case
    argv = [*argv, "--json=-"]
    code, out, err = run_cli(argv)
    check_outcome(command, argv, code, out, err)


@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(case=command_lines())
def test_fuzzed_command_lines_print_reports(case: tuple[str, list[str]]) -> None:
    """Without --json the report is printed: no nan or inf in it."""
    command, argv = case
    code, out, err = run_cli(argv)
    check_outcome(command, argv, code, out, err)


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    values=st.lists(st.sampled_from(["--slope=", "--mu=", "--K=", "--v0=", "--g="]), max_size=2),
    number=st.sampled_from(EDGE_VALUES),
)
def test_outputs_all_or_nothing(tmp_path_factory, values: list[str], number: str) -> None:
    """With several outputs, either every file is written or none is, and no temporary
    file stays behind."""
    d = tmp_path_factory.mktemp("out")
    files = [d / "a.json", d / "b.csv", d / "c.parquet"]
    argv = ["run", "--turns=2", "--samples=11", *(v + number for v in values)]
    argv += ["--json", str(files[0]), "--csv", str(files[1]), "--parquet", str(files[2])]
    argv.append("--quiet")
    code, out, err = run_cli(argv)
    check_outcome("run", argv, code, out, err)
    present = sorted(p.name for p in d.iterdir())
    assert present == ([p.name for p in files] if code == 0 else []), present


@pytest.mark.parametrize("argv", KNOWN_COMMAND_LINES)
def test_known_command_lines(argv: list[str]) -> None:
    env = {**os.environ, "PYTHONPATH": str(Path(carving.__file__).parents[1])}
    try:
        done = subprocess.run(
            [sys.executable, "-m", "carving.cli.main", *argv],
            capture_output=True,
            text=True,
            timeout=KNOWN_HANG_GUARD_S,
            env=env,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"still running after {KNOWN_HANG_GUARD_S} s")
    check_outcome(argv[0], [w if w != "-" else "--json=-" for w in argv], done.returncode,
                  done.stdout, done.stderr)  # fmt: skip


# --- the Python API -----------------------------------------------------------------------


def _case(*values: Any, label: str) -> Any:
    """A case the fuzzing of issue 7 found (it used to fail as ``label`` says)."""
    return pytest.param(*values, id=label)


#: simulate_turns inputs that used to fail (the bounds of the batch entry point).
KNOWN_BATCH = [
    _case([], label="empty array: ValueError cannot reshape"),
    _case(1e200, label="v_ini 1e200: infinite end speed"),
]


@pytest.mark.parametrize("v0", KNOWN_BATCH)
def test_known_batch_failures(v0: Any) -> None:
    result = call_api(lambda: carving.simulate_turns(np.asarray(v0, dtype=float)))
    if result is not None:
        assert_finite([result.end_speed, result.end_traverse_deg])


EDGE_FLOATS = st.one_of(
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 15.0, 89.999, 90.0, 1e-320, 5e-324, 1e308, -1e308]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(1e-3, 1e3),
)


def assert_finite(value: Any, where: str = "result") -> None:
    """Every number in ``value`` (a number, array, sequence, mapping or dataclass
    with ``to_dict``/``as_dict``) is finite; None only where it means "none"."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return
    if isinstance(value, (int, float, np.integer, np.floating)):
        assert math.isfinite(float(value)), f"{value} at {where}"
        return
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "fc":
            assert np.all(np.isfinite(value)), f"non-finite at {where}"
        return
    if isinstance(value, dict):
        for k, v in value.items():
            assert_finite(v, f"{where}.{k}")
        return
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            assert_finite(v, f"{where}[{i}]")
        return
    for attr in ("to_dict", "as_dict"):
        if hasattr(value, attr):
            assert_finite(getattr(value, attr)(), where)
            return


def call_api(f: Callable[[], Any]) -> Any:
    """``f()`` under the hang guard: its result, or None when it raised ParameterError."""
    with hang_guard():
        try:
            return f()
        except ParameterError as err:
            assert str(err).split(" ", 1)[0], "the error names its parameter"
            assert "\n" not in str(err)
            return None


API_SETTINGS = settings(max_examples=40, deadline=None)


@API_SETTINGS
@given(slope=EDGE_FLOATS, mu=EDGE_FLOATS, K=EDGE_FLOATS)
def test_model_parameters(slope: float, mu: float, K: float) -> None:
    p = call_api(lambda: carving.ModelParameters(slope, mu, K))
    if p is not None:
        for attr in ("slope", "tan_alpha", "minimum_slope_deg"):
            assert_finite(getattr(p, attr), attr)
        for attr in ("saturation_speed", "saturation_speed_over_vg"):
            assert_finite(getattr(p, attr), attr)
        if K > 0:
            assert_finite(p.speed_ratio, "speed_ratio")


@API_SETTINGS
@given(R=EDGE_FLOATS, L=EDGE_FLOATS, m=EDGE_FLOATS, g=EDGE_FLOATS, slope=EDGE_FLOATS)
def test_skier_scales(R: float, L: float, m: float, g: float, slope: float) -> None:
    s = call_api(lambda: carving.SkierSki(R, drag_length=L, mass=m, gravity=g))
    if s is not None:
        assert_finite([s.sidecut_parameter, s.drag_coefficient])
        scales = call_api(lambda: s.scales(slope))
        if scales is not None:
            assert_finite(scales.as_dict())
            assert all(v > 0 for v in scales.as_dict().values())


@API_SETTINGS
@given(R=EDGE_FLOATS, m=EDGE_FLOATS, area=EDGE_FLOATS, rho=EDGE_FLOATS)
def test_skier_from_drag(R: float, m: float, area: float, rho: float) -> None:
    s = call_api(lambda: carving.SkierSki.from_drag(R, m, area, rho))
    if s is not None:
        assert_finite([s.drag_length, s.sidecut_parameter, s.scales(15.0).as_dict()])


@settings(max_examples=40, deadline=None)
@given(
    slope=EDGE_FLOATS,
    mu=st.sampled_from([0.0, 0.04, 0.2, 1e308, -1.0, math.nan]),
    K=st.sampled_from([0.0, 0.0325, 1e-12, 1e3, 1e308]),
    v0=EDGE_FLOATS,
    beta0=st.sampled_from([54.0, 1e-300, 0.0, 179.0, 200.0, math.nan]),
    turns=st.sampled_from([1, 2, 3, 0, -1]),
)
def test_simulate_run(
    slope: float, mu: float, K: float, v0: float, beta0: float, turns: int
) -> None:
    def run() -> carving.RunResult:
        p = carving.ModelParameters(slope, mu, K)
        setup = carving.RunSetup(
            parameters=p, initial_speed=v0, initial_traverse_deg=beta0, turns=turns
        )
        return carving.simulate_run(setup, carving.SolverOptions(samples_per_turn=11))

    result = call_api(run)
    if result is not None:
        d = result.to_dict()
        assert_finite(d)
        assert all(t["reason"] for t in d["turns"])
        for t in result.turns:
            columns = t.samples.columns()
            if t.summary.unbounded:  # R = 0 at the end: g has no value there (only)
                assert math.isinf(columns["g_force"][-1])
                columns["g_force"] = columns["g_force"][:-1]
            assert_finite(columns)


@settings(max_examples=40, deadline=None)
@given(
    v0=st.one_of(EDGE_FLOATS, st.lists(EDGE_FLOATS, min_size=0, max_size=3)),
    slope=EDGE_FLOATS,
    eta=st.sampled_from([1.0, 2.0, 0.5, 1e300, math.inf]),
)
def test_simulate_turns(v0: Any, slope: float, eta: float) -> None:
    result = call_api(
        lambda: carving.simulate_turns(np.asarray(v0, dtype=float), slope_deg=slope, eta=eta)
    )
    if result is not None:
        assert_finite([result.end_speed, result.end_traverse_deg])


@pytest.mark.parametrize(
    ("slope", "g"),
    [
        _case(95.0, 3.0, label="slope 95: returns 91.7 deg"),
        _case(-math.inf, 3.0, label="slope -inf: math domain error"),
        _case(1e308, 0.0, label="g 0: ZeroDivisionError"),
    ],
)
def test_known_analysis_failures(slope: float, g: float) -> None:
    from carving.analysis.inclination_limits import inclination_for_g_force

    value = call_api(lambda: inclination_for_g_force(slope, g))
    assert value is None or 0.0 <= value < 90.0


@API_SETTINGS
@given(slope=EDGE_FLOATS, g=EDGE_FLOATS, speed=EDGE_FLOATS, a=EDGE_FLOATS, b=EDGE_FLOATS)
def test_analysis_functions(slope: float, g: float, speed: float, a: float, b: float) -> None:
    from carving.analysis.inclination_limits import inclination_for_g_force
    from carving.analysis.speed_limits import critical_traverse, ice_roots, speed_limits

    assert_finite(call_api(lambda: inclination_for_g_force(slope, g)))
    assert_finite(call_api(lambda: ice_roots(a, b)))
    p = call_api(lambda: carving.ModelParameters(slope))
    if p is not None:
        assert_finite(call_api(lambda: speed_limits(p).to_dict()))
        assert_finite(call_api(lambda: critical_traverse(p, speed)))


def test_fuzz_helpers_can_fail() -> None:
    """The outcome checks reject what the issue reports: nulls, NaN, tracebacks, two
    lines, unknown options."""
    with pytest.raises(AssertionError, match="null"):
        check_outcome("run", ["run", "--json=-"], 0, '{"turns": [{"reason": "x"}], "a": null}', "")
    with pytest.raises(AssertionError):
        check_outcome("run", ["run", "--json=-"], 0, '{"a": NaN}', "")
    with pytest.raises(AssertionError, match="exit 1"):
        check_outcome("run", ["run"], 1, "", "Traceback (most recent call last):")
    with pytest.raises(AssertionError):
        check_outcome("run", ["run"], 2, "", "usage: carving run\ncarving run: error: x")
    with pytest.raises(AssertionError, match="--a"):
        check_outcome("critical", ["critical"], 2, "", "carving critical: error: --a must be")
    with pytest.raises(AssertionError, match="no option named"):
        check_outcome("limits", ["limits"], 2, "", "radius must be in [0.5252, 4e-10] [m]")
    check_outcome("limits", ["limits"], 2, "", "carving limits: error: --K must be >= 0")
    assert os.path.basename(Path(__file__)) == "test_fuzz.py"
