"""Drive logs from ROS 2 bags: the steering command, the measured angle, the pose, the yaw rate.

Needs the ``ros`` extra. A bag carries a drive when it has these topics (each found by its type
when it is the only one of that type, else named):

==================  ==============================================  ===========================
stream              message types                                   value
==================  ==============================================  ===========================
steering command    ``ackermann_msgs/msg/AckermannDriveStamped``    ``drive.steering_angle``
                    (``std_msgs/msg/Float64``, ``Float32`` when     [rad]; ``data`` [rad]
                    named)
measured angle      ``sensor_msgs/msg/JointState`` (``Float64``,    ``position`` of the steering
                    ``Float32`` when named)                         joint [rad]; ``data`` [rad]
pose and speed      ``nav_msgs/msg/Odometry``,                      position, yaw; the speed is
                    ``geometry_msgs/msg/PoseStamped``,              ``twist.linear.x`` of an
                    ``geometry_msgs/msg/PoseWithCovarianceStamped`` Odometry, else the pose's
                                                                    forward rate
yaw rate            ``sensor_msgs/msg/Imu`` (optional)              ``angular_velocity.z``
                                                                    [rad/s]
==================  ==============================================  ===========================

Angles are the bicycle model's (front wheel angle, positive to the left, REP 103). The ticks of
the drive log are the command messages (one per control tick); the other streams are
interpolated linearly at those times, and the ticks outside the span of the measured angle or
of the poses are left out. Time stamps follow ``time_source`` as for the pose bags
(:func:`hitchtrack.io.rosbag.read_pose_bag`). Messages are decoded with the fixed type store
of :mod:`hitchtrack.io.rosbag` and its registered ``ackermann_msgs``; a topic whose stored
definition differs is refused. :func:`write_drive_bag` writes a drive log as such a bag.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from hitchtrack.io.drive_log import DriveLog
from hitchtrack.io.logs import LogError
from hitchtrack.io.rosbag import (
    STORAGES,
    _check_time_source,
    _choose,
    _header,
    _opened,
    _quaternion,
    _read_topic,
    _rosbags,
    _Samples,
    _topic_list,
    _use_header,
    _yaw,
)

__all__ = [
    "COMMAND_MESSAGE_TYPES",
    "DRIVE_BAG_TOPICS",
    "DRIVE_POSE_MESSAGE_TYPES",
    "STEERING_JOINT",
    "STEERING_MESSAGE_TYPES",
    "YAW_RATE_MESSAGE_TYPES",
    "read_drive",
    "read_drive_bag",
    "write_drive_bag",
]

_ACKERMANN = "ackermann_msgs/msg/AckermannDriveStamped"
_JOINT_STATE = "sensor_msgs/msg/JointState"
_SCALARS = ("std_msgs/msg/Float64", "std_msgs/msg/Float32")
_ODOMETRY = "nav_msgs/msg/Odometry"
_IMU = "sensor_msgs/msg/Imu"
#: Types of a steering-command topic (the scalar ones only when the topic is named).
COMMAND_MESSAGE_TYPES = (_ACKERMANN, *_SCALARS)
#: Types of a measured-steering-angle topic (the scalar ones only when the topic is named).
STEERING_MESSAGE_TYPES = (_JOINT_STATE, *_SCALARS)
#: Types of the pose topic of a drive.
DRIVE_POSE_MESSAGE_TYPES = (_ODOMETRY, "geometry_msgs/msg/PoseStamped",
                            "geometry_msgs/msg/PoseWithCovarianceStamped")
#: Types of the yaw-rate topic.
YAW_RATE_MESSAGE_TYPES = (_IMU,)
#: The topics :func:`write_drive_bag` writes, by stream.
DRIVE_BAG_TOPICS = {"command": "/ackermann_cmd", "steering": "/joint_states", "pose": "/odom",
                    "yaw_rate": "/imu/data"}
#: The JointState joint :func:`write_drive_bag` writes the measured angle as.
STEERING_JOINT = "front_steering"

_NEEDS = ("hitchtrack identify needs the steering command (ackermann_msgs/msg/"
          "AckermannDriveStamped, or a std_msgs Float64/Float32 topic named with "
          "--command-topic) and the measured steering angle (sensor_msgs/msg/JointState, or a "
          "Float64/Float32 topic named with --steering-topic)")


def _stream(reader: Any, name: str, topic: str | None, types: tuple[str, ...],
            found_by_type: tuple[str, ...], what: str, option: str) -> Any:
    """The connections of a stream's topic; a clear error when the bag has none."""
    if topic is None and not any(info.msgtype in found_by_type
                                 for info in reader.topics.values()):
        raise LogError(f"{name}: the bag has no {what} topic ({', '.join(found_by_type)}); "
                       f"{_NEEDS}; the bag's topics: {_topic_list(reader)}")
    return _choose(reader, name, topic, types if topic is not None else found_by_type, what,
                   option)


def _finite(value: float, samples: _Samples) -> tuple[float, ...] | None:
    """``(value,)``, or None (counted as skipped) when it is not finite."""
    if not math.isfinite(value):
        samples.skip("invalid")
        return None
    return (value,)


def _scalar(message: Any, samples: _Samples) -> tuple[float, ...] | None:
    return _finite(float(message.data), samples)


def _command(msgtype: str) -> Any:
    def ackermann(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        return _finite(float(message.drive.steering_angle), samples)

    return ackermann if msgtype == _ACKERMANN else _scalar


def _steering(msgtype: str, joint: str | None, where: str) -> Any:
    def joint_state(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        names = list(message.name)
        if joint is None:
            if len(names) != 1:
                raise LogError(f"{where}: {len(names)} joints {names}; name the steering "
                               "joint with --steering-joint")
            index = 0
        elif joint in names:
            index = names.index(joint)
        else:
            raise LogError(f"{where}: no joint {joint!r} among {names}")
        return _finite(float(message.position[index]) if len(message.position) > index
                       else math.nan, samples)

    return joint_state if msgtype == _JOINT_STATE else _scalar


def _pose(msgtype: str) -> Any:
    def planar(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        pose = message.pose if msgtype == "geometry_msgs/msg/PoseStamped" else message.pose.pose
        speed = float(message.twist.twist.linear.x) if msgtype == _ODOMETRY else math.nan
        values = (float(pose.position.x), float(pose.position.y), _yaw(pose.orientation))
        if not all(math.isfinite(value) for value in values):
            samples.skip("invalid")
            return None
        return (*values, speed)

    return planar


def _yaw_rate(message: Any, samples: _Samples) -> tuple[float, ...] | None:
    return _finite(float(message.angular_velocity.z), samples)


def _series(samples: _Samples, use_header: bool) -> tuple[np.ndarray, np.ndarray]:
    """Stamps [ns] and values of a stream, sorted by time, one sample per stamp."""
    stamps = np.array(samples.header if use_header else samples.bag, dtype=np.int64)
    values = np.array(samples.values, dtype=float).reshape(len(samples.values), -1)
    order = np.argsort(stamps, kind="stable")
    stamps, values = stamps[order], values[order]
    keep = np.concatenate(([True], np.diff(stamps) > 0)) if stamps.size else stamps > 0
    return stamps[keep], values[keep]


def read_drive_bag(
    source: str | os.PathLike[str],
    *,
    command_topic: str | None = None,
    steering_topic: str | None = None,
    steering_joint: str | None = None,
    pose_topic: str | None = None,
    yaw_rate_topic: str | None = None,
    time_source: str = "auto",
) -> DriveLog:
    """Read a drive from a ROS 2 bag (topics and rules in the module docstring).

    Parameters
    ----------
    source : str or os.PathLike
        The bag folder, or a ``.mcap``/``.db3`` file in it.
    command_topic, steering_topic, pose_topic, yaw_rate_topic : str, optional
        The topics of the steering command, the measured steering angle, the pose and the yaw
        rate; by default the only topic of an AckermannDriveStamped, JointState, pose and Imu
        type (no Imu topic: no yaw rate).
    steering_joint : str, optional
        The JointState joint of the steering angle (default: the only joint of the messages).
    time_source : {"auto", "header", "bag"}
        Which stamps: ``header.stamp``, the recording time, or the header when every used
        topic has one (``auto``).

    Returns
    -------
    DriveLog
        One tick per steering command, times from the first kept tick [s].

    Raises
    ------
    LogError
        For a bag without the steering topics (the message says what identify needs and lists
        the bag's topics), a topic of the wrong type, an ambiguous topic or joint, a stored
        message definition that differs from the type store's, or fewer than 2 ticks where
        the angle and the pose are known.
    ImportError
        Without the ``ros`` extra.
    """
    name = os.fspath(source)
    _check_time_source(name, time_source)
    with _opened(name, registered=True) as reader:
        command = _stream(reader, name, command_topic, COMMAND_MESSAGE_TYPES, (_ACKERMANN,),
                          "steering command", "--command-topic")
        steering = _stream(reader, name, steering_topic, STEERING_MESSAGE_TYPES,
                           (_JOINT_STATE,), "measured steering angle", "--steering-topic")
        pose = _choose(reader, name, pose_topic, DRIVE_POSE_MESSAGE_TYPES, "pose",
                       "--pose-topic")
        has_imu = yaw_rate_topic is not None or any(
            info.msgtype == _IMU for info in reader.topics.values())
        gyro = (_choose(reader, name, yaw_rate_topic, YAW_RATE_MESSAGE_TYPES, "yaw rate",
                        "--yaw-rate-topic") if has_imu else None)
        streams = {"command": _read_topic(reader, name, command, _command(command[0].msgtype)),
                   "steering": _read_topic(reader, name, steering, _steering(
                       steering[0].msgtype, steering_joint, f"{name}: topic {steering[0].topic}")),
                   "pose": _read_topic(reader, name, pose, _pose(pose[0].msgtype))}
        if gyro is not None:
            streams["yaw_rate"] = _read_topic(reader, name, gyro, _yaw_rate)
    use_header = _use_header(name, time_source, list(streams.values()))
    series = {key: _series(samples, use_header) for key, samples in streams.items()}
    ticks, commands = series["command"]
    inside = np.ones(ticks.shape, dtype=bool)
    for key in ("steering", "pose"):
        stamps = series[key][0]
        if stamps.size < 2:
            raise LogError(f"{name}: the {key} topic has {stamps.size} usable message(s); a "
                           "drive needs at least 2")
        inside &= (ticks >= stamps[0]) & (ticks <= stamps[-1])
    if np.count_nonzero(inside) < 2:
        raise LogError(f"{name}: fewer than 2 steering commands fall within the span of the "
                       "measured steering angle and of the poses")
    ticks, commands = ticks[inside], commands[inside, 0]
    start = int(ticks[0])

    def seconds(stamps: np.ndarray) -> np.ndarray:
        return (stamps - start) * 1e-9

    time = seconds(ticks)

    def at_ticks(key: str, column: int, *, unwrap: bool = False) -> np.ndarray:
        stamps, values = series[key]
        value = np.unwrap(values[:, column]) if unwrap else values[:, column]
        return np.interp(time, seconds(stamps), value, left=math.nan, right=math.nan)

    x, y = at_ticks("pose", 0), at_ticks("pose", 1)
    heading = np.angle(np.exp(1j * at_ticks("pose", 2, unwrap=True)))
    if np.all(np.isfinite(series["pose"][1][:, 3])):
        speed = at_ticks("pose", 3)
    else:  # no twist: the pose's forward rate
        pose_stamps, values = series["pose"]
        pose_time = seconds(pose_stamps)
        forward = (np.gradient(values[:, 0], pose_time) * np.cos(values[:, 2])
                   + np.gradient(values[:, 1], pose_time) * np.sin(values[:, 2]))
        speed = np.interp(time, pose_time, forward)
    yaw_rate = at_ticks("yaw_rate", 0) if "yaw_rate" in series else np.full(time.shape, math.nan)
    return DriveLog(time, x, y, heading, speed, commands, at_ticks("steering", 0), yaw_rate,
                    source=name)


def read_drive(source: str | os.PathLike[str], **bag_options: Any) -> DriveLog:
    """A drive log from a CSV file (:func:`~hitchtrack.io.drive_log.read_drive_log`) or a bag.

    ``bag_options`` are those of :func:`read_drive_bag` (``None`` values are left out); given
    for a CSV file they are an error.

    Raises
    ------
    LogError, DriveLogError
        For a log that cannot be read, or bag options with a CSV file.
    """
    from hitchtrack.io.drive_log import read_drive_log
    from hitchtrack.io.pose_files import is_bag

    name = os.fspath(source)
    given = {key: value for key, value in bag_options.items()
             if value is not None and not (key == "time_source" and value == "auto")}
    if is_bag(name):
        return read_drive_bag(name, **given)
    if given:
        raise LogError(f"{name}: {', '.join(sorted(given))} apply to ROS 2 bags, not to a CSV "
                       "drive log")
    return read_drive_log(name)


def write_drive_bag(
    directory: str | os.PathLike[str],
    log: DriveLog,
    *,
    storage: str = "mcap",
    start_time: float = 0.0,
    topics: Mapping[str, str] = DRIVE_BAG_TOPICS,
    steering_joint: str = STEERING_JOINT,
    scalars: bool = False,
    pose_message: str = _ODOMETRY,
) -> None:
    """Write a drive log as a ROS 2 bag that :func:`read_drive_bag` reads back.

    Each tick becomes an AckermannDriveStamped command (``drive.speed`` the measured speed),
    a JointState of ``steering_joint`` with the measured angle, an Odometry pose with the
    speed as ``twist.linear.x`` and, where the log has one, an Imu yaw rate (no orientation),
    all stamped at the tick.

    Parameters
    ----------
    directory : str or os.PathLike
        The bag folder to create (it must not exist).
    log : DriveLog
        The drive.
    storage : {"mcap", "sqlite3"}
        Storage plugin.
    start_time : float
        Stamp of the first tick [s since the epoch].
    topics : mapping
        Topic of each stream (keys of :data:`DRIVE_BAG_TOPICS`).
    steering_joint : str
        Name of the steering joint.
    scalars : bool
        Write the command and the measured angle as ``std_msgs/msg/Float64`` instead (no
        header, no speed).
    pose_message : str
        ``nav_msgs/msg/Odometry`` or ``geometry_msgs/msg/PoseStamped`` (no speed).

    Raises
    ------
    ValueError
        For an unknown storage, stream or pose message, or an existing ``directory``.
    """
    if storage not in STORAGES:
        raise ValueError(f"storage must be one of {', '.join(STORAGES)}, got {storage!r}")
    unknown = sorted(set(topics) - set(DRIVE_BAG_TOPICS))
    if unknown:
        raise ValueError(f"unknown streams {unknown}; the streams are {sorted(DRIVE_BAG_TOPICS)}")
    if pose_message not in DRIVE_POSE_MESSAGE_TYPES[:2]:
        raise ValueError(f"pose_message must be one of {DRIVE_POSE_MESSAGE_TYPES[:2]}, got "
                         f"{pose_message!r}")
    names = {**DRIVE_BAG_TOPICS, **topics}
    target = pathlib.Path(directory)
    if target.exists():
        raise ValueError(f"{target}: exists already; give a new folder for the bag")
    _, writer_type, storage_plugin, typestore = _rosbags(registered=True)
    types = typestore.types
    plugin = storage_plugin.MCAP if storage == "mcap" else storage_plugin.SQLITE3
    start_ns = round(start_time * 1e9)
    covariance9, covariance36 = np.zeros(9), np.zeros(36)
    unknown_orientation = covariance9.copy()
    unknown_orientation[0] = -1.0
    scalar = _SCALARS[0]
    message_types = {"command": scalar if scalars else _ACKERMANN,
                     "steering": scalar if scalars else _JOINT_STATE, "pose": pose_message,
                     "yaw_rate": _IMU}
    if not np.isfinite(log.yaw_rate).any():
        del message_types["yaw_rate"]

    def vector(z: float = 0.0, x: float = 0.0) -> Any:
        return types["geometry_msgs/msg/Vector3"](x=x, y=0.0, z=z)

    def messages(index: int, stamp: int) -> dict[str, Any]:
        header = _header(typestore, stamp, "base_link")
        command, measured = float(log.steering_command[index]), float(log.steering[index])
        pose = types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=float(log.x[index]),
                                                      y=float(log.y[index]), z=0.0),
            orientation=_quaternion(typestore, float(log.heading[index])))
        found: dict[str, Any] = {
            "command": types[scalar](data=command) if scalars else types[_ACKERMANN](
                header=header, drive=types["ackermann_msgs/msg/AckermannDrive"](
                    steering_angle=command, steering_angle_velocity=0.0,
                    speed=float(log.speed[index]), acceleration=0.0, jerk=0.0)),
            "steering": types[scalar](data=measured) if scalars else types[_JOINT_STATE](
                header=header, name=[steering_joint], position=np.array([measured]),
                velocity=np.zeros(0), effort=np.zeros(0)),
            "pose": types[pose_message](header=_header(typestore, stamp, "map"), pose=pose)
            if pose_message != _ODOMETRY else types[_ODOMETRY](
                header=_header(typestore, stamp, "map"), child_frame_id="base_link",
                pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=pose,
                                                                    covariance=covariance36),
                twist=types["geometry_msgs/msg/TwistWithCovariance"](
                    twist=types["geometry_msgs/msg/Twist"](
                        linear=vector(x=float(log.speed[index])), angular=vector()),
                    covariance=covariance36)),
        }
        if "yaw_rate" in message_types and math.isfinite(float(log.yaw_rate[index])):
            found["yaw_rate"] = types[_IMU](
                header=header, orientation=_quaternion(typestore, 0.0),
                orientation_covariance=unknown_orientation,
                angular_velocity=vector(float(log.yaw_rate[index])),
                angular_velocity_covariance=covariance9, linear_acceleration=vector(),
                linear_acceleration_covariance=covariance9)
        return found

    with writer_type(target, version=8, storage_plugin=plugin) as writer:
        connections = {key: writer.add_connection(names[key], msgtype, typestore=typestore)
                       for key, msgtype in message_types.items()}
        for index, t in enumerate(log.time.tolist()):
            stamp = start_ns + round(t * 1e9)
            for key, message in messages(index, stamp).items():
                writer.write(connections[key], stamp,
                             typestore.serialize_cdr(message, message.__msgtype__))
