"""The whole chain on one machine: robot-sim ↔ drive over 127.0.0.1 sockets and a pty pair."""

from __future__ import annotations

import io
import math
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import DISCRETE, EXACT
from hitchtrack.controllers.registry import make_controller
from hitchtrack.experiments.analyses.evaluate import evaluate_log
from hitchtrack.experiments.analyses.metrics import summarize_errors
from hitchtrack.io.logs import read_pose_csv
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.runtime import SupervisorParams, Tracker
from hitchtrack.simulation import Scenario
from hitchtrack.simulation.tracked import simulate_tracked
from hitchtrack.wire.links import Impairment
from hitchtrack.wire.sim import WireSimOptions, run_loopback
from hitchtrack.wire.steering import decode_commands

pytest.importorskip("pynmeagps")

#: A short path with a turn: 8 m straight, a quarter circle of 10 m radius, 8 m straight.
PATH = Path.from_segments([Straight(8.0), Arc(10.0, math.pi / 2), Straight(8.0)])
IMPLEMENT = mount("RR")
SCENARIO = Scenario(path=PATH, implement=IMPLEMENT)
#: Slack on the watchdog's reaction on a loaded machine [s] (its loop polls every 5 ms).
WATCHDOG_SLACK = 0.15
#: The robot-sim's and the drive loop's clocks and sleeps agree to within this [s]: a stop
#: measured this much before the timeout is on time.
CLOCK_SLACK = 1e-3


def _tracker(**params: float) -> Tracker:
    controller = make_controller("preview", IMPLEMENT, path=PATH)
    return Tracker(PATH, controller, supervisor=SupervisorParams(**params))


def _stats(trace) -> np.ndarray:
    summary = summarize_errors(trace.implement_s, trace.implement_error, PATH)
    return np.array([summary.median, summary.iqr, summary.rmse, summary.max])


@pytest.fixture(scope="module")
def in_process():
    return simulate_tracked(SCENARIO, _tracker())


@pytest.fixture(scope="module")
def over_udp():
    log = io.StringIO()
    wire, summary = run_loopback(SCENARIO, _tracker(), log=log)
    return wire, summary, log.getvalue()


@pytest.mark.slow
def test_the_wire_gives_the_in_process_run(in_process, over_udp):
    wire, summary, _ = over_udp
    assert wire.status == "completed" and in_process.result.status == "completed"
    assert wire.unanswered == 0 and summary.non_finite_commands == 0
    assert summary.statuses["ok"] == summary.ticks
    # The wire rounds positions to 10⁻⁷ arc-minute (0.2 mm) and angles to 0.01°.
    np.testing.assert_allclose(_stats(wire.trace), _stats(in_process.result.trace),
                               atol=DISCRETE)


@pytest.mark.slow
def test_the_log_is_read_by_evaluate(over_udp):
    wire, summary, text = over_udp
    log = read_pose_csv(io.StringIO(text))
    assert log.samples == summary.ticks
    evaluation = evaluate_log(log, PATH, IMPLEMENT)
    truth = summarize_errors(wire.trace.implement_s, wire.trace.implement_error, PATH)
    # The logged poses are the fixes (perfect GNSS here): the same errors as the truth.
    assert evaluation.summary.max == pytest.approx(truth.max, abs=DISCRETE)
    assert text.splitlines()[0] == "t,x,y,heading,speed,steering_command,steering,yaw_rate"


@pytest.mark.slow
def test_the_serial_path_gives_the_udp_run(over_udp):
    wire, _, _ = over_udp
    serial, _ = run_loopback(SCENARIO, _tracker(), serial=True)
    assert serial.status == "completed" and serial.unanswered == 0
    np.testing.assert_allclose(serial.trace.implement_error, wire.trace.implement_error,
                               atol=EXACT)


@pytest.mark.slow
def test_json_steering_gives_the_same_run_within_the_aog_rounding(over_udp):
    wire, _, _ = over_udp
    json_run, _ = run_loopback(SCENARIO, _tracker(), protocol="udp-json")
    np.testing.assert_allclose(_stats(json_run.trace), _stats(wire.trace), atol=DISCRETE)


@pytest.mark.slow
def test_standard_sentences_without_a_gyro_steer_as_well(in_process):
    wire, summary = run_loopback(SCENARIO, _tracker(), protocol="udp-json",
                                 options=WireSimOptions(time_scale=0.0,
                                                        sentences=("GGA", "VTG", "HDT")))
    assert wire.status == "completed" and summary.statuses["ok"] == summary.ticks
    assert wire.unanswered == 0
    # No yaw rate on these sentences: the tracker models the turn from the steering.
    np.testing.assert_allclose(_stats(wire.trace), _stats(in_process.result.trace), atol=0.005)


@pytest.mark.slow
def test_a_lossy_wire_never_gives_a_nan_and_the_run_completes(in_process):
    loss = {"loss": 0.05, "reorder": 0.05, "duplicate": 0.02, "truncate": 0.01,
            "corrupt": 0.01}
    wire, summary = run_loopback(
        SCENARIO, _tracker(), options=WireSimOptions(time_scale=0.0, reply_timeout=0.02),
        gnss_impairment=Impairment(**loss, seed=1),
        command_impairment=Impairment(**loss, seed=2),
        report_impairment=Impairment(**loss, seed=3))
    assert wire.status == "completed" and summary.non_finite_commands == 0
    assert wire.unanswered > 0 and summary.rejected_messages > 0
    reference = _stats(in_process.result.trace)
    assert _stats(wire.trace)[3] <= reference[3] + 0.02


@pytest.mark.slow
def test_a_gnss_silence_ends_in_a_stop_with_zero_steering():
    timeout = SupervisorParams().gnss_timeout
    wire, summary = run_loopback(
        SCENARIO, _tracker(),
        options=WireSimOptions(time_scale=1.0, gnss_silence=(1.0, 1.0)))
    assert wire.status == "stopped" and wire.stop_steering == 0.0
    assert timeout - CLOCK_SLACK <= wire.stop_after_silence <= timeout + 0.1 + WATCHDOG_SLACK
    assert summary.watchdog_reasons["gnss-silent"] >= 1


@pytest.mark.slow
@pytest.mark.parametrize(("silent", "timeout", "reason"), [
    ("board_silence", "steering_timeout", "steering-silent"),
    ("gnss_silence", "gnss_timeout", "gnss-silent"),
])
def test_a_silence_ends_in_a_stop_and_the_loop_steers_again_when_it_ends(silent, timeout,
                                                                         reason):
    # The watchdog's timeout 0.3 s of wall clock, the robot at half speed: the 1 s silence
    # lasts 0.5 s of wall clock, and a tick late by less than 0.3 s (a loaded machine)
    # stops nothing.
    limit, scale = 0.3, 0.5
    wire, summary = run_loopback(
        SCENARIO, _tracker(**{timeout: limit}),
        options=WireSimOptions(time_scale=scale, stop_ends=False, **{silent: (2.0, 1.0)}))
    assert summary.watchdog_reasons[reason] >= 1
    # The last message came at 1.9 s (simulated): the stop `limit` of wall clock later.
    seen = (f"{wire.status}, first stop {wire.stop_time} s, {wire.ticks} epochs, "
            f"{wire.unanswered} unanswered, {dict(summary.watchdog_reasons)}")
    assert wire.silence_stop_time == pytest.approx(
        1.9 + limit / scale, abs=0.2 + WATCHDOG_SLACK / scale), seen
    assert wire.status == "completed"      # steered again to the end once it came back


@pytest.mark.slow
def test_a_single_point_fix_is_not_steered_on():
    wire, summary = run_loopback(SCENARIO, _tracker(),
                                 options=WireSimOptions(time_scale=0.0, fix_indicator=1))
    # No usable pose ever: every tick is a stop, and the board never got a steering command
    # (the robot, left on its initial wheel angle, leaves the path in the turn).
    assert summary.statuses["stop"] == summary.reasons["no-pose"] == summary.ticks > 0
    assert math.isnan(wire.stop_time) and wire.status == "diverged"


@pytest.mark.slow
def test_sigterm_leaves_the_steering_at_zero_and_the_log_complete(tmp_path):
    board = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    board.bind(("127.0.0.1", 0))
    board.settimeout(0.05)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        gnss_port = probe.getsockname()[1]
    log = tmp_path / "drive.csv"
    command = [sys.executable, "-m", "hitchtrack.cli", "drive", "--gnss",
               f"udp://127.0.0.1:{gnss_port}", "--steer",
               f"aog-udp://127.0.0.1:{board.getsockname()[1]}", "--mount", "RR",
               "--controller", "predictive", "--log", str(log), "--max-time", "60"]
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    process = subprocess.Popen(command, env=environment, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE)
    received = []
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not received:  # the loop is up: its first stops
        try:
            received.append(board.recv(100))
        except TimeoutError:
            continue
    process.send_signal(signal.SIGTERM)
    process.wait(timeout=30)
    while True:
        try:
            received.append(board.recv(100))
        except TimeoutError:
            break
    board.close()
    assert process.returncode == 0, process.stderr.read()
    last = decode_commands("aog-udp", received[-1])[0]
    assert last.engaged is False and last.steering == 0.0
    assert log.read_text().splitlines()[-1].startswith("# end: signal")


def test_the_robot_compiles_its_loop_before_it_waits_for_the_guidance(monkeypatch):
    # Compiled on its first tick instead, the robot would answer nothing for seconds while
    # the guidance's watchdog queued stops (a fresh install's first robot-sim).
    from hitchtrack.simulation import PlantRun
    from hitchtrack.wire.links import SteerServer
    from hitchtrack.wire.loop import robot_frame
    from hitchtrack.wire.sim import robot_sim

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    board = SteerServer(f"aog-udp://127.0.0.1:{port}")
    peers_when_warmed = []
    monkeypatch.setattr(PlantRun, "warm", lambda self: peers_when_warmed.append(board.peer))
    try:
        run = robot_sim(SCENARIO, object(), board, frame=robot_frame(PATH),
                        options=WireSimOptions(connect_timeout=0.05))
    finally:
        board.close()
    assert run.status == "no-guidance" and peers_when_warmed == [None]
