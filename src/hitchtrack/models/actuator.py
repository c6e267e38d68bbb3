"""Steering actuator: first-order lag with saturation, rate limit, dead zone and sensor offset.

The actuator acts on the error between the (delayed, clipped) command and the *measured*
angle δ_m = δ + offset, through a continuous dead zone of half-width b::

    e = clip(δ_c(t − T_d), ±max_angle) − (δ + offset)
    dδ/dt = clip(dz(e, b) / τ, ±max_rate),    dz(e, b) = sign(e) · max(|e| − b, 0)

:func:`actuator_rate_kernel` is that equation; :func:`actuator_response` integrates it over a
logged sequence of held commands with the dead time handled exactly (the integration is split
at every instant a delayed command takes effect), which is what identification fits.
"""

from __future__ import annotations

import math

import numpy as np

from hitchtrack._compiled import compiled
from hitchtrack.laws._numeric import kernel
from hitchtrack.params import SteeringActuatorParams

__all__ = ["actuator_rate_kernel", "actuator_response", "steering_rate", "steering_rate_kernel"]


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
    return actuator_rate_kernel(steering, command, params.max_angle, params.time_constant,
                                params.rate_limit, params.deadband, params.sensor_offset)


@kernel
def steering_rate_kernel(steering: float, command: float, max_angle: float,
                         time_constant: float, max_rate: float) -> float:
    """:func:`actuator_rate_kernel` without dead zone and sensor offset (the paper's lag)."""
    return actuator_rate_kernel(steering, command, max_angle, time_constant, max_rate, 0.0, 0.0)


@kernel
def actuator_rate_kernel(steering: float, command: float, max_angle: float,
                         time_constant: float, max_rate: float, deadband: float,
                         offset: float) -> float:
    """dδ/dt [rad/s] of the wheel angle δ [rad] under the command reaching the actuator [rad].

    ``max_rate = inf`` for no rate limit; ``deadband`` [rad] ≥ 0; ``offset`` [rad] is the
    steering sensor's error (the actuator closes its loop on δ + offset). With
    ``deadband = offset = 0`` it is exactly ``clip((clip(δ_c) − δ)/τ, ±max_rate)``.
    """
    target = max_angle if command > max_angle else -max_angle if command < -max_angle else command
    error = target - (steering + offset)
    if error > deadband:
        error = error - deadband
    elif error < -deadband:
        error = error + deadband
    else:
        error = 0.0 * error
    rate = error / time_constant
    if rate > max_rate:
        return max_rate
    if rate < -max_rate:
        return -max_rate
    return rate


#: Largest integration step of :func:`actuator_response` [s].
RESPONSE_STEP = 0.005


@kernel
def _advance(steering: float, command: float, duration: float, max_angle: float,
             time_constant: float, max_rate: float, deadband: float, offset: float) -> float:
    """δ after ``duration`` [s] with ``command`` held: RK4 steps of at most RESPONSE_STEP."""
    if duration <= 0.0:
        return steering
    count = math.ceil(duration / RESPONSE_STEP)
    h = duration / count
    for _ in range(count):
        k1 = actuator_rate_kernel(steering, command, max_angle, time_constant, max_rate,
                                  deadband, offset)
        k2 = actuator_rate_kernel(steering + 0.5 * h * k1, command, max_angle, time_constant,
                                  max_rate, deadband, offset)
        k3 = actuator_rate_kernel(steering + 0.5 * h * k2, command, max_angle, time_constant,
                                  max_rate, deadband, offset)
        k4 = actuator_rate_kernel(steering + h * k3, command, max_angle, time_constant,
                                  max_rate, deadband, offset)
        steering = steering + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return steering


def _response(times: np.ndarray, commands: np.ndarray, initial: float, before: float,
              max_angle: float, time_constant: float, max_rate: float, dead_time: float,
              deadband: float, offset: float, out: np.ndarray) -> None:
    """Fill ``out`` with the measured angle at ``times`` (see :func:`actuator_response`)."""
    n = times.shape[0]
    steering = initial - offset
    t = times[0]
    effective = before  # the command reaching the actuator now
    arrival = 0  # index of the next command to reach the actuator
    out[0] = initial
    for k in range(1, n):
        stop = times[k]
        # Commands sent at times[j] reach the actuator at times[j] + dead_time.
        while arrival < n and times[arrival] + dead_time <= stop:
            when = times[arrival] + dead_time
            if when > t:
                steering = _advance(steering, effective, when - t, max_angle, time_constant,
                                    max_rate, deadband, offset)
                t = when
            effective = commands[arrival]
            arrival += 1
        steering = _advance(steering, effective, stop - t, max_angle, time_constant, max_rate,
                            deadband, offset)
        t = stop
        out[k] = steering + offset


_compiled_response = compiled(_response)


def actuator_response(times: np.ndarray, commands: np.ndarray, params: SteeringActuatorParams,
                      *, initial: float, before: float | None = None) -> np.ndarray:
    """The measured steering angle at ``times`` for commands sent at ``times``, held.

    Parameters
    ----------
    times : ndarray
        Increasing instants at which the commands are sent and the angle is read [s].
    commands : ndarray
        ``commands[k]`` is sent at ``times[k]`` and held until the next one [rad]; it reaches
        the actuator ``params.dead_time`` later.
    params : SteeringActuatorParams
        The actuator (lag, saturation, rate limit, dead time, dead zone, sensor offset).
    initial : float
        Measured angle at ``times[0]`` [rad].
    before : float, optional
        Command acting before the first sent one arrives [rad]; ``initial`` (at rest) by
        default.

    Returns
    -------
    ndarray
        Measured angle δ_m = δ + offset at each time [rad]; ``out[k]`` is read just before
        ``commands[k]`` is sent.

    Raises
    ------
    ValueError
        For arrays of different lengths, fewer than two samples or times that do not increase.
    """
    times = np.ascontiguousarray(times, dtype=float)
    commands = np.ascontiguousarray(commands, dtype=float)
    if times.ndim != 1 or times.shape != commands.shape or times.size < 2:
        raise ValueError("times and commands must be 1-D arrays of the same length >= 2")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(commands))):
        raise ValueError("times and commands must be finite")
    if not np.all(np.diff(times) > 0.0):
        raise ValueError("times must increase strictly")
    out = np.empty_like(times)
    _compiled_response(times, commands, float(initial),
                       float(initial if before is None else before), params.max_angle,
                       params.time_constant, params.rate_limit, params.dead_time,
                       params.deadband, params.sensor_offset, out)
    return out
