"""Vehicle models: pure derivatives ``derivative(t, x, u)`` with state maps; no integration here."""

from hitchtrack.models.actuator import steering_rate
from hitchtrack.models.base import Plant
from hitchtrack.models.dynamic import DynamicBicycle, DynamicState
from hitchtrack.models.frames import body_point
from hitchtrack.models.kinematic import KinematicBicycle, KinematicState

__all__ = [
    "DynamicBicycle",
    "DynamicState",
    "KinematicBicycle",
    "KinematicState",
    "Plant",
    "body_point",
    "steering_rate",
]
