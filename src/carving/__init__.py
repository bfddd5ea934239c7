"""carving: a fast, validated simulator of Komissarov's model of carving turns.

The model (S. Komissarov, *Modelling of carving turns in alpine skiing*,
SportRxiv 2018, doi:10.31236/osf.io/u4ryc) follows a skier's centre of mass on
a plane slope under gravity, snow friction that grows with the g-force and
aerodynamic drag, closed by the Ideal Carving Equation, which fixes the turn
radius from speed and direction.

Quick start::

    import carving
    result = carving.simulate_run(carving.run_preset("15deg"))
    print(result.message, result.final_speed)

Layers (each imports only those below it): :mod:`carving.core` (compiled,
dimensionless numerics) ← :mod:`carving.model` (parameters, presets, runs) ←
:mod:`carving.analysis` ← :mod:`carving.io`, :mod:`carving.plotting` ←
:mod:`carving.cli`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Where each public name lives.  Nothing is imported until it is first used (PEP 562),
#: so that ``import carving`` and commands that do not compute stay cheap: the model
#: layer imports numpy, and the compiled core numba, only when a name needs them.
_EXPORTS = {
    "BalanceLaw": "carving.model.balance",
    "BatchResult": "carving.model.batch",
    "InitialStateError": "carving.model.errors",
    "Limits": "carving.model.limits",
    "ModelParameters": "carving.model.parameters",
    "ParameterError": "carving.model.errors",
    "RUN_PRESETS": "carving.model.presets",
    "RootPolicy": "carving.model.balance",
    "RunResult": "carving.model.results",
    "RunSetup": "carving.model.setup",
    "SKIER_PRESETS": "carving.model.presets",
    "Scales": "carving.model.parameters",
    "SkierSki": "carving.model.parameters",
    "SolverOptions": "carving.model.setup",
    "TerrainProfile": "carving.model.terrain",
    "Termination": "carving.model.reasons",
    "Transition": "carving.model.transitions",
    "Turn": "carving.model.results",
    "TurnSamples": "carving.model.results",
    "TurnSummary": "carving.model.results",
    "angulation_offset": "carving.model.balance",
    "angulation_offset_from_angle": "carving.model.balance",
    "angulation_ratio": "carving.model.balance",
    "downhill": "carving.model.presets",
    "giant_slalom": "carving.model.presets",
    "ideal_transition": "carving.model.transitions",
    "inside_ski_loading": "carving.model.balance",
    "lower_speed_limit": "carving.model.setup",
    "run_preset": "carving.model.presets",
    "shape_profile": "carving.model.terrain",
    "simulate_run": "carving.model.simulate",
    "simulate_turns": "carving.model.batch",
    "skier_preset": "carving.model.presets",
    "slalom": "carving.model.presets",
    "stacked": "carving.model.balance",
    "steered_transition": "carving.model.transitions",
    "upper_speed_limit": "carving.model.setup",
}

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from carving.model.balance import (
        BalanceLaw,
        RootPolicy,
        angulation_offset,
        angulation_offset_from_angle,
        angulation_ratio,
        inside_ski_loading,
        stacked,
    )
    from carving.model.batch import BatchResult, simulate_turns
    from carving.model.errors import InitialStateError, ParameterError
    from carving.model.limits import Limits
    from carving.model.parameters import ModelParameters, Scales, SkierSki
    from carving.model.presets import (
        RUN_PRESETS,
        SKIER_PRESETS,
        downhill,
        giant_slalom,
        run_preset,
        skier_preset,
        slalom,
    )
    from carving.model.reasons import Termination
    from carving.model.results import RunResult, Turn, TurnSamples, TurnSummary
    from carving.model.setup import RunSetup, SolverOptions, lower_speed_limit, upper_speed_limit
    from carving.model.simulate import simulate_run
    from carving.model.terrain import TerrainProfile, shape_profile
    from carving.model.transitions import Transition, ideal_transition, steered_transition


def __getattr__(name: str) -> Any:
    """Import a public name on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'carving' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


__all__ = [
    "RUN_PRESETS",
    "SKIER_PRESETS",
    "BalanceLaw",
    "BatchResult",
    "InitialStateError",
    "Limits",
    "ModelParameters",
    "ParameterError",
    "RootPolicy",
    "RunResult",
    "RunSetup",
    "Scales",
    "SkierSki",
    "SolverOptions",
    "Termination",
    "TerrainProfile",
    "Transition",
    "Turn",
    "TurnSamples",
    "TurnSummary",
    "__version__",
    "angulation_offset",
    "angulation_offset_from_angle",
    "angulation_ratio",
    "downhill",
    "giant_slalom",
    "ideal_transition",
    "inside_ski_loading",
    "lower_speed_limit",
    "run_preset",
    "shape_profile",
    "simulate_run",
    "simulate_turns",
    "skier_preset",
    "slalom",
    "stacked",
    "steered_transition",
    "upper_speed_limit",
]
