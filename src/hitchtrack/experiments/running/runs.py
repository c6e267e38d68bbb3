"""Many closed-loop runs described by value: :class:`RunSpec` in, :class:`RunOutcome` out.

This is the layer every long study (sweeps, grid searches, the paper's simulation section)
stands on. A :class:`RunSpec` names everything a run depends on — path, controller and its
parameters, implement point, speed, sideslip source, terrain, tool, GNSS noise, seed, the
robot simulated and the model the controller is built with — so
that it has a stable :meth:`RunSpec.key` for checkpoints and can be shipped to another
process or machine. :func:`simulate_many` runs a list of them on the engine that applies:

* ``"scalar"``: :func:`hitchtrack.simulation.simulate`, one run after the other;
* ``"batch"``: :mod:`hitchtrack.simulation.batch`, many runs at once in a compiled kernel,
  for the closed-form controllers (:data:`BATCH_CONTROLLERS`);
* ``"auto"`` (default): batch for the runs it covers, scalar for the others.

Both engines report the same :class:`RunOutcome` for the same spec (agreement within 1e-6 m,
tested in ``tests/integration/test_batch_agreement.py``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.controllers.parameter_sets import with_model_lag
from hitchtrack.controllers.registry import CONTROLLERS, batch_controllers, make_controller
from hitchtrack.controllers.side_shift import (
    SHIFT_CONTROLLERS,
    ShiftController,
    steered_implement,
)
from hitchtrack.experiments.analyses.effort import effort_statistics
from hitchtrack.experiments.analyses.metrics import error_statistics, transition_maxima
from hitchtrack.laws import H5Error
from hitchtrack.models.side_shift import SideShiftParams
from hitchtrack.observers import SIDESLIP_SOURCES, make_sideslip
from hitchtrack.params import ImplementPoint, terrain, tool
from hitchtrack.paths import Path
from hitchtrack.robots import NOMINAL_ROBOT, Robot, require_robots
from hitchtrack.simulation import PoseSensor, Scenario, SimResult, simulate

__all__ = [
    "BATCH_CONTROLLERS",
    "BATCH_SIZE",
    "EFFORT_FIELDS",
    "ENGINES",
    "SHIFT_EFFORT_FIELDS",
    "STATUSES",
    "RunOutcome",
    "RunSpec",
    "batch_capable",
    "batch_outcome",
    "batch_runs",
    "outcome_of",
    "simulate_many",
    "simulate_spec",
    "simulate_spec_result",
]

#: Engines :func:`simulate_many` accepts.
ENGINES = ("auto", "batch", "scalar")
#: Controllers the batch engine runs (the built-in ones with a kernel in the registry,
#: :func:`hitchtrack.controllers.registry.batch_controllers`); the others run on the scalar one.
BATCH_CONTROLLERS = batch_controllers()
#: How a run ended: the three of :data:`hitchtrack.simulation.STATUSES`, plus ``"h5"`` when
#: the implement is farther from the rear axle than the path's radius of curvature (hypothesis
#: H5, the laws are undefined) and ``"infeasible"`` when the path is sharper than the robot can
#: steer. Runs of the last two kinds have NaN metrics; they are reported, never dropped.
STATUSES = ("completed", "diverged", "timeout", "h5", "infeasible")


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run, described by value.

    Parameters
    ----------
    path : Path
        Reference path of the implement.
    path_name : str
        Label of the path (JSON rows, checkpoint keys); two specs with the same label must
        use the same path.
    controller : str
        Registry name (:data:`hitchtrack.controllers.registry.CONTROLLERS`).
    implement : ImplementPoint
        The controlled point (I_s, I_y) [m].
    speed : float
        Forward speed [m/s], > 0.
    params : dataclass or None
        The controller's parameters; ``None`` takes those of ``hitchtrack simulate``
        (:func:`~hitchtrack.experiments.analyses.horizon_fit.simulate_params`) with the
        model's steering lag (:func:`~hitchtrack.controllers.parameter_sets.with_model_lag`).
    sideslip : {"none", "observer", "oracle"}
        Sideslip source of the controller.
    terrain : str
        Terrain preset name (:data:`hitchtrack.params.TERRAINS`).
    tool : str
        Tool preset name (:data:`hitchtrack.params.TOOLS`).
    gnss_noise : tuple of float or None
        (position std [m], heading std [rad]) of the pose sensor; ``None`` for a perfect one.
    seed : int
        Seed of the sensor noise and of the soil variability.
    robot : Robot
        The plant, the true robot (its tyres where it has its own, else the terrain's).
    model : Robot
        What the controller and the observer are built with (its vehicle; its lag through
        ``params``).
    side_shift : SideShiftParams or None
        A side-shift frame carrying the implement (``implement`` is then its centred point);
        ``None``: a fixed implement.
    shift_controller : str or None
        The frame's controller (:data:`~hitchtrack.controllers.side_shift.SHIFT_CONTROLLERS`);
        ``None``: the frame, if any, held centred. Needs ``side_shift``.
    shift_params : dataclass or None
        Its parameters (its defaults when ``None``). With ``"coordinated"`` the robot's
        controller is built for the nominal implement
        (:func:`~hitchtrack.controllers.side_shift.nominal_implement`).
    """

    path: Path
    path_name: str
    controller: str
    implement: ImplementPoint
    speed: float = 1.0
    params: Any = None
    sideslip: str = "none"
    terrain: str = "wet-soil"
    tool: str = "none"
    gnss_noise: tuple[float, float] | None = None
    seed: int = 0
    robot: Robot = NOMINAL_ROBOT
    model: Robot = NOMINAL_ROBOT
    side_shift: SideShiftParams | None = None
    shift_controller: str | None = None
    shift_params: Any = None

    def __post_init__(self) -> None:
        require_robots(self, "robot", "model")
        self._check_shift()
        if self.controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {self.controller!r}; choose one of "
                             f"{sorted(CONTROLLERS)}")
        if self.sideslip not in SIDESLIP_SOURCES:
            raise ValueError(f"unknown sideslip source {self.sideslip!r}; choose one of "
                             f"{SIDESLIP_SOURCES}")
        if not (math.isfinite(self.speed) and self.speed > 0.0):
            raise ValueError(f"speed must be a finite speed > 0 m/s, got {self.speed!r}")
        terrain(self.terrain)
        tool(self.tool)
        if self.params is None:
            from hitchtrack.experiments.analyses.horizon_fit import simulate_params

            object.__setattr__(self, "params", with_model_lag(
                simulate_params(self.controller, self.implement, self.speed),
                self.model.actuator))
        if self.gnss_noise is not None:
            object.__setattr__(self, "gnss_noise",
                               (float(self.gnss_noise[0]), float(self.gnss_noise[1])))

    def _check_shift(self) -> None:
        if self.side_shift is not None and not isinstance(self.side_shift, SideShiftParams):
            raise TypeError(f"side_shift must be a SideShiftParams or None, got "
                            f"{self.side_shift!r}")
        if self.shift_controller is None:
            if self.shift_params is not None:
                raise ValueError("shift_params without a shift_controller")
            return
        if self.shift_controller not in SHIFT_CONTROLLERS:
            raise ValueError(f"unknown shift controller {self.shift_controller!r}; choose one "
                             f"of {sorted(SHIFT_CONTROLLERS)}")
        if self.side_shift is None:
            raise ValueError("a shift_controller needs a side_shift")
        kind = SHIFT_CONTROLLERS[self.shift_controller].params
        if self.shift_params is None:
            object.__setattr__(self, "shift_params", kind())
        elif type(self.shift_params) is not kind:
            raise TypeError(f"shift_params of {self.shift_controller!r} must be a "
                            f"{kind.__name__}, got {self.shift_params!r}")

    @property
    def controlled_implement(self) -> ImplementPoint:
        """The point the robot's controller is built for.

        The implement, or with the coordinated shift controller its nominal point
        (I_s, I_y0 + q0).
        """
        return steered_implement(self.shift_controller, self.implement, self.shift_params)

    def shift(self, scenario: Scenario) -> ShiftController | None:
        """The frame's controller for a run of ``scenario`` (``None`` without one)."""
        if self.shift_controller is None or scenario.side_shift is None:
            return None
        return ShiftController(self.shift_controller, implement=self.implement,
                               shift=scenario.side_shift, path=self.path,
                               params=self.shift_params, vehicle=scenario.model_vehicle)

    @property
    def horizon_length(self) -> float | None:
        """s_h [m] of a predictive law's parameters, else ``None``."""
        value = getattr(self.params, "horizon_length", None)
        return None if value is None else float(value)

    def key(self) -> str:
        """A stable identifier of everything the run depends on (for checkpoints)."""
        text = (f"{self.path_name}|{self.controller}|{self.implement.forward!r},"
                f"{self.implement.left!r}|{self.speed!r}|{self.params!r}|{self.sideslip}|"
                f"{self.terrain}|{self.tool}|{self.gnss_noise!r}|{self.seed}")
        if self.robot != NOMINAL_ROBOT or self.model != NOMINAL_ROBOT:
            text += f"|{self.robot!r}|{self.model!r}"
        if self.side_shift is not None:
            text += f"|{self.side_shift!r}|{self.shift_controller}|{self.shift_params!r}"
        return hashlib.sha1(text.encode("utf-8")).hexdigest()

    def scenario_options(self) -> dict[str, Any]:
        """The :class:`~hitchtrack.simulation.Scenario` fields this spec sets."""
        robot = self.robot
        options: dict[str, Any] = {"terrain": robot.terrain(terrain(self.terrain)),
                                   "vehicle": robot.vehicle, "actuator": robot.actuator,
                                   "model": self.model, "tool": tool(self.tool),
                                   "seed": int(self.seed), "side_shift": self.side_shift}
        if self.gnss_noise is not None:
            options["sensor"] = PoseSensor(*self.gnss_noise)
        return options

    def scenario(self) -> Scenario:
        """The scenario of this run (raises ``ValueError`` for H5 or an infeasible path)."""
        return Scenario(path=self.path, implement=self.implement, speed=self.speed,
                        **self.scenario_options())

    def feasibility(self) -> str | None:
        """``"h5"`` or ``"infeasible"`` when the run cannot be simulated at all, else ``None``."""
        curvature = self.path.max_abs_curvature
        if curvature * self.implement.lever_arm >= 1.0:
            return "h5"
        if curvature > self.robot.vehicle.max_curvature:
            return "infeasible"
        return None


#: The effort statistics an outcome keeps (fields of
#: :class:`~hitchtrack.experiments.analyses.effort.EffortSummary`, from the true wheel angle
#: and the true error of O at the controller ticks). ``None`` when not recorded: fewer than
#: three ticks, or a row written before they were kept.
EFFORT_FIELDS = ("steering_rate_rms", "steering_rate_max", "steering_jerk_rms",
                 "centre_error_rms", "centre_error_max")
#: The side-shift's effort statistics an outcome keeps, from the frame's true position at
#: the ticks: stroke used (p95 and max of |q|) and travel ∫|dq/dt| dt [m]; ``None`` without
#: a frame.
SHIFT_EFFORT_FIELDS = ("shift_stroke_p95", "shift_stroke_max", "shift_travel")
#: Every optional field of an outcome.
_OPTIONAL_FIELDS = EFFORT_FIELDS + SHIFT_EFFORT_FIELDS


@dataclass(frozen=True)
class RunOutcome:
    """Statistics of |true implement error| over one run, and how it ended.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    median, iqr, rmse, max : float
        Of |e| over the samples with the implement's abscissa on the path [m]; NaN without
        samples.
    transition_max : tuple of float
        Max |e| within ±10 m of each curvature transition of the path [m].
    samples : int
        Number of samples behind the statistics.
    sum_squares : float
        Σ e² over those samples [m²] (pools RMSEs over several paths).
    end_time : float
        Simulated time when the run stopped [s].
    engine : str
        ``"batch"`` or ``"scalar"``.
    steering_rate_rms, steering_rate_max : float or None
        RMS and max of |dδ/dt| of the true wheel angle at the ticks [rad/s] (``None``: fewer
        than three ticks, or a row from before they were kept).
    steering_jerk_rms : float or None
        RMS of d²δ/dt² [rad/s²].
    centre_error_rms, centre_error_max : float or None
        RMS and max of |y| of the true rear-axle centre at the ticks [m].
    shift_stroke_p95, shift_stroke_max, shift_travel : float or None
        With a side-shift frame: p95 and max of |q| and ∫|dq/dt| dt at the ticks [m].
    """

    status: str
    median: float
    iqr: float
    rmse: float
    max: float
    transition_max: tuple[float, ...]
    samples: int
    sum_squares: float
    end_time: float
    engine: str
    steering_rate_rms: float | None = None
    steering_rate_max: float | None = None
    steering_jerk_rms: float | None = None
    centre_error_rms: float | None = None
    centre_error_max: float | None = None
    shift_stroke_p95: float | None = None
    shift_stroke_max: float | None = None
    shift_travel: float | None = None

    @property
    def completed(self) -> bool:
        """Whether the implement reached the end of the path."""
        return self.status == "completed"

    @property
    def worst_transition(self) -> float:
        """The largest of :attr:`transition_max` [m]; NaN when the path has no transition."""
        peaks = [value for value in self.transition_max if not math.isnan(value)]
        return max(peaks) if peaks else math.nan

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict (NaN stays NaN; ``json`` writes it as ``NaN``)."""
        row = dataclasses.asdict(self)
        row["transition_max"] = list(self.transition_max)
        return row

    @classmethod
    def check_dict(cls, row: object) -> None:
        """Refuse a row that :meth:`to_dict` of a run cannot have written (a checkpoint line).

        Parameters
        ----------
        row : object
            A decoded JSON row.

        Raises
        ------
        ValueError
            Naming the first problem: not an object, a field missing or unknown, a status
            not in :data:`STATUSES`, an engine other than ``"batch"`` / ``"scalar"``, a count
            that is not an integer >= 0, an error statistic (``median``, ``iqr``, ``rmse``,
            ``max``, each ``transition_max``) that is negative, infinite, NaN although the run
            has samples, or a max below the median, a negative or non-finite end time.
        """
        if not isinstance(row, dict):
            raise ValueError(f"a run's outcome must be a JSON object, got {type(row).__name__}")
        fields = [item.name for item in dataclasses.fields(cls)]
        missing = [name for name in fields if name not in row and name not in _OPTIONAL_FIELDS]
        unknown = [name for name in row if name not in fields]
        if missing or unknown:
            raise ValueError("the outcome " + "; ".join(
                part for part in (f"lacks {', '.join(missing)}" if missing else "",
                                  f"has unknown {', '.join(unknown)}" if unknown else "")
                if part))
        if row["status"] not in STATUSES:
            raise ValueError(f"status {row['status']!r} is not one of {STATUSES}")
        if row["engine"] not in ("batch", "scalar"):
            raise ValueError(f"engine {row['engine']!r} is not 'batch' or 'scalar'")
        samples = row["samples"]
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
            raise ValueError(f"samples = {samples!r} is not an integer >= 0")
        if not isinstance(row["transition_max"], list):
            raise ValueError("transition_max must be a list of numbers [m]")
        statistics = [(name, row[name]) for name in ("median", "iqr", "rmse", "max")]
        statistics += [(f"transition_max[{index}]", value)
                       for index, value in enumerate(row["transition_max"])]
        statistics.append(("sum_squares", row["sum_squares"]))
        statistics += [(name, row[name]) for name in _OPTIONAL_FIELDS
                       if row.get(name) is not None]
        for name, value in statistics:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} = {value!r} is not a number")
            if math.isnan(value):
                if samples > 0 and not name.startswith("transition_max"):
                    raise ValueError(f"{name} is NaN although the run has {samples} samples")
            elif not 0.0 <= value < math.inf:
                raise ValueError(f"{name} = {value!r} is not a finite number >= 0")
        if row["max"] < row["median"]:
            raise ValueError(f"max = {row['max']!r} is below median = {row['median']!r}")
        end_time = row["end_time"]
        if isinstance(end_time, bool) or not isinstance(end_time, (int, float)) \
                or not 0.0 <= end_time < math.inf:
            raise ValueError(f"end_time = {end_time!r} is not a finite time >= 0 [s]")

    @classmethod
    def from_dict(cls, row: dict[str, Any]) -> RunOutcome:
        """Inverse of :meth:`to_dict`."""
        values = dict(row)
        values["transition_max"] = tuple(float(v) for v in values["transition_max"])
        for name in _OPTIONAL_FIELDS:
            values.setdefault(name, None)
        return cls(**values)

    @classmethod
    def unsimulated(cls, status: str, transitions: int, engine: str) -> RunOutcome:
        """The outcome of a run that could not start (H5, infeasible path)."""
        nan = math.nan
        return cls(status, nan, nan, nan, nan, (nan,) * transitions, 0, nan, 0.0, engine)


def outcome_of(status: str, abscissa: np.ndarray, errors: np.ndarray, path: Path,
               end_time: float, engine: str,
               ticks: dict[str, np.ndarray] | None = None) -> RunOutcome:
    """Summarise the true implement errors of one run (the samples with 0 ≤ s ≤ length).

    Parameters
    ----------
    status : str
        How the run ended.
    abscissa, errors : ndarray
        Implement abscissa [m] and signed true error [m] at every plant step.
    path : Path
        The run's reference path.
    end_time : float
        Simulated time at the end [s].
    engine : str
        Which engine produced the samples.
    ticks : dict of str to ndarray, optional
        ``time`` [s], ``wheel_angle`` [rad] and ``centre_error`` [m] at the controller ticks
        (:data:`hitchtrack.simulation.step.TICK_CHANNELS`), for the effort statistics; and,
        for a run with a frame, its true ``shift`` [m].

    Returns
    -------
    RunOutcome
        The statistics, computed exactly as :func:`hitchtrack.experiments.summarize` does.
    """
    s = np.asarray(abscissa, dtype=float)
    e = np.asarray(errors, dtype=float)
    inside = (s >= 0.0) & (s <= path.length)
    s = s[inside]
    e = e[inside]
    median, iqr, rmse, peak = error_statistics(e)
    effort: dict[str, float | None] = {}
    if ticks is not None and ticks["time"].size >= 3:
        shift = ticks.get("shift")
        summary = effort_statistics(ticks["time"], ticks["wheel_angle"],
                                    centre_error=ticks["centre_error"], shift=shift)
        names = EFFORT_FIELDS + (SHIFT_EFFORT_FIELDS if shift is not None else ())
        effort = {name: getattr(summary, name) for name in names}
    return RunOutcome(status=status, median=median, iqr=iqr, rmse=rmse, max=peak,
                      transition_max=transition_maxima(s, e, path.transitions),
                      samples=int(e.size), sum_squares=float(np.sum(e * e)),
                      end_time=float(end_time), engine=engine, **effort)


def simulate_spec_result(spec: RunSpec) -> SimResult:
    """Run one spec on the scalar engine and return its full result (traces, control log).

    Raises
    ------
    ValueError
        When the run cannot start (:meth:`RunSpec.feasibility`).
    H5Error
        When the implement leaves hypothesis H5 during the run.
    """
    scenario = spec.scenario()
    controller = make_controller(spec.controller, spec.controlled_implement,
                                 vehicle=scenario.model_vehicle, params=spec.params,
                                 path=spec.path)
    return simulate(scenario, controller,
                    sideslip=make_sideslip(spec.sideslip, vehicle=scenario.model_vehicle),
                    shift=spec.shift(scenario))


def simulate_spec(spec: RunSpec) -> RunOutcome:
    """Run one spec on the scalar engine."""
    reason = spec.feasibility()
    if reason is not None:
        return RunOutcome.unsimulated(reason, len(spec.path.transitions), "scalar")
    try:
        result = simulate_spec_result(spec)
    except H5Error:  # pragma: no cover - the feasibility check above catches H5 first
        return RunOutcome.unsimulated("h5", len(spec.path.transitions), "scalar")
    control = result.control
    return outcome_of(result.status, result.trace.implement_s, result.trace.implement_error,
                      spec.path, float(result.trace.time[-1]), "scalar",
                      _tick_truth(control.time, control.wheel_angle, control.centre_error,
                                  control.shift))


def _tick_truth(time: np.ndarray, wheel_angle: np.ndarray, centre_error: np.ndarray,
                shift: np.ndarray | None) -> dict[str, np.ndarray]:
    """The ticks' truth :func:`outcome_of` reads (``shift`` only for a run with a frame)."""
    truth = {"time": time, "wheel_angle": wheel_angle, "centre_error": centre_error}
    if shift is not None:
        truth["shift"] = shift
    return truth


def _check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")


#: Largest number of runs one call of the batch kernel advances (bounds the sample buffers:
#: about 16 B per plant step per run).
BATCH_SIZE = 512


def batch_capable(spec: RunSpec) -> bool:
    """Whether the batch engine runs ``spec`` (a closed-form controller on the dynamic plant)."""
    kernel = CONTROLLERS[spec.controller].controller_kernel()
    return kernel is not None and type(spec.params) is kernel.params


def batch_runs(specs: Sequence[RunSpec], threads: int | None = None, *,
               trace_every: int = 0) -> list[Any]:
    """The batch engine's runs (:class:`~hitchtrack.simulation.batch.BatchRun`) of ``specs``.

    Every spec must be :func:`batch_capable` and feasible; :data:`BATCH_SIZE` runs a call.
    With ``trace_every`` the runs keep their trace (every that many plant steps).
    """
    from hitchtrack.simulation.batch import simulate_batch

    runs: list[Any] = []
    for begin in range(0, len(specs), BATCH_SIZE):
        part = specs[begin:begin + BATCH_SIZE]
        runs.extend(simulate_batch([spec.scenario() for spec in part],
                                   [spec.params for spec in part],
                                   [spec.sideslip for spec in part], threads=threads,
                                   shift=[spec.shift_params for spec in part],
                                   controlled=[spec.controlled_implement for spec in part],
                                   trace_every=trace_every))
    return runs


def _simulate_batch(specs: Sequence[RunSpec], threads: int | None) -> list[RunOutcome]:
    # One part at a time: a part's runs (their samples) are dropped once summarised.
    outcomes: list[RunOutcome] = []
    for begin in range(0, len(specs), BATCH_SIZE):
        part = specs[begin:begin + BATCH_SIZE]
        outcomes.extend(batch_outcome(spec, run)
                        for spec, run in zip(part, batch_runs(part, threads)))
    return outcomes


def batch_outcome(spec: RunSpec, run: Any) -> RunOutcome:
    """The :class:`RunOutcome` of a batch run of ``spec`` (:func:`batch_runs`)."""
    ticks = run.ticks
    if ticks is not None:
        ticks = _tick_truth(ticks["time"], ticks["wheel_angle"], ticks["centre_error"],
                            ticks["shift"] if spec.side_shift is not None else None)
    return outcome_of(run.status, run.implement_s, run.implement_error, spec.path,
                      run.end_time, "batch", ticks)


def simulate_many(specs: Sequence[RunSpec], *, engine: str = "auto",
                  threads: int | None = None) -> list[RunOutcome]:
    """Run every spec and return their outcomes in the same order.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs.
    engine : {"auto", "batch", "scalar"}
        See the module docstring. ``"batch"`` raises ``ValueError`` for a spec whose
        controller the batch engine does not cover.
    threads : int, optional
        Threads of the batch kernel (all CPUs by default; a process-pool worker passes its
        share).

    Returns
    -------
    list of RunOutcome
        Aligned with ``specs``. Runs that cannot start (H5 violated by the path, or a path
        sharper than the robot can steer) get status ``"h5"``/``"infeasible"`` and NaN metrics
        on either engine.
    """
    _check_engine(engine)
    specs = list(specs)
    outcomes: list[RunOutcome | None] = [None] * len(specs)
    batch: list[int] = []
    for index, spec in enumerate(specs):
        reason = spec.feasibility()
        if reason is not None:
            outcomes[index] = RunOutcome.unsimulated(reason, len(spec.path.transitions),
                                                     "scalar" if engine == "scalar" else "batch")
        elif engine != "scalar" and batch_capable(spec):
            batch.append(index)
        elif engine == "batch":
            raise ValueError(f"the batch engine runs {batch_controllers()} (closed-form laws), "
                             f"not {spec.controller!r}; use engine='auto' or 'scalar'")
        else:
            outcomes[index] = simulate_spec(spec)
    if batch:
        for index, outcome in zip(batch, _simulate_batch([specs[i] for i in batch], threads)):
            outcomes[index] = outcome
    return [outcome for outcome in outcomes if outcome is not None]
