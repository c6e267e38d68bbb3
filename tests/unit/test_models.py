"""Plant models against closed-form cases: straight driving, steady cornering, actuator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DISCRETE, EXACT
from hitchtrack.models import DynamicBicycle, KinematicBicycle, steering_rate
from hitchtrack.models.dynamic import GRAVITY
from hitchtrack.models.soil import draft_multipliers
from hitchtrack.params import (
    ALPO,
    ImplementPoint,
    SteeringActuatorParams,
    TerrainParams,
    ToolParams,
    VehicleParams,
)
from hitchtrack.simulation import rk4_step


def _run(plant, x, command, duration, dt=0.01):
    steps = round(duration / dt)
    for k in range(steps):
        x = rk4_step(plant.derivative, k * dt, x, command, dt)
    return x


@pytest.mark.parametrize("plant_type", [DynamicBicycle, KinematicBicycle])
def test_straight_line_distance(plant_type):
    # 2 m/s for 10 s with straight wheels is 20 m, heading unchanged.
    plant = plant_type(speed=2.0)
    x = plant.initial_state(1.0, -3.0, 0.3)
    x = _run(plant, x, 0.0, 10.0)
    rear_x, rear_y, heading = plant.rear_axle_pose(x)
    assert math.hypot(rear_x - 1.0, rear_y + 3.0) == pytest.approx(20.0, abs=EXACT * 1e3)
    assert math.atan2(rear_y + 3.0, rear_x - 1.0) == pytest.approx(0.3, abs=EXACT)
    assert heading == pytest.approx(0.3, abs=EXACT)


def test_steady_cornering_matches_the_understeer_gradient():
    # Linear single track in steady state: r = v δ / (L + K v²), K = (m/L)(l_r/C_f − l_f/C_r).
    vehicle = VehicleParams(wheelbase=2.0, cog_to_rear=0.9, mass=800.0, yaw_inertia=650.0)
    terrain = TerrainParams(cornering_stiffness_front=6000.0, cornering_stiffness_rear=9000.0)
    speed, delta = 2.0, 0.01
    plant = DynamicBicycle(speed=speed, vehicle=vehicle, terrain=terrain,
                           actuator=SteeringActuatorParams(time_constant=0.05))
    x = plant.initial_state(0.0, 0.0, 0.0, steering=delta)
    x = _run(plant, x, delta, 20.0)
    gradient = (vehicle.mass / vehicle.wheelbase) * (
        vehicle.cog_to_rear / terrain.cornering_stiffness_front
        - vehicle.cog_to_front / terrain.cornering_stiffness_rear
    )
    expected = speed * delta / (vehicle.wheelbase + gradient * speed**2)
    # Small-angle model: relative error O(δ²) plus O(δ) from cos δ.
    assert plant.yaw_rate(x) == pytest.approx(expected, rel=2e-3)
    # Understeer: the path is wider than the kinematic radius L/δ.
    assert speed / plant.yaw_rate(x) > vehicle.wheelbase / math.tan(delta)


def test_left_turn_sideslip_signs_follow_the_conventions():
    # In a steady left turn the rear axle's velocity points outwards (right of its wheel plane):
    # β_R < 0; the front tyre carries a left force, so α_f > 0 and β_F = −α_f < 0.
    plant = DynamicBicycle(speed=2.0)
    x = plant.initial_state(0.0, 0.0, 0.0, steering=0.2)
    x = _run(plant, x, 0.2, 20.0)
    beta_rear, beta_front = plant.sideslip(x)
    assert beta_rear < 0.0
    assert beta_front < 0.0
    # Lenain's extended kinematic yaw rate with these angles equals the plant's (§0 of theory).
    kinematic_speed = math.hypot(plant.speed, x[3] - ALPO.cog_to_rear * x[4])
    yaw_rate = kinematic_speed * math.cos(beta_rear) * (
        math.tan(0.2 + beta_front) - math.tan(beta_rear)) / ALPO.wheelbase
    assert yaw_rate == pytest.approx(plant.yaw_rate(x), rel=1e-9)


def test_kinematic_circle_without_slip():
    # Constant steering: O moves on a circle of radius L / tan δ.
    plant = KinematicBicycle(speed=1.0)
    delta = 0.2
    radius = ALPO.wheelbase / math.tan(delta)
    x = plant.initial_state(0.0, 0.0, 0.0, steering=delta)
    duration = 0.5 * math.pi * radius  # a quarter turn at 1 m/s
    x = _run(plant, x, delta, duration, dt=0.001)
    rear_x, rear_y, heading = plant.rear_axle_pose(x)
    assert heading == pytest.approx(math.pi / 2, abs=DISCRETE)
    assert rear_x == pytest.approx(radius, abs=DISCRETE)
    assert rear_y == pytest.approx(radius, abs=DISCRETE)


def test_kinematic_plant_drifts_with_imposed_rear_sideslip():
    plant = KinematicBicycle(speed=1.0, sideslip_rear=0.05)
    x = plant.initial_state(0.0, 0.0, 0.0)
    # Straight wheels with β_R: the yaw rate is −v cos β_R tan β_R / L; steer tan δ = tan β_R
    # (β_F = 0) to hold the heading while O drifts along ψ + β_R.
    delta = math.atan(math.tan(0.05))
    x = plant.initial_state(0.0, 0.0, 0.0, steering=delta)
    x = _run(plant, x, delta, 10.0)
    rear_x, rear_y, heading = plant.rear_axle_pose(x)
    assert heading == pytest.approx(0.0, abs=EXACT)
    assert math.atan2(rear_y, rear_x) == pytest.approx(0.05, abs=EXACT)


def test_actuator_first_order_step_response():
    actuator = SteeringActuatorParams(time_constant=1.0)
    plant = KinematicBicycle(speed=1.0, actuator=actuator)
    x = plant.initial_state(0.0, 0.0, 0.0)
    x = _run(plant, x, 0.2, 1.0)
    assert plant.steering(x) == pytest.approx(0.2 * (1.0 - math.exp(-1.0)), abs=1e-9)
    x = _run(plant, x, 0.2, 1.0)
    assert plant.steering(x) == pytest.approx(0.2 * (1.0 - math.exp(-2.0)), abs=1e-9)


def test_actuator_saturation_and_rate_limit():
    actuator = SteeringActuatorParams(time_constant=0.5, max_angle=0.73, max_rate=0.2433)
    assert steering_rate(0.0, 5.0, actuator) == pytest.approx(0.2433)
    assert steering_rate(0.0, -5.0, actuator) == pytest.approx(-0.2433)
    assert steering_rate(0.7, 5.0, actuator) == pytest.approx((0.73 - 0.7) / 0.5)
    free = SteeringActuatorParams(time_constant=1.0, max_angle=0.73)
    plant = KinematicBicycle(speed=1.0, actuator=free)
    x = _run(plant, plant.initial_state(0.0, 0.0, 0.0), 3.0, 30.0)
    assert plant.steering(x) == pytest.approx(0.73, abs=1e-9)
    assert plant.steering(x) <= 0.73


def test_low_speed_is_stiff_and_asks_for_substeps():
    fast = DynamicBicycle(speed=1.0)
    slow = DynamicBicycle(speed=0.1)
    assert fast.stable_step() > 0.01
    assert slow.stable_step() < 0.01
    # With the stable step, RK4 agrees with a ten times finer reference; at low speed the
    # steady yaw rate is close to the kinematic v tan δ / L.
    dt = slow.stable_step()
    coarse = slow.initial_state(0.0, 0.0, 0.0, steering=0.3)
    fine = list(coarse)
    for k in range(round(2.0 / dt)):
        coarse = rk4_step(slow.derivative, k * dt, coarse, 0.3, dt)
        for j in range(10):
            fine = rk4_step(slow.derivative, (k + j / 10) * dt, fine, 0.3, dt / 10)
    assert coarse[4] == pytest.approx(fine[4], rel=1e-6)
    assert coarse[4] == pytest.approx(0.1 * math.tan(0.3) / ALPO.wheelbase, rel=1e-2)


@pytest.mark.parametrize(
    "factory, message",
    [
        (lambda: VehicleParams(wheelbase=0.0), "wheelbase"),
        (lambda: VehicleParams(cog_to_rear=2.5), "cog_to_rear"),
        (lambda: VehicleParams(max_steering=2.0), "max_steering"),
        (lambda: VehicleParams(mass=float("nan")), "mass"),
        (lambda: SteeringActuatorParams(time_constant=0.0), "time_constant"),
        (lambda: SteeringActuatorParams(max_rate=-1.0), "max_rate"),
        (lambda: TerrainParams(cornering_stiffness_rear=0.0), "cornering_stiffness_rear"),
        (lambda: DynamicBicycle(speed=0.0), "speed"),
        (lambda: KinematicBicycle(speed=1.0, sideslip_rear=1.0), "sideslip_rear"),
    ],
)
def test_parameters_are_range_checked(factory, message):
    with pytest.raises(ValueError, match=message):
        factory()


def test_slope_pulls_the_robot_downhill():
    # A 5° bank towards −y on a robot heading +x: side force −m g sin(5°) at the CoG.
    slope = math.radians(5.0)
    plant = DynamicBicycle(speed=1.0, terrain=TerrainParams(7500.0, 7500.0, slope=slope))
    x = plant.initial_state(0.0, 0.0, 0.0)
    lateral, moment = plant.external_forces(0.0, x)
    assert lateral == pytest.approx(-ALPO.mass * GRAVITY * math.sin(slope), rel=1e-12)
    assert moment == 0.0
    # Heading down the slope (−y), the component along the body's lateral axis vanishes.
    x_down = plant.initial_state(0.0, 0.0, -math.pi / 2)
    assert plant.external_forces(0.0, x_down)[0] == pytest.approx(0.0, abs=1e-9)
    # With straight wheels the robot then drifts to the right of its track.
    x = _run(plant, x, 0.0, 5.0)
    assert plant.rear_axle_pose(x)[1] < -0.01


def test_tool_draft_at_a_right_offset_turns_the_robot_right():
    tool = ToolParams("t", draft_force=1000.0, lateral_stiffness=500.0)
    implement = ImplementPoint(-2.0, -0.5)
    plant = DynamicBicycle(speed=1.0, tool=tool, implement=implement)
    x = plant.initial_state(0.0, 0.0, 0.0)
    lateral, moment = plant.external_forces(0.0, x)
    # (−F_d, 0) applied at (I_s − l_r, I_y) from the CoG: M = I_y F_d.
    assert lateral == 0.0
    assert moment == pytest.approx(-0.5 * 1000.0)
    # Moving sideways to the left, the tool resists: a force to the right.
    moving = list(x)
    moving[3] = 0.1
    side, _ = plant.external_forces(0.0, moving)
    assert side == pytest.approx(-500.0 * math.atan2(0.1, 1.0))
    x = _run(plant, x, 0.0, 5.0)
    assert plant.rear_axle_pose(x)[2] < -1e-3  # heading turned clockwise


def test_engaged_tool_needs_a_force_point_and_the_dynamic_plant():
    tool = ToolParams("t", draft_force=1000.0)
    with pytest.raises(ValueError, match="force_point"):
        DynamicBicycle(speed=1.0, tool=tool)
    assert DynamicBicycle(speed=1.0, tool=ToolParams("t", 1.0, force_point=(-1.0, 0.0)))


def test_draft_multipliers_are_reproducible_and_have_the_requested_spread():
    tool = ToolParams("t", draft_force=900.0, draft_variation=0.3, variation_length=3.0)
    first, spacing = draft_multipliers(tool, 20000.0, np.random.default_rng(5))
    second, _ = draft_multipliers(tool, 20000.0, np.random.default_rng(5))
    assert first == second
    assert spacing == pytest.approx(0.75)
    values = np.asarray(first)
    assert np.mean(values) == pytest.approx(1.0, abs=0.03)
    assert np.std(values) == pytest.approx(0.3, rel=0.1)
    assert np.min(values) >= 0.0
    # Correlated over ~3 m: neighbours (0.75 m apart) correlate at exp(−0.25) ≈ 0.78.
    lagged = np.corrcoef(values[:-1], values[1:])[0, 1]
    assert lagged == pytest.approx(math.exp(-0.25), abs=0.05)
    assert draft_multipliers(ToolParams(), 100.0, np.random.default_rng(0)) == ((), 1.0)


def test_tool_multiplier_interpolates_along_the_travelled_distance():
    tool = ToolParams("t", draft_force=100.0, force_point=(-1.0, 0.0))
    plant = DynamicBicycle(speed=2.0, tool=tool, draft_profile=(1.0, 2.0, 0.5),
                           draft_spacing=1.0)
    assert plant.tool_multiplier(0.0) == 1.0
    assert plant.tool_multiplier(0.25) == pytest.approx(1.5)  # 0.5 m travelled
    assert plant.tool_multiplier(10.0) == 0.5  # past the profile: its last value
