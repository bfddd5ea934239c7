"""The run specification: a preset and the named options that change it.

A :class:`RunSpec` holds a preset (one of the paper's runs or a skier+ski set) and the
options given on top of it, each converted with its option's type and checked against
its range (the table is :data:`carving.model.spec_options.OPTIONS`).  It is built from
a mapping (a Python dict, a TOML table), from URL query parameters or from
``NAME=VALUE`` pairs, and converts back to any of them.  Turning it into a
:class:`carving.RunSetup` needs the snow and ski-bending limits of the analysis layer:
see :func:`carving.analysis.spec_build.build_run`.
"""

from __future__ import annotations

import math
import urllib.parse
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from carving.model.errors import ParameterError
from carving.model.schedules import PhaseSchedule, TableSchedule
from carving.model.spec_options import (
    ALTERNATIVES,
    DEFAULT_PRESET,
    OPTION_BY_NAME,
    OPTIONS,
    REQUIRES,
    SNOW_NAMES,
    Option,
    OptionError,
    UnknownOptionError,
)

__all__ = [
    "DEFAULT_PRESET",
    "OPTIONS",
    "OPTION_BY_NAME",
    "SNOW_NAMES",
    "Option",
    "OptionError",
    "RunSpec",
    "UnknownOptionError",
]


@dataclass(frozen=True)
class RunSpec:
    """A run: a preset and the options that change it.

    Parameters
    ----------
    preset : str or None
        A run of the paper or a skier+ski set (see ``carving presets``); None:
        :data:`DEFAULT_PRESET`.  Stored by its canonical name.
    values : mapping or sequence of (name, value) pairs
        The options given on top of the preset (not ``preset``).  Each is converted
        with its option's type and checked against its range; they are kept in the
        order of :data:`OPTIONS`, so equal specifications compare equal.

    partial : bool
        True for a part of a run's options, such as the fixed options of a study whose
        points add the varied ones: an option that needs another one (``stance_width``
        needs ``inside_load``) is then not refused for its absence; the complete
        specifications built from it (:meth:`updated`) are checked in full.

    Raises
    ------
    OptionError
        For an unknown option, a bad value, or options that cannot go together.
    """

    preset: str | None = None
    values: tuple[tuple[str, Any], ...] = ()
    partial: bool = field(default=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        preset = DEFAULT_PRESET if self.preset is None else self.preset
        object.__setattr__(self, "preset", OPTION_BY_NAME["preset"].parse(preset))
        pairs = self.values.items() if isinstance(self.values, Mapping) else self.values
        given: dict[str, Any] = {}
        for name, value in pairs:
            opt = _known(name)
            if name in given:
                raise OptionError(name, "is given more than once")
            given[name] = opt.parse(value)
        ordered = tuple((o.name, given[o.name]) for o in OPTIONS if o.name in given)
        object.__setattr__(self, "values", ordered)
        _check_combinations(dict(ordered), self.partial)

    # --- construction -----------------------------------------------------------------------
    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, partial: bool = False) -> RunSpec:
        """A specification from ``{name: value}``, e.g. a dict or a TOML table.

        ``preset`` is the base; every other key is an option.  Values may be strings
        (converted with the option's type); None means "not given".  ``partial``: see
        :class:`RunSpec`.
        """
        if not isinstance(mapping, Mapping):
            raise ParameterError(
                "spec", f"must be a table of options, got {type(mapping).__name__}"
            )
        items = {str(k): v for k, v in mapping.items() if v is not None}
        preset = items.pop("preset", None)
        return cls(preset, tuple(items.items()), partial)

    @classmethod
    def from_query(cls, query: str) -> RunSpec:
        """A specification from URL query parameters (``slope=12&turns=3``; a leading
        ``?`` is allowed)."""
        pairs = urllib.parse.parse_qsl(query.lstrip("?"), keep_blank_values=True)
        return cls.from_pairs(pairs)

    @classmethod
    def from_assignments(cls, assignments: Iterable[str], *, partial: bool = False) -> RunSpec:
        """A specification from ``NAME=VALUE`` strings (as ``--set`` would give);
        ``partial``: see :class:`RunSpec`."""
        pairs = []
        for text in assignments:
            name, sep, value = str(text).partition("=")
            if not sep or not name.strip():
                raise ParameterError("set", f"must be NAME=VALUE, got {text!r}")
            pairs.append((name.strip(), value))
        return cls.from_pairs(pairs, partial=partial)

    @classmethod
    def from_pairs(cls, pairs: Iterable[tuple[str, Any]], *, partial: bool = False) -> RunSpec:
        """A specification from (name, value) pairs; a name may appear once."""
        seen: dict[str, Any] = {}
        for name, value in pairs:
            if name in seen:
                _known(name)
                raise OptionError(name, "is given more than once")
            seen[name] = value
        return cls.from_mapping(seen, partial=partial)

    # --- conversion -------------------------------------------------------------------------
    def to_mapping(self) -> dict[str, Any]:
        """``{"preset": ..., option: value, ...}``: the preset and the options given, as
        plain data (a schedule as its text form, e.g. ``"upper=1.0,lower=1.5"``, which
        :meth:`from_mapping` reads back)."""
        plain = {k: v.text() if isinstance(v, (PhaseSchedule, TableSchedule)) else v
                 for k, v in self.values}  # fmt: skip
        return {"preset": self.preset, **plain}

    def to_query(self) -> str:
        """URL query parameters that :meth:`from_query` turns back into this specification."""
        text = {k: OPTION_BY_NAME[k].format(v) for k, v in self.to_mapping().items()}
        return urllib.parse.urlencode(text)

    def to_assignments(self) -> list[str]:
        """``NAME=VALUE`` strings that :meth:`from_assignments` turns back into this."""
        return [f"{k}={OPTION_BY_NAME[k].format(v)}" for k, v in self.to_mapping().items()]

    # --- access -----------------------------------------------------------------------------
    def __contains__(self, name: object) -> bool:
        return any(k == name for k, _ in self.values)

    def get(self, name: str, default: Any = None) -> Any:
        """The value given for option ``name``, or ``default``."""
        for k, v in self.values:
            if k == name:
                return v
        return default

    @property
    def given(self) -> tuple[str, ...]:
        """Names of the options given (in table order)."""
        return tuple(k for k, _ in self.values)

    def updated(self, changes: Mapping[str, Any]) -> RunSpec:
        """This specification with ``changes`` (a mapping; ``preset`` allowed) on top: a
        changed option replaces the old value and drops its alternatives (a new ``v0_kmh``
        drops ``v0``)."""
        changes = {str(k): v for k, v in changes.items() if v is not None}
        preset = changes.pop("preset", self.preset)
        return RunSpec(preset, (*self._kept_with(changes), *changes.items()))

    def _kept_with(self, changed: Iterable[str]) -> list[tuple[str, Any]]:
        """The options :meth:`updated` keeps when ``changed`` are given anew: all but
        those and their alternatives."""
        dropped = set(changed)
        for first, second in ALTERNATIVES:
            if dropped & set(first):
                dropped |= set(second)
            if dropped & set(second):
                dropped |= set(first)
        return [(k, v) for k, v in self.values if k not in dropped]

    def updater(self, names: Sequence[str]) -> Callable[[Sequence[Any]], RunSpec]:
        """A function of the values of the options ``names`` that gives
        ``self.updated(dict(zip(names, values)))``: the same specification, checked the
        same way, built faster for the many points of a study.

        Each distinct value of each option is parsed once, the options given here are
        parsed once, and the combination of options is checked once per set of options
        that are on; any value that fails (or is None, or a preset) takes
        :meth:`updated` itself, so the errors are its own.
        """
        return _Updater(self, tuple(names))

    def without(self, name: str) -> RunSpec:
        """This specification without option ``name`` (the preset's value applies)."""
        return RunSpec(self.preset, tuple((k, v) for k, v in self.values if k != name))


class _Updater:
    """:meth:`RunSpec.updater`: ``updated`` for a fixed set of changed options."""

    def __init__(self, spec: RunSpec, names: tuple[str, ...]) -> None:
        self._spec, self._names = spec, names
        self._fast = _simple(names)
        self._kept: tuple[tuple[str, Any], ...] = ()
        if self._fast:
            # What ``updated`` keeps of ``spec``, parsed as it parses them at every call.
            try:
                self._kept = tuple((k, _known(k).parse(v)) for k, v in spec._kept_with(names))
            except ParameterError:
                self._fast = False
        order = {o.name: i for i, o in enumerate(OPTIONS)}
        every = [k for k, _v in self._kept] + list(names) if self._fast else []
        #: Positions of the kept and the changed values in the table's order.
        self._order = sorted(range(len(every)), key=lambda i: order[every[i]])
        self._every = tuple(every)
        self._parsed: list[dict[tuple[str, str], Any]] = [{} for _ in names]
        self._checked: set[tuple[bool, ...]] = set()

    def __call__(self, values: Sequence[Any]) -> RunSpec:
        """The specification with ``values`` of the options ``names``."""
        if not self._fast:
            return self._one_by_one(values)
        parsed = []
        for name, memo, value in zip(self._names, self._parsed, values, strict=True):
            key = _memo_key(value)
            if key not in memo:
                try:
                    memo[key] = _known(name).parse(value) if value is not None else None
                except ParameterError:
                    return self._one_by_one(values)
            if memo[key] is None:
                return self._one_by_one(values)
            parsed.append(memo[key])
        every = [v for _k, v in self._kept] + parsed
        ordered = tuple((self._every[i], every[i]) for i in self._order)
        on = tuple(v is not False for _k, v in ordered)
        if on not in self._checked:
            _check_combinations(dict(ordered))  # raises as RunSpec's own check
            self._checked.add(on)
        out = object.__new__(RunSpec)
        object.__setattr__(out, "preset", self._spec.preset)
        object.__setattr__(out, "values", ordered)
        object.__setattr__(out, "partial", False)
        return out

    def _one_by_one(self, values: Sequence[Any]) -> RunSpec:
        """:meth:`RunSpec.updated` itself (its checks and its errors)."""
        return self._spec.updated(dict(zip(self._names, values, strict=True)))


def _memo_key(value: Any) -> tuple[Any, ...]:
    """The key of a value among those :class:`_Updater` parsed: values with the same key
    parse alike.  A float is its own key with the sign of a zero (-0.0 == 0.0 but it
    parses to another value): equal keys are the same double (or the same object, a
    NaN), without the repr of every point's value.  Anything else: its type and repr."""
    if type(value) is float:
        return (value, math.copysign(1.0, value))
    return (type(value).__name__, repr(value))


def _simple(names: Sequence[str]) -> bool:
    """True for changed options :class:`_Updater` builds itself: known, once each, no preset."""
    return len(set(names)) == len(names) and all(
        isinstance(n, str) and n in OPTION_BY_NAME and n != "preset" for n in names
    )


def _known(name: object) -> Option:
    if not isinstance(name, str) or name not in OPTION_BY_NAME or name == "preset":
        raise UnknownOptionError(str(name))
    return OPTION_BY_NAME[name]


def _check_combinations(given: Mapping[str, Any], partial: bool = False) -> None:
    """Raise for options that exclude each other or (unless ``partial``) lack the one
    they need."""
    on = {k for k, v in given.items() if v is not False}  # ski_bending = false is "not given"
    for first, second in ALTERNATIVES:
        a = [n for n in first if n in on]
        b = [n for n in second if n in on]
        if a and b:
            raise OptionError(a[0], f"cannot be combined with {'/'.join(b)}", b)
    for name, needs in () if partial else REQUIRES:
        if name in on and needs not in on:
            raise OptionError(needs, f"is needed with {name}", (name,))
