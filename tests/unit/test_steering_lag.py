"""The online estimate of the steering lag τ and dead time T_d (observers.steering_lag).

The plant here is the closed form of a first-order lag behind held, delayed commands: between
two instants at which the command reaching the actuator changes, δ(t) = u + (δ₀ − u) e^(−t/τ).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.controllers import PreviewParams
from hitchtrack.models.actuator import actuator_response
from hitchtrack.observers.steering_lag import (
    LAG_STATE_SIZE,
    lag_estimates,
    lag_init,
    lag_predict,
    lag_sent,
    lag_started,
    lag_update,
)
from hitchtrack.params import SteeringActuatorParams

#: Control period [s].
PERIOD = 0.1
#: Noise-free: the estimate recovers τ within 2 % and T_d within 2 % of T_d (or 2 ms).
NOISE_FREE = 0.02
#: With 1 mrad of white noise on the measured angle: τ within 5 %, T_d within 20 ms.
NOISY_LAG = 0.05
NOISY_DEAD_TIME = 0.02
#: The estimator's bounds in these tests: τ in [0.2, 5] s, T_d in [0, 0.5] s.
BOUNDS = (0.2, 5.0, 0.5)
#: Memory of the fit [s] and the smallest command-to-angle difference it learns from [rad].
DECAY = math.exp(-PERIOD / 30.0)
EXCITATION = 0.002


def first_order_with_delay(commands: np.ndarray, time_constant: float, dead_time: float,
                           *, deadband: float = 0.0, max_rate: float = math.inf,
                           initial: float = 0.0) -> np.ndarray:
    """The angle at each tick: ``commands[k]`` sent at k T, reaching the actuator T_d later.

    Without dead zone and rate limit the closed form above; with them, fine Euler steps.
    """
    n = commands.size
    out = np.empty(n)
    angle = initial
    out[0] = angle
    # Instants at which the acting command changes, over one period: [k T, k T + θ) sees the
    # command sent d + 1 ticks earlier, [k T + θ, (k + 1) T) the one sent d ticks earlier.
    whole = int(dead_time / PERIOD + 1e-12)
    within = dead_time - whole * PERIOD

    def sent(index: int) -> float:
        return initial if index < 0 else commands[index]

    def advance(angle: float, command: float, duration: float) -> float:
        if deadband == 0.0 and math.isinf(max_rate):
            return command + (angle - command) * math.exp(-duration / time_constant)
        steps = max(1, round(duration / 1e-4))
        h = duration / steps
        for _ in range(steps):
            error = command - angle
            error = math.copysign(max(abs(error) - deadband, 0.0), error)
            rate = max(-max_rate, min(max_rate, error / time_constant))
            angle += h * rate
        return angle

    for k in range(n - 1):
        if within > 0.0:
            angle = advance(angle, sent(k - whole - 1), within)
        angle = advance(angle, sent(k - whole), PERIOD - within)
        out[k + 1] = angle
    return out


def _commands(count: int, seed: int) -> np.ndarray:
    """Steps every 2 s between ±0.3 rad with a little jitter: a turning robot's commands."""
    rng = np.random.default_rng(seed)
    steps = np.repeat(rng.uniform(-0.3, 0.3, count // 20 + 1), 20)[:count]
    return steps + 0.02 * rng.standard_normal(count)


def _estimate(commands: np.ndarray, measured: np.ndarray, *, start=(1.0, 0.0),
              max_rate: float = 0.0) -> tuple[np.ndarray, list[tuple[float, ...]]]:
    state = np.zeros(LAG_STATE_SIZE)
    assert not lag_started(state)
    lag_init(state, start[0], start[1], PERIOD, *BOUNDS)
    assert lag_started(state)
    history = []
    for command, angle in zip(commands, measured):
        lag_update(state, angle, EXCITATION, DECAY, max_rate)
        history.append(lag_estimates(state))
        lag_sent(state, command)
    return state, history


@pytest.mark.parametrize(("time_constant", "dead_time"),
                         [(1.0, 0.0), (1.6, 0.2), (0.7, 0.13), (2.0, 0.37), (0.5, 0.05)])
def test_the_lag_and_dead_time_of_a_noise_free_response_are_recovered(time_constant,
                                                                       dead_time):
    commands = _commands(600, seed=1)
    measured = first_order_with_delay(commands, time_constant, dead_time)
    state, _ = _estimate(commands, measured)
    lag, delay, bias, deadband = lag_estimates(state)
    assert lag == pytest.approx(time_constant, rel=NOISE_FREE)
    assert delay == pytest.approx(dead_time, abs=max(NOISE_FREE * dead_time, 0.002))
    assert abs(bias) < 1e-4
    assert deadband < 1e-3


@pytest.mark.parametrize(("time_constant", "dead_time"), [(1.6, 0.2), (0.7, 0.13)])
def test_with_sensor_noise_the_estimate_stays_within_its_tolerance(time_constant, dead_time):
    commands = _commands(900, seed=2)
    rng = np.random.default_rng(3)
    measured = (first_order_with_delay(commands, time_constant, dead_time)
                + 1e-3 * rng.standard_normal(commands.size))
    state, _ = _estimate(commands, measured)
    lag, delay, _, _ = lag_estimates(state)
    assert lag == pytest.approx(time_constant, rel=NOISY_LAG)
    assert delay == pytest.approx(dead_time, abs=NOISY_DEAD_TIME)


def test_the_library_actuator_and_the_closed_form_agree():
    # The test's plant is the simulator's (models.actuator) on a plain lag with dead time.
    commands = _commands(200, seed=4)
    times = np.arange(commands.size) * PERIOD
    simulated = actuator_response(times, commands,
                                  SteeringActuatorParams(time_constant=1.3, dead_time=0.17),
                                  initial=0.0)
    np.testing.assert_allclose(simulated, first_order_with_delay(commands, 1.3, 0.17),
                               rtol=0, atol=1e-9)


def test_a_dead_zone_is_fitted_and_leaves_the_lag_right():
    commands = _commands(900, seed=5)
    deadband = math.radians(0.8)
    measured = first_order_with_delay(commands, 1.3, 0.1, deadband=deadband)
    state, _ = _estimate(commands, measured)
    lag, delay, _, fitted = lag_estimates(state)
    assert lag == pytest.approx(1.3, rel=NOISY_LAG)
    assert delay == pytest.approx(0.1, abs=NOISY_DEAD_TIME)
    assert fitted == pytest.approx(deadband, rel=0.1)


@pytest.mark.parametrize("known", [True, False])
def test_a_rate_limit_does_not_pull_the_lag(known):
    # 0.2 rad/s binds on every 0.3 rad step: those samples are left out (the known limit, or
    # the constant step of a wheel turning at it).
    commands = _commands(900, seed=6)
    measured = first_order_with_delay(commands, 1.3, 0.1, max_rate=0.2)
    state, _ = _estimate(commands, measured, max_rate=0.2 if known else 0.0)
    lag, delay, _, _ = lag_estimates(state)
    assert lag == pytest.approx(1.3, rel=NOISY_LAG)
    assert delay == pytest.approx(0.1, abs=NOISY_DEAD_TIME)


def test_a_constant_command_holds_the_estimate():
    commands = _commands(400, seed=7)
    held = np.concatenate([commands, np.full(600, commands[-1])])
    measured = first_order_with_delay(held, 1.6, 0.2)
    _, history = _estimate(held, measured, start=(0.8, 0.0))
    # Once the wheel has reached the held command (|error| < EXCITATION, ≈ 8 τ), nothing moves.
    settled = 400 + 100
    assert all(item == history[settled] for item in history[settled:])
    # Never excited: the model's values, exactly.
    still = np.full(300, 0.1)
    _, history = _estimate(still, np.full(300, 0.1), start=(0.8, 0.1))
    assert history[-1][:2] == pytest.approx((0.8, 0.1), abs=1e-12)


def test_the_predicted_angle_is_the_angle_one_dead_time_later():
    commands = _commands(300, seed=8)
    measured = first_order_with_delay(commands, 1.6, 0.2)  # 0.2 s = 2 ticks exactly
    state, _ = _estimate(commands[:150], measured[:150], start=(1.6, 0.2))
    assert lag_predict(state, measured[150], 1.6, 0.2) == pytest.approx(measured[152],
                                                                          abs=1e-12)
    assert lag_predict(state, measured[150], 1.6, 0.0) == measured[150]
    # A fractional dead time (one tick and 30 ms): the simulator's actuator read at t + T_d.
    measured = first_order_with_delay(commands, 1.6, 0.13)
    state, _ = _estimate(commands[:150], measured[:150], start=(1.6, 0.13))
    times = np.append(np.arange(151) * PERIOD, 150 * PERIOD + 0.13)
    later = actuator_response(times, np.append(commands[:151], 0.0),
                              SteeringActuatorParams(time_constant=1.6, dead_time=0.13),
                              initial=0.0)[-1]
    assert lag_predict(state, measured[150], 1.6, 0.13) == pytest.approx(later, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-10.0, 10.0) | st.just(math.nan) | st.just(math.inf),
                          st.floats(-1.0, 1.0)), min_size=1, max_size=80),
       st.floats(0.2, 5.0), st.floats(0.0, 0.5))
def test_the_estimates_stay_within_their_bounds_and_are_never_nan(samples, lag, dead_time):
    state = np.zeros(LAG_STATE_SIZE)
    lag_init(state, lag, dead_time, PERIOD, *BOUNDS)
    for measured, command in samples:
        lag_update(state, measured, 0.0, DECAY, 0.0)
        estimate, delay, bias, deadband = lag_estimates(state)
        assert BOUNDS[0] <= estimate <= BOUNDS[1]
        assert 0.0 <= delay <= BOUNDS[2]
        assert math.isfinite(bias) and math.isfinite(deadband) and deadband >= 0.0
        predicted = lag_predict(state, 0.1, estimate, delay)
        assert math.isfinite(predicted)
        lag_sent(state, command)


@pytest.mark.parametrize(("field", "value"), [
    ("adaptation", 1), ("compensate_deadband", "yes"), ("adaptation_memory", 0.0),
    ("adaptation_excitation", -0.1), ("min_time_constant", 0.0), ("max_time_constant", 0.1),
    ("max_dead_time", 0.6), ("actuator_dead_time", 0.7), ("steering_max_rate", -1.0),
    ("sideslip_bias_prior", -1.0), ("sideslip_scale_prior", 0.0)])
def test_the_preview_parameters_of_adaptation_are_checked(field, value):
    with pytest.raises((TypeError, ValueError), match=field):
        PreviewParams(**{field: value})
