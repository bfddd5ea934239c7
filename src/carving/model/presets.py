"""Published skier+ski sets and the paper's named runs.

Every preset is a function returning a fresh, validated object and carries
the citation of its values.  The paper is S. Komissarov, *Modelling of
carving turns in alpine skiing*, SportRxiv (2018), doi:10.31236/osf.io/u4ryc,
cited below as [K18].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from carving.model.balance import BalanceLaw, RootPolicy
from carving.model.errors import ParameterError
from carving.model.parameters import PAPER_DRAG_LENGTH, ModelParameters, SkierSki
from carving.model.setup import RunSetup
from carving.model.transitions import Transition

PAPER = "Komissarov 2018, SportRxiv, doi:10.31236/osf.io/u4ryc"

#: Friction coefficient of all the paper's runs (sec. "Ideal carving solutions").
PAPER_FRICTION = 0.04
#: β_ini = 0.3π and β_fin = 0.9π of the paper's runs [deg].
PAPER_INITIAL_TRAVERSE_DEG = 54.0
PAPER_TURN_END_DEG = 162.0


def slalom() -> SkierSki:
    """SL: R_sc = 13 m, L_g = 400 m, so K = 0.0325 ([K18] sec. "Ideal carving solutions").

    Mass 70 kg and ski length 1.65 m are the values of [K18] sec. "top-angle"
    and appendix RBS.
    """
    return SkierSki(
        13.0,
        PAPER_DRAG_LENGTH,
        mass=70.0,
        ski_length=1.65,
        name="SL",
        citation=f"{PAPER}, sec. 'Ideal carving solutions' (R_sc = 13 m, L_g = 400 m)",
    )


def giant_slalom() -> SkierSki:
    """GS: R_sc = 30 m, L_g = 400 m, so K = 0.075 ([K18] eq. alpha-c).

    The paper prints K = 0.0875 beside "30 m"; 30/400 = 0.075 is used here,
    consistent with the SL and DH values (13/400 and 50/400).  Ski length
    1.93 m is the FIS minimum for men's GS skis (FIS Specifications for
    Alpine Competition Equipment).
    """
    return SkierSki(
        30.0,
        PAPER_DRAG_LENGTH,
        mass=70.0,
        ski_length=1.93,
        name="GS",
        citation=f"{PAPER}, eq. alpha-c (R_sc = 30 m, L_g = 400 m; K = 30/400 = 0.075, "
        "the paper prints 0.0875)",
    )


def downhill() -> SkierSki:
    """DH: R_sc = 50 m, L_g = 400 m, so K = 0.125 ([K18] eq. alpha-c).

    Ski length 2.18 m is the FIS minimum for men's DH skis.
    """
    return SkierSki(
        50.0,
        PAPER_DRAG_LENGTH,
        mass=70.0,
        ski_length=2.18,
        name="DH",
        citation=f"{PAPER}, eq. alpha-c (R_sc = 50 m, L_g = 400 m)",
    )


def lind_sanders_downhill(sidecut_radius: float = 50.0) -> SkierSki:
    """The downhill skier of Lind & Sanders, *The Physics of Skiing* (2004):
    C_d = 0.5, A = 0.4 m², m = 80 kg, ρ = 1.2 kg/m³, so L_g = 667 m ([K18] eq. i8).

    ``sidecut_radius`` R_sc [m] takes the range of :class:`SkierSki`."""
    return SkierSki.from_drag(
        sidecut_radius,
        mass=80.0,
        drag_area=0.5 * 0.4,
        air_density=1.2,
        ski_length=2.18,
        name="DH-LS",
        citation="Lind & Sanders 2004, via " + PAPER + ", eq. i8",
    )


SKIER_PRESETS: dict[str, Callable[[], SkierSki]] = {
    "SL": slalom,
    "GS": giant_slalom,
    "DH": downhill,
}


@dataclass(frozen=True)
class RunPreset:
    """A named run of the paper: its setup, where it is described and what it shows."""

    name: str
    section: str
    figures: tuple[str, ...]
    summary: str
    build: Callable[[], RunSetup]

    def setup(self) -> RunSetup:
        """A fresh setup of this run."""
        return self.build()


def _paper_run(
    name: str,
    slope_deg: float,
    initial_speed: float,
    skier: Callable[[], SkierSki] = slalom,
    turns: int = 20,
    steering_deg: float = 0.0,
    root_policy: RootPolicy = RootPolicy.PHYSICAL,
) -> RunSetup:
    s = skier()
    return RunSetup(
        parameters=ModelParameters(slope_deg, PAPER_FRICTION, s.sidecut_parameter),
        initial_traverse_deg=PAPER_INITIAL_TRAVERSE_DEG,
        initial_speed=initial_speed,
        turn_end_deg=PAPER_TURN_END_DEG,
        turns=turns,
        transition=Transition(steering_deg),
        root_policy=root_policy,
        skier=s,
        name=name,
    )


def _turn360(name: str, offset: float, root_policy: RootPolicy) -> RunSetup:
    s = slalom()
    p = ModelParameters(5.0, PAPER_FRICTION, s.sidecut_parameter)
    # v_ini = 0.5 V_g = 0.5 Sr V_sc ([K18] sec. "The effect of angulation").
    return RunSetup(
        parameters=p,
        initial_traverse_deg=PAPER_INITIAL_TRAVERSE_DEG,
        initial_speed=0.5 * p.speed_ratio,
        turn_end_deg=PAPER_INITIAL_TRAVERSE_DEG + 360.0,
        turns=1,
        balance=BalanceLaw(1.0, offset),
        root_policy=root_policy,
        skier=s,
        name=name,
    )


RUN_PRESETS: dict[str, RunPreset] = {
    p.name: p
    for p in (
        RunPreset(
            "5deg",
            "Flat slope",
            ("fig-tr-r1", "fig-r1"),
            "alpha = 5 deg, v_ini = 0.49 V_sc: slow convergence to an asymptotic turn",
            lambda: _paper_run("5deg", 5.0, 0.49),
        ),
        RunPreset(
            "15deg",
            "Moderately steep slope (sec. mss)",
            ("fig-tr-r2", "fig-r2"),
            "alpha = 15 deg, v_ini = 0.57 V_sc: J-shaped turns, converged by the 4th turn",
            lambda: _paper_run("15deg", 15.0, 0.57),
        ),
        RunPreset(
            "35deg",
            "Steep slope (sec. sslope)",
            ("fig-tr-r3", "fig-r3"),
            "alpha = 35 deg, v_ini = 0.46 V_sc: no balance before the fall line of turn 2 "
            "(squared root policy, as the paper integrates it)",
            lambda: _paper_run("35deg", 35.0, 0.46, root_policy=RootPolicy.SQUARED),
        ),
        RunPreset(
            "20deg-steered-45",
            "The effect of steering",
            ("fig-tr-r4", "fig-r4"),
            "alpha = 20 deg, steering 45 deg, v_ini = 1/3 V_sc: converges to an asymptotic "
            "turn (squared root policy)",
            lambda: _paper_run(
                "20deg-steered-45",
                20.0,
                1.0 / 3.0,
                steering_deg=45.0,
                root_policy=RootPolicy.SQUARED,
            ),
        ),
        RunPreset(
            "20deg-steered-30",
            "The effect of angulation (fig-tr-a)",
            ("fig-tr-a",),
            "alpha = 20 deg, steering 30 deg, v_ini = 1/3 V_sc (squared root policy)",
            lambda: _paper_run(
                "20deg-steered-30",
                20.0,
                1.0 / 3.0,
                steering_deg=30.0,
                root_policy=RootPolicy.SQUARED,
            ),
        ),
        RunPreset(
            "13deg-SL",
            "The approximate similarity of carving runs",
            ("fig-tr-comb", "fig-comb"),
            "alpha = 13 deg with SL skis (K = 0.0325)",
            lambda: _paper_run("13deg-SL", 13.0, 0.57, slalom),
        ),
        RunPreset(
            "13deg-GS",
            "The approximate similarity of carving runs",
            ("fig-tr-comb", "fig-comb"),
            "alpha = 13 deg with GS skis (K = 0.075)",
            lambda: _paper_run("13deg-GS", 13.0, 0.57, giant_slalom),
        ),
        RunPreset(
            "13deg-DH",
            "The approximate similarity of carving runs",
            ("fig-tr-comb", "fig-comb"),
            "alpha = 13 deg with DH skis (K = 0.125)",
            lambda: _paper_run("13deg-DH", 13.0, 0.57, downhill),
        ),
        RunPreset(
            "360-stacked",
            "The effect of angulation",
            ("fig-a",),
            "360 deg turn, alpha = 5 deg, v_ini = 0.5 V_g, A = 0: the speed falls to zero just "
            "short of the summit (squared root policy; the physical one ends it at beta = 327 deg)",
            lambda: _turn360("360-stacked", 0.0, RootPolicy.SQUARED),
        ),
        RunPreset(
            "360-angulated",
            "The effect of angulation",
            ("fig-a",),
            "360 deg turn, alpha = 5 deg, v_ini = 0.5 V_g, A = tan 30 deg: completes it",
            lambda: _turn360("360-angulated", math.tan(math.radians(30.0)), RootPolicy.PHYSICAL),
        ),
    )
}

#: The run of ``carving run`` without options: the paper's 15° slalom run.
DEFAULT_RUN = "15deg"


def run_preset(name: str) -> RunSetup:
    """The setup of the paper's run called ``name`` (see :data:`RUN_PRESETS`; any case)."""
    for key, preset in RUN_PRESETS.items():
        if isinstance(name, str) and key.lower() == name.lower():
            return preset.setup()
    raise ParameterError("preset", f"must be one of {', '.join(preset_names())}, got {name!r}")


def skier_preset(name: str) -> SkierSki:
    """The skier+ski set called ``name``: SL, GS or DH (any case)."""
    for key, build in SKIER_PRESETS.items():
        if isinstance(name, str) and key.lower() == name.lower():
            return build()
    raise ParameterError("preset", f"must be one of {', '.join(SKIER_PRESETS)}, got {name!r}")


def preset_names() -> list[str]:
    """All preset names: the skier+ski sets, then the runs."""
    return list(SKIER_PRESETS) + list(RUN_PRESETS)
