"""Robot poses from ROS 2 bags (sqlite3 or mcap), read and written with ``rosbags``.

Needs the ``ros`` extra (``pip install 'hitchtrack[ros]'``); ROS itself is not needed.

Poses come from one topic of :data:`POSE_MESSAGE_TYPES`:

* ``nav_msgs/msg/Odometry``, ``geometry_msgs/msg/PoseStamped`` and
  ``geometry_msgs/msg/PoseWithCovarianceStamped``: x, y [m] in the path's coordinates and the
  yaw of the orientation quaternion (ENU, REP 103);
* ``sensor_msgs/msg/NavSatFix``: latitude and longitude, converted into the path's
  :class:`~hitchtrack.geodesy.LocalFrame`, with the heading of a second topic of
  :data:`HEADING_MESSAGE_TYPES`: the yaw of an orientation (``sensor_msgs/msg/Imu``,
  ``geometry_msgs/msg/QuaternionStamped``; ENU at the fix), or a number
  (``std_msgs/msg/Float64``/``Float32``; degrees clockwise from north unless another heading
  convention is given). Fixes whose status is ``STATUS_NO_FIX`` are skipped and counted, and
  so are Imu messages without an orientation (``orientation_covariance[0] == -1``). Each fix
  gets the heading interpolated at its time (:func:`hitchtrack.io.logs.align_headings`); a
  fix without a heading sample within ``max_heading_gap`` is skipped and counted.

When a topic is not given and exactly one topic of the bag fits, it is taken; otherwise the
error lists the bag's topics with their types and message counts.

Messages are decoded with the message definitions of a fixed type store
(:data:`TYPE_STORE`, rosbags' ROS 2 Humble types), never with types built from the
definitions a bag stores: the stored definition (and type hash) of every topic read must be
the store's, or the bag is refused (:class:`~hitchtrack.io.logs.LogError` naming the topic and
the type). :mod:`hitchtrack.io.drive_bag` reads drive logs (steering command, measured angle,
pose, yaw rate) with the same reader, its few standard types that the store lacks registered
from :data:`REGISTERED_TYPES`, under the same rule.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import (
    HEADING_CONVENTIONS,
    MAX_HEADING_GAP,
    LogError,
    PoseLog,
    align_headings,
    check_heading_unit,
    east_ccw_heading,
    frame_heading,
)

__all__ = [
    "EXAMPLE_HEADING_TOPIC",
    "EXAMPLE_POSE_TOPIC",
    "HEADING_MESSAGE_TYPES",
    "POSE_MESSAGE_TYPES",
    "REGISTERED_TYPES",
    "STORAGES",
    "TIME_SOURCES",
    "TYPE_STORE",
    "bag_topics",
    "read_pose_bag",
    "write_pose_bag",
]

#: Message types a pose topic may have.
POSE_MESSAGE_TYPES = (
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "sensor_msgs/msg/NavSatFix",
)
#: Message types a heading topic (for NavSatFix poses) may have.
HEADING_MESSAGE_TYPES = (
    "sensor_msgs/msg/Imu",
    "geometry_msgs/msg/QuaternionStamped",
    "std_msgs/msg/Float64",
    "std_msgs/msg/Float32",
)
#: Where time stamps come from: ``header.stamp``, the recording time, or the header when every
#: used topic has one.
TIME_SOURCES = ("auto", "header", "bag")
#: Storage plugins of ROS 2 bags that can be written.
STORAGES = ("mcap", "sqlite3")

_NAVSATFIX = "sensor_msgs/msg/NavSatFix"
_SCALAR_HEADINGS = ("std_msgs/msg/Float64", "std_msgs/msg/Float32")
_NO_FIX = -1

#: Topics of the bags :func:`write_pose_bag` writes by default (and of the example bag).
EXAMPLE_POSE_TOPIC = "/gnss/fix"
EXAMPLE_HEADING_TOPIC = "/gnss/heading"


#: The message types are those of this ROS 2 distribution, as rosbags ships them.
TYPE_STORE = "ROS2_HUMBLE"


#: Message definitions registered on top of :data:`TYPE_STORE`, by type name: the standard ROS
#: 2 packages that store lacks (``ackermann_msgs``, as released for Humble). A bag's own
#: definition of one of these must equal this one, as for the store's types.
REGISTERED_TYPES = {
    "ackermann_msgs/msg/AckermannDrive": "float32 steering_angle\nfloat32 steering_angle_velocity"
                                         "\nfloat32 speed\nfloat32 acceleration\nfloat32 jerk\n",
    "ackermann_msgs/msg/AckermannDriveStamped": "std_msgs/Header header\nAckermannDrive drive\n",
}


def _rosbags(*, registered: bool = False) -> tuple[Any, Any, Any, Any]:
    """The rosbags reader, writer, storage plugins and type store.

    With ``registered``, the store also holds :data:`REGISTERED_TYPES`.
    """
    try:
        from rosbags.rosbag2 import Reader, StoragePlugin, Writer
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    except ImportError as error:  # pragma: no cover - the extra is installed in CI
        raise ImportError("reading or writing ROS 2 bags needs rosbags: "
                          "pip install 'hitchtrack[ros]'") from error
    typestore = get_typestore(getattr(Stores, TYPE_STORE))
    for name, definition in REGISTERED_TYPES.items() if registered else ():
        typestore.register(get_types_from_msg(definition, name))
    return Reader, Writer, StoragePlugin, typestore


class _FixedTypesReader:
    """A bag whose messages are decoded with the fixed type store, never with the bag's types.

    rosbags' ``AnyReader`` builds Python types from the message definitions stored in the bag;
    here the definitions of the topics read are only compared with the store's (parsed as
    data), and a topic whose definition differs is refused: a crafted bag cannot change how
    its messages are decoded.
    """

    def __init__(self, reader: Any, typestore: Any, source: str) -> None:
        self._reader = reader
        self._typestore = typestore
        self._source = source

    @property
    def topics(self) -> Any:
        return self._reader.topics

    @property
    def connections(self) -> Any:
        return self._reader.connections

    def messages(self, connections: Any) -> Any:
        return self._reader.messages(connections=connections)

    def deserialize(self, raw: bytes, msgtype: str) -> Any:
        return self._typestore.deserialize_cdr(raw, msgtype)

    def check(self, connections: Any) -> None:
        """Refuse connections whose stored type differs from the store's (LogError)."""
        from rosbags.interfaces import MessageDefinitionFormat
        from rosbags.typesys import get_types_from_idl, get_types_from_msg

        store = self._typestore
        for connection in connections:
            where = f"{self._source}: topic {connection.topic} ({connection.msgtype})"
            if connection.msgtype not in store.fielddefs:
                raise LogError(f"{where}: not a type of the {TYPE_STORE} type store")
            serialization = getattr(connection.ext, "serialization_format", "cdr")
            if serialization != "cdr":
                raise LogError(f"{where}: serialized as {serialization!r}, not CDR")
            digest = connection.digest or ""
            if digest.startswith("RIHS01_") and digest != store.hash_rihs01(connection.msgtype):
                raise LogError(f"{where}: the bag's type hash {digest} differs from the "
                               f"{TYPE_STORE} definition's; hitchtrack decodes messages with "
                               "its own definitions only")
            definition = connection.msgdef
            if definition.format == MessageDefinitionFormat.NONE or not definition.data:
                continue
            try:
                if definition.format == MessageDefinitionFormat.MSG:
                    stored = get_types_from_msg(definition.data, connection.msgtype)
                else:
                    stored = {}
                    for part in definition.data.split("=" * 80 + "\n"):
                        text = part.split("\n", 1)[1] if part.startswith("IDL: ") else part
                        if text.strip():
                            stored.update(get_types_from_idl(text))
            except Exception as error:
                raise LogError(f"{where}: the bag's message definition cannot be parsed: "
                               f"{error}") from None
            for name, fields in stored.items():
                if store.fielddefs.get(name) != fields:
                    raise LogError(f"{where}: the bag defines {name} differently from the "
                                   f"{TYPE_STORE} type store; hitchtrack decodes messages with "
                                   "its own definitions only (re-record the bag with standard "
                                   "message types)")


def _bag_folder(source: str) -> pathlib.Path:
    path = pathlib.Path(source)
    if not path.exists():
        raise LogError(f"{source}: no such bag (a ROS 2 bag folder, or its .mcap/.db3 file)")
    folder = path if path.is_dir() else path.parent
    if not (folder / "metadata.yaml").is_file():
        raise LogError(f"{source}: not a ROS 2 bag: {folder} has no metadata.yaml")
    return folder


@contextmanager
def _opened(source: str, *, registered: bool = False) -> Iterator[Any]:
    bag_reader, _, _, typestore = _rosbags(registered=registered)
    folder = _bag_folder(source)
    try:
        reader = bag_reader(folder)
        reader.open()
    except Exception as error:
        raise LogError(f"{source}: cannot open the bag: {error}") from None
    try:
        yield _FixedTypesReader(reader, typestore, source)
    finally:
        reader.close()


def _topic_list(reader: Any) -> str:
    return "; ".join(f"{topic} ({info.msgtype}, {info.msgcount} messages)"
                     for topic, info in sorted(reader.topics.items())) or "none"


def bag_topics(source: str | os.PathLike[str]) -> dict[str, tuple[str, int]]:
    """The topics of a bag: ``{topic: (message type, message count)}``.

    Parameters
    ----------
    source : str or os.PathLike
        The bag folder, or a storage file in it.
    """
    with _opened(os.fspath(source)) as reader:
        return {topic: (str(info.msgtype), int(info.msgcount))
                for topic, info in sorted(reader.topics.items())}


def _choose(reader: Any, source: str, topic: str | None, types: Sequence[str], what: str,
            option: str, exclude: str | None = None) -> Any:
    """The connection of ``topic``, or of the only topic of one of ``types``."""
    topics = reader.topics
    if topic is not None:
        if topic not in topics:
            raise LogError(f"{source}: no topic {topic!r} in the bag; its topics: "
                           f"{_topic_list(reader)}")
        if topics[topic].msgtype not in types:
            raise LogError(f"{source}: topic {topic} has type {topics[topic].msgtype}, not a "
                           f"{what} type ({', '.join(types)})")
        chosen = topic
    else:
        found = [name for name, info in sorted(topics.items())
                 if info.msgtype in types and name != exclude]
        if len(found) != 1:
            reason = "no topic" if not found else f"{len(found)} topics"
            raise LogError(f"{source}: {reason} of a {what} type ({', '.join(types)}); choose "
                           f"one with {option}; the bag's topics: {_topic_list(reader)}")
        chosen = found[0]
    return [connection for connection in reader.connections if connection.topic == chosen]


def _stamp(message: Any) -> int | None:
    header = getattr(message, "header", None)
    if header is None:
        return None
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _yaw(quaternion: Any) -> float:
    """Yaw [rad] of a quaternion (rotation about z of its ENU frame); NaN if it is zero."""
    w, x, y, z = (float(quaternion.w), float(quaternion.x), float(quaternion.y),
                  float(quaternion.z))
    if not all(math.isfinite(value) for value in (w, x, y, z)) or w * w + x * x + y * y + z * z \
            < 1e-12:
        return math.nan
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


@dataclass
class _Samples:
    """Raw samples of one topic: stamps [ns] from header and bag, values, skipped counts."""

    header: list[int | None]
    bag: list[int]
    values: list[tuple[float, ...]]
    skipped: dict[str, int]

    def skip(self, reason: str) -> None:
        self.skipped[reason] = self.skipped.get(reason, 0) + 1


def _read_topic(reader: Any, source: str, connections: Any, extract: Any) -> _Samples:
    samples = _Samples([], [], [], {})
    topic = connections[0].topic
    reader.check(connections)
    try:
        for connection, timestamp, raw in reader.messages(connections=connections):
            message = reader.deserialize(raw, connection.msgtype)
            values = extract(message, samples)
            if values is None:
                continue
            samples.header.append(_stamp(message))
            samples.bag.append(int(timestamp))
            samples.values.append(values)
    except LogError:
        raise
    except Exception as error:
        raise LogError(f"{source}: topic {topic}: cannot read message "
                       f"{len(samples.values) + sum(samples.skipped.values()) + 1}: "
                       f"{error}") from None
    return samples


def _pose_extractor(msgtype: str) -> Any:
    def planar(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        pose = message.pose.pose if msgtype in ("nav_msgs/msg/Odometry",
                                                "geometry_msgs/msg/PoseWithCovarianceStamped") \
            else message.pose
        values = (float(pose.position.x), float(pose.position.y), _yaw(pose.orientation))
        if not all(math.isfinite(value) for value in values):
            samples.skip("invalid")
            return None
        return values

    def fix(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        if int(message.status.status) <= _NO_FIX:
            samples.skip("no_fix")
            return None
        lat, lon = float(message.latitude), float(message.longitude)
        if not (math.isfinite(lat) and math.isfinite(lon) and -90.0 <= lat <= 90.0
                and -180.0 <= lon <= 180.0):
            samples.skip("invalid")
            return None
        return (lat, lon)

    return fix if msgtype == _NAVSATFIX else planar


def _heading_extractor(msgtype: str) -> Any:
    def orientation(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        if msgtype == "sensor_msgs/msg/Imu":
            if float(message.orientation_covariance[0]) == -1.0:
                samples.skip("no_orientation")
                return None
            yaw = _yaw(message.orientation)
        else:
            yaw = _yaw(message.quaternion)
        if not math.isfinite(yaw):
            samples.skip("invalid")
            return None
        return (yaw,)

    def scalar(message: Any, samples: _Samples) -> tuple[float, ...] | None:
        value = float(message.data)
        if not math.isfinite(value):
            samples.skip("invalid")
            return None
        return (value,)

    return scalar if msgtype in _SCALAR_HEADINGS else orientation


def _check_time_source(name: str, time_source: str) -> None:
    if time_source not in TIME_SOURCES:
        raise LogError(f"{name}: time source must be one of {', '.join(TIME_SOURCES)}, got "
                       f"{time_source!r}")


def _use_header(name: str, time_source: str, used: Sequence[_Samples]) -> bool:
    """Whether the header stamps are used (``time_source``'s rule), or a LogError."""
    headers_ok = all(stamp is not None and stamp > 0 for samples in used
                     for stamp in samples.header)
    if time_source == "header" and not headers_ok:
        raise LogError(f"{name}: time source 'header' but a used topic has no header stamp "
                       "(std_msgs) or a zero stamp; use time source 'bag' or 'auto'")
    return time_source == "header" or (time_source == "auto" and headers_ok)


def _times(samples: _Samples, use_header: bool) -> np.ndarray:
    stamps = samples.header if use_header else samples.bag
    return np.array(stamps, dtype=np.int64)


def read_pose_bag(
    source: str | os.PathLike[str],
    *,
    frame: LocalFrame | None = None,
    heading_convention: str | None = None,
    pose_topic: str | None = None,
    heading_topic: str | None = None,
    max_heading_gap: float = MAX_HEADING_GAP,
    time_source: str = "auto",
) -> PoseLog:
    """Read the poses of a ROS 2 bag (message types and rules in the module docstring).

    Parameters
    ----------
    source : str or os.PathLike
        The bag folder (with ``metadata.yaml``), or a ``.mcap``/``.db3`` file in it.
    frame : LocalFrame, optional
        The frame NavSatFix fixes are converted into; required for them.
    heading_convention : str, optional
        Convention of ``std_msgs`` headings, one of
        :data:`~hitchtrack.io.logs.HEADING_CONVENTIONS` (default ``north-cw-deg``).
    pose_topic : str, optional
        Topic of the poses; the only topic of :data:`POSE_MESSAGE_TYPES` by default.
    heading_topic : str, optional
        Topic of the headings of NavSatFix poses; the only topic of
        :data:`HEADING_MESSAGE_TYPES` by default.
    max_heading_gap : float
        Largest time between a fix and a heading sample used for it [s], > 0.
    time_source : {"auto", "header", "bag"}
        Time stamps used: ``header.stamp``, the recording time, or (``auto``) the header when
        the used topics all have one and no stamp is zero, else the recording time.

    Returns
    -------
    PoseLog
        Times relative to the first pose, ``start_time`` the first stamp [s since the epoch];
        ``skipped`` counts the left-out messages by reason.

    Raises
    ------
    LogError
        For a missing or unreadable bag, a topic that does not exist or has the wrong type,
        an ambiguous or missing topic (the message lists the bag's topics), an option that
        does not apply, a NavSatFix log without a frame, or fewer than 2 usable poses.
    ImportError
        Without the ``ros`` extra.
    """
    name = os.fspath(source)
    _check_time_source(name, time_source)
    if heading_convention is not None and heading_convention not in HEADING_CONVENTIONS:
        raise LogError(f"{name}: unknown heading convention {heading_convention!r}; choose "
                       f"one of {', '.join(HEADING_CONVENTIONS)}")
    if not max_heading_gap > 0.0:
        raise LogError(f"{name}: the largest heading gap must be > 0 s, got {max_heading_gap!r}")
    with _opened(name) as reader:
        pose_connections = _choose(reader, name, pose_topic, POSE_MESSAGE_TYPES, "pose",
                                   "--pose-topic")
        pose_type = pose_connections[0].msgtype
        chosen_pose = pose_connections[0].topic
        geodetic = pose_type == _NAVSATFIX
        if not geodetic:
            if heading_topic is not None:
                raise LogError(f"{name}: {chosen_pose} ({pose_type}) has its own orientation; "
                               "a heading topic applies to sensor_msgs/msg/NavSatFix poses")
            if heading_convention is not None:
                raise LogError(f"{name}: a heading convention applies to std_msgs heading "
                               f"topics, not to {pose_type} orientations")
        if geodetic and frame is None:
            raise LogError(f"{name}: topic {chosen_pose} gives latitude/longitude but no frame "
                           "was given to convert them into metres: the path has no geodetic "
                           "origin; give it (--origin LAT LON)")
        poses = _read_topic(reader, name, pose_connections, _pose_extractor(pose_type))
        heading_samples = None
        chosen_heading = None
        heading_type = ""
        if geodetic:
            heading_connections = _choose(reader, name, heading_topic, HEADING_MESSAGE_TYPES,
                                          "heading", "--heading-topic", exclude=chosen_pose)
            heading_type = heading_connections[0].msgtype
            chosen_heading = heading_connections[0].topic
            if heading_convention is not None and heading_type not in _SCALAR_HEADINGS:
                raise LogError(f"{name}: a heading convention applies to std_msgs heading "
                               f"topics, not to {chosen_heading} ({heading_type}, an "
                               "orientation in ENU)")
            heading_samples = _read_topic(reader, name, heading_connections,
                                          _heading_extractor(heading_type))
    use_header = _use_header(name, time_source, [poses] + (
        [heading_samples] if heading_samples is not None else []))
    skipped = dict(poses.skipped)
    if not poses.values:
        raise LogError(f"{name}: topic {chosen_pose}: no usable pose among "
                       f"{sum(poses.skipped.values())} messages (skipped: {poses.skipped})")
    stamps = _times(poses, use_header)
    values = np.array(poses.values, dtype=float)
    order = np.argsort(stamps, kind="stable")
    stamps, values = stamps[order], values[order]
    keep = np.concatenate(([True], np.diff(stamps) > 0))
    if not np.all(keep):
        skipped["duplicate_time"] = int(np.count_nonzero(~keep))
        stamps, values = stamps[keep], values[keep]
    start = int(stamps[0])
    seconds = (stamps - start) * 1e-9
    if geodetic:
        assert heading_samples is not None and frame is not None
        for reason, count in heading_samples.skipped.items():
            skipped[f"heading_{reason}"] = count
        heading_stamps = _times(heading_samples, use_header)
        raw = np.array([value[0] for value in heading_samples.values], dtype=float)
        heading_order = np.argsort(heading_stamps, kind="stable")
        heading_seconds = (heading_stamps[heading_order] - start) * 1e-9
        if heading_type in _SCALAR_HEADINGS:
            convention = heading_convention or "north-cw-deg"
            east_ccw = east_ccw_heading(raw[heading_order], convention)
            check_heading_unit(raw[heading_order], heading_seconds, convention,
                               f"{name}: {chosen_heading}")
        else:
            east_ccw = raw[heading_order]
        aligned = align_headings(seconds, heading_seconds, east_ccw, max_heading_gap)
        found = np.isfinite(aligned)
        if not np.all(found):
            skipped["no_heading"] = int(np.count_nonzero(~found))
        if np.count_nonzero(found) < 2:
            raise LogError(f"{name}: fewer than 2 fixes of {chosen_pose} have a heading of "
                           f"{chosen_heading} within {max_heading_gap:g} s "
                           f"({len(heading_samples.values)} heading samples)")
        lat, lon = values[found, 0], values[found, 1]
        x, y = frame.to_local(lat, lon)
        heading = frame_heading(frame, lat, lon, aligned[found])
        seconds = seconds[found]
        start = int(stamps[found][0])
        seconds = seconds - seconds[0]
    else:
        if values.shape[0] < 2:
            raise LogError(f"{name}: topic {chosen_pose}: a log needs at least 2 poses, "
                           f"found {values.shape[0]}")
        x, y = values[:, 0], values[:, 1]
        heading = values[:, 2]
    return PoseLog(time=seconds, x=np.atleast_1d(x), y=np.atleast_1d(y), heading=heading,
                   source=name, geodetic=geodetic, frame=frame if geodetic else None,
                   pose_topic=chosen_pose, heading_topic=chosen_heading, skipped=skipped,
                   start_time=start * 1e-9)


# ------------------------------------------------------------------------------ writing bags


def _header(typestore: Any, stamp_ns: int, frame_id: str) -> Any:
    time_type = typestore.types["builtin_interfaces/msg/Time"]
    header_type = typestore.types["std_msgs/msg/Header"]
    return header_type(stamp=time_type(sec=stamp_ns // 1_000_000_000,
                                       nanosec=stamp_ns % 1_000_000_000), frame_id=frame_id)


def _quaternion(typestore: Any, yaw: float) -> Any:
    return typestore.types["geometry_msgs/msg/Quaternion"](
        x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def write_pose_bag(
    directory: str | os.PathLike[str],
    log: PoseLog,
    *,
    frame: LocalFrame | None = None,
    storage: str = "mcap",
    start_time: float = 0.0,
    heading_delay: float = 0.0,
    no_fix: Sequence[int] = (),
    pose_topic: str | None = None,
    heading_topic: str = EXAMPLE_HEADING_TOPIC,
) -> None:
    """Write a pose log as a ROS 2 bag (the inverse of :func:`read_pose_bag`).

    Parameters
    ----------
    directory : str or os.PathLike
        The bag folder to create (it must not exist).
    log : PoseLog
        The poses, in ``frame``'s coordinates.
    frame : LocalFrame, optional
        With a frame: ``sensor_msgs/msg/NavSatFix`` fixes and ``sensor_msgs/msg/Imu``
        headings (ENU at each fix); without: ``nav_msgs/msg/Odometry``.
    storage : {"mcap", "sqlite3"}
        Storage plugin.
    start_time : float
        Stamp of the first pose [s since the epoch].
    heading_delay : float
        Imu headings are stamped this much after their fix [s] (a separate receiver output);
        each is the log's heading interpolated at its own time.
    no_fix : sequence of int
        Indices of fixes written with ``STATUS_NO_FIX`` (NavSatFix only).
    pose_topic : str, optional
        Topic of the poses (``/gnss/fix`` with a frame, ``/odom`` without).
    heading_topic : str
        Topic of the Imu headings.

    Raises
    ------
    ValueError
        For an unknown storage or an existing ``directory``.
    ImportError
        Without the ``ros`` extra.
    """
    if storage not in STORAGES:
        raise ValueError(f"storage must be one of {', '.join(STORAGES)}, got {storage!r}")
    target = pathlib.Path(directory)
    if target.exists():
        raise ValueError(f"{target}: exists already; give a new folder for the bag")
    _, writer_type, storage_plugin, typestore = _rosbags()
    plugin = storage_plugin.MCAP if storage == "mcap" else storage_plugin.SQLITE3
    types = typestore.types
    start_ns = round(start_time * 1e9)
    stamps = [start_ns + round(t * 1e9) for t in log.time.tolist()]
    missing = set(no_fix)
    with writer_type(target, version=8, storage_plugin=plugin) as writer:
        if frame is None:
            topic = pose_topic or "/odom"
            connection = writer.add_connection(topic, "nav_msgs/msg/Odometry",
                                               typestore=typestore)
            for stamp, x, y, heading in zip(stamps, log.x.tolist(), log.y.tolist(),
                                            log.heading.tolist()):
                pose = types["geometry_msgs/msg/Pose"](
                    position=types["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                    orientation=_quaternion(typestore, heading))
                twist = types["geometry_msgs/msg/Twist"](
                    linear=types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                    angular=types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0))
                message = types["nav_msgs/msg/Odometry"](
                    header=_header(typestore, stamp, "map"), child_frame_id="base_link",
                    pose=types["geometry_msgs/msg/PoseWithCovariance"](
                        pose=pose, covariance=np.zeros(36)),
                    twist=types["geometry_msgs/msg/TwistWithCovariance"](
                        twist=twist, covariance=np.zeros(36)))
                writer.write(connection, stamp,
                             typestore.serialize_cdr(message, message.__msgtype__))
            return
        fixes = writer.add_connection(pose_topic or EXAMPLE_POSE_TOPIC, _NAVSATFIX,
                                      typestore=typestore)
        headings = writer.add_connection(heading_topic, "sensor_msgs/msg/Imu",
                                         typestore=typestore)
        latitude, longitude = frame.to_geodetic(log.x, log.y)
        latitude = np.atleast_1d(latitude)
        longitude = np.atleast_1d(longitude)
        unwrapped = np.unwrap(log.heading)
        delayed = np.interp(log.time + heading_delay, log.time, unwrapped)
        delay_ns = round(heading_delay * 1e9)
        for index, stamp in enumerate(stamps):
            status = types["sensor_msgs/msg/NavSatStatus"](
                status=_NO_FIX if index in missing else 0, service=1)
            fix = types[_NAVSATFIX](
                header=_header(typestore, stamp, "gnss"), status=status,
                latitude=float(latitude[index]), longitude=float(longitude[index]),
                altitude=frame.altitude, position_covariance=np.zeros(9),
                position_covariance_type=0)
            writer.write(fixes, stamp, typestore.serialize_cdr(fix, _NAVSATFIX))
            # The frame's heading, turned into the ENU heading at the fix (the inverse of
            # LocalFrame.heading_from_north: north there is at angle north_in_frame).
            north_in_frame = frame.heading_from_north(float(latitude[index]),
                                                      float(longitude[index]), 0.0)
            yaw = float(delayed[index]) - north_in_frame + 0.5 * math.pi
            vector = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            imu = types["sensor_msgs/msg/Imu"](
                header=_header(typestore, stamp + delay_ns, "gnss"),
                orientation=_quaternion(typestore, yaw), orientation_covariance=np.zeros(9),
                angular_velocity=vector, angular_velocity_covariance=np.zeros(9),
                linear_acceleration=vector, linear_acceleration_covariance=np.zeros(9))
            writer.write(headings, stamp + delay_ns,
                         typestore.serialize_cdr(imu, "sensor_msgs/msg/Imu"))
