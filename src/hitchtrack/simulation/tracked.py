"""Closed loop through the pose-in tracker: plant → sensors → faults → ``Tracker.step`` → plant.

The loop feeds :class:`hitchtrack.runtime.Tracker` what a robot would (GNSS pose of the rear-axle
centre with its fix time and quality, speed, measured steering angle, gyro yaw rate), after the
sensor noise of the scenario and the :mod:`~hitchtrack.simulation.faults`. The plant side (state,
integration, ground truth, end checks) is the same :class:`~hitchtrack.simulation.simulator.
PlantRun` as :func:`~hitchtrack.simulation.simulate`'s.

With a side-shift frame (``Scenario(side_shift=...)``) the tracker also gets the frame sensor's
reading q_m and, with a second antenna on the implement, its fix (``Tracker.step``'s ``shift``,
``implement_position``); its :attr:`~hitchtrack.runtime.TrackerCommand.shift_command` drives the
frame over the next tick. The faults act on the robot's GNSS, steering and yaw rate only.
"""

from __future__ import annotations

import math
import time as wallclock
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hitchtrack.controllers.kernel import POSE_HEADING, POSE_X, POSE_Y, SPEED, STEERING, YAW_RATE
from hitchtrack.controllers.side_shift.kernel import IMPLEMENT_X, IMPLEMENT_Y, SHIFT
from hitchtrack.runtime import GnssFix, Tracker
from hitchtrack.simulation.faults import Fault, FaultInjector, Reading
from hitchtrack.simulation.result import ControlTrace, SimResult
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.simulation.simulator import PlantRun

__all__ = ["TrackedRun", "TrackerTrace", "simulate_tracked"]


@dataclass(frozen=True)
class TrackerTrace:
    """What the tracker said at every tick (arrays of the ticks, like the ``ControlTrace``).

    Attributes
    ----------
    status : ndarray of str
        ``"ok"``, ``"degraded"`` or ``"stop"``.
    reason : ndarray of str
        The most severe reason (``""`` when ok).
    fault_active : ndarray of bool
        Whether a fault acted at the tick.
    implement_error : ndarray
        The tracker's implement error (from the pose it used) [m].
    """

    status: np.ndarray
    reason: np.ndarray
    fault_active: np.ndarray
    implement_error: np.ndarray


@dataclass(frozen=True)
class TrackedRun:
    """A run through the tracker.

    Attributes
    ----------
    result : SimResult
        Ground truth and the control trace (its ``status`` is ``"stopped"`` when the tracker
        asked for a stop and the run was ended there).
    tracker : TrackerTrace
        The tracker's statuses.
    stop_time : float
        When the tracker first asked for a stop [s] (NaN if never).
    stop_reason : str
        Why (``""`` if never).
    non_finite_commands : int
        Ticks whose steering command was NaN or infinite (0 by design).
    """

    result: SimResult
    tracker: TrackerTrace
    stop_time: float
    stop_reason: str
    non_finite_commands: int


def simulate_tracked(
    scenario: Scenario,
    tracker: Tracker,
    faults: Sequence[Fault] = (),
    *,
    stop_on_request: bool = True,
    progress: bool = False,
) -> TrackedRun:
    """Run ``tracker`` in closed loop on ``scenario``, with sensor ``faults``.

    Parameters
    ----------
    scenario : Scenario
        Path, implement, robot, ground, rates and GNSS noise (``sensor``). Its path and
        implement must be the tracker's. With a ``side_shift`` frame, the tracker's shift
        controller (if any) drives it; without one the frame is held centred.
    tracker : Tracker
        The tracker; it is reset first.
    faults : sequence of Fault
        Applied in order to every tick's reading.
    stop_on_request : bool
        End the run (status ``"stopped"``) when the tracker first asks for a stop (the robot
        stops), unless the reason is ``"end-of-path"`` (the run then completes when the true
        implement reaches the end). With False the run goes on at constant speed.
    progress : bool
        Show a progress bar.

    Returns
    -------
    TrackedRun
        The traces, the tracker's statuses, when and why it stopped (with a frame, the
        control trace's ``shift`` and ``shift_command``).

    Raises
    ------
    ValueError
        When the tracker does not steer the scenario's path and implement, or has a shift
        controller and the scenario no frame.
    """
    if tracker.path is not scenario.path or tracker.implement != scenario.implement:
        raise ValueError("the tracker must steer the scenario's path and implement")
    framed = scenario.side_shift is not None
    if tracker.shift is not None and not framed:
        raise ValueError("a tracker with a shift controller needs a scenario with a side_shift")
    run = PlantRun(scenario, progress)
    injector = FaultInjector(list(faults), seed=scenario.seed)
    tracker.reset()
    names = ("time", "rear_s", "lateral_error", "heading_error", "curvature",
             "curvature_ahead", "sideslip_rear", "sideslip_front", "steering_command",
             "implement_error_estimate", "desired_heading_error", "step_seconds", "speed",
             "steering", "yaw_rate")
    log: dict[str, list[float]] = {name: [] for name in names}
    saturated: list[bool] = []
    statuses: list[str] = []
    reasons: list[str] = []
    active: list[bool] = []
    stop_time = math.nan
    stop_reason = ""
    non_finite = 0
    shift_commands: list[float] = []
    command_steering = run.start.steering
    values = run.reset()  # the measured pose of O, steering angle, speed, yaw rate
    while run.running:
        t = run.t
        reading = injector.apply(Reading(values[POSE_X], values[POSE_Y], values[POSE_HEADING],
                                         values[STEERING], t, "rtk-fixed"), t)
        speed = values[SPEED]
        yaw_rate = values[YAW_RATE]
        reading_q: float | None = None
        antenna: tuple[float, float] | None = None
        if framed:
            sensed = run.shift_observation(values)
            reading_q = sensed[SHIFT]
            if math.isfinite(sensed[IMPLEMENT_X]):
                antenna = (sensed[IMPLEMENT_X], sensed[IMPLEMENT_Y])
        tick = wallclock.perf_counter()
        command = tracker.step(reading.x, reading.y, reading.heading, speed, reading.steering,
                               t, yaw_rate, GnssFix(reading.fix_time, reading.quality),
                               shift=reading_q, implement_position=antenna)
        elapsed = wallclock.perf_counter() - tick
        if not math.isfinite(command.steering):  # pragma: no cover - never, by design
            non_finite += 1
        else:
            command_steering = command.steering
        for name, value in (
            ("time", t), ("rear_s", command.rear_abscissa),
            ("lateral_error", command.lateral_error),
            ("heading_error", command.heading_error), ("curvature", math.nan),
            ("curvature_ahead", math.nan), ("sideslip_rear", command.sideslip_rear),
            ("sideslip_front", command.sideslip_front),
            ("steering_command", command.steering),
            ("implement_error_estimate", command.implement_error),
            ("desired_heading_error", math.nan), ("step_seconds", elapsed),
            ("speed", speed), ("steering", reading.steering), ("yaw_rate", yaw_rate),
        ):
            log[name].append(value)
        saturated.append(command.law_status == "saturated")
        statuses.append(command.status)
        reasons.append(command.reason)
        active.append(injector.active(t))
        if command.stop_requested and not stop_reason:
            stop_time = t
            stop_reason = command.reason
            if stop_on_request and command.reason != "end-of-path":
                run.stop("stopped")
                break
        shift_commands.append(command.shift_command)
        values = run.step(command_steering, command.shift_command)
    trace = run.finish()
    truth = run.tick_truth(len(saturated))
    control = ControlTrace(saturated=np.asarray(saturated, dtype=bool),
                           **{name: np.asarray(values, dtype=float)
                              for name, values in log.items()},
                           wheel_angle=truth["wheel_angle"], centre_error=truth["centre_error"],
                           shift=truth["shift"] if framed else None,
                           shift_command=(np.asarray(shift_commands, dtype=float) if framed
                                          else None))
    result = SimResult(trace=trace, control=control, status=run.status,
                       controller=type(tracker.controller).__name__,
                       sideslip_source=getattr(tracker.sideslip, "name", "observer"),
                       wall_seconds=wallclock.perf_counter() - run.started)
    statuses_array = np.asarray(statuses, dtype=str)
    return TrackedRun(
        result=result,
        tracker=TrackerTrace(status=statuses_array, reason=np.asarray(reasons, dtype=str),
                             fault_active=np.asarray(active, dtype=bool),
                             implement_error=np.asarray(log["implement_error_estimate"])),
        stop_time=stop_time, stop_reason=stop_reason, non_finite_commands=non_finite)
