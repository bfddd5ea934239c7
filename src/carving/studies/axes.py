"""The swept parameters of a study: axes (``--vary``), their product (a grid) or a sample.

An axis is one option of the run specification (:data:`carving.model.spec_options.OPTIONS`:
``slope``, ``mu``, ``K``, ``sidecut_radius``, ``drag_length``, ``v0``, ``beta0``,
``beta_end``, ``steering``, ``eta``, ``angulation_offset``, ``inside_load``, ``root``,
...) with the values it takes, written ``NAME=start:stop:num`` (``num`` evenly spaced
values from ``start`` to ``stop``, both included) or ``NAME=v1,v2,...``.  Every value is
converted and checked by the option itself, so an axis holds only values a run accepts.

A :class:`Design` is the set of points a study computes: a :class:`Grid` (the product of
its axes, stored with one dimension per axis) or a :class:`Sample` (a list of points,
e.g. a Sobol sample, stored along one dimension ``point``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from carving.model.errors import ParameterError
from carving.model.schedules import PhaseSchedule, TableSchedule
from carving.model.spec_options import ALTERNATIVES, OPTION_BY_NAME, Option, UnknownOptionError

#: Options a study may not vary: the preset is the base of every point, and the number
#: of samples per turn or the tolerance are the solver's, not the model's.
NOT_VARIED = ("preset",)
#: Most values of one axis.
MAX_AXIS_VALUES = 100_000
#: Name of the dimension of a sample's points.
POINT_DIM = "point"


class StudyError(ParameterError):
    """Bad input of a study: a one-line message naming the option and what is valid."""


def option_of(name: str, what: str = "vary") -> Option:
    """The run option ``name`` a study varies (raises :class:`StudyError` otherwise)."""
    if name in NOT_VARIED:
        raise StudyError(what, f"cannot vary {name!r}: give it with --set")
    if name not in OPTION_BY_NAME:
        raise StudyError(what, str(UnknownOptionError(name)).replace("unknown option", "unknown "
                                                                       "parameter"))  # fmt: skip
    return OPTION_BY_NAME[name]


@dataclass(frozen=True)
class Axis:
    """One swept option and its values (each checked by the option).

    Attributes
    ----------
    name : str
        The option's name (``slope``, ``mu``, ...).
    values : tuple
        Its values, in order, without repeats.
    """

    name: str
    values: tuple[Any, ...]

    @property
    def option(self) -> Option:
        """The option of the run specification."""
        return OPTION_BY_NAME[self.name]

    @property
    def size(self) -> int:
        """Number of values."""
        return len(self.values)

    def array(self) -> np.ndarray:
        """The values as an array (floats, ints or strings)."""
        kind = self.option.kind
        if kind == "float":
            return np.array(self.values, dtype=np.float64)
        if kind == "int":
            return np.array(self.values, dtype=np.int64)
        if kind == "bool":
            return np.array(self.values, dtype=bool)
        return np.array(self.values, dtype=str)

    def text(self) -> list[Any]:
        """The values for a TOML file (floats exact)."""
        return list(self.values)


def parse_vary(text: str) -> Axis:
    """An axis from ``NAME=start:stop:num`` or ``NAME=v1,v2,...``.

    Raises
    ------
    StudyError
        For an unknown name, an empty or reversed range, a bad count, repeated values or
        a value outside the option's range.
    """
    name, sep, spec = str(text).partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise StudyError("vary", f"must be NAME=start:stop:num or NAME=v1,v2,..., got {text!r}")
    option = option_of(name)
    if ":" in spec:
        return Axis(name, _range_values(option, spec))
    return axis_of(name, [v.strip() for v in spec.split(",")])


def axis_of(name: str, values: Sequence[Any]) -> Axis:
    """An axis from a list of values (each converted and checked by the option)."""
    option = option_of(name)
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise StudyError(name, f"values must be a list or 'start:stop:num', got {values!r}")
    if not values:
        raise StudyError(name, "has no values: give at least one")
    if len(values) > MAX_AXIS_VALUES:
        raise StudyError(name, f"has {len(values)} values, more than {MAX_AXIS_VALUES}")
    parsed = tuple(_not_a_schedule(name, option.parse(v)) for v in values)
    repeated = [v for i, v in enumerate(parsed) if v in parsed[:i]]
    if repeated:
        raise StudyError(name, f"has the value {repeated[0]!r} more than once")
    return Axis(name, parsed)


def _not_a_schedule(name: str, value: Any) -> Any:
    """``value``, unless it is a balance schedule: an axis varies numbers (a schedule may
    be a fixed option of the study)."""
    if isinstance(value, (PhaseSchedule, TableSchedule)):
        raise StudyError(name, f"values must be numbers, got the schedule {value.text()!r} "
                         "(a schedule can be a fixed option of the study)")  # fmt: skip
    return value


def _range_values(option: Option, spec: str) -> tuple[Any, ...]:
    parts = [p.strip() for p in spec.split(":")]
    name = option.name
    if len(parts) != 3:
        raise StudyError(name, f"range must be start:stop:num, got {spec!r}")
    if option.kind not in ("float", "int"):
        raise StudyError(name, f"is a {option.kind}: give its values as a list v1,v2,...")
    try:
        start, stop = float(parts[0]), float(parts[1])
        num = float(parts[2])
    except ValueError:
        raise StudyError(name, f"range must be numbers start:stop:num, got {spec!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise StudyError(name, f"range ends must be finite numbers, got {spec!r}")
    if num != int(num) or not 1 <= num <= MAX_AXIS_VALUES:
        empty = " (an empty range)" if num < 1 else ""
        raise StudyError(name, f"range count num must be a whole number in [1, "
                         f"{MAX_AXIS_VALUES}], got {parts[2]!r}{empty}")  # fmt: skip
    n = int(num)
    if n > 1 and not stop > start:
        which = "empty" if stop == start else "reversed"
        raise StudyError(
            name, f"range start:stop:num is {which}: stop must be > start, got {spec!r}"
        )
    values = np.linspace(start, stop, n) if n > 1 else np.array([start])
    # the ends are checked by the option; the values between them are in its range too
    option.parse(start)
    option.parse(stop)
    if option.kind == "float":
        return tuple(float(v) for v in values)
    if option.kind == "int":
        ints = [float(v) for v in values]
        if any(v != round(v) for v in ints):
            raise StudyError(name, f"range {spec!r} gives values that are not whole numbers")
        return axis_of(name, [round(v) for v in ints]).values
    raise AssertionError(option.kind)  # only numbers have ranges (checked above)


def check_unique(names: Sequence[str], fixed: Sequence[str] = ()) -> None:
    """Raise when a parameter is varied twice, or both varied and fixed with ``--set``."""
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise StudyError(n, "is varied more than once")
        seen.add(n)
    for n in fixed:
        if n in seen:
            raise StudyError(n, "is both varied (--vary) and fixed (--set): give it once")
    # A varied option replaces its alternatives at every point (RunSpec.updated), so a
    # fixed alternative would be silently ignored.
    for first, second in ALTERNATIVES:
        for varied, others in ((first, second), (second, first)):
            v = [n for n in varied if n in seen]
            f = [n for n in others if n in fixed]
            if v and f:
                raise StudyError(
                    v[0], f"cannot be combined with --set {f[0]}: vary one of them, or fix one"
                )


@dataclass(frozen=True)
class Grid:
    """The product of axes: one point per combination, the last axis fastest."""

    axes: tuple[Axis, ...]

    @property
    def dims(self) -> tuple[str, ...]:
        """The dimensions of the stored variables (the axes' names)."""
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        """Values per axis."""
        return tuple(a.size for a in self.axes)

    @property
    def size(self) -> int:
        """Points in all."""
        return math.prod(self.shape)

    @property
    def names(self) -> tuple[str, ...]:
        """The swept options."""
        return self.dims

    def point(self, index: int) -> dict[str, Any]:
        """The swept values of point ``index`` (flat, C order)."""
        idx = np.unravel_index(index, self.shape)
        return {a.name: a.values[int(i)] for a, i in zip(self.axes, idx, strict=True)}

    def point_values(self, indices: Sequence[int] | np.ndarray) -> list[tuple[Any, ...]]:
        """The swept values of the points ``indices``, in the order of :attr:`names`:
        ``tuple(self.point(i).values())`` of each."""
        idx = np.unravel_index(np.asarray(indices, dtype=np.int64), self.shape)
        columns = [[a.values[i] for i in ix.tolist()] for a, ix in zip(self.axes, idx, strict=True)]
        return list(zip(*columns, strict=True))

    def coords(self) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
        """The coordinates of the stored Dataset: one per axis."""
        return {a.name: ((a.name,), a.array()) for a in self.axes}


@dataclass(frozen=True)
class Sample:
    """Points given one by one (e.g. a Sobol sample): ``columns[name][i]`` of point i."""

    columns: tuple[tuple[str, tuple[float, ...]], ...]

    @classmethod
    def from_mapping(cls, columns: Mapping[str, Sequence[float]]) -> Sample:
        """A sample from ``{name: values}`` (equal lengths, each value checked)."""
        sizes = {len(v) for v in columns.values()}
        if len(sizes) != 1:
            raise StudyError("sample", "columns must have equal lengths")
        checked = []
        for name, values in columns.items():
            option = option_of(name)
            if option.kind != "float":
                raise StudyError(name, "a sample varies numbers only")
            parsed = (_not_a_schedule(name, option.parse(v)) for v in values)
            checked.append((name, tuple(float(v) for v in parsed)))
        return cls(tuple(checked))

    @property
    def dims(self) -> tuple[str, ...]:
        """One dimension, ``point``."""
        return (POINT_DIM,)

    @property
    def shape(self) -> tuple[int, ...]:
        """``(points,)``."""
        return (len(self.columns[0][1]),)

    @property
    def size(self) -> int:
        """Points in all."""
        return self.shape[0]

    @property
    def names(self) -> tuple[str, ...]:
        """The sampled options."""
        return tuple(n for n, _ in self.columns)

    def point(self, index: int) -> dict[str, Any]:
        """The sampled values of point ``index``."""
        return {n: v[index] for n, v in self.columns}

    def point_values(self, indices: Sequence[int] | np.ndarray) -> list[tuple[Any, ...]]:
        """The sampled values of the points ``indices``, in the order of :attr:`names`."""
        at = np.asarray(indices, dtype=np.int64).tolist()
        return list(zip(*([v[i] for i in at] for _n, v in self.columns), strict=True))

    def coords(self) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
        """``point`` and one coordinate per sampled option along it."""
        out: dict[str, tuple[tuple[str, ...], np.ndarray]] = {
            POINT_DIM: ((POINT_DIM,), np.arange(self.size, dtype=np.int64))
        }
        for n, v in self.columns:
            out[n] = ((POINT_DIM,), np.array(v, dtype=np.float64))
        return out


Design = Grid | Sample
