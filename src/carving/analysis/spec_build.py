"""A run specification turned into the run it describes: a RunSetup and solver options.

This is the one translation from named options (:mod:`carving.model.spec`) to a
:class:`carving.RunSetup`, shared by every front end (command line, files, URLs).  It
sits in the analysis layer, not beside the specification in the model layer, because
two options need the analysis layer's limits: ``snow``/``critical_shear``/``hardness``
(the shear constant of eq. Phi-cond) and ``ski_bending`` (appendix RBS).

Every error names an option of the specification: the model's own errors (e.g.
``turn_end_deg``) are renamed to the option that set the value (``beta_end``), and a
value derived from an option (``v_ini`` from ``v0_kmh``) is reported against it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any, NamedTuple, TypeVar

from carving.analysis.inclination_limits import (
    Snow,
    ski_bending_limit,
    snow_preset,
    snow_shear_constant,
)
from carving.model.balance import BalanceLaw, RootPolicy, angulation_offset_from_angle
from carving.model.balance import inside_ski_loading as inside_ski_law
from carving.model.errors import ParameterError
from carving.model.limits import Limits
from carving.model.option_names import SPEC_OPTION_OF
from carving.model.parameters import KMH_PER_MS, ModelParameters, SkierSki
from carving.model.presets import (
    DEFAULT_RUN,
    RUN_PRESETS,
    SKIER_PRESETS,
    run_preset,
    skier_preset,
    slalom,
)
from carving.model.schedules import PhaseSchedule, TableSchedule
from carving.model.setup import RunSetup, SolverOptions
from carving.model.spec import RunSpec
from carving.model.spec_options import OPTION_BY_NAME, OptionError, check_effective
from carving.model.spec_skier import parameters_from_options, skier_from_options
from carving.model.terrain import TerrainProfile, is_shape, shape_profile
from carving.model.transitions import Crossover, SkiddedPivot, Transition

_P = TypeVar("_P")


class BuiltRun(NamedTuple):
    """What a specification describes.

    Attributes
    ----------
    setup : RunSetup
        The run; named after its preset when no option changes it, else ``"custom"``.
    solver : SolverOptions
        Tolerance and samples per turn.
    spec : RunSpec
        The shortest specification of the same run: the options that change it (an
        option equal to the preset's value is left out).  It rebuilds ``setup`` and
        ``solver`` exactly.
    """

    setup: RunSetup
    solver: SolverOptions
    spec: RunSpec


def build_run(
    spec: RunSpec | Mapping[str, Any],
    *,
    shortest: bool = True,
    terrain: TerrainProfile | None = None,
    check_effect: bool = True,
) -> BuiltRun:
    """The run setup and solver options that ``spec`` (or a mapping of options) describes.

    Parameters
    ----------
    spec : RunSpec or mapping
        The options.
    shortest : bool
        Find the shortest specification of the run (``BuiltRun.spec``), which rebuilds
        the run once per option given.  With False the returned ``spec`` is ``spec`` as
        given and only the run is built: the fast path for many runs (a study's points),
        with the same setup and solver options.
    terrain : TerrainProfile, optional
        The profile of a ``terrain`` option that names a file, read by the caller
        (:func:`carving.io.terrain_files.read_terrain`; ``carving run`` does so).
    check_effect : bool
        Refuse an option the run ignores given the others (``lateral_resistance`` with
        no steering, a transition with one turn; the table
        :data:`carving.model.spec_options.INEFFECTIVE`).  False for a caller that sets
        those values itself afterwards (a course's per-turn controls).

    Raises
    ------
    OptionError
        Naming the option at fault and its valid range.
    """
    if not isinstance(spec, RunSpec):
        spec = RunSpec.from_mapping(spec)
    setup, solver = _assemble(spec, terrain)
    if check_effect:
        check_effective(_given_options(spec), setup)
    if not shortest:
        # Named after the preset exactly when the shortest specification would be the
        # preset alone, i.e. when the run is the preset's own.
        if spec.preset in RUN_PRESETS and _is_preset_run(setup, solver, str(spec.preset)):
            setup = replace(setup, name=str(spec.preset))
        return BuiltRun(setup, solver, spec)
    short = _shortest(spec, (setup, solver), terrain)
    if not short.values and short.preset in RUN_PRESETS:
        setup = replace(setup, name=short.preset)
    return BuiltRun(setup, solver, short)


def _given_options(spec: RunSpec) -> list[str]:
    """The options ``spec`` gives a value that does something: an option at its default
    (``steering = 0``, the default stance) asks for nothing, so it cannot be ignored."""
    return [
        name
        for name, value in spec.values
        if value is not False
        and not (name in OPTION_BY_NAME and value == OPTION_BY_NAME[name].default)
    ]


def _is_preset_run(setup: RunSetup, solver: SolverOptions, preset: str) -> bool:
    """``(setup, solver) == _preset_run(preset)``, the parameters compared first: the
    comparison of the fields in order stops at the first that differs, and a sweep's
    point differs from its preset there (the slope or μ), so the other thirteen fields
    need not be gathered for it."""
    run = _preset_run(preset)
    return setup.parameters == run[0].parameters and (setup, solver) == run


@functools.lru_cache(maxsize=len(RUN_PRESETS))
def _preset_run(preset: str) -> tuple[RunSetup, SolverOptions]:
    """The run of ``preset`` with no option changed (as assembled, named "custom")."""
    return _assemble(RunSpec(preset))


def preset_values(preset: str) -> dict[str, Any]:
    """The value each option has in ``preset`` (options the preset leaves off omitted)."""
    spec = RunSpec(preset)
    base, skier = _base(str(spec.preset))
    p, law, lim = base.parameters, base.balance, base.limits
    values: dict[str, Any] = {
        "slope": p.slope_deg,
        "mu": p.friction,
        "K": skier.sidecut_parameter,
        "sidecut_radius": skier.sidecut_radius,
        "drag_length": skier.drag_length,
        "mass": skier.mass,
        "g": skier.gravity,
        "ski_length": skier.ski_length,
        "v0": base.initial_speed,
        "beta0": base.initial_traverse_deg,
        "beta_end": base.turn_end_deg,
        "turns": base.turns,
        "steering": base.transition.steering_deg,
        "eta": law.eta,
        "angulation_offset": law.offset_deg,
        "root": base.root_policy.value,
        "max_inclination": lim.max_inclination_deg,
        "max_g": lim.max_g_force,
        "min_radius": lim.min_radius,
        "ski_bending": False,
        "flight": base.flight,
        "rtol": SolverOptions.rtol,
        "samples": SolverOptions.samples_per_turn,
    }
    return {k: v for k, v in values.items() if v is not None}


@functools.lru_cache(maxsize=len(RUN_PRESETS) + len(SKIER_PRESETS))
def _base(preset: str) -> tuple[RunSetup, SkierSki]:
    """The run a preset starts from and its skier (a skier+ski set: the default run's).
    Cached: both are frozen, and building them was a third of a study point's cost."""
    if preset in SKIER_PRESETS:
        return run_preset(DEFAULT_RUN), skier_preset(preset)
    base = run_preset(preset)
    return base, base.skier or slalom()


def _assemble(
    spec: RunSpec, terrain: TerrainProfile | None = None
) -> tuple[RunSetup, SolverOptions]:
    v = dict(spec.values)
    base, base_skier = _base(str(spec.preset))
    try:  # the model's errors, named by the option that set them
        skier = skier_from_options(v, base_skier)
        params = parameters_from_options(v, base.parameters, skier)
        setup = RunSetup(
            parameters=params,
            initial_traverse_deg=v.get("beta0", base.initial_traverse_deg),
            initial_speed=_initial_speed(v, base.initial_speed, skier, params),
            turn_end_deg=v.get("beta_end", base.turn_end_deg),
            turns=v.get("turns", base.turns),
            transition=_transition(v, base.transition, skier, params),
            balance=_balance(v, base.balance),
            root_policy=RootPolicy.parse(v.get("root", base.root_policy)),
            limits=_limits(v, base.limits, skier, params),
            skier=skier,
            name="custom",
            terrain=_terrain(v, params, terrain),
            flight=bool(v.get("flight", False)),
        )
        solver = _part(
            SolverOptions,
            _DEFAULT_SOLVER,
            rtol=v.get("rtol", SolverOptions.rtol),
            samples_per_turn=v.get("samples", SolverOptions.samples_per_turn),
        )
    except OptionError:
        raise
    except ParameterError as err:
        raise _renamed(err, v) from None
    return setup, solver


#: The solver options of a specification that sets none (what :func:`_part` keeps).
_DEFAULT_SOLVER = SolverOptions()


def _part(cls: Callable[..., _P], base: _P, **values: Any) -> _P:
    """``cls(**values)``, or ``base`` itself when each value is the very object ``base``
    holds in that field (the options changed none of them).

    Building the part anew would check the same values and give a part equal to
    ``base``: it cannot fail, so no error is skipped or moved.  It spares each point of a
    sweep the checks of the parts its swept options do not touch.
    """
    for name, value in values.items():
        if getattr(base, name) is not value:
            return cls(**values)
    return base


def _shortest(
    spec: RunSpec, built: tuple[RunSetup, SolverOptions], terrain: TerrainProfile | None = None
) -> RunSpec:
    """``spec`` without the options that do not change ``built``.

    Options are dropped one at a time, each removal checked against ``built`` (so the
    result rebuilds it exactly), in passes until none can go: an option that another one
    needs (``inside_load`` for ``stance_width``) may go once that one has gone.
    """
    shortest, changed = spec, True
    while changed:
        changed = False
        for name in shortest.given:
            try:
                trial = shortest.without(name)
                same = _assemble(trial, terrain) == built
            except ParameterError:
                continue  # needed by another option, or the run cannot do without it
            if same:
                shortest, changed = trial, True
    return shortest


def _terrain(
    v: Mapping[str, Any], params: ModelParameters, loaded: TerrainProfile | None
) -> TerrainProfile | None:
    """The profile of the ``terrain`` option: a named shape on the run's slope, or the
    file the caller read (``loaded``)."""
    text = v.get("terrain")
    if text is None:
        return None
    if is_shape(str(text)):
        return shape_profile(str(text), params.slope_deg)
    if loaded is None:
        raise OptionError(
            "terrain",
            f"names a file ({text}): read it with carving.io.terrain_files.read_terrain and "
            "pass build_run(..., terrain=profile), as carving run does",
        )
    return loaded


def _initial_speed(
    v: Mapping[str, Any], base: float, skier: SkierSki | None, params: ModelParameters
) -> float:
    if "v0_kmh" not in v:
        return float(v.get("v0", base))
    if skier is None:
        raise OptionError("v0_kmh", "needs the dimensional scales; with K = 0 give v0", ("K", "v0"))
    return float(v["v0_kmh"]) / KMH_PER_MS / skier.scales(params.slope_deg).carving_speed


def _transition(
    v: Mapping[str, Any], base: Transition, skier: SkierSki | None, params: ModelParameters
) -> Transition:
    """The transition of the options on top of ``base``: Δβ, the straight crossover (its
    duration [s] or length [m] in the model's T_sc or R_sc) and the skidded pivot."""
    steering = v.get("steering", base.steering_deg)
    crossover = base.crossover
    given = [k for k in ("transition_time", "transition_length") if k in v]
    if given:
        if skier is None:
            raise OptionError(given[0], "needs the dimensional scales; not with K = 0", ("K",))
        scales = skier.scales(params.slope_deg)
        if given[0] == "transition_time":
            duration = v["transition_time"] / scales.carving_time
            crossover = _crossover("transition_time", duration=duration)
        else:
            length = v["transition_length"] / scales.sidecut_radius
            crossover = _crossover("transition_length", length=length)
    skid = base.skid
    if "lateral_resistance" in v:
        skid = SkiddedPivot(v["lateral_resistance"])
    return _part(Transition, base, steering_deg=steering, crossover=crossover, skid=skid)


def _crossover(option: str, **value: float) -> Crossover:
    """The crossover, its model range reported against the option that set it."""
    try:
        return Crossover(**value)
    except ParameterError as err:
        raise OptionError(
            option, f"gives a crossover whose {err.parameter} {err.requirement}"
        ) from None


def _balance(v: Mapping[str, Any], base: BalanceLaw) -> BalanceLaw:
    """The law ``tan Ψ = η tan Φ + A + λ sec Ψ`` with the options' terms (eqs. ang-1,
    ang-2, appendix LIS) on top of ``base``."""
    offset, offset_schedule = base.offset, base.offset_schedule
    if isinstance(v.get("angulation_offset"), (PhaseSchedule, TableSchedule)):
        # A schedule of Θ(0) [deg] (the option's unit) becomes one of A = tan Θ(0).
        offset_schedule = v["angulation_offset"].mapped(
            lambda deg: angulation_offset_from_angle(deg).offset
        )
        offset = 0.0
    elif "angulation_offset" in v:
        offset = angulation_offset_from_angle(v["angulation_offset"]).offset
        offset_schedule = None
    eta, eta_schedule = base.eta, base.eta_schedule
    if isinstance(v.get("eta"), (PhaseSchedule, TableSchedule)):
        eta, eta_schedule = 1.0, v["eta"]
    elif "eta" in v:
        eta, eta_schedule = v["eta"], None
    load = base.load
    if "inside_load" in v:
        stance = {k: v[k] for k in ("stance_width", "edge_to_cm") if k in v}
        try:
            load = inside_ski_law(v["inside_load"], **stance).load
        except ParameterError as err:
            raise _loading_error(err, v) from None
    return _part(BalanceLaw, base, eta=eta, offset=offset, load=load, eta_schedule=eta_schedule,
                 offset_schedule=offset_schedule)  # fmt: skip


def _loading_error(err: ParameterError, v: Mapping[str, Any]) -> ParameterError:
    """The inside-ski law refuses λ = a w / L ≥ 1 naming w; name the option given instead,
    with its range."""
    a = v["inside_load"]
    w = v.get("stance_width", OPTION_BY_NAME["stance_width"].default)
    L = v.get("edge_to_cm", OPTION_BY_NAME["edge_to_cm"].default)
    if err.parameter != "stance_width" or not a * w >= L:
        return err
    why = "(the loading term inside_load * stance_width / edge_to_cm of appendix LIS must be < 1)"
    names = ("inside_load", "stance_width", "edge_to_cm")
    if "stance_width" in v:
        return OptionError("stance_width", f"must be < edge_to_cm / inside_load = {L / a:.6g} [m] "
                           f"{why}, got {w:.6g}", names)  # fmt: skip
    if "edge_to_cm" in v:
        return OptionError("edge_to_cm", f"must be > inside_load * stance_width = {a * w:.6g} "
                           f"[m] {why}, got {L:.6g}", names)  # fmt: skip
    return OptionError(
        "inside_load", f"must be < edge_to_cm / stance_width = {L / w:.6g} {why}, got {a:.6g}",
        names,
    )  # fmt: skip


def _limits(
    v: Mapping[str, Any], base: Limits, skier: SkierSki | None, params: ModelParameters
) -> Limits:
    """The limits of the options on top of ``base``: Φ, g-force, R (given, or the ski's
    length with ``ski_bending``) and the snow-shear constant of ``snow``."""
    bend = bool(v.get("ski_bending", False))
    snow = _snow(v)
    if skier is None and (bend or snow is not None):
        which = "ski_bending" if bend else ("snow" if "snow" in v else "critical_shear")
        raise OptionError(which, "needs the skier's dimensions; not with K = 0", ("K",))
    min_radius = v.get("min_radius", base.min_radius)
    if bend:
        assert skier is not None
        if not skier.ski_length < skier.sidecut_radius:
            raise OptionError(
                "ski_bending",
                f"needs a ski shorter than R_sc, got l_ski = {skier.ski_length:g} m and "
                f"R_sc = {skier.sidecut_radius:g} m",
            )
        min_radius = ski_bending_limit(skier.ski_length, skier.sidecut_radius).min_radius
    shear = base.snow_shear
    if snow is not None:
        assert skier is not None
        try:
            shear = snow_shear_constant(
                snow, skier.mass, skier.ski_length, params.slope_deg, skier.gravity
            )
        except (OverflowError, ZeroDivisionError):
            shear = math.inf  # S_c² or m g H cos α out of floating-point range: refused below
    return _part(
        Limits,
        base,
        max_inclination_deg=v.get("max_inclination", base.max_inclination_deg),
        max_g_force=v.get("max_g", base.max_g_force),
        min_radius=min_radius,
        snow_shear=shear,
    )


def _snow(v: Mapping[str, Any]) -> Snow | None:
    if "critical_shear" in v:
        return Snow(v["critical_shear"], v["hardness"])
    return snow_preset(v["snow"]) if "snow" in v else None


def _renamed(err: ParameterError, v: Mapping[str, Any]) -> ParameterError:
    name, req = err.parameter, err.requirement
    if name == "initial_speed":
        if "v0_kmh" in v:
            return OptionError("v0_kmh", f"= {v['v0_kmh']:g} km/h: v_ini {req}")
        return OptionError("v0", req)
    if name == "min_radius" and v.get("ski_bending"):
        return OptionError("ski_bending", f"gives R_min = l_ski/R_sc, which {req}")
    if name == "snow_shear":
        if "snow" in v:
            return OptionError("snow", f"= {v['snow']} gives a snow-shear constant C "
                               f"(eq. Phi-cond) that {req}")  # fmt: skip
        return OptionError(
            "critical_shear",
            f"= {v['critical_shear']:.6g} N/mm^2 with hardness = {v['hardness']:.6g} N/mm^3 "
            f"gives a snow-shear constant C (eq. Phi-cond) that {req}",
            ("hardness",),
        )
    if name in SPEC_OPTION_OF:
        return OptionError(SPEC_OPTION_OF[name], req)
    return err
