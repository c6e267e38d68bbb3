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

from hitchtrack.laws._numeric import backend
from hitchtrack.laws.offset import implement_error_second_derivative

__all__ = ["HorizonSums", "horizon_sums", "predictive_heading", "predictive_heading_from_sums"]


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


@lru_cache(maxsize=256)
def horizon_sums(
    *, horizon_length: float, horizon_points: int, convergence_rate: float
) -> HorizonSums:
    """Compute σ1, σ2, σ3 and σe of paper eq. PredictiveControlLaw3 (k = 1 … n_h).

    Parameters
    ----------
    horizon_length : float
        s_h, length of the prediction horizon [m], > 0.
    horizon_points : int
        n_h, number of prediction samples, ≥ 1.
    convergence_rate : float
        λ, rate of the exponential convergence profile [1/m], > 0.

    Returns
    -------
    HorizonSums
        The sums; cached, since a controller evaluates them with the same arguments every step.

    Raises
    ------
    ValueError
        For a non-positive or non-finite horizon length or rate, or n_h < 1.
    """
    if not (math.isfinite(horizon_length) and horizon_length > 0.0):
        raise ValueError(f"horizon_length must be a finite length > 0 m, got {horizon_length}")
    if isinstance(horizon_points, bool) or int(horizon_points) != horizon_points:
        raise ValueError(f"horizon_points must be an integer, got {horizon_points!r}")
    if horizon_points < 1:
        raise ValueError(f"horizon_points must be >= 1, got {horizon_points}")
    if not (math.isfinite(convergence_rate) and convergence_rate > 0.0):
        raise ValueError(f"convergence_rate must be finite and > 0 1/m, got {convergence_rate}")
    step = horizon_length / horizon_points
    distances = step * np.arange(1, int(horizon_points) + 1, dtype=float)
    return HorizonSums(
        sigma1=float(np.sum(distances)),
        sigma2=float(np.sum(distances**2)),
        sigma3=float(0.5 * np.sum(distances**3)),
        sigma_e=float(np.sum(distances * np.exp(-convergence_rate * distances))),
    )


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
    xp = backend(implement_error, lateral_error, heading_error, curvature, curvature_ahead,
                 gamma, gamma_ahead, sideslip_rear, implement_left)
    y = xp.asarray(lateral_error)
    alpha = 1.0 - xp.asarray(curvature) * y
    e_i = xp.asarray(implement_error)
    beta_r = xp.asarray(sideslip_rear)
    # e''_I at the end of the horizon: the curvature (and γ) there, the current y, ψ̃, δ, β.
    second = implement_error_second_derivative(
        lateral_error=lateral_error,
        heading_error=heading_error,
        curvature=curvature_ahead,
        gamma=gamma_ahead,
        sideslip_rear=sideslip_rear,
    )
    drift = alpha * xp.tan(beta_r)  # A
    xi = -(
        e_i * sums.sigma1 + drift * sums.sigma2 + second * sums.sigma3 - e_i * sums.sigma_e
    ) / sums.sigma2
    denominator = xp.guard(xp.guard(alpha) * (1.0 - xp.asarray(gamma) * implement_left))
    return xp.output(xp.arctan(xi / denominator))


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
