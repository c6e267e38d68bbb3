"""Steering actuator: first-order lag with saturation and an optional rate limit."""

from __future__ import annotations

from hitchtrack.params import SteeringActuatorParams

__all__ = ["steering_rate"]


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
    limit = params.max_angle
    target = limit if command > limit else -limit if command < -limit else command
    rate = (target - steering) / params.time_constant
    max_rate = params.max_rate
    if max_rate is not None:
        if rate > max_rate:
            return max_rate
        if rate < -max_rate:
            return -max_rate
    return rate
