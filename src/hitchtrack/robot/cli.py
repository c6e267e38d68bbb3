"""``hitchtrack drive`` and ``hitchtrack robot-sim``: argument parsing only (``docs/robot.md``).

:func:`add_parsers` adds both sub-commands to the ``hitchtrack`` parser; :data:`HANDLERS` maps
their names to the functions that build the library objects and run them.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["HANDLERS", "add_parsers"]

_GNSS_HELP = ("GNSS stream: udp://HOST:PORT (datagrams), serial:///dev/ttyX?baud=115200 or "
              "file://LOG.nmea?speed=1 (a recorded stream; speed=0: as fast as possible)")
_STEER_HELP = ("the steering board's address: aog-udp://HOST:PORT (AgOpenGPS PGN 254/253) or "
               "udp-json://HOST:PORT (JSON datagrams); with drive, ?listen=PORT reads the "
               "board's reports on that port (AgOpenGPS boards send them to 9999)")


def _implement_options(parser: argparse.ArgumentParser, *, required: bool) -> None:
    # The shared --mount | --implement option of the hitchtrack command (moving to
    # hitchtrack.cli_options; both places are tried).
    try:
        from hitchtrack.cli_options import add_implement_options  # type: ignore[import-not-found]
    except ImportError:
        from hitchtrack.cli import _add_implement_options as add_implement_options
    add_implement_options(parser, required=required)


def _common(parser: argparse.ArgumentParser, *, implement_required: bool) -> None:
    parser.add_argument("--gnss", required=True, metavar="URL", help=_GNSS_HELP)
    parser.add_argument("--steer", required=True, metavar="URL", help=_STEER_HELP)
    parser.add_argument("--path", metavar="FILE_OR_SPEC",
                        help="reference path: a path file, a guidance-line spec or a set of one "
                        "path (default: the validation path)")
    parser.add_argument("--allow-crossings", action="store_true",
                        help="accept path files whose path crosses itself (docs/geo.md)")
    _implement_options(parser, required=implement_required)
    parser.add_argument("--origin", nargs=2, type=float, metavar=("LAT", "LON"),
                        help="geodetic origin of a metric path [deg] (default: the path's "
                        "own, else 45.2 3.1); drive and robot-sim must agree on it")


def add_parsers(commands: argparse._SubParsersAction) -> None:
    """Add ``drive`` and ``robot-sim`` to the sub-commands of the ``hitchtrack`` parser."""
    from hitchtrack.experiments.registry import CONTROLLERS
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS
    from hitchtrack.robot.gnss import EMITTED_SENTENCES

    drive = commands.add_parser(
        "drive", help="steer a robot: GNSS in, steering board out (real time)",
        description="The real-time loop: one tracker step per GNSS epoch read from --gnss, "
        "the command sent to the steering board at --steer, whose measured wheel angle "
        "comes back; a watchdog stops the robot with zero steering when the GNSS or the board "
        "goes silent. Every tick goes to --log as CSV (t,x,y,heading,speed,steering_command,"
        "steering,yaw_rate), which 'hitchtrack evaluate' reads. Ctrl-C or SIGTERM stop the "
        "robot with zero steering.")
    _common(drive, implement_required=True)
    drive.add_argument("--controller", required=True, choices=sorted(CONTROLLERS))
    drive.add_argument("--observer", default=None,
                       choices=[name for name in SIDESLIP_SOURCES if name != "oracle"],
                       help="sideslip source of the tracker (default: observer; the oracle "
                       "needs the simulator's plant)")
    drive.add_argument("--antenna", nargs=2, type=float, metavar=("FORWARD", "LEFT"),
                       help="GNSS antenna position in the robot frame [m] (default: on the "
                       "rear-axle centre)")
    drive.add_argument("--log", metavar="FILE", help="CSV log of every tick")
    drive.add_argument("--record", metavar="FILE",
                       help="also write the GNSS stream as received (replay it with "
                       "--gnss file://FILE)")
    drive.add_argument("--max-time", type=float, metavar="S",
                       help="end after this long [s] (default: at the end of the path, or "
                       "Ctrl-C)")
    drive.add_argument("--idle-exit", type=float, metavar="S",
                       help="end once the GNSS has been silent this long after the first "
                       "epoch [s] (default: run on, stopped by the watchdog)")
    drive.add_argument("--gnss-timeout", type=float, metavar="S",
                       help="watchdog: GNSS silence before a stop [s] (default 0.5)")
    drive.add_argument("--steering-timeout", type=float, metavar="S",
                       help="watchdog: steering-board silence before a stop [s] (default 0.5)")

    sim = commands.add_parser(
        "robot-sim", help="the simulator as a robot on the wire (NMEA out, a steering board)",
        description="Run the simulated robot in real time: it sends NMEA epochs to --gnss "
        "(with the GNSS noise and rate asked for) and answers the steering protocol at "
        "--steer as a steering board would; it ends when the implement reaches the end of "
        "the path or a stop is commanded, and prints the true implement error.")
    _common(sim, implement_required=False)
    sim.add_argument("--speed", type=float, help="forward speed [m/s] (default: 1)")
    sim.add_argument("--terrain", choices=sorted(TERRAINS),
                     help="ground preset (default: wet-soil)")
    sim.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                     help="GNSS noise: position std [m] and heading std [rad]")
    sim.add_argument("--rate", type=float, metavar="HZ",
                     help="GNSS epochs per second (default: 10)")
    sim.add_argument("--seed", type=int, help="seed of the noise (default: 0)")
    sim.add_argument("--fix-quality", type=int, metavar="INDICATOR",
                     help="GGA fix-quality indicator sent, 0-8 (default: 4, RTK fixed; 5 RTK "
                     "float, 1 single, 0 no fix)")
    sim.add_argument("--sentences", metavar="LIST",
                     help=f"NMEA sentences of each epoch, comma separated, among "
                     f"{','.join(EMITTED_SENTENCES)} (default: PANDA)")
    sim.add_argument("--time-scale", type=float, metavar="K",
                     help="wall seconds per simulated second (default: 1, real time; 0: as "
                     "fast as the guidance answers)")
    sim.add_argument("--gnss-silence", nargs=2, type=float, metavar=("START", "DURATION"),
                     help="no NMEA during this window [s]")
    sim.add_argument("--board-silence", nargs=2, type=float, metavar=("START", "DURATION"),
                     help="the board stops reporting during this window [s]")
    sim.add_argument("--loss", type=float, metavar="P",
                     help="lose this fraction of the datagrams each way (default: 0)")


def _path(options: argparse.Namespace) -> Any:
    from hitchtrack.io.paths import resolve_path
    from hitchtrack.paths import validation_path

    if options.path:
        return resolve_path(options.path, allow_crossings=options.allow_crossings)
    return validation_path()


def _implement(options: argparse.Namespace) -> Any:
    from hitchtrack.params import ImplementPoint, mount

    if options.implement:
        return ImplementPoint(*options.implement)
    from hitchtrack.robot.sim import DEFAULT_MOUNT

    return mount(options.mount or DEFAULT_MOUNT)


def _given(options: argparse.Namespace, names: dict[str, str]) -> dict[str, Any]:
    """The options given on the command line, under the library's names."""
    return {field: getattr(options, name) for name, field in names.items()
            if getattr(options, name) is not None}


def _drive(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.registry import make_controller
    from hitchtrack.observers import make_sideslip
    from hitchtrack.robot.links import SteerClient, open_gnss_input
    from hitchtrack.robot.loop import drive, robot_frame
    from hitchtrack.runtime import SupervisorParams, Tracker

    path = _path(options)
    implement = _implement(options)
    supervisor = SupervisorParams(**_given(options, {"gnss_timeout": "gnss_timeout",
                                                     "steering_timeout": "steering_timeout"}))
    controller = make_controller(options.controller, implement, path=path)
    extra: dict[str, Any] = {}
    if options.observer is not None:
        extra["sideslip"] = make_sideslip(options.observer, vehicle=controller.vehicle)
    if options.antenna:
        extra["antenna"] = tuple(options.antenna)
    tracker = Tracker(path, controller, supervisor=supervisor, **extra)
    frame = robot_frame(path, options.origin)
    steer = SteerClient(options.steer)
    gnss = open_gnss_input(options.gnss)
    log = open(options.log, "w", encoding="utf-8") if options.log else None
    record = open(options.record, "wb") if options.record else None
    print(f"drive: {options.controller}, implement {implement.label()}; GNSS {options.gnss}, "
          f"steering {options.steer}; Ctrl-C stops", file=sys.stderr)
    try:
        summary = drive(tracker, gnss, steer, frame=frame, log=log, max_time=options.max_time,
                        idle_exit=options.idle_exit, record=record)
    finally:
        for stream in (log, record):
            if stream is not None:
                stream.close()
        gnss.close()
        steer.close()
    latency = summary.latency
    print(f"drive: ended ({summary.end}) after {summary.ticks} ticks: "
          + ", ".join(f"{name} {count}" for name, count in sorted(summary.statuses.items()))
          + f"; watchdog stops {summary.watchdog_stops}; epochs dropped "
          f"{summary.dropped_epochs}; unreadable messages {summary.rejected_messages}"
          + (f"; loop latency median {1e3 * float(_percentile(latency, 50)):.2f} ms, p99 "
             f"{1e3 * float(_percentile(latency, 99)):.2f} ms" if latency.size else ""))
    if options.log:
        print(f"  wrote {options.log}")
    return 0


def _percentile(values: Any, q: float) -> float:
    import numpy as np

    return float(np.percentile(values, q))


def _robot_sim(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.metrics import summarize_errors
    from hitchtrack.params import terrain
    from hitchtrack.robot.links import Impairment, SteerServer, open_gnss_output
    from hitchtrack.robot.loop import robot_frame
    from hitchtrack.robot.sim import WireSimOptions, robot_sim
    from hitchtrack.simulation import PoseSensor, Scenario

    path = _path(options)
    implement = _implement(options)
    scenario_options = _given(options, {"speed": "speed", "seed": "seed"})
    if options.terrain:
        scenario_options["terrain"] = terrain(options.terrain)
    if options.gnss_noise:
        scenario_options["sensor"] = PoseSensor(*options.gnss_noise)
    if options.rate is not None:
        if not options.rate > 0.0:
            raise ValueError(f"--rate must be > 0 [Hz], got {options.rate}")
        scenario_options["control_period"] = 1.0 / options.rate
    scenario = Scenario(path=path, implement=implement, **scenario_options)
    sim_options = _given(options, {"time_scale": "time_scale", "gnss_silence": "gnss_silence",
                                   "board_silence": "board_silence",
                                   "fix_quality": "fix_indicator"})
    for name in ("gnss_silence", "board_silence"):
        if name in sim_options:
            sim_options[name] = tuple(sim_options[name])
    if options.sentences:
        sim_options["sentences"] = tuple(item.strip().upper()
                                         for item in options.sentences.split(","))
    wire = WireSimOptions(**sim_options)
    lossy = {}
    if options.loss:
        lossy = {name: Impairment(loss=options.loss, seed=index)
                 for index, name in enumerate(("impair_in", "impair_out"))}
    board = SteerServer(options.steer, **lossy)
    gnss = open_gnss_output(options.gnss)
    if options.loss and hasattr(gnss, "impairment"):
        gnss.impairment = Impairment(loss=options.loss, seed=2)
    print(f"robot-sim: implement {implement.label()} at {scenario.speed:g} m/s, "
          f"{1.0 / scenario.control_period:g} Hz; NMEA to {options.gnss}, board at "
          f"{options.steer}; waiting for the guidance computer", file=sys.stderr)
    try:
        run = robot_sim(scenario, gnss, board, frame=robot_frame(path, options.origin),
                        options=wire)
    finally:
        gnss.close()
        board.close()
    summary = summarize_errors(run.trace.implement_s, run.trace.implement_error, path)
    print(f"robot-sim: {run.status} after {run.ticks} epochs ({run.unanswered} unanswered)"
          + (f", stop at {run.stop_time:.1f} s" if run.stop_time == run.stop_time else ""))
    if run.trace.time.size:
        print(f"  true implement error: median {summary.median:.4f} m, IQR {summary.iqr:.4f} m,"
              f" RMSE {summary.rmse:.4f} m, max {summary.max:.4f} m")
    if run.latency.size:
        print(f"  epoch -> command latency: median {1e3 * _percentile(run.latency, 50):.2f} ms,"
              f" p99 {1e3 * _percentile(run.latency, 99):.2f} ms")
    return 0 if run.status in ("completed", "stopped") else 1


#: Sub-command name → handler (each returns the exit status).
HANDLERS = {"drive": _drive, "robot-sim": _robot_sim}
