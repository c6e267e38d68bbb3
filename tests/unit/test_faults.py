"""Sensor faults between the plant and the tracker, and the loop through the tracker."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.controllers import Backstepping, Predictive
from hitchtrack.observers import NoSideslip
from hitchtrack.params import mount
from hitchtrack.paths import validation_path
from hitchtrack.runtime import Tracker
from hitchtrack.simulation import (
    FaultInjector,
    GnssDropout,
    GnssLatency,
    GnssOutliers,
    GnssRate,
    HeadingBias,
    Scenario,
    StuckSteering,
    parse_fault,
    simulate,
    simulate_tracked,
)
from hitchtrack.simulation.faults import Reading

PERIOD = 0.1


def _readings(count: int) -> list[tuple[float, Reading]]:
    """A robot moving 0.1 m per tick along x, steering 0.01 rad more each tick."""
    return [(k * PERIOD, Reading(k * PERIOD, 0.0, 0.0, 0.01 * k, k * PERIOD, "rtk-fixed"))
            for k in range(count)]


def _through(faults, count: int = 100, seed: int = 0) -> list[tuple[float, Reading, Reading]]:
    injector = FaultInjector(faults, seed=seed)
    return [(t, reading, injector.apply(reading, t)) for t, reading in _readings(count)]


def test_a_dropout_removes_the_position_in_its_window_only():
    for t, truth, seen in _through([GnssDropout(start=2.0, duration=1.0)]):
        if 2.0 <= t < 3.0 - 1e-9:
            assert seen.quality == "none" and math.isnan(seen.x) and math.isnan(seen.heading)
            assert seen.steering == truth.steering
        elif not 2.0 - 1e-9 < t < 3.0 + 1e-9:
            assert seen == truth


def test_outliers_jump_by_their_magnitude_at_their_rate():
    rows = _through([GnssOutliers(rate=1.0, magnitude=1.5)], count=20_000, seed=3)
    jumps = [math.hypot(seen.x - truth.x, seen.y - truth.y) for _, truth, seen in rows
             if seen != truth]
    assert jumps == pytest.approx([1.5] * len(jumps), abs=EXACT)
    expected = 1.0 * PERIOD * (len(rows) - 1)  # rate × time
    assert abs(len(jumps) - expected) < 4.0 * math.sqrt(expected)
    assert all(seen.quality == "rtk-fixed" for _, _, seen in rows)


def test_a_low_rate_repeats_the_last_fix_with_its_time():
    rows = _through([GnssRate(rate=2.0, start=1.0, duration=3.0)])
    inside = [(t, seen) for t, _, seen in rows if 1.0 <= t < 4.0 - 1e-9]
    fix_times = sorted({seen.fix_time for _, seen in inside})
    assert np.diff(fix_times) == pytest.approx([0.5] * (len(fix_times) - 1), abs=1e-9)
    assert all(seen.steering == pytest.approx(0.01 * round(t / PERIOD)) for t, seen in inside)
    assert all(t - seen.fix_time < 0.5 - 1e-9 for t, seen in inside)


def test_latency_gives_the_reading_taken_delay_ago():
    for t, truth, seen in _through([GnssLatency(delay=0.3)]):
        if t >= 0.3 - 1e-9:
            assert seen.fix_time == pytest.approx(t - 0.3, abs=1e-9)
            assert seen.x == pytest.approx(t - 0.3, abs=1e-9)
            assert seen.steering == truth.steering


def test_a_heading_bias_adds_to_the_heading_in_its_window():
    for t, truth, seen in _through([HeadingBias(bias=0.05, start=1.0, duration=2.0)]):
        inside = 1.0 <= t < 3.0
        assert seen.heading == truth.heading + (0.05 if inside else 0.0)


def test_a_stuck_steering_sensor_keeps_its_first_value():
    rows = _through([StuckSteering(start=2.0, duration=2.0)])
    inside = [seen.steering for t, _, seen in rows if 2.0 <= t < 4.0]
    assert inside == [pytest.approx(0.2)] * len(inside)
    assert rows[-1][2].steering == rows[-1][1].steering


def test_parse_fault_reads_the_cli_form_and_rejects_bad_input():
    assert parse_fault("outliers:rate=0.2,magnitude=2") == GnssOutliers(rate=0.2, magnitude=2.0)
    assert parse_fault("heading-bias:bias=-0.01,duration=none") == HeadingBias(bias=-0.01)
    with pytest.raises(ValueError, match="unknown fault"):
        parse_fault("earthquake")
    with pytest.raises(ValueError, match="unknown"):
        parse_fault("latency:lag=0.1")
    with pytest.raises(ValueError, match="number"):
        parse_fault("latency:delay=soon")
    with pytest.raises(ValueError, match="delay"):
        parse_fault("latency:delay=-1")
    with pytest.raises(TypeError, match="not a fault"):
        FaultInjector(["dropout"])  # type: ignore[list-item]


def test_the_tracker_in_the_loop_reproduces_simulate_when_nothing_is_wrong():
    path = validation_path()
    scenario = Scenario(path=path, implement=mount("RL"), plant="kinematic")
    direct = simulate(scenario, Backstepping(implement=mount("RL")))
    tracked = simulate_tracked(scenario, Tracker(path, Backstepping(implement=mount("RL")),
                                                 sideslip=NoSideslip()))
    assert tracked.result.status == direct.status == "completed"
    assert tracked.stop_reason == "" and tracked.non_finite_commands == 0
    assert set(tracked.tracker.status.tolist()) == {"ok"}
    np.testing.assert_allclose(tracked.result.trace.implement_error,
                               direct.trace.implement_error, rtol=0.0, atol=1e-9)


def test_a_long_dropout_stops_the_run_and_a_short_one_does_not():
    path = validation_path()
    scenario = Scenario(path=path, implement=mount("RR"))

    def run(duration: float):
        return simulate_tracked(scenario, Tracker(path, Predictive(implement=mount("RR"))),
                                [GnssDropout(start=10.0, duration=duration)])

    short = run(1.0)
    assert short.result.status == "completed" and not short.stop_reason
    assert "gnss-lost" in short.tracker.reason.tolist()
    limit = Tracker(path, Predictive(implement=mount("RR"))).supervisor.params
    long = run(limit.dead_reckoning_time + 1.0)
    assert long.result.status == "stopped" and long.stop_reason == "localisation-lost"
    assert long.stop_time == pytest.approx(10.0 + limit.dead_reckoning_time + PERIOD,
                                           abs=PERIOD + 1e-9)


def test_the_loop_needs_the_trackers_path_and_implement():
    path = validation_path()
    with pytest.raises(ValueError, match="path and implement"):
        simulate_tracked(Scenario(path=path, implement=mount("FL")),
                         Tracker(path, Predictive(implement=mount("RR"))))
