"""Sobol sensitivity indices of a study's result over parameter ranges (SALib).

The sample is Saltelli's extension of a Sobol sequence (:func:`SALib.sample.sobol.sample`,
``N (D + 2)`` points for D parameters, first-order and total indices only), computed as
a :class:`~carving.studies.axes.Sample` study on the same chunked, resumable machinery as
a sweep; the indices and their confidence intervals come from
:func:`SALib.analyze.sobol.analyze` (bootstrap, 95 % by default).

References
----------
Saltelli, A. et al. (2010), Variance based sensitivity analysis of model output,
Computer Physics Communications 181, 259-270.  Herman, J. and Usher, W. (2017), SALib,
Journal of Open Source Software 2(9), 97.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from carving.model.spec import RunSpec
from carving.studies.axes import Sample, StudyError, check_unique, option_of
from carving.studies.study import Study

#: Range of the base sample size N (a power of two keeps Sobol's sequence balanced).
BASE_SAMPLES_RANGE = (4, 2**20)
#: Confidence level of the intervals.
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Bounds:
    """One varied parameter and its range [low, high] (uniform)."""

    name: str
    low: float
    high: float


def parse_bounds(text: str) -> Bounds:
    """``NAME=low:high`` (each end checked by the option)."""
    name, sep, spec = str(text).partition("=")
    name = name.strip()
    parts = spec.split(":")
    if not sep or not name or len(parts) != 2:
        raise StudyError("vary", f"must be NAME=low:high for a sensitivity study, got {text!r}")
    option = option_of(name)
    if option.kind != "float":
        raise StudyError(name, "a sensitivity study varies numbers only")
    low, high = (float(option.parse(p.strip())) for p in parts)
    if not high > low:
        raise StudyError(name, f"range low:high is {'empty' if high == low else 'reversed'}: "
                         f"high must be > low, got {spec!r}")  # fmt: skip
    return Bounds(name, low, high)


def problem_of(bounds: Sequence[Bounds]) -> dict[str, Any]:
    """SALib's problem description."""
    return {"num_vars": len(bounds), "names": [b.name for b in bounds],
            "bounds": [[b.low, b.high] for b in bounds]}  # fmt: skip


def sobol_sample(bounds: Sequence[Bounds], base: int, seed: int) -> np.ndarray:
    """Saltelli's sample: ``base (D + 2)`` rows, one column per parameter."""
    from SALib.sample import sobol

    return np.asarray(sobol.sample(problem_of(bounds), base, calc_second_order=False, seed=seed))


def sensitivity_study(
    bounds: Sequence[Bounds],
    assignments: Sequence[str],
    compute: str,
    base: int,
    seed: int = 0,
    chunk_points: int | None = None,
) -> Study:
    """The sample study whose results give the Sobol indices."""
    if not bounds:
        raise StudyError("vary", "is needed: give at least one --vary NAME=low:high")
    check_unique([b.name for b in bounds])
    lo, hi = BASE_SAMPLES_RANGE
    if isinstance(base, bool) or not isinstance(base, int) or not lo <= base <= hi:
        raise StudyError("samples", f"must be a whole number in [{lo}, {hi}], got {base!r}")
    rows = sobol_sample(bounds, base, seed)
    # Saltelli's rows lie inside the bounds; clip the last ulp so the options accept them
    columns = {b.name: np.clip(rows[:, i], b.low, b.high).tolist() for i, b in enumerate(bounds)}
    extra = {"base_samples": base, "seed": seed,
             "bounds": json.dumps({b.name: [b.low, b.high] for b in bounds})}  # fmt: skip
    return Study(
        Sample.from_mapping(columns),
        RunSpec.from_assignments(assignments, partial=True),
        compute,
        chunk_points,
        (("sensitivity", json.dumps(extra, sort_keys=True)),),
    )


@dataclass(frozen=True)
class SobolIndices:
    """First-order and total Sobol indices of one result, with confidence half-widths."""

    variable: str
    names: tuple[str, ...]
    first: tuple[float, ...]
    first_conf: tuple[float, ...]
    total: tuple[float, ...]
    total_conf: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        """For files: one entry per parameter."""
        return {
            "variable": self.variable,
            "confidence_level": CONFIDENCE,
            "indices": {
                n: {"S1": f, "S1_conf": fc, "ST": t, "ST_conf": tc}
                for n, f, fc, t, tc in zip(
                    self.names,
                    self.first,
                    self.first_conf,
                    self.total,
                    self.total_conf,
                    strict=True,
                )
            },
        }


def sobol_indices(
    problem: dict[str, Any], y: np.ndarray, variable: str = "y", seed: int = 0
) -> SobolIndices:
    """The Sobol indices of the outputs ``y`` of Saltelli's sample of ``problem``."""
    from SALib.analyze import sobol

    y = np.asarray(y, dtype=float)
    bad = ~np.isfinite(y)
    if bad.any():
        raise StudyError(
            variable,
            f"is missing (NaN) at {int(bad.sum())} of {y.size} sample points (e.g. no "
            "asymptotic turn there): narrow the ranges so that it exists everywhere",
        )
    if not np.ptp(y) > 0.0:
        raise StudyError(variable, f"is the same ({y.flat[0]:.6g}) at every sample point: it "
                         "has no variance to divide among the parameters")  # fmt: skip
    # SALib seeds its bootstrap only for a true seed (`if seed:`), so seed 0 gave other
    # intervals on each run; a SeedSequence is true and seeds as the number itself does
    stream = np.random.SeedSequence(seed)
    r = sobol.analyze(problem, y, calc_second_order=False, conf_level=CONFIDENCE, seed=stream)

    def tup(key: str) -> tuple[float, ...]:
        return tuple(float(x) for x in np.asarray(r[key]))

    return SobolIndices(variable, tuple(problem["names"]), tup("S1"), tup("S1_conf"), tup("ST"),
                        tup("ST_conf"))  # fmt: skip


def study_indices(study: Study, ds: Any, variable: str) -> SobolIndices:
    """The Sobol indices of ``variable`` of a finished sensitivity study's Dataset."""
    extra = study.extra_table("sensitivity")
    if extra is None:
        raise StudyError("store", "holds no sensitivity study")
    bounds = json.loads(extra["bounds"])
    problem = {"num_vars": len(bounds), "names": list(bounds), "bounds": list(bounds.values())}
    if variable not in ds.data_vars:
        raise StudyError(
            "of", f"must be one of {', '.join(sorted(ds.data_vars))}, got {variable!r}"
        )
    return sobol_indices(problem, ds[variable].values.astype(float), variable, int(extra["seed"]))
