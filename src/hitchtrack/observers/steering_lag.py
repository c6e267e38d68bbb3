"""Online estimate of the steering actuator's lag τ and dead time T_d from commands and angles.

The actuator is modelled, in the measured angle δ_m, as a first-order lag behind the command
held over each control period T and delayed by T_d = d T + θ (d whole periods, 0 ≤ θ ≤ T).
Sampled at the control ticks this is exact (zero-order hold)::

    δ_k − δ_(k−1) = p1 (u_(k−2−d) − δ_(k−1)) + p2 (u_(k−1−d) − u_(k−2−d)) + p3 − p4 sign(e)

with p1 = 1 − e^(−T/τ), p2 = 1 − e^(−(T−θ)/τ), u_j the command sent at tick j, e = u_(k−2−d) −
δ_(k−1) the error the actuator acts on, p3 a bias (an actuator that closes its loop on another
angle than the measured one) and p4 = p1 b, the effect of a dead zone of half-width b. For
each candidate d = 0 … D−1 a recursive least-squares fit with exponential forgetting
estimates (p1, p2, p3, p4); the candidate whose a-priori prediction errors are smallest
(exponentially weighted, with a hysteresis of :data:`SWITCH_RATIO`) gives

    τ = −T / ln(1 − p1),    θ = T + τ ln(1 − p2),    T_d = d T + θ,

clipped to the bounds given. A sample updates the fits only when it carries information and
the model holds:

* **excitation**: some command in the window differs from the measured angle by at least
  ``excitation`` [rad] (a constant command that the wheel has reached leaves the estimate
  where it is; no covariance wind-up);
* **the wheel moved**: a wheel held by the dead zone (|δ_k − δ_(k−1)| < :data:`STUCK_STEP`)
  says nothing about τ;
* **no rate limit**: a step of at least :data:`RATE_SHARE` of the known rate limit over T,
  or equal to the step before (:data:`PLATEAU_SHARE`: the wheel turning at a constant rate),
  is left out (the lag is not what limits it);
* **no outlier**: the a-priori error is clipped at :data:`OUTLIER_SIGMAS` times its running
  RMS (Huber), so a step the model cannot explain moves the fit by a bounded amount.

The fits start from the model's τ and T_d (:func:`lag_init`) with a prior covariance of
:data:`PRIOR_SD` (the estimate leaves the model's values as data arrive). Everything is a
numba-jitable function of floats and one state array (:func:`lag_update`), so the preview
controller's tick calls it on every engine.
"""

from __future__ import annotations

import math

import numpy as np

from hitchtrack.laws._numeric import kernel

__all__ = [
    "LAG_CANDIDATES",
    "LAG_STATE_SIZE",
    "lag_estimates",
    "lag_init",
    "lag_predict",
    "lag_sent",
    "lag_started",
    "lag_update",
]

#: Largest number of whole-period delays d tried (with T = 0.1 s: T_d up to 0.8 s).
LAG_CANDIDATES = 8
#: Parameters of each candidate's fit: p1, p2, p3 (bias), p4 (dead zone).
_P = 4
#: Floats per candidate: the parameters, the covariance (P × P), the weighted cost.
_BLOCK = _P + _P * _P + 1
#: Header: count of accepted samples, the selected candidate, the last measured angle and
#: step, the running squared error, number of candidates, period, τ_min, τ_max, T_d max, then
#: the command history (the latest first).
(_ACCEPTED, _SELECTED, _LAST_ANGLE, _LAST_STEP, _ERROR_SQUARE, _CANDIDATES, _PERIOD, _LAG_MIN,
 _LAG_MAX, _DEAD_MAX) = range(10)
_HISTORY = 10
#: Commands kept: enough for the largest candidate (u_(k−2−d)).
_HISTORY_SIZE = LAG_CANDIDATES + 2
_BLOCKS = _HISTORY + _HISTORY_SIZE
#: Length of the estimator's state array.
LAG_STATE_SIZE = _BLOCKS + LAG_CANDIDATES * _BLOCK

#: Prior standard deviations of (p1, p2, p3 [rad], p4 [rad]) relative to the measurement
#: error scale :data:`ERROR_SCALE` (the information one sample of 0.05 rad excitation brings
#: outweighs the prior).
PRIOR_SD = (0.05, 0.05, 0.005, 0.002)
#: Scale of the one-tick prediction error the prior is weighed against [rad].
ERROR_SCALE = 1e-3
#: A candidate replaces the selected one when its weighted cost is below this share of it.
SWITCH_RATIO = 0.8
#: A one-tick step smaller than this means the wheel did not move (dead zone) [rad].
STUCK_STEP = 1e-6
#: Steps above this share of the rate limit times T are left out.
RATE_SHARE = 0.95
#: Two successive steps equal within this share are a rate limit acting (a first-order lag's
#: steps shrink by e^(−T/τ) per tick), whether or not the limit is known.
PLATEAU_SHARE = 1e-3
#: The a-priori error is clipped at this many running RMS (Huber).
OUTLIER_SIGMAS = 4.0
#: Floor of that running RMS [rad].
ERROR_FLOOR = 1e-5
#: Largest dead-zone half-width the fit reports [rad].
MAX_DEADBAND = 0.05


@kernel
def _clip(value: float, low: float, high: float) -> float:
    if value < low:
        return low
    if value > high:
        return high
    return value


@kernel
def _parameters_of(time_constant: float, dead_time: float, candidate: int,
                   period: float) -> tuple[float, float]:
    """(p1, p2) of a lag τ [s] and dead time T_d [s] seen through candidate d (θ clipped)."""
    decay = math.exp(-period / time_constant)
    within = _clip(dead_time - candidate * period, 0.0, period)
    return 1.0 - decay, 1.0 - math.exp(-(period - within) / time_constant)


@kernel
def lag_init(state: np.ndarray, time_constant: float, dead_time: float, period: float,
             min_time_constant: float, max_time_constant: float, max_dead_time: float) -> None:
    """Start the estimator at the model's lag τ [s] and dead time T_d [s] (fills ``state``).

    ``period`` is T [s], the bounds are the physical ranges the estimates are clipped to
    (τ in [min, max] [s], T_d in [0, max] [s]; the candidates cover whole periods up to
    ``max_dead_time``, at most :data:`LAG_CANDIDATES` of them).
    """
    state[:] = 0.0
    count = int(max_dead_time / period + 1e-9) + 1
    if count > LAG_CANDIDATES:
        count = LAG_CANDIDATES
    state[_CANDIDATES] = count
    state[_PERIOD] = period
    state[_LAG_MIN] = min_time_constant
    state[_LAG_MAX] = max_time_constant
    state[_DEAD_MAX] = max_dead_time
    state[_LAST_ANGLE] = math.nan
    start = _clip(time_constant, min_time_constant, max_time_constant)
    delay = _clip(dead_time, 0.0, max_dead_time)
    chosen = int(delay / period + 1e-9)
    if chosen > count - 1:
        chosen = count - 1
    state[_SELECTED] = chosen
    for candidate in range(count):
        base = _BLOCKS + candidate * _BLOCK
        first, second = _parameters_of(start, delay, candidate, period)
        state[base] = first
        state[base + 1] = second
        for index in range(_P):
            sd = PRIOR_SD[index] / ERROR_SCALE
            state[base + _P + index * _P + index] = sd * sd


@kernel
def lag_started(state: np.ndarray) -> bool:
    """Whether :func:`lag_init` filled ``state`` (a zero array is not started)."""
    return state[_PERIOD] > 0.0


@kernel
def lag_estimates(state: np.ndarray) -> tuple[float, float, float, float]:
    """(τ [s], T_d [s], bias [rad per tick], dead-zone half-width [rad]) of the selected fit.

    Clipped to the bounds given to :func:`lag_init`; never NaN.
    """
    period = state[_PERIOD]
    low = state[_LAG_MIN]
    high = state[_LAG_MAX]
    candidate = int(state[_SELECTED])
    base = _BLOCKS + candidate * _BLOCK
    first = state[base]
    second = state[base + 1]
    # p1 = 1 − e^(−T/τ): p1 ≤ 0 is an infinitely slow lag, p1 ≥ 1 an instant one.
    smallest = 1.0 - math.exp(-period / high)
    largest = 1.0 - math.exp(-period / low)
    first = _clip(first, smallest, largest) if math.isfinite(first) else smallest
    time_constant = _clip(-period / math.log(1.0 - first), low, high)
    # p2 = 1 − e^(−(T−θ)/τ) within [0, p1] (θ within [0, T]).
    second = _clip(second, 0.0, first) if math.isfinite(second) else first
    within = _clip(period + time_constant * math.log(1.0 - second), 0.0, period)
    dead_time = _clip(candidate * period + within, 0.0, state[_DEAD_MAX])
    bias = state[base + 2]
    deadband = state[base + 3] / first
    if not math.isfinite(bias):
        bias = 0.0
    deadband = _clip(deadband, 0.0, MAX_DEADBAND) if math.isfinite(deadband) else 0.0
    return time_constant, dead_time, bias, deadband


@kernel
def _command(state: np.ndarray, back: int) -> float:
    """u_(k−back): the command sent ``back`` ticks before the last one (back ≥ 1)."""
    return state[_HISTORY + back - 1]


@kernel
def lag_update(state: np.ndarray, measured: float, excitation: float, memory_decay: float,
               max_rate: float) -> None:
    """Take the angle measured at this tick, δ_k [rad], into the fits (before the command).

    ``excitation`` [rad] is the smallest command-to-angle difference a sample must carry,
    ``memory_decay`` = e^(−T/τ_m) the weight an accepted sample keeps of the past, ``max_rate``
    the known steering rate limit [rad/s] (0 or inf: none). Non-finite angles are ignored.
    Call :func:`lag_sent` with the command sent at this tick afterwards.
    """
    if not math.isfinite(measured):
        return
    previous = state[_LAST_ANGLE]
    state[_LAST_ANGLE] = measured
    if math.isnan(previous):
        # The first angle: before any command the actuator holds it.
        for index in range(_HISTORY_SIZE):
            state[_HISTORY + index] = measured
        return
    count = int(state[_CANDIDATES])
    step = measured - previous
    last_step = state[_LAST_STEP]
    state[_LAST_STEP] = step
    if math.fabs(step) < STUCK_STEP:
        return
    period = state[_PERIOD]
    if max_rate > 0.0 and math.fabs(step) >= RATE_SHARE * max_rate * period:
        return
    if math.fabs(step - last_step) <= PLATEAU_SHARE * math.fabs(step):
        return
    largest = 0.0
    for back in range(1, count + 2):
        gap = math.fabs(_command(state, back) - previous)
        if gap > largest:
            largest = gap
    if largest < excitation:
        return
    rms = math.sqrt(state[_ERROR_SQUARE]) if state[_ACCEPTED] > 0 else 0.0
    limit = OUTLIER_SIGMAS * (rms if rms > ERROR_FLOOR else ERROR_FLOOR)
    selected = int(state[_SELECTED])
    regressors = np.empty(_P)
    gains = np.empty(_P)
    for candidate in range(count):
        base = _BLOCKS + candidate * _BLOCK
        held = _command(state, candidate + 2)
        error = held - previous
        regressors[0] = error
        regressors[1] = _command(state, candidate + 1) - held
        regressors[2] = 1.0
        regressors[3] = -1.0 if error > 0.0 else 1.0 if error < 0.0 else 0.0
        predicted = 0.0
        for i in range(_P):
            predicted += state[base + i] * regressors[i]
        residual = step - predicted
        if candidate == selected:
            state[_ERROR_SQUARE] = (memory_decay * state[_ERROR_SQUARE]
                                    + (1.0 - memory_decay) * residual * residual)
            if state[_ACCEPTED] == 0:
                state[_ERROR_SQUARE] = residual * residual
        state[base + _P + _P * _P] = (memory_decay * state[base + _P + _P * _P]
                                      + residual * residual)
        clipped = _clip(residual, -limit, limit) if state[_ACCEPTED] > 0 else residual
        # RLS with forgetting: K = P φ / (λ + φᵀ P φ), θ += K r, P = (P − K φᵀ P) / λ.
        denominator = memory_decay
        for i in range(_P):
            total = 0.0
            for j in range(_P):
                total += state[base + _P + i * _P + j] * regressors[j]
            gains[i] = total
            denominator += regressors[i] * total
        for i in range(_P):
            state[base + i] += gains[i] / denominator * clipped
        for i in range(_P):
            for j in range(_P):
                index = base + _P + i * _P + j
                state[index] = (state[index] - gains[i] * gains[j] / denominator) / memory_decay
        # No covariance wind-up beyond the prior.
        for i in range(_P):
            sd = PRIOR_SD[i] / ERROR_SCALE
            diagonal = base + _P + i * _P + i
            if state[diagonal] > sd * sd:
                shrink = sd * sd / state[diagonal]
                for j in range(_P):
                    state[base + _P + i * _P + j] *= math.sqrt(shrink)
                    state[base + _P + j * _P + i] *= math.sqrt(shrink)
    state[_ACCEPTED] += 1.0
    best = selected
    best_cost = state[_BLOCKS + selected * _BLOCK + _P + _P * _P]
    for candidate in range(count):
        cost = state[_BLOCKS + candidate * _BLOCK + _P + _P * _P]
        if cost < SWITCH_RATIO * best_cost:
            best = candidate
            best_cost = cost
    state[_SELECTED] = best


@kernel
def lag_sent(state: np.ndarray, command: float) -> None:
    """Record the command sent at this tick [rad] (after :func:`lag_update`)."""
    for index in range(_HISTORY_SIZE - 1, 0, -1):
        state[_HISTORY + index] = state[_HISTORY + index - 1]
    state[_HISTORY] = command


@kernel
def lag_predict(state: np.ndarray, measured: float, time_constant: float,
                dead_time: float) -> float:
    """The angle [rad] when the command sent now starts to act, T_d [s] from now.

    From the measured angle δ_k [rad] through the commands already in flight (the first-order
    lag τ [s], each command held over T and delayed by T_d); ``measured`` when T_d = 0.
    """
    if dead_time <= 0.0:
        return measured
    period = state[_PERIOD]
    whole = int(dead_time / period + 1e-9)
    if whole > _HISTORY_SIZE - 2:
        whole = _HISTORY_SIZE - 2
    within = dead_time - whole * period
    angle = measured
    # T_d = w T + θ: over [t_k, t_k + θ] the command sent w + 1 ticks ago acts, then those
    # sent w, …, 1 ticks ago for T each.
    if within > 0.0:
        command = _command(state, whole + 1)
        angle = command + (angle - command) * math.exp(-within / time_constant)
    decay = math.exp(-period / time_constant)
    for back in range(whole, 0, -1):
        command = _command(state, back)
        angle = command + (angle - command) * decay
    return angle
