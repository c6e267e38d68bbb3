"""Figure of the paper-robot search: the predictive law against backstepping on each plant."""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from hitchtrack.experiments.studies.paper_robot import (
    MATCH_FACTOR,
    PAPER_RATIOS,
    PaperRobotSearch,
)
from hitchtrack.plots.compare import FigureHandle

__all__ = ["plot_paper_robot_study"]


def _peaks(ratios: tuple[float, ...] | list[float]) -> float:
    """Geometric mean of the five transition-peak ratios (NaN if one is missing)."""
    values = np.asarray(ratios[2:], dtype=float)
    return float(np.exp(np.mean(np.log(values)))) if np.all(values > 0) else math.nan


def plot_paper_robot_study(search: PaperRobotSearch, *, title: str | None = None) -> FigureHandle:
    """Predictive / backstepping median ratio against the transition-peak ratio, per variant.

    One dot per variant, coloured by family (implausible plants, whose backstepping is far
    from the paper's, in light grey); the paper's measured ratios as a star with the box of
    :data:`~hitchtrack.experiments.studies.paper_robot.MATCH_FACTOR` around it; log axes.

    Returns
    -------
    FigureHandle
        Axes keyed ``"ratios"``.
    """
    if not search.results:
        raise ValueError("the search has no variant to plot")
    figure = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = figure.add_subplot(1, 1, 1)
    families = list(dict.fromkeys(result.variant.family for result in search.results))
    palette = colormaps["tab20"]
    colours = {family: palette(index % 20) for index, family in enumerate(families)}
    for family in families:
        for plausible in (False, True):
            rows = [result for result in search.results
                    if result.variant.family == family and result.plausible == plausible]
            if not rows:
                continue
            ax.scatter([result.ratios[0] for result in rows],
                       [_peaks(result.ratios) for result in rows], s=12 if plausible else 6,
                       color=colours[family] if plausible else "0.8",
                       label=family if plausible else None, zorder=3 if plausible else 2)
    paper_median, paper_peaks = PAPER_RATIOS[0], _peaks(PAPER_RATIOS)
    ax.scatter([paper_median], [paper_peaks], marker="*", s=180, color="k", zorder=4,
               label="paper (measured)")
    ax.add_patch(_box(paper_median, paper_peaks))
    ax.axhline(1.0, color="0.5", linewidth=0.8)
    ax.axvline(1.0, color="0.5", linewidth=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("median: predictive / backstepping")
    ax.set_ylabel("transition peaks: predictive / backstepping (geometric mean)")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or "paper-robot search", fontsize=9)
    return FigureHandle(figure, {"ratios": ax})


def _box(x: float, y: float) -> Rectangle:
    return Rectangle((x / MATCH_FACTOR, y / MATCH_FACTOR), x * MATCH_FACTOR - x / MATCH_FACTOR,
                     y * MATCH_FACTOR - y / MATCH_FACTOR, fill=False, linestyle="--",
                     edgecolor="k", linewidth=0.8)
