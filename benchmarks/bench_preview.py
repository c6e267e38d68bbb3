"""Step cost of the preview controller, in the tracker and alone, beside the MPC (issue #8).

``python benchmarks/bench_preview.py [--steps N] [--mpc-steps M] [--mounts ...] [--json FILE]``
(defaults 2·10⁵ steps per preview row, 2 000 per MPC row, the four mounts).

Inputs: for each mount, a recorded closed-loop run of the preview controller itself on the
validation path (10 Hz, sideslip observer; ``recording.py``), replayed in a loop (each lap
starts from a reset, so its first step searches the whole path). Rows, per mount:

* ``tracker+preview``: ``Tracker.step`` with the preview controller, the runtime path
  (projection, observer, law, supervisor, the law's own path look-ups);
* ``preview.step``: ``Preview.step`` alone, on the ``Observation``\\ s the tracker built in
  one lap of that replay;
* ``tracker+preview-adaptive``, ``preview-adaptive.step``: the same two with the adapting
  preview controller (``controllers.parameter_sets.ADAPTIVE_PREVIEW``: the steering lag and
  dead time estimated online), on the same recording;
* ``mpc.step``: the lag-aware MPC (``MPC_PRESETS["expe3-actuator"]``) on the same
  observations, for comparison (fewer steps: it solves an NLP each tick).

Every call is timed alone with ``time.perf_counter_ns`` (wall clock), after a warm-up lap
(numba compilation, first-call caches), with the garbage collector disabled during the timed
loop. The thread's CPU time (``time.thread_time_ns``, read outside the wall-clock window) is
reported too: its tail leaves out the OS's preemptions. Targets for the preview rows, printed
OK / SLOW on the wall clock and never asserted in the unit tests (issue #8: "Step cost
(runtime, including its path look-ups): median ≤ 50 µs in Python, p99.9 ≤ 3× the median"):

* median ≤ 50 µs (≤ 40 µs for ``tracker+preview-adaptive``);
* 99.9th percentile ≤ 3 × the median.

The MPC rows have no target; the speed-up factor is the MPC's median over the preview's.
Only the public API is used (``Preview(params, implement=, vehicle=, path=)``, ``.step``,
``Tracker``), so the script does not depend on the controller's internals.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import recording
from recording import Tick

from hitchtrack.controllers import Preview
from hitchtrack.controllers.parameter_sets import ADAPTIVE_PREVIEW
from hitchtrack.params import MOUNTS, ImplementPoint
from hitchtrack.paths import validation_path
from hitchtrack.runtime import Tracker
from hitchtrack.types import Command, Observation

MEDIAN_TARGET_US = 50.0
#: Median target of the tracker with the adapting preview controller [µs].
ADAPTIVE_MEDIAN_TARGET_US = 40.0
TAIL_FACTOR = 3.0
DEFAULT_STEPS = 200_000
DEFAULT_MPC_STEPS = 2_000
MPC_PRESET = "expe3-actuator"
#: Steps of the MPC run untimed before its timed loop (its solver is built with the object).
MPC_WARMUP = 20
#: Row names, in the order they are printed and written.
ROWS = ("tracker+preview", "preview.step", "tracker+preview-adaptive",
        "preview-adaptive.step", "mpc.step")
#: The preview rows and their median targets [µs].
PREVIEW_TARGETS = {"tracker+preview": MEDIAN_TARGET_US, "preview.step": MEDIAN_TARGET_US,
                   "tracker+preview-adaptive": ADAPTIVE_MEDIAN_TARGET_US,
                   "preview-adaptive.step": MEDIAN_TARGET_US}
#: Keys of every row's summary (:func:`summarize`).
SUMMARY_KEYS = ("steps", "median_us", "p99_us", "p999_us", "max_us", "tail_ratio")


def summarize(samples_ns: Sequence[int] | np.ndarray) -> dict[str, float]:
    """Median, 99th and 99.9th percentiles (linear interpolation) and max of ``samples_ns`` in
    µs, their count, and the ratio p99.9 / median."""
    micro = np.asarray(samples_ns, dtype=float) / 1e3
    if micro.size == 0:
        raise ValueError("no samples to summarize")
    median, p99, p999 = (float(v) for v in np.percentile(micro, [50.0, 99.0, 99.9]))
    return {"steps": int(micro.size), "median_us": median, "p99_us": p99, "p999_us": p999,
            "max_us": float(micro.max()),
            "tail_ratio": p999 / median if median > 0.0 else float("inf")}


def verdicts(summary: dict[str, float], target: float = MEDIAN_TARGET_US) -> dict[str, bool]:
    """Whether ``summary`` meets issue #8's targets (median ≤ ``target`` [µs], and tail
    against the median)."""
    return {"median_ok": summary["median_us"] <= target,
            "tail_ok": summary["p999_us"] <= TAIL_FACTOR * summary["median_us"]}


class ObservationRecorder:
    """A controller that keeps every ``Observation`` it is given and passes it on to
    ``controller`` (so that the tracker's observations can be replayed to a controller alone).
    """

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.implement = controller.implement
        self.vehicle = controller.vehicle
        self.preview_distance = controller.preview_distance
        self.observations: list[Observation] = []

    def reset(self) -> None:
        self.controller.reset()

    def step(self, observation: Observation) -> Command:
        self.observations.append(observation)
        return self.controller.step(observation)  # type: ignore[no-any-return]


def time_calls(step: Callable[..., Any], arguments: Sequence[tuple[Any, ...]], steps: int,
               reset: Callable[[], None]) -> tuple[list[int], list[int], Counter[str]]:
    """Call ``step(*args)`` for ``args`` in ``arguments``, lap after lap (``reset()`` before
    each), ``steps`` times; the wall-clock and thread CPU time of each call [ns] and the
    count of the results' ``status``. The garbage collector is off during the loop."""
    wall = [0] * steps
    cpu = [0] * steps
    statuses: Counter[str] = Counter()
    clock = time.perf_counter_ns
    cpu_clock = time.thread_time_ns
    k = 0
    gc.collect()
    gc.disable()
    try:
        while k < steps:
            reset()  # untimed
            for args in arguments:
                if k == steps:
                    break
                cpu_start = cpu_clock()
                start = clock()
                result = step(*args)
                end = clock()
                cpu[k] = cpu_clock() - cpu_start
                wall[k] = end - start
                statuses[result.status] += 1
                k += 1
    finally:
        gc.enable()
    return wall, cpu, statuses


def measure(step: Callable[..., Any], arguments: Sequence[tuple[Any, ...]], steps: int,
            reset: Callable[[], None], warmup: int) -> dict[str, Any]:
    """Warm up (``warmup`` untimed calls), then time ``steps`` calls: their summary, the
    CPU-time summary (``"cpu"``) and the statuses."""
    if warmup:
        time_calls(step, arguments, warmup, reset)
    wall, cpu, statuses = time_calls(step, arguments, steps, reset)
    row: dict[str, Any] = summarize(wall)
    row["cpu"] = summarize(cpu)
    row["statuses"] = dict(statuses)
    return row


def _mpc_factory() -> Callable[[ImplementPoint], Any] | None:
    """The lag-aware MPC's constructor for a mount, or None without CasADi."""
    try:
        import casadi  # noqa: F401

        from hitchtrack.controllers.mpc import MPC, MPC_PRESETS
    except ImportError:
        return None
    return lambda implement: MPC(MPC_PRESETS[MPC_PRESET], implement=implement,
                                 path=validation_path())


def bench_mount(name: str, steps: int, mpc_steps: int,
                mpc: Callable[[ImplementPoint], Any] | None) -> dict[str, Any]:
    """The three rows of one mount (``mpc.step`` None when not run)."""
    implement = MOUNTS[name]
    path = validation_path()
    run: list[Tick] = recording.recorded_run(Preview(implement=implement, path=path), implement)
    lap = len(run)

    tracker = Tracker(path, Preview(implement=implement, path=path))
    rows: dict[str, Any] = {"recording_ticks": lap}
    rows["tracker+preview"] = measure(tracker.step, run, steps, tracker.reset, warmup=lap)

    recorder = ObservationRecorder(Preview(implement=implement, path=path))
    replay = Tracker(path, recorder)
    for tick in run:
        replay.step(*tick)
    observations = [(o,) for o in recorder.observations]
    preview = Preview(implement=implement, path=path)
    rows["preview.step"] = measure(preview.step, observations, steps, preview.reset,
                                   warmup=len(observations))
    rows["observations"] = len(observations)

    adaptive = Tracker(path, Preview(ADAPTIVE_PREVIEW, implement=implement, path=path))
    rows["tracker+preview-adaptive"] = measure(adaptive.step, run, steps, adaptive.reset,
                                               warmup=lap)
    alone = Preview(ADAPTIVE_PREVIEW, implement=implement, path=path)
    rows["preview-adaptive.step"] = measure(alone.step, observations, steps, alone.reset,
                                            warmup=len(observations))

    if mpc is not None and mpc_steps > 0:
        controller = mpc(implement)
        rows["mpc.step"] = measure(controller.step, observations, mpc_steps, controller.reset,
                                   warmup=min(MPC_WARMUP, len(observations)))
        mpc_median = rows["mpc.step"]["median_us"]
        rows["speedup"] = {row: mpc_median / rows[row]["median_us"]
                           for row in ("tracker+preview", "preview.step")}
    else:
        rows["mpc.step"] = None
        rows["speedup"] = None
    for row, target in PREVIEW_TARGETS.items():
        rows[row].update(verdicts(rows[row], target))
    return rows


def _ok(flag: bool) -> str:
    return "OK" if flag else "SLOW"


def _print_row(mount: str, row: str, values: dict[str, Any], extra: str) -> None:
    cpu = values["cpu"]
    print(f"{mount:<3} {row:<24} {values['steps']:>8d} {values['median_us']:9.1f} "
          f"{values['p99_us']:9.1f} {values['p999_us']:9.1f} {values['max_us']:10.1f} "
          f"{values['tail_ratio']:7.2f} {cpu['median_us']:9.1f} {cpu['p999_us']:9.1f}   {extra}",
          flush=True)


def report(mount: str, rows: dict[str, Any]) -> None:
    """Print the rows of one mount."""
    for row, target in PREVIEW_TARGETS.items():
        values = rows[row]
        _print_row(mount, row, values,
                   f"[{_ok(values['median_ok'])}: median <= {target:g} µs; "
                   f"{_ok(values['tail_ok'])}: p99.9 <= {TAIL_FACTOR:g} x median]")
    if rows["mpc.step"] is not None:
        speedup = rows["speedup"]
        _print_row(mount, "mpc.step", rows["mpc.step"],
                   f"(comparison) preview.step {speedup['preview.step']:.0f}x faster, "
                   f"tracker+preview {speedup['tracker+preview']:.0f}x faster")


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark; print the table, write ``--json`` if asked, return the numbers."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--steps", type=int, default=DEFAULT_STEPS,
                        help=f"steps timed per preview row and mount ({DEFAULT_STEPS})")
    parser.add_argument("--mpc-steps", type=int, default=DEFAULT_MPC_STEPS,
                        help=f"steps timed per MPC row and mount ({DEFAULT_MPC_STEPS}; 0: no "
                             "MPC rows)")
    parser.add_argument("--mounts", nargs="+", default=list(MOUNTS), choices=list(MOUNTS),
                        help="mounts to run (all four)")
    parser.add_argument("--json", metavar="FILE", help="write every number to FILE")
    options = parser.parse_args(argv)
    if options.steps < 1:
        parser.error(f"--steps must be >= 1, got {options.steps}")
    if options.mpc_steps < 0:
        parser.error(f"--mpc-steps must be >= 0, got {options.mpc_steps}")
    mpc = _mpc_factory() if options.mpc_steps > 0 else None

    print(f"preview step cost on {os.cpu_count()} CPU(s), Python {sys.version.split()[0]}: "
          "wall clock per call (time.perf_counter_ns), garbage collector disabled during the "
          "timed loops, after a warm-up lap; CPU = the thread's CPU time")
    if options.mpc_steps > 0 and mpc is None:
        print("mpc.step rows skipped: the mpc extra (CasADi) is not installed")
    print(f"{'':<3} {'row':<24} {'steps':>8} {'median':>9} {'p99':>9} {'p99.9':>9} "
          f"{'max':>10} {'p99.9/':>7} {'CPU med':>9} {'CPU p99.9':>9}")
    print(f"{'':<3} {'':<24} {'':>8} {'µs':>9} {'µs':>9} {'µs':>9} {'µs':>10} "
          f"{'median':>7} {'µs':>9} {'µs':>9}")
    results: dict[str, Any] = {}
    for name in options.mounts:
        results[name] = bench_mount(name, options.steps, options.mpc_steps, mpc)
        report(name, results[name])
    numbers: dict[str, Any] = {
        "benchmark": "bench_preview",
        "python": sys.version.split()[0],
        "cpu_count": os.cpu_count(),
        "clock": "time.perf_counter_ns",
        "gc_disabled_during_timing": True,
        "targets": {"median_us": MEDIAN_TARGET_US, "tail_factor": TAIL_FACTOR},
        "steps": options.steps,
        "mpc_steps": options.mpc_steps,
        "mpc_preset": MPC_PRESET,
        "mounts": results,
    }
    if options.json:
        with open(options.json, "w", encoding="utf-8") as stream:
            json.dump(numbers, stream, indent=2)
            stream.write("\n")
        print(f"numbers written to {options.json}")
    return numbers


if __name__ == "__main__":
    main()
