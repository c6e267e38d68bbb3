"""The implement error of recorded runs: closed-form logs, lat/lon vs metres, simulated runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import EXACT
from hitchtrack.experiments.analyses.evaluate import PosePoint, evaluate_log, project_track
from hitchtrack.experiments.analyses.metrics import summarize, summarize_errors
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import PoseLog, read_pose_csv, write_pose_csv
from hitchtrack.models.frames import body_point
from hitchtrack.params import ImplementPoint, mount
from hitchtrack.paths import Arc, Path, Straight

#: Projection of a point lying on the path: Newton's iterations stop at round-off [m].
ON_PATH = 1e-7
#: Distance between a pose converted to latitude/longitude (17 significant digits in CSV)
#: and back to metres, and the pose [m].
GEODETIC_ROUND_TRIP = 1e-6
#: The evaluation of a simulated run's poses against the simulator's own implement error:
#: the same transform and projection, so only the projection windows differ [m].
SIMULATOR_AGREEMENT = 1e-6
#: The same at 10 Hz instead of the plant's 100 Hz: statistics of every tenth sample [m].
SUBSAMPLED_AGREEMENT = 5e-3

MOUNTS = ("FL", "FR", "RL", "RR")
FRAME = LocalFrame(45.7597, 3.1104)


def curved_path() -> Path:
    return Path.from_segments([Straight(12.0), Arc(radius=8.0, angle=1.2), Straight(10.0),
                               Arc(radius=-10.0, angle=0.9), Straight(8.0)])


def exact_log(path: Path, implement: ImplementPoint, pose_point: PosePoint,
              heading_offset: np.ndarray | float = 0.0, spacing: float = 0.1) -> PoseLog:
    """Poses of a robot whose implement point runs exactly along ``path``.

    The inverse of the evaluation's transform: the implement at p(s), the robot heading the
    path tangent plus ``heading_offset``; the rear axle and the logged point follow.
    """
    s = np.arange(0.0, path.length + 1e-9, spacing)
    implement_xy = path.position(s)
    heading = np.asarray(path.heading_at(s)) + heading_offset
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    rear_x, rear_y = body_point(implement_xy[:, 0], implement_xy[:, 1], cos_h, sin_h,
                                -implement.forward, -implement.left)
    pose_x, pose_y = body_point(rear_x, rear_y, cos_h, sin_h, pose_point.forward,
                                pose_point.left)
    return PoseLog(time=s / 1.0, x=pose_x, y=pose_y, heading=heading, source="exact")


@pytest.mark.parametrize("name", MOUNTS)
def test_a_robot_whose_implement_drives_the_path_exactly_has_zero_error(name):
    path = curved_path()
    log = exact_log(path, mount(name), PosePoint(0.4, -0.2))
    run = evaluate_log(log, path, mount(name), pose_point=PosePoint(0.4, -0.2))
    np.testing.assert_allclose(run.implement_error, 0.0, atol=ON_PATH)
    np.testing.assert_allclose(run.implement_s, np.arange(0.0, path.length + 1e-9, 0.1),
                               atol=ON_PATH)
    assert run.summary.max < ON_PATH
    assert run.record.status == "completed"
    assert run.summary.samples == log.samples


@settings(max_examples=25, deadline=None)
@given(forward=st.floats(-3.0, 3.0), left=st.floats(-3.0, 3.0),
       antenna_forward=st.floats(-2.0, 2.0), antenna_left=st.floats(-1.0, 1.0),
       yaw=st.floats(-0.6, 0.6))
def test_the_implement_stays_on_the_path_whatever_the_heading_and_pose_point(
        forward, left, antenna_forward, antenna_left, yaw):
    path = curved_path()
    implement = ImplementPoint(forward, left)
    antenna = PosePoint(antenna_forward, antenna_left)
    s = np.arange(0.0, path.length + 1e-9, 0.1)
    log = exact_log(path, implement, antenna, heading_offset=yaw * np.sin(0.2 * s))
    run = evaluate_log(log, path, implement, pose_point=antenna)
    np.testing.assert_allclose(run.implement_error, 0.0, atol=ON_PATH)


@pytest.mark.parametrize("name", MOUNTS)
def test_a_log_offset_by_10_cm_on_a_straight_path_gives_10_cm(name):
    path = Path.from_segments([Straight(30.0)])
    implement = mount(name)
    exact = exact_log(path, implement, PosePoint())
    shifted = PoseLog(exact.time, exact.x, exact.y + 0.1, exact.heading)
    run = evaluate_log(shifted, path, implement)
    np.testing.assert_allclose(run.implement_error, 0.1, atol=EXACT)
    summary = run.summary
    for value in (summary.median, summary.rmse, summary.max):
        assert value == pytest.approx(0.1, abs=EXACT)
    assert summary.iqr == pytest.approx(0.0, abs=EXACT)


def test_the_transitions_and_segments_of_the_path_are_summarised():
    path = curved_path()
    exact = exact_log(path, mount("RL"), PosePoint())
    # 5 cm to the right on the first arc only.
    normal = exact.heading + 0.5 * np.pi
    on_arc = (exact.time >= 12.0) & (exact.time <= 12.0 + 8.0 * 1.2)
    shift = np.where(on_arc, -0.05, 0.0)
    log = PoseLog(exact.time, exact.x + shift * np.cos(normal), exact.y + shift * np.sin(normal),
                  exact.heading)
    summary = evaluate_log(log, path, mount("RL")).summary
    names = [span.name for span in path.segments]
    assert summary.segment_median[names[1]] == pytest.approx(0.05, abs=ON_PATH)
    assert summary.segment_median[names[0]] == pytest.approx(0.0, abs=ON_PATH)
    assert summary.transition_max[0] == pytest.approx(0.05, abs=ON_PATH)
    assert len(summary.transition_max) == len(path.transitions)


def test_samples_off_the_path_are_left_out_and_a_short_log_is_partial():
    path = Path.from_segments([Straight(20.0)])
    t = np.arange(0.0, 15.0, 0.1)
    # The implement starts 6 m before the path; the log stops 11 m before its end.
    log = PoseLog(t, t - 5.0, np.full_like(t, 0.2), np.zeros_like(t))
    run = evaluate_log(log, path, ImplementPoint(-1.0, 0.0))
    assert run.record.status == "partial"
    assert run.summary.samples == int(np.count_nonzero(t - 6.0 >= 0.0))
    assert run.record.to_json_row()["implement_reached"] == pytest.approx(14.9 - 6.0, abs=1e-9)


def test_the_warm_start_follows_a_log_with_a_gap_on_a_path_that_comes_back():
    # A U-turn: the return row runs 3 m beside the outbound one.
    path = Path.from_segments([Straight(30.0), Arc(radius=1.5, angle=math.pi), Straight(30.0)])
    s = np.concatenate((np.arange(0.0, 20.0, 0.5), np.arange(40.0, path.length, 0.5)))
    points = path.position(s, 0.3)
    found_s, found_d = project_track(path, points[:, 0], points[:, 1])
    np.testing.assert_allclose(found_s, s, atol=ON_PATH)
    np.testing.assert_allclose(found_d, 0.3, atol=ON_PATH)


def test_summarize_is_summarize_errors_of_the_trace():
    from hitchtrack.experiments.studies.compare import run_case

    path = curved_path()
    _, result = run_case(path, "predictive", mount("RL"))
    assert summarize(result, path) == summarize_errors(result.trace.implement_s,
                                                       result.trace.implement_error, path)


def _simulated_log(result, every: int, first: int = 0) -> PoseLog:
    trace = result.trace
    chosen = np.arange(first, trace.time.size, every)
    return PoseLog(trace.time[chosen], trace.rear_x[chosen], trace.rear_y[chosen],
                   trace.heading[chosen], source="simulated")


@pytest.mark.parametrize("name", ("FR", "RL"))
def test_a_simulated_run_written_as_a_log_gives_the_simulators_statistics(tmp_path, name):
    from hitchtrack.experiments.studies.compare import run_case

    path = curved_path()
    record, result = run_case(path, "predictive", mount(name), speed=1.5)
    file = tmp_path / "run.csv"
    write_pose_csv(_simulated_log(result, every=1), file)
    run = evaluate_log(read_pose_csv(file), path, mount(name))
    np.testing.assert_allclose(run.implement_error, result.trace.implement_error,
                               atol=SIMULATOR_AGREEMENT)
    mine, theirs = run.summary, record.summary
    for field in ("median", "iqr", "rmse", "max"):
        assert getattr(mine, field) == pytest.approx(getattr(theirs, field),
                                                     abs=SIMULATOR_AGREEMENT), field
    np.testing.assert_allclose(mine.transition_max, theirs.transition_max,
                               atol=SIMULATOR_AGREEMENT)
    assert run.record.status == result.status == "completed"
    assert run.record.speed == pytest.approx(1.5, rel=0.05)

    subsampled = evaluate_log(_simulated_log(result, every=10), path, mount(name)).summary
    for field in ("median", "iqr", "rmse", "max"):
        assert getattr(subsampled, field) == pytest.approx(getattr(theirs, field),
                                                           abs=SUBSAMPLED_AGREEMENT), field


def test_a_lat_lon_log_gives_the_numbers_of_the_metric_log(tmp_path):
    from hitchtrack.experiments.studies.compare import run_case

    path = curved_path()
    _, result = run_case(path, "backstepping", mount("FL"))
    # From 5 s on: the first poses have the implement at s = 0, where round-off decides
    # whether a sample is on the path.
    log = _simulated_log(result, every=10, first=500)
    metric = tmp_path / "metric.csv"
    write_pose_csv(log, metric)
    geodetic = tmp_path / "geodetic.csv"
    write_pose_csv(log, geodetic, frame=FRAME)
    assert geodetic.read_text().splitlines()[0] == "t,lat,lon,heading"
    from_metres = evaluate_log(read_pose_csv(metric), path, mount("FL"))
    read_back = read_pose_csv(geodetic, frame=FRAME)
    assert read_back.geodetic and read_back.frame == FRAME
    np.testing.assert_allclose(read_back.x, log.x, atol=GEODETIC_ROUND_TRIP)
    np.testing.assert_allclose(read_back.y, log.y, atol=GEODETIC_ROUND_TRIP)
    np.testing.assert_allclose(read_back.heading, log.heading, atol=1e-9)
    from_degrees = evaluate_log(read_back, path.with_frame(FRAME), mount("FL"))
    np.testing.assert_allclose(from_degrees.implement_error, from_metres.implement_error,
                               atol=GEODETIC_ROUND_TRIP)
    for field in ("median", "iqr", "rmse", "max"):
        assert getattr(from_degrees.summary, field) == pytest.approx(
            getattr(from_metres.summary, field), abs=GEODETIC_ROUND_TRIP)


def test_the_json_document_has_the_compare_row_and_the_log():
    path = curved_path()
    log = exact_log(path, mount("FR"), PosePoint(0.5, 0.0))
    document = evaluate_log(log, path, mount("FR"), pose_point=PosePoint(0.5, 0.0),
                            path_name="curved").to_json()
    assert set(document) == {"log", "pose_topic", "heading_topic", "frame", "pose_point",
                             "samples", "duration", "skipped", "path", "transitions", "runs"}
    row = document["runs"][0]
    assert {"controller", "mount", "implement_forward", "implement_left", "speed", "median",
            "iqr", "rmse", "max", "transition_max", "status", "params"} <= set(row)
    assert row["controller"] == "recorded" and row["mount"] == "FR"
    assert set(row["segment_median"]) == {span.name for span in path.segments}
    assert document["pose_point"] == {"forward": 0.5, "left": 0.0}
    assert document["path"] == {"name": "curved", "length": path.length}
    assert len(document["transitions"]) == len(path.transitions)


@pytest.mark.parametrize(("arrays", "message"), [
    ({"time": [0.0, 0.0, 1.0]}, "increase strictly"),
    ({"x": [0.0, math.nan, 1.0]}, "pose 1: x"),
    ({"y": [0.0, 1.0]}, "differ in length"),
])
def test_a_pose_log_checks_its_arrays(arrays, message):
    columns = {"time": [0.0, 1.0, 2.0], "x": [0.0, 1.0, 2.0], "y": [0.0, 0.0, 0.0],
               "heading": [0.0, 0.0, 0.0], **arrays}
    with pytest.raises(ValueError, match=message):
        PoseLog(**{name: np.array(value) for name, value in columns.items()})


def test_a_pose_point_has_bounded_offsets():
    with pytest.raises(ValueError, match=r"PosePoint\.forward"):
        PosePoint(80.0, 0.0)


def test_the_warm_start_keeps_a_drifting_implement_on_its_own_row():
    # Outbound row at y = 0, return row at y = 3: 1.6 m left of the outbound row is nearer
    # the return row, where a global search would snap.
    path = Path.from_segments([Straight(30.0), Arc(radius=1.5, angle=math.pi), Straight(30.0)])
    s = np.arange(0.0, 25.0, 0.1)
    offset = np.minimum(s / 10.0, 1.6)
    points = path.position(s, offset)
    _, found_d = project_track(path, points[:, 0], points[:, 1])
    np.testing.assert_allclose(found_d, offset, atol=ON_PATH)
    assert path.project(points[-1]).s > 35.0  # a global search takes the return row
