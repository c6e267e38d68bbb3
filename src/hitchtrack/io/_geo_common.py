"""What the GeoJSON and KML readers share: lines of WGS84 positions, joined parts, fitting.

Private to :mod:`hitchtrack.io`. :mod:`.geojson` and :mod:`.kml` turn their format into
:class:`GeoLine` s (a name, the place in the file, longitudes and latitudes [deg] and a label
per position), join the parts of a multi-part line with :func:`join_parts` when asked
(``multi="join"``), and hand the lines to :func:`fit_lines`, which converts them through one
:class:`~hitchtrack.geodesy.LocalFrame` (:func:`~hitchtrack.io._path_input.local_points`) and
fits a path through each (:func:`~hitchtrack.io._path_input.fit_path`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._path_input import fit_path, local_points
from hitchtrack.paths import Path, PathError

#: What a multi-part line (GeoJSON MultiLineString, KML MultiGeometry) becomes: one path per
#: part, or one path through all parts in order.
MULTI_LINE_MODES = ("parts", "join")

MultiLine = Literal["parts", "join"]


@dataclass(frozen=True)
class GeoLine:
    """One line of a file, before conversion.

    Attributes
    ----------
    name : str
        The name of the path it becomes.
    where : str
        Its place in the file, for messages (``"feature 2, part 1"``).
    longitude, latitude : list of float
        Its positions [deg, WGS84], in file order.
    labels : list of str
        The place of each position in the file (``"position 5"``, ``"line 12"``).
    """

    name: str
    where: str
    longitude: list[float]
    latitude: list[float]
    labels: list[str]


def check_multi(multi: str) -> None:
    """Refuse a ``multi`` that is not one of :data:`MULTI_LINE_MODES` (PathError)."""
    if multi not in MULTI_LINE_MODES:
        raise PathError(f"multi must be one of {MULTI_LINE_MODES}, got {multi!r}")


def join_parts(parts: Sequence[GeoLine], name: str, where: str, *,
               qualify_labels: bool) -> GeoLine:
    """One line through the parts in order (``multi="join"``).

    A position shared by the end of one part and the start of the next is taken once.

    Parameters
    ----------
    parts : sequence of GeoLine
        The parts, in order.
    name, where : str
        The name and place of the joined line.
    qualify_labels : bool
        Prefix each position's label with its part's place (the last item of the part's
        ``where``: ``"part 2, position 1"``), for formats whose labels repeat across parts.

    Returns
    -------
    GeoLine
        The joined line.
    """
    longitude: list[float] = []
    latitude: list[float] = []
    labels: list[str] = []
    for part in parts:
        start = int(bool(longitude) and bool(part.longitude)
                    and (part.longitude[0], part.latitude[0]) == (longitude[-1], latitude[-1]))
        longitude += part.longitude[start:]
        latitude += part.latitude[start:]
        if qualify_labels:
            place = part.where.rsplit(", ", 1)[-1]
            labels += [f"{place}, {label}" for label in part.labels[start:]]
        else:
            labels += part.labels[start:]
    return GeoLine(name, where, longitude, latitude, labels)


def fit_lines(
    lines: Sequence[GeoLine],
    *,
    source: str,
    frame: LocalFrame | None,
    smoothing: float,
    max_curvature: float | None,
    allow_crossings: bool,
    rename_hint: str,
) -> dict[str, Path]:
    """Convert the lines into one local frame and fit a path through each.

    Parameters
    ----------
    lines : sequence of GeoLine
        The lines, in file order.
    source : str
        The file name, for messages.
    frame : LocalFrame or None
        The frame to convert into; ``None`` puts the origin at the first point of the first
        line. All lines share the frame.
    smoothing, max_curvature, allow_crossings
        The fit options of :func:`hitchtrack.io.path_files.read_paths` ([m], [1/m], bool).
    rename_hint : str
        What the message for two lines of one name tells the user to do
        (``"give the features distinct 'name' properties"``).

    Returns
    -------
    dict of str to Path
        The paths by name, in order, each with ``path.frame`` set.

    Raises
    ------
    PathError
        For two lines of the same name, and as :func:`~hitchtrack.io._path_input.local_points`
        and :func:`~hitchtrack.io._path_input.fit_path`; the message starts with the file and
        the line's place.
    """
    paths: dict[str, Path] = {}
    for line in lines:
        where = f"{source}: {line.where}"
        if line.name in paths:
            raise PathError(f"{where}: a second line is called {line.name!r}; {rename_hint}")
        label = line.labels.__getitem__
        points, frame = local_points(line.latitude, line.longitude, frame=frame, label=label,
                                     source=where)
        paths[line.name] = fit_path(
            points, label=label, source=where, smoothing=smoothing, max_curvature=max_curvature,
            allow_crossings=allow_crossings, frame=frame)
    return paths
