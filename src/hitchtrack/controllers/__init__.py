"""Stateful controllers with the contract ``reset()`` / ``step(observation) -> Command``."""

from hitchtrack.controllers.base import (
    YAW_RATE_SOURCES,
    Controller,
    clip_steering,
    observed_gamma,
    rear_axle_pose,
)
from hitchtrack.controllers.geometric import PurePursuit, PurePursuitParams, Stanley, StanleyParams
from hitchtrack.controllers.lateral_servo import (
    LATERAL_SERVOING_PRESETS,
    REFERENCE_HEADINGS,
    LateralServoing,
    LateralServoingParams,
)
from hitchtrack.controllers.offset_point import (
    BACKSTEPPING_PRESETS,
    PREDICTIVE_PRESETS,
    Backstepping,
    BacksteppingParams,
    Predictive,
    PredictiveParams,
    backstepping_preset_for,
    predictive_preset_for,
)
from hitchtrack.controllers.preview import Preview, PreviewParams

__all__ = [
    "BACKSTEPPING_PRESETS",
    "LATERAL_SERVOING_PRESETS",
    "PREDICTIVE_PRESETS",
    "REFERENCE_HEADINGS",
    "YAW_RATE_SOURCES",
    "Backstepping",
    "BacksteppingParams",
    "Controller",
    "LateralServoing",
    "LateralServoingParams",
    "Predictive",
    "PredictiveParams",
    "Preview",
    "PreviewParams",
    "PurePursuit",
    "PurePursuitParams",
    "Stanley",
    "StanleyParams",
    "backstepping_preset_for",
    "clip_steering",
    "observed_gamma",
    "predictive_preset_for",
    "rear_axle_pose",
]
