"""Optional limits that end a turn early (sec. "top-angle")."""

from __future__ import annotations

import math
from dataclasses import dataclass

from carving.model.errors import check_range


@dataclass(frozen=True)
class Limits:
    """Limits on the inclination and loads; ``None`` disables a limit.

    Parameters
    ----------
    max_inclination_deg : float or None
        Largest |Φ| [deg], in (0, 90): the inclination of the effective gravity.
    max_g_force : float or None
        Largest g-force cos α / cos Φ (eq. g-force) [g], > 0.
    min_radius : float or None
        Smallest turn radius R [R_sc], in (0, 1): how far the skis can bend
        (see :func:`carving.analysis.inclination_limits.ski_bending_limit`).  The
        limit is on the turn radius itself, e.g. R = l_ski/R_sc; the model's ski
        angle there is arccos R (eq. turn-r), slightly above the Ψ of the exact
        geometry of appendix RBS (82.7° against 82.6° for 1.65 m SL skis).
    snow_shear : float or None
        The constant C > 0 of the snow-shear condition tan²Φ ≤ C tan Ψ, which
        for a stacked skier is tan Φ ≤ C (eq. Phi-cond); see
        :func:`carving.analysis.inclination_limits.snow_shear_constant`.
    """

    max_inclination_deg: float | None = None
    max_g_force: float | None = None
    min_radius: float | None = None
    snow_shear: float | None = None

    def __post_init__(self) -> None:
        if self.max_inclination_deg is not None:
            object.__setattr__(
                self,
                "max_inclination_deg",
                check_range(
                    "max_inclination_deg",
                    self.max_inclination_deg,
                    0.0,
                    90.0,
                    low_open=True,
                    high_open=True,
                    unit="deg",
                ),
            )
        if self.max_g_force is not None:
            object.__setattr__(
                self,
                "max_g_force",
                check_range("max_g_force", self.max_g_force, 0.0, low_open=True, unit="g"),
            )
        if self.min_radius is not None:
            object.__setattr__(
                self,
                "min_radius",
                check_range(
                    "min_radius",
                    self.min_radius,
                    0.0,
                    1.0,
                    low_open=True,
                    high_open=True,
                    unit="R_sc",
                ),
            )
        if self.snow_shear is not None:
            object.__setattr__(
                self, "snow_shear", check_range("snow_shear", self.snow_shear, 0.0, low_open=True)
            )

    def core_values(self) -> tuple[float, float, float, float]:
        """``(tan Φ_max, g_max, R_min, C)`` for the compiled core (inf / 0: disabled)."""
        t = (
            math.tan(math.radians(self.max_inclination_deg))
            if self.max_inclination_deg
            else math.inf
        )
        g = self.max_g_force if self.max_g_force is not None else math.inf
        r = self.min_radius if self.min_radius is not None else 0.0
        c = self.snow_shear if self.snow_shear is not None else math.inf
        return t, g, r, c

    def as_dict(self) -> dict[str, float | None]:
        """Limits for files (None: not set)."""
        return {
            "max_inclination_deg": self.max_inclination_deg,
            "max_g_force": self.max_g_force,
            "min_radius": self.min_radius,
            "snow_shear": self.snow_shear,
        }

    @property
    def any(self) -> bool:
        """True when at least one limit is set."""
        return any(v is not None for v in self.as_dict().values())
