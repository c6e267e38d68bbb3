"""Figure of an identification: measured against predicted steering angle and yaw rate."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from hitchtrack.experiments.analyses.identify import Identification
from hitchtrack.io.drive_log import DriveLog
from hitchtrack.plots.compare import FigureHandle

__all__ = ["plot_identification"]

MEASURED_COLOUR = "#7f7f7f"
PREDICTED_COLOUR = "#d62728"
COMMAND_COLOUR = "#1f77b4"


def plot_identification(log: DriveLog, found: Identification, *,
                        title: str | None = None) -> FigureHandle:
    """Plot the log against the identified robot.

    Top: the steering command, the measured angle and the identified actuator's prediction
    [°]; middle: the gyro yaw rate and the identified yaw model's [°/s]; bottom: both
    residuals.

    Parameters
    ----------
    log : DriveLog
        The drive that was identified.
    found : Identification
        Result of :func:`hitchtrack.experiments.analyses.identify.identify` on ``log``.
    title : str, optional
        Figure title (the log's name by default).

    Returns
    -------
    FigureHandle
        Axes ``"steering"``, ``"yaw_rate"``, ``"residual"``.
    """
    figure = Figure(figsize=(11.0, 8.5), layout="constrained")
    steering, yaw, residual = figure.subplots(3, 1, sharex=True)
    t = log.time
    degrees = 180.0 / math.pi
    steering.plot(t, degrees * log.steering_command, color=COMMAND_COLOUR, lw=0.8,
                  label="command")
    steering.plot(t, degrees * log.steering, color=MEASURED_COLOUR, lw=1.6, label="measured")
    steering.plot(t, degrees * found.predicted_steering, color=PREDICTED_COLOUR, lw=0.9,
                  ls="--", label="identified actuator")
    steering.set_ylabel("steering [°]")
    steering.legend(loc="upper right", fontsize=8)
    robot = found.robot
    rate = "none" if robot.steering_max_rate is None else f"{robot.steering_max_rate:.3f} rad/s"
    steering.set_title(
        f"τ = {robot.steering_time_constant:.3f} s, dead time {robot.steering_dead_time:.3f} s, "
        f"dead zone {degrees * robot.steering_deadband:.3f}°, rate limit {rate}", fontsize=9)
    has_yaw = bool(np.isfinite(found.predicted_yaw_rate).any())
    if has_yaw:
        yaw.plot(t, degrees * log.yaw_rate, color=MEASURED_COLOUR, lw=1.6, label="gyro")
        yaw.plot(t, degrees * found.predicted_yaw_rate, color=PREDICTED_COLOUR, lw=0.9, ls="--",
                 label="identified model")
        yaw.legend(loc="upper right", fontsize=8)
        kind = "effective " if found.notes.get("wheelbase_effective") else ""
        yaw.set_title(f"{kind}wheelbase {robot.wheelbase:.4f} m, steering offset "
                      f"{degrees * robot.steering_offset:.3f}°", fontsize=9)
    else:
        yaw.text(0.5, 0.5, "no gyro yaw rate in the log", ha="center", va="center",
                 transform=yaw.transAxes)
    yaw.set_ylabel("yaw rate [°/s]")
    residual.plot(t, degrees * (found.predicted_steering - log.steering), color=PREDICTED_COLOUR,
                  lw=0.8, label="steering [°]")
    if has_yaw:
        residual.plot(t, degrees * (found.predicted_yaw_rate - log.yaw_rate),
                      color=COMMAND_COLOUR, lw=0.8, label="yaw rate [°/s]")
    residual.axhline(0.0, color="black", lw=0.5)
    residual.set_ylabel("predicted − measured")
    residual.set_xlabel("time [s]")
    residual.legend(loc="upper right", fontsize=8)
    figure.suptitle(title or f"Identification of {log.source}")
    return FigureHandle(figure, {"steering": steering, "yaw_rate": yaw, "residual": residual})
