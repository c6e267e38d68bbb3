"""What the GeoJSON and KML readers share: lines of WGS84 positions, joined parts, fitting.

Private to :mod:`hitchtrack.io`. :mod:`.geojson` and :mod:`.kml` turn their format into
:class:`GeoLine` s (a name, the place in the file, longitudes and latitudes [deg] and a label
per position), join the parts of a multi-part line with :func:`join_parts` when asked
(``multi="join"``), and hand the lines to :func:`fit_lines`, which converts them through one
:class:`~hitchtrack.geodesy.LocalFrame` (:func:`~hitchtrack.io._path_input.local_points`) and
fits a path through each (:func:`~hitchtrack.io._path_input.fit_path`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._path_input import fit_path, local_points
from hitchtrack.paths import Path, PathError

#: What a multi-part line (GeoJSON MultiLineString, KML MultiGeometry) becomes: one path per
#: part, or one path through all parts in order.
MULTI_LINE_MODES = ("parts", "join")

MultiLine = Literal["parts", "join"]


class PointLabels(Sequence[str]):
    """The place of each position of a line in its file, made into text only when asked.

    Label ``i`` is ``f"{word} {numbers[i]}"`` (``"line 12"``, ``"position 5"``), prefixed by
    ``f"{places[owners[i]]}, "`` when ``owners`` is given (``"part 2, position 1"``). Holding
    integers rather than one string per position keeps a line of 10⁶ positions small.

    Parameters
    ----------
    word : str
        What a number counts (``"line"``, ``"position"``).
    numbers : array_like of int, shape (N,)
        The number of each position.
    places : sequence of str, optional
        The prefixes.
    owners : array_like of int, shape (N,), optional
        Index into ``places`` of each position.
    """

    __slots__ = ("numbers", "owners", "places", "word")

    def __init__(self, word: str, numbers: ArrayLike, places: Sequence[str] = (),
                 owners: ArrayLike | None = None) -> None:
        self.word = word
        self.numbers = np.asarray(numbers, dtype=np.int64).reshape(-1)
        self.places = tuple(places)
        self.owners = None if owners is None else np.asarray(owners, dtype=np.int64).reshape(-1)

    @classmethod
    def counting(cls, word: str, count: int) -> PointLabels:
        """Labels ``word 1`` … ``word count``."""
        return cls(word, np.arange(1, count + 1))

    def __len__(self) -> int:
        return int(self.numbers.size)

    @overload
    def __getitem__(self, index: int) -> str: ...
    @overload
    def __getitem__(self, index: slice) -> PointLabels: ...
    def __getitem__(self, index: int | slice) -> str | PointLabels:
        if isinstance(index, slice):
            return PointLabels(self.word, self.numbers[index], self.places,
                               None if self.owners is None else self.owners[index])
        text = f"{self.word} {int(self.numbers[index])}"
        if self.owners is not None:
            text = f"{self.places[int(self.owners[index])]}, {text}"
        return text

    def __iter__(self) -> Iterator[str]:
        return (self[index] for index in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence):
            return NotImplemented
        return list(self) == list(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"PointLabels({self.word!r}, {len(self)} positions)"


@dataclass(frozen=True)
class GeoLine:
    """One line of a file, before conversion.

    Attributes
    ----------
    name : str
        The name of the path it becomes.
    where : str
        Its place in the file, for messages (``"feature 2, part 1"``).
    longitude, latitude : ndarray of float, shape (N,)
        Its positions [deg, WGS84], in file order.
    labels : PointLabels
        The place of each position in the file (``"position 5"``, ``"line 12"``).
    """

    name: str
    where: str
    longitude: np.ndarray
    latitude: np.ndarray
    labels: PointLabels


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
    longitude: list[np.ndarray] = []
    latitude: list[np.ndarray] = []
    numbers: list[np.ndarray] = []
    owners: list[np.ndarray] = []
    places = [part.where.rsplit(", ", 1)[-1] for part in parts]
    for index, part in enumerate(parts):
        start = int(bool(longitude) and part.longitude.size > 0
                    and (part.longitude[0], part.latitude[0]) == (longitude[-1][-1],
                                                                  latitude[-1][-1]))
        if part.longitude.size - start > 0:
            longitude.append(part.longitude[start:])
            latitude.append(part.latitude[start:])
            numbers.append(part.labels.numbers[start:])
            owners.append(np.full(part.longitude.size - start, index))
    word = parts[0].labels.word if parts else "position"
    labels = (PointLabels(word, _joined(numbers, np.int64), places, _joined(owners, np.int64))
              if qualify_labels else PointLabels(word, _joined(numbers, np.int64)))
    return GeoLine(name, where, _joined(longitude, float), _joined(latitude, float), labels)


def _joined(arrays: list[np.ndarray], dtype: type) -> np.ndarray:
    return np.concatenate(arrays) if arrays else np.zeros(0, dtype=dtype)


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
