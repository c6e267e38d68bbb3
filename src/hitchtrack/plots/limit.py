"""Figure of the ``limit`` study: worst transition peak per controller, mount and condition."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.studies.limit_study import CONDITIONS, LIMIT_CONTROLLERS, LimitStudy
from hitchtrack.params import MOUNTS
from hitchtrack.plots.compare import FigureHandle, colour_of

__all__ = ["plot_limit_study"]


def plot_limit_study(study: LimitStudy, *, title: str | None = None) -> FigureHandle:
    """Bars of the worst transition peak [m] on the validation path, one panel per condition.

    The limit (the bound, when computed) and every controller per mount, on a log scale so
    that millimetres and decimetres read on one axis; the accuracy targets as dashed lines;
    runs that did not complete hatched and marked ×. When the study has evaluation paths, a
    last panel maps the preview controller's worst transition over the predictive law's per
    path and mount (the 0.25 target).

    Parameters
    ----------
    study : LimitStudy
        From :func:`hitchtrack.experiments.studies.limit_study.run_limit_study`.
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
    ratios = _ratios(study)
    panels = len(conditions) + (1 if ratios else 0)
    figure = Figure(figsize=(6.0 * panels, 4.2 if not ratios else 5.2), layout="constrained")
    axes = {}
    names = ["limit", *LIMIT_CONTROLLERS]
    mounts = list(MOUNTS)
    for index, condition in enumerate(conditions):
        ax = figure.add_subplot(1, panels, index + 1)
        width = 0.8 / len(names)
        for k, name in enumerate(names):
            values = []
            failed = []
            for mount_name in mounts:
                rows = study.select(condition=condition, path="validation", controller=name,
                                    mount=mount_name)
                values.append(rows[0].worst_transition if rows else np.nan)
                failed.append(bool(rows) and rows[0].status not in _FINISHED)
            if np.all(np.isnan(values)):
                continue
            where = np.arange(len(mounts)) + (k - len(names) / 2 + 0.5) * width
            bars = ax.bar(where, values, width, label=name, color=colour_of(name, k))
            for bar, did_fail in zip(bars, failed):
                if did_fail:
                    bar.set_hatch("xx")
                    ax.annotate("×", (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                                ha="center", va="bottom", fontsize=9)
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
    if ratios:
        axes["ratio"] = _ratio_panel(figure.add_subplot(1, panels, panels), ratios, mounts)
    if title:
        figure.suptitle(title)
    return FigureHandle(figure, axes)


#: Statuses of a finished run or bound.
_FINISHED = ("completed", "Solve_Succeeded")


def _ratios(study: LimitStudy) -> dict[str, dict[str, float]]:
    """Preview over predictive worst transition per path and mount (``paper`` condition)."""
    table: dict[str, dict[str, float]] = {}
    for row in study.select(condition="paper", controller="preview"):
        other = study.select(condition="paper", controller="predictive", path=row.path,
                             mount=row.mount)
        if other and other[0].worst_transition > 0 and not np.isnan(row.worst_transition):
            table.setdefault(row.path, {})[row.mount] = (row.worst_transition
                                                         / other[0].worst_transition)
    return table if len(table) > 1 else {}


def _ratio_panel(ax: Any, ratios: dict[str, dict[str, float]], mounts: list[str]) -> Any:
    """Heat map of the preview / predictive ratios, annotated, the 0.25 target as colour edge."""
    paths = list(ratios)
    grid = np.array([[ratios[path].get(mount_name, np.nan) for mount_name in mounts]
                     for path in paths])
    image = ax.imshow(grid, cmap="RdYlGn_r", vmin=0.0, vmax=0.5, aspect="auto")
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if not np.isnan(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.2f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(np.arange(len(mounts)), mounts)
    ax.set_yticks(np.arange(len(paths)), paths, fontsize=7)
    ax.set_title("preview / predictive worst transition (target ≤ 0.25)")
    ax.figure.colorbar(image, ax=ax, shrink=0.8)
    return ax
