"""Reading and writing reference paths as CSV files of x, y samples [m]; path sets by name.

:func:`resolve_paths` turns command-line items (set names or CSV files) into named paths;
:func:`summarize_paths`, :func:`format_path_table` and :func:`path_set_json` describe them.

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
* Files are read as UTF-8; a leading byte-order mark (as spreadsheet programs write) is
  ignored. A file that is not UTF-8 is refused with its name and the line of the first bad
  byte.

Errors name the file and the 1-based line number.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import IO, Any

import numpy as np

from hitchtrack.paths import PATH_SETS, Path, PathError, path_set
from hitchtrack.paths.sampled import validate_points

__all__ = [
    "PathSummary",
    "TransitionInfo",
    "format_path_table",
    "path_set_json",
    "read_path_csv",
    "resolve_paths",
    "summarize_paths",
    "write_path_csv",
]

#: Column names required in the header.
REQUIRED_COLUMNS = ("x", "y")


def _source_name(file: str | os.PathLike[str] | IO[str]) -> str:
    if isinstance(file, (str, os.PathLike)):
        return os.fspath(file)
    return str(getattr(file, "name", "<stream>"))


def _content_lines(lines: Iterable[str]) -> Iterator[tuple[int, str]]:
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        if number == 1:
            text = text.lstrip("\ufeff").strip()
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
        If the file is not UTF-8 text, the header is missing or lacks ``x``/``y`` (the message
        gives the expected header and what was found), a line has the wrong number of cells
        or a non-numeric, NaN or infinite x/y (the message gives the line number),
        consecutive points repeat, or the fit fails (see
        :meth:`~hitchtrack.paths.Path.from_points`).
    """
    source = _source_name(file)
    if isinstance(file, (str, os.PathLike)):
        with open(file, "rb") as binary:
            data = binary.read()
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as error:
            line = data.count(b"\n", 0, error.start) + 1
            raise PathError(
                f"{source}: line {line}: the file is not UTF-8 text (byte "
                f"{data[error.start:error.start + 1]!r} at offset {error.start}); save it as "
                "UTF-8 (or plain ASCII) CSV"
            ) from None
        points, line_numbers = _parse(io.StringIO(text, newline=""), source)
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


# ----------------------------------------------------------------------------------------------
# Path sets by name, and their description
# ----------------------------------------------------------------------------------------------


def resolve_paths(items: Sequence[str], *, smoothing: float = 0.5) -> dict[str, Path]:
    """Named paths from a list of path-set names and CSV files.

    Parameters
    ----------
    items : sequence of str
        Each item is either the name of a set of :data:`hitchtrack.paths.PATH_SETS`
        (``"evaluation"``, ``"training"``, ``"validation"``, ``"field"``) or the name of a CSV
        file of x, y samples (format in the module docstring). Set names win over files of
        the same name.
    smoothing : float
        Smoothing length ℓ [m] used for the CSV files (:func:`read_path_csv`).

    Returns
    -------
    dict of str to Path
        The paths in the order given: a set's paths under their names, a CSV file's path
        under the file name without folder and extension (``rows/east.csv`` → ``"east"``).

    Raises
    ------
    ValueError
        If ``items`` is empty or a plain string, an item is neither a set name nor an
        existing file (the message lists the sets), or two items give paths of the same name
        (the message names both items).
    PathError
        If a CSV file cannot be read (a ``ValueError`` too; the message names the file and
        line).
    """
    if isinstance(items, str):
        raise ValueError(f"items must be a sequence of set names or CSV files, not the "
                         f"string {items!r}; use [{items!r}]")
    if not items:
        choices = ", ".join(PATH_SETS)
        raise ValueError(f"no paths asked for: give set names ({choices}) or CSV files")
    paths: dict[str, Path] = {}
    origin: dict[str, str] = {}
    for item in items:
        if item in PATH_SETS:
            found = path_set(item)
        elif os.path.isfile(item):
            stem = os.path.splitext(os.path.basename(item))[0]
            found = {stem: read_path_csv(item, smoothing=smoothing)}
        else:
            what = "no such file" if not os.path.exists(item) else "not a file"
            choices = ", ".join(repr(choice) for choice in PATH_SETS)
            raise ValueError(f"{item!r} is neither a path set ({choices}) nor a CSV file "
                             f"({what})")
        for name, path in found.items():
            if name in paths:
                raise ValueError(f"two paths are called {name!r}: one from {origin[name]!r}, "
                                 f"one from {item!r}; rename the CSV file or drop an item")
            paths[name] = path
            origin[name] = item
    return paths


@dataclass(frozen=True)
class TransitionInfo:
    """One curvature transition of a path.

    Attributes
    ----------
    s : float
        Its abscissa [m].
    label : str
        The segments it joins, e.g. ``"L1→C1"`` (as the studies label transitions).
    """

    s: float
    label: str


@dataclass(frozen=True)
class PathSummary:
    """Key figures of one named path.

    Attributes
    ----------
    name : str
        Path name.
    length : float
        Arc length [m].
    min_radius : float
        Smallest radius of curvature 1 / max|c| [m]; ``inf`` for a straight path.
    transitions : tuple of TransitionInfo
        The curvature transitions, in order.
    """

    name: str
    length: float
    min_radius: float
    transitions: tuple[TransitionInfo, ...]

    def to_json(self) -> dict[str, Any]:
        """JSON object ``{"name", "length", "min_radius", "transitions": [{"s", "label"}]}``.

        ``min_radius`` is ``None`` (JSON null) for a straight path.
        """
        return {
            "name": self.name,
            "length": self.length,
            "min_radius": self.min_radius if math.isfinite(self.min_radius) else None,
            "transitions": [{"s": item.s, "label": item.label} for item in self.transitions],
        }


def summarize_paths(paths: Mapping[str, Path]) -> list[PathSummary]:
    """Length, smallest radius and transitions of each path, in the mapping's order.

    Parameters
    ----------
    paths : mapping of str to Path
        Named paths (e.g. from :func:`resolve_paths`).

    Returns
    -------
    list of PathSummary
        One per path.
    """
    from hitchtrack.experiments.metrics import transition_labels

    summaries = []
    for name, path in paths.items():
        curvature = path.max_abs_curvature
        labels = transition_labels(path)
        summaries.append(PathSummary(
            name=name,
            length=path.length,
            min_radius=1.0 / curvature if curvature > 0.0 else math.inf,
            transitions=tuple(TransitionInfo(s, label)
                              for s, label in zip(path.transitions, labels, strict=True)),
        ))
    return summaries


def format_path_table(paths: Mapping[str, Path], *, title: str | None = None) -> str:
    """A text table of named paths: name, length [m], min radius [m], number of transitions.

    Parameters
    ----------
    paths : mapping of str to Path
        Named paths.
    title : str, optional
        First line of the table; ``"<n> paths, <total> m"`` by default.

    Returns
    -------
    str
        The table, without a trailing newline; a straight path's min radius is shown as "–".
    """
    summaries = summarize_paths(paths)
    total = sum(item.length for item in summaries)
    width = max([len("name"), *(len(item.name) for item in summaries)])
    header = f"{'name':<{width}}  {'length [m]':>10}  {'min radius [m]':>14}  {'transitions':>11}"
    lines = [title or f"{len(summaries)} paths, {total:.1f} m", header, "-" * len(header)]
    for item in summaries:
        radius = f"{item.min_radius:.2f}" if math.isfinite(item.min_radius) else "–"
        lines.append(f"{item.name:<{width}}  {item.length:>10.2f}  {radius:>14}  "
                     f"{len(item.transitions):>11d}")
    return "\n".join(lines)


def path_set_json(paths: Mapping[str, Path]) -> dict[str, Any]:
    """The description of named paths as JSON data: ``{"paths": [PathSummary.to_json(), …]}``.

    Parameters
    ----------
    paths : mapping of str to Path
        Named paths.

    Returns
    -------
    dict
        Ready for :func:`json.dump` (no NaN or infinity).
    """
    return {"paths": [item.to_json() for item in summarize_paths(paths)]}
