"""Where a batch plant step's time goes: ``python benchmarks/profile_step.py``.

CPU time (not wall time, so that a loaded machine distorts it less) per plant step of the
offsets study's runs on one thread: the whole compiled loop, the RK4 step of the plant alone
and the implement's projection alone (``project_point`` from the last match, and
``track_point`` from the match extrapolated from the last two, as the loop does). The rest
of a step (truth, bookkeeping, and the sensor, observer and controller every tenth step) is
the difference. Each number is the median of five repetitions.

The whole loop is timed twice: on runs of many paths and on runs of one path (the batch
engine advances the runs of one path together, their plant's RK4 across the block).
``benchmarks/lanes.py`` times that RK4 alone.
"""

from __future__ import annotations

import os
import sys
import time

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_batch import offsets_specs

from hitchtrack.paths.projection import MATCH_WINDOW, project_point, track_point
from hitchtrack.simulation.batch import simulate_batch
from hitchtrack.simulation.step import plant_loop, prepare_run

REPEATS = 5
RUNS = 64


def _median(measure) -> float:  # type: ignore[no-untyped-def]
    return float(np.median([measure() for _ in range(REPEATS)]))


_rk4 = plant_loop("dynamic")["_rk4"]


@numba.njit
def _time_rk4(states, plant, profile, h, work, substeps):  # type: ignore[no-untyped-def]
    total = 0.0
    x = np.empty(states.shape[1])
    for k in range(states.shape[0]):
        for i in range(states.shape[1]):
            x[i] = states[k, i]
        for _ in range(substeps):
            _rk4(0.01 * k, x, 0.01, plant, profile, h, work)
        total += x[0]
    return total


@numba.njit
def _time_project(geometry, xs, ys, start):  # type: ignore[no-untyped-def]
    pieces, poses, table, length, table_step, nodes, weights = geometry
    hint = start
    total = 0.0
    for k in range(xs.shape[0]):
        s, d = project_point(pieces, poses, table, length, table_step, nodes, weights, xs[k],
                             ys[k], hint, True, MATCH_WINDOW)
        hint = s
        total += d
    return total


@numba.njit
def _time_track(geometry, xs, ys, start):  # type: ignore[no-untyped-def]
    pieces, poses, table, length, table_step, nodes, weights = geometry
    hint = start
    previous = start
    total = 0.0
    for k in range(xs.shape[0]):
        s, d = track_point(pieces, poses, table, length, table_step, nodes, weights, xs[k],
                           ys[k], hint, 2.0 * hint - previous, MATCH_WINDOW)
        previous = hint
        hint = s
        total += d
    return total


def main() -> None:
    """Print the CPU time per plant step of the loop and of its two largest parts."""
    numba.set_num_threads(1)
    specs = offsets_specs(RUNS)
    scenarios = [spec.scenario() for spec in specs]
    params = [spec.params for spec in specs]
    sideslip = [spec.sideslip for spec in specs]
    simulate_batch(scenarios[:2], params[:2], sideslip[:2])  # compile or load

    def whole() -> float:
        start = time.process_time()
        runs = simulate_batch(scenarios, params, sideslip)
        steps = sum(round(run.end_time / scenarios[0].dt) for run in runs)
        return (time.process_time() - start) / steps

    print(f"whole loop            {_median(whole) * 1e9:7.0f} ns per plant step "
          f"({RUNS} runs, {len({id(scenario.path) for scenario in scenarios})} paths, "
          "1 thread)")
    one_path = [spec for spec in offsets_specs(40 * RUNS) if spec.path is specs[0].path][:RUNS]
    scenarios_one = [spec.scenario() for spec in one_path]

    def whole_one() -> float:
        start = time.process_time()
        runs = simulate_batch(scenarios_one, [spec.params for spec in one_path],
                              [spec.sideslip for spec in one_path])
        steps = sum(round(run.end_time / scenarios_one[0].dt) for run in runs)
        return (time.process_time() - start) / steps

    print(f"whole loop, one path  {_median(whole_one) * 1e9:7.0f} ns per plant step "
          f"({len(one_path)} runs, 1 thread; a block of the batch engine holds one path)")
    traced = simulate_batch(scenarios[:8], params[:8], sideslip[:8], trace_every=1)
    _, arrays = prepare_run(scenarios[0], preview=0.0)
    trace = traced[0].trace
    states = np.zeros((trace["time"].size, 6))
    states[:, 0] = trace["rear_x"]
    states[:, 1] = trace["rear_y"]
    states[:, 2] = trace["heading"]
    states[:, 3] = 0.01
    states[:, 4] = 0.05
    states[:, 5] = trace["steering"]
    substeps = scenarios[0].substeps(scenarios[0].build_plant())
    h = scenarios[0].dt / substeps
    work = np.zeros((6, 6))
    _time_rk4(states[:4], arrays.plant, arrays.profile, h, work, substeps)

    def rk4() -> float:
        start = time.process_time()
        _time_rk4(states, arrays.plant, arrays.profile, h, work, substeps)
        return (time.process_time() - start) / states.shape[0]

    print(f"RK4 of the plant      {_median(rk4) * 1e9:7.0f} ns per plant step "
          f"({substeps} sub-step(s))")
    cases = [(tuple(scenario.path.geometry), run.trace["implement_x"],
              run.trace["implement_y"], scenario.start)
             for run, scenario in zip(traced, scenarios[:8])]
    for label, kernel in (("project_point from s", _time_project),
                          ("track_point from 2s - s_prev", _time_track)):
        kernel(*cases[0][:3], cases[0][3])

        def project(kernel=kernel) -> float:  # type: ignore[no-untyped-def]
            start = time.process_time()
            count = 0
            for geometry, xs, ys, first in cases:
                kernel(geometry, xs, ys, first)
                count += xs.size
            return (time.process_time() - start) / count

        print(f"implement {label:<28} {_median(project) * 1e9:5.0f} ns per plant step")


if __name__ == "__main__":
    main()
