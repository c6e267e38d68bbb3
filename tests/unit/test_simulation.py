"""Simulator checks: timing, start condition, true implement error, determinism, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DISCRETE
from hitchtrack.controllers import (
    BACKSTEPPING_PRESETS,
    Backstepping,
    Predictive,
    PredictiveParams,
)
from hitchtrack.observers import OracleSideslip
from hitchtrack.params import ImplementPoint, SteeringActuatorParams, mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation import PoseSensor, Scenario, simulate
from hitchtrack.types import Command, Observation


class HoldSteering:
    """A controller that always commands the same angle (for open-loop checks)."""

    preview_distance = 0.0

    def __init__(self, steering: float = 0.0) -> None:
        self.steering = steering
        self.calls = 0

    def reset(self) -> None:
        self.calls = 0

    def step(self, observation: Observation) -> Command:
        self.calls += 1
        return Command(steering=self.steering)


@pytest.fixture
def straight() -> Path:
    return Path.from_segments([Straight(30.0, name="L1")])


@pytest.fixture
def circle() -> Path:
    return Path.from_segments([Straight(5.0, name="L1"),
                               Arc(radius=10.0, angle=1.9 * math.pi, name="C1")])


def test_straight_run_takes_length_over_speed(straight):
    scenario = Scenario(path=straight, implement=mount("RR"), speed=2.0, plant="kinematic")
    result = simulate(scenario, HoldSteering())
    assert result.status == "completed"
    # The run ends at the first plant step where the implement reaches the end: 30 m / 2 m/s.
    assert result.trace.time[-1] == pytest.approx(15.0, abs=scenario.dt + 1e-9)
    assert np.max(np.abs(result.trace.implement_error)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", ["FL", "FR", "RL", "RR"])
def test_run_starts_with_the_implement_on_the_path_and_aligned(straight, name):
    implement = mount(name)
    result = simulate(Scenario(path=straight, implement=implement), HoldSteering())
    assert result.trace.implement_error[0] == pytest.approx(0.0, abs=1e-12)
    assert result.trace.implement_s[0] == pytest.approx(0.0, abs=1e-12)
    assert result.trace.heading[0] == pytest.approx(0.0, abs=1e-12)
    # O sits at (−I_s, −I_y) in the path frame: s may be negative (straight extension).
    assert result.control.rear_s[0] == pytest.approx(-implement.forward, abs=1e-12)
    assert result.control.lateral_error[0] == pytest.approx(-implement.left, abs=1e-12)


def test_true_implement_error_is_the_distance_to_the_path(straight):
    # Hold a small left steering: the implement's true error is its signed distance to the line
    # y = 0, i.e. its world y coordinate, and the plant never sees the controller's e_I.
    result = simulate(Scenario(path=straight, implement=mount("FL"), plant="kinematic"),
                      HoldSteering(0.02))
    inside = result.trace.implement_s <= straight.length
    np.testing.assert_allclose(result.trace.implement_error[inside],
                               result.trace.implement_y[inside], atol=1e-9)
    assert result.trace.implement_error[-1] > 0.1


def test_controller_runs_at_its_own_rate(straight):
    controller = HoldSteering()
    scenario = Scenario(path=straight, implement=mount("FL"), dt=0.005, control_period=0.05)
    result = simulate(scenario, controller)
    steps = result.trace.time.size
    assert controller.calls == result.control.time.size
    assert controller.calls == math.ceil(steps / 10) or controller.calls == steps // 10
    np.testing.assert_allclose(np.diff(result.control.time), 0.05, atol=1e-9)


@pytest.mark.parametrize("period", [0.015, 0.1001, 0.033])
def test_controller_period_must_be_a_multiple_of_dt(straight, period):
    with pytest.raises(ValueError, match="integer multiple"):
        Scenario(path=straight, implement=mount("FL"), dt=0.01, control_period=period)


def test_path_sharper_than_the_robot_is_rejected():
    tight = Path.from_segments([Straight(5.0), Arc(radius=2.0, angle=1.0)])
    with pytest.raises(ValueError, match="sharper than the robot can steer"):
        Scenario(path=tight, implement=mount("FL"))


def test_implement_longer_than_the_radius_is_rejected():
    path = Path.from_segments([Straight(5.0), Arc(radius=3.0, angle=1.0)])
    with pytest.raises(ValueError, match="H5"):
        Scenario(path=path, implement=ImplementPoint(3.0, 0.5))


def test_divergence_stops_the_run(straight):
    result = simulate(Scenario(path=straight, implement=mount("FL"), divergence_threshold=1.0),
                      HoldSteering(0.5))
    assert result.status == "diverged"
    assert abs(result.trace.implement_error[-1]) > 1.0


def test_time_limit_stops_the_run(straight):
    result = simulate(Scenario(path=straight, implement=mount("FL"), time_limit=2.0),
                      HoldSteering())
    assert result.status == "timeout"
    assert result.trace.time[-1] <= 2.0 + 1e-9


@pytest.mark.parametrize("controller_type", [Backstepping, Predictive])
def test_reset_makes_runs_identical(circle, controller_type):
    controller = controller_type(implement=mount("RL"))
    scenario = Scenario(path=circle, implement=mount("RL"), sensor=PoseSensor(0.02, 0.0035),
                        seed=7, time_limit=20.0)
    first = simulate(scenario, controller)
    second = simulate(scenario, controller)
    for name, array in first.to_arrays().items():
        if name == "control.step_seconds":
            continue
        np.testing.assert_array_equal(array, second.to_arrays()[name], err_msg=name)


def test_sensor_noise_depends_on_the_seed(circle):
    controller = Backstepping(implement=mount("FL"))
    noisy = dict(path=circle, implement=mount("FL"), sensor=PoseSensor(0.02, 0.0035),
                 time_limit=10.0)
    a = simulate(Scenario(seed=1, **noisy), controller)
    b = simulate(Scenario(seed=2, **noisy), controller)
    assert not np.array_equal(a.control.lateral_error, b.control.lateral_error)
    # The noise is what the controller sees; its spread matches the sensor's.
    quiet = simulate(Scenario(path=circle, implement=mount("FL"), time_limit=10.0), controller)
    n = min(a.control.lateral_error.size, quiet.control.lateral_error.size)
    spread = np.std(a.control.lateral_error[:n] - quiet.control.lateral_error[:n])
    assert 0.005 < spread < 0.05


def test_low_speed_run_is_stable(circle):
    # 0.25 m/s makes the tyre dynamics stiff; the simulator splits the step.
    scenario = Scenario(path=circle, implement=mount("FL"), speed=0.25, time_limit=40.0)
    assert scenario.substeps(scenario.build_plant()) >= 2
    result = simulate(scenario, Backstepping(implement=mount("FL")))
    assert np.all(np.isfinite(result.trace.implement_error))
    assert np.max(np.abs(result.trace.implement_error)) < 0.5


def test_steady_circle_kinematic_converges_to_ackermann_steering(circle):
    # Rear-axle point (I = O): steady state on the circle is δ = atan(L c) with zero error.
    implement = ImplementPoint(0.0, 0.0)
    scenario = Scenario(path=circle, implement=implement, plant="kinematic",
                        actuator=SteeringActuatorParams(time_constant=0.2), time_limit=50.0)
    result = simulate(scenario, Backstepping(implement=implement))
    assert result.control.steering_command[-1] == pytest.approx(math.atan(2.0 * 0.1),
                                                                abs=DISCRETE)
    assert abs(result.trace.implement_error[-1]) < DISCRETE


def test_oracle_sideslip_removes_the_steady_offset_in_a_turn(circle):
    # On the dynamic plant the tyres slip in the arc; without an estimate the controller keeps
    # a steady offset, with the plant's true angles (correct signs) it nearly vanishes.
    implement = mount("RR")
    scenario = Scenario(path=circle, implement=implement, speed=1.5, time_limit=40.0)
    controller = Backstepping(BACKSTEPPING_PRESETS["expe3"], implement=implement)
    blind = simulate(scenario, controller)
    oracle = simulate(scenario, controller, sideslip=OracleSideslip())
    assert oracle.sideslip_source == "oracle"
    late = blind.trace.time > 30.0
    blind_offset = np.median(np.abs(blind.trace.implement_error[late]))
    oracle_offset = np.median(np.abs(oracle.trace.implement_error[oracle.trace.time > 30.0]))
    assert blind_offset > 0.01
    assert oracle_offset < 0.2 * blind_offset


def test_predictive_controller_reads_the_curvature_at_its_horizon(straight):
    path = Path.from_segments([Straight(10.0), Arc(radius=10.0, angle=1.0), Straight(10.0)])
    controller = Predictive(PredictiveParams(horizon_length=2.5), implement=mount("FL"))
    result = simulate(Scenario(path=path, implement=mount("FL")), controller)
    expected = np.asarray(path.curvature_at(result.control.rear_s + 2.5))
    np.testing.assert_allclose(result.control.curvature_ahead, expected, atol=1e-12)


def test_parameter_mappings_reject_unknown_keys():
    from hitchtrack.params import TerrainParams, VehicleParams, from_mapping

    assert from_mapping(VehicleParams, {"wheelbase": 2.5}).wheelbase == 2.5
    with pytest.raises(ValueError, match="unknown VehicleParams key"):
        from_mapping(VehicleParams, {"wheel_base": 2.5})
    with pytest.raises(ValueError, match="cornering_stiffness_front"):
        from_mapping(TerrainParams, {"cornering_stiffness_front": -1.0})


def test_start_offset_and_heading_error_place_the_implement(straight):
    implement = mount("RL")
    scenario = Scenario(path=straight, implement=implement, start_offset=0.7,
                        start_heading_error=0.1)
    result = simulate(scenario, HoldSteering())
    assert result.trace.implement_error[0] == pytest.approx(0.7, abs=1e-12)
    assert result.control.heading_error[0] == pytest.approx(0.1, abs=1e-12)
    with pytest.raises(ValueError, match="start_heading_error"):
        Scenario(path=straight, implement=implement, start_heading_error=2.0)
