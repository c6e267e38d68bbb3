"""Steering actuator: first-order lag with saturation and an optional rate limit."""

from __future__ import annotations

import math

from hitchtrack.laws._numeric import kernel
from hitchtrack.params import SteeringActuatorParams

__all__ = ["steering_rate", "steering_rate_kernel"]


def steering_rate(steering: float, command: float, params: SteeringActuatorParams) -> float:
    """Rate of the actual steering angle, dδ/dt [rad/s].

    ``dδ/dt = clip((clip(δ_c, ±max_angle) − δ) / τ, ±max_rate)``.

    Parameters
    ----------
    steering : float
        Actual wheel angle δ [rad].
    command : float
        Commanded angle δ_c [rad]; clipped to ``±params.max_angle`` first.
    params : SteeringActuatorParams
        Time constant, saturation and optional rate limit.

    Returns
    -------
    float
        dδ/dt [rad/s].
    """
    max_rate = params.max_rate
    return steering_rate_kernel(steering, command, params.max_angle, params.time_constant,
                                math.inf if max_rate is None else max_rate)


@kernel
def steering_rate_kernel(steering: float, command: float, max_angle: float,
                         time_constant: float, max_rate: float) -> float:
    """Scalar kernel of :func:`steering_rate` (``max_rate = inf`` for no rate limit)."""
    target = max_angle if command > max_angle else -max_angle if command < -max_angle else command
    rate = (target - steering) / time_constant
    if rate > max_rate:
        return max_rate
    if rate < -max_rate:
        return -max_rate
    return rate
