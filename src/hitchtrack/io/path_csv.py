"""Reference paths as CSV files: metric ``x, y`` [m] or WGS84 ``lat, lon`` [deg] columns.

Format
------
* Plain text, comma separated, one point per line, in the direction of travel.
* The first line that is neither blank nor a comment is the header. It names the columns
  (case and surrounding whitespace ignored) and must contain one pair of coordinates:

  - ``x`` and ``y``: local metric coordinates [m] (x east, y north), e.g. ``x,y`` or
    ``x, y, speed``;
  - or a latitude column (``lat`` or ``latitude``) and a longitude column (``lon``, ``lng``,
    ``long`` or ``longitude``): WGS84 degrees, in either order (``lat,lon``, ``lon,lat``,
    ``latitude,longitude``). They are converted to a local east-north frame
    (:class:`hitchtrack.geodesy.LocalFrame`) recorded on the path (``path.frame``).

  Extra columns are allowed and ignored; the coordinates may be in any position. A header with
  both pairs is refused (say which one is meant by dropping the other).
* Every following line has as many cells as the header; the coordinates are numbers
  (whitespace around cells is ignored).
* Blank lines and lines starting with ``#`` (after optional whitespace) are skipped anywhere.
* Files are read as UTF-8; a leading byte-order mark (as spreadsheet programs write) is
  ignored. A file that is not UTF-8 is refused with its name and the line of the first bad
  byte.

Errors name the file and the 1-based line number (``docs/geo.md`` lists them).
"""

from __future__ import annotations

import io
import os
import warnings
from array import array
from collections.abc import Iterable, Iterator
from typing import IO

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._files import decode_utf8, write_text
from hitchtrack.io._path_input import fit_path, local_points, read_bytes, source_name
from hitchtrack.paths import Path, PathError

__all__ = ["LATITUDE_COLUMNS", "LONGITUDE_COLUMNS", "read_path_csv", "write_path_csv"]

#: Column names of the metric coordinates.
METRIC_COLUMNS = ("x", "y")
#: Header names accepted for the latitude column.
LATITUDE_COLUMNS = ("lat", "latitude")
#: Header names accepted for the longitude column.
LONGITUDE_COLUMNS = ("lon", "lng", "long", "longitude")

_EXPECTED = ("a header line naming the columns, containing 'x' and 'y' (e.g. 'x,y') or a "
             "latitude and a longitude (e.g. 'lat,lon')")


def _content_lines(lines: Iterable[str]) -> Iterator[tuple[int, str]]:
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        if number == 1:
            text = text.lstrip("\ufeff").strip()
        if text and not text.startswith("#"):
            yield number, text


def _column(names: list[str], choices: tuple[str, ...], header: tuple[int, str],
            source: str) -> int | None:
    found = [index for index, name in enumerate(names) if name in choices]
    if len(found) > 1:
        raise PathError(
            f"{source}: line {header[0]}: the header {header[1]!r} names the "
            f"{'/'.join(choices)} column more than once"
        )
    return found[0] if found else None


def _header(first: tuple[int, str], source: str) -> tuple[list[str], list[int], bool]:
    """Column names, the two coordinate columns and whether they are geodetic (lat, lon)."""
    header_line, header_text = first
    names = [cell.strip().lower() for cell in header_text.split(",")]
    for name in METRIC_COLUMNS:
        if names.count(name) > 1:
            raise PathError(f"{source}: line {header_line}: the header {header_text!r} names "
                            f"column {name!r} more than once")
    metric = [names.index(name) for name in METRIC_COLUMNS if name in names]
    latitude = _column(names, LATITUDE_COLUMNS, first, source)
    longitude = _column(names, LONGITUDE_COLUMNS, first, source)
    geodetic = [column for column in (latitude, longitude) if column is not None]
    if len(metric) == 2 and geodetic:
        raise PathError(
            f"{source}: line {header_line}: the header {header_text!r} has both metric "
            "('x', 'y') and latitude/longitude columns; keep one pair (rename the other)"
        )
    if len(metric) == 2:
        return names, metric, False
    if latitude is not None and longitude is not None:
        return names, [latitude, longitude], True
    if geodetic:
        missing = "a longitude ('lon')" if latitude is not None else "a latitude ('lat')"
        raise PathError(f"{source}: line {header_line}: expected {_EXPECTED}, found "
                        f"{header_text!r} (missing {missing} column)")
    absent = ", ".join(repr(name) for name in METRIC_COLUMNS if name not in names)
    raise PathError(f"{source}: line {header_line}: expected {_EXPECTED}, found "
                    f"{header_text!r} (missing column(s) {absent})")


def _parse(lines: Iterable[str], source: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """Coordinates (x, y or lat, lon), their line numbers and whether they are geodetic."""
    content = _content_lines(lines)
    first = next(content, None)
    if first is None:
        raise PathError(f"{source}: the file is empty; expected {_EXPECTED}")
    names, columns, geodetic = _header(first, source)
    labels = ("lat", "lon") if geodetic else METRIC_COLUMNS
    first_values = array("d")
    second_values = array("d")
    line_numbers = array("q")
    for number, text in content:
        cells = [cell.strip() for cell in text.split(",")]
        if len(cells) != len(names):
            raise PathError(
                f"{source}: line {number}: expected {len(names)} cells as in the header "
                f"{first[1]!r}, found {len(cells)} in {text!r}"
            )
        values = []
        for name, column in zip(labels, columns, strict=True):
            try:
                values.append(float(cells[column]))
            except ValueError:
                raise PathError(
                    f"{source}: line {number}: {name} = {cells[column]!r} is not a number"
                ) from None
        first_values.append(values[0])
        second_values.append(values[1])
        line_numbers.append(number)
    points = np.column_stack((np.frombuffer(first_values, dtype=float),
                              np.frombuffer(second_values, dtype=float))).reshape(-1, 2)
    return points, np.frombuffer(line_numbers, dtype=np.int64), geodetic


def _parse_plain(text: str, data: bytes, source: str
                 ) -> tuple[np.ndarray, np.ndarray, bool] | None:
    r""":func:`_parse` of the usual file, without a Python object per line; None for others.

    The usual file: the header on line 1, then one row of numbers per line, as many cells
    as the header, no blank or comment line, line ends ``\n`` or ``\r\n``. numpy's
    ``loadtxt`` reads the coordinates; anything else (or anything ``loadtxt`` refuses) goes
    to :func:`_parse`, which gives the errors their line numbers.
    """
    end = data.find(b"\n")
    if end < 0 or b"#" in data or data.count(b"\r") != data.count(b"\r\n"):
        return None
    first = text.split("\n", 1)[0].lstrip("\ufeff").strip()
    if not first:
        return None
    names, columns, geodetic = _header((1, first), source)
    body = data[end + 1:]
    raw = np.frombuffer(body, dtype=np.uint8)
    ends = np.flatnonzero(raw == ord("\n"))
    if body and body[-1:] != b"\n":
        ends = np.append(ends, len(body))
    commas = np.bincount(np.searchsorted(ends, np.flatnonzero(raw == ord(","))),
                         minlength=ends.size)
    if ends.size == 0 or commas.size != ends.size or np.any(commas != len(names) - 1):
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            points = np.loadtxt(io.BytesIO(body), delimiter=",", usecols=columns, dtype=float,
                                comments=None, ndmin=2, encoding="utf-8")
    except (ValueError, TypeError, OverflowError):
        return None
    if points.shape != (ends.size, 2):
        return None
    return points, np.arange(2, ends.size + 2, dtype=np.int64), geodetic


def read_path_csv(
    file: str | os.PathLike[str] | IO[str],
    *,
    frame: LocalFrame | None = None,
    smoothing: float = 0.5,
    max_curvature: float | None = None,
    allow_crossings: bool = False,
) -> Path:
    """Read a path from a CSV file of x, y [m] or lat, lon [deg] samples (see the module).

    Parameters
    ----------
    file : str, os.PathLike or text file object
        The file to read.
    frame : LocalFrame or None
        For latitude/longitude files, the local frame to convert into; ``None`` puts its
        origin at the first point. Ignored for metric x, y files (their path has no frame).
    smoothing : float
        Smoothing length ℓ [m] of :meth:`hitchtrack.paths.Path.from_points`; use 0 to
        interpolate the points exactly (e.g. for samples written by :func:`write_path_csv`).
    max_curvature : float or None
        Largest allowed |curvature| of the fitted path [1/m], or ``None``.
    allow_crossings : bool
        Accept a path that crosses itself at a point (a loop); one that runs over itself is
        refused anyway.

    Returns
    -------
    Path
        A path with one ``"sampled"`` segment; ``path.frame`` is the local frame for a
        latitude/longitude file, ``None`` for a metric one.

    Raises
    ------
    PathError
        If the file cannot be read or is not UTF-8 text, the header is missing or lacks a
        coordinate pair (the message gives the expected header and what was found), a line
        has the wrong number of cells or a non-numeric, NaN or infinite coordinate (the
        message gives the line number), a latitude/longitude is out of range or the points
        span more than a field (mis-projected), consecutive points repeat, the path runs over
        or crosses itself, or the fit fails (see :meth:`~hitchtrack.paths.Path.from_points`).
    """
    source = source_name(file)
    if isinstance(file, (str, os.PathLike)):
        data = read_bytes(file, source)
        text = decode_utf8(data, source, "CSV")
        parsed = _parse_plain(text, data, source)
        del data
        if parsed is None:
            parsed = _parse(io.StringIO(text, newline=""), source)
        del text
        points, line_numbers, geodetic = parsed
    else:
        points, line_numbers, geodetic = _parse(file, source)

    def label(index: int) -> str:
        return f"line {int(line_numbers[index])}"

    used = None
    if geodetic:
        points, used = local_points(points[:, 0], points[:, 1], frame=frame, label=label,
                                    source=source)
    return fit_path(points, label=label, source=source, smoothing=smoothing,
                    max_curvature=max_curvature, allow_crossings=allow_crossings, frame=used)


def write_path_csv(
    path: Path, file: str | os.PathLike[str] | IO[str], *, spacing: float = 0.1
) -> None:
    """Write regular x, y samples of a path as CSV (header ``x,y``).

    Parameters
    ----------
    path : Path
        The path to write.
    file : str, os.PathLike or text file object
        Destination (overwritten if it is a file name).
    spacing : float
        Largest distance between consecutive samples [m], > 0; both ends are written.

    Notes
    -----
    Values are written with the shortest decimal representation that reads back to the same
    float. Reading the file back with ``smoothing=0`` reproduces the path to the accuracy of
    cubic interpolation at this spacing: at 0.1 m, micrometres along smooth parts and a few
    hundredths of a millimetre where the curvature jumps (line → arc). The path's geodetic
    frame is not written (use :func:`hitchtrack.io.write_path_geojson` for that).
    """
    samples = path.sample(spacing)
    write_text(file, "x,y\n" + "".join(
        f"{x!r},{y!r}\n" for x, y in zip(samples.x.tolist(), samples.y.tolist(), strict=True)
    ))
