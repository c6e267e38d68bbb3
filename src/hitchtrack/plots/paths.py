"""Figure of a set of reference paths: one small equal-aspect panel per path.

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

__all__ = ["SEGMENT_COLOURS", "plot_path_set"]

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


def plot_path_set(paths: Mapping[str, Path], *, title: str | None = None) -> FigureHandle:
    """Draw each path of a set in its own small equal-aspect panel.

    Segments are coloured by kind (:data:`SEGMENT_COLOURS`), the start is a green triangle
    pointing along the start heading, curvature transitions are open red circles; each panel
    is titled with the path's name, length and number of transitions.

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
        The figure and its panels keyed by path name.

    Raises
    ------
    ValueError
        If ``paths`` is empty.
    """
    if not paths:
        raise ValueError("no path to plot: the mapping is empty")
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
    if title:
        figure.suptitle(title)
    return FigureHandle(figure=figure, axes=axes)
