"""Identification from one simulated drive, over sampled robots: how close each parameter comes.

``python benchmarks/bench_identify.py [--robots N] [--seed S] [--quick]``. Each of N robots
(:func:`hitchtrack.robots.sample_robots`, N = 20 by default) drives the validation path once
at 1 m/s with the preview controller built for the nominal robot, on wet soil with the
sideslip observer and RTK-like GNSS noise (0.02 m, 0.0035 rad), FL mount
(:func:`hitchtrack.experiments.studies.robustness.drive_log_of`); ``identify`` fits the log.
Targets, printed OK / SLOW on the worst robot:

* steering time constant within 5 %, dead time within 0.05 s, dead zone within 0.1°, sensor
  offset within 0.05°, wheelbase within 1 %.

One speed cannot tell the wheelbase from the understeer: ``identify`` then reports the
*effective* wheelbase L + K v² at that speed, and the wheelbase row compares it with the true
wheelbase all the same (that is what a user of one drive gets). A second measurement drives
the same path at 0.7 and 1.5 m/s (two drives, one log) and fits the wheelbase and the
understeer together: its wheelbase row is the one that can meet the 1 % target.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from tqdm import tqdm

from hitchtrack.experiments.studies.robustness import drive_log_of
from hitchtrack.params import terrain
from hitchtrack.robots import robot_from_mapping, sample_robots

#: Targets on the worst robot: absolute (dead time [s], dead zone and offset [°]) or relative.
TARGETS = {
    "steering_time_constant": ("relative", 0.05),
    "steering_dead_time": ("absolute", 0.05),
    "steering_deadband": ("degrees", 0.1),
    "steering_offset": ("degrees", 0.05),
    "wheelbase": ("relative", 0.01),
}
#: The two speeds of the second measurement [m/s] (``docs/robots.md``: at least 1.3x apart).
TWO_SPEEDS = (0.7, 1.5)


def _error(name: str, true: float, found: float) -> float:
    kind, _ = TARGETS[name]
    if kind == "relative":
        return abs(found - true) / abs(true)
    if kind == "degrees":
        return math.degrees(abs(found - true))
    return abs(found - true)


def _unit(name: str) -> str:
    kind, _ = TARGETS[name]
    return {"relative": "%", "degrees": "°", "absolute": "s"}[kind]


def _shown(name: str, value: float) -> str:
    return f"{100 * value:.3f} %" if _unit(name) == "%" else f"{value:.4f} {_unit(name)}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=20, help="sampled robots (default: 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the population")
    parser.add_argument("--quick", action="store_true",
                        help="3 robots, no two-speed measurement (a check that it runs)")
    options = parser.parse_args()
    count = 3 if options.quick else options.robots
    from hitchtrack.experiments.analyses.identify import identify

    robots = sample_robots(count, options.seed, ground=terrain("wet-soil"))
    modes = [("one drive at 1 m/s", (1.0,))]
    if not options.quick:
        modes.append((f"drives at {TWO_SPEEDS[0]:g} and {TWO_SPEEDS[1]:g} m/s", TWO_SPEEDS))
    started = time.perf_counter()
    errors: dict[str, dict[str, list[float]]] = {label: {name: [] for name in TARGETS}
                                                 for label, _ in modes}
    effective: dict[str, list[bool]] = {label: [] for label, _ in modes}
    with tqdm(total=count * len(modes), desc="identify", unit="robot") as bar:
        for index, robot in enumerate(robots):
            for label, speeds in modes:
                found = identify(drive_log_of(robot, seed=index, speeds=speeds))
                model = robot_from_mapping(found.robot_file())
                for name in TARGETS:
                    errors[label][name].append(_error(name, getattr(robot, name),
                                                      getattr(model, name)))
                effective[label].append(bool(found.notes.get("wheelbase_effective")))
                bar.update(1)
    print(f"identification of {count} sampled robots (seed {options.seed}) from simulated "
          "drives of the validation path: wet soil, observer, RTK noise 0.02 m / 0.0035 rad, "
          f"FL mount; {time.perf_counter() - started:.1f} s")
    for label, _ in modes:
        share = sum(effective[label])
        print(f"\n{label}" + (f" (wheelbase is the effective one for {share} of {count} robots:"
                              " one speed cannot separate it from the understeer)"
                              if share else " (wheelbase and understeer fitted together)"))
        print(f"  {'parameter':<24}{'median error':>14}{'worst error':>14}{'target':>12}")
        for name, (_, bound) in TARGETS.items():
            values = np.asarray(errors[label][name])
            worst = float(np.max(values))
            verdict = "OK" if worst <= bound else "SLOW"
            print(f"  {name:<24}{_shown(name, float(np.median(values))):>14}"
                  f"{_shown(name, worst):>14}{_shown(name, bound):>12}  {verdict}"
                  f"  ({int(np.sum(values <= bound))} of {count} within)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
