"""The options of a run specification: one table of names, types, units, ranges and help.

Every front end describes a run with the same named options (``slope``,
``sidecut_radius``, ``v0_kmh``, ...: the command line's names with underscores).
:data:`OPTIONS` is the single table of them (type, unit, default, valid range, help and
the paper's symbol): the command line's options and help, the documentation's option
reference and the checks of :class:`carving.model.spec.RunSpec` come from it.

Errors name the option as the user wrote it in a mapping (``sidecut_radius``); the
command line renders the same :class:`OptionError` with its flag (``--sidecut-radius``).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from carving.model.balance import MAX_OFFSET_DEG
from carving.model.errors import ParameterError, check_choice, check_range, check_whole
from carving.model.parameters import MAX_ETA, MAX_FRICTION, SIDECUT_PARAMETER_RANGE
from carving.model.schedules import (
    PhaseSchedule,
    Schedule,
    TableSchedule,
    check_schedule,
    is_schedule_text,
    parse_schedule,
)
from carving.model.setup import MAX_SPEED, RunSetup
from carving.model.transitions import DEFAULT_LATERAL_RESISTANCE, LATERAL_RESISTANCE_RANGE

#: Longest straight crossover of a specification, in seconds and metres (a transition
#: between turns lasts tenths of a second; the model itself accepts up to 1000 T_sc).
MAX_TRANSITION_TIME_S = 60.0
MAX_TRANSITION_LENGTH_M = 1000.0

#: Valid range of the snow's critical shear stress S_c [N/mm²] and hardness H [N/mm³]: the
#: analysis layer's ``carving.analysis.inclination_limits.STRENGTH_RANGE`` (which this layer
#: may not import; tests/test_spec.py checks that the two agree).
SNOW_STRENGTH_RANGE = (1e-6, 1e3)

#: The preset of a specification that names none (the paper's 15° slalom run).
DEFAULT_PRESET = "15deg"


class OptionError(ParameterError):
    """A run option is bad: a one-line message naming the option and what is valid.

    Attributes
    ----------
    option : str
        The option's name in the table (``sidecut_radius``).
    requirement : str
        What is wrong and what is valid.
    mentions : tuple of str
        Other options named in ``requirement``, renamed by :meth:`render` too.
    """

    def __init__(self, option: str, requirement: str, mentions: Sequence[str] = ()) -> None:
        super().__init__(option, requirement)
        self.option = option
        self.mentions = tuple(mentions)

    def render(
        self, name: Callable[[str], str], mention: Callable[[str], str] | None = None
    ) -> str:
        """The message with the option shown as ``name(option)`` (e.g. a flag) and the
        options it mentions as ``mention(other)`` (default: ``name``)."""
        mention = mention or name
        text = self.requirement
        if not self.option:
            return text
        for other in sorted(self.mentions, key=len, reverse=True):
            text = replace_word(text, other, mention(other))
        return f"{name(self.option)} {text}"


class UnknownOptionError(OptionError):
    """A name that is not an option: ``unknown option 'x'; valid: ...``."""

    def __init__(self, name: str) -> None:
        names = list(OPTION_BY_NAME)
        # The table has grown past what one line can list: the first names, the closest
        # ones to what was typed, and where all of them are.
        close = difflib.get_close_matches(name, names, n=3)
        hint = f"; closest: {', '.join(close)}" if close else ""
        super().__init__(
            "",
            f"unknown option {name!r}; valid: {', '.join(names[:10])}, ... ({len(names)} in "
            f"all, listed in the docs' command-line page){hint}",
        )
        self.args = (self.requirement,)
        self.name = name

    def __str__(self) -> str:
        return self.requirement


def replace_word(text: str, word: str, new: str) -> str:
    """``text`` with ``word`` replaced where it stands alone (not inside another name)."""
    out, i = [], 0
    while (j := text.find(word, i)) >= 0:
        before = text[j - 1] if j > 0 else " "
        after = text[j + len(word)] if j + len(word) < len(text) else " "
        alone = not (before.isalnum() or before in "_-") and not (after.isalnum() or after == "_")
        out.append(text[i:j] + (new if alone else word))
        i = j + len(word)
    out.append(text[i:])
    return "".join(out)


def _preset_names() -> tuple[str, ...]:
    # Imported here: the presets build RunSetups, which load the compiled core, and the
    # table itself (help, documentation, web controls) needs none of that.
    from carving.model.presets import preset_names

    return tuple(preset_names())


def _root_policies() -> tuple[str, ...]:
    from carving.model.balance import RootPolicy

    return tuple(p.value for p in RootPolicy)


#: Names of the snow presets of :mod:`carving.analysis.inclination_limits` (the analysis
#: layer, which this module cannot import; ``tests/test_spec.py`` checks they agree).
SNOW_NAMES = ("race-track", "sledge")

_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


@dataclass(frozen=True)
class Option:
    """One named option of a run.

    Parameters
    ----------
    name : str
        Its name in mappings, TOML files and URLs; the flag is ``--`` + the name with
        dashes (``v0_kmh``: ``--v0-kmh``).
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"choice"`` or ``"text"`` (a line of text:
        a file name or a named shape).
    help : str
        What it sets, in a few words.  Other options are named between single
        backquotes (e.g. "with `mass`"), which the command line's help turns into
        their flags.
    symbol : str
        The paper's symbol of the quantity (empty if none).
    unit : str
        Unit of the value (empty: dimensionless or a name).
    default : object
        Its value in the default run (:data:`DEFAULT_PRESET`), or None when the
        option is off unless given.
    low, high : float or None
        Valid range of a number (None: unbounded); ``low_open``/``high_open`` exclude
        the end.  Ranges that depend on other options are checked when the run is
        built and described by ``range_note``.
    choices : tuple of str or callable
        Valid names of a choice (a callable is asked when first needed).
    group : str
        The group of the command line's help: ``preset``, ``slope``, ``terrain``,
        ``skier``, ``run``, ``limits`` or ``solver``.
    metavar : str
        Placeholder of the value in the command line's help.
    range_note : str
        The valid range in words when it depends on other options.
    schedulable : bool
        A number that may instead vary with β through the turn (a float option only):
        the value may also be a schedule (:mod:`carving.model.schedules`: text such as
        ``upper=1,lower=1.5`` or ``0:1,90:1.4,180:1``, a TOML table ``{upper = 1,
        lower = 1.5}`` or a list of ``[beta, value]`` pairs), each value in the range.
    """

    name: str
    kind: str
    help: str
    symbol: str = ""
    unit: str = ""
    default: object = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | Callable[[], tuple[str, ...]] = field(default=(), compare=False)
    group: str = "run"
    metavar: str = "X"
    range_note: str = ""
    schedulable: bool = False

    @property
    def flag(self) -> str:
        """The command-line flag: ``--`` and the name with dashes."""
        return "--" + self.name.replace("_", "-")

    def valid_choices(self) -> tuple[str, ...]:
        """The names a choice accepts."""
        return self.choices() if callable(self.choices) else self.choices

    def parse(self, value: object) -> Any:
        """``value`` converted with the option's type (strings too) and checked against
        its range; raises :class:`OptionError` naming the option."""
        try:
            if self.schedulable and _is_schedule(value):
                return self._parse_schedule(value)
            if self.kind == "float":
                try:
                    return check_range(
                        self.name,
                        value,
                        self.low,
                        self.high,
                        low_open=self.low_open,
                        high_open=self.high_open,
                        unit=self.unit,
                    )
                except ParameterError as err:
                    if self.schedulable:
                        raise OptionError(
                            self.name,
                            f"{err.requirement} (or a schedule: "
                            f"upper=X,lower=Y or BETA:X,BETA:X,...)",
                        ) from None
                    raise
            if self.kind == "int":
                assert self.low is not None and self.high is not None
                return check_whole(self.name, value, int(self.low), int(self.high))
            if self.kind == "bool":
                return self._parse_bool(value)
            if self.kind == "text":
                return _parse_text(self.name, value)
            names = self.valid_choices()
            if not isinstance(value, str):
                raise ParameterError(self.name, f"must be one of {', '.join(names)}, got {value!r}")
            return check_choice(self.name, value.strip(), names)
        except OptionError:
            raise
        except ParameterError as err:
            raise OptionError(self.name, err.requirement) from None

    def _parse_schedule(self, value: object) -> Schedule:
        """A schedule given as text, a table or pairs, every value in the range."""
        if isinstance(value, Mapping):
            unknown = sorted(set(map(str, value)) - {"upper", "lower"})
            if unknown or len(value) != 2:
                raise ParameterError(
                    self.name, f"per phase must be a table of upper and lower, got {dict(value)}"
                )
            value = PhaseSchedule(value["upper"], value["lower"])
        elif isinstance(value, (list, tuple)):
            if not all(isinstance(k, (list, tuple)) and len(k) == 2 for k in value):
                raise ParameterError(
                    self.name, f"as a table must be a list of [beta, value] pairs, got {value!r}"
                )
            value = TableSchedule(tuple(k[0] for k in value), tuple(k[1] for k in value))
        elif isinstance(value, str):
            value = parse_schedule(self.name, value)
        assert self.low is not None and self.high is not None
        return check_schedule(self.name, value, self.low, self.high, self.unit)

    def _parse_bool(self, value: object) -> bool:
        if isinstance(value, bool):
            return value
        text = str(value).strip().lower() if isinstance(value, (str, int)) else None
        if text in _TRUE:
            return True
        if text in _FALSE:
            return False
        raise OptionError(self.name, f"must be true or false, got {value!r}")

    def format(self, value: Any) -> str:
        """``value`` as text that :meth:`parse` turns back into the same value
        (``repr`` of a float is exact)."""
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, float):
            return repr(value)
        return str(value)  # a schedule: its text form

    def range_text(self) -> str:
        """The valid values in words, e.g. ``(0, 90)``, ``> 0``, ``one of a, b``."""
        if self.range_note:
            return self.range_note
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.valid_choices())
        lo, hi = self.low, self.high
        if self.kind == "int":
            return f"[{int(lo or 0)}, {int(hi or 0)}]"
        if lo is not None and hi is not None:
            left, right = ("(" if self.low_open else "["), (")" if self.high_open else "]")
            return f"{left}{_number(lo)}, {_number(hi)}{right}"
        if lo is not None:
            return f"> {_number(lo)}" if self.low_open else f">= {_number(lo)}"
        if hi is not None:
            return f"< {_number(hi)}" if self.high_open else f"<= {_number(hi)}"
        return "any number"

    def default_text(self) -> str:
        """The default in words (``-`` when the option is off unless given)."""
        if self.default is None:
            return "-"
        if isinstance(self.default, float):
            return _number(self.default)
        return self.format(self.default)


def _parse_text(name: str, value: object) -> str:
    """A non-empty line of text (a file name or a named shape)."""
    if not isinstance(value, str) or not value.strip() or "\n" in value or len(value) > 4096:
        raise OptionError(name, f"must be a non-empty line of text, got {value!r}")
    return value.strip()


def _number(x: float) -> str:
    return f"{x:g}"


def _is_schedule(value: object) -> bool:
    """Whether an option's value is meant as a schedule rather than a number."""
    if isinstance(value, (PhaseSchedule, TableSchedule, Mapping, list, tuple)):
        return True
    return isinstance(value, str) and is_schedule_text(value)


OPTIONS: tuple[Option, ...] = (
    Option(
        "preset",
        "choice",
        "the paper's run or skier+ski set (SL, GS, DH) the other options change",
        default=DEFAULT_PRESET,
        choices=_preset_names,
        group="preset",
        metavar="NAME",
    ),
    # --- slope and snow
    Option(
        "slope", "float", "slope angle", "α", "deg", 15.0, 0.0, 90.0, True, True,
        group="slope", metavar="DEG",
    ),
    Option(
        "mu", "float", "coefficient of dynamic friction", "μ", "", 0.04, 0.0, MAX_FRICTION,
        group="slope",
    ),
    # --- skier and skis
    Option(
        "K", "float", "dynamic sidecut parameter R_sc/L_g (eq. K-number); 0: no drag", "K",
        "", 0.0325, 0.0, SIDECUT_PARAMETER_RANGE[1], group="skier",
    ),
    Option(
        "sidecut_radius", "float", "ski sidecut radius", "R_sc", "m", 13.0, 0.0, None, True,
        group="skier", metavar="M",
    ),
    Option(
        "drag_length", "float", "aerodynamic length m/κ (eq. Lg)", "L_g", "m", 400.0, 0.0,
        None, True, group="skier", metavar="M",
    ),
    Option(
        "mass", "float", "skier mass", "m", "kg", 70.0, 0.0, None, True, group="skier",
        metavar="KG",
    ),
    Option(
        "drag_area", "float", "drag area; with `mass` and `air_density` gives L_g = 2m/(C_d A ρ)",
        "C_d A", "m^2", None, 0.0, None, True, group="skier", metavar="M2",
    ),
    Option(
        "air_density", "float", "air density, with `drag_area`", "ρ", "kg/m^3", 1.2, 0.0, None,
        True, group="skier", metavar="KG/M3",
    ),
    Option(
        "g", "float", "gravitational acceleration", "g", "m/s^2", 9.81, 0.0, None, True,
        group="skier", metavar="M/S2",
    ),
    Option(
        "ski_length", "float", "ski length (ski-bending and snow limits)", "l_ski", "m", 1.65,
        0.0, None, True, group="skier", metavar="M",
    ),
    # --- the run
    # --- terrain (docs/terrain.md)
    Option(
        "terrain", "text", "slope profile down the fall line: a CSV file (distance_m,"
        "elevation_m), a GPX track or a shape NAME[:key=value,...]", group="terrain",
        metavar="FILE|SHAPE",
        range_note="a .csv or .gpx file, or constant:DEG, gradient:from,to,length,at, "
        "knoll:height,length,at,slope, compression:depth,length,at,slope (key=value in deg "
        "and m; each also total=; docs/terrain.md)",
    ),
    Option(
        "flight", "bool", "follow the flight after a take-off over the `terrain` to the landing",
        default=False, group="terrain",
    ),
    Option("v0", "float", "initial speed", "v_ini", "V_sc", 0.57, 0.0, MAX_SPEED, True),
    Option(
        "v0_kmh", "float", "initial speed in km/h, instead of `v0`", "v_ini", "km/h", None, 0.0,
        None, True,
    ),
    Option(
        "beta0", "float", "initial traverse angle", "β_ini", "deg", 54.0, 0.0, 180.0, True,
        True, metavar="DEG",
    ),
    Option(
        "beta_end", "float", "traverse angle at which each turn ends", "β_fin", "deg", 162.0,
        0.0, None, True, metavar="DEG",
        range_note="(β_ini, 180) for linked turns, (β_ini, β_ini + 360] for one turn",
    ),
    Option("turns", "int", "number of turns", "", "", 20, 1, 10_000, metavar="N"),
    Option(
        "steering", "float", "steering angle of the transitions (eqs. str1, str2); 0: ideal",
        "Δβ", "deg", 0.0, 0.0, 90.0, False, True, metavar="DEG",
    ),
    Option(
        "transition_time", "float", "duration of a straight crossover on flat skis between "
        "turns, before the pivot (docs/transitions.md); 0: instantaneous", "", "s", None, 0.0,
        MAX_TRANSITION_TIME_S, metavar="S",
    ),
    Option(
        "transition_length", "float", "length of the straight crossover, instead of "
        "`transition_time`; 0: instantaneous", "", "m", None, 0.0, MAX_TRANSITION_LENGTH_M,
        metavar="M",
    ),
    Option(
        "lateral_resistance", "float", "skid the pivot by the steering angle: lateral "
        "resistance of the snow across the skis, a fraction of the normal force (typical "
        f"0.1-1, e.g. {DEFAULT_LATERAL_RESISTANCE:g}; docs/transitions.md); off: the "
        "instantaneous pivot of eq. str2", "C", "", None, *LATERAL_RESISTANCE_RANGE, True,
        metavar="C",
    ),
    Option(
        "eta", "float", "angulation ratio tan Ψ / tan Φ (eq. ang-1); a number, or a schedule "
        "through the turn, each value in range: upper=X,lower=Y (per phase) or BETA:X,... (a "
        "table, β in deg; docs: Angulation schedules)", "η", "", 1.0, 1.0, MAX_ETA,
        metavar="ETA|SCHEDULE", schedulable=True,
    ),
    Option(
        "angulation_offset", "float", "angulation offset: tan Ψ = tan Θ(0) + tan Φ (eq. ang-2); "
        "a number or a schedule of numbers in range, as for `eta`", "Θ(0)", "deg", 0.0, 0.0,
        MAX_OFFSET_DEG, metavar="DEG|SCHEDULE", schedulable=True,
    ),
    Option(
        "inside_load", "float", "fraction of the load on the inside ski (appendix LIS)", "a",
        "", None, 0.0, 1.0, metavar="A",
    ),
    Option(
        "stance_width", "float", "distance between the skis' inside edges, with `inside_load`",
        "w", "m", 0.25, 0.0, None, True, metavar="M",
    ),
    Option(
        "edge_to_cm", "float", "distance from the outside ski's edge to the CM, with `inside_load`",
        "L", "m", 1.0, 0.0, None, True, metavar="M",
    ),
    Option(
        "root", "choice", "root policy below the lower speed limit (the paper's 35° and steered "
        "runs need squared)", default="physical", choices=_root_policies, metavar="POLICY",
    ),
    # --- limits
    Option(
        "max_inclination", "float", "largest inclination |Φ|", "Φ_max", "deg", None, 0.0, 90.0,
        True, True, group="limits", metavar="DEG",
    ),
    Option(
        "max_g", "float", "largest g-force (eq. g-force)", "", "g", None, 0.0, None, True,
        group="limits",
    ),
    Option(
        "min_radius", "float", "smallest turn radius (ski bending)", "R", "R_sc", None, 0.0,
        1.0, True, True, group="limits",
    ),
    Option(
        "ski_bending", "bool", "end a turn when R falls to the ski length (appendix RBS)",
        default=False, group="limits",
    ),
    Option(
        "snow", "choice", "end a turn when this snow shears (eq. Phi-cond)", choices=SNOW_NAMES,
        group="limits", metavar="NAME",
    ),
    Option(
        "critical_shear", "float", "snow critical shear stress, with `hardness`, instead of `snow`",
        "S_c", "N/mm^2", None, *SNOW_STRENGTH_RANGE, group="limits", metavar="N/MM2",
    ),
    Option(
        "hardness", "float", "snow hardness, with `critical_shear`", "H", "N/mm^3", None,
        *SNOW_STRENGTH_RANGE, group="limits", metavar="N/MM3",
    ),
    # --- solver
    Option(
        "rtol", "float", "relative tolerance of the integrator", "", "", 1e-10, 1e-14, 1e-3,
        group="solver",
    ),
    Option(
        "samples", "int", "samples per turn, evenly spaced in β", "", "", 201, 2, 1_000_000,
        group="solver", metavar="N",
    ),
)  # fmt: skip

#: The options by name.
OPTION_BY_NAME: Mapping[str, Option] = {o.name: o for o in OPTIONS}

#: Options that are alternatives: giving one of a set (e.g. in a command line on top
#: of a file) drops the others; giving both in one mapping is an error.
ALTERNATIVES: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...] = (
    (("v0",), ("v0_kmh",)),
    (("drag_length",), ("drag_area", "air_density")),
    (("snow",), ("critical_shear", "hardness")),
    (("min_radius",), ("ski_bending",)),
    (("transition_time",), ("transition_length",)),
)

#: Options that need another one: (option, what it needs).
REQUIRES: tuple[tuple[str, str], ...] = (
    ("stance_width", "inside_load"),
    ("edge_to_cm", "inside_load"),
    ("air_density", "drag_area"),
    ("critical_shear", "hardness"),
    ("hardness", "critical_shear"),
    ("flight", "terrain"),
)


@dataclass(frozen=True)
class Ineffective:
    """Options that the run ignores when another option has a certain value: giving
    them then is refused, naming both (:func:`check_effective`).

    Parameters
    ----------
    options : tuple of str
        The options that have no effect.
    on : str
        The option whose value takes their effect away.
    when : callable
        True for a run (a :class:`carving.model.setup.RunSetup`) in which they have none.
    why : str
        The rest of the message after the option's name, naming ``on``.
    """

    options: tuple[str, ...]
    on: str
    when: Callable[[RunSetup], bool]
    why: str


def _no_steering(setup: RunSetup) -> bool:
    return all(setup.steering_after(i) == 0.0 for i in range(setup.turns - 1))


#: The options whose effect depends on another option's value, in one table (the
#: alternatives and the options that need another are :data:`ALTERNATIVES` and
#: :data:`REQUIRES`, checked on the options given).
INEFFECTIVE: tuple[Ineffective, ...] = (
    Ineffective(
        ("steering", "transition_time", "transition_length", "lateral_resistance"),
        "turns",
        lambda setup: setup.turns == 1,
        "has no effect with turns = 1: a single turn has no transition after it",
    ),
    Ineffective(
        ("lateral_resistance",),
        "steering",
        _no_steering,
        "has no effect with steering = 0: there is no pivot to skid (eq. str2); give steering > 0",
    ),
    Ineffective(
        ("stance_width", "edge_to_cm"),
        "inside_load",
        lambda setup: setup.balance.load == 0.0,
        "has no effect with inside_load = 0 (the loading term of appendix LIS is zero)",
    ),
)


def check_effective(given: Sequence[str], setup: RunSetup) -> None:
    """Raise :class:`OptionError` for an option in ``given`` that ``setup`` (the run the
    options describe) ignores (:data:`INEFFECTIVE`): a silent no-op would let a user
    believe it did something."""
    for rule in INEFFECTIVE:
        for name in rule.options:
            if name in given and rule.when(setup):
                raise OptionError(name, rule.why, (rule.on,))
