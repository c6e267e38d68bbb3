"""Recorded closed-loop runs for the step-cost benchmarks (``bench_tracker``, ``bench_preview``).

A recording is what a robot would log at each controller tick of a simulated run on the
validation path with the sideslip observer: the pose of the rear-axle centre O, the speed, the
measured steering angle, the time and the yaw rate. Replayed through ``Tracker.step``, it gives
the runtime realistic inputs (the matches move along the path, the observer sees real slip).
"""

from __future__ import annotations

import numpy as np

from hitchtrack.controllers import Controller
from hitchtrack.observers import SideslipObserver
from hitchtrack.params import ImplementPoint
from hitchtrack.paths import validation_path
from hitchtrack.simulation import Scenario, simulate

#: One tick: (x [m], y [m], heading [rad], speed [m/s], steering [rad], t [s], yaw rate [rad/s]).
Tick = tuple[float, float, float, float, float, float, float]


def recorded_run(controller: Controller, implement: ImplementPoint) -> list[Tick]:
    """Ticks at the control rate (10 Hz) of ``controller`` driving ``implement`` on the
    validation path (dynamic plant, 1 m/s, sideslip observer).

    ``controller`` must have been built for ``implement`` (and, if it reads the path, for
    :func:`hitchtrack.paths.validation_path`). The yaw rate is the derivative of the
    simulated heading.
    """
    scenario = Scenario(path=validation_path(), implement=implement)
    result = simulate(scenario, controller, sideslip=SideslipObserver())
    trace = result.trace
    every = np.arange(0, trace.time.size, round(scenario.control_period / scenario.dt))
    yaw = np.gradient(np.unwrap(trace.heading), trace.time)
    return list(zip(trace.rear_x[every].tolist(), trace.rear_y[every].tolist(),
                    trace.heading[every].tolist(), [scenario.speed] * every.size,
                    trace.steering[every].tolist(), trace.time[every].tolist(),
                    yaw[every].tolist()))
