"""The short cuts of a sweep point's run and turn map against the general paths they skip.

Each test compares a short cut with its own reference in the same code, on both sides of
the bounds the short cut depends on, and fails when the short cut is broken on purpose
(the reference is put in its place with ``monkeypatch``, or the short cut is computed as
the general path computes it):

- :func:`carving.analysis.cycle._prepare` checks the turn's end against the transition
  only for a single turn (a setup of linked turns has checked it itself), and
  ``TurnMap._of_checked`` checks the arguments of both speed limits once;
- ``ModelParameters.tan_alpha`` is computed once, at construction;
- ``check_initial_state`` reads the setup's own parameter vector without copying it;
- ``spec_build._is_preset_run`` compares the parameters first;
- ``RunSpec.updater`` keeps a float value it parsed by the float and its zero's sign.
"""

from __future__ import annotations

import math
import pickle
import random
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from carving.analysis import cycle, spec_build
from carving.analysis.cycle import CONVERGENCE_TOLERANCE, TurnMap, _prepare
from carving.analysis.spec_build import build_run
from carving.model import setup as model_setup
from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import ParameterError
from carving.model.parameters import SLOPE_RANGE_DEG, ModelParameters
from carving.model.presets import RUN_PRESETS, run_preset
from carving.model.setup import (
    RunSetup,
    check_initial_state,
    lower_speed_limit,
    upper_speed_limit,
)
from carving.model.spec import RunSpec
from carving.model.transitions import Transition


def _error(f: Any, *args: Any) -> tuple[str, str] | None:
    try:
        f(*args)
    except ParameterError as err:
        return type(err).__name__, str(err)
    return None


LAWS = (BalanceLaw(), BalanceLaw(eta=1.5, offset=0.1), BalanceLaw(load=0.2))


def _setups(n: int, seed: int) -> list[RunSetup]:
    """Runs on both sides of the bounds of the turn map's checks: the turn's end against
    90° + Δβ/2 for one turn and for linked turns, ends at and past 180°, both root
    policies, angulation and inside-ski loading, slopes at their range's ends."""
    rng = random.Random(seed)
    out: list[RunSetup] = []
    while len(out) < n:
        steering = rng.choice([0.0, 5.0, 30.0])
        bound = 90.0 + 0.5 * steering
        end = rng.choice([bound, math.nextafter(bound, 0.0), math.nextafter(bound, 360.0),
                          162.0, 179.0, 180.0, 200.0])  # fmt: skip
        try:
            out.append(
                RunSetup(
                    parameters=ModelParameters(
                        rng.choice([*SLOPE_RANGE_DEG, 5.0, 15.0, 35.0, 60.0]),
                        rng.choice([0.0, 0.04, 0.5]),
                        rng.choice([0.0, 0.0325, 5.0]),
                    ),
                    initial_traverse_deg=rng.choice([20.0, 54.0, 89.0]),
                    initial_speed=rng.choice([0.05, 0.3, 0.57]),
                    turn_end_deg=end,
                    turns=rng.choice([1, 2, 20]),
                    transition=Transition(steering),
                    balance=rng.choice(LAWS),
                    root_policy=rng.choice(list(RootPolicy)),
                )
            )
        except ParameterError:
            continue  # a run its own checks refuse: no turn map to compare
    return out


def _reference_prepare(setup: RunSetup) -> tuple[TurnMap, float]:
    """:func:`_prepare` as the general path runs it: every check, the public limits."""
    setup.check_instantaneous("the asymptotic turn")
    if setup.turn_end_deg >= 180.0:
        raise ParameterError(
            "turn_end_deg",
            "must be < 180 [deg]: an asymptotic turn needs "
            f"linked turns, got {setup.turn_end_deg:g}",
        )
    setup.transition.check_turn_end(setup.turn_end_deg)
    beta_start, u_factor = cycle.turn_link(
        math.radians(setup.turn_end_deg), setup.transition.steering
    )
    start_deg = math.degrees(beta_start)
    hi = upper_speed_limit(setup.parameters, setup.balance, start_deg)
    lo = (
        lower_speed_limit(setup.parameters, setup.balance, start_deg)
        if setup.root_policy is RootPolicy.PHYSICAL
        else 0.0
    )
    tm = TurnMap(setup.core_parameters(True), beta_start, math.radians(setup.turn_end_deg),
                 setup.transition.steering, cycle.TIGHT, (max(lo, cycle.MIN_START_SPEED), hi),
                 u_factor)  # fmt: skip
    return tm, CONVERGENCE_TOLERANCE


def _map_outcome(prepare: Any, setup: RunSetup) -> tuple[Any, ...]:
    try:
        tm, tol = prepare(setup)
    except ParameterError as err:
        return ("error", type(err).__name__, str(err))
    fields = (tm.beta_start, tm.beta_end, tm.steering, tm.start_speed_range, tm.u_factor, tol)
    return ("ok", repr(fields), tm.core_parameters.tobytes(), tm.solver)


def test_the_turn_map_is_the_one_of_every_check_and_the_public_limits() -> None:
    setups = _setups(600, 3)
    fast = [_map_outcome(lambda s: _prepare(s, CONVERGENCE_TOLERANCE, None), s) for s in setups]
    reference = [_map_outcome(_reference_prepare, s) for s in setups]
    assert fast == reference
    kinds = {o[2].split(" must")[0] for o in fast if o[0] == "error"}
    assert kinds == {"turn_end_deg", "steering_deg"}  # the transition blames either
    assert sum(o[0] == "ok" for o in fast) > 100
    # A single turn ending before 90° + Δβ/2 is refused by the check _prepare keeps for it.
    one = [s for s in setups if s.turns == 1 and s.turn_end_deg <= 90.0 + s.steering_after(0) / 2]
    assert one and all(_map_outcome(_reference_prepare, s)[0] == "error" for s in one)


def test_a_single_turn_is_still_checked_against_its_transition(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    setup = RunSetup(initial_traverse_deg=30.0, turn_end_deg=80.0, turns=1)
    with pytest.raises(ParameterError, match=r"^turn_end_deg must be in \(90, 180\)"):
        _prepare(setup, CONVERGENCE_TOLERANCE, None)
    # Linked turns ending there are refused by the setup itself, with the same words.
    with pytest.raises(ParameterError, match=r"^turn_end_deg must be in \(90, 180\)"):
        replace(setup, turns=2)


def test_tan_alpha_is_the_tangent_of_the_slope_bit_for_bit() -> None:
    low, high = SLOPE_RANGE_DEG
    slopes = [low, math.nextafter(low, 90.0), 1.0, 13.0, 45.0, math.nextafter(high, 0.0), high]
    slopes += list(np.linspace(6.0, 14.0, 317))
    for deg in slopes:
        p = ModelParameters(float(deg), 0.05)
        want = math.tan(math.radians(p.slope_deg))
        for q in (p, replace(p, friction=0.1), pickle.loads(pickle.dumps(p))):
            assert q.tan_alpha.hex() == want.hex()
        assert replace(p, slope_deg=30.0).tan_alpha == math.tan(math.radians(30.0))
    assert ModelParameters(10.0) == ModelParameters(10.0)  # not a field: equality unchanged
    assert "tan" not in repr(ModelParameters(10.0))


def _speed_cases() -> list[dict[str, Any]]:
    """Runs whose initial speed sits on both sides of the lower and upper speed limits."""
    out = []
    for law in (BalanceLaw(), BalanceLaw(eta=2.0, offset=0.2), BalanceLaw(load=0.3)):
        for beta0 in (20.0, 54.0, 120.0):
            p = ModelParameters(35.0, 0.04, 0.0325)
            for v in (lower_speed_limit(p, law, beta0), upper_speed_limit(p, law, beta0)):
                for speed in (v, math.nextafter(v, 0.0), math.nextafter(v, 2.0), 0.9 * v, 1.1 * v):
                    if speed > 0.0:
                        out.append(
                            {
                                "parameters": p,
                                "balance": law,
                                "initial_traverse_deg": beta0,
                                "initial_speed": speed,
                            }
                        )
    return out


def _start_outcome(fields: dict[str, Any]) -> tuple[Any, ...]:
    try:
        s = RunSetup(**fields)  # its last check: check_initial_state
    except ParameterError as err:
        return type(err).__name__, str(err)
    return ("ok", s.core_parameters(True).tobytes())


def test_the_start_is_checked_on_the_vector_a_fresh_pack_gives(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    cases = _speed_cases()
    fast = [_start_outcome(c) for c in cases]
    assert sum(f[0] == "ok" for f in fast) > 10
    assert sum(f[0] == "InitialStateError" for f in fast) > 10
    ok = [RunSetup(**c) for c, f in zip(cases, fast, strict=True) if f[0] == "ok"]
    for s in ok:  # the vector read is the setup's own, unchanged by the check
        kept = s._own_core_parameters(True)
        check_initial_state(s)
        assert kept.tobytes() == s._pack_core_parameters(True, s.balance).tobytes()
        copy = s.core_parameters(True)
        copy[:] = np.nan
        assert s.core_parameters(True).tobytes() == kept.tobytes()  # callers get copies
    monkeypatch.setattr(
        RunSetup, "_own_core_parameters",
        lambda self, right: self._pack_core_parameters(right, self.balance),
    )  # fmt: skip
    assert [_start_outcome(c) for c in cases] == fast


def test_the_preset_run_is_recognised_as_the_full_comparison_recognises_it() -> None:
    for preset in RUN_PRESETS:
        setup, solver = spec_build._preset_run(preset)
        assert spec_build._is_preset_run(setup, solver, preset)
        changes: list[dict[str, Any]] = [
            {"parameters": replace(setup.parameters, friction=0.05)},
            {"initial_speed": math.nextafter(setup.initial_speed, 0.0)},
            {"turns": setup.turns + 1},
            {"name": "other"},
            {"root_policy": RootPolicy.SQUARED if setup.physical else RootPolicy.PHYSICAL},
        ]
        variants = [setup]
        for change in changes:
            try:
                variants.append(replace(setup, **change))
            except ParameterError:
                continue  # e.g. the physical policy below a squared preset's lower limit
        assert len(variants) >= 4
        for other in variants:
            for other_solver in (solver, replace(solver, rtol=1e-9)):
                want = (other, other_solver) == (setup, solver)
                assert spec_build._is_preset_run(other, other_solver, preset) == want


def test_a_preset_run_is_named_after_its_preset_only_when_unchanged() -> None:
    for preset in RUN_PRESETS:
        assert build_run(RunSpec(preset), shortest=False).setup.name == preset
        slope = run_preset(preset).parameters.slope_deg
        same = build_run(RunSpec.from_mapping({"preset": preset, "slope": slope}),
                         shortest=False)  # fmt: skip
        assert same.setup.name == preset
        moved = RunSpec.from_mapping({"preset": preset, "slope": math.nextafter(slope, 0.0)})
        assert build_run(moved, shortest=False).setup.name == "custom"


def test_the_limits_checked_once_refuse_what_each_limit_refuses() -> None:
    p = ModelParameters(15.0)
    for beta in (-720.0, 720.0, math.nextafter(720.0, 1e3), math.nan, "x"):
        want = _error(upper_speed_limit, p, BalanceLaw(), beta)
        assert want == _error(lower_speed_limit, p, BalanceLaw(), beta)
        assert want == _error(model_setup._check_limit_args, p, BalanceLaw(), beta)


def _made(make: Any, fixed: RunSpec, names: tuple[str, ...], values: tuple[Any, ...]) -> Any:
    """What the updater gives for ``values`` and what ``updated`` gives: spec or error."""
    out = []
    for f in (lambda: make(values), lambda: fixed.updated(dict(zip(names, values, strict=True)))):
        try:
            spec = f()
        except ParameterError as err:
            out.append(("error", type(err).__name__, str(err)))
            continue
        out.append(("ok", repr(spec.values), spec.preset))
    return out


def test_the_updater_parses_each_value_as_updated_does_to_the_sign_of_zero() -> None:
    # The values of a point are kept by their floats and the sign of a zero: -0.0 and 0.0
    # are equal floats that parse apart (a slope of -0 is refused as "got -0").
    names = ("mu", "steering", "slope")
    fixed = RunSpec.from_assignments(["turns=3"], partial=True)
    make = fixed.updater(names)
    floats = [0.0, -0.0, 5.0, math.nan, math.inf, -1.0, 12.0, 89.99, 90.0, math.nextafter(0.0, 1)]
    others = [np.float64(-0.0), np.float64(5.0), 5, True, "5", "-0", None]
    rng = random.Random(5)
    for _ in range(400):  # each value seen many times, in every position and order
        values = tuple(rng.choice(floats + others) for _ in names)
        fast, slow = _made(make, fixed, names, values)
        assert fast == slow, values
    for first, second in ((0.0, -0.0), (-0.0, 0.0)):
        make = fixed.updater(("slope",))
        got = [_made(make, fixed, ("slope",), (x,)) for x in (first, second)]
        assert all(fast == slow for fast, slow in got)
        assert got[0][0] != got[1][0]  # refused as "got 0" and as "got -0"
