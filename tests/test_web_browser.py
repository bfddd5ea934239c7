"""The web explorer in a real browser: Playwright for Python driving Debian's chromium.

The server runs in a thread on a free loopback port (as ``carving serve`` runs it); every
number the page shows is checked against the Python API for the same specification.
Screenshots are saved as test artifacts (in ``$CARVING_WEB_ARTIFACTS`` if set, else a
pytest temporary directory; the path is printed).  Without chromium or Playwright these
tests skip with the reason, except under CI (``CI=true``), where they fail.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import time
import urllib.parse
from dataclasses import replace
from pathlib import Path

import pytest

pytest.importorskip("dash", reason="the web extra is not installed: pip install -e '.[web]'")

from carving.analysis.critical import critical_gradient
from carving.analysis.spec_build import build_run
from carving.model.simulate import simulate_run
from carving.model.spec import RunSpec
from carving.web.app import package_version
from carving.web.downloads import csv_parameters, run_file
from carving.web.runs import slope_search
from web_support import get, running_server

pytestmark = pytest.mark.slow

#: The runs a figure draws (its layout.datarevision), or null before the first draw.
DRAWN = """(sel) => { const g = document.querySelector(sel + ' .js-plotly-plot');
    return g && g.layout && g.layout.datarevision !== undefined ? g.layout.datarevision : null; }"""
#: True once a figure draws something other than ``previous``.
REDRAWN = """([sel, previous]) => { const g = document.querySelector(sel + ' .js-plotly-plot');
    return !!(g && g.layout && g.layout.datarevision !== undefined
              && g.layout.datarevision !== previous); }"""
#: True once a figure has drawn.
HAS_DRAWN = """(sel) => { const g = document.querySelector(sel + ' .js-plotly-plot');
    return !!(g && g.layout && g.layout.datarevision !== undefined); }"""
TIMEOUT_MS = 60_000


def _missing(what: str) -> None:
    reason = f"{what}: the browser tests need it (.ci/run installs it)"
    if os.environ.get("CI") == "true":
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("Playwright for Python is not installed (pip install -e '.[test]')")
    executable = shutil.which("chromium")
    if executable is None:
        _missing("chromium is not installed (apt-get install -y chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def server():
    with running_server() as s:
        yield s


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory):
    where = os.environ.get("CARVING_WEB_ARTIFACTS")
    path = Path(where) if where else tmp_path_factory.mktemp("web-screenshots")
    path.mkdir(parents=True, exist_ok=True)
    yield path
    print(f"\nweb explorer screenshots: {path}")


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    yield pg
    context.close()
    assert not errors, errors  # no script error in the page


def _open(page, url: str) -> str:
    page.goto(url)
    page.wait_for_function(HAS_DRAWN, arg="#trajectory", timeout=TIMEOUT_MS)
    return drawn(page)


def drawn(page, sel: str = "#trajectory") -> str:
    return page.evaluate(DRAWN, sel)


def _wait_redrawn(page, previous: str, sel: str = "#trajectory") -> str:
    page.wait_for_function(REDRAWN, arg=[sel, previous], timeout=TIMEOUT_MS)
    return drawn(page, sel)


def _api_final_speed(query: str) -> float:
    built = build_run(RunSpec.from_query(query))
    return simulate_run(built.setup, built.solver).final_speed


def _summary(page) -> str:
    # The summary's sections are Markdown, whose script loads on first use.
    page.wait_for_function(
        "document.querySelector('#summary').innerText.includes('How the run ended')",
        timeout=TIMEOUT_MS,
    )
    return page.inner_text("#summary")


def _message(page) -> str:
    return page.inner_text("#message")


def test_the_page_shows_the_default_run_and_the_version(page, server, artifacts):
    assert _open(page, server.url) == "preset=15deg"
    assert page.inner_text("#version") == f"carving {package_version()}"
    assert f"{_api_final_speed(''):.4g} V_sc" in _summary(page)
    assert "All 20 turns completed" in _summary(page)
    page.wait_for_function("document.querySelector('#critical').innerText.includes('α_c,t')",
                           timeout=TIMEOUT_MS)  # fmt: skip
    page.screenshot(path=artifacts / "default.png", full_page=True)


def test_moving_a_slider_redraws_and_agrees_with_the_api(page, server, artifacts):
    """Each ArrowRight on the slope slider adds its step (0.5°): the URL, the text box, the
    figures and the summary follow, and agree with the API.  Prints the median time from
    the key press to both views redrawn (not asserted; benchmarks/web.py times it in the
    page's own clock)."""
    before = _open(page, server.url)
    handle = page.locator("#control-slope [role=slider]").first
    times = []
    for i in range(8):
        handle.focus()
        start = time.perf_counter()
        page.keyboard.press("ArrowRight")
        before = _wait_redrawn(page, before)
        _wait_for(page, before, "#panels")  # both views show the same run
        times.append(time.perf_counter() - start)
        assert before == f"preset=15deg&slope={15.5 + 0.5 * i!r}"
    query = urllib.parse.urlsplit(page.url).query
    assert query == before
    assert page.input_value("#control-slope input") == "19"
    assert f"{_api_final_speed(query):.4g} V_sc" in _summary(page)
    print(
        "\nslider change to both views redrawn, 20-turn run: median "
        f"{statistics.median(times[1:]) * 1e3:.0f} ms over {len(times) - 1} changes after "
        f"warm-up (first {times[0] * 1e3:.0f} ms)"
    )
    page.screenshot(path=artifacts / "slope-19.png", full_page=True)


def test_typing_a_value_redraws_and_a_bad_one_gives_a_message(page, server):
    before = _open(page, server.url)
    box = page.locator("#control-turns input")
    box.fill("5")
    box.press("Enter")
    now = _wait_redrawn(page, before)
    assert now == "preset=15deg&turns=5"
    assert "5 of 5" in _summary(page)
    assert page.evaluate("location.search") == "?preset=15deg&turns=5"
    box.fill("five")
    box.press("Enter")
    page.wait_for_function("document.querySelector('#message').innerText.includes('turns')",
                           timeout=TIMEOUT_MS)  # fmt: skip
    assert "turns must be a number in [1, 10000], got 'five'" in _message(page)
    assert "the views show the last valid run" in _message(page)
    assert drawn(page) == now  # the last valid run stays drawn
    assert "turns=five" in page.evaluate("location.search")  # the URL says what was typed


def test_a_shared_url_reloads_the_same_view(page, server, artifacts):
    url = server.url + "?preset=GS&slope=12&turns=4#pin=preset%3DSL%26slope%3D12%26turns%3D4"
    first = _open(page, url)
    assert first.split("|") == ["preset=GS&slope=12.0&turns=4", "preset=SL&slope=12&turns=4"]
    assert page.input_value("#control-slope input") == "12"
    assert page.input_value("#control-turns input") == "4"
    assert page.inner_text("#control-preset").count("GS") >= 1
    summary, pins = _summary(page), page.inner_text("#pins")
    assert "pin 1: preset=SL, slope=12.0, turns=4" in pins
    page.reload()
    page.wait_for_function(HAS_DRAWN, arg="#trajectory", timeout=TIMEOUT_MS)
    assert drawn(page) == first
    assert _summary(page) == summary and page.inner_text("#pins") == pins
    page.screenshot(path=artifacts / "shared-url.png", full_page=True)


def test_downloads_are_the_run_of_the_page(page, server):
    query = "preset=GS&slope=12.0&turns=3"
    _open(page, server.url + "?" + query)
    built = build_run(RunSpec.from_query(query))
    for kind in ("json", "csv", "toml"):
        with page.expect_download() as info:
            page.click(f"#download-{kind}")
        download = info.value
        expected = run_file(built, kind)
        assert download.suggested_filename == expected.name
        assert expected.name == f"carving_preset=GS_slope=12.0_turns=3.{kind}"
        content = Path(download.path()).read_bytes()
        assert content == expected.content
        if kind == "json":
            data = json.loads(content)
            assert data["spec"] == {"preset": "GS", "slope": 12.0, "turns": 3}
            assert data["turns"][-1]["v_end"] == _api_final_speed(query)
        if kind == "csv":  # the parameters inside, as comment lines before the table
            assert csv_parameters(content).to_mapping() == {"preset": "GS", "slope": 12.0,
                                                            "turns": 3}  # fmt: skip


def _traces(page, sel: str = "#trajectory") -> list[dict]:
    return page.evaluate(
        """(sel) => document.querySelector(sel + ' .js-plotly-plot').data
            .map(t => ({name: t.name, colour: t.line ? t.line.color : null, mode: t.mode}))""",
        sel,
    )


def _wait_for(page, expected: str, sel: str = "#trajectory") -> None:
    page.wait_for_function(
        """([sel, expected]) => { const g = document.querySelector(sel + ' .js-plotly-plot');
            return !!(g && g.layout && g.layout.datarevision === expected); }""",
        arg=[sel, expected],
        timeout=TIMEOUT_MS,
    )


def test_three_pinned_runs_are_overlaid_in_every_view(page, server, artifacts):
    """Pin the run, change the sidecut radius, pin, change, pin: the run and three pins are
    drawn, in four colours with a legend, in the trajectory and the panels."""
    a = "preset=15deg&slope=12.0"
    b, c = f"{a}&sidecut_radius=30.0", f"{a}&sidecut_radius=50.0"
    _open(page, server.url + "?slope=12")
    radius = page.locator("#control-sidecut_radius input")
    steps = [("pin", f"{a}|{a}"), ("30", f"{b}|{a}"), ("pin", f"{b}|{a}|{b}"),
             ("50", f"{c}|{a}|{b}"), ("pin", f"{c}|{a}|{b}|{c}")]  # fmt: skip
    for step, expected in steps:
        if step == "pin":
            page.click("#pin")
        else:
            radius.fill(step)
            radius.press("Enter")
        _wait_for(page, expected)
    _wait_for(page, steps[-1][1], "#panels")
    lines = [
        t for t in _traces(page) if t["mode"] == "lines" and "where the run ends" not in t["name"]
    ]
    names = [t["name"] for t in lines]
    assert names[0].startswith("this run")
    assert [n[:5] for n in names[1:]] == ["pin 1", "pin 2", "pin 3"]
    assert len({t["colour"] for t in lines}) == 4  # each run its own colour
    assert set(names) <= {t["name"] for t in _traces(page, "#panels")}
    assert page.locator("#trajectory .legend").count() == 1
    page.screenshot(path=artifacts / "three-pins.png", full_page=True)
    page.click("#pin")
    page.wait_for_function(
        "document.querySelector('#message').innerText.includes('At most 3')", timeout=TIMEOUT_MS
    )
    page.locator("#pins li button").first.click()
    _wait_for(page, f"{c}|{b}|{c}")


#: Malformed addresses and the words of their messages.
MALFORMED = [
    ("?slope=abc", "slope must be a number in (0, 90) [deg], got 'abc'"),
    ("?slope=95", "slope must be in (0, 90) [deg], got 95"),
    ("?preset=nosuch", "preset must be one of SL, GS, DH"),
    ("?turns=1e9&slope=" + "7" * 3000, "slope has at most 100 characters"),
    ("?slope=35&v0=0.3", "must be at least the lower speed limit"),
    ("?terrain=/etc/passwd", "terrain on this page is a shape"),
]


def test_malformed_urls_give_a_message_and_the_server_keeps_answering(page, server):
    for query, words in MALFORMED:
        page.goto(server.url + query)
        page.wait_for_function(
            "document.querySelector('#message-text') !== null", timeout=TIMEOUT_MS
        )
        assert words in _message(page), query[:40]
        assert "Traceback" not in page.content()
        page.wait_for_function(HAS_DRAWN, arg="#trajectory", timeout=TIMEOUT_MS)
        assert drawn(page) == ""  # a figure that says why there is nothing to draw
        text = page.evaluate(
            "document.querySelector('#trajectory .js-plotly-plot').layout.annotations[0].text"
        )
        assert text.startswith("Nothing to draw")
        assert words in _message(page), query[:40]  # no control changed the state meanwhile
        assert get(server.url)[0] == 200
    assert _open(page, server.url + "?slope=10") == "preset=15deg&slope=10.0"


def test_the_map_is_computed_on_demand_with_progress(page, server, artifacts):
    _open(page, server.url)
    page.click("#map-start")
    page.wait_for_function("document.querySelector('#map-status').innerText.startsWith('done')",
                           timeout=240_000)  # fmt: skip
    progress = page.evaluate("[document.querySelector('#map-progress').value,"
                             " document.querySelector('#map-progress').max]")  # fmt: skip
    assert progress[0] == progress[1] == 36
    contour = page.evaluate("document.querySelector('#map .js-plotly-plot').data[0]")
    star = page.evaluate("document.querySelector('#map .js-plotly-plot').data[1]")
    assert (star["x"][0], star["y"][0]) == (0.04, 13.0)  # this run's μ and R_sc
    j, i = contour["x"].index(0.04), contour["y"].index(13.0)
    built = build_run(RunSpec())
    search = replace(slope_search(built.setup), sidecut_parameter=13 / 400, friction=0.04)
    assert contour["z"][i][j] == pytest.approx(critical_gradient(search).alpha_c_deg, abs=2e-3)
    page.screenshot(path=artifacts / "map.png", full_page=True)


#: True once a figure draws ``n`` traces of the uploaded track.
TRACK_TRACES = """([sel, n]) => { const g = document.querySelector(sel + ' .js-plotly-plot');
    return !!g && g.data.filter(t => t.legendgroup === 'track').length === n; }"""


def test_an_uploaded_track_is_overlaid_and_a_bad_file_gives_its_message(
    page, server, artifacts, tmp_path
):
    """Upload the example track (``carving track --write-example``): its trace appears on
    the trajectory and the panels with the summary of what was read; a file that is not a
    track gives one line; Remove takes the overlay away."""
    from carving.cli.main import main

    example = tmp_path / "example.gpx"
    assert main(["track", "--write-example", str(example)]) == 0
    _open(page, server.url + "?preset=SL&turns=3")
    page.set_input_files("#track-upload input[type=file]", str(example))
    page.wait_for_function(TRACK_TRACES, arg=["#trajectory", 1], timeout=TIMEOUT_MS)
    page.wait_for_function(TRACK_TRACES, arg=["#panels", 4], timeout=TIMEOUT_MS)
    summary = page.inner_text("#track-message")
    assert "example.gpx" in summary and "points" in summary and "turns" in summary
    legend = page.locator("#trajectory .legend").text_content() or ""
    assert "measured track: example.gpx" in legend
    page.screenshot(path=artifacts / "track.png", full_page=True)

    bad = tmp_path / "notes.csv"
    bad.write_text("just some words\nand more\n")
    page.set_input_files("#track-upload input[type=file]", str(bad))
    page.wait_for_function(
        "document.querySelector('#track-message').innerText.includes('notes.csv')",
        timeout=TIMEOUT_MS,
    )
    assert "is not a track" in page.inner_text("#track-message")
    assert "Traceback" not in page.content()
    page.wait_for_function(TRACK_TRACES, arg=["#trajectory", 0], timeout=TIMEOUT_MS)

    page.set_input_files("#track-upload input[type=file]", str(example))
    page.wait_for_function(TRACK_TRACES, arg=["#trajectory", 1], timeout=TIMEOUT_MS)
    page.click("#track-remove")
    page.wait_for_function(TRACK_TRACES, arg=["#panels", 0], timeout=TIMEOUT_MS)


#: A run that takes off from a sharp knoll and lands (docs/terrain.md's third example).
FLIGHT_QUERY = (
    "slope=30&v0=0.3&beta0=35&root=squared&turns=2"
    "&terrain=knoll%3Aheight%3D1%2Clength%3D5%2Cat%3D3&flight=true"
)


def test_a_terrain_url_gives_the_api_run_with_its_flight(page, server, artifacts):
    """The terrain and flight options come from the URL into their controls; the page's
    run is the API's (end speed, take-off and landing) and its flight is drawn."""
    built = build_run(RunSpec.from_query(FLIGHT_QUERY))
    result = simulate_run(built.setup, built.solver)
    assert _open(page, server.url + "?" + FLIGHT_QUERY) == built.spec.to_query()
    assert page.input_value("#control-terrain input") == "knoll:height=1,length=5,at=3"
    summary = _summary(page)
    assert f"{result.final_speed:.4g} V_sc" in summary
    assert f"s = {result.takeoff.s_m:.2f} m" in summary
    assert f"s = {result.landing.s_m:.2f} m" in summary
    flight = [t for t in _traces(page) if t["name"].startswith("airborne")]
    assert len(flight) == 1 and flight[0]["mode"] == "lines+markers"
    legend = page.locator("#trajectory .legend").text_content() or ""
    assert "airborne: take-off to landing" in legend
    page.screenshot(path=artifacts / "terrain-flight.png", full_page=True)


def test_a_transition_run_shows_its_transition_traces(page, server, artifacts):
    """Typing a transition time and a lateral resistance: the trajectory draws the
    transitions dotted and their skidded phases, with legend entries, the v panel the
    speed between the turns."""
    from carving.web.figures import SKID_NAME, TRANSITION_NAME

    before = _open(page, server.url + "?turns=4&steering=5")
    for name, value in (("transition_time", "0.3"), ("lateral_resistance", "0.5")):
        box = page.locator(f"#control-{name} input")
        box.fill(value)
        box.press("Enter")
        before = _wait_redrawn(page, before)
    query = "preset=15deg&turns=4&steering=5.0&transition_time=0.3&lateral_resistance=0.5"
    assert before == query
    _wait_for(page, query, "#panels")
    names = [t["name"] for t in _traces(page)]
    assert TRANSITION_NAME in names and SKID_NAME in names
    assert TRANSITION_NAME in [t["name"] for t in _traces(page, "#panels")]
    legend = page.locator("#trajectory .legend").text_content() or ""
    assert TRANSITION_NAME in legend and SKID_NAME in legend
    assert "Transitions and flight" in _summary(page)
    page.screenshot(path=artifacts / "transitions.png", full_page=True)
