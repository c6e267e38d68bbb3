"""Kinematics of the implement point I in the Frenet frame of the path (paper, APPROACH §A).

Pure functions of the measured Frenet state of the rear-axle centre O (lateral error y,
heading error ψ̃, curvature c(s)), the implement offsets (I_s, I_y), the steering angle δ and the
sideslip angles β_R, β_F. Arguments are keyword-only and may be floats or numpy arrays
(broadcast together); floats in give a float out. SI units, angles in rad, signs as in
``docs/conventions.md``.
"""

from __future__ import annotations

from typing import Any

from hitchtrack.laws._numeric import backend

__all__ = [
    "H5Error",
    "heading_rate_ratio",
    "implement_error",
    "implement_error_rate",
    "implement_error_second_derivative",
]

#: Below this |c| [1/m] the lever-arm correction e uses its small-curvature series
#: e ≈ −c r_I² / 2, which avoids the 0/0 of −(1 − cos ε)/c.
_SERIES_CURVATURE = 1e-9


def lever_correction(xp: Any, curvature: Any, reach: Any) -> Any:
    """The lever-arm term e = −(1 − cos ε)/c, ε = arcsin(c r_I), of eq. RelationEcart [m].

    ``xp`` is the backend of :mod:`hitchtrack.laws._numeric`; ``reach`` is
    r_I = I_s cos ψ̃ + I_y sin ψ̃ [m]. 1 − cos ε is written sin²ε / (1 + cos ε) (no cancellation
    for small ε), and below ``_SERIES_CURVATURE`` the series e ≈ −c r_I²/2 avoids 0/0. Where
    |c r_I| ≥ 1 (H5 violated, callers that do not raise) sin ε is clipped below 1.
    """
    sin_eps = curvature * reach
    sin_eps = xp.where(xp.abs(sin_eps) < 1.0, sin_eps, 0.999999)
    one_minus_cos = sin_eps * sin_eps / (1.0 + xp.sqrt(1.0 - sin_eps * sin_eps))
    small = xp.abs(curvature) < _SERIES_CURVATURE
    safe_c = xp.where(small, 1.0, curvature)
    return xp.where(small, -0.5 * curvature * reach * reach, -one_minus_cos / safe_c)


class H5Error(ValueError):
    """Hypothesis H5 is violated: the implement is farther from O than the radius of curvature.

    Eq. RelationEcart (and so e_I) exists only when √(I_s² + I_y²) < 1/|c(s)| (paper eq.
    cond_TsTy).
    """


def implement_error(
    *,
    lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    implement_forward: Any,
    implement_left: Any,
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

    Returns
    -------
    float or ndarray
        e_I [m].

    Raises
    ------
    H5Error
        When ``|c| √(I_s² + I_y²) ≥ 1`` for any entry (hypothesis H5, eq. cond_TsTy).
    """
    xp = backend(lateral_error, heading_error, curvature, implement_forward, implement_left)
    y = xp.asarray(lateral_error)
    psi = xp.asarray(heading_error)
    c = xp.asarray(curvature)
    i_s = xp.asarray(implement_forward)
    i_y = xp.asarray(implement_left)
    reach_limit = xp.abs(c) * xp.hypot(i_s, i_y)
    if xp.any(reach_limit >= 1.0):
        worst = float(xp.max(reach_limit))
        raise H5Error(
            "hypothesis H5 violated: the implement lever arm sqrt(I_s^2 + I_y^2) must be shorter "
            f"than the radius of curvature 1/|c| (|c| * lever arm = {worst:.4g} >= 1)"
        )
    cos_psi = xp.cos(psi)
    sin_psi = xp.sin(psi)
    reach = i_s * cos_psi + i_y * sin_psi  # r_I
    return xp.output(y + i_s * sin_psi + i_y * cos_psi + lever_correction(xp, c, reach))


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
    xp = backend(steering, sideslip_rear, sideslip_front, wheelbase, curvature, heading_error,
                 lateral_error)
    beta_r = xp.asarray(sideslip_rear)
    c = xp.asarray(curvature)
    alpha = xp.guard(1.0 - c * xp.asarray(lateral_error))
    yaw_per_metre = (
        (xp.tan(xp.asarray(steering) + sideslip_front) - xp.tan(beta_r)) * xp.cos(beta_r)
        / wheelbase
    )
    return xp.output(yaw_per_metre - c * xp.cos(xp.asarray(heading_error)) / alpha)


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
    xp = backend(lateral_error, heading_error, curvature, gamma, sideslip_rear,
                 implement_forward, implement_left)
    alpha = 1.0 - xp.asarray(curvature) * xp.asarray(lateral_error)
    tan_psi = xp.tan(xp.asarray(heading_error))
    lever = xp.asarray(implement_forward) - xp.asarray(implement_left) * tan_psi
    return xp.output(
        alpha * (tan_psi + xp.tan(xp.asarray(sideslip_rear)) + xp.asarray(gamma) * lever)
    )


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
    xp = backend(lateral_error, heading_error, curvature, gamma, sideslip_rear)
    alpha = 1.0 - xp.asarray(curvature) * xp.asarray(lateral_error)
    psi = xp.asarray(heading_error)
    tilt = 1.0 - xp.tan(psi) * xp.tan(xp.asarray(sideslip_rear))
    return xp.output(alpha * alpha * xp.asarray(gamma) * tilt / xp.guard(xp.cos(psi)))
