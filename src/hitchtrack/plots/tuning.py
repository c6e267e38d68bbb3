"""Figure of a tuning run: how the pooled RMSE is spread over each controller's grid."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.controllers.registry import CONTROLLER_LABELS
from hitchtrack.experiments.studies.equal_tuning import TuningRun
from hitchtrack.plots.compare import FigureHandle

__all__ = ["plot_tuning"]

_MOUNT_STYLES = {"FL": "-", "FR": "--", "RL": "-.", "RR": ":"}


def plot_tuning(run: TuningRun, *, title: str | None = None) -> FigureHandle:
    """Plot, per controller, every candidate's pooled RMSE sorted from best to worst.

    One panel per controller, one line per mount; failed candidates (a diverged or timed-out
    run) are left out and counted in the legend. A flat start means many candidates are nearly
    as good as the winner; a steep one, that the tuning matters.

    Parameters
    ----------
    run : TuningRun
        Result of :func:`hitchtrack.experiments.studies.equal_tuning.tune_controllers`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes keyed by controller name.
    """
    controllers = list(dict.fromkeys(search.controller for search in run.searches))
    if not controllers:
        raise ValueError("the tuning run has no search to plot")
    columns = min(3, len(controllers))
    rows = math.ceil(len(controllers) / columns)
    figure = Figure(figsize=(4.2 * columns, 3.4 * rows), layout="constrained")
    axes = {}
    for index, name in enumerate(controllers):
        ax = figure.add_subplot(rows, columns, index + 1)
        for search in (item for item in run.searches if item.controller == name):
            finite = np.sort(search.rmse[np.isfinite(search.rmse)])
            label = search.implement.label()
            if search.failures:
                label += f" ({search.failures} failed)"
            ax.plot(np.arange(1, finite.size + 1), finite,
                    linestyle=_MOUNT_STYLES.get(search.implement.label(), "-"), label=label)
        ax.set_yscale("log")
        ax.set_title(CONTROLLER_LABELS.get(name, name))
        ax.set_xlabel("candidate rank")
        ax.set_ylabel("pooled RMSE [m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        axes[name] = ax
    figure.suptitle(title or "hitchtrack tune: RMSE of every candidate on the training paths")
    return FigureHandle(figure=figure, axes=axes)
