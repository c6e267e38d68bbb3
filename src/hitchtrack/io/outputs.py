"""Where a command's results go: destinations checked before computing, one way of writing.

Every result file (table, figure, JSON, CSV, GeoJSON) is written by one rule:

* atomically: to a temporary file beside the destination, renamed over it when complete;
* with the mode any new file gets (``0o666`` less the umask);
* a symbolic link at the destination is **replaced** by the new file; the file it points to
  is never written, so nothing is written outside the output folder.

:func:`check_output_file` and :func:`check_output_folder` check a destination before a long
computation (a clear error instead of a failure at its end); :func:`figure_file` gives the
file a figure is really written to.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

from hitchtrack.io._files import atomic_path, atomic_text_file, write_text

__all__ = ["DEFAULT_OUT", "FIGURE_FORMATS", "atomic_path", "check_output_file",
           "check_output_folder", "figure_file", "json_number", "number_or_nan",
           "write_json_atomic", "write_text_atomic"]

#: The output folder of the commands that write a table and a figure, unless told otherwise.
DEFAULT_OUT = "hitchtrack-out"
#: The figure formats (file extensions) matplotlib writes without extra packages.
FIGURE_FORMATS = ("eps", "jpeg", "jpg", "pdf", "pgf", "png", "ps", "raw", "rgba", "svg",
                  "svgz", "tif", "tiff", "webp")


def _nearest_existing(folder: str) -> str:
    """``folder`` or its nearest ancestor that exists."""
    current = os.path.abspath(folder)
    while not os.path.exists(current):
        parent = os.path.dirname(current)
        if parent == current:
            break
        current = parent
    return current


def _check_can_create_in(folder: str, what: str) -> None:
    existing = _nearest_existing(folder)
    if not os.path.isdir(existing):
        raise ValueError(f"{what}: {existing!r} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{what}: cannot write in the folder {existing!r} (permission denied)")


def check_output_folder(folder: str | os.PathLike[str], *, what: str = "output folder") -> str:
    """Check that results can be written in ``folder`` (made later if missing); return it.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder.
    what : str
        What it is, for messages (``"--out"``).

    Raises
    ------
    ValueError
        If ``folder`` is empty, is a file, or cannot be made or written in.
    """
    name = os.fspath(folder)
    if not name:
        raise ValueError(f"{what}: an empty name is not a folder")
    if os.path.exists(name) and not os.path.isdir(name):
        raise ValueError(f"{what}: {name!r} is a file, not a folder")
    _check_can_create_in(name, what)
    return name


def check_output_file(file: str | os.PathLike[str], *, what: str = "output file") -> str:
    """Check that ``file`` can be written (its folder made if missing); return it.

    Raises
    ------
    ValueError
        If ``file`` is empty, is a folder, or its folder cannot be made or written in.
    """
    name = os.fspath(file)
    if not name:
        raise ValueError(f"{what}: an empty name is not a file")
    if os.path.isdir(name) and not os.path.islink(name):
        raise ValueError(f"{what}: {name!r} is a folder, not a file")
    _check_can_create_in(os.path.dirname(os.path.abspath(name)), what)
    return name


def figure_file(file: str | os.PathLike[str], *, what: str = "figure") -> str:
    """The file a figure named ``file`` is written to, checked (:func:`check_output_file`).

    A name without an extension gets ``.png`` (what matplotlib writes then).

    Examples
    --------
    >>> figure_file("run"), figure_file("run.pdf")
    ('run.png', 'run.pdf')

    Raises
    ------
    ValueError
        If the extension is not one of :data:`FIGURE_FORMATS`, or as :func:`check_output_file`.
    """
    name = os.fspath(file)
    if not name:
        raise ValueError(f"{what}: an empty name is not a file")
    stem, extension = os.path.splitext(name)
    if not extension or extension == ".":
        name = (stem if extension else name) + ".png"
    elif extension[1:].lower() not in FIGURE_FORMATS:
        raise ValueError(f"{what}: unknown figure format {extension!r} in {name!r}; use one of "
                         + ", ".join(f".{ext}" for ext in FIGURE_FORMATS))
    return check_output_file(name, what=what)


def write_text_atomic(text: str, file: str | os.PathLike[str]) -> str:
    r"""Write ``text`` (UTF-8, ``\n`` line ends) to ``file`` by the module's rule; return it."""
    write_text(file, text)
    return os.fspath(file)


def write_json_atomic(data: Any, file: str | os.PathLike[str]) -> None:
    """Write ``data`` as indented JSON to ``file`` atomically (temporary file, then rename).

    An interrupted write never leaves a truncated file behind. NaN is written as ``null``.
    """
    with atomic_text_file(file, suffix=".json") as stream:
        json.dump(_null_nan(data), stream, indent=2)
        stream.write("\n")


def json_number(value: float) -> float | None:
    """A float for a JSON row: NaN as ``None`` (``null``)."""
    return None if math.isnan(value) else float(value)


def number_or_nan(value: float | None) -> float:
    """Inverse of :func:`json_number`: ``None`` as NaN."""
    return math.nan if value is None else float(value)


def _null_nan(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: _null_nan(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_null_nan(item) for item in value]
    return value
