"""Before driving: where on a path the implement cannot follow it, and how far off it will be.

:func:`check_path` integrates the compensated robot reference of the path and implement
(:func:`hitchtrack.paths.compensated.robot_reference`) and marks the stretches where

* ``"h5"``: the paper's hypothesis H5 fails (the path is sharper than the implement's reach,
  :func:`hitchtrack.laws.h5_holds`): the Frenet laws are undefined there;
* ``"reference"``: no robot motion holds the implement on the path (the robot would have to
  pivot or reverse, :data:`hitchtrack.paths.compensated.MIN_PROGRESS_RATIO`);
* ``"steering-angle"``: the robot path needs more than the steering range,
  |arctan(L κ_O)| > δ_max;
* ``"steering-rate"``: at speed v it needs a steering rate above the actuator's,
  v |dδ/ds_O| > δ̇_max.

How far off the implement will be is measured, not guessed: the preview controller drives the
path in the kinematic plant with the steering range and rate limits (no slip, no noise), and
each stretch reports the largest |implement error| within it and up to 5 m after it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack.laws import h5_holds
from hitchtrack.params import (
    ALPO,
    ALPO_ACTUATOR,
    ImplementPoint,
    SteeringActuatorParams,
    VehicleParams,
)
from hitchtrack.paths import Path
from hitchtrack.paths.compensated import robot_reference

__all__ = ["DEFAULT_MAX_STEERING_RATE", "FEASIBILITY_REASONS", "FeasibilityReport",
           "Stretch", "check_path"]

#: Steering rate limit of the robot assumed by ``hitchtrack check`` [rad/s]: the Alpo robot's
#: (:data:`hitchtrack.params.ALPO_ACTUATOR`, 0.2433 rad/s), as ``hitchtrack bound`` assumes.
DEFAULT_MAX_STEERING_RATE: float = ALPO_ACTUATOR.max_rate or math.inf
#: Why a stretch is flagged, from worst to mildest.
FEASIBILITY_REASONS = ("h5", "reference", "steering-angle", "steering-rate")
#: A flagged stretch's error is measured until this far after its end [m].
AFTERMATH = 5.0
#: Grid step of the check [m].
CHECK_SPACING = 0.02


@dataclass(frozen=True)
class Stretch:
    """One stretch of the path where the implement cannot follow it.

    Attributes
    ----------
    reason : str
        One of :data:`FEASIBILITY_REASONS`.
    start, end : float
        Implement abscissae of the stretch [m].
    worst : float
        The worst value of the violated quantity: the H5 ratio c·√(I_s² + I_y²) (> 1), the
        robot's progress ratio ds_O/dσ, |δ| [rad] or |δ̇| [rad/s].
    limit : float
        The bound it violates (1, the minimum progress ratio, δ_max [rad], δ̇_max [rad/s]).
    implement_error : float
        Largest |implement error| of the preview controller in the kinematic plant, within
        the stretch and up to :data:`AFTERMATH` after it [m] (NaN when it could not drive it).
    """

    reason: str
    start: float
    end: float
    worst: float
    limit: float
    implement_error: float

    def to_json(self) -> dict[str, Any]:
        """The stretch as a JSON object (metres, radians, seconds)."""
        return {"reason": self.reason, "start": self.start, "end": self.end,
                "worst": self.worst, "limit": self.limit,
                "implement_error": None if math.isnan(self.implement_error)
                else self.implement_error}


@dataclass(frozen=True)
class FeasibilityReport:
    """What :func:`check_path` found.

    Attributes
    ----------
    path_name : str
        For messages and JSON.
    implement : ImplementPoint
        The checked implement.
    speed : float
        [m/s].
    max_steering_angle, max_steering_rate : float
        The limits checked against [rad], [rad/s].
    stretches : tuple of Stretch
        In path order; empty when the implement can follow the whole path.
    steering_peak, steering_rate_peak : float
        Largest |δ| [rad] and |δ̇| [rad/s] the compensated robot path needs.
    implement_error_max : float
        Largest |implement error| of the kinematic drive over the whole path [m].
    drive_status : str
        How that drive ended (``"completed"``, ``"diverged"``, ...).
    """

    path_name: str
    implement: ImplementPoint
    speed: float
    max_steering_angle: float
    max_steering_rate: float
    stretches: tuple[Stretch, ...] = field(default_factory=tuple)
    steering_peak: float = 0.0
    steering_rate_peak: float = 0.0
    implement_error_max: float = math.nan
    drive_status: str = "completed"

    @property
    def feasible(self) -> bool:
        """Whether no stretch was flagged."""
        return not self.stretches

    def to_json(self) -> dict[str, Any]:
        """``{"path", "implement_forward", "implement_left", "speed", "feasible", ...}``."""
        return {
            "path": self.path_name, "implement_forward": self.implement.forward,
            "implement_left": self.implement.left, "speed": self.speed,
            "max_steering_angle": self.max_steering_angle,
            "max_steering_rate": self.max_steering_rate, "feasible": self.feasible,
            "steering_peak": self.steering_peak, "steering_rate_peak": self.steering_rate_peak,
            "implement_error_max": None if math.isnan(self.implement_error_max)
            else self.implement_error_max,
            "drive_status": self.drive_status,
            "stretches": [stretch.to_json() for stretch in self.stretches],
        }

    def format(self) -> str:
        """A few lines for the terminal."""
        head = (f"{self.path_name}: implement ({self.implement.forward:g}, "
                f"{self.implement.left:g}) m at {self.speed:g} m/s — needs |δ| ≤ "
                f"{self.steering_peak:.3f} rad, |δ̇| ≤ {self.steering_rate_peak:.3f} rad/s; "
                + ("preview drive not run (no implement error measured)"
                   if self.drive_status == "not driven" else
                   f"preview drive (kinematic, limits on): max |e_I| "
                   f"{self.implement_error_max:.4f} m, {self.drive_status}"))
        if self.feasible:
            return head + "\nfeasible: the implement can follow the whole path"
        lines = [head, f"{len(self.stretches)} stretch(es) where the implement cannot follow:"]
        for item in self.stretches:
            lines.append(f"  {item.start:8.2f} – {item.end:8.2f} m  {item.reason:<15} worst "
                         f"{item.worst:.4g} (limit {item.limit:.4g}), implement off by up to "
                         f"{item.implement_error:.3f} m")
        return "\n".join(lines)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [start, end] (inclusive) of the True runs of ``mask``."""
    runs = []
    index = 0
    count = len(mask)
    while index < count:
        if mask[index]:
            begin = index
            while index + 1 < count and mask[index + 1]:
                index += 1
            runs.append((begin, index))
        index += 1
    return runs


def check_path(
    path: Path,
    implement: ImplementPoint,
    speed: float,
    *,
    vehicle: VehicleParams = ALPO,
    max_steering_rate: float = DEFAULT_MAX_STEERING_RATE,
    time_constant: float = 1.0,
    path_name: str = "path",
    drive: bool = True,
) -> FeasibilityReport:
    """Find where the implement cannot follow ``path`` at ``speed``, before driving it.

    Parameters
    ----------
    path : Path
        The implement's reference path.
    implement : ImplementPoint
        I_s, I_y [m].
    speed : float
        Forward speed [m/s], in (0, 10].
    vehicle : VehicleParams
        Wheelbase and steering range.
    max_steering_rate : float
        Actuator rate limit [rad/s], > 0.
    time_constant : float
        Steering lag of the drive [s].
    path_name : str
        For the report.
    drive : bool
        Whether to measure the implement error by a kinematic drive (a second or so per
        100 m); without it the stretches' ``implement_error`` is NaN.

    Returns
    -------
    FeasibilityReport

    Raises
    ------
    ValueError
        For a speed or rate out of range.
    """
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and 0.0 < speed <= 10.0):
        raise ValueError(f"speed must be in (0, 10] m/s, got {speed!r}")
    if not (math.isfinite(max_steering_rate) and max_steering_rate > 0.0):
        raise ValueError(f"max_steering_rate must be > 0 rad/s, got {max_steering_rate!r}")
    reference = robot_reference(path, implement.forward, implement.left, spacing=CHECK_SPACING)
    sigma = reference.sigma
    on_path = (sigma >= 0.0) & (sigma <= path.length)
    wheelbase = vehicle.wheelbase
    curvature = reference.table[:, 1]
    steering = np.arctan(wheelbase * curvature)
    rate = (speed * wheelbase * reference.table[:, 2] / (1.0 + (wheelbase * curvature) ** 2))
    path_curvature = np.asarray(path.curvature_at(sigma), dtype=float)
    reach = math.hypot(implement.forward, implement.left)
    h5_ratio = np.abs(path_curvature) * reach
    h5_ok = np.asarray(h5_holds(curvature=path_curvature, implement_forward=implement.forward,
                                implement_left=implement.left), dtype=bool)
    flags: list[tuple[str, np.ndarray, np.ndarray, float]] = [
        ("h5", on_path & ~h5_ok, h5_ratio, 1.0),
        ("reference", on_path & ~reference.feasible, reference.table[:, 3],
         float(np.nan)),
        ("steering-angle", on_path & (np.abs(steering) > vehicle.max_steering),
         np.abs(steering), vehicle.max_steering),
        ("steering-rate", on_path & (np.abs(rate) > max_steering_rate), np.abs(rate),
         max_steering_rate),
    ]
    error_s = np.empty(0)
    error_e = np.empty(0)
    status = "not driven"
    if drive:
        error_s, error_e, status = _kinematic_drive(path, implement, speed, vehicle,
                                                    max_steering_rate, time_constant)
    stretches = []
    for reason, mask, value, limit in flags:
        for begin, end in _runs(mask):
            start, stop = float(sigma[begin]), float(sigma[end])
            if reason == "reference":
                worst = float(np.min(value[begin:end + 1]))
                limit = 0.05
            else:
                worst = float(np.max(value[begin:end + 1]))
            window = (error_s >= start) & (error_s <= stop + AFTERMATH)
            off = float(np.max(np.abs(error_e[window]))) if np.any(window) else math.nan
            stretches.append(Stretch(reason, start, stop, worst, limit, off))
    stretches.sort(key=lambda item: (item.start, FEASIBILITY_REASONS.index(item.reason)))
    inside = (error_s >= 0.0) & (error_s <= path.length)
    return FeasibilityReport(
        path_name, implement, float(speed), vehicle.max_steering, float(max_steering_rate),
        tuple(stretches), float(np.max(np.abs(steering[on_path]))),
        float(np.max(np.abs(rate[on_path]))),
        float(np.max(np.abs(error_e[inside]))) if np.any(inside) else math.nan, status)


def _kinematic_drive(path: Path, implement: ImplementPoint, speed: float,
                     vehicle: VehicleParams, max_steering_rate: float, time_constant: float
                     ) -> tuple[np.ndarray, np.ndarray, str]:
    """Implement abscissae [m] and errors [m] of the preview controller, kinematic plant."""
    from hitchtrack.controllers.preview import Preview, PreviewParams
    from hitchtrack.simulation import Scenario, simulate

    actuator = SteeringActuatorParams(max_angle=vehicle.max_steering,
                                      time_constant=max(time_constant, 1e-3),
                                      max_rate=max_steering_rate)
    try:
        scenario = Scenario(path=path, implement=implement, speed=speed, vehicle=vehicle,
                            actuator=actuator, plant="kinematic")
    except ValueError:
        return np.empty(0), np.empty(0), "infeasible"
    # The kinematic plant does not slip: no sideslip to predict.
    controller = Preview(PreviewParams(actuator_time_constant=time_constant,
                                       predict_sideslip=False),
                         implement=implement, vehicle=vehicle, path=path)
    result = simulate(scenario, controller)
    return (np.asarray(result.trace.implement_s), np.asarray(result.trace.implement_error),
            result.status)


def check_paths(paths: Sequence[tuple[str, Path]], implement: ImplementPoint, speed: float,
                **options: Any) -> list[FeasibilityReport]:
    """:func:`check_path` for several named paths."""
    return [check_path(path, implement, speed, path_name=name, **options)
            for name, path in paths]
