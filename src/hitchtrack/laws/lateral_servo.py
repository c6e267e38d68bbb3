"""Lateral offset servoing of the rear-axle centre (the paper's first baseline).

The implement is kept on the path indirectly: the rear-axle centre O is servoed to a desired
lateral deviation y_d that puts I on the path (paper, APPROACH §B.1 and Fig.
"directe_control_scheme"), with Lenain's sliding-aware path-tracking law for O
(``Lenain2004AdaptiveAP``; theory notes §2, the chained-form law of Samson with the sideslip
angles β_R, β_F fed in).
"""

from __future__ import annotations

import math
from typing import Any

from hitchtrack.laws._numeric import evaluate, guard, kernel
from hitchtrack.laws.offset import lever_correction

__all__ = ["desired_lateral_offset", "lenain_steering"]



def desired_lateral_offset(
    *,
    curvature: Any,
    implement_forward: Any,
    implement_left: Any,
    reference_heading: Any = 0.0,
) -> Any:
    """Desired lateral deviation y_d of O that puts the implement point on the path.

    Setting e_I = 0 in eq. RelationEcart, which is explicit in y, gives
    ``y_d = −[I_s sin ψ̃* + I_y cos ψ̃* + e(ψ̃*, c)]`` with e the lever-arm term of
    :func:`hitchtrack.laws.implement_error`. ψ̃* is the heading error at which the geometry is
    evaluated (theory notes §1b): 0 for the pure geometric offset (then
    ``y_d = −I_y + (1 − √(1 − c² I_s²))/c``: O runs offset by −I_y on a straight line and moves
    towards the centre of a turn by ≈ c I_s²/2), −β_R for the steady state with sliding.

    Parameters
    ----------
    curvature : float or ndarray
        c [1/m] at the point chosen for the geometry (O's match by default).
    implement_forward : float or ndarray
        I_s [m].
    implement_left : float or ndarray
        I_y [m].
    reference_heading : float or ndarray
        ψ̃* [rad].

    Returns
    -------
    float or ndarray
        y_d [m].
    """
    return evaluate(desired_lateral_offset_kernel, curvature, implement_forward, implement_left,
                    reference_heading)


@kernel
def desired_lateral_offset_kernel(curvature: float, implement_forward: float,
                                  implement_left: float, reference_heading: float) -> float:
    """Scalar kernel of :func:`desired_lateral_offset`."""
    cos_psi = math.cos(reference_heading)
    sin_psi = math.sin(reference_heading)
    reach = implement_forward * cos_psi + implement_left * sin_psi
    lever = lever_correction(curvature, reach)
    return -(implement_forward * sin_psi + implement_left * cos_psi + lever)


def lenain_steering(
    *,
    lateral_error: Any,
    desired_lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    sideslip_rear: Any,
    sideslip_front: Any,
    wheelbase: Any,
    derivative_gain: Any,
    proportional_gain: Any,
) -> Any:
    """Steering angle of Lenain's sliding-aware law for the rear-axle centre (theory notes §2).

    With θ̃₂ = ψ̃ + β_R and α = 1 − c y, the chained form a3' = −K_d a3 − K_p (y − y_d), a3 =
    α tan θ̃₂, inverted through the sliding yaw model gives::

        A = −K_d α tan θ̃₂ − K_p (y − y_d) + c α tan² θ̃₂
        δ = arctan( L / cos β_R · [c cos θ̃₂ / α + A cos³ θ̃₂ / α²] + tan β_R ) − β_F

    The dc/ds term of the textbook form is dropped (piecewise-constant curvature), as in the
    research group's implementation. y − y_d obeys y'' + K_d y' + K_p y = 0 in distance.

    Parameters
    ----------
    lateral_error : float or ndarray
        y [m].
    desired_lateral_error : float or ndarray
        y_d [m], e.g. from :func:`desired_lateral_offset`.
    heading_error : float or ndarray
        ψ̃ [rad].
    curvature : float or ndarray
        c(s) at O's match [1/m].
    sideslip_rear : float or ndarray
        β_R [rad].
    sideslip_front : float or ndarray
        β_F [rad].
    wheelbase : float or ndarray
        L [m].
    derivative_gain : float or ndarray
        K_d (the paper's k_d) [1/m], > 0.
    proportional_gain : float or ndarray
        K_p (the paper's k_p) [1/m²], > 0.

    Returns
    -------
    float or ndarray
        δ [rad], not saturated. Finite for finite input (α and cos β_R kept away from 0).
    """
    return evaluate(lenain_steering_kernel, lateral_error, desired_lateral_error, heading_error,
                    curvature, sideslip_rear, sideslip_front, wheelbase, derivative_gain,
                    proportional_gain)


@kernel
def lenain_steering_kernel(lateral_error: float, desired_lateral_error: float,
                           heading_error: float, curvature: float, sideslip_rear: float,
                           sideslip_front: float, wheelbase: float, derivative_gain: float,
                           proportional_gain: float) -> float:
    """Scalar kernel of :func:`lenain_steering`."""
    course = heading_error + sideslip_rear  # θ̃₂
    alpha = guard(1.0 - curvature * lateral_error)
    tan_course = math.tan(course)
    cos_course = math.cos(course)
    drive = (-derivative_gain * alpha * tan_course
             - proportional_gain * (lateral_error - desired_lateral_error)
             + curvature * alpha * tan_course * tan_course)
    bracket = (curvature * cos_course / alpha
               + drive * cos_course * cos_course * cos_course / (alpha * alpha))
    argument = wheelbase / guard(math.cos(sideslip_rear)) * bracket + math.tan(sideslip_rear)
    return math.atan(argument) - sideslip_front
