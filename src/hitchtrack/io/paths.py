"""Reference paths by name: path sets, path files and guidance-line specs; path summaries.

:func:`resolve_paths` turns command-line items (set names, path files of any format, ``ab:``
specs) into named paths; :func:`summarize_paths`, :func:`format_path_table` and
:func:`path_set_json` describe them. The file formats are read by
:func:`hitchtrack.io.path_files.read_paths` (CSV in :mod:`hitchtrack.io.path_csv`, GeoJSON in
:mod:`hitchtrack.io.geojson`, KML in :mod:`hitchtrack.io.kml`); :func:`read_path_csv` and
:func:`write_path_csv` are re-exported here.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._geo_common import MultiLine
from hitchtrack.io._path_input import listed_names
from hitchtrack.io.path_csv import read_path_csv, write_path_csv
from hitchtrack.io.path_files import read_paths
from hitchtrack.io.path_specs import is_path_spec, parse_path_spec
from hitchtrack.paths import PATH_SETS, Path, path_set, transition_labels

__all__ = [
    "PathSummary",
    "TransitionInfo",
    "format_path_table",
    "path_set_json",
    "read_path_csv",
    "resolve_path",
    "resolve_paths",
    "summarize_paths",
    "write_path_csv",
]

# ----------------------------------------------------------------------------------------------
# Path sets by name, and their description
# ----------------------------------------------------------------------------------------------


def resolve_paths(
    items: Sequence[str],
    *,
    smoothing: float = 0.5,
    frame: LocalFrame | None = None,
    multi: MultiLine = "parts",
    allow_crossings: bool = False,
) -> dict[str, Path]:
    """Named paths from a list of path-set names, path files and guidance-line specs.

    Parameters
    ----------
    items : sequence of str
        Each item is one of

        * the name of a set of :data:`hitchtrack.paths.PATH_SETS` (``"evaluation"``,
          ``"training"``, ``"validation"``, ``"field"``);
        * a guidance-line spec such as ``"ab:45.0,3.0;45.001,3.0;rows=4;spacing=6"``
          (:mod:`hitchtrack.io.path_specs`);
        * a path file: CSV (``x,y`` or ``lat,lon``), GeoJSON or KML
          (:func:`hitchtrack.io.path_files.read_paths`).

        Set names win over files of the same name, specs over files named like a spec.
    smoothing : float
        Smoothing length ℓ [m] used for the files (:meth:`hitchtrack.paths.Path.from_points`).
    frame : LocalFrame or None
        Local frame of every latitude/longitude item. ``None`` takes the frame of the first
        such item (its first point, or the frame a GeoJSON file records) for all of them, so
        that the paths of one command share one frame.
    multi : {"parts", "join"}
        What a multi-part line becomes (see :func:`~hitchtrack.io.path_files.read_paths`).
    allow_crossings : bool
        Accept file paths that cross themselves at a point (loops).

    Returns
    -------
    dict of str to Path
        The paths in the order given: a set's paths under their names, a file's path under
        the file name without folder and extension (``rows/east.csv`` → ``"east"``; a file of
        several lines gives ``"east-<line name>"``), a spec's under its ``name=`` (default
        ``ab`` / ``aplus``, rows ``ab-1`` …).

    Raises
    ------
    ValueError
        If ``items`` is empty or a plain string, an item is neither a set name, a spec nor an
        existing file (the message lists the sets), or two items give paths of the same name
        (the message names both items).
    PathError
        If a file or spec cannot be read (a ``ValueError`` too; the message names the file
        and line or feature).
    """
    if isinstance(items, str):
        raise ValueError(f"items must be a sequence of set names or path files, not the "
                         f"string {items!r}; use [{items!r}]")
    if not items:
        choices = ", ".join(PATH_SETS)
        raise ValueError(f"no paths asked for: give set names ({choices}) or path files")
    paths: dict[str, Path] = {}
    origin: dict[str, str] = {}
    shared = frame
    for item in items:
        if item in PATH_SETS:
            found = path_set(item)
        elif is_path_spec(item):
            found = parse_path_spec(item, frame=shared)
        elif os.path.isfile(item):
            found = read_paths(item, frame=shared, smoothing=smoothing, multi=multi,
                               allow_crossings=allow_crossings)
        else:
            what = "no such file" if not os.path.exists(item) else "not a file"
            choices = ", ".join(repr(choice) for choice in PATH_SETS)
            raise ValueError(f"{item!r} is neither a path set ({choices}), a guidance-line "
                             f"spec (ab:…, aplus:…) nor a path file ({what})")
        for name, path in found.items():
            if name in paths:
                raise ValueError(f"two paths are called {name!r}: one from {origin[name]!r}, "
                                 f"one from {item!r}; rename the file or drop an item")
            if shared is None and path.frame is not None:
                shared = path.frame
            paths[name] = path
            origin[name] = item
    return paths


def resolve_path(item: str, *, smoothing: float = 0.5, frame: LocalFrame | None = None,
                 multi: MultiLine = "parts",
                 allow_crossings: bool = False) -> Path:
    """The one path an item names: a set of one path, a spec of one line, a file of one line.

    Parameters
    ----------
    item : str
        As an item of :func:`resolve_paths` (e.g. ``"validation"``, ``"field.geojson"``,
        ``"ab:45.0,3.0;45.001,3.0"``).
    smoothing, frame, multi, allow_crossings
        As :func:`resolve_paths`.

    Returns
    -------
    Path
        The path.

    Raises
    ------
    ValueError
        As :func:`resolve_paths`, and if the item gives more than one path (the message
        names them).
    """
    found = resolve_paths([item], smoothing=smoothing, frame=frame, multi=multi,
                          allow_crossings=allow_crossings)
    if len(found) != 1:
        raise ValueError(f"{item!r} gives {len(found)} paths ({listed_names(found)}); expected "
                         "one: pick a single path, or join a multi-part line with "
                         "multi='join'")
    return next(iter(found.values()))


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
        Smallest radius of curvature [m] (:attr:`hitchtrack.paths.Path.smallest_radius`: 1 /
        max|c|, without a fitted path's overshoot at curvature steps); ``inf`` for a straight
        path.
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
    summaries = []
    for name, path in paths.items():
        labels = transition_labels(path)
        summaries.append(PathSummary(
            name=name,
            length=path.length,
            min_radius=path.smallest_radius,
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
