"""Where a batch plant step's time goes: ``python benchmarks/profile_step.py``.

CPU time (not wall time, so that a loaded machine distorts it less) per plant step of the
offsets study's runs on one thread: the whole compiled loop, the RK4 step of the plant alone
and the implement's projection alone (``project_point`` from the last match, and
``track_point`` from the match extrapolated from the last two, as the loop does). The rest
of a step (truth, bookkeeping, and the sensor, observer and controller every tenth step) is
the difference. Each number is the median of five repetitions.

It also times the RK4 of the plant in the layout across runs ("lanes": the runs' states in
structure-of-arrays form, the runs the innermost loop, as a vectorising compiler wants them),
built from the same scalar kernels the engines' derivative calls
(``external_forces_kernel``, ``dynamic_bicycle_derivative``), and prints how far its states
are from the run-by-run RK4's: what the lanes layout would gain on the plant's part of a step.
"""

from __future__ import annotations

import os
import sys
import time

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_batch import offsets_specs

from hitchtrack._compiled import compiled
from hitchtrack.models import dynamic
from hitchtrack.models.dynamic import dynamic_bicycle_derivative, external_forces_kernel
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


# Where the derivative's parameters are in a plant row.
_ARM_X = dynamic.ROW_FIELDS.index("arm_x")
_ARM_Y = dynamic.ROW_FIELDS.index("arm_y")
_COG_TO_FRONT = dynamic.ROW_FIELDS.index("cog_to_front")
_COG_TO_REAR = dynamic.ROW_FIELDS.index("cog_to_rear")
_DEADBAND = dynamic.ROW_FIELDS.index("deadband")
_DOWNHILL_DIRECTION = dynamic.ROW_FIELDS.index("downhill_direction")
_DRAFT_FORCE = dynamic.ROW_FIELDS.index("draft_force")
_DRAFT_SPACING = dynamic.ROW_FIELDS.index("draft_spacing")
_LATERAL_STIFFNESS = dynamic.ROW_FIELDS.index("lateral_stiffness")
_MASS = dynamic.ROW_FIELDS.index("mass")
_MAX_ANGLE = dynamic.ROW_FIELDS.index("max_angle")
_MAX_RATE = dynamic.ROW_FIELDS.index("max_rate")
_SENSOR_OFFSET = dynamic.ROW_FIELDS.index("sensor_offset")
_SLOPE_FORCE = dynamic.ROW_FIELDS.index("slope_force")
_SPEED = dynamic.ROW_FIELDS.index("speed")
_STIFFNESS_FRONT = dynamic.ROW_FIELDS.index("stiffness_front")
_STIFFNESS_REAR = dynamic.ROW_FIELDS.index("stiffness_rear")
_TIME_CONSTANT = dynamic.ROW_FIELDS.index("time_constant")
_YAW_INERTIA = dynamic.ROW_FIELDS.index("yaw_inertia")


def _lane_derivative(t, x, lane, u, rows, profile):  # type: ignore[no-untyped-def]
    """dx/dt of lane ``lane`` of the states ``x`` (6 × lanes), rows (fields × lanes)."""
    speed = rows[_SPEED, lane]
    lateral, moment = external_forces_kernel(
        t, x[2], x[3], x[4], speed, rows[_SLOPE_FORCE, lane],
        rows[_DOWNHILL_DIRECTION, lane], rows[_DRAFT_FORCE, lane],
        rows[_LATERAL_STIFFNESS, lane], rows[_ARM_X, lane], rows[_ARM_Y, lane],
        profile, rows[_DRAFT_SPACING, lane])
    return dynamic_bicycle_derivative(
        x[2], x[3], x[4], x[5], u, speed, rows[_COG_TO_FRONT, lane],
        rows[_COG_TO_REAR, lane], rows[_MASS, lane], rows[_YAW_INERTIA, lane],
        rows[_STIFFNESS_FRONT, lane], rows[_STIFFNESS_REAR, lane], lateral, moment,
        rows[_MAX_ANGLE, lane], rows[_TIME_CONSTANT, lane],
        rows[_MAX_RATE, lane], rows[_DEADBAND, lane],
        rows[_SENSOR_OFFSET, lane])


def _lanes_rk4(states, rows, profile, h, substeps, commands):  # type: ignore[no-untyped-def]
    """Every lane (column of ``states``) through ``substeps`` RK4 steps, lanes innermost."""
    lanes = states.shape[1]
    stage = np.empty(6)
    k = np.empty((4, 6))
    for step in range(substeps):
        t = step * h
        for lane in range(lanes):
            x = states[:, lane]
            u = commands[lane]
            (k[0, 0], k[0, 1], k[0, 2], k[0, 3], k[0, 4],
             k[0, 5]) = _lane_derivative(t, x, lane, u, rows, profile)
            for i in range(6):
                stage[i] = x[i] + 0.5 * h * k[0, i]
            (k[1, 0], k[1, 1], k[1, 2], k[1, 3], k[1, 4],
             k[1, 5]) = _lane_derivative(t + 0.5 * h, stage, lane, u, rows, profile)
            for i in range(6):
                stage[i] = x[i] + 0.5 * h * k[1, i]
            (k[2, 0], k[2, 1], k[2, 2], k[2, 3], k[2, 4],
             k[2, 5]) = _lane_derivative(t + 0.5 * h, stage, lane, u, rows, profile)
            for i in range(6):
                stage[i] = x[i] + h * k[2, i]
            (k[3, 0], k[3, 1], k[3, 2], k[3, 3], k[3, 4],
             k[3, 5]) = _lane_derivative(t + h, stage, lane, u, rows, profile)
            for i in range(6):
                x[i] = x[i] + h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])


def _runs_rk4(states, rows, profile, h, substeps, commands, work):  # type: ignore[no-untyped-def]
    """The same, run by run with the engines' ``_rk4`` (states and rows one run per row)."""
    for run in range(states.shape[0]):
        for step in range(substeps):
            _rk4(step * h, states[run], commands[run], rows[run], profile, h, work)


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
          f"({RUNS} runs, 1 thread)")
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
    _lanes(scenarios, states, h)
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


def _lanes(scenarios, states, h) -> None:  # type: ignore[no-untyped-def]
    """Time the RK4 across runs against run by run on the same states; print both."""
    globals()["_lane_derivative"] = numba.extending.register_jitable(_lane_derivative)
    lanes_kernel = compiled(_lanes_rk4, namespace=dict(globals()))
    runs_kernel = compiled(_runs_rk4, namespace=dict(globals()))
    rows = np.array([prepare_run(scenario, preview=0.0)[1].plant for scenario in scenarios])
    profile = prepare_run(scenarios[0], preview=0.0)[1].profile
    picked = states[np.linspace(0, states.shape[0] - 1, len(scenarios)).astype(int)]
    commands = picked[:, 5] + 0.01
    steps = 200

    def timed(kernel, first, *arguments) -> tuple[float, np.ndarray]:  # type: ignore[no-untyped-def]
        values = first.copy()
        kernel(values.copy(), *arguments)  # compile or load
        start = time.process_time()
        kernel(values, *arguments)
        return (time.process_time() - start) / (steps * len(scenarios)), values

    lane_times, run_times = [], []
    for _ in range(REPEATS):
        seconds, by_lanes = timed(lanes_kernel, picked.T.copy(), rows.T.copy(), profile, h,
                                  steps, commands)
        lane_times.append(seconds)
        seconds, by_runs = timed(runs_kernel, picked, rows, profile, h, steps, commands,
                                 np.zeros((6, 6)))
        run_times.append(seconds)
    print(f"RK4 run by run        {np.median(run_times) * 1e9:7.0f} ns per sub-step "
          f"({len(scenarios)} runs, {steps} sub-steps)")
    print(f"RK4 across runs       {np.median(lane_times) * 1e9:7.0f} ns per sub-step "
          f"(lanes innermost; largest state difference {np.abs(by_lanes.T - by_runs).max():.1e})")


if __name__ == "__main__":
    main()
