"""A study: what is swept, what is fixed, what is computed, and how the work is cut up.

A :class:`Study` is written as TOML (``carving sweep study.toml``)::

    compute = "asymptotic"          # run, last-turn, asymptotic, critical, critical-steering
    chunk_size = 64                 # points per chunk (optional: default_chunk_points)

    [vary]
    slope = "5:15:11"               # start:stop:num, or a list
    mu = [0.04, 0.07, 0.1]

    [set]                           # fixed options of the run (any of carving run's)
    K = 0.0325

The *canonical* TOML of a study (:meth:`Study.to_toml`, every value listed exactly) is
stored in its output: a rerun with the same study continues the work, another is
refused.  Chunks are blocks of the grid (the last axes whole while they fit), so that
each chunk is one region of every stored array.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from carving.model.errors import ParameterError
from carving.model.setup import RunSetup
from carving.model.spec import RunSpec
from carving.studies.axes import Design, Grid, Sample, StudyError, axis_of, check_unique, parse_vary
from carving.studies.points import COMPUTE_KINDS, point_spec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: Fewest points per chunk when none is given (a small grid: a few chunks, as before).
DEFAULT_CHUNK_POINTS = 64
#: Chunks a grid is cut into when no chunk size is given: enough for the progress bar,
#: for a pool's workers to share the work evenly to the end, and for a kill to lose
#: little (at most the chunks in flight, two per worker).
DEFAULT_CHUNKS = 16
#: Most points per chunk when none is given, by computation: a chunk's fixed costs (its
#: 17-odd region writes, the record, dispatching it to a worker: tens of ms) are small
#: against the compute of this many points, and a chunk takes seconds, not minutes.
#: A point of ``asymptotic`` (compiled, in batches) costs about a millisecond; one of
#: ``run`` or ``last-turn`` tens of ms; one of the critical searches a second or more.
MOST_DEFAULT_CHUNK_POINTS = {
    "asymptotic": 4096,
    "run": 256,
    "last-turn": 256,
    "critical": DEFAULT_CHUNK_POINTS,
    "critical-steering": DEFAULT_CHUNK_POINTS,
}
#: Range of the points per chunk.
CHUNK_POINTS_RANGE = (1, 1_000_000)
#: Most chunks of a study (each leaves one small file in the chunk record).
MAX_CHUNKS = 1_000_000
#: Most points of a study (far beyond any disk: the resources are checked too).
MAX_POINTS = 10**12
#: Most points checked before the work starts (the corners of the grid).
MAX_CORNERS = 64


@dataclass(frozen=True)
class Study:
    """A parameter study.

    Attributes
    ----------
    design : Grid or Sample
        The points.
    fixed : RunSpec
        The options every point shares (``--set``).
    compute : str
        What each point computes (:data:`carving.studies.points.COMPUTE_KINDS`).
    chunk_points : int or None
        Points per chunk (at most); None: :func:`default_chunk_points` of the design's
        size (the study keeps the number, so the same command resumes the same chunks).
    extra : tuple of (str, str)
        Further TOML tables the study's maker stores with it (e.g. the sensitivity
        problem), as (name, JSON text).
    """

    design: Design
    fixed: RunSpec
    compute: str
    chunk_points: int | None = None
    extra: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if self.compute not in COMPUTE_KINDS:
            raise StudyError(
                "compute", f"must be one of {', '.join(COMPUTE_KINDS)}, got {self.compute!r}"
            )
        if self.chunk_points is None:
            chosen = default_chunk_points(self.design.size, self.compute)
            object.__setattr__(self, "chunk_points", chosen)
        lo, hi = CHUNK_POINTS_RANGE
        n = self.chunk_points
        if isinstance(n, bool) or not isinstance(n, int) or not lo <= n <= hi:
            raise StudyError("chunk_size", f"must be a whole number in [{lo}, {hi}], got {n!r}")
        check_unique(self.design.names, self.fixed.given)
        if self.design.size > MAX_POINTS:
            raise StudyError("vary", f"gives {self.design.size:.3g} points, more than "
                             f"{MAX_POINTS:.0e}: vary fewer values")  # fmt: skip
        if self.compute == "run" and "turns" in self.design.names:
            raise StudyError("turns", "cannot be varied with --compute run (it sets the turn axis)")

    # --- the points -------------------------------------------------------------------------
    @property
    def size(self) -> int:
        """Points in all."""
        return self.design.size

    def spec(self, index: int) -> RunSpec:
        """The run specification of point ``index``."""
        return point_spec(self.fixed, self.design.point(index))

    def specs(self, indices: Sequence[int] | np.ndarray) -> list[RunSpec]:
        """The run specifications of the points ``indices``: ``[self.spec(i) for i in
        indices]``, equal and checked the same way, with each swept value parsed once
        (:meth:`carving.model.spec.RunSpec.updater`)."""
        make = self.fixed.updater(self.design.names)
        return [make(values) for values in self.design.point_values(indices)]

    @property
    def turns(self) -> int:
        """Length of the turn dimension of ``--compute run`` (the run's turns)."""
        if self.compute != "run":
            return 1
        from carving.analysis.spec_build import build_run

        return build_run(self.spec(0)).setup.turns

    def check_points(self) -> None:
        """Build the runs at the grid's corners (and a sample's first points): a bad
        combination of options is refused before any work."""
        for index in self._corner_indices():
            from carving.analysis.spec_build import build_run

            try:
                built = build_run(self.spec(index))
                if self.compute == "asymptotic":
                    _check_asymptotic(built.setup)
            except ParameterError as err:
                where = ", ".join(f"{k}={v}" for k, v in self.design.point(index).items())
                raise type(err)(
                    err.parameter, f"{err.requirement} (at the point {where})"
                ) from None

    def _corner_indices(self) -> list[int]:
        shape = self.design.shape
        if isinstance(self.design, Sample):
            return list(range(min(self.size, MAX_CORNERS)))
        ends = [sorted({0, n - 1}) for n in shape]
        corners = [int(np.ravel_multi_index(c, shape)) for c in _product(ends, MAX_CORNERS)]
        return corners

    # --- chunks -----------------------------------------------------------------------------
    @property
    def points_per_chunk(self) -> int:
        """Points per chunk (at most): ``chunk_points``, given or chosen."""
        assert self.chunk_points is not None  # __post_init__ chose it
        return self.chunk_points

    @property
    def chunk_shape(self) -> tuple[int, ...]:
        """The shape of a chunk: the last axes whole while the chunk stays within
        ``chunk_points`` points."""
        shape = self.design.shape
        out = [1] * len(shape)
        room = self.points_per_chunk
        for d in range(len(shape) - 1, -1, -1):
            out[d] = max(1, min(shape[d], room))
            room = max(1, room // out[d])
            if out[d] < shape[d]:
                break
        return tuple(out)

    @property
    def chunk_grid(self) -> tuple[int, ...]:
        """Chunks along each dimension."""
        return tuple(-(-n // c) for n, c in zip(self.design.shape, self.chunk_shape, strict=True))

    @property
    def n_chunks(self) -> int:
        """Chunks in all."""
        return math.prod(self.chunk_grid)

    def chunk_region(self, chunk: int) -> tuple[slice, ...]:
        """The block of the grid chunk ``chunk`` covers."""
        pos = np.unravel_index(chunk, self.chunk_grid)
        return tuple(
            slice(int(p) * c, min((int(p) + 1) * c, n))
            for p, c, n in zip(pos, self.chunk_shape, self.design.shape, strict=True)
        )

    def chunk_points_of(self, chunk: int) -> np.ndarray:
        """Flat indices of the points of chunk ``chunk`` (C order within the block)."""
        region = self.chunk_region(chunk)
        mesh = np.meshgrid(*[np.arange(s.start, s.stop) for s in region], indexing="ij")
        return np.ravel_multi_index([m.ravel() for m in mesh], self.design.shape)

    # --- text -------------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The canonical TOML of the study (every swept value listed exactly)."""
        lines = [f"compute = {json.dumps(self.compute)}", f"chunk_size = {self.points_per_chunk}"]
        if isinstance(self.design, Grid):
            lines += ["", "[vary]"]
            lines += [f"{a.name} = {_toml_list(a.values)}" for a in self.design.axes]
        else:
            lines += ["", "[sample]"]
            lines += [f"{n} = {_toml_list(v)}" for n, v in self.design.columns]
        lines += ["", "[set]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in self.fixed.to_mapping().items()]
        for name, text in self.extra:
            lines += ["", f"[{name}]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in json.loads(text).items()]
        return "\n".join(lines) + "\n"

    def extra_table(self, name: str) -> dict[str, Any] | None:
        """The extra table ``name`` (None if absent)."""
        for n, text in self.extra:
            if n == name:
                return dict(json.loads(text))
        return None


def default_chunk_points(size: int, compute: str) -> int:
    """Points per chunk when none is given: the grid in about :data:`DEFAULT_CHUNKS`
    chunks, at least :data:`DEFAULT_CHUNK_POINTS` points and at most
    :data:`MOST_DEFAULT_CHUNK_POINTS` of ``compute``.

    It depends on the study alone, not on the workers, so that the same command resumes
    the same chunks wherever it runs (``--workers 1``, a pool, a cluster).  A 10,000-point
    asymptotic grid gets at most 625 points a chunk, 100,000 at most 4096; a chunk holds
    whole rows of the last axes (:attr:`Study.chunk_shape`), so a 100 × 100 grid is cut
    into 17 chunks of 600.
    """
    most = MOST_DEFAULT_CHUNK_POINTS[compute]
    return max(DEFAULT_CHUNK_POINTS, min(most, -(-size // DEFAULT_CHUNKS)))


def _product(ends: Sequence[Sequence[int]], most: int) -> list[tuple[int, ...]]:
    out: list[tuple[int, ...]] = [()]
    for e in ends:
        out = [(*c, i) for c in out for i in e][:most]
    return out


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return _toml_list(value)
    return json.dumps(str(value))


def _toml_list(values: Sequence[Any]) -> str:
    return "[" + ", ".join(_toml_value(v) for v in values) + "]"


def study_from_options(
    vary: Sequence[str],
    assignments: Sequence[str],
    compute: str,
    chunk_points: int | None = None,
) -> Study:
    """A grid study from ``--vary`` and ``--set`` texts."""
    if not vary:
        raise StudyError("vary", "is needed: give at least one --vary NAME=start:stop:num")
    axes = tuple(parse_vary(v) for v in vary)
    check_unique([a.name for a in axes])
    fixed = RunSpec.from_assignments(assignments, partial=True)
    return Study(Grid(axes), fixed, compute, chunk_points)


def study_from_toml(text: str, source: str = "<text>") -> Study:
    """A study from its TOML text (a user's file or a store's canonical record)."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise StudyError("study", f"file {source!r} is not TOML: {err}") from None
    return study_from_mapping(table)


def study_from_mapping(table: Mapping[str, Any]) -> Study:
    """A study from a TOML table (see the module's docstring)."""
    known = {"compute", "chunk_size", "vary", "set", "sample", "sensitivity"}
    unknown = sorted(set(table) - known)
    if unknown:
        raise StudyError(
            "study", f"has unknown key {unknown[0]!r}; valid: {', '.join(sorted(known))}"
        )
    fixed = RunSpec.from_mapping(_table(table, "set"), partial=True)
    compute = table.get("compute", "asymptotic")
    chunk = table.get("chunk_size")
    extra = tuple(
        (name, json.dumps(_table(table, name), sort_keys=True))
        for name in ("sensitivity",)
        if name in table
    )
    design: Design
    if "sample" in table:
        design = Sample.from_mapping(_table(table, "sample"))
    else:
        vary = _table(table, "vary")
        if not vary:
            raise StudyError("vary", "is needed: give a [vary] table with at least one parameter")
        axes = []
        for name, values in vary.items():
            if isinstance(values, str):
                axes.append(parse_vary(f"{name}={values}"))
            else:
                axes.append(axis_of(name, values))
        design = Grid(tuple(axes))
    return Study(design, fixed, str(compute), chunk, extra)


def _table(table: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = table.get(name, {})
    if not isinstance(value, Mapping):
        raise StudyError(name, f"must be a table [{name}], got {type(value).__name__}")
    return dict(value)


def read_study(path: str) -> Study:
    """The study of the TOML file ``path``."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or type(err).__name__
        raise StudyError("study", f"file {path!r} cannot be read ({reason})") from None
    return study_from_toml(text, path)


def _check_asymptotic(setup: RunSetup) -> None:
    """Refuse the options the asymptotic turn does not model (a terrain, a transition that
    takes time): every point would be ``invalid_point`` (as ``carving cycle`` refuses them)."""
    given = [name for name, on in (("terrain", setup.terrain is not None),
                                   ("a transition of finite duration (transition_time, "
                                    "transition_length, lateral_resistance)",
                                    not setup.transition.is_instantaneous)) if on]  # fmt: skip
    if given:
        raise ParameterError(
            "compute",
            f"asymptotic works on a plane with instantaneous transitions, not with "
            f"{' or '.join(given)}: use --compute run",
        )
