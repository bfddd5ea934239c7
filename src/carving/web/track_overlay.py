"""A measured track uploaded to the page, overlaid on the runs.

The page's upload control sends the file as a base64 ``data:`` URL.  It is refused above
:data:`MAX_UPLOAD_BYTES`, written to a temporary directory under its own name (the reader
takes the format from the suffix or the content) and analysed by
:func:`carving.tracks.analysis.analyse_track`.  What the page keeps (in a store, as plain
lists) is the measured path in the slope frame of :mod:`carving.tracks.slope` (x across
the slope, y down the fall line [m]: the model's frame) and, per turn, the measured β,
R [m], v [km/h], the inclination Φ the balance implies (eq. turn-phi) and the g-force,
thinned to at most :data:`MAX_POINTS` points in all.  The panels show R and v in the
current run's units (R_sc, V_sc), so the overlay is converted when drawn.

:mod:`carving.tracks` is imported only when a file is uploaded: without the ``tracks``
extra the page says which one to install.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import importlib
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from carving.model.errors import ParameterError
from carving.model.parameters import KMH_PER_MS
from carving.plotting.palette import TRACK_OVERLAY_COLOUR
from carving.web.figures import panel_axes

#: Largest track file accepted [bytes] (a GPX of a day's skiing at 1 Hz is a few MB).
MAX_UPLOAD_BYTES = 8 * 1024 * 1024
#: Most points of the measured track kept for drawing (all turns together).
MAX_POINTS = 2500
#: The legend's name of the overlay.
LABEL = "measured track"


def decode_upload(contents: str, filename: str | None) -> tuple[str, bytes]:
    """The file's name (without directories) and bytes from the upload's ``data:`` URL.

    Raises
    ------
    ParameterError
        When the upload is larger than :data:`MAX_UPLOAD_BYTES`, empty or not base64.
    """
    name = Path(filename or "track").name or "track"
    _head, sep, body = contents.partition(",")
    if not sep:
        raise ParameterError(name, "is not an uploaded file (no data)")
    # base64 holds 3 bytes in 4 characters: refuse before decoding a huge upload
    if len(body) * 3 // 4 > MAX_UPLOAD_BYTES:
        raise ParameterError(
            name,
            f"is too large: at most {MAX_UPLOAD_BYTES // (1024 * 1024)} MB of track can be "
            f"uploaded, got about {len(body) * 3 / 4 / (1024 * 1024):.1f} MB",
        )
    try:
        data = base64.b64decode(body, validate=True)
    except (binascii.Error, ValueError):
        raise ParameterError(name, "is not an uploaded file (its data is not base64)") from None
    if not data:
        raise ParameterError(name, "is empty")
    return name, data


def _import_tracks() -> Any:
    try:
        return importlib.import_module("carving.tracks.analysis")
    except ImportError:
        raise ParameterError(
            "track", "upload needs the tracks extra: pip install -e '.[tracks]'"
        ) from None


def overlay_of(contents: str, filename: str | None) -> dict[str, Any]:
    """The overlay (a JSON-able mapping) of an uploaded track.

    Raises
    ------
    ParameterError
        When the upload is refused or the file is not a track that can be analysed
        (:class:`carving.tracks.errors.TrackError`, with one line saying why).
    """
    name, data = decode_upload(contents, filename)
    analysis = _import_tracks()
    with tempfile.TemporaryDirectory(prefix="carving-track-") as folder:
        path = Path(folder) / name
        path.write_bytes(data)
        result = analysis.analyse_track(path)
    return overlay_from(result, hashlib.sha256(data).hexdigest()[:16])


def overlay_from(result: Any, key: str) -> dict[str, Any]:
    """The overlay of a :class:`carving.tracks.analysis.TrackAnalysis`: the measured path
    and each turn's β [deg], R [m], v [km/h], Φ [deg] and g-force [g], thinned evenly."""
    from carving.tracks.turns import implied_inclination, traverse_angle

    kin = result.kinematics
    stride = max(1, math.ceil(len(kin) / MAX_POINTS))
    turns = []
    for i, (a, b, sign) in enumerate(result.segmentation.spans()):
        sl = slice(a, b, stride)
        beta = traverse_angle(kin.heading[a:b], sign)[::stride]
        phi, _g = implied_inclination(
            kin.speed[sl], kin.curvature[sl], beta, kin.slope_deg[sl], kin.gravity
        )
        turns.append({
            "index": i + 1,
            "beta_deg": _listed(np.degrees(beta)),
            "R_m": _listed(kin.radius[sl]),
            "v_kmh": _listed(kin.speed[sl] * KMH_PER_MS),
            "phi_deg": _listed(np.degrees(phi)),
            "g_force": _listed(kin.g_force[sl]),
        })  # fmt: skip
    return {
        "key": key,
        "name": result.track.name,
        "x_m": _listed(kin.x[::stride]),
        "y_m": _listed(kin.y[::stride]),
        "turns": turns,
        "summary": summary_text(result),
    }


def _listed(values: np.ndarray) -> list[float | None]:
    """An array as a JSON list: a non-finite value (R of a straight stretch) as a gap."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


def summary_text(result: Any) -> str:
    """What was read, in one line: file, points, duration, rate, slope and turns."""
    r = result.track.report
    gaps = f", {len(r.gaps)} gaps" if r.gaps else ""
    return (
        f"Track {result.track.name} ({r.format.upper()}): {r.points} points over "
        f"{r.duration_s:.1f} s at {r.sampling_rate_hz:.3g} Hz{gaps}; slope "
        f"{result.slope.slope_deg:.1f}°; {len(result.turns)} turns."
    )


def _gapped(parts: list[list[float | None]]) -> list[float | None]:
    """Lists joined with a gap (None) between them."""
    out: list[float | None] = []
    for p in parts:
        out.extend([*p, None])
    return out


def trajectory_traces(overlay: dict[str, Any]) -> list[dict[str, Any]]:
    """The measured path in the trajectory view's axes (down the fall line across the
    page, across the slope up it) [m]."""
    return [{
        "type": "scatter", "x": overlay["y_m"], "y": overlay["x_m"], "mode": "lines",
        "name": f"{LABEL}: {overlay['name']}", "legendgroup": "track",
        "line": {"color": TRACK_OVERLAY_COLOUR, "width": 2.0},
        "hovertemplate": "y = %{x:.1f} m<br>x = %{y:.1f} m<extra>%{fullData.name}</extra>",
        "meta": {"track": overlay["key"]},
    }]  # fmt: skip


def panel_traces(overlay: dict[str, Any], scales: Any) -> list[dict[str, Any]]:
    """The measured R, v, Φ and g-force against β on the four panels: R and v in the
    current run's R_sc and V_sc (not drawn when the run has no skier to give them)."""
    turns = overlay["turns"]
    beta = _gapped([t["beta_deg"] for t in turns])
    columns: list[tuple[int, list[float | None]]] = []
    if scales is not None:
        for k, col, unit in ((0, "R_m", scales.sidecut_radius),
                             (1, "v_kmh", scales.carving_speed_kmh)):  # fmt: skip
            scaled = [[None if v is None else v / unit for v in t[col]] for t in turns]
            columns.append((k, _gapped(scaled)))
    columns += [(2, _gapped([t["phi_deg"] for t in turns])),
                (3, _gapped([t["g_force"] for t in turns]))]  # fmt: skip
    return [{
        "type": "scatter", "x": beta, "y": y, "mode": "lines",
        "name": f"{LABEL}: {overlay['name']}", "legendgroup": "track",
        "line": {"color": TRACK_OVERLAY_COLOUR, "width": 1.2},
        **panel_axes(k), "showlegend": n == 0,
        "hovertemplate": "β = %{x:.1f}°<br>%{y:.4g}<extra>%{fullData.name}</extra>",
        "meta": {"track": overlay["key"]},
    } for n, (k, y) in enumerate(columns)]  # fmt: skip
