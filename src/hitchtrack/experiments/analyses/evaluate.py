"""The implement error of a recorded run, from its logged poses.

A :class:`PoseLog` holds the poses of one point of the robot (the rear-axle centre, a GNSS
antenna, ``base_link``…) in the path's planar frame; :mod:`hitchtrack.io.logs` reads them from
CSV files and ROS 2 bags. :func:`evaluate_log` moves each pose to the rear-axle centre O and
then to the implement point I (both with :func:`hitchtrack.models.frames.body_point`),
projects I on the path with a warm start (:meth:`hitchtrack.paths.Path.project`) and
summarises the signed distances with the statistics of ``hitchtrack compare``
(:func:`hitchtrack.experiments.analyses.metrics.summarize_errors`).

The error is that of the logged poses: a noisy or biased pose gives a noisy or biased implement
error, and the implement is taken to sit exactly at its nominal offset (no play in the hitch).
``docs/evaluate.md`` describes the whole procedure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from hitchtrack._validation import require_range
from hitchtrack.experiments.analyses.metrics import (
    TRANSITION_WINDOW,
    ErrorSummary,
    RunRecord,
    summarize_errors,
    transition_labels,
)
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import PoseLog
from hitchtrack.models.frames import body_point
from hitchtrack.params import ImplementPoint
from hitchtrack.paths import Path
from hitchtrack.simulation import MATCH_WINDOW

__all__ = [
    "END_TOLERANCE",
    "LOG_CONTROLLER",
    "LOG_STATUSES",
    "MAX_PATH_DISTANCE",
    "PosePoint",
    "RunEvaluation",
    "check_log_units",
    "check_on_path",
    "evaluate_log",
    "evaluation_frame",
    "project_track",
    "read_log_on_path",
]

#: The ``controller`` field of a recorded run's row (the log does not say which law drove).
LOG_CONTROLLER = "recorded"

#: Status of an evaluated log: the implement reached the end of the path (within
#: :data:`END_TOLERANCE`), or the log stops (or the robot turns away) before it.
LOG_STATUSES = ("completed", "partial")

#: A log whose implement came this close to the end of the path has completed it: the last
#: pose of a 10 Hz log at up to 5 m/s is at most this far from the end [m].
END_TOLERANCE = 0.5

#: The implement of a log that never comes closer than this to the path was not following it
#: [m]: the log and the path are in different frames (or the wrong path was given).
MAX_PATH_DISTANCE = 20.0
#: A run longer than this is not one run in seconds [s] (2 days): the times are in ms, µs or
#: ns.
MAX_LOG_DURATION = 2 * 86_400.0
#: A median time between poses longer than this is not a pose log in seconds [s].
MAX_POSE_INTERVAL = 60.0


def check_log_units(log: PoseLog) -> None:
    """Refuse a log whose times look like the wrong unit.

    (Headings are checked by the readers, on the values as logged:
    :func:`hitchtrack.io.logs.check_heading_unit`.)

    Parameters
    ----------
    log : PoseLog
        The log.

    Raises
    ------
    ValueError
        If the log spans more than :data:`MAX_LOG_DURATION` or its median time step exceeds
        :data:`MAX_POSE_INTERVAL` (times in ms, µs or ns: the message gives the unit that
        makes the run plausible).
    """
    duration = log.duration
    step = float(np.median(np.diff(log.time)))
    if duration > MAX_LOG_DURATION or step > MAX_POSE_INTERVAL:
        guesses = [(unit, factor) for unit, factor in (("ms", 1e3), ("µs", 1e6), ("ns", 1e9))
                   if duration / factor <= MAX_LOG_DURATION and step / factor <= 10.0]
        unit = (f"; in {guesses[0][0]} it would be a {duration / guesses[0][1]:.4g} s run, "
                f"a pose every {step / guesses[0][1]:.3g} s" if guesses else "")
        raise ValueError(
            f"{log.source}: the times span {duration:.4g} s with a pose every {step:.4g} s "
            f"(median): not seconds{unit}. Give the times in seconds (divide the t column "
            "by 1e3 for ms, 1e9 for ns)")


def check_on_path(log: PoseLog, s: np.ndarray, d: np.ndarray, path: Path,
                  path_name: str) -> None:
    """Refuse a log whose implement never follows the path (another frame, another path).

    Parameters
    ----------
    log : PoseLog
        The log (for its name and pose count).
    s, d : ndarray
        Abscissa [m] and signed distance [m] of the implement at each pose.
    path : Path
        The path.
    path_name : str
        Its name, for the message.

    Raises
    ------
    ValueError
        If the implement is never within :data:`MAX_PATH_DISTANCE` of the path while along
        it (0 ≤ s ≤ length); the message gives the distance and hints at the frames.
    """
    along = (s >= 0.0) & (s <= path.length)
    near = along & (np.abs(d) <= MAX_PATH_DISTANCE)
    if near.any():
        return
    distance = np.hypot(np.minimum(s, 0.0) + np.maximum(s - path.length, 0.0), d)
    hint = ("the log and the path are not in one frame: for a lat/lon log give the path's "
            "origin (--origin LAT LON, or a path file with latitudes and longitudes); a "
            "metric log must be in the path's x, y")
    if log.geodetic and log.frame is not None:
        hint += (f" (the log was converted with the frame at lat {log.frame.latitude:g}, "
                 f"lon {log.frame.longitude:g})")
    raise ValueError(
        f"{log.source}: 0 of {log.samples} poses on the path {path_name!r}: the implement "
        f"never comes closer than {float(np.min(distance)):.4g} m to it (median "
        f"{float(np.median(distance)):.4g} m; at most {MAX_PATH_DISTANCE:g} m expected); "
        f"{hint}")


#: Logs longer than this show a progress bar while they are projected (when asked) [samples].
_PROGRESS_SAMPLES = 20_000


@dataclass(frozen=True)
class PosePoint:
    """The point of the robot whose poses a log records, in the robot frame.

    GNSS receivers log their antenna, ROS odometry logs ``base_link``; hitchtrack's robot frame
    has its origin at the rear-axle centre O (``docs/conventions.md``).

    Parameters
    ----------
    forward : float
        Offset of the logged point ahead of O [m] (negative behind it).
    left : float
        Offset of the logged point to the left of O [m].

    Examples
    --------
    >>> PosePoint()                       # the rear-axle centre itself
    PosePoint(forward=0.0, left=0.0)
    """

    forward: float = 0.0
    left: float = 0.0

    def __post_init__(self) -> None:
        require_range("PosePoint", "forward", self.forward, low=-50.0, high=50.0, unit="m")
        require_range("PosePoint", "left", self.left, low=-50.0, high=50.0, unit="m")


def project_track(path: Path, x: np.ndarray, y: np.ndarray, *, window: float = MATCH_WINDOW,
                  progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Frenet coordinates of a sequence of points, each match warm-started from the last one.

    The first point is matched by a global search; each next one within ``window`` of the
    previous match, so that a path passing close to itself (a U-turn, neighbouring rows) never
    snaps to the wrong branch. After a gap in the log, where the point moved farther than
    ``window`` since the previous one, the search is global again (the closest branch).

    Parameters
    ----------
    path : Path
        Reference path.
    x, y : ndarray, shape (N,)
        Points in the path's frame [m].
    window : float
        Half-width of the search interval around the previous match [m], > 0 (default: the
        simulator's :data:`~hitchtrack.simulation.MATCH_WINDOW`).
    progress : bool
        Show a progress bar on long sequences.

    Returns
    -------
    s, d : ndarray, shape (N,)
        Abscissa [m] and signed lateral offset [m], + left, of each point.
    """
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    count = xs.size
    s = np.empty(count)
    d = np.empty(count)
    moved = np.hypot(np.diff(xs, prepend=xs[:1]), np.diff(ys, prepend=ys[:1]))
    hint: float | None = None
    indices = tqdm(range(count), desc="project", unit="pose", leave=False,
                   disable=not progress or count < _PROGRESS_SAMPLES)
    for index in indices:
        if hint is None or moved[index] > window:
            matched = path.project((xs[index], ys[index]))
        else:
            matched = path.project((xs[index], ys[index]), s_hint=hint, window=window)
        hint = matched.s
        s[index] = matched.s
        d[index] = matched.d
    return s, d


@dataclass(frozen=True)
class RunEvaluation:
    """The implement error along a recorded run, and its statistics.

    Attributes
    ----------
    path : Path
        The reference path.
    path_name : str
        Its name (as given on the command line), for results.
    log : PoseLog
        The poses evaluated.
    implement : ImplementPoint
        The implement point I.
    pose_point : PosePoint
        Which point of the robot the log's poses are.
    rear_x, rear_y : ndarray
        Position of the rear-axle centre O at each pose [m].
    implement_x, implement_y : ndarray
        Position of I at each pose [m].
    implement_s : ndarray
        Abscissa of I's closest path point [m].
    implement_error : ndarray
        Signed distance from I to the path [m], + left.
    record : RunRecord
        The statistics as a row of ``hitchtrack compare`` (controller ``"recorded"``).
    """

    path: Path
    path_name: str
    log: PoseLog
    implement: ImplementPoint
    pose_point: PosePoint
    rear_x: np.ndarray
    rear_y: np.ndarray
    implement_x: np.ndarray
    implement_y: np.ndarray
    implement_s: np.ndarray
    implement_error: np.ndarray
    record: RunRecord

    @property
    def summary(self) -> ErrorSummary:
        """Statistics of |implement error| over the samples on the path [m]."""
        return self.record.summary

    @property
    def records(self) -> tuple[RunRecord, ...]:
        """The one record, so the comparison table formats an evaluation too."""
        return (self.record,)

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` document (schema in ``docs/evaluate.md``; metres, seconds)."""
        log = self.log
        return {
            "log": log.source,
            "pose_topic": log.pose_topic,
            "heading_topic": log.heading_topic,
            "frame": log.frame.to_json() if log.frame is not None else None,
            "pose_point": {"forward": self.pose_point.forward, "left": self.pose_point.left},
            "samples": log.samples,
            "duration": log.duration,
            "skipped": dict(log.skipped),
            "path": {"name": self.path_name, "length": self.path.length},
            "transitions": [{"s": where, "label": label} for where, label
                            in zip(self.path.transitions, transition_labels(self.path))],
            "runs": [self.record.to_json_row()],
        }


def evaluate_log(
    log: PoseLog,
    path: Path,
    implement: ImplementPoint,
    *,
    pose_point: PosePoint | None = None,
    path_name: str = "path",
    window: float = TRANSITION_WINDOW,
    progress: bool = False,
) -> RunEvaluation:
    """The implement error of a recorded run and the statistics of ``hitchtrack compare``.

    Parameters
    ----------
    log : PoseLog
        The recorded poses, in the path's frame.
    path : Path
        The reference path the run followed.
    implement : ImplementPoint
        The implement point I in the robot frame.
    pose_point : PosePoint, optional
        Which point of the robot the poses are (the rear-axle centre by default).
    path_name : str
        Name of the path, for results.
    window : float
        Half-width of the transition windows of the t.p. max [m].
    progress : bool
        Show a progress bar while a long log is projected.

    Returns
    -------
    RunEvaluation
        Traces and statistics. Only the samples whose implement abscissa lies on the path
        (0 ≤ s ≤ length) enter the statistics; the status is ``"completed"`` when the
        implement came within :data:`END_TOLERANCE` of the end of the path, ``"partial"``
        otherwise.

    Raises
    ------
    ValueError
        For times in the wrong unit (:func:`check_log_units`) and for a log whose implement
        never follows the path (:func:`check_on_path`).

    Examples
    --------
    A robot driving 0.1 m left of a straight path: its rear implement is 0.1 m left of it.

    >>> import numpy as np
    >>> from hitchtrack.paths import Straight
    >>> path = Path.from_segments([Straight(20.0)])
    >>> t = np.linspace(0.0, 24.0, 241)
    >>> log = PoseLog(t, t - 2.0, np.full_like(t, 0.1), np.zeros_like(t))
    >>> run = evaluate_log(log, path, ImplementPoint(-2.0, 0.0))
    >>> round(run.summary.median, 6), run.record.status
    (0.1, 'completed')
    """
    check_log_units(log)
    point = pose_point if pose_point is not None else PosePoint()
    cos_heading = np.cos(log.heading)
    sin_heading = np.sin(log.heading)
    rear_x, rear_y = body_point(log.x, log.y, cos_heading, sin_heading, -point.forward,
                                -point.left)
    implement_x, implement_y = body_point(rear_x, rear_y, cos_heading, sin_heading,
                                          implement.forward, implement.left)
    s, d = project_track(path, implement_x, implement_y, progress=progress)
    check_on_path(log, s, d, path, path_name)
    summary = summarize_errors(s, d, path, window=window)
    # Progress along the path per second: unlike the length of the logged track, it does not
    # grow with the pose noise.
    speed = float(s[-1] - s[0]) / log.duration
    record = RunRecord(
        controller=LOG_CONTROLLER,
        mount=implement.name or f"({implement.forward:g},{implement.left:g})",
        implement_forward=implement.forward,
        implement_left=implement.left,
        speed=speed,
        summary=summary,
        status="completed" if float(np.max(s)) >= path.length - END_TOLERANCE else "partial",
        extra={
            "samples": summary.samples,
            "segment_median": dict(summary.segment_median),
            "segment_max": dict(summary.segment_max),
            "implement_reached": _clip_reached(float(np.max(s)), path.length),
        },
    )
    return RunEvaluation(path=path, path_name=path_name, log=log, implement=implement,
                         pose_point=point, rear_x=np.asarray(rear_x),
                         rear_y=np.asarray(rear_y), implement_x=np.asarray(implement_x),
                         implement_y=np.asarray(implement_y), implement_s=s,
                         implement_error=d, record=record)


def evaluation_frame(path_frame: LocalFrame | None, origin: tuple[float, float] | None, *,
                     path_label: str = "the path") -> LocalFrame | None:
    """The geodetic frame a log is read in: the path's own, else the given origin.

    Parameters
    ----------
    path_frame : LocalFrame or None
        The path's frame (``path.frame``; ``None`` for a path in metres without one).
    origin : (float, float) or None
        Latitude and longitude [deg] of the path's x, y origin (``--origin``).
    path_label : str
        The path, for messages.

    Raises
    ------
    ValueError
        If both are given and differ.
    """
    if origin is None:
        return path_frame
    given = LocalFrame(*origin)
    if path_frame is not None and (path_frame.latitude, path_frame.longitude) != (
            given.latitude, given.longitude):
        raise ValueError(f"--origin {given.latitude:g} {given.longitude:g} differs from the "
                         f"geodetic origin of the path {path_label} ({path_frame.latitude:g} "
                         f"{path_frame.longitude:g}); drop --origin")
    return path_frame or given


def read_log_on_path(source: str, path: Path, *, origin: tuple[float, float] | None = None,
                     path_label: str = "the path", **reader: Any) -> PoseLog:
    """Read the pose log ``source`` in the frame of ``path`` (what ``hitchtrack evaluate`` reads).

    The frame is :func:`evaluation_frame` (the path's, else ``origin``); ``reader`` goes to
    :func:`hitchtrack.io.pose_files.read_pose_log` (``heading_convention``, ``pose_topic``, …).

    Raises
    ------
    ValueError
        If ``origin`` differs from the path's frame, or is given for a log in metres (it
        applies to latitude/longitude logs only), or as ``read_pose_log``.
    """
    from hitchtrack.io.pose_files import read_pose_log

    frame = evaluation_frame(path.frame, origin, path_label=path_label)
    log = read_pose_log(source, frame=frame, **reader)
    if origin is not None and not log.geodetic:
        raise ValueError(f"--origin applies to latitude/longitude logs; {source} gives x, y in "
                         "metres")
    return log


def _clip_reached(s: float, length: float) -> float:
    """The farthest implement abscissa, within [0, length] [m]."""
    return float(min(max(s, 0.0), length)) if math.isfinite(s) else 0.0
