"""The app factory: :func:`create_app` builds the Dash app of ``carving serve``."""

from __future__ import annotations

import urllib.parse

import dash
import flask

from carving.web import callbacks
from carving.web.downloads import KINDS, run_file
from carving.web.layout import CSS, page
from carving.web.messages import plain_message
from carving.web.runs import TooLargeError
from carving.web.state import resolve_search

INDEX = (
    """<!DOCTYPE html>
<html lang="en">
    <head>
        {%metas%}
        <title>{%title%}</title>
        {%favicon%}
        {%css%}
        <style>"""
    + CSS
    + """</style>
    </head>
    <body>
        {%app_entry%}
        <footer>
            {%config%}
            {%scripts%}
            {%renderer%}
        </footer>
    </body>
</html>"""
)


def package_version() -> str:
    """The installed package's version (the source tree's without an installation)."""
    try:
        from importlib.metadata import version

        return version("carving")
    except Exception:  # not installed as a distribution (e.g. PYTHONPATH=src)
        from carving import __version__

        return str(__version__)


def create_app() -> dash.Dash:
    """The Dash app of the explorer: the page, its callbacks and the download route.

    Serve it with any WSGI server (``app.server`` is the Flask application), or with
    ``carving serve``.
    """
    app = dash.Dash(
        __name__,
        title="carving explorer",
        update_title=None,
        serve_locally=True,
        assets_folder="assets-unused",  # no asset files: the style sheet is inline
        include_assets_files=False,
    )
    app.index_string = INDEX
    app.layout = page(package_version())
    callbacks.register(app)
    _add_downloads(app.server)
    return app


def _add_downloads(server: flask.Flask) -> None:
    @server.route("/download/run.<kind>")
    def download(kind: str) -> flask.Response:
        if kind not in KINDS:
            return _plain(404, f"no such file kind {kind!r}; valid: {', '.join(KINDS)}")
        query = urllib.parse.urlencode(list(flask.request.args.items(multi=True)))
        state = resolve_search(query)
        if state.built is None:
            return _plain(400, f"not a valid run: {state.error}")
        try:
            f = run_file(state.built, kind)
        except TooLargeError as err:
            return _plain(400, f"not a valid run: {plain_message(err)}")
        response = flask.Response(f.content, mimetype=f.media_type)
        response.headers["Content-Disposition"] = f'attachment; filename="{f.name}"'
        return response


def _plain(status: int, text: str) -> flask.Response:
    return flask.Response(text + "\n", status=status, mimetype="text/plain")
