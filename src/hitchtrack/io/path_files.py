"""One entry point for path files of every format: :func:`read_path` and :func:`read_paths`.

The format comes from the extension (:data:`PATH_FORMATS`); a file with another extension is
recognised by its content (``{`` → GeoJSON, ``<`` → KML, else CSV). Latitude/longitude files
return paths whose ``path.frame`` is the local frame they were converted into: the ``frame``
passed (so that several files share one), else the file's own (origin at its first point, or
the frame a GeoJSON file written by hitchtrack records). ``docs/geo.md`` describes the formats
and their errors.
"""

from __future__ import annotations

import io
import os
from typing import IO, Any, Literal

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._files import decode_utf8
from hitchtrack.io._geo_common import MultiLine, check_multi
from hitchtrack.io._path_input import only_path, read_bytes, source_name
from hitchtrack.io.geojson import read_paths_geojson
from hitchtrack.io.kml import read_paths_kml
from hitchtrack.io.path_csv import read_path_csv
from hitchtrack.paths import Path, PathError

__all__ = ["PATH_FORMATS", "path_format", "read_path", "read_paths"]

#: File extensions of each format (lower case).
PATH_FORMATS = {"csv": (".csv", ".txt"), "geojson": (".geojson", ".json"), "kml": (".kml",)}

Format = Literal["csv", "geojson", "kml"]


def _sniff(data: bytes) -> Format:
    start = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:1]
    if start == b"{":
        return "geojson"
    if start == b"<":
        return "kml"
    return "csv"


def path_format(file: str | os.PathLike[str] | IO[Any]) -> Format | None:
    """The format of a path file by its extension, or ``None`` when the extension is unknown.

    Parameters
    ----------
    file : str, os.PathLike or file object
        The file (a stream's ``name`` is used, if it has one).

    Returns
    -------
    {"csv", "geojson", "kml"} or None
        The format of :data:`PATH_FORMATS` the extension belongs to.
    """
    extension = os.path.splitext(source_name(file))[1].lower()
    for name, extensions in PATH_FORMATS.items():
        if extension in extensions:
            return name  # type: ignore[return-value]
    return None


def read_paths(
    file: str | os.PathLike[str] | IO[Any],
    *,
    frame: LocalFrame | None = None,
    format: Format | None = None,
    multi: MultiLine = "parts",
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> dict[str, Path]:
    """Every path of a path file (CSV, GeoJSON or KML), named after the file.

    Parameters
    ----------
    file : str, os.PathLike or file object
        The file to read.
    frame : LocalFrame or None
        Local frame for latitude/longitude coordinates; ``None`` lets the file set it (see
        the module docstring). Metric x, y CSV files ignore it.
    format : {"csv", "geojson", "kml"} or None
        The format; ``None`` guesses it from the extension, else from the content.
    multi : {"parts", "join"}
        What a multi-part line (GeoJSON MultiLineString, KML MultiGeometry) becomes: one path
        per part, or one path through the parts in order.
    smoothing : float
        Smoothing length ℓ [m] of :meth:`hitchtrack.paths.Path.from_points`.
    max_curvature : float or None
        Largest allowed |curvature| of each fitted path [1/m], or ``None``.
    allow_crossings : bool
        Accept paths that cross themselves at a point (loops).

    Returns
    -------
    dict of str to Path
        A file of one path gives ``{stem: path}`` (``fields/north.kml`` → ``"north"``); one
        of several gives ``{"<stem>-<name>": path, …}`` with the names of the GeoJSON
        features or KML Placemarks (their 1-based index when unnamed).

    Raises
    ------
    PathError
        If the file cannot be read or holds no valid path; the message names the file and
        the line or feature. No other exception escapes for any file content.
    """
    source = source_name(file)
    if format is not None and format not in PATH_FORMATS:
        raise PathError(f"{source}: format must be one of {', '.join(PATH_FORMATS)}, got "
                        f"{format!r}")
    check_multi(multi)
    chosen = format or path_format(file)
    if chosen is None or not isinstance(file, (str, os.PathLike)):
        data = read_bytes(file, source)
        chosen = chosen or _sniff(data)
        stream = io.BytesIO(data)
        stream.name = source  # type: ignore[misc]
        file = stream
    options: dict[str, Any] = {"frame": frame, "smoothing": smoothing,
                               "max_curvature": max_curvature,
                               "allow_crossings": allow_crossings}
    stem = os.path.splitext(os.path.basename(source))[0] or source
    if chosen == "csv":
        if isinstance(file, io.BytesIO):
            text = io.StringIO(decode_utf8(file.getvalue(), source, "CSV"), newline="")
            text.name = source  # type: ignore[misc]
            return {stem: read_path_csv(text, **options)}
        return {stem: read_path_csv(file, **options)}
    reader = read_paths_geojson if chosen == "geojson" else read_paths_kml
    found = reader(file, multi=multi, **options)
    if len(found) == 1:
        return {stem: next(iter(found.values()))}
    return {f"{stem}-{name}": path for name, path in found.items()}


def read_path(
    file: str | os.PathLike[str] | IO[Any],
    *,
    frame: LocalFrame | None = None,
    format: Format | None = None,
    multi: MultiLine = "parts",
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> Path:
    r"""The one path of a path file (CSV, GeoJSON or KML); see :func:`read_paths`.

    Parameters
    ----------
    file, frame, format, multi, smoothing, max_curvature, allow_crossings
        As :func:`read_paths`.

    Returns
    -------
    Path
        The path; ``path.frame`` is set for latitude/longitude files.

    Raises
    ------
    PathError
        As :func:`read_paths`, and if the file holds more than one path (use
        :func:`read_paths`, or ``multi="join"`` for the parts of one line).

    Examples
    --------
    >>> import io
    >>> stream = io.StringIO("lat,lon\n45.0,3.0\n45.0,3.002\n")
    >>> stream.name = "row.csv"
    >>> path = read_path(stream, smoothing=0.0)
    >>> round(path.length, 2), path.frame
    (157.69, LocalFrame(latitude=45.0, longitude=3.0, altitude=0.0))
    """
    return only_path(read_paths(file, frame=frame, format=format, multi=multi,
                                smoothing=smoothing, max_curvature=max_curvature,
                                allow_crossings=allow_crossings), source_name(file))
