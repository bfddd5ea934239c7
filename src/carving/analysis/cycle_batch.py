"""The asymptotic turns of many runs at once: the fixed points of their turn maps, in parallel.

:func:`asymptotic_turns` gives, for a sequence of runs, what
:func:`carving.analysis.cycle.asymptotic_turn` gives for each (same definitions, same
tight solver options), with every turn of every run integrated by the compiled batch
core in parallel (:func:`carving.core.batch.run_many`, one call per step for all runs):

1. the run's own first turns (from its initial state) are the orbit ``v₁, v₂ = F(v₁),
   v₃ = F(v₂)`` of the turn map F (eqs. str1, str2; the left turn is the mirror image of
   the right one, so one map serves both);
2. a secant iteration on ``F(v) − v`` from the two orbit points ``(v₁, v₂ − v₁)``,
   ``(v₂, v₃ − v₂)`` (Aitken's extrapolation as its first step) refines the fixed point
   v* to ``|Δv| ≤ 1e-14 + 4 ε v`` (the tolerance of the per-run Brent refinement);
3. the multiplier ``F'(v*)`` by the same central difference as the per-run analysis;
4. the orbit continued until it ends within ``tolerance`` of v* (``turns_to_converge``,
   the same count as :func:`carving.analysis.cycle.turns_to_converge`);
5. the asymptotic turn itself, sampled, for its summary (Φ max, g max, R min, ⟨v⟩ and the
   force budget): one turn per run from v* cos Δβ.

A run whose orbit fails, whose iteration does not settle within
:data:`MAX_SECANT_STEPS`, whose fixed point is not stable (``|F'(v*)| ≥ 1``) or whose orbit
does not reach v* is handed to :func:`carving.analysis.cycle.asymptotic_turn` itself, which
scans the whole map: it finds an asymptotic turn the orbit missed, or says why there is
none.  So every result is that function's, to its tolerance; only ``fixed_points`` holds
just the asymptotic one where the iteration found it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from carving.analysis.cycle import (
    CONVERGENCE_TOLERANCE,
    MAX_MAP_SPEED,
    AsymptoticTurn,
    FixedPoint,
    TurnMap,
    _found_message,
    _prepare,
    _the_turn,
    asymptotic_turn,
)
from carving.core.batch import SERIAL_BELOW, run_many, run_many_serial
from carving.core.events import COMPLETED
from carving.core.schedule import stack_parameter_rows
from carving.model.errors import ParameterError
from carving.model.setup import MAX_TURNS, RunSetup

#: Most secant steps on F(v) − v before a run is handed to the per-run analysis.
MAX_SECANT_STEPS = 40
#: Turns of the run's own orbit that start the secant iteration.
ORBIT_START = 3
#: Absolute and relative step below which the secant iteration has converged (those of
#: the per-run Brent refinement, :func:`carving.analysis.roots.brentq`).
XTOL, RTOL = 1e-14, 4.0 * 2.220446049250313e-16


@dataclass(frozen=True, eq=False)
class _Maps:
    """The turn maps of n runs as arrays (one row per run)."""

    maps: list[TurnMap]
    params: np.ndarray
    beta_start: np.ndarray
    beta_end: np.ndarray
    cos_steering: np.ndarray
    beta_ini: np.ndarray
    v_ini: np.ndarray

    @classmethod
    def of(cls, setups: Sequence[RunSetup], maps: list[TurnMap]) -> _Maps:
        return cls(
            maps=maps,
            params=stack_parameter_rows([m.core_parameters for m in maps]),
            beta_start=np.array([m.beta_start for m in maps]),
            beta_end=np.array([m.beta_end for m in maps]),
            # math.cos, as TurnMap.evaluate does: the same start speeds to the last bit.
            cos_steering=np.array([math.cos(m.steering) for m in maps]),
            beta_ini=np.array([math.radians(s.initial_traverse_deg) for s in setups]),
            v_ini=np.array([s.initial_speed for s in setups]),
        )

    def turns(self, rows: np.ndarray, beta0: np.ndarray, u0: np.ndarray) -> np.ndarray:
        """End speeds [V_sc] of one turn of each run ``rows`` from (β₀, u₀ = v₀²) to β_fin;
        NaN where the turn does not complete."""
        m = len(rows)
        if m == 0:
            return np.empty(0)
        s = self.maps[0].solver
        kernel = run_many_serial if m < SERIAL_BELOW else run_many
        u, codes, _beta, _done = kernel(
            np.ascontiguousarray(self.params[rows]),
            np.ascontiguousarray(beta0),
            np.ascontiguousarray(u0),
            np.ascontiguousarray(self.beta_end[rows]),
            np.zeros(m),
            1,
            s.rtol,
            s.atol,
            s.max_step,
            s.max_steps,
        )
        return np.where(codes == COMPLETED, np.sqrt(np.maximum(u, 0.0)), np.nan)

    def apply(self, rows: np.ndarray, v_fin: np.ndarray) -> np.ndarray:
        """F(v_fin) of the runs ``rows`` (NaN where the next turn does not complete or
        ``v_fin`` is outside [0, 1e6], where the map is not evaluated)."""
        ok = (v_fin >= 0.0) & (v_fin <= MAX_MAP_SPEED)
        v = np.where(ok, v_fin, 0.0)
        out = self.turns(rows, self.beta_start[rows], (v * self.cos_steering[rows]) ** 2)
        return np.where(ok, out, np.nan)

    def first(self) -> np.ndarray:
        """End speed of each run's first turn, from its initial state (NaN if it fails)."""
        rows = np.arange(len(self.maps))
        return self.turns(rows, self.beta_ini, self.v_ini**2)


def _secant(maps: _Maps, orbit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fixed points v* from the orbits' first three points; NaN where the iteration fails.
    Also returns F(v*)."""
    n = orbit.shape[0]
    x0, x1 = orbit[:, 0].copy(), orbit[:, 1].copy()
    g0, g1 = orbit[:, 1] - orbit[:, 0], orbit[:, 2] - orbit[:, 1]
    f1 = orbit[:, 2].copy()
    star, f_star = np.full(n, np.nan), np.full(n, np.nan)
    active = np.isfinite(g0) & np.isfinite(g1)
    for _ in range(MAX_SECANT_STEPS):
        done = active & (g1 == 0.0)
        star[done], f_star[done] = x1[done], f1[done]
        active &= ~done
        rows = np.nonzero(active)[0]
        if rows.size == 0:
            break
        dg = g1[rows] - g0[rows]
        with np.errstate(divide="ignore", invalid="ignore"):
            x2 = x1[rows] - g1[rows] * (x1[rows] - x0[rows]) / dg
        f2 = maps.apply(rows, x2)
        g2 = f2 - x2
        bad = ~np.isfinite(g2)
        conv = ~bad & (np.abs(x2 - x1[rows]) <= XTOL + RTOL * np.abs(x2))
        star[rows[conv]], f_star[rows[conv]] = x2[conv], f2[conv]
        active[rows[bad | conv]] = False
        x0[rows], g0[rows] = x1[rows], g1[rows]
        x1[rows], g1[rows], f1[rows] = x2, g2, f2
    return star, f_star


def _multipliers(maps: _Maps, v: np.ndarray, f0: np.ndarray) -> np.ndarray:
    """F'(v) by the central difference of :func:`carving.analysis.cycle._multiplier`
    (one-sided where a neighbour's turn does not complete); NaN where neither completes."""
    rows = np.arange(len(v))
    h = 1e-6 * np.maximum(v, 1e-3)
    both = maps.apply(np.concatenate([rows, rows]), np.concatenate([v + h, np.maximum(v - h, 0.0)]))
    fp, fm = both[: len(v)], both[len(v) :]
    central = (fp - fm) / (2.0 * h)
    right = (fp - f0) / h
    left = (f0 - fm) / h
    return np.where(
        np.isfinite(fp) & np.isfinite(fm),
        central,
        np.where(np.isfinite(fp), right, np.where(np.isfinite(fm), left, np.nan)),
    )


def _converge_counts(
    maps: _Maps, orbit: np.ndarray, v_star: np.ndarray, tolerance: float
) -> np.ndarray:
    """Turns each run needs to end within ``tolerance`` of v* (as
    :func:`carving.analysis.cycle.turns_to_converge`); 0 where it never does."""
    n = len(v_star)
    count = np.zeros(n, dtype=np.int64)
    v = orbit[:, 0].copy()
    active = np.isfinite(v)
    for k in range(1, MAX_TURNS + 1):
        near = active & (np.abs(v - v_star) <= tolerance * v_star)
        count[near] = k
        active &= ~near
        rows = np.nonzero(active)[0]
        if rows.size == 0:
            break
        # The first orbit points are known already.
        nxt = (
            orbit[rows, k]
            if k < orbit.shape[1]
            else maps.apply(rows, np.minimum(v[rows], MAX_MAP_SPEED))
        )
        v[rows] = nxt
        active[rows[~np.isfinite(nxt)]] = False
    return count


def accepts(setup: RunSetup) -> bool:
    """True when :func:`asymptotic_turns` (and :func:`carving.analysis.cycle.asymptotic_turn`)
    take the run ``setup`` (linked turns ending before 180°)."""
    try:
        _prepare(setup, CONVERGENCE_TOLERANCE, None)
    except ParameterError:
        return False
    return True


def asymptotic_turns(
    setups: Sequence[RunSetup],
    *,
    tolerance: float = CONVERGENCE_TOLERANCE,
    with_turn: bool = True,
) -> list[AsymptoticTurn]:
    """The asymptotic turn of each run of ``setups``, computed together in parallel.

    Parameters
    ----------
    setups : sequence of RunSetup
        The runs (each as for :func:`carving.analysis.cycle.asymptotic_turn`: β_fin < 180°).
    tolerance : float
        Relative tolerance of ``turns_to_converge``, in (0, 0.5).
    with_turn : bool
        Also simulate each asymptotic turn with samples and summary.

    Returns
    -------
    list of AsymptoticTurn
        One per run, in order: what ``asymptotic_turn(setup, tolerance=tolerance,
        with_turn=with_turn)`` gives, to its tolerance.

    Raises
    ------
    ParameterError
        For a run :func:`carving.analysis.cycle.asymptotic_turn` refuses (the first one).
    """
    prepared = [_prepare(s, tolerance, None) for s in setups]
    if not prepared:
        return []
    tolerance = prepared[0][1]
    maps = _Maps.of(setups, [tm for tm, _tol in prepared])
    n = len(setups)
    orbit = np.full((n, ORBIT_START), np.nan)
    orbit[:, 0] = maps.first()
    for k in range(1, ORBIT_START):
        rows = np.nonzero(np.isfinite(orbit[:, k - 1]))[0]
        orbit[rows, k] = maps.apply(rows, np.minimum(orbit[rows, k - 1], MAX_MAP_SPEED))
    star, f_star = _secant(maps, orbit)
    found = np.isfinite(star) & (star > 0.0)
    rows = np.nonzero(found)[0]
    mult = np.full(n, np.nan)
    mult[rows] = _multipliers(_subset(maps, rows), star[rows], f_star[rows])
    found &= np.abs(mult) < 1.0
    counts = np.zeros(n, dtype=np.int64)
    rows = np.nonzero(found)[0]
    counts[rows] = _converge_counts(_subset(maps, rows), orbit[rows], star[rows], tolerance)
    # A run that does not reach v* may be drawn to another stable fixed point (or fail
    # first): the per-run scan decides.
    found &= counts > 0
    out: list[AsymptoticTurn] = []
    for i, setup in enumerate(setups):
        if not found[i]:
            out.append(asymptotic_turn(setup, tolerance=tolerance, with_turn=with_turn))
            continue
        tm = maps.maps[i]
        best = FixedPoint(float(star[i]), float(mult[i]))
        n_i = int(counts[i])
        out.append(
            AsymptoticTurn(
                exists=True,
                v_end=best.v_end,
                v_start=best.v_end * math.cos(tm.steering),
                multiplier=best.multiplier,
                turns_to_converge=n_i,
                tolerance=tolerance,
                reason=None,
                where_deg=None,
                message=_found_message(setup, best, n_i, tolerance, True),
                fixed_points=(best,),
                turn=_the_turn(setup, tm, best) if with_turn else None,
            )
        )
    return out


def _subset(maps: _Maps, rows: np.ndarray) -> _Maps:
    """The maps of the runs ``rows``."""
    return _Maps(
        maps=[maps.maps[int(i)] for i in rows],
        params=maps.params[rows],
        beta_start=maps.beta_start[rows],
        beta_end=maps.beta_end[rows],
        cos_steering=maps.cos_steering[rows],
        beta_ini=maps.beta_ini[rows],
        v_ini=maps.v_ini[rows],
    )
