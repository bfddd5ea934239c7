"""The controls of the page, generated from the run specification's option table.

Every option of :data:`carving.model.spec_options.OPTIONS` gets a labelled control
(its symbol, name and unit; its help and valid range on hover): a text box for a number,
so that any value typed reaches the specification's own checks and messages, or a menu
for a choice.  The options a user explores most also get a slider over a practical range
(:data:`SLIDERS`); the text box beside it takes any value of the option's full range.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from dash import dcc, html

from carving.model.spec_options import OPTION_BY_NAME, OPTIONS, Option


class SliderRange(NamedTuple):
    """The practical range of a slider: lowest, highest value and step."""

    low: float
    high: float
    step: float


#: Options with a slider, and its range (within the option's valid range, which the text
#: box beside it accepts whole).
SLIDERS: dict[str, SliderRange] = {
    "slope": SliderRange(1.0, 45.0, 0.5),
    "mu": SliderRange(0.0, 0.2, 0.005),
    "sidecut_radius": SliderRange(5.0, 60.0, 1.0),
    "v0": SliderRange(0.05, 1.2, 0.01),
    "beta0": SliderRange(5.0, 175.0, 1.0),
    "beta_end": SliderRange(95.0, 179.0, 1.0),
    "turns": SliderRange(1, 40, 1),
    "steering": SliderRange(0.0, 60.0, 1.0),
    "eta": SliderRange(1.0, 3.0, 0.05),
}

#: Titles of the option groups, in page order; the first ones start open.
GROUPS = {
    "preset": "Preset",
    "slope": "Slope and snow",
    "run": "The run",
    "skier": "Skier and skis",
    "terrain": "Terrain (a profile down the fall line)",
    "limits": "Limits (a turn ends when one is reached)",
    "solver": "Solver",
}
OPEN_GROUPS = ("preset", "slope", "run", "skier")


#: Examples of the terrain shapes (docs/terrain.md) that the terrain menu writes into the
#: ``terrain`` box, to be edited there: (what it is, the shape's text).
TERRAIN_EXAMPLES = (
    ("a flattening to 8°", "gradient:to=8,length=40,at=20"),
    ("a steepening to 25°", "gradient:to=25,length=40,at=20"),
    ("a knoll 1.5 m high", "knoll:height=1.5,length=10,at=40"),
    ("a compression 1 m deep", "compression:depth=1,length=12,at=30"),
)
#: The id of the terrain examples' menu.
TERRAIN_MENU = "terrain-example"


def terrain_menu() -> html.Div:
    """A menu of terrain shapes: choosing one writes its text into the ``terrain`` box
    (and so the URL), where its parameters can be changed."""
    return html.Div(
        [
            html.Label("a terrain shape to start from", className="opt-label"),
            dcc.Dropdown(
                id=TERRAIN_MENU,
                options=[
                    {"label": f"{what}: {text}", "value": text} for what, text in TERRAIN_EXAMPLES
                ],
                placeholder="choose a shape",
                className="opt-menu",
            ),
        ],
        className="opt",
        title="shapes: constant:slope; gradient:from,to,length,at; knoll:height,length,at,"
        "slope; compression:depth,length,at,slope (each also total=; degrees and metres)",
    )


def option_id(name: str) -> dict[str, str]:
    """The id of an option's text box or menu."""
    return {"type": "opt", "name": name}


def slider_id(name: str) -> dict[str, str]:
    """The id of an option's slider."""
    return {"type": "slider", "name": name}


def label_text(opt: Option) -> str:
    """``symbol (name) [unit]``, e.g. ``α (slope) [deg]``."""
    head = f"{opt.symbol} ({opt.name})" if opt.symbol and opt.symbol != opt.name else opt.name
    return f"{head} [{opt.unit}]" if opt.unit else head


def hint(opt: Option) -> str:
    """What the option sets and its valid values (the control's tooltip)."""
    text = opt.help.replace("`", "")
    if opt.kind != "bool":
        text += f"; valid: {opt.range_text()}"
    return text


def _field(opt: Option) -> Any:
    if opt.kind in ("choice", "bool"):
        names = ("true", "false") if opt.kind == "bool" else opt.valid_choices()
        return dcc.Dropdown(
            id=option_id(opt.name),
            options=[{"label": n, "value": n} for n in names],
            clearable=opt.name != "preset",
            placeholder="not set",
            className="opt-menu",
        )
    return dcc.Input(
        id=option_id(opt.name),
        type="text",
        debounce=True,
        placeholder="not set",
        className="opt-text",
        spellCheck=False,
        autoComplete="off",
    )


def _slider(opt: Option) -> Any:
    r = SLIDERS[opt.name]
    return dcc.Slider(
        id=slider_id(opt.name),
        min=r.low,
        max=r.high,
        step=r.step,
        marks=None,
        updatemode="mouseup",
        allow_direct_input=False,  # the text box above takes typed values
        className="opt-slider",
    )


def control(opt: Option) -> html.Div:
    """The labelled control of one option (with its slider, if it has one)."""
    # The label is the box's own text, not a component: every component of the page is
    # re-checked by Dash's renderer on each of the dozens of updates of its store that a
    # change makes, and the labels were a quarter of the page's components.
    parts: list[Any] = [label_text(opt), _field(opt)]
    if opt.name in SLIDERS:
        parts.append(_slider(opt))
    return html.Div(parts, className="opt", title=hint(opt), id=f"control-{opt.name}")


def page_order() -> list[str]:
    """The options in the order of their controls on the page (by group)."""
    return [o.name for group in GROUPS for o in OPTIONS if o.group == group]


def controls_panel() -> html.Div:
    """Every option's control, in groups."""
    groups = []
    for group, title in GROUPS.items():
        members = [control(o) for o in OPTIONS if o.group == group]
        if group == "terrain":
            members.insert(0, terrain_menu())
        if members:
            groups.append(
                html.Details(
                    [html.Summary(title), *members],
                    open=group in OPEN_GROUPS,
                    className="opt-group",
                )
            )
    return html.Div(groups, className="controls")


def slider_value(name: str, text: str | None) -> float | None:
    """Where a slider stands for an option's text (clipped to its range); None when the
    text is no number."""
    r = SLIDERS[name]
    try:
        x = float(text) if text is not None else None
    except ValueError:
        return None
    if x is None or x != x:
        return None
    return min(max(x, r.low), r.high)


def slider_text(name: str, value: float) -> str:
    """The option's text for a slider position (rounded to the slider's step)."""
    step = SLIDERS[name].step
    if OPTION_BY_NAME[name].kind == "int":
        return str(round(value))
    digits = max(0, -int(f"{step:e}".split("e")[1]))
    return f"{round(value, digits + 1):g}"
