"""Two-stage backstepping on the implement point (paper, APPROACH §B.2).

Stage S1 (:func:`backstepping_heading`) picks the heading error ψ̃_d that makes e_I converge
exponentially in distance; stage S2 (:func:`steering_for_heading`) picks the steering angle that
makes ψ̃ converge to ψ̃_d. The predictive law reuses stage S2 unchanged.
"""

from __future__ import annotations

import math
from typing import Any

from hitchtrack.laws._numeric import evaluate, guard, kernel

__all__ = ["backstepping_heading", "steering_for_heading"]


def backstepping_heading(
    *,
    implement_error: Any,
    lateral_error: Any,
    curvature: Any,
    gamma: Any,
    sideslip_rear: Any,
    implement_left: Any,
    gain: Any,
) -> Any:
    """Desired heading error of backstepping stage S1, paper eq. Step01.

    ``ψ̃_d = arctan((−k_y e_I − α tan β_R) / (α (1 − γ I_y)))`` with ``α = 1 − c y``. It imposes
    ``e'_I = −k_y e_I + α γ I_s`` (eq. Cond01): exponential convergence of e_I over a distance
    ≈ 3/k_y, plus the lever-arm term that lets a rear implement first move away from the path.

    Parameters
    ----------
    implement_error : float or ndarray
        e_I [m], see :func:`hitchtrack.laws.implement_error`.
    lateral_error : float or ndarray
        y [m].
    curvature : float or ndarray
        c(s) [1/m].
    gamma : float or ndarray
        γ = ψ̃̇/v [1/m], see :func:`hitchtrack.laws.heading_rate_ratio`.
    sideslip_rear : float or ndarray
        β_R [rad].
    implement_left : float or ndarray
        I_y [m].
    gain : float or ndarray
        k_y > 0 [1/m].

    Returns
    -------
    float or ndarray
        ψ̃_d [rad], in (−π/2, π/2). The singularities α = 0 and 1 − γ I_y = 0 are guarded
        (denominators kept away from 0), so the result is finite for finite input.
    """
    return evaluate(backstepping_heading_kernel, implement_error, lateral_error, curvature,
                    gamma, sideslip_rear, implement_left, gain)


@kernel
def backstepping_heading_kernel(implement_error: float, lateral_error: float, curvature: float,
                                gamma: float, sideslip_rear: float, implement_left: float,
                                gain: float) -> float:
    """Scalar kernel of :func:`backstepping_heading`."""
    alpha = 1.0 - curvature * lateral_error
    numerator = -gain * implement_error - alpha * math.tan(sideslip_rear)
    denominator = guard(guard(alpha) * (1.0 - gamma * implement_left))
    return math.atan(numerator / denominator)


def steering_for_heading(
    *,
    heading_error: Any,
    desired_heading_error: Any,
    lateral_error: Any,
    curvature: Any,
    sideslip_rear: Any,
    sideslip_front: Any,
    wheelbase: Any,
    gain: Any,
) -> Any:
    """Steering angle of backstepping stage S2, paper eq. ControlLawB.

    ``δ = arctan((−k_ψ e_ψ + c) L cos ψ̃ / (α cos β_R) + tan β_R) − β_F`` with
    ``e_ψ = ψ̃ − ψ̃_d`` and ``α = 1 − c y``. It imposes ``e'_ψ = −k_ψ e_ψ`` (eq. Cond02).

    Parameters
    ----------
    heading_error : float or ndarray
        ψ̃ [rad].
    desired_heading_error : float or ndarray
        ψ̃_d [rad], from stage S1 (backstepping or predictive).
    lateral_error : float or ndarray
        y [m].
    curvature : float or ndarray
        c(s) [1/m].
    sideslip_rear : float or ndarray
        β_R [rad].
    sideslip_front : float or ndarray
        β_F [rad].
    wheelbase : float or ndarray
        L [m].
    gain : float or ndarray
        k_ψ (the paper's k_θ) > 0 [1/m].

    Returns
    -------
    float or ndarray
        δ [rad], not saturated (the controllers clip it to the actuator's range). On a circle of
        curvature c with zero errors and no slip it is ``arctan(L c)``.
    """
    return evaluate(steering_for_heading_kernel, heading_error, desired_heading_error,
                    lateral_error, curvature, sideslip_rear, sideslip_front, wheelbase, gain)


@kernel
def steering_for_heading_kernel(heading_error: float, desired_heading_error: float,
                                lateral_error: float, curvature: float, sideslip_rear: float,
                                sideslip_front: float, wheelbase: float, gain: float) -> float:
    """Scalar kernel of :func:`steering_for_heading`."""
    alpha = guard(1.0 - curvature * lateral_error)
    heading_gap = heading_error - desired_heading_error  # e_ψ
    path_rate = -gain * heading_gap + curvature
    argument = (path_rate * wheelbase * math.cos(heading_error)
                / (alpha * math.cos(sideslip_rear)) + math.tan(sideslip_rear))
    return math.atan(argument) - sideslip_front
