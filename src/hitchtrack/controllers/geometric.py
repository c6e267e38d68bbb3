"""Pure pursuit and Stanley with a sideways "tool offset", as common autosteer does it.

Both follow the path shifted laterally by −I_y (so that the implement's lateral offset is
compensated on straight rows) and ignore the implement's longitudinal offset I_s. They read the
path geometry themselves, so they are built with the path and need
``Observation.arc_length``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hitchtrack._angles import wrap_angle
from hitchtrack._validation import require_range
from hitchtrack.controllers.base import (
    checked_params,
    matched_abscissa,
    rear_axle_pose,
)
from hitchtrack.laws import pure_pursuit_steering, stanley_steering
from hitchtrack.laws.commands import finish_command
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.types import COMMAND_STATUSES, Command, Observation

__all__ = [
    "PurePursuit",
    "PurePursuitParams",
    "Stanley",
    "StanleyParams",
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


class Stanley(_ShiftedPathController):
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
        super().__init__(implement, vehicle, path)
        self.params = checked_params(params, StanleyParams)

    def step(self, observation: Observation) -> Command:
        """Return the steering command (``ValueError`` on NaN input or without arc_length)."""
        observation.validate()
        x, y, heading = rear_axle_pose(self.path, observation)
        wheelbase = self.vehicle.wheelbase
        front = (x + wheelbase * math.cos(heading), y + wheelbase * math.sin(heading))
        matched = self.path.project(front, s_hint=matched_abscissa(observation) + wheelbase,
                                    window=3.0)
        heading_error = wrap_angle(heading - float(self.path.heading_at(matched.s)))
        cross_track = matched.d - self.shift
        steering = stanley_steering(heading_error=heading_error, lateral_error=cross_track,
                                    speed=observation.speed, gain=self.params.gain,
                                    softening=self.params.softening)
        if self.params.curvature_feedforward:
            steering += math.atan(wheelbase * float(self.path.curvature_at(matched.s)))
        clipped, saturated, status = finish_command(steering, self.vehicle.max_steering, False)
        return Command(steering=clipped, saturated=saturated, status=COMMAND_STATUSES[status],
                       info={"front_lateral_error": cross_track,
                             "front_heading_error": heading_error})
