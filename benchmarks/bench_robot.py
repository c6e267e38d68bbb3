"""hitchtrack on the wire: robot-sim ↔ drive over 127.0.0.1, against the same run in-process.

``python benchmarks/bench_robot.py [--quick]``. The loop runs as its own process
(``hitchtrack drive``), the simulated robot (``hitchtrack.wire.sim.robot_sim``) in this one;
validation path, RR mount, preview controller, GNSS at 10 Hz, AgOpenGPS PGN 254 / 253. Targets,
printed OK / SLOW:

* in real time over UDP: the implement error statistics (median, IQR, RMSE, max) within 1 mm of
  the same run in-process (``simulate_tracked``), and the latency from sending an epoch to
  receiving its steering datagram p99 ≤ 5 ms;
* with 5 % of the datagrams lost and 5 % reordered, each way: the worst error grows by ≤ 5 mm;
* a 1 s GNSS silence: a stop command with zero steering within the supervisor's
  ``gnss_timeout`` (+ one 0.1 s period);
* the serial path (a pty pair, the loop reading it with pyserial) gives the same run as UDP.

``--quick`` runs the real-time run lock-step (the robot waits for each command instead of
keeping time: a check that it runs; the latency is still measured on the wire).
"""

from __future__ import annotations

import argparse
import math
import os
import socket
import subprocess
import sys
import time
import tty

import numpy as np

from hitchtrack.controllers.registry import make_controller
from hitchtrack.experiments.analyses.metrics import summarize_errors
from hitchtrack.params import mount
from hitchtrack.paths import validation_path
from hitchtrack.runtime import SupervisorParams, Tracker
from hitchtrack.simulation import Scenario
from hitchtrack.simulation.tracked import simulate_tracked
from hitchtrack.wire.links import Impairment, SerialGnssOutput, SteerServer, UdpGnssOutput
from hitchtrack.wire.loop import robot_frame
from hitchtrack.wire.sim import WireSimOptions, robot_sim

STATS_TARGET = 1e-3
LATENCY_P99_TARGET = 5e-3
LOSS_GROWTH_TARGET = 5e-3
SAME_RUN_TARGET = 1e-9
CONTROLLER = "preview"
MOUNT = "RR"


def _verdict(ok: bool) -> str:
    return "OK" if ok else "SLOW"


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _stats(trace, path) -> np.ndarray:
    summary = summarize_errors(trace.implement_s, trace.implement_error, path)
    return np.array([summary.median, summary.iqr, summary.rmse, summary.max])


def udp_floor(count: int = 300, period: float = 0.1) -> tuple[float, float]:
    """p50 and p99 [s] of a bare UDP ping-pong between two processes at ``period``: the floor
    of any latency between two processes on this machine (its load included)."""
    import select

    here = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    there = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    here.bind(("127.0.0.1", 0))
    there.bind(("127.0.0.1", 0))
    child = os.fork()
    if child == 0:  # the echo
        for _ in range(count):
            if select.select([there], [], [], 5.0)[0]:
                data, sender = there.recvfrom(64)
                there.sendto(data, sender)
        os._exit(0)
    times = []
    for _ in range(count):
        start = time.perf_counter()
        here.sendto(b"x", there.getsockname())
        if select.select([here], [], [], 5.0)[0]:
            here.recv(64)
            times.append(time.perf_counter() - start)
        time.sleep(period)
    os.waitpid(child, 0)
    here.close()
    there.close()
    p50, p99 = np.percentile(times, [50, 99])
    return float(p50), float(p99)


def wire_run(scenario: Scenario, options: WireSimOptions, *, serial: bool = False,
             loss: dict[str, float] | None = None):
    """One run: ``hitchtrack drive`` in a process, the robot here; returns the robot's side."""
    steer_port = _free_port()
    steer_url = f"aog-udp://127.0.0.1:{steer_port}"
    impair = ({"impair_in": Impairment(**loss, seed=1), "impair_out": Impairment(**loss, seed=2)}
              if loss else {})
    board = SteerServer(steer_url, **impair)
    master = slave = -1
    if serial:
        master, slave = os.openpty()
        tty.setraw(slave)
        gnss_url = f"serial://{os.ttyname(slave)}"
        gnss = SerialGnssOutput(fd=master)
    else:
        port = _free_port()
        gnss_url = f"udp://127.0.0.1:{port}"
        gnss = UdpGnssOutput("127.0.0.1", port,
                             impairment=Impairment(**loss, seed=3) if loss else None)
    command = [sys.executable, "-m", "hitchtrack.cli", "drive", "--gnss", gnss_url, "--steer",
               steer_url, "--mount", MOUNT, "--controller", CONTROLLER, "--idle-exit", "1.5",
               "--max-time", "900"]
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    process = subprocess.Popen(command, env=environment, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        run = robot_sim(scenario, gnss, board, frame=robot_frame(scenario.path),
                        options=options)
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
        board.close()
        gnss.close()
        for fd in (master, slave):
            if fd >= 0:
                os.close(fd)
    if process.returncode != 0:
        raise RuntimeError(f"hitchtrack drive failed: {err}")
    return run, out.strip()


def main(argv: list[str] | None = None) -> None:
    """Run the wire benchmarks and print OK / SLOW."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="lock-step instead of real time for the main run")
    options = parser.parse_args(argv)
    path = validation_path()
    implement = mount(MOUNT)
    scenario = Scenario(path=path, implement=implement)
    print(f"hitchtrack on the wire: {CONTROLLER}, {MOUNT}, validation path, 10 Hz, aog-udp, "
          f"drive in its own process ({os.cpu_count()} CPUs)")
    start = time.perf_counter()
    reference = simulate_tracked(scenario, Tracker(path, make_controller(CONTROLLER, implement,
                                                                         path=path)))
    expected = _stats(reference.result.trace, path)
    print(f"in-process       median/IQR/RMSE/max {expected.round(5)} m "
          f"({time.perf_counter() - start:.1f} s)")
    lockstep = WireSimOptions(time_scale=0.0, reply_timeout=0.5, connect_timeout=120.0)
    real_time = WireSimOptions(time_scale=0.0 if options.quick else 1.0, reply_timeout=0.05,
                               connect_timeout=120.0)

    start = time.perf_counter()
    run, said = wire_run(scenario, real_time)
    got = _stats(run.trace, path)
    gap = float(np.max(np.abs(got - expected)))
    p50, p99, worst = (np.percentile(run.latency, [50, 99, 100]) if run.latency.size
                       else (math.nan,) * 3)
    mode = "lock-step" if options.quick else "real time"
    print(f"UDP, {mode:<9}  {run.status}, {run.ticks} epochs ({run.unanswered} unanswered) in "
          f"{time.perf_counter() - start:.1f} s; median/IQR/RMSE/max {got.round(5)} m, largest "
          f"difference {gap * 1e3:.3f} mm   [{_verdict(gap <= STATS_TARGET)}: <= 1 mm]")
    print(f"                 epoch -> steering datagram: median {p50 * 1e3:.2f} ms, p99 "
          f"{p99 * 1e3:.2f} ms, max {worst * 1e3:.2f} ms   "
          f"[{_verdict(p99 <= LATENCY_P99_TARGET)}: p99 <= 5 ms]")
    print(f"                 {said.splitlines()[-1] if said else ''}")
    floor50, floor99 = udp_floor(100 if options.quick else 300)
    print(f"                 for scale, a bare UDP ping-pong between two processes here: "
          f"median {floor50 * 1e3:.2f} ms, p99 {floor99 * 1e3:.2f} ms")

    udp, _ = wire_run(scenario, lockstep)
    serial, _ = wire_run(scenario, lockstep, serial=True)
    size = min(udp.trace.time.size, serial.trace.time.size)
    same = (float(np.max(np.abs(udp.trace.implement_error[:size]
                                - serial.trace.implement_error[:size])))
            if udp.trace.time.size == serial.trace.time.size else math.inf)
    print(f"serial (pty)     {serial.status}, {serial.ticks} epochs; largest difference from "
          f"the UDP run {same:.3g} m   [{_verdict(same <= SAME_RUN_TARGET)}: the same run]")

    lossy, _ = wire_run(scenario, WireSimOptions(time_scale=0.0, reply_timeout=0.05,
                                                 connect_timeout=120.0),
                        loss={"loss": 0.05, "reorder": 0.05})
    lossy_stats = _stats(lossy.trace, path)
    growth = float(lossy_stats[3] - expected[3])
    print(f"5 % loss+reorder {lossy.status}, {lossy.unanswered} epochs unanswered; worst error "
          f"{lossy_stats[3] * 1e3:.2f} mm against {expected[3] * 1e3:.2f} mm: "
          f"+{growth * 1e3:.2f} mm   [{_verdict(growth <= LOSS_GROWTH_TARGET)}: <= 5 mm]")

    threshold = SupervisorParams().gnss_timeout + SupervisorParams().nominal_period
    silent, _ = wire_run(scenario, WireSimOptions(time_scale=1.0, gnss_silence=(5.0, 1.0),
                                                  connect_timeout=120.0))
    ok = (silent.status == "stopped" and silent.stop_after_silence <= threshold
          and silent.stop_steering == 0.0)
    print(f"1 s GNSS silence {silent.status} {silent.stop_after_silence:.3f} s after the first "
          f"missing epoch, steering {silent.stop_steering:g} rad   [{_verdict(ok)}: stop within "
          f"{threshold:g} s, zero steering]")


if __name__ == "__main__":
    main()
