"""Speed of the web explorer (``carving serve``): how long a slider change takes to redraw.

What is measured, on a server of ``carving.web.app.create_app()`` in this process (as
``carving serve`` runs it, werkzeug on a free loopback port):

1. **server**: the page's main callback over HTTP (the request a slider change sends),
   for 20-turn runs of the paper's 15° run on slopes not seen before: simulation, the
   asymptotic turn, the figures and their JSON.  Median of ``--repeats`` requests.
2. **browser** (when Playwright and Debian's ``chromium`` are installed): the time from an
   ArrowRight key on the slope slider to both views (the trajectory and the four panels)
   drawn with the new run and the frame after painted, in headless chromium, timed in
   the page's own clock.  Median over ``--repeats`` changes after one warm-up change.
3. **CPU per change** (with psutil): the CPU seconds chromium's processes (in all and
   by kind: renderer, browser, GPU process, ...) and this process (the server) spend on
   those changes, divided by their number.  Unlike the
   wall time, it does not grow when other jobs share the machine.

With ``--profile``, also where the renderer's main thread spends a change: a CPU profile
(Chrome DevTools Protocol, ``Profiler``, 1 ms samples) of ``--repeats`` more changes,
its samples by the script they run in (plotly.js, Dash's renderer, React, the Markdown of
the summary, the sliders, ...; ``(program)`` is the browser's own work: style, layout,
paint) and the functions with the most time of their own.

With ``--levers``, also what each way of making a change cheaper would save, measured in
the same run (alternating, so that the load is shared alike):

4. **server parts**: of the main callback's work, in this process: building and
   simulating the run, its asymptotic turn, the two figures (plain dictionaries) and
   their JSON.  Medians over slopes not seen before.
5. **plotly.js levers**, in the page: ``Plotly.react`` of both views with new data as a
   change draws them (``react``), with the axes' ranges fixed (``fixed_ranges``: no
   autorange), with a quarter of the points (``quarter_points``), and ``Plotly.restyle``
   of the data alone (``restyle``, as ``Patch`` or ``extendTraces`` would leave the
   layout).  Median ms per change of both views.

The machine (CPU, cores, load average) is printed with the results: on a busy machine
the times are inflated.  No time is asserted.  The last line of standard output is one
JSON object with every number.  ``--screenshot PNG`` also saves the page (the docs'
screenshot, ``docs/web-explorer.png``, is made so).

With ``--src DIR`` given twice or more (source trees, e.g. ``OLD/src`` and
``src``), each tree's ``carving serve`` runs in a process of its own and the browser
changes alternate between them, in blocks of a few changes each, so that the load of
the machine is shared alike: compare the trees' numbers of the same run (their ratio),
not with other runs.  The server's CPU is then that process's.

Run: ``.venv/bin/python benchmarks/web.py`` (``--quick``: fewer repeats).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))


def machine() -> dict[str, Any]:
    """CPU model, cores and load average."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": model,
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "system": platform.system(),
    }


def _serve(dev_bundles: bool = False) -> tuple[str, Any]:
    import logging

    from werkzeug.serving import make_server

    from carving.web.app import create_app

    logging.getLogger("werkzeug").setLevel(logging.WARNING)
    app = create_app()
    if dev_bundles:  # the scripts unminified, so that a profile names their functions
        app.enable_dev_tools(debug=False, dev_tools_serve_dev_bundles=True,
                             dev_tools_hot_reload=False, dev_tools_ui=False,
                             dev_tools_props_check=False)  # fmt: skip
    server = make_server("127.0.0.1", 0, app.server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return f"http://127.0.0.1:{server.server_port}/", server


def _sync_request(search: str) -> bytes:
    """The request of a page loading ``search`` (the page's main callback)."""
    from carving.web.controls import SLIDERS, page_order

    names = page_order()
    sliders = [n for n in names if n in SLIDERS]
    outputs = ["state.data", "message.children", "pins.children", "trajectory.figure",
               "panels.figure", "drawn.data", "analysis.data",
               "terrain-example.value"]  # fmt: skip
    payload = {
        "output": ".." + "...".join(outputs) + "..",
        "outputs": [dict(zip(("id", "property"), o.split("."), strict=True)) for o in outputs],
        "inputs": [
            {"id": "url", "property": "search", "value": search},
            {"id": "url", "property": "hash", "value": ""},
            {"id": "edit", "property": "data", "value": None},
            *({"id": i, "property": "n_clicks", "value": None}
              for i in ("reset", "pin", "clear-pins")),
            [],
            {"id": "track", "property": "data", "value": None},  # no uploaded track
            {"id": "terrain-example", "property": "value", "value": None},
        ],
        "changedPropIds": ["url.search"],
        "state": [
            [{"id": {"name": n, "type": "opt"}, "property": "value", "value": None}
             for n in names],
            [{"id": {"name": n, "type": "slider"}, "property": "value", "value": None}
             for n in sliders],
            {"id": "state", "property": "data", "value": None},
        ],
    }  # fmt: skip
    return json.dumps(payload).encode()


def server_times(url: str, repeats: int) -> list[float]:
    """Seconds per main-callback request, each for a slope not requested before."""
    times = []
    for i in range(repeats + 1):
        request = urllib.request.Request(
            url + "_dash-update-component",
            data=_sync_request(f"?slope={10 + 0.25 * i:g}"),
            headers={"Content-Type": "application/json"},
        )
        start = time.perf_counter()
        with urllib.request.urlopen(request, timeout=120) as r:
            r.read()
        times.append(time.perf_counter() - start)
    return times[1:]  # the first is the warm-up


DRAWN = """([sel, previous]) => { const g = document.querySelector(sel + ' .js-plotly-plot');
    return !!(g && g.layout && g.layout.datarevision !== undefined
              && g.layout.datarevision !== previous); }"""

#: The views a slider change redraws (their dcc.Graph ids).
VIEWS = ("trajectory", "panels")

#: Times, in the page's own clock, from a key press to every view drawn anew (plotly.js's
#: ``plotly_afterplot`` with a new ``datarevision``) and the frame after it painted.
TIMING = """(views) => {
  const T = window.carvingTiming = {key: null, drawn: {}, end: null};
  document.addEventListener('keydown', () => { T.key = performance.now(); T.drawn = {};
                                               T.end = null; }, true);
  for (const id of views) {
    const gd = document.querySelector('#' + id + ' .js-plotly-plot');
    gd.on('plotly_afterplot', () => {
      if (T.key === null) return;
      T.drawn[id] = gd.layout.datarevision;
      const revs = views.map(v => T.drawn[v]);
      if (revs.every(r => r !== undefined && r === revs[0]) && T.end === null) {
        T.end = 0;  // drawn: now wait for the frame to be painted
        requestAnimationFrame(() => setTimeout(() => { T.end = performance.now(); }, 0));
      }
    });
  }
}"""
#: The seconds of the last change once it is drawn and painted, else null.
ELAPSED = """() => { const T = window.carvingTiming;
    return T.end ? (T.end - T.key) / 1000 : null; }"""


def browser_cpu_by_process() -> dict[str, float] | None:
    """CPU seconds (user + system) used so far by the chromium processes this process
    started, by kind (``renderer``, ``gpu-process``, ``browser``, ``utility`` ...); None
    without psutil."""
    try:
        import psutil
    except ImportError:
        return None
    total: dict[str, float] = {}
    for proc in psutil.Process().children(recursive=True):
        try:
            if "chrom" in proc.name().lower():
                kinds = [a[len("--type=") :] for a in proc.cmdline() if a.startswith("--type=")]
                kind = kinds[0] if kinds else "browser"
                cpu = proc.cpu_times()
                total[kind] = total.get(kind, 0.0) + cpu.user + cpu.system
        except psutil.Error:
            continue  # ended meanwhile
    return total


class Redraws(NamedTuple):
    """Slider changes timed in the browser."""

    seconds: list[float]  # wall time of each change, key press to painted
    browser_cpu: float | None  # CPU seconds of chromium per change (all its processes)
    by_process: dict[str, float] | None  # the same by kind of process
    server_cpu: float  # CPU seconds of this process (the server's threads) per change


def redraw_times(page: Any, slider: str, changes: int) -> Redraws:
    """Seconds from an ArrowRight on the ``slider`` option's slider to every view drawn
    with the new run and painted, for each of ``changes`` key presses (in the page's
    clock, so Playwright's own round trips are not counted), and the CPU time they cost.

    CPU time does not grow when other jobs share the machine, as the wall time does: on
    a busy machine it is the better measure of a change."""
    page.evaluate(TIMING, list(VIEWS))
    handle = page.locator(f"#control-{slider} [role=slider]").first
    times = []
    cpu0, own0 = browser_cpu_by_process(), time.process_time()
    for _ in range(changes):
        handle.focus()
        page.keyboard.press("ArrowRight")
        page.wait_for_function(ELAPSED, timeout=120_000)
        times.append(float(page.evaluate(ELAPSED)))
    cpu1, own1 = browser_cpu_by_process(), time.process_time()
    if cpu0 is None or cpu1 is None:
        return Redraws(times, None, None, (own1 - own0) / changes)
    by_process = {k: (v - cpu0.get(k, 0.0)) / changes for k, v in cpu1.items()}
    return Redraws(times, sum(by_process.values()), by_process, (own1 - own0) / changes)


@contextlib.contextmanager
def chromium() -> Iterator[Any]:
    """Debian's chromium, headless, driven by Playwright; None without either."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        yield None
        return
    executable = shutil.which("chromium")
    if executable is None:
        yield None
        return
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        try:
            yield browser
        finally:
            browser.close()


def open_drawn(browser: Any, url: str) -> Any:
    """A new page of ``browser`` at ``url``, both views drawn."""
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.goto(url + "?slope=5")
    for view in VIEWS:
        page.wait_for_function(DRAWN, arg=[f"#{view}", "?"], timeout=120_000)
    return page


@contextlib.contextmanager
def drawn_page(url: str) -> Iterator[Any]:
    """The explorer at ``url`` in Debian's chromium, both views drawn; None without
    Playwright or the browser."""
    with chromium() as browser:
        yield None if browser is None else open_drawn(browser, url)


def browser_times(url: str, repeats: int, screenshot: str | None) -> Redraws | None:
    """Slider key presses to the redrawn views, after one warm-up change; None without a
    browser."""
    with drawn_page(url) as page:
        if page is None:
            return None
        redraw_times(page, "slope", 1)  # the warm-up
        changes = redraw_times(page, "slope", repeats)
        if screenshot:
            page.goto(url + "?slope=12#pin=preset%3DGS%26slope%3D12")
            page.wait_for_function(DRAWN, arg=["#trajectory", "?"], timeout=120_000)
            page.wait_for_function(
                "document.querySelector('#critical').innerText.includes('α_c,t')",
                timeout=120_000,
            )
            page.screenshot(path=screenshot, clip={"x": 0, "y": 0, "width": 1400, "height": 1000})
    return changes


#: The kinds of script a profile's samples are put in: (kind, a text in the script's URL).
SCRIPTS = (
    ("plotly.js", "plotly"), ("Graph (dcc)", "async-graph"), ("Dash renderer", "dash_renderer"),
    ("React", "react-dom"), ("React", "react@"), ("Dash renderer", "dash-renderer"),
    ("summary Markdown", "async-markdown"),
    ("sliders", "async-slider"), ("dcc components", "dash_core_components"),
    ("dcc components", "async-"), ("polyfills", "polyfill"),
)  # fmt: skip


def _script_kind(url: str, function: str) -> str:
    """The kind of script of a profile's frame (its URL), or its own name for the
    browser's native work (``(program)``, ``(garbage collector)``, ``(idle)``)."""
    for kind, text in SCRIPTS:
        if text in url:
            return kind
    return function if function.startswith("(") else ("other script" if url else "native calls")


def profile_breakdown(profile: dict[str, Any], changes: int) -> dict[str, dict[str, float]]:
    """ms per change of a CPU profile's samples by kind of script (where the innermost
    frame with a URL runs: a native call such as getBoundingClientRect counts for the
    script that made it) and the 12 functions with the most time of their own."""
    nodes = {n["id"]: n for n in profile["nodes"]}
    parent = {c: n["id"] for n in profile["nodes"] for c in n.get("children", [])}
    own: dict[int, float] = {}
    deltas = [*profile["timeDeltas"][1:], 0]  # a sample lasts until the next one
    for sample, dt in zip(profile["samples"], deltas, strict=True):
        own[sample] = own.get(sample, 0.0) + dt / 1e3 / changes
    kinds: dict[str, float] = {}
    functions: dict[str, float] = {}
    for node_id, ms in own.items():
        frame = nodes[node_id]["callFrame"]
        name = frame["functionName"] or "(anonymous)"
        at, where = node_id, frame
        while not where["url"] and at in parent and not name.startswith("("):
            at = parent[at]
            where = nodes[at]["callFrame"]
        kind = _script_kind(where["url"], name)
        kinds[kind] = kinds.get(kind, 0.0) + ms
        label = f"{name} ({frame['url'].rsplit('/', 1)[-1].split('?')[0] or 'native'})"
        functions[label] = functions.get(label, 0.0) + ms
    top = dict(sorted(functions.items(), key=lambda kv: -kv[1])[:12])
    return {"by_script": dict(sorted(kinds.items(), key=lambda kv: -kv[1])), "top": top}


def profiled_changes(url: str, repeats: int) -> dict[str, dict[str, float]] | None:
    """:func:`profile_breakdown` of ``repeats`` slider changes after two warm-up ones
    (None without a browser)."""
    with drawn_page(url) as page:
        if page is None:
            return None
        redraw_times(page, "slope", 2)
        cdp = page.context.new_cdp_session(page)
        cdp.send("Profiler.enable")
        cdp.send("Profiler.setSamplingInterval", {"interval": 1000})  # [us]
        cdp.send("Profiler.start")
        redraw_times(page, "slope", repeats)
        profile = cdp.send("Profiler.stop")["profile"]
    return profile_breakdown(profile, repeats)


class ServerParts(NamedTuple):
    """Medians [s] of the parts of a change on the server."""

    run: float  # build the specification's run and simulate it
    asymptotic: float  # the asymptotic turn of the summary
    figures: float  # the trajectory and the panels as plotly.js dictionaries
    json: float  # both figures as JSON (as Dash sends them)


def server_parts(repeats: int) -> ServerParts:
    """The server's part of a change, piece by piece, for slopes not seen before (so no
    cache answers)."""
    import plotly.utils

    from carving.web import figures, runs
    from carving.web.state import resolve_search

    rows = []
    for i in range(repeats + 1):
        # slopes the other measurements do not ask for (they ask for 5 to 14 degrees)
        built = resolve_search(f"?slope={15 + 2 * i / (repeats + 1):.6g}").built
        assert built is not None
        start = time.perf_counter()
        result = runs.run_of(built)
        ran = time.perf_counter()
        assert len(result.turns) == 20, result.status
        runs.asymptotic_of(built)
        asymptotic = time.perf_counter()
        shown = figures.views([(runs.key_of(built), "this run", result)])
        drawn = (figures.trajectory_figure(shown), figures.panels_figure(shown))
        drew = time.perf_counter()
        json.dumps(drawn, cls=plotly.utils.PlotlyJSONEncoder)
        encoded = time.perf_counter()
        rows.append((ran - start, asymptotic - ran, drew - asymptotic, encoded - drew))
    columns = list(zip(*rows[1:], strict=True))  # the first is the warm-up
    return ServerParts(*(statistics.median(c) for c in columns))


#: ``Plotly.react`` (or ``restyle``) of both views with the data scaled by a factor that
#: alternates (new arrays, as a change sends), in one of the ways named in the module's
#: docstring; the median ms per change of both views, drawn and the frame after painted.
LEVER = r"""async ([variant, n]) => {
  const graphs = ['trajectory', 'panels'].map(
    id => document.querySelector('#' + id + ' .js-plotly-plot'));
  const saved = graphs.map(gd => [gd.data.map((t, k) => {
      const c = Object.assign({}, t), full = gd._fullData[k];
      for (const a of ['x', 'y', 'customdata']) if (full[a] && full[a].length) c[a] = full[a];
      return c; }), JSON.parse(JSON.stringify(gd.layout))]);
  const times = [];
  for (let i = 0; i < n; i++) {
    const f = 1 + 0.01 * (i % 2 ? 1 : -1);
    const t0 = performance.now();
    for (const [g, gd] of graphs.entries()) {
      const [traces, base] = saved[g];
      let data = traces.map(t => { const c = Object.assign({}, t);
        if (t.y && t.y.length > 1) c.y = Float32Array.from(t.y, v => v * f); return c; });
      const layout = Object.assign({}, base, {datarevision: variant + i});
      if (variant === 'fixed_ranges') for (const k of Object.keys(layout))
        if (/^[xy]axis\d*$/.test(k)) layout[k] = Object.assign({}, layout[k],
          {autorange: false, range: gd._fullLayout[k].range.slice()});
      if (variant === 'quarter_points') data = data.map(t => {
        if (!(t.y && t.y.length > 100)) return t;
        const c = Object.assign({}, t), keep = (_, j) => j % 4 === 0;
        for (const a of ['x', 'y']) c[a] = t[a].filter(keep);
        if (t.customdata) c.customdata = Array.from(t.customdata).filter(keep);
        return c; });
      if (variant === 'restyle') await Plotly.restyle(gd, {y: data.map(t => t.y)});
      else await Plotly.react(gd, data, layout);
    }
    await new Promise(r => requestAnimationFrame(() => setTimeout(r, 0)));
    times.push(performance.now() - t0);
  }
  for (const [g, gd] of graphs.entries()) await Plotly.react(gd, ...saved[g]);
  times.sort((a, b) => a - b);
  return times[Math.floor(times.length / 2)];
}"""
LEVERS = ("react", "fixed_ranges", "quarter_points", "restyle")


def plotly_levers(url: str, repeats: int) -> dict[str, list[float]] | None:
    """ms per change of both views for each of :data:`LEVERS`, three rounds alternating
    (None without a browser)."""
    found: dict[str, list[float]] = {v: [] for v in LEVERS}
    with drawn_page(url) as page:
        if page is None:
            return None
        page.evaluate(LEVER, ["react", 2])  # the warm-up
        for _ in range(3):
            for variant in LEVERS:
                found[variant].append(float(page.evaluate(LEVER, [variant, repeats])))
    return found


#: Changes in each block of an alternating comparison (:func:`compare_sources`).
BLOCK = 5


@contextlib.contextmanager
def source_server(src: str) -> Iterator[tuple[str, Any]]:
    """``carving serve`` of the source tree ``src`` (its ``PYTHONPATH``) on a free loopback
    port, in a process of its own: its address and the process (a ``psutil.Process`` when
    psutil is there, for its CPU time)."""
    env = {**os.environ, "PYTHONPATH": str(Path(src).resolve())}
    code = "import sys; from carving.cli.main import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "serve", "--port", "0"],
        env=env, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()  # "carving explorer at http://...:N/ (Ctrl-C stops it)"
        url = next((w for w in line.split() if w.startswith("http://")), None)
        if url is None:
            raise RuntimeError(f"the server of {src} did not start: {line!r}")
        try:
            import psutil

            handle: Any = psutil.Process(proc.pid)
        except ImportError:
            handle = None
        yield url, handle
    finally:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:  # a server that ignores SIGTERM is not left running
            proc.kill()
            proc.wait()


def _server_cpu(handle: Any) -> float:
    if handle is None:
        return 0.0
    cpu = handle.cpu_times()
    return float(cpu.user + cpu.system)


def compare_sources(sources: list[str], repeats: int) -> dict[str, dict[str, Any]] | None:
    """Slider changes on each source tree's server, alternating in blocks of
    :data:`BLOCK`, ``repeats`` (rounded up to blocks) each after two warm-up changes:
    per tree, the median seconds per change, chromium's CPU per change (all its
    processes and by kind) and its server process's CPU per change; None without a
    browser."""
    with contextlib.ExitStack() as stack:
        servers = [stack.enter_context(source_server(s)) for s in sources]
        browser = stack.enter_context(chromium())
        if browser is None:
            return None
        # each page in a browser context of its own: no cache or history shared
        pages = [open_drawn(browser, url) for url, _ in servers]
        for page in pages:
            redraw_times(page, "slope", 2)  # the warm-up
        found: dict[str, dict[str, Any]] = {
            s: {"seconds": [], "cpu": [], "by_process": {}, "server": []} for s in sources
        }
        for _ in range(math.ceil(repeats / BLOCK)):
            for src, page, (_url, handle) in zip(sources, pages, servers, strict=True):
                own0 = _server_cpu(handle)
                block = redraw_times(page, "slope", BLOCK)
                row = found[src]
                row["seconds"] += block.seconds
                row["server"].append((_server_cpu(handle) - own0) / BLOCK)
                if block.browser_cpu is not None and block.by_process is not None:
                    row["cpu"].append(block.browser_cpu)
                    for k, v in block.by_process.items():
                        row["by_process"].setdefault(k, []).append(v)
    return {
        src: {
            "redraw_median_s": statistics.median(r["seconds"]),
            "redraws_s": r["seconds"],
            "browser_cpu_per_change_s": statistics.mean(r["cpu"]) if r["cpu"] else None,
            "browser_cpu_by_block_s": r["cpu"],
            "browser_cpu_by_process_s": {k: statistics.mean(v) for k, v in r["by_process"].items()},
            "server_cpu_per_change_s": statistics.mean(r["server"]),
        }
        for src, r in found.items()
    }


def print_comparison(compared: dict[str, dict[str, Any]]) -> None:
    """The trees' numbers side by side, and each one's ratio to the first tree's."""
    first = next(iter(compared.values()))
    for src, r in compared.items():
        cpu = r["browser_cpu_per_change_s"]
        ratio = (
            ""
            if cpu is None or not first["browser_cpu_per_change_s"]
            else (f" ({cpu / first['browser_cpu_per_change_s']:.2f} of the first's)")
        )
        print(f"{src}: median {r['redraw_median_s'] * 1e3:.0f} ms "
              f"({r['redraw_median_s'] / first['redraw_median_s']:.2f} of the first's); "
              "chromium CPU per change "
              + ("not measured" if cpu is None else f"{cpu * 1e3:.0f} ms{ratio}")
              + " (" + ", ".join(f"{k} {v * 1e3:.0f}"
                                 for k, v in sorted(r["browser_cpu_by_process_s"].items(),
                                                    key=lambda kv: -kv[1]) if v > 0.0005)
              + f"); server {r['server_cpu_per_change_s'] * 1e3:.0f} ms")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (5)")
    parser.add_argument("--repeats", type=int, default=15, help="changes timed (default 15)")
    parser.add_argument("--json-only", action="store_true", help="print only the JSON line")
    parser.add_argument("--screenshot", metavar="PNG", help="also save the page as PNG")
    parser.add_argument(
        "--levers", action="store_true", help="also time the server's parts and plotly.js levers"
    )
    parser.add_argument(
        "--profile", action="store_true", help="also profile the page's CPU during changes"
    )
    parser.add_argument(
        "--dev-bundles",
        action="store_true",
        help="serve Dash's unminified scripts (slower: for --profile's function names only)",
    )
    parser.add_argument(
        "--src",
        action="append",
        metavar="DIR",
        help="a source tree to compare (give two or more): their servers alternate",
    )
    args = parser.parse_args(argv)
    repeats = 5 if args.quick else max(1, args.repeats)
    if args.src:
        if len(args.src) < 2:
            parser.error("--src: give two source trees or more to compare")
        if len(set(args.src)) != len(args.src):
            parser.error("--src: each source tree once")
        compared = compare_sources(args.src, repeats)
        report = {"compared": compared, "repeats": repeats, "block": BLOCK, "machine": machine()}
        if not args.json_only:
            print(f"machine: {report['machine']}")
            if compared is None:
                print("browser: not measured (needs Playwright and chromium)")
            else:
                print_comparison(compared)
        print(json.dumps(report))
        return 0
    url, server = _serve(args.dev_bundles)
    try:
        srv = server_times(url, repeats)
        web = browser_times(url, repeats, args.screenshot)
        parts = server_parts(repeats) if args.levers else None
        levers = plotly_levers(url, repeats) if args.levers else None
        profiled = profiled_changes(url, repeats) if args.profile else None
    finally:
        server.shutdown()
    report = {
        "server_callback_median_s": statistics.median(srv),
        "browser_redraw_median_s": None if web is None else statistics.median(web.seconds),
        "browser_cpu_per_change_s": None if web is None else web.browser_cpu,
        "browser_cpu_by_process_s": None if web is None else web.by_process,
        "server_cpu_per_change_s": None if web is None else web.server_cpu,
        "server_parts_median_s": None if parts is None else parts._asdict(),
        "plotly_levers_ms": levers,
        "profile_ms_per_change": profiled,
        "repeats": repeats,
        "turns": 20,
        "machine": machine(),
    }
    if not args.json_only:
        print(f"machine: {report['machine']}")
        print(
            "server: main callback, 20-turn run: median "
            f"{report['server_callback_median_s'] * 1e3:.0f} ms "
            f"over {repeats}"
        )
        if web is None:
            print("browser: not measured (needs Playwright and chromium)")
        else:
            print(f"browser: slider change to redrawn views: median "
                  f"{report['browser_redraw_median_s'] * 1e3:.0f} ms over {repeats}")  # fmt: skip
            cpu = web.browser_cpu
            print("CPU per change: chromium "
                  + ("not measured (needs psutil)" if cpu is None else f"{cpu * 1e3:.0f} ms")
                  + f", server {web.server_cpu * 1e3:.0f} ms")  # fmt: skip
            if web.by_process:
                busiest = sorted(web.by_process.items(), key=lambda kv: -kv[1])
                print("chromium's CPU per change by process: "
                      + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in busiest))  # fmt: skip
        if parts is not None:
            print("server parts (median): " + ", ".join(
                f"{k} {v * 1e3:.1f} ms" for k, v in parts._asdict().items()))  # fmt: skip
        if levers is not None:
            rounds = {k: ", ".join(f"{t:.0f}" for t in v) for k, v in levers.items()}
            print("plotly.js, both views per change (three rounds): "
                  + "; ".join(f"{k} {v} ms" for k, v in rounds.items()))  # fmt: skip
        if profiled is not None:
            for part, title in (("by_script", "by script"), ("top", "functions")):
                print(f"renderer main thread, CPU profile, ms per change {title}: "
                      + ", ".join(f"{k} {v:.1f}" for k, v in profiled[part].items()))  # fmt: skip
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
