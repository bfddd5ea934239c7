"""A measured track uploaded to the web explorer (issue 12), driven over HTTP.

The upload callback is posted the example track of ``carving track --write-example`` as the
page's upload control sends it; its overlay must be the track analysis of
:func:`carving.tracks.analysis.analyse_track` of the same file, and the page's main callback
must draw it on the trajectory (in the slope frame, metres) and on the panels (R and v in
the run's R_sc and V_sc).  Bad uploads give one line, never a traceback.
"""

from __future__ import annotations

import base64
import json
import sys

import numpy as np
import pytest

pytest.importorskip("dash", reason="the web extra is not installed: pip install -e '.[web]'")
pytest.importorskip("gpxpy", reason="the tracks extra is not installed: pip install -e '.[tracks]'")

from carving.analysis.spec_build import build_run
from carving.cli.main import main
from carving.model.errors import ParameterError
from carving.model.parameters import KMH_PER_MS
from carving.model.spec import RunSpec
from carving.tracks.analysis import analyse_track
from carving.tracks.turns import traverse_angle
from carving.web import track_overlay
from test_web import _post, _sync_request
from web_support import get, running_server

TRACK_OUTPUT_TEXT = "..track.data...track-message.children...track-upload.contents.."


@pytest.fixture(scope="module")
def server():
    with running_server() as s:
        yield s


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    path = tmp_path_factory.mktemp("track") / "example.gpx"
    assert main(["track", "--write-example", str(path)]) == 0
    return path


def _data_url(raw: bytes) -> str:
    return "data:application/octet-stream;base64," + base64.b64encode(raw).decode("ascii")


def _upload(url: str, contents: str, filename: str) -> dict:
    payload = {
        "output": TRACK_OUTPUT_TEXT,
        "outputs": [
            {"id": "track", "property": "data"},
            {"id": "track-message", "property": "children"},
            {"id": "track-upload", "property": "contents"},
        ],
        "inputs": [
            {"id": "track-upload", "property": "contents", "value": contents},
            {"id": "track-remove", "property": "n_clicks", "value": None},
        ],
        "changedPropIds": ["track-upload.contents"],
        "state": [{"id": "track-upload", "property": "filename", "value": filename}],
    }
    return _post(url, payload)["response"]


def _text(children: object) -> str:
    return json.dumps(children, ensure_ascii=False)


def test_the_upload_callback_is_the_one_the_server_declares(server):
    _status, body, _ = get(server.url + "_dash-dependencies")
    assert TRACK_OUTPUT_TEXT in [c["output"] for c in json.loads(body)]


def test_an_uploaded_track_is_overlaid_as_analyse_track_measures_it(server, example):
    analysis = analyse_track(example)
    kin = analysis.kinematics
    response = _upload(server.url, _data_url(example.read_bytes()), example.name)
    overlay = response["track"]["data"]
    report = analysis.track.report
    summary = _text(response["track-message"]["children"])
    for words in (f"{report.points} points", f"{report.duration_s:.1f} s",
                  f"{report.sampling_rate_hz:.3g} Hz", f"{analysis.slope.slope_deg:.1f}°",
                  f"{len(analysis.turns)} turns"):  # fmt: skip
        assert words in summary
    assert len(kin) <= track_overlay.MAX_POINTS  # so no thinning: every sample compared
    np.testing.assert_allclose(overlay["x_m"], kin.x)
    np.testing.assert_allclose(overlay["y_m"], kin.y)
    spans = list(analysis.segmentation.spans())
    assert len(overlay["turns"]) == len(spans) == len(analysis.turns) > 2
    for turn, (a, b, sign), measured in zip(overlay["turns"], spans, analysis.turns, strict=True):
        beta = np.degrees(traverse_angle(kin.heading[a:b], sign))
        np.testing.assert_allclose(turn["beta_deg"], beta)
        np.testing.assert_allclose(turn["v_kmh"], kin.speed[a:b] * KMH_PER_MS)
        np.testing.assert_allclose(turn["g_force"], kin.g_force[a:b])
        assert min(turn["R_m"]) == pytest.approx(measured.R_min_m)
        assert max(turn["phi_deg"]) == pytest.approx(measured.phi_max_deg)

    # the page draws it: its own trace on the trajectory (x across the slope up the page,
    # y down the fall line across it), and R/R_sc, v/V_sc, Φ, g on the four panels
    query = "?preset=SL&turns=3"
    sync = _post(server.url, _sync_request(query, overlay))["response"]
    setup = build_run(RunSpec.from_query(query)).setup
    scales = setup.skier.scales(setup.parameters.slope_deg)
    mine = [t for t in sync["trajectory"]["figure"]["data"] if t.get("legendgroup") == "track"]
    assert len(mine) == 1 and mine[0]["name"] == f"measured track: {example.name}"
    np.testing.assert_allclose(mine[0]["x"], kin.y)
    np.testing.assert_allclose(mine[0]["y"], kin.x)
    colours = {t["line"]["color"] for t in sync["trajectory"]["figure"]["data"] if "line" in t}
    assert mine[0]["line"]["color"] == track_overlay.TRACK_OVERLAY_COLOUR
    assert sum(c == track_overlay.TRACK_OVERLAY_COLOUR for c in colours) == 1
    panels = [t for t in sync["panels"]["figure"]["data"] if t.get("legendgroup") == "track"]
    assert [t["yaxis"] for t in panels] == ["y1", "y2", "y3", "y4"]
    assert sum(t["showlegend"] for t in panels) == 1
    a, b, _sign = spans[1]
    first = len(overlay["turns"][0]["beta_deg"]) + 1  # the second turn, after the gap
    n = b - a
    np.testing.assert_allclose(
        panels[0]["y"][first : first + n], kin.radius[a:b] / scales.sidecut_radius
    )
    np.testing.assert_allclose(
        panels[1]["y"][first : first + n], kin.speed[a:b] / scales.carving_speed
    )
    assert panels[0]["y"][first - 1] is None  # turns apart


def test_without_the_track_the_views_have_no_overlay(server):
    sync = _post(server.url, _sync_request("?preset=SL&turns=3"))["response"]
    for view in ("trajectory", "panels"):
        assert not [t for t in sync[view]["figure"]["data"] if t.get("legendgroup") == "track"]


@pytest.mark.parametrize(
    ("raw", "name", "words"),
    [
        (b"just some words\nand more\n", "notes.csv", "is not a track"),
        (b"time,x,y,z\n0,0,0,0\n1,1,1,1\n", "short.csv", "points"),
        (b"", "empty.gpx", "is empty"),
    ],
)
def test_a_bad_upload_gives_one_line_not_a_traceback(server, raw, name, words):
    response = _upload(server.url, _data_url(raw), name)
    assert response["track"]["data"] is None
    text = _text(response["track-message"]["children"])
    assert words in text and name in text
    assert "Traceback" not in text and "Something went wrong" not in text


def test_an_unexpected_upload_gives_a_message_and_the_server_keeps_answering(server):
    response = _upload(server.url, 12345, "odd.gpx")  # type: ignore[arg-type]
    text = _text(response["track-message"]["children"])
    assert "Something went wrong" in text and "Traceback" not in text
    assert _upload(server.url, _data_url(b""), "empty.gpx")["track"]["data"] is None


def test_an_upload_over_the_limit_is_refused_before_it_is_decoded(server):
    body = "A" * (track_overlay.MAX_UPLOAD_BYTES * 4 // 3 + 8)
    response = _upload(server.url, "data:text/csv;base64," + body, "big.csv")
    text = _text(response["track-message"]["children"])
    assert "too large" in text and "8 MB" in text
    # just under the limit is decoded (and then read: it is not a track)
    with pytest.raises(ParameterError, match="is not a track"):
        track_overlay.overlay_of(_data_url(b"a,b\n" * 1000), "under.csv")


def test_without_the_tracks_extra_the_message_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "carving.tracks.analysis", None)
    with pytest.raises(ParameterError, match=r"pip install -e '\.\[tracks\]'"):
        track_overlay.overlay_of(_data_url(b"time,x,y,z\n"), "a.csv")


def test_remove_clears_the_track(server):
    payload = {
        "output": TRACK_OUTPUT_TEXT,
        "outputs": [
            {"id": "track", "property": "data"},
            {"id": "track-message", "property": "children"},
            {"id": "track-upload", "property": "contents"},
        ],
        "inputs": [
            {"id": "track-upload", "property": "contents", "value": None},
            {"id": "track-remove", "property": "n_clicks", "value": 1},
        ],
        "changedPropIds": ["track-remove.n_clicks"],
        "state": [{"id": "track-upload", "property": "filename", "value": None}],
    }
    response = _post(server.url, payload)["response"]
    assert response["track"]["data"] is None
