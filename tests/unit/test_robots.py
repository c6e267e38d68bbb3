"""Robot descriptions, robot files, the population sampler and the extended steering actuator."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.models.actuator import (
    actuator_rate_kernel,
    actuator_response,
    steering_rate_kernel,
)
from hitchtrack.params import FIRST_ORDER_1S, WET_SOIL, SteeringActuatorParams
from hitchtrack.robots import (
    DEFAULT_RANGES,
    NOMINAL_ROBOT,
    SENSITIVITY_FACTORS,
    Robot,
    RobotRanges,
    load_robot,
    one_factor_robots,
    robot_from_mapping,
    robot_to_mapping,
    sample_robots,
    save_robot,
)

#: Agreement of two integrations of the same actuator on the same segments [rad].
SAME_INTEGRATION = 1e-12
#: RK4 with 5 ms steps against the closed-form first-order response [rad].
RK4_ON_LAG = 1e-9

TIMES = np.arange(0.0, 12.0, 0.05)
STEP = np.where(TIMES >= 1.0, 0.2, 0.0)


def test_the_nominal_robot_is_the_papers_simulated_robot():
    assert NOMINAL_ROBOT.actuator == FIRST_ORDER_1S
    assert NOMINAL_ROBOT.terrain(WET_SOIL) == WET_SOIL
    vehicle = NOMINAL_ROBOT.vehicle
    assert (vehicle.wheelbase, vehicle.cog_to_rear, vehicle.mass) == (2.0, 0.9, 800.0)


def test_robot_files_round_trip_in_json_and_toml(tmp_path):
    robot = Robot(steering_time_constant=1.4, steering_dead_time=0.12, steering_deadband=0.004,
                  steering_offset=-0.003, steering_max_rate=0.3, wheelbase=2.05,
                  cornering_stiffness_front=9000.0)
    written = save_robot(tmp_path / "robot.json", robot, extra={"uncertainty": {"mass": 1.0}})
    assert load_robot(written) == robot
    toml = tmp_path / "robot.toml"
    toml.write_text("steering_dead_time = 0.2\nsteering_max_rate = inf\nwheelbase = 1.9\n")
    assert load_robot(toml) == Robot(steering_dead_time=0.2, wheelbase=1.9)


def test_missing_keys_take_the_nominal_values_and_unknown_keys_are_errors(tmp_path):
    assert robot_from_mapping({}) == NOMINAL_ROBOT
    assert robot_from_mapping({"mass": 900}).mass == 900.0
    with pytest.raises(ValueError, match=r"unknown robot key\(s\) \['wheel_base'\]"):
        robot_from_mapping({"wheel_base": 2.0})
    with pytest.raises(ValueError, match="must be a number"):
        robot_from_mapping({"mass": "heavy"})
    with pytest.raises(ValueError, match=r"dead_time must be <= 0\.5"):
        robot_from_mapping({"steering_dead_time": 0.7})
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match=r"bad\.json: not a robot file"):
        load_robot(bad)


def test_the_sampler_is_reproducible_prefix_stable_and_within_its_ranges():
    robots = sample_robots(50, seed=7)
    assert robots == sample_robots(50, seed=7)
    assert robots[:10] == sample_robots(10, seed=7)
    assert robots != sample_robots(50, seed=8)
    ranges = DEFAULT_RANGES
    for robot in robots:
        assert ranges.steering_time_constant[0] <= robot.steering_time_constant \
            <= ranges.steering_time_constant[1]
        assert 0.0 <= robot.steering_dead_time <= ranges.steering_dead_time[1]
        assert 0.0 <= robot.steering_deadband <= math.radians(1.0)
        assert abs(robot.steering_offset) <= math.radians(0.5)
        assert abs(robot.wheelbase / NOMINAL_ROBOT.wheelbase - 1.0) <= 0.02
        assert abs(robot.mass / NOMINAL_ROBOT.mass - 1.0) <= 0.3
        for stiffness in (robot.cornering_stiffness_front, robot.cornering_stiffness_rear):
            assert 0.5 * 7500.0 <= stiffness <= 2.0 * 7500.0
    with pytest.raises(ValueError, match="count must be an int >= 1"):
        sample_robots(0, seed=1)
    with pytest.raises(ValueError, match="low <= high"):
        RobotRanges(mass=(0.3, -0.3))


#: The robot-file keys each sensitivity factor moves.
_FACTOR_KEYS = {factor: {factor} for factor in SENSITIVITY_FACTORS}
_FACTOR_KEYS["cornering_stiffness"] = {"cornering_stiffness_front", "cornering_stiffness_rear"}


@pytest.mark.parametrize("factor", SENSITIVITY_FACTORS)
def test_a_sensitivity_curve_varies_exactly_one_factor_across_its_range(factor):
    curve = one_factor_robots(factor, 5, ground=WET_SOIL)
    nominal = robot_to_mapping(NOMINAL_ROBOT)
    low, high = getattr(DEFAULT_RANGES, factor)
    values = [value for value, _ in curve]
    assert values[0] == pytest.approx(low) and values[-1] == pytest.approx(high)
    assert np.all(np.diff(values) > 0.0)
    moved = []
    for value, robot in curve:
        mapping = robot_to_mapping(robot)
        changed = {key for key in mapping if mapping[key] != nominal[key]}
        assert changed <= _FACTOR_KEYS[factor]
        moved.append(bool(changed))
        if factor == "wheelbase":
            assert robot.wheelbase == pytest.approx(NOMINAL_ROBOT.wheelbase * (1 + value))
        elif factor == "cornering_stiffness":
            assert robot.cornering_stiffness_front == pytest.approx(
                WET_SOIL.cornering_stiffness_front * value)
            assert robot.cornering_stiffness_rear == pytest.approx(
                WET_SOIL.cornering_stiffness_rear * value)
        else:
            assert getattr(robot, factor) == value
    # Every value but one that happens to be nominal moves the factor.
    assert sum(moved) >= len(curve) - 1
    with pytest.raises(ValueError, match="unknown factor"):
        one_factor_robots("mass_ratio", 3)
    with pytest.raises(ValueError, match="count"):
        one_factor_robots(factor, 1)


@settings(max_examples=200, deadline=None)
@given(steering=st.floats(-0.7, 0.7), command=st.floats(-1.0, 1.0),
       tau=st.floats(0.05, 5.0), rate=st.floats(0.01, 5.0))
def test_without_dead_zone_and_offset_the_actuator_is_the_papers_lag(steering, command, tau,
                                                                     rate):
    assert actuator_rate_kernel(steering, command, 0.73, tau, rate, 0.0, 0.0) == \
        steering_rate_kernel(steering, command, 0.73, tau, rate)
    target = max(-0.73, min(0.73, command))
    assert steering_rate_kernel(steering, command, 0.73, tau, rate) == \
        max(-rate, min(rate, (target - steering) / tau))


def test_the_response_of_the_lag_is_the_exponential():
    measured = actuator_response(TIMES, STEP, FIRST_ORDER_1S, initial=0.0)
    after = TIMES > 1.0
    np.testing.assert_allclose(measured[after], 0.2 * (1.0 - np.exp(-(TIMES[after] - 1.0))),
                               atol=RK4_ON_LAG)


def test_a_dead_time_shifts_the_response_by_exactly_that_time():
    plain = actuator_response(TIMES, STEP, FIRST_ORDER_1S, initial=0.0)
    for shift in (1, 3, 7):  # dead times that are whole numbers of samples
        delayed = actuator_response(
            TIMES, STEP, dataclasses.replace(FIRST_ORDER_1S, dead_time=0.05 * shift),
            initial=0.0)
        np.testing.assert_allclose(delayed[shift:], plain[:-shift], atol=SAME_INTEGRATION)
    # A dead time between samples: the response starts at 1 s + 0.137 s exactly.
    odd = actuator_response(TIMES, STEP, dataclasses.replace(FIRST_ORDER_1S, dead_time=0.137),
                            initial=0.0)
    later = TIMES > 1.137
    np.testing.assert_allclose(odd[later], 0.2 * (1.0 - np.exp(-(TIMES[later] - 1.137))),
                               atol=RK4_ON_LAG)
    assert np.all(odd[TIMES <= 1.137] == 0.0)


def test_a_dead_zone_holds_the_wheel_and_an_offset_moves_where_it_settles():
    band = SteeringActuatorParams(deadband=0.05)
    small = np.where(TIMES >= 1.0, 0.04, 0.0)  # inside the dead zone: nothing moves
    assert np.all(actuator_response(TIMES, small, band, initial=0.0) == 0.0)
    settled = actuator_response(TIMES, STEP, band, initial=0.0)[-1]
    assert settled == pytest.approx(0.2 - 0.05, abs=1e-4)
    offset = SteeringActuatorParams(sensor_offset=0.01)
    measured = actuator_response(TIMES, STEP, offset, initial=0.01)
    # The loop closes on the measured angle: it reaches the command, the wheel is 0.01 short.
    assert measured[-1] == pytest.approx(0.2, abs=1e-4)


def test_a_rate_limit_caps_the_slope():
    limited = actuator_response(TIMES, STEP, SteeringActuatorParams(max_rate=0.05), initial=0.0)
    assert np.max(np.diff(limited) / 0.05) <= 0.05 + 1e-12
    assert limited[TIMES.searchsorted(2.0)] == pytest.approx(0.05, abs=1e-9)


def test_actuator_response_rejects_bad_input():
    with pytest.raises(ValueError, match="same length"):
        actuator_response(TIMES, STEP[:-1], FIRST_ORDER_1S, initial=0.0)
    with pytest.raises(ValueError, match="increase strictly"):
        actuator_response(TIMES[::-1], STEP, FIRST_ORDER_1S, initial=0.0)


def test_robot_to_mapping_is_json():
    assert json.loads(json.dumps(robot_to_mapping(NOMINAL_ROBOT)))["steering_max_rate"] is None


def test_a_controller_built_for_a_model_takes_its_geometry_and_lag():
    from hitchtrack.controllers.registry import make_controller, make_controller_for
    from hitchtrack.params import mount
    from hitchtrack.paths import validation_path

    model = Robot(steering_time_constant=1.6, wheelbase=2.1)
    path = validation_path()
    preview = make_controller_for("preview", mount("RR"), model, path=path)
    assert preview.params.actuator_time_constant == 1.6
    assert preview.vehicle.wheelbase == 2.1
    nominal = make_controller_for("predictive", mount("FL"), NOMINAL_ROBOT)
    assert nominal.params == make_controller("predictive", mount("FL")).params


def test_drive_takes_a_model_and_robot_sim_a_robot(tmp_path):
    from hitchtrack.cli_options import build_parser

    parser = build_parser()
    drive = parser.parse_args(["drive", "--gnss", "udp://127.0.0.1:1", "--steer",
                               "aog-udp://127.0.0.1:2", "--mount", "RR", "--controller",
                               "preview", "--model", "model.json"])
    assert drive.model == "model.json"
    sim = parser.parse_args(["robot-sim", "--gnss", "udp://127.0.0.1:1", "--steer",
                             "aog-udp://127.0.0.1:2", "--robot", "plant.toml"])
    assert sim.robot == "plant.toml"
