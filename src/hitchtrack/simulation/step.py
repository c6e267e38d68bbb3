"""The closed loop's environment step, written once: every engine runs these kernels.

Like Gymnasium's functional environments, the plant side of a run is a pair of pure kernels on
a run's arrays:

* :func:`env_reset` puts the plant at the start pose, records the ground truth there and
  returns the first observation;
* :func:`env_step` takes the steering command of one controller tick, integrates the plant
  over the control period (``ratio`` plant steps of ``dt``, each with its RK4 sub-steps and the
  actuator's dead time), records the ground truth after every plant step, checks the end
  conditions and returns the next observation.

An observation is the tuple :data:`hitchtrack.controllers.kernel.OBSERVATION_FIELDS`: the
sensor (GNSS noise of the pose of O, steering-angle noise), the one observe kernel
(:func:`hitchtrack.paths.projection.observe_pose`), the sideslip source (none, the observer
:func:`~hitchtrack.observers.linear_tangent.observer_update`, the oracle, or the caller's) and
the measured steering (wheel angle plus the sensor's offset).

A robot carrying a side-shift frame is one more plant (``"<robot>+side-shift"`` in
:data:`~hitchtrack.models.plants.PLANTS`): :func:`env_step` then takes a second input, the
shift command q_c [m], held over the tick (no dead time); the truth's implement is
(I_s, I_y0 + q) (:func:`~hitchtrack.models.side_shift.shifted_implement_point` at the true q);
the sensor reads the frame (q_m) and, with a second antenna, the implement point, their noise
from their own random stream; the shift controller reads :func:`shift_observation`. Without a
frame q = 0 and the shift command is ignored: the numbers are those of the loop without it.

Every loop is then the same two lines, whatever drives it::

    observation = env_reset(...)
    while status == RUNNING:
        command = tick(observation)            # a controller: compiled, Python, the tracker
        observation = env_step(command, ...)

:func:`hitchtrack.simulation.simulate` runs it from Python around ``controller.step``, the
batch engine (:mod:`hitchtrack.simulation.batch`) compiled around a registered kernel's
``tick``, :func:`~hitchtrack.simulation.tracked.simulate_tracked` around the runtime tracker and
:func:`hitchtrack.wire.sim.robot_sim` around the robot's wires: a batch run equals a scalar run
by construction. The plant is chosen by :data:`hitchtrack.models.plants.PLANTS`
(:func:`plant_loop` specialises these kernels to one plant module).

The run's arrays (:class:`RunArrays`): the plant state ``x``; ``clock`` (time, step and tick
counters, status, the matches' hints, the actuator's pending commands' ring-buffer indices,
the buffers' fill counts); the pending commands; the observer's state; the buffers of the
on-path samples and of the trace (:data:`TRACE_CHANNELS` every ``trace_every`` plant steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._compiled import compiled, inlined, jitable, specialised
from hitchtrack.controllers.kernel import (
    ARC_LENGTH,
    HAS_YAW_RATE,
    POSE_HEADING,
    POSE_X,
    POSE_Y,
    SPEED,
    STEERING,
    YAW_RATE,
)
from hitchtrack.models.dynamic import (  # the default binding; plant_loop rebinds them
    plant_actuator,
    plant_derivative,
    plant_derivative_lanes,
    plant_initial,
    plant_outputs,
)
from hitchtrack.models.plants import PLANTS, PlantKernel
from hitchtrack.models.plants import no_frame as plant_frame  # rebound by plant_loop
from hitchtrack.models.plants import no_hold as plant_hold_shift
from hitchtrack.models.side_shift import (
    shift_measurement,
    shifted_implement_point,
    side_shift_row,
)
from hitchtrack.observers.linear_tangent import (
    OBSERVER_PRESETS,
    observer_constants,
    observer_update,
)
from hitchtrack.observers.linear_tangent import STATE_SIZE as OBSERVER_STATE_SIZE
from hitchtrack.paths.projection import MATCH_WINDOW, observe_pose, project_point, track_point
from hitchtrack.simulation.scenario import Scenario

__all__ = [
    "CLOCK_FIELDS",
    "LOOP_FIELDS",
    "OVERFLOW",
    "RUNNING",
    "SIDESLIP_CODES",
    "STATUS_NAMES",
    "TICK_CHANNELS",
    "TRACE_CHANNELS",
    "RunArrays",
    "compiled_loop",
    "env_reset",
    "env_step",
    "env_step_given",
    "lanes_rk4",
    "plant_loop",
    "prepare_run",
    "shift_observation",
]

#: Status codes of a run.
RUNNING, COMPLETED, DIVERGED, TIMEOUT, H5, OVERFLOW, STOPPED = range(7)
#: Status code → the name a result reports (``OVERFLOW``: the buffers were too small).
STATUS_NAMES = {RUNNING: "running", COMPLETED: "completed", DIVERGED: "diverged",
                TIMEOUT: "timeout", H5: "h5", OVERFLOW: "overflow", STOPPED: "stopped"}
#: Sideslip sources the step computes: β = 0, the observer, the plant's true angles.
#: ``external``: β = 0 in the observation, the caller's estimator fills it in.
SIDESLIP_CODES = {"none": 0, "observer": 1, "oracle": 2, "external": 3}
_OBSERVER = SIDESLIP_CODES["observer"]
_ORACLE = SIDESLIP_CODES["oracle"]

#: Entries of a run's loop row: implement point, rates, limits, noise, sideslip source, start.
LOOP_FIELDS = ("implement_forward", "implement_left", "dt", "substeps", "ratio",
               "control_period", "time_limit", "divergence", "position_noise", "heading_noise",
               "steering_noise", "sideslip", "preview", "rear_x0", "rear_y0", "heading0",
               "steering0", "rear_hint0", "implement_hint0", "trace_every")
(_I_S, _I_Y, _DT, _SUBSTEPS, _RATIO, _CONTROL_PERIOD, _TIME_LIMIT, _DIVERGENCE,
 _POSITION_NOISE, _HEADING_NOISE, _STEERING_NOISE, _SIDESLIP, _PREVIEW, _REAR_X0, _REAR_Y0,
 _HEADING0, _STEERING0, _REAR_HINT0, _IMPLEMENT_HINT0, _TRACE_EVERY) = range(len(LOOP_FIELDS))

#: Entries of a run's clock (its mutable scalars).
CLOCK_FIELDS = ("time", "step", "tick", "status", "rear_hint", "implement_hint", "acting",
                "first", "waiting", "samples", "traced", "last_time", "true_rear",
                "true_front", "centre_hint", "shift_reading", "antenna_x", "antenna_y",
                "implement_previous")
(_TIME, _STEP, _TICK, _STATUS, _REAR_HINT, _IMPLEMENT_HINT, _ACTING, _FIRST, _WAITING,
 _SAMPLES, _TRACED, _LAST_TIME, _TRUE_REAR, _TRUE_FRONT, _CENTRE_HINT, _SHIFT_READING,
 _ANTENNA_X, _ANTENNA_Y, _IMPLEMENT_PREVIOUS) = range(len(CLOCK_FIELDS))

#: Channels recorded at every controller tick, in order: time [s], the true wheel angle δ
#: [rad], the true signed lateral error of O [m] and the true frame position q [m] (0 without
#: frame): what the effort statistics read.
TICK_CHANNELS = ("time", "wheel_angle", "centre_error", "shift")

#: Channels of the trace, in order (those of :class:`hitchtrack.simulation.result.PlantTrace`).
TRACE_CHANNELS = ("time", "rear_x", "rear_y", "heading", "implement_x", "implement_y",
                  "implement_s", "implement_error", "steering", "sideslip_rear",
                  "sideslip_front")


@dataclass
class RunArrays:
    """The arrays one run's kernels read and update (one row of the batch's arrays).

    Attributes
    ----------
    loop : ndarray
        The loop row (:data:`LOOP_FIELDS`).
    plant : ndarray
        The plant's parameter row (with a frame: then the frame's,
        :data:`~hitchtrack.models.side_shift.SHIFT_ROW_FIELDS`); ``profile`` its table.
    observer : ndarray
        The observer's constants (:func:`~hitchtrack.observers.linear_tangent.
        observer_constants`).
    noise : ndarray
        Standard normal draws of the pose sensor, three per tick, in the order the ticks
        use them; ``steering_noise`` one per tick for the steering sensor; ``frame_noise``
        three per tick for the frame sensor and the second antenna (x, y).
    x, clock, pending, observer_state, work : ndarray
        The plant state, :data:`CLOCK_FIELDS`, the commands in flight (2 × slots: arrival
        time [s], command [rad]), the observer's state and the RK4's scratch (6 × state).
    samples : ndarray
        (2, capacity): abscissa [m] and signed error [m] of the true implement at every plant
        step where it is on the path.
    trace : ndarray
        (capacity, :data:`TRACE_CHANNELS`).
    ticks : ndarray
        (ticks, :data:`TICK_CHANNELS`), a row per controller tick (the clock's ``tick``
        counts them).
    """

    loop: np.ndarray
    plant: np.ndarray
    profile: np.ndarray
    observer: np.ndarray
    noise: np.ndarray
    steering_noise: np.ndarray
    frame_noise: np.ndarray
    x: np.ndarray
    clock: np.ndarray
    pending: np.ndarray
    observer_state: np.ndarray
    work: np.ndarray
    samples: np.ndarray
    trace: np.ndarray
    ticks: np.ndarray

    @classmethod
    def empty(cls, kernel: PlantKernel, loop: np.ndarray, plant: np.ndarray,
              profile: np.ndarray, observer: np.ndarray, noise: np.ndarray,
              steering_noise: np.ndarray, frame_noise: np.ndarray, slots: int,
              capacity: int, trace_capacity: int, tick_capacity: int) -> RunArrays:
        """Fresh arrays for one run (:func:`env_reset` initialises them)."""
        return cls(loop, plant, profile, observer, noise, steering_noise, frame_noise,
                   np.zeros(kernel.state_size), np.zeros(len(CLOCK_FIELDS)),
                   np.zeros((2, max(1, slots))), np.zeros(OBSERVER_STATE_SIZE),
                   np.zeros((6, kernel.state_size)), np.empty((2, capacity)),
                   np.empty((trace_capacity, len(TRACE_CHANNELS))),
                   np.empty((tick_capacity, len(TICK_CHANNELS))))

    def arguments(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order :func:`env_reset` and :func:`env_step` take them."""
        return (self.loop, self.plant, self.profile, self.observer, self.noise,
                self.steering_noise, self.frame_noise, self.x, self.clock, self.pending,
                self.observer_state, self.work, self.samples, self.trace, self.ticks)


def prepare_run(scenario: Scenario, *, preview: float, sideslip: str = "none",
                observer: tuple[float, ...] | None = None, trace_every: int = 1,
                capacity: int | None = None) -> tuple[PlantKernel, RunArrays]:
    """The plant kernel and fresh arrays of one run of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run.
    preview : float
        The controller's preview distance (where ``curvature_ahead`` is read) [m].
    sideslip : str
        A key of :data:`SIDESLIP_CODES`.
    observer : tuple of float, optional
        The observer's constants; by default those of its default parameters with the
        model's wheelbase (what the controller believes the robot is).
    trace_every : int
        Record the trace every this many plant steps (0: none).
    capacity : int, optional
        On-path samples to reserve; by default one per plant step of the time limit (a
        run cannot overflow).
    """
    plant = scenario.build_plant()
    kernel = PLANTS[scenario.plant_kernel_name]
    start = scenario.start_pose()
    plant_values, profile = kernel.row(plant)
    frame = scenario.side_shift
    if frame is not None:
        plant_values = np.concatenate([plant_values, side_shift_row(frame, plant)])
    sensor = scenario.sensor
    values = {
        "implement_forward": scenario.implement.forward,
        "implement_left": scenario.implement.left, "dt": scenario.dt,
        "substeps": scenario.substeps(plant), "ratio": scenario.control_ratio,
        "control_period": scenario.control_period, "time_limit": scenario.duration_limit,
        "divergence": scenario.divergence_threshold, "position_noise": sensor.position_noise,
        "heading_noise": sensor.heading_noise, "steering_noise": sensor.steering_noise,
        "sideslip": SIDESLIP_CODES[sideslip], "preview": preview, "rear_x0": start.rear_x,
        "rear_y0": start.rear_y, "heading0": start.heading, "steering0": start.steering,
        "rear_hint0": start.rear_hint, "implement_hint0": scenario.start,
        "trace_every": trace_every,
    }
    loop = np.array([float(values[name]) for name in LOOP_FIELDS])
    if observer is None:
        observer = observer_constants(OBSERVER_PRESETS["default"],
                                      scenario.model_vehicle.wheelbase)
    ticks = int(scenario.duration_limit / scenario.control_period) + 2
    # Three normals per tick for the pose, drawn as successive standard_normal(3) calls
    # would; the steering sensor's from their own stream (the pose draws stay the same).
    noise = (np.random.default_rng(scenario.seed).standard_normal(3 * ticks)
             if sensor.position_noise != 0.0 or sensor.heading_noise != 0.0 else np.zeros(1))
    steering_noise = (np.random.default_rng([scenario.seed, 2]).standard_normal(ticks)
                      if sensor.steering_noise != 0.0 else np.zeros(1))
    frame_noise = (np.random.default_rng([scenario.seed, 3]).standard_normal(3 * ticks)
                   if frame is not None and (frame.sensor_noise or frame.antenna_noise)
                   else np.zeros(1))
    steps = int(scenario.duration_limit / scenario.dt) + 2
    capacity = steps if capacity is None else capacity
    trace_capacity = capacity // trace_every + 1 if trace_every else 0
    tick_capacity = min(ticks, capacity // scenario.control_ratio + 2)
    # Commands in flight at most: one per control period over the dead time, plus one.
    slots = math.ceil(scenario.actuator.dead_time / scenario.control_period) + 2
    arrays = RunArrays.empty(kernel, loop, plant_values, profile,
                             np.array(observer, dtype=float), noise, steering_noise,
                             frame_noise, slots, capacity, trace_capacity, tick_capacity)
    return kernel, arrays


def _rk4(t: float, x: Any, command: float, plant: Any, profile: Any, h: float,
         work: Any) -> None:
    """One classical RK4 step of ``h`` [s] of the plant in ``x``, command held.

    Every stage is evaluated at the step's start time plus its offset, as
    :func:`hitchtrack.simulation.integrators.rk4_step` does.
    """
    size = x.shape[0]
    half = 0.5 * h
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    stage = work[4]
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
    sixth = h / 6.0
    for i in range(size):
        x[i] = x[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def _truth(loop: Any, plant: Any, x: Any, clock: Any, geometry: Any, samples: Any,
           trace: Any) -> None:
    """Record the ground truth at the clock's time; end the run when the implement is done.

    The implement error is the signed distance from the true implement point (with the
    frame at its true q) to its closest path point; ``"completed"`` when that point reaches
    the path end, ``"diverged"`` past the divergence threshold.
    """
    pieces, poses, table, length, table_step, nodes, weights = geometry
    t = clock[_TIME]
    clock[_LAST_TIME] = t
    rear_x, rear_y, heading, steering, _, true_rear, true_front = plant_outputs(x, plant)
    clock[_TRUE_REAR] = true_rear
    clock[_TRUE_FRONT] = true_front
    shift = plant_frame(x, plant)[0]
    sin_h = math.sin(heading)
    cos_h = math.cos(heading)
    implement_x, implement_y = shifted_implement_point(
        rear_x, rear_y, cos_h, sin_h, loop[_I_S], loop[_I_Y], shift)
    # Matched within the window around the last match, Newton started from the match
    # extrapolated from the last two (the implement moves smoothly along the path).
    hint = clock[_IMPLEMENT_HINT]
    matched_s, matched_d = track_point(pieces, poses, table, length, table_step, nodes,
                                       weights, implement_x, implement_y, hint,
                                       2.0 * hint - clock[_IMPLEMENT_PREVIOUS], MATCH_WINDOW)
    clock[_IMPLEMENT_PREVIOUS] = hint
    clock[_IMPLEMENT_HINT] = matched_s
    if 0.0 <= matched_s <= length:
        count = int(clock[_SAMPLES])
        if count >= samples.shape[1]:
            clock[_STATUS] = OVERFLOW
            return
        samples[0, count] = matched_s
        samples[1, count] = matched_d
        clock[_SAMPLES] = count + 1
    every = int(loop[_TRACE_EVERY])
    if every > 0 and int(clock[_STEP]) % every == 0:
        row = int(clock[_TRACED])
        if row < trace.shape[0]:
            trace[row, 0] = t
            trace[row, 1] = rear_x
            trace[row, 2] = rear_y
            trace[row, 3] = heading
            trace[row, 4] = implement_x
            trace[row, 5] = implement_y
            trace[row, 6] = matched_s
            trace[row, 7] = matched_d
            trace[row, 8] = steering
            trace[row, 9] = true_rear
            trace[row, 10] = true_front
            clock[_TRACED] = row + 1
    if matched_s >= length:
        clock[_STATUS] = COMPLETED
    elif abs(matched_d) > loop[_DIVERGENCE]:
        clock[_STATUS] = DIVERGED


def _sense(loop: Any, plant: Any, observer: Any, noise: Any, steering_noise: Any,
           frame_noise: Any, x: Any, clock: Any, observer_state: Any, ticks: Any,
           geometry: Any
           ) -> tuple[float, float, float, float, float, float, float, float, float, float,
                      float, float, float, float]:
    """The observation of this tick (:data:`~hitchtrack.controllers.kernel.OBSERVATION_FIELDS`).

    The pose of O with GNSS noise, the steering angle through its sensor (offset and noise),
    the Frenet observation of O, and the sideslip source's estimates. Records the tick's row
    of ``ticks`` (:data:`TICK_CHANNELS`: the true wheel angle, the true error of O, the true
    q) and the frame's readings in the clock (``shift_reading``, ``antenna_x``/``_y``, NaN
    without antenna; :func:`shift_observation`).
    """
    pieces, poses, table, length, table_step, nodes, weights = geometry
    rear_x, rear_y, heading, steering, yaw_rate, true_rear, true_front = plant_outputs(x, plant)
    _, sensor_offset = plant_actuator(plant)
    tick = int(clock[_TICK])
    clock[_TICK] = tick + 1
    if tick < ticks.shape[0]:
        centre_s, centre_error = project_point(pieces, poses, table, length, table_step, nodes,
                                               weights, rear_x, rear_y, clock[_CENTRE_HINT],
                                               True, MATCH_WINDOW)
        clock[_CENTRE_HINT] = centre_s
        ticks[tick, 0] = clock[_TIME]
        ticks[tick, 1] = steering
        ticks[tick, 2] = centre_error
    shift, stroke, shift_noise, antenna_noise = plant_frame(x, plant)
    if tick < ticks.shape[0]:
        ticks[tick, 3] = shift
    reading = 0.0
    if shift_noise != 0.0:
        reading = shift_noise * frame_noise[3 * tick]
    clock[_SHIFT_READING] = shift_measurement(shift, reading, stroke)
    antenna_x = math.nan
    antenna_y = math.nan
    if not math.isnan(antenna_noise):
        antenna_x, antenna_y = shifted_implement_point(
            rear_x, rear_y, math.cos(heading), math.sin(heading), loop[_I_S], loop[_I_Y],
            shift)
        if antenna_noise != 0.0:
            antenna_x += antenna_noise * frame_noise[3 * tick + 1]
            antenna_y += antenna_noise * frame_noise[3 * tick + 2]
    clock[_ANTENNA_X] = antenna_x
    clock[_ANTENNA_Y] = antenna_y
    measured_x = rear_x
    measured_y = rear_y
    measured_h = heading
    position_noise = loop[_POSITION_NOISE]
    heading_noise = loop[_HEADING_NOISE]
    if position_noise != 0.0 or heading_noise != 0.0:
        measured_x = rear_x + position_noise * noise[3 * tick]
        measured_y = rear_y + position_noise * noise[3 * tick + 1]
        measured_h = heading + heading_noise * noise[3 * tick + 2]
    measured_steering = steering + sensor_offset
    if loop[_STEERING_NOISE] != 0.0:
        measured_steering += loop[_STEERING_NOISE] * steering_noise[tick]
    rear_s, rear_d, heading_error, curvature, curvature_ahead = observe_pose(
        pieces, poses, table, length, table_step, nodes, weights, measured_x, measured_y,
        measured_h, clock[_REAR_HINT], True, MATCH_WINDOW, loop[_PREVIEW])
    clock[_REAR_HINT] = rear_s
    speed = plant[0]
    beta_rear = 0.0
    beta_front = 0.0
    source = int(loop[_SIDESLIP])
    if source == _OBSERVER:
        beta_rear, beta_front = observer_update(
            observer_state, observer, rear_d, wrap_angle(heading_error), curvature, speed,
            measured_steering, rear_s, loop[_CONTROL_PERIOD])
    elif source == _ORACLE:
        beta_rear = true_rear
        beta_front = true_front
    return (rear_d, heading_error, curvature, curvature_ahead, speed, measured_steering,
            beta_rear, beta_front, yaw_rate, 1.0, rear_s, measured_x, measured_y, measured_h)


def _no_observation() -> tuple[float, float, float, float, float, float, float, float, float,
                               float, float, float, float, float]:
    nan = math.nan
    return (nan, nan, nan, nan, nan, nan, nan, nan, nan, 0.0, nan, nan, nan, nan)


def _advance(loop: Any, plant: Any, profile: Any, x: Any, clock: Any, pending: Any,
             work: Any, command: float, sent: bool) -> None:
    """Integrate the plant over one plant step ``dt``, the command held.

    When ``sent`` (a tick) the command is sent: it reaches the actuator ``dead_time`` later,
    exactly (the sub-step in which it arrives is split at that instant).
    """
    t = clock[_TIME]
    substeps = int(loop[_SUBSTEPS])
    sub_dt = loop[_DT] / substeps
    dead_time, _ = plant_actuator(plant)
    delayed = dead_time != 0.0
    slots = pending.shape[1]
    first = int(clock[_FIRST])
    waiting = int(clock[_WAITING])
    acting = clock[_ACTING] if delayed else command
    if sent and delayed:
        slot = (first + waiting) % slots
        pending[0, slot] = t + dead_time
        pending[1, slot] = command
        waiting += 1
    for j in range(substeps):
        begin = t + j * sub_dt
        end = begin + sub_dt
        while waiting > 0 and pending[0, first] <= begin:
            acting = pending[1, first]
            first = (first + 1) % slots
            waiting -= 1
        here = begin
        # One RK4 step per piece of the sub-step between commands' arrivals (one call site,
        # so that the step is inlined once).
        while True:
            split = waiting > 0 and pending[0, first] < end
            stop = pending[0, first] if split else end
            _rk4(t, x, acting, plant, profile,
                 sub_dt if here == begin and not split else stop - here, work)
            if not split:
                break
            here = stop
            acting = pending[1, first]
            first = (first + 1) % slots
            waiting -= 1
    if delayed:
        clock[_FIRST] = first
        clock[_WAITING] = waiting
        clock[_ACTING] = acting


def _plant_step_end(loop: Any, plant: Any, x: Any, clock: Any, geometry: Any, samples: Any,
                    trace: Any) -> bool:
    """After a plant step: the clock advanced, the truth recorded; whether the run goes on.

    Past the time limit the run ends ``"timeout"`` (no truth recorded for that step).
    """
    step = int(clock[_STEP]) + 1
    clock[_STEP] = step
    clock[_TIME] = step * loop[_DT]
    if clock[_TIME] > loop[_TIME_LIMIT]:
        clock[_STATUS] = TIMEOUT
        return False
    _truth(loop, plant, x, clock, geometry, samples, trace)
    return clock[_STATUS] == RUNNING


def _rk4_lanes(t: float, xs: Any, commands: Any, rows: Any, h: float, substeps: int,
               work: Any) -> None:
    """``substeps`` steps of :func:`_rk4` of every lane at once, states laid out across runs.

    ``xs`` is (state, lanes), ``commands`` one per lane, ``rows`` (plant row, lanes), ``work``
    (5, state, lanes). Lane by lane the arithmetic of :func:`_rk4` (the plant's
    ``plant_derivative_lanes``, the same operations in the same order, every stage at ``t``
    plus its offset), so a run gets the same state to the bit; the loops over the lanes
    vectorise (:func:`lanes_rk4` compiles it with the derivative inlined). One call site of
    the derivative, in a loop over the four stages, keeps the inlined body small.
    """
    size = xs.shape[0]
    lanes = xs.shape[1]
    half = 0.5 * h
    sixth = h / 6.0
    stage = work[4]
    for _ in range(substeps):
        for i in range(size):
            for lane in range(lanes):
                stage[i, lane] = xs[i, lane]
        for k in range(4):
            rates = work[k]
            offset = 0.0 if k == 0 else (h if k == 3 else half)
            for lane in range(lanes):
                plant_derivative_lanes(t + offset, stage, lane, commands[lane], rows, rates)
            if k < 3:
                weight = h if k == 2 else half
                for i in range(size):
                    for lane in range(lanes):
                        stage[i, lane] = xs[i, lane] + weight * rates[i, lane]
        for i in range(size):
            for lane in range(lanes):
                xs[i, lane] = xs[i, lane] + sixth * (work[0, i, lane] + 2.0 * work[1, i, lane]
                                                     + 2.0 * work[2, i, lane]
                                                     + work[3, i, lane])


def env_reset(loop: Any, plant: Any, profile: Any, observer: Any, noise: Any,
              steering_noise: Any, frame_noise: Any, x: Any, clock: Any, pending: Any,
              observer_state: Any, work: Any, samples: Any, trace: Any, ticks: Any, geometry: Any
              ) -> tuple[float, float, float, float, float, float, float, float, float, float,
                         float, float, float, float]:
    """Start a run: the plant at the start pose, the truth recorded, the first observation.

    ``geometry`` is the path's :attr:`~hitchtrack.paths.Path.geometry` arrays as a tuple.
    Before the first command arrives (dead time) the actuator holds the measured start angle.
    The observation is all NaN when the run ended at its start (``clock[status]``).
    """
    for i in range(clock.shape[0]):
        clock[i] = 0.0
    for i in range(observer_state.shape[0]):
        observer_state[i] = 0.0
    clock[_STATUS] = RUNNING
    clock[_REAR_HINT] = loop[_REAR_HINT0]
    clock[_CENTRE_HINT] = loop[_REAR_HINT0]
    clock[_IMPLEMENT_HINT] = loop[_IMPLEMENT_HINT0]
    clock[_IMPLEMENT_PREVIOUS] = loop[_IMPLEMENT_HINT0]
    plant_initial(loop[_REAR_X0], loop[_REAR_Y0], loop[_HEADING0], loop[_STEERING0], plant, x)
    _, sensor_offset = plant_actuator(plant)
    clock[_ACTING] = loop[_STEERING0] + sensor_offset
    if loop[_TIME_LIMIT] < 0.0:
        clock[_STATUS] = TIMEOUT
        return _no_observation()
    _truth(loop, plant, x, clock, geometry, samples, trace)
    if clock[_STATUS] != RUNNING:
        return _no_observation()
    return _sense(loop, plant, observer, noise, steering_noise, frame_noise, x, clock,
                  observer_state, ticks, geometry)


def env_step(command: float, shift_command: float, loop: Any, plant: Any, profile: Any,
             observer: Any, noise: Any, steering_noise: Any, frame_noise: Any, x: Any,
             clock: Any, pending: Any, observer_state: Any, work: Any, samples: Any,
             trace: Any, ticks: Any, geometry: Any
             ) -> tuple[float, float, float, float, float, float, float, float, float, float,
                        float, float, float, float]:
    """One controller tick of the plant: ``command`` [rad] over ``ratio`` plant steps.

    ``shift_command`` [m] is the frame's command over the tick (ignored without frame).

    After every plant step the truth is recorded and the end conditions checked; past the time
    limit the run ends ``"timeout"``. Returns the next tick's observation (all NaN once the run
    has ended).
    """
    plant_hold_shift(x, shift_command)
    for r in range(int(loop[_RATIO])):
        _advance(loop, plant, profile, x, clock, pending, work, command, r == 0)
        if not _plant_step_end(loop, plant, x, clock, geometry, samples, trace):
            return _no_observation()
    return _sense(loop, plant, observer, noise, steering_noise, frame_noise, x, clock,
                  observer_state, ticks, geometry)


def env_step_given(states: Any, lane: int, shift_command: float, loop: Any, plant: Any,
                   observer: Any, noise: Any, steering_noise: Any, frame_noise: Any, x: Any,
                   clock: Any, observer_state: Any, samples: Any, trace: Any, ticks: Any,
                   geometry: Any
                   ) -> tuple[float, float, float, float, float, float, float, float, float,
                              float, float, float, float, float]:
    """:func:`env_step` with its plant steps given, ``states[r, :, lane]`` after step r.

    The batch engine's lanes integrate them (:func:`lanes_rk4`). The rest is
    :func:`env_step`'s: the truth after every plant step, the end conditions, the next
    observation.
    """
    plant_hold_shift(x, shift_command)
    for r in range(int(loop[_RATIO])):
        for i in range(x.shape[0]):
            x[i] = states[r, i, lane]
        if not _plant_step_end(loop, plant, x, clock, geometry, samples, trace):
            return _no_observation()
    return _sense(loop, plant, observer, noise, steering_noise, frame_noise, x, clock,
                  observer_state, ticks, geometry)


def shift_observation(observation: Any, clock: Any, beta_rear: float, beta_front: float
                      ) -> tuple[float, float, float, float, float, float, float, float, float,
                                 float, float, float, float]:
    """A shift controller's observation of this tick.

    :data:`~hitchtrack.controllers.side_shift.kernel.SHIFT_OBSERVATION_FIELDS`, from the
    robot's observation tuple, the clock's frame readings and the sideslip estimates β_R, β_F
    [rad].
    """
    return (observation[POSE_X], observation[POSE_Y], observation[POSE_HEADING],
            observation[SPEED], observation[STEERING], observation[YAW_RATE],
            observation[HAS_YAW_RATE], beta_rear, beta_front, clock[_SHIFT_READING],
            clock[_ANTENNA_X], clock[_ANTENNA_Y], observation[ARC_LENGTH])


jitable(shift_observation)


#: The kernels :func:`plant_loop` specialises (they call each other by these names).
_LOOP_KERNELS = {function.__name__: function for function in (
    _rk4, _truth, _sense, _no_observation, _advance, _plant_step_end, env_reset, env_step,
    env_step_given)}
_LOOPS: dict[str, dict[str, Any]] = {}
#: The kernels of every plant step, inlined into ``env_step``: numba counts the
#: references of every array passed to a kernel it calls (two atomic operations per array and
#: call), which cost the step about 15 % before (``benchmarks/profile_step.py``). Inlined
#: once each (``_advance`` has one ``_rk4`` call site) and not ``env_step`` itself into the
#: run loops (that tripled the compile time), so that compiling stays quick.
_INLINED = frozenset({"_truth", "_advance", "_rk4", "_plant_step_end"})


def plant_loop(name: str) -> dict[str, Any]:
    """The loop's kernels specialised to the plant ``name`` (a key of ``PLANTS``), jitable.

    Returns a dict with ``"env_reset"`` and ``"env_step"`` (and the kernels they call), the
    plant module's kernels bound in place of ``plant_derivative`` and the others.
    """
    found = _LOOPS.get(name)
    if found is None:
        found = specialised(_LOOP_KERNELS, inline=_INLINED, **PLANTS[name].bindings)
        _LOOPS[name] = found
    return found


_COMPILED: dict[str, tuple[Any, Any]] = {}


def compiled_loop(name: str) -> tuple[Any, Any]:
    """(env_reset, env_step) of plant ``name`` compiled, for loops driven from Python."""
    found = _COMPILED.get(name)
    if found is None:
        kernels = plant_loop(name)
        namespace = dict(_LOOP_KERNELS["env_step"].__globals__, **kernels,
                         **PLANTS[name].bindings)
        found = (compiled(kernels["env_reset"], namespace=namespace, name=name),
                 compiled(kernels["env_step"], namespace=namespace, name=name))
        _COMPILED[name] = found
    return found


_LANES: dict[str, Any] = {}


def lanes_rk4(name: str) -> Any:
    """:func:`_rk4_lanes` of plant ``name`` compiled, its derivative inlined (or ``None``).

    ``None`` for a plant without ``plant_derivative_lanes``
    (:class:`~hitchtrack.models.plants.PlantKernel`). One compiled kernel per plant, called
    by the batch engine's loops of every controller.
    """
    derivative = PLANTS[name].lanes_derivative
    if derivative is None:
        return None
    found = _LANES.get(name)
    if found is None:
        namespace = dict(_rk4_lanes.__globals__, plant_derivative_lanes=inlined(derivative))
        found = compiled(_rk4_lanes, namespace=namespace, name=name.replace("+", "_"))
        _LANES[name] = found
    return found
