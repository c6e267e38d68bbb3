"""Figure of the ``limit`` study: worst transition peak per controller, mount and condition."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.limit_study import CONDITIONS, LIMIT_CONTROLLERS, LimitStudy
from hitchtrack.params import MOUNTS
from hitchtrack.plots.compare import FigureHandle, colour_of

__all__ = ["plot_limit_study"]


def plot_limit_study(study: LimitStudy, *, title: str | None = None) -> FigureHandle:
    """Bars of the worst transition peak [m] on the validation path, one panel per condition.

    The limit (the bound, when computed) and every controller per mount, on a log scale so
    that millimetres and decimetres read on one axis; the issue's targets as dashed lines.

    Parameters
    ----------
    study : LimitStudy
        From :func:`hitchtrack.experiments.limit_study.run_limit_study`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes keyed by condition name.
    """
    conditions = [name for name in CONDITIONS
                  if study.select(condition=name, path="validation")]
    if not conditions:
        raise ValueError("the study has no validation-path run to plot")
    figure = Figure(figsize=(6.0 * len(conditions), 4.2), layout="constrained")
    axes = {}
    names = ["limit", *LIMIT_CONTROLLERS]
    mounts = list(MOUNTS)
    for index, condition in enumerate(conditions):
        ax = figure.add_subplot(1, len(conditions), index + 1)
        width = 0.8 / len(names)
        for k, name in enumerate(names):
            values = []
            for mount_name in mounts:
                rows = study.select(condition=condition, path="validation", controller=name,
                                    mount=mount_name)
                values.append(rows[0].worst_transition if rows else np.nan)
            if np.all(np.isnan(values)):
                continue
            ax.bar(np.arange(len(mounts)) + (k - len(names) / 2 + 0.5) * width, values, width,
                   label=name, color=colour_of(name, k))
        target = 0.02 if condition == "paper" else 0.05
        ax.axhline(target, color="black", linestyle="--", linewidth=0.8,
                   label=f"target {target:g} m")
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(mounts)), mounts)
        terrain, observer, noise = CONDITIONS[condition]
        ax.set_title(f"{condition}: {terrain}, {observer}{', GNSS noise' if noise else ''}")
        ax.set_ylabel("worst transition peak |e_I| [m]")
        ax.legend(fontsize="small")
        axes[condition] = ax
    if title:
        figure.suptitle(title)
    return FigureHandle(figure, axes)
