"""Every controller passes the public contract checker; broken ones are caught by it."""

from __future__ import annotations

import math

import pytest

from hitchtrack.controllers import (
    BACKSTEPPING_PRESETS,
    PREDICTIVE_PRESETS,
    Backstepping,
    BacksteppingParams,
    Predictive,
    PredictiveParams,
)
from hitchtrack.controllers.registry import CONTROLLERS, make_controller
from hitchtrack.params import MOUNTS, ImplementPoint
from hitchtrack.paths import Arc, Path, Straight, validation_path
from hitchtrack.testing import check_controller
from hitchtrack.types import Command

IMPLEMENTS = [*MOUNTS.values(), ImplementPoint(0.0, 0.0), ImplementPoint(3.0, -2.0)]


@pytest.mark.parametrize("implement", IMPLEMENTS, ids=lambda i: i.label())
# The MPC solves an NLP per tick: its cases belong to the slow tier.
@pytest.mark.parametrize("name", [pytest.param(name, marks=pytest.mark.slow) if name == "mpc"
                                  else name for name in sorted(CONTROLLERS)])
def test_registered_controllers_pass_the_contract(name, implement):
    if name == "mpc":
        pytest.importorskip("casadi")
    path = validation_path()
    if name in ("preview", "preview-adaptive"):
        # Its reference relaxes over |I_s|: straight driving is checked 25 |I_s| from curves.
        path = Path.from_segments([Straight(200.0), Arc(radius=12.0, angle=1.0),
                                   Straight(20.0)])
    check_controller(make_controller(name, implement, path=path))


@pytest.mark.parametrize("preset", sorted(PREDICTIVE_PRESETS))
def test_predictive_presets_pass_the_contract(preset):
    check_controller(Predictive(PREDICTIVE_PRESETS[preset], implement=MOUNTS["RR"]))
    gyro = PredictiveParams(**{**PREDICTIVE_PRESETS[preset].__dict__, "yaw_rate_source": "gyro"})
    check_controller(Predictive(gyro, implement=MOUNTS["FL"]))


@pytest.mark.parametrize("preset", sorted(BACKSTEPPING_PRESETS))
def test_backstepping_presets_pass_the_contract(preset):
    check_controller(Backstepping(BACKSTEPPING_PRESETS[preset], implement=MOUNTS["FR"]))


class _Biased(Backstepping):
    def step(self, observation):
        command = super().step(observation)
        return Command(steering=command.steering + 0.01)


class _Unclipped(Backstepping):
    def step(self, observation):
        command = super().step(observation)
        return Command(steering=3.0 * command.steering)


class _Stateful(Backstepping):
    """Keeps a counter that reset() does not clear."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.count = 0

    def step(self, observation):
        self.count += 1
        command = super().step(observation)
        scaled = command.steering * (1.0 - 1e-3 * min(self.count, 500))
        return Command(steering=scaled)


class _NaNAccepting(Backstepping):
    def step(self, observation):
        if math.isnan(observation.lateral_error):
            return Command(steering=0.0)
        return super().step(observation)


class _WrongReturn(Backstepping):
    def step(self, observation):
        return super().step(observation).steering


@pytest.mark.parametrize(
    "broken, message",
    [
        (_Biased, "straight path"),
        (_Unclipped, "outside"),
        (_Stateful, "reset"),
        (_NaNAccepting, "NaN"),
        (_WrongReturn, "Command"),
    ],
)
def test_checker_catches_broken_controllers(broken, message):
    with pytest.raises(AssertionError, match=message):
        check_controller(broken(BacksteppingParams(), implement=MOUNTS["RL"]))


@pytest.mark.parametrize(
    "factory, message",
    [
        (lambda: PredictiveParams(horizon_length=0.0), "horizon_length"),
        (lambda: PredictiveParams(horizon_points=0), "horizon_points"),
        (lambda: PredictiveParams(convergence_rate=-1.0), "convergence_rate"),
        (lambda: PredictiveParams(yaw_rate_source="imu"), "yaw_rate_source"),
        (lambda: BacksteppingParams(position_gain=0.0), "position_gain"),
        (lambda: BacksteppingParams(heading_gain=math.inf), "heading_gain"),
    ],
)
def test_parameters_are_checked(factory, message):
    with pytest.raises(ValueError, match=message):
        factory()


def test_horizon_points_must_be_an_integer():
    with pytest.raises(TypeError, match="horizon_points"):
        PredictiveParams(horizon_points=10.0)
