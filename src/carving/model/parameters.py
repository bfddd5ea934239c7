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

# Ranges accepted at the API's edge.  They are far wider than any skier, ski, snow or
# planet, and narrow enough that every scale and every dimensional twin of a result
# (R_sc, V_sc, T_sc, V_g, T_g, 1/R_sc, ...) is a finite, non-zero double.
#: Slope angles α accepted [deg]: (0, 90) without the last micro-degree at each end.
SLOPE_RANGE_DEG = (1e-6, 90.0 - 1e-6)
#: Largest coefficient of friction μ [-] (snow has 0.01-0.2).
MAX_FRICTION = 10.0
#: Largest angulation ratio η [-] (the paper's is 1-2) of a balance law, a run and every
#: command: tan Ψ = 1000 tan Φ is Ψ = 89.94° at Φ = 45°, far past any skier, and small
#: enough that the closure's coefficients a' = η a, b' = η b + A and their squares stay
#: finite in the compiled core.
MAX_ETA = 1e3
#: Largest speed [V_sc] an analysis of the command line accepts.
MAX_SPEED = 1e6
#: Smallest non-zero and largest dynamic sidecut parameter K [-] (the paper's 0.003-0.1).
SIDECUT_PARAMETER_RANGE = (1e-12, 1e3)
#: Accepted ranges of the skier's dimensional parameters, with their units.
SKIER_RANGES: dict[str, tuple[float, float, str]] = {
    "sidecut_radius": (1e-3, 1e4, "m"),
    "drag_length": (1e-3, 1e9, "m"),
    "mass": (1e-3, 1e6, "kg"),
    "ski_length": (1e-3, 100.0, "m"),
    "gravity": (1e-3, 1e4, "m/s^2"),
    "drag_area": (1e-6, 100.0, "m^2"),
    "air_density": (1e-6, 100.0, "kg/m^3"),
}


def check_positive_in(name: str, value: object, low: float, high: float, unit: str = "") -> float:
    """A finite number > 0 (the physical requirement, checked first so that its message
    comes first) within the representable range [low, high]; return it as a float."""
    if type(value) is float and value > 0.0 and low <= value <= high:
        return value  # what both checks below return for it
    x = check_range(name, value, 0.0, low_open=True, unit=unit)
    return check_range(name, x, low, high, unit=unit)


def check_slope(value: object) -> float:
    """α [deg]: in (0, 90), and within :data:`SLOPE_RANGE_DEG` so that tan α, cos α
    and the scales are normal doubles."""
    low, high = SLOPE_RANGE_DEG
    if type(value) is float and low <= value <= high:
        return value  # inside (0, 90) too: what both checks below return for it
    x = check_range("slope_deg", value, 0.0, 90.0, low_open=True, high_open=True, unit="deg")
    if not low <= x <= high:
        raise ParameterError(
            "slope_deg", f"must be in [{low:g}, 90 - {90.0 - high:.0e}] [deg], got {x:.10g}"
        )
    return x


def check_friction(value: object) -> float:
    """μ: a finite number in [0, :data:`MAX_FRICTION`]."""
    if type(value) is float and 0.0 <= value <= MAX_FRICTION:
        return value  # what both checks below return for it
    x = check_range("friction", value, 0.0)
    return check_range("friction", x, 0.0, MAX_FRICTION)


def check_sidecut_parameter(value: object) -> float:
    """K: 0 (no drag) or in :data:`SIDECUT_PARAMETER_RANGE`."""
    low, high = SIDECUT_PARAMETER_RANGE
    if type(value) is float and (value == 0.0 or low <= value <= high):
        return value  # what the checks below return for it
    x = check_range("sidecut_parameter", value, 0.0)
    if x == 0.0 or low <= x <= high:
        return x
    raise ParameterError(
        "sidecut_parameter", f"must be 0 (no drag) or in [{low:g}, {high:g}], got {x:.6g}"
    )


def check_sidecut_parameter_with(
    K: object, *, drag_length: float | None = None, sidecut_radius: float | None = None
) -> float:
    """K, checked also for the dimension it implies with the other one given:
    R_sc = K L_g (or L_g = R_sc / K) must be in its range of :data:`SKIER_RANGES`.
    The error names ``sidecut_parameter``, the value the user gave."""
    k = check_sidecut_parameter(K)
    if k == 0.0:
        return k
    if drag_length is not None:
        name, value, formula = "sidecut_radius", k * drag_length, f"K L_g (L_g = {drag_length:g} m)"
    elif sidecut_radius is not None:
        name, value, formula = (
            "drag_length",
            sidecut_radius / k,
            f"R_sc/K (R_sc = {sidecut_radius:g} m)",
        )
    else:
        return k
    low, high, unit = SKIER_RANGES[name]
    if not low <= value <= high:
        symbol = "R_sc" if name == "sidecut_radius" else "L_g"
        raise ParameterError(
            "sidecut_parameter",
            f"must give {symbol} = {formula} in [{low:g}, {high:g}] [{unit}], got K = {k:.6g} "
            f"({symbol} = {value:.3g} {unit})",
        )
    return k


def check_skier_value(name: str, value: object) -> float:
    """A dimensional parameter of the skier in its range of :data:`SKIER_RANGES`."""
    low, high, unit = SKIER_RANGES[name]
    return check_positive_in(name, value, low, high, unit)


@dataclass(frozen=True)
class ModelParameters:
    """The three dimensionless parameters of the carving model.

    Parameters
    ----------
    slope_deg : float
        Slope angle α [deg], in [1e-6, 90 − 1e-6] (within (0, 90), away from the
        ends by a micro-degree so that tan α and cos α are normal doubles).
    friction : float
        Coefficient of dynamic snow friction μ [-], in [0, 10].
    sidecut_parameter : float
        Dynamic sidecut parameter K = R_sc/L_g (eq. K-number) [-], 0 (no drag) or
        in [1e-12, 1000].  It is the coefficient of the drag term of eq. DVDB.

    Raises
    ------
    ParameterError
        When a value is not a finite number in its range.
    """

    slope_deg: float
    friction: float = 0.04
    sidecut_parameter: float = 0.0325

    def __post_init__(self) -> None:
        object.__setattr__(self, "slope_deg", check_slope(self.slope_deg))
        object.__setattr__(self, "friction", check_friction(self.friction))
        object.__setattr__(
            self, "sidecut_parameter", check_sidecut_parameter(self.sidecut_parameter)
        )
        # tan α, read by the parameter vector and by both speed limits of every run (three
        # times a sweep point): computed once, as the frozen fields it follows from.
        object.__setattr__(self, "_tan_alpha", math.tan(math.radians(self.slope_deg)))

    @property
    def slope(self) -> float:
        """Slope angle α [rad]."""
        return math.radians(self.slope_deg)

    @property
    def tan_alpha(self) -> float:
        """tan α [-]."""
        return self._tan_alpha  # type: ignore[attr-defined]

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
        (eq. saturation-speed), or None when α ≤ α_min (no gliding at all) or
        K = 0 (no drag: the speed grows without bound)."""
        c = 1.0 - self.friction / self.tan_alpha
        if c <= 0.0 or self.sidecut_parameter == 0.0:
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
        Sidecut radius of the skis R_sc [m], in [0.001, 10000].
    drag_length : float
        Aerodynamic length L_g = m/κ with κ = C_d A ρ / 2 (eqs. i5, Lg) [m], in
        [0.001, 1e9], such that K = R_sc/L_g is in [1e-12, 1000].
        Use :meth:`from_drag` to compute it from mass, drag area and air density.
    mass : float
        Skier mass m [kg], in [0.001, 1e6] (needed for forces and snow limits only).
    ski_length : float
        Ski length l_ski [m], in [0.001, 100] (needed for the ski-bending and snow
        limits only).
    gravity : float
        Gravitational acceleration g [m/s²], in [0.001, 10000].
    name : str
        Short label, e.g. ``"SL"``.
    citation : str
        Where the values come from.

    Raises
    ------
    ParameterError
        When a value is not a finite number in its range (the ranges, far wider
        than any skier's, keep every scale a finite, non-zero number).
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
            object.__setattr__(self, name, check_skier_value(name, getattr(self, name)))
        low, high = SIDECUT_PARAMETER_RANGE
        K = self.sidecut_radius / self.drag_length
        if not low <= K <= high:
            raise ParameterError(
                "drag_length",
                f"must give K = R_sc/L_g in [{low:g}, {high:g}], got L_g = "
                f"{self.drag_length:g} m with R_sc = {self.sidecut_radius:g} m (K = {K:.3g})",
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
            R_sc [m], in [0.001, 10000].
        mass : float
            m [kg], in [0.001, 1e6].
        drag_area : float
            Drag area C_d·A [m²], in [1e-6, 100].
        air_density : float
            ρ [kg/m³], in [1e-6, 100].

        Raises
        ------
        ParameterError
            When a value is out of its range, or L_g is outside the range of
            ``drag_length`` (the message names ``drag_area``).
        """
        m = check_skier_value("mass", mass)
        cda = check_skier_value("drag_area", drag_area)
        rho = check_skier_value("air_density", air_density)
        L = 2.0 * m / (cda * rho)
        low, high, _ = SKIER_RANGES["drag_length"]
        if not low <= L <= high:
            raise ParameterError(
                "drag_area",
                f"must give L_g = 2m/(C_d A rho) in [{low:g}, {high:g}] [m], got {L:.3g} m "
                f"(m = {m:g} kg, C_d A = {cda:g} m^2, rho = {rho:g} kg/m^3)",
            )
        return cls(
            sidecut_radius=sidecut_radius,
            drag_length=L,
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
        """The characteristic scales on a slope of angle α = ``slope_deg`` [deg].

        Raises
        ------
        ParameterError
            When α is not in (0, 90) deg, or so close to 0 or 90 deg that a scale
            (V_g, T_g or V_sc, T_sc) is not a finite, non-zero number.
        """
        deg = check_slope(slope_deg)
        a = math.radians(deg)
        g = self.gravity
        sin_a, cos_a = math.sin(a), math.cos(a)
        v_sc = math.sqrt(g * self.sidecut_radius * cos_a)
        v_g = math.sqrt(g * self.drag_length * sin_a)
        values = (v_sc, v_g)
        if not all(math.isfinite(x) and x > 0.0 for x in values):
            raise ParameterError(
                "slope_deg",
                f"must be in (0, 90) [deg] far enough from 0 and 90 for the scales "
                f"V_sc, V_g of this skier to be non-zero, got {deg:.6g}",
            )
        scales = Scales(
            sidecut_radius=self.sidecut_radius,
            carving_speed=v_sc,
            carving_time=self.sidecut_radius / v_sc,
            drag_speed=v_g,
            # T_g = V_g/(g sin α) = sqrt(L_g/(g sin α)), without forming g sin α alone
            drag_time=math.sqrt(self.drag_length / g) / math.sqrt(sin_a),
            drag_length=self.drag_length,
            speed_ratio=v_g / v_sc,
            gravity=g,
        )
        if not all(math.isfinite(x) and x > 0.0 for x in scales.as_dict().values()):
            raise ParameterError(
                "slope_deg",
                f"must be in (0, 90) [deg] far enough from 0 and 90 for the scales "
                f"of this skier to be finite, got {deg:.6g}",
            )
        return scales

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
