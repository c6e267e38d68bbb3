"""Effort and smoothness statistics against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.experiments.analyses.effort import effort_statistics

#: Finite differences of a sinusoid sampled 100 times per period, relative to the derivative.
DIFFERENCES = 2e-3


def _sinusoid(amplitude: float, period: float, periods: int = 5, per_period: int = 100):
    time = np.arange(periods * per_period + 1) * (period / per_period)
    return time, amplitude * np.sin(2 * np.pi * time / period)


@settings(max_examples=50, deadline=None)
@given(amplitude=st.floats(0.01, 0.5), period=st.floats(1.0, 60.0))
def test_a_sinusoidal_steering_has_the_closed_form_rate_and_jerk(amplitude, period):
    time, steering = _sinusoid(amplitude, period)
    omega = 2 * np.pi / period
    found = effort_statistics(time, steering)
    assert found.steering_rate_rms == pytest.approx(amplitude * omega / math.sqrt(2),
                                                    rel=DIFFERENCES)
    assert found.steering_rate_max == pytest.approx(amplitude * omega, rel=DIFFERENCES)
    assert found.steering_jerk_rms == pytest.approx(amplitude * omega**2 / math.sqrt(2),
                                                    rel=DIFFERENCES)
    assert math.isnan(found.shift_travel) and math.isnan(found.centre_error_rms)


def test_a_side_shift_travels_four_amplitudes_a_period_and_uses_its_stroke():
    time, shift = _sinusoid(0.1, 4.0, periods=3)
    found = effort_statistics(time, np.zeros_like(time), shift=shift,
                              centre_error=np.full_like(time, -0.02))
    assert found.shift_travel == pytest.approx(3 * 4 * 0.1, rel=1e-3)
    assert found.shift_stroke_max == pytest.approx(0.1, rel=1e-3)
    assert 0.09 < found.shift_stroke_p95 < 0.1
    assert found.centre_error_rms == pytest.approx(0.02)
    assert found.centre_error_max == pytest.approx(0.02)
    assert found.steering_rate_rms == 0.0
    assert found.to_json()["shift_travel"] == pytest.approx(1.2, rel=1e-3)


def test_bad_traces_are_refused():
    time = np.arange(10) * 0.1
    with pytest.raises(ValueError, match="uniform samples"):
        effort_statistics(np.r_[time, 5.0], np.zeros(11))
    with pytest.raises(ValueError, match="shape of time"):
        effort_statistics(time, np.zeros(9))
    with pytest.raises(ValueError, match="non-finite"):
        effort_statistics(time, np.r_[np.zeros(9), np.nan])
    with pytest.raises(ValueError, match="at least 3"):
        effort_statistics(time[:2], np.zeros(2))
