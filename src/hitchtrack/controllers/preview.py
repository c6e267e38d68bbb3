"""The preview controller: the implement on the path through every transition, for every mount.

Not in the paper. Built with the path, it integrates once the robot reference that keeps the
implement exactly on the path (:func:`hitchtrack.paths.compensated.robot_reference`), then at
each tick matches the implement on the path, reads the reference there and steers with
:func:`hitchtrack.laws.preview.preview_command`: lag-inverted curvature feed-forward plus
feedback on the implement's true distance to the path. ``docs/preview.md`` derives it and
says what happens at I_s = 0 and at steering saturation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hitchtrack._angles import wrap_angle
from hitchtrack._validation import require_range
from hitchtrack.controllers.base import checked_params, rear_axle_pose
from hitchtrack.laws.preview import preview_command
from hitchtrack.models.frames import body_point
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.paths.compensated import RobotReference, reference_at, robot_reference
from hitchtrack.paths.projection import project_one
from hitchtrack.types import COMMAND_STATUSES, Command, Observation

__all__ = ["Preview", "PreviewParams"]

#: Half-width of the warm-started search for the implement's match [m].
MATCH_WINDOW = 5.0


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
    """

    bandwidth: float = 0.5
    damping: float = 0.9
    actuator_time_constant: float = 1.0
    control_period: float = 0.1
    reference_spacing: float = 0.02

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


class Preview:
    """Preview controller of the implement point (reads the path; needs ``arc_length``).

    Parameters
    ----------
    params : PreviewParams, optional
        Gains and lag (defaults when omitted).
    implement : ImplementPoint
        The controlled point.
    vehicle : VehicleParams
        The robot (wheelbase, steering range).
    path : Path
        The implement's reference path.

    Attributes
    ----------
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
        self.params = checked_params(params, PreviewParams)
        self.implement = implement
        self.vehicle = vehicle
        self.path = path
        self.reference: RobotReference = robot_reference(
            path, implement.forward, implement.left, spacing=self.params.reference_spacing)
        self.path_influence = 25.0 * abs(implement.forward)
        self._geometry = path.geometry
        self._hint: float | None = None

    def reset(self) -> None:
        """Forget the implement's last match (the next step searches the whole path)."""
        self._hint = None

    def step(self, observation: Observation) -> Command:
        """Steering for one tick; needs ``observation.arc_length``."""
        observation.validate()
        x, y, heading = rear_axle_pose(self.path, observation)
        cos_h, sin_h = math.cos(heading), math.sin(heading)
        implement_x, implement_y = body_point(x, y, cos_h, sin_h, self.implement.forward,
                                              self.implement.left)
        hint = self._hint
        if hint is None:
            hint = float(observation.arc_length) + self.implement.forward  # type: ignore[arg-type]
        sigma, error = project_one(self._geometry, implement_x, implement_y, hint,
                                   MATCH_WINDOW)
        self._hint = sigma
        offset = wrap_angle(heading - float(self.path.heading_at(sigma)))
        reference = self.reference
        params = self.params
        ref_offset, ref_curvature, _, progress = reference_at(reference.table, reference.start,
                                                              reference.spacing, sigma)
        ahead = sigma + abs(observation.speed) * params.control_period / progress
        next_curvature = reference_at(reference.table, reference.start, reference.spacing,
                                      ahead)[1]
        steering, saturated, status, curvature, course = preview_command(
            error, offset, observation.speed, observation.steering, observation.sideslip_rear,
            observation.sideslip_front, ref_offset, ref_curvature, next_curvature,
            self.implement.forward, self.implement.left, self.vehicle.wheelbase,
            self.vehicle.max_steering, params.actuator_time_constant, params.control_period,
            params.bandwidth, params.damping)
        return Command(steering, saturated, {"implement_error": error, "implement_s": sigma,
                                             "course_error": course,
                                             "commanded_curvature": curvature},
                       COMMAND_STATUSES[status])
