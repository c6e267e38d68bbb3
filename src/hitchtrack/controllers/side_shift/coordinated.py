"""The coordinated shift controller: the robot steers a nominal implement, the shift the rest.

The robot's controller (the preview controller, :mod:`hitchtrack.controllers.preview`, or any
other) is built for the *nominal* implement point (I_s, I_y0 + q0): it follows the
compensated robot reference (:func:`hitchtrack.paths.compensated.robot_reference`) of the
frame held at the nominal shift q0, and its own feedback sees that nominal point. The shift
absorbs what the robot cannot, every control period T:

0. a complementary filter on what it is fed (:func:`filtered_pose`): GNSS fixes are noisy
   (an RTK receiver's 2 cm go straight into a geometric target), the robot's motion between
   two ticks is well known. Each tick predicts O's pose from the last filtered one by the
   speed, the yaw rate and the course ψ + β_R (β_R low-passed with τ_β), and corrects it by
   T / (τ_p + T) of the fix's departure (the heading by T / (τ_ψ + T)); the second antenna's
   point moves as the filtered pose places the implement, corrected the same way;
1. the implement's match on the path now (from the filtered antenna point, or from the
   filtered pose and the frame sensor q_m), σ_I, e;
2. feed-forward from the reference ahead: where the implement, with the frame frozen at q_m,
   will be one look-ahead T_a later (default τ_q + T/2, the frame's lag and the hold's half
   period). The robot is taken to follow its reference: its yaw rate is the reference's,
   v κ_O(σ) (the compensated robot reference of the nominal implement,
   :func:`hitchtrack.paths.compensated.robot_reference`, read as the implement advances),
   plus the robot's present departure from it, r − v κ_O(σ_I), held; O moves along the
   course ψ + β_R (the observed sideslip, low-passed). :data:`PREDICTION_STEPS` steps, each
   an exact arc at its midpoint's yaw rate. Then that point's signed distance e_a to the path
   there, and the robot's heading ε_a against the tangent there;
3. the shift that puts it on the path, q* = q_m − e_a / cos ε_a (the frame moves along the
   robot's y axis, which is ε_a off the path's normal);
4. the work-sharing: q_c = q0 + (1 − w)(q* − q0), clipped to ±stroke. w = 1 gives all the
   work to the steering (the frame stays at q0), w = 0 all of the correction to the shift;
   with a deadband b the command moves only when that leaves ±b about the last one.

The defaults (τ_p = 0.5 s, τ_ψ = 3 s, τ_β = 1 s, b = 0) are those the ``side-shift`` study
measured best (``docs/side_shift.md``); all zero is the unfiltered controller.

Without antenna, e is computed from q_m itself, so q* barely depends on the frame sensor (not
at all where the path is straight): the target is geometric, not a loop closed on q_m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._compiled import jitable
from hitchtrack._validation import require_range
from hitchtrack.controllers.kernel import Packed
from hitchtrack.controllers.side_shift.kernel import (
    ARC_LENGTH,
    CONTROL_PERIOD,
    FIRST_PARAM,
    HAS_YAW_RATE,
    HINT,
    IMPLEMENT_FORWARD,
    IMPLEMENT_LEFT,
    IMPLEMENT_X,
    IMPLEMENT_Y,
    MATCH_WINDOW,
    MIN_COSINE,
    POSE_HEADING,
    POSE_X,
    POSE_Y,
    SHIFT,
    SIDESLIP_FRONT,
    SIDESLIP_REAR,
    SPEED,
    STEERING,
    STROKE,
    WHEELBASE,
    YAW_RATE,
    ShiftControllerKernel,
    clipped_command,
    held_command,
    implement_match_at,
    pack_row,
    status_of,
)
from hitchtrack.models.kinematic import kinematic_yaw_rate
from hitchtrack.models.side_shift import SideShiftParams, shifted_implement_point
from hitchtrack.params import ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.paths.compensated import MIN_PROGRESS_RATIO, reference_at, robot_reference
from hitchtrack.paths.projection import evaluate_path, project_point

__all__ = ["COORDINATED_KERNEL", "CoordinatedShiftParams", "coordinated_pack",
           "coordinated_tick", "nominal_implement"]

#: Steps of the look-ahead's prediction.
PREDICTION_STEPS = 5
#: Below this |r h / 2| [rad] a prediction step's arc is taken as its chord (sin x / x = 1 to
#: round-off).
STRAIGHT_TURN = 1e-8
#: A fix this far [m] from the filter's prediction restarts the filter there (a jump of the
#: receiver's solution, a relocated robot: not noise to be smoothed away).
FILTER_RESET = 0.5


@dataclass(frozen=True)
class CoordinatedShiftParams:
    """Parameters of the coordinated shift controller.

    Parameters
    ----------
    nominal_shift : float
        q0, the shift the robot's controller is built for [m], in [−1, 1] (and within the
        frame's stroke, checked when packed).
    steering_share : float
        w, the share of the correction left to the steering, in [0, 1]: 1 holds the frame at
        q0 (robot only), 0 gives the whole correction to the shift.
    lookahead : float or None
        T_a, how far ahead the implement's error is predicted [s], in [0, 5]; ``None`` for the
        frame's time constant plus half a control period.
    position_filter : float
        τ_p, time constant of the complementary filter on the measured position of O (and of
        the second antenna's reading) [s], in [0, 10]: each tick the pose is predicted from
        the last one by the robot's motion (speed, yaw rate, course ψ + β_R) and corrected by
        T / (τ_p + T) of the fix's departure from it. 0: the fix as it is.
    heading_filter : float
        τ_ψ, the same for the measured heading [s], in [0, 10] (predicted by the yaw rate).
    sideslip_filter : float
        τ_β, time constant of a first-order low-pass on the observed β_R [s], in [0, 10]: the
        filter's course and the look-ahead's read the smoothed angle. 0: as observed.
    deadband : float
        b, backlash on the command [m], in [0, 0.05]: the command moves only when the wanted
        position leaves the band ±b about it, and then to within b of it. 0: none.
    control_period : float
        T, the period of the tick [s], in (0, 10].
    reference_spacing : float
        Grid step of the robot reference the prediction reads [m], in (0, 1].
    """

    nominal_shift: float = 0.0
    steering_share: float = 0.0
    lookahead: float | None = None
    position_filter: float = 0.5
    heading_filter: float = 3.0
    sideslip_filter: float = 1.0
    deadband: float = 0.0
    control_period: float = 0.1
    reference_spacing: float = 0.02

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "nominal_shift", self.nominal_shift, low=-1.0, high=1.0, unit="m")
        require_range(owner, "steering_share", self.steering_share, low=0.0, high=1.0)
        if self.lookahead is not None:
            require_range(owner, "lookahead", self.lookahead, low=0.0, high=5.0, unit="s")
        require_range(owner, "position_filter", self.position_filter, low=0.0, high=10.0,
                      unit="s")
        require_range(owner, "heading_filter", self.heading_filter, low=0.0, high=10.0,
                      unit="s")
        require_range(owner, "sideslip_filter", self.sideslip_filter, low=0.0, high=10.0,
                      unit="s")
        require_range(owner, "deadband", self.deadband, low=0.0, high=0.05, unit="m")
        require_range(owner, "control_period", self.control_period, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")
        require_range(owner, "reference_spacing", self.reference_spacing, low=0.0, high=1.0,
                      low_inclusive=False, unit="m")

    def lookahead_for(self, shift: SideShiftParams) -> float:
        """T_a [s] for the frame ``shift``: ``lookahead``, or τ_q + T/2."""
        if self.lookahead is not None:
            return self.lookahead
        return shift.time_constant + 0.5 * self.control_period

    def filter_gains(self) -> tuple[float, float, float]:
        """The filters' corrections per tick, T / (τ + T): position, heading, sideslip."""
        period = self.control_period
        return (period / (self.position_filter + period),
                period / (self.heading_filter + period),
                period / (self.sideslip_filter + period))


def nominal_implement(implement: ImplementPoint, params: CoordinatedShiftParams
                      ) -> ImplementPoint:
    """The implement point the robot's controller is built for: (I_s, I_y0 + q0)."""
    return ImplementPoint(implement.forward, implement.left + params.nominal_shift,
                          implement.name)


(_NOMINAL, _SHARE, _LOOKAHEAD, _REFERENCE_START, _REFERENCE_SPACING, _POSITION_GAIN,
 _HEADING_GAIN, _SLIP_GAIN, _DEADBAND) = range(FIRST_PARAM, FIRST_PARAM + 9)
#: State entries after the match hint: the last command [m]; the filtered pose of O (x, y
#: [m], ψ [rad]); the speed [m/s], yaw rate [rad/s] and smoothed β_R [rad] of the last tick
#: (the prediction's); the filtered antenna point (x, y [m]) and the point the filtered pose and
#: q_m placed the implement at on the last tick (x, y [m]). NaN: none yet (the filter starts
#: at the next fix).
(_LAST, _POSE_X, _POSE_Y, _POSE_HEADING, _SPEED, _RATE, _SLIP, _ANTENNA_X, _ANTENNA_Y,
 _PLACED_X, _PLACED_Y) = range(HINT + 1, HINT + 12)


def coordinated_pack(params: CoordinatedShiftParams, implement: ImplementPoint,
                     vehicle: VehicleParams, shift: SideShiftParams, path: Path) -> Packed:
    """The row (ROW_HEAD, q0, w, T_a, the reference's grid, filter gains, b) and its table.

    The reference is the nominal implement's (:func:`nominal_implement`), without sideslip
    (``extra`` holds the :class:`~hitchtrack.paths.compensated.RobotReference`).

    Raises
    ------
    ValueError
        When the nominal shift is outside the frame's stroke.
    """
    if abs(params.nominal_shift) > shift.stroke:
        raise ValueError(f"CoordinatedShiftParams.nominal_shift ({params.nominal_shift} m) is "
                         f"outside the frame's stroke (±{shift.stroke} m)")
    if not isinstance(path, Path):
        raise TypeError(f"the coordinated shift controller reads the path: got {path!r}")
    nominal = nominal_implement(implement, params)
    reference = robot_reference(path, nominal.forward, nominal.left,
                                spacing=params.reference_spacing)
    return Packed(pack_row(implement, vehicle, shift, params.control_period,
                           params.nominal_shift, params.steering_share,
                           params.lookahead_for(shift), reference.start, reference.spacing,
                           *params.filter_gains(), params.deadband),
                  reference.table, extra=reference)


def coordinated_init_state() -> np.ndarray:
    """No match, command or filtered pose yet (NaN: a non-finite first observation holds 0)."""
    return np.full(_PLACED_Y + 1, math.nan)


def arc_step(x: float, y: float, heading: float, speed: float, rate: float, slip: float,
             step: float) -> tuple[float, float, float]:
    """O's pose (x, y [m], ψ [rad]) after ``step`` [s] on an arc.

    Speed [m/s] and yaw rate ``rate`` [rad/s] held, O moving along the course ψ + β_R
    (``slip`` [rad]): the arc's chord at the mean heading.
    """
    half_turn = 0.5 * rate * step
    chord = speed * step
    if math.fabs(half_turn) > STRAIGHT_TURN:
        chord = chord * math.sin(half_turn) / half_turn
    course = heading + half_turn + slip
    return (x + chord * math.cos(course), y + chord * math.sin(course),
            heading + 2.0 * half_turn)


def _corrected(predicted: float, measured: float, gain: float) -> float:
    """The prediction moved by ``gain`` of the measurement's departure (gain 1: the latter)."""
    if gain >= 1.0:
        return measured
    return predicted + gain * (measured - predicted)


def _forget(state: np.ndarray) -> None:
    """Drop the filter's memory: it starts again from the next fix."""
    for index in range(_POSE_X, _PLACED_Y + 1):
        state[index] = math.nan


def filtered_pose(row: np.ndarray, state: np.ndarray, observation: Any, speed: float,
                  yaw_rate: float, slip_rear: float
                  ) -> tuple[float, float, float, float, float]:
    """The complementary filter: O's pose (x, y, ψ) and the antenna's point (x, y).

    Returns what the frame is steered on: x, y [m], ψ [rad], and the antenna's point [m]
    (NaN without antenna); see ``CoordinatedShiftParams``.

    The last filtered pose moved by the robot's motion over the period (speed, yaw rate and
    β_R, the means of the last tick's and this one's), then corrected by the gains' share of
    the fix's departure. The antenna's point moves as the filtered pose places the implement
    (with q_m), corrected by the position gain. The first fix, and one that departs by more
    than :data:`FILTER_RESET`, is taken as it is. Updates ``state``.
    """
    fix_x = observation[POSE_X]
    fix_y = observation[POSE_Y]
    fix_heading = observation[POSE_HEADING]
    position_gain = row[_POSITION_GAIN]
    heading_gain = row[_HEADING_GAIN]
    x = fix_x
    y = fix_y
    heading = fix_heading
    if math.isfinite(state[_POSE_X]):
        x, y, heading = arc_step(state[_POSE_X], state[_POSE_Y], state[_POSE_HEADING],
                                 0.5 * (state[_SPEED] + speed), 0.5 * (state[_RATE] + yaw_rate),
                                 0.5 * (state[_SLIP] + slip_rear), row[CONTROL_PERIOD])
        if math.hypot(fix_x - x, fix_y - y) > FILTER_RESET:
            x = fix_x
            y = fix_y
            heading = fix_heading
        else:
            x = _corrected(x, fix_x, position_gain)
            y = _corrected(y, fix_y, position_gain)
            heading = wrap_angle(_corrected(
                0.0, wrap_angle(fix_heading - heading), heading_gain) + heading)
    state[_POSE_X] = x
    state[_POSE_Y] = y
    state[_POSE_HEADING] = heading
    state[_SPEED] = speed
    state[_RATE] = yaw_rate
    state[_SLIP] = slip_rear
    antenna_x = observation[IMPLEMENT_X]
    antenna_y = observation[IMPLEMENT_Y]
    if not (math.isfinite(antenna_x) and math.isfinite(antenna_y)):
        state[_ANTENNA_X] = math.nan
        return x, y, heading, math.nan, math.nan
    placed_x, placed_y = shifted_implement_point(x, y, math.cos(heading), math.sin(heading),
                                                 row[IMPLEMENT_FORWARD], row[IMPLEMENT_LEFT],
                                                 observation[SHIFT])
    point_x = antenna_x
    point_y = antenna_y
    if math.isfinite(state[_ANTENNA_X]):
        moved_x = state[_ANTENNA_X] + placed_x - state[_PLACED_X]
        moved_y = state[_ANTENNA_Y] + placed_y - state[_PLACED_Y]
        if math.hypot(antenna_x - moved_x, antenna_y - moved_y) <= FILTER_RESET:
            point_x = _corrected(moved_x, antenna_x, position_gain)
            point_y = _corrected(moved_y, antenna_y, position_gain)
    state[_ANTENNA_X] = point_x
    state[_ANTENNA_Y] = point_y
    state[_PLACED_X] = placed_x
    state[_PLACED_Y] = placed_y
    return x, y, heading, point_x, point_y


def _held(state: np.ndarray, stroke: float) -> tuple[float, bool, int]:
    _forget(state)
    return held_command(state[_LAST], stroke)


def coordinated_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                     info: np.ndarray, observation: Any) -> tuple[float, bool, int]:
    """One tick (module docstring); ``info``: e [m], σ_I [m], e_a [m], q* [m].

    On a non-finite observation the last command is held and the filter forgets (it starts
    again from the next fix).
    """
    stroke = row[STROKE]
    speed = observation[SPEED]
    measured = observation[SHIFT]
    slip_rear = observation[SIDESLIP_REAR]
    if observation[HAS_YAW_RATE] != 0.0:
        yaw_rate = observation[YAW_RATE]
    else:
        yaw_rate = kinematic_yaw_rate(speed, observation[STEERING], slip_rear,
                                      observation[SIDESLIP_FRONT], row[WHEELBASE])
    if not (math.isfinite(speed) and math.isfinite(measured) and math.isfinite(slip_rear)
            and math.isfinite(yaw_rate) and math.isfinite(observation[POSE_X])
            and math.isfinite(observation[POSE_Y])
            and math.isfinite(observation[POSE_HEADING])):
        return _held(state, stroke)
    if math.isfinite(state[_SLIP]):
        slip_rear = _corrected(state[_SLIP], slip_rear, row[_SLIP_GAIN])
    pose_x, pose_y, heading, antenna_x, antenna_y = filtered_pose(row, state, observation,
                                                                  speed, yaw_rate, slip_rear)
    sigma, error, _, point_x, point_y = implement_match_at(
        geometry, row, state, pose_x, pose_y, heading, measured, antenna_x, antenna_y,
        observation[ARC_LENGTH])
    if not math.isfinite(error):
        return _held(state, stroke)
    # Where the frozen frame's implement point will be one look-ahead later, the robot on its
    # reference plus its present departure from it.
    start = row[_REFERENCE_START]
    spacing = row[_REFERENCE_SPACING]
    step = row[_LOOKAHEAD] / PREDICTION_STEPS
    departure = yaw_rate - speed * reference_at(table, start, spacing, sigma, 0.0)[1]
    ahead_x = pose_x
    ahead_y = pose_y
    ahead_heading = heading
    ahead_sigma = sigma
    for _ in range(PREDICTION_STEPS):
        progress = reference_at(table, start, spacing, ahead_sigma, 0.0)[3]
        if progress < MIN_PROGRESS_RATIO:
            progress = MIN_PROGRESS_RATIO
        advance = speed * step / progress
        middle = reference_at(table, start, spacing, ahead_sigma + 0.5 * advance, 0.0)
        ahead_x, ahead_y, ahead_heading = arc_step(ahead_x, ahead_y, ahead_heading, speed,
                                                   speed * middle[1] + departure, slip_rear,
                                                   step)
        ahead_sigma += advance
    i_s = row[IMPLEMENT_FORWARD]
    i_y = row[IMPLEMENT_LEFT]
    now_x, now_y = shifted_implement_point(pose_x, pose_y, math.cos(heading), math.sin(heading),
                                           i_s, i_y, measured)
    later_x, later_y = shifted_implement_point(ahead_x, ahead_y, math.cos(ahead_heading),
                                               math.sin(ahead_heading), i_s, i_y, measured)
    pieces, poses, path_table, length, table_step, nodes, weights = geometry
    ahead_s, ahead_error = project_point(
        pieces, poses, path_table, length, table_step, nodes, weights,
        point_x + later_x - now_x, point_y + later_y - now_y, sigma, True, MATCH_WINDOW)
    tangent = evaluate_path(pieces, poses, length, nodes, weights, ahead_s)[2]
    cosine = math.cos(wrap_angle(ahead_heading - wrap_angle(tangent)))
    if math.fabs(cosine) < MIN_COSINE:
        cosine = -MIN_COSINE if cosine < 0.0 else MIN_COSINE
    target = measured - ahead_error / cosine
    nominal = row[_NOMINAL]
    wanted = nominal + (1.0 - row[_SHARE]) * (target - nominal)
    if not math.isfinite(wanted):
        return _held(state, stroke)
    last = state[_LAST]
    band = row[_DEADBAND]
    if band > 0.0 and math.isfinite(last):
        if wanted > last + band:
            wanted = wanted - band
        elif wanted < last - band:
            wanted = wanted + band
        else:
            wanted = last
    command, saturated = clipped_command(wanted, stroke)
    state[_LAST] = command
    info[0] = error
    info[1] = sigma
    info[2] = ahead_error
    info[3] = target
    return command, saturated, status_of(saturated)


for _kernel_function in (arc_step, _corrected, _forget, filtered_pose, _held):
    jitable(_kernel_function)


#: The coordinated controller on the engines.
COORDINATED_KERNEL = ShiftControllerKernel(
    CoordinatedShiftParams, coordinated_tick, coordinated_pack, coordinated_init_state,
    info=("implement_error", "implement_s", "predicted_error", "target_shift"),
    label="Coordinated shift")
