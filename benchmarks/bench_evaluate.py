"""Speed of ``hitchtrack evaluate``: ``python benchmarks/bench_evaluate.py``.

A 30-minute run logged at 10 Hz (18 000 poses) along a 1.8 km path of rows and U-turns.
Targets (printed OK / SLOW):

* reading it from a metric CSV under 1 s, from a lat/lon CSV or a NavSatFix + Imu bag under 5 s;
* evaluating it (transform, warm-started projection, statistics) under 2 s.
"""

from __future__ import annotations

import math
import os
import tempfile
import time

import numpy as np

from hitchtrack.experiments.analyses.evaluate import evaluate_log
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import PoseLog, write_pose_csv
from hitchtrack.io.pose_files import read_pose_log
from hitchtrack.io.rosbag import write_pose_bag
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight

POSES = 18_000
READ_METRIC_TARGET_S = 1.0
READ_GEODETIC_TARGET_S = 5.0
EVALUATE_TARGET_S = 2.0
FRAME = LocalFrame(45.7597, 3.1104)


def field_path() -> Path:
    """Twelve 140 m rows joined by U-turns of radius 3 m (about 1.8 km)."""
    segments: list = []
    for row in range(12):
        segments.append(Straight(140.0))
        if row < 11:
            segments.append(Arc(radius=3.0 if row % 2 == 0 else -3.0, angle=math.pi))
    return Path.from_segments(segments)


def field_log(path: Path) -> PoseLog:
    """Rear-axle poses 5 cm beside the path, with 2 cm noise, every 0.1 s at 1 m/s."""
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, path.length, POSES)
    point = path.position(s, 0.05)
    return PoseLog(np.arange(POSES) * 0.1, point[:, 0] + rng.normal(0.0, 0.02, POSES),
                   point[:, 1] + rng.normal(0.0, 0.02, POSES),
                   np.asarray(path.heading_at(s)))


def timed(function):
    started = time.perf_counter()
    value = function()
    return value, time.perf_counter() - started


def main() -> None:
    path = field_path()
    log = field_log(path)
    with tempfile.TemporaryDirectory() as folder:
        metric = os.path.join(folder, "metric.csv")
        geodetic = os.path.join(folder, "geodetic.csv")
        bag = os.path.join(folder, "bag")
        write_pose_csv(log, metric)
        write_pose_csv(log, geodetic, frame=FRAME)
        write_pose_bag(bag, log, frame=FRAME)
        rows = []
        _, seconds = timed(lambda: read_pose_log(metric))
        rows.append(("read metric CSV", seconds, READ_METRIC_TARGET_S))
        _, seconds = timed(lambda: read_pose_log(geodetic, frame=FRAME))
        rows.append(("read lat/lon CSV", seconds, READ_GEODETIC_TARGET_S))
        _, seconds = timed(lambda: read_pose_log(bag, frame=FRAME))
        rows.append(("read NavSatFix + Imu bag (mcap)", seconds, READ_GEODETIC_TARGET_S))
    run, seconds = timed(lambda: evaluate_log(log, path, mount("RR")))
    rows.append(("evaluate_log", seconds, EVALUATE_TARGET_S))
    # The rear axle runs 5 cm left of the path, so the RR implement (I_y = -0.5 m) 45 cm right.
    print(f"hitchtrack evaluate: {POSES} poses on a {path.length:.0f} m path "
          f"(RR median {run.summary.median:.3f} m, 0.450 m by construction)")
    for label, value, target in rows:
        verdict = "OK" if value <= target else "SLOW"
        print(f"  {label:<34} {value:6.2f} s  (target {target:g} s)  {verdict}")


if __name__ == "__main__":
    main()
