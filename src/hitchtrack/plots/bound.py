"""Figure of a tracking bound: the optimal traces on the path, the error and the steering."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.analyses.bound import BoundResult
from hitchtrack.paths import Path
from hitchtrack.plots.compare import FigureHandle

__all__ = ["plot_bound"]


def plot_bound(path: Path, result: BoundResult, *, title: str = "") -> FigureHandle:
    """Plot a bound: path, robot and implement traces; error and steering along the path.

    Parameters
    ----------
    path : Path
        The reference path of ``result``.
    result : BoundResult
        The bound (:func:`hitchtrack.experiments.analyses.bound.tracking_bound`).
    title : str
        Title of the path panel; a description of the case by default.

    Returns
    -------
    FigureHandle
        Axes ``"path"`` (x, y [m]), ``"error"`` (implement error [mm] vs s [m], the solve's at
        its samples and the open-loop replay's at 100 Hz) and ``"steering"`` (actual angle and
        command [rad], and the steering rate [rad/s] on a second axis, vs the implement's s).
    """
    figure = Figure(figsize=(11, 8), layout="constrained")
    grid = figure.add_gridspec(2, 2, width_ratios=(1.2, 1.0))
    path_ax = figure.add_subplot(grid[:, 0])
    samples = path.sample(max(0.05, path.length / 2000.0))
    path_ax.plot(samples.x, samples.y, color="0.75", linewidth=4.0, label="reference path")
    trace = result.replay.trace
    path_ax.plot(trace.rear_x, trace.rear_y, color="0.35", linewidth=0.9,
                 label="rear-axle centre O (replay)")
    path_ax.plot(trace.implement_x, trace.implement_y, color="#2ca02c", linewidth=1.2,
                 label="implement point I (replay)")
    path_ax.set_aspect("equal")
    path_ax.set_xlabel("x [m]")
    path_ax.set_ylabel("y [m]")
    path_ax.legend(loc="best", fontsize=8)
    path_ax.set_title(title or (
        f"bound ({result.objective}), implement {result.implement.label()}, "
        f"{result.speed:g} m/s: replay max {1e3 * result.replay_summary.max:.3f} mm"))

    error_ax = figure.add_subplot(grid[0, 1])
    error_ax.plot(trace.implement_s, 1e3 * trace.implement_error, color="#2ca02c",
                  linewidth=1.0, label="replayed (100 Hz)")
    error_ax.plot(result.sample_s, 1e3 * result.sample_error, color="0.2",
                  linewidth=0.0, marker=".", markersize=2.0, label="solve (its samples)")
    for where in path.transitions:
        error_ax.axvline(where, color="0.6", linewidth=0.8, linestyle=":")
    error_ax.set_xlabel("s of the implement [m]")
    error_ax.set_ylabel("implement error [mm]")
    error_ax.grid(True, alpha=0.3)
    error_ax.legend(fontsize=8)

    steer_ax = figure.add_subplot(grid[1, 1], sharex=error_ax)
    steer_ax.step(result.implement_s[:-1], result.steering_command, where="post", color="0.5",
                  linewidth=0.8, label="command u")
    steer_ax.plot(trace.implement_s, trace.steering, color="#1f77b4", linewidth=1.0,
                  label="actual δ")
    steer_ax.set_xlabel("s of the implement [m]")
    steer_ax.set_ylabel("steering [rad]")
    steer_ax.grid(True, alpha=0.3)
    rate_ax = steer_ax.twinx()
    rate = np.diff(trace.steering) / np.diff(trace.time) if trace.time.size > 1 else np.zeros(0)
    rate_ax.plot(trace.implement_s[1:], rate, color="#ff7f0e", linewidth=0.7,
                 label="rate dδ/dt")
    if result.actuator.max_rate is not None:
        for limit in (-result.actuator.max_rate, result.actuator.max_rate):
            rate_ax.axhline(limit, color="#ff7f0e", linewidth=0.7, linestyle="--")
    rate_ax.set_ylabel("steering rate [rad/s]")
    lines = steer_ax.get_legend_handles_labels()
    more = rate_ax.get_legend_handles_labels()
    steer_ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="best")
    return FigureHandle(figure=figure, axes={"path": path_ax, "error": error_ax,
                                             "steering": steer_ax, "rate": rate_ax})
