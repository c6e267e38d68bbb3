"""Figure of a recorded run: the traces on the path, zooms, the error along the path and in time.

Built like the comparison figure (:mod:`hitchtrack.plots.compare`): matplotlib's object API,
no pyplot, no ``show()``; the caller saves it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.analyses.evaluate import RunEvaluation
from hitchtrack.experiments.analyses.metrics import ordinal, transition_labels
from hitchtrack.plots.compare import (
    FigureHandle,
    _draw_path,
    _worst_transitions,
    _zoom,
    panel_title,
)

__all__ = ["plot_evaluation"]

#: Colour of the recorded implement trace.
RECORDED_COLOUR = "#1f77b4"


@dataclass(frozen=True)
class _RecordedRun:
    """A recorded run seen as a run with an implement trace (for the zooms)."""

    trace: RunEvaluation


def plot_evaluation(evaluation: RunEvaluation, *, title: str | None = None) -> FigureHandle:
    """Plot a recorded run evaluated against its path.

    Left: the reference path with the rear-axle and implement traces; right: zooms (6 m ×
    6 m) on the two transitions where the error peaks; bottom: the signed implement error
    along the path (transitions marked) and |error| against time (samples off the path in
    grey).

    Parameters
    ----------
    evaluation : RunEvaluation
        Result of :func:`hitchtrack.experiments.analyses.evaluate.evaluate_log`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes ``"path"``, ``"zoom:<transition>"``, ``"error"``, ``"time"``.
    """
    path = evaluation.path
    record = evaluation.record
    figure = Figure(figsize=(12.0, 11.0), layout="constrained")
    grid = figure.add_gridspec(3, 2, width_ratios=(1.3, 1.0))
    axes = {}
    path_ax = figure.add_subplot(grid[0:2, 0])
    _draw_path(path_ax, path)
    path_ax.plot(evaluation.rear_x, evaluation.rear_y, color="0.55", linewidth=0.8,
                 label="rear-axle centre O")
    path_ax.plot(evaluation.implement_x, evaluation.implement_y, color=RECORDED_COLOUR,
                 linewidth=1.1, label="implement point I")
    path_ax.set_aspect("equal")
    path_ax.set_xlabel("x [m]")
    path_ax.set_ylabel("y [m]")
    path_ax.legend(loc="best", fontsize=8, framealpha=0.6)
    path_ax.set_title(panel_title(record.mount, [record]), fontsize=10)
    axes["path"] = path_ax

    names = transition_labels(path)
    runs = [(record, _RecordedRun(evaluation), RECORDED_COLOUR)]
    for slot, transition in enumerate(_worst_transitions([record], 2)):
        zoom_ax = figure.add_subplot(grid[slot, 1])
        _zoom(zoom_ax, path, runs, path.transitions[transition],
              f"{ordinal(transition + 1)} t.p. {names[transition]}")
        axes[f"zoom:{transition + 1}"] = zoom_ax

    s = evaluation.implement_s
    on_path = (s >= 0.0) & (s <= path.length)
    error_ax = figure.add_subplot(grid[2, 0])
    error_ax.plot(s[on_path], evaluation.implement_error[on_path], color=RECORDED_COLOUR,
                  linewidth=1.0)
    for where in path.transitions:
        error_ax.axvline(where, color="0.6", linewidth=0.8, linestyle=":")
    error_ax.axhline(0.0, color="k", linewidth=0.6)
    error_ax.set_xlim(0.0, path.length)
    error_ax.set_xlabel("implement abscissa s [m]")
    error_ax.set_ylabel("implement error [m] (+ left)")
    error_ax.grid(True, alpha=0.3)
    axes["error"] = error_ax

    time_ax = figure.add_subplot(grid[2, 1])
    magnitude = np.abs(evaluation.implement_error)
    time = evaluation.log.time
    time_ax.plot(time, np.where(on_path, magnitude, np.nan), color=RECORDED_COLOUR,
                 linewidth=1.0, label="on the path")
    if not np.all(on_path):
        time_ax.plot(time, np.where(on_path, np.nan, magnitude), color="0.6", linewidth=0.8,
                     label="before / after the path")
        time_ax.legend(fontsize=8)
    time_ax.set_xlabel("t [s]")
    time_ax.set_ylabel("|implement error| [m]")
    time_ax.grid(True, alpha=0.3)
    axes["time"] = time_ax
    if title:
        figure.suptitle(title)
    return FigureHandle(figure=figure, axes=axes)
