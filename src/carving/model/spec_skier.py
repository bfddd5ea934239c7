"""The skier, skis and dimensionless parameters a run specification's options describe.

``K = R_sc / L_g`` sets the dimensionless run; ``R_sc`` and ``L_g`` set the scales
(paper, sec. "estimates").  The options give any consistent part of them: ``K`` alone
(``L_g`` of the base skier), ``sidecut_radius`` with ``drag_length`` or with
``mass``/``drag_area``/``air_density`` (``L_g = 2m/(C_d A ρ)``, eq. i5), or ``K`` with
one of them.  A quantity derived from the options that the model cannot use is
reported against the option that produced it (``K = 1e308`` gives an infinite
``R_sc``: the message names ``K``, not ``sidecut_radius``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from carving.model.errors import ParameterError
from carving.model.parameters import (
    DEFAULT_AIR_DENSITY,
    ModelParameters,
    SkierSki,
    check_sidecut_parameter,
)
from carving.model.spec_options import OptionError

#: Options that describe the skier's dimensions (meaningless without drag, K = 0).
DIMENSIONAL_OPTIONS = (
    "sidecut_radius",
    "drag_length",
    "mass",
    "drag_area",
    "air_density",
    "ski_length",
    "g",
)


def skier_from_options(values: Mapping[str, Any], base: SkierSki) -> SkierSki | None:
    """The skier the options ``values`` (parsed, by option name) describe on top of ``base``.

    Returns None for a run without drag (``K = 0``), which has no dimensional scales.

    Raises
    ------
    OptionError
        Naming the option at fault: options that contradict each other, or a derived
        R_sc or L_g outside the model's range.
    """
    K = values.get("K")
    if K == 0.0:
        dims = [n for n in DIMENSIONAL_OPTIONS if n in values]
        if dims:
            raise OptionError(
                "K",
                f"= 0 (no drag) cannot be combined with {'/'.join(dims)}: L_g = R_sc/K would "
                "be infinite and the run has no dimensional scales",
                dims,
            )
        return None
    mass = values.get("mass", base.mass)
    R = values.get("sidecut_radius")
    L = values.get("drag_length")
    if "drag_area" in values:
        L = _drag_length(values, mass)
    if K is not None:
        R, L = _with_K(K, R, L, base, "drag_area" if "drag_area" in values else "drag_length")
    R = base.sidecut_radius if R is None else R
    L = base.drag_length if L is None else L
    if K is None:
        _check_K(values, R, L)
    fields = {
        "sidecut_radius": R,
        "drag_length": L,
        "mass": mass,
        "ski_length": values.get("ski_length", base.ski_length),
        "gravity": values.get("g", base.gravity),
    }
    for k, x in fields.items():
        if x != getattr(base, k):
            return SkierSki(**fields, name="custom")
    return base


def _drag_length(values: Mapping[str, Any], mass: float) -> float:
    """L_g = 2m/(C_d A ρ) (eq. i5) of the drag options."""
    area = values["drag_area"]
    rho = values.get("air_density", DEFAULT_AIR_DENSITY)
    others = ("mass", "air_density")
    return _derived(
        "drag_area",
        f"= {area:.6g} m^2 with mass = {mass:g} kg and air_density = {rho:g} kg/m^3 gives "
        "L_g = 2m/(C_d A rho) = {x:.6g} m",
        "drag_length",
        lambda: _quotient(2.0 * mass, area * rho),
        others,
    )


def _check_K(values: Mapping[str, Any], R: float, L: float) -> None:
    """Raise, naming the option given, if K = R_sc/L_g of the skier is outside the model's
    range (e.g. infinite for a tiny L_g)."""
    K = _quotient(R, L)
    try:
        check_sidecut_parameter(K)  # ModelParameters' own check of K
    except ParameterError as err:
        given = [n for n in ("sidecut_radius", "drag_length", "drag_area", "mass") if n in values]
        if not given:
            raise
        raise OptionError(
            given[0],
            f"= {values[given[0]]:.6g} gives K = R_sc/L_g = {K:.6g} (R_sc = {R:g} m, "
            f"L_g = {L:g} m), but K {err.requirement}",
            given[1:],
        ) from None


def _quotient(a: float, b: float) -> float:
    """a / b, infinite where b underflows to 0 (a > 0)."""
    return a / b if b != 0.0 else float("inf")


def _with_K(
    K: float, R: float | None, L: float | None, base: SkierSki, drag_option: str
) -> tuple[float, float]:
    """R_sc and L_g with K = R_sc/L_g: the one not given follows from the other."""
    if R is not None and L is not None:
        if not math.isclose(R / L, K, rel_tol=1e-9):
            raise OptionError(
                "K",
                f"must equal R_sc/L_g = {R / L:.6g} when sidecut_radius and {drag_option} are "
                f"also given, got {K:g}",
                ("sidecut_radius", drag_option),
            )
        return R, L
    if R is not None:
        L = _derived(
            "K",
            f"= {K:.6g} gives L_g = R_sc/K = {{x:.6g}} m (R_sc = {R:g} m)",
            "drag_length",
            lambda: _quotient(R, K),
        )
        return R, L
    L = base.drag_length if L is None else L
    R = _derived(
        "K",
        f"= {K:.6g} gives R_sc = K L_g = {{x:.6g}} m (L_g = {L:g} m)",
        "sidecut_radius",
        lambda: K * L,
    )
    return R, L


def _derived(
    option: str, what: str, field: str, compute: Any, mentions: Sequence[str] = ()
) -> float:
    """``compute()``, a skier field computed from ``option``, checked as that field is.

    ``what`` describes the computation with ``{x}`` for the result; the error names
    ``option`` and gives the field's valid range.
    """
    x = float(compute())
    try:
        if field == "sidecut_radius":
            SkierSki(sidecut_radius=x)
        else:
            SkierSki(sidecut_radius=1.0, drag_length=x)
    except ParameterError as err:
        symbol = _SYMBOLS[field]
        message = f"{what.format(x=x)}, but {symbol} {err.requirement}"
        raise OptionError(option, message, mentions) from None
    return x


_SYMBOLS = {"sidecut_radius": "R_sc", "drag_length": "L_g"}


def parameters_from_options(
    values: Mapping[str, Any], base: ModelParameters, skier: SkierSki | None
) -> ModelParameters:
    """α, μ and K: the options' slope and friction on top of ``base``, K of the skier
    (0 without one)."""
    K = 0.0 if skier is None else skier.sidecut_parameter
    return ModelParameters(values.get("slope", base.slope_deg), values.get("mu", base.friction), K)
