"""Drive logs from ROS 2 bags: a simulated drive written as a bag identifies as its CSV does.

The bag carries the steering command as ackermann_msgs/AckermannDriveStamped (float32, a type
registered on top of the Humble store), the measured angle as sensor_msgs/JointState, the pose
and speed as nav_msgs/Odometry and the gyro as sensor_msgs/Imu.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.io.drive_bag import (
    DRIVE_BAG_TOPICS,
    STEERING_JOINT,
    read_drive,
    read_drive_bag,
    write_drive_bag,
)
from hitchtrack.io.drive_log import DriveLog, write_drive_log
from hitchtrack.io.logs import LogError, PoseLog
from hitchtrack.io.rosbag import write_pose_bag

pytest.importorskip("rosbags")

#: The command and the speed travel as float32 in AckermannDrive: relative rounding [1].
FLOAT32 = 2.0 ** -23
#: A robot far from the nominal one: 1.4 s lag, 0.13 s dead time, 0.5° dead zone, 0.3° offset.
ODD = {"steering_time_constant": 1.4, "steering_dead_time": 0.13,
       "steering_deadband": math.radians(0.5), "steering_offset": math.radians(0.3)}


def _synthetic(count: int = 50) -> DriveLog:
    time = 0.1 * np.arange(count)
    command = 0.2 * np.sin(time)
    return DriveLog(time, np.cos(time), np.sin(time), np.unwrap(time) % (2 * np.pi) - np.pi,
                    np.full(count, 1.2), command, np.roll(command, 1), 0.1 * np.cos(time),
                    source="synthetic")


def test_a_drive_round_trips_through_a_bag(tmp_path):
    log = _synthetic()
    for storage in ("mcap", "sqlite3"):
        bag = tmp_path / storage
        write_drive_bag(bag, log, storage=storage, start_time=1.7e9)
        back = read_drive_bag(bag)
        np.testing.assert_allclose(back.time, log.time, rtol=0, atol=1e-9)
        for name in ("x", "y", "steering", "yaw_rate"):
            np.testing.assert_allclose(getattr(back, name), getattr(log, name), rtol=0,
                                       atol=EXACT, err_msg=name)
        np.testing.assert_allclose(np.angle(np.exp(1j * (back.heading - log.heading))), 0.0,
                                   atol=EXACT)
        np.testing.assert_allclose(back.steering_command, log.steering_command,
                                   rtol=FLOAT32, atol=0)
        np.testing.assert_allclose(back.speed, log.speed, rtol=0, atol=EXACT)
    # Named topics and joint; bag stamps instead of headers.
    named = read_drive_bag(tmp_path / "mcap", command_topic=DRIVE_BAG_TOPICS["command"],
                           steering_topic=DRIVE_BAG_TOPICS["steering"],
                           steering_joint=STEERING_JOINT, pose_topic="/odom",
                           yaw_rate_topic="/imu/data", time_source="bag")
    np.testing.assert_array_equal(named.steering, read_drive_bag(tmp_path / "mcap").steering)


def test_a_drive_without_a_gyro_reads_back_without_a_yaw_rate(tmp_path):
    log = _synthetic()
    no_gyro = DriveLog(log.time, log.x, log.y, log.heading, log.speed, log.steering_command,
                       log.steering, np.full(len(log), np.nan))
    write_drive_bag(tmp_path / "no-gyro", no_gyro)
    read = read_drive_bag(tmp_path / "no-gyro")
    assert len(read) == len(log)
    assert not read.has_gyro and np.all(np.isnan(read.yaw_rate))


def test_scalar_steering_topics_and_a_pose_without_twist(tmp_path):
    count = 200
    time = 0.1 * np.arange(count)
    heading = 0.3 * np.sin(0.2 * time)
    speed = 1.2
    # A path driven at 1.2 m/s: positions integrated exactly for a heading known in closed form.
    fine = np.linspace(0.0, time[-1], 100 * (count - 1) + 1)
    dx, dy = speed * np.cos(0.3 * np.sin(0.2 * fine)), speed * np.sin(0.3 * np.sin(0.2 * fine))
    step = fine[1] - fine[0]
    x = np.concatenate(([0.0], np.cumsum(0.5 * (dx[1:] + dx[:-1]) * step)))[::100]
    y = np.concatenate(([0.0], np.cumsum(0.5 * (dy[1:] + dy[:-1]) * step)))[::100]
    command = 0.1 * np.sin(time)
    log = DriveLog(time, x, y, heading, np.full(count, speed), command, np.roll(command, 1),
                   np.full(count, np.nan))
    topics = {"command": "/steering/command", "steering": "/steering/angle", "pose": "/pose"}
    write_drive_bag(tmp_path / "bag", log, topics=topics, scalars=True,
                    pose_message="geometry_msgs/msg/PoseStamped")
    with pytest.raises(LogError, match="no steering command topic"):
        read_drive_bag(tmp_path / "bag")  # Float64 topics are read only when named
    with pytest.raises(LogError, match="no header stamp"):
        read_drive_bag(tmp_path / "bag", command_topic=topics["command"],
                       steering_topic=topics["steering"], time_source="header")
    back = read_drive_bag(tmp_path / "bag", command_topic=topics["command"],
                          steering_topic=topics["steering"])
    np.testing.assert_allclose(back.steering_command, command, rtol=0, atol=EXACT)
    np.testing.assert_allclose(back.steering, log.steering, rtol=0, atol=EXACT)
    # The speed is the pose's forward rate: second-order differences of a 0.1 s pose log.
    np.testing.assert_allclose(back.speed[1:-1], speed, rtol=1e-3)


def test_a_bag_without_the_steering_topics_says_what_identify_needs(tmp_path):
    poses = PoseLog(time=np.arange(5.0), x=np.arange(5.0), y=np.zeros(5),
                    heading=np.zeros(5), source="poses")
    write_pose_bag(tmp_path / "poses", poses)
    with pytest.raises(LogError, match="has no steering command topic") as error:
        read_drive_bag(tmp_path / "poses")
    assert "identify needs the steering command" in str(error.value)
    assert "/odom (nav_msgs/msg/Odometry" in str(error.value)
    write_drive_bag(tmp_path / "drive", _synthetic())
    with pytest.raises(LogError, match="no joint 'rear_steering'"):
        read_drive_bag(tmp_path / "drive", steering_joint="rear_steering")
    with pytest.raises(LogError, match="type sensor_msgs/msg/JointState, not a steering "
                                       "command type"):
        read_drive_bag(tmp_path / "drive", command_topic="/joint_states")
    with pytest.raises(LogError, match="apply to ROS 2 bags"):
        csv = tmp_path / "drive.csv"
        write_drive_log(_synthetic(), csv)
        read_drive(csv, command_topic="/ackermann_cmd")


def test_a_bag_that_defines_the_ackermann_type_otherwise_is_refused(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg("float64 steering_angle\n",
                                      "ackermann_msgs/msg/AckermannDrive"))
    store.register(get_types_from_msg("std_msgs/Header header\nAckermannDrive drive\n",
                                      "ackermann_msgs/msg/AckermannDriveStamped"))
    bag = tmp_path / "other"
    with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection("/ackermann_cmd",
                                           "ackermann_msgs/msg/AckermannDriveStamped",
                                           typestore=store)
        types = store.types
        header = types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id="")
        message = types["ackermann_msgs/msg/AckermannDriveStamped"](
            header=header, drive=types["ackermann_msgs/msg/AckermannDrive"](steering_angle=0.1))
        writer.write(connection, 1_000_000_000,
                     store.serialize_cdr(message, message.__msgtype__))
        joints = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState",
                                       typestore=store)
        odometry = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        assert joints and odometry
    with pytest.raises(LogError, match="its own definitions only"):
        read_drive_bag(bag)


@pytest.mark.slow
def test_identify_from_a_bag_of_a_simulated_drive_gives_the_csv_result(tmp_path, capsys):
    from hitchtrack.cli import main
    from hitchtrack.experiments.analyses.identify import identify
    from hitchtrack.io.drive_log import read_drive_log
    from hitchtrack.robots import load_robot, save_robot
    from hitchtrack.robots import robot_from_mapping as robot

    plant = tmp_path / "plant.json"
    save_robot(plant, robot(ODD))
    csv = tmp_path / "drive.csv"
    assert main(["simulate", "--controller", "predictive", "--mount", "RR", "--robot",
                 str(plant), "--speed", "1.2", "--gnss-noise", "0.02", "0.0035", "--log",
                 str(csv), "--quiet"]) == 0
    log = read_drive_log(csv)
    bag = tmp_path / "drive-bag"
    write_drive_bag(bag, log, start_time=1.75e9)
    from_csv, from_bag = identify(log).robot, identify(read_drive_bag(bag)).robot
    for name, value in ODD.items():
        # The float32 command moves the fit by far less than its uncertainty.
        assert getattr(from_bag, name) == pytest.approx(getattr(from_csv, name), rel=1e-4,
                                                        abs=1e-6), name
        assert getattr(from_bag, name) == pytest.approx(value, rel=1e-3, abs=3e-4), name
    assert from_bag.wheelbase == pytest.approx(from_csv.wheelbase, rel=1e-5)
    capsys.readouterr()
    model = tmp_path / "model.json"
    assert main(["identify", str(bag), "--json", str(model)]) == 0
    assert load_robot(model).steering_dead_time == pytest.approx(from_bag.steering_dead_time,
                                                                 abs=EXACT)
    assert main(["identify", str(bag), "--steering-joint", "rear"]) == 2
    assert "no joint 'rear'" in capsys.readouterr().err
