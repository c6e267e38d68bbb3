"""The side-shift controllers' protocol: params → ``pack`` → compiled ``tick`` → shift command.

A shift controller runs beside any robot controller, at the same period, and commands the
frame's position q_c [m] (:mod:`hitchtrack.models.side_shift`). Each is one module exporting

* its parameters (a frozen dataclass with a ``control_period`` [s]);
* ``pack(params, implement, vehicle, shift, path) -> Packed``: the float row the tick reads
  (its first entries :data:`ROW_HEAD`, then the controller's own) and its table (the
  coordinated controller's robot reference; a (1, 1) zero array when there is none);
* ``init_state() -> ndarray``: the tick's memory at the start of a run; entry 0 is the
  implement's last match on the path (NaN before the first), :func:`implement_match`;
* ``tick(row, table, state, geometry, info, observation) -> (shift_command, saturated,
  status)``:
  numba-jitable; ``geometry`` is the path's :meth:`~hitchtrack.paths.Path.geometry` tuple,
  ``observation`` the tuple :data:`SHIFT_OBSERVATION_FIELDS`, ``state`` and ``info`` are
  updated in place, ``status`` is a code of :data:`hitchtrack.types.COMMAND_STATUSES`. The
  command is always finite and within ±stroke.

:class:`ShiftControllerKernel` bundles them; :mod:`hitchtrack.controllers.side_shift.registry`
names them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._compiled import jitable
from hitchtrack.controllers.kernel import Packed, TickKernel
from hitchtrack.laws.commands import STATUS_NON_FINITE, STATUS_OK, STATUS_SATURATED
from hitchtrack.models.side_shift import SideShiftParams, shifted_implement_point
from hitchtrack.params import ImplementPoint, VehicleParams
from hitchtrack.paths.projection import evaluate_path, project_point

__all__ = [
    "MATCH_WINDOW",
    "ROW_HEAD",
    "SHIFT_OBSERVATION_FIELDS",
    "ShiftControllerKernel",
    "clipped_command",
    "held_command",
    "implement_match",
    "implement_match_at",
    "pack_row",
    "status_of",
]

#: The observation a shift tick reads, in order: the estimated pose of the rear-axle centre O
#: (x [m], y [m], heading ψ [rad]), the speed of O [m/s], the measured steering angle [rad],
#: the yaw rate [rad/s] and 1.0 when it is measured (0.0: the tick uses the kinematic model
#: with the sideslip estimates), the sideslip estimates β_R, β_F [rad], the frame sensor's
#: reading q_m [m], the second antenna's reading of the implement point (x, y [m]; NaN
#: without antenna: the tick then places the implement from the pose and q_m) and s_R, O's
#: matched abscissa [m] (NaN when unknown; it only seeds the first match).
SHIFT_OBSERVATION_FIELDS = ("x", "y", "heading", "speed", "steering", "yaw_rate",
                            "has_yaw_rate", "sideslip_rear", "sideslip_front", "shift",
                            "implement_x", "implement_y", "arc_length")
(POSE_X, POSE_Y, POSE_HEADING, SPEED, STEERING, YAW_RATE, HAS_YAW_RATE, SIDESLIP_REAR,
 SIDESLIP_FRONT, SHIFT, IMPLEMENT_X, IMPLEMENT_Y,
 ARC_LENGTH) = range(len(SHIFT_OBSERVATION_FIELDS))

#: The first entries of every shift tick's row: the implement's fixed point (I_s, I_y0) [m],
#: the wheelbase [m], the frame's stroke [m], time constant [s] and rate limit [m/s], the
#: control period [s].
ROW_HEAD = ("implement_forward", "implement_left", "wheelbase", "stroke",
            "shift_time_constant", "shift_max_rate", "control_period")
(IMPLEMENT_FORWARD, IMPLEMENT_LEFT, WHEELBASE, STROKE, SHIFT_TIME_CONSTANT, SHIFT_MAX_RATE,
 CONTROL_PERIOD) = range(len(ROW_HEAD))
#: Index of the first controller-specific entry of the row.
FIRST_PARAM = len(ROW_HEAD)

#: Half-width of the warm-started search for the implement's match [m].
MATCH_WINDOW = 5.0
#: Smallest |cos| of the robot's heading against the path by which a lateral error is turned
#: into a shift (beyond it the robot points nearly across the path and the shift cannot help).
MIN_COSINE = 0.1
#: Where the tick keeps the implement's last match in its state.
HINT = 0


def pack_row(implement: ImplementPoint, vehicle: VehicleParams, shift: SideShiftParams,
             control_period: float, *values: float) -> np.ndarray:
    """A shift tick's row: the :data:`ROW_HEAD` entries, then ``values`` (the controller's)."""
    if not isinstance(implement, ImplementPoint):
        raise TypeError(f"implement must be an ImplementPoint, got {implement!r}")
    if not isinstance(vehicle, VehicleParams):
        raise TypeError(f"vehicle must be a VehicleParams, got {vehicle!r}")
    if not isinstance(shift, SideShiftParams):
        raise TypeError(f"shift must be a SideShiftParams, got {shift!r}")
    return np.array([implement.forward, implement.left, vehicle.wheelbase, shift.stroke,
                     shift.time_constant, shift.max_rate, control_period, *values],
                    dtype=float)


@dataclass(frozen=True)
class ShiftControllerKernel(TickKernel):
    """A side-shift controller as the engines see it (module docstring).

    Attributes
    ----------
    params : type
        Its parameters dataclass.
    tick : callable
        The jitable tick (registered with numba here).
    pack : callable
        ``pack(params, implement, vehicle, shift, path) -> Packed``.
    init_state : callable
        ``init_state() -> ndarray``.
    info : tuple of str
        Names of the ``info`` entries the tick writes.
    label : str
        Display name.
    """

    pack: Callable[..., Packed]
    init_state: Callable[[], np.ndarray]
    info: tuple[str, ...] = ()
    label: str = ""


def implement_match(geometry: Any, row: np.ndarray, state: np.ndarray, observation: Any
                    ) -> tuple[float, float, float, float, float]:
    """The implement's match on the path: (σ_I [m], e [m], ε [rad], x_I [m], y_I [m]).

    The implement point is the second antenna's reading when it is finite, else the robot's
    pose with the frame at q_m (:func:`~hitchtrack.models.side_shift.shifted_implement_point`);
    σ_I its closest path point near the last match (``state[HINT]``, updated; seeded by
    s_R + I_s), e its signed distance (+ left) and ε = ψ − φ(σ_I) the robot's heading against
    the path tangent there. NaN everywhere when the observation is not finite.
    """
    return implement_match_at(geometry, row, state, observation[POSE_X],
                              observation[POSE_Y], observation[POSE_HEADING],
                              observation[SHIFT], observation[IMPLEMENT_X],
                              observation[IMPLEMENT_Y], observation[ARC_LENGTH])


def implement_match_at(geometry: Any, row: np.ndarray, state: np.ndarray, pose_x: float,
                       pose_y: float, heading: float, shift: float, point_x: float,
                       point_y: float, arc_length: float
                       ) -> tuple[float, float, float, float, float]:
    """:func:`implement_match` with its inputs given one by one (a filtered pose, say).

    The pose of O (x, y [m], ψ [rad]), q_m [m], the antenna's point (x, y [m], NaN without)
    and s_R [m].
    """
    if not (math.isfinite(point_x) and math.isfinite(point_y)):
        point_x, point_y = shifted_implement_point(
            pose_x, pose_y, math.cos(heading), math.sin(heading), row[IMPLEMENT_FORWARD],
            row[IMPLEMENT_LEFT], shift)
    if not (math.isfinite(point_x) and math.isfinite(point_y) and math.isfinite(heading)):
        return math.nan, math.nan, math.nan, math.nan, math.nan
    pieces, poses, path_table, length, table_step, nodes, weights = geometry
    hint = state[HINT]
    has_hint = True
    if math.isnan(hint):
        hint = arc_length + row[IMPLEMENT_FORWARD]
        has_hint = math.isfinite(hint)
    sigma, error = project_point(pieces, poses, path_table, length, table_step, nodes,
                                 weights, point_x, point_y, hint, has_hint, MATCH_WINDOW)
    state[HINT] = sigma
    tangent = evaluate_path(pieces, poses, length, nodes, weights, sigma)[2]
    return sigma, error, wrap_angle(heading - wrap_angle(tangent)), point_x, point_y


def clipped_command(value: float, stroke: float) -> tuple[float, bool]:
    """``value`` [m] clipped to ±``stroke`` [m], and whether it was clipped."""
    if value > stroke:
        return stroke, True
    if value < -stroke:
        return -stroke, True
    return value, False


def held_command(previous: float, stroke: float) -> tuple[float, bool, int]:
    """What a tick returns on a non-finite observation: its last command (0 if none), held."""
    value = previous if math.isfinite(previous) else 0.0
    value, _ = clipped_command(value, stroke)
    return value, True, STATUS_NON_FINITE


def status_of(saturated: bool) -> int:
    """The status code of a finite command: saturated or ok."""
    return STATUS_SATURATED if saturated else STATUS_OK


for _kernel_function in (implement_match_at, implement_match, clipped_command, held_command,
                         status_of):
    jitable(_kernel_function)
