"""The coordinated shift controller: the robot steers a nominal implement, the shift the rest.

The robot's controller (the preview controller, :mod:`hitchtrack.controllers.preview`, or any
other) is built for the *nominal* implement point (I_s, I_y0 + q0): it follows the
compensated robot reference (:func:`hitchtrack.paths.compensated.robot_reference`) of the
frame held at the nominal shift q0, and its own feedback sees that nominal point. The shift
absorbs what the robot cannot, every control period T:

1. the implement's match on the path now (from the second antenna, or from the pose and the
   frame sensor q_m), σ_I, e;
2. feed-forward from the reference ahead: where the implement, with the frame frozen at q_m,
   will be one look-ahead T_a later (default τ_q + T/2, the frame's lag and the hold's half
   period). The robot is taken to follow its reference: its yaw rate is the reference's,
   v κ_O(σ) (the compensated robot reference of the nominal implement,
   :func:`hitchtrack.paths.compensated.robot_reference`, read as the implement advances),
   plus the robot's present departure from it, r − v κ_O(σ_I), held; O moves along the
   course ψ + β_R (the observed sideslip). :data:`PREDICTION_STEPS` steps, each an exact arc
   at its midpoint's yaw rate. Then that point's signed distance e_a to the path there, and
   the robot's heading ε_a against the tangent there;
3. the shift that puts it on the path, q* = q_m − e_a / cos ε_a (the frame moves along the
   robot's y axis, which is ε_a off the path's normal);
4. the work-sharing: q_c = q0 + (1 − w)(q* − q0), clipped to ±stroke. w = 1 gives all the
   work to the steering (the frame stays at q0), w = 0 all of the correction to the shift.

Without antenna, e is computed from q_m itself, so q* barely depends on the frame sensor (not
at all where the path is straight): the target is geometric, not a loop closed on q_m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._validation import require_range
from hitchtrack.controllers.kernel import Packed
from hitchtrack.controllers.side_shift.kernel import (
    FIRST_PARAM,
    HAS_YAW_RATE,
    HINT,
    IMPLEMENT_FORWARD,
    IMPLEMENT_LEFT,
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
    implement_match,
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
    control_period : float
        T, the period of the tick [s], in (0, 10].
    reference_spacing : float
        Grid step of the robot reference the prediction reads [m], in (0, 1].
    """

    nominal_shift: float = 0.0
    steering_share: float = 0.0
    lookahead: float | None = None
    control_period: float = 0.1
    reference_spacing: float = 0.02

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "nominal_shift", self.nominal_shift, low=-1.0, high=1.0, unit="m")
        require_range(owner, "steering_share", self.steering_share, low=0.0, high=1.0)
        if self.lookahead is not None:
            require_range(owner, "lookahead", self.lookahead, low=0.0, high=5.0, unit="s")
        require_range(owner, "control_period", self.control_period, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")
        require_range(owner, "reference_spacing", self.reference_spacing, low=0.0, high=1.0,
                      low_inclusive=False, unit="m")

    def lookahead_for(self, shift: SideShiftParams) -> float:
        """T_a [s] for the frame ``shift``: ``lookahead``, or τ_q + T/2."""
        if self.lookahead is not None:
            return self.lookahead
        return shift.time_constant + 0.5 * self.control_period


def nominal_implement(implement: ImplementPoint, params: CoordinatedShiftParams
                      ) -> ImplementPoint:
    """The implement point the robot's controller is built for: (I_s, I_y0 + q0)."""
    return ImplementPoint(implement.forward, implement.left + params.nominal_shift,
                          implement.name)


(_NOMINAL, _SHARE, _LOOKAHEAD, _REFERENCE_START,
 _REFERENCE_SPACING) = range(FIRST_PARAM, FIRST_PARAM + 5)
#: State entry after the match hint: the last command [m].
_LAST = HINT + 1


def coordinated_pack(params: CoordinatedShiftParams, implement: ImplementPoint,
                     vehicle: VehicleParams, shift: SideShiftParams, path: Path) -> Packed:
    """The row (ROW_HEAD, q0, w, T_a, the reference's grid) and the robot reference's table.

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
                           params.lookahead_for(shift), reference.start, reference.spacing),
                  reference.table, extra=reference)


def coordinated_init_state() -> np.ndarray:
    """No match yet, no command (NaN: a non-finite first observation holds 0)."""
    return np.array([math.nan, math.nan])


def coordinated_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                     info: np.ndarray, observation: Any) -> tuple[float, bool, int]:
    """One tick (module docstring); ``info``: e [m], σ_I [m], e_a [m], q* [m]."""
    stroke = row[STROKE]
    sigma, error, _, point_x, point_y = implement_match(geometry, row, state, observation)
    speed = observation[SPEED]
    measured = observation[SHIFT]
    slip_rear = observation[SIDESLIP_REAR]
    if observation[HAS_YAW_RATE] != 0.0:
        yaw_rate = observation[YAW_RATE]
    else:
        yaw_rate = kinematic_yaw_rate(speed, observation[STEERING], slip_rear,
                                      observation[SIDESLIP_FRONT], row[WHEELBASE])
    if not (math.isfinite(error) and math.isfinite(speed) and math.isfinite(measured)
            and math.isfinite(slip_rear) and math.isfinite(yaw_rate)):
        return held_command(state[_LAST], stroke)
    # Where the frozen frame's implement point will be one look-ahead later, the robot on its
    # reference plus its present departure from it.
    start = row[_REFERENCE_START]
    spacing = row[_REFERENCE_SPACING]
    step = row[_LOOKAHEAD] / PREDICTION_STEPS
    departure = yaw_rate - speed * reference_at(table, start, spacing, sigma, 0.0)[1]
    pose_x = observation[POSE_X]
    pose_y = observation[POSE_Y]
    heading = observation[POSE_HEADING]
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
        rate = speed * middle[1] + departure
        half_turn = 0.5 * rate * step
        chord = speed * step
        if math.fabs(half_turn) > STRAIGHT_TURN:
            chord = chord * math.sin(half_turn) / half_turn
        course = ahead_heading + half_turn + slip_rear
        ahead_x += chord * math.cos(course)
        ahead_y += chord * math.sin(course)
        ahead_heading += 2.0 * half_turn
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
        return held_command(state[_LAST], stroke)
    command, saturated = clipped_command(wanted, stroke)
    state[_LAST] = command
    info[0] = error
    info[1] = sigma
    info[2] = ahead_error
    info[3] = target
    return command, saturated, status_of(saturated)


#: The coordinated controller on the engines.
COORDINATED_KERNEL = ShiftControllerKernel(
    CoordinatedShiftParams, coordinated_tick, coordinated_pack, coordinated_init_state,
    info=("implement_error", "implement_s", "predicted_error", "target_shift"),
    label="Coordinated shift")
