"""Lateral offset servoing of the rear-axle centre (the paper's first baseline).

The implement is kept on the path indirectly: the rear-axle centre O is servoed to a desired
lateral deviation y_d that puts I on the path (paper, APPROACH §B.1 and Fig.
"directe_control_scheme"), with Lenain's sliding-aware path-tracking law for O
(``Lenain2004AdaptiveAP``; theory notes §2, the chained-form law of Samson with the sideslip
angles β_R, β_F fed in).
"""

from __future__ import annotations

from typing import Any

from hitchtrack.laws._numeric import backend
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
    xp = backend(curvature, implement_forward, implement_left, reference_heading)
    c = xp.asarray(curvature)
    psi = xp.asarray(reference_heading)
    i_s = xp.asarray(implement_forward)
    i_y = xp.asarray(implement_left)
    reach = i_s * xp.cos(psi) + i_y * xp.sin(psi)
    lever = lever_correction(xp, c, reach)
    return xp.output(-(i_s * xp.sin(psi) + i_y * xp.cos(psi) + lever))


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
    xp = backend(lateral_error, desired_lateral_error, heading_error, curvature, sideslip_rear,
                 sideslip_front, wheelbase, derivative_gain, proportional_gain)
    y = xp.asarray(lateral_error)
    c = xp.asarray(curvature)
    beta_r = xp.asarray(sideslip_rear)
    course = xp.asarray(heading_error) + beta_r  # θ̃₂
    alpha = xp.guard(1.0 - c * y)
    tan_course = xp.tan(course)
    cos_course = xp.cos(course)
    drive = (
        -xp.asarray(derivative_gain) * alpha * tan_course
        - xp.asarray(proportional_gain) * (y - xp.asarray(desired_lateral_error))
        + c * alpha * tan_course * tan_course
    )
    bracket = c * cos_course / alpha + drive * cos_course**3 / (alpha * alpha)
    argument = wheelbase / xp.guard(xp.cos(beta_r)) * bracket + xp.tan(beta_r)
    return xp.output(xp.arctan(argument) - sideslip_front)
