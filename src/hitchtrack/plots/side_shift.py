"""Figure of the ``side-shift`` study: worst errors per mount and arm, and a close-up on D1."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.studies.side_shift_study import (
    ARMS,
    CLOSEUP,
    SideShiftStudy,
)
from hitchtrack.params import MOUNTS
from hitchtrack.paths import field_path
from hitchtrack.paths.library import FIELD_SECTIONS
from hitchtrack.plots.compare import FigureHandle, colour_of

__all__ = ["plot_side_shift_study"]

#: The summary panels: key, condition, what each bar is (the worst over tools and seeds of a
#: row's values), the axis label and the study's target on it [m] (``None``: relative).
_PANELS = (
    ("field D1/D2", "field", ("d1_max", "d2_max"), "field: D1/D2 worst error [m]", 0.04),
    ("field row SD", "field", ("row_sd",), "field: straight-row SD, worst [m]", 0.01),
    ("validation", "validation", ("worst_transition",),
     "validation: worst transition [m]", None),
)
#: The validation target: the coordinated arm's worst transition within this share of the
#: robot's alone.
_VALIDATION_SHARE = 0.3


def plot_side_shift_study(study: SideShiftStudy, *, title: str | None = None) -> FigureHandle:
    """Bars of the worst errors per mount and arm, and the close-up's traces.

    Top: for each mount, one bar per arm (robot only, + tool-steer, + coordinated): the worst
    D1/D2 maximum and the worst straight-row SD over the field runs (tools and seeds), and the
    worst transition on the validation path, with the study's targets dashed (on the
    validation panel, 0.3 × the robot's alone, per mount). Bottom: the close-up run
    (:data:`~hitchtrack.experiments.studies.side_shift_study.CLOSEUP`): the true implement
    error and the frame's position q against the implement's abscissa, section shaded.

    Parameters
    ----------
    study : SideShiftStudy
        From :func:`~hitchtrack.experiments.studies.side_shift_study.run_side_shift_study`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes keyed ``"field D1/D2"``, ``"field row SD"``, ``"validation"``, ``"close-up
        error"`` and ``"close-up shift"``.
    """
    if not study.rows:
        raise ValueError("the study has no run to plot")
    figure = Figure(figsize=(13.0, 7.5), layout="constrained")
    grid = figure.add_gridspec(2, 6)
    axes = {}
    mounts = list(MOUNTS)
    width = 0.8 / len(ARMS)
    for column, (key, condition, fields, label, target) in enumerate(_PANELS):
        ax = figure.add_subplot(grid[0, 2 * column:2 * column + 2])
        for number, arm in enumerate(ARMS):
            heights = []
            for mount in mounts:
                values = [getattr(row, name) for row in study.select(
                    condition=condition, mount=mount, arm=arm) for name in fields]
                finite = [value for value in values if not math.isnan(value)]
                heights.append(max(finite) if finite else math.nan)
            ax.bar(np.arange(len(mounts)) + (number - 1) * width, heights, width, label=arm,
                   color=colour_of(arm, number))
            if target is None and arm == "robot only":
                for index, height in enumerate(heights):
                    ax.hlines(_VALIDATION_SHARE * height, index - 0.4, index + 0.4,
                              colors="k", linestyles="--", linewidth=0.8)
        if target is not None:
            ax.axhline(target, color="k", linestyle="--", linewidth=0.8)
        ax.set_xticks(np.arange(len(mounts)), mounts)
        ax.set_ylabel(label, fontsize=8)
        axes[key] = ax
    axes["field D1/D2"].legend(fontsize=7)
    condition, tool, mount, seed, section = CLOSEUP
    spans = {span.name: span for span in field_path().segments}
    members = FIELD_SECTIONS[section]
    start = min(spans[member].start for member in members)
    end = max(spans[member].end for member in members)
    error_ax = figure.add_subplot(grid[1, :3])
    shift_ax = figure.add_subplot(grid[1, 3:], sharex=error_ax)
    for number, arm in enumerate(ARMS):
        trace = next((item for item in study.closeup if item.arm == arm), None)
        if trace is None or trace.time.size == 0:
            continue
        colour = colour_of(arm, number)
        error_ax.plot(trace.implement_s, trace.implement_error, color=colour, linewidth=0.9,
                      label=arm)
        if ARMS[arm] is not None:
            shift_ax.plot(np.interp(trace.tick_time, trace.time, trace.implement_s),
                          trace.shift, color=colour, linewidth=0.9, label=arm)
    for ax in (error_ax, shift_ax):
        ax.axvspan(start, end, color="0.92", zorder=0)
        ax.axhline(0.0, color="0.6", linewidth=0.6)
        ax.set_xlabel("implement abscissa s [m]")
    error_ax.set_ylabel("true implement error [m]")
    shift_ax.set_ylabel("frame position q [m]")
    error_ax.set_title(f"{condition}, {tool}, {mount}, seed {seed}: {section} shaded",
                       fontsize=9)
    error_ax.legend(fontsize=7)
    axes["close-up error"] = error_ax
    axes["close-up shift"] = shift_ax
    if title:
        figure.suptitle(title)
    return FigureHandle(figure, axes)
