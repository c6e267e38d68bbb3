"""Figure of the ``robustness`` study: a CDF per controller, one-factor sensitivity curves."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from hitchtrack.experiments.studies.robustness import (
    ADAPTIVE_MAX,
    ADAPTIVE_P95,
    RobustnessStudy,
)
from hitchtrack.params import MOUNTS
from hitchtrack.plots.compare import FigureHandle, colour_of
from hitchtrack.robots import SENSITIVITY_FACTORS

__all__ = ["plot_robustness_study"]

#: Columns of the figure's grid of panels.
COLUMNS = 4
#: How each sensitivity factor's value is shown: axis label and scale to the shown unit.
_FACTOR_AXES = {
    "steering_time_constant": ("steering lag τ [s]", 1.0),
    "steering_dead_time": ("dead time [s]", 1.0),
    "steering_deadband": ("dead zone [°]", 180.0 / math.pi),
    "steering_offset": ("sensor offset [°]", 180.0 / math.pi),
    "wheelbase": ("wheelbase change [%]", 100.0),
    "cornering_stiffness": ("cornering stiffness [× ground]", 1.0),
}


def plot_robustness_study(study: RobustnessStudy, *, title: str | None = None) -> FigureHandle:
    """CDFs of the worst transition peak per controller and the sensitivity curves.

    One panel per controller: the empirical CDF over the runs (robots × paths) of the worst
    transition peak [m] for each mount, on a log axis, with the adapting controller's p95 and
    max targets as dashed lines. Then one panel per sensitivity factor: the largest worst
    transition peak over the four mounts against the factor's value, one line per controller
    (log axis); runs that did not complete are marked ×.

    Parameters
    ----------
    study : RobustnessStudy
        From :func:`hitchtrack.experiments.studies.robustness.run_robustness_study`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes keyed ``"cdf <controller>"`` and ``"sensitivity <factor>"``.
    """
    if not study.runs:
        raise ValueError("the study has no run to plot")
    factors = [factor for factor in SENSITIVITY_FACTORS
               if any(point.factor == factor for point in study.sensitivity)]
    panels = len(study.variants) + len(factors)
    rows = math.ceil(panels / COLUMNS)
    figure = Figure(figsize=(4.0 * COLUMNS, 3.2 * rows), layout="constrained")
    axes = {}
    for index, variant in enumerate(study.variants):
        ax = figure.add_subplot(rows, COLUMNS, index + 1)
        for number, mount_name in enumerate(MOUNTS):
            values = np.sort([run.worst_transition for run in study.select(
                variant=variant, mount=mount_name) if not math.isnan(run.worst_transition)])
            if values.size == 0:
                continue
            share = np.arange(1, values.size + 1) / values.size
            ax.step(values, share, where="post", label=mount_name,
                    color=colour_of(mount_name, number))
        for bound in (ADAPTIVE_P95, ADAPTIVE_MAX):
            ax.axvline(bound, color="0.5", linestyle="--", linewidth=0.8)
        ax.axhline(0.95, color="0.8", linewidth=0.6)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(0.0, 1.02)
        ax.set_title(variant)
        ax.set_xlabel("worst transition peak [m]")
        ax.set_ylabel("share of runs")
        ax.legend(fontsize=7, loc="lower right")
        axes[f"cdf {variant}"] = ax
    for offset, factor in enumerate(factors):
        ax = figure.add_subplot(rows, COLUMNS, len(study.variants) + offset + 1)
        label, scale = _FACTOR_AXES[factor]
        points = [point for point in study.sensitivity if point.factor == factor]
        levels = sorted({point.value for point in points})
        for number, variant in enumerate(study.variants):
            curve, failed = [], []
            for value in levels:
                here = [point for point in points
                        if point.variant == variant and point.value == value]
                worst = [point.worst_transition for point in here]
                curve.append(max(worst) if worst else math.nan)
                failed.append(any(point.status != "completed" for point in here))
            if all(math.isnan(value) for value in curve):
                continue
            shown = np.asarray(levels) * scale
            ax.plot(shown, curve, marker="o", markersize=3, label=variant,
                    color=colour_of(variant, number))
            bad = np.asarray(failed)
            if bad.any():
                ax.plot(shown[bad], np.asarray(curve)[bad], "x", color="k")
        ax.set_yscale("log")
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(label)
        ax.set_ylabel("worst transition, max of mounts [m]", fontsize=8)
        ax.set_title(f"sensitivity: {factor}", fontsize=9)
        axes[f"sensitivity {factor}"] = ax
    if factors:
        axes[f"sensitivity {factors[0]}"].legend(fontsize=6)
    if title:
        figure.suptitle(title)
    return FigureHandle(figure, axes)
