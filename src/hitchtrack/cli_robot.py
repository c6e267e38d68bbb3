"""The robot's commands: ``drive``, ``robot-sim`` (``docs/robot.md``), ``identify``.

Their arguments are parsed by :mod:`hitchtrack.cli_options`; :data:`HANDLERS` maps the command
names to the functions that build the library objects from them and run them.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["HANDLERS"]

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
    from hitchtrack.wire.sim import DEFAULT_MOUNT

    return mount(options.mount or DEFAULT_MOUNT)


def _given(options: argparse.Namespace, names: dict[str, str]) -> dict[str, Any]:
    """The options given on the command line, under the library's names."""
    return {field: getattr(options, name) for name, field in names.items()
            if getattr(options, name) is not None}


def _drive(options: argparse.Namespace) -> int:
    from hitchtrack.controllers.registry import make_controller_for
    from hitchtrack.observers import make_sideslip
    from hitchtrack.robots import NOMINAL_ROBOT, load_robot
    from hitchtrack.runtime import SupervisorParams, Tracker
    from hitchtrack.wire.links import SteerClient, open_gnss_input
    from hitchtrack.wire.loop import drive, robot_frame

    path = _path(options)
    implement = _implement(options)
    model = load_robot(options.model) if options.model else NOMINAL_ROBOT
    supervisor = SupervisorParams(
        steering_time_constant=model.steering_time_constant,
        **_given(options, {"gnss_timeout": "gnss_timeout",
                           "steering_timeout": "steering_timeout"}))
    controller = make_controller_for(options.controller, implement, model, path=path)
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
    from hitchtrack.experiments.analyses.metrics import summarize_errors
    from hitchtrack.params import WET_SOIL, terrain
    from hitchtrack.robots import load_robot
    from hitchtrack.simulation import PoseSensor, Scenario, robot_options
    from hitchtrack.wire.links import Impairment, SteerServer, open_gnss_output
    from hitchtrack.wire.loop import robot_frame
    from hitchtrack.wire.sim import WireSimOptions, robot_sim

    path = _path(options)
    implement = _implement(options)
    scenario_options = _given(options, {"speed": "speed", "seed": "seed"})
    if options.terrain:
        scenario_options["terrain"] = terrain(options.terrain)
    if options.robot:
        scenario_options.update(robot_options(load_robot(options.robot),
                                              ground=scenario_options.get("terrain", WET_SOIL)))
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
def _identify(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.analyses.identify import identify
    from hitchtrack.io.drive_bag import read_drive
    from hitchtrack.io.outputs import write_json_atomic

    log = read_drive(options.log, **{name: getattr(options, name) for name in (
        "command_topic", "steering_topic", "steering_joint", "pose_topic", "yaw_rate_topic",
        "time_source")})
    found = identify(log)
    print(found.format())
    if options.json:
        write_json_atomic(found.robot_file(), options.json)
        print(f"wrote {options.json}")
    if options.plot:
        from hitchtrack.plots import plot_identification

        print(f"wrote {plot_identification(log, found).save(options.plot)}")
    return 0


HANDLERS = {"drive": _drive, "robot-sim": _robot_sim, "identify": _identify}
