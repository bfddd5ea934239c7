"""The state of the page and its URL: the query is a run specification, the hash holds pins.

The whole state of the explorer lives in its URL, so that a view can be bookmarked,
shared and reloaded exactly:

- the query (``?preset=GS&slope=12``) is a :class:`~carving.model.spec.RunSpec` query,
  the same names and values as ``carving run --slope 12 --preset GS``;
- the hash (``#pin=preset%3DSL&pin=...``) holds the pinned runs, each a query of its own.

A state that is not a valid run (a typo, a value out of range, a start below the lower
speed limit) is kept as typed, so that its URL reproduces the same message; the message
names the option and its valid range in plain words.
"""

from __future__ import annotations

import urllib.parse
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, NamedTuple

from carving.analysis.spec_build import BuiltRun, build_run, preset_values
from carving.model.errors import ParameterError
from carving.model.spec import RunSpec
from carving.model.spec_options import (
    ALTERNATIVES,
    DEFAULT_PRESET,
    OPTION_BY_NAME,
    OPTIONS,
)
from carving.model.terrain import SHAPES, is_shape
from carving.web.messages import plain_message
from carving.web.runs import check_size

#: Longest query or hash the page reads [characters]: far above any real state (all
#: options given take about 600), small enough that a pasted blob is refused quickly.
MAX_URL_CHARS = 4096
#: Longest value (and option name) the page reads [characters].
MAX_VALUE_CHARS = 100
#: Most runs pinned for comparison.
MAX_PINS = 3

Pairs = tuple[tuple[str, str], ...]


class PageState(NamedTuple):
    """A state of the page: the query as given and the run it describes, or why none.

    Attributes
    ----------
    pairs : tuple of (str, str)
        The query's (name, value) pairs, as typed.
    built : BuiltRun or None
        The run, when the pairs describe a valid one.
    error : str or None
        Why they do not, in plain words (one line, naming the option).
    """

    pairs: Pairs
    built: BuiltRun | None
    error: str | None

    @property
    def query(self) -> str:
        """The URL query of this state (``?...``, or empty for the default run): the
        shortest specification of a valid run, else the pairs as typed."""
        if self.built is not None:
            text = self.built.spec.to_query()
            return "" if text == f"preset={DEFAULT_PRESET}" else "?" + text
        return "?" + urllib.parse.urlencode(self.pairs) if self.pairs else ""


def query_pairs(search: str | None) -> Pairs:
    """The (name, value) pairs of a URL query (a leading ``?`` allowed).

    Raises
    ------
    ParameterError
        For a query longer than :data:`MAX_URL_CHARS`.
    """
    text = (search or "").lstrip("?")
    if len(text) > MAX_URL_CHARS:
        raise ParameterError(
            "the address", f"is {len(text)} characters long; at most {MAX_URL_CHARS} are read"
        )
    return tuple(urllib.parse.parse_qsl(text, keep_blank_values=True))


def _check_lengths(pairs: Pairs) -> None:
    for name, value in pairs:
        if len(name) > MAX_VALUE_CHARS:
            raise ParameterError(
                "an option name",
                f"has at most {MAX_VALUE_CHARS} characters, got one of {len(name)} "
                f"starting {name[:20]!r}",
            )
        if len(value) > MAX_VALUE_CHARS:
            raise ParameterError(
                name,
                f"has at most {MAX_VALUE_CHARS} characters, got {len(value)} "
                f"starting {value[:20]!r}",
            )


def _check_terrain(pairs: Pairs) -> None:
    """The page takes terrain shapes only: the server reads no file named in an address."""
    for name, value in pairs:
        if name == "terrain" and value.strip() and not is_shape(value):
            raise ParameterError(
                "terrain",
                f"on this page is a shape, one of {', '.join(SHAPES)} (e.g. "
                f"knoll:height=1.5,length=10,at=40), got {value[:40]!r}; a file's profile is "
                "for carving run",
            )


def resolve(pairs: Iterable[tuple[str, str]]) -> PageState:
    """The run that ``pairs`` describe, or the plain-words reason there is none."""
    pairs = tuple((str(k), str(v)) for k, v in pairs)
    try:
        _check_lengths(pairs)
        _check_terrain(pairs)
        built = build_run(RunSpec.from_pairs(pairs))
        check_size(built)
        return PageState(pairs, built, None)
    except ParameterError as err:
        return PageState(pairs, None, plain_message(err))


def resolve_search(search: str | None) -> PageState:
    """:func:`resolve` of a URL query; an over-long query is a state with its message."""
    try:
        pairs = query_pairs(search)
    except ParameterError as err:
        return PageState((), None, plain_message(err))
    return resolve(pairs)


def alternatives_of(name: str) -> set[str]:
    """The options that ``name`` replaces when given (``v0`` for ``v0_kmh``)."""
    out: set[str] = set()
    for first, second in ALTERNATIVES:
        if name in first:
            out |= set(second)
        if name in second:
            out |= set(first)
    return out


def changed(pairs: Pairs, name: str, value: str | None) -> Pairs:
    """``pairs`` with option ``name`` set to ``value`` (None or blank: removed, so that the
    preset's value applies); its alternatives go (as in :meth:`RunSpec.updated`)."""
    drop = {name} | alternatives_of(name)
    kept = tuple((k, v) for k, v in pairs if k not in drop)
    if value is None or not str(value).strip():
        return kept
    return (*kept, (name, str(value).strip()))


def reset(pairs: Pairs) -> Pairs:
    """Only the preset of ``pairs``: every option back to the preset's value."""
    return tuple((k, v) for k, v in pairs if k == "preset")


# --- what the controls show -------------------------------------------------------------------


def _text(value: Any) -> str | None:
    """A value as a control shows it: six significant digits, booleans as words."""
    if value is None:
        return None
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def shown_values(state: PageState) -> dict[str, str | None]:
    """The text each control shows for ``state``: the values the run uses (derived ones
    too, e.g. ``K`` from ``sidecut_radius``), the given ones exactly as typed."""
    given = dict(state.pairs)
    if state.built is None:
        preset = given.get("preset", DEFAULT_PRESET)
        try:
            base = preset_values(preset)
        except ParameterError:
            base = preset_values(DEFAULT_PRESET)
        shown = {o.name: _text(base.get(o.name)) for o in OPTIONS}
        shown["preset"] = preset
        for opt_name in given:
            for other in alternatives_of(opt_name):
                shown[other] = None
    else:
        shown = {k: _text(v) for k, v in used_values(state.built).items()}
    for name, value in given.items():
        if name in OPTION_BY_NAME:
            shown[name] = value
    for opt in OPTIONS:  # a menu cannot show a name it does not offer (the message says it)
        if opt.kind == "choice" and shown.get(opt.name) not in (None, *opt.valid_choices()):
            shown[opt.name] = None
    return shown


def used_values(built: BuiltRun) -> dict[str, Any]:
    """The value of every option in the run ``built`` (None: not set)."""
    st, spec = built.setup, built.spec
    p, skier, law, lim = st.parameters, st.skier, st.balance, st.limits
    sc = skier.scales(p.slope_deg) if skier is not None else None
    values: dict[str, Any] = {o.name: spec.get(o.name) for o in OPTIONS}
    values.update(
        preset=spec.preset,
        slope=p.slope_deg,
        mu=p.friction,
        K=p.sidecut_parameter,
        v0=st.initial_speed,
        v0_kmh=None if sc is None else st.initial_speed * sc.carving_speed_kmh,
        beta0=st.initial_traverse_deg,
        beta_end=st.turn_end_deg,
        turns=st.turns,
        steering=st.transition.steering_deg,
        eta=law.eta if law.eta_schedule is None else spec.get("eta"),
        angulation_offset=law.offset_deg
        if law.offset_schedule is None
        else spec.get("angulation_offset"),
        root=st.root_policy.value,
        max_inclination=lim.max_inclination_deg,
        max_g=lim.max_g_force,
        min_radius=None if spec.get("ski_bending") else lim.min_radius,
        ski_bending=bool(spec.get("ski_bending", False)),
        rtol=built.solver.rtol,
        samples=built.solver.samples_per_turn,
    )
    if skier is not None:
        values.update(
            sidecut_radius=skier.sidecut_radius,
            drag_length=skier.drag_length,
            mass=skier.mass,
            g=skier.gravity,
            ski_length=skier.ski_length,
        )
    return values


# --- pins -------------------------------------------------------------------------------------


def pins_from_hash(hash_text: str | None) -> list[str]:
    """The pinned runs' queries in a URL hash (``#pin=...&pin=...``), at most
    :data:`MAX_PINS`; anything else in the hash is ignored."""
    text = (hash_text or "").lstrip("#")
    if len(text) > MAX_URL_CHARS:
        return []
    pairs = urllib.parse.parse_qsl(text, keep_blank_values=True)
    return [v for k, v in pairs if k == "pin"][:MAX_PINS]


def hash_of(pins: Sequence[str]) -> str:
    """The URL hash holding ``pins`` (empty without pins)."""
    if not pins:
        return ""
    return "#" + urllib.parse.urlencode([("pin", q) for q in pins[:MAX_PINS]])


def mapping_text(mapping: Mapping[str, Any]) -> str:
    """``name=value`` pairs of a specification, comma-separated (for labels)."""
    return ", ".join(f"{k}={OPTION_BY_NAME[k].format(v)}" for k, v in mapping.items())
