"""The robot the controller does not know: the plant's actuator and the model, in both engines.

A dead time shifts the steering response by exactly that time, a dead zone holds the wheel, a
sensor offset separates the measured angle from the wheel's; the scalar and batch engines agree
on a non-nominal plant; a model equal to the plant changes nothing, another model does.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from conftest import DISCRETE, EXACT
from hitchtrack.experiments.running.runs import BATCH_CONTROLLERS, RunSpec, simulate_many
from hitchtrack.params import MOUNTS
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.robots import NOMINAL_ROBOT, Robot
from hitchtrack.simulation import PoseSensor, Scenario, simulate
from hitchtrack.simulation.batch import simulate_batch
from hitchtrack.types import Command, Observation

pytestmark = pytest.mark.slow

STRAIGHT = Path.from_segments([Straight(40.0)])
#: The path of the engine agreement test: line → arc, reversal, arc → line.
CURVES = Path.from_segments([Straight(12.0), Arc(radius=9.0, angle=0.9),
                             Arc(radius=-7.0, angle=0.8), Straight(10.0)])
#: A robot far from the nominal one: 0.13 s dead time, 0.5° dead zone, 0.3° offset, 1.4 s lag.
ODD = Robot(steering_time_constant=1.4, steering_dead_time=0.13,
            steering_deadband=math.radians(0.5), steering_offset=math.radians(0.3))
#: Ticks (0.1 s) before the open-loop command changes.
STEP_TICK = 10


class StepCommand:
    """Commands ``before`` until tick ``at``, ``after`` from then on; logs what it measured."""

    preview_distance = 0.0

    def __init__(self, after: float, *, at: int = STEP_TICK, before: float = 0.0) -> None:
        self.after = after
        self.at = at
        self.before = before
        self.measured: list[float] = []

    def reset(self) -> None:
        self.measured = []

    def step(self, observation: Observation) -> Command:
        self.measured.append(observation.steering)
        tick = len(self.measured) - 1
        return Command(self.after if tick >= self.at else self.before)


def _open_loop(robot: Robot, after: float, *, before: float = 0.0, limit: float = 6.0):
    scenario = Scenario.from_robot(STRAIGHT, MOUNTS["RR"], robot, time_limit=limit)
    controller = StepCommand(after, before=before)
    return simulate(scenario, controller), controller


def test_a_dead_time_shifts_the_steering_response_by_exactly_that_time():
    lagged = Robot(steering_dead_time=0.13)
    prompt, _ = _open_loop(NOMINAL_ROBOT, 0.2)
    late, _ = _open_loop(lagged, 0.2)
    dt = 0.01
    shift = round(0.13 / dt)
    steering = prompt.trace.steering
    delayed = late.trace.steering
    start = round(STEP_TICK * 0.1 / dt)
    # Nothing moves before the command arrives (t_k + T_d lands within rounding of a step) ...
    assert np.all(delayed[:start + shift] == 0.0)
    assert abs(delayed[start + shift]) <= EXACT
    assert steering[start + 1] > 0.0
    # ... and from then on the response is the prompt one, 0.13 s later.
    np.testing.assert_allclose(delayed[shift:], steering[:delayed.size - shift], rtol=0,
                               atol=EXACT)
    assert delayed[-1] > 0.19


def test_a_dead_zone_holds_the_wheel_against_small_steps_and_settles_within_it():
    band = math.radians(0.5)
    robot = Robot(steering_deadband=band)
    small, _ = _open_loop(robot, 0.6 * band)
    assert np.all(small.trace.steering == 0.0)
    small_back, _ = _open_loop(robot, -0.9 * band)
    assert np.all(small_back.trace.steering == 0.0)
    large, _ = _open_loop(robot, math.radians(2.0), limit=20.0)
    # The continuous dead zone: the wheel settles at command − b.
    assert large.trace.steering[-1] == pytest.approx(math.radians(2.0) - band, abs=DISCRETE * 1e-3)


def test_the_measured_angle_is_the_wheel_angle_plus_the_offset():
    offset = math.radians(0.3)
    robot = Robot(steering_offset=offset)
    result, controller = _open_loop(robot, 0.1, limit=10.0)
    measured = np.asarray(controller.measured)
    wheel = result.trace.steering[::10][:measured.size]
    np.testing.assert_allclose(measured - wheel, offset, rtol=0, atol=EXACT)
    # The actuator closes its loop on the measured angle: the wheel settles offset short.
    assert wheel[-1] == pytest.approx(0.1 - offset, abs=1e-3)
    assert measured[-1] == pytest.approx(0.1, abs=1e-3)


def test_a_zero_command_at_rest_with_an_offset_keeps_the_wheel_still():
    offset = math.radians(0.3)
    result, _ = _open_loop(Robot(steering_offset=offset, steering_dead_time=0.2), offset,
                           before=offset)
    assert np.all(result.trace.steering == 0.0)


@pytest.mark.parametrize("sideslip", ["none", "observer"])
def test_both_engines_agree_on_a_non_nominal_plant(sideslip):
    specs = [RunSpec(CURVES, "odd", name, MOUNTS["RL"], speed=1.5, sideslip=sideslip,
                     robot=ODD, seed=index)
             for index, name in enumerate(BATCH_CONTROLLERS)]
    scalar = simulate_many(specs, engine="scalar")
    batch = simulate_many(specs, engine="batch")
    for spec, one, other in zip(specs, scalar, batch):
        assert one.status == other.status == "completed", spec.controller
        assert one.samples == other.samples
        for name in ("median", "iqr", "rmse", "max"):
            assert abs(getattr(one, name) - getattr(other, name)) <= EXACT, (spec.controller,
                                                                             name)
        np.testing.assert_allclose(other.transition_max, one.transition_max, rtol=0,
                                   atol=EXACT)


def test_the_batch_trace_of_a_non_nominal_plant_is_the_scalar_one():
    from hitchtrack.controllers.registry import make_controller

    spec = RunSpec(CURVES, "odd", "predictive", MOUNTS["RL"], speed=1.5, robot=ODD)
    scenario = spec.scenario()
    controller = make_controller("predictive", spec.implement, vehicle=scenario.model_vehicle,
                                 params=spec.params, path=CURVES)
    scalar = simulate(scenario, controller)
    batch = simulate_batch([scenario], [spec.params], ["none"], trace_every=1)[0]
    assert batch.trace is not None
    np.testing.assert_allclose(batch.trace["steering"], scalar.trace.steering, rtol=0,
                               atol=EXACT)
    np.testing.assert_allclose(batch.trace["implement_error"], scalar.trace.implement_error,
                               rtol=0, atol=EXACT)


def test_a_model_equal_to_the_plant_changes_nothing_and_another_model_does():
    base = dict(path=CURVES, path_name="model", controller="preview", implement=MOUNTS["RL"],
                speed=1.5, sideslip="observer")
    today = simulate_many([RunSpec(**base)], engine="scalar")[0]
    nominal = simulate_many([RunSpec(**base, robot=NOMINAL_ROBOT, model=NOMINAL_ROBOT)],
                            engine="scalar")[0]
    assert dataclasses.astuple(today) == dataclasses.astuple(nominal)
    # Scenario.model = None means the plant's parameters: the same as giving them again.
    scenario = Scenario.from_robot(CURVES, MOUNTS["RL"], ODD, speed=1.5)
    same = dataclasses.replace(scenario, model=ODD)
    params = RunSpec(**base, model=ODD).params
    assert params.actuator_time_constant == ODD.steering_time_constant
    runs = simulate_batch([scenario, same], [params, params], ["observer", "observer"])
    assert np.array_equal(runs[0].implement_error, runs[1].implement_error)
    # A model that is not the plant: another controller, another run, on both engines.
    wrong = Robot(wheelbase=2.3, steering_time_constant=0.5)
    for engine in ("scalar", "batch"):
        right, believed = simulate_many([RunSpec(**base, robot=ODD, model=ODD),
                                         RunSpec(**base, robot=ODD, model=wrong)],
                                        engine=engine)
        assert right.status == believed.status == "completed"
        assert abs(right.rmse - believed.rmse) > 1e-4, engine


def test_the_spec_key_names_the_robots_only_when_they_are_not_nominal():
    base = RunSpec(CURVES, "key", "backstepping", MOUNTS["RL"])
    assert RunSpec(CURVES, "key", "backstepping", MOUNTS["RL"], robot=NOMINAL_ROBOT).key() \
        == base.key()
    assert RunSpec(CURVES, "key", "backstepping", MOUNTS["RL"], robot=ODD).key() != base.key()
    assert RunSpec(CURVES, "key", "backstepping", MOUNTS["RL"], model=ODD).key() != base.key()
    with pytest.raises(TypeError, match="Robot"):
        RunSpec(CURVES, "key", "backstepping", MOUNTS["RL"], model="nominal")


def test_simulate_with_a_robot_file_logs_a_drive_that_identify_gives_back(tmp_path, capsys):
    from hitchtrack.cli import main
    from hitchtrack.experiments.analyses.identify import identify
    from hitchtrack.io.drive_log import read_drive_log
    from hitchtrack.robots import save_robot

    robot_file = tmp_path / "plant.json"
    save_robot(robot_file, ODD)
    log_file = tmp_path / "drive.csv"
    assert main(["simulate", "--controller", "predictive", "--mount", "RR", "--robot",
                 str(robot_file), "--gnss-noise", "0.02", "0.0035", "--log", str(log_file),
                 "--quiet"]) == 0
    assert "completed" in capsys.readouterr().out
    log = read_drive_log(log_file)
    # One row per control tick; the measured angle carries the plant's sensor offset.
    assert np.allclose(np.diff(log.time), 0.1, rtol=0, atol=EXACT)
    assert log.steering[0] == pytest.approx(ODD.steering_offset, abs=EXACT)
    found = identify(log).robot
    assert found.steering_time_constant == pytest.approx(ODD.steering_time_constant, abs=1e-6)
    assert found.steering_dead_time == pytest.approx(ODD.steering_dead_time, abs=1e-6)
    assert found.steering_deadband == pytest.approx(ODD.steering_deadband, abs=1e-6)
    assert found.steering_offset == pytest.approx(ODD.steering_offset, abs=2e-4)


def test_the_drive_log_pose_is_the_noisy_pose_the_controller_observed():
    scenario = Scenario(path=CURVES, implement=MOUNTS["RL"], speed=1.5,
                        sensor=PoseSensor(0.02, 0.0035), seed=3)
    from hitchtrack.controllers.registry import make_controller

    result = simulate(scenario, make_controller("backstepping", MOUNTS["RL"]))
    log = result.drive_log(CURVES)
    truth = result.trace
    ticks = np.searchsorted(truth.time, log.time)
    noise = np.hypot(log.x - truth.rear_x[ticks], log.y - truth.rear_y[ticks])
    # GNSS noise of 2 cm per axis: the logged pose is off the true one by about that.
    assert 0.01 < float(np.sqrt(np.mean(noise ** 2))) < 0.05
    assert np.array_equal(log.steering_command, result.control.steering_command)


def test_behind_the_tracker_the_plant_is_measured_through_its_sensor_and_the_model_steers():
    from hitchtrack.experiments.studies.faults import run_tracked_case
    from hitchtrack.simulation import robot_options

    runs = {}
    # The predictive law and the observer take the model's wheelbase (not its actuator).
    for label, model in (("plant", None), ("longer", Robot(wheelbase=2.3))):
        _, run = run_tracked_case(CURVES, "predictive", MOUNTS["RL"], [], speed=1.5,
                                  scenario_options=robot_options(ODD, model))
        assert run.result.status == "completed"
        runs[label] = run.result
        measured = run.result.control.steering
        wheel = run.result.trace.steering[::10][:measured.size]
        np.testing.assert_allclose(measured - wheel, ODD.steering_offset, rtol=0, atol=EXACT)
    assert not np.array_equal(runs["plant"].control.steering_command,
                              runs["longer"].control.steering_command)
