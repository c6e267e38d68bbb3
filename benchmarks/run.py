"""hitchtrack's speed and memory benchmarks: ``python benchmarks/run.py``.

Targets (checked here, printed as OK / SLOW, never asserted in the unit tests):

* a step of a closed-form controller (backstepping, predictive, lateral servoing, Stanley) and
  an observer update under 25 µs; pure pursuit (path search) and the MPC (IPOPT) under 10 ms;
  200 steps holding under 64 KiB of traced memory at their peak (nothing accumulates);
* one 100 m closed-loop run (100 Hz plant, 10 Hz controller) under 2 s;
* ``hitchtrack compare`` (8 runs, no figure) under 20 s;
* the tuning grid search (``hitchtrack tune``'s engine) at least 5 training-path runs per second
  per worker for a closed-form controller (the full ``hitchtrack tune`` is 8 250 runs).

Path projection timings come from ``benchmarks/bench_paths.py`` (with the
time and peak memory of reading a 10⁵-point path file of each format), the batch engine's from
``benchmarks/bench_batch.py``, the tracking bound's (``hitchtrack bound``) from
``benchmarks/bench_bound.py``, the tracker's (step cost, memory over 10⁶ steps, fuzz
run) from ``benchmarks/bench_tracker.py``, the preview controller's (in the tracker and alone,
beside the MPC, issue #8) from ``benchmarks/bench_preview.py``, the robot on the wire
(``hitchtrack drive`` ↔ the simulated robot over 127.0.0.1: agreement with the in-process run,
latency, lossy wire, GNSS silence, serial path) from ``benchmarks/bench_robot.py``. Last,
``benchmarks/fuzz_paths.py`` reads 10⁴ fuzzed path files per format (CSV, GeoJSON, KML) and
``benchmarks/fuzz_robot.py`` feeds 10⁵ damaged GNSS messages and steering datagrams per input
through the loop: only clear errors, no crash or hang (the exit status is 1 otherwise).

``python benchmarks/run.py --quick`` gives small counts to the benchmarks that take counts (path
and wire fuzzing, tracker, preview controller) and runs the robot's wire lock-step instead of in
real time: a check that they run, not a measurement; the others run as usual.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import tracemalloc

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_batch
import bench_bound
import bench_paths
import bench_preview
import bench_robot
import bench_tracker
import fuzz_paths
import fuzz_robot

from hitchtrack.controllers import (
    PREDICTIVE_PRESETS,
    Backstepping,
    Predictive,
)
from hitchtrack.controllers.registry import CONTROLLERS, make_controller
from hitchtrack.experiments.studies.compare import compare
from hitchtrack.observers import SideslipObserver
from hitchtrack.params import mount
from hitchtrack.paths import validation_path
from hitchtrack.simulation import Scenario, simulate
from hitchtrack.types import Observation

STEP_TARGET_US = 25.0
SLOW_STEP_TARGET_US = 10_000.0
STEP_MEMORY_TARGET = 64 * 1024
#: Controllers held to the closed-form target; the others (solver, path search) to the slow one.
FAST_CONTROLLERS = ("backstepping", "predictive", "lateral-servoing", "stanley")
RUN_TARGET_S = 2.0
COMPARE_TARGET_S = 20.0
TUNING_TARGET_RUNS_PER_S = 5.0


def _verdict(ok: bool) -> str:
    return "OK" if ok else "SLOW"


def observations(count: int, seed: int = 0) -> list[Observation]:
    """Random finite observations around the validation path (with their abscissa)."""
    rng = np.random.default_rng(seed)
    path = validation_path()
    result = []
    for _ in range(count):
        s = float(rng.uniform(0.0, path.length))
        result.append(Observation(
            lateral_error=float(rng.normal(0, 0.3)), heading_error=float(rng.normal(0, 0.1)),
            curvature=float(path.curvature_at(s)), curvature_ahead=float(path.curvature_at(s + 3)),
            speed=1.0, steering=float(rng.uniform(-0.3, 0.3)),
            sideslip_rear=float(rng.normal(0, 0.02)), sideslip_front=float(rng.normal(0, 0.02)),
            arc_length=s))
    return result


def _time_steps(step, obs: list[Observation]) -> tuple[float, float, int]:
    """Best and median µs per call of ``step`` over ``obs``, and the traced peak memory [B]."""
    for o in obs[:50]:
        step(o)
    timings = []
    for _ in range(5):
        start = time.perf_counter()
        for o in obs:
            step(o)
        timings.append((time.perf_counter() - start) / len(obs) * 1e6)
    tracemalloc.start()
    for o in obs[:200]:
        step(o)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return min(timings), statistics.median(timings), peak


def bench_controller_step() -> None:
    """µs and traced memory per ``step`` call of every controller, and per observer update."""
    path = validation_path()
    names = [name for name in CONTROLLERS if name != "mpc"]
    try:
        import casadi  # noqa: F401

        names.append("mpc")
    except ImportError:
        print("controller step  mpc           skipped: the mpc extra (CasADi) is not installed")
    for name in names:
        controller = make_controller(name, mount("RR"), path=path)
        count = 300 if name == "mpc" else 3000
        best, median, peak = _time_steps(controller.step, observations(count))
        target = STEP_TARGET_US if name in FAST_CONTROLLERS else SLOW_STEP_TARGET_US
        ok = best < target and peak < STEP_MEMORY_TARGET
        print(f"controller step  {name:<17} {best:9.1f} µs (median {median:.1f})"
              f"  peak traced memory over 200 steps {peak:7d} B   "
              f"[{_verdict(ok)}: < {target:g} µs, < {STEP_MEMORY_TARGET} B]")
    observer = SideslipObserver()
    best, median, peak = _time_steps(lambda o: observer.update(o, 0.1, (0.0, 0.0)),
                                     observations(3000))
    ok = best < STEP_TARGET_US and peak < STEP_MEMORY_TARGET
    print(f"observer update  {'observer':<17} {best:9.1f} µs (median {median:.1f})"
          f"  peak traced memory over 200 steps {peak:7d} B   "
          f"[{_verdict(ok)}: < {STEP_TARGET_US:g} µs, < {STEP_MEMORY_TARGET} B]")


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


def bench_tuning() -> None:
    """Throughput of the grid search on the five training paths, one worker."""
    from hitchtrack.experiments.running.grid_search import grid_search
    from hitchtrack.params import terrain

    grid = {"heading_gain": (0.6, 1.0, 1.5, 2.5)}
    start = time.perf_counter()
    search = grid_search("predictive", mount("FL"), grid, sideslip="observer",
                         scenario_options={"terrain": terrain("damp-grass")}, workers=1)
    elapsed = time.perf_counter() - start
    runs = len(search.candidates) * len(search.per_path_rmse)
    rate = runs / elapsed
    print(f"tuning grid search (predictive)  {rate:7.1f} runs/s ({runs} runs in {elapsed:.1f} s, "
          f"1 worker)   [{_verdict(rate >= TUNING_TARGET_RUNS_PER_S)}: >= "
          f"{TUNING_TARGET_RUNS_PER_S:g} runs/s]")


def main(argv: list[str] | None = None) -> None:
    """Run every benchmark and print the results."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="small counts for path fuzzing and the tracker and preview benchmarks")
    options = parser.parse_args(argv)
    print(f"hitchtrack benchmarks on {os.cpu_count()} CPU(s), Python {sys.version.split()[0]}")
    bench_controller_step()
    bench_run()
    bench_compare()
    bench_tuning()
    print()
    bench_paths.main(["--points", "10000"] if options.quick else [])
    print()
    bench_batch.main([])
    print()
    bench_bound.main([])
    if fuzz_paths.main(["--quiet", "--count", "200"] if options.quick else ["--quiet"]):
        sys.exit(1)
    if fuzz_robot.main(["--count", "2000"] if options.quick else []):
        sys.exit(1)
    if options.quick:
        bench_tracker.main(["--steps", "5000", "--fuzz", "2000"])
        print()
        bench_preview.main(["--steps", "5000", "--mpc-steps", "50"])
        print()
        bench_robot.main(["--quick"])
    else:
        bench_tracker.main([])
        print()
        bench_preview.main([])
        print()
        bench_robot.main([])


if __name__ == "__main__":
    main()
