"""An example ROS 2 bag of a simulated run, to try ``hitchtrack evaluate`` without a robot.

:func:`write_example_bag` simulates a run (:func:`hitchtrack.experiments.studies.compare.run_case`)
and writes its noisy rear-axle poses with :func:`hitchtrack.io.rosbag.write_pose_bag` (the
``ros`` extra).
"""

from __future__ import annotations

import math
import os
import pathlib
from dataclasses import dataclass

import numpy as np

from hitchtrack.experiments.studies.compare import run_case
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import PoseLog
from hitchtrack.io.rosbag import (
    EXAMPLE_HEADING_TOPIC,
    EXAMPLE_POSE_TOPIC,
    STORAGES,
    _rosbags,
    write_pose_bag,
)
from hitchtrack.params import mount
from hitchtrack.paths import validation_path

__all__ = [
    "EXAMPLE_ORIGIN",
    "ExampleBag",
    "write_example_bag",
]

#: Geodetic origin of the validation path in the example bag [deg] (a field near
#: Clermont-Ferrand, France).
EXAMPLE_ORIGIN = (45.7597, 3.1104)


@dataclass(frozen=True)
class ExampleBag:
    """What :func:`write_example_bag` wrote.

    Attributes
    ----------
    directory : str
        The bag folder.
    storage : str
        Its storage plugin.
    origin : tuple of float
        Latitude and longitude of the validation path's origin [deg] (give it as ``--origin``).
    pose_topic, heading_topic : str
        The topics.
    fixes : int
        Fixes written, of which ``no_fix`` have no fix.
    no_fix : int
        Fixes written with ``STATUS_NO_FIX``.
    mount : str
        The mount of the simulated implement.
    """

    directory: str
    storage: str
    origin: tuple[float, float]
    pose_topic: str
    heading_topic: str
    fixes: int
    no_fix: int
    mount: str


def write_example_bag(directory: str | os.PathLike[str], *, storage: str = "mcap",
                      seed: int = 0) -> ExampleBag:
    """Write a ROS 2 bag of a simulated run, to try ``hitchtrack evaluate`` without a robot.

    The predictive law drives the RR mount (I_s = −2 m, I_y = −0.5 m) along the validation
    path at 1 m/s (``hitchtrack simulate --controller predictive --mount RR``). The rear-axle
    pose, sampled at 10 Hz with RTK-like noise (2 cm, 0.2°), becomes NavSatFix fixes on
    ``/gnss/fix`` around :data:`EXAMPLE_ORIGIN` and Imu headings on ``/gnss/heading`` stamped
    20 ms after each fix; five fixes have no fix.

    Parameters
    ----------
    directory : str or os.PathLike
        The bag folder to create (it must not exist).
    storage : {"mcap", "sqlite3"}
        Storage plugin.
    seed : int
        Seed of the noise.

    Returns
    -------
    ExampleBag
        What was written.
    """
    target = pathlib.Path(directory)
    if target.exists():
        raise ValueError(f"{target}: exists already; give a new folder for the bag")
    if storage not in STORAGES:
        raise ValueError(f"storage must be one of {', '.join(STORAGES)}, got {storage!r}")
    _rosbags()
    _, result = run_case(validation_path(), "predictive", mount("RR"))
    trace = result.trace
    every = max(1, round(0.1 / float(trace.time[1] - trace.time[0])))
    # 10 Hz, and the last pose (where the implement reached the end of the path).
    chosen = np.unique(np.append(np.arange(0, trace.time.size, every), trace.time.size - 1))
    rng = np.random.default_rng(seed)
    count = chosen.size
    log = PoseLog(
        time=trace.time[chosen],
        x=trace.rear_x[chosen] + rng.normal(0.0, 0.02, count),
        y=trace.rear_y[chosen] + rng.normal(0.0, 0.02, count),
        heading=trace.heading[chosen] + rng.normal(0.0, math.radians(0.2), count),
        source="example")
    lost = tuple(int(index) for index in np.linspace(count * 0.3, count * 0.6, 5))
    frame = LocalFrame(*EXAMPLE_ORIGIN)
    write_pose_bag(target, log, frame=frame, storage=storage, start_time=1_718_182_800.0,
                   heading_delay=0.02, no_fix=lost)
    return ExampleBag(directory=os.fspath(target), storage=storage, origin=EXAMPLE_ORIGIN,
                      pose_topic=EXAMPLE_POSE_TOPIC, heading_topic=EXAMPLE_HEADING_TOPIC,
                      fixes=count, no_fix=len(lost), mount="RR")
