"""Guidance lines written on the command line: ``ab:…`` and ``aplus:…`` path specs.

Grammar (parts separated by ``;``, so quote the spec in a shell)::

    ab:LAT,LON;LAT,LON[;OPTION…]          AB line through two WGS84 points [deg]
    aplus:LAT,LON;HEADING;length=M[;…]    A+ line: point and heading [deg clockwise from north]
    ab-xy:X,Y;X,Y[;OPTION…]               the same in local metres (x east, y north)
    aplus-xy:X,Y;HEADING;length=M[;…]     (heading in degrees clockwise from +y)

Options (``KEY=VALUE``):

* ``length=M``: length of an A+ line from A [m] (required for A+ lines, refused for AB);
* ``extension=M``: length added before A and after the end [m] (default 0);
* ``rows=N``: number of rows, the line included (default 1), with ``spacing=M`` [m] (required
  when N > 1), ``side=left|right`` (default left, looking along the line) and
  ``alternate=yes|no`` (reverse every other row; default no);
* ``name=TEXT``: the path's name (default ``ab`` / ``aplus``); rows are called
  ``NAME-1`` … ``NAME-N``.

The heading is the one a terminal shows, in degrees clockwise from (true) north; it is
converted to hitchtrack's radians counter-clockwise from east
(:meth:`hitchtrack.geodesy.LocalFrame.heading_from_north`).

Examples
--------
>>> paths = parse_path_spec("ab-xy:0,0;100,0;rows=3;spacing=6;side=right")
>>> list(paths), [round(float(p.position(0.0)[1]), 6) for p in paths.values()]
(['ab-1', 'ab-2', 'ab-3'], [0.0, -6.0, -12.0])
"""

from __future__ import annotations

import math
import re

from hitchtrack.geodesy import LocalFrame
from hitchtrack.paths import Path, PathError
from hitchtrack.paths.ablines import LatLon, a_plus_line, ab_line, rows

__all__ = ["PATH_SPEC_KINDS", "is_path_spec", "parse_path_spec"]

#: The kinds of spec, by prefix: (line, geodetic).
PATH_SPEC_KINDS = {"ab": ("ab", True), "aplus": ("aplus", True), "ab-xy": ("ab", False),
                   "aplus-xy": ("aplus", False)}
_PREFIX = re.compile(r"^\s*(ab|aplus|ab-xy|aplus-xy)\s*:", re.IGNORECASE)
_OPTIONS = ("length", "extension", "rows", "spacing", "side", "alternate", "name")
_MAX_ROWS = 1000


def is_path_spec(item: str) -> bool:
    """Whether a command-line item is a guidance-line spec (starts with ``ab:``, ``aplus:`` …)."""
    return bool(_PREFIX.match(item))


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise PathError(f"path spec {spec!r}: {what} {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise PathError(f"path spec {spec!r}: {what} must be finite, got {text.strip()!r}")
    return value


def _pair(text: str, what: str, spec: str, names: tuple[str, str]) -> tuple[float, float]:
    cells = text.split(",")
    if len(cells) != 2:
        raise PathError(f"path spec {spec!r}: {what} must be '{names[0].upper()},"
                        f"{names[1].upper()}', got {text.strip()!r}")
    return (_number(cells[0], f"{what} {names[0]}", spec),
            _number(cells[1], f"{what} {names[1]}", spec))


def parse_path_spec(spec: str, *, frame: LocalFrame | None = None) -> dict[str, Path]:
    """The paths of a guidance-line spec (grammar in the module docstring).

    Parameters
    ----------
    spec : str
        The spec, e.g. ``"ab:45.0,3.0;45.001,3.0;rows=4;spacing=6"``.
    frame : LocalFrame or None
        For ``ab:`` / ``aplus:`` specs, the frame to convert into (``None``: origin at A).
        Metric specs ignore it (their paths have no frame).

    Returns
    -------
    dict of str to Path
        The line, or its rows, by name.

    Raises
    ------
    PathError
        If the spec does not follow the grammar; the message quotes the spec and the part.
    """
    match = _PREFIX.match(spec)
    if match is None:
        raise PathError(f"path spec {spec!r}: expected it to start with one of "
                        f"{', '.join(k + ':' for k in PATH_SPEC_KINDS)}")
    kind, geodetic = PATH_SPEC_KINDS[match.group(1).lower()]
    parts = [part.strip() for part in spec[match.end():].split(";")]
    if len(parts) < 2:
        second = "B" if kind == "ab" else "HEADING"
        raise PathError(f"path spec {spec!r}: expected A;{second} after the prefix")
    names = ("lat", "lon") if geodetic else ("x", "y")
    options: dict[str, str] = {}
    for part in parts[2:]:
        key, equals, value = part.partition("=")
        key = key.strip().lower()
        if not equals or key not in _OPTIONS:
            raise PathError(f"path spec {spec!r}: option {part!r} is not one of "
                            f"{', '.join(option + '=…' for option in _OPTIONS)}")
        if key in options:
            raise PathError(f"path spec {spec!r}: option {key!r} is given twice")
        options[key] = value.strip()
    a = _pair(parts[0], "A", spec, names)
    point_a = LatLon(*a) if geodetic else a
    extension = _number(options.get("extension", "0"), "extension", spec)
    try:
        if kind == "ab":
            if "length" in options:
                raise PathError("length= applies to A+ lines; an AB line ends at B "
                                "(use extension= to lengthen it)")
            b = _pair(parts[1], "B", spec, names)
            point_b = LatLon(*b) if geodetic else b
            line = ab_line(point_a, point_b, extension=extension,
                           frame=frame if geodetic else None)
        else:
            if "length" not in options:
                raise PathError("an A+ line needs length=M [m]")
            length = _number(options["length"], "length", spec)
            degrees = _number(parts[1], "HEADING", spec)
            if geodetic:
                if not (abs(a[0]) <= 90.0 and abs(a[1]) <= 180.0):
                    raise PathError(f"A = {a} is not a WGS84 point (latitude in [-90, 90], "
                                    "longitude in [-180, 180]); are they swapped?")
                used = frame if frame is not None else LocalFrame(*a)
                heading = used.heading_from_north(a[0], a[1], degrees)
            else:
                used = None
                heading = math.remainder(math.pi / 2.0 - math.radians(degrees), 2.0 * math.pi)
            line = a_plus_line(point_a, heading, length, extension=extension, frame=used)
        count_text = options.get("rows", "1")
        if not re.fullmatch(r"\s*\d{1,6}\s*", count_text):
            raise PathError(f"rows={count_text!r} must be a whole number >= 1")
        count = int(count_text)
        if count > _MAX_ROWS:
            raise PathError(f"rows={count} is more than {_MAX_ROWS}")
        name = options.get("name", kind) or kind
        if count == 1:
            unused = [key for key in ("spacing", "side", "alternate") if key in options]
            if unused:
                raise PathError(f"{', '.join(key + '=' for key in unused)} need rows=N > 1")
            return {name: line}
        if "spacing" not in options:
            raise PathError(f"rows={count} needs spacing=M [m]")
        spacing = _number(options["spacing"], "spacing", spec)
        side = options.get("side", "left").lower()
        if side not in ("left", "right"):
            raise PathError(f"side={side!r} must be left or right")
        alternate = options.get("alternate", "no").lower()
        if alternate not in ("yes", "no", "true", "false", "1", "0"):
            raise PathError(f"alternate={alternate!r} must be yes or no")
        laid = rows(line, spacing, count, side=side,  # type: ignore[arg-type]
                    alternate=alternate in ("yes", "true", "1"))
    except PathError as error:
        message = str(error)
        if message.startswith("path spec "):
            raise
        raise PathError(f"path spec {spec!r}: {message}") from None
    return {f"{name}-{index}": row for index, row in enumerate(laid, start=1)}
