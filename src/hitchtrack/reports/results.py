"""Tables and machine-readable files of study results."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Any

from hitchtrack.experiments.analyses.evaluate import RunEvaluation
from hitchtrack.experiments.analyses.metrics import ordinal, transition_labels
from hitchtrack.experiments.running.grid_search import axis_value
from hitchtrack.experiments.studies.compare import Comparison, RunRecord
from hitchtrack.experiments.studies.equal_tuning import TuningRun
from hitchtrack.experiments.studies.experiment_studies import STUDIES, StudyResult

__all__ = [
    "format_comparison_table",
    "format_evaluation_table",
    "format_run_summary",
    "format_study_table",
    "format_tracker_summary",
    "format_tuning_table",
]


def _cell(value: float) -> str:
    return "  –  " if math.isnan(value) else f"{value:.3f}"


def _short(controller: str) -> str:
    return {"backstepping": "Backst.", "predictive": "Predict."}.get(controller, controller[:8])


def format_comparison_table(comparison: Comparison | RunEvaluation, *,
                            title: str | None = None) -> str:
    """The comparison as a text table in the paper's layout (metrics as rows) [m].

    Rows: median, IQR, RMSE and max of |implement error|, then the max within ±10 m of each
    curvature transition ("t.p. max"). Columns: one group per mount, one column per controller.
    The best value of each row within a mount is marked with ``*``.

    Parameters
    ----------
    comparison : Comparison or RunEvaluation
        The runs (a recorded run evaluated by :func:`hitchtrack.experiments.analyses.evaluate.
        evaluate_log` is one column).
    title : str, optional
        A heading line.

    Returns
    -------
    str
        The table, ready to print.
    """
    records = list(comparison.records)
    mounts = list(dict.fromkeys(record.mount for record in records))
    controllers = list(dict.fromkeys(record.controller for record in records))
    names = transition_labels(comparison.path)
    rows: list[tuple[str, Any]] = [
        ("Median", lambda r: r.summary.median),
        ("IQR", lambda r: r.summary.iqr),
        ("RMSE", lambda r: r.summary.rmse),
        ("Max", lambda r: r.summary.max),
    ]
    for index, name in enumerate(names):
        rows.append((f"{ordinal(index + 1)} t.p. max ({name})",
                     lambda r, i=index: r.summary.transition_max[i]))
    label_width = max(len(label) for label, _ in rows) + 2
    cell_width = 9
    group_width = cell_width * len(controllers)
    lines = []
    if title:
        lines.append(title)
    header1 = "Implement error [m]".ljust(label_width) + "".join(
        f"{mount_name:^{group_width}}|" for mount_name in mounts)
    header2 = " " * label_width + "".join(
        "".join(f"{_short(name):>{cell_width}}" for name in controllers) + "|"
        for _ in mounts)
    lines += [header1, header2, "-" * len(header2)]
    for label, getter in rows:
        line = label.ljust(label_width)
        for mount_name in mounts:
            values = []
            for name in controllers:
                match = _find(records, name, mount_name)
                values.append(getter(match) if match is not None else float("nan"))
            finite = [value for value in values if not math.isnan(value)]
            best = min(finite) if finite else None
            for value in values:
                text = _cell(value)
                if best is not None and len(finite) > 1 and value == best:
                    text += "*"
                line += f"{text:>{cell_width}}"
            line += "|"
        lines.append(line)
    statuses = [f"{r.controller}/{r.mount}: {r.status}" for r in records if r.status != "completed"]
    if statuses:
        lines.append("not completed: " + ", ".join(statuses))
    lines.append("* best of the row within the mount. t.p. = transient phase: max |error| "
                 "within ±10 m of a curvature transition.")
    return "\n".join(lines)


def _find(records: Sequence[RunRecord], controller: str, mount_name: str) -> RunRecord | None:
    for record in records:
        if record.controller == controller and record.mount == mount_name:
            return record
    return None


def _study_cell(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _cell(value)
    return str(value)


def format_study_table(study: StudyResult) -> str:
    """A study as a text table: its rows (metrics) by its columns (cases), grouped [m].

    Parameters
    ----------
    study : StudyResult
        Result of :func:`hitchtrack.experiments.studies.experiment_studies.run_study`.

    Returns
    -------
    str
        The table. Within each group the lowest error of a row among the completed runs is
        marked with ``*`` (only error rows: medians, IQR, RMSE, maxima).
    """
    spec = STUDIES[study.name]
    records = list(study.records)
    groups = list(dict.fromkeys(record.extra["group"] for record in records))
    label_width = max(len(label) for label, _ in spec.rows) + 2
    widths = [max(9, len(record.extra["column"]) + 2) for record in records]
    lines = [f"hitchtrack compare --study {study.name}: {study.description}",
             f"terrain {records[0].extra['terrain']}, {records[0].speed:g} m/s, "
             f"parameters: {study.parameter_set}"]
    header_groups = " " * label_width
    header_columns = " " * label_width
    for group in groups:
        members = [i for i, record in enumerate(records) if record.extra["group"] == group]
        span = sum(widths[i] for i in members)
        header_groups += f"{group:^{span}}|"
        header_columns += "".join(f"{records[i].extra['column']:>{widths[i]}}"
                                  for i in members) + "|"
    lines += [header_groups, header_columns, "-" * len(header_columns)]
    for label, getter in spec.rows:
        markable = label.startswith(("Median", "IQR", "RMSE", "Max")) or "t.p. max" in label
        line = label.ljust(label_width)
        for group in groups:
            members = [i for i, record in enumerate(records) if record.extra["group"] == group]
            values = [getter(records[i]) for i in members]
            # Only runs that reached the end of the path compete for the best value.
            numbers = [v for i, v in zip(members, values) if isinstance(v, float)
                       and not math.isnan(v) and records[i].status == "completed"]
            best = min(numbers) if markable and len(numbers) > 1 else None
            for i, value in zip(members, values):
                text = _study_cell(value)
                if best is not None and value == best and records[i].status == "completed":
                    text += "*"
                line += f"{text:>{widths[i]}}"
            line += "|"
        lines.append(line)
    observers = sorted({record.extra["observer"] for record in records})
    tools = sorted({record.extra["tool"] for record in records})
    noise = records[0].extra.get("gnss_noise")
    sensing = ("perfect pose" if not noise else
               f"GNSS noise {noise[0]:g} m / {noise[1]:g} rad, seed {records[0].extra['seed']}")
    lines.append(f"sideslip: {', '.join(observers)}; tool: {', '.join(tools)}; {sensing}. "
                 "* lowest error of the row within its group.")
    failed = [f"{r.extra['column']}: {r.status}" for r in records if r.status != "completed"]
    if failed:
        lines.append("not completed: " + ", ".join(failed))
    return "\n".join(lines)


def _parameter_text(value: Any) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_parameter_text(item) for item in value) + ")"
    return str(value)


def format_tuning_table(run: TuningRun) -> str:
    """The winners of a tuning run as a text table, one line per mount and controller.

    Parameters
    ----------
    run : TuningRun
        Result of :func:`hitchtrack.experiments.studies.equal_tuning.tune_controllers`.

    Returns
    -------
    str
        Columns: mount, controller, the winning value of each tuned parameter, its pooled
        RMSE [m], the number of candidates and of failed candidates; ``edge`` names the
        parameters whose winner is the first or last value of its grid, with ``(cap)`` when
        the widenings ran out or ``(bound)`` when the parameter's range stops the grid; one
        ``on an edge:`` line below the table gives each reason in full.
    """
    conditions = run.conditions
    lines = [
        "hitchtrack tune: grid search of every controller on the training paths",
        f"terrain {conditions['terrain']}, sideslip {conditions['sideslip']}, "
        f"{conditions['speed']:g} m/s, paths {', '.join(conditions['paths'])}; "
        "objective: pooled RMSE of the implement error",
    ]
    rows = []
    for search in run.searches:
        best = search.best
        winner = ", ".join(f"{axis} {_parameter_text(axis_value(best, axis))}"
                           for axis in search.axes)
        notes = run.edge_notes.get(f"{search.implement.label()}/{search.controller}", {})
        edge = ", ".join(f"{axis} ({notes[axis].split(':', 1)[0]})" if axis in notes else axis
                         for axis in search.at_edge()) or "-"
        rows.append((search.implement.label(), search.controller, winner,
                     f"{search.best_rmse:.4f}", str(len(search.candidates)),
                     str(search.failures), edge))
    header = ("mount", "controller", "best parameters", "RMSE [m]", "tried", "failed", "edge")
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) if rows else len(header[i])
              for i in range(len(header))]
    lines.append("  ".join(f"{header[i]:<{widths[i]}}" for i in range(len(header))))
    lines.append("  ".join("-" * width for width in widths))
    for row in rows:
        lines.append("  ".join(f"{row[i]:<{widths[i]}}" for i in range(len(row))))
    for key, notes in run.edge_notes.items():
        for axis, why in notes.items():
            lines.append(f"on an edge: {key} {axis}: {why}")
    for key, why in run.skipped.items():
        lines.append(f"not tuned: {key} ({why})")
    return "\n".join(lines)


def format_evaluation_table(evaluation: RunEvaluation, *, title: str | None = None) -> str:
    """A recorded run's statistics: the comparison table, then its segment medians [m].

    Parameters
    ----------
    evaluation : RunEvaluation
        The evaluated log.
    title : str, optional
        A heading line.

    Returns
    -------
    str
        The table, ready to print.
    """
    summary = evaluation.summary
    lines = format_comparison_table(evaluation, title=title).splitlines()
    # One column: no "best of the row" to mark, only the t.p. footnote.
    lines[-1] = lines[-1].replace("* best of the row within the mount. ", "")
    names = list(summary.segment_median)
    width = max([len("Segment"), *(len(name) for name in names)]) + 2
    lines.append("")
    lines.append(f"{'Segment':<{width}}{'median':>9}{'max':>9}")
    for name in names:
        lines.append(f"{name:<{width}}{_cell(summary.segment_median[name]):>9}"
                     f"{_cell(summary.segment_max[name]):>9}")
    log = evaluation.log
    skipped = ", ".join(f"{count} {reason.replace('_', ' ')}"
                        for reason, count in log.skipped.items() if count)
    lines.append(f"{summary.samples} of {log.samples} poses on the path, "
                 f"{log.duration:.1f} s" + (f"; skipped: {skipped}" if skipped else ""))
    return "\n".join(lines)


def format_run_summary(record: Any, result: Any) -> str:
    """How a run of ``hitchtrack simulate`` ended and, for a completed run only, its statistics."""
    summary = record.summary
    if result.status != "completed":
        trace = result.trace
        return (f"{result.status} at t = {float(trace.time[-1]):.1f} s with the implement at "
                f"s = {float(trace.implement_s[-1]):.1f} m (wall time "
                f"{result.wall_seconds:.2f} s): no statistics, they describe completed runs")
    line = (f"completed in {result.wall_seconds:.2f} s; median {summary.median:.3f} m, IQR "
            f"{summary.iqr:.3f} m, RMSE {summary.rmse:.3f} m, max {summary.max:.3f} m")
    if summary.transition_max:
        line += "\n  t.p. max: " + ", ".join(f"{v:.3f}" for v in summary.transition_max) + " m"
    shift = result.control.shift
    if shift is not None and shift.size >= 3:
        from hitchtrack.experiments.analyses.effort import effort_statistics

        effort = effort_statistics(result.control.time, result.control.wheel_angle, shift=shift)
        line += (f"\n  side shift: stroke p95 {effort.shift_stroke_p95:.3f} m, max "
                 f"{effort.shift_stroke_max:.3f} m, travel {effort.shift_travel:.2f} m")
    return line


def format_tracker_summary(run: Any) -> str:
    """The supervisor's stop and the tracker's tick statuses of a run behind the tracker."""
    stop = (f"stop requested at {run.stop_time:.1f} s ({run.stop_reason})" if run.stop_reason
            else "no stop requested")
    reasons = Counter(reason for reason in run.tracker.reason.tolist() if reason)
    return (f"{stop}; ticks: " + ", ".join(
        f"{status} {int((run.tracker.status == status).sum())}"
        for status in ("ok", "degraded", "stop")) + (
        "; reasons: " + ", ".join(f"{name} {count}" for name, count in reasons.most_common())
        if reasons else "") + f"; NaN commands: {run.non_finite_commands}")
