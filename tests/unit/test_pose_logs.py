"""Reading pose logs: CSV files and ROS 2 bags (sqlite3 and mcap) written here with rosbags."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from hitchtrack.experiments.analyses.evaluate import evaluate_log
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import LogError, PoseLog, align_headings, read_pose_csv
from hitchtrack.io.pose_files import read_pose_log
from hitchtrack.io.rosbag import bag_topics, read_pose_bag, write_pose_bag
from hitchtrack.params import mount
from hitchtrack.paths import Path, Straight

#: Metres ↔ degrees ↔ metres through pymap3d [m].
GEODETIC_ROUND_TRIP = 1e-6
#: Headings through a quaternion and back [rad].
QUATERNION_ROUND_TRIP = 1e-12

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
FRAME = LocalFrame(45.7597, 3.1104)
EPOCH = 1_718_182_800 * 10**9
STORAGES = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}


# ------------------------------------------------------------------------------ message helpers

def header(stamp: int, frame_id: str = "map"):
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=stamp // 10**9, nanosec=stamp % 10**9),
        frame_id=frame_id)


def quaternion(yaw: float):
    return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                             w=math.cos(yaw / 2))


def pose(x: float, y: float, yaw: float):
    return T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                       orientation=quaternion(yaw))


def odometry(stamp, x, y, yaw):
    zero = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return T["nav_msgs/msg/Odometry"](
        header=header(stamp), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(x, y, yaw),
                                                       covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
            covariance=np.zeros(36)))


def pose_stamped(stamp, x, y, yaw):
    return T["geometry_msgs/msg/PoseStamped"](header=header(stamp), pose=pose(x, y, yaw))


def fix(stamp, lat, lon, status=0):
    return T["sensor_msgs/msg/NavSatFix"](
        header=header(stamp, "gnss"),
        status=T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=lat, longitude=lon, altitude=0.0, position_covariance=np.zeros(9),
        position_covariance_type=0)


def imu(stamp, yaw, has_orientation=True):
    zero = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    covariance = np.zeros(9)
    if not has_orientation:
        covariance[0] = -1.0
    return T["sensor_msgs/msg/Imu"](
        header=header(stamp, "gnss"), orientation=quaternion(yaw),
        orientation_covariance=covariance, angular_velocity=zero,
        angular_velocity_covariance=np.zeros(9), linear_acceleration=zero,
        linear_acceleration_covariance=np.zeros(9))


def quaternion_stamped(stamp, yaw):
    return T["geometry_msgs/msg/QuaternionStamped"](header=header(stamp),
                                                    quaternion=quaternion(yaw))


def float64(value):
    return T["std_msgs/msg/Float64"](data=value)


def write_bag(folder, storage, topics):
    """``topics``: {topic: (msgtype, [(bag stamp [ns], message), ...])}."""
    with Writer(folder, version=8, storage_plugin=STORAGES[storage]) as writer:
        for topic, (msgtype, messages) in topics.items():
            connection = writer.add_connection(topic, msgtype, typestore=STORE)
            for stamp, message in messages:
                writer.write(connection, stamp, STORE.serialize_cdr(message, msgtype))
    return folder


# ------------------------------------------------------------------------------ a drive

def heading_at(t):
    """Heading of the drive [rad] (unwrapped): it crosses ±π; |ψ''| ≤ 0.1 rad/s²."""
    return 0.4 * np.sin(0.5 * t) + 3.0


def drive(count=60, period=0.1):
    """Poses of a robot on an S-curve: time [s], x, y [m], heading [rad]."""
    t = np.arange(count) * period
    heading = heading_at(t)
    x = np.cumsum(np.cos(heading)) * period
    y = np.cumsum(np.sin(heading)) * period
    return t, x, y, np.remainder(heading + np.pi, 2 * np.pi) - np.pi


def stamps(t):
    return [EPOCH + round(value * 1e9) for value in t]


def east_ccw_at_fix(frame, lat, lon, heading):
    """The ENU yaw at a fix of a frame heading (what a receiver's quaternion gives)."""
    return heading - frame.heading_from_north(lat, lon, 0.0) + 0.5 * math.pi


def geodetic_topics(t, x, y, heading, *, heading_delay=0.0, no_fix=(), heading_kind="imu"):
    lat, lon = FRAME.to_geodetic(x, y)
    fixes = [(stamp, fix(stamp, float(a), float(b), -1 if index in no_fix else 0))
             for index, (stamp, a, b) in enumerate(zip(stamps(t), lat, lon))]
    delayed = heading_at(t + heading_delay)
    messages = []
    for stamp, a, b, angle in zip(stamps(t + heading_delay), lat, lon, delayed):
        yaw = east_ccw_at_fix(FRAME, float(a), float(b), float(angle))
        if heading_kind == "imu":
            messages.append((stamp, imu(stamp, yaw)))
        elif heading_kind == "quaternion":
            messages.append((stamp, quaternion_stamped(stamp, yaw)))
        else:
            messages.append((stamp, float64((90.0 - math.degrees(yaw)) % 360.0)))
    kind = {"imu": "sensor_msgs/msg/Imu", "quaternion": "geometry_msgs/msg/QuaternionStamped",
            "float": "std_msgs/msg/Float64"}[heading_kind]
    return {"/gnss/fix": ("sensor_msgs/msg/NavSatFix", fixes), "/gnss/heading": (kind, messages)}


def assert_same_poses(log, x, y, heading, atol):
    np.testing.assert_allclose(log.x, x, atol=atol)
    np.testing.assert_allclose(log.y, y, atol=atol)
    np.testing.assert_allclose(np.remainder(log.heading - heading + np.pi, 2 * np.pi) - np.pi,
                               0.0, atol=max(atol, QUATERNION_ROUND_TRIP))


# ------------------------------------------------------------------------------ bags

@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize(("msgtype", "make"), [
    ("nav_msgs/msg/Odometry", odometry),
    ("geometry_msgs/msg/PoseStamped", pose_stamped),
])
def test_metric_poses_are_read_from_both_storages(tmp_path, storage, msgtype, make):
    t, x, y, heading = drive()
    messages = [(stamp, make(stamp, a, b, c)) for stamp, a, b, c in zip(stamps(t), x, y, heading)]
    bag = write_bag(tmp_path / "run", storage, {"/odom": (msgtype, messages),
                                                "/chatter": ("std_msgs/msg/String", [])})
    log = read_pose_log(bag)
    assert log.pose_topic == "/odom" and log.heading_topic is None and not log.geodetic
    np.testing.assert_allclose(log.time, t, atol=1e-9)
    assert log.start_time == pytest.approx(EPOCH * 1e-9)
    assert_same_poses(log, x, y, heading, 1e-12)


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("heading_kind", ["imu", "quaternion", "float"])
def test_navsatfix_and_a_heading_topic_give_the_poses_in_the_frame(tmp_path, storage,
                                                                   heading_kind):
    t, x, y, heading = drive()
    bag = write_bag(tmp_path / "run", storage, geodetic_topics(t, x, y, heading,
                                                               heading_kind=heading_kind))
    log = read_pose_log(bag, frame=FRAME)
    assert log.geodetic and log.frame == FRAME
    assert (log.pose_topic, log.heading_topic) == ("/gnss/fix", "/gnss/heading")
    assert_same_poses(log, x, y, heading, GEODETIC_ROUND_TRIP)
    # A bare storage file names its bag too.
    storage_file = next((tmp_path / "run").glob("*.mcap" if storage == "mcap" else "*.db3"))
    assert read_pose_log(storage_file, frame=FRAME).samples == t.size


def test_headings_are_interpolated_at_the_fix_times_and_far_ones_dropped(tmp_path):
    t, x, y, heading = drive(count=80)
    topics = geodetic_topics(t, x, y, heading, heading_delay=0.05)
    msgtype, messages = topics["/gnss/heading"]
    # The heading receiver stops 2 s before the end.
    topics["/gnss/heading"] = (msgtype, messages[:-20])
    log = read_pose_bag(write_bag(tmp_path / "run", "mcap", topics), frame=FRAME,
                        max_heading_gap=0.2)
    kept = t <= t[-21] + 0.05 + 0.2 + 1e-9
    assert log.samples == int(np.count_nonzero(kept))
    assert log.skipped == {"no_heading": int(np.count_nonzero(~kept))}
    # Between two samples the heading is interpolated linearly: off by the curvature of the
    # heading over 0.1 s at most (|ψ''| ≤ 0.1 rad/s²).
    interior = np.flatnonzero(kept)[1:-3]
    np.testing.assert_allclose(
        np.remainder(log.heading[interior] - heading[interior] + np.pi, 2 * np.pi) - np.pi,
        0.0, atol=0.1 * 0.1**2 / 8 + 1e-9)


def test_fixes_without_a_fix_and_imu_without_orientation_are_skipped_and_counted(tmp_path):
    t, x, y, heading = drive()
    topics = geodetic_topics(t, x, y, heading, no_fix=(3, 10, 11))
    msgtype, messages = topics["/gnss/heading"]
    stamp = messages[5][0] + 1
    topics["/gnss/heading"] = (msgtype, [*messages, (stamp, imu(stamp, 0.0, False))])
    log = read_pose_bag(write_bag(tmp_path / "run", "sqlite3", topics), frame=FRAME)
    assert log.skipped == {"no_fix": 3, "heading_no_orientation": 1}
    assert log.samples == t.size - 3
    keep = np.setdiff1d(np.arange(t.size), [3, 10, 11])
    assert_same_poses(log, x[keep], y[keep], heading[keep], GEODETIC_ROUND_TRIP)


def test_a_float_heading_without_header_uses_the_recording_time(tmp_path):
    t, x, y, heading = drive()
    topics = geodetic_topics(t, x, y, heading, heading_kind="float")
    # Header stamps of the fixes are 1 h off the recording time: a float heading (no header)
    # must be matched on the recording time of both.
    msgtype, fixes = topics["/gnss/fix"]
    topics["/gnss/fix"] = (msgtype, [(stamp, fix(stamp - 3600 * 10**9, m.latitude, m.longitude))
                                     for stamp, m in fixes])
    log = read_pose_bag(write_bag(tmp_path / "run", "mcap", topics), frame=FRAME)
    assert log.start_time == pytest.approx(EPOCH * 1e-9)
    assert_same_poses(log, x, y, heading, GEODETIC_ROUND_TRIP)
    with pytest.raises(LogError, match="time source 'header'"):
        read_pose_bag(tmp_path / "run", frame=FRAME, time_source="header")


def test_a_float_heading_takes_the_heading_convention(tmp_path):
    t, x, y, heading = drive()
    topics = geodetic_topics(t, x, y, heading, heading_kind="float")
    msgtype, messages = topics["/gnss/heading"]
    # The same headings in radians counter-clockwise from east at the fix.
    topics["/gnss/heading"] = (msgtype, [(stamp, float64(math.radians(90.0 - m.data)))
                                         for stamp, m in messages])
    log = read_pose_bag(write_bag(tmp_path / "run", "mcap", topics), frame=FRAME,
                        heading_convention="east-ccw-rad")
    assert_same_poses(log, x, y, heading, GEODETIC_ROUND_TRIP)


def test_the_bag_writer_round_trips_a_log(tmp_path):
    t, x, y, heading = drive()
    log = PoseLog(t, x, y, heading)
    write_pose_bag(tmp_path / "geo", log, frame=FRAME, storage="sqlite3")
    write_pose_bag(tmp_path / "odom", log, storage="mcap")
    assert bag_topics(tmp_path / "geo") == {"/gnss/fix": ("sensor_msgs/msg/NavSatFix", 60),
                                            "/gnss/heading": ("sensor_msgs/msg/Imu", 60)}
    assert_same_poses(read_pose_log(tmp_path / "odom"), x, y, heading, 1e-12)
    assert_same_poses(read_pose_log(tmp_path / "geo", frame=FRAME), x, y, heading,
                      GEODETIC_ROUND_TRIP)


def test_a_bag_evaluates_like_its_metric_log(tmp_path):
    t = np.arange(0.0, 25.0, 0.1)
    log = PoseLog(t, t - 2.0, 0.05 * np.sin(t), 0.05 * np.cos(t))
    path = Path.from_segments([Straight(20.0)])
    write_pose_bag(tmp_path / "run", log, frame=FRAME)
    from_bag = evaluate_log(read_pose_log(tmp_path / "run", frame=FRAME), path.with_frame(FRAME),
                            mount("RR"))
    direct = evaluate_log(log, path, mount("RR"))
    np.testing.assert_allclose(from_bag.implement_error, direct.implement_error,
                               atol=GEODETIC_ROUND_TRIP)


# ------------------------------------------------------------------------------ bag errors

def two_pose_topics(tmp_path):
    t, x, y, heading = drive(count=5)
    odom = [(stamp, odometry(stamp, a, b, c)) for stamp, a, b, c in zip(stamps(t), x, y, heading)]
    return write_bag(tmp_path / "run", "mcap", {
        "/odom": ("nav_msgs/msg/Odometry", odom), **geodetic_topics(t, x, y, heading)})


def test_an_ambiguous_pose_topic_is_an_error_listing_the_topics(tmp_path):
    bag = two_pose_topics(tmp_path)
    with pytest.raises(LogError, match=r"2 topics of a pose type.*--pose-topic.*/gnss/fix "
                                       r"\(sensor_msgs/msg/NavSatFix, 5 messages\).*/odom"):
        read_pose_log(bag, frame=FRAME)
    assert read_pose_log(bag, pose_topic="/odom").samples == 5
    assert read_pose_log(bag, pose_topic="/gnss/fix", frame=FRAME).samples == 5


@pytest.mark.parametrize(("options", "message"), [
    ({"pose_topic": "/nope"}, r"no topic '/nope' in the bag; its topics: /gnss/fix"),
    ({"pose_topic": "/gnss/heading"}, r"/gnss/heading has type sensor_msgs/msg/Imu, not a pose"),
    ({"pose_topic": "/odom", "heading_topic": "/gnss/heading"}, "has its own orientation"),
    ({"pose_topic": "/gnss/fix"}, r"no frame.*--origin LAT LON"),
    ({"pose_topic": "/gnss/fix", "frame": FRAME, "heading_convention": "north-cw-deg"},
     "applies to std_msgs heading topics"),
    ({"pose_topic": "/odom", "time_source": "gps"}, "time source must be one of"),
    ({"pose_topic": "/odom", "max_heading_gap": 0.0}, "gap must be > 0"),
])
def test_bad_bag_options_are_errors_naming_the_bag(tmp_path, options, message):
    bag = two_pose_topics(tmp_path)
    with pytest.raises(LogError, match=message) as raised:
        read_pose_log(bag, **options)
    assert str(bag) in str(raised.value)


def test_navsatfix_without_a_heading_topic_is_an_error(tmp_path):
    t, x, y, heading = drive(count=5)
    topics = geodetic_topics(t, x, y, heading)
    del topics["/gnss/heading"]
    bag = write_bag(tmp_path / "run", "sqlite3", topics)
    with pytest.raises(LogError, match=r"no topic of a heading type.*--heading-topic"):
        read_pose_log(bag, frame=FRAME)


def test_a_folder_that_is_not_a_bag_and_a_missing_bag_are_errors(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(LogError, match=r"not a ROS 2 bag: .* has no metadata\.yaml"):
        read_pose_log(tmp_path / "empty")
    with pytest.raises(LogError, match="no such bag"):
        read_pose_log(tmp_path / "gone.mcap")
    broken = write_bag(tmp_path / "broken", "sqlite3", {"/odom": ("nav_msgs/msg/Odometry", [])})
    (broken / "broken.db3").write_bytes(b"not a database")
    with pytest.raises(LogError, match="broken"):
        read_pose_log(broken)


def test_a_topic_with_no_usable_pose_is_an_error(tmp_path):
    t, x, y, heading = drive(count=4)
    bag = write_bag(tmp_path / "run", "mcap", geodetic_topics(t, x, y, heading,
                                                              no_fix=(0, 1, 2, 3)))
    with pytest.raises(LogError, match=r"/gnss/fix: no usable pose among 4 messages"):
        read_pose_log(bag, frame=FRAME)


# ------------------------------------------------------------------------------ CSV

def test_a_metric_csv_with_comments_and_extra_columns(tmp_path):
    file = tmp_path / "run.csv"
    file.write_text("\ufeff# robot 7\nTime, X, y, speed, HEADING\n10.0,0,0,1,0\n\n"
                    "10.5,0.5,0,1,0.1\n# pause\n11.0,1.0,0.05,1,3.2\n", encoding="utf-8")
    log = read_pose_csv(file)
    np.testing.assert_allclose(log.time, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(log.heading, [0.0, 0.1, 3.2 - 2 * math.pi])
    assert log.start_time == 10.0 and not log.geodetic


def test_a_geodetic_csv_takes_degrees_clockwise_from_north(tmp_path):
    file = tmp_path / "run.csv"
    lat, lon = FRAME.to_geodetic(np.array([0.0, 10.0]), np.array([0.0, 0.0]))
    file.write_text(f"t,latitude,longitude,heading\n0,{float(lat[0])!r},{float(lon[0])!r},90\n"
                    f"1,{float(lat[1])!r},{float(lon[1])!r},0\n", encoding="utf-8")
    log = read_pose_csv(file, frame=FRAME)
    np.testing.assert_allclose(log.x, [0.0, 10.0], atol=GEODETIC_ROUND_TRIP)
    # East is 0 rad; north at 10 m east of the origin is π/2 plus the meridian convergence.
    np.testing.assert_allclose(log.heading, [0.0, 0.5 * math.pi], atol=1e-5)
    degrees = read_pose_csv(file, frame=FRAME, heading_convention="east-ccw-deg")
    np.testing.assert_allclose(degrees.heading, [0.5 * math.pi, 0.0], atol=1e-5)


@pytest.mark.parametrize(("text", "message"), [
    ("", "the file is empty"),
    ("t,x,heading\n0,0,0\n", r"line 1: expected a header .*missing"),
    ("t,x,y,lat,lon,heading\n", "both x, y and lat, lon"),
    ("t,x,y,heading\n0,0,0,0\n1,0,0\n", r"line 3: expected 4 cells"),
    ("t,x,y,heading\n0,0,0,0\n1,abc,0,0\n", r"line 3: x = 'abc' is not a number"),
    ("t,x,y,heading\n0,0,0,0\n1,0,nan,0\n", r"line 3: y = 'nan' is not finite"),
    ("t,x,y,heading\n0,0,0,0\n# c\n0,1,0,0\n", r"line 4: t = 0.0 s does not follow .* line 2"),
    ("t,x,y,heading\n0,0,0,0\n", "at least 2 poses, found 1"),
    ("t,lat,lon,heading\n0,45,3,0\n1,45,3.1,0\n", r"no frame.*--origin LAT LON"),
    ("t,lat,lon,heading\n0,45,3,0\n1,95,3,0\n", r"line 3: lat, lon = 95.0, 3.0 is not"),
])
def test_bad_csv_logs_are_errors_naming_the_file_and_line(tmp_path, text, message):
    file = tmp_path / "bad.csv"
    file.write_text(text, encoding="utf-8")
    with pytest.raises(LogError, match=message) as raised:
        read_pose_log(file)
    assert str(file) in str(raised.value)


def test_non_utf8_missing_files_and_bag_options_on_csv_are_errors(tmp_path):
    file = tmp_path / "latin.csv"
    file.write_bytes(b"t,x,y,heading\n0,0,0,0\n1,0,0,0 \xe9\n")
    with pytest.raises(LogError, match="line 3: the file is not UTF-8"):
        read_pose_log(file)
    with pytest.raises(LogError, match="no such log"):
        read_pose_log(tmp_path / "gone.csv")
    with pytest.raises(LogError, match=r"a ROS 1 bag; .*rosbags-convert"):
        read_pose_log(tmp_path / "old.bag")
    file.write_text("t,x,y,heading\n0,0,0,0\n1,0,0,0\n", encoding="utf-8")
    with pytest.raises(LogError, match="pose_topic applies to ROS 2 bags"):
        read_pose_log(file, pose_topic="/odom")
    with pytest.raises(LogError, match="unknown heading convention 'deg'"):
        read_pose_log(file, heading_convention="deg")


# ------------------------------------------------------------------------------ alignment

def test_align_headings_interpolates_across_the_wrap_and_takes_the_nearest_at_the_ends():
    times = np.array([-0.05, 0.05, 0.25, 0.38, 5.0])
    heading_times = np.array([0.0, 0.1, 0.2, 0.3])
    headings = np.array([3.1, -3.1, -3.0, -2.9])
    aligned = align_headings(times, heading_times, headings, max_gap=0.1)
    unwrapped = np.unwrap(headings)
    np.testing.assert_allclose(aligned[:4], [unwrapped[0], 0.5 * (unwrapped[0] + unwrapped[1]),
                                             0.5 * (unwrapped[2] + unwrapped[3]), unwrapped[3]])
    assert math.isnan(aligned[4])
    assert np.all(np.isnan(align_headings(times, np.array([]), np.array([]))))
    with pytest.raises(ValueError, match="max_gap"):
        align_headings(times, heading_times, headings, max_gap=-1.0)
