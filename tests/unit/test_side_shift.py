"""The side-shift frame and its controllers against closed forms; the limits as invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import EXACT
from hitchtrack.controllers.side_shift import (
    SHIFT_CONTROLLERS,
    SHIFT_OBSERVATION_FIELDS,
    CoordinatedShiftParams,
    ShiftController,
    ToolSteerParams,
    nominal_implement,
    shift_kernel,
)
from hitchtrack.controllers.side_shift.coordinated import (
    FILTER_RESET,
    coordinated_init_state,
    coordinated_pack,
    filtered_pose,
)
from hitchtrack.models.dynamic import STATE_SIZE, DynamicBicycle, plant_derivative, plant_row
from hitchtrack.models.frames import body_point
from hitchtrack.models.side_shift import (
    SHIFT_ROW_FIELDS,
    SHIFT_STATE_SIZE,
    SHIFTED_STATE_SIZE,
    SIDE_SHIFTS,
    SideShiftParams,
    shift_measurement,
    shift_rate,
    shift_rate_kernel,
    shifted_implement_point,
    shifted_plant_derivative,
    side_shift,
    side_shift_derivative,
    side_shift_from_values,
    side_shift_initial,
    side_shift_outputs,
    side_shift_row,
)
from hitchtrack.params import ALPO, ImplementPoint, mount, tool
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.paths.compensated import robot_reference
from hitchtrack.simulation import rk4_step

#: The frame's lag integrated by RK4 at 0.01 s against its closed form (h/τ = 0.05: RK4's
#: global error is ~1e-7 of the step) [m].
LAG_TOLERANCE = 1e-8
#: The match of a point on an arc by the path projection (Newton to round-off) [m].
MATCH_TOLERANCE = 1e-9
#: The coordinated controller's prediction on a steady arc: the robot reference it reads is
#: still relaxing from the arc's ends, by e^{−Δσ/|I_s|} ≤ 1e-5 of the curvature jump at
#: mid-arc (Δσ ≥ 18 m), which moves the predicted implement by less than this [m].
STEADY_ARC_TOLERANCE = 1e-7
#: The coordinated controller's prediction along its robot reference: five midpoint arcs
#: over the 0.25 s look-ahead against the reference's own integration [m].
PREDICTION_TOLERANCE = 2e-5
#: The filtered fix noise's SD against its closed form σ·sqrt(k / (2 − k)): 20 000 ticks whose
#: errors stay correlated over about 1/k ticks sample it within about 1.5 % (k ≥ 0.09) [-].
NOISE_SHARE_TOLERANCE = 0.06
#: Plant step of the integrations [s].
STEP = 0.01

FRAME = SideShiftParams()
REAR_RIGHT = mount("RR")
STRAIGHT = Path.from_segments([Straight(40.0)])
NO_ANTENNA = (math.nan, math.nan)


def _observation(x: float, y: float, heading: float, *, speed: float = 1.0,
                 steering: float = 0.0, yaw_rate: float | None = 0.0,
                 sideslip_rear: float = 0.0, sideslip_front: float = 0.0, shift: float = 0.0,
                 antenna: tuple[float, float] = NO_ANTENNA, arc_length: float = math.nan
                 ) -> tuple[float, ...]:
    values = {"x": x, "y": y, "heading": heading, "speed": speed, "steering": steering,
              "yaw_rate": 0.0 if yaw_rate is None else yaw_rate,
              "has_yaw_rate": 0.0 if yaw_rate is None else 1.0,
              "sideslip_rear": sideslip_rear, "sideslip_front": sideslip_front, "shift": shift,
              "implement_x": antenna[0], "implement_y": antenna[1], "arc_length": arc_length}
    return tuple(values[name] for name in SHIFT_OBSERVATION_FIELDS)


def _integrate(frame: SideShiftParams, start: float, commands: list[float], steps: int
               ) -> np.ndarray:
    """q at every plant step, each command held ``steps`` steps (the simulator's RK4)."""
    def derivative(t: float, x: list[float], u: float) -> list[float]:
        return [shift_rate(x[0], u, frame)]

    values = [start]
    x = [start]
    for k, command in enumerate(commands):
        for j in range(steps):
            x = rk4_step(derivative, (k * steps + j) * STEP, x, command, STEP)
            values.append(x[0])
    return np.array(values)


# ---- the frame ----------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(st.floats(-100, 100), st.floats(-100, 100), st.floats(-math.pi, math.pi),
       st.floats(-3, 3), st.floats(-1, 1), st.floats(-1, 1))
def test_a_shift_moves_the_implement_by_exactly_q_sideways_in_the_robot_frame(
        x, y, heading, forward, left, shift):
    cos_h, sin_h = math.cos(heading), math.sin(heading)
    fixed = body_point(x, y, cos_h, sin_h, forward, left)
    moved = shifted_implement_point(x, y, cos_h, sin_h, forward, left, shift)
    dx, dy = moved[0] - fixed[0], moved[1] - fixed[1]
    # Back in the robot frame: no forward component, q to the left.
    assert dx * cos_h + dy * sin_h == pytest.approx(0.0, abs=EXACT)
    assert -dx * sin_h + dy * cos_h == pytest.approx(shift, abs=EXACT)
    assert shifted_implement_point(x, y, cos_h, sin_h, forward, left, 0.0) == fixed


@pytest.mark.parametrize("changes, message", [
    ({"stroke": 0.0}, "stroke"), ({"stroke": 1.5}, "stroke"),
    ({"time_constant": 0.0}, "time_constant"), ({"max_rate": 0.0}, "max_rate"),
    ({"deadband": -0.001}, "deadband"), ({"deadband": 0.06}, "deadband"),
    ({"sensor_noise": -1.0}, "sensor_noise"), ({"antenna_noise": -0.1}, "antenna_noise"),
    ({"stroke": math.nan}, "finite"),
])
def test_frame_parameters_out_of_range_are_errors(changes, message):
    with pytest.raises(ValueError, match=message):
        SideShiftParams(**changes)


def test_the_default_frame_and_the_presets():
    assert (FRAME.stroke, FRAME.time_constant, FRAME.max_rate) == (0.15, 0.2, 0.1)
    assert not FRAME.has_antenna and side_shift("hoe").has_antenna
    assert side_shift("default") == SIDE_SHIFTS["default"]
    with pytest.raises(ValueError, match="choose one of"):
        side_shift("nope")


def test_the_option_values_make_a_frame():
    assert side_shift_from_values([]) == SIDE_SHIFTS["default"]
    frame = side_shift_from_values([0.3, 0.25, 0.5])
    assert (frame.stroke, frame.max_rate, frame.time_constant) == (0.3, 0.25, 0.5)
    with pytest.raises(ValueError, match="three"):
        side_shift_from_values([0.1])
    with pytest.raises(ValueError, match="stroke"):
        side_shift_from_values([2.0, 0.1, 0.2])


@settings(max_examples=300, deadline=None)
@given(st.floats(-0.2, 0.2), st.floats(-1, 1), st.floats(0.01, 0.5), st.floats(0.01, 1),
       st.floats(0.0, 0.05), st.floats(0.01, 0.5))
def test_the_rate_kernel_holds_rate_deadband_and_points_to_the_clipped_command(
        shift, command, stroke, time_constant, deadband, max_rate):
    rate = shift_rate_kernel(shift, command, stroke, time_constant, max_rate, deadband)
    target = min(max(command, -stroke), stroke)
    assert abs(rate) <= max_rate
    if abs(target - shift) <= deadband:
        assert rate == 0.0
    else:
        assert math.copysign(1.0, rate) == math.copysign(1.0, target - shift)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=1, max_size=12), st.floats(0.02, 0.3),
       st.floats(0.05, 1.0), st.floats(0.0, 0.02), st.floats(0.02, 0.3),
       st.floats(-1.0, 1.0))
def test_the_frame_holds_its_stroke_rate_and_deadband(commands, stroke, time_constant,
                                                      deadband, max_rate, start):
    frame = SideShiftParams(stroke=stroke, time_constant=time_constant, max_rate=max_rate,
                            deadband=deadband)
    q0 = start * stroke
    trace = _integrate(frame, q0, commands, 20)
    assert np.max(np.abs(trace)) <= stroke + EXACT
    assert np.max(np.abs(np.diff(trace))) <= max_rate * STEP * (1.0 + EXACT)
    # A command within the deadband of the frame's position does not move it.
    still = _integrate(frame, q0, [q0 + 0.999 * deadband], 50)
    assert np.all(still == q0)


def test_the_lag_step_response_is_one_minus_exp():
    frame = SideShiftParams(time_constant=0.2, max_rate=5.0)  # the rate never binds
    trace = _integrate(frame, 0.0, [0.1], 200)
    time = STEP * np.arange(trace.size)
    np.testing.assert_allclose(trace, 0.1 * (1.0 - np.exp(-time / 0.2)), atol=LAG_TOLERANCE)


def test_the_rate_limited_step_response_ramps_then_relaxes():
    # 0.1 m asked of a 0.2 s, 0.1 m/s frame: (u − q)/τ = 0.5 m/s > 0.1, so q ramps at 0.1 m/s
    # until u − q = τ·0.1 = 0.02 m (t = 0.8 s), then relaxes as 0.02 e^{−(t − 0.8)/τ}.
    trace = _integrate(FRAME, 0.0, [0.1], 300)
    time = STEP * np.arange(trace.size)
    expected = np.where(time <= 0.8, 0.1 * time, 0.1 - 0.02 * np.exp(-(time - 0.8) / 0.2))
    np.testing.assert_allclose(trace, expected, atol=LAG_TOLERANCE)


def test_the_deadband_settles_within_it_of_the_command():
    frame = SideShiftParams(deadband=0.01)
    trace = _integrate(frame, 0.0, [0.1], 500)
    assert trace[-1] == pytest.approx(0.09, abs=LAG_TOLERANCE)


def test_the_compiled_module_kernels_and_the_row():
    plant = DynamicBicycle(1.0, tool=tool("cultivator"), implement=mount("RR"))
    row = side_shift_row(side_shift("hoe"), plant)
    assert len(row) == len(SHIFT_ROW_FIELDS)
    values = dict(zip(SHIFT_ROW_FIELDS, row))
    assert values["has_antenna"] == 1.0 and values["antenna_noise"] == 0.02
    assert values["tool_on_frame"] == 1.0
    assert side_shift_row(FRAME)[SHIFT_ROW_FIELDS.index("tool_on_frame")] == 0.0
    x = np.zeros(SHIFT_STATE_SIZE)
    side_shift_initial(0.4, row, x)
    assert x[0] == 0.15  # clipped to the stroke
    out = np.zeros(SHIFT_STATE_SIZE)
    side_shift_derivative(0.0, x, -0.15, row, out)
    assert out[0] == -0.1  # the rate limit
    shift, frame_noise, antenna = side_shift_outputs(x, row)
    assert (shift, frame_noise, antenna) == (0.15, 0.002, 0.02)
    assert math.isnan(side_shift_outputs(x, side_shift_row(FRAME))[2])
    assert shift_measurement(0.149, 0.003, 0.15) == 0.15
    with pytest.raises(TypeError):
        side_shift_row(object())  # type: ignore[arg-type]


def test_the_robot_feels_the_frame_only_through_the_tool_it_carries():
    plant = DynamicBicycle(1.0, tool=tool("cultivator"), implement=mount("RR"))
    row, table = plant_row(plant)
    x = np.array([1.0, 2.0, 0.3, 0.05, 0.02, 0.1, 0.0])
    assert x.size == SHIFTED_STATE_SIZE
    fixed = np.zeros(STATE_SIZE)
    plant_derivative(0.0, x[:STATE_SIZE], 0.2, row, table, fixed)
    carried = side_shift_row(FRAME, plant)
    out = np.zeros(SHIFTED_STATE_SIZE)
    # Frame centred and at rest: the plant to the bit.
    shifted_plant_derivative(0.0, x, 0.2, 0.0, row, table, carried, out)
    assert np.array_equal(out[:STATE_SIZE], fixed) and out[STATE_SIZE] == 0.0
    # Frame at q, at rest: the draft's yaw moment grows by q·F_d (the profile is flat).
    x[STATE_SIZE] = 0.1
    shifted_plant_derivative(0.0, x, 0.2, 0.1, row, table, carried, out)
    assert out[4] - fixed[4] == pytest.approx(
        0.1 * tool("cultivator").draft_force / ALPO.yaw_inertia, abs=EXACT)
    # A kinematic robot's frame (no tool on it): the plant unchanged at any q.
    shifted_plant_derivative(0.0, x, 0.2, -0.1, row, table, side_shift_row(FRAME), out)
    assert np.array_equal(out[:STATE_SIZE], fixed) and out[STATE_SIZE] == -0.1


# ---- the tool-steer P + I baseline --------------------------------------------------------


def _tool_steer(**changes) -> ShiftController:
    return ShiftController("tool-steer", implement=mount("RR"), shift=FRAME, path=STRAIGHT,
                           params=ToolSteerParams(**changes))


def _offset_pose(error: float) -> tuple[float, float, float]:
    """O's pose for which the RR implement (frame centred) is ``error`` left of STRAIGHT."""
    return 10.0, 0.5 + error, 0.0


def test_tool_steer_is_p_plus_i_on_the_error_beyond_the_deadband():
    gains = {"proportional_gain": 0.5, "integral_gain": 1.0, "deadband": 0.005,
             "rate_limit": 5.0}
    controller = _tool_steer(**gains)
    error, band, period = 0.05, 0.005, 0.1
    for k in range(1, 6):
        command, saturated, status, info = controller.step(_observation(*_offset_pose(error)))
        expected = -(0.5 * (error - band) + 1.0 * k * period * (error - band))
        assert command == pytest.approx(expected, abs=EXACT)
        assert (saturated, status) == (False, "ok")
        assert info["implement_error"] == pytest.approx(error, abs=EXACT)


def test_tool_steer_does_nothing_inside_its_deadband():
    controller = _tool_steer(deadband=0.01)
    for _ in range(5):
        assert controller.step(_observation(*_offset_pose(-0.009)))[0] == 0.0


def test_tool_steer_limits_its_rate_and_stroke_and_stops_integrating_there():
    controller = _tool_steer(proportional_gain=5.0, rate_limit=0.1)
    commands = [controller.step(_observation(*_offset_pose(0.5))) for _ in range(25)]
    values = np.array([command for command, *_ in commands])
    np.testing.assert_allclose(values[:15], -0.01 * np.arange(1, 16), atol=EXACT)
    assert np.all(values[15:] == -FRAME.stroke)
    assert all(saturated and status == "saturated" for _, saturated, status, _ in commands)
    # The first tick integrates (nothing was clipped before it), the clipped ones do not.
    assert commands[-1][3]["integral"] == commands[0][3]["integral"] == pytest.approx(
        (0.5 - 0.005) * 0.1, abs=EXACT)


def test_a_non_finite_observation_holds_the_last_command():
    for name in SHIFT_CONTROLLERS:
        controller = ShiftController(name, implement=mount("RR"), shift=FRAME, path=STRAIGHT)
        first = controller.step(_observation(*_offset_pose(0.03)))[0]
        command, saturated, status, _ = controller.step(_observation(10.0, math.nan, 0.0))
        assert (command, saturated, status) == (first, True, "non-finite")


# ---- the coordinated controller -----------------------------------------------------------


def _coordinated(path: Path = STRAIGHT, implement: ImplementPoint = REAR_RIGHT,
                 **changes) -> ShiftController:
    return ShiftController("coordinated", implement=implement, shift=FRAME, path=path,
                           params=CoordinatedShiftParams(**changes))


@settings(max_examples=40, deadline=None)
@given(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.15, 0.15),
       st.floats(-0.05, 0.05), st.floats(-0.2, 0.2))
def test_all_work_to_the_steering_commands_no_shift(offset, heading, shift, slip, yaw_rate):
    controller = _coordinated(steering_share=1.0, nominal_shift=0.0)
    observation = _observation(10.0, 0.5 + offset, heading, shift=shift, sideslip_rear=slip,
                               yaw_rate=yaw_rate)
    for _ in range(3):
        command, saturated, status, _ = controller.step(observation)
        assert (command, saturated, status) == (0.0, False, "ok")


@pytest.mark.parametrize("share", [0.0, 0.25, 0.7])
def test_coordinated_puts_the_implement_on_a_straight_path(share):
    # Parallel to the path, no sideslip: the error ahead is today's, q* = q_m − e.
    controller = _coordinated(steering_share=share, nominal_shift=0.02)
    error, measured = 0.04, 0.01
    command, saturated, status, info = controller.step(
        _observation(10.0, 0.5 + error - measured, 0.0, shift=measured))
    assert info["target_shift"] == pytest.approx(measured - error, abs=EXACT)
    assert command == pytest.approx(0.02 + (1.0 - share) * (measured - error - 0.02), abs=EXACT)
    assert (saturated, status) == (False, "ok")
    if share == 0.0:  # the frame at the command puts the implement on the path
        assert shifted_implement_point(10.0, 0.5 + error - measured, 1.0, 0.0, -2.0, -0.5,
                                       command)[1] == pytest.approx(0.0, abs=EXACT)


def test_coordinated_feeds_the_observed_sideslip_forward():
    # Heading along the path, course β_R off it: in T_a = τ_q + T/2 the implement drifts
    # v T_a sin β_R to the left; the shift meets it there.
    controller = _coordinated()
    slip, speed = 0.03, 1.5
    lookahead = FRAME.time_constant + 0.05
    command = controller.step(_observation(10.0, 0.5, 0.0, speed=speed, sideslip_rear=slip))[0]
    assert command == pytest.approx(-speed * lookahead * math.sin(slip), abs=EXACT)


def test_coordinated_reads_a_second_antenna():
    controller = _coordinated()
    command = controller.step(_observation(10.0, 0.5, 0.0, shift=0.0,
                                           antenna=(8.0, 0.03)))[0]
    assert command == pytest.approx(-0.03, abs=EXACT)


@pytest.mark.parametrize("implement, radius", [(mount("RR"), 10.0), (mount("FL"), -12.0),
                                               (ImplementPoint(-1.5, 0.3), 8.0)])
def test_coordinated_leaves_a_robot_on_the_steady_arc_alone(implement, radius):
    # O on the circle (R_O − I_y)² + I_s² = R² about the arc's centre, tangent to it, yawing
    # at v / R_O: the implement point rides the arc; the prediction keeps it there.
    path = Path.from_segments([Straight(10.0), Arc(radius=radius, angle=1.5 * math.pi),
                               Straight(10.0)])
    turn = math.copysign(1.0, radius)
    rear_radius = turn * implement.left + math.sqrt(radius**2 - implement.forward**2)
    middle = 10.0 + abs(radius) * 0.75 * math.pi
    centre = path.position(middle, radius)
    # The implement at `middle` on the arc; O at angle −asin(I_s/R) behind it about the centre.
    angle = math.atan2(*(np.asarray(path.position(middle)) - centre)[::-1])
    back = angle - turn * math.asin(implement.forward / abs(radius))
    rear = centre + rear_radius * np.array([math.cos(back), math.sin(back)])
    heading = back + turn * math.pi / 2
    point = body_point(rear[0], rear[1], math.cos(heading), math.sin(heading),
                       implement.forward, implement.left)
    assert path.project(point, s_hint=middle, window=2.0).d == pytest.approx(
        0.0, abs=MATCH_TOLERANCE)
    controller = _coordinated(path, implement)
    command, _, _, info = controller.step(_observation(
        rear[0], rear[1], heading, yaw_rate=turn / rear_radius, arc_length=middle))
    assert info["predicted_error"] == pytest.approx(0.0, abs=STEADY_ARC_TOLERANCE)
    assert command == pytest.approx(0.0, abs=STEADY_ARC_TOLERANCE)


@pytest.mark.parametrize("sigma", [13.0, 14.5, 15.0, 15.5, 16.0, 27.0])
def test_coordinated_leaves_a_robot_on_its_reference_alone_through_a_transition(sigma):
    # O on the compensated reference, at its yaw rate v κ_O: the implement is on the path and
    # stays there; the prediction follows the reference's yaw rate as it changes (a constant
    # yaw rate would see millimetres of error coming at the transition, s = 15 m).
    path = Path.from_segments([Straight(15.0), Arc(radius=8.0, angle=math.pi / 2),
                               Straight(15.0)])
    reference = robot_reference(path, -2.0, -0.5, spacing=0.02)
    k = round((sigma - reference.start) / reference.spacing)
    controller = _coordinated(path)
    command, _, _, info = controller.step(_observation(
        reference.robot_x[k], reference.robot_y[k], reference.robot_heading[k],
        yaw_rate=reference.at(reference.sigma[k])[1], arc_length=reference.sigma[k] + 2.0))
    assert info["implement_error"] == pytest.approx(0.0, abs=EXACT)
    assert info["predicted_error"] == pytest.approx(0.0, abs=PREDICTION_TOLERANCE)
    assert command == pytest.approx(0.0, abs=PREDICTION_TOLERANCE)


def test_coordinated_without_gyro_uses_the_kinematic_yaw_rate():
    path = Path.from_segments([Straight(10.0), Arc(radius=10.0, angle=math.pi)])
    gyro = _coordinated(path).step(_observation(5.0, 0.5, 0.0, yaw_rate=0.1, arc_length=5.0))
    model = _coordinated(path).step(_observation(5.0, 0.5, 0.0, yaw_rate=None,
                                                 steering=math.atan(0.2), arc_length=5.0))
    assert model[0] == pytest.approx(gyro[0], abs=EXACT)  # v tan δ / L = 0.1 rad/s


# ---- the coordinated controller's filter and deadband ------------------------------------

UNFILTERED = {"position_filter": 0.0, "heading_filter": 0.0, "sideslip_filter": 0.0}


def _filter(**changes) -> tuple[np.ndarray, np.ndarray]:
    packed = coordinated_pack(CoordinatedShiftParams(**changes), REAR_RIGHT, ALPO, FRAME,
                              STRAIGHT)
    return packed.row, coordinated_init_state()


def test_the_filter_predicts_the_robots_motion_exactly():
    # Speed, yaw rate and course offset β_R held, noise-free fixes: O runs on a circle and the
    # prediction (an exact arc) is that motion, so the heavily filtered pose is the fix.
    row, state = _filter(position_filter=5.0, heading_filter=5.0, sideslip_filter=0.0)
    speed, rate, slip, start = 1.3, 0.2, 0.04, 0.3
    for k in range(60):
        turned = rate * 0.1 * k
        x = 2.0 + speed / rate * (math.sin(start + slip + turned) - math.sin(start + slip))
        y = 1.0 - speed / rate * (math.cos(start + slip + turned) - math.cos(start + slip))
        pose = filtered_pose(row, state, _observation(x, y, start + turned, speed=speed,
                                                      yaw_rate=rate, sideslip_rear=slip),
                             speed, rate, slip)
        assert pose[:3] == pytest.approx((x, y, start + turned), abs=EXACT)


@pytest.mark.parametrize("position, heading", [(0.3, 1.0), (1.0, 0.3)])
def test_the_filter_keeps_its_share_of_white_fix_noise(position, heading):
    # A parked robot (the prediction holds the pose) with white fix noise: each tick keeps
    # 1 − k of the last error and adds k of the new noise, so its SD is σ·sqrt(k / (2 − k)),
    # k = T / (τ + T).
    row, state = _filter(position_filter=position, heading_filter=heading)
    sigma, sigma_heading, ticks = 0.02, 0.0035, 20_000
    draws = np.random.default_rng(7).standard_normal((ticks, 3))
    errors = np.array([filtered_pose(row, state, _observation(
        sigma * a, sigma * b, sigma_heading * c, speed=0.0), 0.0, 0.0, 0.0)[:3]
        for a, b, c in draws])[100:]
    for column, noise, constant in ((0, sigma, position), (1, sigma, position),
                                    (2, sigma_heading, heading)):
        gain = 0.1 / (constant + 0.1)
        expected = noise * math.sqrt(gain / (2.0 - gain))
        assert np.std(errors[:, column]) == pytest.approx(expected,
                                                          rel=NOISE_SHARE_TOLERANCE)


def test_the_filter_restarts_on_a_jump_and_after_a_lost_tick():
    row, state = _filter(position_filter=1.9, heading_filter=1.9)
    filtered_pose(row, state, _observation(0.0, 0.0, 0.0, speed=0.0), 0.0, 0.0, 0.0)
    # A fix 0.1 m off the prediction moves the estimate by k = T / (τ + T) of it ...
    assert filtered_pose(row, state, _observation(0.0, 0.1, 0.0, speed=0.0), 0.0, 0.0,
                         0.0)[1] == pytest.approx(0.005, abs=EXACT)
    # ... one beyond FILTER_RESET is taken as it is.
    jump = FILTER_RESET + 0.1
    assert filtered_pose(row, state, _observation(0.0, jump, 0.0, speed=0.0), 0.0, 0.0,
                         0.0)[1] == jump
    # The tick forgets the filter on a non-finite observation: the next fix counts whole.
    controller = _coordinated(position_filter=5.0, heading_filter=5.0)
    controller.step(_observation(*_offset_pose(0.0)))
    controller.step(_observation(math.nan, 0.5, 0.0))
    fresh = _coordinated(position_filter=5.0, heading_filter=5.0)
    after = _observation(*_offset_pose(0.04))
    assert controller.step(after)[0] == fresh.step(after)[0] == pytest.approx(-0.04,
                                                                              abs=EXACT)


def test_the_filter_smooths_the_command_against_fix_noise():
    # The same noisy fixes of a robot on the path, with and without the filter.
    draws = np.random.default_rng(3).standard_normal((400, 2))
    spreads = []
    for changes in (UNFILTERED, {}):
        controller = _coordinated(**changes)
        commands = [controller.step(_observation(10.0 + 0.1 * k + 0.02 * a, 0.5 + 0.02 * b,
                                                 0.0))[0]
                    for k, (a, b) in enumerate(draws)]
        spreads.append(np.std(commands[50:]))
    assert spreads[0] == pytest.approx(0.02, rel=0.15)  # the fix's noise, unfiltered
    gain = 0.1 / (CoordinatedShiftParams().position_filter + 0.1)
    assert spreads[1] == pytest.approx(0.02 * math.sqrt(gain / (2.0 - gain)), rel=0.15)


def test_the_deadband_moves_the_command_only_past_the_band():
    controller = _coordinated(deadband=0.01, **UNFILTERED)
    commands = [controller.step(_observation(*_offset_pose(error)))[0]
                for error in (0.04, 0.045, 0.06, 0.055, 0.03)]
    # −0.04, held within ±b, then to within b of −0.06, held, then to within b of −0.03.
    np.testing.assert_allclose(commands, [-0.04, -0.04, -0.05, -0.05, -0.04], atol=EXACT)


def test_the_observed_sideslip_is_low_passed():
    controller = _coordinated(sideslip_filter=1.0, position_filter=0.0, heading_filter=0.0)
    speed = 1.5
    controller.step(_observation(10.0, 0.5, 0.0, speed=speed, sideslip_rear=0.0))
    command = controller.step(_observation(10.0, 0.5, 0.0, speed=speed,
                                           sideslip_rear=0.03))[0]
    smoothed = 0.03 * 0.1 / 1.1
    lookahead = FRAME.time_constant + 0.05
    assert command == pytest.approx(-speed * lookahead * math.sin(smoothed), abs=EXACT)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-0.5, 0.5), st.floats(-0.3, 0.3),
                          st.booleans()), min_size=1, max_size=30))
def test_the_coordinated_command_is_finite_and_within_the_stroke(steps):
    controller = _coordinated(deadband=0.003)
    for k, (offset, heading, slip, lost) in enumerate(steps):
        x = math.nan if lost else 5.0 + 0.1 * k
        command, _, status, _ = controller.step(_observation(x, 0.5 + offset, heading,
                                                             sideslip_rear=slip))
        assert math.isfinite(command) and abs(command) <= FRAME.stroke
        assert (status == "non-finite") == lost


def test_the_nominal_shift_must_fit_the_stroke_and_sets_the_robots_implement():
    with pytest.raises(ValueError, match="stroke"):
        _coordinated(nominal_shift=0.2)
    with pytest.raises(ValueError, match="steering_share"):
        CoordinatedShiftParams(steering_share=1.5)
    for name in ("position_filter", "heading_filter", "sideslip_filter", "deadband"):
        with pytest.raises(ValueError, match=name):
            CoordinatedShiftParams(**{name: -0.1})
    nominal = nominal_implement(mount("RR"), CoordinatedShiftParams(nominal_shift=0.1))
    assert (nominal.forward, nominal.left) == (-2.0, pytest.approx(-0.4, abs=EXACT))


def test_the_registry_and_the_runner_reject_bad_input():
    assert set(SHIFT_CONTROLLERS) == {"tool-steer", "coordinated"}
    with pytest.raises(ValueError, match="choose one of"):
        shift_kernel("pid")
    controller = _coordinated()
    with pytest.raises(ValueError, match="entries"):
        controller.step((0.0, 0.0))
    with pytest.raises(TypeError):
        ShiftController("tool-steer", implement=mount("RR"), shift=FRAME, path=STRAIGHT,
                        params=CoordinatedShiftParams())
