"""Recorded robot poses: the :class:`PoseLog` type, and reading and writing CSV pose logs.

:func:`hitchtrack.io.pose_files.read_pose_log` reads a CSV file (this module) or a ROS 2 bag
(:mod:`hitchtrack.io.rosbag`, with the ``ros`` extra) and returns the poses in the path's
planar frame [m, rad]. Latitude/longitude fixes are converted into a
:class:`~hitchtrack.geodesy.LocalFrame` (the path's frame, or the one given with
``--origin``).

CSV format
----------
* Plain UTF-8 text, comma separated, one pose per line, in time order; blank lines and lines
  starting with ``#`` are skipped.
* The first other line is the header. It names a time column ``t`` (or ``time``) [s], a
  ``heading`` column, and either ``x`` and ``y`` [m] (a *metric* log, in the path's
  coordinates) or ``lat`` and ``lon`` (or ``latitude`` and ``longitude``) [deg, WGS84] (a
  *geodetic* log). Extra columns are ignored; case and surrounding whitespace are ignored.
* Headings: radians counter-clockwise from east (``east-ccw-rad``) in a metric log, degrees
  clockwise from north (``north-cw-deg``, as GNSS receivers give them) in a geodetic one; any
  of :data:`HEADING_CONVENTIONS` can be chosen instead.
* Times must increase strictly.

Errors are :class:`LogError` (a ``ValueError``) naming the file and line, or the bag and topic.
"""

from __future__ import annotations

import csv
import io
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import IO

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io._files import decode_utf8, write_text

__all__ = [
    "HEADING_CONVENTIONS",
    "MAX_HEADING_GAP",
    "LogError",
    "LogUnitWarning",
    "PoseLog",
    "align_headings",
    "check_heading_unit",
    "east_ccw_heading",
    "frame_heading",
    "read_pose_csv",
    "write_pose_csv",
]

#: How a log's headings are written: the axis they start from, the turning sense and the unit.
#: ``east-ccw-*`` is hitchtrack's (and ROS REP 103's) heading, ``north-cw-*`` a compass or GNSS
#: heading.
HEADING_CONVENTIONS = ("east-ccw-rad", "east-ccw-deg", "north-cw-deg", "north-cw-rad")

#: Default largest time between a position and the heading it is given [s].
MAX_HEADING_GAP = 0.5

_TIME = ("t", "time")
_METRIC = (("x",), ("y",))
_GEODETIC = (("lat", "latitude"), ("lon", "longitude"))


@dataclass(frozen=True)
class PoseLog:
    """Poses of one point of a robot over a run, in the path's planar frame.

    Parameters
    ----------
    time : ndarray, shape (N,)
        Time since the first pose [s], strictly increasing.
    x, y : ndarray, shape (N,)
        Position of the logged point [m] (x east, y north).
    heading : ndarray, shape (N,)
        Heading of the robot [rad], counter-clockwise from the x axis.
    source : str
        Where the poses come from (file or bag name), for messages and results.
    geodetic : bool
        Whether the log held latitude/longitude fixes, converted with ``frame``.
    frame : LocalFrame or None
        The local frame the fixes were converted into (``None`` for a metric log).
    pose_topic, heading_topic : str or None
        The bag topics of the positions and of the headings (``None`` for a CSV log, or when
        the headings come with the positions).
    skipped : mapping of str to int
        Messages or rows left out, by reason (``"no_fix"``, ``"no_heading"``, …).
    start_time : float
        Absolute time of the first pose [s] (the log's own clock, e.g. seconds since the Unix
        epoch in a ROS bag; 0 when the log gives relative times).

    Raises
    ------
    ValueError
        If the arrays are not one-dimensional of one length ≥ 2, hold NaN or infinity, or the
        times do not increase strictly (the message gives the first bad sample).
    """

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    source: str = "<log>"
    geodetic: bool = False
    frame: LocalFrame | None = None
    pose_topic: str | None = None
    heading_topic: str | None = None
    skipped: Mapping[str, int] = field(default_factory=dict)
    start_time: float = 0.0

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("time", "x", "y", "heading"):
            array = np.asarray(getattr(self, name), dtype=float)
            if array.ndim != 1:
                raise ValueError(f"{self.source}: PoseLog.{name} must be one-dimensional, got "
                                 f"shape {array.shape}")
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise ValueError(f"{self.source}: pose {int(bad[0])}: {name} = "
                                 f"{array[bad[0]]!r} is not finite")
            array.setflags(write=False)
            object.__setattr__(self, name, array)
            arrays[name] = array
        lengths = {name: array.size for name, array in arrays.items()}
        if len(set(lengths.values())) != 1:
            raise ValueError(f"{self.source}: PoseLog arrays differ in length: {lengths}")
        if lengths["time"] < 2:
            raise ValueError(f"{self.source}: a log needs at least 2 poses, got "
                             f"{lengths['time']}")
        steps = np.diff(arrays["time"])
        bad = np.flatnonzero(~(steps > 0.0))
        if bad.size:
            index = int(bad[0]) + 1
            raise ValueError(f"{self.source}: pose {index}: time {arrays['time'][index]!r} s "
                             f"does not follow {arrays['time'][index - 1]!r} s (times must "
                             "increase strictly)")
        if self.geodetic and self.frame is None:
            raise ValueError(f"{self.source}: a geodetic log must name its frame")
        object.__setattr__(self, "skipped", dict(self.skipped))

    @property
    def samples(self) -> int:
        """Number of poses."""
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Time from the first to the last pose [s]."""
        return float(self.time[-1] - self.time[0])


class LogError(ValueError):
    """A pose log that cannot be read: the message names the file and line, or the topic."""


#: Headings in radians beyond ±(2π + this) [rad] are not radians of one turn: degrees read
#: as radians, or unwrapped headings of a log that turns several times.
HEADING_MARGIN = 0.2
#: A yaw rate no field robot reaches [rad/s]: headings in radians that change faster (95th
#: percentile of the pose-to-pose rates) are degrees.
MAX_YAW_RATE = 5.0


class LogUnitWarning(UserWarning):
    """Headings that may be in degrees though read as radians (unwrapped ones are fine)."""


def check_heading_unit(values: np.ndarray, time: np.ndarray, convention: str,
                       source: str) -> None:
    """Refuse headings read as radians that are degrees; warn where they may be either.

    Parameters
    ----------
    values : ndarray, shape (N,)
        Headings as logged.
    time : ndarray, shape (N,)
        Their times [s], non-decreasing.
    convention : str
        The convention they are read with (:data:`HEADING_CONVENTIONS`).
    source : str
        The file or bag and topic, for messages.

    Raises
    ------
    LogError
        For a radian convention, when the headings reach beyond ±(2π + :data:`HEADING_MARGIN`)
        and turn faster than :data:`MAX_YAW_RATE` (95th percentile): degrees; the message
        names ``--heading-convention``.

    Warns
    -----
    LogUnitWarning
        When they reach beyond ±(2π + margin) but turn plausibly slowly: unwrapped radians
        (fine), or the degrees of a robot that hardly turns.
    """
    if not convention.endswith("-rad") or values.size < 2:
        return
    largest = float(np.max(np.abs(values)))
    if not largest > 2.0 * math.pi + HEADING_MARGIN:
        return
    steps = np.diff(np.asarray(time, dtype=float))
    moving = steps > 0.0
    if not moving.any():
        return
    rate = float(np.percentile(np.abs(np.diff(values))[moving] / steps[moving], 95))
    degrees = convention.replace("-rad", "-deg")
    text = f"{source}: headings reach {largest:.4g} rad, beyond ±2π"
    hint = (f"if they are degrees, say so with --heading-convention {degrees} "
            f"(heading_convention={degrees!r})")
    if rate > MAX_YAW_RATE:
        raise LogError(f"{text}, and turn at {rate:.3g} rad/s (95th percentile), faster than "
                       f"any robot ({MAX_YAW_RATE:g} rad/s): they are probably degrees; "
                       f"{hint}")
    warnings.warn(f"{text}: unwrapped headings are fine, but {hint}", LogUnitWarning,
                  stacklevel=3)


def east_ccw_heading(values: np.ndarray, convention: str) -> np.ndarray:
    """Headings in radians counter-clockwise from east, from any of the conventions.

    Parameters
    ----------
    values : ndarray
        Headings as logged [rad or deg].
    convention : str
        One of :data:`HEADING_CONVENTIONS`.

    Returns
    -------
    ndarray
        Headings [rad] counter-clockwise from east (not wrapped).

    Examples
    --------
    >>> east_ccw_heading(np.array([0.0, 90.0]), "north-cw-deg").round(6).tolist()
    [1.570796, 0.0]
    """
    values = np.asarray(values, dtype=float)
    if convention == "east-ccw-rad":
        return values
    if convention == "east-ccw-deg":
        return np.radians(values)
    if convention == "north-cw-deg":
        return 0.5 * np.pi - np.radians(values)
    if convention == "north-cw-rad":
        return 0.5 * np.pi - values
    raise ValueError(f"unknown heading convention {convention!r}; choose one of "
                     f"{', '.join(HEADING_CONVENTIONS)}")


def frame_heading(frame: LocalFrame, latitude: np.ndarray, longitude: np.ndarray,
                  east_ccw: np.ndarray) -> np.ndarray:
    """Headings measured at fixes (from the local east there) in a frame's axes [rad].

    Parameters
    ----------
    frame : LocalFrame
        The frame of the path.
    latitude, longitude : ndarray
        Where each heading was measured [deg].
    east_ccw : ndarray
        Headings counter-clockwise from the local east at each fix [rad].

    Returns
    -------
    ndarray
        Headings counter-clockwise from the frame's x axis [rad], wrapped to (−π, π]
        (:meth:`hitchtrack.geodesy.LocalFrame.heading_from_north`).
    """
    return np.array([
        frame.heading_from_north(float(lat), float(lon), 90.0 - math.degrees(float(angle)))
        for lat, lon, angle in zip(latitude, longitude, east_ccw)
    ])


def align_headings(times: np.ndarray, heading_times: np.ndarray, headings: np.ndarray,
                   max_gap: float = MAX_HEADING_GAP) -> np.ndarray:
    """The heading at each position time, from a separate stream of headings.

    A heading is interpolated linearly (on the unwrapped angle) between the two heading
    samples around a time when both are within ``max_gap`` of it; otherwise the nearest one
    within ``max_gap`` is taken; otherwise the result is NaN.

    Parameters
    ----------
    times : ndarray, shape (N,)
        Times of the positions [s].
    heading_times : ndarray, shape (M,)
        Times of the heading samples [s], increasing.
    headings : ndarray, shape (M,)
        Heading samples [rad].
    max_gap : float
        Largest time between a position and a heading sample used for it [s], > 0.

    Returns
    -------
    ndarray, shape (N,)
        Headings [rad] (not wrapped), NaN where no sample is close enough.

    Examples
    --------
    >>> align_headings(np.array([0.5, 1.0, 9.0]), np.array([0.0, 1.0]),
    ...                np.array([0.0, 0.2])).tolist()
    [0.1, 0.2, nan]
    """
    if not max_gap > 0.0:
        raise ValueError(f"max_gap must be > 0 [s], got {max_gap!r}")
    t = np.asarray(times, dtype=float)
    sample_t = np.asarray(heading_times, dtype=float)
    unwrapped = np.unwrap(np.asarray(headings, dtype=float))
    result = np.full(t.shape, np.nan)
    if sample_t.size == 0:
        return result
    after = np.searchsorted(sample_t, t, side="left")
    before = after - 1
    has_before = before >= 0
    has_after = after < sample_t.size
    gap_before = np.where(has_before, t - sample_t[np.clip(before, 0, None)], np.inf)
    gap_after = np.where(has_after, sample_t[np.clip(after, None, sample_t.size - 1)] - t,
                         np.inf)
    close_before = gap_before <= max_gap
    close_after = gap_after <= max_gap
    both = close_before & close_after
    lo = np.clip(before, 0, None)
    hi = np.clip(after, None, sample_t.size - 1)
    span = sample_t[hi] - sample_t[lo]
    fraction = np.divide(gap_before, span, out=np.zeros_like(t), where=both & (span > 0.0))
    result[both] = (unwrapped[lo] + fraction * (unwrapped[hi] - unwrapped[lo]))[both]
    only_before = close_before & ~both & ((gap_before <= gap_after) | ~close_after)
    only_after = close_after & ~both & ~only_before
    result[only_before] = unwrapped[lo][only_before]
    result[only_after] = unwrapped[hi][only_after]
    return result


def _column(names: list[str], choices: Sequence[str]) -> int | None:
    found = [names.index(name) for name in choices if name in names]
    return found[0] if found else None


def _read_text(file: str | os.PathLike[str] | IO[str], source: str) -> str:
    if not isinstance(file, (str, os.PathLike)):
        return file.read()
    try:
        with open(file, "rb") as binary:
            data = binary.read()
    except OSError as error:
        raise LogError(f"{source}: cannot read the log: {error.strerror or error}") from None
    return decode_utf8(data, source, None, error=LogError)


def read_pose_csv(
    file: str | os.PathLike[str] | IO[str],
    *,
    frame: LocalFrame | None = None,
    heading_convention: str | None = None,
) -> PoseLog:
    """Read a CSV pose log (format in the module docstring).

    Parameters
    ----------
    file : str, os.PathLike or text file object
        The log.
    frame : LocalFrame, optional
        The frame latitude/longitude fixes are converted into; required for a geodetic log,
        unused by a metric one.
    heading_convention : str, optional
        One of :data:`HEADING_CONVENTIONS`; ``east-ccw-rad`` for a metric log and
        ``north-cw-deg`` for a geodetic one by default.

    Returns
    -------
    PoseLog
        The poses, times relative to the first row.

    Raises
    ------
    LogError
        If the file cannot be read or is not UTF-8, the header lacks a column (the message
        shows the expected header and what was found), a row has the wrong number of cells,
        a value is not a finite number, times do not increase, a geodetic log comes without
        a frame, or there are fewer than 2 rows. Messages give the file and line.
    """
    source = os.fspath(file) if isinstance(file, (str, os.PathLike)) else str(
        getattr(file, "name", "<stream>"))
    if heading_convention is not None and heading_convention not in HEADING_CONVENTIONS:
        raise LogError(f"{source}: unknown heading convention {heading_convention!r}; choose "
                       f"one of {', '.join(HEADING_CONVENTIONS)}")
    text = _read_text(file, source)
    reader = csv.reader(io.StringIO(text, newline=""))
    expected = "'t,x,y,heading' (metres, radians) or 't,lat,lon,heading' (degrees)"
    header: list[str] | None = None
    header_line = 0
    columns: list[int] = []
    geodetic = False
    rows: list[list[float]] = []
    lines: list[int] = []
    for cells in reader:
        number = reader.line_num
        stripped = [cell.strip() for cell in cells]
        if not any(stripped) or stripped[0].startswith("#"):
            continue
        if header is None:
            header = [cell.lower() for cell in stripped]
            header_line = number
            time_column = _column(header, _TIME)
            heading_column = _column(header, ("heading",))
            metric = [_column(header, names) for names in _METRIC]
            geographic = [_column(header, names) for names in _GEODETIC]
            has_metric = all(column is not None for column in metric)
            has_geodetic = all(column is not None for column in geographic)
            if time_column is None or heading_column is None or has_metric == has_geodetic:
                what = ("both x, y and lat, lon" if has_metric and has_geodetic
                        else "missing t, heading, x/y or lat/lon")
                raise LogError(f"{source}: line {number}: expected a header {expected}, found "
                               f"{', '.join(stripped)!r} ({what})")
            geodetic = has_geodetic
            position = geographic if geodetic else metric
            columns = [time_column, *(int(c) for c in position if c is not None),
                       heading_column]
            continue
        if len(stripped) != len(header):
            raise LogError(f"{source}: line {number}: expected {len(header)} cells as in the "
                           f"header (line {header_line}), found {len(stripped)}")
        values = []
        for column in columns:
            try:
                value = float(stripped[column])
            except ValueError:
                raise LogError(f"{source}: line {number}: {header[column]} = "
                               f"{stripped[column]!r} is not a number") from None
            if not math.isfinite(value):
                raise LogError(f"{source}: line {number}: {header[column]} = "
                               f"{stripped[column]!r} is not finite")
            values.append(value)
        if rows and values[0] <= rows[-1][0]:
            raise LogError(f"{source}: line {number}: t = {values[0]!r} s does not follow "
                           f"t = {rows[-1][0]!r} s of line {lines[-1]} (times must increase)")
        rows.append(values)
        lines.append(number)
    if header is None:
        raise LogError(f"{source}: the file is empty; expected a header {expected}")
    if len(rows) < 2:
        raise LogError(f"{source}: a log needs at least 2 poses, found {len(rows)}")
    data = np.array(rows, dtype=float)
    convention = heading_convention or ("north-cw-deg" if geodetic else "east-ccw-rad")
    east_ccw = east_ccw_heading(data[:, 3], convention)
    check_heading_unit(data[:, 3], data[:, 0], convention, source)
    if geodetic:
        for number, lat, lon in zip(lines, data[:, 1].tolist(), data[:, 2].tolist()):
            if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
                raise LogError(f"{source}: line {number}: lat, lon = {lat!r}, {lon!r} is not "
                               "a WGS84 position in degrees")
        if frame is None:
            raise LogError(f"{source}: the log gives latitude/longitude but no frame was given "
                           "to convert them into metres: the path has no geodetic origin; "
                           "give it (--origin LAT LON)")
        x, y = frame.to_local(data[:, 1], data[:, 2])
        heading = frame_heading(frame, data[:, 1], data[:, 2], east_ccw)
    else:
        x, y = data[:, 1], data[:, 2]
        heading = np.remainder(east_ccw + np.pi, 2.0 * np.pi) - np.pi
    return PoseLog(time=data[:, 0] - data[0, 0], x=np.atleast_1d(x), y=np.atleast_1d(y),
                   heading=heading, source=source, geodetic=geodetic,
                   frame=frame if geodetic else None, start_time=float(data[0, 0]))


def write_pose_csv(log: PoseLog, file: str | os.PathLike[str] | IO[str], *,
                   frame: LocalFrame | None = None) -> None:
    """Write a pose log as CSV (the inverse of :func:`read_pose_csv`).

    Parameters
    ----------
    log : PoseLog
        The poses (times relative to the first, as stored).
    file : str, os.PathLike or text file object
        Destination (overwritten if it is a file name).
    frame : LocalFrame, optional
        Without a frame: ``t,x,y,heading`` [s, m, m, rad CCW from east]. With one: the poses
        as ``t,lat,lon,heading`` [s, deg, deg, deg clockwise from true north] in that frame.

    Notes
    -----
    Values are written with the shortest decimal representation that reads back to the same
    float.
    """
    if frame is None:
        rows = zip(log.time.tolist(), log.x.tolist(), log.y.tolist(), log.heading.tolist())
        text = "t,x,y,heading\n"
    else:
        latitude, longitude = frame.to_geodetic(log.x, log.y)
        latitude = np.atleast_1d(latitude).tolist()
        longitude = np.atleast_1d(longitude).tolist()
        # Inverse of LocalFrame.heading_from_north: true north at the fix is at angle
        # north_in_frame, so the compass heading is north_in_frame − ψ.
        compass = [
            math.degrees(math.remainder(frame.heading_from_north(lat, lon, 0.0) - heading,
                                        2.0 * math.pi)) % 360.0
            for lat, lon, heading in zip(latitude, longitude, log.heading.tolist())
        ]
        rows = zip(log.time.tolist(), latitude, longitude, compass)
        text = "t,lat,lon,heading\n"
    text += "".join(",".join(repr(float(value)) for value in row) + "\n" for row in rows)
    write_text(file, text)
