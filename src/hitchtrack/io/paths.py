"""Reading and writing reference paths as CSV files of x, y samples [m].

Format
------
* Plain text, comma separated, one point per line, in the direction of travel.
* The first line that is neither blank nor a comment is the header. It names the columns and
  must contain ``x`` and ``y`` (case and surrounding whitespace ignored), e.g. ``x,y`` or
  ``x, y, speed``. Extra columns are allowed and ignored; ``x`` and ``y`` may be in any
  position.
* Every following line has as many cells as the header; ``x`` and ``y`` are numbers in metres
  (whitespace around cells is ignored).
* Blank lines and lines starting with ``#`` (after optional whitespace) are skipped anywhere.

Errors name the file and the 1-based line number.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from typing import IO

import numpy as np

from hitchtrack.paths import Path, PathError
from hitchtrack.paths.sampled import validate_points

__all__ = ["read_path_csv", "write_path_csv"]

#: Column names required in the header.
REQUIRED_COLUMNS = ("x", "y")


def _source_name(file: str | os.PathLike[str] | IO[str]) -> str:
    if isinstance(file, (str, os.PathLike)):
        return os.fspath(file)
    return str(getattr(file, "name", "<stream>"))


def _content_lines(lines: Iterable[str]) -> Iterator[tuple[int, str]]:
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        if text and not text.startswith("#"):
            yield number, text


def _parse(lines: Iterable[str], source: str) -> tuple[np.ndarray, list[int]]:
    content = _content_lines(lines)
    first = next(content, None)
    expected = "a header line naming the columns, containing 'x' and 'y' (e.g. 'x,y')"
    if first is None:
        raise PathError(f"{source}: the file is empty; expected {expected}")
    header_line, header_text = first
    names = [cell.strip().lower() for cell in header_text.split(",")]
    missing = [name for name in REQUIRED_COLUMNS if name not in names]
    if missing:
        raise PathError(
            f"{source}: line {header_line}: expected {expected}, found {header_text!r} "
            f"(missing column(s) {', '.join(repr(m) for m in missing)})"
        )
    for name in REQUIRED_COLUMNS:
        if names.count(name) > 1:
            raise PathError(
                f"{source}: line {header_line}: the header {header_text!r} names column "
                f"{name!r} more than once"
            )
    columns = [names.index(name) for name in REQUIRED_COLUMNS]
    rows: list[tuple[float, float]] = []
    line_numbers: list[int] = []
    for number, text in content:
        cells = [cell.strip() for cell in text.split(",")]
        if len(cells) != len(names):
            raise PathError(
                f"{source}: line {number}: expected {len(names)} cells as in the header "
                f"{header_text!r}, found {len(cells)} in {text!r}"
            )
        values = []
        for name, column in zip(REQUIRED_COLUMNS, columns, strict=True):
            try:
                values.append(float(cells[column]))
            except ValueError:
                raise PathError(
                    f"{source}: line {number}: {name} = {cells[column]!r} is not a number"
                ) from None
        rows.append((values[0], values[1]))
        line_numbers.append(number)
    return np.array(rows, dtype=float).reshape(-1, 2), line_numbers


def read_path_csv(
    file: str | os.PathLike[str] | IO[str],
    *,
    smoothing: float = 0.5,
    max_curvature: float | None = None,
) -> Path:
    """Read a path from a CSV file of x, y samples (format in the module docstring).

    Parameters
    ----------
    file : str, os.PathLike or text file object
        The file to read.
    smoothing : float
        Smoothing length ℓ [m] of :meth:`hitchtrack.paths.Path.from_points`; use 0 to
        interpolate the points exactly (e.g. for samples written by :func:`write_path_csv`).
    max_curvature : float or None
        Largest allowed |curvature| of the fitted path [1/m], or ``None``.

    Returns
    -------
    Path
        A path with one ``"sampled"`` segment.

    Raises
    ------
    PathError
        If the header is missing or lacks ``x``/``y`` (the message gives the expected header
        and what was found), a line has the wrong number of cells or a non-numeric, NaN or
        infinite x/y (the message gives the line number), consecutive points repeat, or the
        fit fails (see :meth:`~hitchtrack.paths.Path.from_points`).
    """
    source = _source_name(file)
    if isinstance(file, (str, os.PathLike)):
        with open(file, encoding="utf-8", newline="") as stream:
            points, line_numbers = _parse(stream, source)
    else:
        points, line_numbers = _parse(file, source)
    validate_points(points, label=lambda i: f"line {line_numbers[i]}", what=source)
    try:
        return Path.from_points(points, smoothing=smoothing, max_curvature=max_curvature)
    except PathError as error:
        raise PathError(f"{source}: {error}") from error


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
    hundredths of a millimetre where the curvature jumps (line → arc).
    """
    samples = path.sample(spacing)
    text = "x,y\n" + "".join(
        f"{x!r},{y!r}\n" for x, y in zip(samples.x.tolist(), samples.y.tolist(), strict=True)
    )
    if isinstance(file, (str, os.PathLike)):
        with open(file, "w", encoding="utf-8", newline="\n") as stream:
            stream.write(text)
    else:
        file.write(text)
