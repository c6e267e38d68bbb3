"""The batch engine: many closed-loop runs at once, in a compiled kernel.

:func:`simulate_batch` advances a list of runs — different paths, speeds, implement points,
gains, horizons, terrains, tools, sideslip sources and noise seeds — through exactly the loop of
:func:`hitchtrack.simulation.simulate`, one run per thread of a numba ``prange``:

* the plant is :func:`hitchtrack.models.dynamic.plant_derivative` (the dynamic bicycle with
  slope, tool and actuator) on its row :func:`~hitchtrack.models.dynamic.plant_row`,
  integrated by RK4 with the scalar engine's sub-steps;
* the implement and the rear axle are matched on the path by
  :func:`hitchtrack.paths.projection.project_point`, the kernel behind ``Path.project``;
* the sideslip source is none, the oracle, or
  :func:`hitchtrack.observers.linear_tangent.observer_update` (the observer's whole algorithm);
* the controller is the ``tick`` of its registered
  :class:`~hitchtrack.controllers.kernel.ControllerKernel` (the same kernel the runtime
  controllers run): the loop is compiled once per registered kernel (:func:`_batch_kernel`),
  with the kernel's parameter row, table and state packed by its ``pack`` and ``init_state``;
* GNSS noise comes from one ``numpy.random.default_rng(seed)`` per run, drawn in the order
  the scalar engine draws it, so a run's result does not depend on its batch.

No equation is written twice: the kernel only wires those functions together. Each run keeps
its own status; the batch returns the on-path samples of the true implement error (what the
metrics need) and, on request, decimated traces, so memory grows with the number of runs
times the path length, chunk by chunk, never with the batch as a whole.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._compiled import compiled, jitable, rebound
from hitchtrack.controllers.kernel import ControllerKernel
from hitchtrack.controllers.registry import CONTROLLERS, kernel_of
from hitchtrack.models.dynamic import (
    STATE_SIZE,
    DynamicBicycle,
    plant_actuator,
    plant_derivative,
    plant_initial,
    plant_outputs,
    plant_row,
)
from hitchtrack.models.frames import body_point
from hitchtrack.observers import SIDESLIP_SOURCES
from hitchtrack.observers.linear_tangent import (
    OBSERVER_PRESETS,
    observer_constants,
    observer_update,
)
from hitchtrack.observers.linear_tangent import STATE_SIZE as OBSERVER_STATE_SIZE
from hitchtrack.paths.projection import MATCH_WINDOW, observe_pose, project_point
from hitchtrack.simulation.scenario import Scenario

__all__ = ["TRACE_CHANNELS", "BatchRun", "batch_params", "batch_supports", "simulate_batch"]

# Status codes of the kernel.
_RUNNING, _COMPLETED, _DIVERGED, _TIMEOUT, _H5, _OVERFLOW = range(6)
_STATUS_NAMES = {_COMPLETED: "completed", _DIVERGED: "diverged", _TIMEOUT: "timeout",
                 _H5: "h5"}
#: Entries of a run's row (the loop's own: rates, limits, noise, sideslip source, start).
_COLUMNS = ("implement_forward", "implement_left", "dt", "substeps", "ratio", "control_period",
            "time_limit", "divergence", "position_noise", "heading_noise", "sideslip",
            "preview", "rear_x0", "rear_y0", "heading0", "steering0", "rear_hint0",
            "implement_hint0", "profile_count", "trace_every", "pending")
(_I_S, _I_Y, _DT, _SUBSTEPS, _RATIO, _CONTROL_PERIOD, _TIME_LIMIT, _DIVERGENCE,
 _POSITION_NOISE, _HEADING_NOISE, _SIDESLIP, _PREVIEW, _REAR_X0, _REAR_Y0, _HEADING0,
 _STEERING0, _REAR_HINT0, _IMPLEMENT_HINT0, _PROFILE_COUNT,
 _TRACE_EVERY, _PENDING) = range(len(_COLUMNS))
# none, observer, oracle
_SIDESLIP_CODES = {name: code for code, name in enumerate(SIDESLIP_SOURCES)}
_OBSERVER = _SIDESLIP_CODES["observer"]
_ORACLE = _SIDESLIP_CODES["oracle"]
#: Channels of a decimated trace, in order.
TRACE_CHANNELS = ("time", "rear_x", "rear_y", "heading", "implement_s", "implement_error",
                  "steering")


@dataclass(frozen=True)
class BatchRun:
    """The outcome of one run of :func:`simulate_batch`.

    Attributes
    ----------
    status : str
        ``"completed"``, ``"diverged"``, ``"timeout"`` or ``"h5"``, as the scalar engine
        reports it.
    implement_s, implement_error : ndarray
        Abscissa [m] and signed true error [m] of the implement at every plant step where it
        was on the path (0 ≤ s ≤ length).
    end_time : float
        Simulated time of the last plant step [s].
    trace : dict of str to ndarray or None
        With ``trace_every``: :data:`TRACE_CHANNELS` every ``trace_every`` plant steps.
    """

    status: str
    implement_s: np.ndarray
    implement_error: np.ndarray
    end_time: float
    trace: dict[str, np.ndarray] | None = None


def batch_params() -> tuple[type, ...]:
    """Controller parameter types the batch engine runs (those of the registered kernels)."""
    kinds = [spec.controller_kernel() for spec in CONTROLLERS.values()]
    return tuple(kind.params for kind in kinds if kind is not None)


def batch_supports(scenario: Scenario, params: object, sideslip: str) -> bool:
    """Whether the batch engine can run this case.

    It runs the dynamic plant, the controllers with a registered kernel (:func:`batch_params`)
    and the sideslip sources of :data:`hitchtrack.observers.SIDESLIP_SOURCES` (the observer
    with its default parameters).
    """
    return (scenario.plant == "dynamic" and kernel_of(params) is not None
            and sideslip in _SIDESLIP_CODES)


def _row(scenario: Scenario, preview: float, sideslip: str, trace_every: int
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The loop's row, the plant's row and the plant's table of one run."""
    plant = scenario.build_plant()
    assert isinstance(plant, DynamicBicycle)  # batch_supports() checked the dynamic plant
    start = scenario.start_pose()
    plant_values, profile = plant_row(plant)
    values = {
        "implement_forward": scenario.implement.forward,
        "implement_left": scenario.implement.left, "dt": scenario.dt,
        "substeps": scenario.substeps(plant), "ratio": scenario.control_ratio,
        "control_period": scenario.control_period, "time_limit": scenario.duration_limit,
        "divergence": scenario.divergence_threshold,
        "position_noise": scenario.sensor.position_noise,
        "heading_noise": scenario.sensor.heading_noise, "sideslip": _SIDESLIP_CODES[sideslip],
        "preview": preview, "rear_x0": start.rear_x, "rear_y0": start.rear_y,
        "heading0": start.heading, "steering0": start.steering, "rear_hint0": start.rear_hint,
        "implement_hint0": scenario.start, "profile_count": len(profile),
        "trace_every": trace_every,
        # Commands in flight at most: one per control period over the dead time, plus one.
        "pending": math.ceil(plant.actuator.dead_time / scenario.control_period) + 2,
    }
    return np.array([float(values[name]) for name in _COLUMNS]), plant_values, profile


def _capacity(scenario: Scenario) -> int:
    """On-path samples to reserve for a run: 25 % more than the path takes, plus 2000."""
    steps = (scenario.path.length - scenario.start) / (scenario.speed * scenario.dt)
    return int(1.25 * steps) + 2000


def _rk4(t: float, x: np.ndarray, command: float, plant: np.ndarray, profile: np.ndarray,
         h: float, half: float, sixth: float, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray,
         k4: np.ndarray, stage: np.ndarray) -> None:
    """One classical RK4 step of ``h`` [s] of the plant in ``x``, command held.

    Every stage is evaluated at the step's start time t plus its offset, as
    hitchtrack.simulation.integrators.rk4_step does (``half`` = h/2, ``sixth`` = h/6).
    """
    size = x.shape[0]
    plant_derivative(t, x, command, plant, profile, k1)
    for i in range(size):
        stage[i] = x[i] + half * k1[i]
    plant_derivative(t + half, stage, command, plant, profile, k2)
    for i in range(size):
        stage[i] = x[i] + half * k2[i]
    plant_derivative(t + half, stage, command, plant, profile, k3)
    for i in range(size):
        stage[i] = x[i] + h * k3[i]
    plant_derivative(t + h, stage, command, plant, profile, k4)
    for i in range(size):
        x[i] = x[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


jitable(_rk4)


def _tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
          info: np.ndarray, observation: Any) -> tuple[float, bool, int, bool]:
    """Where :func:`_run_one` calls the controller: :func:`_batch_kernel` binds a tick here."""
    raise NotImplementedError("the batch loop runs with a registered controller's tick bound")


def _run_one(run: int, params: np.ndarray, plants: np.ndarray, constants: np.ndarray,
             noise: np.ndarray, profiles: np.ndarray, rows: np.ndarray, tables: np.ndarray,
             states: np.ndarray, geometry: Any, samples_s: np.ndarray, samples_e: np.ndarray,
             counts: np.ndarray, statuses: np.ndarray, end_times: np.ndarray,
             traces: np.ndarray, trace_counts: np.ndarray) -> None:
    """The scalar simulator's loop for run ``run`` (see hitchtrack.simulation.simulator).

    ``_tick`` is bound to one controller's tick by :func:`_batch_kernel`.
    """
    p = params[run]
    plant = plants[run]
    pieces, poses, table, length, table_step, nodes, weights = geometry
    i_s = p[_I_S]
    i_y = p[_I_Y]
    dt = p[_DT]
    substeps = int(p[_SUBSTEPS])
    ratio = int(p[_RATIO])
    sub_dt = dt / substeps
    half = 0.5 * sub_dt
    sixth = sub_dt / 6.0
    limit = p[_TIME_LIMIT]
    divergence = p[_DIVERGENCE]
    position_noise = p[_POSITION_NOISE]
    heading_noise = p[_HEADING_NOISE]
    noisy = position_noise != 0.0 or heading_noise != 0.0
    sideslip = int(p[_SIDESLIP])
    preview = p[_PREVIEW]
    control_period = p[_CONTROL_PERIOD]
    profile = profiles[run, :int(p[_PROFILE_COUNT])]
    trace_every = int(p[_TRACE_EVERY])
    capacity = samples_s.shape[1]
    trace_capacity = traces.shape[1]
    row = rows[run]
    controller_table = tables[run]
    state = states[run]
    info = np.zeros(8)
    observer_state = np.zeros(OBSERVER_STATE_SIZE)
    size = STATE_SIZE
    x = np.empty(size)
    k1 = np.empty(size)
    k2 = np.empty(size)
    k3 = np.empty(size)
    k4 = np.empty(size)
    stage = np.empty(size)
    plant_initial(p[_REAR_X0], p[_REAR_Y0], p[_HEADING0], p[_STEERING0], plant, x)
    dead_time, sensor_offset = plant_actuator(plant)
    # Commands sent and not yet at the actuator: a ring buffer of (arrival [s], command [rad]).
    slots = int(p[_PENDING])
    pending_t = np.empty(slots)
    pending_u = np.empty(slots)
    first = 0
    waiting = 0
    acting = p[_STEERING0] + sensor_offset
    rear_hint = p[_REAR_HINT0]
    implement_hint = p[_IMPLEMENT_HINT0]
    rear_x, rear_y, heading, steering, yaw_rate, true_rear, true_front = plant_outputs(x, plant)
    command = steering
    status = _TIMEOUT
    count = 0
    traced = 0
    tick = 0
    step = 0
    t = 0.0
    last_time = 0.0
    while t <= limit:
        last_time = t
        rear_x, rear_y, heading, steering, yaw_rate, true_rear, true_front = plant_outputs(
            x, plant)
        implement_x, implement_y = body_point(rear_x, rear_y, math.cos(heading),
                                              math.sin(heading), i_s, i_y)
        matched_s, matched_d = project_point(pieces, poses, table, length, table_step, nodes,
                                             weights, implement_x, implement_y, implement_hint,
                                             True, MATCH_WINDOW)
        implement_hint = matched_s
        if 0.0 <= matched_s <= length:
            if count >= capacity:
                status = _OVERFLOW
                break
            samples_s[run, count] = matched_s
            samples_e[run, count] = matched_d
            count += 1
        if trace_every > 0 and step % trace_every == 0 and traced < trace_capacity:
            traces[run, traced, 0] = t
            traces[run, traced, 1] = rear_x
            traces[run, traced, 2] = rear_y
            traces[run, traced, 3] = heading
            traces[run, traced, 4] = matched_s
            traces[run, traced, 5] = matched_d
            traces[run, traced, 6] = steering
            traced += 1
        if matched_s >= length:
            status = _COMPLETED
            break
        if abs(matched_d) > divergence:
            status = _DIVERGED
            break

        if step % ratio == 0:
            # Sensor: the pose of O, with GNSS noise drawn as the scalar engine draws it.
            measured_x = rear_x
            measured_y = rear_y
            measured_h = heading
            if noisy:
                measured_x = rear_x + position_noise * noise[run, 3 * tick]
                measured_y = rear_y + position_noise * noise[run, 3 * tick + 1]
                measured_h = heading + heading_noise * noise[run, 3 * tick + 2]
            tick += 1
            rear_s, rear_d, heading_error, curvature, curvature_ahead = observe_pose(
                pieces, poses, table, length, table_step, nodes, weights, measured_x,
                measured_y, measured_h, rear_hint, MATCH_WINDOW, preview)
            rear_hint = rear_s
            measured_steering = steering + sensor_offset
            beta_rear = 0.0
            beta_front = 0.0
            if sideslip == _OBSERVER:
                beta_rear, beta_front = observer_update(
                    observer_state, constants[run], rear_d, wrap_angle(heading_error),
                    curvature, plant[0], measured_steering, rear_s, control_period)
            elif sideslip == _ORACLE:
                beta_rear = true_rear
                beta_front = true_front
            command, _, _, h5 = _tick(
                row, controller_table, state, geometry, info,
                (rear_d, heading_error, curvature, curvature_ahead, plant[0], measured_steering,
                 beta_rear, beta_front, yaw_rate, 1.0, rear_s, measured_x, measured_y,
                 measured_h))
            if not h5:
                status = _H5
                break

        if dead_time == 0.0:
            for _ in range(substeps):
                _rk4(t, x, command, plant, profile, sub_dt, half, sixth, k1, k2, k3, k4, stage)
        else:
            # The command sent at this tick reaches the actuator dead_time later, exactly:
            # the sub-step it arrives in is split there (PlantRun.advance does the same).
            if step % ratio == 0:
                slot = (first + waiting) % slots
                pending_t[slot] = t + dead_time
                pending_u[slot] = command
                waiting += 1
            for j in range(substeps):
                begin = t + j * sub_dt
                end = begin + sub_dt
                while waiting > 0 and pending_t[first] <= begin:
                    acting = pending_u[first]
                    first = (first + 1) % slots
                    waiting -= 1
                here = begin
                while waiting > 0 and pending_t[first] < end:
                    piece = pending_t[first] - here
                    _rk4(t, x, acting, plant, profile, piece, 0.5 * piece, piece / 6.0, k1, k2,
                         k3, k4, stage)
                    here = pending_t[first]
                    acting = pending_u[first]
                    first = (first + 1) % slots
                    waiting -= 1
                if here == begin:
                    _rk4(t, x, acting, plant, profile, sub_dt, half, sixth, k1, k2, k3, k4,
                         stage)
                else:
                    piece = end - here
                    _rk4(t, x, acting, plant, profile, piece, 0.5 * piece, piece / 6.0, k1, k2,
                         k3, k4, stage)
        step += 1
        t = step * dt
    counts[run] = count
    trace_counts[run] = traced
    statuses[run] = status
    end_times[run] = last_time


def _run_all(params, plants, constants, noise, profiles, rows, tables, states, pieces, poses,
             table, length, table_step, nodes, weights, samples_s, samples_e, counts,
             statuses, end_times, traces, trace_counts):  # type: ignore[no-untyped-def]
    geometry = (pieces, poses, table, length, table_step, nodes, weights)
    for run in _prange(params.shape[0]):
        _run_one(run, params, plants, constants, noise, profiles, rows, tables, states,
                 geometry, samples_s, samples_e, counts, statuses, end_times, traces,
                 trace_counts)


# Sweeps fork worker processes after this process has run the parallel kernel: GNU OpenMP,
# numba's first choice on Linux, kills a forked child ("fork() called from a process already
# using GNU OpenMP"). Unless the user chose a layer, take a fork-safe one (TBB, or numba's own
# work queue).
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "forksafe"  # type: ignore[attr-defined]
_prange = numba.prange
_KERNELS: dict[int, Any] = {}


def _batch_kernel(kernel: ControllerKernel) -> Any:
    """The parallel loop compiled around ``kernel.tick`` (built once per kernel, cached)."""
    found = _KERNELS.get(id(kernel))
    if found is None:
        one = rebound(_run_one, _tick=kernel.tick)
        name = "".join(char if char.isalnum() else "_" for char in kernel.tick.__qualname__)
        found = compiled(_run_all, parallel=True, namespace=dict(globals(), _run_one=one),
                         name=name)
        _KERNELS[id(kernel)] = found
    return found


def simulate_batch(
    scenarios: Sequence[Scenario],
    params: Sequence[object],
    sideslip: Sequence[str],
    *,
    trace_every: int = 0,
    threads: int | None = None,
) -> list[BatchRun]:
    """Run many closed loops at once; each exactly as :func:`hitchtrack.simulation.simulate`.

    Parameters
    ----------
    scenarios : sequence of Scenario
        One per run (dynamic plant).
    params : sequence of dataclass
        The controller of each run: parameters of a registered kernel (:func:`batch_params`),
        whose type picks the kernel; each kernel's ``pack`` runs once per distinct parameters,
        implement and robot.
    sideslip : sequence of {"none", "observer", "oracle"}
        The sideslip source of each run (the observer with its default parameters).
    trace_every : int
        Keep a decimated trace (:data:`TRACE_CHANNELS`) every this many plant steps; 0 keeps
        none.
    threads : int, optional
        Threads the kernel runs on (numba's default, all CPUs, when omitted).

    Returns
    -------
    list of BatchRun
        Aligned with ``scenarios``.

    Raises
    ------
    ValueError
        For mismatched lengths, or a case :func:`batch_supports` rejects.
    """
    if not (len(scenarios) == len(params) == len(sideslip)):
        raise ValueError("scenarios, params and sideslip must have the same length")
    if isinstance(trace_every, bool) or not isinstance(trace_every, int) or trace_every < 0:
        raise ValueError(f"trace_every must be an int >= 0, got {trace_every!r}")
    for index, (scenario, chosen, source) in enumerate(zip(scenarios, params, sideslip)):
        if not batch_supports(scenario, chosen, source):
            raise ValueError(f"run {index}: the batch engine runs the dynamic plant with "
                             f"{[kind.__name__ for kind in batch_params()]} and sideslip in "
                             f"{SIDESLIP_SOURCES}; got plant {scenario.plant!r}, "
                             f"{type(chosen).__name__}, {source!r}")
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    results: list[BatchRun | None] = [None] * len(scenarios)
    groups: dict[tuple[int, int], list[int]] = {}
    kernels: dict[int, ControllerKernel] = {}
    for index, scenario in enumerate(scenarios):
        kernel = kernel_of(params[index])
        assert kernel is not None  # batch_supports() checked it
        kernels[id(kernel)] = kernel
        groups.setdefault((id(scenario.path), id(kernel)), []).append(index)
    default_constants = observer_constants(OBSERVER_PRESETS["default"], 0.0)
    packs: dict[tuple[Any, ...], Any] = {}
    for (_, kernel_id), members in groups.items():
        kernel = kernels[kernel_id]
        path = scenarios[members[0]].path
        geometry = path.geometry
        packed = []
        for i in members:
            # The controller is built with the model, what it believes the robot is.
            key = (id(path), params[i], scenarios[i].implement, scenarios[i].model_vehicle)
            if key not in packs:  # a pack is a pure function of these and the path
                packs[key] = kernel.pack(params[i], scenarios[i].implement,
                                         scenarios[i].model_vehicle, path)
            packed.append(packs[key])
        prepared = [_row(scenarios[i], item.preview_distance, sideslip[i], trace_every)
                    for i, item in zip(members, packed)]
        runs = np.array([row for row, _, _ in prepared])
        plants = np.array([row for _, row, _ in prepared])
        width = max(item.row.shape[0] for item in packed)
        rows = np.zeros((len(members), width))
        height = max(item.table.shape[0] for item in packed)
        columns = max(item.table.shape[1] for item in packed)
        tables = np.zeros((len(members), height, columns))
        for j, item in enumerate(packed):
            rows[j, :item.row.shape[0]] = item.row
            tables[j, :item.table.shape[0], :item.table.shape[1]] = item.table
        first = kernel.init_state()
        states = np.zeros((len(members), max(1, first.shape[0])))
        states[:, :first.shape[0]] = first
        constants = np.array([(*default_constants[:-1], scenarios[i].model_vehicle.wheelbase)
                              for i in members])
        ticks = [int(runs[j, _TIME_LIMIT] / runs[j, _CONTROL_PERIOD]) + 2
                 for j in range(len(members))]
        noisy = [not scenarios[i].sensor.is_perfect for i in members]
        noise = np.zeros((len(members), 3 * max(ticks) if any(noisy) else 1))
        for j, i in enumerate(members):
            if noisy[j]:
                noise[j, :3 * ticks[j]] = np.random.default_rng(
                    scenarios[i].seed).standard_normal(3 * ticks[j])
        profile_list = [profile for _, _, profile in prepared]
        profiles = np.zeros((len(members), max(1, max(len(item) for item in profile_list))))
        for j, profile_row in enumerate(profile_list):
            profiles[j, :len(profile_row)] = profile_row
        capacity = max(_capacity(scenarios[i]) for i in members)
        samples_s = np.empty((len(members), capacity))
        samples_e = np.empty((len(members), capacity))
        counts = np.zeros(len(members), dtype=np.int64)
        statuses = np.zeros(len(members), dtype=np.int64)
        end_times = np.zeros(len(members))
        trace_capacity = (capacity // trace_every + 1) if trace_every else 0
        traces = np.empty((len(members), trace_capacity, len(TRACE_CHANNELS)))
        trace_counts = np.zeros(len(members), dtype=np.int64)
        _batch_kernel(kernel)(
            runs, plants, constants, noise, profiles, rows, tables, states, geometry.pieces,
            geometry.poses, geometry.table, geometry.length, geometry.table_step,
            geometry.nodes, geometry.weights, samples_s, samples_e, counts, statuses,
            end_times, traces, trace_counts)
        for j, i in enumerate(members):
            if statuses[j] == _OVERFLOW:
                results[i] = _scalar_fallback(scenarios[i], params[i], sideslip[i])
                continue
            trace = None
            if trace_every:
                kept = traces[j, :trace_counts[j]]
                trace = {name: kept[:, k].copy() for k, name in enumerate(TRACE_CHANNELS)}
            results[i] = BatchRun(status=_STATUS_NAMES[int(statuses[j])],
                                  implement_s=samples_s[j, :counts[j]].copy(),
                                  implement_error=samples_e[j, :counts[j]].copy(),
                                  end_time=float(end_times[j]), trace=trace)
    return [item for item in results if item is not None]


def _scalar_fallback(scenario: Scenario, params: object, sideslip: str) -> BatchRun:
    """A run whose samples outgrew the batch buffer, redone on the scalar engine."""
    from hitchtrack.controllers.registry import make_controller
    from hitchtrack.observers import make_sideslip
    from hitchtrack.simulation.simulator import simulate

    name = next(name for name, spec in CONTROLLERS.items()
                if spec.controller_kernel() is kernel_of(params))
    controller = make_controller(name, scenario.implement, vehicle=scenario.model_vehicle,
                                 params=params, path=scenario.path)
    result = simulate(scenario, controller,
                      sideslip=make_sideslip(sideslip, vehicle=scenario.model_vehicle))
    s = result.trace.implement_s
    inside = (s >= 0.0) & (s <= scenario.path.length)
    return BatchRun(status=result.status, implement_s=s[inside],
                    implement_error=result.trace.implement_error[inside],
                    end_time=float(result.trace.time[-1]))
