"""What every path reader shares: reading the file, checking points, converting, fitting.

Private to :mod:`hitchtrack.io`; the readers (:mod:`.path_csv`, :mod:`.geojson`, :mod:`.kml`)
turn their format into points with a label per point (``"line 12"``, ``"feature 2,
position 5"``) and hand them to :func:`local_points` (WGS84 input) and :func:`fit_path`, so
that every format checks the same things and words its errors the same way. What only the
WGS84 line formats (GeoJSON, KML) share is in :mod:`._geo_common`, text decoding in
:mod:`._files`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike

from hitchtrack.geodesy import GeodesyUnavailable, LocalFrame
from hitchtrack.paths import Path, PathError
from hitchtrack.paths.sampled import validate_points

#: Largest file a reader accepts [bytes] (256 MiB): a path file is a few megabytes at most.
MAX_FILE_BYTES = 256 * 1024 * 1024
#: Largest extent of a latitude/longitude path, and largest distance of its points from the
#: frame origin [m]. A field is a few kilometres across; points farther apart are mis-projected
#: (metres read as degrees, or points of different places) and a tangent plane would distort
#: them (about 3 cm per km at 50 km from the origin).
MAX_FIELD_EXTENT = 50_000.0
#: A turn at a point sharper than this is the path doubling back on itself [deg].
MAX_TURN_DEG = 179.0
#: Longest path a file may hold, as the summed distance of its points [m]: 30 km, the coverage
#: path of a 20 ha field at 6 m spacing, hours of driving; fitting it takes a few seconds.
#: Longer point sets are usually unit errors or outliers; :meth:`Path.from_points` builds
#: longer paths from arrays.
MAX_PATH_LENGTH = 30_000.0
#: Shortest path a file may hold, as the summed distance of its points [m]: shorter than a
#: robot, so a file of shorter paths is in the wrong unit (millimetres read as metres, a
#: scaled export) and would fail later in a less clear way (curvature beyond any robot's).
MIN_PATH_LENGTH = 1.0
#: Size of the pieces a file is read in [bytes].
_READ_CHUNK = 1 << 20
#: How many offending points or segment pairs an error message lists.
SHOWN = 3
#: How many names a message about too many paths lists.
SHOWN_NAMES = 5

Label = Callable[[int], str]


def source_name(file: str | os.PathLike[str] | IO[Any]) -> str:
    """The name of a file or stream, as error messages show it."""
    if isinstance(file, (str, os.PathLike)):
        return os.fspath(file)
    return str(getattr(file, "name", "<stream>"))


def read_bytes(file: str | os.PathLike[str] | IO[Any], source: str) -> bytes:
    """The content of a file name or a (text or binary) stream, at most MAX_FILE_BYTES."""
    try:
        if isinstance(file, (str, os.PathLike)):
            with open(file, "rb") as binary:
                data = _read_at_most(binary, MAX_FILE_BYTES + 1)
        else:
            content = _read_at_most(file, MAX_FILE_BYTES + 1)
            data = content.encode("utf-8") if isinstance(content, str) else bytes(content)
    except OSError as error:
        raise PathError(f"{source}: cannot read the file: {error.strerror or error}") from None
    except UnicodeError as error:  # a text stream with lone surrogates
        raise PathError(f"{source}: the stream is not valid text: {error}") from None
    if len(data) > MAX_FILE_BYTES:
        raise PathError(f"{source}: the file is larger than {MAX_FILE_BYTES // 2**20} MiB; "
                        "a path file is a few megabytes at most")
    return data


def _read_at_most(stream: IO[Any], limit: int) -> Any:
    """Up to ``limit`` bytes (or characters) of ``stream``, read in chunks.

    ``stream.read(limit)`` would allocate ``limit`` bytes at once, however short the file.
    """
    chunks = []
    size = 0
    while size < limit:
        chunk = stream.read(min(_READ_CHUNK, limit - size))
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
    if not chunks:
        return stream.read(0)
    return chunks[0] if len(chunks) == 1 else chunks[0][:0].join(chunks)


def number(value: object) -> float | None:
    """``value`` as a float if it is a JSON/XML number (not a bool), else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        return float(value)
    except OverflowError:  # an integer beyond the float range
        return math.inf


def local_points(
    latitude: ArrayLike,
    longitude: ArrayLike,
    *,
    frame: LocalFrame | None,
    label: Label,
    source: str,
) -> tuple[np.ndarray, LocalFrame]:
    """Check WGS84 points and convert them to the local east-north frame [m].

    Parameters
    ----------
    latitude, longitude : array_like
        The points [deg], in file order.
    frame : LocalFrame or None
        The frame to use; ``None`` puts the origin at the first point.
    label : callable
        Maps a 0-based point index to its place in the file (``"line 5"``).
    source : str
        The file name, for messages.

    Returns
    -------
    points : ndarray, shape (N, 2)
        East and north [m].
    frame : LocalFrame
        The frame used.

    Raises
    ------
    PathError
        For fewer than 2 points, a NaN or infinite coordinate, a latitude outside [−90, 90] or
        a longitude outside [−180, 180] (with a hint about swapped or projected coordinates),
        points spanning more than :data:`MAX_FIELD_EXTENT` or as far from the frame origin,
        or when pymap3d (the ``geo`` extra) is not installed.
    """
    lat = np.asarray(latitude, dtype=float).reshape(-1)
    lon = np.asarray(longitude, dtype=float).reshape(-1)
    if lat.size < 2:
        raise PathError(f"{source}: needs at least 2 points to make a path, got {lat.size}")
    bad = np.flatnonzero(~(np.isfinite(lat) & np.isfinite(lon)))
    if bad.size:
        shown = ", ".join(f"{label(int(i))} = (lat {float(lat[i])!r}, lon {float(lon[i])!r})"
                          for i in bad[:SHOWN])
        raise PathError(f"{source}: NaN or infinite coordinates: {shown}")
    for values, name, limit in ((lat, "latitude", 90.0), (lon, "longitude", 180.0)):
        outside = np.flatnonzero(np.abs(values) > limit)
        if outside.size:
            first = int(outside[0])
            raise PathError(
                f"{source}: {label(first)}: {name} {float(values[first])!r} is outside "
                f"[-{limit:g}, {limit:g}] degrees ({outside.size} point(s) out of range): "
                "are latitude and longitude swapped, or are these projected coordinates in "
                "metres? (give metric x, y as a CSV with header 'x,y')"
            )
    if frame is None:
        frame = LocalFrame(float(lat[0]), float(lon[0]))
    try:
        east, north = frame.to_local(lat, lon)
    except GeodesyUnavailable as error:
        raise PathError(f"{source}: {error}") from None
    points = np.column_stack((np.asarray(east, dtype=float), np.asarray(north, dtype=float)))
    with np.errstate(over="ignore", invalid="ignore"):
        extent = math.hypot(float(np.ptp(points[:, 0])), float(np.ptp(points[:, 1])))
    if not extent <= MAX_FIELD_EXTENT:
        raise PathError(
            f"{source}: the points span {extent / 1000.0:.1f} km, more than a field "
            f"({MAX_FIELD_EXTENT / 1000.0:g} km): mis-projected coordinates (metres read as "
            "degrees?) or points of different places"
        )
    distance = np.hypot(points[:, 0], points[:, 1])
    far = int(np.argmax(distance))
    if not distance[far] <= MAX_FIELD_EXTENT:
        raise PathError(
            f"{source}: {label(far)} is {distance[far] / 1000.0:.1f} km from the frame origin "
            f"(lat {frame.latitude:g}, lon {frame.longitude:g}); the local frame holds points "
            f"within {MAX_FIELD_EXTENT / 1000.0:g} km of it: use a frame near this field"
        )
    return points, frame


def _segment_label(label: Label, index: int) -> str:
    return f"the segment {label(index)}–{label(index + 1)}"


def check_simple(points: np.ndarray, *, label: Label, source: str,
                 allow_crossings: bool) -> None:
    """Refuse a polyline that runs over itself (and, unless allowed, one that crosses itself).

    Uses shapely's ``is_simple`` (the ``geo`` extra); without shapely the check is skipped.
    A closed loop (last point = first point) is simple. Segments that share a stretch (the
    path retraces itself, or doubles back on its last segment) are an overlap; segments that
    meet at a point only are a crossing.
    """
    steps = np.diff(points, axis=0)
    norms = np.hypot(steps[:, 0], steps[:, 1])
    turn_cosine = np.einsum("ij,ij->i", steps[:-1], steps[1:]) / (norms[:-1] * norms[1:])
    back = np.flatnonzero(turn_cosine < math.cos(math.radians(MAX_TURN_DEG)))
    if back.size:
        shown = ", ".join(
            f"{label(int(i) + 1)} (a turn of "
            f"{math.degrees(math.acos(max(-1.0, float(turn_cosine[i])))):.2f}°)"
            for i in back[:SHOWN])
        raise PathError(f"{source}: the path doubles back on itself (self-overlapping) at "
                        f"{shown}; a path must not retrace itself")
    try:
        import shapely
    except ImportError:  # pragma: no cover - the geo extra is installed in CI
        return
    if shapely.LineString(points).is_simple:
        return
    segments = shapely.linestrings(np.stack((points[:-1], points[1:]), axis=1))
    tree = shapely.STRtree(segments)
    first, second = tree.query(segments, predicate="intersects")
    keep = second > first
    first, second = first[keep], second[keep]
    closed = bool(np.all(points[0] == points[-1]))
    overlaps: list[tuple[int, int, Any]] = []
    crossings: list[tuple[int, int, Any]] = []
    for i, j in zip(first.tolist(), second.tolist(), strict=True):
        shared = shapely.intersection(segments[i], segments[j])
        if shared.length > 0.0:
            overlaps.append((i, j, shared))
        elif j == i + 1:
            continue  # consecutive segments share their common point
        elif closed and i == 0 and j == len(segments) - 1 and shared.equals(
                shapely.Point(points[0])):
            continue  # the joint of a closed loop
        else:
            crossings.append((i, j, shared))
    if overlaps:
        shown = "; ".join(
            f"{_segment_label(label, i)} and {_segment_label(label, j)} share "
            f"{shared.length:.6g} m" for i, j, shared in sorted(overlaps)[:SHOWN])
        raise PathError(f"{source}: the path runs over itself (self-overlapping): {shown}; "
                        "a path must not retrace or double back on itself")
    if crossings and not allow_crossings:
        described = []
        for i, j, shared in sorted(crossings)[:SHOWN]:
            where = shapely.get_coordinates(shared)[0]
            described.append(f"{_segment_label(label, i)} crosses {_segment_label(label, j)} at "
                             f"({where[0]:.6g}, {where[1]:.6g}) m")
        more = f" (and {len(crossings) - SHOWN} more)" if len(crossings) > SHOWN else ""
        raise PathError(f"{source}: the path crosses itself: {'; '.join(described)}{more}; "
                        "pass allow_crossings=True (--allow-crossings on the command line) if the "
                        "crossing is meant (a loop)")


def fit_path(
    points: np.ndarray | Sequence[Sequence[float]],
    *,
    label: Label,
    source: str,
    smoothing: float,
    max_curvature: float | None,
    allow_crossings: bool,
    frame: LocalFrame | None = None,
) -> Path:
    """Check local points [m] and fit a :class:`Path` through them, errors naming the source.

    Raises
    ------
    PathError
        As :func:`hitchtrack.paths.sampled.validate_points`, :func:`check_simple` and
        :meth:`Path.from_points`, and for points running more than :data:`MAX_PATH_LENGTH`
        or less than :data:`MIN_PATH_LENGTH`; the message starts with ``source``.
    """
    checked = validate_points(points, label=label, what=source)
    with np.errstate(over="ignore", invalid="ignore"):
        gaps = np.hypot(*np.diff(checked, axis=0).T)
        total = float(np.sum(gaps))
    if not total <= MAX_PATH_LENGTH:
        worst = int(np.argmax(gaps))
        raise PathError(
            f"{source}: the points run {total / 1000.0:.4g} km, more than the "
            f"{MAX_PATH_LENGTH / 1000.0:g} km a path file may hold (the longest step is "
            f"{float(gaps[worst]) / 1000.0:.4g} km, from {label(worst)} to {label(worst + 1)}): "
            "check the units and that point; build longer paths with Path.from_points"
        )
    if total < MIN_PATH_LENGTH:
        raise PathError(
            f"{source}: path too short: the points run {total:.3g} m, less than the "
            f"{MIN_PATH_LENGTH:g} m a path file must hold ({checked.shape[0]} points from "
            f"{label(0)} to {label(checked.shape[0] - 1)}): check the units (x, y are metres, "
            "lat, lon degrees)"
        )
    check_simple(checked, label=label, source=source, allow_crossings=allow_crossings)
    try:
        path = Path.from_points(checked, smoothing=smoothing, max_curvature=max_curvature,
                                split_at_transitions=True)
    except PathError as error:
        raise PathError(f"{source}: {error}") from error
    return path.with_frame(frame) if frame is not None else path


def listed_names(names: Collection[str]) -> str:
    """The first :data:`SHOWN_NAMES` names, quoted, comma separated, ``" …"`` if there are more."""
    shown = ", ".join(repr(name) for name in list(names)[:SHOWN_NAMES])
    return shown + " …" * (len(names) > SHOWN_NAMES)


def only_path(paths: Mapping[str, Path], source: str) -> Path:
    """The one path of a file's paths, or a PathError naming them."""
    if len(paths) != 1:
        raise PathError(f"{source}: holds {len(paths)} lines ({listed_names(paths)}), expected "
                        "one: read them all with read_paths (or --paths), or join a "
                        "MultiLineString's parts with multi='join'")
    return next(iter(paths.values()))

