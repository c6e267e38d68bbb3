"""Reference paths from KML: the ``<LineString><coordinates>`` of each Placemark.

Reading
-------
* Every ``<LineString>`` of the document is a path, wherever it sits (in a ``<Placemark>``,
  a ``<MultiGeometry>``, nested ``<Folder>`` s); namespaces are ignored (KML 2.2, Google's
  ``gx`` extensions, or none).
* ``<coordinates>`` holds whitespace-separated tuples ``longitude,latitude[,altitude]`` in
  WGS84 degrees; the altitude is ignored. They are converted to the local east-north frame
  given, else to one whose origin is the first point; the path records it (``path.frame``).
* A ``<MultiGeometry>`` of several LineStrings is, with ``multi="parts"`` (the default), one
  path per LineString; with ``multi="join"``, one path through them in order (as a GeoJSON
  MultiLineString, :mod:`hitchtrack.io.geojson`).
* Paths are named by their Placemark's ``<name>``, else by their 1-based Placemark index; the
  LineStrings of a MultiGeometry get ``.1``, ``.2`` … appended.
* A Placemark with a ``<Point>``, ``<Polygon>`` or other geometry and no LineString is
  refused, as are KMZ (zipped) files.

The file is parsed with the standard library's expat parser. A document type declaration
(``<!DOCTYPE …>``, where entities are declared) is refused outright, so no entity is ever
expanded (no "billion laughs" or external entity); elements nested deeper than
:data:`MAX_DEPTH` are refused too.

Errors name the file and the line of the element or of the coordinate tuple.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from typing import IO, Any
from xml.parsers import expat

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._geo_common import (
    GeoLine,
    MultiLine,
    PointLabels,
    check_multi,
    fit_lines,
    join_parts,
)
from hitchtrack.io._path_input import only_path, read_bytes, source_name
from hitchtrack.paths import Path, PathError

__all__ = ["MAX_DEPTH", "read_path_kml", "read_paths_kml"]

#: Deepest element nesting accepted (real KML files nest a handful of folders).
MAX_DEPTH = 100
#: Geometry elements that are not lines.
_OTHER_GEOMETRIES = ("Point", "Polygon", "LinearRing", "Model", "Track", "MultiTrack")
_NUMBER = re.compile(r"\S+")


class _Refused(Exception):
    """Raised inside an expat handler to stop the parse (message, line)."""

    def __init__(self, message: str, line: int) -> None:
        super().__init__(message)
        self.message = message
        self.line = line


@dataclass
class _Coordinates:
    line: int
    text: list[str] = field(default_factory=list)


@dataclass
class _Placemark:
    index: int
    line: int
    name: str | None = None
    lines: list[_Coordinates] = field(default_factory=list)
    others: list[tuple[str, int]] = field(default_factory=list)


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1].rsplit(":", 1)[-1]


class _Collector:
    """Expat handlers that gather Placemarks, their names and LineString coordinates."""

    def __init__(self, parser: Any) -> None:
        self.parser = parser
        self.stack: list[str] = []
        self.placemarks: list[_Placemark] = []
        self.loose: list[_Coordinates] = []  # LineStrings outside any Placemark
        self.current: _Placemark | None = None
        self.coordinates: _Coordinates | None = None
        self.name: list[str] | None = None
        self.count = 0

    def start(self, tag: str, attributes: dict[str, str]) -> None:
        line = self.parser.CurrentLineNumber
        name = _local(tag)
        self.stack.append(name)
        if len(self.stack) > MAX_DEPTH:
            raise _Refused(f"elements are nested more than {MAX_DEPTH} deep", line)
        if name == "Placemark":
            self.count += 1
            self.current = _Placemark(self.count, line)
            self.placemarks.append(self.current)
        elif name == "name" and self.current is not None and len(self.stack) >= 2 \
                and self.stack[-2] == "Placemark":
            self.name = []
        elif name == "coordinates" and "LineString" in self.stack:
            self.coordinates = _Coordinates(line)
        elif name in _OTHER_GEOMETRIES and self.current is not None:
            self.current.others.append((name, line))

    def end(self, tag: str) -> None:
        name = self.stack.pop()
        if name == "Placemark":
            self.current = None
        elif name == "name" and self.name is not None:
            if self.current is not None and self.current.name is None:
                self.current.name = "".join(self.name).strip() or None
            self.name = None
        elif name == "coordinates" and self.coordinates is not None:
            target = self.current.lines if self.current is not None else self.loose
            target.append(self.coordinates)
            self.coordinates = None

    def text(self, data: str) -> None:
        if self.coordinates is not None:
            if not self.coordinates.text:
                self.coordinates.line = self.parser.CurrentLineNumber
            self.coordinates.text.append(data)
        elif self.name is not None:
            self.name.append(data)

    def doctype(self, *_: object) -> None:
        raise _Refused("the file has a document type declaration (<!DOCTYPE …>); KML needs "
                       "none, and hitchtrack refuses them so that no entity is expanded",
                       self.parser.CurrentLineNumber)

    def entity(self, *_: object) -> None:
        raise _Refused("the file declares an entity; hitchtrack expands none",
                       self.parser.CurrentLineNumber)

    def external_entity(self, *_: object) -> int:
        raise _Refused("the file refers to an external entity; hitchtrack reads none",
                       self.parser.CurrentLineNumber)


def _parse(data: bytes, source: str) -> _Collector:
    if data[:2] == b"PK":
        raise PathError(f"{source}: this is a KMZ (zip) file; unzip it and read its doc.kml")
    parser = expat.ParserCreate()
    collector = _Collector(parser)
    parser.StartElementHandler = collector.start
    parser.EndElementHandler = collector.end
    parser.CharacterDataHandler = collector.text
    parser.StartDoctypeDeclHandler = collector.doctype
    parser.EntityDeclHandler = collector.entity
    parser.ExternalEntityRefHandler = collector.external_entity
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    try:
        parser.Parse(data, True)
    except _Refused as refused:
        raise PathError(f"{source}: line {refused.line}: {refused.message}") from None
    except expat.ExpatError as error:
        raise PathError(f"{source}: line {error.lineno}, column {error.offset + 1}: not "
                        f"well-formed XML: {expat.ErrorString(error.code)}") from None
    except (ValueError, LookupError, UnicodeError) as error:  # e.g. an unknown encoding
        raise PathError(f"{source}: not readable XML: {error}") from None
    return collector


def _tuples(coordinates: _Coordinates, where: str, source: str
            ) -> tuple[np.ndarray, np.ndarray, PointLabels]:
    text = "".join(coordinates.text)
    lon: list[float] = []
    lat: list[float] = []
    lines: list[int] = []
    line = coordinates.line
    counted = 0  # text[:counted] holds line - coordinates.line newlines
    for match in _NUMBER.finditer(text):
        line += text.count("\n", counted, match.start())
        counted = match.start()
        token = match.group()
        cells = token.split(",")
        if not 2 <= len(cells) <= 3:
            raise PathError(f"{source}: line {line}: {where}: expected a tuple "
                            f"'longitude,latitude[,altitude]', found {token[:60]!r}")
        values = []
        for axis, cell in zip(("longitude", "latitude", "altitude"), cells):
            try:
                values.append(float(cell))
            except ValueError:
                raise PathError(f"{source}: line {line}: {where}: {axis} {cell[:40]!r} is not "
                                "a number") from None
        lon.append(values[0])
        lat.append(values[1])
        lines.append(line)
    return (np.array(lon, dtype=float), np.array(lat, dtype=float),
            PointLabels("line", np.array(lines, dtype=np.int64)))


def _lines(collector: _Collector, source: str, multi: str) -> list[GeoLine]:
    lines: list[GeoLine] = []
    groups: list[tuple[str, str, list[_Coordinates]]] = []
    for placemark in collector.placemarks:
        name = placemark.name or str(placemark.index)
        where = f"placemark {placemark.index}" + (f" ({placemark.name!r})"
                                                  if placemark.name else "")
        if not placemark.lines:
            if placemark.others:
                kind, line = placemark.others[0]
                raise PathError(f"{source}: line {line}: {where}: a <{kind}> is not a line; "
                                "expected a <LineString>")
            continue
        groups.append((name, where, placemark.lines))
    for index, coordinates in enumerate(collector.loose, start=1):
        groups.append((f"line-{index}", f"LineString {index} outside a Placemark",
                       [coordinates]))
    for name, where, group in groups:
        parts = [GeoLine(name if len(group) == 1 else f"{name}.{number}",
                         where if len(group) == 1 else f"{where}, LineString {number}",
                         *_tuples(coordinates, where, source))
                 for number, coordinates in enumerate(group, start=1)]
        if multi == "join" and len(parts) > 1:
            parts = [join_parts(parts, name, where, qualify_labels=False)]
        lines += parts
    if not lines:
        raise PathError(f"{source}: no <LineString> with <coordinates> found; expected a KML "
                        "document with a Placemark holding a LineString")
    return lines


def read_paths_kml(
    file: str | os.PathLike[str] | IO[Any],
    *,
    frame: LocalFrame | None = None,
    multi: MultiLine = "parts",
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> dict[str, Path]:
    """Read every LineString of a KML file as a path (format in the module docstring).

    Parameters
    ----------
    file : str, os.PathLike or file object
        The file to read (the XML declaration gives its encoding; UTF-8 by default).
    frame : LocalFrame or None
        The local frame to convert into; ``None`` puts the origin at the first point of the
        first line. All lines share one frame.
    multi : {"parts", "join"}
        What the LineStrings of one MultiGeometry become: one path each, or one path.
    smoothing, max_curvature, allow_crossings
        How each path is fitted: smoothing length ℓ [m], largest allowed |curvature| [1/m] or
        ``None``, whether a crossing at a point (a loop) is accepted; as
        :func:`hitchtrack.io.path_files.read_paths`.

    Returns
    -------
    dict of str to Path
        The paths by name, in document order, each with ``path.frame`` set.

    Raises
    ------
    PathError
        For a file that cannot be read, is not well-formed XML, declares a document type or
        entities, nests too deeply or is zipped (KMZ); a Placemark whose geometry is not a
        line; a coordinate tuple that is not 2 or 3 numbers, non-finite, out of range or
        mis-projected; fewer than 2 points, repeated points, a path that runs over or crosses
        itself, a failed fit; two lines of the same name. The message names the file and the
        line.
    """
    check_multi(multi)
    source = source_name(file)
    data = read_bytes(file, source)
    if not data.strip():
        raise PathError(f"{source}: the file is empty; expected a KML document")
    lines = _lines(_parse(data, source), source, multi)
    return fit_lines(lines, source=source, frame=frame, smoothing=smoothing,
                     max_curvature=max_curvature, allow_crossings=allow_crossings,
                     rename_hint="give the Placemarks distinct <name>s")


def read_path_kml(
    file: str | os.PathLike[str] | IO[Any],
    *,
    frame: LocalFrame | None = None,
    multi: MultiLine = "parts",
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> Path:
    """Read the one path of a KML file.

    Takes the parameters of :func:`read_paths_kml` and raises its errors; a file of
    more than one line is refused too (the message names the lines and says how to join them).

    Returns
    -------
    Path
        The path, with ``path.frame`` set.

    See Also
    --------
    read_paths_kml : Every line of the file; documents the parameters and errors.
    hitchtrack.io.path_files.read_path : The one path of a file of any format.
    """
    paths = read_paths_kml(file, frame=frame, multi=multi, smoothing=smoothing,
                           max_curvature=max_curvature, allow_crossings=allow_crossings)
    return only_path(paths, source_name(file))
