"""The side-shift study: the robot alone against the robot with a side-shift frame.

``hitchtrack compare --study side-shift [--quick]``. Three arms steer the implement, each with
the preview controller on the robot:

* ``robot only``: a fixed implement (no frame);
* ``+ tool-steer``: the default frame (±0.15 m, 0.1 m/s, 0.2 s) under the P + I baseline;
* ``+ coordinated``: the same frame under the coordinated controller.

Two conditions, every mount (FL, FR, RL, RR), RTK-like GNSS noise
(:data:`GNSS_NOISE`) and the sideslip observer:

* ``field``: the ``field`` study's path and ground (tilled soil) with the weeder and the
  spring-tine cultivator (their draft varies along the soil), the field parameter set, three
  seeds (one with ``quick``);
* ``validation``: the validation path on wet soil, no tool, seed 0.

Each row has the worst transition (max |e| within ±10 m of a curvature transition), the max
during the field path's deviations D1 and D2, the straight-row SD (the implement error's
standard deviation on the straight rows, from :data:`ROW_SETTLE` after each row's start), the
stroke used (p95 of |q|) and the shift travel ∫|dq/dt| dt. :func:`side_shift_targets` checks
the targets (printed OK / SLOW). The study also keeps the traces of one run per arm around D1
(:data:`CLOSEUP`) for its figure (:func:`hitchtrack.plots.plot_side_shift_study`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.controllers.parameter_sets import parameter_set_params
from hitchtrack.experiments.analyses.metrics import transition_maxima
from hitchtrack.experiments.running.runs import RunSpec, batch_outcome, batch_runs
from hitchtrack.experiments.studies.experiment_studies import sample_section_maxima
from hitchtrack.experiments.studies.limit_study import Target
from hitchtrack.models.side_shift import SIDE_SHIFTS
from hitchtrack.params import MOUNTS
from hitchtrack.paths import Path, field_path, validation_path
from hitchtrack.paths.library import FIELD_SECTIONS

__all__ = ["ARMS", "CLOSEUP", "CLOSEUP_MARGIN", "GNSS_NOISE", "ROW_SETTLE", "SideShiftRow",
           "SideShiftStudy", "SideShiftTrace", "format_side_shift_table", "run_side_shift_study",
           "side_shift_specs", "side_shift_targets"]

#: The arms: label → shift controller (``None``: the robot alone, no frame).
ARMS: dict[str, str | None] = {"robot only": None, "+ tool-steer": "tool-steer",
                               "+ coordinated": "coordinated"}
#: RTK-like GNSS noise: position std [m], heading std [rad] (that of the faults study).
GNSS_NOISE = (0.02, 0.0035)
#: Straight-row SD leaves out the first metres of each straight row (the curve's transient) [m].
ROW_SETTLE = 5.0
#: The run whose traces the figure shows, each arm: condition, tool, mount, seed, and the
#: section of the field path it shows.
CLOSEUP = ("field", "cultivator", "RR", 0, "D1")
#: The close-up's traces are kept this far before and after the section [m].
CLOSEUP_MARGIN = 10.0
#: The conditions: name → (path, ground, tools, parameter set).
CONDITIONS: dict[str, tuple[str, str, tuple[str, ...], str]] = {
    "field": ("field", "tilled-soil", ("weeder", "cultivator"), "field"),
    "validation": ("validation", "wet-soil", ("none",), "simulation"),
}


@dataclass(frozen=True)
class SideShiftRow:
    """One run of the study (a condition, tool, mount, seed and arm).

    Attributes
    ----------
    condition, tool, mount, arm : str
        What was run (``arm`` a key of :data:`ARMS`).
    seed : int
        Seed of the sensor noise and of the soil.
    status : str
        How the run ended.
    worst_transition, d1_max, d2_max : float
        Max |e| [m] near the transitions, during D1 and during D2 (NaN off the field path).
    row_sd : float
        Straight-row SD of e [m].
    median : float
        Median |e| [m].
    stroke_p95, travel : float
        p95 of |q| and ∫|dq/dt| dt [m] (0 without frame).
    """

    condition: str
    tool: str
    mount: str
    seed: int
    arm: str
    status: str
    worst_transition: float
    d1_max: float
    d2_max: float
    row_sd: float
    median: float
    stroke_p95: float
    travel: float

    def to_json(self) -> dict[str, Any]:
        """The row as JSON (NaN as ``None``)."""
        return {name: (None if isinstance(value, float) and math.isnan(value) else value)
                for name, value in vars(self).items()}


@dataclass(frozen=True)
class SideShiftTrace:
    """One arm's run of the close-up (:data:`CLOSEUP`) around its section, for the figure.

    Attributes
    ----------
    arm : str
        A key of :data:`ARMS`.
    time, implement_s, implement_error : ndarray
        Every plant step within the section ± :data:`CLOSEUP_MARGIN`: time [s], the true
        implement's abscissa [m] and signed error [m].
    tick_time, shift : ndarray
        The controller ticks over the same time: time [s] and the frame's true q [m] (0
        without frame).
    """

    arm: str
    time: np.ndarray
    implement_s: np.ndarray
    implement_error: np.ndarray
    tick_time: np.ndarray
    shift: np.ndarray


@dataclass(frozen=True)
class SideShiftStudy:
    """The study's rows, its targets and the close-up's traces."""

    rows: tuple[SideShiftRow, ...]
    quick: bool
    closeup: tuple[SideShiftTrace, ...] = ()

    def select(self, **criteria: Any) -> list[SideShiftRow]:
        """The rows whose fields equal ``criteria``."""
        return [row for row in self.rows
                if all(getattr(row, key) == value for key, value in criteria.items())]

    def to_json(self) -> dict[str, Any]:
        """Rows and targets as JSON."""
        return {"study": "side-shift", "quick": self.quick,
                "rows": [row.to_json() for row in self.rows],
                "targets": [target.to_json() for target in side_shift_targets(self)]}


def _row_sd(s: np.ndarray, errors: np.ndarray, path: Path) -> float:
    inside = np.zeros(s.shape, dtype=bool)
    for segment in path.segments:
        if segment.kind == "straight":
            inside |= (s >= segment.start + ROW_SETTLE) & (s <= segment.end)
    return float(np.std(errors[inside])) if np.any(inside) else math.nan


def side_shift_specs(quick: bool) -> list[tuple[str, RunSpec]]:
    """The study's runs, each with its condition name (module docstring)."""
    paths = {"field": field_path(), "validation": validation_path()}
    frame = SIDE_SHIFTS["default"]
    seeds = (0,) if quick else (0, 1, 2)
    specs = []
    for condition, (path_name, ground, tools, parameter_set) in CONDITIONS.items():
        for tool in tools:
            for implement in MOUNTS.values():
                params = parameter_set_params("preview", implement, parameter_set)
                for seed in (seeds if condition == "field" else (0,)):
                    for shift in ARMS.values():
                        specs.append((condition, RunSpec(
                            paths[path_name], path_name, "preview", implement, speed=1.0,
                            params=params, sideslip="observer", terrain=ground, tool=tool,
                            gnss_noise=GNSS_NOISE, seed=seed,
                            side_shift=None if shift is None else frame,
                            shift_controller=shift)))
    return specs


def run_side_shift_study(*, quick: bool = False, threads: int | None = None
                         ) -> SideShiftStudy:
    """Run the study (module docstring) on the batch engine.

    Parameters
    ----------
    quick : bool
        One seed on the field path instead of three.
    threads : int, optional
        Threads of the batch kernel.
    """
    labelled = side_shift_specs(quick)
    specs = [spec for _, spec in labelled]
    runs = batch_runs(specs, threads)
    arms = {value: key for key, value in ARMS.items()}
    condition_name, tool_name, mount_name, seed, section = CLOSEUP
    shown = [spec for condition, spec in labelled
             if (condition, spec.tool, spec.implement.name, spec.seed)
             == (condition_name, tool_name, mount_name, seed)]
    closeup = tuple(_closeup(spec, run, arms[spec.shift_controller], section)
                    for spec, run in zip(shown, batch_runs(shown, threads, trace_every=1)))
    rows = []
    for (condition, spec), run in zip(labelled, runs):
        outcome = batch_outcome(spec, run)
        s = np.asarray(run.implement_s)
        errors = np.asarray(run.implement_error)
        peaks = transition_maxima(s, errors, spec.path.transitions)
        sections = (sample_section_maxima(s, errors, spec.path, FIELD_SECTIONS)
                    if condition == "field" else {"D1": math.nan, "D2": math.nan})
        finite = [value for value in peaks if not math.isnan(value)]
        rows.append(SideShiftRow(
            condition, spec.tool, spec.implement.name, spec.seed, arms[spec.shift_controller],
            outcome.status, max(finite) if finite else math.nan, sections["D1"],
            sections["D2"], _row_sd(s, errors, spec.path), outcome.median,
            outcome.shift_stroke_p95 or 0.0, outcome.shift_travel or 0.0))
    return SideShiftStudy(tuple(rows), quick, closeup)


def _closeup(spec: RunSpec, run: Any, arm: str, section: str) -> SideShiftTrace:
    """The traces of ``run`` within ``section`` ± :data:`CLOSEUP_MARGIN`."""
    spans = {span.name: span for span in spec.path.segments}
    members = FIELD_SECTIONS[section]
    start = min(spans[member].start for member in members) - CLOSEUP_MARGIN
    end = max(spans[member].end for member in members) + CLOSEUP_MARGIN
    trace = run.trace
    inside = (trace["implement_s"] >= start) & (trace["implement_s"] <= end)
    time = trace["time"][inside]
    ticks = run.ticks
    near = ((ticks["time"] >= time[0]) & (ticks["time"] <= time[-1]) if time.size
            else np.zeros(ticks["time"].shape, dtype=bool))
    return SideShiftTrace(arm, time, trace["implement_s"][inside],
                          trace["implement_error"][inside], ticks["time"][near],
                          ticks["shift"][near])


def _worst(rows: Sequence[SideShiftRow], name: str) -> float:
    values = [getattr(row, name) for row in rows]
    return max(values) if values else math.nan


def side_shift_targets(study: SideShiftStudy) -> list[Target]:
    """The issue's targets on the measured rows, each with the worst measured value."""
    targets = []
    field = study.select(condition="field", arm="+ coordinated")
    robot = study.select(condition="field", arm="robot only")
    if field:
        worst = max(max(row.d1_max, row.d2_max) for row in field)
        alone = max(max(row.d1_max, row.d2_max) for row in robot) if robot else math.nan
        targets.append(Target("field: coordinated D1/D2 worst error ≤ 0.04 m", worst, 0.04,
                              worst <= 0.04, f"robot only: {alone:.3f} m"))
        sd = _worst(field, "row_sd")
        targets.append(Target("field: coordinated straight-row SD ≤ 0.01 m (RTK noise)", sd,
                              0.01, sd <= 0.01,
                              f"robot only: {_worst(robot, 'row_sd'):.4f} m"))
    ratios = []
    for row in study.select(condition="validation", arm="+ coordinated"):
        reference = study.select(condition="validation", arm="robot only", mount=row.mount)
        if reference and reference[0].worst_transition > 0.0:
            ratios.append((row.worst_transition / reference[0].worst_transition, row.mount,
                           row.stroke_p95))
    if ratios:
        ratio = max(ratios)
        stroke = max(item[2] for item in ratios)
        targets.append(Target("validation: coordinated worst transition ≤ 0.3 × robot only, "
                              "every mount", ratio[0], 0.3, ratio[0] <= 0.3,
                              ", ".join(f"{mount} {value:.2f}" for value, mount, _ in ratios)))
        targets.append(Target("validation: coordinated stroke p95 ≤ 0.10 m", stroke, 0.10,
                              stroke <= 0.10, ""))
    pairs = []
    for row in study.select(arm="+ coordinated"):
        other = study.select(condition=row.condition, tool=row.tool, mount=row.mount,
                             seed=row.seed, arm="+ tool-steer")
        if other:
            pairs.append((row.worst_transition < other[0].worst_transition,
                          row.travel < other[0].travel))
    if pairs:
        missed = sum(not (closer and shorter) for closer, shorter in pairs)
        targets.append(Target("coordinated beats tool-steer on worst transition and travel, "
                              "every run", float(missed), 0.0, missed == 0,
                              f"{len(pairs) - missed} of {len(pairs)} runs; worst transition "
                              f"lower in {sum(closer for closer, _ in pairs)}, travel shorter "
                              f"in {sum(shorter for _, shorter in pairs)}"))
    return targets


def format_side_shift_table(study: SideShiftStudy) -> str:
    """Mean over seeds per condition, tool, mount and arm; then the targets, OK / SLOW."""
    lines = [f"side-shift study ({'quick' if study.quick else 'full'}): preview on the robot; "
             f"default frame; observer; GNSS noise {GNSS_NOISE[0]:g} m / {GNSS_NOISE[1]:g} rad",
             f"{'condition':10s} {'tool':10s} {'mount':5s} {'arm':14s} {'worst t.':>9s} "
             f"{'D1 max':>7s} {'D2 max':>7s} {'row SD':>7s} {'median':>7s} {'q p95':>6s} "
             f"{'travel':>7s}  [m]"]
    keys: list[tuple[str, str, str, str]] = []
    for row in study.rows:
        key = (row.condition, row.tool, row.mount, row.arm)
        if key not in keys:
            keys.append(key)
    for condition, tool, mount, arm in keys:
        rows = study.select(condition=condition, tool=tool, mount=mount, arm=arm)
        values = [float(np.mean([getattr(row, name) for row in rows]))
                  for name in ("worst_transition", "d1_max", "d2_max", "row_sd", "median",
                               "stroke_p95", "travel")]
        failed = [row.status for row in rows if row.status != "completed"]
        lines.append(f"{condition:10s} {tool:10s} {mount:5s} {arm:14s} {values[0]:9.3f} "
                     f"{values[1]:7.3f} {values[2]:7.3f} {values[3]:7.4f} {values[4]:7.4f} "
                     f"{values[5]:6.3f} {values[6]:7.2f}"
                     + (f"  ({', '.join(failed)})" if failed else ""))
    for target in side_shift_targets(study):
        lines.append(f"{'OK' if target.met else 'SLOW'}: {target.name}: measured "
                     f"{target.measured:.3f}" + (f" ({target.detail})" if target.detail else ""))
    return "\n".join(lines)
