"""Terrain profiles from files: a CSV of points or the elevations of a GPX track.

* CSV: a header line naming the columns ``distance_m`` and ``elevation_m`` (horizontal
  distance down the fall line and elevation, metres; other columns are ignored), then
  one point a line.  Lines starting with ``#`` are comments.
* GPX (``pip install -e '.[tracks]'``): the track's points in order, the horizontal
  distance along the track (great-circle distance between consecutive points) and their
  elevations.

Measured points are smoothed by a cubic smoothing spline whose smoothing is chosen by
generalised cross-validation (:class:`carving.model.terrain.TerrainProfile`).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from carving.io.files import write_csv
from carving.model.errors import ParameterError
from carving.model.spec import RunSpec
from carving.model.terrain import MAX_SMOOTHED_POINTS, SHAPES, TerrainProfile, is_shape

#: Columns a terrain CSV must have.
CSV_COLUMNS = ("distance_m", "elevation_m")
#: Largest terrain file read [bytes].
MAX_FILE_BYTES = 20 * 1024 * 1024
#: Mean radius of the Earth [m] (IUGG), for the distance between GPX points.
EARTH_RADIUS_M = 6_371_008.8
#: Consecutive GPX points closer than this [m] are merged (a GPS standing still).
MIN_GPX_SPACING_M = 0.01


class TerrainFileError(ParameterError):
    """A terrain file that cannot be read: names the file (and the line and column)."""

    def __init__(self, path: str | Path, requirement: str) -> None:
        super().__init__("terrain", f"{path}: {requirement}")


def read_terrain(path: str | Path) -> TerrainProfile:
    """The profile in a ``.csv`` or ``.gpx`` file.

    Raises
    ------
    TerrainFileError
        Naming the file and, for a CSV, the line and column at fault.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".gpx"):
        raise TerrainFileError(
            path, f"must be a .csv or .gpx file or a named shape ({', '.join(SHAPES)})"
        )
    try:
        size = p.stat().st_size
    except OSError as err:
        raise TerrainFileError(path, f"cannot be read ({err.strerror})") from None
    if size > MAX_FILE_BYTES:
        raise TerrainFileError(path, f"is larger than {MAX_FILE_BYTES // 2**20} MiB")
    distance, elevation = _read_csv(p) if suffix == ".csv" else _read_gpx(p)
    try:
        return TerrainProfile(tuple(distance), tuple(elevation), name=p.name, smoothing=None)
    except ParameterError as err:
        raise TerrainFileError(path, err.requirement) from None


#: Spacing of the points :func:`write_terrain_csv` writes [m].
WRITE_SPACING_M = 0.25


def write_terrain_csv(profile: TerrainProfile, path: str | Path) -> None:
    """Write the smoothed profile every :data:`WRITE_SPACING_M` of arc length (more
    coarsely past :data:`~carving.model.terrain.MAX_SMOOTHED_POINTS` points; atomically):
    the columns :func:`read_terrain` reads, then s [m], α [deg] and κ [1/m]."""
    # a long profile is written more coarsely, so that --terrain can read it back
    n = min(max(int(profile.length / WRITE_SPACING_M), 3) + 1, MAX_SMOOTHED_POINTS)
    s = np.linspace(0.0, profile.length, n)
    here = profile.at(s)
    write_csv(
        {
            "distance_m": here.horizontal,
            "elevation_m": here.elevation,
            "s_m": s,
            "slope_deg": here.slope_deg,
            "curvature_per_m": here.curvature,
        },
        path,
    )


def read_terrain_option(spec: RunSpec) -> TerrainProfile | None:
    """The profile of ``spec``'s ``terrain`` option when it names a file (None for a named
    shape, which :func:`carving.analysis.spec_build.build_run` makes, or no terrain)."""
    text = dict(spec.values).get("terrain")
    if text is None or is_shape(str(text)):
        return None
    return read_terrain(str(text))


def _number(path: Path, line: int, column: str, text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise TerrainFileError(
            path, f"line {line}, column {column}: must be a number, got {text.strip()!r}"
        ) from None
    if not math.isfinite(x):
        raise TerrainFileError(path, f"line {line}, column {column}: must be finite, got {text}")
    return x


def _read_csv(path: Path) -> tuple[list[float], list[float]]:
    distance: list[float] = []
    elevation: list[float] = []
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise TerrainFileError(path, "is not a UTF-8 text file") from None
    lines = [
        (n, line)
        for n, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    try:
        cells = [(n, next(csv.reader([line]))) for n, line in lines]
    except csv.Error as err:
        raise TerrainFileError(path, f"is not a valid CSV file ({err})") from None
    if not cells:
        raise TerrainFileError(path, "is empty: needs a header " + ",".join(CSV_COLUMNS))
    header = [h.strip() for h in cells[0][1]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise TerrainFileError(
            path,
            f"line {cells[0][0]}: the header must name the columns {', '.join(CSV_COLUMNS)}; "
            f"missing {', '.join(missing)}",
        )
    i_d, i_z = (header.index(c) for c in CSV_COLUMNS)
    _check_count(path, len(cells) - 1)
    for n, row in cells[1:]:
        if len(row) <= max(i_d, i_z):
            raise TerrainFileError(path, f"line {n}: needs {len(header)} columns, got {len(row)}")
        distance.append(_number(path, n, CSV_COLUMNS[0], row[i_d]))
        elevation.append(_number(path, n, CSV_COLUMNS[1], row[i_z]))
        if len(distance) > 1 and not distance[-1] > distance[-2]:
            raise TerrainFileError(
                path,
                f"line {n}, column {CSV_COLUMNS[0]}: distances must increase strictly, got "
                f"{distance[-2]:g} then {distance[-1]:g}",
            )
    return distance, elevation


def _check_count(path: Path, points: int) -> None:
    """Refuse more points than can be smoothed before reading them all."""
    if points > MAX_SMOOTHED_POINTS:
        raise TerrainFileError(
            path, f"has {points} points; at most {MAX_SMOOTHED_POINTS} can be smoothed"
        )


def _read_gpx(path: Path) -> tuple[list[float], list[float]]:
    try:
        import gpxpy
    except ImportError:
        raise TerrainFileError(
            path, "a GPX terrain needs gpxpy: pip install -e '.[tracks]'"
        ) from None
    try:
        with path.open(encoding="utf-8") as f:
            gpx = gpxpy.parse(f)
    except (UnicodeDecodeError, gpxpy.gpx.GPXException) as err:
        raise TerrainFileError(path, f"is not a valid GPX file ({err})") from None
    points = [p for t in gpx.tracks for seg in t.segments for p in seg.points]
    _check_count(path, len(points))
    if any(p.elevation is None for p in points):
        raise TerrainFileError(path, "every track point needs an elevation (<ele>)")
    distance: list[float] = []
    elevation: list[float] = []
    kept = points[:1]
    for p in points:
        d = 0.0
        if distance:
            q = kept[-1]
            d = distance[-1] + _great_circle(q.latitude, q.longitude, p.latitude, p.longitude)
            if d - distance[-1] < MIN_GPX_SPACING_M:
                continue  # a GPS standing still: keep the first point
            kept.append(p)
        distance.append(d)
        assert p.elevation is not None  # checked above
        elevation.append(float(p.elevation))
    return distance, elevation


def _great_circle(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Haversine distance [m] between two points given in degrees."""
    f1, f2 = math.radians(lat1), math.radians(lat2)
    dlat, dlon = f2 - f1, math.radians(lon2 - lon1)
    h = math.sin(dlat / 2) ** 2 + math.cos(f1) * math.cos(f2) * math.sin(dlon / 2) ** 2
    return 2.0 * EARTH_RADIUS_M * math.asin(min(math.sqrt(h), 1.0))
