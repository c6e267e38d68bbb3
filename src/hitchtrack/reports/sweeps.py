"""Files and tables of sweeps and of the simulation studies (horizon, speed, offsets).

CSV format of a sweep: one header line with the columns of
:data:`hitchtrack.experiments.running.sweep.SWEEP_COLUMNS`, one line per run; empty cells for NaN or
a missing s_h (controllers without a horizon); ``transition_max`` is the per-transition maxima
[m] joined by ``;`` (``0.12;0.08;0.10``), empty cells inside it for NaN.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from hitchtrack.experiments.running.sweep import SWEEP_COLUMNS, SweepResult
from hitchtrack.experiments.studies.simulation_studies import (
    SIMULATION_STUDIES,
    HorizonStudy,
    OffsetsStudy,
    SpeedStudy,
)
from hitchtrack.io._files import atomic_text_file

__all__ = [
    "format_horizon_table",
    "format_offsets_table",
    "format_speed_table",
    "format_sweep_table",
    "write_rows_csv",
]


def _csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (list, tuple)):
        return ";".join(_csv_cell(item) for item in value)
    return str(value)


def write_rows_csv(rows: Iterable[Mapping[str, Any]], file: str | os.PathLike[str],
                   columns: Sequence[str] = SWEEP_COLUMNS) -> None:
    """Write ``rows`` as CSV with ``columns`` atomically (temporary file, then rename)."""
    with atomic_text_file(file, suffix=".csv", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_cell(row.get(column)) for column in columns])


def _m(value: float | None) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if math.isinf(value):
        return "inf"
    return f"{value:.3f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) if rows else len(header[i])
              for i in range(len(header))]
    lines = ["  ".join(f"{header[i]:>{widths[i]}}" for i in range(len(header))),
             "  ".join("-" * width for width in widths)]
    lines += ["  ".join(f"{row[i]:>{widths[i]}}" for i in range(len(row))) for row in rows]
    return lines


def format_sweep_table(result: SweepResult, *, max_rows: int = 40) -> str:
    """A short summary of a sweep: one line per implement, speed and s_h, over paths and seeds.

    Columns: runs, completed runs, the median over runs of the median |e|, the pooled RMSE
    (``inf`` when a run failed) and the largest max |e| [m]. At most ``max_rows`` lines.
    """
    from hitchtrack.experiments.studies.simulation_studies import aggregate_outcomes
    from hitchtrack.robots import robot_changes

    grid = result.grid
    groups: dict[tuple, list[int]] = {}
    for index, spec in enumerate(result.specs):
        key = (spec.implement.forward, spec.implement.left, spec.speed, spec.horizon_length)
        groups.setdefault(key, []).append(index)
    rows = []
    for (forward, left, speed, horizon), members in groups.items():
        stats = aggregate_outcomes([result.outcomes[i] for i in members])
        rows.append((f"{forward:g}", f"{left:g}", f"{speed:g}",
                     "–" if horizon is None else f"{horizon:g}", str(stats["runs"]),
                     str(stats["statuses"].get("completed", 0)),
                     _m(stats["median_completed"]), _m(stats["rmse"]), _m(stats["max"])))
    lines = [f"hitchtrack sweep: {grid.controller}, {len(grid.paths)} path(s), {grid.size} runs; "
             f"terrain {grid.terrain}, sideslip {grid.observer}" + "".join(
                 f"; {what} " + ", ".join(f"{key} = {value}" for key, value in changes.items())
                 for what, changes in (("plant", robot_changes(grid.robot)),
                                       ("model", robot_changes(grid.model))) if changes)]
    lines += _table(("I_s", "I_y", "speed", "s_h", "runs", "completed", "median",
                     "RMSE", "max"), rows[:max_rows])
    if len(rows) > max_rows:
        lines.append(f"... {len(rows) - max_rows} more lines in the JSON/CSV output")
    lines.append("I_s, I_y, s_h [m], speed [m/s]; median: median over paths and seeds of each "
                 "run's median |e| (completed runs); RMSE pooled, inf when a run failed [m].")
    return "\n".join(lines)


def _conditions_line(conditions: Mapping[str, Any]) -> str:
    params = conditions["params"]
    return (f"terrain {conditions['terrain']}, sideslip {conditions['observer']}, "
            f"λ = {params['convergence_rate']:g}, k_ψ = {params['heading_gain']:g}, "
            f"n_h = {params['horizon_points']}")


def format_horizon_table(study: HorizonStudy) -> str:
    """The ``horizon`` study as a text table.

    One line per implement and speed: s_h*, its RMSE, the interval within 5 % of it, its
    width, an edge flag and the optimum of the wider search.
    """
    rows = []
    for search in study.searches:
        span = search.near_optimal
        rows.append((search.implement.label(), f"{search.speed:g}",
                     _m(search.optimal_horizon) if search.optimal_horizon is not None else "–",
                     _m(search.optimal_rmse),
                     "–" if span is None else f"{span[0]:g}–{span[1]:g}",
                     _m(search.near_optimal_width), search.at_edge or "-",
                     "–" if not search.wide_horizons or search.wide_optimal_horizon is None
                     else f"{search.wide_optimal_horizon:g}"))
    lines = [f"hitchtrack compare --study horizon: {SIMULATION_STUDIES['horizon']}",
             f"{_conditions_line(study.conditions.to_json())}; training paths "
             f"{', '.join(study.path_names)}; s_h {study.horizons[0]:g}–{study.horizons[-1]:g} m "
             f"({len(study.horizons)} values)"]
    lines += _table(("mount", "speed", "s_h*", "RMSE*", "within 5 %", "width", "edge",
                     "wider s_h*"), rows)
    lines.append("s_h [m], speed [m/s], RMSE pooled over the training paths [m]; edge: s_h* "
                 "is an end of the interval (the wider search is then reported, the "
                 "protocol's s_h* is kept).")
    return "\n".join(lines)


def format_speed_table(study: SpeedStudy) -> str:
    """The ``speed`` study: per speed, median (IQR) per controller and group, and s_h*."""
    aggregates = study.aggregates()
    columns = list(dict.fromkeys((row["controller"], row["group"]) for row in aggregates))
    by_key = {(row["controller"], row["group"], row["speed"]): row for row in aggregates}
    rows = []
    for speed in study.speeds:
        line = [f"{speed:g}"]
        for controller, group in columns:
            row = by_key.get((controller, group, speed))
            if row is None:
                line.append("–")
            elif row["status"] != "completed":
                line.append(f"{row['status']} ({_failed(row)})")
            else:
                line.append(f"{_m(row['median'])} ({_m(row['iqr'])})")
        line.append(" ".join(
            f"{implement.label()} {_m(study.horizons.optimal_horizon(implement, speed))}"
            for implement in study.implements))
        rows.append(line)
    header = ["speed", *(f"{_short(c)} {g}" for c, g in columns), "s_h*"]
    lines = [f"hitchtrack compare --study speed: {SIMULATION_STUDIES['speed']}",
             f"{_conditions_line(study.conditions.to_json())}; {len(study.path_names)} "
             "evaluation path(s)"]
    lines += _table(header, rows)
    lines.append("median (IQR) of |e| [m] over the paths and the group's mounts (front: FL+FR, "
                 "rear: RL+RR); speed [m/s]; s_h* [m] per mount.")
    return "\n".join(lines)


def _failed(row: Mapping[str, Any]) -> str:
    failed = sum(count for status, count in row["statuses"].items() if status != "completed")
    return f"{failed}/{row['runs']}"


def _short(controller: str) -> str:
    return {"predictive": "Predictive", "backstepping": "Backst.",
            "lateral-servoing": "Lat. servo"}.get(controller, controller)


_MARKS = {"h5": "H5", "infeasible": "inf.", "diverged": "div.", "timeout": "t/o"}


def format_offsets_table(study: OffsetsStudy) -> str:
    """The ``offsets`` study as text maps, one per controller.

    Each map gives the median |e| [m] of every implement point (I_y rows from the top down,
    I_s columns); cells whose runs did not all complete show the status (H5,
    inf. = infeasible, div., t/o).
    """
    lines = [f"hitchtrack compare --study offsets: {SIMULATION_STUDIES['offsets']}",
             f"{_conditions_line(study.conditions.to_json())}; {study.speed:g} m/s; "
             f"{len(study.path_names)} evaluation path(s); s_h "
             + (f"{study.fixed_horizon:g} m for every point" if study.fixed_horizon is not None
                else "from the training-set grid search per point")]
    for controller in study.controllers:
        values, status = study.grid(controller, "median")
        lines.append("")
        lines.append(f"{_short(controller)}: median |e| [m]")
        header = ["I_y \\ I_s", *(f"{v:g}" for v in study.forward)]
        rows = []
        for i in reversed(range(len(study.left))):
            rows.append([f"{study.left[i]:g}", *(
                _MARKS.get(status[i, j], _m(values[i, j])) for j in range(len(study.forward)))])
        lines += _table(header, rows)
    cells = study.cells()
    broken = _broken_text(cells)
    if broken:
        lines.append("")
        lines.append("not completed: " + broken)
    return "\n".join(lines)


def _broken_text(cells: Sequence[Mapping[str, Any]]) -> str:
    """``"predictive: 3 h5, ..."`` for the cells that did not complete."""
    parts = []
    for controller in dict.fromkeys(cell["controller"] for cell in cells):
        counts: dict[str, int] = {}
        for cell in cells:
            if cell["controller"] == controller and cell["status"] != "completed":
                counts[cell["status"]] = counts.get(cell["status"], 0) + 1
        if counts:
            parts.append(f"{controller}: " + ", ".join(
                f"{count} point(s) {status}" for status, count in sorted(counts.items())))
    return "; ".join(parts)
