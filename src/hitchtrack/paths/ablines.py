"""Guidance lines as farmers' autosteer terminals define them: AB lines, A+ lines, rows.

* An **AB line** runs from a point A through a point B (:func:`ab_line`).
* An **A+ line** starts at a point A with a heading (:func:`a_plus_line`).
* **Rows** are copies of a guidance line shifted sideways by multiples of a spacing, the
  working width of the implement (:func:`rows`); a curved guidance line gives curved rows
  (the terminals' "identical curve").

Points are local metres ``(x, y)`` (x east, y north), or :class:`LatLon` WGS84 degrees, which
are converted with a :class:`~hitchtrack.geodesy.LocalFrame` (the one given, else one whose
origin is A) recorded on the returned path (``path.frame``). Headings are in radians
counter-clockwise from east, as everywhere in hitchtrack; a terminal's heading in degrees
clockwise from north converts with :meth:`LocalFrame.heading_from_north
<hitchtrack.geodesy.LocalFrame.heading_from_north>` (or ``π/2 − radians(deg)`` in a metric
frame). On the command line they are given as ``ab:`` / ``aplus:`` specs
(:mod:`hitchtrack.io.path_specs`, ``docs/geo.md``).

Examples
--------
>>> line = ab_line((0.0, 0.0), (100.0, 0.0), extension=5.0)
>>> line.length, [float(v) for v in line.position(0.0)]
(110.0, [-5.0, 0.0])
>>> [float(path.position(0.0)[1]) for path in rows(line, 6.0, 3)]
[0.0, 6.0, 12.0]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal, NamedTuple

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.paths.path import Path
from hitchtrack.paths.segments import PathError, Straight

__all__ = ["ROW_SIDES", "LatLon", "a_plus_line", "ab_line", "rows"]

#: Sides on which :func:`rows` lays the parallels, relative to the line's direction.
ROW_SIDES = ("left", "right")
#: Largest sample spacing of the parallels of a curved line [m].
_ROW_SAMPLE_SPACING = 0.25


class LatLon(NamedTuple):
    """A WGS84 point.

    Attributes
    ----------
    latitude : float
        Geodetic latitude [deg].
    longitude : float
        Longitude [deg].
    """

    latitude: float
    longitude: float


Point = tuple[float, float] | LatLon


def _finite(name: str, value: object, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise PathError(f"{name} must be a number [{unit}], got {value!r}")
    if not math.isfinite(float(value)):
        raise PathError(f"{name} must be finite [{unit}], got {value!r}")
    return float(value)


def _local(point: Point, name: str, frame: LocalFrame | None,
           origin: LatLon | None) -> tuple[tuple[float, float], LocalFrame | None]:
    """A point in local metres and the frame it is in (made at ``origin`` if needed)."""
    if isinstance(point, LatLon):
        latitude = _finite(f"{name}.latitude", point.latitude, "deg")
        longitude = _finite(f"{name}.longitude", point.longitude, "deg")
        if not (abs(latitude) <= 90.0 and abs(longitude) <= 180.0):
            raise PathError(f"{name} = {point} is not a WGS84 point (latitude in [-90, 90], "
                            "longitude in [-180, 180] degrees); are they swapped?")
        if frame is None:
            assert origin is not None
            frame = LocalFrame(float(origin.latitude), float(origin.longitude))
        east, north = frame.to_local(latitude, longitude)
        return (float(east), float(north)), frame
    if not isinstance(point, Sequence) or isinstance(point, str) or len(point) != 2:
        raise PathError(f"{name} must be (x, y) [m] or a LatLon [deg], got {point!r}")
    return (_finite(f"{name}[0]", point[0], "m"), _finite(f"{name}[1]", point[1], "m")), frame


def _straight(start: tuple[float, float], heading: float, length: float, extension: float,
              frame: LocalFrame | None, name: str) -> Path:
    extension = _finite("extension", extension, "m")
    if extension < 0.0:
        raise PathError(f"extension must be >= 0 [m], got {extension!r}")
    cos, sin = math.cos(heading), math.sin(heading)
    first = (start[0] - extension * cos, start[1] - extension * sin)
    path = Path.from_segments([Straight(length + 2.0 * extension, name=name)], start=first,
                              start_heading=heading)
    return path.with_frame(frame)


def ab_line(a: Point, b: Point, *, extension: float = 0.0,
            frame: LocalFrame | None = None) -> Path:
    """The straight guidance line from A through B.

    Parameters
    ----------
    a, b : (float, float) or LatLon
        The points A and B: both local (x, y) [m], or both :class:`LatLon` [deg].
    extension : float
        Length added before A and after B [m], >= 0 (a terminal extends the line without end;
        give the headland room here).
    frame : LocalFrame or None
        For LatLon points, the frame to convert into (``None``: origin at A); for metric
        points, the frame their x, y are in, recorded on the path (``None``: a plain metric
        path).

    Returns
    -------
    Path
        One straight segment ``"AB"`` from A − extension to B + extension, with ``path.frame``.

    Raises
    ------
    PathError
        If a point is not finite or out of range, A and B are of different kinds, or A and B
        are closer than 1 mm.
    """
    if isinstance(a, LatLon) != isinstance(b, LatLon):
        raise PathError("a and b must both be (x, y) metres or both LatLon degrees, got "
                        f"{a!r} and {b!r}")
    origin = a if isinstance(a, LatLon) else None
    start, frame = _local(a, "a", frame, origin)
    end, frame = _local(b, "b", frame, origin)
    length = math.hypot(end[0] - start[0], end[1] - start[1])
    if not length >= 1e-3:
        raise PathError(f"A and B are {length:.3g} m apart; an AB line needs two distinct "
                        "points (at least 1 mm apart)")
    heading = math.atan2(end[1] - start[1], end[0] - start[0])
    return _straight(start, heading, length, extension, frame, "AB")


def a_plus_line(a: Point, heading: float, length: float, *, extension: float = 0.0,
                frame: LocalFrame | None = None) -> Path:
    """The straight guidance line from A along a heading.

    Parameters
    ----------
    a : (float, float) or LatLon
        The point A: local (x, y) [m] or :class:`LatLon` [deg].
    heading : float
        Direction of travel [rad], counter-clockwise from east (the frame's x axis).
    length : float
        Length from A [m], > 0.
    extension : float
        Length added before A and after the end [m], >= 0.
    frame : LocalFrame or None
        As :func:`ab_line`.

    Returns
    -------
    Path
        One straight segment ``"A+"``, with ``path.frame``.

    Raises
    ------
    PathError
        If a value is not finite, out of range, or ``length`` is not > 0.
    """
    heading = _finite("heading", heading, "rad")
    length = _finite("length", length, "m")
    if length <= 0.0:
        raise PathError(f"length must be > 0 [m], got {length!r}")
    start, frame = _local(a, "a", frame, a if isinstance(a, LatLon) else None)
    return _straight(start, heading, length, extension, frame, "A+")


def _reversed(path: Path) -> Path:
    if all(span.kind == "straight" for span in path.segments):
        x, y = (float(v) for v in path.position(path.length))
        reverse = Path.from_segments([Straight(path.length, name=path.segments[0].name)],
                                     start=(x, y), start_heading=float(path.heading_at(0.0))
                                     + math.pi)
    else:
        samples = path.sample(_ROW_SAMPLE_SPACING)
        points = np.column_stack((samples.x, samples.y))[::-1]
        reverse = Path.from_points(points, smoothing=0.0)
    return reverse.with_frame(path.frame)


def _parallel(line: Path, offset: float) -> Path:
    if offset == 0.0:
        return line
    if all(span.kind == "straight" for span in line.segments):
        x, y = (float(v) for v in line.position(0.0, offset))
        parallel = Path.from_segments([Straight(line.length, name=line.segments[0].name)],
                                      start=(x, y), start_heading=float(line.heading_at(0.0)))
        return parallel.with_frame(line.frame)
    count = max(2, math.ceil(line.length / _ROW_SAMPLE_SPACING) + 1)
    s = np.linspace(0.0, line.length, count)
    curvature = np.asarray(line.curvature_at(s), dtype=float)
    folding = np.flatnonzero(curvature * offset >= 1.0)
    if folding.size:
        where = float(s[folding[0]])
        raise PathError(
            f"the row at {offset:g} m folds: the line's radius at s = {where:.3g} m is "
            f"{1.0 / abs(curvature[folding[0]]):.3g} m, less than the offset; use fewer rows "
            "on that side or a gentler line"
        )
    points = np.asarray(line.position(s, np.full(count, offset)), dtype=float)
    return Path.from_points(points, smoothing=0.0).with_frame(line.frame)


def rows(line: Path, spacing: float, count: int, *,
         side: Literal["left", "right"] = "left", alternate: bool = False) -> list[Path]:
    """Guidance rows: the line and its parallels at multiples of a spacing.

    Parameters
    ----------
    line : Path
        The guidance line (e.g. from :func:`ab_line`); any path, straight or curved.
    spacing : float
        Distance between neighbouring rows [m], > 0 (the working width).
    count : int
        Number of rows, >= 1, the line itself included.
    side : {"left", "right"}
        Side of the line, looking along its direction, on which the parallels are laid.
    alternate : bool
        Reverse every other row (row 1, 3, …), so that the rows are driven back and forth
        as in a field.

    Returns
    -------
    list of Path
        ``count`` paths, row k offset by k·spacing to ``side`` (row 0 is ``line``), each with
        ``line.frame``. Parallels of a straight line are exact straight segments; those of a
        curved line are sampled every 0.25 m and interpolated.

    Raises
    ------
    PathError
        If ``spacing`` or ``count`` is out of range, ``side`` is unknown, or a parallel of a
        curved line folds (its offset exceeds the line's radius on that side).
    """
    if not isinstance(line, Path):
        raise PathError(f"line must be a Path, got {type(line).__name__}")
    spacing = _finite("spacing", spacing, "m")
    if spacing <= 0.0:
        raise PathError(f"spacing must be > 0 [m], got {spacing!r}")
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise PathError(f"count must be an integer >= 1, got {count!r}")
    if side not in ROW_SIDES:
        raise PathError(f"side must be one of {ROW_SIDES}, got {side!r}")
    sign = 1.0 if side == "left" else -1.0
    result = []
    for index in range(int(count)):
        row = _parallel(line, sign * spacing * index)
        result.append(_reversed(row) if alternate and index % 2 else row)
    return result
