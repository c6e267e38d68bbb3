"""hitchtrack's speed and memory benchmarks: ``python benchmarks/run.py``.

Targets (checked here, printed as OK / SLOW, never asserted in the unit tests):

* a controller step (backstepping, predictive) under 25 µs, and 1000 steps holding under
  4 KiB of traced memory at their peak (nothing accumulates);
* one 100 m closed-loop run (100 Hz plant, 10 Hz controller) under 2 s;
* ``hitchtrack compare`` (8 runs, no figure) under 20 s.

Path projection timings come from ``benchmarks/bench_paths.py``.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
import tracemalloc

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_paths

from hitchtrack.controllers import (
    PREDICTIVE_PRESETS,
    Backstepping,
    Predictive,
)
from hitchtrack.experiments import compare
from hitchtrack.params import mount
from hitchtrack.paths import validation_path
from hitchtrack.simulation import Scenario, simulate
from hitchtrack.types import Observation

STEP_TARGET_US = 25.0
STEP_MEMORY_TARGET = 4096
RUN_TARGET_S = 2.0
COMPARE_TARGET_S = 20.0


def _verdict(ok: bool) -> str:
    return "OK" if ok else "SLOW"


def observations(count: int, seed: int = 0) -> list[Observation]:
    """Random finite observations around a path."""
    rng = np.random.default_rng(seed)
    return [
        Observation(lateral_error=float(rng.normal(0, 0.3)),
                    heading_error=float(rng.normal(0, 0.1)),
                    curvature=float(rng.uniform(-0.12, 0.12)),
                    curvature_ahead=float(rng.uniform(-0.12, 0.12)), speed=1.0,
                    steering=float(rng.uniform(-0.3, 0.3)),
                    sideslip_rear=float(rng.normal(0, 0.02)),
                    sideslip_front=float(rng.normal(0, 0.02)))
        for _ in range(count)
    ]


def bench_controller_step() -> None:
    """µs and bytes allocated per ``step`` call."""
    obs = observations(5000)
    for name, controller in (
        ("backstepping", Backstepping(implement=mount("RR"))),
        ("predictive", Predictive(PREDICTIVE_PRESETS["simulation"], implement=mount("RR"))),
    ):
        for o in obs[:200]:
            controller.step(o)
        timings = []
        for _ in range(5):
            start = time.perf_counter()
            for o in obs:
                controller.step(o)
            timings.append((time.perf_counter() - start) / len(obs) * 1e6)
        tracemalloc.start()
        for o in obs[:1000]:
            controller.step(o)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        best = min(timings)
        median = statistics.median(timings)
        print(f"controller step  {name:<13} {best:8.1f} µs (median {median:.1f})"
              f"  peak traced memory over 1000 steps {peak:6d} B   "
              f"[{_verdict(best < STEP_TARGET_US and peak < STEP_MEMORY_TARGET)}: "
              f"< {STEP_TARGET_US:g} µs, < {STEP_MEMORY_TARGET} B]")


def bench_run() -> None:
    """Wall time of one closed-loop run on the validation path."""
    path = validation_path()
    for name, controller in (
        ("backstepping", Backstepping(implement=mount("FL"))),
        ("predictive", Predictive(PREDICTIVE_PRESETS["simulation"], implement=mount("FL"))),
    ):
        scenario = Scenario(path=path, implement=mount("FL"))
        times = []
        for _ in range(3):
            result = simulate(scenario, controller)
            times.append(result.wall_seconds)
        steps = result.trace.time.size
        best = min(times)
        print(f"simulated run    {name:<13} {best:8.2f} s for {path.length:.0f} m "
              f"({steps} plant steps, {best / steps * 1e6:.1f} µs/step)   "
              f"[{_verdict(best < RUN_TARGET_S)}: < {RUN_TARGET_S:g} s]")


def bench_compare() -> None:
    """Wall time of the default comparison."""
    start = time.perf_counter()
    compare()
    elapsed = time.perf_counter() - start
    print(f"hitchtrack compare (8 runs)     {elapsed:8.2f} s   "
          f"[{_verdict(elapsed < COMPARE_TARGET_S)}: < {COMPARE_TARGET_S:g} s]")


def main() -> None:
    """Run every benchmark and print the results."""
    print(f"hitchtrack benchmarks on {os.cpu_count()} CPU(s), Python {sys.version.split()[0]}")
    bench_controller_step()
    bench_run()
    bench_compare()
    print()
    bench_paths.main()


if __name__ == "__main__":
    main()
