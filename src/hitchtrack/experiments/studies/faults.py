"""The ``faults`` study: the tracker through sensor faults (``hitchtrack compare --study faults``).

The predictive law (the paper's experimental preset of the RR mount) with the sideslip observer,
behind :class:`hitchtrack.runtime.Tracker` and its supervisor, drives the validation path (damp
grass) and the field path (tilled soil) at 1 m/s with RTK-like GNSS noise, once without fault and
once per fault of :data:`FAULT_CASES` (:mod:`hitchtrack.simulation.faults`). Per run: the true
implement error during the fault and after it, the same windows of the fault-free run, the time
until the error is back to the fault-free run's (:data:`RECOVERY_TOLERANCE` for
:data:`RECOVERY_HOLD`), the time until the
tracker says ``"ok"`` again, whether and why the supervisor asked for a stop (the run ends there),
the degraded ticks and the NaN commands (0 by design). ``docs/runtime.md`` has the table.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.controllers.parameter_sets import parameter_set_params
from hitchtrack.controllers.registry import make_controller
from hitchtrack.experiments.analyses.metrics import error_statistics, summarize
from hitchtrack.experiments.running.parallel import run_tasks
from hitchtrack.experiments.studies.compare import RunRecord, _mount_label
from hitchtrack.observers import make_sideslip
from hitchtrack.params import ImplementPoint, mount, terrain
from hitchtrack.paths import Path, field_path, validation_path
from hitchtrack.runtime import SupervisorParams, Tracker
from hitchtrack.simulation import (
    GnssDropout,
    GnssLatency,
    GnssOutliers,
    GnssRate,
    HeadingBias,
    PoseSensor,
    Scenario,
    StuckSteering,
    TrackedRun,
    simulate_tracked,
)
from hitchtrack.simulation.faults import Fault

__all__ = [
    "FAULT_CASES",
    "FAULT_START",
    "RECOVERY_TOLERANCE",
    "FaultRow",
    "FaultStudy",
    "format_fault_table",
    "run_fault_study",
    "run_tracked_case",
]

#: When every fault of the study starts [s] (the implement is then in the first turn).
FAULT_START = 25.0
#: Length of the faults that last (outliers, rate, latency, bias) [s].
FAULT_LENGTH = 20.0
#: The run has recovered once its |implement error| stays within this of the fault-free run's,
#: sample by sample, for :data:`RECOVERY_HOLD` [m].
RECOVERY_TOLERANCE = 0.02
#: How long the error must stay within :data:`RECOVERY_TOLERANCE` of the fault-free run's [s].
RECOVERY_HOLD = 2.0
#: The study's GNSS noise: position std [m], heading std [rad] (RTK with a dual antenna).
GNSS_NOISE = (0.02, 0.0035)
#: Paths of the study and the ground of each.
STUDY_PATHS: dict[str, tuple[Any, str]] = {"validation": (validation_path, "damp-grass"),
                                           "field": (field_path, "tilled-soil")}

#: The faults of the study, by label (``"none"``: the fault-free reference).
FAULT_CASES: dict[str, tuple[Fault, ...]] = {
    "none": (),
    "dropout 2 s": (GnssDropout(start=FAULT_START, duration=2.0),),
    "dropout 5 s": (GnssDropout(start=FAULT_START, duration=5.0),),
    "outliers 1 m, 1/s": (GnssOutliers(start=FAULT_START, duration=FAULT_LENGTH, rate=1.0,
                                       magnitude=1.0),),
    "fixes at 2 Hz": (GnssRate(start=FAULT_START, duration=FAULT_LENGTH, rate=2.0),),
    "fixes at 5 Hz ± 50 ms": (GnssRate(start=FAULT_START, duration=FAULT_LENGTH, rate=5.0,
                                       jitter=0.05),),
    "latency 200 ms": (GnssLatency(start=FAULT_START, duration=FAULT_LENGTH, delay=0.2),),
    "heading bias 1°": (HeadingBias(start=FAULT_START, duration=FAULT_LENGTH,
                                    bias=math.radians(1.0)),),
    "stuck steering 5 s": (StuckSteering(start=FAULT_START, duration=5.0),),
}


def run_tracked_case(
    path: Path,
    controller: str,
    implement: ImplementPoint,
    faults: Sequence[Fault] = (),
    *,
    speed: float = 1.0,
    params: Any = None,
    sideslip: str = "observer",
    supervisor: SupervisorParams | None = None,
    scenario_options: dict[str, Any] | None = None,
    progress: bool = False,
) -> tuple[RunRecord, TrackedRun]:
    """Simulate one controller behind the tracker, with sensor faults, and summarise the run.

    Parameters
    ----------
    path : Path
        Reference path.
    controller : str
        Registry name of the controller.
    implement : ImplementPoint
        The controlled point.
    faults : sequence of Fault
        Sensor faults (:mod:`hitchtrack.simulation.faults`).
    speed : float
        Forward speed [m/s].
    params : optional
        Controller parameters (the paper's simulation set when omitted).
    sideslip : {"none", "observer"}
        The tracker's sideslip source (the oracle needs the plant, which a tracker never sees).
    supervisor : SupervisorParams, optional
        The supervisor's thresholds; by default its defaults, with the steering lag of the
        scenario's model when it has one.
    scenario_options : dict, optional
        Extra :class:`~hitchtrack.simulation.Scenario` fields (``terrain``, ``sensor``, …).
    progress : bool
        Show the run's progress bar.

    Returns
    -------
    tuple of (RunRecord, TrackedRun)
        The summary row (its ``extra`` holds the stop time and reason) and the run.
    """
    if sideslip == "oracle":
        raise ValueError("the tracker cannot use the oracle sideslip (it never sees the plant); "
                         "choose 'observer' or 'none'")
    scenario = Scenario(path=path, implement=implement, speed=speed, **(scenario_options or {}))
    built = make_controller(controller, implement, vehicle=scenario.model_vehicle, params=params,
                            path=path)
    if supervisor is None and scenario.model is not None:
        supervisor = SupervisorParams(
            steering_time_constant=scenario.model_actuator.time_constant)
    tracker = Tracker(path, built, sideslip=make_sideslip(sideslip, vehicle=scenario.model_vehicle),
                      supervisor=supervisor)
    run = simulate_tracked(scenario, tracker, faults, progress=progress)
    chosen = getattr(built, "params", None)
    record = RunRecord(
        controller=controller, mount=_mount_label(implement),
        implement_forward=implement.forward, implement_left=implement.left, speed=speed,
        summary=summarize(run.result, path), status=run.result.status,
        params=(dataclasses.asdict(chosen)
                if dataclasses.is_dataclass(chosen) and not isinstance(chosen, type) else {}),
        extra={"faults": [repr(fault) for fault in faults], "stop_time": run.stop_time,
               "stop_reason": run.stop_reason,
               "non_finite_commands": run.non_finite_commands})
    return record, run


@dataclass(frozen=True)
class FaultRow:
    """One run of the faults study (errors are of the true implement error, [m]).

    Attributes
    ----------
    path, fault : str
        Path name and fault label (a key of :data:`FAULT_CASES`).
    window : tuple of float
        Start and end of the fault [s] (NaN for ``"none"``).
    during_max, during_rmse : float
        Max and RMSE of |e| while the fault acts [m].
    after_max, after_rmse : float
        The same from the fault's end to the end of the run [m] (NaN when the run stopped).
    reference_during_max, reference_after_max : float
        Max of |e| in the same windows of the fault-free run [m].
    recovery_time : float
        From the fault's end until |e| stays within :data:`RECOVERY_TOLERANCE` of the
        fault-free run's for :data:`RECOVERY_HOLD` [s]; NaN when it never does (or the run
        stopped).
    ok_after : float
        From the fault's end until the tracker's first ``"ok"`` [s] (NaN if never).
    stopped : bool
        Whether the supervisor asked for a stop (the run ends there).
    stop_reason : str
        Its reason (``""`` if it did not).
    stop_time : float
        When [s] (NaN if it did not).
    degraded_ticks : int
        Ticks the tracker reported ``"degraded"``.
    non_finite_commands : int
        Ticks whose command was NaN or infinite.
    status : str
        How the run ended (:data:`hitchtrack.simulation.STATUSES`).
    """

    path: str
    fault: str
    window: tuple[float, float]
    during_max: float
    during_rmse: float
    after_max: float
    after_rmse: float
    reference_during_max: float
    reference_after_max: float
    recovery_time: float
    ok_after: float
    stopped: bool
    stop_reason: str
    stop_time: float
    degraded_ticks: int
    non_finite_commands: int
    status: str

    def to_json(self) -> dict[str, Any]:
        """The row as a JSON-ready dict (NaN as ``None``)."""
        row = dataclasses.asdict(self)
        row["window"] = list(self.window)
        return {key: (None if isinstance(value, float) and math.isnan(value) else value)
                for key, value in row.items()}


@dataclass(frozen=True)
class FaultStudy:
    """The faults study: rows, runs and conditions.

    Attributes
    ----------
    rows : tuple of FaultRow
        Per path and fault, in :data:`FAULT_CASES` order.
    runs : tuple of TrackedRun
        The runs, in the same order.
    conditions : dict
        Controller, mount, parameters, observer, speed, GNSS noise, seed, fault start.
    """

    rows: tuple[FaultRow, ...]
    runs: tuple[TrackedRun, ...]
    conditions: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        """``{"study": "faults", "conditions": {...}, "runs": [row, ...]}``."""
        return {"study": "faults", "conditions": self.conditions,
                "runs": [row.to_json() for row in self.rows]}


def _window(faults: tuple[Fault, ...]) -> tuple[float, float]:
    if not faults:
        return math.nan, math.nan
    return min(fault.start for fault in faults), max(fault.end for fault in faults)


def _fault_run(task: tuple[str, str, int]) -> TrackedRun:
    path_name, fault_name, seed = task
    make_path, ground = STUDY_PATHS[path_name]
    implement = mount("RR")
    _, run = run_tracked_case(
        make_path(), "predictive", implement, FAULT_CASES[fault_name],
        params=parameter_set_params("predictive", implement, "field"), sideslip="observer",
        scenario_options={"terrain": terrain(ground), "sensor": PoseSensor(*GNSS_NOISE),
                          "seed": seed})
    return run


def _stats(time: np.ndarray, error: np.ndarray, start: float, end: float) -> tuple[float, float]:
    inside = (time >= start) & (time < end)
    _, _, rmse, peak = error_statistics(error[inside])
    return peak, rmse


def _row(path_name: str, fault_name: str, run: TrackedRun, reference: TrackedRun) -> FaultRow:
    start, end = _window(FAULT_CASES[fault_name])
    trace = run.result.trace
    time = trace.time
    error = trace.implement_error
    reference_time = reference.result.trace.time
    reference_error = reference.result.trace.implement_error
    finish = float(time[-1]) + 1e-9
    during_max, during_rmse = _stats(time, error, start, min(end, finish))
    after_max, after_rmse = ((math.nan, math.nan) if run.result.status == "stopped"
                             else _stats(time, error, end, finish))
    reference_during, _ = _stats(reference_time, reference_error, start, end)
    reference_after, _ = _stats(reference_time, reference_error, end, math.inf)
    recovery = math.nan
    if fault_name != "none" and run.result.status != "stopped":
        count = min(time.size, reference_time.size)
        close = np.abs(np.abs(error[:count]) - np.abs(reference_error[:count])) \
            <= RECOVERY_TOLERANCE
        hold = max(1, round(RECOVERY_HOLD / (time[1] - time[0]))) if count > 1 else 1
        # Samples from which the next `hold` ones are all close (a run of `hold` Trues).
        window = np.convolve(close.astype(int), np.ones(hold, dtype=int), "valid") == hold
        start_index = int(np.searchsorted(time[:count], end))
        found = np.flatnonzero(window[start_index:])
        if found.size:
            recovery = float(time[start_index + found[0]]) - end
    ok_after = math.nan
    if fault_name != "none":
        ticks = run.result.control.time
        ok = np.flatnonzero((ticks >= end) & (run.tracker.status == "ok"))
        if ok.size:
            ok_after = float(ticks[ok[0]]) - end
    return FaultRow(
        path=path_name, fault=fault_name, window=(start, end), during_max=during_max,
        during_rmse=during_rmse, after_max=after_max, after_rmse=after_rmse,
        reference_during_max=reference_during, reference_after_max=reference_after,
        recovery_time=recovery, ok_after=ok_after, stopped=bool(run.stop_reason),
        stop_reason=run.stop_reason, stop_time=run.stop_time,
        degraded_ticks=int(np.count_nonzero(run.tracker.status == "degraded")),
        non_finite_commands=run.non_finite_commands, status=run.result.status)


def run_fault_study(*, seed: int = 0, workers: int = 1, progress: bool = False,
                    paths: Sequence[str] = ("validation", "field"),
                    faults: Sequence[str] | None = None) -> FaultStudy:
    """Run the faults study.

    Parameters
    ----------
    seed : int
        Seed of the GNSS noise and of the random faults.
    workers : int
        Worker processes.
    progress : bool
        Show a progress bar.
    paths : sequence of str
        Keys of :data:`STUDY_PATHS`.
    faults : sequence of str, optional
        Keys of :data:`FAULT_CASES` (all by default; ``"none"`` is always run).

    Returns
    -------
    FaultStudy
        Rows, runs and conditions.
    """
    chosen = list(FAULT_CASES) if faults is None else ["none", *(f for f in faults
                                                                 if f != "none")]
    for name in chosen:
        if name not in FAULT_CASES:
            raise ValueError(f"unknown fault case {name!r}; choose from {list(FAULT_CASES)}")
    for name in paths:
        if name not in STUDY_PATHS:
            raise ValueError(f"unknown path {name!r}; choose from {list(STUDY_PATHS)}")
    tasks = [(path_name, fault_name, int(seed)) for path_name in paths
             for fault_name in chosen]
    runs = run_tasks(_fault_run, tasks, workers=workers, progress=progress,
                     desc="study faults")
    by_task = dict(zip(tasks, runs))
    rows = tuple(_row(path_name, fault_name, by_task[(path_name, fault_name, seed)],
                      by_task[(path_name, "none", seed)])
                 for path_name, fault_name, seed in tasks)
    conditions = {"controller": "predictive", "mount": "RR", "parameter_set": "field",
                  "observer": "observer", "speed": 1.0, "gnss_noise": list(GNSS_NOISE),
                  "seed": int(seed), "fault_start": FAULT_START,
                  "recovery_tolerance": RECOVERY_TOLERANCE, "recovery_hold": RECOVERY_HOLD,
                  "terrain": {name: STUDY_PATHS[name][1] for name in paths},
                  "supervisor": dataclasses.asdict(SupervisorParams())}
    return FaultStudy(rows=rows, runs=tuple(runs), conditions=conditions)


def _cell(value: float, digits: int = 3) -> str:
    return "—" if math.isnan(value) else f"{value:.{digits}f}"


def format_fault_table(study: FaultStudy) -> str:
    """The study as a Markdown table (one row per path and fault)."""
    lines = [
        "faults study: predictive law (RR, field preset) + sideslip observer behind the tracker, "
        f"1 m/s, GNSS noise {GNSS_NOISE[0]:g} m / {GNSS_NOISE[1]:g} rad; faults start at "
        f"{FAULT_START:g} s; |implement error| in m (fault-free run in brackets)",
        "",
        "| path | fault | max during | RMSE during | max after | recovered after [s] "
        "| ok after [s] | stop | degraded ticks | NaN commands |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row, run in zip(study.rows, study.runs):
        stop = f"{row.stop_reason} at {row.stop_time:.1f} s" if row.stopped else "no"
        if row.fault == "none":
            whole = float(np.max(np.abs(run.result.trace.implement_error)))
            during, rmse, after = "—", "—", f"whole run {_cell(whole)}"
        else:
            during = f"{_cell(row.during_max)} ({_cell(row.reference_during_max)})"
            rmse = _cell(row.during_rmse)
            after = f"{_cell(row.after_max)} ({_cell(row.reference_after_max)})"
        lines.append(
            f"| {row.path} | {row.fault} | {during} | {rmse} | {after} | "
            f"{_cell(row.recovery_time, 1)} | {_cell(row.ok_after, 1)} | {stop} | "
            f"{row.degraded_ticks} | {row.non_finite_commands} |")
    return "\n".join(lines)

