"""Fixed-step closed loop: sensor → path matching → sideslip source → controller → plant.

The loop, once per controller tick (:func:`simulate`)::

    pose = sensor.measure(run.rear_pose, rng)                   # noisy pose of O
    s, y, heading_error, c, c_ahead = observe_one(geometry, *pose, hint, MATCH_WINDOW, preview)
    observation = Observation(y, heading_error, c, ..., sideslip estimates)
    command = controller.step(observation)
    run.advance(command.steering)   # PlantRun: rk4_step(plant.derivative, ...), command held

The plant never sees the controller's approximations: the recorded implement error is the
signed distance from the true implement point to its closest path point.
"""

from __future__ import annotations

import math
import time as wallclock
from collections import deque
from dataclasses import dataclass

import numpy as np

from hitchtrack.controllers import Controller
from hitchtrack.laws import H5Error
from hitchtrack.models import body_point
from hitchtrack.observers import NoSideslip, SideslipEstimator
from hitchtrack.paths.projection import MATCH_WINDOW, observe_one
from hitchtrack.simulation.integrators import rk4_step
from hitchtrack.simulation.result import ControlTrace, PlantTrace, SimResult
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.types import Observation

__all__ = ["PlantRun", "simulate"]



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

    def freeze(self) -> ControlTrace:
        return ControlTrace(
            **{name: np.asarray(value, dtype=bool if name == "saturated" else float)
               for name, value in vars(self).items()}
        )


class PlantRun:
    """The plant side of a closed-loop run: the state, the ground-truth log and the end checks.

    :func:`simulate` and :func:`hitchtrack.simulation.tracked.simulate_tracked` drive it::

        run = PlantRun(scenario, progress)
        while run.running and run.observe():       # log the truth; False once the run ended
            if run.is_tick: steering = ...        # the controller's tick
            run.advance(steering)                 # one plant step dt, command held

    Parameters
    ----------
    scenario : Scenario
        Path, implement, robot, ground, rates.
    progress : bool
        Show a progress bar of the implement's abscissa.

    Raises
    ------
    ValueError
        When the run could take more than :data:`~hitchtrack.simulation.scenario.MAX_SUBSTEPS`
        integration sub-steps.
    """

    def __init__(self, scenario: Scenario, progress: bool = False) -> None:
        self.scenario = scenario
        self.path = scenario.path
        self.plant = scenario.build_plant()
        scenario.check_work(self.plant)
        self.substeps = scenario.substeps(self.plant)
        self.dt = scenario.dt
        self.sub_dt = self.dt / self.substeps
        self.ratio = scenario.control_ratio
        self.end = self.path.length
        self.limit = scenario.duration_limit
        self.start = scenario.start_pose()
        start = self.start
        self.x = self.plant.initial_state(start.rear_x, start.rear_y, start.heading,
                                          start.steering)
        self.columns: dict[str, list[float]] = {
            name: [] for name in (
                "time", "rear_x", "rear_y", "heading", "implement_x", "implement_y",
                "implement_s", "implement_error", "steering", "sideslip_rear", "sideslip_front",
            )
        }
        self._implement_hint = scenario.start
        self.status = "timeout"
        self.step = 0
        self.t = 0.0
        self.rear_pose = (start.rear_x, start.rear_y, start.heading)
        self.true_sideslip = (0.0, 0.0)
        self._shown = scenario.start
        actuator = scenario.actuator
        #: Error of the steering sensor [rad]: the angle measured is δ + offset.
        self.sensor_offset = actuator.sensor_offset
        self.dead_time = actuator.dead_time
        # Commands sent and not yet at the actuator, as (arrival time [s], command [rad]);
        # before the first arrives the actuator holds the measured start angle (at rest).
        self._pending: deque[tuple[float, float]] = deque()
        self._acting = start.steering + actuator.sensor_offset
        self._bar = None
        if progress:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=self.end - scenario.start, unit="m",
                             desc="implement on path", leave=False,
                             bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} m [{elapsed}<"
                             "{remaining}]")
        self.started = wallclock.perf_counter()

    @property
    def running(self) -> bool:
        """Whether the time limit has not passed."""
        return self.t <= self.limit

    @property
    def measured_steering(self) -> float:
        """The steering angle the sensor reads, δ + sensor offset [rad]."""
        return self.plant.steering(self.x) + self.sensor_offset

    @property
    def is_tick(self) -> bool:
        """Whether the controller runs at this plant step."""
        return self.step % self.ratio == 0

    def observe(self) -> bool:
        """Log the ground truth at the current time; False when the run ends here.

        Sets :attr:`rear_pose` (x [m], y [m], heading [rad] of O) and :attr:`true_sideslip`
        (β_R, β_F [rad]); the run ends ``"completed"`` when the implement reaches the path end
        and ``"diverged"`` past the divergence threshold.
        """
        plant = self.plant
        x = self.x
        implement = self.scenario.implement
        rear_x, rear_y, heading = plant.rear_axle_pose(x)
        implement_x, implement_y = body_point(rear_x, rear_y, math.cos(heading),
                                              math.sin(heading), implement.forward,
                                              implement.left)
        matched = self.path.project((implement_x, implement_y), s_hint=self._implement_hint,
                                    window=MATCH_WINDOW)
        self._implement_hint = matched.s
        beta_rear, beta_front = plant.sideslip(x)
        columns = self.columns
        for name, value in (
            ("time", self.t), ("rear_x", rear_x), ("rear_y", rear_y), ("heading", heading),
            ("implement_x", implement_x), ("implement_y", implement_y),
            ("implement_s", matched.s), ("implement_error", matched.d),
            ("steering", plant.steering(x)), ("sideslip_rear", beta_rear),
            ("sideslip_front", beta_front),
        ):
            columns[name].append(value)
        self.rear_pose = (rear_x, rear_y, heading)
        self.true_sideslip = (beta_rear, beta_front)
        if matched.s >= self.end:
            self.status = "completed"
            return False
        if abs(matched.d) > self.scenario.divergence_threshold:
            self.status = "diverged"
            return False
        if self._bar is not None and self.is_tick and matched.s - self._shown >= 0.1:
            reached = min(matched.s, self.end)
            self._bar.update(reached - self._shown)
            self._shown = reached
        return True

    def advance(self, steering: float) -> None:
        """Integrate the plant over one step ``dt`` with the steering command held [rad].

        At a tick the command is sent: it reaches the actuator ``dead_time`` later, exactly
        (the sub-step in which it arrives is split at that instant).
        """
        x = self.x
        derivative = self.plant.derivative
        t = self.t
        sub_dt = self.sub_dt
        if self.dead_time == 0.0:
            for _ in range(self.substeps):
                x = rk4_step(derivative, t, x, steering, sub_dt)
        else:
            pending = self._pending
            if self.is_tick:
                pending.append((t + self.dead_time, steering))
            acting = self._acting
            for j in range(self.substeps):
                begin = t + j * sub_dt
                end = begin + sub_dt
                while pending and pending[0][0] <= begin:
                    acting = pending.popleft()[1]
                here = begin
                while pending and pending[0][0] < end:
                    when, sent = pending.popleft()
                    x = rk4_step(derivative, t, x, acting, when - here)
                    here = when
                    acting = sent
                x = rk4_step(derivative, t, x, acting, sub_dt if here == begin else end - here)
            self._acting = acting
        self.x = x
        self.step += 1
        self.t = self.step * self.dt

    def finish(self) -> PlantTrace:
        """Close the progress bar and return the ground truth."""
        if self._bar is not None:
            self._bar.close()
        return PlantTrace(**{name: np.asarray(values, dtype=float)
                             for name, values in self.columns.items()})


def simulate(
    scenario: Scenario,
    controller: Controller,
    *,
    sideslip: SideslipEstimator | None = None,
    progress: bool = False,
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
        by default.
    progress : bool
        Show a progress bar (tqdm, on stderr) of the implement's abscissa along the path.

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
    run = PlantRun(scenario, progress)
    geometry = run.path.geometry
    plant = run.plant
    control_period = scenario.control_period
    sensor = scenario.sensor
    rng = np.random.default_rng(scenario.seed)
    rear_s_hint = run.start.rear_hint

    controller.reset()
    estimator.reset()
    preview = float(controller.preview_distance)

    log = _ControlLog.empty()
    command_steering = run.start.steering
    while run.running and run.observe():
        if run.is_tick:
            x = run.x
            measured = sensor.measure(run.rear_pose, rng)
            rear_s, rear_d, heading_error, curvature, curvature_ahead = observe_one(
                geometry, measured[0], measured[1], measured[2], rear_s_hint, MATCH_WINDOW,
                preview)
            rear_s_hint = rear_s
            raw = Observation(
                lateral_error=rear_d,
                heading_error=heading_error,
                curvature=curvature,
                speed=plant.speed,
                steering=run.measured_steering,
                curvature_ahead=curvature_ahead,
                yaw_rate=plant.yaw_rate(x),
                arc_length=rear_s,
            )
            estimate_rear, estimate_front = estimator.update(
                raw, control_period, run.true_sideslip
            )
            observation = Observation(
                lateral_error=raw.lateral_error,
                heading_error=raw.heading_error,
                curvature=curvature,
                speed=raw.speed,
                steering=raw.steering,
                curvature_ahead=curvature_ahead,
                sideslip_rear=estimate_rear,
                sideslip_front=estimate_front,
                yaw_rate=raw.yaw_rate,
                arc_length=raw.arc_length,
            )
            tick = wallclock.perf_counter()
            try:
                command = controller.step(observation)
            except H5Error:
                run.status = "h5"
                break
            elapsed = wallclock.perf_counter() - tick
            command_steering = command.steering
            info = command.info
            log.time.append(run.t)
            log.rear_s.append(rear_s)
            log.lateral_error.append(observation.lateral_error)
            log.heading_error.append(observation.heading_error)
            log.curvature.append(curvature)
            log.curvature_ahead.append(curvature_ahead)
            log.sideslip_rear.append(estimate_rear)
            log.sideslip_front.append(estimate_front)
            log.steering_command.append(command_steering)
            log.saturated.append(command.saturated)
            log.implement_error_estimate.append(info.get("implement_error", math.nan))
            log.desired_heading_error.append(info.get("desired_heading_error", math.nan))
            log.step_seconds.append(elapsed)
            log.speed.append(observation.speed)
            log.steering.append(observation.steering)
            log.yaw_rate.append(math.nan if observation.yaw_rate is None
                                else observation.yaw_rate)
        run.advance(command_steering)

    trace = run.finish()
    return SimResult(
        trace=trace,
        control=log.freeze(),
        status=run.status,
        controller=type(controller).__name__,
        sideslip_source=getattr(estimator, "name", type(estimator).__name__),
        wall_seconds=wallclock.perf_counter() - run.started,
    )
