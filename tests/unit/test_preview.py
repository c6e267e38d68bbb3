"""The compensated robot reference and the preview law, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.controllers import Preview, PreviewParams
from hitchtrack.laws.preview import preview_command, preview_gains
from hitchtrack.models.frames import body_point
from hitchtrack.params import ALPO, MOUNTS, ImplementPoint
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.paths.compensated import robot_reference
from hitchtrack.types import Observation

#: Steady state of the reference reached to this [m] or [1/m] (relaxation e^−n over n |I_s|).
STEADY = 1e-5
#: Discretisation of the tabulated reference (5 cm trapezoidal steps) [rad] / [m].
GRID = 2e-4

IMPLEMENTS = [*MOUNTS.values(), ImplementPoint(0.0, 0.7), ImplementPoint(0.3, -0.4),
              ImplementPoint(-3.0, 0.0)]


@pytest.mark.parametrize("implement", IMPLEMENTS, ids=lambda item: item.label())
def test_a_straight_path_gives_zero_reference_and_zero_feedforward(implement):
    path = Path.from_segments([Straight(40.0)])
    reference = robot_reference(path, implement.forward, implement.left)
    np.testing.assert_allclose(reference.table[:, :3], 0.0, atol=1e-15)
    np.testing.assert_allclose(reference.table[:, 3], 1.0, atol=1e-15)
    # The robot runs on the line offset by −I_y, and the law commands exactly 0 there.
    np.testing.assert_allclose(reference.robot_y, -implement.left, atol=1e-12)
    steering, saturated, status, curvature, course = preview_command(
        0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, implement.forward,
        implement.left, ALPO.wheelbase, ALPO.max_steering, 1.0, 0.1, 0.5, 0.9)
    assert (steering, saturated, status, curvature, course) == (0.0, False, 0, 0.0, 0.0)


@pytest.mark.parametrize("radius", [25.0, -20.0])
@pytest.mark.parametrize("implement", IMPLEMENTS, ids=lambda item: item.label())
def test_on_an_arc_the_robot_runs_on_the_compensated_arc(implement, radius):
    """(R_O − I_y)² + I_s² = R² for a left turn (mirrored for a right one)."""
    arc_length = 82.0
    path = Path.from_segments([Straight(30.0), Arc(radius=radius, angle=arc_length / abs(radius)),
                               Straight(30.0)])
    reference = robot_reference(path, implement.forward, implement.left)
    # Away from both transitions by 12 relaxation lengths (and at least 1 m).
    margin = max(1.0, 12.0 * abs(implement.forward))
    inside = (reference.sigma > 30.0 + margin) & (reference.sigma < 30.0 + arc_length - margin)
    assert inside.sum() > 10
    i_s, i_y = implement.forward, implement.left
    big = abs(radius)
    side = 1.0 if radius > 0 else -1.0  # left turn: centre on the left
    expected_radius = side * i_y + math.sqrt(big**2 - i_s**2)
    centre_x, centre_y = 30.0, side * big  # the arc's centre (path starts at the origin, east)
    distance = np.hypot(reference.robot_x[inside] - centre_x, reference.robot_y[inside] - centre_y)
    np.testing.assert_allclose(distance, expected_radius, atol=STEADY)
    np.testing.assert_allclose(reference.table[inside, 1], side / expected_radius, atol=STEADY)
    np.testing.assert_allclose(np.sin(reference.table[inside, 0]), -i_s / radius, atol=STEADY)
    # Check the closed form itself, as the issue states it, for the left turn.
    if radius > 0:
        np.testing.assert_allclose((distance - i_y) ** 2 + i_s**2, radius**2, atol=1e-4)


@pytest.mark.parametrize("implement", IMPLEMENTS, ids=lambda item: item.label())
def test_the_reference_is_a_no_slip_trajectory_holding_the_implement_on_the_path(implement):
    """O moves along its heading, advances by ds_O/dσ and turns with κ_O; I stays on the path."""
    path = Path.from_segments([Straight(15.0), Arc(radius=10.0, angle=0.9),
                               Arc(radius=-8.0, angle=0.7), Straight(15.0)])
    reference = robot_reference(path, implement.forward, implement.left, spacing=0.01)
    heading = reference.robot_heading
    x, y = reference.robot_x, reference.robot_y
    ix, iy = body_point(x, y, np.cos(heading), np.sin(heading), implement.forward,
                        implement.left)
    _, lateral = path.project_many(np.column_stack((ix, iy)))
    np.testing.assert_allclose(lateral, 0.0, atol=1e-9)
    dx, dy = np.diff(x), np.diff(y)
    chord = np.hypot(dx, dy)
    moving = chord > 1e-6
    direction = np.arctan2(dy, dx)[moving]
    middle = (0.5 * (heading[1:] + heading[:-1]))[moving]
    np.testing.assert_allclose(np.remainder(direction - middle + math.pi, 2 * math.pi) - math.pi,
                               0.0, atol=GRID)
    np.testing.assert_allclose(chord, np.diff(reference.robot_s), atol=GRID * 0.01 + 1e-6)


def test_rear_integration_runs_backward_and_front_forward():
    """A rear implement anticipates a curve (ε ≠ 0 before it), a front one never does."""
    path = Path.from_segments([Straight(30.0), Arc(radius=10.0, angle=1.0), Straight(30.0)])
    front = robot_reference(path, 2.0, 0.0)
    rear = robot_reference(path, -2.0, 0.0)
    before = (front.sigma > 20.0) & (front.sigma < 29.9)
    assert np.all(front.table[before, 0] == 0.0)
    assert np.all(np.abs(rear.table[before, 0]) > 0.0)
    assert abs(rear.at(29.9)[0]) > 0.05


def test_without_longitudinal_offset_the_robot_follows_the_offset_curve():
    path = Path.from_segments([Straight(10.0), Arc(radius=6.0, angle=1.0), Straight(10.0)])
    reference = robot_reference(path, 0.0, 0.8)
    assert np.all(reference.table[:, 0] == 0.0)
    np.testing.assert_allclose(reference.at(13.0)[1], (1 / 6.0) / (1 + 0.8 / 6.0), rtol=1e-12)


def test_gains_place_the_poles_of_the_linearised_loop():
    """Poles of e' = z + Dρ̃, z' = ρ̃, ρ̃' = (ρ̃_c − ρ̃)/ℓ: −1/ℓ and s² + 2ζωs + ω²."""
    speed, tau, omega, zeta = 1.3, 1.0, 0.6, 0.8
    for lever in (2.0, -2.0, 0.0, 0.4):
        k1, k2, k3 = preview_gains(speed, tau, omega, zeta, lever)
        lag = speed * tau
        closed = np.array([[0.0, 1.0, lever], [0.0, 0.0, 1.0],
                           [-k1 / lag, -k2 / lag, -(1.0 + k3) / lag]])
        poles = np.sort_complex(np.linalg.eigvals(closed))
        expected = np.sort_complex(np.concatenate((np.roots([1.0, 2 * zeta * omega, omega**2]),
                                                   [-1.0 / lag])))
        np.testing.assert_allclose(poles, expected, atol=1e-9)


def test_reference_spacing_and_implement_are_checked():
    path = Path.from_segments([Straight(5.0)])
    with pytest.raises(ValueError, match="spacing"):
        robot_reference(path, 1.0, 0.0, spacing=0.0)
    with pytest.raises(ValueError, match="finite"):
        robot_reference(path, math.nan, 0.0)
    with pytest.raises(ValueError, match="bandwidth"):
        PreviewParams(bandwidth=-1.0)


finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(error=finite, offset=st.floats(-math.pi, math.pi), speed=st.floats(0.0, 10.0),
       steering=st.floats(-0.73, 0.73), beta=st.floats(-0.5, 0.5), ref=st.floats(-1.3, 1.3),
       curvature=st.floats(-2.0, 2.0), nxt=st.floats(-2.0, 2.0), i_s=st.floats(-5.0, 5.0),
       i_y=st.floats(-3.0, 3.0))
def test_the_preview_law_always_returns_a_usable_steering(error, offset, speed, steering, beta,
                                                          ref, curvature, nxt, i_s, i_y):
    command = preview_command(error, offset, speed, steering, beta, -beta, ref, 0.5 * beta,
                              curvature, math.atan(ALPO.wheelbase * curvature),
                              math.atan(ALPO.wheelbase * nxt), i_s, i_y, ALPO.wheelbase,
                              ALPO.max_steering, 1.0, 0.1, 0.5, 0.9)
    assert math.isfinite(command[0]) and abs(command[0]) <= ALPO.max_steering


def test_the_controller_reports_the_implement_error_it_sees():
    path = Path.from_segments([Straight(60.0)])
    controller = Preview(implement=MOUNTS["RL"], path=path)
    # Rear axle 0.3 m left of its reference (−I_y): the implement is 0.3 m left of the path.
    command = controller.step(Observation(lateral_error=-0.5 + 0.3, heading_error=0.0,
                                          curvature=0.0, speed=1.0, steering=0.0,
                                          arc_length=30.0))
    assert command.info["implement_error"] == pytest.approx(0.3, abs=1e-12)
    assert command.info["implement_s"] == pytest.approx(28.0, abs=1e-12)
    assert command.steering < 0.0  # steer right, towards the path
