"""Pure pursuit and Stanley with a sideways "tool offset", as common autosteer does it.

Both follow the path shifted laterally by −I_y (so that the implement's lateral offset is
compensated on straight rows) and ignore the implement's longitudinal offset I_s. They read the
path geometry themselves, so they are built with the path and need
``Observation.arc_length``. Stanley is a kernel controller (:data:`STANLEY_KERNEL`): it runs on
the batch engine too; pure pursuit runs on the scalar engine only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._validation import require_range
from hitchtrack.controllers.base import (
    checked_params,
    matched_abscissa,
    rear_axle_pose,
)
from hitchtrack.controllers.kernel import (
    ARC_LENGTH,
    FIRST_PARAM,
    IMPLEMENT_LEFT,
    MAX_STEERING,
    SPEED,
    WHEELBASE,
    ControllerKernel,
    KernelController,
    observed_pose,
)
from hitchtrack.laws import pure_pursuit_steering
from hitchtrack.laws.commands import finish_command
from hitchtrack.laws.geometric import stanley_steering_kernel
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.paths.path import check_query_point
from hitchtrack.paths.projection import evaluate_path, project_point
from hitchtrack.types import COMMAND_STATUSES, Command, Observation

__all__ = [
    "STANLEY_FRONT_WINDOW",
    "STANLEY_KERNEL",
    "PurePursuit",
    "PurePursuitParams",
    "Stanley",
    "StanleyParams",
    "stanley_tick",
]

#: Step of the forward scan for the pure-pursuit target [m].
_SCAN_STEP = 0.1


@dataclass(frozen=True)
class PurePursuitParams:
    """Look-ahead of pure pursuit: ``L_d = lookahead_distance + lookahead_time · v``.

    Parameters
    ----------
    lookahead_distance : float
        Fixed part of the look-ahead [m], > 0. 3 m by default: about 1.5 wheelbases, a common
        choice for slow farm vehicles (hitchtrack's choice, ``docs/choices.md``).
    lookahead_time : float
        Speed-proportional part [s], ≥ 0.
    """

    lookahead_distance: float = 3.0
    lookahead_time: float = 0.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "lookahead_distance", self.lookahead_distance, low=0.0, high=50.0,
                      low_inclusive=False, unit="m")
        require_range(owner, "lookahead_time", self.lookahead_time, low=0.0, high=20.0,
                      unit="s")


class _ShiftedPathController:
    """Shared set-up of the tool-offset controllers."""

    preview_distance = 0.0

    def __init__(self, implement: ImplementPoint, vehicle: VehicleParams, path: Path) -> None:
        if not isinstance(path, Path):
            raise TypeError(f"path must be a hitchtrack.paths.Path, got {path!r}")
        self.implement = implement
        self.vehicle = vehicle
        self.path = path
        #: Lateral offset of the followed (shifted) path from the reference [m].
        self.shift = -implement.left

    def reset(self) -> None:
        """Nothing to forget: the law is memoryless."""


class PurePursuit(_ShiftedPathController):
    """Pure pursuit of the rear-axle centre on the path shifted by −I_y.

    Parameters
    ----------
    params : PurePursuitParams
        Look-ahead.
    implement : ImplementPoint
        Only I_y is used (the tool offset).
    vehicle : VehicleParams
        The robot.
    path : Path
        The reference path of the implement.
    """

    def __init__(self, params: PurePursuitParams | None = None, *, implement: ImplementPoint,
                 vehicle: VehicleParams = ALPO, path: Path) -> None:
        super().__init__(implement, vehicle, path)
        self.params = checked_params(params, PurePursuitParams)

    def target(self, observation: Observation) -> tuple[float, float]:
        """Target point on the shifted path, in the robot frame (forward [m], left [m]).

        It is the first point ahead of O's match whose distance from O reaches the look-ahead;
        when the robot is farther than the look-ahead from the shifted path, the point
        look-ahead metres ahead along the path.
        """
        x, y, heading = rear_axle_pose(self.path, observation)
        lookahead = self.params.lookahead_distance + self.params.lookahead_time * abs(
            observation.speed)
        start = matched_abscissa(observation)

        def distance(s: float) -> float:
            point = self.path.position(s, self.shift)
            return math.hypot(float(point[0]) - x, float(point[1]) - y)

        chosen = start + lookahead
        if distance(start) < lookahead:
            low = start
            high = start + _SCAN_STEP
            # A bounded number of steps: for a huge |start|, start + k·step may not move at all
            # (and a while loop on the abscissa would never end).
            scan = math.ceil((3.0 * lookahead + abs(self.shift) + 1.0) / _SCAN_STEP)
            for k in range(2, scan + 1):
                if distance(high) >= lookahead:
                    break
                low, high = high, start + k * _SCAN_STEP
            for _ in range(30):
                middle = 0.5 * (low + high)
                if distance(middle) < lookahead:
                    low = middle
                else:
                    high = middle
            chosen = 0.5 * (low + high)
        point = self.path.position(chosen, self.shift)
        dx = float(point[0]) - x
        dy = float(point[1]) - y
        cos_h = math.cos(heading)
        sin_h = math.sin(heading)
        return cos_h * dx + sin_h * dy, -sin_h * dx + cos_h * dy

    def step(self, observation: Observation) -> Command:
        """Return the steering command (``ValueError`` on NaN input or without arc_length)."""
        observation.validate()
        forward, left = self.target(observation)
        steering = pure_pursuit_steering(target_forward=forward, target_left=left,
                                         wheelbase=self.vehicle.wheelbase)
        clipped, saturated, status = finish_command(steering, self.vehicle.max_steering, False)
        return Command(steering=clipped, saturated=saturated, status=COMMAND_STATUSES[status],
                       info={"target_forward": forward, "target_left": left})


@dataclass(frozen=True)
class StanleyParams:
    """Gains of the Stanley law.

    Parameters
    ----------
    gain : float
        k on the front-axle cross-track error [1/s], > 0. 1.0 by default (hitchtrack's
        choice for 0.5–2 m/s; Thrun et al. used 2.5 at road speeds).
    softening : float
        v_s added to the speed [m/s], > 0.
    curvature_feedforward : bool
        Add arctan(L c) at the front axle's match (off in the classic law).
    """

    gain: float = 1.0
    softening: float = 1.0
    curvature_feedforward: bool = False

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "gain", self.gain, low=0.0, high=50.0, low_inclusive=False,
                      unit="1/s")
        require_range(owner, "softening", self.softening, low=0.0, high=20.0,
                      low_inclusive=False, unit="m/s")


#: Half-width of the front axle's match window around s_R + wheelbase [m].
STANLEY_FRONT_WINDOW = 3.0

(_GAIN, _SOFTENING, _FEEDFORWARD) = range(FIRST_PARAM, FIRST_PARAM + 3)


def stanley_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                 info: np.ndarray, observation: Any) -> tuple[float, bool, int, bool]:
    """One tick of :class:`Stanley` (both engines): match the front axle, apply the law.

    The front-axle centre (wheelbase ahead of O along the heading) is matched on the path
    within :data:`STANLEY_FRONT_WINDOW` of s_R + wheelbase; its cross-track error from the
    path shifted by −I_y and its heading error go into
    :func:`hitchtrack.laws.geometric.stanley_steering_kernel`, plus arctan(L c) at the match
    with the curvature feedforward. ``info`` gets the two errors.
    """
    pieces, poses, path_table, length, table_step, nodes, weights = geometry
    x, y, heading = observed_pose(geometry, observation)
    wheelbase = row[WHEELBASE]
    front_x = x + wheelbase * math.cos(heading)
    front_y = y + wheelbase * math.sin(heading)
    s, d = project_point(pieces, poses, path_table, length, table_step, nodes, weights,
                         front_x, front_y, observation[ARC_LENGTH] + wheelbase, True,
                         STANLEY_FRONT_WINDOW)
    _, _, tangent, curvature = evaluate_path(pieces, poses, length, nodes, weights, s)
    heading_error = wrap_angle(heading - wrap_angle(tangent))
    # The followed path is the reference shifted by −I_y: e_F = d − (−I_y).
    cross_track = d + row[IMPLEMENT_LEFT]
    steering = stanley_steering_kernel(heading_error, cross_track, observation[SPEED],
                                       row[_GAIN], row[_SOFTENING])
    if row[_FEEDFORWARD] != 0.0:
        steering += math.atan(wheelbase * curvature)
    command, saturated, status = finish_command(steering, row[MAX_STEERING], False)
    info[0] = cross_track
    info[1] = heading_error
    return command, saturated, status, True


#: Stanley on the engines (row: :func:`~hitchtrack.controllers.kernel.default_pack`).
STANLEY_KERNEL = ControllerKernel(StanleyParams, stanley_tick,
                                  info=("front_lateral_error", "front_heading_error"),
                                  needs_path=True)


class Stanley(KernelController):
    """Stanley on the front-axle centre, following the path shifted by −I_y.

    Parameters
    ----------
    params : StanleyParams
        Gains.
    implement : ImplementPoint
        Only I_y is used (the tool offset).
    vehicle : VehicleParams
        The robot.
    path : Path
        The reference path of the implement.
    """

    def __init__(self, params: StanleyParams | None = None, *, implement: ImplementPoint,
                 vehicle: VehicleParams = ALPO, path: Path) -> None:
        if not isinstance(path, Path):
            raise TypeError(f"path must be a hitchtrack.paths.Path, got {path!r}")
        super().__init__(STANLEY_KERNEL, params, implement=implement, vehicle=vehicle,
                         path=path)

    def reset(self) -> None:
        """Nothing to forget: the law is memoryless."""

    def _pose(self, observation: Observation) -> tuple[float, float, float]:
        """The pose of O rebuilt from the observation, its front-axle match checked.

        Raises ``ValueError`` (as :meth:`Path.project` does) when the front axle or its hint
        is not a finite coordinate within the path's range.
        """
        x, y, heading = rear_axle_pose(self.path, observation)
        wheelbase = self.vehicle.wheelbase
        check_query_point(x + wheelbase * math.cos(heading), "x")
        check_query_point(y + wheelbase * math.sin(heading), "y")
        check_query_point(matched_abscissa(observation) + wheelbase, "s_hint")
        return x, y, heading
