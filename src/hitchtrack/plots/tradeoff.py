"""Figure of the ``tradeoff`` study: accuracy against effort, the Pareto fronts, their knees."""

from __future__ import annotations

import math

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hitchtrack.experiments.studies.tradeoff import ParetoFront, TradeoffStudy
from hitchtrack.plots.compare import FigureHandle, colour_of

__all__ = ["FIGURE_OBJECTIVES", "plot_tradeoff_study"]

#: The fronts drawn (accuracy, effort): one panel each, every family of the front in it.
FIGURE_OBJECTIVES = (("worst_transition", "steering_rate_rms"),
                     ("median", "steering_rate_rms"),
                     ("worst_transition", "shift_travel"),
                     ("worst_transition", "shift_stroke_p95"))
#: Columns of the grid of panels.
COLUMNS = 2
#: Axis labels.
_AXES = {"worst_transition": "worst transition peak [m]", "median": "median |e| [m]",
         "steering_rate_rms": "steering rate RMS [rad/s]", "shift_travel": "shift travel [m]",
         "shift_stroke_p95": "stroke p95 [m]"}


def plot_tradeoff_study(study: TradeoffStudy, *, title: str | None = None) -> FigureHandle:
    """One panel per pair of objectives: every configuration, the fronts, the knees.

    In each panel (:data:`FIGURE_OBJECTIVES`, those with a front): effort on x, accuracy on y
    (log), every eligible configuration of each family as a dot in the family's colour, the
    family's front as a line through its points, its knee as a star; configurations on no front
    because a run failed are not drawn.

    Parameters
    ----------
    study : TradeoffStudy
        From :func:`hitchtrack.experiments.studies.tradeoff.run_tradeoff_study`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes keyed ``"<accuracy> vs <effort>"``.
    """
    fronts = [front for front in study.fronts() if front.family != "robot only"]
    if not fronts:
        raise ValueError("the study has no front to plot")
    pairs = [pair for pair in FIGURE_OBJECTIVES
             if any(front.objectives == pair for front in fronts)]
    rows = math.ceil(len(pairs) / COLUMNS)
    figure = Figure(figsize=(6.0 * COLUMNS, 4.2 * rows), layout="constrained")
    axes = {}
    families = list(study.families)
    for index, (accuracy, effort) in enumerate(pairs):
        ax = figure.add_subplot(rows, COLUMNS, index + 1)
        for front in fronts:
            if front.objectives == (accuracy, effort):
                _draw(ax, study, front, colour_of(front.family, families.index(front.family)))
        ax.set_yscale("log")
        ax.set_xlabel(_AXES[effort])
        ax.set_ylabel(_AXES[accuracy])
        ax.set_title(f"{_AXES[accuracy].split(' [')[0]} vs {_AXES[effort].split(' [')[0]}",
                     fontsize=10)
        ax.legend(fontsize=7)
        axes[f"{accuracy} vs {effort}"] = ax
    if title:
        figure.suptitle(title, fontsize=10)
    return FigureHandle(figure, axes)


def _draw(ax: Axes, study: TradeoffStudy, front: ParetoFront, colour: str) -> None:
    accuracy, effort = front.objectives
    points = [point for point in study.points if point.family == front.family and point.eligible]
    ax.plot([getattr(point, effort) for point in points],
            [getattr(point, accuracy) for point in points], "o", color=colour, alpha=0.35,
            markersize=4)
    ax.plot([getattr(point, effort) for point in front.points],
            [getattr(point, accuracy) for point in front.points], "-o", color=colour,
            markersize=5, label=f"{front.family} ({len(front.points)} of {front.candidates})")
    ax.plot([getattr(front.knee, effort)], [getattr(front.knee, accuracy)],
            "*", color=colour, markersize=15, markeredgecolor="k",
            label=f"knee: {front.knee.label}")
