"""The paper's closed-form predictive law for the implement point (APPROACH §B.3).

The implement error is predicted over a horizon of length s_h sampled at n_h points,
``e_I^k = e_I + e'_I kΔs + ½ e''_I (kΔs)²`` (eq. PredictiveControlLaw2, Δs = s_h/n_h), and the
heading error is chosen to minimise ``J = Σ_k (e_I^k − h(kΔs))²`` (eq. optimisatiocriterion)
against the convergence profile ``h(kΔs) = e_I e^{−λ kΔs} + α γ I_s kΔs``. With the change of
variable ``ξ = α (1 − γ I_y) tan ψ̃`` (eq. changementvariable), J is quadratic in ξ and its
minimiser has a closed form (eq. PredictiveControlLaw3); ψ̃_d^h follows by eq. optimal_psi.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from hitchtrack.laws._numeric import evaluate, guard, is_scalar, kernel, vectorised
from hitchtrack.laws.offset import implement_error_second_derivative_kernel

__all__ = [
    "HorizonSums",
    "horizon_sums",
    "predictive_heading",
    "predictive_heading_from_sums",
]


class HorizonSums(NamedTuple):
    """The four horizon sums of paper eq. PredictiveControlLaw3 (Δs = s_h / n_h).

    Attributes
    ----------
    sigma1 : float
        σ1 = Σ kΔs [m].
    sigma2 : float
        σ2 = Σ (kΔs)² [m²].
    sigma3 : float
        σ3 = ½ Σ (kΔs)³ [m³].
    sigma_e : float
        σe = Σ kΔs e^{−λ kΔs} [m].
    """

    sigma1: float
    sigma2: float
    sigma3: float
    sigma_e: float


@kernel
def horizon_sums_kernel(horizon_length: float, horizon_points: float, most_points: int,
                        convergence_rate: float) -> tuple[float, float, float, float]:
    """Scalar kernel of :func:`horizon_sums`: (σ1, σ2, σ3, σe), k = 1 … n_h.

    ``most_points`` is the largest n_h of a batch (n_h itself for one law); the terms with
    k > n_h are multiplied by 0, so the same loop serves arrays of n_h.
    """
    step = horizon_length / horizon_points
    sigma1 = 0.0 * step
    sigma2 = 0.0 * step
    sigma3 = 0.0 * step
    sigma_e = 0.0 * step
    for k in range(1, most_points + 1):
        active = 1.0 * (k <= horizon_points)
        distance = k * step
        sigma1 = sigma1 + active * distance
        sigma2 = sigma2 + active * distance * distance
        sigma3 = sigma3 + active * 0.5 * distance * distance * distance
        sigma_e = sigma_e + active * distance * math.exp(-convergence_rate * distance)
    return sigma1, sigma2, sigma3, sigma_e


@lru_cache(maxsize=256)
def _cached_sums(horizon_length: float, horizon_points: int,
                 convergence_rate: float) -> HorizonSums:
    return HorizonSums(*horizon_sums_kernel(horizon_length, horizon_points, horizon_points,
                                            convergence_rate))


def horizon_sums(*, horizon_length: Any, horizon_points: Any, convergence_rate: Any
                 ) -> HorizonSums:
    """Compute σ1, σ2, σ3 and σe of paper eq. PredictiveControlLaw3 (k = 1 … n_h).

    Parameters
    ----------
    horizon_length : float or ndarray
        s_h, length of the prediction horizon [m], > 0.
    horizon_points : int or ndarray of int
        n_h, number of prediction samples, ≥ 1.
    convergence_rate : float or ndarray
        λ, rate of the exponential convergence profile [1/m], > 0.

    Returns
    -------
    HorizonSums
        The sums: floats for scalar inputs (cached, since a controller evaluates them with
        the same arguments every step), else arrays of the broadcast shape of the inputs (one
        law per entry, e.g. a batch of runs with different s_h and λ).

    Raises
    ------
    ValueError
        For a non-positive or non-finite horizon length or rate, or n_h < 1 (any entry).
    """
    if is_scalar(horizon_length, convergence_rate) and isinstance(horizon_points, int):
        if not (math.isfinite(horizon_length) and horizon_length > 0.0):
            raise ValueError(f"horizon_length must be a finite length > 0 m, got "
                             f"{horizon_length}")
        if isinstance(horizon_points, bool) or horizon_points < 1:
            raise ValueError(f"horizon_points must be an integer >= 1, got {horizon_points!r}")
        if not (math.isfinite(convergence_rate) and convergence_rate > 0.0):
            raise ValueError(f"convergence_rate must be finite and > 0 1/m, got "
                             f"{convergence_rate}")
        return _cached_sums(float(horizon_length), int(horizon_points), float(convergence_rate))
    length = np.asarray(horizon_length, dtype=float)
    rate = np.asarray(convergence_rate, dtype=float)
    points = np.asarray(horizon_points)
    if not np.issubdtype(points.dtype, np.integer) or points.dtype == bool:
        if not np.all(np.asarray(points, dtype=float) == np.round(np.asarray(points,
                                                                             dtype=float))):
            raise ValueError("horizon_points must hold integers")
        points = points.astype(np.int64)
    if np.any(~np.isfinite(length)) or np.any(length <= 0.0):
        raise ValueError("horizon_length must be finite lengths > 0 m")
    if np.any(points < 1):
        raise ValueError("horizon_points must be >= 1")
    if np.any(~np.isfinite(rate)) or np.any(rate <= 0.0):
        raise ValueError("convergence_rate must be finite and > 0 1/m")
    sums = vectorised(horizon_sums_kernel)(length, points.astype(float), int(np.max(points)),
                                           rate)
    shape = np.broadcast_shapes(length.shape, points.shape, rate.shape)
    return HorizonSums(*(np.broadcast_to(np.asarray(value, dtype=float), shape).copy()
                         for value in sums))


@kernel
def predictive_heading_kernel(implement_error: float, lateral_error: float,
                              heading_error: float, curvature: float, curvature_ahead: float,
                              gamma: float, gamma_ahead: float, sideslip_rear: float,
                              implement_left: float, sigma1: float, sigma2: float,
                              sigma3: float, sigma_e: float) -> float:
    """Scalar kernel of :func:`predictive_heading_from_sums`."""
    alpha = 1.0 - curvature * lateral_error
    # e''_I at the end of the horizon: the curvature (and γ) there, the current y, ψ̃, δ, β.
    second = implement_error_second_derivative_kernel(
        lateral_error, heading_error, curvature_ahead, gamma_ahead, sideslip_rear)
    drift = alpha * math.tan(sideslip_rear)  # A
    xi = -(implement_error * sigma1 + drift * sigma2 + second * sigma3
           - implement_error * sigma_e) / sigma2
    denominator = guard(guard(alpha) * (1.0 - gamma * implement_left))
    return math.atan(xi / denominator)


def predictive_heading_from_sums(
    *,
    implement_error: Any,
    lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    curvature_ahead: Any,
    gamma: Any,
    gamma_ahead: Any,
    sideslip_rear: Any,
    implement_left: Any,
    sums: HorizonSums,
) -> Any:
    """Evaluate :func:`predictive_heading` with precomputed horizon sums (the runtime path).

    Parameters
    ----------
    implement_error, lateral_error, heading_error, curvature, curvature_ahead, gamma, \
gamma_ahead, sideslip_rear, implement_left : float or ndarray
        As in :func:`predictive_heading`.
    sums : HorizonSums
        From :func:`horizon_sums`.

    Returns
    -------
    float or ndarray
        ψ̃_d^h [rad].
    """
    return evaluate(predictive_heading_kernel, implement_error, lateral_error, heading_error,
                    curvature, curvature_ahead, gamma, gamma_ahead, sideslip_rear,
                    implement_left, sums.sigma1, sums.sigma2, sums.sigma3, sums.sigma_e)


def predictive_heading(
    *,
    implement_error: Any,
    lateral_error: Any,
    heading_error: Any,
    curvature: Any,
    curvature_ahead: Any,
    gamma: Any,
    gamma_ahead: Any,
    sideslip_rear: Any,
    implement_left: Any,
    horizon_length: float,
    horizon_points: int,
    convergence_rate: float,
) -> Any:
    """Desired heading error ψ̃_d^h of the predictive law, eqs. PredictiveControlLaw3, optimal_psi.

    ``ξ_d = −(e_I σ1 + A σ2 + e''_I σ3 − e_I σe) / σ2`` with ``A = α tan β_R`` and
    ``ψ̃_d^h = arctan(ξ_d / (α (1 − γ I_y)))``. e''_I (eq. DerivDerivYT without its last term) is
    taken at the end of the horizon: its α and γ use ``curvature_ahead`` = c(s_R + s_h) and
    ``gamma_ahead``, with the current y, ψ̃ and β (theory notes §1d). ξ, A and the final
    division use the current ``curvature`` and ``gamma``. For n_h = 1 and a small s_h this
    reduces to :func:`hitchtrack.laws.backstepping_heading` with k_y = λ.

    Parameters
    ----------
    implement_error : float or ndarray
        e_I [m].
    lateral_error : float or ndarray
        y [m].
    heading_error : float or ndarray
        ψ̃ [rad].
    curvature : float or ndarray
        c(s_R), at O's matched point [1/m].
    curvature_ahead : float or ndarray
        c(s_R + s_h), at the end of the horizon [1/m].
    gamma : float or ndarray
        γ computed with ``curvature`` [1/m].
    gamma_ahead : float or ndarray
        γ computed with ``curvature_ahead`` and the current y, ψ̃, δ, β [1/m].
    sideslip_rear : float or ndarray
        β_R [rad].
    implement_left : float or ndarray
        I_y [m].
    horizon_length : float
        s_h [m], > 0.
    horizon_points : int
        n_h ≥ 1.
    convergence_rate : float
        λ [1/m], > 0.

    Returns
    -------
    float or ndarray
        ψ̃_d^h [rad], in (−π/2, π/2); finite for finite input (the singular denominators
        α and 1 − γ I_y are kept away from 0).
    """
    sums = horizon_sums(
        horizon_length=horizon_length,
        horizon_points=horizon_points,
        convergence_rate=convergence_rate,
    )
    return predictive_heading_from_sums(
        implement_error=implement_error,
        lateral_error=lateral_error,
        heading_error=heading_error,
        curvature=curvature,
        curvature_ahead=curvature_ahead,
        gamma=gamma,
        gamma_ahead=gamma_ahead,
        sideslip_rear=sideslip_rear,
        implement_left=implement_left,
        sums=sums,
    )
