"""The adapting preview controller on a robot whose steering is slower and delayed.

The plant's steering lag is 1.6 s with 0.2 s of dead time; the controller is built with the
nominal model (1 s, no dead time). Adapting, it learns both from the commands it sends and the
angles it measures, and its worst transition falls to a fraction of the fixed-model one's.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.controllers import PreviewParams
from hitchtrack.controllers.registry import make_controller
from hitchtrack.experiments.analyses.metrics import transition_maxima
from hitchtrack.experiments.running.runs import RunSpec, simulate_many
from hitchtrack.observers import make_sideslip
from hitchtrack.params import MOUNTS
from hitchtrack.paths import Arc, Path, Straight, validation_path
from hitchtrack.robots import NOMINAL_ROBOT, Robot
from hitchtrack.runtime import Tracker
from hitchtrack.simulation import Scenario, simulate

pytestmark = pytest.mark.slow

#: The slow, delayed robot of the issue's worst single case.
SLOW = Robot(steering_time_constant=1.6, steering_dead_time=0.2)
#: The adapting controller's worst transition, as a share of the fixed-model one's (measured
#: 0.09–0.14 on the four mounts with the observer and RTK noise).
IMPROVEMENT = 0.4
#: The estimates at the path's end: τ within 5 %, T_d within 20 ms (measured 0.3 %, 1 ms).
LAG_TOLERANCE = 0.05
DEAD_TIME_TOLERANCE = 0.02
#: A short path with every kind of transition (the engine-agreement path).
CURVES = Path.from_segments([Straight(12.0), Arc(radius=9.0, angle=0.9),
                             Arc(radius=-7.0, angle=0.8), Straight(10.0)])


def _worst_peak(result, path) -> float:
    trace = result.trace
    inside = (trace.implement_s >= 0.0) & (trace.implement_s <= path.length)
    return max(transition_maxima(trace.implement_s[inside], trace.implement_error[inside],
                                 path.transitions))


@pytest.mark.parametrize("mount", ["FL", "RR"])
def test_adapting_to_a_slow_delayed_steering_cuts_the_worst_transition(mount):
    path = validation_path()
    implement = MOUNTS[mount]
    scenario = Scenario.from_robot(path, implement, SLOW, model=NOMINAL_ROBOT)
    peaks = {}
    for name in ("preview", "preview-adaptive"):
        controller = make_controller(name, implement, vehicle=scenario.model_vehicle,
                                     path=path)
        result = simulate(scenario, controller,
                          sideslip=make_sideslip("observer", vehicle=scenario.model_vehicle))
        assert result.completed, name
        assert np.isfinite(result.control.steering_command).all()
        peaks[name] = _worst_peak(result, path)
    assert peaks["preview-adaptive"] <= IMPROVEMENT * peaks["preview"], peaks
    # The estimates it drove with at the end, and the ones the fixed-model run kept.
    assert controller.lag_estimate == pytest.approx(1.6, rel=LAG_TOLERANCE)
    assert controller.dead_time_estimate == pytest.approx(0.2, abs=DEAD_TIME_TOLERANCE)


def test_without_adaptation_the_estimates_reported_are_the_model_values():
    path = CURVES
    implement = MOUNTS["RL"]
    scenario = Scenario.from_robot(path, implement, SLOW, model=NOMINAL_ROBOT, speed=1.5)
    controller = make_controller("preview", implement, path=path)
    simulate(scenario, controller, sideslip=make_sideslip("observer"))
    assert (controller.lag_estimate, controller.dead_time_estimate) == (1.0, 0.0)


@pytest.mark.parametrize("sideslip", ["none", "observer"])
def test_the_adapting_controller_agrees_on_both_engines(sideslip):
    odd = Robot(steering_time_constant=1.4, steering_dead_time=0.13,
                steering_deadband=np.radians(0.5), steering_offset=np.radians(0.3),
                wheelbase=2.04)
    specs = [RunSpec(CURVES, "odd", "preview-adaptive", MOUNTS[name], speed=1.5,
                     sideslip=sideslip, robot=odd, gnss_noise=(0.02, 0.0035), seed=index)
             for index, name in enumerate(MOUNTS)]
    scalar = simulate_many(specs, engine="scalar")
    batch = simulate_many(specs, engine="batch")
    for spec, one, other in zip(specs, scalar, batch):
        assert other.engine == "batch"
        assert one.status == other.status == "completed", spec.implement.name
        assert one.samples == other.samples
        for name in ("median", "iqr", "rmse", "max"):
            assert abs(getattr(one, name) - getattr(other, name)) <= EXACT, name
        np.testing.assert_allclose(other.transition_max, one.transition_max, rtol=0,
                                   atol=EXACT)


def test_adaptation_off_is_the_plain_preview_controller():
    # The estimator's settings unused: the same numbers as the default parameters, to the bit.
    base = dict(path=CURVES, path_name="off", controller="preview", implement=MOUNTS["FR"],
                speed=1.5, sideslip="observer", robot=SLOW, gnss_noise=(0.02, 0.0035))
    off = dataclasses.replace(PreviewParams(), adaptation=False, adaptation_memory=5.0,
                              adaptation_excitation=0.01, min_time_constant=0.5,
                              max_time_constant=3.0, max_dead_time=0.3, steering_max_rate=0.3,
                              compensate_deadband=True)
    for engine in ("scalar", "batch"):
        plain, same = simulate_many([RunSpec(**base), RunSpec(**base, params=off)],
                                    engine=engine)
        assert dataclasses.astuple(plain) == dataclasses.astuple(same)


def test_the_tracker_reports_the_estimates():
    path = CURVES
    implement = MOUNTS["RR"]
    controller = make_controller("preview-adaptive", implement, path=path)
    tracker = Tracker(path, controller)
    command = tracker.step(x=-2.0, y=0.0, heading=0.0, speed=1.0, steering=0.0, t=0.0)
    assert command.law_info["lag_estimate"] == pytest.approx(1.0, abs=EXACT)
    assert command.law_info["dead_time_estimate"] == pytest.approx(0.0, abs=EXACT)
    assert command.law_info["implement_error"] == pytest.approx(command.implement_error,
                                                                abs=1e-9)
