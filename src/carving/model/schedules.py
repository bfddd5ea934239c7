"""Angulation that varies through the turn: a quantity of the balance law as a function of β.

The paper's balance laws hold the angulation ratio η (eq. ang-1) and the angulation
offset A (eq. ang-2) constant through a turn, and name angulation that varies through
the phases of the turn as an extension.  A *schedule* makes either a function of the
traverse angle β:

* :class:`PhaseSchedule`: one value in the Upper-C and another in the Lower-C, split
  where the skis cross the fall line.  The Upper-C is where ``cos β > 0`` (β in
  [0°, 90°] ∪ (270°, 360°): the gravity term ``b = −cos β tan α`` of eq. turn-phi is
  negative), the Lower-C where ``cos β < 0`` (β in (90°, 270°]); only a single turn of
  more than 180° (the 360° turn of sec. "The effect of angulation") reaches β > 270°;
* :class:`TableSchedule`: piecewise linear in β between knots ``(β_i, value_i)`` (β in
  degrees, in [0, 360]), held constant before the first knot and after the last.

Both are read over one revolution, β modulo 360° (a law at β and β + 360° is the same).
On a breakpoint where the law jumps (90° and 270° per phase) the value is the one of the
part that ends there: the law the skier comes from, with which a turn that ends there
(e.g. for want of balance under the next law) is reported.
A number is the constant law.  The text form, which every front end accepts, is::

    1.3                      a number: constant
    upper=1.0,lower=1.5      per phase
    0:1,90:1.4,180:1         a table: β [deg] : value, β increasing

:class:`carving.model.balance.BalanceLaw` checks the values against the law's ranges;
:mod:`carving.core.schedule` evaluates them in the compiled core.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from carving.model.errors import ParameterError, as_real

#: Most knots a table may have (a law through a turn needs a handful; the bound keeps
#: the work of every evaluation and the parameter vector small).
MAX_KNOTS = 64

#: Where the Upper-C ends and the Lower-C begins, and where the Upper-C starts again [deg].
FALL_LINE_DEG = 90.0
UPHILL_DEG = 270.0

#: A linear piece: (β_start, β_end [deg], value at start, value at end).
Piece = tuple[float, float, float, float]


def _number_text(x: float) -> str:
    """``x`` as text that reads back to the same float (``repr``), without a needless
    ``.0`` on whole numbers of β."""
    return repr(float(x))


@dataclass(frozen=True)
class PhaseSchedule:
    """One value in the Upper-C (``cos β > 0``) and another in the Lower-C.

    Parameters
    ----------
    upper : float
        The value for β in [0°, 90°] and (270°, 360°) [-].
    lower : float
        The value for β in (90°, 270°] [-].
    """

    upper: float
    lower: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "upper", as_real("upper", self.upper))
        object.__setattr__(self, "lower", as_real("lower", self.lower))

    @property
    def values(self) -> tuple[float, ...]:
        """The values, Upper-C first."""
        return (self.upper, self.lower)

    def value_at(self, beta_deg: float) -> float:
        """The value at traverse angle β [deg] (β modulo 360°)."""
        b = float(beta_deg) % 360.0
        return self.lower if FALL_LINE_DEG < b <= UPHILL_DEG else self.upper

    def pieces(self) -> list[Piece]:
        """Linear pieces covering [0°, 360°]."""
        u, lo = self.upper, self.lower
        return [
            (0.0, FALL_LINE_DEG, u, u),
            (FALL_LINE_DEG, UPHILL_DEG, lo, lo),
            (UPHILL_DEG, 360.0, u, u),
        ]

    def mapped(self, f: Callable[[float], float]) -> PhaseSchedule:
        """The schedule of ``f(value)`` (e.g. Θ(0) in degrees to A = tan Θ(0))."""
        return PhaseSchedule(f(self.upper), f(self.lower))

    def text(self) -> str:
        """The text form, ``upper=U,lower=L``, that :func:`parse_schedule` reads back."""
        return f"upper={_number_text(self.upper)},lower={_number_text(self.lower)}"

    def describe(self) -> str:
        """In words, e.g. ``1 (Upper-C), 1.5 (Lower-C)``."""
        return f"{self.upper:.4g} (Upper-C), {self.lower:.4g} (Lower-C)"

    def as_dict(self) -> dict[str, Any]:
        """For files."""
        return {"kind": "phases", "upper": self.upper, "lower": self.lower}

    def __str__(self) -> str:
        return self.text()


@dataclass(frozen=True)
class TableSchedule:
    """A value piecewise linear in β between knots, constant beyond the first and last.

    Parameters
    ----------
    betas_deg : tuple of float
        β of the knots [deg], strictly increasing, in [0, 360]; 1 to :data:`MAX_KNOTS`.
    values : tuple of float
        The value at each knot [-].
    """

    betas_deg: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        betas = tuple(as_real("schedule", b) for b in self.betas_deg)
        values = tuple(as_real("schedule", v) for v in self.values)
        if len(betas) != len(values):
            raise ParameterError(
                "schedule", f"needs one value per knot, got {len(betas)} β and {len(values)}"
            )
        if not 1 <= len(betas) <= MAX_KNOTS:
            raise ParameterError("schedule", f"must have 1 to {MAX_KNOTS} knots, got {len(betas)}")
        for i, b in enumerate(betas):
            if not 0.0 <= b <= 360.0:
                raise ParameterError(
                    "schedule", f"knot {i + 1}: beta must be in [0, 360] [deg], got {b:g}"
                )
            if i and not b > betas[i - 1]:
                raise ParameterError(
                    "schedule",
                    f"knot {i + 1}: beta must increase from knot to knot, got {betas[i - 1]:g} "
                    f"then {b:g} [deg]",
                )
        object.__setattr__(self, "betas_deg", betas)
        object.__setattr__(self, "values", values)

    def value_at(self, beta_deg: float) -> float:
        """The value at traverse angle β [deg] (β modulo 360°; linear between knots)."""
        b = float(beta_deg) % 360.0
        return float(np.interp(b, self.betas_deg, self.values))

    def pieces(self) -> list[Piece]:
        """Linear pieces covering [0°, 360°]."""
        b, v = self.betas_deg, self.values
        out: list[Piece] = []
        if b[0] > 0.0:
            out.append((0.0, b[0], v[0], v[0]))
        out += [(b[i], b[i + 1], v[i], v[i + 1]) for i in range(len(b) - 1)]
        if b[-1] < 360.0:
            out.append((b[-1], 360.0, v[-1], v[-1]))
        return out

    def mapped(self, f: Callable[[float], float]) -> TableSchedule:
        """The schedule of ``f(value)``, on the same knots."""
        return TableSchedule(self.betas_deg, tuple(f(x) for x in self.values))

    def text(self) -> str:
        """The text form, ``B1:V1,B2:V2,...``, that :func:`parse_schedule` reads back."""
        return ",".join(
            f"{_number_text(b)}:{_number_text(v)}"
            for b, v in zip(self.betas_deg, self.values, strict=True)
        )

    def describe(self) -> str:
        """In words, e.g. ``1 at 0°, 1.4 at 90°, 1 at 180°``."""
        return ", ".join(
            f"{v:.4g} at {b:g}°" for b, v in zip(self.betas_deg, self.values, strict=True)
        )

    def as_dict(self) -> dict[str, Any]:
        """For files."""
        return {"kind": "table", "beta_deg": list(self.betas_deg), "values": list(self.values)}

    def __str__(self) -> str:
        return self.text()


Schedule = PhaseSchedule | TableSchedule

#: The forms of a value, for messages.
SYNTAX = "a number, upper=X,lower=Y (per phase) or BETA:X,BETA:X,... (a table, beta in deg)"


def is_schedule_text(text: str) -> bool:
    """Whether ``text`` is meant as a schedule rather than a number."""
    return any(c in text for c in "=:,")


def parse_schedule(name: str, text: str) -> Schedule:
    """The schedule written ``text`` (see the module docstring); a :class:`ParameterError`
    naming ``name`` otherwise."""
    parts = [part.strip() for part in str(text).split(",")]
    if "=" in str(text):
        return _parse_phases(name, text, parts)
    knots = []
    for part in parts:
        beta, sep, value = part.partition(":")
        if not sep:
            raise ParameterError(name, f"must be {SYNTAX}; knot {part!r} has no ':'")
        knots.append((_number(name, beta, part), _number(name, value, part)))
    if len(knots) > MAX_KNOTS:
        raise ParameterError(name, f"must have 1 to {MAX_KNOTS} knots, got {len(knots)}")
    try:
        return TableSchedule(tuple(b for b, _ in knots), tuple(v for _, v in knots))
    except ParameterError as err:
        raise ParameterError(name, err.requirement) from None


def _parse_phases(name: str, text: str, parts: list[str]) -> PhaseSchedule:
    given: dict[str, float] = {}
    for part in parts:
        key, sep, value = part.partition("=")
        key = key.strip().lower()
        if not sep or key not in ("upper", "lower"):
            raise ParameterError(
                name, f"per phase must be upper=X,lower=Y, got {str(text)!r} ({part!r})"
            )
        if key in given:
            raise ParameterError(name, f"per phase gives {key} twice in {str(text)!r}")
        given[key] = _number(name, value, part)
    missing = [k for k in ("upper", "lower") if k not in given]
    if missing:
        raise ParameterError(name, f"per phase needs both upper= and lower=, got {str(text)!r}")
    return PhaseSchedule(given["upper"], given["lower"])


def _number(name: str, text: str, part: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ParameterError(name, f"must be {SYNTAX}; {part!r} is not a number") from None
    if not math.isfinite(x):
        raise ParameterError(name, f"must be finite; got {part!r}")
    return x


def check_schedule(
    name: str, schedule: object, low: float, high: float, unit: str = ""
) -> Schedule:
    """``schedule`` if it is a schedule whose every value lies in [low, high]; a
    :class:`ParameterError` naming ``name`` otherwise."""
    if not isinstance(schedule, (PhaseSchedule, TableSchedule)):
        raise ParameterError(name, f"must be a schedule, got {type(schedule).__name__}")
    u = f" [{unit}]" if unit else ""
    for x in schedule.values:
        if not low <= x <= high:
            raise ParameterError(
                name, f"schedule values must be in [{low:g}, {high:g}]{u}, got {x:.6g}"
            )
    return schedule
