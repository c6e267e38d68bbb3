"""The result of one closed-loop run: fixed-shape arrays with named fields."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hitchtrack.io.drive_log import DriveLog
from hitchtrack.paths import Path
from hitchtrack.paths.projection import frenet_pose

__all__ = ["STATUSES", "ControlTrace", "PlantTrace", "SimResult"]

#: How a run ended: the implement reached the path end, its error exceeded the scenario's
#: divergence threshold, the time limit passed first, the controller's law was undefined
#: (hypothesis H5 violated at the rear axle's matched point), or (runs through the tracker,
#: :func:`hitchtrack.simulation.tracked.simulate_tracked`) the tracker asked for a stop.
STATUSES = ("completed", "diverged", "timeout", "h5", "stopped")


@dataclass(frozen=True)
class PlantTrace:
    """Ground truth sampled at every plant step (arrays of equal length N).

    Attributes
    ----------
    time : ndarray
        [s].
    rear_x, rear_y : ndarray
        World position of the rear-axle centre O [m].
    heading : ndarray
        ψ [rad].
    implement_x, implement_y : ndarray
        World position of the implement point I [m].
    implement_s : ndarray
        Abscissa of I's closest path point [m].
    implement_error : ndarray
        True implement error: signed distance from I to its closest path point, + left [m].
    steering : ndarray
        Actual wheel angle δ [rad].
    sideslip_rear, sideslip_front : ndarray
        True β_R, β_F of the plant [rad].
    """

    time: np.ndarray
    rear_x: np.ndarray
    rear_y: np.ndarray
    heading: np.ndarray
    implement_x: np.ndarray
    implement_y: np.ndarray
    implement_s: np.ndarray
    implement_error: np.ndarray
    steering: np.ndarray
    sideslip_rear: np.ndarray
    sideslip_front: np.ndarray


@dataclass(frozen=True)
class ControlTrace:
    """What the controller saw and did, at every controller tick (arrays of equal length M).

    Attributes
    ----------
    time : ndarray
        [s].
    rear_s : ndarray
        Measured abscissa of O [m].
    lateral_error, heading_error : ndarray
        Measured y [m] and ψ̃ [rad].
    curvature, curvature_ahead : ndarray
        c(s_R) and c(s_R + preview) given to the controller [1/m].
    sideslip_rear, sideslip_front : ndarray
        Sideslip estimates given to the controller [rad].
    steering_command : ndarray
        Commanded steering angle [rad].
    saturated : ndarray of bool
        Whether the command was clipped.
    implement_error_estimate : ndarray
        The controller's own e_I (eq. RelationEcart), NaN when the controller reports none [m].
    desired_heading_error : ndarray
        ψ̃_d, NaN when the controller reports none [rad].
    step_seconds : ndarray
        Wall-clock time of each ``controller.step`` call [s].
    speed : ndarray
        Speed given to the controller [m/s].
    steering : ndarray
        Measured steering angle given to the controller, δ + sensor offset [rad].
    yaw_rate : ndarray
        Yaw rate given to the controller (the gyro's) [rad/s].
    wheel_angle : ndarray
        True wheel angle δ at the tick [rad] (no sensor offset or noise).
    centre_error : ndarray
        True signed lateral error of the rear-axle centre O at the tick [m], + left.
    shift, shift_command : ndarray or None
        With a side-shift frame: its true position q and the shift command q_c at the tick
        [m], + left (``None`` without frame).
    """

    time: np.ndarray
    rear_s: np.ndarray
    lateral_error: np.ndarray
    heading_error: np.ndarray
    curvature: np.ndarray
    curvature_ahead: np.ndarray
    sideslip_rear: np.ndarray
    sideslip_front: np.ndarray
    steering_command: np.ndarray
    saturated: np.ndarray
    implement_error_estimate: np.ndarray
    desired_heading_error: np.ndarray
    step_seconds: np.ndarray
    speed: np.ndarray
    steering: np.ndarray
    yaw_rate: np.ndarray
    wheel_angle: np.ndarray
    centre_error: np.ndarray
    shift: np.ndarray | None = None
    shift_command: np.ndarray | None = None


@dataclass(frozen=True)
class SimResult:
    """One closed-loop run.

    Attributes
    ----------
    trace : PlantTrace
        Ground truth at the plant rate.
    control : ControlTrace
        Controller inputs and outputs at the controller rate.
    status : str
        One of :data:`STATUSES`.
    controller : str
        Name of the controller class.
    sideslip_source : str
        Name of the sideslip source (``"none"``, ``"oracle"``, ``"observer"``, …).
    wall_seconds : float
        Wall-clock duration of the run [s].
    """

    trace: PlantTrace
    control: ControlTrace
    status: str
    controller: str
    sideslip_source: str
    wall_seconds: float

    @property
    def completed(self) -> bool:
        """Whether the implement reached the end of the path."""
        return self.status == "completed"

    def drive_log(self, path: Path) -> DriveLog:
        """The run as a drive log: one row per control tick, what the robot measured.

        The pose is the one the controller observed (with the scenario's sensor noise), given
        back from its Frenet coordinates (s_R, y, ψ̃) on ``path``; the speed, the command, the
        measured steering angle (δ + offset) and the yaw rate are those of the tick. Ticks
        without a finite observation (a tracker without a fix) are left out.

        Parameters
        ----------
        path : Path
            The run's reference path.

        Returns
        -------
        DriveLog
            The log (:mod:`hitchtrack.io.drive_log`).
        """
        control = self.control
        geometry = path.geometry
        columns: dict[str, list[float]] = {name: [] for name in (
            "time", "x", "y", "heading", "speed", "steering_command", "steering", "yaw_rate")}
        for k in range(control.time.shape[0]):
            s, lateral, error = (float(control.rear_s[k]), float(control.lateral_error[k]),
                                 float(control.heading_error[k]))
            if not (np.isfinite(s) and np.isfinite(lateral) and np.isfinite(error)):
                continue
            x, y, heading = frenet_pose(geometry.pieces, geometry.poses, geometry.length,
                                        geometry.nodes, geometry.weights, s, lateral, error)
            for name, value in (("time", control.time[k]), ("x", x), ("y", y),
                                ("heading", heading), ("speed", control.speed[k]),
                                ("steering_command", control.steering_command[k]),
                                ("steering", control.steering[k]),
                                ("yaw_rate", control.yaw_rate[k])):
                columns[name].append(float(value))
        return DriveLog(**{name: np.asarray(values) for name, values in columns.items()},
                        source=f"simulated run of {self.controller}")

    def to_arrays(self) -> dict[str, np.ndarray]:
        """All traces as a flat ``{"trace.<field>" | "control.<field>": array}`` mapping."""
        arrays: dict[str, np.ndarray] = {}
        for prefix, part in (("trace", self.trace), ("control", self.control)):
            for item in fields(part):
                arrays[f"{prefix}.{item.name}"] = getattr(part, item.name)
        return arrays
