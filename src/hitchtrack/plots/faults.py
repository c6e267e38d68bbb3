"""Figure of the ``faults`` study: |implement error| over time, per fault and path."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.studies.faults import FaultStudy
from hitchtrack.plots.compare import FigureHandle

__all__ = ["plot_fault_study"]


def plot_fault_study(study: FaultStudy, *, title: str | None = None) -> FigureHandle:
    """One panel per fault (rows) and path (columns): |e| with and without the fault.

    The fault's window is shaded, the fault-free run is grey, a cross marks where the
    supervisor asked for a stop.

    Parameters
    ----------
    study : FaultStudy
        The study (:func:`hitchtrack.experiments.studies.faults.run_fault_study`).
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        Axes named ``"<path>/<fault>"``.
    """
    paths = list(dict.fromkeys(row.path for row in study.rows))
    faults = [name for name in dict.fromkeys(row.fault for row in study.rows) if name != "none"]
    rows = max(len(faults), 1)
    figure = Figure(figsize=(5.0 * len(paths), 1.9 * rows + 0.8), layout="constrained")
    grid = figure.add_gridspec(rows, len(paths))
    reference = {row.path: run for row, run in zip(study.rows, study.runs)
                 if row.fault == "none"}
    axes = {}
    for column, path_name in enumerate(paths):
        for line, fault in enumerate(faults):
            ax = figure.add_subplot(grid[line, column])
            axes[f"{path_name}/{fault}"] = ax
            base = reference[path_name].result.trace
            ax.plot(base.time, np.abs(base.implement_error), color="0.6", lw=0.8,
                    label="no fault")
            for row, run in zip(study.rows, study.runs):
                if row.path != path_name or row.fault != fault:
                    continue
                trace = run.result.trace
                ax.plot(trace.time, np.abs(trace.implement_error), color="#1f77b4", lw=0.9,
                        label=fault)
                start, end = row.window
                finish = float(trace.time[-1])
                ax.axvspan(start, min(end, max(finish, start)), color="#ff7f0e", alpha=0.15)
                if row.stopped and not math.isnan(row.stop_time):
                    ax.plot([row.stop_time], [abs(float(trace.implement_error[-1]))], "x",
                            color="#d62728", ms=8, label=f"stop: {row.stop_reason}")
            ax.set_ylabel("|e| [m]")
            ax.set_title(f"{path_name}: {fault}", fontsize=9)
            ax.legend(fontsize=7, loc="upper right")
            if line == rows - 1:
                ax.set_xlabel("time [s]")
    if title:
        figure.suptitle(title, fontsize=9)
    return FigureHandle(figure, axes)
