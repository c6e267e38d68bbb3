"""The preview controller: the implement on the path through every transition, for every mount.

Not in the paper. Built with the path, it integrates once the robot reference that keeps the
implement exactly on the path (:func:`hitchtrack.paths.compensated.robot_reference`), then at
each tick matches the implement on the path, reads the reference there and steers with
:func:`hitchtrack.laws.preview.preview_command`: lag-inverted curvature feed-forward plus
feedback on the implement's true distance to the path. ``docs/preview.md`` derives it and
says what happens at I_s = 0 and at steering saturation. With ``PreviewParams.adaptation`` it
estimates the steering lag and dead time online
(:mod:`hitchtrack.observers.steering_lag`) and inverts those (``docs/preview.md`` §6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._validation import require_range
from hitchtrack.controllers.kernel import (
    ARC_LENGTH,
    FIRST_PARAM,
    IMPLEMENT_FORWARD,
    IMPLEMENT_LEFT,
    MAX_STEERING,
    SIDESLIP_FRONT,
    SIDESLIP_REAR,
    SPEED,
    STEERING,
    WHEELBASE,
    ControllerKernel,
    KernelController,
    Packed,
    observed_pose,
)
from hitchtrack.laws._numeric import kernel
from hitchtrack.laws.preview import preview_command, steering_of_curvature
from hitchtrack.models.dynamic import quasi_steady_sideslip_gains
from hitchtrack.models.frames import body_point
from hitchtrack.observers.steering_lag import (
    LAG_STATE_SIZE,
    lag_estimates,
    lag_init,
    lag_predict,
    lag_sent,
    lag_started,
    lag_update,
)
from hitchtrack.params import ALPO, MAX_DEAD_TIME, WET_SOIL, ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.paths.compensated import (
    MIN_PROGRESS_RATIO,
    RobotReference,
    reference_at,
    robot_reference,
)
from hitchtrack.paths.projection import evaluate_path, project_point
from hitchtrack.types import Command, Observation

__all__ = ["PREVIEW_KERNEL", "Preview", "PreviewParams", "preview_reference", "preview_tick",
           "sideslip_fit", "sideslip_fit_with_prior"]

#: Half-width of the warm-started search for the implement's match [m].
MATCH_WINDOW = 5.0
#: Range of the fitted sideslip scale k (the terrain's stiffness relative to the nominal one,
#: inverted).
MIN_SLIP_SCALE = 0.2
MAX_SLIP_SCALE = 5.0
#: Weight of the prior k = 1 in the fit, as a variance of the predicted sideslip [rad²]: the
#: scale moves away from 1 only once the predicted sideslip has varied by more than ≈ 1 mrad
#: within the memory.
SLIP_SCALE_PRIOR = 1e-7
#: Length of the sideslip fit's state (:func:`preview_tick`).
SLIP_STATE_SIZE = 9


@dataclass(frozen=True)
class PreviewParams:
    """Parameters of the preview controller.

    Parameters
    ----------
    bandwidth : float
        ω, natural frequency of the implement-error feedback per metre travelled [1/m], in
        (0, 5]: the error settles over ≈ 4/(ζω) metres.
    damping : float
        ζ, damping ratio of that feedback, in (0, 5].
    actuator_time_constant : float
        τ, time constant of the first-order steering lag the feed-forward inverts [s], in
        [0, 10] (the simulator's actuator: 1 s).
    control_period : float
        T, the period at which the command is computed and held [s], in (0, 10]; the
        feed-forward inverts the steering lag over it (the simulator's: 0.1 s).
    reference_spacing : float
        Grid step of the tabulated robot reference [m], in (0, 1].
    predict_sideslip : bool
        Integrate the reference with the sideslip the robot will have on it (the quasi-steady
        single-track model, :func:`hitchtrack.models.dynamic.quasi_steady_sideslip_gains`,
        with the vehicle's mass, inertia and geometry and the cornering stiffnesses below), so
        that the robot's course rather than its heading holds the implement on the path; the
        sideslip observer then only corrects what the model misses (``docs/preview.md``).
    cornering_stiffness_front, cornering_stiffness_rear : float
        C_f, C_r of that model [N/rad], in (0, 10⁶] (the paper's wet soil: 7500).
    sideslip_memory : float
        τ_m, the memory of the online fit of the observed sideslip to the predicted one [s],
        in [0, 1000]: over an exponential window of τ_m the controller fits
        β_observed ≈ k β_predicted + b per axle (one scale k for both axles, clipped to
        [:data:`MIN_SLIP_SCALE`, :data:`MAX_SLIP_SCALE`], a bias b per axle) and uses
        k β_predicted + b; 0 takes the observed sideslip as it is.
    adapt_sideslip_scale : bool
        Fit the scale k (``False``: k = 1, only the biases are fitted).
    sideslip_scale_prior : float
        Weight of the prior k = 1 in that fit, as a variance of the predicted sideslip
        [rad²], in (0, 1] (:data:`SLIP_SCALE_PRIOR` by default): k moves away from 1 only
        once the predicted sideslip has varied by more than its square root within the
        memory, so a larger value makes the fit wait for more excitation.
    sideslip_bias_prior : float
        Weight of the prior b = 0 in that fit, in seconds of samples [s], in [0, 1000]
        (0: none): the biases grow from 0 as the fit's memory fills, instead of following the
        first, noisy observations.
    actuator_dead_time : float
        T_d, the steering command's dead time the feed-forward reads ahead for and the
        steering is predicted over [s], in [0, 0.5] (the simulator's: 0).
    adaptation : bool
        Estimate τ and T_d online from the commands sent and the measured steering
        (:mod:`hitchtrack.observers.steering_lag`, starting from ``actuator_time_constant``
        and ``actuator_dead_time``) and use the estimates in place of them.
    adaptation_memory : float
        Memory of that estimate, counted over the samples it accepts [s], in (0, 10⁴].
    adaptation_excitation : float
        Smallest command-to-angle difference a sample must carry to update it [rad], in
        [0, 0.5].
    min_time_constant, max_time_constant : float
        Range the estimated τ is clipped to [s], 0 < min < max ≤ 10.
    max_dead_time : float
        Largest estimated T_d [s], in [0, 0.5].
    steering_max_rate : float
        The steering rate limit, if known [rad/s], ≥ 0 (0: none known); samples turning at it
        are left out of the estimate.
    compensate_deadband : bool
        With ``adaptation``, add the estimated dead zone b̂ to the command in the direction the
        wheel has to move (:func:`deadband_compensation`).
    """

    bandwidth: float = 0.5
    damping: float = 0.9
    actuator_time_constant: float = 1.0
    control_period: float = 0.1
    reference_spacing: float = 0.02
    predict_sideslip: bool = True
    cornering_stiffness_front: float = WET_SOIL.cornering_stiffness_front
    cornering_stiffness_rear: float = WET_SOIL.cornering_stiffness_rear
    sideslip_memory: float = 20.0
    adapt_sideslip_scale: bool = True
    sideslip_scale_prior: float = SLIP_SCALE_PRIOR
    sideslip_bias_prior: float = 0.0
    actuator_dead_time: float = 0.0
    adaptation: bool = False
    adaptation_memory: float = 30.0
    adaptation_excitation: float = 0.002
    min_time_constant: float = 0.2
    max_time_constant: float = 5.0
    max_dead_time: float = MAX_DEAD_TIME
    steering_max_rate: float = 0.0
    compensate_deadband: bool = False

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "bandwidth", self.bandwidth, low=0.0, high=5.0,
                      low_inclusive=False, unit="1/m")
        require_range(owner, "damping", self.damping, low=0.0, high=5.0, low_inclusive=False)
        require_range(owner, "actuator_time_constant", self.actuator_time_constant, low=0.0,
                      high=10.0, unit="s")
        require_range(owner, "control_period", self.control_period, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")
        require_range(owner, "reference_spacing", self.reference_spacing, low=0.0, high=1.0,
                      low_inclusive=False, unit="m")
        for name in ("cornering_stiffness_front", "cornering_stiffness_rear"):
            require_range(owner, name, getattr(self, name), low=0.0, high=1e6,
                          low_inclusive=False, unit="N/rad")
        require_range(owner, "sideslip_memory", self.sideslip_memory, low=0.0, high=1000.0,
                      unit="s")
        require_range(owner, "sideslip_scale_prior", self.sideslip_scale_prior, low=0.0,
                      high=1.0, low_inclusive=False, unit="rad²")
        require_range(owner, "sideslip_bias_prior", self.sideslip_bias_prior, low=0.0,
                      high=1000.0, unit="s")
        require_range(owner, "actuator_dead_time", self.actuator_dead_time, low=0.0,
                      high=MAX_DEAD_TIME, unit="s")
        require_range(owner, "adaptation_memory", self.adaptation_memory, low=0.0, high=1e4,
                      low_inclusive=False, unit="s")
        require_range(owner, "adaptation_excitation", self.adaptation_excitation, low=0.0,
                      high=0.5, unit="rad")
        require_range(owner, "min_time_constant", self.min_time_constant, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")
        require_range(owner, "max_time_constant", self.max_time_constant,
                      low=self.min_time_constant, high=10.0, low_inclusive=False, unit="s")
        require_range(owner, "max_dead_time", self.max_dead_time, low=0.0, high=MAX_DEAD_TIME,
                      unit="s")
        require_range(owner, "steering_max_rate", self.steering_max_rate, low=0.0, unit="rad/s")
        for name in ("predict_sideslip", "adapt_sideslip_scale", "adaptation",
                     "compensate_deadband"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{owner}.{name} must be a bool, got {getattr(self, name)!r}")

    @property
    def adaptation_decay(self) -> float:
        """Weight e^(−T/τ_a) the lag estimate keeps of its past per accepted sample."""
        return math.exp(-self.control_period / self.adaptation_memory)

    @property
    def memory_decay(self) -> float:
        """Weight e^(−T/τ_m) the sideslip fit keeps of its past per tick (0 for τ_m = 0)."""
        if self.sideslip_memory == 0.0:
            return 0.0
        return math.exp(-self.control_period / self.sideslip_memory)


def preview_reference(path: Path, implement: ImplementPoint, vehicle: VehicleParams,
                      params: PreviewParams) -> RobotReference:
    """The robot reference the preview controller tracks (with its sideslip part if asked)."""
    gains = (quasi_steady_sideslip_gains(vehicle, params.cornering_stiffness_front,
                                         params.cornering_stiffness_rear)
             if params.predict_sideslip else None)
    return robot_reference(path, implement.forward, implement.left,
                           spacing=params.reference_spacing, sideslip_gains=gains)


@kernel
def sideslip_fit(state: np.ndarray, predicted_rear: float, predicted_front: float,
                 observed_rear: float, observed_front: float, decay: float, adapt_scale: bool
                 ) -> tuple[float, float, float]:
    """Update the fit β_observed ≈ k β_predicted + b and return (k, b_R, b_F).

    ``state`` holds the exponentially weighted sums (weight; per axle Σx, Σy, Σx², Σxy) and is
    updated in place; ``decay`` = e^(−T/τ_m) (0: no memory, k = 1 and b = observed − predicted).
    Non-finite samples are skipped. The prior on k is :data:`SLIP_SCALE_PRIOR`
    (:func:`sideslip_fit_with_prior`).
    """
    return sideslip_fit_with_prior(state, predicted_rear, predicted_front, observed_rear,
                                   observed_front, decay, adapt_scale, SLIP_SCALE_PRIOR, 0.0)


@kernel
def sideslip_fit_with_prior(state: np.ndarray, predicted_rear: float, predicted_front: float,
                            observed_rear: float, observed_front: float, decay: float,
                            adapt_scale: bool, prior: float, bias_weight: float
                            ) -> tuple[float, float, float]:
    """:func:`sideslip_fit` with priors k = 1 (weighed as a variance ``prior`` [rad²]) and b = 0.

    k = (cov(x, y) + prior) / (var(x) + prior) over both axles, clipped to
    [:data:`MIN_SLIP_SCALE`, :data:`MAX_SLIP_SCALE`]; b = (ȳ − k x̄) W / (W + w₀), W the
    samples' weight and w₀ = ``bias_weight`` that of the prior b = 0 [samples] (0: none), so
    that the biases grow from 0 as the fit's memory fills instead of taking the first noisy
    samples as they are.
    """
    if not (math.isfinite(predicted_rear) and math.isfinite(predicted_front)
            and math.isfinite(observed_rear) and math.isfinite(observed_front)):
        decay = 1.0
        predicted_rear = predicted_front = observed_rear = observed_front = 0.0
        fresh = 0.0
    else:
        fresh = 1.0
    state[0] = decay * state[0] + fresh
    state[1] = decay * state[1] + fresh * predicted_rear
    state[2] = decay * state[2] + fresh * observed_rear
    state[3] = decay * state[3] + fresh * predicted_rear * predicted_rear
    state[4] = decay * state[4] + fresh * predicted_rear * observed_rear
    state[5] = decay * state[5] + fresh * predicted_front
    state[6] = decay * state[6] + fresh * observed_front
    state[7] = decay * state[7] + fresh * predicted_front * predicted_front
    state[8] = decay * state[8] + fresh * predicted_front * observed_front
    weight = state[0]
    if weight <= 0.0:
        return 1.0, 0.0, 0.0
    mean_x_rear = state[1] / weight
    mean_y_rear = state[2] / weight
    mean_x_front = state[5] / weight
    mean_y_front = state[6] / weight
    scale = 1.0
    if adapt_scale:
        covariance = (state[4] / weight - mean_x_rear * mean_y_rear
                      + state[8] / weight - mean_x_front * mean_y_front)
        variance = (state[3] / weight - mean_x_rear * mean_x_rear
                    + state[7] / weight - mean_x_front * mean_x_front)
        scale = (covariance + prior) / (variance + prior)
        if scale < MIN_SLIP_SCALE:
            scale = MIN_SLIP_SCALE
        elif scale > MAX_SLIP_SCALE:
            scale = MAX_SLIP_SCALE
    bias_rear = mean_y_rear - scale * mean_x_rear
    bias_front = mean_y_front - scale * mean_x_front
    if bias_weight > 0.0:
        share = weight / (weight + bias_weight)
        bias_rear *= share
        bias_front *= share
    return scale, bias_rear, bias_front


@kernel
def preview_tick(table: np.ndarray, start: float, spacing: float, sigma: float,
                 implement_error: float, heading_offset: float, speed: float, steering: float,
                 observed_rear: float, observed_front: float, slip_state: np.ndarray,
                 memory_decay: float, adapt_scale: bool, implement_forward: float,
                 implement_left: float, wheelbase: float, max_steering: float,
                 time_constant: float, control_period: float, bandwidth: float,
                 damping: float, dead_time: float, slip_prior: float, bias_weight: float
                 ) -> tuple[float, bool, int, float, float, float]:
    """One tick of :class:`Preview` from the implement's match on (both engines call it).

    Fits the observed sideslip to the reference's prediction at σ
    (:func:`sideslip_fit_with_prior`, ``slip_state`` updated in place), reads the reference
    at σ and one control period ahead with the fitted scale, forms the reference steering with
    the sideslip the robot has and calls :func:`hitchtrack.laws.preview.preview_command`.
    With a dead time T_d [s] > 0 the feed-forward's two steering angles and the reference
    curvature are read where the robot will be T_d later (the command acts from then on), and
    ``steering`` should be the angle predicted for then
    (:func:`hitchtrack.observers.steering_lag.lag_predict`).

    Returns
    -------
    tuple
        ``(steering [rad], saturated, status code, commanded curvature [1/m], course error
        [rad], sideslip scale k)``.
    """
    square = speed * speed
    nominal = reference_at(table, start, spacing, sigma, square)
    scale, bias_rear, bias_front = sideslip_fit_with_prior(
        slip_state, nominal[4], nominal[5], observed_rear, observed_front, memory_decay,
        adapt_scale, slip_prior, bias_weight)
    effective = scale * square
    offset, curvature, _, progress, slip_rear, slip_front = reference_at(
        table, start, spacing, sigma, effective)
    if progress < MIN_PROGRESS_RATIO:
        progress = MIN_PROGRESS_RATIO
    rear_now = slip_rear + bias_rear
    front_now = slip_front + bias_front
    reference_steering = steering_of_curvature(curvature, rear_now, front_now, wheelbase)
    if dead_time > 0.0:
        # The command acts from T_d on: the reference where the robot will be then.
        arrival = sigma + math.fabs(speed) * dead_time / progress
        _, curvature, _, _, later_rear, later_front = reference_at(table, start, spacing,
                                                                   arrival, effective)
        reference_steering = steering_of_curvature(curvature, later_rear + bias_rear,
                                                   later_front + bias_front, wheelbase)
        ahead = arrival + math.fabs(speed) * control_period / progress
    else:
        ahead = sigma + math.fabs(speed) * control_period / progress
    _, next_curvature, _, _, next_rear, next_front = reference_at(table, start, spacing, ahead,
                                                                  effective)
    next_steering = steering_of_curvature(next_curvature, next_rear + bias_rear,
                                          next_front + bias_front, wheelbase)
    command, saturated, status, commanded, course = preview_command(
        implement_error, heading_offset, speed, steering, rear_now, front_now, offset,
        slip_rear, curvature, reference_steering, next_steering, implement_forward,
        implement_left, wheelbase, max_steering, time_constant, control_period, bandwidth,
        damping)
    return command, saturated, status, commanded, course, scale


@kernel
def deadband_compensation(command: float, steering: float, deadband: float,
                          max_steering: float) -> float:
    """The command [rad] plus the dead zone b [rad] towards where the wheel has to move.

    u + b clip((u − δ) / (b/2), ±1), δ the angle [rad] when the command starts to act: beyond
    b/2 from δ the actuator then acts on u − δ as if it had no dead zone; closer, the dead
    zone it still has is b/3 (not b). Clipped to ±``max_steering``.
    """
    reach = 0.5 * deadband
    push = (command - steering) / reach
    if push > 1.0:
        push = 1.0
    elif push < -1.0:
        push = -1.0
    out = command + deadband * push
    if out > max_steering:
        return max_steering
    if out < -max_steering:
        return -max_steering
    return out


# -- The kernel of the engines (hitchtrack.controllers.kernel) ------------------------------

(_REFERENCE_START, _REFERENCE_SPACING, _MEMORY_DECAY, _ADAPT_SCALE, _TIME_CONSTANT, _PERIOD,
 _BANDWIDTH, _DAMPING, _SLIP_PRIOR, _DEAD_TIME, _ADAPTATION, _ADAPTATION_DECAY, _EXCITATION,
 _MIN_LAG, _MAX_LAG, _MAX_DEAD_TIME, _MAX_RATE, _BIAS_WEIGHT, _COMPENSATE) = range(
    FIRST_PARAM, FIRST_PARAM + 19)
#: Where the tick keeps the implement's last match (NaN before the first); the sideslip fit's
#: sums follow, then the steering-lag estimator's state (started on the first tick).
_HINT = 0
_LAG = 1 + SLIP_STATE_SIZE


def preview_pack(params: PreviewParams, implement: ImplementPoint, vehicle: VehicleParams,
                 path: Path) -> Packed:
    """The preview tick's row and its table, the robot reference (also in ``extra``)."""
    reference = preview_reference(path, implement, vehicle, params)
    return Packed(np.array([implement.forward, implement.left, vehicle.wheelbase,
                            vehicle.max_steering, reference.start, reference.spacing,
                            params.memory_decay, float(params.adapt_sideslip_scale),
                            params.actuator_time_constant, params.control_period,
                            params.bandwidth, params.damping, params.sideslip_scale_prior,
                            params.actuator_dead_time, float(params.adaptation),
                            params.adaptation_decay, params.adaptation_excitation,
                            params.min_time_constant, params.max_time_constant,
                            params.max_dead_time, params.steering_max_rate,
                            params.sideslip_bias_prior / params.control_period,
                            float(params.compensate_deadband)]),
                  reference.table, extra=reference)


def preview_init_state() -> np.ndarray:
    """No match yet, an empty sideslip fit, the lag estimator not started."""
    state = np.zeros(1 + SLIP_STATE_SIZE + LAG_STATE_SIZE)
    state[_HINT] = math.nan
    return state


def preview_step_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                      info: np.ndarray, observation: Any) -> tuple[float, bool, int, bool]:
    """One tick of :class:`Preview`: the implement matched from the pose, :func:`preview_tick`.

    The steering-lag estimator sees every tick's measured angle and sent command; with
    adaptation on, its τ and T_d replace the row's. With T_d > 0 the steering is predicted
    over T_d from the commands in flight.
    """
    pieces, poses, path_table, length, table_step, nodes, weights = geometry
    i_s = row[IMPLEMENT_FORWARD]
    i_y = row[IMPLEMENT_LEFT]
    pose_x, pose_y, heading = observed_pose(geometry, observation)
    point_x, point_y = body_point(pose_x, pose_y, math.cos(heading), math.sin(heading), i_s,
                                  i_y)
    hint = state[_HINT]
    if math.isnan(hint):
        hint = observation[ARC_LENGTH] + i_s
    sigma, error = project_point(pieces, poses, path_table, length, table_step, nodes, weights,
                                 point_x, point_y, hint, True, MATCH_WINDOW)
    state[_HINT] = sigma
    tangent = evaluate_path(pieces, poses, length, nodes, weights, sigma)[2]
    offset = wrap_angle(heading - wrap_angle(tangent))
    lag_state = state[_LAG:]
    if not lag_started(lag_state):
        lag_init(lag_state, row[_TIME_CONSTANT], row[_DEAD_TIME], row[_PERIOD], row[_MIN_LAG],
                 row[_MAX_LAG], row[_MAX_DEAD_TIME])
    measured = observation[STEERING]
    time_constant = row[_TIME_CONSTANT]
    dead_time = row[_DEAD_TIME]
    deadband = 0.0
    if row[_ADAPTATION] != 0.0:
        lag_update(lag_state, measured, row[_EXCITATION], row[_ADAPTATION_DECAY],
                   row[_MAX_RATE])
        time_constant, dead_time, _, deadband = lag_estimates(lag_state)
    steering = measured
    if dead_time > 0.0:
        steering = lag_predict(lag_state, measured, time_constant, dead_time)
    command, saturated, status, curvature, course, scale = preview_tick(
        table, row[_REFERENCE_START], row[_REFERENCE_SPACING], sigma, error, offset,
        observation[SPEED], steering, observation[SIDESLIP_REAR],
        observation[SIDESLIP_FRONT], state[1:_LAG], row[_MEMORY_DECAY],
        row[_ADAPT_SCALE] != 0.0, i_s, i_y, row[WHEELBASE], row[MAX_STEERING], time_constant,
        row[_PERIOD], row[_BANDWIDTH], row[_DAMPING], dead_time, row[_SLIP_PRIOR],
        row[_BIAS_WEIGHT])
    if row[_COMPENSATE] != 0.0 and deadband > 0.0:
        command = deadband_compensation(command, steering, deadband, row[MAX_STEERING])
    lag_sent(lag_state, command)
    info[0] = error
    info[1] = sigma
    info[2] = course
    info[3] = scale
    info[4] = curvature
    info[5] = time_constant
    info[6] = dead_time
    return command, saturated, status, True


#: The preview controller on the engines.
PREVIEW_KERNEL = ControllerKernel(PreviewParams, preview_step_tick, preview_pack,
                                  preview_init_state,
                                  info=("implement_error", "implement_s", "course_error",
                                        "sideslip_scale", "commanded_curvature",
                                        "lag_estimate", "dead_time_estimate"),
                                  needs_path=True)


class Preview(KernelController):
    """Preview controller of the implement point (reads the path; needs ``arc_length``).

    Parameters
    ----------
    params : PreviewParams, optional
        Gains and lag (defaults when omitted).
    implement : ImplementPoint
        The controlled point.
    vehicle : VehicleParams
        The robot (wheelbase, steering range; mass, yaw inertia and axle distances for the
        sideslip prediction).
    path : Path
        The implement's reference path.

    Attributes
    ----------
    sideslip_scale : float
        The fitted sideslip scale k of the last tick (1 before the first; ``docs/preview.md``
        §2b); also in every command's ``info``.
    lag_estimate, dead_time_estimate : float
        The steering lag τ and dead time T_d the last tick used [s] (the estimates with
        ``params.adaptation``, the parameters' values otherwise; before the first tick the
        parameters'); also in every command's ``info``.
    preview_distance : float
        0: the controller reads the path ahead itself, ``curvature_ahead`` is not used.
    reference : RobotReference
        The compensated robot reference it tracks.
    path_influence : float
        How far along the path (ahead for a rear implement, behind for a front one) a change
        of geometry still moves the command by more than e^−25 of its effect [m]: 25 |I_s|.
        The reference relaxes over |I_s|, so on a straight closer than this to a curve the
        robot is already (or still) turning a little; :func:`hitchtrack.testing.check_controller`
        checks straight driving farther than this from any curve.
    """

    preview_distance = 0.0

    def __init__(self, params: PreviewParams | None = None, *, implement: ImplementPoint,
                 vehicle: VehicleParams = ALPO, path: Path) -> None:
        super().__init__(PREVIEW_KERNEL, params, implement=implement, vehicle=vehicle,
                         path=path)
        self.reference: RobotReference = self._packed.extra
        self.path_influence = 25.0 * abs(implement.forward)
        self.reset()

    def reset(self) -> None:
        """Forget the implement's last match, the sideslip fit and the lag estimate."""
        super().reset()
        self.sideslip_scale = 1.0
        self.lag_estimate = self.params.actuator_time_constant
        self.dead_time_estimate = self.params.actuator_dead_time

    def step(self, observation: Observation) -> Command:
        """Steering for one tick; needs ``observation.arc_length``."""
        command = self._run(observation)
        self.sideslip_scale = command.info["sideslip_scale"]
        self.lag_estimate = command.info["lag_estimate"]
        self.dead_time_estimate = command.info["dead_time_estimate"]
        return command
