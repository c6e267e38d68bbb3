"""Reference paths as GeoJSON (RFC 7946): LineString and MultiLineString, WGS84 lon, lat.

Reading
-------
* The file holds a ``FeatureCollection``, a single ``Feature`` or a bare geometry
  (``LineString``, ``MultiLineString`` or a ``GeometryCollection`` of them).
* Positions are ``[longitude, latitude]`` or ``[longitude, latitude, altitude]`` in degrees
  (RFC 7946 order: longitude first); the altitude is ignored. They are converted to the local
  east-north frame (:class:`hitchtrack.geodesy.LocalFrame`) given, else to the frame recorded
  in the file by :func:`write_path_geojson` (member ``"hitchtrack:frame"``), else to one whose
  origin is the first point; the path records it (``path.frame``).
* Each LineString is one path. A MultiLineString is, with ``multi="parts"`` (the default),
  one path per part (e.g. the rows of a field); with ``multi="join"``, one path through the
  parts in order (e.g. a recording split by gaps), a point shared by the end of one part and
  the start of the next taken once.
* Paths are named by the feature's ``"name"`` property when it is a string, else by their
  1-based feature index; the parts of a MultiLineString get ``.1``, ``.2`` … appended.
* A feature of another geometry type (Point, Polygon …), with no geometry, or a member ``crs``
  naming anything but WGS84 longitude/latitude, is refused.

Errors name the file and the feature (``feature 2``, 1-based), the part and the position
(``feature 2, part 1, position 5``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import IO, Any

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._files import decode_utf8, write_text
from hitchtrack.io._geo_common import (
    MULTI_LINE_MODES,
    GeoLine,
    MultiLine,
    PointLabels,
    check_multi,
    fit_lines,
    join_parts,
)
from hitchtrack.io._path_input import number, only_path, read_bytes, source_name
from hitchtrack.paths import Path, PathError

__all__ = ["FRAME_MEMBER", "MULTI_LINE_MODES", "read_path_geojson", "read_paths_geojson",
           "write_path_geojson"]

#: The foreign member where :func:`write_path_geojson` records the local frame.
FRAME_MEMBER = "hitchtrack:frame"
#: ``crs`` names that mean WGS84 longitude, latitude (GeoJSON 2008 files).
_WGS84_NAMES = ("urn:ogc:def:crs:ogc:1.3:crs84", "urn:ogc:def:crs:epsg::4326", "epsg:4326",
                "crs84", "wgs84")


def _kind(value: object) -> str:
    if isinstance(value, dict):
        kind = value.get("type")
        return repr(kind) if isinstance(kind, str) else "an object without a 'type'"
    return type(value).__name__


def _positions(coordinates: object, where: str, source: str
               ) -> tuple[np.ndarray, np.ndarray, PointLabels]:
    if not isinstance(coordinates, list):
        raise PathError(f"{source}: {where}: 'coordinates' must be an array of positions, "
                        f"got {type(coordinates).__name__}")
    positions = _position_array(coordinates)
    if positions is None:
        for index, position in enumerate(coordinates, start=1):
            _check_position(position, f"{where}, position {index}", source)
        positions = np.array([[number(value) for value in position[:2]]
                              for position in coordinates], dtype=float)
    return positions[:, 0].copy(), positions[:, 1].copy(), PointLabels.counting(
        "position", len(coordinates))


def _position_array(coordinates: list[Any]) -> np.ndarray | None:
    """The (N, 2) longitudes and latitudes if every position is 2 or 3 JSON numbers, else None.

    numpy converts the nested lists in C; the per-position check (:func:`_check_position`)
    is only needed when this fails, or when a boolean (which numpy takes as 0 or 1) or an
    integer too large for a float is among them.
    """
    if not coordinates:
        return np.zeros((0, 2))
    width = len(coordinates[0]) if isinstance(coordinates[0], list) else 0
    if width not in (2, 3):
        return None
    try:
        array = np.array(coordinates, dtype=object)
    except (ValueError, TypeError):
        return None
    if array.ndim != 2 or array.shape[1] != width:
        return None
    flat = array.ravel()
    kinds = set(map(type, flat))
    if not kinds <= {float, int}:
        return None
    try:
        return array[:, :2].astype(float)
    except OverflowError:  # an integer beyond the float range: number() gives inf
        return None


def _check_position(position: object, here: str, source: str) -> None:
    if not isinstance(position, list) or not 2 <= len(position) <= 3:
        shown = json.dumps(position)[:60] if _dumpable(position) else repr(position)[:60]
        raise PathError(f"{source}: {here}: expected [longitude, latitude] or [longitude, "
                        f"latitude, altitude] in degrees, found {shown}")
    for axis, raw in zip(("longitude", "latitude", "altitude"), position):
        if number(raw) is None:
            raise PathError(f"{source}: {here}: {axis} {raw!r} is not a number")


def _dumpable(value: object) -> bool:
    try:
        json.dumps(value)
    except (TypeError, ValueError, RecursionError):
        return False
    return True


def _geometry_lines(geometry: object, name: str, where: str, source: str, multi: MultiLine,
                    depth: int = 0) -> list[GeoLine]:
    if geometry is None:
        raise PathError(f"{source}: {where} has no geometry (null); expected a LineString or "
                        "MultiLineString")
    if not isinstance(geometry, dict):
        raise PathError(f"{source}: {where}: the geometry must be an object, got "
                        f"{type(geometry).__name__}")
    kind = geometry.get("type")
    if kind == "LineString":
        lon, lat, labels = _positions(geometry.get("coordinates"), where, source)
        return [GeoLine(name or "1", where, lon, lat, labels)]
    if kind == "MultiLineString":
        parts = geometry.get("coordinates")
        if not isinstance(parts, list):
            raise PathError(f"{source}: {where}: a MultiLineString's 'coordinates' must be an "
                            f"array of lines, got {type(parts).__name__}")
        lines = [GeoLine(f"{name}.{index}" if name else str(index), f"{where}, part {index}",
                         *_positions(part, f"{where}, part {index}", source))
                 for index, part in enumerate(parts, start=1)]
        if not lines:
            raise PathError(f"{source}: {where}: the MultiLineString has no parts")
        if multi == "parts":
            return lines
        return [join_parts(lines, name or "1", where, qualify_labels=True)]
    if kind == "GeometryCollection" and depth == 0:
        members = geometry.get("geometries")
        if not isinstance(members, list):
            raise PathError(f"{source}: {where}: a GeometryCollection needs a 'geometries' "
                            "array")
        return [line for index, member in enumerate(members, start=1)
                for line in _geometry_lines(member, f"{name}.{index}" if name else str(index),
                                            f"{where}, geometry {index}", source, multi, 1)]
    raise PathError(f"{source}: {where}: geometry type {_kind(geometry)} is not a line; "
                    "expected LineString or MultiLineString")


def _check_crs(document: dict[str, Any], source: str) -> None:
    crs = document.get("crs")
    if crs is None:
        return
    name = crs.get("properties", {}).get("name") if isinstance(crs, dict) and isinstance(
        crs.get("properties"), dict) else None
    if not isinstance(name, str) or name.strip().lower() not in _WGS84_NAMES:
        raise PathError(f"{source}: the file's 'crs' is {json.dumps(crs)[:120]}, not WGS84 "
                        "longitude/latitude; GeoJSON coordinates must be WGS84 degrees "
                        "(RFC 7946): reproject the file (e.g. to EPSG:4326)")


def _recorded_frame(document: dict[str, Any], source: str) -> LocalFrame | None:
    recorded = document.get(FRAME_MEMBER)
    if recorded is None:
        return None
    if not isinstance(recorded, dict) or not {"latitude", "longitude"} <= set(recorded) \
            or not set(recorded) <= {"latitude", "longitude", "altitude"}:
        raise PathError(f"{source}: '{FRAME_MEMBER}' must be an object with 'latitude', "
                        "'longitude' [deg] and optionally 'altitude' [m]")
    values = {key: number(value) for key, value in recorded.items()}
    try:
        return LocalFrame(**values)  # type: ignore[arg-type]
    except (TypeError, ValueError) as error:
        raise PathError(f"{source}: '{FRAME_MEMBER}': {error}") from None


def _feature_name(feature: dict[str, Any], index: int) -> str:
    properties = feature.get("properties")
    if isinstance(properties, dict):
        name = properties.get("name")
        if isinstance(name, str) and name.strip():
            return name.strip()
    return str(index)


def _lines(document: object, source: str, multi: MultiLine) -> list[GeoLine]:
    if not isinstance(document, dict):
        raise PathError(f"{source}: expected a GeoJSON object (FeatureCollection, Feature or "
                        f"geometry), found a JSON {type(document).__name__}")
    _check_crs(document, source)
    kind = document.get("type")
    if kind == "FeatureCollection":
        features = document.get("features")
        if not isinstance(features, list):
            raise PathError(f"{source}: a FeatureCollection needs a 'features' array")
        if not features:
            raise PathError(f"{source}: the FeatureCollection is empty (no features); "
                            "expected at least one LineString")
    elif kind == "Feature":
        features = [document]
    else:
        return _geometry_lines(document, "", "the geometry", source, multi)
    lines = []
    for index, feature in enumerate(features, start=1):
        if not isinstance(feature, dict) or feature.get("type") != "Feature":
            raise PathError(f"{source}: feature {index}: expected a Feature object, found "
                            f"{_kind(feature)}")
        lines += _geometry_lines(feature.get("geometry"), _feature_name(feature, index),
                                 f"feature {index}", source, multi)
    return lines


def _document(file: str | os.PathLike[str] | IO[Any], source: str) -> dict[str, Any]:
    text = decode_utf8(read_bytes(file, source), source, "GeoJSON")
    if not text.strip():
        raise PathError(f"{source}: the file is empty; expected a GeoJSON FeatureCollection")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise PathError(f"{source}: line {error.lineno}, column {error.colno}: not valid JSON: "
                        f"{error.msg}") from None
    except RecursionError:
        raise PathError(f"{source}: the JSON is nested too deeply to be GeoJSON") from None
    except ValueError as error:  # e.g. an integer of more than 4300 digits
        raise PathError(f"{source}: not valid GeoJSON: {error}") from None
    if not isinstance(document, dict):
        raise PathError(f"{source}: expected a GeoJSON object (FeatureCollection, Feature or "
                        f"geometry), found a JSON {type(document).__name__}")
    return document


def read_paths_geojson(
    file: str | os.PathLike[str] | IO[Any],
    *,
    frame: LocalFrame | None = None,
    multi: MultiLine = "parts",
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> dict[str, Path]:
    """Read every line of a GeoJSON file as a path (format in the module docstring).

    Parameters
    ----------
    file : str, os.PathLike or file object
        The file to read (UTF-8).
    frame : LocalFrame or None
        The local frame to convert into; ``None`` takes the frame recorded in the file, else
        puts the origin at the first point of the first line. All lines share one frame.
    multi : {"parts", "join"}
        What a MultiLineString becomes: one path per part, or one path through the parts.
    smoothing, max_curvature, allow_crossings
        How each path is fitted: smoothing length ℓ [m], largest allowed |curvature| [1/m] or
        ``None``, whether a crossing at a point (a loop) is accepted; as
        :func:`hitchtrack.io.path_files.read_paths`.

    Returns
    -------
    dict of str to Path
        The paths by name, in file order, each with ``path.frame`` set.

    Raises
    ------
    PathError
        For a file that cannot be read, is not UTF-8, not JSON or not GeoJSON; a feature that
        is not a line; a position that is not 2 or 3 numbers, non-finite, out of range or
        mis-projected; fewer than 2 points, repeated points, a path that runs over or crosses
        itself, a failed fit; two lines of the same name. The message names the file and the
        feature (and part, position).
    """
    check_multi(multi)
    source = source_name(file)
    document = _document(file, source)
    lines = _lines(document, source, multi)
    if frame is None:
        frame = _recorded_frame(document, source)
    return fit_lines(lines, source=source, frame=frame, smoothing=smoothing,
                     max_curvature=max_curvature, allow_crossings=allow_crossings,
                     rename_hint="give the features distinct 'name' properties")


def read_path_geojson(
    file: str | os.PathLike[str] | IO[Any],
    *,
    frame: LocalFrame | None = None,
    multi: MultiLine = "parts",
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> Path:
    """Read the one path of a GeoJSON file.

    Takes the parameters of :func:`read_paths_geojson` and raises its errors; a file of
    more than one line is refused too (the message names the lines and says how to join them).

    Returns
    -------
    Path
        The path, with ``path.frame`` set.

    See Also
    --------
    read_paths_geojson : Every line of the file; documents the parameters and errors.
    hitchtrack.io.path_files.read_path : The one path of a file of any format.
    """
    paths = read_paths_geojson(file, frame=frame, multi=multi, smoothing=smoothing,
                               max_curvature=max_curvature, allow_crossings=allow_crossings)
    return only_path(paths, source_name(file))


def write_path_geojson(
    paths: Path | Mapping[str, Path],
    file: str | os.PathLike[str] | IO[str],
    *,
    frame: LocalFrame | None = None,
    spacing: float = 0.1,
) -> None:
    """Write paths as a GeoJSON FeatureCollection of LineStrings (WGS84 lon, lat).

    Parameters
    ----------
    paths : Path or mapping of str to Path
        One path, or paths by name (each a feature with that ``"name"`` property; a single
        path is called ``"path"``).
    file : str, os.PathLike or text file object
        Destination (overwritten if it is a file name).
    frame : LocalFrame or None
        The local frame of the paths' x, y; ``None`` takes each path's own ``path.frame``.
        Recorded in the file (member ``"hitchtrack:frame"``) when all paths share it, so that
        reading the file back gives the same coordinates.
    spacing : float
        Largest distance between consecutive samples [m], > 0; both ends are written.

    Raises
    ------
    PathError
        If a path has no frame and none is given (the message names the path), or there is no
        path.

    Notes
    -----
    Degrees are written with the shortest representation that reads back to the same float
    (about 1e-9 m). Reading back with ``smoothing=0`` reproduces the path to the accuracy of
    cubic interpolation at this spacing (as :func:`hitchtrack.io.write_path_csv`).
    """
    named = {"path": paths} if isinstance(paths, Path) else dict(paths)
    if not named:
        raise PathError("write_path_geojson needs at least one path, got none")
    frames = []
    features = []
    for name, path in named.items():
        used = frame if frame is not None else path.frame
        if used is None:
            raise PathError(f"path {name!r} has no geodetic frame (path.frame is None): pass "
                            "frame=LocalFrame(latitude, longitude) to say where its x, y are")
        frames.append(used)
        samples = path.sample(spacing)
        lat, lon = used.to_geodetic(samples.x, samples.y)
        coordinates = [[float(a), float(b)] for a, b in zip(np.atleast_1d(lon).tolist(),
                                                            np.atleast_1d(lat).tolist())]
        features.append({"type": "Feature", "properties": {"name": name},
                         "geometry": {"type": "LineString", "coordinates": coordinates}})
    document: dict[str, Any] = {"type": "FeatureCollection"}
    if all(item == frames[0] for item in frames):
        document[FRAME_MEMBER] = frames[0].to_json()
    document["features"] = features
    write_text(file, json.dumps(document, allow_nan=False, separators=(",", ":")) + "\n")

