"""Fuzz tests of the newer commands: sweep, sensitivity, sweep-plot, course,
course-setting, track, fit, serve and ``critical --critical-steering``.

Like :mod:`test_fuzz`, command lines are drawn from pools of edge cases (0, negatives,
±1e308, NaN, inf, words, reversed or empty ranges, unknown names, '-', unwritable paths,
garbage input files) and run in-process under a hang guard.  Every one must end in one
of two ways:

* exit 0, with standard JSON (no NaN, no Infinity, no null) when it went to standard
  output, and a printed report without ``nan``;
* exit 2, with exactly one line on standard error that names an option of the command
  (or the input it could not read), and no output left behind.

Only the cheap parts are fuzzed: grids of a few points, courses of one or two gates
with a small evaluation budget (``--max-evaluations``), one worker, ``--quiet``.
``carving serve`` is given bad ports only (a good one would start serving).  The cases
the hand fuzzing of these commands found are kept as regression cases
(``test_known_*``).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from carving.model.errors import ParameterError
from carving.model.terrain import TerrainProfile, shape_profile
from test_fuzz import UNDEFINED_WORD, _no_constant, assert_plain_json, options_of, run_cli

#: Placeholders of positional arguments an error may name instead of an option.
POSITIONAL_WORDS = {"FILE", "STORE", "VAR", "STUDY.toml"}
#: Numbers and words tried for the options (as in test_fuzz, and a few more).
EDGE = [
    "0",
    "1",
    "-1",
    "0.5",
    "2",
    "3",
    "15",
    "45",
    "89.99",
    "90",
    "100",
    "1e-300",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "abc",
    "",
    "1.5",
    "99999999999999999999",
]
#: Ranges of --vary (and their mistakes): reversed, empty, huge counts, not numbers.
RANGES = [
    "10:20:2",
    "10,20",
    "12",
    "5:1:3",
    "1:2:0",
    "1:2:-1",
    "1:2:1e308",
    "nan:2:3",
    "1:inf:3",
    "1e308:-1e308:3",
    "",
    ",",
    "1,,",
    "a,b",
    "10:20",
    "0,90",
    "20:10",
    "10:10",
    "99999999999999999999",
]
#: Names of --vary, --set, --sel, --x, --y: real, unknown, empty and very long.
NAMES = ["slope", "mu", "K", "v0", "beta0", "steering", "turns", "bogus", "", "a" * 300]


def fuzz(examples: int) -> settings:
    """Hypothesis settings of one test: ``examples`` examples, no deadline."""
    return settings(
        max_examples=examples,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )


def check_outcome(
    command: str, argv: list[str], code: int, out: str, err: str, inputs: tuple[str, ...] = ()
) -> None:
    """The two allowed outcomes of a command line (``inputs``: files it reads, which
    an error may name instead of an option)."""
    if code == 0:
        said = [ln for ln in err.splitlines() if "compil" not in ln and ": wrote " not in ln]
        assert not said, err
        if "--json=-" in argv:
            assert_plain_json(json.loads(out, parse_constant=_no_constant))
        else:
            assert not UNDEFINED_WORD.search(out), out
        return
    assert code == 2, f"exit {code}: {err}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith(f"carving {command}: error: "), line
    named = set(re.findall(r"(?<![\w-])--[A-Za-z][A-Za-z0-9-]*", line)) - {"--help"}
    own = set(options_of(command))
    assert named <= own, f"{sorted(named - own)}: {line}"
    if not named:
        if command == "course" and line.split(": error: ")[1].startswith("gate "):
            return  # a course no carved line gets through names the gate it cannot pass
        words = POSITIONAL_WORDS | {w for p in inputs for w in (p, Path(p).name)}
        assert any(w and w in line for w in words), f"no option named: {line}"


def word(opt: str, values: list[str] | st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    """``--opt=value`` (so that a value starting with '-' is not read as an option)."""
    pool = values if isinstance(values, st.SearchStrategy) else st.sampled_from(values)
    return pool.map(lambda v: f"{opt}={v}")


def some(*words: st.SearchStrategy[str], most: int = 3) -> st.SearchStrategy[list[str]]:
    """Up to ``most`` of ``words`` (each option once)."""
    return st.lists(st.sampled_from(range(len(words))), max_size=most, unique=True).flatmap(
        lambda picked: st.tuples(*(words[i] for i in picked)).map(list)
    )


# --- input files -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Good and bad input files: example tracks, garbage, empty files, a one-row CSV, a
    GPX without points, a course, and a small study's store."""
    d = tmp_path_factory.mktemp("inputs")
    found = {}
    for name in ("ex.gpx", "ex.csv"):
        code, _, err = run_cli(["track", "--write-example", str(d / name)])
        assert code == 0, err
        found[name] = str(d / name)
    garbage = bytes(range(256)) * 8
    for name, content in {
        "bin.gpx": garbage,
        "bin.csv": garbage,
        "bin.fit": garbage,
        "bin.toml": garbage,
        "empty.gpx": b"",
        "empty.csv": b"",
        "empty.fit": b"",
        "empty.toml": b"",
        "one.csv": b"t,lat,lon,ele\n0,46,7,1000\n",
        "nopoints.gpx": b'<?xml version="1.0"?><gpx version="1.1" creator="x" '
        b'xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>'
        b"</trkseg></trk></gpx>",
        "bad.toml": b"hello",
        "course.csv": b"down_m,across_m,side\n10,1.5,left\n20,-1.5,right\n",
        "course.toml": b"[[gates]]\ndown_m = 10\nacross_m = 1.5\nside = 'left'\n",
    }.items():
        (d / name).write_bytes(content)
        found[name] = str(d / name)
    found["missing.gpx"] = str(d / "missing.gpx")
    found["dir"] = str(d)
    store = d / "study.zarr"
    argv = [
        "sweep",
        "--vary",
        "slope=10:20:3",
        "--vary",
        "mu=0,0.05",
        "--compute",
        "last-turn",
        "--set",
        "turns=2",
        "--out",
        str(store),
        "--workers=1",
        "--quiet",
    ]
    code, _, err = run_cli(argv)
    assert code == 0, err
    found["study.zarr"] = str(store)
    return found


def left_behind(d: Path) -> list[str]:
    """Names in ``d``: outputs and temporaries (hidden ones too)."""
    return sorted(p.name for p in d.iterdir())


# --- track and fit ---------------------------------------------------------------------

TRACKS = [
    "ex.gpx",
    "ex.csv",
    "bin.gpx",
    "bin.csv",
    "bin.fit",
    "empty.gpx",
    "empty.csv",
    "empty.fit",
    "one.csv",
    "nopoints.gpx",
    "bin.toml",
    "missing.gpx",
    "dir",
]


@fuzz(30)
@given(
    command=st.sampled_from(["track", "fit"]),
    track=st.sampled_from(TRACKS),
    opts=some(
        word("--window", [*EDGE, "60", "0.05"]),
        word("--hysteresis", EDGE),
        word("--min-turn", [*EDGE, "60"]),
        word("--mu", EDGE),
        word("--K", EDGE),
    ),
    fit_opts=some(
        word("--confidence", [*EDGE, "0.95", "0.999"]),
        word("--drag-length", [*EDGE, "5", "1e6", "400"]),
        most=1,
    ),
)
def test_fuzzed_tracks(
    files: dict[str, str], command: str, track: str, opts: list[str], fit_opts: list[str]
) -> None:
    if command == "fit":  # fit has no skier options
        opts = [o for o in opts if not o.startswith(("--mu=", "--K="))] + fit_opts
    argv = [command, files[track], *opts, "--json=-"]
    code, out, err = run_cli(argv)
    check_outcome(command, argv, code, out, err, inputs=(files[track],))


# --- serve -----------------------------------------------------------------------------


@fuzz(20)
@given(
    port=st.one_of(
        st.integers(max_value=-1).map(str),
        st.integers(min_value=65536).map(str),
        st.sampled_from(["nan", "inf", "", "abc", "1e3", "80.5", "0x50", "1e308"]),
    ),
    host=st.sampled_from(["127.0.0.1", "", "::1", "no such host", "a" * 300]),
)
def test_fuzzed_serve_ports(port: str, host: str) -> None:
    """A bad port is refused before anything listens."""
    argv = ["serve", f"--host={host}", f"--port={port}"]
    code, out, err = run_cli(argv)
    assert code == 2, (argv, code, err)
    check_outcome("serve", argv, code, out, err)


# --- critical --critical-steering ---------------------------------------------------------


@fuzz(12)
@given(
    slope=st.sampled_from(["15", "20", "60", "89.99", "1e-300", "0", "90", "nan", "-1e308"]),
    mu=st.sampled_from(["0", "0.1", "1", "10", "nan", "1e308"]),
    K=st.sampled_from(["0", "0.0325", "10", "1000", "-1", "inf"]),
)
def test_fuzzed_critical_steering(slope: str, mu: str, K: str) -> None:
    argv = [
        "critical",
        "--critical-steering",
        f"--slope={slope}",
        f"--mu={mu}",
        f"--K={K}",
        "--json=-",
    ]
    code, out, err = run_cli(argv)
    check_outcome("critical", argv, code, out, err)


# --- course and course-setting ------------------------------------------------------------

#: A budget small enough for a fuzzed example, and its mistakes.
BUDGET = ["10", "20", "9", "0", "nan", "1e308", "-1"]
COURSE_OPTIONS = (
    word("--gates", ["1", "2", "0", "200000", "-1", "nan", "1.5"]),
    word("--gate-distance", EDGE),
    word("--gate-offset", EDGE),
    word("--slope", EDGE),
    word("--start-speed", [*EDGE, "200"]),
    word("--mu", EDGE),
    word("--eta", EDGE),
    word("--time-limit", EDGE),
    word("--starts", ["1", "0", "21", "nan"]),
    st.just("--angulation"),
    word("--discipline", ["SL", "GS", "bogus"]),
)


@fuzz(30)
@given(
    opts=some(*COURSE_OPTIONS),
    budget=st.sampled_from(BUDGET),
    course=st.sampled_from(
        [
            None,
            "course.csv",
            "course.toml",
            "bin.toml",
            "empty.csv",
            "bad.toml",
            "one.csv",
            "ex.gpx",
            "missing.gpx",
        ]
    ),
)
def test_fuzzed_course(
    files: dict[str, str], opts: list[str], budget: str, course: str | None
) -> None:
    argv = ["course", *([files[course]] if course else []), *opts]
    argv += [f"--max-evaluations={budget}", "--starts=1", "--quiet", "--json=-"]
    if course is None and not any(o.startswith("--gates=") for o in opts):
        argv.append("--gates=1")
    code, out, err = run_cli(argv)
    check_outcome("course", argv, code, out, err, inputs=(files[course],) if course else ())


LISTS = ["10", "12,14", "0", "", ",", "10,10", "nan", "10,inf", "5:1:3", "-1", "1e308", "abc"]


@fuzz(15)
@given(
    distance=st.sampled_from(LISTS),
    offset=st.sampled_from(LISTS[:2] + LISTS[4:]),
    opts=some(*COURSE_OPTIONS[3:8], most=2),
    budget=st.sampled_from(BUDGET[:3]),
)
def test_fuzzed_course_setting(distance: str, offset: str, opts: list[str], budget: str) -> None:
    argv = [
        "course-setting",
        f"--gate-distance={distance}",
        f"--gate-offset={offset}",
        *opts,
        "--gates=1",
        f"--max-evaluations={budget}",
        "--starts=1",
        "--quiet",
        "--json=-",
    ]
    code, out, err = run_cli(argv)
    check_outcome("course-setting", argv, code, out, err)


# --- sweep, sensitivity and sweep-plot -------------------------------------------------------

VARY = st.tuples(st.sampled_from(NAMES), st.sampled_from(RANGES)).map(lambda nv: "=".join(nv))
SET = st.tuples(st.sampled_from(NAMES), st.sampled_from(EDGE)).map(lambda nv: "=".join(nv))
#: Store names: every format, standard output, empty, unwritable, a very long name.
STORES = [
    "s.zarr",
    "s.nc",
    "s.parquet",
    "s.txt",
    "-",
    "",
    "/proc/x.zarr",
    "/proc/x.nc",
    "a" * 300 + ".zarr",
    "missing/s.zarr",
]


def store_path(d: Path, name: str) -> str:
    return name if name in ("-", "") or name.startswith("/") else str(d / name)


@fuzz(30)
@given(
    vary=st.lists(VARY, max_size=2),
    fixed=st.lists(SET, max_size=2),
    compute=st.sampled_from(["last-turn", "asymptotic", "run", "bogus", None]),
    store=st.sampled_from(STORES),
    opts=some(
        word("--chunk-size", ["1", "2", "0", "nan", "1e308"]),
        word("--format", ["zarr", "netcdf", "parquet", "bogus"]),
        word("--scheduler", ["bogus", "tcp://", "a" * 300]),
    ),
)
def test_fuzzed_sweep(
    tmp_path_factory: pytest.TempPathFactory,
    vary: list[str],
    fixed: list[str],
    compute: str | None,
    store: str,
    opts: list[str],
) -> None:
    d = tmp_path_factory.mktemp("sweep")
    argv = ["sweep", *(f"--vary={v}" for v in vary), *(f"--set={s}" for s in fixed)]
    argv += [*([f"--compute={compute}"] if compute else []), *opts, "--set=turns=2"]
    argv += [f"--out={store_path(d, store)}", "--quiet"]
    if not any(o.startswith("--scheduler=") for o in opts):
        argv.append("--workers=1")
    code, out, err = run_cli(argv)
    check_outcome("sweep", argv, code, out, err)
    if code != 0:
        assert left_behind(d) == [], "a refused sweep leaves nothing"


@fuzz(10)
@given(
    vary=st.lists(
        st.tuples(
            st.sampled_from(NAMES[:4] + NAMES[-2:]),
            st.sampled_from(["10:20", "0:0.05", "20:10", "1:1", "nan:1", "10,20", "0:1e308"]),
        ).map("=".join),
        min_size=0,
        max_size=2,
    ),
    samples=st.sampled_from(["4", "3", "0", "nan", "1e308"]),
    of=st.sampled_from([None, "v_end", "bogus", "exists", ""]),
    seed=st.sampled_from([None, "0", "-1", "nan"]),
)
def test_fuzzed_sensitivity(
    tmp_path_factory: pytest.TempPathFactory,
    vary: list[str],
    samples: str,
    of: str | None,
    seed: str | None,
) -> None:
    d = tmp_path_factory.mktemp("sensitivity")
    argv = [
        "sensitivity",
        *(f"--vary={v}" for v in vary),
        f"--samples={samples}",
        "--compute=last-turn",
        "--set=turns=2",
        f"--out={d / 's.zarr'}",
        "--workers=1",
        "--quiet",
        "--json=-",
    ]
    argv += [f"--of={of}"] if of is not None else []
    argv += [f"--seed={seed}"] if seed is not None else []
    code, out, err = run_cli(argv)
    check_outcome("sensitivity", argv, code, out, err)


@fuzz(15)
@given(
    store=st.sampled_from(["study.zarr", "bin.toml", "missing.gpx", "dir", "empty.csv"]),
    var=st.sampled_from(["v_end", "exists", "reason", "bogus", ""]),
    opts=some(
        word("--x", [*NAMES[:3], "", "bogus"]),
        word("--y", [*NAMES[:3], "bogus"]),
        word(
            "--sel",
            ["slope=10", "mu=0", "mu=0.05", "slope=nan", "slope=abc", "bogus=1", "slope", "=1"],
        ),
    ),
    figure=st.sampled_from(["f.png", "f.svg", "f.txt", "-", "/proc/f.png"]),
)
def test_fuzzed_sweep_plot(
    files: dict[str, str],
    tmp_path_factory: pytest.TempPathFactory,
    store: str,
    var: str,
    opts: list[str],
    figure: str,
) -> None:
    d = tmp_path_factory.mktemp("plot")
    out_file = figure if figure.startswith(("/", "-")) else str(d / figure)
    argv = ["sweep-plot", files[store], var, *opts, f"--out={out_file}"]
    code, out, err = run_cli(argv)
    if code == 1:  # an unwritable figure: the write failed, nothing was changed
        assert figure.startswith("/proc/") and "no file was changed" in err, err
        return
    check_outcome("sweep-plot", argv, code, out, err, inputs=(files[store],))
    assert left_behind(d) == ([figure] if code == 0 and figure.startswith("f.") else [])


# --- what the hand fuzzing found ------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        pytest.param(
            ["sweep", "--vary=slope=10,20", "--out=s.zarr", "--scheduler=bogus", "--quiet"],
            id="--scheduler without a port: ValueError traceback",
        ),
        pytest.param(
            ["sweep", "--vary=slope=10,20", "--out=-", "--workers=1", "--quiet"],
            id="--out -: wrote a store named '-'",
        ),
        pytest.param(
            ["sweep", "--vary=slope=5:1:3", "--out=s.zarr", "--workers=1"],
            id="reversed range named no option",
        ),
        pytest.param(
            ["sweep", "--vary=slope=10,20", "--vary=slope=5,6", "--out=s.zarr"],
            id="duplicate --vary named no option",
        ),
        pytest.param(
            ["sweep", "--vary=v0=1e-320,1", "--out=s.zarr", "--workers=1", "--quiet"],
            id="speed below the limit named run's flags --beta0 and --root",
        ),
        pytest.param(
            ["course", "--gates=2", "--max-evaluations=10", "--starts=1", "--quiet"],
            id="course: spent budget said 'course no line could be simulated'",
        ),
    ],
)
def test_known_refusals(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, argv: list[str]) -> None:
    """Each used to end in a traceback, a wrong output or an error naming no option."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(argv)
    assert code == 2, err
    check_outcome(argv[0], argv, code, out, err)
    assert re.search(r"--(scheduler|out|vary|max-evaluations)\b", err), err
    assert left_behind(tmp_path) == []


def test_known_critical_steering_high_friction() -> None:
    """mu = 10 on 15 deg: the walk to a steering angle near 90 deg scanned end speeds past
    the turn map's domain (1e6 V_sc) and ended in "v_fin must hold at most 1e6 speeds"."""
    argv = ["critical", "--critical-steering", "--slope=15", "--mu=10", "--json=-"]
    code, out, err = run_cli(argv)
    assert code == 0, err
    data = json.loads(out, parse_constant=_no_constant)
    assert data["exists"] is False and "no steering angle" in data["message"]
    assert_plain_json(data)


def test_check_outcome_can_fail() -> None:
    """The outcome check rejects tracebacks, two lines, unknown options and errors that
    name nothing."""
    with pytest.raises(AssertionError, match="exit 1"):
        check_outcome("sweep", ["sweep"], 1, "", "Traceback (most recent call last):")
    with pytest.raises(AssertionError):
        check_outcome("sweep", ["sweep"], 2, "", "carving sweep: error: a\nsecond line")
    with pytest.raises(AssertionError, match="--bogus"):
        check_outcome("sweep", ["sweep"], 2, "", "carving sweep: error: --bogus must be")
    with pytest.raises(AssertionError, match="no option named"):
        check_outcome("sweep", ["sweep"], 2, "", "carving sweep: error: slope range is reversed")
    with pytest.raises(AssertionError, match="null"):
        check_outcome("fit", ["fit", "--json=-"], 0, '{"mu": null}', "")
    check_outcome("track", ["track"], 2, "", "carving track: error: x.gpx is empty", ("/a/x.gpx",))


# --- terrain, transitions and angulation schedules of `carving run` -------------------------

#: Numbers for the new options: edge floats, their words, and not numbers at all.
NUMBERS = ["0", "-0", "1", "-1", "0.5", "10", "40", "1e-320", "1e308", "-1e308", "nan", "inf",
           "-inf", "Infinity", "", "abc", "9" * 40, "é", "a" * 300]  # fmt: skip
#: Terrain files: good ones, and NaN, unsorted, duplicate, too few and garbage points.
TERRAIN_CSVS = {
    "good.csv": "distance_m,elevation_m\n" + "".join(f"{10 * i},{-3 * i}\n" for i in range(9)),
    "nan.csv": "distance_m,elevation_m\n0,0\n10,nan\n20,-6\n30,-9\n40,-12\n",
    "unsorted.csv": "distance_m,elevation_m\n0,0\n20,-6\n10,-3\n30,-9\n40,-12\n",
    "duplicate.csv": "distance_m,elevation_m\n0,0\n10,-3\n10,-4\n20,-6\n30,-9\n",
    "four.csv": "distance_m,elevation_m\n0,0\n10,-3\n20,-6\n30,-9\n",
    "one.csv": "distance_m,elevation_m\n0,0\n",
    "header.csv": "distance_m,elevation_m\n",
    "words.csv": "distance_m,elevation_m\na,b\nc,d\n",
    "uphill.csv": "distance_m,elevation_m\n" + "".join(f"{10 * i},{3 * i}\n" for i in range(6)),
    "cliff.csv": "distance_m,elevation_m\n0,1000\n0.001,0\n10,-3\n20,-6\n30,-9\n",
    "huge.csv": "distance_m,elevation_m\n0,1e308\n10,-1e308\n20,1e308\n30,0\n40,1\n",
    "unicode.csv": "distancé,élévation\n0,0\n10,-3\n",
}


@pytest.fixture(scope="module")
def terrain_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("terrain")
    for name, text in TERRAIN_CSVS.items():
        (d / name).write_text(text, encoding="utf-8")
    (d / "bin.gpx").write_bytes(bytes(range(256)) * 4)
    return {name: str(d / name) for name in [*TERRAIN_CSVS, "bin.gpx", "missing.csv"]}


@st.composite
def shapes(draw: st.DrawFn) -> str:
    """Named shapes: real and unknown names, good, bad, repeated and malformed keys."""
    name = draw(st.sampled_from(["constant", "gradient", "knoll", "compression", "bogus", ""]))
    if name == "constant":
        return f"constant:{draw(st.sampled_from(NUMBERS))}"
    keys = ["from", "to", "height", "depth", "length", "at", "slope", "total", "bogus", ""]
    parts = draw(st.lists(st.one_of(
        st.tuples(st.sampled_from(keys), st.sampled_from(NUMBERS)).map("=".join),
        st.sampled_from(keys), st.just("at==1")), max_size=3))  # fmt: skip
    return name + (":" + ",".join(parts) if parts else "")


#: Schedules that are not one: one side only, repeated, empty parts, wrong separators.
MALFORMED_SCHEDULES = ["upper=1", "upper=1,upper=2", "upper=1,,lower=1", "upper:1", "=,=",
                       "upper=1,lower=1,x=2", ":", "0:1,0:2"]  # fmt: skip


@st.composite
def schedules(draw: st.DrawFn) -> str:
    """``upper=X,lower=Y``, tables ``B:V,...`` (unsorted, duplicate, huge knot counts) and
    malformed ones."""
    kind = draw(st.integers(0, 3))
    if kind == 0:
        return f"upper={draw(st.sampled_from(NUMBERS))},lower={draw(st.sampled_from(NUMBERS))}"
    if kind == 1:
        return draw(st.sampled_from(MALFORMED_SCHEDULES))
    if kind == 2:
        n = draw(st.sampled_from([1, 2, 3, 1000, 100_001]))
        knots = [f"{180 * i / max(n - 1, 1):.6g}:1" for i in range(n)]
        if draw(st.booleans()):
            knots[draw(st.integers(0, n - 1))] = draw(st.sampled_from(NUMBERS)) + ":1"
        return ",".join(reversed(knots) if draw(st.booleans()) else knots)
    return draw(st.sampled_from(NUMBERS))


@fuzz(25)
@given(
    terrain=st.one_of(
        st.none(), shapes(), st.sampled_from([*TERRAIN_CSVS, "bin.gpx", "missing.csv"])
    ),
    opts=some(
        st.just("--flight"),
        word("--transition-time", NUMBERS),
        word("--transition-length", NUMBERS),
        word("--lateral-resistance", NUMBERS),
        word("--eta", schedules()),
        word("--angulation-offset", schedules()),
        word("--steering", ["0", "10", "45"]),
        most=3,
    ),
)
def test_fuzzed_run_new_options(
    terrain_files: dict[str, str], terrain: str | None, opts: list[str]
) -> None:
    """`carving run` with a terrain (shapes, files), transitions and schedules."""
    argv = ["run", "--turns=2", "--samples=11", *opts, "--json=-"]
    inputs: tuple[str, ...] = ()
    if terrain is not None:
        given_as = terrain_files.get(terrain, terrain)
        argv.insert(1, f"--terrain={given_as}")
        inputs = (given_as,) if terrain in terrain_files else ()
    code, out, err = run_cli(argv)
    event(f"exit {code}")
    check_outcome("run", argv, code, out, err, inputs=inputs)
    if code == 0:
        turns = json.loads(out)["turns"]
        assert turns and all(isinstance(t["reason"], str) and t["reason"] for t in turns)


@fuzz(60)
@given(
    pairs=st.lists(
        st.one_of(
            st.tuples(st.sampled_from(["eta", "angulation_offset"]), schedules()),
            st.tuples(st.just("terrain"), shapes()),
            st.tuples(
                st.sampled_from(
                    ["transition_time", "transition_length", "lateral_resistance", "steering"]
                ),
                st.sampled_from(NUMBERS),
            ),
            st.tuples(st.just("flight"), st.sampled_from(["true", "false", "1", "nan", ""])),
        ),
        min_size=1,
        max_size=3,
    ),
    form=st.sampled_from(["query", "assignments", "toml"]),
)
def test_fuzzed_specs_of_new_options(pairs: list[tuple[str, str]], form: str) -> None:
    """The same options through a URL query (the web page's state), ``--set`` and a spec
    file: a specification and its run, or the package's own error in one line."""
    import urllib.parse

    from carving import SolverOptions, simulate_run
    from carving.analysis.spec_build import build_run
    from carving.io.spec_files import parse_spec_toml
    from carving.model.spec import RunSpec
    from carving.web.state import resolve_search
    from test_fuzz import assert_finite, call_api

    def spec_and_run() -> object:
        if form == "query":
            query = urllib.parse.urlencode([*pairs, ("turns", "2")])
            state = resolve_search("?" + query)
            assert state.error is None or "\n" not in state.error
            spec = RunSpec.from_query(query)
        elif form == "assignments":
            spec = RunSpec.from_assignments([*(f"{k}={v}" for k, v in pairs), "turns=2"])
        else:
            lines = [f"{k} = {json.dumps(v)}" for k, v in dict(pairs).items()]
            spec = parse_spec_toml("\n".join([*lines, "turns = 2", ""]))
        assert RunSpec.from_query(spec.to_query()) == spec
        built = build_run(spec)
        return simulate_run(built.setup, SolverOptions(samples_per_turn=11))

    result = call_api(spec_and_run)
    event("run" if result is not None else "ParameterError")
    if result is not None:
        assert_finite(result.to_dict())


@fuzz(10)
@given(
    fixed=st.lists(
        st.one_of(
            st.tuples(st.sampled_from(["eta", "angulation_offset"]), schedules()),
            st.tuples(st.just("terrain"), shapes()),
            st.tuples(
                st.sampled_from(["transition_time", "lateral_resistance"]),
                st.sampled_from(NUMBERS[:8]),
            ),
        ).map("=".join),
        max_size=2,
    ),
    vary=st.sampled_from(["slope=10,20", "mu=0,0.1", "eta=1,2", "v0=1e-320,1", "K=0,1e3"]),
)
def test_fuzzed_asymptotic_sweep_new_options(
    tmp_path_factory: pytest.TempPathFactory, fixed: list[str], vary: str
) -> None:
    """The compiled asymptotic sweep with schedules, terrains and transitions fixed."""
    d = tmp_path_factory.mktemp("asymptotic")
    argv = ["sweep", f"--vary={vary}", *(f"--set={f}" for f in fixed), "--compute=asymptotic"]
    argv += [f"--out={d / 's.nc'}", "--workers=1", "--quiet"]
    code, out, err = run_cli(argv)
    event(f"exit {code}")
    check_outcome("sweep", argv, code, out, err)
    if code != 0:
        assert left_behind(d) == []


def test_known_terrain_points(terrain_files: dict[str, str], tmp_path: Path) -> None:
    """Four measured points ended in scipy's "x and y length must be at least 5"
    (ValueError traceback); a 200001-point file smoothed for more than two minutes (the
    cross-validation costs 1-2 ms a point): both are refused, naming --terrain."""
    big = tmp_path / "big.csv"
    big.write_text(
        "distance_m,elevation_m\n" + "".join(f"{0.025 * i},{-0.007 * i}\n" for i in range(20_001))
    )
    for path in (terrain_files["four.csv"], str(big)):
        argv = ["run", f"--terrain={path}", "--turns=1", "--json=-"]
        code, out, err = run_cli(argv)
        assert code == 2, err
        check_outcome("run", argv, code, out, err, inputs=(path,))
        assert "points" in err and "--terrain" in err, err


def test_known_asymptotic_sweep_of_a_terrain(tmp_path: Path) -> None:
    """`sweep --compute asymptotic --set transition_time=0.3` (or a terrain) stored
    invalid_point at every point with exit 0: it is refused, naming --compute."""
    for fixed in ("transition_time=0.3", "terrain=knoll:height=1"):
        argv = ["sweep", "--vary=slope=10,20", f"--set={fixed}", f"--out={tmp_path / 's.nc'}",
                "--workers=1", "--quiet"]  # fmt: skip
        code, out, err = run_cli(argv)
        assert code == 2, err
        check_outcome("sweep", argv, code, out, err)
        assert "--compute asymptotic" in err
        assert left_behind(tmp_path) == []


@pytest.mark.parametrize(
    "make",
    [
        pytest.param(
            lambda: shape_profile("gradient:to=8", math.inf),
            id="shape_profile(slope inf): ValueError math domain error",
        ),
        pytest.param(
            lambda: TerrainProfile(
                (0.0, 1.0, 2.0, 3.0, 4.0), (0.0, 1e308, -1e308, 0.0, 1.0), smoothing=None
            ),
            id="elevations 1e308: scipy ValueError dydx must contain only finite values",
        ),
    ],
)
def test_known_terrain_api_failures(make: Callable[[], object]) -> None:
    """The Python API raised another exception than the package's own."""
    with pytest.raises(ParameterError):
        make()


def test_known_terrain_plane_steeper_than_a_profile() -> None:
    """`--slope 80 --terrain knoll` said "terrain plane_deg must be ...", naming no option."""
    argv = ["run", "--slope=80", "--terrain=knoll", "--turns=1", "--json=-"]
    code, out, err = run_cli(argv)
    assert code == 2, err
    check_outcome("run", argv, code, out, err)
    assert "--terrain knoll: slope" in err, err


@pytest.mark.parametrize("command", ["course", "course-setting"])
def test_known_course_start_below_the_lower_limit(command: str) -> None:
    """`--start-speed=1` named `carving run`'s --beta0 and --root, which a course lacks."""
    argv = [command, "--start-speed=1", "--gates=1", "--max-evaluations=10", "--starts=1"]
    code, out, err = run_cli([*argv, "--quiet", "--json=-"])
    assert code == 2, err
    check_outcome(command, argv, code, out, err)
    assert "--start-speed" in err
