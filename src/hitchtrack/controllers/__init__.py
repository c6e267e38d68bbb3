"""Stateful controllers with the contract ``reset()`` / ``step(observation) -> Command``."""

from hitchtrack.controllers.base import YAW_RATE_SOURCES, Controller, clip_steering, observed_gamma
from hitchtrack.controllers.offset_point import (
    BACKSTEPPING_PRESETS,
    PREDICTIVE_PRESETS,
    Backstepping,
    BacksteppingParams,
    Predictive,
    PredictiveParams,
)

__all__ = [
    "BACKSTEPPING_PRESETS",
    "PREDICTIVE_PRESETS",
    "YAW_RATE_SOURCES",
    "Backstepping",
    "BacksteppingParams",
    "Controller",
    "Predictive",
    "PredictiveParams",
    "clip_steering",
    "observed_gamma",
]
