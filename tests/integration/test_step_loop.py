"""One environment step for every engine: its clock, its plants, its sensors.

The step (``hitchtrack.simulation.step``) is what the scalar simulator, the batch engine and the
tracked and wired runs drive; these tests check it directly and through both engines.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.controllers.kernel import STEERING
from hitchtrack.controllers.registry import make_controller, paper_params
from hitchtrack.experiments.analyses.effort import effort_statistics
from hitchtrack.experiments.running.runs import EFFORT_FIELDS, RunSpec, simulate_many
from hitchtrack.models.plants import FRAMED_SUFFIX, PLANTS, plant_kernel
from hitchtrack.models.side_shift import SIDE_SHIFTS
from hitchtrack.observers import make_sideslip
from hitchtrack.params import ImplementPoint, SteeringActuatorParams
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation import PlantRun, PoseSensor, Scenario, simulate
from hitchtrack.simulation.batch import simulate_batch
from hitchtrack.simulation.step import compiled_loop, prepare_run

pytestmark = pytest.mark.slow

PATH = Path.from_segments([Straight(8.0), Arc(radius=7.0, angle=0.8), Straight(6.0)])
IMPLEMENT = ImplementPoint(-1.0, 0.4)


def _scenario(**changes) -> Scenario:
    return Scenario(path=PATH, implement=IMPLEMENT, speed=1.2, **changes)


def test_one_step_advances_one_control_period_and_holds_the_command():
    scenario = _scenario(plant="kinematic")
    run = PlantRun(scenario)
    run.reset()
    steps = 0
    while run.running and steps < 30:
        run.step(0.1)
        steps += 1
        assert run.t == pytest.approx(steps * scenario.control_period, abs=EXACT)
    # Held at 0.1 rad through a 1 s first-order lag from the start angle (0 on the line):
    # δ(t) = 0.1 (1 − e^(−t/τ)) while O is on the first straight.
    trace = run.finish()
    tau = scenario.actuator.time_constant
    expected = 0.1 * (1.0 - np.exp(-trace.time / tau))
    assert np.abs(trace.steering - expected).max() < 1e-8


def test_warming_compiles_the_loop_and_leaves_the_run_as_it_was():
    scenario = _scenario()
    warmed, plain = PlantRun(scenario), PlantRun(scenario)
    warmed.warm()
    reset, step = compiled_loop(warmed.kernel.name)
    assert reset.signatures and step.signatures   # compiled (or loaded) by warm()
    assert warmed.t == 0.0 and warmed.running
    first = (warmed.reset(), plain.reset())
    assert first[0] == first[1]
    for _ in range(20):
        assert warmed.step(0.05) == plain.step(0.05)


def test_kinematic_plant_runs_on_both_engines_identically():
    scenario = _scenario(plant="kinematic", sensor=PoseSensor(0.01, 0.002), seed=4)
    params = paper_params("predictive", "simulation")
    controller = make_controller("predictive", IMPLEMENT, params=params)
    scalar = simulate(scenario, controller, sideslip=make_sideslip("observer"))
    batch = simulate_batch([scenario], [controller.params], ["observer"])[0]
    s = scalar.trace.implement_s
    inside = (s >= 0.0) & (s <= PATH.length)
    assert scalar.status == batch.status == "completed"
    np.testing.assert_array_equal(batch.implement_error, scalar.trace.implement_error[inside])


def test_every_plant_kernel_has_a_row_starting_with_speed():
    for name, entry in PLANTS.items():
        frame = SIDE_SHIFTS["default"] if entry.framed else None
        scenario = _scenario(plant=name.removesuffix(FRAMED_SUFFIX), side_shift=frame)
        plant = scenario.build_plant()
        assert plant_kernel(plant, entry.framed) is entry
        assert PLANTS[scenario.plant_kernel_name] is entry
        _, arrays = prepare_run(scenario, preview=0.0)
        assert arrays.plant.shape == (len(entry.row_fields),)
        assert arrays.x.shape == (entry.state_size,)
        assert arrays.plant[0] == scenario.speed


def test_steering_sensor_noise_is_its_own_stream():
    """The steering noise changes the measured angle by its own draws, not the pose's."""
    quiet = _scenario(sensor=PoseSensor(0.02, 0.0035), seed=7)
    noisy = _scenario(sensor=PoseSensor(0.02, 0.0035, steering_noise=0.002), seed=7)
    first, second = PlantRun(quiet), PlantRun(noisy)
    a, b = first.reset(), second.reset()
    differences = []
    for _ in range(40):
        assert a[:STEERING] == b[:STEERING]        # the pose's draws are the same
        assert a[STEERING + 1:] == b[STEERING + 1:]
        differences.append(b[STEERING] - a[STEERING])
        a, b = first.step(0.05), second.step(0.05)
    draws = np.random.default_rng([7, 2]).standard_normal(40)
    np.testing.assert_allclose(differences, 0.002 * draws, rtol=0, atol=1e-15)


def test_dead_time_holds_the_start_angle_until_the_first_command_arrives():
    actuator = SteeringActuatorParams(dead_time=0.25)
    scenario = _scenario(plant="kinematic", actuator=actuator)
    run = PlantRun(scenario)
    run.reset()
    for _ in range(10):
        run.step(0.2)
    trace = run.finish()
    before = trace.time <= 0.25 + EXACT
    assert np.abs(trace.steering[before]).max() == 0.0
    after = trace.time > 0.25
    expected = 0.2 * (1.0 - np.exp(-(trace.time[after] - 0.25) / actuator.time_constant))
    assert np.abs(trace.steering[after] - expected).max() < 1e-8
    assert math.isfinite(trace.implement_error[-1])


def test_tick_truth_is_the_plant_trace_at_the_ticks():
    """wheel_angle and centre_error of the control trace are the truth at every tick."""
    scenario = _scenario(sensor=PoseSensor(0.02, 0.0035), seed=2)
    controller = make_controller("predictive", IMPLEMENT,
                                 params=paper_params("predictive", "simulation"))
    result = simulate(scenario, controller, sideslip=make_sideslip("observer"))
    control, trace = result.control, result.trace
    at_ticks = np.searchsorted(trace.time, control.time)
    np.testing.assert_array_equal(trace.time[at_ticks], control.time)
    np.testing.assert_array_equal(control.wheel_angle, trace.steering[at_ticks])
    rear = np.column_stack([trace.rear_x[at_ticks], trace.rear_y[at_ticks]])
    distances = np.array([PATH.project(tuple(point)).d for point in rear])
    np.testing.assert_allclose(control.centre_error, distances, rtol=0, atol=EXACT)


def test_outcomes_carry_the_effort_of_the_true_wheel_angle():
    spec = RunSpec(PATH, "step", "preview", IMPLEMENT, speed=1.2, sideslip="observer",
                   gnss_noise=(0.02, 0.0035), seed=1)
    scalar = simulate_many([spec], engine="scalar")[0]
    batch = simulate_many([spec], engine="batch")[0]
    result = simulate(spec.scenario(), make_controller("preview", IMPLEMENT, path=PATH),
                      sideslip=make_sideslip("observer"))
    expected = effort_statistics(result.control.time, result.control.wheel_angle,
                                 centre_error=result.control.centre_error)
    for name in EFFORT_FIELDS:
        assert getattr(scalar, name) == getattr(batch, name) == getattr(expected, name)
    assert 0.0 < scalar.steering_rate_rms <= scalar.steering_rate_max
