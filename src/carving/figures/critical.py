"""The critical slope gradient against the snow friction: fig-cgrad (sec. "sec:gradient").

For Φ_c = 70°, the steepest slope whose asymptotic turn keeps Φ ≤ Φ_c, as
``tan α_c`` against μ, for SL (K = 0.0325) and DH (K = 0.125) skis: the
analytic estimate of eq. cr-angle with the paper's substitution β ≈ 2,
Ψ ≈ 66° (solid lines), the numerical values at μ = 0.04, 0.07, 0.10
(markers, :func:`carving.analysis.critical.critical_table`) and their linear
fits ``tan α_c = p μ + q`` (dashed, eqs. cr-angle-SL, cr-angle-DH).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from carving.analysis.critical import (
    DEFAULT_CRITICAL_INCLINATION_DEG,
    critical_gradient_analytic,
    critical_table,
)
from carving.figures.base import PaperFigure
from carving.plotting.palette import ski_class_colour
from carving.plotting.style import styled

#: (name, K) of the two skis of fig-cgrad.
SKIS: tuple[tuple[str, float], ...] = (("SL", 0.0325), ("DH", 0.125))
#: The friction coefficients of the numerical runs (sec. "sec:gradient").
FRICTIONS = (0.04, 0.07, 0.10)
#: Range of μ of the lines [-].
FRICTION_RANGE = (0.02, 0.12)


@styled
def fig_cgrad(critical_inclination_deg: float = DEFAULT_CRITICAL_INCLINATION_DEG) -> PaperFigure:
    """fig-cgrad: tan α_c against μ, analytic (solid), numerical (markers), fitted (dashed).

    Parameters
    ----------
    critical_inclination_deg : float
        Φ_c [deg]; the paper's 70° by default.

    Returns
    -------
    PaperFigure
        ``data["points"]``: the numerical ``(ski, K, mu, alpha_c_deg,
        tan_alpha_c, phi_max_deg)``; ``data["fits"]``: per ski ``slope`` p,
        ``intercept`` q and ``rms_residual``; ``data["analytic"]``: α_c of
        eq. cr-angle [deg] at the same μ.
    """
    table = critical_table(
        [K for _n, K in SKIS], list(FRICTIONS), critical_inclination_deg=critical_inclination_deg
    )
    fig = Figure(figsize=(4.6, 3.4), layout="constrained")
    ax = fig.subplots()
    mu = np.linspace(*FRICTION_RANGE, 100)
    points: list[dict[str, Any]] = []
    fits: dict[str, Any] = {}
    analytic: dict[str, list[float]] = {}
    for i, (name, K) in enumerate(SKIS):
        colour = ski_class_colour(name)
        tan_analytic = [math.tan(math.radians(critical_gradient_analytic(K, float(m)))) for m in mu]
        ax.plot(mu, tan_analytic, "-", color=colour, label=rf"{name} ($K = {K:g}$): eq. (cr-angle)")
        analytic[name] = [critical_gradient_analytic(K, m) for m in FRICTIONS]
        rows = [r for r in table.rows if r.sidecut_parameter == K and r.alpha_c_deg is not None]
        for r in rows:
            assert r.alpha_c_deg is not None
            points.append(
                {
                    "ski": name,
                    "K": K,
                    "mu": r.friction,
                    "alpha_c_deg": r.alpha_c_deg,
                    "tan_alpha_c": math.tan(math.radians(r.alpha_c_deg)),
                    "phi_max_deg": r.phi_max_deg,
                }
            )
        ax.plot(
            [p["mu"] for p in points if p["ski"] == name],
            [p["tan_alpha_c"] for p in points if p["ski"] == name],
            "o" if i == 0 else "s",
            color=colour,
            markersize=4.5,
            label=f"{name}: numerical",
        )
        fit = table.fits.get(K)
        if fit is not None:
            ax.plot(
                mu,
                fit.slope * mu + fit.intercept,
                "--",
                color=colour,
                label=rf"{name}: fit $\tan\alpha_\mathrm{{c}} = {fit.slope:.3f}\,\mu"
                rf" {fit.intercept:+.4f}$",
            )
            fits[name] = fit.to_dict()
    ax.set_xlim(*FRICTION_RANGE)
    ax.set_xlabel(r"friction coefficient $\mu$ [–]")
    ax.set_ylabel(r"critical gradient $\tan\alpha_\mathrm{c}$ [–]")
    right = ax.secondary_yaxis(
        "right",
        functions=(
            lambda t: np.degrees(np.arctan(t)),
            lambda d: np.tan(np.radians(d)),
        ),
    )
    right.set_ylabel(r"$\alpha_\mathrm{c}$ [deg]")
    ax.tick_params(right=False, which="both")
    ax.legend(loc="upper left")
    data = {
        "critical_inclination_deg": critical_inclination_deg,
        "points": points,
        "fits": fits,
        "analytic": analytic,
    }
    return PaperFigure("fig-cgrad", fig, data)
