"""Batch engine benchmarks: ``python benchmarks/bench_batch.py [--full]``.

Targets (issue "The paper's simulation section at scale"; printed as OK / SLOW):

* the batch engine's runs per second ≥ 250× the scalar engine's, both measured here, on the
  same runs (the offsets study's: evaluation paths, 1 m/s, wet soil, sideslip observer,
  predictive law at a fixed s_h), on this machine;
* cost linear in runs × path length: runs/s and plant steps/s for 10², 10³ and 10⁴ runs;
* the 10 625-run offsets sweep at a fixed s_h (17 paths × 25² implement positions) ≤ 20 s wall
  on 2 cores with peak memory ≤ 2 GB, measured in a fresh process (compilation cached).

``--full`` also times ``hitchtrack reproduce --quick`` (target ≤ 2 min) and the full
``hitchtrack reproduce`` (target ≤ 20 min) in fresh processes.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from hitchtrack.controllers import PREDICTIVE_PRESETS
from hitchtrack.experiments.running.runs import RunSpec, simulate_many
from hitchtrack.params import ImplementPoint
from hitchtrack.paths import evaluation_paths

RATIO_TARGET = 250.0
SWEEP_TARGET_S = 20.0
SWEEP_MEMORY_TARGET_MB = 2048.0
QUICK_TARGET_S = 120.0
FULL_TARGET_S = 1200.0
#: The offsets grid: I_s, I_y from −3 to 3 m every 0.25 m.
OFFSETS = np.round(np.arange(-3.0, 3.0001, 0.25), 10)


def _verdict(ok: bool) -> str:
    return "OK" if ok else "SLOW"


def offsets_specs(count: int | None = None) -> list[RunSpec]:
    """The offsets study's runs at s_h = 3 m: all 10 625, or ``count`` of them drawn at random
    (fixed seed), so that every subset spans every path and position."""
    paths = evaluation_paths()
    params = PREDICTIVE_PRESETS["simulation"]
    specs = [RunSpec(path, name, "predictive", ImplementPoint(float(i_s), float(i_y)),
                     speed=1.0, params=params, sideslip="observer", terrain="wet-soil")
             for i_s in OFFSETS for i_y in OFFSETS for name, path in paths.items()]
    if count is None:
        return specs
    chosen = np.sort(np.random.default_rng(0).choice(len(specs), size=count, replace=False))
    return [specs[index] for index in chosen]


def _steps(outcomes) -> int:
    return sum(outcome.samples for outcome in outcomes)


def bench_engines() -> None:
    """Runs per second of both engines on the same kind of runs, and the batch's scaling."""
    simulate_many(offsets_specs(4), engine="batch")  # compile (or load the cache)
    simulate_many(offsets_specs(1), engine="scalar")  # the scalar engine's compiled step too
    scalar_specs = offsets_specs(8)
    start = time.perf_counter()
    scalar = simulate_many(scalar_specs, engine="scalar")
    scalar_rate = len(scalar_specs) / (time.perf_counter() - start)
    print(f"scalar engine          {scalar_rate:9.2f} runs/s  "
          f"({_steps(scalar) / len(scalar):.0f} plant steps per run, 1 core)")
    best = 0.0
    for count in (100, 1000, 10000):
        specs = offsets_specs(count)
        start = time.perf_counter()
        outcomes = simulate_many(specs, engine="batch")
        elapsed = time.perf_counter() - start
        rate = count / elapsed
        best = max(best, rate)
        print(f"batch engine {count:6d} runs {rate:9.1f} runs/s  "
              f"{_steps(outcomes) / elapsed / 1e6:6.2f} M plant steps/s  ({elapsed:.1f} s)")
    ratio = best / scalar_rate
    print(f"batch / scalar runs/s  {ratio:9.1f} x   [{_verdict(ratio >= RATIO_TARGET)}: >= "
          f"{RATIO_TARGET:g} x]")


_SWEEP_CHILD = """
import time, resource, sys
sys.path.insert(0, {here!r})
from bench_batch import offsets_specs
from hitchtrack.experiments.running.sweep import run_specs
specs = offsets_specs()
start = time.perf_counter()
outcomes = run_specs(specs)
elapsed = time.perf_counter() - start
statuses = {{}}
for outcome in outcomes:
    statuses[outcome.status] = statuses.get(outcome.status, 0) + 1
print(len(specs), elapsed, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
      statuses)
"""


def bench_offsets_sweep() -> None:
    """Wall time and peak memory of the 10 625-run offsets sweep, in a fresh process."""
    code = _SWEEP_CHILD.format(here=os.path.dirname(os.path.abspath(__file__)))
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True)
    count, elapsed, peak_mb, statuses = done.stdout.strip().split(" ", 3)
    elapsed_s = float(elapsed)
    peak = float(peak_mb)
    ok = elapsed_s <= SWEEP_TARGET_S and peak <= SWEEP_MEMORY_TARGET_MB
    print(f"offsets sweep {count} runs {elapsed_s:8.1f} s, peak memory {peak:7.0f} MB "
          f"{statuses}   [{_verdict(ok)}: <= {SWEEP_TARGET_S:g} s, "
          f"<= {SWEEP_MEMORY_TARGET_MB:g} MB]")


def _time_command(arguments: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "hitchtrack.cli", *arguments], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def bench_reproduce() -> None:
    """Wall time of ``hitchtrack reproduce --quick`` and of the full one."""
    for label, extra, target in (("--quick", ["--quick"], QUICK_TARGET_S),
                                 ("full", [], FULL_TARGET_S)):
        with tempfile.TemporaryDirectory() as out:
            elapsed = _time_command(["reproduce", "--out", out, *extra])
        print(f"hitchtrack reproduce {label:<8} {elapsed:8.1f} s   "
              f"[{_verdict(elapsed <= target)}: <= {target:g} s]")


def main(argv: list[str] | None = None) -> None:
    """Run the batch benchmarks and print the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true",
                        help="also time hitchtrack reproduce (about 20 minutes)")
    options = parser.parse_args(argv)
    print(f"batch benchmarks on {os.cpu_count()} CPU(s); peak RSS so far "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    bench_engines()
    bench_offsets_sweep()
    if options.full:
        bench_reproduce()


if __name__ == "__main__":
    main()
