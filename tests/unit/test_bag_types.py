"""ROS 2 bags are decoded with the fixed type store; a bag whose stored types differ is refused."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from hitchtrack.io.logs import LogError
from hitchtrack.io.pose_files import read_pose_log
from hitchtrack.io.rosbag import TYPE_STORE

STORE = get_typestore(getattr(Stores, TYPE_STORE))
ODOMETRY = "nav_msgs/msg/Odometry"
T = STORE.types


def _odometry(stamp: int, x: float) -> object:
    time = T["builtin_interfaces/msg/Time"](sec=stamp // 10**9, nanosec=stamp % 10**9)
    header = T["std_msgs/msg/Header"](stamp=time, frame_id="map")
    point = T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0)
    orientation = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    pose = T["geometry_msgs/msg/PoseWithCovariance"](
        pose=T["geometry_msgs/msg/Pose"](position=point, orientation=orientation),
        covariance=np.zeros(36))
    vector = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    twist = T["geometry_msgs/msg/TwistWithCovariance"](
        twist=T["geometry_msgs/msg/Twist"](linear=vector, angular=vector),
        covariance=np.zeros(36))
    return T[ODOMETRY](header=header, child_frame_id="base_link", pose=pose, twist=twist)


def _bag(folder, storage: StoragePlugin, **connection) -> str:
    with Writer(folder, version=8, storage_plugin=storage) as writer:
        odom = writer.add_connection("/odom", ODOMETRY, **connection)
        for index in range(20):
            stamp = 1_700_000_000 * 10**9 + index * 10**8
            writer.write(odom, stamp, STORE.serialize_cdr(_odometry(stamp, 0.1 * index),
                                                         ODOMETRY))
    return str(folder)


STANDARD, HASH = STORE.generate_msgdef(ODOMETRY, ros_version=2)[0], STORE.hash_rihs01(ODOMETRY)
#: The stored definition of a crafted bag: one more field in Odometry, or a Point of floats.
EXTRA_FIELD = STANDARD.replace("string child_frame_id\n", "string child_frame_id\nint32 extra\n",
                               1)
FLOAT_POINT = STANDARD.replace("MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z",
                               "MSG: geometry_msgs/Point\nfloat32 x\nfloat32 y\nfloat32 z", 1)


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_a_bag_of_standard_types_is_read_without_building_types(tmp_path, storage,
                                                                monkeypatch) -> None:
    bag = _bag(tmp_path / "run", storage, typestore=STORE)

    def no_types(*_: object, **__: object) -> None:
        raise AssertionError("a type was built from the bag's definitions")

    monkeypatch.setattr(Typestore, "register", no_types)
    log = read_pose_log(bag)
    np.testing.assert_allclose(log.x, 0.1 * np.arange(20), atol=0.0)


# The crafted definitions keep the standard type hash: the definition itself is compared.
@pytest.mark.parametrize(("definition", "digest", "message"), [
    (EXTRA_FIELD, HASH, r"the bag defines nav_msgs/msg/Odometry differently from the "
                      rf"{TYPE_STORE} type store"),
    (FLOAT_POINT, HASH, r"the bag defines geometry_msgs/msg/Point differently"),
    (STANDARD, "RIHS01_" + "0" * 64, r"the bag's type hash RIHS01_0+ differs"),
    ("this is not\na message definition!", HASH, r"the bag defines nav_msgs/msg/Odometry "
                                                  r"differently"),
])
def test_a_bag_whose_stored_definition_differs_is_refused(tmp_path, monkeypatch, definition,
                                                          digest, message) -> None:
    bag = _bag(tmp_path / "crafted", StoragePlugin.MCAP, msgdef=definition, rihs01=digest)

    def no_types(*_: object, **__: object) -> None:
        raise AssertionError("a type was built from the bag's definitions")

    monkeypatch.setattr(Typestore, "register", no_types)
    with pytest.raises(LogError, match=rf"topic /odom \({ODOMETRY}\): {message}"):
        read_pose_log(bag)
