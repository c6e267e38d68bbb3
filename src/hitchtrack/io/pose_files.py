"""Any pose log, by its name: a CSV file (:mod:`hitchtrack.io.logs`) or a ROS 2 bag.

:func:`read_pose_log` picks the reader: :func:`hitchtrack.io.rosbag.read_pose_bag` for a bag
(with the ``ros`` extra), :func:`hitchtrack.io.logs.read_pose_csv` otherwise.
"""

from __future__ import annotations

import os

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import MAX_HEADING_GAP, LogError, PoseLog, read_pose_csv

__all__ = ["is_bag", "read_pose_log"]


def is_bag(source: str | os.PathLike[str]) -> bool:
    """Whether ``source`` is a ROS 2 bag: a folder, or a ``.mcap``/``.db3`` file."""
    name = os.fspath(source)
    return os.path.isdir(name) or name.lower().endswith((".mcap", ".db3"))


def read_pose_log(
    source: str | os.PathLike[str],
    *,
    frame: LocalFrame | None = None,
    heading_convention: str | None = None,
    pose_topic: str | None = None,
    heading_topic: str | None = None,
    max_heading_gap: float = MAX_HEADING_GAP,
    time_source: str = "auto",
) -> PoseLog:
    """Read a pose log: a CSV file or a ROS 2 bag (sqlite3 or mcap).

    Parameters
    ----------
    source : str or os.PathLike
        A CSV file, or a ROS 2 bag: its folder (with ``metadata.yaml``) or a storage file in
        it (``.mcap``, ``.db3``).
    frame : LocalFrame, optional
        The frame latitude/longitude fixes are converted into (the path's); required for
        geodetic logs (CSV with lat/lon, ``NavSatFix`` topics), unused by metric ones.
    heading_convention : str, optional
        Convention of scalar headings (CSV columns, ``std_msgs`` topics), one of
        :data:`~hitchtrack.io.logs.HEADING_CONVENTIONS`; by default radians CCW from east with
        x, y positions and degrees clockwise from north with latitude/longitude.
    pose_topic, heading_topic, max_heading_gap, time_source
        For a bag only, as :func:`~hitchtrack.io.rosbag.read_pose_bag`: the topics of the poses
        and of the headings (found when only one topic fits), the largest time between a fix
        and its heading [s], and which time stamps to use (``"auto"``, ``"header"``, ``"bag"``).

    Returns
    -------
    PoseLog
        The poses in the frame's (or the log's metric) coordinates.

    Raises
    ------
    LogError
        For a missing or unreadable log (the message names the file and line, or the topic).
    ImportError
        For a bag when the ``ros`` extra (rosbags) is not installed.
    """
    name = os.fspath(source)
    if is_bag(name):
        from hitchtrack.io.rosbag import read_pose_bag

        return read_pose_bag(name, frame=frame, heading_convention=heading_convention,
                             pose_topic=pose_topic, heading_topic=heading_topic,
                             max_heading_gap=max_heading_gap, time_source=time_source)
    if name.lower().endswith(".bag"):
        raise LogError(f"{name}: a ROS 1 bag; hitchtrack reads ROS 2 bags (convert it with "
                       "rosbags-convert, which comes with rosbags)")
    if not os.path.exists(name):
        raise LogError(f"{name}: no such log (a CSV file or a ROS 2 bag folder)")
    for option, value in (("pose_topic", pose_topic), ("heading_topic", heading_topic)):
        if value is not None:
            raise LogError(f"{name}: {option} applies to ROS 2 bags, not to a CSV log")
    return read_pose_csv(name, frame=frame, heading_convention=heading_convention)
