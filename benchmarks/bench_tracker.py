"""The tracker's step cost, its memory over many steps, and a fuzz run of bad measurements.

``python benchmarks/bench_tracker.py [--steps N] [--fuzz N]`` (defaults 10⁶ and 10⁵). Targets,
printed OK / SLOW (FAIL for the fuzz counts), never asserted in the unit tests:

* ``Tracker.step`` (projection, observer, law, supervisor) on a recorded closed-loop run of the
  predictive law (RR mount, validation path, 10 Hz): median ≤ 30 µs, 99.9th percentile ≤ 3 ×
  the median; with the coordinated side-shift controller beside the law: median ≤ 50 µs;
* no growth of memory over 10⁶ steps: resident memory after the first 10⁵ steps and at the
  end differ by less than 1 MiB;
* the first ``Tracker.step`` in a fresh process (numba's cache already written), measured in
  a subprocess: ≤ 50 ms (the constructor warms the compiled kernels; a 10 Hz loop must not
  miss its first ticks);
* 10⁵ random measurements, finite and not (NaN, ±inf, huge values, wrong types, stale and
  lost fixes, time going backwards), many near the laws' singularities (heading error near
  ±π/2, curvature near 1/|I|, speed near 0): 0 NaN or infinite commands, 0 exceptions out of
  ``Tracker.step`` and 0 internal errors.
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import sys
import time
from collections import Counter

import numpy as np
import recording
from recording import Tick

from hitchtrack.controllers import PREDICTIVE_PRESETS, Backstepping, Predictive
from hitchtrack.controllers.side_shift import ShiftController
from hitchtrack.models.side_shift import SIDE_SHIFTS
from hitchtrack.params import ALPO, mount
from hitchtrack.paths import Arc, Path, Straight, validation_path
from hitchtrack.runtime import FIX_QUALITIES, GnssFix, Tracker

MEDIAN_TARGET_US = 30.0
#: The tracker step with a side-shift controller: median [µs].
SHIFT_MEDIAN_TARGET_US = 50.0
TAIL_FACTOR = 3.0
MEMORY_TARGET = 1024 * 1024
#: FL's lever arm is 2.06 m: the first arc sits just inside H5, the second just outside.
NEAR_SINGULAR = Path.from_segments([Straight(6.0), Arc(radius=2.1, angle=1.5), Straight(4.0),
                                    Arc(radius=-2.0, angle=1.0), Straight(6.0)])


def _verdict(ok: bool, bad: str = "SLOW") -> str:
    return "OK" if ok else bad


def recorded_run() -> list[Tick]:
    """(x, y, heading, speed, steering, t, yaw rate) at 10 Hz of a simulated run (RR, observer)."""
    implement = mount("RR")
    return recording.recorded_run(Predictive(PREDICTIVE_PRESETS["simulation"],
                                             implement=implement), implement)


def _resident_bytes() -> int:
    try:
        with open("/proc/self/statm", encoding="ascii") as stream:
            return int(stream.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:  # not Linux: peak resident memory instead
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def bench_step(steps: int, shift: str | None = None) -> dict[str, float]:
    """Per-step cost and memory of ``Tracker.step`` over ``steps`` steps of a recorded run.

    ``shift``: with that side-shift controller on the default frame (the frame sensor reads
    0, the recorded run's frame being centred); its target is SHIFT_MEDIAN_TARGET_US.
    """
    run = recorded_run()
    path = validation_path()
    shifter = None
    if shift is not None:
        shifter = ShiftController(shift, implement=mount("RR"), shift=SIDE_SHIFTS["default"],
                                  path=path)
    tracker = Tracker(path, Predictive(PREDICTIVE_PRESETS["simulation"], implement=mount("RR")),
                      shift=shifter)
    target = MEDIAN_TARGET_US if shift is None else SHIFT_MEDIAN_TARGET_US
    label = "tracker step" if shift is None else f"+ {shift}"
    # Written now, so that their pages do not count as growth.
    seconds = np.ones(steps)
    cpu_seconds = np.ones(steps)
    clock = time.perf_counter
    cpu_clock = time.thread_time
    statuses: Counter[str] = Counter()
    early = steps // 10
    memory_early = 0
    laps = 0
    k = 0
    gc.collect()
    while k < steps:
        tracker.reset()  # each lap starts a new run (its first step searches the whole path)
        offset = laps * 1000.0
        for x, y, heading, speed, steering, t, yaw in run:
            if k == steps:
                break
            cpu_start = cpu_clock()
            start = clock()
            command = tracker.step(x, y, heading, speed, steering, t + offset, yaw,
                                   shift=0.0 if shifter is not None else None)
            end = clock()
            cpu_seconds[k] = cpu_clock() - cpu_start
            seconds[k] = end - start
            statuses[command.status] += 1
            k += 1
            if k == early:
                memory_early = _resident_bytes()
        laps += 1
    memory_end = _resident_bytes()
    micro = seconds * 1e6
    median = float(np.median(micro))
    tail = float(np.percentile(micro, 99.9))
    cpu_micro = cpu_seconds * 1e6
    cpu_median = float(np.median(cpu_micro))
    cpu_tail = float(np.percentile(cpu_micro, 99.9))
    growth = memory_end - memory_early
    print(f"{label:16s} wall clock: median {median:6.1f} µs, p99 "
          f"{np.percentile(micro, 99):6.1f} µs, p99.9 {tail:6.1f} µs over {steps} steps "
          f"({laps} laps of a {len(run)}-tick run; statuses {dict(statuses)})   "
          f"[{_verdict(median <= target)}: median <= {target:g} µs; "
          f"{_verdict(tail <= TAIL_FACTOR * median)}: p99.9 <= {TAIL_FACTOR:g} x median]")
    print(f"{label:16s} CPU time of the thread (the OS's preemptions left out): median "
          f"{cpu_median:6.1f} µs, p99.9 {cpu_tail:6.1f} µs   "
          f"[{_verdict(cpu_tail <= TAIL_FACTOR * cpu_median)}: p99.9 <= {TAIL_FACTOR:g} x "
          "median]")
    print(f"tracker memory   resident {memory_early / 2**20:.1f} MiB after {early} steps, "
          f"{memory_end / 2**20:.1f} MiB after {steps}: growth {growth / 1024:.0f} KiB   "
          f"[{_verdict(growth < MEMORY_TARGET, 'GROWS')}: < {MEMORY_TARGET // 1024} KiB]")
    return {"median_us": median, "p999_us": tail, "cpu_median_us": cpu_median,
            "cpu_p999_us": cpu_tail, "memory_growth_bytes": float(growth)}


_SPECIALS: tuple[object, ...] = (math.nan, math.inf, -math.inf, 1e300, -1e300, 1e11, None, "x",
                                 True)


def _fuzzed(rng: np.random.Generator, path: Path, state: dict[str, float]) -> dict[str, object]:
    """One random measurement near ``path``, with random faults and near-singular values."""
    state["s"] += float(rng.normal(0.1, 0.3))
    if not -5.0 < state["s"] < path.length + 5.0:  # the robot is carried back to the start
        state["s"] = float(rng.uniform(-2.0, 2.0))
    s = state["s"]
    lateral = float(rng.choice([rng.normal(0.0, 0.3), rng.normal(0.0, 3.0),
                                rng.choice([-2.1, 2.1, -2.0, 2.0]) + rng.normal(0.0, 1e-3)]))
    point = path.position(s, lateral)
    heading_error = float(rng.choice([rng.normal(0.0, 0.2),
                                      rng.choice([-1.0, 1.0]) * (0.5 * math.pi
                                                                 + rng.normal(0.0, 1e-3)),
                                      rng.uniform(-math.pi, math.pi)]))
    draw = rng.random()
    t = state["t"]
    if draw < 0.9:
        t += 0.1
    elif draw < 0.95:
        t += rng.uniform(-1.0, 5.0)
    state["t"] = t
    values: dict[str, object] = {
        "x": float(point[0]), "y": float(point[1]),
        "heading": float(path.heading_at(s)) + heading_error,
        "speed": float(rng.choice([1.0, rng.normal(0.0, 0.01), rng.uniform(-2.0, 3.0)])),
        "steering": float(rng.uniform(-0.8, 0.8)), "t": t,
        "yaw_rate": None if rng.random() < 0.5 else float(rng.normal(0.0, 0.3)),
        "fix": None if rng.random() < 0.5 else GnssFix(
            time=t - float(rng.choice([0.0, 0.2, 2.0])),
            quality=str(rng.choice(FIX_QUALITIES)),
            accuracy=None if rng.random() < 0.5 else float(rng.exponential(0.05))),
    }
    for name in ("x", "y", "heading", "speed", "steering", "t", "yaw_rate"):
        if rng.random() < 0.04:
            values[name] = _SPECIALS[int(rng.integers(len(_SPECIALS)))]
    return values


def fuzz(count: int, seed: int = 0) -> dict[str, int]:
    """Feed ``count`` random measurements to trackers; count bad commands and exceptions."""
    rng = np.random.default_rng(seed)
    trackers = [
        (NEAR_SINGULAR, Tracker(NEAR_SINGULAR, Predictive(implement=mount("FL")))),
        (NEAR_SINGULAR, Tracker(NEAR_SINGULAR, Backstepping(implement=mount("FL")))),
        (validation_path(), Tracker(validation_path(), Predictive(implement=mount("RR")))),
    ]
    counts: Counter[str] = Counter()
    states = [{"s": 0.0, "t": 0.0} for _ in trackers]
    for index in range(count):
        which = index % len(trackers)
        path, tracker = trackers[which]
        values = _fuzzed(rng, path, states[which])
        try:
            command = tracker.step(**values)  # type: ignore[arg-type]
        except Exception:  # counted: the target is 0
            counts["exceptions"] += 1
            continue
        if not math.isfinite(command.steering):
            counts["non-finite commands"] += 1
        if abs(command.steering) > ALPO.max_steering:
            counts["out-of-range commands"] += 1
        if "internal-error" in command.reasons:
            counts["internal errors"] += 1
        counts[f"status {command.status}"] += 1
        if rng.random() < 0.002:
            tracker.reset()
    bad = (counts["exceptions"] + counts["non-finite commands"] + counts["out-of-range commands"]
           + counts["internal errors"])
    statuses = {key[7:]: value for key, value in sorted(counts.items())
                if key.startswith("status")}
    print(f"tracker fuzz     {count} measurements: {counts['exceptions']} exceptions, "
          f"{counts['non-finite commands']} NaN/inf commands, {counts['out-of-range commands']} "
          f"out of range, {counts['internal errors']} internal errors; statuses "
          f"{statuses}"
          f"   [{_verdict(bad == 0, 'FAIL')}: 0 of each]")
    return dict(counts)


FIRST_STEP_TARGET_MS = 50.0
#: Run in a fresh interpreter: construction and first step of the tracker, timed.
_FIRST_STEP = """
import time
from hitchtrack.controllers import Predictive
from hitchtrack.params import mount
from hitchtrack.paths import validation_path
from hitchtrack.runtime import Tracker
path = validation_path()
start = time.perf_counter()
tracker = Tracker(path, Predictive(implement=mount("RR")))
built = time.perf_counter()
tracker.step(1.0, 0.1, 0.0, 1.0, 0.0, 0.0)
stepped = time.perf_counter()
tracker.step(1.1, 0.1, 0.0, 1.0, 0.0, 0.1)
print(built - start, stepped - built, time.perf_counter() - stepped)
"""


def first_step(repeats: int = 3) -> dict[str, float]:
    """Cost of the construction and of the first two steps in fresh processes [s]."""
    import subprocess

    subprocess.run([sys.executable, "-c", _FIRST_STEP], check=True, capture_output=True)
    rows = []
    for _ in range(repeats):  # the first run above wrote numba's cache
        done = subprocess.run([sys.executable, "-c", _FIRST_STEP], check=True,
                              capture_output=True, text=True)
        rows.append([float(v) for v in done.stdout.split()])
    built, first, second = (max(column) for column in zip(*rows))
    print(f"tracker start    fresh process, worst of {repeats}: construction {built * 1e3:.0f} ms, "
          f"first step {first * 1e3:.2f} ms, second {second * 1e3:.2f} ms"
          f"   [{_verdict(first * 1e3 <= FIRST_STEP_TARGET_MS)}: first step "
          f"≤ {FIRST_STEP_TARGET_MS:.0f} ms]")
    return {"construction": built, "first_step": first, "second_step": second}


def main(argv: list[str] | None = None) -> None:
    """Run the tracker benchmarks."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="steps timed (10⁶)")
    parser.add_argument("--fuzz", type=int, default=100_000, help="fuzzed measurements (10⁵)")
    options = parser.parse_args(argv)
    print(f"tracker benchmarks on {os.cpu_count()} CPU(s), Python {sys.version.split()[0]}")
    first_step()
    bench_step(options.steps)
    bench_step(options.steps, shift="coordinated")
    fuzz(options.fuzz)


if __name__ == "__main__":
    main()
