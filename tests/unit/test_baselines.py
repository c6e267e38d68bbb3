"""Lateral servoing, pure pursuit and Stanley: laws against closed forms, closed loops."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import DISCRETE, EXACT
from hitchtrack.controllers import (
    PREDICTIVE_PRESETS,
    Backstepping,
    LateralServoing,
    LateralServoingParams,
    Predictive,
    PurePursuit,
    Stanley,
)
from hitchtrack.laws import (
    desired_lateral_offset,
    implement_error,
    lenain_steering,
    pure_pursuit_steering,
    stanley_steering,
)
from hitchtrack.params import ImplementPoint, mount
from hitchtrack.paths import Path, Straight
from hitchtrack.simulation import Scenario, simulate

WHEELBASE = 2.0


def test_desired_offset_on_a_straight_line_is_minus_the_lateral_offset():
    for i_s, i_y in ((2.0, 0.5), (-2.0, -0.5), (0.0, 1.3)):
        assert desired_lateral_offset(curvature=0.0, implement_forward=i_s,
                                      implement_left=i_y) == pytest.approx(-i_y, abs=EXACT)


@pytest.mark.parametrize("c", [0.1, -0.1, 0.2, 1e-12])
def test_desired_offset_has_its_closed_form(c):
    # ψ̃* = 0: y_d = −I_y + (1 − √(1 − c² I_s²)) / c (theory notes §1b).
    i_s, i_y = -2.0, 0.5
    expected = -i_y + (1.0 - math.sqrt(1.0 - c * c * i_s * i_s)) / c
    assert desired_lateral_offset(curvature=c, implement_forward=i_s,
                                  implement_left=i_y) == pytest.approx(expected, abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(c=st.floats(-0.2, 0.2), i_s=st.floats(-3.0, 3.0), i_y=st.floats(-1.0, 1.0),
       psi=st.floats(-0.3, 0.3))
def test_desired_offset_puts_the_implement_on_the_path(c, i_s, i_y, psi):
    # y_d solves e_I(y_d, ψ̃*) = 0 for the paper's e_I (eq. RelationEcart).
    target = desired_lateral_offset(curvature=c, implement_forward=i_s, implement_left=i_y,
                                    reference_heading=psi)
    assert implement_error(lateral_error=target, heading_error=psi, curvature=c,
                           implement_forward=i_s, implement_left=i_y) == pytest.approx(
        0.0, abs=1e-9)


def test_lenain_law_is_zero_on_a_straight_line_at_the_set_point():
    assert lenain_steering(lateral_error=-0.5, desired_lateral_error=-0.5, heading_error=0.0,
                           curvature=0.0, sideslip_rear=0.0, sideslip_front=0.0,
                           wheelbase=WHEELBASE, derivative_gain=0.7,
                           proportional_gain=0.13) == 0.0


@pytest.mark.parametrize("c, y", [(0.1, 0.0), (0.1, -0.4), (-0.125, 0.3)])
def test_lenain_law_on_a_steady_circle_steers_for_the_offset_circle(c, y):
    # O at offset y from a circle of curvature c runs on a circle of curvature c / (1 − c y).
    steering = lenain_steering(lateral_error=y, desired_lateral_error=y, heading_error=0.0,
                               curvature=c, sideslip_rear=0.0, sideslip_front=0.0,
                               wheelbase=WHEELBASE, derivative_gain=0.7, proportional_gain=0.13)
    assert steering == pytest.approx(math.atan(WHEELBASE * c / (1.0 - c * y)), abs=EXACT)


def test_lenain_law_turns_towards_the_set_point():
    common = dict(heading_error=0.0, curvature=0.0, sideslip_rear=0.0, sideslip_front=0.0,
                  wheelbase=WHEELBASE, derivative_gain=0.7, proportional_gain=0.13)
    assert lenain_steering(lateral_error=0.5, desired_lateral_error=0.0, **common) < 0.0
    assert lenain_steering(lateral_error=-0.5, desired_lateral_error=0.0, **common) > 0.0
    # Critical damping K_p = K_d²/4: y'' + K_d y' + K_p y = 0 in distance (sign check only).
    assert 0.7**2 / 4 == pytest.approx(0.1225)


def test_lenain_law_compensates_rear_sideslip_on_a_straight_line():
    # At the set point, crabbing with ψ̃ = −β_R, the law asks for a zero yaw rate:
    # tan(δ + β_F) = tan β_R.
    beta_r, beta_f = 0.04, -0.02
    steering = lenain_steering(lateral_error=0.0, desired_lateral_error=0.0,
                               heading_error=-beta_r, curvature=0.0, sideslip_rear=beta_r,
                               sideslip_front=beta_f, wheelbase=WHEELBASE,
                               derivative_gain=0.7, proportional_gain=0.13)
    assert math.tan(steering + beta_f) == pytest.approx(math.tan(beta_r), abs=EXACT)


@pytest.mark.parametrize("curvature", [0.2, -0.1, 1e-3])
@pytest.mark.parametrize("distance", [1.0, 3.0])
def test_pure_pursuit_reaches_a_target_on_a_circle(curvature, distance):
    # A target on the circle of curvature κ tangent to the heading at O gives δ = atan(L κ).
    x_t = math.sin(curvature * distance) / curvature
    y_t = (1.0 - math.cos(curvature * distance)) / curvature
    assert pure_pursuit_steering(target_forward=x_t, target_left=y_t,
                                 wheelbase=WHEELBASE) == pytest.approx(
        math.atan(WHEELBASE * curvature), abs=1e-9)


def test_pure_pursuit_and_stanley_are_zero_on_the_path():
    assert pure_pursuit_steering(target_forward=3.0, target_left=0.0, wheelbase=WHEELBASE) == 0
    assert stanley_steering(heading_error=0.0, lateral_error=0.0, speed=1.0, gain=1.0,
                            softening=1.0) == 0.0
    assert stanley_steering(heading_error=0.0, lateral_error=0.3, speed=1.0, gain=1.0,
                            softening=1.0) < 0.0
    assert stanley_steering(heading_error=0.1, lateral_error=0.0, speed=0.0, gain=1.0,
                            softening=1.0) == pytest.approx(-0.1)


@pytest.fixture
def straight() -> Path:
    return Path.from_segments([Straight(60.0, name="L1")])


@pytest.mark.parametrize("mount_name", ["FL", "RR"])
def test_lateral_servoing_settles_o_at_minus_the_lateral_offset(straight, mount_name):
    implement = mount(mount_name)
    scenario = Scenario(path=straight, implement=implement, start_offset=1.0, plant="kinematic")
    result = simulate(scenario, LateralServoing(implement=implement))
    assert result.status == "completed"
    assert result.control.lateral_error[-1] == pytest.approx(-implement.left, abs=DISCRETE)
    assert abs(result.trace.implement_error[-1]) < DISCRETE


@pytest.mark.parametrize("controller_type", [PurePursuit, Stanley])
@pytest.mark.parametrize("mount_name", ["FL", "RR"])
def test_tool_offset_baselines_bring_the_implement_onto_a_straight_row(straight, controller_type,
                                                                       mount_name):
    implement = mount(mount_name)
    scenario = Scenario(path=straight, implement=implement, start_offset=-0.8,
                        plant="kinematic")
    result = simulate(scenario, controller_type(implement=implement, path=straight))
    assert result.status == "completed"
    assert abs(result.trace.implement_error[-1]) < DISCRETE


def test_rear_implement_first_moves_away_then_converges(straight):
    # The paper's Fig. "forme_de_la_convergence_de_eI": a rear implement must first deviate
    # from the path to converge, a front one converges directly.
    front, rear = mount("FL"), mount("RL")
    for implement, moves_away in ((front, False), (rear, True)):
        scenario = Scenario(path=straight, implement=implement, start_offset=0.5,
                            plant="kinematic")
        result = simulate(scenario, Backstepping(implement=implement))
        error = result.trace.implement_error
        assert bool(np.max(error) > 0.5 + 1e-3) == moves_away
        assert abs(error[-1]) < 0.05


def test_predictive_and_backstepping_converge_from_an_offset(straight):
    for implement in (mount("FR"), mount("RR")):
        for controller in (Backstepping(implement=implement),
                           Predictive(PREDICTIVE_PRESETS["simulation"], implement=implement)):
            scenario = Scenario(path=straight, implement=implement, start_offset=0.5,
                                start_heading_error=0.05)
            result = simulate(scenario, controller)
            assert result.status == "completed"
            assert abs(result.trace.implement_error[-1]) < 0.05


def test_lateral_servoing_options_are_checked():
    with pytest.raises(ValueError, match="reference_heading"):
        LateralServoingParams(reference_heading="estimated")
    with pytest.raises(ValueError, match="curvature_point"):
        LateralServoingParams(curvature_point="front")
    with pytest.raises(TypeError, match="LateralServoingParams"):
        LateralServoing(PREDICTIVE_PRESETS["simulation"], implement=mount("FL"))
    implement_point = LateralServoing(LateralServoingParams(curvature_point="implement"),
                                      implement=ImplementPoint(-2.0, 0.5))
    assert implement_point.preview_distance == -2.0
