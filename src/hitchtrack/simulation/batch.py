"""The batch engine: many closed-loop runs at once, in a compiled kernel.

:func:`simulate_batch` advances a list of runs — different paths, speeds, implement points,
gains, horizons, terrains, tools, sideslip sources and noise seeds — through exactly the loop of
:func:`hitchtrack.simulation.simulate`, one run per thread of a numba ``prange``:

* the plant is :func:`hitchtrack.models.dynamic.dynamic_bicycle_derivative` with
  :func:`~hitchtrack.models.dynamic.external_forces_kernel` (slope, tool) and the actuator,
  integrated by RK4 with the scalar engine's sub-steps;
* the implement and the rear axle are matched on the path by
  :func:`hitchtrack.paths.projection.project_point`, the kernel behind ``Path.project``;
* the sideslip source is none, the oracle, or
  :func:`hitchtrack.observers.linear_tangent.observer_update` (the observer's whole algorithm);
* the controllers are :func:`hitchtrack.laws.commands.predictive_command`,
  :func:`~hitchtrack.laws.commands.backstepping_command` and
  :func:`~hitchtrack.laws.commands.lateral_servoing_command`, the same kernels the runtime
  controllers run;
* GNSS noise comes from one ``numpy.random.default_rng(seed)`` per run, drawn in the order
  the scalar engine draws it, so a run's result does not depend on its batch.

No equation is written twice: the kernel only wires those functions together. Each run keeps
its own status; the batch returns the on-path samples of the true implement error (what the
metrics need) and, on request, decimated traces, so memory grows with the number of runs
times the path length, chunk by chunk, never with the batch as a whole.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack.controllers import (
    Backstepping,
    BacksteppingParams,
    LateralServoing,
    LateralServoingParams,
    Predictive,
    PredictiveParams,
    Preview,
    PreviewParams,
)
from hitchtrack.controllers.preview import MATCH_WINDOW as PREVIEW_MATCH_WINDOW
from hitchtrack.controllers.preview import SLIP_STATE_SIZE as PREVIEW_SLIP_STATE_SIZE
from hitchtrack.controllers.preview import preview_reference, preview_tick
from hitchtrack.laws import horizon_sums
from hitchtrack.laws.commands import (
    REFERENCE_HEADING_CODES,
    backstepping_command,
    lateral_servoing_command,
    predictive_command,
)
from hitchtrack.models.dynamic import (
    DynamicBicycle,
    dynamic_bicycle_derivative,
    external_forces_kernel,
)
from hitchtrack.models.frames import body_point
from hitchtrack.observers import SIDESLIP_SOURCES
from hitchtrack.observers.linear_tangent import (
    OBSERVER_PRESETS,
    STATE_SIZE,
    observer_constants,
    observer_update,
)
from hitchtrack.paths.compensated import CHANNEL_COUNT, RobotReference
from hitchtrack.paths.projection import evaluate_path, project_point
from hitchtrack.simulation.scenario import Scenario
from hitchtrack.simulation.simulator import MATCH_WINDOW

__all__ = ["BATCH_PARAMS", "BatchRun", "batch_supports", "simulate_batch"]

#: Controller parameter types the batch engine runs.
BATCH_PARAMS = (PredictiveParams, BacksteppingParams, LateralServoingParams, PreviewParams)

# Status codes of the kernel.
_RUNNING, _COMPLETED, _DIVERGED, _TIMEOUT, _H5, _OVERFLOW = range(6)
_STATUS_NAMES = {_COMPLETED: "completed", _DIVERGED: "diverged", _TIMEOUT: "timeout",
                 _H5: "h5"}

# Columns of the per-run parameter matrix.
_COLUMNS = (
    "speed", "implement_forward", "implement_left", "wheelbase", "cog_to_front",
    "cog_to_rear", "mass", "yaw_inertia", "stiffness_front", "stiffness_rear", "max_steering",
    "actuator_max_angle", "actuator_time_constant", "actuator_max_rate", "slope_force",
    "downhill_direction", "draft_force", "lateral_stiffness", "arm_x", "arm_y",
    "draft_spacing", "dt", "substeps", "ratio", "control_period", "time_limit", "divergence",
    "position_noise", "heading_noise", "controller", "use_gyro", "preview", "sigma1", "sigma2",
    "sigma3", "sigma_e", "heading_gain", "position_gain", "derivative_gain",
    "proportional_gain", "reference_code", "implement_curvature", "sideslip", "rear_x0",
    "rear_y0", "heading0", "steering0", "rear_hint0", "implement_hint0", "profile_count",
    "trace_every", "preview_bandwidth", "preview_damping", "preview_time_constant",
    "preview_period", "reference_start", "reference_spacing", "reference_count",
    "preview_memory_decay", "preview_adapt_scale",
)
_C = {name: index for index, name in enumerate(_COLUMNS)}
# The same indices as constants, for the compiled kernel.
_P_SPEED = 0
_P_IMPLEMENT_FORWARD = 1
_P_IMPLEMENT_LEFT = 2
_P_WHEELBASE = 3
_P_COG_TO_FRONT = 4
_P_COG_TO_REAR = 5
_P_MASS = 6
_P_YAW_INERTIA = 7
_P_STIFFNESS_FRONT = 8
_P_STIFFNESS_REAR = 9
_P_MAX_STEERING = 10
_P_ACTUATOR_MAX_ANGLE = 11
_P_ACTUATOR_TIME_CONSTANT = 12
_P_ACTUATOR_MAX_RATE = 13
_P_SLOPE_FORCE = 14
_P_DOWNHILL_DIRECTION = 15
_P_DRAFT_FORCE = 16
_P_LATERAL_STIFFNESS = 17
_P_ARM_X = 18
_P_ARM_Y = 19
_P_DRAFT_SPACING = 20
_P_DT = 21
_P_SUBSTEPS = 22
_P_RATIO = 23
_P_CONTROL_PERIOD = 24
_P_TIME_LIMIT = 25
_P_DIVERGENCE = 26
_P_POSITION_NOISE = 27
_P_HEADING_NOISE = 28
_P_CONTROLLER = 29
_P_USE_GYRO = 30
_P_PREVIEW = 31
_P_SIGMA1 = 32
_P_SIGMA2 = 33
_P_SIGMA3 = 34
_P_SIGMA_E = 35
_P_HEADING_GAIN = 36
_P_POSITION_GAIN = 37
_P_DERIVATIVE_GAIN = 38
_P_PROPORTIONAL_GAIN = 39
_P_REFERENCE_CODE = 40
_P_IMPLEMENT_CURVATURE = 41
_P_SIDESLIP = 42
_P_REAR_X0 = 43
_P_REAR_Y0 = 44
_P_HEADING0 = 45
_P_STEERING0 = 46
_P_REAR_HINT0 = 47
_P_IMPLEMENT_HINT0 = 48
_P_PROFILE_COUNT = 49
_P_TRACE_EVERY = 50
_P_PREVIEW_BANDWIDTH = 51
_P_PREVIEW_DAMPING = 52
_P_PREVIEW_TIME_CONSTANT = 53
_P_PREVIEW_PERIOD = 54
_P_REFERENCE_START = 55
_P_REFERENCE_SPACING = 56
_P_REFERENCE_COUNT = 57
_P_PREVIEW_MEMORY_DECAY = 58
_P_PREVIEW_ADAPT_SCALE = 59
_PREDICTIVE, _BACKSTEPPING, _LATERAL, _PREVIEW = range(4)
# none, observer, oracle
_SIDESLIP_CODES = {name: code for code, name in enumerate(SIDESLIP_SOURCES)}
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


def batch_supports(scenario: Scenario, params: object, sideslip: str) -> bool:
    """Whether the batch engine can run this case.

    It runs the dynamic plant, the closed-form controllers (:data:`BATCH_PARAMS`) and the
    sideslip sources of :data:`hitchtrack.observers.SIDESLIP_SOURCES` (the observer with its
    default parameters).
    """
    return (scenario.plant == "dynamic" and isinstance(params, BATCH_PARAMS)
            and sideslip in _SIDESLIP_CODES)


def _row(scenario: Scenario, params: object, sideslip: str, trace_every: int,
         reference: RobotReference | None = None) -> tuple[np.ndarray, tuple[float, ...]]:
    """The kernel's parameter row of one run and its tool-force profile.

    The same quantities as the scalar simulator takes from the scenario and its plant.
    """
    implement = scenario.implement
    vehicle = scenario.vehicle
    terrain = scenario.terrain
    actuator = scenario.actuator
    tool = scenario.tool
    plant = scenario.build_plant()
    assert isinstance(plant, DynamicBicycle)  # batch_supports() checked the dynamic plant
    row = np.zeros(len(_COLUMNS))
    i_s, i_y = implement.forward, implement.left
    start = scenario.start_pose()
    arm_x, arm_y = plant.tool_arm
    values = {
        "speed": scenario.speed, "implement_forward": i_s, "implement_left": i_y,
        "wheelbase": vehicle.wheelbase, "cog_to_front": vehicle.cog_to_front,
        "cog_to_rear": vehicle.cog_to_rear, "mass": vehicle.mass,
        "yaw_inertia": vehicle.yaw_inertia,
        "stiffness_front": terrain.cornering_stiffness_front,
        "stiffness_rear": terrain.cornering_stiffness_rear,
        "max_steering": vehicle.max_steering, "actuator_max_angle": actuator.max_angle,
        "actuator_time_constant": actuator.time_constant,
        "actuator_max_rate": math.inf if actuator.max_rate is None else actuator.max_rate,
        "slope_force": plant.slope_force,
        "downhill_direction": terrain.downhill_direction,
        "draft_force": tool.draft_force, "lateral_stiffness": tool.lateral_stiffness,
        "arm_x": arm_x, "arm_y": arm_y,
        "draft_spacing": plant.draft_spacing, "dt": scenario.dt,
        "substeps": scenario.substeps(plant), "ratio": scenario.control_ratio,
        "control_period": scenario.control_period, "time_limit": scenario.duration_limit,
        "divergence": scenario.divergence_threshold,
        "position_noise": scenario.sensor.position_noise,
        "heading_noise": scenario.sensor.heading_noise,
        "sideslip": _SIDESLIP_CODES[sideslip],
        "rear_x0": start.rear_x, "rear_y0": start.rear_y, "heading0": start.heading,
        "steering0": start.steering, "rear_hint0": start.rear_hint,
        "implement_hint0": scenario.start,
        "profile_count": len(plant.draft_profile), "trace_every": trace_every,
    }
    if isinstance(params, PredictiveParams):
        sums = horizon_sums(horizon_length=params.horizon_length,
                            horizon_points=params.horizon_points,
                            convergence_rate=params.convergence_rate)
        values.update(controller=_PREDICTIVE, use_gyro=params.yaw_rate_source == "gyro",
                      preview=Predictive(params, implement=implement,
                                         vehicle=vehicle).preview_distance,
                      sigma1=sums.sigma1, sigma2=sums.sigma2, sigma3=sums.sigma3,
                      sigma_e=sums.sigma_e, heading_gain=params.heading_gain)
    elif isinstance(params, BacksteppingParams):
        values.update(controller=_BACKSTEPPING, use_gyro=params.yaw_rate_source == "gyro",
                      preview=Backstepping(params, implement=implement,
                                           vehicle=vehicle).preview_distance,
                      heading_gain=params.heading_gain, position_gain=params.position_gain)
    elif isinstance(params, LateralServoingParams):
        values.update(controller=_LATERAL,
                      preview=LateralServoing(params, implement=implement,
                                              vehicle=vehicle).preview_distance,
                      derivative_gain=params.derivative_gain,
                      proportional_gain=params.proportional_gain,
                      reference_code=REFERENCE_HEADING_CODES[params.reference_heading],
                      implement_curvature=params.curvature_point == "implement")
    elif isinstance(params, PreviewParams):
        assert reference is not None  # simulate_batch builds it
        values.update(controller=_PREVIEW, preview_bandwidth=params.bandwidth,
                      preview_damping=params.damping,
                      preview_time_constant=params.actuator_time_constant,
                      preview_period=params.control_period, reference_start=reference.start,
                      reference_spacing=reference.spacing,
                      reference_count=reference.table.shape[0],
                      preview_memory_decay=params.memory_decay,
                      preview_adapt_scale=params.adapt_sideslip_scale)
    else:
        raise ValueError(f"the batch engine runs {[kind.__name__ for kind in BATCH_PARAMS]}, "
                         f"not {type(params).__name__}")
    for name, value in values.items():
        row[_C[name]] = float(value)
    return row, plant.draft_profile


def _capacity(scenario: Scenario) -> int:
    """On-path samples to reserve for a run: 25 % more than the path takes, plus 2000."""
    steps = (scenario.path.length - scenario.start) / (scenario.speed * scenario.dt)
    return int(1.25 * steps) + 2000


def _run_one(run: int, params: np.ndarray, constants: np.ndarray, noise: np.ndarray,
             profiles: np.ndarray, references: np.ndarray, pieces: np.ndarray,
             poses: np.ndarray, table: np.ndarray,
             length: float, table_step: float, nodes: np.ndarray, weights: np.ndarray,
             samples_s: np.ndarray, samples_e: np.ndarray, counts: np.ndarray,
             statuses: np.ndarray, end_times: np.ndarray, traces: np.ndarray,
             trace_counts: np.ndarray) -> None:
    """The scalar simulator's loop for run ``run`` (see hitchtrack.simulation.simulator)."""
    p = params[run]
    speed = p[_P_SPEED]
    i_s = p[_P_IMPLEMENT_FORWARD]
    i_y = p[_P_IMPLEMENT_LEFT]
    wheelbase = p[_P_WHEELBASE]
    l_f = p[_P_COG_TO_FRONT]
    l_r = p[_P_COG_TO_REAR]
    dt = p[_P_DT]
    substeps = int(p[_P_SUBSTEPS])
    ratio = int(p[_P_RATIO])
    sub_dt = dt / substeps
    half = 0.5 * sub_dt
    sixth = sub_dt / 6.0
    limit = p[_P_TIME_LIMIT]
    divergence = p[_P_DIVERGENCE]
    position_noise = p[_P_POSITION_NOISE]
    heading_noise = p[_P_HEADING_NOISE]
    noisy = position_noise != 0.0 or heading_noise != 0.0
    controller = int(p[_P_CONTROLLER])
    sideslip = int(p[_P_SIDESLIP])
    preview = p[_P_PREVIEW]
    control_period = p[_P_CONTROL_PERIOD]
    profile = profiles[run, :int(p[_P_PROFILE_COUNT])]
    trace_every = int(p[_P_TRACE_EVERY])
    capacity = samples_s.shape[1]
    trace_capacity = traces.shape[1]
    state = np.zeros(STATE_SIZE)
    # Initial state at rest laterally, the rear-axle centre at its start pose.
    heading = p[_P_HEADING0]
    x0 = p[_P_REAR_X0] + l_r * math.cos(heading)
    x1 = p[_P_REAR_Y0] + l_r * math.sin(heading)
    x2 = heading
    x3 = 0.0
    x4 = 0.0
    x5 = p[_P_STEERING0]
    rear_hint = p[_P_REAR_HINT0]
    implement_hint = p[_P_IMPLEMENT_HINT0]
    preview_hint = math.nan
    slip_state = np.zeros(PREVIEW_SLIP_STATE_SIZE)
    reference = references[run, :max(1, int(p[_P_REFERENCE_COUNT]))]
    command = x5
    status = _TIMEOUT
    count = 0
    traced = 0
    tick = 0
    step = 0
    t = 0.0
    last_time = 0.0
    while t <= limit:
        last_time = t
        cos_h = math.cos(x2)
        sin_h = math.sin(x2)
        rear_x = x0 - l_r * cos_h
        rear_y = x1 - l_r * sin_h
        implement_x, implement_y = body_point(rear_x, rear_y, cos_h, sin_h, i_s, i_y)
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
            traces[run, traced, 3] = x2
            traces[run, traced, 4] = matched_s
            traces[run, traced, 5] = matched_d
            traces[run, traced, 6] = x5
            traced += 1
        if matched_s >= length:
            status = _COMPLETED
            break
        if abs(matched_d) > divergence:
            status = _DIVERGED
            break

        if step % ratio == 0:
            measured_x = rear_x
            measured_y = rear_y
            measured_h = x2
            if noisy:
                measured_x = rear_x + position_noise * noise[run, 3 * tick]
                measured_y = rear_y + position_noise * noise[run, 3 * tick + 1]
                measured_h = x2 + heading_noise * noise[run, 3 * tick + 2]
            tick += 1
            rear_s, rear_d = project_point(pieces, poses, table, length, table_step, nodes,
                                           weights, measured_x, measured_y, rear_hint, True,
                                           MATCH_WINDOW)
            rear_hint = rear_s
            _, _, path_heading, curvature = evaluate_path(pieces, poses, length, nodes,
                                                          weights, rear_s)
            curvature_ahead = evaluate_path(pieces, poses, length, nodes, weights,
                                            rear_s + preview)[3]
            heading_error = wrap_angle(measured_h - wrap_angle(path_heading))
            beta_rear = 0.0
            beta_front = 0.0
            if sideslip == 1:
                beta_rear, beta_front = observer_update(
                    state, constants[run], rear_d, wrap_angle(heading_error), curvature, speed,
                    x5, rear_s, control_period)
            elif sideslip == 2:
                beta_rear = math.atan2(x3 - l_r * x4, speed)
                beta_front = math.atan2(x3 + l_f * x4, speed) - x5
            if controller == _PREDICTIVE:
                command, _, _, _, _, h5 = predictive_command(
                    rear_d, heading_error, curvature, curvature_ahead, speed, x5, beta_rear,
                    beta_front, x4, p[_P_USE_GYRO] != 0.0, i_s, i_y, wheelbase,
                    p[_P_MAX_STEERING], p[_P_SIGMA1], p[_P_SIGMA2], p[_P_SIGMA3],
                    p[_P_SIGMA_E], p[_P_HEADING_GAIN])
                if not h5:
                    status = _H5
                    break
            elif controller == _BACKSTEPPING:
                command, _, _, _, _, h5 = backstepping_command(
                    rear_d, heading_error, curvature, speed, x5, beta_rear, beta_front, x4,
                    p[_P_USE_GYRO] != 0.0, i_s, i_y, wheelbase, p[_P_MAX_STEERING],
                    p[_P_POSITION_GAIN], p[_P_HEADING_GAIN])
                if not h5:
                    status = _H5
                    break
            elif controller == _PREVIEW:
                # hitchtrack.controllers.Preview.step on the measured pose.
                cos_m = math.cos(measured_h)
                sin_m = math.sin(measured_h)
                point_x, point_y = body_point(measured_x, measured_y, cos_m, sin_m, i_s, i_y)
                if math.isnan(preview_hint):
                    preview_hint = rear_s + i_s
                sigma, error = project_point(pieces, poses, table, length, table_step, nodes,
                                             weights, point_x, point_y, preview_hint, True,
                                             PREVIEW_MATCH_WINDOW)
                preview_hint = sigma
                tangent = evaluate_path(pieces, poses, length, nodes, weights, sigma)[2]
                offset = wrap_angle(measured_h - tangent)
                command, _, _, _, _, _ = preview_tick(
                    reference, p[_P_REFERENCE_START], p[_P_REFERENCE_SPACING], sigma, error,
                    offset, speed, x5, beta_rear, beta_front, slip_state,
                    p[_P_PREVIEW_MEMORY_DECAY], p[_P_PREVIEW_ADAPT_SCALE] != 0.0, i_s, i_y,
                    wheelbase, p[_P_MAX_STEERING],
                    p[_P_PREVIEW_TIME_CONSTANT], p[_P_PREVIEW_PERIOD], p[_P_PREVIEW_BANDWIDTH],
                    p[_P_PREVIEW_DAMPING])
            else:
                geometry = curvature_ahead if p[_P_IMPLEMENT_CURVATURE] != 0.0 else curvature
                command, _, _, _ = lateral_servoing_command(
                    rear_d, heading_error, curvature, geometry, beta_rear, beta_front, i_s, i_y,
                    wheelbase, p[_P_MAX_STEERING], int(p[_P_REFERENCE_CODE]),
                    p[_P_DERIVATIVE_GAIN], p[_P_PROPORTIONAL_GAIN])

        for _ in range(substeps):
            # Classical RK4, input held, every stage evaluated at the step's start time t
            # plus its offset, as hitchtrack.simulation.integrators.rk4_step does.
            a0, a1, a2, a3, a4, a5 = _derivative(p, profile, t, x2, x3, x4, x5, command)
            b0, b1, b2, b3, b4, b5 = _derivative(p, profile, t + half, x2 + half * a2,
                                                 x3 + half * a3, x4 + half * a4,
                                                 x5 + half * a5, command)
            c0, c1, c2, c3, c4, c5 = _derivative(p, profile, t + half, x2 + half * b2,
                                                 x3 + half * b3, x4 + half * b4,
                                                 x5 + half * b5, command)
            d0, d1, d2, d3, d4, d5 = _derivative(p, profile, t + sub_dt, x2 + sub_dt * c2,
                                                 x3 + sub_dt * c3, x4 + sub_dt * c4,
                                                 x5 + sub_dt * c5, command)
            x0 = x0 + sixth * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
            x1 = x1 + sixth * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
            x2 = x2 + sixth * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
            x3 = x3 + sixth * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
            x4 = x4 + sixth * (a4 + 2.0 * b4 + 2.0 * c4 + d4)
            x5 = x5 + sixth * (a5 + 2.0 * b5 + 2.0 * c5 + d5)
        step += 1
        t = step * dt
    counts[run] = count
    trace_counts[run] = traced
    statuses[run] = status
    end_times[run] = last_time


def _derivative(p: np.ndarray, profile: np.ndarray, t: float, heading: float,
                lateral_speed: float, yaw_rate: float, steering: float, command: float
                ) -> tuple[float, float, float, float, float, float]:
    """The dynamic bicycle's derivative for parameter row ``p`` (DynamicBicycle.derivative)."""
    speed = p[_P_SPEED]
    lateral, moment = external_forces_kernel(
        t, heading, lateral_speed, yaw_rate, speed, p[_P_SLOPE_FORCE],
        p[_P_DOWNHILL_DIRECTION], p[_P_DRAFT_FORCE], p[_P_LATERAL_STIFFNESS],
        p[_P_ARM_X], p[_P_ARM_Y], profile, p[_P_DRAFT_SPACING])
    return dynamic_bicycle_derivative(
        heading, lateral_speed, yaw_rate, steering, command, speed, p[_P_COG_TO_FRONT],
        p[_P_COG_TO_REAR], p[_P_MASS], p[_P_YAW_INERTIA], p[_P_STIFFNESS_FRONT],
        p[_P_STIFFNESS_REAR], lateral, moment, p[_P_ACTUATOR_MAX_ANGLE],
        p[_P_ACTUATOR_TIME_CONSTANT], p[_P_ACTUATOR_MAX_RATE])


def _run_all(params, constants, noise, profiles, references, pieces, poses, table, length,
             table_step, nodes, weights, samples_s, samples_e, counts, statuses, end_times,
             traces, trace_counts):  # type: ignore[no-untyped-def]
    for run in _prange(params.shape[0]):
        _run_one(run, params, constants, noise, profiles, references, pieces, poses, table, length,
                 table_step, nodes, weights, samples_s, samples_e, counts, statuses, end_times,
                 traces, trace_counts)


try:
    import numba as _numba
except ImportError:  # pragma: no cover - the batch engine needs numba
    _numba = None  # type: ignore[assignment]
    _prange: Any = range
    _kernel = None
else:
    import os as _os

    from numba.extending import register_jitable as _jitable

    # Sweeps fork worker processes after this process has run the parallel kernel: GNU
    # OpenMP, numba's first choice on Linux, kills a forked child ("fork() called from a
    # process already using GNU OpenMP"). Unless the user chose a layer, take a fork-safe one
    # (TBB, or numba's own work queue).
    if "NUMBA_THREADING_LAYER" not in _os.environ:
        _numba.config.THREADING_LAYER = "forksafe"  # type: ignore[attr-defined]
    _prange = _numba.prange
    _jitable(_derivative)
    _jitable(_run_one)
    import hitchtrack._angles
    import hitchtrack.controllers.preview
    import hitchtrack.laws._numeric
    import hitchtrack.laws.backstepping
    import hitchtrack.laws.commands
    import hitchtrack.laws.lateral_servo
    import hitchtrack.laws.offset
    import hitchtrack.laws.predictive
    import hitchtrack.laws.preview
    import hitchtrack.models.actuator
    import hitchtrack.models.dynamic
    import hitchtrack.models.frames
    import hitchtrack.observers.linear_tangent
    import hitchtrack.paths.compensated
    import hitchtrack.paths.projection
    import hitchtrack.paths.segments

    #: Hash of every file whose kernels the batch kernel inlines (its cache key).
    KERNEL_SOURCES_TAG = hitchtrack.laws._numeric.source_tag(
        sys.modules[__name__], hitchtrack._angles, hitchtrack.controllers.preview,
        hitchtrack.laws._numeric,
        hitchtrack.laws.backstepping, hitchtrack.laws.commands, hitchtrack.laws.lateral_servo,
        hitchtrack.laws.offset, hitchtrack.laws.predictive, hitchtrack.laws.preview,
        hitchtrack.models.actuator, hitchtrack.models.dynamic, hitchtrack.models.frames,
        hitchtrack.observers.linear_tangent, hitchtrack.paths.compensated,
        hitchtrack.paths.projection, hitchtrack.paths.segments)
    _kernel = _numba.njit(parallel=True, cache=True)(
        hitchtrack.laws._numeric.tagged_copy(_run_all, KERNEL_SOURCES_TAG))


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
    params : sequence of PredictiveParams, BacksteppingParams, LateralServoingParams or \
PreviewParams
        The controller of each run (its type picks the law; a preview run's robot reference is
        integrated here, once per path, implement and grid step).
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
    RuntimeError
        When numba is not installed.
    """
    if not (len(scenarios) == len(params) == len(sideslip)):
        raise ValueError("scenarios, params and sideslip must have the same length")
    if _kernel is None:  # pragma: no cover
        raise RuntimeError("the batch engine needs numba (pip install numba)")
    if isinstance(trace_every, bool) or not isinstance(trace_every, int) or trace_every < 0:
        raise ValueError(f"trace_every must be an int >= 0, got {trace_every!r}")
    for index, (scenario, chosen, source) in enumerate(zip(scenarios, params, sideslip)):
        if not batch_supports(scenario, chosen, source):
            raise ValueError(f"run {index}: the batch engine runs the dynamic plant with "
                             f"{[kind.__name__ for kind in BATCH_PARAMS]} and sideslip in "
                             f"{SIDESLIP_SOURCES}; got plant {scenario.plant!r}, "
                             f"{type(chosen).__name__}, {source!r}")
    if threads is not None:
        _numba.set_num_threads(max(1, min(int(threads), _numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    results: list[BatchRun | None] = [None] * len(scenarios)
    groups: dict[int, list[int]] = {}
    paths = {}
    for index, scenario in enumerate(scenarios):
        groups.setdefault(id(scenario.path), []).append(index)
        paths[id(scenario.path)] = scenario.path
    default_constants = observer_constants(OBSERVER_PRESETS["default"], 0.0)
    built: dict[tuple[Any, ...], RobotReference] = {}
    for key, members in groups.items():
        geometry = paths[key].geometry
        member_references: list[RobotReference | None] = []
        for i in members:
            chosen = params[i]
            if isinstance(chosen, PreviewParams):
                implement = scenarios[i].implement
                ref_key = (key, implement, scenarios[i].vehicle, chosen.reference_spacing,
                           chosen.predict_sideslip, chosen.cornering_stiffness_front,
                           chosen.cornering_stiffness_rear)
                if ref_key not in built:
                    built[ref_key] = preview_reference(paths[key], implement,
                                                       scenarios[i].vehicle, chosen)
                member_references.append(built[ref_key])
            else:
                member_references.append(None)
        prepared = [_row(scenarios[i], params[i], sideslip[i], trace_every, reference)
                    for i, reference in zip(members, member_references)]
        longest = max([1] + [item.table.shape[0] for item in member_references
                             if item is not None])
        references = np.zeros((len(members), longest, 2 * CHANNEL_COUNT))
        for j, item in enumerate(member_references):
            if item is not None:
                references[j, :item.table.shape[0]] = item.table
        rows = np.array([row for row, _ in prepared])
        constants = np.array([(*default_constants[:-1], scenarios[i].vehicle.wheelbase)
                              for i in members])
        ticks = [int(rows[j, _P_TIME_LIMIT] / rows[j, _P_CONTROL_PERIOD]) + 2
                 for j in range(len(members))]
        noisy = [not scenarios[i].sensor.is_perfect for i in members]
        noise = np.zeros((len(members), 3 * max(ticks) if any(noisy) else 1))
        for j, i in enumerate(members):
            if noisy[j]:
                noise[j, :3 * ticks[j]] = np.random.default_rng(
                    scenarios[i].seed).standard_normal(3 * ticks[j])
        profile_list = [profile for _, profile in prepared]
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
        _kernel(rows, constants, noise, profiles, references, geometry.pieces, geometry.poses,
                geometry.table, geometry.length, geometry.table_step, geometry.nodes,
                geometry.weights, samples_s, samples_e, counts, statuses, end_times, traces,
                trace_counts)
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
    from hitchtrack.observers import make_sideslip
    from hitchtrack.simulation.simulator import simulate

    kinds = {PredictiveParams: Predictive, BacksteppingParams: Backstepping,
             LateralServoingParams: LateralServoing}
    controller: Any
    if isinstance(params, PreviewParams):
        controller = Preview(params, implement=scenario.implement, vehicle=scenario.vehicle,
                             path=scenario.path)
    else:
        controller = kinds[type(params)](params, implement=scenario.implement,
                                         vehicle=scenario.vehicle)
    result = simulate(scenario, controller,
                      sideslip=make_sideslip(sideslip, vehicle=scenario.vehicle))
    s = result.trace.implement_s
    inside = (s >= 0.0) & (s <= scenario.path.length)
    return BatchRun(status=result.status, implement_s=s[inside],
                    implement_error=result.trace.implement_error[inside],
                    end_time=float(result.trace.time[-1]))
