"""The batch engine: many closed-loop runs at once, in a compiled kernel.

:func:`simulate_batch` advances a list of runs — different paths, speeds, implement points,
gains, horizons, terrains, tools, sideslip sources and noise seeds — a block of up to
:data:`LANES` runs per thread of a numba ``prange``, each run through the loop of
:mod:`hitchtrack.simulation.step` (the kernels :func:`~hitchtrack.simulation.simulate` drives
from Python)::

    observation = env_reset(...)
    while running:
        command = tick(observation)          # the registered kernel's tick
        shift = shift_tick(shift_observation(observation, ...))   # a frame's, or 0
        observation = env_step(command, shift, ...)

with ``env_step``'s RK4 taken for the whole block at once (:func:`_run_block`,
:func:`~hitchtrack.simulation.step.lanes_rk4`), to the bit what each run's own would give.

The loop is compiled once per registered controller kernel, shift controller kernel and plant
(:func:`_batch_kernel`),
with the kernel's parameter row, table and state packed by its ``pack`` and ``init_state``
(with the scenario's model), the plant's row by its plant module. Nothing here is physics or
control: a run's result is the scalar engine's by construction, and does not depend on its
batch. The batch returns the on-path samples of the true implement error (what the metrics
need) and, on request, decimated traces, so memory grows with the number of runs times the
path length, chunk by chunk, never with the batch as a whole.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from hitchtrack._compiled import compiled, jitable, rebound
from hitchtrack.controllers.kernel import OBSERVATION_FIELDS, ControllerKernel
from hitchtrack.controllers.registry import CONTROLLERS, kernel_of
from hitchtrack.controllers.side_shift.kernel import ShiftControllerKernel
from hitchtrack.controllers.side_shift.registry import shift_kernel_of
from hitchtrack.models.plants import PLANTS
from hitchtrack.observers import SIDESLIP_SOURCES
from hitchtrack.params import ImplementPoint
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.simulation.step import (  # the loop's kernels: _batch_kernel rebinds them
    CLOCK_FIELDS,
    H5,
    LOOP_FIELDS,
    OVERFLOW,
    RUNNING,
    STATUS_NAMES,
    TICK_CHANNELS,
    TRACE_CHANNELS,
    RunArrays,
    env_reset,
    env_step,
    env_step_given,
    lanes_rk4,
    plant_loop,
    prepare_run,
    shift_observation,
)

__all__ = ["TRACE_CHANNELS", "BatchRun", "batch_params", "batch_supports", "simulate_batch"]

_STATUS = CLOCK_FIELDS.index("status")
_SAMPLES = CLOCK_FIELDS.index("samples")
_TRACED = CLOCK_FIELDS.index("traced")
_TICK = CLOCK_FIELDS.index("tick")
_LAST_TIME = CLOCK_FIELDS.index("last_time")
_STEP = CLOCK_FIELDS.index("step")
_DT = LOOP_FIELDS.index("dt")
_SUBSTEPS = LOOP_FIELDS.index("substeps")
_RATIO = LOOP_FIELDS.index("ratio")
_OBSERVATION_SIZE = len(OBSERVATION_FIELDS)
#: Most runs a thread advances together (a block, :func:`_run_block`).
LANES = 64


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
    ticks : dict of str to ndarray
        :data:`~hitchtrack.simulation.step.TICK_CHANNELS` at every controller tick (the
        effort statistics read them).
    """

    status: str
    implement_s: np.ndarray
    implement_error: np.ndarray
    end_time: float
    trace: dict[str, np.ndarray] | None = None
    ticks: dict[str, np.ndarray] | None = None


def batch_params() -> tuple[type, ...]:
    """Controller parameter types the batch engine runs (those of the registered kernels)."""
    kinds = [spec.controller_kernel() for spec in CONTROLLERS.values()]
    return tuple(kind.params for kind in kinds if kind is not None)


def batch_supports(scenario: Scenario, params: object, sideslip: str) -> bool:
    """Whether the batch engine can run this case.

    It runs the plants of :data:`hitchtrack.models.plants.PLANTS`, the controllers with a
    registered kernel (:func:`batch_params`) and the sideslip sources of
    :data:`hitchtrack.observers.SIDESLIP_SOURCES` (the observer with its default parameters).
    """
    return (scenario.plant in PLANTS and kernel_of(params) is not None
            and sideslip in SIDESLIP_SOURCES)


def _capacity(scenario: Scenario) -> int:
    """On-path samples to reserve for a run: 25 % more than the path takes, plus 2000."""
    steps = (scenario.path.length - scenario.start) / (scenario.speed * scenario.dt)
    return int(1.25 * steps) + 2000


def _tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
          info: np.ndarray, observation: Any) -> tuple[float, bool, int, bool]:
    """Where :func:`_run_block` calls the controller: :func:`_batch_kernel` binds a tick here."""
    raise NotImplementedError("the batch loop runs with a registered controller's tick bound")


def _shift_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                info: np.ndarray, observation: Any) -> tuple[float, bool, int]:
    """Where :func:`_run_block` calls the shift controller; :func:`_batch_kernel` binds one.

    This one stands for no shift controller: the frame, if any, is held centred.
    """
    return 0.0, False, 0


jitable(_shift_tick)


def _stored(observations: Any, lane: int, observation: Any) -> None:
    """Keep a lane's observation tuple in row ``lane`` of ``observations``."""
    for k in range(observations.shape[1]):
        observations[lane, k] = observation[k]


def _observation(row: Any) -> tuple[float, float, float, float, float, float, float, float,
                                     float, float, float, float, float, float]:
    """The observation tuple kept in ``row`` (:func:`_stored`)."""
    return (row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8], row[9],
            row[10], row[11], row[12], row[13])


def plant_lanes_ready(row: Any) -> bool:
    """Where :func:`_run_block` asks whether the plant's lanes take a run (bound per plant).

    This one stands for a plant without lanes: no run.
    """
    return False


def _rk4_lanes(t: float, xs: Any, commands: Any, rows: Any, h: float, substeps: int,
               work: Any) -> None:
    """Where :func:`_run_block` integrates its lanes together: none for this plant.

    :func:`_batch_kernel` binds a plant's :func:`~hitchtrack.simulation.step.lanes_rk4`.
    """


jitable(_stored)
jitable(_observation, inline=True)
jitable(_rk4_lanes)
jitable(plant_lanes_ready)


def _run_block(block: int, lanes: int, loops: Any, plants: Any, profiles: Any, observers: Any,
               noise: Any, steering_noise: Any, frame_noise: Any, states_x: Any, clocks: Any,
               pending: Any, observer_states: Any, work: Any, samples: Any, traces: Any,
               ticks: Any, rows: Any, tables: Any, states: Any, shift_rows: Any,
               shift_tables: Any, shift_states: Any, geometry: Any) -> None:
    """Runs ``block·lanes`` to ``(block + 1)·lanes − 1`` to their ends, in lockstep.

    Each run is the loop of :mod:`hitchtrack.simulation.step` (``env_reset``, then per tick
    the controller's tick and ``env_step``); the runs of the block take their ticks together.
    A run whose plant row ``plant_lanes_ready`` accepts (the plant module's; none without a
    derivative across lanes) and whose sub-steps are the block's is a *fast lane*: the block's
    RK4 (``_rk4_lanes``, :func:`~hitchtrack.simulation.step.lanes_rk4`) integrates the
    fast lanes' plant over the tick at once, laid out across runs, and
    :func:`~hitchtrack.simulation.step.env_step_given` takes the states it gives; the other
    runs take ``env_step``. The same arithmetic either way. ``_tick`` is bound to one
    controller's tick, ``_shift_tick`` to one shift controller's (or none), and the step's
    kernels to one plant's by :func:`_batch_kernel`. All runs of a call share ``dt`` and the
    control ratio.
    """
    first = block * lanes
    count = min(lanes, loops.shape[0] - first)
    size = states_x.shape[1]
    xs = np.zeros((size, count))
    lane_rows = np.zeros((plants.shape[1], count))
    commands = np.zeros(count)
    shifts = np.zeros(count)
    lanes_work = np.zeros((5, size, count))
    fast = np.zeros(count, dtype=np.bool_)
    observations = np.zeros((count, _OBSERVATION_SIZE))
    infos = np.zeros((count, 8))
    shift_infos = np.zeros((count, 8))
    substeps = int(loops[first, _SUBSTEPS])
    for lane in range(count):
        run = first + lane
        for k in range(plants.shape[1]):
            lane_rows[k, lane] = plants[run, k]
        fast[lane] = (plant_lanes_ready(plants[run])
                      and int(loops[run, _SUBSTEPS]) == substeps)
        _stored(observations, lane, env_reset(
            loops[run], plants[run], profiles[run], observers[run], noise[run],
            steering_noise[run], frame_noise[run], states_x[run], clocks[run], pending[run],
            observer_states[run], work[run], samples[run], traces[run], ticks[run], geometry))
    ratio = int(loops[first, _RATIO])
    dt = loops[first, _DT]
    sub_dt = dt / substeps
    history = np.zeros((ratio, size, count))
    while True:
        running = 0
        for lane in range(count):
            run = first + lane
            clock = clocks[run]
            if clock[_STATUS] != RUNNING:
                continue
            observation = _observation(observations[lane])
            command, _, _, h5 = _tick(rows[run], tables[run], states[run], geometry,
                                      infos[lane], observation)
            if not h5:
                clock[_STATUS] = H5
                continue
            shift, _, _ = _shift_tick(shift_rows[run], shift_tables[run], shift_states[run],
                                      geometry, shift_infos[lane],
                                      shift_observation(observation, clock, observation[6],
                                                        observation[7]))
            commands[lane] = command
            shifts[lane] = shift
            running += 1
        if running == 0:
            break
        # The fast lanes' plant over the tick, all ratio plant steps at once (their states
        # after each step kept in ``history``), from the step every running lane is at.
        step = -1
        for lane in range(count):
            run = first + lane
            if fast[lane] and clocks[run, _STATUS] == RUNNING:
                step = int(clocks[run, _STEP])
                for i in range(size):
                    xs[i, lane] = states_x[run, i]
        if step >= 0:
            for r in range(ratio):
                _rk4_lanes((step + r) * dt, xs, commands, lane_rows, sub_dt, substeps,
                           lanes_work)
                history[r] = xs
        # Then each running lane's tick: env_step, its plant steps from history in a fast lane.
        for lane in range(count):
            run = first + lane
            if clocks[run, _STATUS] != RUNNING:
                continue
            if fast[lane]:
                observation = env_step_given(
                    history, lane, shifts[lane], loops[run], plants[run], observers[run],
                    noise[run], steering_noise[run], frame_noise[run], states_x[run],
                    clocks[run], observer_states[run], samples[run], traces[run], ticks[run],
                    geometry)
            else:
                observation = env_step(
                    commands[lane], shifts[lane], loops[run], plants[run], profiles[run],
                    observers[run], noise[run], steering_noise[run], frame_noise[run],
                    states_x[run], clocks[run], pending[run], observer_states[run], work[run],
                    samples[run], traces[run], ticks[run], geometry)
            _stored(observations, lane, observation)


def _run_all(lanes, loops, plants, profiles, observers, noise, steering_noise, frame_noise,
             states_x, clocks, pending, observer_states, work, samples, traces, ticks, rows,
             tables, states, shift_rows, shift_tables, shift_states,
             geometry):  # type: ignore[no-untyped-def]
    blocks = (loops.shape[0] + lanes - 1) // lanes
    for block in _prange(blocks):
        _run_block(block, lanes, loops, plants, profiles, observers, noise, steering_noise,
                   frame_noise, states_x, clocks, pending, observer_states, work, samples,
                   traces, ticks, rows, tables, states, shift_rows, shift_tables,
                   shift_states, geometry)


# Sweeps fork worker processes after this process has run the parallel kernel: GNU OpenMP,
# numba's first choice on Linux, kills a forked child ("fork() called from a process already
# using GNU OpenMP"). Unless the user chose a layer, take a fork-safe one (TBB, or numba's own
# work queue).
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "forksafe"  # type: ignore[attr-defined]
_prange = numba.prange


_KERNELS: dict[tuple[str, int, int], Any] = {}


def _batch_kernel(plant: str, kernel: ControllerKernel,
                  shift: ShiftControllerKernel | None = None) -> Any:
    """The parallel loop compiled for one plant around two ticks (once each, cached).

    ``kernel.tick`` steers; ``shift.tick`` commands the frame (``None``: held centred).
    """
    key = (plant, id(kernel), id(shift))
    found = _KERNELS.get(key)
    if found is None:
        loop = plant_loop(plant)
        lanes = lanes_rk4(plant)
        one = rebound(_run_block, _tick=kernel.tick,
                      _shift_tick=_shift_tick if shift is None else shift.tick,
                      **{name: loop[name] for name in ("env_reset", "env_step",
                                                       "env_step_given")},
                      plant_lanes_ready=(plant_lanes_ready if lanes is None
                                         else PLANTS[plant].lanes_ready),
                      _rk4_lanes=_rk4_lanes if lanes is None else lanes)
        ticks = kernel.tick.__qualname__ + ("" if shift is None else shift.tick.__qualname__)
        tag = "".join(char if char.isalnum() else "_" for char in f"{plant}_{ticks}")
        found = compiled(_run_all, parallel=True, namespace=dict(globals(), _run_block=one),
                         name=tag)
        _KERNELS[key] = found
    return found


def _stacked(items: Sequence[np.ndarray]) -> np.ndarray:
    """Arrays of one shape rank stacked, each zero-padded to the largest (a row per run)."""
    shape = tuple(max(item.shape[k] for item in items) for k in range(items[0].ndim))
    out = np.zeros((len(items), *shape))
    for j, item in enumerate(items):
        out[j][tuple(slice(0, size) for size in item.shape)] = item
    return out


def simulate_batch(
    scenarios: Sequence[Scenario],
    params: Sequence[object],
    sideslip: Sequence[str],
    *,
    trace_every: int = 0,
    threads: int | None = None,
    shift: Sequence[object | None] | None = None,
    controlled: Sequence[ImplementPoint] | None = None,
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
    shift : sequence of dataclass or None, optional
        The shift controller of each run: parameters of a registered shift controller
        (:data:`~hitchtrack.controllers.side_shift.registry.SHIFT_CONTROLLERS`, picked by
        their type), packed with the run's centred implement, model and frame; ``None`` (and
        by default): none, a frame, if any, is held centred. A run with a shift controller
        needs a scenario with a ``side_shift``.
    controlled : sequence of ImplementPoint, optional
        The point each run's controller is built for; the scenario's implement by default
        (the coordinated shift controller's robot steers a nominal implement).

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
    shifts = list(shift) if shift is not None else [None] * len(scenarios)
    points = (list(controlled) if controlled is not None
              else [scenario.implement for scenario in scenarios])
    if not (len(shifts) == len(points) == len(scenarios)):
        raise ValueError("shift and controlled must have the length of scenarios")
    for index, (scenario, chosen_shift) in enumerate(zip(scenarios, shifts)):
        if chosen_shift is not None and scenario.side_shift is None:
            raise ValueError(f"run {index}: a shift controller needs a scenario with a "
                             "side_shift")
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
    groups: dict[tuple[int, str, int, int, float, int], list[int]] = {}
    kernels: dict[int, ControllerKernel] = {}
    shift_kernels: dict[int, ShiftControllerKernel | None] = {id(None): None}
    for index, scenario in enumerate(scenarios):
        kernel = kernel_of(params[index])
        assert kernel is not None  # batch_supports() checked it
        kernels[id(kernel)] = kernel
        chosen_shift = shifts[index]
        found_shift = None if chosen_shift is None else shift_kernel_of(chosen_shift)
        shift_kernels[id(found_shift)] = found_shift
        # A kernel call's runs share the path, the plant, the ticks, dt and the control ratio
        # (its blocks take their ticks and plant steps together).
        groups.setdefault((id(scenario.path), scenario.plant_kernel_name, id(kernel),
                           id(found_shift), scenario.dt, scenario.control_ratio),
                          []).append(index)
    packs: dict[tuple[Any, ...], Any] = {}
    for (_, plant, kernel_id, shift_id, _, _), members in groups.items():
        kernel = kernels[kernel_id]
        shift_controller = shift_kernels[shift_id]
        path = scenarios[members[0]].path
        packed = []
        for i in members:
            # The controller is built with the model, what it believes the robot is.
            key = (id(path), params[i], points[i], scenarios[i].model_vehicle)
            if key not in packs:  # a pack is a pure function of these and the path
                packs[key] = kernel.pack(params[i], points[i], scenarios[i].model_vehicle, path)
            packed.append(packs[key])
        capacity = max(_capacity(scenarios[i]) for i in members)
        prepared: list[RunArrays] = [
            prepare_run(scenarios[i], preview=item.preview_distance, sideslip=sideslip[i],
                        trace_every=trace_every, capacity=capacity)[1]
            for i, item in zip(members, packed)]
        # Inputs and state stacked; the output buffers (samples, trace, ticks) only
        # allocated: the kernel writes them before any read, so their pages are touched only
        # as far as a run gets (memory grows with the samples taken, not the capacity).
        arrays = [_stacked([getattr(item, name) for item in prepared])
                  for name in ("loop", "plant", "profile", "observer", "noise",
                               "steering_noise", "frame_noise", "x", "clock", "pending",
                               "observer_state", "work")]
        arrays += [np.empty((len(prepared), *(max(getattr(item, name).shape[k]
                                                   for item in prepared) for k in range(2))))
                   for name in ("samples", "trace", "ticks")]
        rows = _stacked([item.row for item in packed])
        tables = _stacked([item.table for item in packed])
        states = _initial_states(kernel.init_state(), len(members))
        shift_rows, shift_tables, shift_states = _shift_arrays(
            shift_controller, [scenarios[i] for i in members], [shifts[i] for i in members],
            path)
        # Blocks of at most LANES runs, at least one per thread.
        lanes = max(1, min(LANES, -(-len(members) // numba.get_num_threads())))
        _batch_kernel(plant, kernel, shift_controller)(
            lanes, *arrays, rows, tables, states, shift_rows, shift_tables, shift_states,
            tuple(path.geometry))
        clocks, samples, traces, ticks = arrays[8], arrays[12], arrays[13], arrays[14]
        for j, i in enumerate(members):
            status = int(clocks[j, _STATUS])
            if status == OVERFLOW:
                results[i] = _scalar_fallback(scenarios[i], params[i], sideslip[i], shifts[i],
                                              points[i])
                continue
            trace = None
            if trace_every:
                kept = traces[j, :int(clocks[j, _TRACED])]
                trace = {name: kept[:, k].copy() for k, name in enumerate(TRACE_CHANNELS)}
            count = int(clocks[j, _SAMPLES])
            recorded = ticks[j, :min(int(clocks[j, _TICK]), ticks.shape[1])]
            results[i] = BatchRun(status=STATUS_NAMES[status],
                                  implement_s=samples[j, 0, :count].copy(),
                                  implement_error=samples[j, 1, :count].copy(),
                                  end_time=float(clocks[j, _LAST_TIME]), trace=trace,
                                  ticks={name: recorded[:, k].copy()
                                         for k, name in enumerate(TICK_CHANNELS)})
    return [item for item in results if item is not None]


def _initial_states(first: np.ndarray, runs: int) -> np.ndarray:
    """``runs`` copies of a tick's initial state (at least one entry each)."""
    states = np.zeros((runs, max(1, first.shape[0])))
    states[:, :first.shape[0]] = first
    return states


def _shift_arrays(kernel: ShiftControllerKernel | None, scenarios: Sequence[Scenario],
                  params: Sequence[object | None], path: Any
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The shift ticks' rows, tables and states of a group (placeholders without one)."""
    if kernel is None:
        return np.zeros((len(scenarios), 1)), np.zeros((len(scenarios), 1, 1)), np.zeros(
            (len(scenarios), 1))
    packs = [kernel.pack(chosen, scenario.implement, scenario.model_vehicle,
                         scenario.side_shift, path)
             for scenario, chosen in zip(scenarios, params)]
    return (_stacked([item.row for item in packs]), _stacked([item.table for item in packs]),
            _initial_states(kernel.init_state(), len(scenarios)))


def _scalar_fallback(scenario: Scenario, params: object, sideslip: str,
                     shift: object | None, controlled: ImplementPoint) -> BatchRun:
    """A run whose samples outgrew the batch buffer, redone on the scalar engine."""
    from hitchtrack.controllers.registry import make_controller
    from hitchtrack.controllers.side_shift.registry import ShiftController, shift_name_of
    from hitchtrack.observers import make_sideslip
    from hitchtrack.simulation.simulator import simulate

    name = next(name for name, spec in CONTROLLERS.items()
                if spec.controller_kernel() is kernel_of(params))
    controller = make_controller(name, controlled, vehicle=scenario.model_vehicle,
                                 params=params, path=scenario.path)
    shifter = None
    if shift is not None and scenario.side_shift is not None:
        shifter = ShiftController(shift_name_of(shift), implement=scenario.implement,
                                  shift=scenario.side_shift, path=scenario.path, params=shift,
                                  vehicle=scenario.model_vehicle)
    result = simulate(scenario, controller,
                      sideslip=make_sideslip(sideslip, vehicle=scenario.model_vehicle),
                      shift=shifter)
    s = result.trace.implement_s
    inside = (s >= 0.0) & (s <= scenario.path.length)
    control = result.control
    return BatchRun(status=result.status, implement_s=s[inside],
                    implement_error=result.trace.implement_error[inside],
                    end_time=float(result.trace.time[-1]),
                    ticks={"time": control.time, "wheel_angle": control.wheel_angle,
                           "centre_error": control.centre_error,
                           "shift": (np.zeros_like(control.time) if control.shift is None
                                     else control.shift)})
