"""Runtime defaults that must not surprise: the predictive preset by mount, curvature_ahead."""

from __future__ import annotations

import pytest

from hitchtrack.controllers import (
    PREDICTIVE_PRESETS,
    Backstepping,
    LateralServoing,
    LateralServoingParams,
    Predictive,
    PredictiveParams,
    predictive_preset_for,
)
from hitchtrack.params import ImplementPoint, mount
from hitchtrack.types import Observation


def _observation(**changes: object) -> Observation:
    values: dict[str, object] = dict(lateral_error=0.1, heading_error=0.05, curvature=0.1,
                                     speed=1.0, steering=0.0)
    values.update(changes)
    return Observation(**values)  # type: ignore[arg-type]


@pytest.mark.parametrize(("name", "preset"), [("FL", "expe2-front"), ("FR", "expe2-front"),
                                              ("RL", "expe2-rear"), ("RR", "expe2-rear")])
def test_predictive_without_params_takes_the_preset_of_its_mount(name, preset):
    controller = Predictive(implement=mount(name))
    assert predictive_preset_for(mount(name)) == preset
    assert controller.preset == preset
    assert controller.params == PREDICTIVE_PRESETS[preset]
    assert controller.preview_distance == PREDICTIVE_PRESETS[preset].horizon_length


def test_a_rear_implement_does_not_get_the_front_gains():
    rear = Predictive(implement=ImplementPoint(forward=-1.5, left=0.3))
    assert rear.params != PredictiveParams()
    assert rear.params.heading_gain == 0.8


def test_given_params_are_kept_and_no_preset_is_named():
    chosen = PREDICTIVE_PRESETS["simulation"]
    controller = Predictive(chosen, implement=mount("RR"))
    assert controller.params is chosen
    assert controller.preset is None


def test_predictive_needs_curvature_ahead():
    controller = Predictive(PredictiveParams(horizon_length=2.5), implement=mount("FL"))
    with pytest.raises(ValueError, match=r"curvature_ahead.*") as caught:
        controller.step(_observation())
    assert "preview_distance = 2.5 m" in str(caught.value)
    assert "Predictive" in str(caught.value)
    command = controller.step(_observation(curvature_ahead=0.1))
    assert command.steering == command.steering  # a number


def test_a_curvature_ahead_different_from_the_current_one_changes_the_command():
    controller = Predictive(PREDICTIVE_PRESETS["simulation"], implement=mount("FL"))
    same = controller.step(_observation(curvature_ahead=0.1)).steering
    turning = controller.step(_observation(curvature_ahead=-0.1)).steering
    assert same != turning


def test_lateral_servoing_at_the_implement_needs_curvature_ahead():
    params = LateralServoingParams(curvature_point="implement")
    controller = LateralServoing(params, implement=mount("RR"))
    assert controller.preview_distance == -2.0
    with pytest.raises(ValueError, match=r"preview_distance = -2 m.*curvature_ahead"):
        controller.step(_observation())
    controller.step(_observation(curvature_ahead=0.0))


def test_controllers_without_preview_accept_no_curvature_ahead():
    assert Backstepping(implement=mount("FL")).step(_observation()).steering == pytest.approx(
        Backstepping(implement=mount("FL")).step(_observation(curvature_ahead=0.1)).steering)
    LateralServoing(implement=mount("FL")).step(_observation())
    at_rear_axle = LateralServoing(LateralServoingParams(curvature_point="implement"),
                                   implement=ImplementPoint(0.0, 0.5))
    assert at_rear_axle.preview_distance == 0.0
    at_rear_axle.step(_observation())


@pytest.mark.parametrize(("name", "preset"), [("FL", "expe3"), ("FR", "expe3"),
                                              ("RL", "expe2-rear"), ("RR", "expe2-rear")])
def test_backstepping_without_params_takes_the_gains_of_its_mount(name, preset):
    from hitchtrack.controllers import BACKSTEPPING_PRESETS, backstepping_preset_for
    from hitchtrack.controllers.parameter_sets import field_params

    controller = Backstepping(implement=mount(name))
    assert backstepping_preset_for(mount(name)) == preset
    assert controller.preset == preset
    assert controller.params == BACKSTEPPING_PRESETS[preset]
    assert controller.params == field_params("backstepping", mount(name))


def test_backstepping_with_params_names_no_preset():
    from hitchtrack.controllers import BacksteppingParams

    chosen = BacksteppingParams(position_gain=0.3, heading_gain=1.0)
    controller = Backstepping(chosen, implement=mount("RR"))
    assert controller.preset is None and controller.params == chosen
