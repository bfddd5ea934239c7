"""The web explorer without a browser: its state and URL, files, callbacks and command.

The browser tests are in tests/test_web_browser.py.  Here the server is driven over HTTP
(the Dash callback endpoint, the download route) and the command ``carving serve`` as a
process; every number is checked against the Python API for the same specification.
"""

from __future__ import annotations

import base64
import io
import json
import os
import signal
import socket
import subprocess
import sys
import urllib.parse
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

pytest.importorskip("dash", reason="the web extra is not installed: pip install -e '.[web]'")

from carving.analysis.critical import critical_gradient
from carving.analysis.spec_build import build_run
from carving.cli.main import main
from carving.model.errors import ParameterError, ResourceError
from carving.model.option_names import SPEC_OPTION_OF
from carving.model.simulate import simulate_run
from carving.model.spec import RunSpec
from carving.model.spec_options import OPTION_BY_NAME
from carving.plotting.palette import SKID_PHASE_COLOUR
from carving.web import critical_map as cmap
from carving.web.app import package_version
from carving.web.callbacks import draw_state, label_of
from carving.web.controls import (
    SLIDERS,
    TERRAIN_EXAMPLES,
    page_order,
    slider_text,
    slider_value,
)
from carving.web.downloads import csv_parameters, csv_preamble, file_name, run_file
from carving.web.figures import SKID_NAME, TRANSITION_NAME
from carving.web.messages import error_text, plain_message
from carving.web.runs import MAX_SAMPLES, critical_of, run_of, slope_search
from carving.web.state import (
    MAX_URL_CHARS,
    changed,
    hash_of,
    pins_from_hash,
    resolve_search,
    shown_values,
)
from web_support import get, running_server

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def server():
    with running_server() as s:
        yield s


# --- state and URL ----------------------------------------------------------------------------


def test_a_url_query_is_a_run_spec_query():
    state = resolve_search("?preset=GS&slope=12&turns=4")
    assert state.error is None
    assert state.built.spec == RunSpec.from_query("preset=GS&slope=12&turns=4")
    assert resolve_search(state.query).built.spec == state.built.spec  # reload: the same run
    # the default run has the empty query; an option equal to the preset's is dropped
    assert resolve_search("").query == ""
    assert resolve_search("?slope=15").query == ""


@pytest.mark.parametrize(
    ("query", "words"),
    [
        ("slope=abc", "slope must be a number in (0, 90) [deg], got 'abc'"),
        ("slope=95", "slope must be in (0, 90) [deg], got 95"),
        ("slope=0", "slope must be in (0, 90) [deg], got 0"),
        ("preset=nope", "preset must be one of SL, GS, DH"),
        ("turns=2.5", "turns must be"),
        ("bogus=1", "unknown option 'bogus'"),
        (
            "v0=0.3",
            "v0 must be at least the lower speed limit 0.396858 V_sc at the initial traverse "
            "angle 54 deg (eq. cc2d), got 0.3 V_sc",
        ),
        ("slope=" + "9" * 500, "slope has at most 100 characters, got 500"),
        ("x" * 500 + "=1", "an option name has at most 100 characters"),
        ("slope=1" * 1000, f"at most {MAX_URL_CHARS} are read"),
        ("v0=0.5&v0_kmh=30", "v0 cannot be combined with v0_kmh"),
        ("turns=10000", f"more than the {MAX_SAMPLES} samples the page draws"),
    ],
)
def test_bad_queries_give_one_line_naming_the_option(query, words):
    state = resolve_search(query)
    assert state.built is None
    assert words in state.error
    assert "\n" not in state.error and len(state.error) < 400
    assert "Traceback" not in state.error


def test_messages_name_options_as_the_url_does_not_as_flags():
    error = resolve_search("v0=0.3").error
    assert "use root policy 'squared' to follow the squared equation" in error
    assert "--" not in error


def test_a_changed_option_drops_its_alternatives():
    pairs = (("preset", "GS"), ("v0_kmh", "30"))
    assert changed(pairs, "v0", "0.6") == (("preset", "GS"), ("v0", "0.6"))
    assert changed(pairs, "v0_kmh", "") == (("preset", "GS"),)


def test_controls_show_the_values_the_run_uses():
    """A derived value is shown as used: R_sc = 30 m with L_g = 400 m gives K = 0.075."""
    shown = shown_values(resolve_search("sidecut_radius=30"))
    assert shown["sidecut_radius"] == "30"
    assert float(shown["K"]) == pytest.approx(30 / 400)
    kmh = float(shown["v0_kmh"])
    built = build_run(RunSpec.from_query("sidecut_radius=30"))
    sc = built.setup.skier.scales(15.0)
    assert kmh == pytest.approx(0.57 * sc.carving_speed_kmh, rel=1e-5)


def test_pins_live_in_the_hash_at_most_three():
    pins = ["preset=SL", "preset=GS&slope=12", "preset=DH", "preset=5deg"]
    assert pins_from_hash(hash_of(pins)) == pins[:3]
    assert pins_from_hash("") == [] and pins_from_hash("#junk") == []


def test_sliders_lie_inside_their_options_ranges():
    for name, r in SLIDERS.items():
        opt = OPTION_BY_NAME[name]
        for x in (r.low, r.high):
            assert opt.parse(slider_text(name, x)) == pytest.approx(x)
    assert slider_value("slope", "80") == SLIDERS["slope"].high  # clipped, not refused
    assert slider_value("slope", "abc") is None


# --- files ------------------------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "flag"), [("json", "--json"), ("csv", "--csv"),
                                            ("toml", "--save-spec")])  # fmt: skip
def test_downloads_equal_the_command_line_files(kind, flag, tmp_path, capsys):
    query = "preset=GS&slope=12&turns=3&max_g=3"
    built = build_run(RunSpec.from_query(query))
    target = tmp_path / f"run.{kind}"
    args = ["run", "--preset", "GS", "--slope", "12", "--turns", "3", "--max-g", "3"]
    assert main([*args, "--quiet", flag, str(target)]) == 0
    capsys.readouterr()
    f = run_file(built, kind)
    # the CSV: the command line's table after the comment lines with the parameters
    preamble = csv_preamble(built) if kind == "csv" else b""
    assert f.content == preamble + target.read_bytes()
    assert f.name == f"carving_preset=GS_slope=12.0_turns=3_max_g=3.0.{kind}"


def test_the_csv_download_holds_the_parameters_and_the_api_samples():
    """The comment lines that open the CSV are the run's TOML specification; pandas reads
    the table past them, and it holds the API's samples."""
    import pandas as pd

    query = "preset=GS&slope=12&turns=3&max_g=3"
    built = build_run(RunSpec.from_query(query))
    content = run_file(built, "csv").content
    comments = [line[2:] for line in content.decode().splitlines() if line.startswith("#")]
    assert comments[0].startswith(f"carving {package_version()}: every sample of a run")
    # read by hand (tomllib), not by the page's own reader, and compared with the API
    assert tomllib.loads("\n".join(comments[1:])) == {
        "preset": "GS", "slope": 12.0, "turns": 3, "max_g": 3.0}  # fmt: skip
    assert RunSpec.from_mapping(tomllib.loads("\n".join(comments[1:]))) == built.spec
    assert csv_parameters(content) == built.spec
    table = pd.read_csv(io.BytesIO(content), comment="#")
    result = simulate_run(built.setup, built.solver)
    assert len(table) == sum(len(t.samples) for t in result.turns)
    last = result.turns[-1].samples
    assert table["v"].iloc[-1] == last.v[-1] == result.final_speed
    assert table["turn"].iloc[-1] == result.turns[-1].index
    assert table["beta_deg"].iloc[0] == result.turns[0].samples.beta_deg[0]


def test_the_json_download_holds_the_parameters_and_the_api_numbers():
    built = build_run(RunSpec.from_query("slope=12&turns=3"))
    data = json.loads(run_file(built, "json").content)
    assert data["spec"] == {"preset": "15deg", "slope": 12.0, "turns": 3}
    result = simulate_run(built.setup, built.solver)
    assert data["turns"][-1]["v_end"] == result.final_speed


def test_download_route_serves_files_and_refuses_bad_runs(server):
    status, body, headers = get(server.url + "download/run.csv?slope=12&turns=2")
    assert status == 200
    assert (
        'filename="carving_preset=15deg_slope=12.0_turns=2.csv"' in headers["Content-Disposition"]
    )
    lines = body.splitlines()
    assert lines[0].startswith(b"# carving ") and b"# slope = 12.0" in lines
    assert lines[lines.index(b"# turns = 2") + 1].startswith(b'"turn","direction","beta_deg"')
    status, body, _ = get(server.url + "download/run.json?slope=abc")
    assert status == 400 and b"slope must be a number" in body
    status, body, _ = get(server.url + f"download/run.json?turns=10000&samples={MAX_SAMPLES}")
    assert status == 400 and b"samples the page draws" in body
    status, _, _ = get(server.url + "download/run.exe")
    assert status == 404
    assert get(server.url)[0] == 200  # still answering


def test_file_names_are_safe_and_bounded():
    built = build_run(RunSpec.from_query("preset=20deg-steered-45&snow=race-track&mass=80"))
    name = file_name(built, "json")
    assert "/" not in name and " " not in name and len(name) <= 150


# --- callbacks over HTTP ----------------------------------------------------------------------


def _sync_request(search: str, track: dict | None = None) -> dict:
    """The request a page sends when it loads ``search``: the page's main callback, with
    every control as the page has it before the URL sets it (empty)."""
    names = page_order()
    sliders = [n for n in names if n in SLIDERS]
    inputs = [
        {"id": "url", "property": "search", "value": search},
        {"id": "url", "property": "hash", "value": ""},
        {"id": "edit", "property": "data", "value": None},
        *({"id": i, "property": "n_clicks", "value": None} for i in ("reset", "pin", "clear-pins")),
        [],
        {"id": "track", "property": "data", "value": track},
        {"id": "terrain-example", "property": "value", "value": None},
    ]  # fmt: skip
    state = [
        [{"id": {"name": n, "type": "opt"}, "property": "value", "value": None} for n in names],
        [{"id": {"name": n, "type": "slider"}, "property": "value", "value": None}
         for n in sliders],
        {"id": "state", "property": "data", "value": None},
    ]  # fmt: skip
    return {
        "output": SYNC_OUTPUT_TEXT,
        "outputs": [{"id": i, "property": p} for i, p in SYNC_OUTPUTS],
        "inputs": inputs,
        "changedPropIds": ["url.search"],
        "state": state,
    }


SYNC_OUTPUTS = [
    ("state", "data"),
    ("message", "children"),
    ("pins", "children"),
    ("trajectory", "figure"),
    ("panels", "figure"),
    ("drawn", "data"),
    ("analysis", "data"),
    ("terrain-example", "value"),
]
SYNC_OUTPUT_TEXT = ".." + "...".join(f"{i}.{p}" for i, p in SYNC_OUTPUTS) + ".."


def _post(url: str, payload: dict) -> dict:
    request = urllib.request.Request(
        url + "_dash-update-component",
        data=json.dumps(payload).encode(),
        headers={"Content-Type": "application/json"},
    )
    with urllib.request.urlopen(request, timeout=120) as r:
        return json.loads(r.read())


def test_the_page_callback_is_the_one_the_server_declares(server):
    """The request of these tests is the page's own: its outputs are the declared ones."""
    _status, body, _ = get(server.url + "_dash-dependencies")
    declared = [c["output"] for c in json.loads(body)]
    assert SYNC_OUTPUT_TEXT in declared


def test_fifty_concurrent_updates_are_all_answered_correctly(server):
    """50 different URLs loaded at once (16 at a time): each answer draws its own run, and
    its summary's end speed is the API's for the same specification."""
    queries = [f"?slope={5 + 0.45 * i:g}&turns=3" for i in range(50)]
    with ThreadPoolExecutor(16) as pool:
        answers = list(pool.map(lambda q: _post(server.url, _sync_request(q)), queries))
    for query, answer in zip(queries, answers, strict=True):
        response = answer["response"]
        built = build_run(RunSpec.from_query(query))
        assert response["trajectory"]["figure"]["layout"]["datarevision"] == built.spec.to_query()
        v_end = simulate_run(built.setup, built.solver).final_speed
        assert f"{v_end:.4g} V_sc" in json.dumps(
            response["drawn"]["data"]["sections"], ensure_ascii=False
        )
        links = response["drawn"]["data"]["links"]
        assert links["json"] == "/download/run.json?" + built.spec.to_query()


def test_the_map_agrees_with_the_critical_gradient():
    """A 2 × 1 map, computed by the page's background job, equals α_c of the API."""
    built = build_run(RunSpec())
    key = cmap.map_key(slope_search(built.setup), 400.0, frictions=(0.04, 0.1), radii=(13.0,))
    job = cmap.start(key)
    for _ in range(600):
        if job.finished:
            break
        import time

        time.sleep(0.1)
    assert job.finished and not job.error and job.done == 2
    search = slope_search(built.setup)
    for j, mu in enumerate((0.04, 0.1)):
        from dataclasses import replace

        expected = critical_gradient(replace(search, friction=mu, sidecut_parameter=13 / 400))
        assert job.alpha_c[0, j] == pytest.approx(expected.alpha_c_deg, abs=2e-3)
    assert cmap.start(key) is job  # cached


# --- the command ------------------------------------------------------------------------------


def _serve(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "carving.cli.main", "serve", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip


def test_serve_prints_its_address_answers_and_stops_on_ctrl_c():
    proc = _serve("--port", "0")
    try:
        line = proc.stdout.readline()
        assert line.startswith("carving explorer at http://127.0.0.1:"), line
        url = line.split()[3]
        status, body, _ = get(url)
        assert status == 200 and b"carving explorer" in body
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
        assert "stopped" in proc.stderr.read()
    finally:
        proc.kill()
        proc.wait()


def test_serve_refuses_a_busy_port_in_one_line():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = _serve("--port", str(port))
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert err.strip() == (
        f"carving serve: error: --port {port} is in use on 127.0.0.1; choose another "
        "(0: any free port)"
    )
    assert out == ""


@pytest.mark.parametrize("port", ["abc", "70000", "-1"])
def test_serve_refuses_a_bad_port(port, capsys):
    assert main(["serve", "--port", port]) == 2
    err = capsys.readouterr().err
    assert err.startswith("carving serve: error: --port must be a whole number in [0, 65535]")


def test_carving_run_imports_no_web_code():
    code = (
        "import sys; from carving.cli.main import main; main(['run', '--turns', '1', '--quiet']);"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dash', 'plotly', 'flask')"
        " or m.startswith('carving.web')))"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_the_web_package_never_imports_the_command_line():
    for path in (ROOT / "src" / "carving" / "web").glob("*.py"):
        assert "carving.cli" not in path.read_text(), path


def test_figures_keep_their_margins_and_hold_their_legend():
    """The trajectory and panels are drawn with fixed margins (plotly.js would otherwise
    draw them twice on a change), so the top margin must hold the legend: it grows with
    the pinned runs' entries, and every point drawn is at most MAX_POINTS a run."""
    from carving.web.callbacks import draw_state
    from carving.web.figures import LEGEND_ROW_PX, MAX_POINTS, legend_margin

    alone = draw_state("slope=12", [])
    pinned = draw_state("slope=12", ["preset=GS&slope=12", "preset=SL&slope=12", "preset=DH"])
    for a, b in zip(alone[:2], pinned[:2], strict=True):
        assert a["layout"]["margin"]["autoexpand"] is False
        assert b["layout"]["margin"]["t"] >= a["layout"]["margin"]["t"] + LEGEND_ROW_PX
        axes = [v for k, v in a["layout"].items() if k.startswith(("xaxis", "yaxis"))]
        assert axes and all(ax["type"] == "linear" and ax["tickangle"] == 0 for ax in axes)
    assert legend_margin(["x"]) < legend_margin(["x" * 100, "y" * 100])
    # the 20-turn run has 20 x 201 samples; it is drawn with at most MAX_POINTS points
    line = alone[0]["data"][0]
    assert 0 < len(base64.b64decode(line["x"]["bdata"])) // 4 <= MAX_POINTS + 20  # + gaps


# --- terrain, finite transitions and flights ---------------------------------------------------

#: A run that takes off from a sharp knoll and lands (docs/terrain.md's third example).
FLIGHT_QUERY = (
    "slope=30&v0=0.3&beta0=35&root=squared&turns=2"
    "&terrain=knoll%3Aheight%3D1%2Clength%3D5%2Cat%3D3&flight=true"
)
#: Finite transitions with a skidded pivot (docs/transitions.md's options).
TRANSITION_QUERY = "turns=4&steering=5&transition_time=0.3&lateral_resistance=0.5"


def _decoded(spec: dict) -> np.ndarray:
    return np.frombuffer(base64.b64decode(spec["bdata"]), dtype="<f4").astype(float)


def _api_run(query: str):
    built = build_run(RunSpec.from_query(query))
    return simulate_run(built.setup, built.solver)


def test_the_page_reads_terrain_shapes_but_no_file():
    error = resolve_search("?terrain=/etc/passwd").error
    assert "terrain on this page is a shape, one of constant, gradient, knoll" in error
    assert "for carving run" in error
    state = resolve_search("?terrain=knoll%3Aheight%3D1.5%2Clength%3D10%2Cat%3D40&slope=12")
    assert state.error is None and state.built is not None
    assert state.built.setup.terrain is not None


@pytest.mark.parametrize("text", [text for _, text in TERRAIN_EXAMPLES])
def test_each_terrain_example_is_a_run_unlike_the_plane(text):
    """The menu's shapes are valid, and reach the run: over 8 turns its end speed differs
    from the plane's (the shapes lie within the first 60 m)."""
    query = "turns=8&terrain=" + urllib.parse.quote(text)
    state = resolve_search(query)
    assert state.error is None, state.error
    assert run_of(state.built).final_speed != _api_run("turns=8").final_speed


def test_the_terrain_menu_writes_its_shape_into_the_url(server):
    text = TERRAIN_EXAMPLES[2][1]
    request = _sync_request("")
    request["inputs"][-1]["value"] = text
    request["changedPropIds"] = ["terrain-example.value"]
    response = _post(server.url, request)["response"]
    state = response["state"]["data"]
    assert state["query"] == "?preset=15deg&terrain=" + urllib.parse.quote(text, safe="")
    assert state["set"]["opt"]["terrain"] == text  # the page sets the terrain box
    assert response["terrain-example"]["value"] is None  # ready for the next choice


def test_finite_transitions_are_drawn_and_instantaneous_ones_are_not():
    """The dotted transition trace is the API's transition paths (float32, thinned as the
    turns are, each keeping its ends), one piece per transition; its skidded phases are a
    trace of their own; the plain run has neither."""
    result = _api_run(TRANSITION_QUERY)
    trajectory, panels, summary, *_ = draw_state(TRANSITION_QUERY, [])
    by_name = {t["name"]: t for t in trajectory["data"]}
    line = by_name[TRANSITION_NAME]
    scale = result.scales.sidecut_radius
    paths = [t.transition_after.path for t in result.turns if t.transition_after is not None]
    assert len(paths) == result.setup.turns - 1
    drawn = _decoded(line["x"])
    pieces = np.split(drawn, np.flatnonzero(np.isnan(drawn)) + 1)[: len(paths)]
    assert len(pieces) == len(paths) and np.isnan(drawn[-1])
    for piece, path in zip(pieces, paths, strict=True):
        exact = (path.y * scale).astype("<f4")
        piece = piece[np.isfinite(piece)]
        assert 2 <= len(piece) <= len(exact)
        assert piece[0] == exact[0] and piece[-1] == exact[-1]  # its ends
        assert np.isin(piece, exact).all()  # the path's own points
    assert by_name[SKID_NAME]["line"]["color"] == SKID_PHASE_COLOUR
    assert [t["name"] for t in panels["data"]].count(TRANSITION_NAME) == 1
    assert "Transitions and flight" in json.dumps(summary)
    plain, plain_panels, *_ = draw_state("turns=4", [])
    names = {t["name"] for t in plain["data"] + plain_panels["data"]}
    assert TRANSITION_NAME not in names and SKID_NAME not in names


def test_a_flight_is_drawn_from_take_off_to_landing():
    result = _api_run(FLIGHT_QUERY)
    assert result.takeoff is not None and result.landing is not None and result.landing.landed
    trajectory, _panels, summary, *_ = draw_state(FLIGHT_QUERY, [])
    flight = [t for t in trajectory["data"] if t["name"].startswith("airborne")]
    assert len(flight) == 1
    assert flight[0]["x"] == [result.takeoff.s_m, result.landing.s_m]
    assert flight[0]["y"] == [result.takeoff.across_m, result.landing.across_m]
    text = json.dumps(summary, ensure_ascii=False)
    assert f"s = {result.takeoff.s_m:.2f} m" in text and f"s = {result.landing.s_m:.2f} m" in text
    plain, *_ = draw_state("turns=2&slope=30&v0=0.3&beta0=35&root=squared", [])
    assert not [t for t in plain["data"] if t["name"].startswith("airborne")]


def test_analysis_errors_read_as_the_page_words_them():
    err = ParameterError("slope", "must be in (0, 90) [deg], got 95 (--slope DEG)")
    assert error_text(err) == plain_message(err) == "slope must be in (0, 90) [deg], got 95"
    assert error_text(ArithmeticError("overflow\nmore")) == "overflow"


def test_model_errors_name_the_option_the_user_set_not_the_python_name():
    """K = 20 is a valid run (K in the spec's range) but outside the critical-slope
    search's [0, 10]: the model names ``sidecut_parameter``, the page the option ``K``."""
    critical = critical_of(resolve_search("K=20").built)
    assert critical.slopes is None
    assert "not defined here: K must be in [0, 10], got 20" in critical.note
    assert "sidecut_parameter" not in critical.note
    err = ParameterError("initial_speed", "must exceed 0.51 V_sc at turn_end_deg", ["turn_end_deg"])
    assert plain_message(err) == "v0 must exceed 0.51 V_sc at beta_end"
    # a name no run option sets is kept, and so is an error's own wording
    assert plain_message(ParameterError("v_star", "must be > 0")) == "v_star must be > 0"
    tracked = ResourceError(("samples_per_turn", "turns"), "about 9 GiB", "2 GiB available")
    assert plain_message(tracked).endswith("lower samples or turns")


def test_one_table_names_the_options_for_the_page_and_the_command_line():
    """Every API name maps to a run option of the table, and the command line's flag of
    it is the option's flag (``initial_speed`` -> ``v0`` -> ``--v0``)."""
    from carving.cli.common import OPTION_NAMES

    for api, option in SPEC_OPTION_OF.items():
        assert option in OPTION_BY_NAME, api
        assert OPTION_NAMES[api] == OPTION_BY_NAME[option].flag
    assert OPTION_NAMES["initial_speed"] == "--v0" and OPTION_NAMES["traverse_deg"] == "--beta"


def test_thinned_views_keep_every_turns_extrema_and_the_files_every_sample():
    """A 20-turn run (20 x 201 samples) is drawn with fewer points, but the least R, the
    greatest g-force (and the other panels' extrema) and the widest point across the
    slope drawn are the API run's, turn by turn; the CSV keeps every sample."""
    from carving.web.figures import MAX_POINTS

    query = "slope=12"
    result = _api_run(query)
    trajectory, panels, *_ = draw_state(query, [])
    label = label_of(resolve_search(query))
    n_samples = sum(len(t.samples) for t in result.turns)
    assert n_samples > MAX_POINTS
    main = [t for t in panels["data"] if t["name"] == f"this run: {label}"]
    assert [t["yaxis"] for t in main] == ["y1", "y2", "y3", "y4"]
    beta = _decoded(main[0]["x"])
    assert np.isfinite(beta).sum() <= MAX_POINTS
    gaps = np.flatnonzero(np.isnan(beta))
    for trace, column in zip(main, ("R", "v", "phi_deg", "g_force"), strict=True):
        drawn = np.split(_decoded(trace["y"]), gaps + 1)[: len(result.turns)]
        for turn, values in zip(result.turns, drawn, strict=True):
            exact = np.asarray(getattr(turn.samples, column), dtype="<f4")
            assert np.nanmin(values) == exact.min() and np.nanmax(values) == exact.max()
    # across the slope (the trajectory's y axis, in metres): the widest point of each turn
    line = trajectory["data"][0]
    across = _decoded(line["y"])
    widest = np.array([np.abs(t.samples.x).max() for t in result.turns])
    sc = result.scales.sidecut_radius
    assert np.nanmax(np.abs(across)) == pytest.approx(widest.max() * sc, rel=1e-6)
    csv_text = run_file(build_run(RunSpec.from_query(query)), "csv").content
    rows = [r for r in csv_text.decode().splitlines() if r and r[0].isdigit()]
    assert len(rows) == n_samples


def test_the_benchmark_profile_puts_native_calls_with_the_script_that_made_them():
    """``benchmarks/web.py --profile``: a sample's time goes to its script (a native call
    such as getBoundingClientRect to the script that called it), the browser's own work
    to its name, each sample lasting until the next, per change."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "web_benchmark", Path(__file__).resolve().parents[1] / "benchmarks" / "web.py"
    )
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)

    def frame(name: str, url: str = "") -> dict:
        return {"functionName": name, "url": url, "lineNumber": 0, "columnNumber": 0}

    plotly = "http://h/_dash-component-suites/plotly/package_data/plotly.min.js?v=1"
    profile = {
        "nodes": [
            {"id": 1, "callFrame": frame("(root)"), "children": [2, 4]},
            {"id": 2, "callFrame": frame("draw", plotly), "children": [3]},
            {"id": 3, "callFrame": frame("getBoundingClientRect")},
            {"id": 4, "callFrame": frame("(program)")},
        ],
        # samples: plotly's own 2 ms, its native call 3 ms, the browser's 5 ms (the last
        # sample's time is unknown: 0)
        "samples": [2, 3, 4, 2],
        "timeDeltas": [0, 2000, 3000, 5000],
    }
    found = bench.profile_breakdown(profile, changes=2)
    assert found["by_script"] == {"plotly.js": 2.5, "(program)": 2.5}
    assert found["top"]["getBoundingClientRect (native)"] == 1.5
    assert found["top"]["draw (plotly.min.js)"] == 1.0


def _edit_request(previous: dict, edit: object) -> dict:
    """The request of a page showing the state ``previous`` (its controls as it set
    them) when a control changes: the ``edit`` store's new value."""
    request = _sync_request("")
    request["inputs"][2]["value"] = edit
    request["changedPropIds"] = ["edit.data"]
    texts, sliders, state = request["state"]
    for item in texts:
        item["value"] = previous["shown"]["opt"][item["id"]["name"]]
    for item in sliders:
        item["value"] = previous["shown"]["slider"][item["id"]["name"]]
    if isinstance(edit, dict) and edit.get("kind") in ("opt", "slider"):
        for item in texts if edit["kind"] == "opt" else sliders:
            if item["id"]["name"] == edit.get("name"):
                item["value"] = edit.get("value")  # the control shows what was set
    state["value"] = previous
    return request


def test_a_slider_change_sets_only_the_controls_it_changes(server):
    """The controls are set by the page from ``state.set``: after a slope slider change,
    the slope's text box and the speed in km/h (V_sc depends on the slope), not the
    slider that moved nor any other control; the state is the changed specification."""
    loaded = _post(server.url, _sync_request("?preset=GS&v0=0.5"))["response"]["state"]["data"]
    assert loaded["set"]["opt"]["preset"] == "GS" and loaded["set"]["slider"]["slope"] > 0
    edit = {"kind": "slider", "name": "slope", "value": 17.5, "at": 1.0}
    state = _post(server.url, _edit_request(loaded, edit))["response"]["state"]["data"]
    assert state["query"] == "?" + RunSpec.from_query("preset=GS&v0=0.5&slope=17.5").to_query()
    assert state["set"] == {"opt": {"slope": "17.5", "v0_kmh": state["shown"]["opt"]["v0_kmh"]},
                            "slider": {}}  # fmt: skip
    assert state["shown"]["opt"]["v0_kmh"] != loaded["shown"]["opt"]["v0_kmh"]
    typed = {"kind": "opt", "name": "turns", "value": "7", "at": 2.0}
    state = _post(server.url, _edit_request(state, typed))["response"]["state"]["data"]
    assert "turns=7" in state["query"] and "slope=17.5" in state["query"]
    assert state["set"] == {"opt": {}, "slider": {"turns": 7.0}}  # the box shows it already


@pytest.mark.parametrize(
    "edit",
    [None, "slope", {"name": 3}, {"kind": "slider", "name": "K", "value": 1.0},
     {"kind": "slider", "name": "slope", "value": "steep"}],
)  # fmt: skip
def test_a_malformed_edit_changes_nothing_and_the_server_keeps_answering(server, edit):
    """The ``edit`` store comes from the page: one the page never sends (no option name, a
    slider that does not exist, a position that is no number) is ignored."""
    loaded = _post(server.url, _sync_request("?slope=12"))["response"]["state"]["data"]
    request = urllib.request.Request(
        server.url + "_dash-update-component",
        data=json.dumps(_edit_request(loaded, edit)).encode(),
        headers={"Content-Type": "application/json"},
    )
    with urllib.request.urlopen(request, timeout=120) as r:
        assert r.status == 204  # no update
    assert get(server.url)[0] == 200
