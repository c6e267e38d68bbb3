"""The simulator as a robot on the wire: NMEA out, a steering board that answers.

:func:`robot_sim` runs the simulator's plant (:class:`hitchtrack.simulation.simulator.PlantRun`
of a :class:`~hitchtrack.simulation.Scenario`, with its GNSS noise and rate) and, at every
control tick: reports the measured wheel angle to the guidance computer (PGN 253 or JSON), sends
the epoch's NMEA sentences (the scenario's noisy rear-axle pose, in WGS84 through the wire's
frame), waits for the steering command that answers them (bounded) and holds it over the
tick, as the steering board would. It ends when the implement reaches the end of the path, or
when the guidance computer commands a stop after having steered (the robot stops).

A side-shift frame (``Scenario(side_shift=...)``) is held centred: the wire's steering link
carries a steering angle each way, with no field for the frame's command or its sensor's
reading, and each epoch's NMEA is the robot's one antenna.
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time
import tty
from dataclasses import dataclass
from typing import IO

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.controllers.kernel import POSE_HEADING, POSE_X, POSE_Y, SPEED, STEERING, YAW_RATE
from hitchtrack.geodesy import LocalFrame
from hitchtrack.runtime import Tracker
from hitchtrack.simulation.result import PlantTrace
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.simulation.simulator import PlantRun
from hitchtrack.wire.gnss import EMITTED_SENTENCES, nmea_epoch
from hitchtrack.wire.links import (
    Impairment,
    SerialGnssInput,
    SerialGnssOutput,
    SteerClient,
    SteerServer,
    UdpGnssInput,
    UdpGnssOutput,
)
from hitchtrack.wire.loop import DriveSummary, GnssInput, drive, robot_frame
from hitchtrack.wire.steering import SteerReport

__all__ = ["DEFAULT_MOUNT", "WireSimOptions", "WireSimRun", "robot_sim", "run_loopback"]

#: Mount of ``hitchtrack robot-sim`` without ``--mount`` or ``--implement`` (the implement sets
#: where the run starts and which error the simulator reports; the robot is the same).
DEFAULT_MOUNT = "RR"


@dataclass(frozen=True)
class WireSimOptions:
    """How the simulated robot behaves on the wire.

    Parameters
    ----------
    time_scale : float
        Wall-clock seconds per simulated second: 1 runs in real time, 0 as fast as the
        guidance computer answers (lock-step), ≥ 0.
    sentences : tuple of str
        NMEA sentences of each epoch, in order (:data:`~hitchtrack.wire.gnss.EMITTED_SENTENCES`);
        by default AgOpenGPS's PANDA (position, quality, speed, heading and yaw rate in one).
    reply_timeout : float
        Longest wait for the command answering an epoch [s] (wall clock), > 0; the board then
        holds the last command.
    connect_timeout : float
        Longest wait for the guidance computer's first datagram [s], > 0.
    start_time : float
        UTC time of day of the first epoch [s], in [0, 86400).
    fix_indicator : int
        GGA fix-quality indicator of every epoch, 0–8 (4: RTK fixed; 5: RTK float; 1: a
        single-point fix, which the tracker does not use by default; 0: no fix).
    gnss_silence : tuple of float, optional
        (start, duration) [s, simulated]: no NMEA during this window (a dead receiver).
    board_silence : tuple of float, optional
        (start, duration) [s]: the board stops reporting during this window (it still obeys).
    stop_ends : bool
        End the run when the guidance computer commands a stop after having steered.
    max_wall : float
        Longest run [s] (wall clock), > 0.
    """

    time_scale: float = 1.0
    sentences: tuple[str, ...] = ("PANDA",)
    reply_timeout: float = 0.05
    connect_timeout: float = 60.0
    start_time: float = 43200.0
    fix_indicator: int = 4
    gnss_silence: tuple[float, float] | None = None
    board_silence: tuple[float, float] | None = None
    stop_ends: bool = True
    max_wall: float = 3600.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "time_scale", self.time_scale, low=0.0, high=100.0)
        for name in ("reply_timeout", "connect_timeout", "max_wall"):
            require_range(owner, name, getattr(self, name), low=0.0, high=1e6,
                          low_inclusive=False, unit="s")
        require_range(owner, "start_time", self.start_time, low=0.0, high=86400.0,
                      high_inclusive=False, unit="s")
        if isinstance(self.fix_indicator, bool) or not isinstance(self.fix_indicator, int) \
                or not 0 <= self.fix_indicator <= 8:
            raise ValueError(f"{owner}.fix_indicator must be a GGA indicator 0-8, "
                             f"got {self.fix_indicator!r}")
        if not self.sentences or any(kind not in EMITTED_SENTENCES for kind in self.sentences):
            raise ValueError(f"{owner}.sentences must be some of {EMITTED_SENTENCES}, "
                             f"got {self.sentences!r}")
        for name in ("gnss_silence", "board_silence"):
            window = getattr(self, name)
            if window is not None:
                if len(window) != 2:
                    raise ValueError(f"{owner}.{name} must be (start, duration) [s]")
                require_range(owner, f"{name} start", window[0], low=0.0, unit="s")
                require_range(owner, f"{name} duration", window[1], low=0.0, unit="s")


@dataclass(frozen=True)
class WireSimRun:
    """A run of the robot on the wire.

    Attributes
    ----------
    trace : PlantTrace
        The ground truth (true implement error at every plant step).
    status : str
        ``"completed"`` (implement at the path's end), ``"stopped"`` (stop commanded),
        ``"diverged"``, ``"timeout"``, or ``"no-guidance"`` (nobody ever sent a command).
    ticks : int
        Epochs sent.
    latency : ndarray
        Wall time from sending each epoch to receiving its command [s] (answered epochs).
    unanswered : int
        Epochs whose command did not come within ``reply_timeout``.
    stop_time : float
        Simulated time of the first stop [s] (NaN if none).
    stop_after_silence : float
        Wall time from when the first silent tick was due (GNSS or board) to the first stop
        received after it [s] (NaN if no silence or no stop after it).
    stop_steering : float
        Set-point of the first stop command [rad] (0 when the stop came with zero steering).
    silence_stop_time : float
        Simulated time of the first stop received after the silence began [s] (NaN if
        none): the silence's stop, also when a late loop had the guidance stop earlier.
    """

    trace: PlantTrace
    status: str
    ticks: int
    latency: np.ndarray
    unanswered: int
    stop_time: float
    stop_after_silence: float
    stop_steering: float
    silence_stop_time: float


def _inside(window: tuple[float, float] | None, t: float) -> bool:
    return window is not None and window[0] <= t < window[0] + window[1]


def _reply(board: SteerServer, deadline: float, engaged_seen: bool) -> list:
    """The commands received until one answers the epoch (steering, or a stop once steered)."""
    received: list = []
    for _ in range(1000):  # bounded: each turn waits, the deadline ends it
        got = board.receive(max(0.0, deadline - time.perf_counter()))
        received.extend(got)
        if any(command.engaged or engaged_seen for command, _ in got) or \
                time.perf_counter() >= deadline:
            break
    return received


def robot_sim(scenario: Scenario, gnss: object, board: SteerServer, *, frame: LocalFrame,
              options: WireSimOptions | None = None) -> WireSimRun:
    """Run ``scenario``'s robot on the wire until the path's end or a stop.

    Parameters
    ----------
    scenario : Scenario
        Path, implement, robot, ground, GNSS noise (``sensor``), rate (``control_period``).
    gnss : object
        Where the NMEA goes (``send(bytes)``: :func:`hitchtrack.wire.links.open_gnss_output`).
    board : SteerServer
        The board's socket (commands in, reports out).
    frame : LocalFrame
        The geodetic frame of the path (:func:`hitchtrack.wire.robot_frame`).
    options : WireSimOptions, optional
        Pace, sentences, timeouts, silences.

    Returns
    -------
    WireSimRun
        Ground truth, how it ended, latencies.
    """
    options = options if options is not None else WireSimOptions()
    run = PlantRun(scenario)
    run.warm()  # compiled before anyone waits on the robot
    command = run.start.steering
    engaged_seen = False
    latencies: list[float] = []
    unanswered = ticks = 0
    stop_time = stop_after_silence = silence_stop_time = math.nan
    stop_steering = math.nan
    silence_started = math.nan
    deadline = time.perf_counter() + options.connect_timeout
    while board.peer is None and time.perf_counter() < deadline:
        board.receive(min(0.05, max(0.0, deadline - time.perf_counter())))
    if board.peer is None:
        run.stop("no-guidance")
        return WireSimRun(run.finish(), run.status, 0, np.zeros(0), 0, math.nan, math.nan,
                          math.nan, math.nan)
    # What the guidance sent before the robot ran (its watchdog's stops while it waited for
    # the first fix) answers no epoch: dropped.
    for _ in range(1000):
        if not board.receive(0.0):
            break
    wall_start = time.perf_counter()

    def apply(received: list, t: float) -> bool:
        """Take the commands; True when the robot must stop."""
        nonlocal command, engaged_seen, stop_time, stop_after_silence, stop_steering
        nonlocal silence_stop_time
        for steer, arrived in received:
            if steer.engaged:
                command = steer.steering
                engaged_seen = True
            elif engaged_seen:
                if math.isnan(stop_time):
                    stop_time = t
                    stop_steering = steer.steering
                if math.isfinite(silence_started) and math.isnan(silence_stop_time):
                    silence_stop_time = t
                    stop_after_silence = arrived - silence_started
                if options.stop_ends:
                    return True
        return False

    values = run.reset()  # the measured pose of O, steering angle, speed, yaw rate
    while run.running:
        if time.perf_counter() - wall_start > options.max_wall:
            run.stop("timeout")
            break
        t = run.t
        if options.time_scale > 0.0:
            delay = wall_start + t * options.time_scale - time.perf_counter()
            if delay > 0.0:
                time.sleep(delay)
        if apply(board.receive(0.0), t):
            run.stop("stopped")
            break
        silent_gnss = _inside(options.gnss_silence, t)
        silent_board = _inside(options.board_silence, t)
        if (silent_gnss or silent_board) and math.isnan(silence_started):
            # From when the first missing message was due: on a loaded machine the loop can
            # get here late, and the silence would be measured short.
            silence_started = (wall_start + t * options.time_scale if options.time_scale > 0.0
                               else time.perf_counter())
        if not silent_board:
            board.send_raw(board.report(SteerReport(values[STEERING])))
        if not silent_gnss:
            latitude, longitude = frame.to_geodetic(values[POSE_X], values[POSE_Y])
            compass = math.degrees(frame.heading_from_north(latitude, longitude, 0.0)
                                   - values[POSE_HEADING]) % 360.0
            data = nmea_epoch(options.sentences, options.start_time + t, float(latitude),
                              float(longitude), compass, values[SPEED], values[YAW_RATE],
                              options.fix_indicator)
            ticks += 1
            sent = time.perf_counter()
            gnss.send(data)  # type: ignore[attr-defined]
            received = _reply(board, sent + options.reply_timeout, engaged_seen)
            answer = next((arrived for command, arrived in received
                           if command.engaged or engaged_seen), None)
            if answer is not None:
                latencies.append(answer - sent)
            else:
                unanswered += 1
            if apply(received, t):
                run.stop("stopped")
                break
        values = run.step(command)
    return WireSimRun(run.finish(), run.status, ticks, np.asarray(latencies), unanswered,
                      stop_time, stop_after_silence, stop_steering, silence_stop_time)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def run_loopback(
    scenario: Scenario,
    tracker: Tracker,
    *,
    protocol: str = "aog-udp",
    serial: bool = False,
    options: WireSimOptions | None = None,
    gnss_impairment: Impairment | None = None,
    command_impairment: Impairment | None = None,
    report_impairment: Impairment | None = None,
    log: IO[str] | None = None,
    max_time: float = 600.0,
) -> tuple[WireSimRun, DriveSummary]:
    """:func:`robot_sim` and :func:`~hitchtrack.wire.loop.drive` on one machine, over 127.0.0.1.

    The simulated robot runs in a thread, the loop in the caller's. The GNSS goes over UDP, or
    over a pseudo-terminal pair (``serial=True``: the loop opens its slave side with pyserial,
    as it would a receiver's serial port); the steering over UDP in ``protocol``.

    Parameters
    ----------
    scenario : Scenario
        The robot's run.
    tracker : Tracker
        The loop's tracker (for ``scenario``'s path and implement).
    protocol : {"aog-udp", "udp-json"}
        The steering link.
    serial : bool
        GNSS over a pty pair instead of UDP.
    options : WireSimOptions, optional
        The robot's behaviour (lock-step, ``time_scale=0``, by default).
    gnss_impairment, command_impairment, report_impairment : Impairment, optional
        What the wire does to the NMEA datagrams, the commands and the board's reports.
    log : text stream, optional
        The loop's CSV log.
    max_time : float
        Longest run [s] (wall clock).

    Returns
    -------
    tuple of (WireSimRun, DriveSummary)
        The robot's side and the loop's.
    """
    options = options if options is not None else WireSimOptions(time_scale=0.0)
    frame = robot_frame(scenario.path)
    board = SteerServer(f"{protocol}://127.0.0.1:{_free_port()}", impair_in=command_impairment,
                        impair_out=report_impairment)
    client = SteerClient(f"{protocol}://127.0.0.1:{board.socket.getsockname()[1]}")
    master = slave = -1
    if serial:
        master, slave = os.openpty()
        tty.setraw(slave)
        gnss_in: GnssInput = SerialGnssInput(os.ttyname(slave))
        gnss_out: object = SerialGnssOutput(fd=master)
    else:
        port = _free_port()
        gnss_in = UdpGnssInput("127.0.0.1", port)
        gnss_out = UdpGnssOutput("127.0.0.1", port, impairment=gnss_impairment)
    results: list[WireSimRun] = []
    failures: list[BaseException] = []

    def robot() -> None:
        try:
            results.append(robot_sim(scenario, gnss_out, board, frame=frame, options=options))
        except BaseException as error:  # reported in the caller's thread
            failures.append(error)

    thread = threading.Thread(target=robot, name="robot-sim", daemon=True)
    thread.start()
    try:
        summary = drive(tracker, gnss_in, client, frame=frame, log=log, max_time=max_time,
                        handle_signals=False, stop_at_end=False,
                        until=lambda: not thread.is_alive())
    finally:
        thread.join(timeout=max_time)
        for closable in (gnss_in, gnss_out, client, board):
            closable.close()  # type: ignore[attr-defined]
        for fd in (master, slave):
            if fd >= 0:
                os.close(fd)
    if failures:
        raise failures[0]
    if not results:
        raise RuntimeError("the simulated robot did not finish within max_time")
    return results[0], summary
