"""Figures of the simulation studies: RMSE vs s_h, error vs speed, error vs implement position."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from hitchtrack.controllers.registry import CONTROLLER_LABELS
from hitchtrack.experiments.studies.simulation_studies import HorizonStudy, OffsetsStudy, SpeedStudy
from hitchtrack.plots.compare import FigureHandle, colour_of

__all__ = ["plot_horizon_study", "plot_offsets_study", "plot_speed_study"]

_SPEED_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")


def plot_horizon_study(study: HorizonStudy, *, speeds: Sequence[float] = (0.5, 1.0, 1.5),
                       title: str | None = None) -> FigureHandle:
    """RMSE over the training paths vs s_h, one panel per mount, one line per speed.

    Dashed vertical lines mark each optimum s_h*. Where s_h* sits on an edge of the protocol's
    interval and a wider interval was searched, its points beyond the interval are drawn as
    dots of the same colour, with a dotted line at their optimum. Speeds of ``speeds`` the
    study did not run are skipped; when none of them was run, every speed of the study is
    drawn. Failed s_h (infinite RMSE) are gaps in the lines.

    Returns
    -------
    FigureHandle
        Axes keyed by the mount label.
    """
    implements = list(dict.fromkeys(search.implement for search in study.searches))
    if not implements:
        raise ValueError("the horizon study has no search to plot")
    ran = list(dict.fromkeys(search.speed for search in study.searches))
    shown = [speed for speed in ran if any(math.isclose(speed, s) for s in speeds)] or ran
    columns = min(2, len(implements))
    rows = math.ceil(len(implements) / columns)
    figure = Figure(figsize=(5.5 * columns, 3.6 * rows), layout="constrained")
    grid = figure.subplots(rows, columns, squeeze=False, sharex=True)
    axes = {}
    for index, implement in enumerate(implements):
        ax = grid[index // columns][index % columns]
        axes[implement.label()] = ax
        for number, speed in enumerate(shown):
            search = study.search(implement, speed)
            if search is None:
                continue
            colour = _SPEED_COLOURS[number % len(_SPEED_COLOURS)]
            rmse = np.asarray(search.rmse, dtype=float)
            rmse[~np.isfinite(rmse)] = np.nan
            ax.plot(search.horizons, rmse, color=colour, label=f"{speed:g} m/s")
            if search.optimal_horizon is not None:
                ax.axvline(search.optimal_horizon, color=colour, linestyle="--", linewidth=1.0)
            if search.wide_horizons:
                low, high = min(search.horizons), max(search.horizons)
                wide = np.asarray(search.wide_horizons, dtype=float)
                wide_rmse = np.asarray(search.wide_rmse, dtype=float)
                outside = ((wide < low) | (wide > high)) & np.isfinite(wide_rmse)
                ax.plot(wide[outside], wide_rmse[outside], linestyle="none", marker=".",
                        color=colour)
                if np.any(np.isfinite(wide_rmse)):
                    best = wide[int(np.nanargmin(np.where(np.isfinite(wide_rmse), wide_rmse,
                                                          np.nan)))]
                    ax.axvline(best, color=colour, linestyle=":", linewidth=1.0)
        ax.set_title(implement.label())
        ax.set_xlabel("prediction horizon $s_h$ [m]")
        ax.set_ylabel("RMSE of $e_I$ [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    for index in range(len(implements), rows * columns):
        grid[index // columns][index % columns].set_visible(False)
    figure.suptitle(title or "RMSE on the training paths vs $s_h$ (dashed: optima on the "
                    "paper's interval; dots and dotted: the wider search)")
    return FigureHandle(figure, axes)


def plot_speed_study(study: SpeedStudy, *, title: str | None = None) -> FigureHandle:
    """The speed study: s_h* on top, the error per group below.

    Top: s_h* per mount vs speed. Below, one panel per group (front, rear): median |e| vs
    speed per controller, shaded between the quartiles over runs of the per-run medians.

    Returns
    -------
    FigureHandle
        Axes ``"horizon"``, ``"front"``, ``"rear"`` (groups present only).
    """
    aggregates = study.aggregates()
    groups = [g for g in ("front", "rear") if any(row["group"] == g for row in aggregates)]
    figure = Figure(figsize=(6.5 * max(1, len(groups)), 7.0), layout="constrained")
    layout = figure.subplots(2, max(1, len(groups)), squeeze=False, sharex=True,
                             gridspec_kw={"height_ratios": (1, 2)})
    axes = {}
    top = layout[0][0]
    for extra in range(1, len(groups)):
        layout[0][extra].set_visible(False)
    axes["horizon"] = top
    for implement in study.implements:
        values = [study.horizons.optimal_horizon(implement, speed) for speed in study.speeds]
        top.plot(study.speeds, [np.nan if v is None else v for v in values], marker="o",
                 label=implement.label())
    top.set_ylabel("optimal $s_h$ [m]")
    top.grid(True, alpha=0.3)
    top.legend(fontsize="small", ncol=4)
    for column, group in enumerate(groups):
        ax = layout[1][column]
        axes[group] = ax
        for index, controller in enumerate(study.controllers):
            rows = sorted((row for row in aggregates if row["controller"] == controller
                           and row["group"] == group), key=lambda row: row["speed"])
            speeds = [row["speed"] for row in rows]
            colour = colour_of(controller, index)
            ax.plot(speeds, [row["median"] for row in rows], marker="o", color=colour,
                    label=CONTROLLER_LABELS.get(controller, controller))
            ax.fill_between(speeds, [row["median_q1"] for row in rows],
                            [row["median_q3"] for row in rows], color=colour, alpha=0.2)
            failed = [row["speed"] for row in rows if row["status"] != "completed"]
            if failed:
                ax.plot(failed, [0.0] * len(failed), "x", color=colour,
                        label=f"{CONTROLLER_LABELS.get(controller, controller)}: failed runs")
        ax.set_title("front mounts (FL + FR)" if group == "front" else "rear mounts (RL + RR)")
        ax.set_xlabel("speed [m/s]")
        ax.set_ylabel("median |$e_I$| [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    figure.suptitle(title or "Tracking error vs speed on the evaluation paths")
    return FigureHandle(figure, axes)


def _edges(values: Sequence[float]) -> np.ndarray:
    centres = np.asarray(values, dtype=float)
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = (centres[1:] + centres[:-1]) / 2.0
    return np.concatenate(([2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]))


def plot_offsets_study(study: OffsetsStudy, *, title: str | None = None) -> FigureHandle:
    """Colormaps of the median and the IQR of |e| vs implement position, one row per controller.

    I_s on x, I_y on y, a red cross at the origin (the rear-axle centre). The median panels of
    all controllers share one colour scale, the IQR panels another (one colour bar per column),
    so that the controllers compare by colour. Points whose runs did
    not all complete (H5, infeasible path, divergence) are grey and hatched, with a legend
    entry per status: they are shown, never dropped.

    Returns
    -------
    FigureHandle
        Axes keyed ``"<controller> median"`` and ``"<controller> iqr"``.
    """
    controllers = list(study.controllers)
    figure = Figure(figsize=(11.0, 4.2 * len(controllers)), layout="constrained")
    layout = figure.subplots(len(controllers), 2, squeeze=False)
    x_edges, y_edges = _edges(study.forward), _edges(study.left)
    axes = {}
    hatches = {"h5": "xx", "infeasible": "//", "diverged": "\\\\", "timeout": ".."}
    statistics = ("median", "iqr")
    norms = {}
    for statistic in statistics:
        stacked = np.stack([np.asarray(study.grid(controller, statistic)[0], dtype=float)
                            for controller in controllers])
        finite = stacked[np.isfinite(stacked)]
        low, high = ((float(finite.min()), float(finite.max())) if finite.size
                     else (0.0, 1.0))
        norms[statistic] = Normalize(vmin=low, vmax=high if high > low else low + 1e-9)
    for row, controller in enumerate(controllers):
        for column, statistic in enumerate(statistics):
            ax = layout[row][column]
            axes[f"{controller} {statistic}"] = ax
            values, status = study.grid(controller, statistic)
            mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(values),
                                 cmap="viridis", norm=norms[statistic], shading="flat")
            if row == 0:
                figure.colorbar(mesh, ax=list(layout[:, column]), shrink=0.8,
                                label=f"{'median' if statistic == 'median' else 'IQR'} "
                                      f"|$e_I$| [m]")
            seen = set()
            for i in range(len(study.left)):
                for j in range(len(study.forward)):
                    name = status[i, j]
                    if name in ("completed", ""):
                        continue
                    seen.add(name)
                    ax.fill_between([x_edges[j], x_edges[j + 1]], y_edges[i], y_edges[i + 1],
                                    facecolor="0.75", edgecolor="0.35",
                                    hatch=hatches.get(name, "++"), linewidth=0.0)
            ax.plot([0.0], [0.0], "+", color="red", markersize=12, markeredgewidth=2)
            if seen:
                ax.legend(handles=[Patch(facecolor="0.75", edgecolor="0.35",
                                         hatch=hatches.get(name, "++"), label=name)
                                   for name in sorted(seen)], fontsize="small",
                          loc="upper right")
            ax.set_xlabel("$I_s$ [m] (+ front)")
            ax.set_ylabel("$I_y$ [m] (+ left)")
            ax.set_title(f"{CONTROLLER_LABELS.get(controller, controller)}: "
                         f"{'median' if statistic == 'median' else 'IQR'}")
            ax.set_aspect("equal")
    figure.suptitle(title or f"Tracking error vs implement position, {study.speed:g} m/s")
    return FigureHandle(figure, axes)
