"""Figures of a comparison: implement traces with zooms, error along the path, box plots.

Figures are built with matplotlib's object API (no pyplot, no global state, no ``show()``); the
caller saves them.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hitchtrack.controllers.registry import CONTROLLER_LABELS
from hitchtrack.experiments.analyses.metrics import TRANSITION_WINDOW, ordinal, transition_labels
from hitchtrack.experiments.studies.compare import Comparison, RunRecord
from hitchtrack.io.outputs import atomic_path, figure_file
from hitchtrack.paths import Path
from hitchtrack.simulation import SimResult

__all__ = ["FigureHandle", "plot_comparison", "plot_run"]

#: One colour per controller, stable across figures.
CONTROLLER_COLOURS = {
    "backstepping": "#d62728",
    "predictive": "#1f77b4",
    "lateral-servoing": "#ff7f0e",
    "mpc": "#2ca02c",
    "pure-pursuit": "#9467bd",
    "stanley": "#8c564b",
}
_FALLBACK_COLOURS = ("#17becf", "#bcbd22", "#7f7f7f", "#e377c2")


@dataclass(frozen=True)
class FigureHandle:
    """A figure and its named axes.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure; save it with ``figure.savefig(file)``.
    axes : dict of str to Axes
        Its panels by role.
    """

    figure: Figure
    axes: dict[str, Axes]

    def save(self, file: str, *, dpi: int = 120) -> str:
        """Write the figure to ``file`` (format from the extension, ``.png`` without one).

        Written by the rule of every result file (:mod:`hitchtrack.io.outputs`): atomically,
        with the umask's normal mode, a symbolic link in its place replaced.

        Returns
        -------
        str
            The file written (``file``, with ``.png`` added when it has no extension).
        """
        target = figure_file(file)
        with atomic_path(target, suffix=os.path.splitext(target)[1]) as temporary:
            self.figure.savefig(temporary, dpi=dpi, bbox_inches="tight")
        return target


def colour_of(controller: str, index: int = 0) -> str:
    """Colour of ``controller`` in every hitchtrack figure."""
    return CONTROLLER_COLOURS.get(controller, _FALLBACK_COLOURS[index % len(_FALLBACK_COLOURS)])


_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf")


def _label(record: RunRecord) -> str:
    """Series name of a run: the study's column, else the controller's display name."""
    return record.extra.get("column") or CONTROLLER_LABELS.get(
        record.controller, record.controller)


def _group(record: RunRecord) -> str:
    """Panel of a run: the study's group, else the mount."""
    return record.extra.get("group") or record.mount


def _colours(records: Sequence[RunRecord]) -> list[str]:
    """One colour per run: by controller when that tells the runs of a panel apart."""
    by_group: dict[str, list[str]] = {}
    for record in records:
        by_group.setdefault(_group(record), []).append(record.controller)
    distinct = all(len(set(names)) == len(names) for names in by_group.values())
    if distinct:
        return [colour_of(record.controller, index) for index, record in enumerate(records)]
    series = list(dict.fromkeys(_label(record) for record in records))
    return [_PALETTE[series.index(_label(record)) % len(_PALETTE)] for record in records]


def panel_title(group: str, records: Sequence[RunRecord]) -> str:
    """Title of a comparison panel: its group and every implement point its runs use.

    Examples
    --------
    >>> from types import SimpleNamespace as Run
    >>> panel_title("FL", [Run(mount="FL", implement_forward=2.0, implement_left=0.5)] * 2)
    'FL  (I_s=2 m, I_y=0.5 m)'
    >>> panel_title("rear", [Run(mount="RL", implement_forward=-2.0, implement_left=0.5),
    ...                      Run(mount="RR", implement_forward=-2.0, implement_left=-0.5)])
    'rear  (I_s, I_y: RL -2, 0.5; RR -2, -0.5 m)'
    """
    points = list(dict.fromkeys((record.mount, record.implement_forward, record.implement_left)
                                for record in records))
    if len(points) == 1:
        _, forward, left = points[0]
        return f"{group}  (I_s={forward:g} m, I_y={left:g} m)"
    listed = "; ".join(f"{name} {forward:g}, {left:g}" for name, forward, left in points)
    return f"{group}  (I_s, I_y: {listed} m)"


def _draw_path(ax: Axes, path: Path) -> None:
    samples = path.sample(spacing=0.1)
    ax.plot(samples.x, samples.y, "k--", linewidth=1.0, label="reference")
    for where in path.transitions:
        point = path.position(where)
        ax.plot(point[0], point[1], "k|", markersize=6)


def _worst_transitions(records: Sequence[RunRecord], count: int) -> list[int]:
    """Indices of the ``count`` transitions with the largest peak error over ``records``."""
    peaks = np.array([record.summary.transition_max for record in records], dtype=float)
    if peaks.size == 0 or np.all(np.isnan(peaks)):
        return []
    worst = np.nan_to_num(np.nanmax(peaks, axis=0), nan=-np.inf)
    order = [int(i) for i in np.argsort(-worst) if np.isfinite(worst[i])]
    return sorted(order[:count])


class ImplementTrace(Protocol):
    """What a zoom draws of a run: the implement's positions, abscissae and errors [m]."""

    @property
    def implement_x(self) -> np.ndarray:
        """World x of the implement point at each sample [m]."""

    @property
    def implement_y(self) -> np.ndarray:
        """World y of the implement point at each sample [m]."""

    @property
    def implement_s(self) -> np.ndarray:
        """Abscissa of its closest path point [m]."""

    @property
    def implement_error(self) -> np.ndarray:
        """Its signed distance to the path [m], + left."""


class TracedRun(Protocol):
    """A run with an implement trace (a :class:`SimResult`, or a recorded run's view)."""

    @property
    def trace(self) -> ImplementTrace:
        """The run's implement trace."""


def _zoom(ax: Axes, path: Path, runs: Sequence[tuple[RunRecord, TracedRun, str]],
          where: float, title: str, half_width: float = 3.0) -> None:
    """Draw the reference and the implement traces around the peak error near ``where``.

    The window is centred on the midpoint between the transition at abscissa ``where`` [m]
    (marked) and the largest error any run makes within ±10 m of it.
    """
    peak_s = where
    peak = -1.0
    for _, result, _ in runs:
        s = result.trace.implement_s
        inside = np.abs(s - where) <= TRANSITION_WINDOW
        if np.any(inside):
            index = int(np.argmax(np.abs(result.trace.implement_error[inside])))
            value = float(np.abs(result.trace.implement_error[inside][index]))
            if value > peak:
                peak, peak_s = value, float(s[inside][index])
    centre = path.position(0.5 * (where + peak_s))
    samples = path.sample(spacing=0.05)
    ax.plot(samples.x, samples.y, "k--", linewidth=1.0)
    for _, result, colour in runs:
        ax.plot(result.trace.implement_x, result.trace.implement_y, color=colour,
                linewidth=1.3)
    mark = path.position(where)
    ax.plot(mark[0], mark[1], "k|", markersize=10)
    ax.set_xlim(centre[0] - half_width, centre[0] + half_width)
    ax.set_ylim(centre[1] - half_width, centre[1] + half_width)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    ax.set_title(title, fontsize=8)


def plot_comparison(comparison: Comparison, *, title: str | None = None) -> FigureHandle:
    """Plot a comparison: one column per mount (or study group), plus box plots of |error|.

    Row 1 shows the reference path and each controller's implement trace; row 2 zooms on the
    two transitions where the errors peak (6 m × 6 m windows); row 3 shows |implement error|
    along the path with the transitions marked; row 4 holds box plots (median, quartiles,
    whiskers from the smallest to the largest |error|: the top of each whisker is the run's
    max, as in the tables) of |error| for every run.

    Parameters
    ----------
    comparison : Comparison
        Result of :func:`hitchtrack.experiments.studies.compare`.
    title : str, optional
        Figure title.

    Returns
    -------
    FigureHandle
        The figure and its axes (``"path:<group>"``, ``"zoom:<group>:<transition>"``,
        ``"error:<group>"``, ``"box"``). Groups are the mounts, or a study's groups.
    """
    path = comparison.path
    records = list(comparison.records)
    colours = _colours(records)
    groups = list(dict.fromkeys(_group(record) for record in records))
    columns = max(1, len(groups))
    width = max(4.4 * columns, 9.0)
    samples = path.sample(spacing=0.5)
    extent_x = float(np.ptp(samples.x)) + 4.0
    extent_y = float(np.ptp(samples.y)) + 4.0
    # The path panels keep the path's aspect ratio; the other rows have fixed heights [in].
    path_height = min(7.0, max(2.2, (width / columns) * extent_y / extent_x))
    heights = (path_height, 2.6, 2.6, 3.0)
    figure = Figure(figsize=(width, sum(heights) + 0.8), layout="constrained")
    grid = figure.add_gridspec(4, columns, height_ratios=heights)
    axes: dict[str, Axes] = {}
    names = transition_labels(path)
    for column, group in enumerate(groups):
        runs = [(record, result, colour) for record, result, colour
                in zip(records, comparison.results, colours) if _group(record) == group]
        ax = figure.add_subplot(grid[0, column])
        _draw_path(ax, path)
        for record, result, colour in runs:
            ax.plot(result.trace.implement_x, result.trace.implement_y, color=colour,
                    linewidth=1.0, label=_label(record))
        ax.set_aspect("equal")
        ax.set_title(panel_title(group, [record for record, _, _ in runs]), fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        if column == 0 or len(runs) > 2:
            ax.legend(loc="best", fontsize=7, framealpha=0.6)
        axes[f"path:{group}"] = ax

        zooms = grid[1, column].subgridspec(1, 2)
        for slot, transition in enumerate(_worst_transitions([r for r, _, _ in runs], 2)):
            zoom_ax = figure.add_subplot(zooms[0, slot])
            _zoom(zoom_ax, path, runs, path.transitions[transition],
                  f"{ordinal(transition + 1)} t.p. {names[transition]}")
            axes[f"zoom:{group}:{transition + 1}"] = zoom_ax

        err_ax = figure.add_subplot(grid[2, column])
        for record, result, colour in runs:
            err_ax.plot(result.trace.implement_s, np.abs(result.trace.implement_error),
                        color=colour, linewidth=1.0, label=_label(record))
        for where in path.transitions:
            err_ax.axvline(where, color="0.6", linewidth=0.8, linestyle=":")
        err_ax.set_xlim(0.0, path.length)
        err_ax.set_xlabel("implement abscissa s [m]")
        err_ax.set_ylabel("|implement error| [m]")
        err_ax.grid(True, alpha=0.3)
        axes[f"error:{group}"] = err_ax

    box_ax = figure.add_subplot(grid[3, :])
    data = []
    labels = []
    for record, result in zip(records, comparison.results):
        inside = (result.trace.implement_s >= 0.0) & (result.trace.implement_s <= path.length)
        data.append(np.abs(result.trace.implement_error[inside]))
        labels.append(f"{_group(record)}\n{_label(record)}")
    # Whiskers to the extremes (percentiles 0 and 100): the peak errors are the point.
    boxes = box_ax.boxplot(data, whis=(0.0, 100.0), showfliers=False, patch_artist=True)
    box_ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    for patch, colour in zip(boxes["boxes"], colours):
        patch.set_facecolor(colour)
        patch.set_alpha(0.45)
    box_ax.set_ylabel("|implement error| [m]")
    box_ax.grid(True, axis="y", alpha=0.3)
    axes["box"] = box_ax
    if title:
        figure.suptitle(title)
    return FigureHandle(figure=figure, axes=axes)


def plot_run(path: Path, record: RunRecord, result: SimResult) -> FigureHandle:
    """Plot one run: the implement trace on the path, |error| along it, and the steering.

    Parameters
    ----------
    path : Path
        The reference path.
    record : RunRecord
        Summary of the run (for labels).
    result : SimResult
        The traces.

    Returns
    -------
    FigureHandle
        Axes ``"path"``, ``"error"``, ``"steering"``.
    """
    figure = Figure(figsize=(11, 8), layout="constrained")
    grid = figure.add_gridspec(2, 2, width_ratios=(1.2, 1.0))
    path_ax = figure.add_subplot(grid[:, 0])
    _draw_path(path_ax, path)
    colour = colour_of(record.controller)
    path_ax.plot(result.trace.rear_x, result.trace.rear_y, color="0.5", linewidth=0.8,
                 label="rear-axle centre O")
    path_ax.plot(result.trace.implement_x, result.trace.implement_y, color=colour,
                 linewidth=1.2, label="implement point I")
    path_ax.set_aspect("equal")
    path_ax.set_xlabel("x [m]")
    path_ax.set_ylabel("y [m]")
    path_ax.legend(loc="best", fontsize=8)
    path_ax.set_title(f"{_label(record)}, mount {record.mount}, {record.speed:g} m/s "
                      f"({result.status})")
    err_ax = figure.add_subplot(grid[0, 1])
    err_ax.plot(result.trace.implement_s, result.trace.implement_error, color=colour,
                linewidth=1.0, label="true e_I")
    estimate = result.control.implement_error_estimate
    if np.any(np.isfinite(estimate)):
        err_ax.plot(result.control.rear_s + record.implement_forward, estimate, color="0.4",
                    linewidth=0.8, linestyle="--", label="controller's e_I (eq. RelationEcart)")
    for where in path.transitions:
        err_ax.axvline(where, color="0.6", linewidth=0.8, linestyle=":")
    err_ax.set_xlabel("s [m]")
    err_ax.set_ylabel("implement error [m]")
    err_ax.grid(True, alpha=0.3)
    err_ax.legend(fontsize=8)
    steer_ax = figure.add_subplot(grid[1, 1])
    steer_ax.plot(result.control.time, result.control.steering_command, color="0.4",
                  linewidth=0.8, label="command")
    steer_ax.plot(result.trace.time, result.trace.steering, color=colour, linewidth=1.0,
                  label="actual")
    steer_ax.set_xlabel("t [s]")
    steer_ax.set_ylabel("steering [rad]")
    steer_ax.grid(True, alpha=0.3)
    steer_ax.legend(fontsize=8)
    return FigureHandle(figure=figure, axes={"path": path_ax, "error": err_ax,
                                             "steering": steer_ax})
