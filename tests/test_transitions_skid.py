"""The skidded phase of a steered transition (docs/transitions.md, issue 10 §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import carving
from carving.analysis.spec_build import build_run
from carving.core.events import COMPLETED
from carving.core.transition_phase import (
    K_A,
    K_B,
    K_DRAG,
    K_FRICTION,
    K_LATERAL,
    K_VPAR,
    N_SKID,
    SKID_NOT_ARRESTED,
    TRANSITION_STOPPED,
    skid_phase,
)
from carving.model.errors import ParameterError
from carving.model.reasons import Termination
from carving.model.simulate import simulate_run
from carving.model.spec_options import OptionError
from carving.model.transitions import (
    DEFAULT_LATERAL_RESISTANCE,
    LATERAL_RESISTANCE_RANGE,
    SkiddedPivot,
    Transition,
)

TAN_20 = math.tan(math.radians(20.0))
BETA_SKIS = math.radians(180.0 - 162.0 + 45.0)  # the paper's steered run (eq. str1)
STEER = math.radians(45.0)


def _skid(C: float, mu: float = 0.04, K: float = 0.0325, u: float = 0.64) -> np.ndarray:
    out = np.empty(N_SKID)
    status, _steps = skid_phase(u, STEER, BETA_SKIS, TAN_20, mu, K, C, 0.0, 1e-12, 1e-14,
                                100_000, out)  # fmt: skip
    assert status == COMPLETED
    return out


def test_infinite_lateral_resistance_is_the_papers_pivot() -> None:
    """C → ∞: v_ini = v_fin cos Δβ (eq. str2), with no time and no displacement."""
    target = 0.64 * math.cos(STEER) ** 2
    errors = []
    for C in (1e1, 1e2, 1e3):
        out = _skid(C)
        errors.append(abs(out[K_VPAR] ** 2 - target))
        assert math.hypot(out[K_A], out[K_B]) < 1.0 / C
    # The error falls like 1/C (a tenth per decade, within a margin).
    assert errors[1] < 0.15 * errors[0] and errors[2] < 0.15 * errors[1]
    assert errors[2] < 1e-3 * target


def test_the_run_converges_to_the_instantaneous_run() -> None:
    base = carving.run_preset("20deg-steered-45").with_changes(turns=4)
    paper = simulate_run(base)
    skidded = simulate_run(base.with_changes(transition=Transition(45.0, skid=SkiddedPivot(1e3))))
    assert skidded.completed
    assert skidded.final_speed == pytest.approx(paper.final_speed, rel=5e-3)
    assert skidded.final_speed != paper.final_speed
    for a, b in zip(skidded.turns, paper.turns, strict=True):
        assert a.summary.beta_start_deg == pytest.approx(b.summary.beta_start_deg, abs=1e-12)


@pytest.mark.parametrize(("mu", "K"), [(0.04, 0.0325), (0.0, 0.0), (0.2, 0.5)])
@pytest.mark.parametrize("C", [0.3, 2.0, 50.0])
def test_energy_balance(C: float, mu: float, K: float) -> None:
    """Work of friction, lateral resistance and drag = loss of kinetic + potential energy."""
    out = _skid(C, mu, K)
    dy = out[K_A] * math.sin(BETA_SKIS) - out[K_B] * math.cos(BETA_SKIS)
    loss = 0.5 * (0.64 - out[K_VPAR] ** 2) + TAN_20 * dy
    work = out[K_FRICTION] + out[K_LATERAL] + out[K_DRAG]
    assert work == pytest.approx(loss, rel=1e-9, abs=1e-13)
    assert work > 0.0
    if mu == 0.0 and K == 0.0:
        assert out[K_FRICTION] == 0.0 and out[K_DRAG] == 0.0


def test_energy_balance_of_a_run_and_the_reported_share() -> None:
    setup = carving.run_preset("20deg-steered-45").with_changes(
        turns=3, transition=Transition(45.0, skid=SkiddedPivot())
    )
    r = simulate_run(setup)
    assert r.completed
    for t, nxt in zip(r.turns, r.turns[1:], strict=False):
        s = t.transition_after.summary  # type: ignore[union-attr]
        assert s.skidded and s.skid_duration > 0.0
        loss = 0.5 * (s.v_in**2 - s.v_out**2) + TAN_20 * (nxt.samples.y[0] - t.samples.y[-1])
        assert s.skid_dissipation == pytest.approx(loss, rel=1e-8)
        whole = s.turn_dissipation + s.crossover_dissipation + s.pivot_dissipation
        assert s.skid_share == pytest.approx(s.skid_dissipation / whole)
        assert 0.0 < s.skid_share < 1.0
        # The path of the phase ends where the next turn starts.
        p = t.transition_after.path  # type: ignore[union-attr]
        assert p.x[-1] == pytest.approx(nxt.samples.x[0], abs=1e-9)
        assert p.y[-1] == pytest.approx(nxt.samples.y[0], abs=1e-9)
        assert p.t[-1] == pytest.approx(nxt.samples.t[0], abs=1e-9)
    d = r.to_dict()["turns"][0]
    assert d["transition_skidded"] is True and d["transition_skid_dissipation_J"] > 0.0


def test_a_slide_that_gravity_drives_is_not_arrested() -> None:
    # Skis past the fall line (β_s > 90°): gravity pushes the slide outwards with
    # tan α |cos β_s|; a smaller lateral resistance cannot arrest it.
    beta_s = math.radians(120.0)
    across = TAN_20 * abs(math.cos(beta_s))
    out = np.empty(N_SKID)
    assert skid_phase(0.64, STEER, beta_s, TAN_20, 0.04, 0.03, across * (1 - 1e-9), 0.0,
                      1e-10, 1e-12, 1000, out)[0] == SKID_NOT_ARRESTED  # fmt: skip
    assert skid_phase(0.64, STEER, beta_s, TAN_20, 0.04, 0.03, across * (1 + 1e-3), 0.0,
                      1e-10, 1e-12, 100_000, out)[0] in (COMPLETED, TRANSITION_STOPPED)  # fmt: skip
    setup = carving.RunSetup(
        carving.ModelParameters(20.0, 0.04, 0.0325),
        initial_traverse_deg=54.0,
        initial_speed=1 / 3,
        turn_end_deg=170.0,
        turns=3,
        transition=Transition(85.0, skid=SkiddedPivot(0.01)),  # β_s = 95°
        root_policy="squared",
    )
    r = simulate_run(setup)
    assert r.status is Termination.SKID_NOT_ARRESTED
    assert "lateral resistance" in r.status.message


def test_sliding_stops_along_the_skis() -> None:
    # Strong friction on a gentle slope: v_∥ reaches zero before the slide ends.
    out = np.empty(N_SKID)
    status, _ = skid_phase(0.01, math.radians(80.0), math.radians(40.0), 0.05, 0.5, 0.0,
                           0.01, 0.0, 1e-10, 1e-12, 100_000, out)  # fmt: skip
    assert status == TRANSITION_STOPPED
    assert out[K_VPAR] == 0.0 and all(math.isfinite(x) for x in out)


def test_lateral_resistance_is_validated() -> None:
    lo, hi = LATERAL_RESISTANCE_RANGE
    assert SkiddedPivot().lateral_resistance == DEFAULT_LATERAL_RESISTANCE
    assert SkiddedPivot(hi).lateral_resistance == hi
    for bad in (lo, -1.0, hi * (1 + 1e-9), math.nan):
        with pytest.raises(ParameterError, match="lateral_resistance must be"):
            SkiddedPivot(bad)
    with pytest.raises(OptionError) as err:
        build_run({"lateral_resistance": 0})
    assert err.value.option == "lateral_resistance"
    built = build_run({"lateral_resistance": 1e3, "steering": 10.0})
    assert built.setup.transition.skid is not None


def test_without_steering_the_skid_is_the_papers_transition() -> None:
    base = carving.run_preset("15deg").with_changes(turns=3)
    skid = base.with_changes(transition=Transition(0.0, skid=SkiddedPivot(0.5)))
    assert skid.transition.is_instantaneous
    a, b = simulate_run(base), simulate_run(skid)
    assert [t.summary for t in a.turns] == [t.summary for t in b.turns]
