"""Errors raised for bad input: ``ValueError`` subclasses with one-line messages."""

from __future__ import annotations

import math
from collections.abc import Iterable


class ParameterError(ValueError):
    """A parameter is outside its valid range.

    Attributes
    ----------
    parameter : str
        The name of the parameter in the Python API (the command line
        substitutes its option name).
    requirement : str
        What is wrong and what is valid, e.g. ``"must be in (0, 90) [deg], got 95"``.
    mentions : tuple of str
        Other parameters (or API functions) named in ``requirement`` as words, which a
        front end may rename as it renames ``parameter`` (the command line: to its flags).
    """

    def __init__(self, parameter: str, requirement: str, mentions: Iterable[str] = ()) -> None:
        self.parameter = parameter
        self.requirement = requirement
        self.mentions = tuple(mentions)
        super().__init__(f"{parameter} {requirement}")


class InitialStateError(ParameterError):
    """The initial state of a run admits no carving balance under the chosen policy."""


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value) if isinstance(value, str) else str(value)


def as_real(name: str, value: object) -> float:
    """``value`` as a finite float, or a ParameterError naming ``name``."""
    if isinstance(value, bool):
        raise ParameterError(name, f"must be a number, got {value!r}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, f"must be a number, got {_fmt(value)}") from None
    if not math.isfinite(x):
        raise ParameterError(name, f"must be finite, got {_fmt(value)}")
    return x


def check_range(
    name: str,
    value: object,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Validate a finite number against an interval; return it as a float.

    The message names the parameter, the valid interval in the usual bracket
    notation, the unit and the value given, e.g.
    ``slope_deg must be in (0, 90) [deg], got 95`` or, for NaN,
    ``friction must be a finite number >= 0, got nan``.
    """
    if type(value) is float and math.isfinite(value):
        # The common case first: a valid float needs no message built (this check runs
        # for every parameter of every run, also inside optimisers and sweeps).
        above = low is None or (value > low if low_open else value >= low)
        if above and (high is None or (value < high if high_open else value <= high)):
            return value
    elif type(value) is int and -(2**53) <= value <= 2**53:  # a whole number, exactly a float
        x = float(value)
        above = low is None or (x > low if low_open else x >= low)
        if above and (high is None or (x < high if high_open else x <= high)):
            return x
    u = f" [{unit}]" if unit else ""
    if low is not None and high is not None:
        left, right = ("(" if low_open else "["), (")" if high_open else "]")
        interval = f"in {left}{_fmt(low)}, {_fmt(high)}{right}"
    elif low is not None:
        interval = f"> {_fmt(low)}" if low_open else f">= {_fmt(low)}"
    elif high is not None:
        interval = f"< {_fmt(high)}" if high_open else f"<= {_fmt(high)}"
    else:
        interval = ""
    number = f"a number {interval}".rstrip() + u
    if isinstance(value, bool):
        raise ParameterError(name, f"must be {number}, got {value!r}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, f"must be {number}, got {_fmt(value)}") from None
    if not math.isfinite(x):
        finite = number.replace("a number", "a finite number", 1)
        raise ParameterError(name, f"must be {finite}, got {_fmt(x)}")
    ok = True
    if low is not None:
        ok = ok and (x > low if low_open else x >= low)
    if high is not None:
        ok = ok and (x < high if high_open else x <= high)
    if ok:
        return x
    raise ParameterError(name, f"must be {interval}{u}, got {_fmt(x)}")


def check_whole(name: str, value: object, low: int, high: int) -> int:
    """Validate a whole number in [low, high]; return it as an int (no silent rounding)."""
    if type(value) is int and low <= value <= high:
        return value  # what the checks below return for it (a run's turns, samples, ...)
    x = check_range(name, value, low, high)
    if x != int(x):
        raise ParameterError(name, f"must be a whole number in [{low}, {high}], got {_fmt(x)}")
    return int(x)


def check_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Validate a name against a set of choices (case-insensitive); return the canonical one."""
    options = list(choices)
    for c in options:
        if str(value).lower() == c.lower():
            return c
    raise ParameterError(name, f"must be one of {', '.join(options)}, got {value!r}")


class ResourceError(ParameterError):
    """A request needs more memory or disk than the machine has.

    Attributes
    ----------
    parameter : str
        The first parameter to change (e.g. ``"samples_per_turn"``).
    parameters : tuple of str
        Every parameter whose reduction helps, in the API's names.
    need : str
        What the request needs, e.g. ``"about 720 GiB of memory"``.
    have : str
        What there is, e.g. ``"5.9 GiB available"``.
    """

    def __init__(self, parameters: tuple[str, ...], need: str, have: str) -> None:
        self.parameters = parameters
        self.need = need
        self.have = have
        super().__init__(parameters[0], self._text(parameters))

    def _text(self, names: Iterable[str]) -> str:
        return f"asks for {self.need}, more than the {self.have}: lower {' or '.join(names)}"

    def cli_message(self, options: dict[str, str] | None = None) -> str:
        """The message with the parameters named by their command-line options."""
        from_api = options or {}
        names = [from_api.get(n, n) for n in self.parameters]
        return f"{names[0]} {self._text(names)}"
