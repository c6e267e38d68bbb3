"""The closed-form controllers' whole step, as scalar kernels: measurements in, steering out.

Each function chains the paper's equations exactly as one controller tick does — e_I (eq.
RelationEcart), γ (eq. defalphagamma, or from the gyro), the desired heading error of stage S1
(eq. Step01 or PredictiveControlLaw3/optimal_psi) or the lateral set-point y_d, the steering of
stage S2 (eq. ControlLawB) or of Lenain's law — and clips the result to the steering range.
They take and return plain floats (scalar only, never vectorised), so that the runtime
controllers (:mod:`hitchtrack.controllers`) and the compiled batch engine
(:mod:`hitchtrack.simulation.batch`) run the same code.
"""

from __future__ import annotations

import math

from hitchtrack.laws._numeric import kernel
from hitchtrack.laws.backstepping import backstepping_heading_kernel, steering_for_heading_kernel
from hitchtrack.laws.lateral_servo import desired_lateral_offset_kernel, lenain_steering_kernel
from hitchtrack.laws.offset import (
    gyro_heading_rate_ratio_kernel,
    h5_ratio,
    heading_rate_ratio_kernel,
    implement_error_kernel,
)
from hitchtrack.laws.predictive import predictive_heading_kernel

__all__ = [
    "GYRO_MIN_SPEED",
    "REFERENCE_HEADING_CODES",
    "backstepping_command",
    "clip_steering",
    "heading_rate_for",
    "lateral_servoing_command",
    "predictive_command",
]

#: Below this speed [m/s] a gyro-based γ is meaningless and the steering model is used instead.
GYRO_MIN_SPEED = 0.1

#: Codes of the lateral-servoing reference heading ψ̃* (see
#: :data:`hitchtrack.controllers.lateral_servo.REFERENCE_HEADINGS`).
REFERENCE_HEADING_CODES = {"steady": 0, "zero": 1, "measured": 2}


@kernel
def clip_steering(steering: float, limit: float) -> tuple[float, bool]:
    """Clip a steering angle to ``±limit`` [rad] and say whether it was clipped.

    A non-finite input becomes 0 with ``saturated = True``, so the output is always a usable
    angle. The closed-form laws keep their denominators away from zero, but extreme finite
    inputs (tan near ±π/2, huge curvatures) can still overflow to ±inf or NaN: this is where
    that is caught.
    """
    if not math.isfinite(steering):
        return 0.0, True
    if steering > limit:
        return limit, True
    if steering < -limit:
        return -limit, True
    return steering, False


@kernel
def heading_rate_for(use_gyro: bool, yaw_rate: float, speed: float, steering: float,
                     sideslip_rear: float, sideslip_front: float, wheelbase: float,
                     curvature: float, heading_error: float, lateral_error: float) -> float:
    """γ = ψ̃̇/v [1/m], from the gyro or from the steering model (eq. defalphagamma).

    The gyro is used when ``use_gyro`` and |v| ≥ :data:`GYRO_MIN_SPEED`; otherwise the
    measured steering angle and the sideslip estimates are.
    """
    if use_gyro and math.fabs(speed) >= GYRO_MIN_SPEED:
        return gyro_heading_rate_ratio_kernel(yaw_rate, speed, curvature, heading_error,
                                              lateral_error)
    return heading_rate_ratio_kernel(steering, sideslip_rear, sideslip_front, wheelbase,
                                     curvature, heading_error, lateral_error)


@kernel
def _implement_state(lateral_error: float, heading_error: float, curvature: float,
                     speed: float, steering: float, sideslip_rear: float,
                     sideslip_front: float, yaw_rate: float, use_gyro: bool,
                     implement_forward: float, implement_left: float, wheelbase: float
                     ) -> tuple[bool, float, float]:
    """(H5 holds, e_I [m], γ [1/m]): what both offset-point laws start from."""
    if h5_ratio(curvature, implement_forward, implement_left) >= 1.0:
        return False, math.nan, math.nan
    error = implement_error_kernel(lateral_error, heading_error, curvature, implement_forward,
                                   implement_left)
    gamma = heading_rate_for(use_gyro, yaw_rate, speed, steering, sideslip_rear,
                             sideslip_front, wheelbase, curvature, heading_error, lateral_error)
    return True, error, gamma


@kernel
def predictive_command(lateral_error: float, heading_error: float, curvature: float,
                       curvature_ahead: float, speed: float, steering: float,
                       sideslip_rear: float, sideslip_front: float, yaw_rate: float,
                       use_gyro: bool, implement_forward: float, implement_left: float,
                       wheelbase: float, max_steering: float, sigma1: float, sigma2: float,
                       sigma3: float, sigma_e: float, heading_gain: float
                       ) -> tuple[float, bool, float, float, bool]:
    """One tick of the predictive law.

    Eqs. RelationEcart, PredictiveControlLaw3, optimal_psi and ControlLawB.

    Returns
    -------
    tuple
        ``(steering [rad], saturated, e_I [m], ψ̃_d [rad], h5_holds)``; when H5 fails
        (``h5_holds`` False) the law is undefined and the steering is 0 with saturated True.
    """
    h5, error, gamma = _implement_state(lateral_error, heading_error, curvature, speed,
                                        steering, sideslip_rear, sideslip_front, yaw_rate,
                                        use_gyro, implement_forward, implement_left, wheelbase)
    if not h5:
        return 0.0, True, math.nan, math.nan, False
    gamma_ahead = heading_rate_for(use_gyro, yaw_rate, speed, steering, sideslip_rear,
                                   sideslip_front, wheelbase, curvature_ahead, heading_error,
                                   lateral_error)
    desired = predictive_heading_kernel(error, lateral_error, heading_error, curvature,
                                        curvature_ahead, gamma, gamma_ahead, sideslip_rear,
                                        implement_left, sigma1, sigma2, sigma3, sigma_e)
    command = steering_for_heading_kernel(heading_error, desired, lateral_error, curvature,
                                          sideslip_rear, sideslip_front, wheelbase,
                                          heading_gain)
    clipped, saturated = clip_steering(command, max_steering)
    return clipped, saturated, error, desired, True


@kernel
def backstepping_command(lateral_error: float, heading_error: float, curvature: float,
                         speed: float, steering: float, sideslip_rear: float,
                         sideslip_front: float, yaw_rate: float, use_gyro: bool,
                         implement_forward: float, implement_left: float, wheelbase: float,
                         max_steering: float, position_gain: float, heading_gain: float
                         ) -> tuple[float, bool, float, float, bool]:
    """One tick of two-stage backstepping: eqs. RelationEcart, Step01, ControlLawB.

    Returns
    -------
    tuple
        As :func:`predictive_command`.
    """
    h5, error, gamma = _implement_state(lateral_error, heading_error, curvature, speed,
                                        steering, sideslip_rear, sideslip_front, yaw_rate,
                                        use_gyro, implement_forward, implement_left, wheelbase)
    if not h5:
        return 0.0, True, math.nan, math.nan, False
    desired = backstepping_heading_kernel(error, lateral_error, curvature, gamma, sideslip_rear,
                                          implement_left, position_gain)
    command = steering_for_heading_kernel(heading_error, desired, lateral_error, curvature,
                                          sideslip_rear, sideslip_front, wheelbase,
                                          heading_gain)
    clipped, saturated = clip_steering(command, max_steering)
    return clipped, saturated, error, desired, True


@kernel
def lateral_servoing_command(lateral_error: float, heading_error: float, curvature: float,
                             geometry_curvature: float, sideslip_rear: float,
                             sideslip_front: float, implement_forward: float,
                             implement_left: float, wheelbase: float, max_steering: float,
                             reference_code: int, derivative_gain: float,
                             proportional_gain: float) -> tuple[float, bool, float]:
    """One tick of lateral offset servoing: y_d, then Lenain's law for the rear-axle centre.

    ``geometry_curvature`` is the curvature of y_d's geometry (at O's match or at the
    implement); ``reference_code`` picks ψ̃* (:data:`REFERENCE_HEADING_CODES`).

    Returns
    -------
    tuple
        ``(steering [rad], saturated, y_d [m])``.
    """
    if reference_code == 0:
        reference = -sideslip_rear
    elif reference_code == 1:
        reference = 0.0
    else:
        reference = heading_error
    target = desired_lateral_offset_kernel(geometry_curvature, implement_forward,
                                           implement_left, reference)
    command = lenain_steering_kernel(lateral_error, target, heading_error, curvature,
                                     sideslip_rear, sideslip_front, wheelbase, derivative_gain,
                                     proportional_gain)
    clipped, saturated = clip_steering(command, max_steering)
    return clipped, saturated, target
