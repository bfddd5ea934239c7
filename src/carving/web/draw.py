"""Drawing the views in the browser: ``Plotly.react`` called directly on the graphs.

The server's callback writes the trajectory and panel figures to one store
(``views.data``: ``{"trajectory": figure, "panels": figure}``); a clientside callback
hands each figure to ``Plotly.react`` on its graph's plot element.  Dash then only stores
the figures: it does not pass them through a graph component's properties (which
re-renders the component and copies the figure before plotting), and the two views are
drawn in one task, one after the other.  The graph components (``dcc.Graph``) keep their
initial, empty figure and go on handling resizing, zoom and hover.

plotly.js keeps what the user changed (zoom, pan, hidden legend entries) through
``layout.uirevision``, as with the graph component.
"""

from __future__ import annotations

import dash
from dash import Input, Output

#: The graphs a store value draws: key in ``views.data`` = the dcc.Graph's id.
VIEW_IDS = ("trajectory", "panels")

#: Draws each figure of the store on its graph once the graph has drawn its own initial
#: (empty) figure, so that the graph's first plot cannot overwrite the view.  Draws are
#: queued per graph: a change that arrives while one is drawn is drawn after it.
DRAW_JS = """
function (views) {
    const ctx = window.dash_clientside;
    if (!views) { return ctx.no_update; }
    const queues = window.carvingDrawQueues = window.carvingDrawQueues || {};
    const ready = (id) => new Promise((resolve, reject) => {
        const started = performance.now();
        const poll = () => {
            const gd = document.querySelector('#' + id + ' .js-plotly-plot');
            if (window.Plotly && gd && gd._fullLayout
                    && !gd.classList.contains('dash-graph--pending')) {
                resolve(gd);
            } else if (performance.now() - started > 60000) {
                reject(new Error('the graph ' + id + ' did not appear'));
            } else {
                setTimeout(poll, 20);
            }
        };
        poll();
    });
    const drawn = [];
    for (const id of Object.keys(views)) {
        const figure = views[id];
        if (!figure) { continue; }
        const queue = (queues[id] || Promise.resolve())
            .then(() => ready(id))
            .then((gd) => window.Plotly.react(gd, figure.data, figure.layout))
            .catch((err) => { console.warn('carving: drawing ' + id + ': ' + err); });
        queues[id] = queue;
        drawn.push(queue);
    }
    return Promise.all(drawn).then(() => Date.now());
}
"""


def register_drawing(app: dash.Dash) -> None:
    """Add the clientside callback that draws ``views.data`` on the graphs."""
    app.clientside_callback(
        DRAW_JS,
        Output("views-drawn", "data"),
        Input("views", "data"),
    )
