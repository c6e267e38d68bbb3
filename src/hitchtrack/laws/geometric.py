"""Classic geometric guidance: pure pursuit and Stanley (the "what farmers use today" baselines).

Common open-source autosteer handles an implement by a sideways "tool offset": the vehicle
follows the path shifted laterally by −I_y and ignores I_s. These two laws are the steering
parts; the controllers in :mod:`hitchtrack.controllers.geometric` build the geometry.
"""

from __future__ import annotations

import math
from typing import Any

from hitchtrack.laws._numeric import evaluate, guard, kernel

__all__ = ["pure_pursuit_steering", "stanley_steering"]


def pure_pursuit_steering(*, target_forward: Any, target_left: Any, wheelbase: Any) -> Any:
    """Pure pursuit (Coulter 1992): the arc from the rear axle through the target point.

    The circle tangent to the robot's heading at O that passes through the target point
    (x_t, y_t) in the robot frame has curvature ``2 y_t / (x_t² + y_t²)``; the bicycle steers
    ``δ = arctan(L · 2 y_t / (x_t² + y_t²))``.

    Parameters
    ----------
    target_forward : float or ndarray
        x_t, target point ahead of O in the robot frame [m].
    target_left : float or ndarray
        y_t, target point to the left of O [m].
    wheelbase : float or ndarray
        L [m].

    Returns
    -------
    float or ndarray
        δ [rad], not saturated; 0 for a target at O itself.
    """
    return evaluate(pure_pursuit_steering_kernel, target_forward, target_left, wheelbase)


@kernel
def pure_pursuit_steering_kernel(target_forward: float, target_left: float,
                                 wheelbase: float) -> float:
    """Scalar kernel of :func:`pure_pursuit_steering`."""
    squared = guard(target_forward * target_forward + target_left * target_left)
    return math.atan(wheelbase * 2.0 * target_left / squared)


def stanley_steering(
    *, heading_error: Any, lateral_error: Any, speed: Any, gain: Any, softening: Any
) -> Any:
    """Stanley front-axle law (Thrun et al. 2006, Hoffmann et al. 2007).

    ``δ = −ψ̃_F − arctan(k e_F / (v + v_s))`` with ψ̃_F the heading error and e_F the signed
    lateral error (+ left) of the front-axle centre.

    Parameters
    ----------
    heading_error : float or ndarray
        ψ̃_F [rad] at the front axle's matched point.
    lateral_error : float or ndarray
        e_F [m], + left.
    speed : float or ndarray
        v [m/s].
    gain : float or ndarray
        k [1/s], > 0.
    softening : float or ndarray
        v_s [m/s], > 0, keeps the law finite at low speed.

    Returns
    -------
    float or ndarray
        δ [rad], not saturated.
    """
    return evaluate(stanley_steering_kernel, heading_error, lateral_error, speed, gain,
                    softening)


@kernel
def stanley_steering_kernel(heading_error: float, lateral_error: float, speed: float,
                            gain: float, softening: float) -> float:
    """Scalar kernel of :func:`stanley_steering`."""
    denominator = guard(math.fabs(speed) + softening)
    return -heading_error - math.atan(gain * lateral_error / denominator)
