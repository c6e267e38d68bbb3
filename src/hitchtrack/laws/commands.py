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
    "COMMAND_STATUS_CODES",
    "GYRO_MIN_SPEED",
    "REFERENCE_HEADING_CODES",
    "SINGULARITY_MARGIN",
    "backstepping_command",
    "clip_steering",
    "finish_command",
    "heading_rate_for",
    "lateral_servoing_command",
    "predictive_command",
]

#: Below this speed [m/s] a gyro-based γ is meaningless and the steering model is used instead.
GYRO_MIN_SPEED = 0.1

#: Status codes the command kernels return, in the order of
#: :data:`hitchtrack.types.COMMAND_STATUSES` (the code is the index of the status name).
STATUS_OK = 0
STATUS_SATURATED = 1
STATUS_NON_FINITE = 2
STATUS_SINGULAR = 3
#: Status name → code.
COMMAND_STATUS_CODES = {"ok": STATUS_OK, "saturated": STATUS_SATURATED,
                        "non-finite": STATUS_NON_FINITE, "singular": STATUS_SINGULAR}
#: A command is reported ``"singular"`` when the cosine of the heading error (of the course
#: ψ̃ + β_R for lateral servoing) is smaller than this in magnitude (|ψ̃| within 5.7° of
#: ±π/2), or α = 1 − c y is smaller than this (O near or beyond the centre of curvature).
#: Dimensionless. There the laws' steering scales with cos ψ̃ (or the Frenet frame folds) and
#: goes to 0 whatever the error: the Frenet laws cannot bring the robot back and a supervisor
#: must take over.
SINGULARITY_MARGIN = 0.1

#: Codes of the lateral-servoing reference heading ψ̃* (see
#: :data:`hitchtrack.controllers.lateral_servo.REFERENCE_HEADINGS`).
REFERENCE_HEADING_CODES = {"steady": 0, "zero": 1, "measured": 2}


@kernel
def clip_steering(steering: float, limit: float) -> tuple[float, bool]:
    """Clip a steering angle to ``±limit`` [rad] and say whether it was clipped.

    A non-finite input becomes 0 with ``saturated = True``, so the output is always a usable
    angle. The closed-form laws keep their denominators away from zero, but finite
    observations can still make them overflow to ±inf or NaN (tan of an angle near ±π/2,
    huge curvatures or errors): this is where that is caught, and :func:`finish_command`
    reports it as the status ``"non-finite"`` rather than as a plain saturation.
    """
    if not math.isfinite(steering):
        return 0.0, True
    if steering > limit:
        return limit, True
    if steering < -limit:
        return -limit, True
    return steering, False


@kernel
def finish_command(steering: float, limit: float, singular: bool) -> tuple[float, bool, int]:
    """Clip a law's steering [rad] to ``±limit`` [rad] and give the tick's status code.

    Returns
    -------
    tuple
        ``(steering [rad], saturated, status code)``: :data:`STATUS_NON_FINITE` when the law's
        output is NaN or infinite (the steering is then 0), else :data:`STATUS_SINGULAR` when
        ``singular``, else :data:`STATUS_SATURATED` when clipped, else :data:`STATUS_OK`.
    """
    clipped, saturated = clip_steering(steering, limit)
    if not math.isfinite(steering):
        return clipped, saturated, STATUS_NON_FINITE
    if singular:
        return clipped, saturated, STATUS_SINGULAR
    if saturated:
        return clipped, saturated, STATUS_SATURATED
    return clipped, saturated, STATUS_OK


@kernel
def near_frenet_singularity(heading_error: float, curvature: float,
                            lateral_error: float) -> bool:
    """Whether |cos ψ̃| or α = 1 − c y is below :data:`SINGULARITY_MARGIN`."""
    return (math.fabs(math.cos(heading_error)) < SINGULARITY_MARGIN
            or 1.0 - curvature * lateral_error < SINGULARITY_MARGIN)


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
                       ) -> tuple[float, bool, int, float, float, bool]:
    """One tick of the predictive law.

    Eqs. RelationEcart, PredictiveControlLaw3, optimal_psi and ControlLawB.

    Returns
    -------
    tuple
        ``(steering [rad], saturated, status code, e_I [m], ψ̃_d [rad], h5_holds)``, the
        status as :func:`finish_command` gives it (singular near ψ̃ = ±π/2 or α = 0); when H5
        fails (``h5_holds`` False) the law is undefined and the steering is 0 with saturated
        True and the status non-finite.
    """
    h5, error, gamma = _implement_state(lateral_error, heading_error, curvature, speed,
                                        steering, sideslip_rear, sideslip_front, yaw_rate,
                                        use_gyro, implement_forward, implement_left, wheelbase)
    if not h5:
        return 0.0, True, STATUS_NON_FINITE, math.nan, math.nan, False
    gamma_ahead = heading_rate_for(use_gyro, yaw_rate, speed, steering, sideslip_rear,
                                   sideslip_front, wheelbase, curvature_ahead, heading_error,
                                   lateral_error)
    desired = predictive_heading_kernel(error, lateral_error, heading_error, curvature,
                                        curvature_ahead, gamma, gamma_ahead, sideslip_rear,
                                        implement_left, sigma1, sigma2, sigma3, sigma_e)
    command = steering_for_heading_kernel(heading_error, desired, lateral_error, curvature,
                                          sideslip_rear, sideslip_front, wheelbase,
                                          heading_gain)
    clipped, saturated, status = finish_command(
        command, max_steering, near_frenet_singularity(heading_error, curvature, lateral_error))
    return clipped, saturated, status, error, desired, True


@kernel
def backstepping_command(lateral_error: float, heading_error: float, curvature: float,
                         speed: float, steering: float, sideslip_rear: float,
                         sideslip_front: float, yaw_rate: float, use_gyro: bool,
                         implement_forward: float, implement_left: float, wheelbase: float,
                         max_steering: float, position_gain: float, heading_gain: float
                         ) -> tuple[float, bool, int, float, float, bool]:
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
        return 0.0, True, STATUS_NON_FINITE, math.nan, math.nan, False
    desired = backstepping_heading_kernel(error, lateral_error, curvature, gamma, sideslip_rear,
                                          implement_left, position_gain)
    command = steering_for_heading_kernel(heading_error, desired, lateral_error, curvature,
                                          sideslip_rear, sideslip_front, wheelbase,
                                          heading_gain)
    clipped, saturated, status = finish_command(
        command, max_steering, near_frenet_singularity(heading_error, curvature, lateral_error))
    return clipped, saturated, status, error, desired, True


@kernel
def lateral_servoing_command(lateral_error: float, heading_error: float, curvature: float,
                             geometry_curvature: float, sideslip_rear: float,
                             sideslip_front: float, implement_forward: float,
                             implement_left: float, wheelbase: float, max_steering: float,
                             reference_code: int, derivative_gain: float,
                             proportional_gain: float) -> tuple[float, bool, int, float]:
    """One tick of lateral offset servoing: y_d, then Lenain's law for the rear-axle centre.

    ``geometry_curvature`` is the curvature of y_d's geometry (at O's match or at the
    implement); ``reference_code`` picks ψ̃* (:data:`REFERENCE_HEADING_CODES`).

    Returns
    -------
    tuple
        ``(steering [rad], saturated, status code, y_d [m])``, the status as
        :func:`finish_command` gives it (singular when the course ψ̃ + β_R is near ±π/2 or
        α near 0).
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
    clipped, saturated, status = finish_command(
        command, max_steering,
        near_frenet_singularity(heading_error + sideslip_rear, curvature, lateral_error))
    return clipped, saturated, status, target
