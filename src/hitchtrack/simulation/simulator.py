"""The closed loop driven from Python: :func:`simulate` and the plant side :class:`PlantRun`.

The loop is that of every engine (:mod:`hitchtrack.simulation.step`), once per controller
tick::

    run = PlantRun(scenario, preview=controller.preview_distance, sideslip="observer")
    observation = run.reset()                       # env_reset: truth, sensor, observe, β
    while run.running:
        command = controller.step(Observation(...))  # any controller, in Python
        observation = run.step(command.steering)     # env_step: plant, truth, next observation

The plant never sees the controller's approximations: the recorded implement error is the
signed distance from the true implement point to its closest path point. A controller with a
registered kernel gets the same tuple the batch engine's compiled tick gets
(:meth:`~hitchtrack.controllers.kernel.KernelController.step_at`), so both engines run the
same arithmetic.
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import dataclass

import numpy as np

from hitchtrack.controllers import Controller
from hitchtrack.controllers.kernel import (
    ARC_LENGTH,
    CURVATURE,
    CURVATURE_AHEAD,
    HEADING_ERROR,
    LATERAL_ERROR,
    POSE_HEADING,
    POSE_X,
    POSE_Y,
    SIDESLIP_FRONT,
    SIDESLIP_REAR,
    SPEED,
    STEERING,
    YAW_RATE,
    KernelController,
)
from hitchtrack.controllers.side_shift.registry import ShiftController
from hitchtrack.laws import H5Error
from hitchtrack.observers import NoSideslip, OracleSideslip, SideslipEstimator, SideslipObserver
from hitchtrack.simulation.result import ControlTrace, PlantTrace, SimResult
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.simulation.step import (
    CLOCK_FIELDS,
    RUNNING,
    STATUS_NAMES,
    STOPPED,
    TICK_CHANNELS,
    TRACE_CHANNELS,
    compiled_loop,
    prepare_run,
    shift_observation,
)
from hitchtrack.types import Observation

__all__ = ["PlantRun", "observation_of", "simulate"]

(_TIME, _STATUS, _SAMPLES, _TRACED, _TRUE_REAR, _TRUE_FRONT) = (
    CLOCK_FIELDS.index(name) for name in ("time", "status", "samples", "traced", "true_rear",
                                          "true_front"))

@dataclass
class _ControlLog:
    """Growing lists of the controller-rate channels."""

    time: list[float]
    rear_s: list[float]
    lateral_error: list[float]
    heading_error: list[float]
    curvature: list[float]
    curvature_ahead: list[float]
    sideslip_rear: list[float]
    sideslip_front: list[float]
    steering_command: list[float]
    saturated: list[bool]
    implement_error_estimate: list[float]
    desired_heading_error: list[float]
    step_seconds: list[float]
    speed: list[float]
    steering: list[float]
    yaw_rate: list[float]

    @classmethod
    def empty(cls) -> _ControlLog:
        return cls(*([] for _ in range(16)))

    def freeze(self, truth: dict[str, np.ndarray],
               shift_command: list[float] | None = None) -> ControlTrace:
        """The trace, with the true ``wheel_angle`` and ``centre_error`` of the ticks.

        With a frame (``shift_command`` given), its true ``shift`` and the commands too.
        """
        framed = shift_command is not None
        return ControlTrace(
            **{name: np.asarray(value, dtype=bool if name == "saturated" else float)
               for name, value in vars(self).items()},
            wheel_angle=truth["wheel_angle"], centre_error=truth["centre_error"],
            shift=truth["shift"] if framed else None,
            shift_command=np.asarray(shift_command, dtype=float) if framed else None)


class PlantRun:
    """The plant side of a closed-loop run, one controller tick at a time (Gymnasium-like).

    :func:`simulate`, :func:`hitchtrack.simulation.tracked.simulate_tracked` and
    :func:`hitchtrack.wire.sim.robot_sim` drive it::

        run = PlantRun(scenario, progress)
        observation = run.reset()           # a tuple of OBSERVATION_FIELDS
        while run.running:
            observation = run.step(steering)   # one control period, command held
            # with a side-shift: run.step(steering, shift_command), the shift controller
            # reading run.shift_observation(observation)

    It calls the compiled :func:`~hitchtrack.simulation.step.env_reset` and
    :func:`~hitchtrack.simulation.step.env_step` of the scenario's plant, the kernels of the
    batch engine.

    Parameters
    ----------
    scenario : Scenario
        Path, implement, robot, ground, rates and sensors.
    progress : bool
        Show a progress bar of the implement's abscissa.
    preview : float
        The controller's preview distance, where ``curvature_ahead`` is read [m].
    sideslip : str
        The sideslip source computed in the step (a key of
        :data:`~hitchtrack.simulation.step.SIDESLIP_CODES`; ``"external"``: β = 0 in the
        observation, the caller estimates it from :attr:`true_sideslip` and the observation).
    observer : tuple of float, optional
        The observer's constants (default parameters and the model's wheelbase by default).

    Raises
    ------
    ValueError
        When the run could take more than :data:`~hitchtrack.simulation.scenario.MAX_SUBSTEPS`
        integration sub-steps.
    """

    def __init__(self, scenario: Scenario, progress: bool = False, *, preview: float = 0.0,
                 sideslip: str = "none", observer: tuple[float, ...] | None = None) -> None:
        self.scenario = scenario
        scenario.check_work(scenario.build_plant())
        self.kernel, self.arrays = prepare_run(scenario, preview=preview, sideslip=sideslip,
                                               observer=observer)
        self._reset, self._step = compiled_loop(self.kernel.name)
        self._geometry = tuple(scenario.path.geometry)
        self.start = scenario.start_pose()
        self.end = scenario.path.length
        self._stopped = ""
        self._bar = None
        self._shown = scenario.start
        if progress:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=self.end - scenario.start, unit="m",
                             desc="implement on path", leave=False,
                             bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} m [{elapsed}<"
                             "{remaining}]")
        self.started = wallclock.perf_counter()

    def warm(self) -> None:
        """Compile (or load from the cache) the loop's kernels now, this run untouched.

        A loop driven in real time (the robot's simulator on the wire) calls it before its
        clock starts, so that its first tick does not wait for the compiler.
        """
        spare = PlantRun(self.scenario)
        spare.reset()
        spare.step(self.start.steering)

    def reset(self) -> tuple[float, ...]:
        """Start the run; the first observation (``OBSERVATION_FIELDS``)."""
        self._stopped = ""
        return self._reset(*self.arrays.arguments(), self._geometry)

    def step(self, steering: float, shift: float = 0.0) -> tuple[float, ...]:
        """Send ``steering`` [rad] and run one control period; the next observation.

        ``shift`` [m] is the frame's command over the period (ignored without frame).
        """
        observation = self._step(float(steering), float(shift), *self.arrays.arguments(),
                                 self._geometry)
        if self._bar is not None:
            count = int(self.arrays.clock[_SAMPLES])
            if count:
                reached = min(float(self.arrays.samples[0, count - 1]), self.end)
                if reached - self._shown >= 0.1:
                    self._bar.update(reached - self._shown)
                    self._shown = reached
        return observation

    def shift_observation(self, values: tuple[float, ...],
                          sideslip: tuple[float, float] | None = None) -> tuple[float, ...]:
        """The shift controller's observation of this tick.

        :data:`~hitchtrack.controllers.side_shift.kernel.SHIFT_OBSERVATION_FIELDS`, from the
        step's observation ``values`` and the frame's readings; ``sideslip`` (β_R, β_F [rad])
        replaces the tuple's estimates when given.
        """
        beta_rear, beta_front = ((values[SIDESLIP_REAR], values[SIDESLIP_FRONT])
                                 if sideslip is None else sideslip)
        return shift_observation(values, self.arrays.clock, beta_rear, beta_front)

    def stop(self, status: str) -> None:
        """End the run here with ``status`` (e.g. ``"h5"``, ``"stopped"``)."""
        self._stopped = status
        self.arrays.clock[_STATUS] = STOPPED

    @property
    def running(self) -> bool:
        """Whether the run goes on (not ended, not stopped)."""
        return int(self.arrays.clock[_STATUS]) == RUNNING

    @property
    def status(self) -> str:
        """``"running"``, or how the run ended (``"completed"``, ``"diverged"``, ...)."""
        return self._stopped or STATUS_NAMES[int(self.arrays.clock[_STATUS])]

    @property
    def t(self) -> float:
        """Time of the last plant step [s]."""
        return float(self.arrays.clock[_TIME])

    @property
    def true_sideslip(self) -> tuple[float, float]:
        """The plant's true β_R, β_F at the last truth record [rad]."""
        clock = self.arrays.clock
        return float(clock[_TRUE_REAR]), float(clock[_TRUE_FRONT])

    def tick_truth(self, count: int) -> dict[str, np.ndarray]:
        """:data:`~hitchtrack.simulation.step.TICK_CHANNELS` of the first ``count`` ticks."""
        kept = self.arrays.ticks[:count]
        return {name: kept[:, k].copy() for k, name in enumerate(TICK_CHANNELS)}

    def finish(self) -> PlantTrace:
        """Close the progress bar and return the ground truth (every plant step)."""
        if self._bar is not None:
            self._bar.close()
        kept = self.arrays.trace[:int(self.arrays.clock[_TRACED])]
        return PlantTrace(**{name: kept[:, k].copy() for k, name in enumerate(TRACE_CHANNELS)})


def observation_of(values: tuple[float, ...], sideslip: tuple[float, float] | None = None
                   ) -> Observation:
    """The :class:`~hitchtrack.types.Observation` of a step's observation tuple.

    ``sideslip`` (β_R, β_F [rad]) replaces the tuple's estimates when given.
    """
    beta_rear, beta_front = ((values[SIDESLIP_REAR], values[SIDESLIP_FRONT])
                             if sideslip is None else sideslip)
    return Observation(
        lateral_error=values[LATERAL_ERROR], heading_error=values[HEADING_ERROR],
        curvature=values[CURVATURE], speed=values[SPEED], steering=values[STEERING],
        curvature_ahead=values[CURVATURE_AHEAD], sideslip_rear=beta_rear,
        sideslip_front=beta_front, yaw_rate=values[YAW_RATE], arc_length=values[ARC_LENGTH])


def _compiled_source(estimator: SideslipEstimator) -> tuple[str, tuple[float, ...] | None]:
    """The step's sideslip source for ``estimator`` (and the observer's constants)."""
    kind = type(estimator)
    if kind is NoSideslip:
        return "none", None
    if kind is OracleSideslip:
        return "oracle", None
    if kind is SideslipObserver:
        return "observer", tuple(estimator.constants)  # type: ignore[attr-defined]
    return "external", None


def simulate(
    scenario: Scenario,
    controller: Controller,
    *,
    sideslip: SideslipEstimator | None = None,
    progress: bool = False,
    shift: ShiftController | None = None,
) -> SimResult:
    """Run ``controller`` in closed loop on ``scenario`` until the implement reaches the path end.

    Parameters
    ----------
    scenario : Scenario
        Path, implement, robot, ground, rates and sensor.
    controller : Controller
        Any object with ``preview_distance``, ``reset()`` and ``step(observation)``. It is reset
        first, so two calls give the same result.
    sideslip : SideslipEstimator, optional
        Source of the sideslip estimates given to the controller; :class:`NoSideslip` (β = 0)
        by default. The three of :data:`hitchtrack.observers.SIDESLIP_SOURCES` run inside the
        compiled step; any other estimator is called here, with the plant's true angles.
    progress : bool
        Show a progress bar (tqdm, on stderr) of the implement's abscissa along the path.
    shift : ShiftController, optional
        The side-shift frame's controller, ticked after the robot's at every tick (the
        scenario needs a ``side_shift``); without it a frame is held centred. It is reset
        first.

    Returns
    -------
    SimResult
        Traces and how the run ended (``"completed"``, ``"diverged"``, ``"timeout"``, or
        ``"h5"`` when the controller found hypothesis H5 violated and could not steer).

    Raises
    ------
    ValueError
        When the run could take more than :data:`~hitchtrack.simulation.scenario.MAX_SUBSTEPS`
        integration sub-steps (:meth:`Scenario.check_work`).
    """
    estimator = sideslip if sideslip is not None else NoSideslip()
    source, constants = _compiled_source(estimator)
    if shift is not None and scenario.side_shift is None:
        raise ValueError("a shift controller needs a scenario with a side_shift")
    controller.reset()
    if shift is not None:
        shift.reset()
    estimator.reset()
    run = PlantRun(scenario, progress, preview=float(controller.preview_distance),
                   sideslip=source, observer=constants)
    control_period = scenario.control_period
    at_pose = controller.step_at if isinstance(controller, KernelController) else None
    log = _ControlLog.empty()
    shift_commands: list[float] | None = [] if scenario.side_shift is not None else None
    values = run.reset()
    while run.running:
        t = run.t
        beta = None
        if source == "external":
            beta = estimator.update(observation_of(values), control_period, run.true_sideslip)
        observation = observation_of(values, beta)
        tick = wallclock.perf_counter()
        try:
            if at_pose is not None:
                command = at_pose(observation,
                                  (values[POSE_X], values[POSE_Y], values[POSE_HEADING]))
            else:
                command = controller.step(observation)
        except H5Error:
            run.stop("h5")
            break
        elapsed = wallclock.perf_counter() - tick
        info = command.info
        for name, value in (
            ("time", t), ("rear_s", observation.arc_length),
            ("lateral_error", observation.lateral_error),
            ("heading_error", observation.heading_error), ("curvature", observation.curvature),
            ("curvature_ahead", observation.curvature_ahead),
            ("sideslip_rear", observation.sideslip_rear),
            ("sideslip_front", observation.sideslip_front),
            ("steering_command", command.steering), ("saturated", command.saturated),
            ("implement_error_estimate", info.get("implement_error", math.nan)),
            ("desired_heading_error", info.get("desired_heading_error", math.nan)),
            ("step_seconds", elapsed), ("speed", observation.speed),
            ("steering", observation.steering), ("yaw_rate", observation.yaw_rate),
        ):
            getattr(log, name).append(value)
        shift_command = 0.0
        if shift is not None:
            shift_command = shift.step(run.shift_observation(values, beta))[0]
        if shift_commands is not None:
            shift_commands.append(shift_command)
        values = run.step(command.steering, shift_command)

    trace = run.finish()
    return SimResult(
        trace=trace,
        control=log.freeze(run.tick_truth(len(log.time)), shift_commands),
        status=run.status,
        controller=type(controller).__name__,
        sideslip_source=getattr(estimator, "name", type(estimator).__name__),
        wall_seconds=wallclock.perf_counter() - run.started,
    )
