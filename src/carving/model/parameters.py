"""Parameters of the model and the characteristic scales they set.

The dimensionless equations (paper, sec. "d-eqs") have three parameters, held
by :class:`ModelParameters`: the slope angle α, the coefficient of friction μ
and the dynamic sidecut parameter ``K = R_sc / L_g``.  A skier on skis
(:class:`SkierSki`) fixes K and the scales of sec. "estimates" that turn
dimensionless results into metres, seconds and km/h (:class:`Scales`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from carving.model.errors import ParameterError, check_range

#: Standard gravitational acceleration used unless the user sets g [m/s²].
STANDARD_GRAVITY = 9.81
#: Air density of Lind & Sanders' downhill example [kg/m³].
DEFAULT_AIR_DENSITY = 1.2
#: Aerodynamic length scale L_g of the paper's runs [m] (sec. "Ideal carving solutions").
PAPER_DRAG_LENGTH = 400.0
#: Conversion factor from m/s to km/h.
KMH_PER_MS = 3.6


@dataclass(frozen=True)
class ModelParameters:
    """The three dimensionless parameters of the carving model.

    Parameters
    ----------
    slope_deg : float
        Slope angle α [deg], in (0, 90).
    friction : float
        Coefficient of dynamic snow friction μ [-], ≥ 0.
    sidecut_parameter : float
        Dynamic sidecut parameter K = R_sc/L_g (eq. K-number) [-], ≥ 0.
        It is the coefficient of the drag term of eq. DVDB.
    """

    slope_deg: float
    friction: float = 0.04
    sidecut_parameter: float = 0.0325

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "slope_deg",
            check_range(
                "slope_deg", self.slope_deg, 0.0, 90.0, low_open=True, high_open=True, unit="deg"
            ),
        )
        object.__setattr__(self, "friction", check_range("friction", self.friction, 0.0))
        object.__setattr__(
            self,
            "sidecut_parameter",
            check_range("sidecut_parameter", self.sidecut_parameter, 0.0),
        )

    @property
    def slope(self) -> float:
        """Slope angle α [rad]."""
        return math.radians(self.slope_deg)

    @property
    def tan_alpha(self) -> float:
        """tan α [-]."""
        return math.tan(self.slope)

    @property
    def speed_ratio(self) -> float:
        """Sr = V_g / V_sc = sqrt(tan α / K) [-] (sec. d-eqs; inf when K = 0)."""
        K = self.sidecut_parameter
        return math.inf if K == 0.0 else math.sqrt(self.tan_alpha / K)

    @property
    def minimum_slope_deg(self) -> float:
        """α_min = arctan μ [deg]: below it fall-line gliding stops (eq. i7)."""
        return math.degrees(math.atan(self.friction))

    @property
    def saturation_speed(self) -> float | None:
        """Fall-line saturation speed v_s = Sr sqrt(1 − μ cot α) [V_sc]
        (eq. saturation-speed), or None when α ≤ α_min (no gliding at all)."""
        c = 1.0 - self.friction / self.tan_alpha
        if c <= 0.0:
            return None
        return self.speed_ratio * math.sqrt(c)

    @property
    def saturation_speed_over_vg(self) -> float | None:
        """v_s / V_g = sqrt(1 − μ cot α) [-] (eq. i7), or None when α ≤ α_min."""
        c = 1.0 - self.friction / self.tan_alpha
        return math.sqrt(c) if c > 0.0 else None


@dataclass(frozen=True)
class Scales:
    """Characteristic scales of a skier on a slope (sec. "estimates", "d-eqs").

    Attributes
    ----------
    sidecut_radius : float
        R_sc, the length scale [m].
    carving_speed : float
        V_sc = sqrt(g R_sc cos α), the speed scale and carving limit (eq. cc1d) [m/s].
    carving_time : float
        T_sc = R_sc / V_sc [s].
    drag_speed : float
        V_g = sqrt(m g sin α / κ) (eq. Vg) [m/s].
    drag_time : float
        T_g = V_g / (g sin α) (eq. Tg) [s].
    drag_length : float
        L_g = m / κ (eq. Lg) [m].
    speed_ratio : float
        Sr = V_g / V_sc [-].
    gravity : float
        g [m/s²].
    """

    sidecut_radius: float
    carving_speed: float
    carving_time: float
    drag_speed: float
    drag_time: float
    drag_length: float
    speed_ratio: float
    gravity: float

    @property
    def carving_speed_kmh(self) -> float:
        """V_sc [km/h]."""
        return self.carving_speed * KMH_PER_MS

    @property
    def drag_speed_kmh(self) -> float:
        """V_g [km/h]."""
        return self.drag_speed * KMH_PER_MS

    def speed_kmh(self, v: float) -> float:
        """Dimensionless speed v [V_sc] in km/h."""
        return v * self.carving_speed * KMH_PER_MS

    def speed_ms(self, v: float) -> float:
        """Dimensionless speed v [V_sc] in m/s."""
        return v * self.carving_speed

    def length_m(self, length: float) -> float:
        """Dimensionless length [R_sc] in metres."""
        return length * self.sidecut_radius

    def time_s(self, t: float) -> float:
        """Dimensionless time [T_sc] in seconds."""
        return t * self.carving_time

    def as_dict(self) -> dict[str, float]:
        """The scales with unit-suffixed keys, for files."""
        return {
            "R_sc_m": self.sidecut_radius,
            "V_sc_ms": self.carving_speed,
            "V_sc_kmh": self.carving_speed_kmh,
            "T_sc_s": self.carving_time,
            "V_g_ms": self.drag_speed,
            "V_g_kmh": self.drag_speed_kmh,
            "T_g_s": self.drag_time,
            "L_g_m": self.drag_length,
            "Sr": self.speed_ratio,
            "g_ms2": self.gravity,
        }


@dataclass(frozen=True)
class SkierSki:
    """A skier on a pair of skis: the dimensional parameters of the model.

    Parameters
    ----------
    sidecut_radius : float
        Sidecut radius of the skis R_sc [m], > 0.
    drag_length : float
        Aerodynamic length L_g = m/κ with κ = C_d A ρ / 2 (eqs. i5, Lg) [m], > 0.
        Use :meth:`from_drag` to compute it from mass, drag area and air density.
    mass : float
        Skier mass m [kg], > 0 (needed for forces and snow limits only).
    ski_length : float
        Ski length l_ski [m], > 0 (needed for the ski-bending and snow limits only).
    gravity : float
        Gravitational acceleration g [m/s²], > 0.
    name : str
        Short label, e.g. ``"SL"``.
    citation : str
        Where the values come from.
    """

    sidecut_radius: float
    drag_length: float = PAPER_DRAG_LENGTH
    mass: float = 70.0
    ski_length: float = 1.65
    gravity: float = STANDARD_GRAVITY
    name: str = "custom"
    citation: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for name in ("sidecut_radius", "drag_length", "mass", "ski_length", "gravity"):
            unit = {"mass": "kg", "gravity": "m/s^2"}.get(name, "m")
            object.__setattr__(
                self, name, check_range(name, getattr(self, name), 0.0, low_open=True, unit=unit)
            )

    @classmethod
    def from_drag(
        cls,
        sidecut_radius: float,
        mass: float,
        drag_area: float,
        air_density: float = DEFAULT_AIR_DENSITY,
        ski_length: float = 1.65,
        gravity: float = STANDARD_GRAVITY,
        name: str = "custom",
        citation: str = "",
    ) -> SkierSki:
        """A skier whose L_g = 2m / (C_d A ρ) follows from the drag (eq. i5).

        Parameters
        ----------
        sidecut_radius : float
            R_sc [m].
        mass : float
            m [kg], > 0.
        drag_area : float
            Drag area C_d·A [m²], > 0.
        air_density : float
            ρ [kg/m³], > 0.
        """
        m = check_range("mass", mass, 0.0, low_open=True, unit="kg")
        cda = check_range("drag_area", drag_area, 0.0, low_open=True, unit="m^2")
        rho = check_range("air_density", air_density, 0.0, low_open=True, unit="kg/m^3")
        return cls(
            sidecut_radius=sidecut_radius,
            drag_length=2.0 * m / (cda * rho),
            mass=m,
            ski_length=ski_length,
            gravity=gravity,
            name=name,
            citation=citation,
        )

    @property
    def sidecut_parameter(self) -> float:
        """K = R_sc / L_g [-] (eq. K-number)."""
        return self.sidecut_radius / self.drag_length

    @property
    def drag_coefficient(self) -> float:
        """κ = m / L_g = C_d A ρ / 2 [kg/m] (eq. i5)."""
        return self.mass / self.drag_length

    def scales(self, slope_deg: float) -> Scales:
        """The characteristic scales on a slope of angle α = ``slope_deg`` [deg]."""
        a = math.radians(
            check_range(
                "slope_deg", slope_deg, 0.0, 90.0, low_open=True, high_open=True, unit="deg"
            )
        )
        g = self.gravity
        v_sc = math.sqrt(g * self.sidecut_radius * math.cos(a))
        v_g = math.sqrt(g * self.drag_length * math.sin(a))
        return Scales(
            sidecut_radius=self.sidecut_radius,
            carving_speed=v_sc,
            carving_time=self.sidecut_radius / v_sc,
            drag_speed=v_g,
            drag_time=v_g / (g * math.sin(a)),
            drag_length=self.drag_length,
            speed_ratio=v_g / v_sc,
            gravity=g,
        )

    def parameters(self, slope_deg: float, friction: float = 0.04) -> ModelParameters:
        """The dimensionless parameters (α, μ, K) of this skier on a slope."""
        return ModelParameters(slope_deg, friction, self.sidecut_parameter)

    def check_consistent(self, parameters: ModelParameters) -> None:
        """Raise if ``parameters.sidecut_parameter`` is not this skier's R_sc/L_g."""
        K = self.sidecut_parameter
        if not math.isclose(parameters.sidecut_parameter, K, rel_tol=1e-9, abs_tol=1e-15):
            raise ParameterError(
                "sidecut_parameter",
                f"must equal R_sc/L_g = {K:.6g} of the skier ({self.sidecut_radius:g} m / "
                f"{self.drag_length:g} m), got {parameters.sidecut_parameter:.6g}",
            )
