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
from carving.model.transitions import Transition, ideal_transition, steered_transition

__version__ = "0.1.0"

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
    "simulate_run",
    "simulate_turns",
    "skier_preset",
    "slalom",
    "stacked",
    "steered_transition",
    "upper_speed_limit",
]
