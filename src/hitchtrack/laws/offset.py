"""Kinematics of the implement point I in the Frenet frame of the path (paper, APPROACH §A).

Pure functions of the measured Frenet state of the rear-axle centre O (lateral error y,
heading error ψ̃, curvature c(s)), the implement offsets (I_s, I_y), the steering angle δ and the
sideslip angles β_R, β_F. Arguments are keyword-only and may be floats or numpy arrays
(broadcast together); floats in give a float out. SI units, angles in rad, signs as in
``docs/conventions.md``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hitchtrack.laws._numeric import evaluate, guard, is_scalar, kernel, vectorised, where

__all__ = [
    "H5Error",
    "gyro_heading_rate_ratio",
    "h5_holds",
    "heading_rate_ratio",
    "implement_error",
    "implement_error_rate",
    "implement_error_second_derivative",
]

#: Below this |c| [1/m] the lever-arm correction e uses its small-curvature series
#: e ≈ −c r_I² / 2, which avoids the 0/0 of −(1 − cos ε)/c.
_SERIES_CURVATURE = 1e-9


@kernel
def lever_correction(curvature: float, reach: float) -> float:
    """The lever-arm term e = −(1 − cos ε)/c, ε = arcsin(c r_I), of eq. RelationEcart [m].

    ``reach`` is r_I = I_s cos ψ̃ + I_y sin ψ̃ [m]. 1 − cos ε is written sin²ε / (1 + cos ε)
    (no cancellation for small ε), and below ``_SERIES_CURVATURE`` the series e ≈ −c r_I²/2
    avoids 0/0. Where |c r_I| ≥ 1 (H5 violated, callers that do not raise) sin ε is clipped
    below 1.
    """
    sin_eps = curvature * reach
    sin_eps = where(math.fabs(sin_eps) < 1.0, sin_eps, 0.999999)
    one_minus_cos = sin_eps * sin_eps / (1.0 + math.sqrt(1.0 - sin_eps * sin_eps))
    small = math.fabs(curvature) < _SERIES_CURVATURE
    safe_c = where(small, 1.0, curvature)
    return where(small, -0.5 * curvature * reach * reach, -one_minus_cos / safe_c)


class H5Error(ValueError):
    """Hypothesis H5 is violated: the implement is farther from O than the radius of curvature.

    Eq. RelationEcart (and so e_I) exists only when √(I_s² + I_y²) < 1/|c(s)| (paper eq.
    cond_TsTy).
    """


@kernel
def h5_ratio(curvature: float, implement_forward: float, implement_left: float) -> float:
    """|c| √(I_s² + I_y²): hypothesis H5 (eq. cond_TsTy) holds while this is below 1."""
    return math.fabs(curvature) * math.hypot(implement_forward, implement_left)


def h5_holds(*, curvature: Any, implement_forward: Any, implement_left: Any) -> Any:
    """Whether hypothesis H5 holds, ``|c| √(I_s² + I_y²) < 1`` (paper eq. cond_TsTy).

    The per-run mask of a batch: where it is False, :func:`implement_error` is undefined.

    Parameters
    ----------
    curvature : float or ndarray
        c(s) [1/m].
    implement_forward, implement_left : float or ndarray
        I_s, I_y [m].

    Returns
    -------
    bool or ndarray of bool
        Broadcast shape of the inputs.
    """
    ratio = evaluate(h5_ratio, curvature, implement_forward, implement_left)
    return bool(ratio < 1.0) if isinstance(ratio, float) else ratio < 1.0


@kernel
def implement_error_kernel(lateral_error: float, heading_error: float, curvature: float,
                           implement_forward: float, implement_left: float) -> float:
    """Scalar kernel of :func:`implement_error` (no H5 check)."""
    cos_psi = math.cos(heading_error)
    sin_psi = math.sin(heading_error)
    reach = implement_forward * cos_psi + implement_left * sin_psi  # r_I
    return (lateral_error + implement_forward * sin_psi + implement_left * cos_psi
            + lever_correction(curvature, reach))


def implement_error(
    *,
    lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    implement_forward: Any,
    implement_left: Any,
    check_h5: bool = True,
) -> Any:
    """Tracking error e_I of the implement point, paper eq. RelationEcart.

    ``e_I = y + I_s sin ψ̃ + I_y cos ψ̃ + e`` with ``e = −(1 − cos ε)/c`` and
    ``ε = arcsin(c (I_s cos ψ̃ + I_y sin ψ̃))``; e = 0 when c = 0. The error is measured along the
    path normal at O's matched point, positive to the left; it is exact for ψ̃ = 0 and an
    approximation otherwise.

    Parameters
    ----------
    lateral_error : float or ndarray
        y, signed lateral deviation of the rear-axle centre O [m], + left.
    heading_error : float or ndarray
        ψ̃, robot heading minus path tangent [rad].
    curvature : float or ndarray
        c(s) at O's matched point [1/m], + for a left turn.
    implement_forward : float or ndarray
        I_s [m], + forward.
    implement_left : float or ndarray
        I_y [m], + left.
    check_h5 : bool
        Raise :class:`H5Error` where H5 fails (default). With ``False`` the value is computed
        everywhere (finite, with ε clipped where H5 fails) and the caller masks it with
        :func:`h5_holds` — the batch engine's per-run mask.

    Returns
    -------
    float or ndarray
        e_I [m].

    Raises
    ------
    H5Error
        When ``check_h5`` and ``|c| √(I_s² + I_y²) ≥ 1`` for any entry (hypothesis H5, eq.
        cond_TsTy).
    """
    inputs = (lateral_error, heading_error, curvature, implement_forward, implement_left)
    if check_h5:
        ratio = (h5_ratio(curvature, implement_forward, implement_left) if is_scalar(*inputs)
                 else vectorised(h5_ratio)(*(np.asarray(item, dtype=float)
                                             for item in inputs[2:])))
        if np.any(ratio >= 1.0):
            worst = float(np.max(ratio))
            raise H5Error(
                "hypothesis H5 violated: the implement lever arm sqrt(I_s^2 + I_y^2) must be "
                f"shorter than the radius of curvature 1/|c| (|c| * lever arm = {worst:.4g} >= 1)"
            )
    return evaluate(implement_error_kernel, *inputs)


@kernel
def heading_rate_ratio_kernel(steering: float, sideslip_rear: float, sideslip_front: float,
                              wheelbase: float, curvature: float, heading_error: float,
                              lateral_error: float) -> float:
    """Scalar kernel of :func:`heading_rate_ratio`."""
    alpha = guard(1.0 - curvature * lateral_error)
    yaw_per_metre = ((math.tan(steering + sideslip_front) - math.tan(sideslip_rear))
                     * math.cos(sideslip_rear) / wheelbase)
    return yaw_per_metre - curvature * math.cos(heading_error) / alpha


def heading_rate_ratio(
    *,
    steering: Any,
    sideslip_rear: Any,
    sideslip_front: Any,
    wheelbase: Any,
    curvature: Any,
    heading_error: Any,
    lateral_error: Any,
) -> Any:
    """γ = ψ̃̇ / v, the rate of the heading error per metre travelled, paper eq. defalphagamma.

    ``γ = (tan(δ + β_F) − tan β_R) cos β_R / L − c cos ψ̃ / α`` with ``α = 1 − c y``.

    Parameters
    ----------
    steering : float or ndarray
        δ, measured front steering angle [rad], + left.
    sideslip_rear : float or ndarray
        β_R [rad].
    sideslip_front : float or ndarray
        β_F [rad].
    wheelbase : float or ndarray
        L [m].
    curvature : float or ndarray
        c(s) [1/m].
    heading_error : float or ndarray
        ψ̃ [rad].
    lateral_error : float or ndarray
        y [m].

    Returns
    -------
    float or ndarray
        γ [1/m]. Finite for finite input: α is kept away from 0 (see
        :data:`hitchtrack.laws.DENOMINATOR_FLOOR`).
    """
    return evaluate(heading_rate_ratio_kernel, steering, sideslip_rear, sideslip_front,
                    wheelbase, curvature, heading_error, lateral_error)


@kernel
def gyro_heading_rate_ratio_kernel(yaw_rate: float, speed: float, curvature: float,
                                   heading_error: float, lateral_error: float) -> float:
    """Scalar kernel of :func:`gyro_heading_rate_ratio`."""
    alpha = guard(1.0 - curvature * lateral_error)
    return yaw_rate / speed - curvature * math.cos(heading_error) / alpha


def gyro_heading_rate_ratio(
    *, yaw_rate: Any, speed: Any, curvature: Any, heading_error: Any, lateral_error: Any
) -> Any:
    """γ = ψ̃̇ / v from a measured yaw rate: ``γ = (ψ̇ − c v cos ψ̃ / α) / v`` (the paper's ω̄ / v).

    Parameters
    ----------
    yaw_rate : float or ndarray
        ψ̇, gyroscope yaw rate [rad/s].
    speed : float or ndarray
        v [m/s], away from 0 (callers fall back to :func:`heading_rate_ratio` below 0.1 m/s).
    curvature : float or ndarray
        c(s) [1/m].
    heading_error : float or ndarray
        ψ̃ [rad].
    lateral_error : float or ndarray
        y [m].

    Returns
    -------
    float or ndarray
        γ [1/m]; α = 1 − c y is kept away from 0.
    """
    return evaluate(gyro_heading_rate_ratio_kernel, yaw_rate, speed, curvature, heading_error,
                    lateral_error)


@kernel
def implement_error_rate_kernel(lateral_error: float, heading_error: float, curvature: float,
                                gamma: float, sideslip_rear: float, implement_forward: float,
                                implement_left: float) -> float:
    """Scalar kernel of :func:`implement_error_rate`."""
    alpha = 1.0 - curvature * lateral_error
    tan_psi = math.tan(heading_error)
    lever = implement_forward - implement_left * tan_psi
    return alpha * (tan_psi + math.tan(sideslip_rear) + gamma * lever)


def implement_error_rate(
    *,
    lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    gamma: Any,
    sideslip_rear: Any,
    implement_forward: Any,
    implement_left: Any,
) -> Any:
    """e'_I = de_I/ds, the implement error's rate per metre of path, paper eq. DerivYT.

    ``e'_I = α [tan ψ̃ + tan β_R + γ (I_s − I_y tan ψ̃)]`` with ``α = 1 − c y``.

    Parameters
    ----------
    lateral_error : float or ndarray
        y [m].
    heading_error : float or ndarray
        ψ̃ [rad].
    curvature : float or ndarray
        c(s) [1/m].
    gamma : float or ndarray
        γ = ψ̃̇/v [1/m], see :func:`heading_rate_ratio`.
    sideslip_rear : float or ndarray
        β_R [rad].
    implement_forward : float or ndarray
        I_s [m].
    implement_left : float or ndarray
        I_y [m].

    Returns
    -------
    float or ndarray
        e'_I [dimensionless, m/m].
    """
    return evaluate(implement_error_rate_kernel, lateral_error, heading_error, curvature, gamma,
                    sideslip_rear, implement_forward, implement_left)


@kernel
def implement_error_second_derivative_kernel(lateral_error: float, heading_error: float,
                                             curvature: float, gamma: float,
                                             sideslip_rear: float) -> float:
    """Scalar kernel of :func:`implement_error_second_derivative`."""
    alpha = 1.0 - curvature * lateral_error
    tilt = 1.0 - math.tan(heading_error) * math.tan(sideslip_rear)
    return alpha * alpha * gamma * tilt / guard(math.cos(heading_error))


def implement_error_second_derivative(
    *,
    lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    gamma: Any,
    sideslip_rear: Any,
) -> Any:
    """e''_I = d²e_I/ds², paper eq. DerivDerivYT without its negligible last term.

    ``e''_I ≈ α² γ (1 − tan ψ̃ tan β_R) / cos ψ̃`` with ``α = 1 − c y``. The dropped term
    ``−ė_I s̈ / ṡ³`` is "found to be negligible" by the paper.

    Parameters
    ----------
    lateral_error : float or ndarray
        y [m].
    heading_error : float or ndarray
        ψ̃ [rad].
    curvature : float or ndarray
        The curvature used in α [1/m]. The predictive law passes c(s_R + s_h), the curvature at
        the end of its horizon (theory notes §1d).
    gamma : float or ndarray
        γ [1/m], computed with the same curvature.
    sideslip_rear : float or ndarray
        β_R [rad].

    Returns
    -------
    float or ndarray
        e''_I [1/m]. ``cos ψ̃`` is kept away from zero.
    """
    return evaluate(implement_error_second_derivative_kernel, lateral_error, heading_error,
                    curvature, gamma, sideslip_rear)
