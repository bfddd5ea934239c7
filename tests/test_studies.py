"""Parameter studies (issue 9): grids, stores, resume, executors, sensitivity, plots.

The references are the package's point-by-point API (build_run + simulate_run,
asymptotic_turn): a sweep must give, point for point, what the API gives.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from carving.analysis.cycle import asymptotic_turn
from carving.analysis.spec_build import build_run
from carving.cli.main import main
from carving.model.errors import ParameterError
from carving.model.simulate import simulate_run
from carving.model.spec import RunSpec
from carving.studies.axes import parse_vary
from carving.studies.executors import DaskCluster, InProcess
from carving.studies.runner import prepare, run_study
from carving.studies.sensitivity import Bounds, problem_of, sobol_indices, sobol_sample
from carving.studies.stores import open_results
from carving.studies.study import study_from_options, study_from_toml

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _run(study, out, **kw):
    target = prepare(study, str(out), None, overwrite=kw.pop("overwrite", False))
    return run_study(study, target, command="test", version="0", **kw)


def _same_data(a: xr.Dataset, b: xr.Dataset) -> None:
    """Bit for bit in every data variable."""
    assert sorted(a.data_vars) == sorted(b.data_vars)
    for k in a.data_vars:
        assert a[k].values.tobytes() == b[k].values.tobytes(), k


# --- axes --------------------------------------------------------------------------------------


def test_ranges_and_lists_give_the_values_checked_by_their_options():
    assert parse_vary("slope=5:15:11").values == tuple(float(x) for x in range(5, 16))
    assert parse_vary("mu=0.04,0.07").values == (0.04, 0.07)
    assert parse_vary("root=physical,squared").values == ("physical", "squared")
    assert parse_vary("turns=2:6:3").values == (2, 4, 6)
    assert parse_vary("slope=7:7:1").values == (7.0,)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("slope=15:5:3", "reversed"),
        ("slope=5:5:3", "empty"),
        ("slope=5:15:0", "empty range"),
        ("slope=5:15:2.5", "whole number"),
        ("slope=5:95:3", "(0, 90)"),
        ("nosuch=1,2", "unknown parameter"),
        ("mu=0.04,0.04", "more than once"),
        ("root=physical:squared:2", "list"),
        ("preset=SL", "--set"),
        ("slope", "NAME=start:stop:num"),
    ],
)
def test_bad_axes_are_refused_with_their_reason(text, words):
    with pytest.raises(ParameterError) as err:
        parse_vary(text)
    assert words in str(err.value)


def test_bad_input_on_the_command_line_is_one_line_and_exit_2(tmp_path, capsys):
    out = str(tmp_path / "s.zarr")
    cases = [
        ["--vary", "slope=15:5:3"],
        ["--vary", "slope=5,6", "--vary", "slope=7"],
        ["--vary", "slope=5,6", "--set", "slope=7"],
        # a varied option replaces its alternative at every point: a fixed one is refused
        ["--vary", "v0_kmh=20,30", "--set", "v0=0.5"],
        ["--set", "drag_area=0.3", "--vary", "drag_length=300,400"],
        ["--vary", "nosuch=1"],
        ["--vary", "slope=1:2:100000", "--vary", "mu=0:1:100000", "--vary", "K=0:1:100000"],
    ]
    for words in cases:
        assert main(["sweep", *words, "--out", out, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("carving sweep: error:"), err
    assert main(["sweep", "--vary", "slope=5,6", "--out", str(tmp_path / "no" / "s.zarr")]) == 2
    assert "existing directory" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing was written


def test_a_fixed_option_may_need_a_varied_one(tmp_path, capsys):
    # stance_width needs inside_load: varied here, so every point has both.
    out = tmp_path / "s.zarr"
    words = [
        "--vary",
        "inside_load=0.1,0.2",
        "--set",
        "stance_width=0.3",
        "--compute",
        "asymptotic",
    ]
    assert main(["sweep", *words, "--out", str(out), "--quiet"]) == 0
    ds = open_results(out)
    for i, load in enumerate((0.1, 0.2)):
        spec = RunSpec.from_mapping({"inside_load": load, "stance_width": 0.3})
        reference = asymptotic_turn(build_run(spec).setup)
        assert reference.v_end is not None
        assert float(ds.v_end[i]) == pytest.approx(reference.v_end, rel=1e-12)
    # without the varied one, the points lack it: refused before any work, naming both
    assert main(["sweep", "--vary", "slope=10,12", "--set", "stance_width=0.3",
                 "--out", str(tmp_path / "t.zarr"), "--quiet"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "inside_load is needed with stance_width" in err.replace("-", "_"), err
    assert not (tmp_path / "t.zarr").exists()


# --- sweeps against the point-by-point API ------------------------------------------------------


def test_a_last_turn_sweep_equals_the_runs_point_by_point(tmp_path):
    study = study_from_options(["slope=10,14", "steering=0,4"], ["turns=2"], "last-turn", 3)
    _run(study, tmp_path / "s.zarr")
    ds = open_results(tmp_path / "s.zarr")
    assert ds.v_end.dims == ("slope", "steering")
    assert ds.attrs["set_turns"] == 2 and "study" in ds.attrs
    assert ds.v_end.attrs["units"] == "V_sc" and ds.v_end_kmh.attrs["units"] == "km/h"
    for slope in (10.0, 14.0):
        for steering in (0.0, 4.0):
            spec = RunSpec.from_mapping({"turns": 2, "slope": slope, "steering": steering})
            r = simulate_run(*build_run(spec)[:2])
            got = ds.sel(slope=slope, steering=steering)
            assert float(got.v_end) == r.last_turn.summary.v_end
            assert float(got.g_max) == r.last_turn.summary.g_max
            assert int(got.reason) == r.status.code


def test_an_asymptotic_sweep_equals_asymptotic_turn_and_marks_where_none_exists(tmp_path):
    study = study_from_options(["slope=10,30"], ["root=squared"], "asymptotic")
    _run(study, tmp_path / "a.zarr")
    ds = open_results(tmp_path / "a.zarr")
    ref = asymptotic_turn(build_run(RunSpec.from_mapping({"root": "squared", "slope": 10})).setup)
    at10, at30 = ds.sel(slope=10.0), ds.sel(slope=30.0)
    # The sweep finds the chunk's asymptotic turns together (analysis/cycle_batch.py): to
    # the tolerance of asymptotic_turn (v* to about 1e-13, F'(v*) by a difference).
    assert bool(at10.exists) and float(at10.v_end) == pytest.approx(ref.v_end, rel=1e-12)
    assert float(at10.multiplier) == pytest.approx(ref.multiplier, rel=1e-6)
    assert float(at10.turns_to_converge) == ref.turns_to_converge
    assert float(at10.phi_max_deg) == pytest.approx(ref.turn.summary.phi_max_deg, rel=1e-9)
    # 30 deg is beyond the critical slope of pure carving: no asymptotic turn
    assert not bool(at30.exists) and math.isnan(float(at30.v_end))
    assert int(at30.reason) != 0


# --- stores -------------------------------------------------------------------------------------


def test_every_format_round_trips_to_the_same_dataset(tmp_path):
    study = study_from_options(["slope=10,14", "root=physical,squared"], ["turns=2"], "run", 2)
    sets = []
    for name in ("s.zarr", "s.nc", "s.parquet"):
        _run(study, tmp_path / name)
        sets.append(open_results(tmp_path / name))
    for other in sets[1:]:
        xr.testing.assert_identical(sets[0], other)
    assert sets[0].v_end.dims == ("slope", "root", "turn")
    # the work stores of NetCDF and Parquet are gone
    assert sorted(p.name for p in tmp_path.iterdir()) == [".s.zarr.chunks", "s.nc", "s.parquet",
                                                          "s.zarr"]  # fmt: skip


def test_another_study_on_a_store_is_refused_unless_overwrite(tmp_path, capsys):
    out = str(tmp_path / "s.zarr")
    base = ["sweep", "--compute", "last-turn", "--set", "turns=1", "--out", out, "--quiet",
            "--workers", "1"]  # fmt: skip
    assert main([*base, "--vary", "slope=10,12"]) == 0
    assert main([*base, "--vary", "slope=10,13"]) == 2
    assert "holds another study" in capsys.readouterr().err
    assert main([*base, "--vary", "slope=10,13", "--overwrite"]) == 0
    assert open_results(out).slope.values.tolist() == [10.0, 13.0]


def test_a_store_deleted_by_hand_is_computed_again_not_taken_as_done(tmp_path, capsys):
    """The chunk record beside a Zarr store outlives it: a new store must not read it."""
    out = tmp_path / "s.zarr"
    base = ["sweep", "--compute", "last-turn", "--set", "turns=1", "--out", str(out), "--quiet",
            "--workers", "1"]  # fmt: skip
    assert main([*base, "--vary", "slope=10,12"]) == 0
    shutil.rmtree(out)
    assert main([*base, "--vary", "slope=10,13"]) == 0
    assert "0 done before" in capsys.readouterr().out.splitlines()[-1]
    ds = open_results(out)
    assert ds.slope.values.tolist() == [10.0, 13.0]
    assert np.isfinite(ds.v_end.values).all()


def test_a_study_file_gives_the_same_study_and_is_stored(tmp_path, capsys):
    f = tmp_path / "study.toml"
    f.write_text('compute = "last-turn"\n[vary]\nslope = "10:12:2"\n[set]\nturns = 1\n')
    assert (
        main(["sweep", str(f), "--out", str(tmp_path / "s.zarr"), "--quiet", "--workers", "1"]) == 0
    )
    ds = open_results(tmp_path / "s.zarr")
    same = study_from_options(["slope=10:12:2"], ["turns=1"], "last-turn")
    assert study_from_toml(ds.attrs["study"]) == same
    assert "carving sweep" in ds.attrs["command"] and ds.attrs["carving_version"]


@pytest.mark.slow
def test_sigkill_mid_sweep_then_rerun_gives_the_uninterrupted_store(tmp_path):
    words = ["sweep", "--vary", "slope=8:14:4", "--vary", "mu=0.03,0.06", "--set", "turns=3",
             "--compute", "last-turn", "--chunk-size", "1", "--workers", "1",
             "--quiet"]  # fmt: skip
    killed = tmp_path / "k.zarr"
    env = {**os.environ, "PYTHONPATH": SRC}
    cmd = [sys.executable, "-m", "carving.cli.main", *words, "--out", str(killed)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    record = tmp_path / ".k.zarr.chunks"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if record.is_dir() and len(list(record.iterdir())) >= 2:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = len([p for p in record.iterdir() if p.name.isdigit()])
    assert 0 < done_before < 8, "the sweep was not interrupted mid-way"
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    assert f"{done_before} done before" in again.stdout
    whole = tmp_path / "w.zarr"
    assert main([*words, "--out", str(whole)]) == 0
    _same_data(open_results(killed), open_results(whole))


# --- executors ----------------------------------------------------------------------------------


def test_a_two_worker_dask_cluster_gives_the_local_store(tmp_path):
    from distributed import LocalCluster

    study = study_from_options(["slope=10,13", "mu=0.04,0.08"], ["turns=2"], "last-turn", 1)
    _run(study, tmp_path / "local.zarr", executor=InProcess())
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:  # fmt: skip
        _run(study, tmp_path / "dask.zarr", executor=DaskCluster(cluster.scheduler_address))
    _same_data(open_results(tmp_path / "local.zarr"), open_results(tmp_path / "dask.zarr"))


def test_an_unreachable_scheduler_is_a_one_line_error(tmp_path, capsys):
    words = ["sweep", "--vary", "slope=10,12", "--out", str(tmp_path / "s.zarr"), "--quiet"]
    assert main([*words, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "cannot reach a dask scheduler" in capsys.readouterr().err


# --- sensitivity --------------------------------------------------------------------------------


def test_sobol_indices_of_the_ishigami_function_are_its_known_ones():
    # Ishigami & Homma (1990), a = 7, b = 0.1: S1 = (0.3139, 0.4424, 0),
    # ST = (0.5576, 0.4424, 0.2437) (Saltelli et al. 2008, Global Sensitivity Analysis, 4.4)
    bounds = [Bounds(f"x{i}", -math.pi, math.pi) for i in (1, 2, 3)]
    x = sobol_sample(bounds, 2048, seed=1)
    y = np.sin(x[:, 0]) + 7.0 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    s = sobol_indices(problem_of(bounds), y, seed=1)
    np.testing.assert_allclose(s.first, (0.3139, 0.4424, 0.0), atol=0.03)
    np.testing.assert_allclose(s.total, (0.5576, 0.4424, 0.2437), atol=0.03)


def test_sobol_indices_of_the_model_agree_with_a_brute_force_variance(tmp_path, capsys):
    """S1 of the end speed of one turn over (slope, mu): SALib's estimate against
    Var(E[Y | X_i]) / Var(Y) on a 12 x 12 midpoint grid (uniform on the ranges)."""
    out = tmp_path / "sens.zarr"
    js = tmp_path / "s.json"
    words = ["sensitivity", "--vary", "slope=8:14", "--vary", "mu=0.02:0.1", "--set", "turns=1",
             "--compute", "last-turn", "--samples", "64", "--out", str(out), "--json", str(js),
             "--quiet", "--workers", "1"]  # fmt: skip
    assert main(words) == 0
    import json

    report = json.loads(js.read_text())
    # --samples N as given, and Saltelli's N (D + 2) runs for D = 2 parameters.
    assert (report["samples"], report["runs"]) == (64, 64 * 4)
    got = report["results"][0]["indices"]
    edges = 12
    slopes = 8 + 6 * (np.arange(edges) + 0.5) / edges
    mus = 0.02 + 0.08 * (np.arange(edges) + 0.5) / edges
    axes = [f"{n}={','.join(repr(float(v)) for v in vs)}" for n, vs in (("slope", slopes),
                                                                         ("mu", mus))]  # fmt: skip
    grid = study_from_options(axes, ["turns=1"], "last-turn", 144)
    _run(grid, tmp_path / "grid.zarr")
    y = open_results(tmp_path / "grid.zarr").v_end.values
    var = y.var()
    brute = {"slope": y.mean(axis=1).var() / var, "mu": y.mean(axis=0).var() / var}
    for name, s1 in brute.items():
        assert abs(got[name]["S1"] - s1) <= max(2 * got[name]["S1_conf"], 0.05), (name, got, brute)
    assert brute["slope"] + brute["mu"] <= 1.0 + 1e-12


def test_sensitivity_refuses_a_result_missing_at_sample_points(tmp_path, capsys):
    words = ["sensitivity", "--vary", "slope=20:40", "--set", "root=squared", "--samples", "4",
             "--out", str(tmp_path / "m.zarr"), "--quiet", "--workers", "1"]  # fmt: skip
    assert main(words) == 2
    assert "missing (NaN)" in capsys.readouterr().err


# --- plots --------------------------------------------------------------------------------------


def test_sweep_plot_draws_a_line_and_a_heat_map(tmp_path, capsys):
    out = str(tmp_path / "s.zarr")
    assert main(["sweep", "--vary", "slope=10,14,18", "--vary", "mu=0.04,0.08", "--set",
                 "turns=1", "--compute", "last-turn", "--out", out, "--quiet", "--workers",
                 "1"]) == 0  # fmt: skip
    line, heat = tmp_path / "line.png", tmp_path / "heat.png"
    assert main(["sweep-plot", out, "g_max", "--x", "slope", "--sel", "mu=0.08", "--out",
                 str(line)]) == 0  # fmt: skip
    assert main(["sweep-plot", out, "v_end_kmh", "--x", "slope", "--y", "mu", "--out",
                 str(heat)]) == 0  # fmt: skip
    assert line.stat().st_size > 10_000 and heat.stat().st_size > 10_000
    assert main(["sweep-plot", out, "g_max", "--x", "slope", "--out", str(line)]) == 2
    assert "must fix mu" in capsys.readouterr().err
    assert main(["sweep-plot", out, "nosuch", "--out", str(line)]) == 2
    capsys.readouterr()
    # An axis named twice, or an axis also fixed: the option that is wrong, by its flag.
    for words, flag in ((["--x", "slope", "--y", "slope"], "--y"),
                        (["--x", "slope", "--sel", "slope=10"], "--x")):  # fmt: skip
        assert main(["sweep-plot", out, "g_max", *words, "--out", str(line)]) == 2
        assert capsys.readouterr().err.startswith(f"carving sweep-plot: error: {flag} must")


def test_sweep_plot_labels_name_the_option_by_its_words_symbol_and_unit():
    from carving.plotting.sweep import axis_label, fixed_label

    # The reader sees the option's words and the paper's symbol, never its internal name.
    assert axis_label(None, "slope") == "slope angle α [deg]"
    assert axis_label(None, "mu") == "coefficient of dynamic friction μ"
    assert axis_label(None, "sidecut_radius") == r"ski sidecut radius R$_\mathrm{sc}$ [m]"
    assert axis_label(None, "drag_area").startswith(r"drag area C$_\mathrm{d}$ A")
    assert "_" not in axis_label(None, "v0_kmh").replace(r"$_\mathrm", "")
    assert fixed_label("mu", "0.08") == "μ = 0.08"
    assert fixed_label("slope", "12") == "α = 12 deg"
    assert fixed_label("turn", "3") == "turn = 3"


def test_a_long_variable_name_wraps_to_fit_the_colour_bar_at_column_width():
    from carving.plotting.sweep import LABEL_WIDTH, plot_sweep

    long_name = "multiplier F'(v*) of the turn map at the asymptotic turn"
    ds = xr.Dataset(
        {"m": (("slope", "mu"), np.ones((4, 4)), {"units": "1", "long_name": long_name})},
        coords={"slope": [5.0, 6.0, 7.0, 8.0], "mu": [0.02, 0.04, 0.06, 0.08]},
    )
    fig = plot_sweep(ds, "m", "slope", "mu")
    bar = next(ax for ax in fig.axes if ax.get_ylabel().startswith("multiplier"))
    lines = bar.get_ylabel().split("\n")
    assert len(lines) == 2 and max(map(len, lines)) <= LABEL_WIDTH
    assert " ".join(lines) == long_name
