"""Figure of a set of reference paths: one small equal-aspect panel per path, or one panel for rows.

Parallel rows (the ``rows=`` of a guidance-line spec: copies of one line shifted sideways) are
drawn together in one panel, each labelled with its name, since one panel per row would show a
lone line in a mostly empty frame.

Built with matplotlib's object API (no pyplot, no global state, no ``show()``); the caller saves
the figure (``FigureHandle.save``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from hitchtrack.paths import Path
from hitchtrack.plots.compare import FigureHandle

__all__ = ["PARALLEL_TOLERANCE", "SEGMENT_COLOURS", "are_parallel_rows", "plot_path_set"]

#: Colour of each segment kind, stable across figures.
SEGMENT_COLOURS = {
    "straight": "0.15",
    "arc": "#1f77b4",
    "clothoid": "#ff7f0e",
    "sampled": "#2ca02c",
}
#: Largest number of panel columns.
MAX_COLUMNS = 5
#: Width and height of one panel [in].
_PANEL_SIZE = (3.2, 3.0)
#: Sampling step of the drawn paths [m].
_DRAW_SPACING = 0.1
#: Paths are parallel rows when the distance of each one's points from the first path varies
#: by less than this fraction of its mean (dimensionless).
PARALLEL_TOLERANCE = 0.02
#: Points of each path compared with the first path by :func:`are_parallel_rows`.
_PARALLEL_SAMPLES = 64
#: Height of the rows panel [in] (its width follows the rows' aspect ratio).
_ROWS_HEIGHT = 6.0


def _draw_one(ax: Axes, path: Path) -> None:
    for span in path.segments:
        count = max(2, math.ceil((span.end - span.start) / _DRAW_SPACING) + 1)
        points = path.position(np.linspace(span.start, span.end, count))
        ax.plot(points[:, 0], points[:, 1], color=SEGMENT_COLOURS.get(span.kind, "0.5"),
                linewidth=1.4, solid_capstyle="butt")
    if path.transitions:
        marks = path.position(np.asarray(path.transitions))
        ax.plot(marks[:, 0], marks[:, 1], linestyle="none", marker="o", markersize=3.5,
                markerfacecolor="white", markeredgecolor="#d62728", markeredgewidth=1.0,
                zorder=3)
    start = path.position(0.0)
    heading = float(path.heading_at(0.0))
    # A triangle marker points up; turn it to point along the start heading.
    ax.plot(start[0], start[1], linestyle="none",
            marker=(3, 0, math.degrees(heading) - 90.0), markersize=9, color="#2ca02c",
            zorder=4)


def are_parallel_rows(paths: Mapping[str, Path]) -> bool:
    """Whether the paths are rows: parallels of the first path, each at its own distance.

    Parameters
    ----------
    paths : mapping of str to Path
        Named paths.

    Returns
    -------
    bool
        True when there are at least two paths and every path after the first lies entirely on
        one side of the first, at a distance that varies by less than
        :data:`PARALLEL_TOLERANCE` of its mean (straight or curved parallels), the distances
        of the paths all different.
    """
    items = list(paths.values())
    if len(items) < 2:
        return False
    first = items[0]
    offsets = [0.0]
    for path in items[1:]:
        along = np.linspace(0.0, path.length, _PARALLEL_SAMPLES)
        _, lateral = first.project_many(path.position(along))
        mean = float(np.mean(lateral))
        if mean == 0.0 or float(np.ptp(lateral)) > PARALLEL_TOLERANCE * abs(mean):
            return False
        offsets.append(mean)
    gaps = np.diff(np.sort(offsets))
    return bool(np.all(gaps > PARALLEL_TOLERANCE * np.max(np.abs(offsets))))


def _plot_rows(paths: Mapping[str, Path], title: str | None) -> FigureHandle:
    """All the rows in one equal-aspect panel, each named at its start."""
    points = np.concatenate([path.position(np.linspace(0.0, path.length, _PARALLEL_SAMPLES))
                             for path in paths.values()])
    span_x, span_y = (max(float(v), 1.0) for v in np.ptp(points, axis=0))
    width = min(16.0, max(6.0, _ROWS_HEIGHT * span_x / span_y))
    figure = Figure(figsize=(width, _ROWS_HEIGHT + 0.8), layout="constrained")
    ax = figure.add_subplot(1, 1, 1)
    for name, path in paths.items():
        _draw_one(ax, path)
        start = path.position(0.0)
        ax.annotate(name, (float(start[0]), float(start[1])), xytext=(4, -10),
                    textcoords="offset points", fontsize=7)
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.08)
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=8)
    lengths = [path.length for path in paths.values()]
    ax.set_title(f"{len(lengths)} parallel rows, {min(lengths):.1f}–{max(lengths):.1f} m"
                 if max(lengths) - min(lengths) >= 0.05 else
                 f"{len(lengths)} parallel rows of {lengths[0]:.1f} m", fontsize=9)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    _legend(figure, paths)
    if title:
        figure.suptitle(title)
    return FigureHandle(figure=figure, axes=dict.fromkeys(paths, ax))


def _legend(figure: Figure, paths: Mapping[str, Path]) -> None:
    """The segment kinds, the start and the transition markers, below the panels."""
    kinds = list(dict.fromkeys(span.kind for path in paths.values() for span in path.segments))
    handles = [Line2D([], [], color=SEGMENT_COLOURS.get(kind, "0.5"), linewidth=1.4, label=kind)
               for kind in kinds]
    handles.append(Line2D([], [], linestyle="none", marker=(3, 0, -90), markersize=8,
                          color="#2ca02c", label="start"))
    handles.append(Line2D([], [], linestyle="none", marker="o", markersize=4,
                          markerfacecolor="white", markeredgecolor="#d62728",
                          label="curvature transition"))
    figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8,
                  frameon=False)


def plot_path_set(paths: Mapping[str, Path], *, title: str | None = None) -> FigureHandle:
    """Draw each path of a set in its own small equal-aspect panel, or rows in one panel.

    Segments are coloured by kind (:data:`SEGMENT_COLOURS`), the start is a green triangle
    pointing along the start heading, curvature transitions are open red circles; each panel
    is titled with the path's name, length and number of transitions. Parallel rows
    (:func:`are_parallel_rows`) share one panel instead, each named at its start.

    Parameters
    ----------
    paths : mapping of str to Path
        Named paths, drawn in the mapping's order, row by row (at most
        :data:`MAX_COLUMNS` per row).
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        The figure and its panels keyed by path name (rows: every name keys the one panel).

    Raises
    ------
    ValueError
        If ``paths`` is empty.
    """
    if not paths:
        raise ValueError("no path to plot: the mapping is empty")
    if are_parallel_rows(paths):
        return _plot_rows(paths, title)
    columns = min(MAX_COLUMNS, len(paths))
    rows = math.ceil(len(paths) / columns)
    figure = Figure(figsize=(_PANEL_SIZE[0] * columns, _PANEL_SIZE[1] * rows + 0.6),
                    layout="constrained")
    axes = {}
    for index, (name, path) in enumerate(paths.items()):
        ax = figure.add_subplot(rows, columns, index + 1)
        _draw_one(ax, path)
        ax.set_aspect("equal", adjustable="datalim")
        ax.margins(0.08)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
        count = len(path.transitions)
        ax.set_title(f"{name}\n{path.length:.1f} m, {count} transition{'s' * (count != 1)}",
                     fontsize=9)
        if index % columns == 0:
            ax.set_ylabel("y [m]", fontsize=8)
        if index >= len(paths) - columns:
            ax.set_xlabel("x [m]", fontsize=8)
        axes[name] = ax
    _legend(figure, paths)
    if title:
        figure.suptitle(title)
    return FigureHandle(figure=figure, axes=axes)
