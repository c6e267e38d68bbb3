"""The sideslip-aware robot reference and the online sideslip fit of the preview controller."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.controllers.preview import (
    MAX_SLIP_SCALE,
    MIN_SLIP_SCALE,
    SLIP_STATE_SIZE,
    PreviewParams,
    preview_reference,
    sideslip_fit,
)
from hitchtrack.models.dynamic import DynamicBicycle, quasi_steady_sideslip_gains
from hitchtrack.params import ALPO, MOUNTS, TerrainParams
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.paths.compensated import DESIGN_SPEED, robot_reference
from hitchtrack.simulation.integrators import rk4_step

#: The quasi-steady model leaves out β̇ and the small-angle terms (cos δ of the front force):
#: relative error allowed on a steady turn of the dynamic plant (3 % at δ = 0.25 rad).
QUASI_STEADY = 0.05
#: The sideslip channels come from the reference of the fixed point's previous pass.
FIXED_POINT = 1e-5
#: The table is linear in v² about the design speed (1 m/s): relative error of the sideslip
#: channels at 2 m/s, where the reference's curvature has moved by ≈ 4 × its change at 1 m/s.
LINEARISED = 5e-3
#: Steady state of the sideslip-aware reference reached to this [rad] (relaxation e^−12).
STEADY = 1e-5


@pytest.mark.parametrize("stiffness", [7500.0, 3000.0])
@pytest.mark.parametrize("steering", [0.15, -0.25])
def test_the_quasi_steady_sideslip_is_the_dynamic_plants_steady_turn(stiffness, steering):
    speed = 1.5
    plant = DynamicBicycle(speed=speed, terrain=TerrainParams(stiffness, stiffness))
    state = plant.initial_state(0.0, 0.0, 0.0, steering=steering)
    for step in range(4000):  # 40 s at 10 ms: the yaw and lateral modes have settled
        state = rk4_step(plant.derivative, step * 0.01, state, steering, 0.01)
    rear, front = plant.sideslip(state)
    # The curvature of the rear-axle centre's path: yaw rate over its speed.
    curvature = plant.yaw_rate(state) * math.cos(rear) / speed
    gains = quasi_steady_sideslip_gains(ALPO, stiffness, stiffness)
    assert rear == pytest.approx(speed**2 * gains[0] * curvature, rel=QUASI_STEADY)
    assert front == pytest.approx(speed**2 * gains[2] * curvature, rel=QUASI_STEADY)
    assert rear * curvature < 0.0  # the rear drifts out of the turn (docs/conventions.md)


def test_gains_reject_a_stiffness_that_is_not_positive():
    with pytest.raises(ValueError, match="stiffness_rear"):
        quasi_steady_sideslip_gains(ALPO, 7500.0, 0.0)


@pytest.mark.parametrize("implement", list(MOUNTS.values()), ids=lambda item: item.label())
@pytest.mark.parametrize("speed", [1.0, 2.0])
def test_on_an_arc_the_course_holds_the_implement_on_the_path(implement, speed):
    """Steady state of dε/dσ = −sin(ε + β)/(I_s cos β + I_y sin β) − κ: sin(ε + β) = −Λ κ."""
    radius = 12.0
    path = Path.from_segments([Straight(30.0), Arc(radius=radius, angle=80.0 / radius),
                               Straight(30.0)])
    gains = quasi_steady_sideslip_gains(ALPO, 7500.0, 7500.0)
    reference = robot_reference(path, implement.forward, implement.left, sideslip_gains=gains)
    channels = reference.channels(speed)
    margin = 12.0 * abs(implement.forward)
    inside = (reference.sigma > 30.0 + margin) & (reference.sigma < 110.0 - margin)
    offset, curvature, _, _, rear, front = channels[inside].T
    # The sideslip channels are the model's on the reference's own curvature ...
    rtol = FIXED_POINT if speed == DESIGN_SPEED else LINEARISED
    np.testing.assert_allclose(rear, speed**2 * gains[0] * curvature, rtol=rtol)
    np.testing.assert_allclose(front, speed**2 * gains[2] * curvature, rtol=rtol)
    # ... and the course ε + β_R satisfies the steady state with the lever seen from the course
    # (to first order in v²: the table is linear in v²).
    lever = implement.forward * np.cos(rear) + implement.left * np.sin(rear)
    expected = -np.arcsin(lever / radius)
    tolerance = STEADY + 2.0 * np.max(np.abs(rear)) ** 2
    np.testing.assert_allclose(offset + rear, expected, atol=tolerance)
    assert np.max(np.abs(rear)) > 1e-3  # the sideslip is not negligible at these speeds


def test_without_gains_or_at_zero_speed_the_reference_ignores_sideslip():
    path = Path.from_segments([Straight(20.0), Arc(radius=10.0, angle=1.0), Straight(20.0)])
    plain = robot_reference(path, -2.0, 0.5)
    gains = quasi_steady_sideslip_gains(ALPO, 7500.0, 7500.0)
    slipped = robot_reference(path, -2.0, 0.5, sideslip_gains=gains)
    np.testing.assert_array_equal(plain.table[:, 6:], 0.0)
    np.testing.assert_array_equal(slipped.channels(0.0), plain.channels(0.0))
    assert np.max(np.abs(slipped.table[:, 6:])) > 1e-3
    params = PreviewParams(predict_sideslip=False)
    off = preview_reference(path, MOUNTS["RR"], ALPO, params)
    np.testing.assert_array_equal(off.table[:, 6:], 0.0)


def test_the_fit_recovers_the_scale_and_the_biases():
    state = np.zeros(SLIP_STATE_SIZE)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        predicted = rng.uniform(-0.02, 0.02)
        scale, bias_rear, bias_front = sideslip_fit(
            state, predicted, 0.8 * predicted, 2.5 * predicted + 0.01,
            2.5 * 0.8 * predicted - 0.004, math.exp(-0.1 / 20.0), True)
    assert scale == pytest.approx(2.5, rel=1e-3)
    assert bias_rear == pytest.approx(0.01, abs=1e-5)
    assert bias_front == pytest.approx(-0.004, abs=1e-5)
    # Without adapting the scale only the biases move.
    state[:] = 0.0
    scale, bias_rear, _ = sideslip_fit(state, 0.01, 0.0, 0.03, 0.0, 0.9, False)
    assert (scale, bias_rear) == (1.0, pytest.approx(0.02))


def test_without_memory_the_observed_sideslip_is_taken_as_it_is():
    state = np.zeros(SLIP_STATE_SIZE)
    for predicted, observed in ((0.01, 0.03), (-0.02, 0.005)):
        scale, bias_rear, bias_front = sideslip_fit(state, predicted, predicted, observed,
                                                    -observed, 0.0, True)
        assert scale == 1.0
        assert predicted + bias_rear == pytest.approx(observed, abs=1e-15)
        assert predicted + bias_front == pytest.approx(-observed, abs=1e-15)


def test_a_non_finite_sample_leaves_the_fit_unchanged():
    state = np.zeros(SLIP_STATE_SIZE)
    first = sideslip_fit(state, 0.01, 0.01, 0.02, 0.02, 0.99, True)
    kept = state.copy()
    second = sideslip_fit(state, math.nan, 0.01, 0.02, 0.02, 0.99, True)
    np.testing.assert_array_equal(state, kept)
    assert second == first


finite_slip = st.floats(-0.3, 0.3, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(samples=st.lists(st.tuples(finite_slip, finite_slip, finite_slip, finite_slip),
                        min_size=1, max_size=60),
       decay=st.floats(0.0, 0.999), adapt=st.booleans())
def test_the_fitted_scale_stays_in_its_range(samples, decay, adapt):
    state = np.zeros(SLIP_STATE_SIZE)
    for sample in samples:
        scale, bias_rear, bias_front = sideslip_fit(state, *sample, decay, adapt)
        assert MIN_SLIP_SCALE <= scale <= MAX_SLIP_SCALE
        assert math.isfinite(bias_rear) and math.isfinite(bias_front)


def test_sideslip_parameters_are_checked():
    with pytest.raises(ValueError, match="cornering_stiffness_rear"):
        PreviewParams(cornering_stiffness_rear=-1.0)
    with pytest.raises(ValueError, match="sideslip_memory"):
        PreviewParams(sideslip_memory=-1.0)
    with pytest.raises(TypeError, match="predict_sideslip"):
        PreviewParams(predict_sideslip=1)  # type: ignore[arg-type]
    assert PreviewParams(sideslip_memory=0.0).memory_decay == 0.0
