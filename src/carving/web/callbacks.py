"""The page's updates: URL ⇄ controls, then every view from the one state.

- ``sync`` keeps the URL and the controls in step and draws the trajectory, the panels
  and the summary, with the pinned runs overlaid (one callback, so that a change costs
  one round trip).  Loading (or reloading) a URL sets every control from it; moving a
  control changes that option in the URL's specification (dropping its alternatives, as
  :meth:`RunSpec.updated` does).  Two scripts in the page carry a control's change to
  it (:data:`EDIT_SCRIPT`) and set the controls, the address, the summary and the
  download links from its answer (:data:`APPLY_SCRIPT`), so that no control is an output
  of it.  It writes the state to a store, which the others read:
- ``critical`` adds the critical slopes (slower, so apart, and only when they change);
- ``critical_map`` starts and polls the α_c map.

A state that is not a valid run shows its message in plain words; the views keep the
last valid run (or, when there is none yet, say why there is nothing to draw).  No error
of a callback reaches the page as a traceback: see :func:`guarded`.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from typing import Any, NamedTuple, TypeVar

import dash
from dash import ALL, Input, Output, State, html, no_update

from carving.analysis.critical import SlopeSearch
from carving.model.errors import ParameterError
from carving.web import critical_map as cmap
from carving.web.controls import SLIDERS, TERRAIN_MENU, slider_text, slider_value
from carving.web.figures import (
    KEY_SEPARATOR,
    fit_legend,
    map_figure,
    message_figure,
    panels_figure,
    trajectory_figure,
    views,
)
from carving.web.layout import DOWNLOADS, SUMMARY_COLUMNS, section_data, section_table
from carving.web.messages import plain_message
from carving.web.runs import (
    asymptotic_of,
    built_of,
    critical_of,
    key_of,
    run_of,
    slope_search,
    speed_window,
)
from carving.web.state import (
    MAX_PINS,
    PageState,
    changed,
    hash_of,
    mapping_text,
    pins_from_hash,
    reset,
    resolve,
    resolve_search,
    shown_values,
)
from carving.web.summary import (
    asymptotic_section,
    critical_section,
    extensions_section,
    outcome_section,
    speeds_section,
)
from carving.web.track_overlay import overlay_of, panel_traces, trajectory_traces

LOG = logging.getLogger("carving.web")
F = TypeVar("F", bound=Callable[..., Any])
#: Longest label of a pinned run [characters].
MAX_LABEL_CHARS = 70


def guarded(n_outputs: int, message_at: int | None = None, track: bool = False) -> Callable[[F], F]:
    """Turn an unexpected error of a callback into a message (logged with its traceback
    on the server) instead of a broken page: every output but the message unchanged
    (``track``: the message is the uploaded track's line)."""

    def wrap(fn: F) -> F:
        @functools.wraps(fn)
        def inner(*args: Any) -> Any:
            try:
                return fn(*args)
            except dash.exceptions.PreventUpdate:
                raise
            except Exception as err:  # the page must keep working whatever happens
                LOG.exception("callback %s failed", fn.__name__)
                out: list[Any] = [no_update] * n_outputs
                if message_at is None:
                    raise dash.exceptions.PreventUpdate from err
                out[message_at] = (_track_message if track else _message)(
                    f"Something went wrong here ({type(err).__name__}); "
                    "the server keeps running. Try another value."
                )
                return out

        return inner  # type: ignore[return-value]

    return wrap


def _message(error: str | None, note: str = "") -> html.Div:
    if error:
        return html.Div(error, className="message error", id="message-text")
    return html.Div(note, className="message ok", id="message-text")


def _track_message(error: str | None, note: str = "") -> html.Div:
    if error:
        return html.Div(error, className="message error", id="track-text")
    return html.Div(note, className="message ok", id="track-text")


def label_of(state: PageState, n_chars: int = MAX_LABEL_CHARS) -> str:
    """A run's label: the options that change its preset."""
    if state.built is None:
        return "?"
    mapping = state.built.spec.to_mapping()
    text = mapping_text(mapping)
    return text if len(text) <= n_chars else text[: n_chars - 1] + "…"


def _ids(group: list[dict[str, Any]]) -> list[str]:
    return [item["id"]["name"] for item in group]


def register(app: dash.Dash) -> None:
    """Add the page's callbacks to ``app``."""
    opt = {"type": "opt", "name": ALL}
    sld = {"type": "slider", "name": ALL}

    @app.callback(
        Output("state", "data"),
        Output("message", "children"),
        Output("pins", "children"),
        Output("trajectory", "figure"),
        Output("panels", "figure"),
        Output("drawn", "data"),
        Output("analysis", "data"),
        Output(TERRAIN_MENU, "value"),
        Input("url", "search"),
        Input("url", "hash"),
        Input("edit", "data"),
        Input("reset", "n_clicks"),
        Input("pin", "n_clicks"),
        Input("clear-pins", "n_clicks"),
        Input({"type": "unpin", "index": ALL}, "n_clicks"),
        Input("track", "data"),
        Input(TERRAIN_MENU, "value"),
        State(opt, "value"),
        State(sld, "value"),
        State("state", "data"),
    )
    @guarded(8, message_at=1)
    def sync(search, hash_, edit, *rest):  # type: ignore[no-untyped-def]
        previous = rest[-1] or {}
        values, slider_values = rest[-3], rest[-2]
        unpins, track_data, terrain_choice = rest[3], rest[4], rest[5]
        ctx = dash.callback_context
        trigger = ctx.triggered_id
        opt_names = _ids(ctx.states_list[0])
        slider_names = _ids(ctx.states_list[1])
        note = ""
        if trigger is None or trigger == "url" or "query" not in previous:
            # a page (re)loaded, or its address changed by hand: the address is the state
            state = resolve_search(search)
            pins = pins_from_hash(hash_)
        else:
            # the address shows the last state (APPLY_SCRIPT writes it, not dcc.Location)
            state = resolve_search(previous["query"])
            pins = list(previous.get("pins") or [])
        if trigger is not None and trigger != "url":
            pairs = state.pairs
            if trigger == "edit":
                pairs = changed(pairs, *_edited(edit))
            elif trigger == TERRAIN_MENU:
                if not terrain_choice:
                    raise dash.exceptions.PreventUpdate  # the menu was only cleared
                pairs = changed(pairs, "terrain", terrain_choice)
            elif trigger == "reset":
                pairs = reset(pairs)
            elif trigger == "pin":
                if state.built is None:
                    note = "Only a valid run can be pinned."
                elif len(pins) >= MAX_PINS:
                    note = f"At most {MAX_PINS} runs can be pinned: unpin one first."
                elif key_of(state.built) not in pins:
                    pins = [*pins, key_of(state.built)]
            elif trigger == "clear-pins":
                pins = []
            elif isinstance(trigger, dict) and trigger.get("type") == "unpin":
                if not any(unpins):
                    raise dash.exceptions.PreventUpdate  # the buttons were only redrawn
                pins = [p for i, p in enumerate(pins) if i != trigger["index"]]
            state = resolve(pairs)
        shown = shown_values(state)
        texts = {n: shown.get(n) for n in opt_names}
        positions = {n: slider_value(n, shown.get(n)) for n in slider_names}
        last_valid = state.query if state.built is not None else previous.get("last_valid")
        data = {
            "query": state.query,
            "hash": hash_of(pins),
            "valid": state.built is not None,
            "error": state.error,
            "pins": pins,
            "last_valid": last_valid,
            "track": _track_key(track_data),
            # what every control shows, and the controls to set (those that show
            # something else now): see controls_script
            "shown": {"opt": texts, "slider": positions},
            "set": {
                "opt": _differing(texts, dict(zip(opt_names, values, strict=True))),
                "slider": _differing(positions, dict(zip(slider_names, slider_values,
                                                         strict=True))),
            },
        }  # fmt: skip
        shown_query = _shown_query(data)
        data["analysis"] = analysis_key(shown_query)
        if state.error:
            shown_note = state.error
            if last_valid is not None:
                shown_note += " (the views show the last valid run)"
            message = _message(shown_note)
        else:
            message = _message(None, note or f"This run: {label_of(state)}")
        return (
            data,
            message if _message_key(data) != _message_key(previous) or note else no_update,
            _pin_list(pins) if pins != previous.get("pins") else no_update,
            *_views(data, previous, track_data),
            # The critical slopes and the map only when what they depend on changes.
            {"query": shown_query, "key": data["analysis"]}
            if data["analysis"] != previous.get("analysis", "?")
            else no_update,
            None if trigger == TERRAIN_MENU else no_update,  # the menu is a one-off choice
        )

    # The controls are no outputs of ``sync``: each output of a callback is re-rendered
    # twice per request (for its loading state), and ``sync`` runs on every change.  A
    # control's change reaches ``sync`` through the ``edit`` store instead, and the
    # controls ``sync`` changes are set in the page (see the two scripts).
    app.clientside_callback(
        EDIT_SCRIPT,
        Output("edit", "data"),
        Input(opt, "value"),
        Input(sld, "value"),
        State("state", "data"),
        prevent_initial_call=True,
    )
    app.clientside_callback(
        APPLY_SCRIPT,
        Output("address", "data"),
        Input("state", "data"),
        Input("drawn", "data"),
        prevent_initial_call=True,
    )

    @app.callback(
        Output("track", "data"),
        Output("track-message", "children"),
        Output("track-upload", "contents"),
        Input("track-upload", "contents"),
        Input("track-remove", "n_clicks"),
        State("track-upload", "filename"),
        prevent_initial_call=True,
    )
    @guarded(3, message_at=1, track=True)
    def track(contents, _remove, filename):  # type: ignore[no-untyped-def]
        if dash.callback_context.triggered_id == "track-remove":
            return None, "", None
        if not contents:
            raise dash.exceptions.PreventUpdate  # the upload was only cleared
        try:
            overlay = overlay_of(contents, filename)
        except ParameterError as err:
            return None, _track_message(plain_message(err)), None
        return overlay, _track_message(None, overlay["summary"]), None

    @app.callback(
        Output("critical", "children"),
        Output("critical-shown", "data"),
        Input("analysis", "data"),
        State("critical-shown", "data"),
    )
    @guarded(2)
    def critical(analysis, shown):  # type: ignore[no-untyped-def]
        query = (analysis or {}).get("query")
        if query is None:
            raise dash.exceptions.PreventUpdate
        state = resolve_search(query)
        if state.built is None:
            raise dash.exceptions.PreventUpdate
        found = critical_of(state.built)
        key = repr(found)
        if key == shown:  # the same skis and snow: nothing to redraw
            raise dash.exceptions.PreventUpdate
        return [section_table(critical_section(found))], key

    @app.callback(
        Output("map", "figure"),
        Output("map-progress", "value"),
        Output("map-progress", "max"),
        Output("map-status", "children"),
        Output("map-poll", "disabled"),
        Output("map-shown", "data"),
        Input("map-start", "n_clicks"),
        Input("map-poll", "n_intervals"),
        Input("analysis", "data"),
        State("map-shown", "data"),
    )
    @guarded(6)
    def critical_map(_clicks, _ticks, analysis, shown):  # type: ignore[no-untyped-def]
        query = (analysis or {}).get("query")
        data = {"query": query, "valid": query is not None}
        view = map_view(data, dash.callback_context.triggered_id == "map-start")
        if view.key == shown:  # the same map at the same stage: nothing to redraw
            raise dash.exceptions.PreventUpdate
        return (*view[:5], view.key)


def _views(
    data: dict[str, Any], previous: dict[str, Any], track: dict[str, Any] | None = None
) -> tuple[Any, ...]:
    """The trajectory, the panels, and the summary with the download links for the
    store ``data``: the
    state's run if valid, else the last valid run's (unchanged when already shown), else
    figures saying why there is nothing to draw."""
    query = data["query"] if data["valid"] else data.get("last_valid")
    if query is None:
        text = f"Nothing to draw: {data.get('error')}"
        return (message_figure(text), message_figure(text), _drawn([], ""))
    drawn = (previous.get("query") if previous.get("valid") else previous.get("last_valid"),
             previous.get("pins"), previous.get("track"))  # fmt: skip
    if (query, data.get("pins"), data.get("track")) == drawn:
        return (no_update,) * 3
    return draw_state(query, data.get("pins", []), track)


def _track_key(overlay: dict[str, Any] | None) -> str | None:
    return None if not overlay else str(overlay.get("key"))


def _shown_query(data: dict[str, Any] | None) -> str | None:
    """The query of the run the views show for the store ``data``: the state's if valid,
    else the last valid one's (None when there is none)."""
    if not data:
        return None
    query = data["query"] if data["valid"] else data.get("last_valid")
    return None if query is None else str(query)


def analysis_key(query: str | None) -> str | None:
    """What the critical slopes and the map of the run ``query`` depend on (everything of
    the run but its slope, and the skier's drag length and sidecut radius), as text; None
    without a run.  A change of the slope alone leaves it unchanged."""
    if query is None:
        return None
    setup = built_of(query).setup
    try:
        search: SlopeSearch | None = slope_search(setup)
    except ParameterError:
        search = None
    skier = setup.skier
    return repr((search, None if skier is None else (skier.drag_length, skier.sidecut_radius)))


#: The page's script run on a control's change (a clientside callback): the change as
#: the ``edit`` store's ``{kind, name, value, at}``, unless the control only took the
#: value that ``sync`` gave it (``state.shown``: then nothing changed).
EDIT_SCRIPT = """function(texts, positions, state) {
    const shown = (state || {}).shown || {opt: {}, slider: {}};
    for (const t of dash_clientside.callback_context.triggered) {
        const id = JSON.parse(t.prop_id.slice(0, t.prop_id.lastIndexOf('}') + 1));
        const was = (shown[id.type] || {})[id.name];
        const value = t.value === undefined ? null : t.value;
        if ((value === null || value === '') && (was === null || was === undefined)) continue;
        if (value !== was) {
            return {kind: id.type, name: id.name, value: value, at: performance.now()};
        }
    }
    return dash_clientside.no_update;
}"""
#: The page's script run on each new state and each newly drawn run (a clientside
#: callback):
#:
#: - for a new state, it sets the controls that show something else now (``state.set``)
#:   and writes the state into the address (``history.replaceState``: the address holds
#:   the state, and a change adds no entry to the browser's history);
#: - for a new run drawn (:func:`_drawn`), it draws the summary's sections into
#:   ``#summary`` as tables (their text as text, never as markup) and sets the download
#:   links.  The summary changes with every run, so it is no component: Dash and React
#:   would re-check its hundred table cells, or parse its Markdown, on every change.
APPLY_SCRIPT = """function(state, drawn) {
    const changed = dash_clientside.callback_context.triggered.map(t => t.prop_id);
    if (state && changed.includes('state.data')) {
        for (const kind of ['opt', 'slider']) {
            for (const [name, value] of Object.entries((state.set || {})[kind] || {})) {
                dash_clientside.set_props({type: kind, name: name}, {value: value});
            }
        }
        const address = window.location.pathname + state.query + state.hash;
        const now = window.location.pathname + window.location.search + window.location.hash;
        if (address !== now) window.history.replaceState(null, '', address);
    }
    if (drawn && changed.includes('drawn.data')) {
        const element = (tag, text) => {
            const e = document.createElement(tag);
            if (text !== undefined) e.textContent = text;
            return e;
        };
        document.getElementById('summary').replaceChildren(...drawn.sections.map(section => {
            const div = element('div');
            div.className = 'summary-section';
            div.appendChild(element('h3', section.title));
            if (section.note) div.appendChild(element('p', section.note));
            if (section.rows.length) {
                const table = element('table');
                const head = table.createTHead().insertRow();
                for (const title of drawn.columns) {
                    head.appendChild(element('th', title));
                }
                const body = table.createTBody();
                for (const row of section.rows) {
                    const tr = body.insertRow();
                    for (const text of row) tr.insertCell().textContent = text;
                }
                div.appendChild(table);
            }
            return div;
        }));
        for (const [kind, href] of Object.entries(drawn.links)) {
            document.getElementById('download-' + kind).setAttribute('href', href);
        }
    }
    return window.location.pathname + window.location.search + window.location.hash;
}"""


def _edited(edit: Any) -> tuple[str, str | None]:
    """The option and its new text of an ``edit`` (see :data:`EDIT_SCRIPT`): a slider's
    position as its option's text."""
    if not isinstance(edit, dict) or not isinstance(edit.get("name"), str):
        raise dash.exceptions.PreventUpdate  # not an edit the page sends
    name, value, kind = edit["name"], edit.get("value"), edit.get("kind")
    if kind == "slider":
        if name not in SLIDERS or type(value) is bool or not isinstance(value, int | float | None):
            raise dash.exceptions.PreventUpdate
        return name, None if value is None else slider_text(name, value)
    return name, None if value is None else str(value)


def _differing(new: dict[str, Any], old: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``new`` that differ from ``old``'s."""
    return {k: v for k, v in new.items() if v != old.get(k)}


def _message_key(data: dict[str, Any]) -> tuple[Any, ...]:
    return (data.get("error"), data.get("query"), data.get("last_valid") is None)


def _pin_list(pins: list[str]) -> list[html.Li]:
    items = []
    for i, query in enumerate(pins):
        state = resolve_search(query)
        text = label_of(state) if state.error is None else f"not a valid run: {state.error}"
        items.append(
            html.Li(
                [
                    html.Button("×", id={"type": "unpin", "index": i}, title="unpin"),
                    f" pin {i + 1}: {text}",
                ],
                className="pin",
            )
        )
    return items


def draw_state(query: str, pins: list[str], track: dict[str, Any] | None = None) -> tuple[Any, ...]:
    """The trajectory, the panels, and the summary with the download links
    (:func:`_drawn`) of a valid state with pins (and the measured ``track`` overlaid, see
    :mod:`carving.web.track_overlay`)."""
    state = resolve_search(query)
    if state.built is None:  # pragma: no cover - the store holds valid queries here
        raise dash.exceptions.PreventUpdate
    try:
        result = run_of(state.built)
    except ParameterError as err:
        text = f"Nothing to draw: {plain_message(err)}"
        return (message_figure(text), message_figure(text), _drawn([], ""))
    entries = [(key_of(state.built), f"this run: {label_of(state)}", result)]
    for i, pin in enumerate(pins):
        pinned = resolve_search(pin)
        if pinned.built is not None:
            try:
                entries.append((pin, f"pin {i + 1}: {label_of(pinned)}", run_of(pinned.built)))
            except ParameterError:
                continue
    shown = views(entries)
    sc = result.scales
    sections = [
        outcome_section(result),
        speeds_section(result, speed_window(state.built.setup)),
        asymptotic_section(asymptotic_of(state.built), sc),
    ]
    extensions = extensions_section(result)
    if extensions is not None:
        sections.insert(1, extensions)
    link = state.query or "?"
    trajectory, panels = trajectory_figure(shown), panels_figure(shown)
    if track:  # its key in datarevision too: a new track is new data
        trajectory["data"].extend(trajectory_traces(track))
        panels["data"].extend(panel_traces(track, sc))
        for fig in (trajectory, panels):
            fig["layout"]["datarevision"] += f"{KEY_SEPARATOR}track:{track['key']}"
            fit_legend(fig)
    return trajectory, panels, _drawn([section_data(s) for s in sections], link)


def _drawn(sections: list[dict[str, Any]], link: str) -> dict[str, Any]:
    """What the page's script draws beside the views (:data:`APPLY_SCRIPT`): the
    summary's ``sections``, its tables' ``columns`` and the download links of the query
    ``link`` (none when empty)."""
    return {
        "sections": sections,
        "columns": list(SUMMARY_COLUMNS),
        "links": {kind: f"/download/run.{kind}{link}" if link else "" for kind in DOWNLOADS},
    }


class MapView(NamedTuple):
    """What the map section shows: figure, progress (value, max), status, whether polling
    stops, and a key that changes whenever any of these does."""

    figure: Any
    progress: str
    total: str
    status: str
    stop_polling: bool
    key: str


def map_view(data: dict[str, Any] | None, start: bool) -> MapView:
    """The map section for the state ``data``; ``start``: compute the map if not done."""
    query = _shown_query(data)
    state = resolve_search(query) if query is not None else None
    if state is None or state.built is None:
        return _map_message("No valid run: no map.")
    setup = state.built.setup
    if setup.skier is None:
        return _map_message("The map needs a skier's drag length (K > 0).")
    try:
        key = cmap.map_key(slope_search(setup), setup.skier.drag_length)
    except ParameterError as err:
        return _map_message(f"No map here: {plain_message(err)}")
    job = cmap.start(key) if start else cmap.job_status(key)
    if job is None:
        return _map_message("Press “Compute the map” to draw α_c over μ and R_sc.")
    total = str(job.total)
    if job.error:
        return MapView(message_figure(job.error), str(job.done), total, job.error, True,
                       job.error)  # fmt: skip
    if not job.finished:
        return MapView(no_update, str(job.done), total,
                       f"computing: {job.done} of {job.total} points", False,
                       f"{key!r} {job.done}")  # fmt: skip
    current = (setup.parameters.friction, setup.skier.sidecut_radius)
    title = (f"α_c [deg] for L_g = {setup.skier.drag_length:g} m, β_fin = {setup.turn_end_deg:g}°,"
             f" {setup.transition.describe()}")  # fmt: skip
    fig = map_figure(key.frictions, key.radii, job.alpha_c, current, title)
    return MapView(fig, total, total, f"done: {job.total} points", True,
                   f"{key!r} done {current}")  # fmt: skip


def _map_message(text: str) -> MapView:
    return MapView(message_figure(text), "0", "1", "", True, text)


__all__ = ["draw_state", "map_view", "register"]
