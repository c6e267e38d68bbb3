"""No hand-tuned horizon: s_h*(v, I_s) fitted to the ``horizon`` study.

The ``horizon`` study (``hitchtrack compare --study horizon``, ``docs/studies.md``) grid-searches
the predictive law's horizon for the four mounts at eight speeds on the training paths, in the
paper's simulation conditions (wet soil, observer, λ = 0.15, k_ψ = 0.6, n_h = 10). Its optima
are :data:`HORIZON_OPTIMA` (the wider 0.1–6 m search where the paper's [0.5, 3] m interval
stopped at its edge). :func:`fit_horizon` fits

    s_h* ≈ a + b v + c v² + d I_s + e v I_s,

(I_y does not enter: FL/FR and RL/RR differ by less than the grid's resolution), and
:func:`fitted_horizon` evaluates the shipped fit, clipped to [0.5, 6] m. It is the
predictive law's horizon whenever s_h is not given and the speed of the run is known
(:func:`with_fitted_horizon`; :func:`simulate_params`, the parameters of ``hitchtrack
simulate`` and :func:`~hitchtrack.experiments.studies.compare.run_case` without ``--horizon``), and
``docs/choices.md`` gives the fit and its error against the grid optimum.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = ["HORIZON_OPTIMA", "HorizonFit", "fit_horizon", "fitted_horizon", "simulate_params",
           "with_fitted_horizon"]

#: (mount I_s [m], speed [m/s], s_h* [m]) measured by the full ``horizon`` study
#: (``docs/studies.md``, table "horizon"; ⇥ entries replaced by the wider search's optimum).
HORIZON_OPTIMA: tuple[tuple[float, float, float], ...] = tuple(
    (forward, speed, optimum)
    for forward, optima in (
        (2.0, (2.60, 2.77, 2.98, 2.99, 3.3, 3.5, 3.6, 3.8)),     # FL
        (2.0, (2.52, 2.74, 2.86, 2.98, 2.99, 3.5, 3.6, 3.8)),    # FR
        (-2.0, (2.36, 2.62, 2.86, 2.99, 3.3, 3.5, 3.8, 4.1)),    # RL
        (-2.0, (2.27, 2.51, 2.75, 2.99, 3.2, 3.4, 3.7, 4.0)),    # RR
    )
    for speed, optimum in zip((0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0), optima)
)
#: Range the fitted horizon is clipped to [m] (the wider search's, 0.5 m at the low end).
HORIZON_RANGE = (0.5, 6.0)


@dataclass(frozen=True)
class HorizonFit:
    """s_h* ≈ a + b v + c v² + d I_s + e v I_s, with its error against the fitted optima.

    Attributes
    ----------
    intercept, speed_slope, speed_curvature, forward_slope, cross_slope : float
        a [m], b [s], c [s²/m], d [−], e [s/m].
    rms_error, max_error : float
        RMS and largest |fit − grid optimum| over the fitted points [m].
    points : int
        Number of optima fitted.
    """

    intercept: float
    speed_slope: float
    speed_curvature: float
    forward_slope: float
    cross_slope: float
    rms_error: float
    max_error: float
    points: int

    def __call__(self, speed: float, implement_forward: float) -> float:
        """s_h [m] for speed v [m/s] and I_s [m], clipped to :data:`HORIZON_RANGE`."""
        value = (self.intercept + self.speed_slope * speed
                 + self.speed_curvature * speed * speed + self.forward_slope
                 * implement_forward + self.cross_slope * speed * implement_forward)
        return float(min(max(value, HORIZON_RANGE[0]), HORIZON_RANGE[1]))


def fit_horizon(optima: Sequence[tuple[float, float, float]] = HORIZON_OPTIMA) -> HorizonFit:
    """Least-squares fit of s_h*(v, I_s) to ``(I_s [m], v [m/s], s_h* [m])`` triples.

    Raises
    ------
    ValueError
        With fewer than 5 points or non-finite values.
    """
    data = np.asarray(optima, dtype=float)
    if data.ndim != 2 or data.shape[1] != 3 or data.shape[0] < 5 or \
            not np.all(np.isfinite(data)):
        raise ValueError("fit_horizon needs at least 5 finite (I_s, v, s_h*) triples")
    forward, speed, optimum = data.T
    design = np.column_stack((np.ones_like(speed), speed, speed**2, forward, speed * forward))
    coefficients, *_ = np.linalg.lstsq(design, optimum, rcond=None)
    residual = design @ coefficients - optimum
    a, b, c, d, e = (float(value) for value in coefficients)
    return HorizonFit(a, b, c, d, e,
                      rms_error=float(math.sqrt(np.mean(residual**2))),
                      max_error=float(np.max(np.abs(residual))), points=int(data.shape[0]))


@lru_cache(maxsize=1)
def _shipped() -> HorizonFit:
    return fit_horizon()


def fitted_horizon(speed: float, implement_forward: float) -> float:
    """The predictive law's horizon s_h [m] for speed v [m/s] and I_s [m] (the shipped fit).

    Examples
    --------
    >>> round(fitted_horizon(1.0, 2.0), 2), round(fitted_horizon(2.0, -2.0), 2)
    (3.04, 4.03)
    """
    if not (math.isfinite(speed) and math.isfinite(implement_forward)):
        raise ValueError(f"speed and implement_forward must be finite, got {speed!r}, "
                         f"{implement_forward!r}")
    return _shipped()(abs(speed), implement_forward)


def with_fitted_horizon(params: Any, speed: float, implement_forward: float) -> Any:
    """``params`` with s_h = :func:`fitted_horizon` (v, I_s), rounded to 1 cm.

    Parameter dataclasses without a ``horizon_length`` (every law but the predictive one) come
    back unchanged.
    """
    if not hasattr(params, "horizon_length"):
        return params
    return dataclasses.replace(params, horizon_length=round(
        fitted_horizon(speed, implement_forward), 2))


def simulate_params(controller: str, implement: Any, speed: float, *,
                    parameter_set: str = "simulation", horizon: float | None = None,
                    model: Any = None) -> Any:
    """The parameters one run of ``controller`` takes by default: what ``hitchtrack simulate`` runs.

    The parameters of ``parameter_set``
    (:func:`~hitchtrack.controllers.parameter_sets.parameter_set_params`); with the
    ``"simulation"`` set and no ``horizon``, the predictive law's s_h is the fitted
    s_h*(v, I_s) (:func:`with_fitted_horizon`).
    :func:`~hitchtrack.experiments.studies.compare.run_case` uses these when given no
    parameters, so a run from Python and from the command line drive the same controller.

    Parameters
    ----------
    controller : str
        Registry name of the controller.
    implement : ImplementPoint
        The controlled point.
    speed : float
        Forward speed of the run [m/s].
    parameter_set : {"simulation", "field", "tuned"}
        Where the parameters come from.
    horizon : float, optional
        Prediction horizon s_h of the predictive law [m] (``--horizon``).
    model : Robot, optional
        What the controller believes the robot is (``--model``): its steering lag goes into
        the parameters of the controllers that model it
        (:func:`~hitchtrack.controllers.parameter_sets.with_model_lag`).

    Raises
    ------
    ValueError
        For an unknown controller or parameter set, or a ``horizon`` given for a controller
        without one.

    Examples
    --------
    >>> from hitchtrack.params import mount
    >>> simulate_params("predictive", mount("RR"), 2.0).horizon_length
    4.03
    """
    from hitchtrack.controllers.parameter_sets import parameter_set_params, with_model_lag

    params = parameter_set_params(controller, implement, parameter_set)
    if model is not None:
        params = with_model_lag(params, model.actuator)
    if horizon is not None:
        if not hasattr(params, "horizon_length"):
            raise ValueError(f"a horizon applies to the predictive law, not {controller}")
        return dataclasses.replace(params, horizon_length=horizon)
    if parameter_set == "simulation":
        return with_fitted_horizon(params, speed, implement.forward)
    return params
