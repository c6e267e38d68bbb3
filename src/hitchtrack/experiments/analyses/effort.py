"""Effort and smoothness of a run: how hard the steering (and a side-shift) worked.

The paper names "the trade-offs between trajectory smoothness, tracking performance, and
control effort" as future work; these are the measures of the other two axes, computed from
the control-rate traces (uniform in time):

* steering rate: RMS and maximum of |δ̇| [rad/s], by finite differences of the wheel angle;
* steering jerk: RMS of δ̈ [rad/s²] (second differences), the smoothness the crop sees;
* side-shift (when the implement has one): stroke used, p95 and max of |q| [m], and travel
  ∫|q̇| dt [m];
* robot centre error: RMS and max of the rear-axle centre's lateral error [m], what the robot
  itself gives up to hold the implement.

Finite differences of a sampled signal: with a sample period h, the rate of δ = A sin ωt has
RMS Aω/√2 up to O((ωh)²), its second difference Aω²/√2 (tested).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["EffortSummary", "effort_statistics"]


@dataclass(frozen=True)
class EffortSummary:
    """How hard a run worked (see the module docstring).

    Attributes
    ----------
    steering_rate_rms, steering_rate_max : float
        RMS and maximum of |dδ/dt| [rad/s].
    steering_jerk_rms : float
        RMS of d²δ/dt² [rad/s²].
    centre_error_rms, centre_error_max : float
        RMS and maximum of |y| of the rear-axle centre [m] (NaN without it).
    shift_stroke_p95, shift_stroke_max : float
        95th percentile and maximum of |q| [m] (NaN without a side-shift).
    shift_travel : float
        ∫ |dq/dt| dt [m] (NaN without a side-shift).
    """

    steering_rate_rms: float
    steering_rate_max: float
    steering_jerk_rms: float
    centre_error_rms: float
    centre_error_max: float
    shift_stroke_p95: float
    shift_stroke_max: float
    shift_travel: float

    def to_json(self) -> dict[str, float | None]:
        """The fields as a dict, NaN as ``None``."""
        return {key: (None if isinstance(value, float) and math.isnan(value) else value)
                for key, value in asdict(self).items()}


def _uniform_step(time: np.ndarray) -> float:
    steps = np.diff(time)
    if steps.size == 0 or not np.all(steps > 0.0):
        raise ValueError("time must hold at least 2 strictly increasing samples")
    step = float(np.median(steps))
    if not np.allclose(steps, step, rtol=1e-6, atol=1e-12):
        raise ValueError("effort statistics need uniform samples (a constant time step)")
    return step


def effort_statistics(time: np.ndarray, steering: np.ndarray, *,
                      centre_error: np.ndarray | None = None,
                      shift: np.ndarray | None = None) -> EffortSummary:
    """Effort and smoothness of one run from its uniformly sampled traces.

    Parameters
    ----------
    time : ndarray
        Sample times [s], uniform, at least 3 samples.
    steering : ndarray
        Wheel steering angle δ at each time [rad].
    centre_error : ndarray, optional
        Lateral error of the rear-axle centre at each time [m].
    shift : ndarray, optional
        Side-shift position q at each time [m].

    Returns
    -------
    EffortSummary

    Raises
    ------
    ValueError
        For arrays of different lengths, fewer than 3 samples, a non-uniform time step or
        non-finite values.
    """
    time = np.asarray(time, dtype=float)
    steering = np.asarray(steering, dtype=float)
    arrays = {"steering": steering}
    if centre_error is not None:
        arrays["centre_error"] = np.asarray(centre_error, dtype=float)
    if shift is not None:
        arrays["shift"] = np.asarray(shift, dtype=float)
    for name, array in arrays.items():
        if array.shape != time.shape:
            raise ValueError(f"{name} must have the shape of time {time.shape}, got "
                             f"{array.shape}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} holds non-finite values")
    if time.size < 3:
        raise ValueError("effort statistics need at least 3 samples")
    step = _uniform_step(time)
    rate = np.diff(steering) / step
    jerk = np.diff(steering, 2) / step**2
    nan = math.nan
    centre_rms = centre_max = nan
    if "centre_error" in arrays:
        centre = np.abs(arrays["centre_error"])
        centre_rms = float(np.sqrt(np.mean(centre**2)))
        centre_max = float(centre.max())
    stroke_p95 = stroke_max = travel = nan
    if "shift" in arrays:
        q = arrays["shift"]
        stroke_p95 = float(np.percentile(np.abs(q), 95.0))
        stroke_max = float(np.max(np.abs(q)))
        travel = float(np.sum(np.abs(np.diff(q))))
    return EffortSummary(
        steering_rate_rms=float(np.sqrt(np.mean(rate**2))),
        steering_rate_max=float(np.max(np.abs(rate))),
        steering_jerk_rms=float(np.sqrt(np.mean(jerk**2))),
        centre_error_rms=centre_rms, centre_error_max=centre_max,
        shift_stroke_p95=stroke_p95, shift_stroke_max=stroke_max, shift_travel=travel)
