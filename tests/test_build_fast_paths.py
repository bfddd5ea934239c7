"""The fast paths of building a run (a sweep builds one a point): each gives what the
general path it short-cuts gives, bit for bit, message for message.

Each test compares a fast path with its own reference in the same code: the checks with
:func:`carving.model.errors.check_range` as the fast paths' checks spell it, the packed
vector of one run with the general (array) path of ``pack_parameters``, the start
margins on Python floats with the margins on the numpy vector, and the parts a run keeps
(``spec_build._part``) with the parts built anew, over a corpus of specifications with
bad and doubly-bad options (whose first error must stay the one reported).
"""

from __future__ import annotations

import math
import random
from typing import Any

import numpy as np
import pytest

from carving.analysis import cycle, spec_build
from carving.analysis.spec_build import build_run
from carving.core import events, system
from carving.model import parameters as mp
from carving.model.errors import ParameterError, check_range, check_whole
from carving.model.setup import _start_margins
from carving.model.spec import RunSpec


def _outcome(f: Any, *args: Any) -> tuple[Any, ...]:
    """What ``f(*args)`` gives: its value with its type (and the sign of a zero), or its
    error's type and message."""
    try:
        x = f(*args)
    except ParameterError as err:
        return ("error", type(err).__name__, str(err))
    return ("ok", type(x), repr(x))


def _around(*bounds: float) -> list[Any]:
    """Values on both sides of each bound (and on it), with the awkward ones."""
    out: list[Any] = [math.nan, math.inf, -math.inf, -0.0, 0.0, True, "x", None]
    for b in bounds:
        out += [b, math.nextafter(b, -math.inf), math.nextafter(b, math.inf)]
        out += [np.float64(b), int(b) if math.isfinite(b) and b == int(b) else b]
    return out


# --- the checks' fast paths against the checks they short-cut ------------------------------
def _slope_reference(value: object) -> float:
    x = check_range("slope_deg", value, 0.0, 90.0, low_open=True, high_open=True, unit="deg")
    low, high = mp.SLOPE_RANGE_DEG
    if not low <= x <= high:
        raise ParameterError(
            "slope_deg", f"must be in [{low:g}, 90 - {90.0 - high:.0e}] [deg], got {x:.10g}"
        )
    return x


def _friction_reference(value: object) -> float:
    x = check_range("friction", value, 0.0)
    return check_range("friction", x, 0.0, mp.MAX_FRICTION)


def _sidecut_reference(value: object) -> float:
    x = check_range("sidecut_parameter", value, 0.0)
    low, high = mp.SIDECUT_PARAMETER_RANGE
    if x == 0.0 or low <= x <= high:
        return x
    raise ParameterError(
        "sidecut_parameter", f"must be 0 (no drag) or in [{low:g}, {high:g}], got {x:.6g}"
    )


@pytest.mark.parametrize(
    ("fast", "reference", "bounds"),
    [
        (mp.check_slope, _slope_reference, (0.0, 90.0, *mp.SLOPE_RANGE_DEG, 10.0)),
        (mp.check_friction, _friction_reference, (0.0, mp.MAX_FRICTION, 0.04)),
        (mp.check_sidecut_parameter, _sidecut_reference, (0.0, *mp.SIDECUT_PARAMETER_RANGE)),
    ],
)
def test_the_parameter_checks_give_what_their_range_checks_give(
    fast: Any, reference: Any, bounds: tuple[float, ...]
) -> None:
    for value in _around(*bounds):
        assert _outcome(fast, value) == _outcome(reference, value), value


def test_check_positive_in_gives_what_its_two_range_checks_give() -> None:
    def reference(value: object) -> float:
        x = check_range("mass", value, 0.0, low_open=True, unit="kg")
        return check_range("mass", x, 1e-3, 1e6, unit="kg")

    for value in _around(0.0, 1e-3, 1e6, 70.0):
        got = _outcome(mp.check_positive_in, "mass", value, 1e-3, 1e6, "kg")
        assert got == _outcome(reference, value), value


def test_check_whole_gives_what_its_range_check_gives() -> None:
    def reference(value: object) -> int:
        x = check_range("turns", value, 1, 10_000)
        if x != int(x):
            raise ParameterError("turns", f"must be a whole number in [1, 10000], got {x:.6g}")
        return int(x)

    for value in [*_around(1.0, 10_000.0), 0, 1, 2, 9_999, 10_000, 10_001, -1, 2.5, False]:
        assert _outcome(check_whole, "turns", value, 1, 10_000) == _outcome(reference, value)


# --- the packed vector and the start margins ------------------------------------------------
def _random_runs(n: int, seed: int) -> list[tuple[float, ...]]:
    rng = random.Random(seed)
    choice = rng.choice
    rows = []
    for _ in range(n):
        rows.append((
            math.tan(math.radians(rng.uniform(1e-6, 89.9))), choice([0.0, rng.uniform(0, 2)]),
            choice([0.0, -0.0, rng.uniform(1e-12, 1.0)]), choice([1.0, rng.uniform(1, 5)]),
            choice([0.0, rng.uniform(0, 5)]), choice([math.inf, rng.uniform(0.1, 10)]),
            choice([math.inf, rng.uniform(0.5, 5)]), choice([0.0, rng.uniform(0, 1)]),
            choice([math.inf, rng.uniform(0.01, 5)]), choice([0.0, rng.uniform(0, 0.9)]),
        ))  # fmt: skip
    return rows


def _general_pack(values: tuple[float, ...], right: bool, physical: bool, terrain: Any) -> Any:
    """pack_parameters through its array path (numpy scalars are not Python floats)."""
    return system.pack_parameters(*map(np.float64, values[:5]), right, physical,
                                  *map(np.float64, values[5:]), terrain=terrain)  # fmt: skip


def test_one_run_is_packed_as_the_array_path_packs_it_bit_for_bit() -> None:
    terrain = np.array([3.0, 0.5, 1.5, -2.0])
    for k, values in enumerate(_random_runs(300, 1)):
        right, physical = k % 2 == 0, k % 3 != 0
        for block in (None, terrain):
            fast = system.pack_parameters(*values[:5], right, physical, *values[5:],
                                          terrain=block)  # fmt: skip
            general = _general_pack(values, right, physical, block)
            assert fast.dtype == general.dtype and fast.shape == general.shape
            assert fast.tobytes() == general.tobytes()


def test_the_start_margins_on_floats_are_those_on_the_vector_bit_for_bit() -> None:
    rng = random.Random(2)
    for k, values in enumerate(_random_runs(400, 3)):
        p = system.pack_parameters(*values[:5], True, k % 2 == 0, *values[5:])
        beta, u = math.radians(rng.uniform(0.0, 180.0)), rng.uniform(0.0, 4.0) ** 2
        on_vector = np.empty(events.N_MARGINS)
        events.margins(beta, u, p, on_vector)
        got = np.array(_start_margins(beta, u, p))
        assert got.tobytes() == on_vector.tobytes()


# --- the parts a run keeps --------------------------------------------------------------------
EXTRAS: list[dict[str, Any]] = [
    {}, {"K": 0.0}, {"K": 0.0, "v0_kmh": 20.0, "transition_time": 0.3}, {"steering": 5.0},
    {"steering": 30.0}, {"eta": 1.5}, {"angulation_offset": 10.0}, {"angulation_offset": 95.0},
    {"inside_load": 0.3, "stance_width": 0.3}, {"inside_load": 0.9, "stance_width": 2.0},
    {"max_inclination": 60.0}, {"max_inclination": 5.0}, {"max_g": 0.5}, {"min_radius": 0.5},
    {"ski_bending": True}, {"snow": "sledge"}, {"critical_shear": 0.1, "hardness": 0.5},
    {"root": "squared"}, {"beta0": 100.0, "beta_end": 90.0}, {"beta_end": 185.0}, {"v0": 5.0},
    {"v0": 0.01}, {"v0_kmh": 400.0}, {"turns": 1, "beta_end": 300.0}, {"rtol": 1e-8},
    {"samples": 11}, {"sidecut_radius": 20.0}, {"drag_area": 1e-6, "mass": 1e6},
    {"transition_length": 5.0}, {"lateral_resistance": 3.0, "steering": 10.0},
    {"eta": "upper=1.0,lower=1.5"}, {"terrain": "bump"}, {"K": 500.0}, {"steering": -0.0},
    {"max_g": 1e308}, {"min_radius": -0.0},
]  # fmt: skip


def _corpus(n: int, seed: int) -> list[dict[str, Any]]:
    """Specifications with one, two or three extras: many are bad twice or thrice."""
    rng = random.Random(seed)
    out: list[dict[str, Any]] = [dict(e) for e in EXTRAS]
    for _ in range(n):
        m: dict[str, Any] = {"preset": rng.choice([None, "35deg", "20deg-steered-45", "GS"]),
                             "slope": rng.choice([0.5, 10.0, 45.0, 89.0]),
                             "mu": rng.choice([0.0, 0.04, 2.0])}  # fmt: skip
        for extra in rng.sample(EXTRAS, rng.choice((1, 2, 3))):
            for key, value in extra.items():
                m.setdefault(key, value)
        out.append(m)
    return out


def _built(m: dict[str, Any]) -> tuple[Any, ...]:
    try:
        spec = RunSpec.from_mapping(m)
    except ParameterError as err:
        return ("spec", str(err))
    try:
        b = build_run(spec, shortest=False)
    except ParameterError as err:
        return ("error", type(err).__name__, str(err), err.parameter)
    return ("ok", b.setup, b.solver, repr(b.setup), repr(b.solver))


def test_runs_that_keep_their_unchanged_parts_are_the_runs_built_anew(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    corpus = _corpus(400, 4)
    kept = [_built(m) for m in corpus]
    monkeypatch.setattr(spec_build, "_part", lambda cls, base, **values: cls(**values))
    anew = [_built(m) for m in corpus]
    assert kept == anew  # equal setups (and their reprs), the same first errors
    assert sum(k[0] == "error" for k in kept) > 100  # the corpus is mostly bad points


def test_a_doubly_bad_point_reports_the_option_it_reported_before() -> None:
    # v0_kmh is read before transition_time (both need the scales K = 0 does not have).
    spec = RunSpec.from_mapping({"K": 0.0, "v0_kmh": 20.0, "transition_time": 0.3})
    with pytest.raises(ParameterError, match=r"^v0_kmh needs the dimensional scales"):
        build_run(spec, shortest=False)


def test_kept_parts_are_the_base_objects_only_when_nothing_changed() -> None:
    base = build_run(RunSpec()).setup
    same = build_run(RunSpec.from_mapping({"slope": 12.0}), shortest=False).setup
    assert same.transition is base.transition and same.balance is base.balance
    assert same.limits is base.limits
    changed = build_run(RunSpec.from_mapping({"eta": 1.0}), shortest=False).setup
    assert changed.balance == base.balance  # eta = 1.0 given: built anew, equal
    steered = build_run(RunSpec.from_mapping({"steering": 5.0}), shortest=False).setup
    assert steered.transition.steering_deg == 5.0


# --- the turn link --------------------------------------------------------------------------
def test_the_kept_turn_link_is_the_link_computed_anew() -> None:
    compute = cycle._turn_link.__wrapped__
    for beta_fin in (math.radians(162.0), math.radians(91.0), 3.0):
        for steering in (0.0, -0.0, math.radians(5.0), 1e-300):
            got = cycle.turn_link(beta_fin, steering)
            want = compute(beta_fin, steering, 0.0, 0.0)  # the signs only key the cache
            assert repr(got) == repr(want)
            assert math.copysign(1.0, got.beta_start) == math.copysign(1.0, want.beta_start)
