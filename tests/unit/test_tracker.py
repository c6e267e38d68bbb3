"""The pose-in tracker: closed forms on straight paths, re-localisation, time steps, geodesy."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import DISCRETE, EXACT
from hitchtrack.controllers import Backstepping, Predictive, PredictiveParams
from hitchtrack.geodesy import LocalFrame
from hitchtrack.observers import NoSideslip
from hitchtrack.params import ALPO, ImplementPoint, mount
from hitchtrack.paths import Arc, Path, Straight, field_path, validation_path
from hitchtrack.runtime import GnssFix, Tracker, localise
from hitchtrack.types import Command, Observation

#: Agreement of the geodetic and the metric tracker (pymap3d round trips) [m or rad].
GEODETIC = 1e-6

LINE = Path.from_segments([Straight(200.0)])


class RecordingController:
    """A controller that records what it is given and steers a fixed angle."""

    def __init__(self, implement: ImplementPoint, preview: float = 0.0,
                 steering: float = 0.01) -> None:
        self.implement = implement
        self.vehicle = ALPO
        self.preview_distance = preview
        self.steering = steering
        self.seen: list[Observation] = []

    def reset(self) -> None:
        self.seen.clear()

    def step(self, observation: Observation) -> Command:
        self.seen.append(observation)
        return Command(self.steering)


class RecordingEstimator:
    """A sideslip estimator that records the time steps and resets it gets."""

    name = "recording"

    def __init__(self) -> None:
        self.steps: list[float] = []
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def update(self, observation: Observation, dt: float,
               true_sideslip: tuple[float, float]) -> tuple[float, float]:
        self.steps.append(dt)
        return 0.0, 0.0


mounts = st.builds(ImplementPoint, forward=st.floats(-3.0, 3.0), left=st.floats(-1.5, 1.5))


@settings(max_examples=60, deadline=None)
@given(implement=mounts, offset=st.floats(-2.0, 2.0), s=st.floats(5.0, 150.0),
       heading=st.floats(-1.2, 1.2))
def test_on_a_straight_path_the_implement_error_is_the_rigid_body_offset(implement, offset, s,
                                                                          heading):
    tracker = Tracker(LINE, RecordingController(implement), sideslip=NoSideslip())
    command = tracker.step(s, offset, heading, 1.0, 0.0, 0.0)
    assert command.rear_abscissa == pytest.approx(s, abs=EXACT)
    assert command.lateral_error == pytest.approx(offset, abs=EXACT)
    assert command.heading_error == pytest.approx(heading, abs=EXACT)
    expected = offset + implement.forward * math.sin(heading) + implement.left * math.cos(heading)
    along = s + implement.forward * math.cos(heading) - implement.left * math.sin(heading)
    assert command.implement_error == pytest.approx(expected, abs=EXACT)
    assert command.implement_abscissa == pytest.approx(along, abs=EXACT)


@pytest.mark.parametrize("name", ["FL", "FR", "RL", "RR"])
def test_a_robot_parallel_to_the_path_at_offset_d_puts_the_implement_at_d_plus_i_y(name):
    implement = mount(name)
    tracker = Tracker(LINE, Predictive(implement=implement))
    offset = -0.3 if implement.left > 0.0 else 0.3  # |error| 0.2 m: within the limit
    command = tracker.step(20.0, offset, 0.0, 1.0, 0.0, 0.0)
    assert command.implement_error == pytest.approx(offset + implement.left, abs=EXACT)
    assert command.status == "ok"


def test_the_controller_gets_the_curvature_under_o_and_at_its_preview_distance():
    path = Path.from_segments([Straight(10.0), Arc(radius=10.0, angle=1.0), Straight(10.0)])
    controller = RecordingController(mount("RR"), preview=3.0)
    tracker = Tracker(path, controller, sideslip=NoSideslip())
    tracker.step(8.0, 0.1, 0.02, 1.0, 0.0, 0.0)
    seen = controller.seen[-1]
    assert seen.curvature == 0.0
    assert seen.curvature_ahead == pytest.approx(0.1, abs=EXACT)
    assert seen.arc_length == pytest.approx(8.0, abs=EXACT)
    assert seen.lateral_error == pytest.approx(0.1, abs=EXACT)
    assert seen.heading_error == pytest.approx(0.02, abs=EXACT)


def test_localise_agrees_with_the_paths_own_queries():
    path = validation_path()
    for s, d, offset in ((3.0, 0.2, 0.05), (40.0, -0.4, -0.3), (75.5, 0.1, 3.0)):
        x, y = path.position(s, d)
        ix, iy = path.position(s - 2.0, 0.5)
        heading = float(path.heading_at(s)) + offset
        found = localise(path, float(x), float(y), float(ix), float(iy), rear_hint=s + 1.0,
                         implement_hint=s - 2.5, window=3.0, preview=2.0, heading=heading)
        assert found.rear_abscissa == pytest.approx(path.project((x, y), s_hint=s).s, abs=EXACT)
        assert found.lateral_error == pytest.approx(d, abs=EXACT)
        assert found.curvature == pytest.approx(path.curvature_at(found.rear_abscissa),
                                                abs=EXACT)
        assert found.curvature_ahead == pytest.approx(
            path.curvature_at(found.rear_abscissa + 2.0), abs=EXACT)
        assert math.remainder(found.heading_error - offset, 2 * math.pi) == pytest.approx(
            0.0, abs=EXACT)
        assert found.implement_error == pytest.approx(0.5, abs=EXACT)
        assert not found.rear_on_bound


def _drive(tracker: Tracker, s0: float, count: int, *, t0: float = 0.0, offset: float = 0.0,
           speed: float = 1.0, period: float = 0.1):
    """Step the tracker along LINE at constant speed; return the commands."""
    return [tracker.step(s0 + speed * period * k, offset, 0.0, speed, 0.0, t0 + period * k)
            for k in range(count)]


def test_a_persistent_jump_is_accepted_after_the_confirmations_and_relocalises():
    tracker = Tracker(LINE, Backstepping(implement=mount("FL")), sideslip=NoSideslip())
    _drive(tracker, 10.0, 5)
    confirmations = tracker.supervisor.params.jump_confirmations
    commands = _drive(tracker, 80.0, confirmations + 2, t0=0.5)
    for command in commands[:confirmations - 1]:
        assert "position-jump" in command.reasons
        assert command.rear_abscissa < 12.0  # dead-reckoned, the outlier is not used
    accepted = commands[confirmations - 1]
    assert "relocalised" in accepted.reasons
    assert accepted.rear_abscissa == pytest.approx(80.0 + 0.1 * (confirmations - 1), abs=EXACT)
    assert commands[-1].status != "stop"
    assert "relocalised" not in commands[-1].reasons


def test_a_warm_start_that_fails_falls_back_to_a_global_search():
    tracker = Tracker(LINE, Backstepping(implement=mount("FL")), sideslip=NoSideslip())
    tracker.step(10.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    # A time gap skips the jump test; the robot is 40 m away, outside the 3 m window.
    command = tracker.step(50.0, 0.1, 0.0, 1.0, 0.0, 5.0)
    assert "time-gap" in command.reasons
    assert command.rear_abscissa == pytest.approx(50.0, abs=EXACT)
    assert command.lateral_error == pytest.approx(0.1, abs=EXACT)


def test_the_observer_gets_the_measured_time_step():
    estimator = RecordingEstimator()
    tracker = Tracker(LINE, RecordingController(mount("FL")), sideslip=estimator)
    resets_at_start = estimator.resets
    for t in (0.0, 0.1, 0.25, 0.25, 0.2, 0.4, 3.0, 3.1):
        tracker.step(10.0 + t, 0.0, 0.0, 1.0, 0.0, t)
    nominal = tracker.supervisor.params.nominal_period
    # First tick: nominal; repeated (0.25) and earlier (0.2) times are not fed; 0.4 → 3.0 is a
    # gap (restart, nominal); then the real step again.
    assert estimator.steps == pytest.approx([nominal, 0.1, 0.15, 0.15, nominal, 0.1],
                                            abs=EXACT)
    assert estimator.resets - resets_at_start == 2


def test_the_antenna_offset_moves_the_measured_point_back_to_the_rear_axle():
    path = validation_path()
    antenna = (1.2, -0.3)
    direct = Tracker(path, Predictive(implement=mount("RL")))
    offset = Tracker(path, Predictive(implement=mount("RL")), antenna=antenna)
    for k in range(30):
        s = 20.0 + 0.1 * k
        x, y = path.position(s, 0.05)
        heading = float(path.heading_at(s)) + 0.02
        ax = x + antenna[0] * math.cos(heading) - antenna[1] * math.sin(heading)
        ay = y + antenna[0] * math.sin(heading) + antenna[1] * math.cos(heading)
        first = direct.step(float(x), float(y), heading, 1.0, 0.0, 0.1 * k)
        second = offset.step(float(ax), float(ay), heading, 1.0, 0.0, 0.1 * k)
        assert second.steering == pytest.approx(first.steering, abs=EXACT)
        assert second.implement_error == pytest.approx(first.implement_error, abs=EXACT)


def test_a_late_fix_is_moved_forward_by_its_age():
    tracker = Tracker(LINE, Backstepping(implement=mount("FL")), sideslip=NoSideslip())
    command = tracker.step(10.0, 0.0, 0.0, 2.0, 0.0, 1.0, fix=GnssFix(time=0.8))
    assert command.status == "ok"
    assert command.rear_abscissa == pytest.approx(10.4, abs=EXACT)


def test_from_geo_agrees_with_the_metric_tracker():
    frame = LocalFrame(45.2, 3.1)
    path = validation_path().with_frame(frame)
    metric = Tracker(path, Predictive(implement=mount("RR")))
    geodetic = Tracker(path, Predictive(implement=mount("RR")))
    for k in range(40):
        s = 30.0 + 0.1 * k
        x, y = path.position(s, -0.1)
        heading = float(path.heading_at(s)) - 0.03
        lat, lon = frame.to_geodetic(float(x), float(y))
        north = frame.heading_from_north(lat, lon, 0.0)  # local angle of true north
        heading_deg = math.degrees(north - heading)
        first = metric.step(float(x), float(y), heading, 1.0, 0.05, 0.1 * k)
        second = geodetic.from_geo(lat, lon, heading_deg, 1.0, 0.05, 0.1 * k)
        assert second.status == first.status
        assert second.steering == pytest.approx(first.steering, abs=GEODETIC)
        assert second.implement_error == pytest.approx(first.implement_error, abs=GEODETIC)
        assert second.rear_abscissa == pytest.approx(first.rear_abscissa, abs=GEODETIC)


def test_from_geo_with_a_bad_fix_degrades_instead_of_raising():
    path = LINE.with_frame(LocalFrame(45.0, 3.0))
    tracker = Tracker(path, Backstepping(implement=mount("FL")))
    lat, lon = path.frame.to_geodetic(10.0, -0.3)
    assert tracker.from_geo(lat, lon, 90.0, 1.0, 0.0, 0.0).status == "ok"
    for bad in ((math.nan, lon), (lat, math.inf), (123.0, lon), (-90.5, lon), (lat, 400.0),
                (lat, -180.5), ("x", lon)):
        command = tracker.from_geo(*bad, 90.0, 1.0, 0.0, 0.1)
        assert "pose-invalid" in command.reasons
        assert math.isfinite(command.steering)


def test_from_geo_without_a_frame_is_a_configuration_error():
    tracker = Tracker(LINE, Backstepping(implement=mount("FL")))
    with pytest.raises(ValueError, match="geodetic frame"):
        tracker.from_geo(45.0, 3.0, 0.0, 1.0, 0.0, 0.0)


def test_reset_makes_two_runs_identical():
    tracker = Tracker(validation_path(), Predictive(PredictiveParams(horizon_length=2.0),
                                                    implement=mount("FR")))

    def run():
        return [tracker.step(5.0 + 0.1 * k, 0.2, 0.01, 1.0, 0.02, 0.1 * k) for k in range(50)]

    first = run()
    tracker.reset()
    assert run() == first


def test_bad_construction_arguments_raise():
    controller = Backstepping(implement=mount("FL"))
    with pytest.raises(TypeError):
        Tracker("not a path", controller)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="differs"):
        Tracker(LINE, controller, implement=mount("RR"))
    with pytest.raises(ValueError, match="antenna"):
        Tracker(LINE, controller, antenna=(math.nan, 0.0))
    with pytest.raises(ValueError, match="match_window"):
        Tracker(LINE, controller, match_window=0.0)
    with pytest.raises(TypeError, match="Controller contract"):
        Tracker(LINE, object())  # type: ignore[arg-type]


def test_the_readme_tracker_example_runs_as_written(tmp_path, monkeypatch, capsys):
    readme = (pathlib.Path(__file__).resolve().parents[2] / "README.md").read_text("utf-8")
    section = readme[readme.index("### Steer from GNSS fixes"):]
    code = section[section.index("```python\n") + 10:]
    code = code[:code.index("```")]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    steering, status = capsys.readouterr().out.split()[:2]
    assert math.isfinite(float(steering))
    assert status == "ok"


def test_construction_runs_nothing_on_the_given_controller_and_estimator():
    # The constructor's warm-up tick runs on copies: what the caller gave sees no tick.
    controller = RecordingController(mount("FL"))
    estimator = RecordingEstimator()
    tracker = Tracker(LINE, controller, sideslip=estimator)
    assert controller.seen == []
    assert estimator.steps == []
    fresh = [tracker.step(5.0 + 0.1 * k, 0.2, 0.01, 1.0, 0.02, 0.1 * k) for k in range(5)]
    seen = list(controller.seen)
    tracker.reset()
    again = [tracker.step(5.0 + 0.1 * k, 0.2, 0.01, 1.0, 0.02, 0.1 * k) for k in range(5)]
    assert again == fresh
    assert controller.seen == seen


def _nearest_on_path(path: Path, x: float, y: float, spacing: float = 0.005) -> float:
    """Brute-force distance of (x, y) [m] from the path between its start and end [m]."""
    samples = path.sample(spacing)
    return float(np.min(np.hypot(samples.x - x, samples.y - y)))


def test_a_pose_far_before_the_start_is_off_path_with_its_distance():
    tracker = Tracker(LINE, Predictive(implement=mount("RR")))
    command = tracker.step(-1000.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    assert command.status == "stop" and command.reason == "off-path"
    assert command.rear_abscissa == pytest.approx(0.0, abs=EXACT)
    assert abs(command.lateral_error) == pytest.approx(1000.0, abs=EXACT)
    implement = mount("RR")
    assert abs(command.implement_error) == pytest.approx(
        math.hypot(-1000.0 + implement.forward, implement.left), abs=EXACT)


def test_a_pose_on_the_start_line_a_few_metres_back_is_before_start():
    params = Tracker(LINE, Predictive(implement=mount("RR"))).supervisor.params
    implement = mount("RR")
    # The implement just beyond max_before_start behind the start, O well within the path
    # distance: before-start, with the abscissae of the start line's extension.
    x = -params.max_before_start - implement.forward - 0.5
    tracker = Tracker(LINE, Predictive(implement=implement))
    command = tracker.step(x, 0.0, 0.0, 1.0, 0.0, 0.0)
    assert command.reasons == ("before-start",) and command.status == "stop"
    assert command.implement_abscissa == pytest.approx(x + implement.forward, abs=EXACT)
    # Within it: steered onto the path.
    tracker.reset()
    command = tracker.step(-1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    assert command.status == "ok"
    assert command.rear_abscissa == pytest.approx(-1.0, abs=EXACT)


@pytest.mark.parametrize("offset", [-935.0, -10.0, 935.0])
def test_a_pose_off_the_middle_of_a_curved_path_gets_its_true_distance(offset):
    # Far from the middle of the field path, the straight extensions are nearer than the path
    # itself: the tracker must neither match them (end-of-path) nor report their distance.
    path = field_path()
    s = 0.5 * path.length
    x, y = (float(v) for v in path.position(s, offset))
    heading = float(path.heading_at(s))
    tracker = Tracker(path, Predictive(implement=mount("RR")))
    command = tracker.step(x, y, heading, 1.0, 0.0, 0.0)
    distance = _nearest_on_path(path, x, y)
    assert 0.0 <= command.rear_abscissa <= path.length
    assert abs(command.lateral_error) == pytest.approx(distance, abs=DISCRETE)
    assert "end-of-path" not in command.reasons
    if abs(offset) > tracker.supervisor.params.max_path_distance:
        assert command.status == "stop" and command.reason == "off-path"
    else:
        assert "off-path" not in command.reasons


def test_reversing_is_a_stop_and_speed_noise_at_standstill_is_not():
    tracker = Tracker(LINE, Predictive(implement=mount("RR")))
    limit = tracker.supervisor.params.max_reverse_speed
    command = tracker.step(20.0, 0.0, 0.0, -1.0, 0.0, 0.0)
    assert command.status == "stop" and command.reason == "reversing"
    assert math.isfinite(command.steering)
    tracker.reset()
    command = tracker.step(20.0, 0.0, 0.0, -0.5 * limit, 0.0, 0.0)
    assert "reversing" not in command.reasons
