"""Every figure of the paper, regenerated: complete files, journal-ready, data as the paper says.

The figures are written once (``carving figures --out DIR``, in-process) and each test checks
one property: that every PNG and PDF is complete (300 dpi, TrueType fonts), that the drawings
are proportioned, coloured and labelled as a journal asks, and that the data behind each figure
(``figures.json``, the same dicts as ``PaperFigure.data``) is what the paper's captions and text
describe.  Section names are the paper's ``\\label``s.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from carving.cli import figures as cli_figures
from carving.cli.main import main
from carving.figures import FIGURES, FORMATS, PaperFigure, figure_names, write_figures
from carving.figures import registry as figure_registry

ROOT = Path(__file__).resolve().parents[1]
#: The paper's LaTeX, read only where it sits beside the repository (a cross-check).
PAPER_TEX = ROOT.parent / "shared" / "paper" / "modelling-carving-turns-komissarov-2018.tex"

#: The \label of every figure environment of the paper (Komissarov 2018), in its order: the
#: schematics of sec. "The mathematical model" (figure1 to figure4, canting, inclination), sec.
#: "The effect of angulation" (angulation) and appendix "Edge radius of flexed skis" (figure5);
#: the results of secs. "Speed limits imposed by the ICE" (figure6, figure7), "Ideal carving
#: solutions" (fig-tr-r1 to fig-r3), "The approximate similarity of carving runs" (fig-tr-comb,
#: fig-comb), "The snow friction and the critical gradient" (fig-cgrad), "The effect of
#: angulation" (fig-tr-a, fig-a) and "The effect of steering" (fig-tr-r4, fig-r4).
PAPER_ORDER = [
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "canting",
    "inclination",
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
    "angulation",
    "fig-tr-a",
    "fig-a",
    "fig-tr-r4",
    "fig-r4",
    "figure5",
]
SCHEMATIC_LABELS = {
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "canting",
    "inclination",
    "angulation",
    "figure5",
}
PAPER_LABELS = set(PAPER_ORDER)
#: The figures of the model's extensions beyond the paper, listed after the paper's own.
EXTENSION_LABELS = {label for label, spec in FIGURES.items() if spec.kind == "extension"}
ALL_LABELS = PAPER_LABELS | EXTENSION_LABELS
TRAJECTORIES = ("fig-tr-r1", "fig-tr-r2", "fig-tr-r3", "fig-tr-comb", "fig-tr-a", "fig-tr-r4")

pytestmark = pytest.mark.slow


def _describe(fig):
    """What a reader sees of a saved figure: titles, axis labels, legend entries, line colours,
    and for each axes its position [figure fraction] and whether it is a drawing (no frame)."""
    axes = []
    for ax in fig.axes:
        legend = ax.get_legend()
        axes.append(
            {
                "title": ax.get_title(),
                "xlabel": ax.get_xlabel(),
                "ylabel": ax.get_ylabel(),
                "drawing": not ax.axison,
                "colourbar": hasattr(ax, "_colorbar"),
                "aspect": ax.get_aspect(),
                "position": list(ax.get_position().bounds),
                "legend": [t.get_text() for t in legend.get_texts()] if legend else [],
                "lines": [(line.get_label(), line.get_color()) for line in ax.get_lines()],
            }
        )
    suptitle = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return {"size": list(fig.get_size_inches()), "suptitle": suptitle, "axes": axes}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """All figures written by the command line, with their data and what each looks like."""
    out = tmp_path_factory.mktemp("figures") / "new" / "dir"  # --out is created
    looks = {}
    save = figure_registry.save_figure

    def save_and_look(fig, path, dpi):
        save(fig, path, dpi=dpi)
        looks[Path(path).stem] = _describe(fig)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(figure_registry, "save_figure", save_and_look)
        assert main(["figures", "--out", str(out)]) == 0
    manifest = json.loads((out / "figures.json").read_text())
    data = {f["label"]: f for f in manifest["figures"]}
    return out, data, looks


def _data(written, label):
    return written[1][label]["data"]


# --- the registry -------------------------------------------------------------------------------


def test_registry_has_every_figure_of_the_paper_in_its_order():
    assert [label for label in FIGURES if label not in EXTENSION_LABELS] == PAPER_ORDER
    assert figure_names() == list(FIGURES)
    assert list(FIGURES)[: len(PAPER_ORDER)] == PAPER_ORDER  # the extensions come after
    assert set(figure_names("extension")) == {
        "terrain-gradient",
        "terrain-airborne",
        "ext-angulation-phases",
        "ext-crossover",
        "ext-skid",
    }
    assert set(figure_names("schematic")) == SCHEMATIC_LABELS
    assert set(figure_names("result")) == PAPER_LABELS - SCHEMATIC_LABELS
    if PAPER_TEX.exists():
        # Cross-check against the paper's LaTeX where it sits beside the repository: the labels
        # of its figure environments, in order.
        tex = PAPER_TEX.read_text()
        envs = re.findall(r"\\begin\{figure\}.*?\\label\{([^}]+)\}.*?\\end\{figure\}", tex, re.S)
        assert envs == PAPER_ORDER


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
    assert set(data) == ALL_LABELS
    for label in ALL_LABELS:
        assert data[label]["files"] == [f"{label}.png", f"{label}.pdf"]
        for suffix in ("png", "pdf"):
            assert (out / f"{label}.{suffix}").is_file(), (label, suffix)
    # Nothing but the figures, the manifest and no temporary files left behind.
    names = {p.name for p in out.iterdir()}
    assert names == {f"{lab}.{s}" for lab in ALL_LABELS for s in ("png", "pdf")} | {"figures.json"}


def _png_dpi(b: bytes) -> float:
    """The resolution recorded in a PNG's pHYs chunk [dots per inch]."""
    i = b.index(b"pHYs")
    per_metre = int.from_bytes(b[i + 4 : i + 8], "big")
    assert b[i + 12] == 1  # the unit is the metre
    return per_metre * 0.0254


def test_png_files_are_complete_at_300_dpi(written):
    out = written[0]
    for label in ALL_LABELS:
        b = (out / f"{label}.png").read_bytes()
        assert b[:8] == b"\x89PNG\r\n\x1a\n", label
        assert b[-12:-4] == b"\x00\x00\x00\x00IEND", label  # the IEND chunk closes the file
        assert _png_dpi(b) == pytest.approx(300.0, abs=0.5), label
        width, height = int.from_bytes(b[16:20], "big"), int.from_bytes(b[20:24], "big")
        # At least 2 in wide at 300 dpi (a column, less the tight box's trim), at most a page.
        assert 2.0 * 300 <= width <= 7.0 * 300 + 10, (label, width)
        assert height >= 250, (label, height)


def test_pdf_files_are_complete_with_truetype_fonts(written):
    out = written[0]
    for label in ALL_LABELS:
        b = (out / f"{label}.pdf").read_bytes()
        assert b.startswith(b"%PDF-"), label
        assert b.rstrip().endswith(b"%%EOF"), label
        # Type 42 (TrueType) fonts, as journals ask, and no Type 3 font.
        assert b"/Type3" not in b, label
        assert b"/TrueType" in b or b"/CIDFontType2" in b, label


def test_the_style_is_not_set_at_import():
    import matplotlib

    code = "import carving.figures, matplotlib; print(matplotlib.rcParams['pdf.fonttype'])"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == str(matplotlib.rcParamsDefault["pdf.fonttype"])


# --- what a journal asks of a figure -------------------------------------------------------------

#: Internal names that must not reach a figure's text: preset names and LaTeX labels.
INTERNAL = re.compile(r"\d+deg|360-|eq\. s\d|SPEC")


def _internal_name(text: str) -> bool:
    """True for a preset name, a LaTeX label or an identifier with ``_`` outside mathtext."""
    plain = re.sub(r"\$[^$]*\$", "", text)  # what is not typeset
    return bool(INTERNAL.search(text) or "_" in plain)


def _texts(look):
    yield look["suptitle"]
    for ax in look["axes"]:
        yield ax["title"]
        yield ax["xlabel"]
        yield ax["ylabel"]
        yield from ax["legend"]


def test_no_internal_names_in_titles_labels_or_legends(written):
    for label, look in written[2].items():
        for text in _texts(look):
            assert not _internal_name(text), (label, text)


def test_every_plot_axis_has_a_unit(written):
    for label, look in written[2].items():
        for ax in look["axes"]:
            if ax["drawing"] or ax["colourbar"]:  # a colour bar's "turn" counts turns
                continue
            for name in ("xlabel", "ylabel"):
                text = ax[name]
                if text:
                    assert re.search(r"\[.+\]", text), (label, name, text)
            assert ax["xlabel"] or ax["ylabel"], label


def test_figures_fit_a_journal_page(written):
    for label, look in written[2].items():
        width = look["size"][0]
        assert width <= 7.0 + 1e-9, (label, width)


def test_trajectories_are_proportioned_to_their_data(written):
    # Equal aspect, and the axes fill the figure: at most 0.8 in of margins across and down.
    for label in TRAJECTORIES:
        look = written[2][label]
        ax = look["axes"][0]
        assert ax["aspect"] == 1.0, label
        w, h = look["size"]
        _x0, _y0, aw, ah = ax["position"]
        assert (1.0 - aw) * w <= 0.8, (label, aw)
        assert (1.0 - ah) * h <= 0.8, (label, ah, h)


def test_one_colour_per_ski_class_in_every_figure(written):
    from matplotlib.colors import to_hex

    from carving.plotting.palette import SKI_CLASS_COLOURS

    seen = set()
    for label, look in written[2].items():
        for ax in look["axes"]:
            for name, colour in ax["lines"]:
                match = re.match(r"(SL|GS|DH)\b", name)
                ski = match.group(1) if match else ""
                if ski:
                    assert to_hex(colour) == to_hex(SKI_CLASS_COLOURS[ski]), (label, name)
                    seen.add((label, ski))
    assert {s for lab, s in seen if lab == "fig-tr-comb"} == {"SL", "GS", "DH"}
    assert {s for lab, s in seen if lab == "fig-cgrad"} == {"SL", "DH"}


def test_counter_inclined_parts_are_marked(written):
    from carving.model.presets import run_preset
    from carving.model.simulate import simulate_run
    from carving.plotting.run import COUNTER_INCLINED_LABEL

    # The steep run starts counter-inclined (Φ < 0 at β_ini, the root policy's case).
    steep = simulate_run(run_preset("35deg"))
    assert steep.turns[0].samples.phi[0] < 0.0
    d = _data(written, "fig-tr-r3")
    assert d["counter_inclined"]
    legend = written[2]["fig-tr-r3"]["axes"][0]["legend"]
    assert COUNTER_INCLINED_LABEL in legend
    # ... and the flat run never is: no mark, no legend entry.
    assert not _data(written, "fig-tr-r1")["counter_inclined"]
    assert COUNTER_INCLINED_LABEL not in written[2]["fig-tr-r1"]["axes"][0]["legend"]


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
    # Each caption's first sentence, whole ("of eq. str2" does not end it), spelt in ASCII.
    assert out.isascii()
    skid = next(line for line in out.splitlines() if line.startswith("ext-skid"))
    assert "eq. str2 and" in skid and "alpha = 20 deg" in skid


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
    assert "fall line" in ax.get_xlabel() and r"R_\mathrm{sc}" in ax.get_xlabel()


def test_internal_name_check_can_fail():
    assert _internal_name("13deg-SL (asymptotic regime)")
    assert _internal_name("Roots of the Ideal Carving Equation (eq. s2)")
    assert _internal_name("v_ini = 0.5 V_g")
    assert not _internal_name(r"$v_\mathrm{ini} = 0.5\,V_g$, $R$ [$R_\mathrm{sc}$]")


# --- --only updates figures.json ------------------------------------------------------------------


def _manifest(path):
    return [f["label"] for f in json.loads((path / "figures.json").read_text())["figures"]]


def test_only_updates_the_manifest_instead_of_replacing_it(tmp_path, capsys):
    assert main(["figures", "--only", "figure7", "--out", str(tmp_path)]) == 0
    assert main(["figures", "--only", "figure6", "--out", str(tmp_path)]) == 0
    assert _manifest(tmp_path) == ["figure6", "figure7"]  # merged, in the paper's order
    before = json.loads((tmp_path / "figures.json").read_text())["figures"][1]
    assert main(["figures", "--only", "figure6", "--out", str(tmp_path)]) == 0
    after = json.loads((tmp_path / "figures.json").read_text())["figures"]
    assert [f["label"] for f in after] == ["figure6", "figure7"]
    assert after[1] == before  # the other entry is kept as it was
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind
    capsys.readouterr()


def test_only_replaces_a_manifest_that_is_not_one(tmp_path, capsys):
    (tmp_path / "figures.json").write_text("{not json")
    assert main(["figures", "--only", "figure6", "--out", str(tmp_path)]) == 0
    assert _manifest(tmp_path) == ["figure6"]
    capsys.readouterr()


# --- --dpi is bounded -----------------------------------------------------------------------------


@pytest.mark.parametrize("dpi", ["1", "71", "1201", "2400"])
def test_dpi_out_of_range_is_a_one_line_error(tmp_path, capsys, dpi):
    out = tmp_path / "not-created"
    assert main(["figures", "--only", "figure7", "--dpi", dpi, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--dpi" in err and "[72, 1200]" in err and dpi in err
    assert not out.exists()


def test_dpi_at_the_lower_bound_works(tmp_path, capsys):
    # The smallest text stays at least a pixel high: FreeType draws it.
    assert main(["figures", "--only", "figure6", "--dpi", "72", "--out", str(tmp_path)]) == 0
    assert _png_dpi((tmp_path / "figure6.png").read_bytes()) == pytest.approx(72.0, abs=0.5)
    capsys.readouterr()


def test_write_figures_checks_the_dpi(tmp_path):
    from carving.model.errors import ParameterError

    for dpi in (71, 1201, 300.0, True):
        with pytest.raises(ParameterError, match="dpi"):
            write_figures(tmp_path / "x", only=["figure6"], dpi=dpi)  # type: ignore[arg-type]
    assert not (tmp_path / "x").exists()


# --- a signal during writing leaves no temporary file ------------------------------------------


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 128 + 15), (signal.SIGINT, 130)])
def test_a_signal_while_writing_leaves_no_temporary_file(tmp_path, sig, code):
    # A large PNG takes long enough to save that the signal arrives while its temporary file
    # exists; the handlers of `carving figures` turn the signal into an exception, so that the
    # atomic writer removes the file.
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    argv = ["figures", "--only", "figure6", "--dpi", "1200", "--format", "png", "--out"]
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from carving.cli.main import main; sys.exit(main())",
            *argv,
            str(tmp_path),
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 120.0
    while not list(tmp_path.glob(".figure6.*")) and proc.poll() is None:
        assert time.monotonic() < deadline, "no temporary file appeared"
        time.sleep(0.002)
    assert proc.poll() is None, "finished before the signal could be sent"
    proc.send_signal(sig)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert list(tmp_path.iterdir()) == []  # neither the temporary file nor a half figure
    assert b"Traceback" not in err


def test_signal_handlers_are_restored():
    before = (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT))
    with cli_figures.signals_end_cleanly():
        assert signal.getsignal(signal.SIGTERM) is not before[0]
        with pytest.raises(SystemExit) as e:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)
        assert e.value.code == 128 + signal.SIGTERM
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


@pytest.mark.parametrize(
    ("sig", "expected"), [(signal.SIGTERM, SystemExit), (signal.SIGINT, KeyboardInterrupt)]
)
def test_a_signal_swallowed_by_extension_code_still_ends_the_run(sig, expected):
    # matplotlib's pybind11 bindings catch the exception a signal raised while they convert
    # arguments and raise a TypeError without its cause (the CI failure of a SIGTERM during
    # a 1200-dpi PNG); the block still ends as the signal asks.
    def swallowed() -> None:
        try:
            os.kill(os.getpid(), sig)
            time.sleep(1.0)
        except BaseException:
            raise TypeError("incompatible function arguments") from None

    with pytest.raises(expected) as e, cli_figures.signals_end_cleanly():
        swallowed()
    assert isinstance(e.value.__cause__, TypeError)
    if expected is SystemExit:
        assert e.value.code == 128 + sig


def test_an_error_without_a_signal_is_left_alone():
    with pytest.raises(TypeError, match="a bug"), cli_figures.signals_end_cleanly():
        raise TypeError("a bug")


# --- the schematics, from the model's definitions -----------------------------------------------


def test_u_is_the_direction_the_model_moves_in():
    # eq. m4 against the integrated trajectory: the chord between neighbouring samples points
    # along u(β), in left and right turns.
    from carving.figures.schematics_slope import direction_vectors
    from carving.model.presets import run_preset
    from carving.model.simulate import simulate_run

    for turn in simulate_run(run_preset("15deg")).turns[1:3]:
        s = turn.samples
        for i in (20, 100, 180):
            chord = np.array([s.x[i + 1] - s.x[i - 1], s.y[i + 1] - s.y[i - 1]])
            u, c = direction_vectors(float(s.beta[i]), turn.direction)
            assert chord / np.linalg.norm(chord) == pytest.approx(u, abs=1e-3), turn.direction
            # c turns u towards the inside: the chord's change has the direction of c (eq. m9).
            ahead = np.array([s.x[i + 2] - s.x[i], s.y[i + 2] - s.y[i]])
            behind = np.array([s.x[i] - s.x[i - 2], s.y[i] - s.y[i - 2]])
            bend = ahead / np.linalg.norm(ahead) - behind / np.linalg.norm(behind)
            assert float(np.dot(bend, c)) > 0.99 * float(np.linalg.norm(bend))


def test_figure2_vectors(written):
    d = _data(written, "figure2")
    u, c, du = (np.array(d[k]) for k in ("u", "c", "du"))
    assert np.linalg.norm(u) == pytest.approx(1.0) and np.linalg.norm(c) == pytest.approx(1.0)
    assert d["u_dot_c"] == pytest.approx(0.0, abs=1e-12)
    # du over a finite Δβ points along c at the middle of the interval: at Δβ/2 from c(β).
    b0, b1 = d["beta_deg"]
    assert d["du_angle_to_c_deg"] == pytest.approx(0.5 * (b1 - b0), abs=1e-6)
    assert np.linalg.norm(du) == pytest.approx(2.0 * math.sin(math.radians(0.5 * (b1 - b0))))


def test_figure3_c_points_inside_each_turn(written):
    d = _data(written, "figure3")
    assert set(d) == {"left", "right"}
    for direction, sign in (("right", 1.0), ("left", -1.0)):
        at_fall_line = next(p for p in d[direction] if abs(p["beta_deg"] - 90.0) < 1.0)
        # eq. m9 at β = 90°: c = ±i.
        assert at_fall_line["c"] == pytest.approx([sign, 0.0], abs=0.02)


def test_figure4_upper_and_lower_c(written):
    turns = _data(written, "figure4")["turns"]
    assert [t["direction"] for t in turns] == ["left", "right", "left"]
    for t in turns:
        assert t["upper_c"][1] <= 90.0 <= t["lower_c"][0]
        assert t["upper_c"][0] < 90.0 < t["lower_c"][1]


def test_canting_balance_in_the_three_cases(written):
    left, centre, right = _data(written, "canting")["cases"]
    assert left["psi_deg"] < left["phi_deg"] and left["unbalanced"] > 0.0 and left["wall"] == 0.0
    assert centre["platform"] == pytest.approx(1.0) and centre["unbalanced"] == 0.0
    assert right["wall"] > 0.0 and right["unbalanced"] == 0.0
    for case in (left, centre, right):
        rest = case["wall"] + case["unbalanced"]
        assert case["platform"] ** 2 + rest**2 == pytest.approx(1.0)


def test_inclination_is_a_stacked_lower_c_sample(written):
    d = _data(written, "inclination")
    assert 90.0 < d["beta_deg"] < 180.0  # the Lower-C, as the caption says
    assert d["psi_deg"] == pytest.approx(d["phi_deg"], abs=1e-9)  # stacked: Ψ = Φ
    assert 10.0 < d["phi_deg"] < 80.0


def test_angulation_sample_follows_the_offset_law(written):
    d = _data(written, "angulation")
    # tan Ψ = A + tan Φ with A = tan 30° (sec. "The effect of angulation").
    tan_psi = math.tan(math.radians(d["psi_deg"]))
    assert tan_psi == pytest.approx(
        math.tan(math.radians(30.0)) + math.tan(math.radians(d["phi_deg"]))
    )
    assert d["theta_deg"] > 0.0 and d["reactions"]["wall"] > 0.0


def test_figure5_sidecut_geometry(written):
    d = _data(written, "figure5")
    plan = d["plan"]
    # eq. r1 and its approximation eq. r2, which it matches to O(δ²).
    approx = plan["half_length_m"] ** 2 / (2.0 * plan["R_sc_m"])
    assert plan["h_sc_m"] == pytest.approx(approx, rel=plan["delta_rad"] ** 2)
    assert 0.02 < plan["h_sc_m"] < 0.03  # about 2.6 cm for the SL ski
    pressed = d["pressed"]
    assert pressed["DG_dot_BG"] == pytest.approx(0.0, abs=1e-12)  # the right angle at G
    assert pressed["h_sc"] == pytest.approx(
        pressed["h"] * math.cos(math.radians(pressed["psi_deg"]))
    )
    # The model's turn radius at the sample is R_sc cos Ψ (eq. turn-rr).
    assert d["sample"]["R"] == pytest.approx(d["sample"]["cos_psi"], rel=1e-9)
