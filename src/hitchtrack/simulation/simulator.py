"""Fixed-step closed loop: sensor → path matching → sideslip source → controller → plant.

The loop reads like do-mpc's three lines, once per controller tick::

    pose = sensor.measure(plant.rear_axle_pose(x))
    command = controller.step(observe(pose, path, sideslip))
    x = rk4_step(plant.derivative, t, x, command.steering, dt)   # ratio times, command held

The plant never sees the controller's approximations: the recorded implement error is the
signed distance from the true implement point to its closest path point.
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import dataclass

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack.controllers import Controller
from hitchtrack.laws import H5Error
from hitchtrack.models import body_point
from hitchtrack.observers import NoSideslip, SideslipEstimator
from hitchtrack.simulation.integrators import rk4_step
from hitchtrack.simulation.result import ControlTrace, PlantTrace, SimResult
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.types import Observation

__all__ = ["simulate"]

#: Half-width of the arc-length window searched around the previous match [m]. Wide enough for
#: anything the robot can travel between two ticks, narrow enough never to reach another branch
#: of a path that comes back close to itself.
MATCH_WINDOW = 3.0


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

    @classmethod
    def empty(cls) -> _ControlLog:
        return cls(*([] for _ in range(13)))

    def freeze(self) -> ControlTrace:
        return ControlTrace(
            **{name: np.asarray(value, dtype=bool if name == "saturated" else float)
               for name, value in vars(self).items()}
        )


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
    path = scenario.path
    implement = scenario.implement
    plant = scenario.build_plant()
    scenario.check_work(plant)
    substeps = scenario.substeps(plant)
    dt = scenario.dt
    sub_dt = dt / substeps
    ratio = scenario.control_ratio
    control_period = scenario.control_period
    end = path.length
    limit = scenario.duration_limit
    divergence = scenario.divergence_threshold
    sensor = scenario.sensor
    rng = np.random.default_rng(scenario.seed)
    i_s = implement.forward
    i_y = implement.left

    start = scenario.start_pose()
    rear_s_hint = start.rear_hint
    steering0 = start.steering
    x = plant.initial_state(start.rear_x, start.rear_y, start.heading, steering0)

    controller.reset()
    estimator.reset()
    preview = float(controller.preview_distance)

    columns: dict[str, list[float]] = {
        name: [] for name in (
            "time", "rear_x", "rear_y", "heading", "implement_x", "implement_y",
            "implement_s", "implement_error", "steering", "sideslip_rear", "sideslip_front",
        )
    }
    log = _ControlLog.empty()
    implement_hint = scenario.start
    command_steering = steering0
    status = "timeout"
    started = wallclock.perf_counter()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=end - scenario.start, unit="m", desc="implement on path",
                   leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} m [{elapsed}<"
                   "{remaining}]")
    shown = scenario.start
    step = 0
    t = 0.0
    while t <= limit:
        rear_x, rear_y, heading = plant.rear_axle_pose(x)
        cos_h = math.cos(heading)
        sin_h = math.sin(heading)
        implement_x, implement_y = body_point(rear_x, rear_y, cos_h, sin_h, i_s, i_y)
        matched = path.project((implement_x, implement_y), s_hint=implement_hint,
                               window=MATCH_WINDOW)
        implement_hint = matched.s
        beta_rear, beta_front = plant.sideslip(x)
        for name, value in (
            ("time", t), ("rear_x", rear_x), ("rear_y", rear_y), ("heading", heading),
            ("implement_x", implement_x), ("implement_y", implement_y),
            ("implement_s", matched.s), ("implement_error", matched.d),
            ("steering", plant.steering(x)), ("sideslip_rear", beta_rear),
            ("sideslip_front", beta_front),
        ):
            columns[name].append(value)
        if matched.s >= end:
            status = "completed"
            break
        if abs(matched.d) > divergence:
            status = "diverged"
            break

        if step % ratio == 0:
            if bar is not None and matched.s - shown >= 0.1:
                reached = min(matched.s, end)
                bar.update(reached - shown)
                shown = reached
            measured = sensor.measure((rear_x, rear_y, heading), rng)
            rear = path.project((measured[0], measured[1]), s_hint=rear_s_hint,
                                window=MATCH_WINDOW)
            rear_s_hint = rear.s
            curvature = float(path.curvature_at(rear.s))
            curvature_ahead = float(path.curvature_at(rear.s + preview))
            raw = Observation(
                lateral_error=float(rear.d),
                heading_error=wrap_angle(measured[2] - float(path.heading_at(rear.s))),
                curvature=curvature,
                speed=plant.speed,
                steering=plant.steering(x),
                curvature_ahead=curvature_ahead,
                yaw_rate=plant.yaw_rate(x),
                arc_length=float(rear.s),
            )
            estimate_rear, estimate_front = estimator.update(
                raw, control_period, (beta_rear, beta_front)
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
                status = "h5"
                break
            elapsed = wallclock.perf_counter() - tick
            command_steering = command.steering
            info = command.info
            log.time.append(t)
            log.rear_s.append(rear.s)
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

        for _ in range(substeps):
            x = rk4_step(plant.derivative, t, x, command_steering, sub_dt)
        step += 1
        t = step * dt

    if bar is not None:
        bar.close()
    trace = PlantTrace(**{name: np.asarray(values, dtype=float)
                          for name, values in columns.items()})
    return SimResult(
        trace=trace,
        control=log.freeze(),
        status=status,
        controller=type(controller).__name__,
        sideslip_source=getattr(estimator, "name", type(estimator).__name__),
        wall_seconds=wallclock.perf_counter() - started,
    )
