"""Balance laws whose angulation varies through the turn: η(β) and A(β) in the compiled core.

A balance schedule makes the angulation ratio η (eq. ang-1) and the angulation offset A
(eq. ang-2) of the law ``tan Ψ = η tan Φ + A + λ sec Ψ`` functions of the traverse angle
β.  Both are piecewise linear in β over one revolution [0, 2π): constant pieces for a
law per phase (Upper-C and Lower-C), linear pieces for a table.  The compiled core sees
the two as one list of *segments* ``[β_k, β_k+1]`` on which both are linear; their ends
are the breakpoints, where the law jumps (a per-phase switch) or has a kink (a knot of a
table).  The integrator lands on every breakpoint (:mod:`carving.core.turn`) and, while
it steps inside a segment, *pins* that segment, so that every stage of a step uses the
same smooth law even where a stage sits on the segment's end.

The table follows the fixed parameters in the parameter vector p, at the index
``p[P_SCHEDULE]`` (:mod:`carving.core.system`); its layout, from that index ``s``::

    p[s]                  m, the number of segments
    p[s + 1]              the pinned segment (−1: the segment that contains β)
    p[s + 2]              1 where the integrator must land on the breakpoints, else 0
    p[s + 3 : s + 4 + m]  β_0 = 0 < β_1 < ... < β_m = 2π [rad]
    then per segment k    η at β_k, η at β_k+1, A at β_k, A at β_k+1

Where a segment is constant its values are returned as they are, bit for bit the
constant law's, so a schedule that is constant everywhere reproduces the constant law
exactly.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from carving.core.jit import formula

TWO_PI = 2.0 * math.pi

_M = 0  #: offset of the segment count
_PIN = 1  #: offset of the pinned segment
_CUTS = 2  #: offset of the flag "land on the breakpoints"
_BREAKS = 3  #: offset of β_0

#: A piece of a scheduled quantity: (β_start, β_end [deg], value at start, value at end).
Piece = tuple[float, float, float, float]


@formula
def _segment_of(p: np.ndarray, s: int, phase: float, forward: bool) -> int:
    """The segment that contains ``phase`` ∈ [0, 2π).  On a breakpoint: the segment that
    ends there (the law the skier comes from), or with ``forward`` the one that starts
    there (the law a turn starting there steps in)."""
    m = int(p[s + _M])
    k = 0
    while k < m - 1 and (
        phase > p[s + _BREAKS + k + 1] or (forward and phase == p[s + _BREAKS + k + 1])
    ):
        k += 1
    return k


@formula
def scheduled_balance(cb: float, sb: float, p: np.ndarray, s: int) -> tuple[float, float]:
    """``(η, A)`` of the balance schedule whose table starts at ``p[s]``, at the β with
    cos β ``cb`` and sin β ``sb``.

    β is taken as ``atan2(sb, cb)`` in [0, 2π).  In the pinned segment (while the
    integrator steps inside it) β is moved by whole turns to within π of the segment's
    middle, so that its ends evaluate on the segment's own line; otherwise the segment
    is the one that contains β, and on a breakpoint the one that ends there (so that a
    turn that ends on a breakpoint is reported with the law it ended in).  A constant
    segment (every piece of a law per phase) needs no β: its values are returned as
    they are.
    """
    k = int(p[s + _PIN])
    m = int(p[s + _M])
    beta = -1.0  # not yet computed
    if k < 0:
        k = 0
        if m > 1:
            beta = _phase(cb, sb)
            k = _segment_of(p, s, beta, False)
    v = s + _BREAKS + m + 1 + 4 * k
    eta0, eta1, off0, off1 = p[v], p[v + 1], p[v + 2], p[v + 3]
    if eta0 == eta1 and off0 == off1:
        return eta0, off0
    if beta < 0.0:
        beta = _phase(cb, sb)
    lo = p[s + _BREAKS + k]
    hi = p[s + _BREAKS + k + 1]
    mid = 0.5 * (lo + hi)
    if beta < mid - math.pi:
        beta += TWO_PI
    elif beta > mid + math.pi:
        beta -= TWO_PI
    t = (beta - lo) / (hi - lo)
    return eta0 + (eta1 - eta0) * t, off0 + (off1 - off0) * t


@formula
def _phase(cb: float, sb: float) -> float:
    """β in [0, 2π) from cos β and sin β."""
    beta = math.atan2(sb, cb)
    return beta + TWO_PI if beta < 0.0 else beta


@formula
def lands_on_breakpoints(p: np.ndarray, s: int) -> bool:
    """Whether the integrator must land on the schedule's breakpoints (False for a
    schedule that is constant everywhere)."""
    return p[s + _CUTS] != 0.0


@formula
def first_segment(p: np.ndarray, s: int, beta: float) -> tuple[int, float]:
    """``(k, base)``: the segment in which a turn starting at β [rad] steps first, and
    the whole turns ``base = 2π n`` below β (β − base in [0, 2π))."""
    base = TWO_PI * math.floor(beta / TWO_PI)
    phase = beta - base
    if phase >= TWO_PI:  # rounding of the floor: β just below a whole turn
        phase -= TWO_PI
        base += TWO_PI
    return _segment_of(p, s, phase, True), base


@formula
def segment_end(p: np.ndarray, s: int, k: int, base: float) -> float:
    """β [rad] at the end of segment k of the turn whose revolution starts at ``base``."""
    return base + p[s + _BREAKS + k + 1]


@formula
def next_segment(p: np.ndarray, s: int, k: int, base: float) -> tuple[int, float]:
    """The segment after k, and its revolution's base (the last wraps to the first)."""
    if k + 1 < int(p[s + _M]):
        return k + 1, base
    return 0, base + TWO_PI


@formula
def pin_segment(p: np.ndarray, s: int, k: int) -> None:
    """Evaluate the schedule on segment k until pinned anew (−1: by β)."""
    p[s + _PIN] = float(k)


# --- building the table (Python) ----------------------------------------------------------------


def _value_on(pieces: Sequence[Piece], lo: float, hi: float) -> tuple[float, float]:
    """Values at ``lo`` and ``hi`` [deg] of the piece that covers [lo, hi]."""
    for a, b, va, vb in pieces:
        if a <= lo and hi <= b:
            slope = (vb - va) / (b - a)
            start = va if lo == a else va + slope * (lo - a)
            end = vb if hi == b else va + slope * (hi - a)
            return start, end
    raise ValueError(f"no piece covers [{lo}, {hi}]")


def _same_line(left: tuple[float, ...], right: tuple[float, ...]) -> bool:
    """Whether two neighbouring segments (lo, hi, η₀, η₁, A₀, A₁) lie on one line each."""
    lo, mid, hi = left[0], left[1], right[1]
    for j in (2, 4):
        if left[j + 1] != right[j]:
            return False  # a jump
        s1 = (left[j + 1] - left[j]) / (mid - lo)
        s2 = (right[j + 1] - right[j]) / (hi - mid)
        if not math.isclose(s1, s2, rel_tol=1e-12, abs_tol=1e-15):
            return False  # a kink
    return True


def schedule_table(eta_pieces: Sequence[Piece], offset_pieces: Sequence[Piece]) -> np.ndarray:
    """The core's table of a balance schedule (see the module docstring).

    Parameters
    ----------
    eta_pieces, offset_pieces : sequence of (β_start, β_end, value_start, value_end)
        η and A as linear pieces [deg, -] that cover [0, 360] without gaps, in order.
        A constant quantity is the one piece ``(0, 360, c, c)``.

    Returns
    -------
    ndarray
        The table, with no segment pinned.  Neighbouring segments on which both
        quantities lie on one line are merged, so that the integrator lands only where
        the law jumps or has a kink.
    """
    cuts = sorted({b for a, b, _, _ in (*eta_pieces, *offset_pieces)} | {0.0})
    segments: list[tuple[float, ...]] = []
    for lo, hi in itertools.pairwise(cuts):
        e0, e1 = _value_on(eta_pieces, lo, hi)
        a0, a1 = _value_on(offset_pieces, lo, hi)
        seg: tuple[float, ...] = (lo, hi, e0, e1, a0, a1)
        if segments and _same_line(segments[-1], seg):
            prev = segments[-1]
            segments[-1] = (prev[0], hi, prev[2], e1, prev[4], a1)
        else:
            segments.append(seg)
    m = len(segments)
    constant = m == 1 and segments[0][2] == segments[0][3] and segments[0][4] == segments[0][5]
    table = np.empty(_BREAKS + m + 1 + 4 * m)
    table[_M] = m
    table[_PIN] = -1.0
    table[_CUTS] = 0.0 if constant else 1.0
    table[_BREAKS] = 0.0
    for k, (_lo, hi, *values) in enumerate(segments):
        table[_BREAKS + k + 1] = math.radians(hi)
        table[_BREAKS + m + 1 + 4 * k : _BREAKS + m + 5 + 4 * k] = values
    return table


def append_schedule(p: np.ndarray, table: np.ndarray, slot: int) -> np.ndarray:
    """``p`` (one vector) with ``table`` appended and its start written to ``p[slot]``."""
    out = np.concatenate([p, table])
    out[slot] = float(p.shape[0])
    return out


def stack_parameter_rows(vectors: Sequence[np.ndarray]) -> np.ndarray:
    """Parameter vectors as the rows of one array for :func:`carving.core.batch.run_many`.

    A vector with a balance schedule is longer than one without, and schedules differ in
    length: each row is padded with zeros to the longest (the tables are found from each
    row's own ``p[P_SCHEDULE]``, so the padding is never read).
    """
    width = max((v.shape[-1] for v in vectors), default=0)
    out = np.zeros((len(vectors), width))
    for i, v in enumerate(vectors):
        out[i, : v.shape[-1]] = v
    return out
