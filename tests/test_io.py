"""Atomic file writers (:mod:`carving.io.files`) and the run figures
(:mod:`carving.plotting.run`).

A write either leaves the complete new file or, when interrupted at any point (an
exception or KeyboardInterrupt inside the writer), the previous file untouched and no
temporary file behind.  JSON is standard (no NaN or Infinity tokens).  Written files get
the permissions ``open()`` would give under the umask.  The figures are smoke-tested:
labelled axes, one curve per turn, and files in the format of their suffix.
"""

from __future__ import annotations

import ast
import csv
import errno
import json
import math
import os
import re
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

import carving
from carving.analysis.cycle import asymptotic_turn
from carving.cli.main import main as cli_main
from carving.io import budget, files
from carving.io.budget import check_run_resources, run_size
from carving.io.files import (
    STALE_AFTER_S,
    OutputError,
    StagedOutputs,
    atomic_save,
    atomic_write,
    check_output_path,
    dumps_json,
    finite_or_none,
    output_transaction,
    write_csv,
    write_json,
    write_parquet,
    write_run_csv,
    write_run_json,
    write_run_parquet,
    write_table_chunks,
)
from carving.model.errors import ResourceError
from carving.plotting.run import plot_run, plot_trajectory, plot_turn_panels, save_figure

OLD = "the previous content\n"


def _no_constant(name: str) -> None:
    raise AssertionError(f"JSON contains {name}")


@pytest.fixture
def target(tmp_path):
    """A file with previous content in an otherwise empty directory."""
    p = tmp_path / "result.json"
    p.write_text(OLD, encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def short_run() -> carving.RunResult:
    setup = carving.run_preset("15deg").with_changes(turns=3)
    return carving.simulate_run(setup, carving.SolverOptions(samples_per_turn=41))


# --- complete writes --------------------------------------------------------------------------


def test_write_json_round_trip(target):
    data = {"a": 1, "b": [1.5, 2.5], "c": {"d": "text", "e": 0.0}, "f": True}
    write_json(data, target)
    assert json.loads(target.read_text(encoding="utf-8")) == data
    assert target.read_text(encoding="utf-8").endswith("}\n")
    assert os.listdir(target.parent) == [target.name]


def test_write_csv_round_trip(tmp_path):
    """Header row, one row per element, floats written exactly (repr), NaN as empty."""
    cols = {
        "turn": np.array([1, 1, 2]),
        "direction": np.array(["right", "right", "left"]),
        "v": np.array([0.1, 1.0 / 3.0, math.nan]),
    }
    p = tmp_path / "s.csv"
    write_csv(cols, p)
    with p.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["turn", "direction", "v"]
    assert rows[1:] == [["1", "right", "0.1"], ["1", "right", repr(1.0 / 3.0)], ["2", "left", ""]]
    assert float(rows[2][2]) == 1.0 / 3.0


def test_write_parquet_round_trip(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    cols = {"turn": np.array([1, 2, 3]), "v": np.array([0.5, 0.25, 0.125])}
    p = tmp_path / "s.parquet"
    write_parquet(cols, p)
    table = pq.read_table(p)
    assert table.column_names == ["turn", "v"]
    assert table.column("v").to_pylist() == [0.5, 0.25, 0.125]
    assert os.listdir(tmp_path) == ["s.parquet"]


def test_run_writers(short_run, tmp_path):
    """The run's JSON (status, parameters, turns), CSV and Parquet (every sample)."""
    pq = pytest.importorskip("pyarrow.parquet")
    write_run_json(short_run, tmp_path / "r.json")
    write_run_csv(short_run, tmp_path / "r.csv")
    write_run_parquet(short_run, tmp_path / "r.parquet")
    d = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"), parse_constant=_no_constant)
    assert d["status"] == "completed" and len(d["turns"]) == 3
    with (tmp_path / "r.csv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(short_run.columns())
    assert len(rows) == 1 + 3 * 41
    table = pq.read_table(tmp_path / "r.parquet")
    np.testing.assert_array_equal(table.column("v").to_numpy(), short_run.columns()["v"])
    assert sorted(os.listdir(tmp_path)) == ["r.csv", "r.json", "r.parquet"]


# --- interrupted writes -----------------------------------------------------------------------


@pytest.mark.parametrize("error", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_interrupted_atomic_write_keeps_previous_file(target, error):
    """An exception half-way through the writer leaves the old content, and no temporary
    file, behind; the exception propagates."""
    with pytest.raises(type(error)), atomic_write(target) as f:
        f.write('{"half": ')
        f.flush()
        raise error
    assert target.read_text(encoding="utf-8") == OLD
    assert os.listdir(target.parent) == [target.name]


@pytest.mark.parametrize("error", [ValueError("bad figure"), KeyboardInterrupt()])
def test_interrupted_atomic_save_keeps_previous_file(target, error):
    """atomic_save (figures, Parquet): a saver that writes half the file and then fails."""

    def save(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write("half of a new file")
        raise error

    with pytest.raises(type(error)):
        atomic_save(target, save)
    assert target.read_text(encoding="utf-8") == OLD
    assert os.listdir(target.parent) == [target.name]


def test_interrupted_parquet_write_keeps_previous_file(tmp_path, monkeypatch):
    """A Parquet writer that fails after its first chunk leaves the old file."""
    pq = pytest.importorskip("pyarrow.parquet")
    p = tmp_path / "s.parquet"
    p.write_bytes(b"old")
    real = pq.ParquetWriter.write_batch
    calls = []

    def broken(self, batch, *args, **kwargs):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(self, batch, *args, **kwargs)

    monkeypatch.setattr(pq.ParquetWriter, "write_batch", broken)
    chunks = [{"v": np.arange(3.0)}, {"v": np.arange(3.0)}]
    with pytest.raises(KeyboardInterrupt):
        write_table_chunks(chunks, p, "parquet")
    assert p.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["s.parquet"]


def test_csv_with_unequal_columns_writes_nothing(target):
    with pytest.raises(ValueError):
        write_csv({"a": np.arange(3.0), "b": np.arange(2.0)}, target)
    assert target.read_text(encoding="utf-8") == OLD
    assert os.listdir(target.parent) == [target.name]


def test_successful_write_replaces_the_file(target):
    with atomic_write(target) as f:
        f.write("new\n")
    assert target.read_text(encoding="utf-8") == "new\n"
    assert os.listdir(target.parent) == [target.name]


# --- standard JSON ----------------------------------------------------------------------------


def test_json_never_contains_null_nan_or_infinity(tmp_path):
    """Entries that do not exist or are not finite are left out, each with its reason
    under "omitted"; numpy types become Python ones."""
    data = {
        "nan": math.nan,
        "inf": [math.inf, -math.inf, 1.0],
        "np": np.float64(math.nan),
        "array": np.array([1.0, np.inf, np.nan]),
        "nested": ({"x": np.float32(np.inf), "y": 2.0},),
        "none": None,
        "int": np.int64(7),
        "bool": np.bool_(True),
        "fine": np.array([1.0, 2.0]),
    }
    text = dumps_json(data)
    for token in ("NaN", "Infinity", "null"):
        assert token not in text
    d = json.loads(text, parse_constant=_no_constant)
    assert d == {
        "nested": [{"y": 2.0}],
        "int": 7,
        "bool": True,
        "fine": [1.0, 2.0],
        "omitted": {
            "nan": "is not defined for this input",
            "inf": "has an element that is infinite for this input",
            "np": "is not defined for this input",
            "array": "has an element that is infinite for this input",
            "nested[0].x": "is infinite for this input",
            "none": "does not exist for this input",
        },
    }
    write_json(data, tmp_path / "d.json")
    assert json.loads((tmp_path / "d.json").read_text(encoding="utf-8")) == d


def test_finite_or_none_types():
    out = finite_or_none({1: np.int32(3), "f": np.float64(2.5), "t": (np.bool_(False),)})
    assert out == {"1": 3, "f": 2.5, "t": [False]}
    assert type(out["1"]) is int and type(out["f"]) is float and type(out["t"][0]) is bool


def test_json_of_a_result_with_infinite_values(tmp_path):
    """Without drag (K = 0) the friction-to-drag ratio of the force budget is infinite:
    the asymptotic turn's JSON leaves it out and says why."""
    setup = carving.RunSetup(parameters=carving.ModelParameters(5.0, 0.04, 0.0), turns=2)
    a = asymptotic_turn(setup)
    assert a.exists and math.isinf(a.to_dict()["force_budget"]["friction_to_drag"])
    write_json(a.to_dict(), tmp_path / "c.json")
    d = json.loads((tmp_path / "c.json").read_text(encoding="utf-8"), parse_constant=_no_constant)
    assert "friction_to_drag" not in d["force_budget"]
    assert d["omitted"]["force_budget.friction_to_drag"] == "is infinite for this input"


# --- permissions and paths --------------------------------------------------------------------


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_permissions_follow_the_umask(tmp_path):
    """Written files get what open() gives under the umask (not mkstemp's 0600)."""
    plain = tmp_path / "plain.txt"
    plain.write_text("x", encoding="utf-8")
    write_json({"a": 1}, tmp_path / "a.json")
    write_csv({"a": np.arange(2)}, tmp_path / "a.csv")
    atomic_save(tmp_path / "a.bin", lambda tmp: open(tmp, "wb").close())
    for name in ("a.json", "a.csv", "a.bin"):
        assert _mode(tmp_path / name) == _mode(plain), name
    mask = os.umask(0)
    os.umask(mask)
    if mask & 0o044 == 0:
        assert _mode(tmp_path / "a.json") != 0o600


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077], ids=["022", "027", "077"])
def test_permissions_follow_a_changed_umask(tmp_path, mask):
    """The umask in force when the file is written counts, as for open()."""
    old = os.umask(mask)
    try:
        write_json({"a": 1}, tmp_path / "a.json")
        (tmp_path / "plain.txt").write_text("x", encoding="utf-8")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "a.json") == _mode(tmp_path / "plain.txt") == 0o666 & ~mask


def test_check_output_path(tmp_path):
    ok = check_output_path("--json", tmp_path / "x.JSON", (".json",))
    assert ok == tmp_path / "x.JSON"
    assert check_output_path("--plot", tmp_path / "x.svg", (".png", ".pdf", ".svg"))
    with pytest.raises(OutputError, match=r"^--json must be in an existing directory"):
        check_output_path("--json", tmp_path / "missing" / "x.json", (".json",))
    with pytest.raises(OutputError, match=r"^--csv must end in \.csv"):
        check_output_path("--csv", tmp_path / "x.txt", (".csv",))
    (tmp_path / "dir.json").mkdir()
    with pytest.raises(OutputError, match="not a directory"):
        check_output_path("--json", tmp_path / "dir.json", (".json",))
    assert issubclass(OutputError, ValueError)


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write")
def test_check_output_path_unwritable_directory(tmp_path):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="writable"):
            check_output_path("--json", d / "x.json", (".json",))
    finally:
        d.chmod(0o700)


# --- figures ----------------------------------------------------------------------------------


def _curves(ax) -> list:
    """Lines drawn with a line style (not marker-only)."""
    return [ln for ln in ax.get_lines() if ln.get_linestyle() not in ("None", "none", "")]


def _panels(fig: Figure) -> list:
    return [ax for ax in fig.axes if ax.get_lines() and "beta" in ax.get_xlabel()]


def test_plot_trajectory(short_run):
    fig = plot_trajectory(short_run)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert ax.get_xlabel() and ax.get_ylabel()
    n = sum(len(t.samples) for t in short_run.turns)
    assert sum(len(ln.get_xdata()) for ln in _curves(ax)) == n
    y = np.concatenate([np.asarray(ln.get_xdata(), dtype=float) for ln in _curves(ax)])
    assert y.max() == pytest.approx(short_run.turns[-1].samples.y[-1])
    fig_m = plot_trajectory(short_run, dimensional=True)
    xm = np.concatenate([np.asarray(ln.get_xdata(), dtype=float) for ln in _curves(fig_m.axes[0])])
    assert xm.max() == pytest.approx(13.0 * y.max())
    assert "m" in fig_m.axes[0].get_xlabel()


def test_plot_trajectory_dimensional_needs_scales():
    result = carving.simulate_run(
        carving.RunSetup(parameters=carving.ModelParameters(15.0, 0.04, 0.0), turns=2)
    )
    with pytest.raises(ValueError, match="skier"):
        plot_trajectory(result, dimensional=True)


def test_plot_turn_panels(short_run):
    """Four panels (R, v, Φ, g-force against β), labelled, one curve per turn."""
    fig = plot_turn_panels(short_run)
    panels = _panels(fig)
    assert len(panels) == 4
    for ax in panels:
        assert ax.get_xlabel() and ax.get_ylabel()
        curves = _curves(ax)
        assert len(curves) == len(short_run.turns)
        for ln, turn in zip(curves, short_run.turns, strict=True):
            np.testing.assert_allclose(ln.get_xdata(), turn.samples.beta_deg)
    ylabels = " ".join(ax.get_ylabel() for ax in panels)
    assert "R" in ylabels and "Phi" in ylabels and "g" in ylabels
    by_label = {ax.get_ylabel(): ax for ax in panels}
    v_ax = next(ax for label, ax in by_label.items() if "v" in label and "R" not in label)
    np.testing.assert_allclose(_curves(v_ax)[1].get_ydata(), short_run.turns[1].samples.v)
    one = plot_turn_panels(short_run, turns=[2])
    assert all(len(_curves(ax)) == 1 for ax in _panels(one))


def test_plot_run(short_run):
    """The trajectory above the four panels: every axis labelled."""
    fig = plot_run(short_run)
    panels = _panels(fig)
    assert len(panels) == 4
    assert all(len(_curves(ax)) == len(short_run.turns) for ax in panels)
    drawn = [ax for ax in fig.axes if ax.get_lines()]
    assert len(drawn) == 5
    for ax in drawn:
        assert ax.get_xlabel() and ax.get_ylabel()


def test_plot_run_tells_the_turns_apart():
    """The 15 deg run's panels: turns 1-3 and the last in colour with a legend, turns 4-19
    grey under one entry; the transition dots explained; the g-force axis in g."""
    from carving.plotting.run import MIDDLE_TURNS_COLOUR, TRANSITION_LABEL

    fig = plot_run(carving.simulate_run(carving.run_preset("15deg")))
    traj, r_panel = fig.axes[0], fig.axes[1]
    assert TRANSITION_LABEL in [t.get_text() for t in traj.get_legend().get_texts()]
    legend = [t.get_text() for t in r_panel.get_legend().get_texts()]
    assert legend == ["turn 1", "turn 2", "turn 3", "turns 4–19", "turn 20 (last)"]
    grey = [ln for ln in _curves(r_panel) if ln.get_color() == MIDDLE_TURNS_COLOUR]
    assert len(grey) == 16
    assert [ax.get_ylabel() for ax in _panels(fig)][-1] == "g-force [$g$]"


def test_plot_run_marks_a_failed_end():
    """The 35 deg run loses balance in turn 2 (sec. 35-deg): its end is marked x on the
    trajectory and on every panel, with the reason beside it."""
    result = carving.simulate_run(carving.run_preset("35deg"))
    assert not result.completed
    fig = plot_run(result)
    crosses = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 5
    notes = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert sum("turn 2: balance lost" in n for n in notes) == 2


@pytest.mark.parametrize(("suffix", "magic"), [(".png", b"\x89PNG\r\n\x1a\n"), (".pdf", b"%PDF-"),
                                               (".svg", b"<?xml")])  # fmt: skip
def test_save_figure(short_run, tmp_path, suffix, magic):
    p = tmp_path / f"fig{suffix}"
    save_figure(plot_turn_panels(short_run), p, dpi=50)
    data = p.read_bytes()
    assert data.startswith(magic)
    if suffix == ".svg":
        assert b"<svg" in data
    assert os.listdir(tmp_path) == [p.name]


# --- all or nothing, links, temporary files ---------------------------------------------------


def test_staged_outputs_write_all_or_nothing(tmp_path):
    """A failure on the second file leaves neither: the first target keeps its old
    content, the second never appears, and no temporary file stays."""
    a, b = tmp_path / "a.json", tmp_path / "b.csv"
    a.write_text(OLD, encoding="utf-8")
    with pytest.raises(OSError, match="No space"), output_transaction():
        write_json({"x": 1.0}, a)
        with atomic_write(b) as f:
            f.write("half,")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert a.read_text(encoding="utf-8") == OLD
    assert sorted(os.listdir(tmp_path)) == ["a.json"]
    with StagedOutputs() as out:
        with out.open(a) as f:
            f.write("new a\n")
        out.save(b, lambda tmp: Path(tmp).write_text("new b\n", encoding="utf-8"))
        assert a.read_text(encoding="utf-8") == OLD  # nothing renamed before the end
    assert a.read_text(encoding="utf-8") == "new a\n"
    assert b.read_text(encoding="utf-8") == "new b\n"
    assert sorted(os.listdir(tmp_path)) == ["a.json", "b.csv"]


def test_write_through_a_symbolic_link(tmp_path):
    """Writing to a link replaces the file it points to and keeps the link."""
    real = tmp_path / "data" / "real.json"
    real.parent.mkdir()
    real.write_text(OLD, encoding="utf-8")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_json({"x": 2.0}, link)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert json.loads(real.read_text(encoding="utf-8")) == {"x": 2.0}
    atomic_save(link, lambda tmp: Path(tmp).write_text("saved\n", encoding="utf-8"))
    assert link.is_symlink() and real.read_text(encoding="utf-8") == "saved\n"
    assert sorted(os.listdir(real.parent)) == ["real.json"]


@pytest.mark.skipif(not hasattr(os, "O_TMPFILE"), reason="no O_TMPFILE on this system")
def test_unnamed_temporary_file_while_writing(target):
    """Where the system has O_TMPFILE the file being written has no name, so a kill -9
    cannot leave one behind."""
    with atomic_write(target) as f:
        f.write("new\n")
        f.flush()
        assert os.listdir(target.parent) == [target.name]
    assert target.read_text(encoding="utf-8") == "new\n"


def test_stale_temporary_files_are_removed(target):
    """Temporary files of this naming pattern whose writer died long ago are removed
    when the target is written again; recent ones and other files stay."""
    d = target.parent
    stale = [d / f".{target.name}.ab12cd_9.tmp", d / ".result.k3j4h5g6.json"]
    fresh = d / f".{target.name}.zz99yy88.tmp"
    other = [d / f".{target.name}.notes", d / f".{target.name}.toolongname.tmp"]
    old = time.time() - 2 * STALE_AFTER_S
    for p in [*stale, fresh, *other]:
        p.write_text("x", encoding="utf-8")
    for p in [*stale, *other]:
        os.utime(p, (old, old))
    write_json({"a": 1}, target)
    assert sorted(os.listdir(d)) == sorted([target.name, fresh.name, *(p.name for p in other)])


def test_interrupt_when_the_temporary_file_appears(target, monkeypatch):
    """SIGINT the moment a named temporary file is created (no O_TMPFILE) interrupts
    the write and leaves no empty temporary file."""
    monkeypatch.setattr(files, "_unnamed_temp", lambda directory: None)
    real = tempfile.mkstemp

    def mkstemp_then_sigint(*args, **kwargs):
        made = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)
        return made

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp_then_sigint)
    with pytest.raises(KeyboardInterrupt), atomic_write(target) as f:
        f.write("never\n")
    assert os.listdir(target.parent) == [target.name]
    assert target.read_text(encoding="utf-8") == OLD
    assert not files._NAMED_TEMPS


def test_streamed_csv_equals_the_whole_table(short_run, tmp_path, monkeypatch):
    """The run's CSV written in chunks of a few rows is the table of all samples."""
    monkeypatch.setattr(files, "CHUNK_ROWS", 50)
    write_run_csv(short_run, tmp_path / "r.csv")
    with (tmp_path / "r.csv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    cols = short_run.columns()
    assert rows[0] == list(cols) and len(rows) == 1 + len(cols["v"])
    np.testing.assert_array_equal([float(r[rows[0].index("v")]) for r in rows[1:]], cols["v"])
    assert [r[1] for r in rows[1:]] == list(cols["direction"])


# --- output paths -----------------------------------------------------------------------------


def test_output_path_too_long_or_standard_output(tmp_path):
    long = tmp_path / ("x" * 300 + ".json")
    with pytest.raises(OutputError, match=r"^--json file name is 305 bytes, longer than the 255"):
        check_output_path("--json", long, (".json",))
    with pytest.raises(OutputError, match=r"^--parquet cannot write to standard output"):
        check_output_path("--parquet", "-", (".parquet",))
    # the longest name the file system takes still works: its temporary name is shortened
    longest = tmp_path / ("y" * 250 + ".json")
    check_output_path("--json", longest, (".json",))
    write_json({"a": 1}, longest)
    assert os.listdir(tmp_path) == [longest.name]


# --- the command line: outputs, resources, signals --------------------------------------------


def _carving(*argv: str, **kwargs) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(Path(carving.__file__).parents[1])}
    kwargs.setdefault("stdout", subprocess.PIPE)
    return subprocess.run(
        [sys.executable, "-m", "carving.cli.main", *argv],
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        timeout=300,
        **kwargs,
    )


def _in_process(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = cli_main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_standard_output_to_a_full_device():
    """`carving run --json - >/dev/full`: one line, exit 1, no traceback."""
    with open("/dev/full", "w") as full:
        done = _carving("run", "--turns", "2", "--samples", "11", "--json", "-", stdout=full)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1, done.stderr
    assert len(lines) == 1 and "No space left on device" in lines[0], done.stderr


def test_a_full_disk_on_the_second_output_writes_nothing(tmp_path, monkeypatch, capsys):
    """--json and --csv: the CSV fails (full disk), so the JSON is not written either."""
    import pyarrow.csv as pcsv

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pcsv, "CSVWriter", full)
    a, b = tmp_path / "a.json", tmp_path / "b.csv"
    argv = ["run", "--turns", "2", "--samples", "11", "--quiet"]
    code, _out, err = _in_process([*argv, "--json", str(a), "--csv", str(b)], capsys)
    assert code == 1 and len(err.strip().splitlines()) == 1 and "No space" in err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--parquet", "-", "--parquet cannot write to standard output"),
        ("--plot", "-", "--plot cannot write to standard output"),
        ("--json", "x" * 300 + ".json", "--json file name is 305 bytes"),
    ],
)
def test_outputs_refused_before_any_work(tmp_path, monkeypatch, capsys, option, value, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = _in_process(["run", "--turns", "2", option, value], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"carving run: error: {message}") and err.count("\n") == 1
    assert os.listdir(tmp_path) == []


def test_a_run_too_large_for_memory_is_refused(capsys):
    """10,000 turns of a million samples would need about 1.3 TiB: refused at once,
    saying how much and which options to lower."""
    code, _out, err = _in_process(["run", "--turns", "10000", "--samples", "1000000"], capsys)
    assert code == 2 and err.count("\n") == 1
    assert re.match(
        r"carving run: error: --samples asks for about [0-9.]+ TiB of memory \(10000 turns x "
        r"1000000 samples\), more than the [0-9.]+ [GMT]iB available: lower --samples or --turns",
        err,
    ), err


def test_run_size_estimates_grow_with_the_request(tmp_path, monkeypatch):
    """Memory and file sizes grow as turns x samples; files that do not fit in the free
    space are refused, naming the options."""
    small = run_size(20, 201, scales=True)
    big = run_size(200, 201, scales=True)
    assert big.memory - budget.BASE_MEMORY == 10 * (small.memory - budget.BASE_MEMORY)
    assert big.csv == 10 * small.csv and big.parquet == 10 * small.parquet
    assert run_size(20, 201, scales=False).csv < small.csv
    monkeypatch.setattr(budget, "_free_space", lambda path: 10**6)
    check_run_resources(2, 11, scales=True, outputs={"csv": tmp_path / "r.csv"})
    with pytest.raises(ResourceError, match=r"of disk .* more than the 977 KiB free") as info:
        check_run_resources(20, 201, scales=True, outputs={"csv": tmp_path / "r.csv"})
    assert info.value.cli_message({"samples_per_turn": "--samples", "turns": "--turns"}).endswith(
        "lower --samples or --turns"
    )
    check_run_resources(20, 201, scales=True, outputs={"csv": "-"})  # stdout needs no disk


def _start(tmp_path: Path, *argv: str) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(Path(carving.__file__).parents[1])}
    return subprocess.Popen(
        [sys.executable, "-m", "carving.cli.main", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
    )


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_signal_during_a_long_run(tmp_path, sig, code, word):
    """Ctrl-C or SIGTERM in the middle of a long run: one line, exit 130/143, no file
    and no temporary file left."""
    proc = _start(tmp_path, "run", "--turns", "10000", "--samples", "201", "--csv", "r.csv")
    time.sleep(6.0)  # past start-up: the run is being computed or written
    proc.send_signal(sig)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert err.strip().splitlines() == [f"carving run: {word}; no file was left half-written"]
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_a_signal_swallowed_by_extension_code_still_ends_the_command(
    monkeypatch, capsys, sig, code, word
):
    """Extension code may catch the exception a signal raised and raise another without
    its cause (pybind11's TypeError in matplotlib, as in a CI run): the command still
    ends as the signal asks, with its one line; the same error without a signal is a
    bug and escapes."""
    import carving.cli.presets as presets

    def swallowing(args):
        try:
            os.kill(os.getpid(), sig)
            time.sleep(1.0)
        except BaseException:
            raise TypeError("incompatible function arguments") from None
        return 0

    monkeypatch.setattr(presets, "main", swallowing)
    assert cli_main(["presets"]) == code
    assert capsys.readouterr().err == f"carving presets: {word}; no file was left half-written\n"

    def buggy(args):
        raise TypeError("a bug")

    monkeypatch.setattr(presets, "main", buggy)
    with pytest.raises(TypeError, match="a bug"):
        cli_main(["presets"])


def test_a_second_sigterm_while_the_first_is_handled_still_exits_143(monkeypatch, capsys):
    """SIGTERM, then another while its handler writes the message: the first signal
    decides the exit code (143, not Ctrl-C's 130)."""
    import carving.cli.main as cli
    import carving.cli.presets as presets

    def terminated(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1.0)
        return 0

    calls: list[int] = []

    def second_signal() -> None:  # the second signal arrives once, in the first handler
        calls.append(1)
        if len(calls) == 1:
            raise cli.Terminated

    monkeypatch.setattr(presets, "main", terminated)
    monkeypatch.setattr(cli, "_remove_temporaries", second_signal)
    assert cli_main(["presets"]) == 143
    capsys.readouterr()


def test_help_imports_no_numerical_code():
    """`carving --help` lists the commands without importing a subcommand module or
    numba (the package's own __init__ must be light as well: see wip-core)."""
    code = (
        "import sys; from carving.cli import main as m; "
        "sys.argv = ['carving', '--help']\n"
        "try:\n    m.main()\nexcept SystemExit:\n    pass\n"
        "print(sorted(k for k in sys.modules if k.startswith('carving.cli.') and k != "
        "'carving.cli.main'))"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(carving.__file__).parents[1])}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
    assert "run" in done.stdout and "presets" in done.stdout


@pytest.mark.parametrize(
    ("argv", "loaded"),
    [
        (["--help"], []),
        (["presets"], []),
        (["limits"], []),
        (["limits", "--slope", "20", "--json", "-"], []),
        (["run", "--turns", "1"], ["numba"]),  # the check can fail: a JIT run needs numba
    ],
)
def test_commands_that_integrate_nothing_import_no_numba(tmp_path, argv, loaded):
    """Commands that evaluate only formulas (``presets``, ``limits``, ``--help``) import
    neither numba (about 1 s) nor scipy; the core's compiled functions are created when
    one is first called.  Also with the cache in ``$NUMBA_CACHE_DIR`` (whose stale-cache
    check needs numba's cache locator)."""
    code = (
        "import sys, io, contextlib; from carving.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        main({argv!r})\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print(sorted(m for m in ('numba', 'scipy', 'matplotlib') if m in sys.modules))"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(carving.__file__).parents[1])}
    env.pop("NUMBA_DISABLE_JIT", None)
    # the JIT path: through the ahead-of-time compiled core a run imports no numba either
    # (tests/test_aot.py), which would leave the control case nothing to see
    env["CARVING_AOT"] = "0"
    if not loaded:
        env["NUMBA_CACHE_DIR"] = str(tmp_path)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    modules = ast.literal_eval(done.stdout.strip().splitlines()[-1])
    assert [m for m in modules if m == "numba"] == loaded, modules
    if not loaded:
        assert modules == [], modules


def _caught_signals(pid: int) -> int:
    """The mask of signals process ``pid`` has handlers for (Linux ``/proc``), or -1."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return -1
    for line in status.splitlines():
        if line.startswith("SigCgt:"):
            return int(line.split()[1], 16)
    return -1


def _wait_for_handlers(proc: subprocess.Popen[str], timeout: float = 60.0) -> bool:
    """Wait until ``carving``'s own signal handling is installed in ``proc`` (its SIGTERM
    handler, which Python does not install by itself, is the first thing ``main`` does,
    before it imports the command's modules).  False where ``/proc`` cannot tell."""
    bit = 1 << (signal.SIGTERM - 1)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        mask = _caught_signals(proc.pid)
        if mask == -1:
            return False
        if mask & bit:
            return True
        time.sleep(0.002)
    return False


def test_ctrl_c_during_start_up(tmp_path):
    """Ctrl-C as soon as ``carving`` handles signals, while the command's modules load
    (numpy, numba, the core): one line, exit 130, nothing written.  The signal is sent
    when the process is seen to have installed its handlers, not after a fixed delay,
    which on a loaded machine could fall before the interpreter reached ``main``."""
    proc = _start(tmp_path, "run", "--turns", "10000", "--csv", "r.csv")
    if not _wait_for_handlers(proc):
        time.sleep(0.3)  # no /proc: the delay that works on a quiet machine
    assert proc.poll() is None, "the command ended before the interrupt"
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=120)
    assert not list(tmp_path.iterdir()), "an interrupted start-up left a file"
    # 130, or ended by SIGINT itself (Python does so when the interrupt comes as the
    # interpreter shuts down): a shell reports both as 130.
    assert proc.returncode in (130, -signal.SIGINT), err
    assert err.strip().splitlines() == ["carving run: interrupted; no file was left half-written"]


def test_limits_not_asked_for_are_omitted_as_not_set():
    """A limit the run does not have is reported as "not set", not as missing data."""
    omitted: dict[str, str] = {}
    data = files.standard_json(
        {"limits": {"max_g_force": None, "min_radius": 0.2}, "g_max": None}, omitted
    )
    assert data == {"limits": {"min_radius": 0.2}}
    assert omitted == {"limits.max_g_force": "not set", "g_max": "does not exist for this input"}
