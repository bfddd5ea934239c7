"""The page: controls on the left; the message, views, summary and map on the right.

The views (trajectory, the four panels, summary, critical slopes, map) all read the one
state of the page (:mod:`carving.web.state`), kept in the URL; :mod:`carving.web.callbacks`
updates them together.
"""

from __future__ import annotations

import re
from typing import Any

from dash import dcc, html

from carving.web.controls import controls_panel
from carving.web.summary import Section

#: The page's style sheet (inline, so the page needs no file and no network).
CSS = """
body { font-family: 'DejaVu Sans', Arial, sans-serif; margin: 0; color: #222; }
header { background: #26336b; color: white; padding: 8px 16px; display: flex;
         align-items: baseline; gap: 16px; }
header h1 { font-size: 20px; margin: 0; }
header .version { font-size: 13px; opacity: 0.85; }
.page { display: flex; gap: 12px; padding: 8px; }
.side { width: 330px; flex: none; font-size: 13px; }
.views { flex: 1; min-width: 0; }
.opt-group { border: 1px solid #ddd; border-radius: 4px; margin-bottom: 6px; padding: 4px 8px; }
.opt-group summary { font-weight: bold; cursor: pointer; }
.opt { margin: 6px 0; font-size: 12px; color: #444; }
.opt-label { display: block; font-size: 12px; color: #444; }
.opt-text { display: block; width: 95%; font-size: 13px; padding: 2px 4px; color: #222; }
.opt-menu { font-size: 13px; color: #222; }
.opt-slider { padding: 2px 0 0 0; }
.buttons button, .map-controls button { margin: 2px 4px 2px 0; }
.message { padding: 8px 12px; border-radius: 4px; margin-bottom: 8px; font-size: 14px; }
.message.error { background: #fde8e8; border: 1px solid #c0392b; color: #7b1d12; }
.message.ok { background: #eef6ee; border: 1px solid #5a9a5a; color: #1d4d1d; }
.summary { display: flex; flex-wrap: wrap; gap: 12px; font-size: 13px; }
.summary .summary-section { border: 1px solid #ddd; border-radius: 4px; padding: 6px 10px;
                   min-width: 280px; flex: 1; }
.summary h3 { margin: 2px 0 4px 0; font-size: 14px; }
.summary td, .summary th { padding: 1px 6px; }
.summary th { font-weight: normal; color: #666; font-size: 12px; text-align: left; }
.summary td + td, .summary th + th { text-align: right; }
.summary td { font-variant-numeric: tabular-nums; }
.downloads a { margin-right: 12px; }
.pins li { margin: 2px 0; }
footer.page-footer { font-size: 12px; color: #666; padding: 4px 16px 12px 16px; }
"""


#: Characters that Markdown would read as markup in a summary's text (an underscore
#: inside a word, as in V_sc, is not).
_MARKDOWN_SPECIAL = re.compile(r"([\\`*\[\]<>|])")


def _md(text: str) -> str:
    return _MARKDOWN_SPECIAL.sub(r"\\\1", text)


#: The titles of a summary table's columns (the Markdown table and the page's script).
SUMMARY_COLUMNS = ("quantity", "value", "in everyday units")


def section_table(section: Section) -> dcc.Markdown:
    """A summary section as one Markdown component: its title, its sentence and a table
    (quantity, value, dimensional value).

    One component per section, not one per cell: the page's script re-checks every
    component on each update, so a hundred table cells cost more than the table's text.
    """
    lines = [f"### {_md(section.title)}", ""]
    if section.note:
        lines += [_md(section.note), ""]
    if section.rows:
        lines += ["| " + " | ".join(SUMMARY_COLUMNS) + " |", "|:--|--:|--:|"]
        lines += [f"| {_md(r.quantity)} | {_md(r.value)} | {_md(r.dimensional)} |"
                  for r in section.rows]  # fmt: skip
    return dcc.Markdown("\n".join(lines), className="summary-section")


def section_data(section: Section) -> dict[str, Any]:
    """A summary section as the page's script draws it (``callbacks.APPLY_SCRIPT``):
    its title, its sentence and its rows (quantity, value, dimensional value).

    The summary changes on every change of the run, so it is drawn by a script, not as
    components or Markdown: React and Dash would re-check the components (a hundred table
    cells) and Markdown would be parsed anew on each change (a tenth of the page's work).
    """
    return {"title": section.title, "note": section.note, "rows": [list(r) for r in section.rows]}


def _buttons() -> html.Div:
    return html.Div(
        [
            html.Button("Reset to preset", id="reset", title="every option back to the preset's"),
            html.Button("Pin this run", id="pin", title="keep this run overlaid (at most three)"),
            html.Button("Clear pins", id="clear-pins"),
        ],
        className="buttons",
    )


#: The files the page offers: (kind, the link's text); the page's script sets each
#: link ``#download-KIND`` to the run drawn (``callbacks.APPLY_SCRIPT``).
DOWNLOADS = {"json": "JSON", "csv": "CSV", "toml": "spec (TOML)"}


def _downloads() -> html.Div:
    links = [
        html.A(text, id=f"download-{kind}", href="", download="", target="_blank")
        for kind, text in DOWNLOADS.items()
    ]
    return html.Div(["Download this run: ", *links], className="downloads")


def _map_section() -> html.Div:
    return html.Div(
        [
            html.H3("Critical slope map"),
            html.P(
                "The critical slope α_c (the steepest slope whose asymptotic turn keeps "
                "Φ ≤ 70°) over friction and sidecut radius, for this skier's drag length "
                "and this run's turns. Computed on demand (a few seconds a point) and kept.",
                className="note",
            ),
            html.Div(
                [
                    html.Button("Compute the map", id="map-start"),
                    html.Progress(id="map-progress", value="0", max="1"),
                    html.Span(id="map-status", className="note"),
                ],
                className="map-controls",
            ),
            dcc.Graph(id="map", config={"displaylogo": False}),
            dcc.Interval(id="map-poll", interval=700, disabled=True),
        ],
        className="map",
    )


def _track_section() -> html.Div:
    return html.Div(
        [
            dcc.Upload(
                html.Button("Upload a measured track (GPX, FIT, CSV)", id="track-choose"),
                id="track-upload",
                multiple=False,
            ),
            html.Button("Remove the track", id="track-remove"),
            html.Div(id="track-message", className="note"),
        ],
        className="track-controls buttons",
    )


def page(version: str) -> html.Div:
    """The whole page."""
    return html.Div(
        [
            dcc.Location(id="url", refresh=False),
            dcc.Store(id="state"),
            dcc.Store(id="edit"),  # the last change of a control (callbacks.EDIT_SCRIPT)
            dcc.Store(id="address"),  # the address written (callbacks.APPLY_SCRIPT)
            dcc.Store(id="drawn"),  # the summary's sections and the download links
            dcc.Store(id="critical-shown"),
            dcc.Store(id="map-shown"),
            dcc.Store(id="track"),
            dcc.Store(id="analysis"),  # what the critical slopes and the map depend on
            html.Header(
                [
                    html.H1("carving: carving turns in alpine skiing"),
                    html.Span(f"carving {version}", className="version", id="version"),
                ]
            ),
            html.Div(
                [
                    html.Div(
                        [_buttons(), html.Ul(id="pins", className="pins"), controls_panel()],
                        className="side",
                    ),
                    html.Div(
                        [
                            html.Div(id="message", className="message ok"),
                            _downloads(),
                            _track_section(),
                            dcc.Graph(id="trajectory", config={"displaylogo": False}),
                            dcc.Graph(id="panels", config={"displaylogo": False}),
                            html.Div(id="summary", className="summary"),
                            dcc.Loading(html.Div(id="critical", className="summary")),
                            _map_section(),
                        ],
                        className="views",
                    ),
                ],
                className="page",
            ),
            html.Footer(
                [
                    f"carving {version}: S. Komissarov's model of carving turns "
                    "(SportRxiv 2018, doi:10.31236/osf.io/u4ryc). The address of this page "
                    "holds every option: bookmark or share it."
                ],
                className="page-footer",
            ),
        ]
    )
