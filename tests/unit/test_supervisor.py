"""The tracker's supervisor: every reason, the steering it sends, and recovery."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import EXACT
from hitchtrack.controllers import Backstepping, Predictive
from hitchtrack.observers import NoSideslip
from hitchtrack.params import ALPO, ImplementPoint, from_mapping, mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.runtime import (
    REASONS,
    TRACKER_STATUSES,
    GnssFix,
    SupervisorParams,
    Tracker,
    TrackerCommand,
)
from hitchtrack.runtime import tracker as tracker_module
from hitchtrack.types import Command, Observation

LINE = Path.from_segments([Straight(100.0)])
PERIOD = 0.1
#: The mount used on LINE: FL at offset −0.3 m puts the implement 0.2 m left of the path.
OFFSET = -0.3


def _tracker(path: Path = LINE, implement: ImplementPoint | None = None, **params: float
             ) -> Tracker:
    return Tracker(path, Backstepping(implement=implement or mount("FL")),
                   sideslip=NoSideslip(), supervisor=SupervisorParams(**params))


class Driver:
    """Feeds a tracker the poses of a robot driving LINE at 1 m/s, with optional faults."""

    def __init__(self, tracker: Tracker, s: float = 10.0) -> None:
        self.tracker = tracker
        self.s = s
        self.t = 0.0

    def tick(self, *, offset: float = OFFSET, steering: float = 0.0, **changes: object
             ) -> TrackerCommand:
        values: dict[str, object] = dict(x=self.s, y=offset, heading=0.0, speed=1.0,
                                         steering=steering, t=self.t)
        values.update(changes)
        command = self.tracker.step(**values)  # type: ignore[arg-type]
        self.s += PERIOD
        self.t += PERIOD
        return command

    def ticks(self, count: int, **changes: object) -> list[TrackerCommand]:
        return [self.tick(**changes) for _ in range(count)]


def _rate_limited(commands: list[TrackerCommand], rate: float) -> bool:
    return all(abs(b.steering - a.steering) <= rate * PERIOD + EXACT
               for a, b in itertools.pairwise(commands))


def test_good_measurements_are_ok():
    commands = Driver(_tracker()).ticks(20)
    assert {command.status for command in commands} == {"ok"}
    assert all(command.reason == "" and not command.stop_requested for command in commands)
    assert commands[-1].implement_error == pytest.approx(0.2, abs=EXACT)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e12, None, "x"])
def test_a_bad_position_is_dead_reckoned_then_stops_then_recovers(bad):
    driver = Driver(_tracker(dead_reckoning_time=1.0))
    driver.ticks(10)
    lost = driver.ticks(10, x=bad)
    assert all(command.status == "degraded" and command.reason == "pose-invalid"
               for command in lost)
    # Dead reckoning at 1 m/s along the heading: the abscissa keeps advancing.
    assert lost[-1].rear_abscissa == pytest.approx(driver.s - PERIOD, abs=1e-6)
    stopped = driver.ticks(20, x=bad)
    assert all(command.status == "stop" and command.reason == "localisation-lost"
               and command.stop_requested for command in stopped)
    rate = driver.tracker.supervisor.params.steering_rate
    assert _rate_limited(lost + stopped, rate)
    assert stopped[-1].steering == 0.0
    back = driver.ticks(30)
    assert back[0].status != "stop"
    assert back[-1].status == "ok"
    assert _rate_limited(stopped[-1:] + back, rate)


@pytest.mark.parametrize(("fix", "reason"), [
    (GnssFix(time=0.0, quality="none"), "gnss-lost"),
    (GnssFix(time=0.0, quality="single"), "gnss-poor"),
    (GnssFix(time=0.0, quality="rtk-fixed", accuracy=0.5), "gnss-poor"),
    (GnssFix(time=-10.0, quality="rtk-fixed"), "gnss-stale"),
    (GnssFix(time=math.nan, quality="rtk-fixed"), "gnss-stale"),
    ("not a fix", "gnss-lost"),
])
def test_an_unusable_fix_is_not_used(fix, reason):
    driver = Driver(_tracker())
    driver.ticks(5)
    if isinstance(fix, GnssFix) and fix.time == 0.0:
        fix = GnssFix(time=driver.t, quality=fix.quality, accuracy=fix.accuracy)
    command = driver.tick(fix=fix, offset=2.0)  # the bad fix would move the robot 2.3 m
    assert command.status == "degraded"
    assert command.reason == reason
    assert command.lateral_error == pytest.approx(OFFSET, abs=EXACT)
    assert driver.tick(fix=GnssFix(time=driver.t, quality="rtk-float")).status == "ok"


def test_an_outlier_is_rejected_and_the_next_good_fix_is_taken():
    driver = Driver(_tracker())
    driver.ticks(5)
    outlier = driver.tick(offset=OFFSET + 1.0)
    assert outlier.reason == "position-jump"
    assert outlier.lateral_error == pytest.approx(OFFSET, abs=EXACT)
    assert driver.tick().status == "ok"


@pytest.mark.parametrize(("changes", "reason"), [
    ({"speed": math.nan}, "speed-invalid"),
    ({"speed": 40.0}, "speed-invalid"),
    ({"steering": math.inf}, "steering-invalid"),
    ({"steering": 1.2}, "steering-invalid"),
    ({"yaw_rate": math.nan}, "yaw-rate-invalid"),
    ({"yaw_rate": -1e300}, "yaw-rate-invalid"),
    ({"t": math.nan}, "time-invalid"),
])
def test_a_bad_secondary_measurement_degrades_and_recovers(changes, reason):
    driver = Driver(_tracker())
    driver.ticks(5)
    command = driver.tick(**changes)
    assert command.status == "degraded"
    assert command.reason == reason
    assert math.isfinite(command.steering)
    assert driver.tick().status == "ok"


def test_time_that_does_not_increase_and_a_long_gap_are_reported():
    driver = Driver(_tracker())
    driver.ticks(3)
    assert driver.tick(t=driver.t - 1.0).reason == "time-invalid"
    driver.t += 5.0
    assert "time-gap" in driver.tick().reasons
    assert driver.tick().status == "ok"
    driver.t -= 100.0  # the clock was reset: a new timeline, not 1000 invalid ticks
    assert "time-gap" in driver.tick().reasons
    assert driver.tick().status == "ok"


def test_a_stuck_steering_sensor_is_detected_and_replaced_by_the_actuator_model():
    driver = Driver(_tracker(stuck_time=0.5))
    # The law steers towards the path; the sensor keeps reading 0.3 rad.
    driver.tracker.step(10.0, 1.0, 0.0, 1.0, 0.3, 0.0)
    commands = [driver.tracker.step(10.0 + 0.1 * k, 1.0, 0.0, 1.0, 0.3, 0.1 * k)
                for k in range(1, 12)]
    assert "steering-stuck" not in commands[0].reasons
    assert "steering-stuck" in commands[-1].reasons
    assert commands[-1].status == "degraded"


def test_the_implement_error_above_the_limit_for_too_long_asks_for_a_stop():
    driver = Driver(_tracker(max_implement_error=0.4, implement_error_time=1.0))
    driver.ticks(3)
    high = driver.ticks(9, offset=0.0)  # implement at 0.5 m for 0.1 … 0.9 s
    assert all(command.reason == "implement-error-high" for command in high)
    stopped = driver.ticks(3, offset=0.0)
    assert all(command.reason == "implement-error" and command.stop_requested
               for command in stopped)
    assert driver.tick().status == "ok"


def test_h5_ahead_degrades_and_h5_under_the_robot_stops():
    # FL lever arm 2.06 m; the arc of radius 1.9 m breaks H5.
    path = Path.from_segments([Straight(20.0), Arc(radius=1.9, angle=1.0), Straight(20.0)])
    assert Driver(_tracker(path, h5_lookahead=5.0), s=5.0).tick().status == "ok"
    ahead = Driver(_tracker(path, h5_lookahead=5.0), s=17.0).tick()
    assert ahead.reason == "h5-ahead" and ahead.status == "degraded"
    x, y = path.position(20.5, 0.0)
    under = Driver(_tracker(path)).tick(x=float(x), y=float(y),
                                        heading=float(path.heading_at(20.5)))
    assert under.reason == "h5" and under.status == "stop"
    assert under.law_status == "not-run"


def test_the_end_of_the_path_stops_the_robot():
    driver = Driver(_tracker(), s=96.0)
    commands = driver.ticks(30)
    assert commands[0].status == "ok"
    assert commands[-1].reason == "end-of-path" and commands[-1].stop_requested
    assert commands[-1].steering == 0.0 or abs(commands[-1].steering) < abs(
        commands[0].steering)


def test_no_pose_yet_is_a_stop_with_straight_wheels():
    command = _tracker().step(math.nan, 0.0, 0.0, 1.0, 0.0, 0.0)
    assert command.status == "stop" and command.reason == "no-pose"
    assert command.steering == 0.0 and not command.localised


def test_a_singular_law_is_degraded():
    tracker = Tracker(LINE, Predictive(implement=mount("RR")), sideslip=NoSideslip())
    command = tracker.step(10.0, 0.0, 0.5 * math.pi - 0.01, 1.0, 0.0, 0.0)
    assert command.law_status == "singular"
    assert "law-singular" in command.reasons


class FailingController:
    implement = mount("FL")
    vehicle = ALPO
    preview_distance = 0.0

    def __init__(self) -> None:
        self.fail = False

    def reset(self) -> None:
        self.fail = False

    def step(self, observation: Observation) -> Command:
        if self.fail:
            raise RuntimeError("solver crashed")
        return Command(0.2)


def test_a_law_that_raises_holds_the_last_command():
    controller = FailingController()
    driver = Driver(Tracker(LINE, controller, sideslip=NoSideslip()))
    assert driver.tick().steering == pytest.approx(0.2)
    controller.fail = True
    held = driver.ticks(3)
    assert all(command.reason == "law-error" and command.steering == pytest.approx(0.2)
               for command in held)


def test_an_internal_error_stops_without_raising(monkeypatch):
    driver = Driver(_tracker())
    driver.ticks(3)

    def broken(*args, **kwargs):
        raise ZeroDivisionError("bug")

    monkeypatch.setattr(tracker_module, "localise", broken)
    command = driver.tick()
    assert command.status == "stop" and command.reason == "internal-error"
    assert math.isfinite(command.steering)


def test_supervisor_params_are_checked():
    with pytest.raises(ValueError, match="max_jump"):
        SupervisorParams(max_jump=0.0)
    with pytest.raises(ValueError, match="min_fix_quality"):
        SupervisorParams(min_fix_quality="none")
    with pytest.raises(TypeError, match="jump_confirmations"):
        SupervisorParams(jump_confirmations=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown"):
        from_mapping(SupervisorParams, {"max_jmp": 1.0})
    with pytest.raises(ValueError, match="max_path_distance"):
        SupervisorParams(max_path_distance=0.0)
    with pytest.raises(ValueError, match="max_before_start"):
        SupervisorParams(max_before_start=-1.0)
    with pytest.raises(ValueError, match="max_reverse_speed"):
        SupervisorParams(max_reverse_speed=-0.1)
    for name in ("gnss_timeout", "steering_timeout"):
        with pytest.raises(ValueError, match=name):
            SupervisorParams(**{name: 0.0})
        with pytest.raises(ValueError, match=name):
            SupervisorParams(**{name: math.nan})


def test_gnss_fix_from_nmea_never_raises():
    assert GnssFix.from_nmea(time=1.0, indicator=5).quality == "rtk-float"
    assert GnssFix.from_nmea(time="?", indicator=99).quality == "none"  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="quality"):
        GnssFix(time=0.0, quality="rtk")


# -- never NaN, never raises ---------------------------------------------------------------

#: FL's lever arm is 2.06 m: an arc of radius 2.1 m sits just inside H5, one of 2.0 m outside.
NEAR_SINGULAR = Path.from_segments([Straight(6.0), Arc(radius=2.1, angle=1.5), Straight(4.0),
                                    Arc(radius=-2.0, angle=1.0), Straight(6.0)])

anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-30.0, 30.0),
    st.sampled_from([0.0, -0.0, 1e-12, -1e-12, 0.5 * math.pi, -0.5 * math.pi, math.pi, 1e308,
                     0.5 * math.pi - 1e-9, 1.0 / 2.06, 2.1, 2.0]),
    st.none(), st.text(max_size=2), st.booleans(),
)
fixes = st.one_of(st.none(), st.builds(GnssFix, time=st.floats(allow_nan=True),
                                       quality=st.sampled_from(["none", "single", "rtk-fixed"]),
                                       accuracy=st.one_of(st.none(), st.floats())))
measurement = st.fixed_dictionaries({
    "x": anything, "y": anything, "heading": anything, "speed": anything, "steering": anything,
    "t": anything, "yaw_rate": anything, "fix": fixes})


@settings(max_examples=150, deadline=None)
@given(sequence=st.lists(measurement, min_size=1, max_size=30),
       controller=st.sampled_from(["predictive", "backstepping"]))
@pytest.mark.slow
def test_any_measurement_gives_a_finite_command_and_no_exception(sequence, controller):
    implement = mount("FL")
    law = (Predictive(implement=implement) if controller == "predictive"
           else Backstepping(implement=implement))
    tracker = Tracker(NEAR_SINGULAR, law)
    for values in sequence:
        command = tracker.step(**values)
        assert command.status in TRACKER_STATUSES
        assert "internal-error" not in command.reasons
        assert set(command.reasons) <= set(REASONS)
        assert math.isfinite(command.steering)
        assert abs(command.steering) <= ALPO.max_steering
        numbers = (command.rear_abscissa, command.lateral_error, command.heading_error,
                   command.implement_abscissa, command.implement_error, command.sideslip_rear,
                   command.sideslip_front)
        assert all(math.isfinite(value) for value in numbers)
