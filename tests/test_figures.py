"""Every result figure of the paper, regenerated: files complete, data as the paper describes.

The figures are written once (``carving figures --out DIR``, in-process) and each test checks
one property: that every PNG and PDF is complete, and that the data behind each figure
(``figures.json``, the same dicts as ``PaperFigure.data``) is what the paper's captions and text
describe.  Section names are the paper's ``\\label``s.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import time
from pathlib import Path

import pytest

from carving.cli import figures as cli_figures
from carving.cli.main import main
from carving.figures import FIGURES, FORMATS, PaperFigure, figure_names, write_figures

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT.parent / "shared" / "paper" / "modelling-carving-turns-komissarov-2018.tex"

#: The paper's result figures (its \label names), docs/published-results.md.
PAPER_LABELS = {
    "figure6",
    "figure7",
    "fig-tr-r1",
    "fig-r1",
    "fig-tr-r2",
    "fig-r2",
    "fig-tr-r3",
    "fig-r3",
    "fig-tr-comb",
    "fig-comb",
    "fig-cgrad",
    "fig-a",
    "fig-tr-r4",
    "fig-r4",
    "fig-tr-a",
}

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """All figures written by the command line, with its output and the time it took."""
    out = tmp_path_factory.mktemp("figures") / "new" / "dir"  # --out is created
    t0 = time.perf_counter()
    code = main(["figures", "--out", str(out)])
    seconds = time.perf_counter() - t0
    assert code == 0
    manifest = json.loads((out / "figures.json").read_text())
    data = {f["label"]: f for f in manifest["figures"]}
    return out, data, seconds


def _data(written, label):
    return written[1][label]["data"]


# --- the registry -------------------------------------------------------------------------------


def test_registry_has_every_result_figure_of_the_paper():
    assert set(FIGURES) == PAPER_LABELS
    assert figure_names() == list(FIGURES)


@pytest.mark.skipif(not PAPER.exists(), reason="the paper's LaTeX is not beside the repository")
def test_registry_matches_the_papers_figure_labels():
    tex = PAPER.read_text()
    labels = set(re.findall(r"\\label\{(fig-[\w-]+|figure[67])\}", tex))
    assert labels == PAPER_LABELS


def test_each_figure_is_a_function_named_after_its_label():
    import carving.figures as figs

    for label, spec in FIGURES.items():
        assert getattr(figs, label.replace("-", "_")) is spec.draw
        assert spec.caption and spec.section


def test_command_line_formats_are_the_writers():
    assert cli_figures.FORMATS == FORMATS


# --- the files ----------------------------------------------------------------------------------


def test_every_figure_written_as_png_and_pdf(written):
    out, data, _ = written
    assert set(data) == PAPER_LABELS
    for label in PAPER_LABELS:
        assert data[label]["files"] == [f"{label}.png", f"{label}.pdf"]
        for suffix in ("png", "pdf"):
            assert (out / f"{label}.{suffix}").is_file(), (label, suffix)
    # Nothing but the figures, the manifest and no temporary files left behind.
    names = {p.name for p in out.iterdir()}
    assert names == {f"{lab}.{s}" for lab in PAPER_LABELS for s in ("png", "pdf")} | {
        "figures.json"
    }


def test_png_files_are_complete(written):
    out = written[0]
    for label in PAPER_LABELS:
        b = (out / f"{label}.png").read_bytes()
        assert b[:8] == b"\x89PNG\r\n\x1a\n", label
        assert b[-12:-4] == b"\x00\x00\x00\x00IEND", label  # the IEND chunk closes the file
        assert len(b) > 20_000, (label, len(b))
        width, height = int.from_bytes(b[16:20], "big"), int.from_bytes(b[20:24], "big")
        assert width >= 600 and height >= 300, (label, width, height)


def test_pdf_files_are_complete(written):
    out = written[0]
    for label in PAPER_LABELS:
        b = (out / f"{label}.pdf").read_bytes()
        assert b.startswith(b"%PDF-"), label
        assert b.rstrip().endswith(b"%%EOF"), label
        assert len(b) > 10_000, (label, len(b))


def test_the_whole_set_is_fast(written):
    # Runs take milliseconds and the critical table about a second; allow for a slow machine
    # (and a first compilation of the core).
    assert written[2] < 120.0


# --- the data behind each figure, against the paper ----------------------------------------------


def test_figure6_roots(written):
    # figure6: a > 1 gives none, one or two roots depending on b; 0 < a < 1 one or none.
    left, right = _data(written, "figure6")["panels"]
    assert left["a"] > 1.0 and 0.0 < right["a"] < 1.0
    assert sorted(line["count"] for line in left["lines"]) == [0, 1, 2]
    assert {line["count"] for line in right["lines"]} == {0, 1}
    for panel in (left, right):
        for line in panel["lines"]:
            for xi in line["roots"]:
                # sqrt(ξ² − 1) = aξ + b, the unsquared equation (eq. s2).
                assert math.sqrt(xi * xi - 1.0) == pytest.approx(line["a"] * xi + line["b"])
    b_c, xi_c = _data(written, "figure6")["merge_point"]
    assert b_c == pytest.approx(-math.sqrt(left["a"] ** 2 - 1.0))
    assert xi_c == pytest.approx(left["a"] / math.sqrt(left["a"] ** 2 - 1.0))


def test_figure7_root_counts(written):
    d = _data(written, "figure7")
    # one root: a < 1 with a + b ≥ 0 and a > 1 with b < −a; two: −a ≤ b < b_c; none elsewhere.
    assert [p["count"] for p in d["probes"]] == [1, 0, 0, 2, 1]
    assert sum(d["fraction"].values()) == pytest.approx(1.0)
    assert all(d["fraction"][k] > 0.01 for k in ("0", "1", "2"))


def test_fig_tr_r1_shows_the_first_few_turns(written):
    d = _data(written, "fig-tr-r1")
    assert d["preset"] == "5deg" and d["slope_deg"] == 5.0
    assert 3 <= d["turns_drawn"] <= 10


def test_fig_r1_has_20_turns_converging_slowly(written):
    # Flat slope: 20 curves, slow convergence to an asymptotic turn below V_sc.
    d = _data(written, "fig-r1")
    assert d["turns"] == 20 and d["completed"]
    v = d["end_speeds"]
    assert all(b > a for a, b in itertools.pairwise(v))  # still growing after 20 turns
    assert v[-1] < 1.0


def test_fig_tr_r2_on_the_same_section_as_fig_tr_r1(written):
    d1, d2 = _data(written, "fig-tr-r1"), _data(written, "fig-tr-r2")
    assert d2["preset"] == "15deg"
    assert d2["turns_drawn"] > d1["turns_drawn"]  # shorter turns on the same section
    assert d2["y_end"] <= d2["section"][0][1]
    assert d1["y_end"] <= d2["section"][0][1]


def test_fig_r2_has_20_turns_converged(written):
    # Moderately steep slope: converged within a few turns, speed just below V_sc.
    d = _data(written, "fig-r2")
    assert d["turns"] == 20 and d["completed"] and d["settled"]
    assert 0.95 < d["end_speed"] < 1.0
    assert d["last"]["R_min"] == pytest.approx(0.12, abs=0.01)


def test_fig_r3_ends_in_the_upper_c_of_the_second_turn(written):
    # Steep slope: singular before the fall line of the second turn.
    for label in ("fig-r3", "fig-tr-r3"):
        d = _data(written, label)
        assert d["turns"] == 2 and d["last_turn"] == 2, label
        assert d["end_reason"] == "no_balance", label
        assert d["end_beta_deg"] < 90.0, label
        assert not d["completed"]


def test_fig_comb_larger_K_smaller_inclination_and_g_force(written):
    d = _data(written, "fig-comb")
    assert d["order"] == ["SL", "GS", "DH"]
    sl, gs, dh = (d[s] for s in d["order"])
    assert sl["K"] < gs["K"] < dh["K"]
    assert gs["K"] == pytest.approx(0.075)  # 30/400, not the printed 0.0875
    assert sl["phi_max_deg"] > gs["phi_max_deg"] > dh["phi_max_deg"]
    assert sl["g_max"] > gs["g_max"] > dh["g_max"]
    assert all(abs(x["multiplier"]) < 1.0 for x in (sl, gs, dh))  # stable asymptotic turns


def test_fig_tr_comb_larger_K_longer_turns(written):
    d = _data(written, "fig-tr-comb")
    lengths = [d[s]["turn_length"] for s in ("SL", "GS", "DH")]
    assert lengths[0] < lengths[1] < lengths[2]
    drawn = [d[s]["turns_drawn"] for s in ("SL", "GS", "DH")]
    assert drawn[0] >= drawn[1] >= drawn[2] >= 3


def test_fig_cgrad_six_points_two_fits(written):
    d = _data(written, "fig-cgrad")
    assert d["critical_inclination_deg"] == 70.0
    points = d["points"]
    assert len(points) == 6
    assert set(d["fits"]) == {"SL", "DH"}
    for p in points:
        assert p["phi_max_deg"] == pytest.approx(70.0, abs=1e-3)
    for ski in ("SL", "DH"):
        tans = [p["tan_alpha_c"] for p in points if p["ski"] == ski]
        assert tans == sorted(tans)  # more friction allows a steeper slope
        fit = d["fits"][ski]
        assert fit["slope"] > 0.0 and fit["rms_residual"] < 0.01
        # The analytic line is "not far away" from the numerical data.
        for p, a in zip([p for p in points if p["ski"] == ski], d["analytic"][ski], strict=True):
            assert p["alpha_c_deg"] == pytest.approx(a, abs=1.5)
    sl = [p["tan_alpha_c"] for p in points if p["ski"] == "SL"]
    dh = [p["tan_alpha_c"] for p in points if p["ski"] == "DH"]
    assert all(b > a for a, b in zip(sl, dh, strict=True))  # DH skis allow steeper slopes


def test_fig_a_angulated_completes_stacked_stops_short(written):
    d = _data(written, "fig-a")
    ang, st = d["360-angulated"], d["360-stacked"]
    assert ang["completed"] and ang["beta_end_deg"] == pytest.approx(54.0 + 360.0)
    assert not st["completed"] and st["reason"] == "stopped"
    assert 300.0 < st["beta_end_deg"] < 360.0
    # "peaks at ≈67° when β ≈ 130°": the ski angle Ψ.
    assert ang["psi_max_deg"] == pytest.approx(67.0, abs=2.0)
    assert ang["beta_at_psi_max_deg"] == pytest.approx(130.0, abs=5.0)
    assert ang["R_min"] < st["R_min"] and ang["g_max"] > st["g_max"]


def test_fig_r4_steered_run_converges(written):
    d = _data(written, "fig-r4")
    assert d["turns"] == 20 and d["completed"] and d["settled"]
    assert d["last"]["beta_start_deg"] == pytest.approx(180.0 - 162.0 + 45.0)


def test_steered_trajectories(written):
    for label, start in (("fig-tr-r4", 63.0), ("fig-tr-a", 48.0)):
        d = _data(written, label)
        assert d["completed"] and 3 <= d["turns_drawn"] <= 20, label
        assert d["last"]["beta_start_deg"] == pytest.approx(start), label


# --- the command line and the API ----------------------------------------------------------------


def test_only_makes_one_figure(tmp_path, capsys):
    code = main(["figures", "--only", "fig-r3", "--out", str(tmp_path)])
    assert code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fig-r3.pdf",
        "fig-r3.png",
        "figures.json",
    ]
    assert "fig-r3" in capsys.readouterr().out


def test_only_with_an_unknown_name_lists_the_valid_ones(tmp_path, capsys):
    out = tmp_path / "not-created"
    code = main(["figures", "--only", "fig-r9", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--only" in err and "fig-r9" in err
    assert all(label in err for label in PAPER_LABELS)
    assert not out.exists()  # nothing is created on bad input


def test_out_must_be_a_creatable_directory(tmp_path, capsys):
    f = tmp_path / "a-file"
    f.write_text("x")
    for bad in (f, f / "below-a-file"):
        code = main(["figures", "--only", "figure7", "--out", str(bad)])
        assert code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--out" in err


def test_bad_format_and_dpi_are_one_line_errors(tmp_path, capsys):
    for argv in (["--format", "jpg"], ["--dpi", "0"]):
        with pytest.raises(SystemExit) as e:
            code = main(["figures", "--out", str(tmp_path), *argv])
            raise SystemExit(code)
        assert e.value.code == 2
        assert capsys.readouterr().err.count("\n") == 1


def test_list_prints_every_label(capsys):
    assert main(["figures", "--list"]) == 0
    out = capsys.readouterr().out
    assert [line.split()[0] for line in out.splitlines()] == list(FIGURES)


def test_write_figures_api(tmp_path):
    written = write_figures(tmp_path, only=["figure6"], formats=("svg",), manifest=False)
    assert [w.label for w in written] == ["figure6"]
    assert written[0].paths == (tmp_path / "figure6.svg",)
    assert (tmp_path / "figure6.svg").read_text().rstrip().endswith("</svg>")
    assert not (tmp_path / "figures.json").exists()


def test_write_figures_rejects_bad_input_before_writing(tmp_path):
    from carving.model.errors import ParameterError

    out = tmp_path / "x"
    with pytest.raises(ParameterError, match="only"):
        write_figures(out, only=["nope"])
    with pytest.raises(ParameterError, match="formats"):
        write_figures(out, formats=("bmp",))
    assert not out.exists()


def test_a_figure_function_returns_figure_and_data():
    from matplotlib.figure import Figure

    pf = FIGURES["fig-tr-r3"].draw()
    assert isinstance(pf, PaperFigure) and isinstance(pf.figure, Figure)
    assert pf.label == "fig-tr-r3"
    json.dumps(pf.data)  # plain data
    ax = pf.figure.axes[0]
    assert "fall line" in ax.get_xlabel() and "R_{sc}" in ax.get_xlabel()
