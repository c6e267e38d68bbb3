"""The adapting preview controller over a population of robots it does not know.

``python benchmarks/bench_adaptation.py [--robots N] [--seed S] [--paths validation ...]
[--json FILE]`` (defaults: 12 robots, seed 0, the validation path).

Each robot of ``hitchtrack.robots.sample_robots(N, S)`` is driven on each path with each of
the four mounts, wet soil, the sideslip observer and RTK-like GNSS noise (0.02 m, 0.0035 rad),
by the preview controller built with the nominal model (``preview``), the same controller
adapting online (``preview-adaptive``) and the predictive law, on the batch engine; the
controllers believe the nominal robot. The worst transition peak of every run (its largest
error on a path without transitions) is summarised
(p50 / p95 / max) per controller, and the targets are printed OK / MISS (never asserted):

* adaptive: p95 ≤ 0.03 m and max ≤ 0.06 m, every run completed;
* adaptive ≤ 0.5 × the predictive law's worst transition, run by run.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from hitchtrack.experiments.running.runs import RunSpec, simulate_many
from hitchtrack.params import MOUNTS
from hitchtrack.paths.library import path_set
from hitchtrack.robots import sample_robots

CONTROLLERS = ("preview", "preview-adaptive", "predictive")
GNSS_NOISE = (0.02, 0.0035)
P95_TARGET = 0.03
MAX_TARGET = 0.06
PREDICTIVE_SHARE = 0.5


def _paths(names: list[str]) -> dict[str, Any]:
    paths: dict[str, Any] = {}
    for name in names:
        paths.update(path_set(name))
    return paths


def run(robots: int, seed: int, path_names: list[str]) -> dict[str, Any]:
    """Every run's worst transition [m] and status, per controller (aligned lists)."""
    population = sample_robots(robots, seed)
    paths = _paths(path_names)
    specs = [RunSpec(path, path_name, controller, implement, sideslip="observer",
                     terrain="wet-soil", gnss_noise=GNSS_NOISE, seed=index, robot=robot)
             for index, robot in enumerate(population)
             for path_name, path in paths.items()
             for implement in MOUNTS.values()
             for controller in CONTROLLERS]
    start = time.perf_counter()
    outcomes = simulate_many(specs, engine="batch")
    elapsed = time.perf_counter() - start
    worst: dict[str, list[float]] = {name: [] for name in CONTROLLERS}
    status: dict[str, list[str]] = {name: [] for name in CONTROLLERS}
    cases: list[str] = []
    for spec, outcome in zip(specs, outcomes):
        peaks = [value for value in outcome.transition_max if np.isfinite(value)]
        # A path without transitions (a circle, a sine row): the run's largest error.
        worst[spec.controller].append(max(peaks) if peaks else float(outcome.max))
        status[spec.controller].append(outcome.status)
        if spec.controller == CONTROLLERS[0]:
            cases.append(f"{spec.seed}/{spec.path_name}/{spec.implement.name}")
    return {"worst": worst, "status": status, "cases": cases, "seconds": elapsed,
            "runs": len(specs)}


def summary(values: list[float]) -> dict[str, float]:
    """p50, p95 and max of ``values`` [m] (NaN counts as infinitely bad)."""
    array = np.where(np.isfinite(values), values, np.inf)
    return {"p50": float(np.percentile(array, 50)), "p95": float(np.percentile(array, 95)),
            "max": float(array.max())}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run, print the table and the targets, write ``--json`` if asked."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--robots", type=int, default=12, help="sampled robots (12)")
    parser.add_argument("--seed", type=int, default=0, help="population seed (0)")
    parser.add_argument("--paths", nargs="+", default=["validation"],
                        help="path sets (validation)")
    parser.add_argument("--json", metavar="FILE", help="write every number to FILE")
    options = parser.parse_args(argv)
    results = run(options.robots, options.seed, options.paths)
    print(f"{results['runs']} runs on the batch engine in {results['seconds']:.0f} s "
          f"({options.robots} robots, seed {options.seed}, paths {options.paths})")
    print(f"{'controller':<18} {'p50 [m]':>8} {'p95 [m]':>8} {'max [m]':>8} {'completed':>10}")
    table = {}
    for name in CONTROLLERS:
        table[name] = summary(results["worst"][name])
        done = sum(item == "completed" for item in results["status"][name])
        table[name]["completed"] = done
        print(f"{name:<18} {table[name]['p50']:8.4f} {table[name]['p95']:8.4f} "
              f"{table[name]['max']:8.4f} {done:>5d}/{len(results['status'][name])}")
    adaptive = np.array(results["worst"]["preview-adaptive"])
    predictive = np.array(results["worst"]["predictive"])
    ratio = adaptive / predictive
    worst_ratio = int(np.nanargmax(ratio))
    verdicts = {
        "p95": table["preview-adaptive"]["p95"] <= P95_TARGET,
        "max": table["preview-adaptive"]["max"] <= MAX_TARGET,
        "completed": table["preview-adaptive"]["completed"] == len(adaptive),
        "predictive_share": bool(np.all(ratio <= PREDICTIVE_SHARE)),
    }

    def ok(flag: bool) -> str:
        return "OK" if flag else "MISS"

    print(f"[{ok(verdicts['p95'])}: adaptive p95 <= {P95_TARGET} m] "
          f"[{ok(verdicts['max'])}: adaptive max <= {MAX_TARGET} m] "
          f"[{ok(verdicts['completed'])}: every adaptive run completed] "
          f"[{ok(verdicts['predictive_share'])}: adaptive <= {PREDICTIVE_SHARE} x predictive "
          f"in every run; largest {ratio[worst_ratio]:.2f} "
          f"({results['cases'][worst_ratio]})]")
    worst_case = int(np.nanargmax(adaptive))
    print(f"adaptive worst case: {results['cases'][worst_case]} "
          f"{adaptive[worst_case]:.4f} m (nominal preview "
          f"{results['worst']['preview'][worst_case]:.4f} m)")
    numbers = {"benchmark": "bench_adaptation", "robots": options.robots, "seed": options.seed,
               "paths": options.paths, "summary": table, "verdicts": verdicts, **results}
    if options.json:
        with open(options.json, "w", encoding="utf-8") as stream:
            json.dump(numbers, stream, indent=2)
            stream.write("\n")
    return numbers


if __name__ == "__main__":
    main()
