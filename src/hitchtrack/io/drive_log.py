"""Drive logs: one CSV row per control tick, what the robot measured and what it was told.

Format (a header, then one row per tick; ``#`` lines and blank lines are skipped)::

    t,x,y,heading,speed,steering_command,steering,yaw_rate
    0.0,0.000,0.000,0.0000,1.00,0.0000,0.0000,0.0000

======================  =====  ===========================================================
column                  unit   meaning
======================  =====  ===========================================================
``t``                   s      time of the tick (strictly increasing)
``x``, ``y``            m      measured position of the rear-axle centre in the path's frame
``heading``             rad    measured heading, counter-clockwise from the x axis
``speed``               m/s    measured forward speed
``steering_command``    rad    steering angle commanded at this tick (held until the next)
``steering``            rad    measured steering angle at this tick (before the command)
``yaw_rate``            rad/s  gyro yaw rate; empty or ``nan`` where the robot has no gyro
======================  =====  ===========================================================

The first four columns are a metric pose log, so ``hitchtrack evaluate`` reads a drive log as
it is; ``hitchtrack identify`` reads all of them.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from typing import IO

import numpy as np

from hitchtrack.io._files import decode_utf8, write_text

__all__ = ["DRIVE_LOG_COLUMNS", "DriveLog", "DriveLogError", "read_drive_log", "write_drive_log"]

#: The columns of a drive log, in order.
DRIVE_LOG_COLUMNS = ("t", "x", "y", "heading", "speed", "steering_command", "steering",
                     "yaw_rate")


class DriveLogError(ValueError):
    """A drive log that cannot be read (the message names the file and the line)."""


@dataclass(frozen=True)
class DriveLog:
    """A drive, one sample per control tick (columns in the module docstring).

    Parameters
    ----------
    time : ndarray
        Tick times [s], strictly increasing.
    x, y : ndarray
        Measured rear-axle position [m].
    heading : ndarray
        Measured heading [rad].
    speed : ndarray
        Measured speed [m/s].
    steering_command : ndarray
        Commanded steering angle [rad].
    steering : ndarray
        Measured steering angle [rad].
    yaw_rate : ndarray
        Gyro yaw rate [rad/s]; NaN where not measured.
    source : str
        Where the log comes from (for messages).
    """

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    steering_command: np.ndarray
    steering: np.ndarray
    yaw_rate: np.ndarray
    source: str = "<log>"

    def __post_init__(self) -> None:
        arrays = [np.asarray(getattr(self, name), dtype=float) for name in _FIELDS]
        length = arrays[0].shape
        for name, array in zip(_FIELDS, arrays):
            if array.ndim != 1 or array.shape != length:
                raise DriveLogError(f"{self.source}: {name} must be 1-D with the length of time "
                                    f"{length}, got shape {array.shape}")
            if name != "yaw_rate" and not np.all(np.isfinite(array)):
                bad = int(np.flatnonzero(~np.isfinite(array))[0])
                raise DriveLogError(f"{self.source}: {name}[{bad}] is not finite")
            object.__setattr__(self, name, array)
        if length[0] < 2:
            raise DriveLogError(f"{self.source}: a drive log needs at least 2 ticks, found "
                                f"{length[0]}")
        steps = np.diff(arrays[0])
        if not np.all(steps > 0.0):
            bad = int(np.flatnonzero(~(steps > 0.0))[0]) + 1
            raise DriveLogError(f"{self.source}: time[{bad}] = {arrays[0][bad]!r} s does not "
                                f"follow time[{bad - 1}] = {arrays[0][bad - 1]!r} s")

    @property
    def has_gyro(self) -> bool:
        """Whether every tick has a yaw rate."""
        return bool(np.all(np.isfinite(self.yaw_rate)))

    def __len__(self) -> int:
        return int(self.time.shape[0])


_FIELDS = ("time", "x", "y", "heading", "speed", "steering_command", "steering", "yaw_rate")


def read_drive_log(file: str | os.PathLike[str] | IO[str]) -> DriveLog:
    """Read a drive log CSV (format in the module docstring).

    Columns may come in any order and extra columns are ignored; every column of
    :data:`DRIVE_LOG_COLUMNS` must be there.

    Raises
    ------
    DriveLogError
        For a file that cannot be read, a missing column, a row of the wrong length, a value
        that is not a number, or times that do not increase; messages give the file and line.
    """
    if isinstance(file, (str, os.PathLike)):
        source = os.fspath(file)
        try:
            with open(file, "rb") as stream:
                data = stream.read()
        except OSError as error:
            raise DriveLogError(f"{source}: cannot read the log: "
                                f"{error.strerror or error}") from None
        text = decode_utf8(data, source, None, error=DriveLogError)
    else:
        source = str(getattr(file, "name", "<stream>"))
        text = file.read()
    reader = csv.reader(io.StringIO(text, newline=""))
    header: list[str] | None = None
    columns: list[int] = []
    rows: list[list[float]] = []
    for cells in reader:
        stripped = [cell.strip() for cell in cells]
        if not any(stripped) or stripped[0].startswith("#"):
            continue
        number = reader.line_num
        if header is None:
            header = [cell.lower() for cell in stripped]
            missing = [name for name in DRIVE_LOG_COLUMNS if name not in header]
            if missing:
                raise DriveLogError(f"{source}: line {number}: the header lacks {missing}; a "
                                    f"drive log has {','.join(DRIVE_LOG_COLUMNS)}")
            columns = [header.index(name) for name in DRIVE_LOG_COLUMNS]
            continue
        if len(stripped) != len(header):
            raise DriveLogError(f"{source}: line {number}: expected {len(header)} cells as in "
                                f"the header, found {len(stripped)}")
        values = []
        for name, column in zip(DRIVE_LOG_COLUMNS, columns):
            cell = stripped[column]
            if name == "yaw_rate" and cell in ("", "nan", "NaN"):
                values.append(math.nan)
                continue
            try:
                value = float(cell)
            except ValueError:
                raise DriveLogError(f"{source}: line {number}: {name} = {cell!r} is not a "
                                    "number") from None
            if not math.isfinite(value):
                raise DriveLogError(f"{source}: line {number}: {name} = {cell!r} is not "
                                    "finite")
            values.append(value)
        if rows and values[0] <= rows[-1][0]:
            raise DriveLogError(f"{source}: line {number}: t = {values[0]!r} s does not follow "
                                f"t = {rows[-1][0]!r} s (times must increase)")
        rows.append(values)
    if header is None:
        raise DriveLogError(f"{source}: the file is empty; a drive log starts with the header "
                            f"{','.join(DRIVE_LOG_COLUMNS)}")
    table = np.array(rows, dtype=float).reshape(-1, len(DRIVE_LOG_COLUMNS))
    return DriveLog(table[:, 0], table[:, 1], table[:, 2], table[:, 3], table[:, 4],
                    table[:, 5], table[:, 6], table[:, 7], source=source)


def write_drive_log(log: DriveLog, file: str | os.PathLike[str] | IO[str]) -> None:
    """Write ``log`` as a drive-log CSV (``repr``-exact floats, so a read gives it back)."""
    lines = [",".join(DRIVE_LOG_COLUMNS)]
    arrays = [getattr(log, name) for name in _FIELDS]
    for row in zip(*(array.tolist() for array in arrays)):
        lines.append(",".join("" if (k == 7 and math.isnan(value)) else repr(value)
                              for k, value in enumerate(row)))
    write_text(file, "\n".join(lines) + "\n")
