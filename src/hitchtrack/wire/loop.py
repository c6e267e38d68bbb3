"""The real-time loop on the robot's wires: GNSS epochs in, steering commands out.

:func:`drive` runs one :meth:`hitchtrack.runtime.Tracker.step` per GNSS epoch: the epoch's
position and heading, converted into the path's frame, the speed and yaw rate it carries, the
wheel angle the steering board last reported; the supervised command goes to the board at
once. A watchdog commands a stop with zero steering when the GNSS or the board has been silent
for longer than :attr:`~hitchtrack.runtime.SupervisorParams.gnss_timeout` /
:attr:`~hitchtrack.runtime.SupervisorParams.steering_timeout` (wall clock). Ctrl-C and SIGTERM
end the loop with a stop and zero steering sent and the log closed. Every tick is a CSV row
``t,x,y,heading,speed,steering_command,steering,yaw_rate`` (``hitchtrack evaluate`` reads it).
"""

from __future__ import annotations

import gc
import math
import signal
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import IO, Protocol

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.models import body_point
from hitchtrack.paths import Path
from hitchtrack.runtime import GnssFix, Tracker, TrackerCommand
from hitchtrack.wire.gnss import EpochAssembler, GnssDecoder, GnssEpoch
from hitchtrack.wire.steering import SteerCommand

__all__ = ["DEFAULT_ORIGIN", "LOG_COLUMNS", "STOP_REPEATS", "DriveSummary", "drive",
           "robot_frame"]

#: Geodetic origin given to a path in metric coordinates that has no frame [deg] (latitude,
#: longitude): the simulator and the loop must agree on it, both use this one by default.
DEFAULT_ORIGIN = (45.2, 3.1)
#: Columns of the drive log (t [s], rear-axle x, y [m] and heading [rad] in the path's frame,
#: speed [m/s], steering command sent and steering measured [rad], yaw rate [rad/s]).
LOG_COLUMNS = ("t", "x", "y", "heading", "speed", "steering_command", "steering", "yaw_rate")
#: How many times the final stop is sent (a lost datagram must not leave the robot steering).
STOP_REPEATS = 3
#: Longest wait for data in one turn of the loop [s] (how fast the watchdog reacts).
_POLL = 0.005


class GnssInput(Protocol):
    """What :func:`drive` reads the GNSS from (:mod:`hitchtrack.wire.links`)."""

    datagram: bool
    finished: bool

    def read(self, timeout: float) -> list[bytes]:
        """Chunks (datagrams, or stream bytes) that arrived within ``timeout`` [s]."""

    def close(self) -> None:
        """Release it."""


class SteerLink(Protocol):
    """What :func:`drive` steers through (:class:`hitchtrack.wire.links.SteerClient`)."""

    def send(self, command: SteerCommand) -> None:
        """Send one command."""

    def poll(self) -> list:
        """The board's reports waiting."""


def robot_frame(path: Path, origin: tuple[float, float] | None = None) -> LocalFrame:
    """The geodetic frame of the wire: ``origin``, else the path's, else :data:`DEFAULT_ORIGIN`.

    Parameters
    ----------
    path : Path
        The reference path.
    origin : tuple of float, optional
        (latitude, longitude) [deg] of the frame's origin.
    """
    if origin is not None:
        return LocalFrame(float(origin[0]), float(origin[1]))
    if path.frame is not None:
        return path.frame
    return LocalFrame(*DEFAULT_ORIGIN)


@dataclass
class DriveSummary:
    """What a :func:`drive` run did.

    Attributes
    ----------
    ticks : int
        Tracker steps (GNSS epochs used).
    statuses, reasons : Counter
        Ticks per status and per most severe reason.
    watchdog_stops : int
        Stop commands sent by the watchdog (GNSS or board silent).
    watchdog_reasons : Counter
        Those per cause (``"gnss-silent"``, ``"steering-silent"``).
    dropped_epochs : int
        Epochs older than the last one used (reordered or duplicated datagrams).
    rejected_messages : int
        NMEA sentences / UBX frames / steering datagrams that could not be read.
    non_finite_commands : int
        Commands that were not finite (0 by design: they are never sent).
    end : str
        Why the loop ended: ``"end-of-path"``, ``"signal"``, ``"input-ended"``,
        ``"time-limit"``, ``"tick-limit"``, ``"finished"`` (``until``), ``"gnss-ended"``
        (``idle_exit``).
    latency : ndarray
        Time from reading the epoch's last message to sending its command [s], per tick.
    """

    ticks: int = 0
    statuses: Counter = field(default_factory=Counter)
    reasons: Counter = field(default_factory=Counter)
    watchdog_stops: int = 0
    watchdog_reasons: Counter = field(default_factory=Counter)
    dropped_epochs: int = 0
    rejected_messages: int = 0
    non_finite_commands: int = 0
    end: str = ""
    latency: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _value(number: float | None) -> str:
    return repr(float(number)) if number is not None and math.isfinite(number) else ""


class _Log:
    """The CSV log: a row per tick, comment lines for everything else; flushed every second."""

    def __init__(self, stream: IO[str] | None) -> None:
        self.stream = stream
        self._flushed = time.monotonic()
        self._last_t = -math.inf
        if stream is not None:
            stream.write(",".join(LOG_COLUMNS) + "\n")

    def row(self, t: float, pose: tuple[float, float, float] | None, values: tuple) -> None:
        if self.stream is None:
            return
        if pose is None or not t > self._last_t:
            why = "no usable position" if pose is None else "time did not increase"
            self.comment(f"tick t={t!r}: {why}; steering_command={values[1]!r}")
        else:
            self._last_t = t
            cells = [repr(t), *(repr(v) for v in pose), *(_value(v) for v in values)]
            self.stream.write(",".join(cells) + "\n")
        self._flush_now()

    def comment(self, text: str) -> None:
        if self.stream is not None:
            self.stream.write(f"# {text}\n")
            self._flush_now()

    def _flush_now(self) -> None:
        now = time.monotonic()
        if now - self._flushed >= 1.0:
            self.stream.flush()  # type: ignore[union-attr]
            self._flushed = now

    def close(self) -> None:
        if self.stream is not None:
            self.stream.flush()


class _Signals:
    """SIGINT and SIGTERM set a flag instead of killing the loop (main thread only)."""

    def __init__(self, enabled: bool) -> None:
        self.caught = False
        self._previous: dict[int, object] = {}
        if enabled and threading.current_thread() is threading.main_thread():
            for number in (signal.SIGINT, signal.SIGTERM):
                self._previous[number] = signal.signal(number, self._catch)

    def _catch(self, number: int, frame: object) -> None:
        self.caught = True

    def restore(self) -> None:
        for number, handler in self._previous.items():
            signal.signal(number, handler)  # type: ignore[arg-type]


def drive(
    tracker: Tracker,
    gnss: GnssInput,
    steer: SteerLink,
    *,
    frame: LocalFrame | None = None,
    log: IO[str] | None = None,
    max_time: float | None = None,
    max_ticks: int | None = None,
    handle_signals: bool = True,
    stop_at_end: bool = True,
    on_tick: Callable[[GnssEpoch, TrackerCommand], None] | None = None,
    until: Callable[[], bool] | None = None,
    idle_exit: float | None = None,
    record: IO[bytes] | None = None,
) -> DriveSummary:
    """Steer ``tracker``'s path from the GNSS on ``gnss`` through the board on ``steer``.

    Parameters
    ----------
    tracker : Tracker
        The tracker (its ``supervisor.params`` hold the watchdog's thresholds).
    gnss : GnssInput
        Where the epochs come from (:func:`hitchtrack.wire.links.open_gnss_input`).
    steer : SteerLink
        The steering link (:class:`hitchtrack.wire.links.SteerClient`).
    frame : LocalFrame, optional
        Frame of the fixes; :func:`robot_frame` of the tracker's path by default.
    log : text stream, optional
        Where the CSV log goes (:data:`LOG_COLUMNS`); rows for the ticks whose position was
        usable and whose time increased, ``#`` comment lines for the others and for the
        watchdog's stops.
    max_time : float, optional
        End the loop after this long (wall clock) [s].
    max_ticks : int, optional
        End the loop after this many ticks.
    handle_signals : bool
        Catch SIGINT and SIGTERM (in the main thread) to end with a stop.
    stop_at_end : bool
        End the loop when the tracker stops at the end of the path.
    on_tick : callable, optional
        Called with (epoch, TrackerCommand) after each tick.
    until : callable, optional
        End the loop once it returns True (checked every few milliseconds): ``"finished"``.
    idle_exit : float, optional
        End the loop once the GNSS has been silent this long after the first tick [s]
        (``"gnss-ended"``); by default the loop runs on, the watchdog stopping the robot.
    record : binary stream, optional
        Where every byte read from the GNSS goes, as read (a stream ``file://`` replays).

    Returns
    -------
    DriveSummary
        Counts, the watchdog's stops, why it ended, the loop's latency.
    """
    params = tracker.supervisor.params
    frame = frame if frame is not None else robot_frame(tracker.path, None)
    _warm_up(tracker, frame)
    # What exists now (the path, the kernels, the libraries) is never garbage: keep the
    # collector's full passes, which would walk it all, out of the ticks' latency.
    gc.collect()
    gc.freeze()
    antenna_forward, antenna_left = tracker.antenna
    decoder = GnssDecoder()
    assembler = EpochAssembler()
    summary = DriveSummary()
    latencies: list[float] = []
    journal = _Log(log)
    signals = _Signals(handle_signals)
    started = time.monotonic()
    # Until the first epoch and the first report, the watchdog sends stops (the board learns
    # the guidance computer's address from them).
    last_fix = -math.inf
    last_report = -math.inf
    measured = math.nan
    last_epoch_time = math.nan
    last_watchdog_send = -math.inf
    watchdog_cause = ""
    speed = 0.0

    def wire_speed() -> float:
        return abs(speed) if abs(speed) <= params.max_speed else 0.0  # NaN: 0

    def stop_command() -> SteerCommand:
        return SteerCommand(0.0, engaged=False, speed=wire_speed())

    def read_reports(now: float) -> None:
        nonlocal last_report, measured
        for report in steer.poll():
            measured = report.steering
            last_report = now

    try:
        while True:
            now = time.monotonic()
            if signals.caught:
                summary.end = "signal"
                break
            if max_time is not None and now - started > max_time:
                summary.end = "time-limit"
                break
            if max_ticks is not None and summary.ticks >= max_ticks:
                summary.end = "tick-limit"
                break
            if until is not None and until():
                summary.end = "finished"
                break
            if idle_exit is not None and summary.ticks and now - last_fix > idle_exit:
                summary.end = "gnss-ended"
                break
            chunks = gnss.read(_POLL)
            received = time.perf_counter()
            now = time.monotonic()
            read_reports(now)
            epochs: list[GnssEpoch] = []
            for chunk in chunks:
                if record is not None:
                    record.write(chunk)
                for reading in decoder.feed(chunk, final=gnss.datagram):
                    epochs.extend(assembler.feed(reading))
            if gnss.finished and not chunks:
                epochs.extend(assembler.flush())
            ended = False
            for epoch in epochs:
                if math.isfinite(last_epoch_time) and (
                        last_epoch_time - params.max_time_gap <= epoch.time <= last_epoch_time):
                    summary.dropped_epochs += 1  # a late or repeated datagram
                    continue
                last_epoch_time = epoch.time
                last_fix = now
                board_alive = now - last_report <= params.steering_timeout
                command, pose, speed = _tick(tracker, frame, epoch,
                                             measured if board_alive else math.nan,
                                             antenna_forward, antenna_left)
                engaged = not command.stop_requested and board_alive
                if not math.isfinite(command.steering):  # pragma: no cover - never, by design
                    summary.non_finite_commands += 1
                    engaged = False
                sent = command.steering if engaged else 0.0
                steer.send(SteerCommand(sent, engaged=engaged, speed=wire_speed(),
                                        cross_track=command.implement_error))
                latencies.append(time.perf_counter() - received)
                summary.ticks += 1
                summary.statuses[command.status] += 1
                summary.reasons[command.reason or "ok"] += 1
                if not board_alive:
                    summary.watchdog_stops += 1
                    summary.watchdog_reasons["steering-silent"] += 1
                journal.row(epoch.time, pose, (speed, sent, measured if board_alive
                                               else math.nan, epoch.yaw_rate))
                if on_tick is not None:
                    on_tick(epoch, command)
                if stop_at_end and command.stop_requested and command.reason == "end-of-path":
                    summary.end = "end-of-path"
                    ended = True
                    break
            if ended:
                break
            # The watchdog: a stop with zero steering while the GNSS or the board is silent.
            cause = ("gnss-silent" if now - last_fix > params.gnss_timeout
                     else "steering-silent" if now - last_report > params.steering_timeout
                     else "")
            if cause and not epochs and now - last_watchdog_send >= params.nominal_period:
                steer.send(stop_command())
                last_watchdog_send = now
                summary.watchdog_stops += 1
                summary.watchdog_reasons[cause] += 1
                if cause != watchdog_cause:
                    journal.comment(f"watchdog at {now - started:.3f} s: {cause}: stop, "
                                    "zero steering")
            watchdog_cause = cause
            if gnss.finished and not chunks:
                summary.end = "input-ended"
                break
    except KeyboardInterrupt:
        summary.end = "signal"
    finally:
        for _ in range(STOP_REPEATS):
            steer.send(stop_command())
        journal.comment(f"end: {summary.end or 'error'}; stop and zero steering sent")
        journal.close()
        signals.restore()
        gc.unfreeze()
    summary.rejected_messages = decoder.rejected + getattr(steer, "rejected", 0)
    summary.latency = np.asarray(latencies, dtype=float)
    return summary


def _warm_up(tracker: Tracker, frame: LocalFrame) -> None:
    """Run every compiled kernel once (the first call compiles them), then reset."""
    start = tracker.path.position(0.0, 0.0)
    heading = float(tracker.path.heading_at(0.0))
    latitude, longitude = frame.to_geodetic(float(start[0]), float(start[1]))
    frame.heading_from_north(float(latitude), float(longitude), 0.0)
    for k in range(3):
        tracker.step(float(start[0]), float(start[1]), heading, 1.0, 0.0, 0.1 * k, 0.0)
    tracker.reset()


def _tick(tracker: Tracker, frame: LocalFrame, epoch: GnssEpoch, steering: float,
          antenna_forward: float, antenna_left: float
          ) -> tuple[TrackerCommand, tuple[float, float, float] | None, float]:
    """One tracker step on an epoch: (command, rear-axle pose for the log or None, speed)."""
    x = y = heading = math.nan
    if math.isfinite(epoch.latitude) and abs(epoch.latitude) <= 90.0 \
            and math.isfinite(epoch.longitude):
        try:
            x, y = frame.to_local(epoch.latitude, epoch.longitude)
            if math.isfinite(epoch.heading):
                heading = frame.heading_from_north(epoch.latitude, epoch.longitude,
                                                   epoch.heading)
        except Exception:  # a position the conversion refuses is the supervisor's business
            x = y = heading = math.nan
    indicator = epoch.indicator if epoch.indicator is not None else 0
    fix = GnssFix.from_nmea(time=epoch.time, indicator=indicator, accuracy=epoch.accuracy)
    command = tracker.step(x, y, heading, epoch.speed, steering, epoch.time, epoch.yaw_rate,
                           fix)
    pose = None
    if math.isfinite(x) and math.isfinite(y) and math.isfinite(heading) and indicator > 0:
        cos_h, sin_h = math.cos(heading), math.sin(heading)
        rear_x, rear_y = (body_point(x, y, cos_h, sin_h, -antenna_forward, -antenna_left)
                          if antenna_forward or antenna_left else (x, y))
        pose = (float(rear_x), float(rear_y), heading)
    return command, pose, epoch.speed
