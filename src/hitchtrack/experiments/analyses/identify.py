"""Identify the robot from a drive log: the steering actuator, the sensor offset, the wheelbase.

Two fits, both by :func:`scipy.optimize.least_squares`:

1. **Actuator.** The measured steering angle δ_m against the commands, through the actuator of
   :mod:`hitchtrack.models.actuator` (lag τ, dead time T_d, dead zone b, rate limit r), which
   closes its loop on δ_m: so δ_m follows the command whatever the sensor offset, and the
   offset is not seen here. The dead time is searched on a grid (the cost is not convex in
   it), then every parameter is refined together. The rate limit is fitted too; when the
   fitted limit is never reached by the fitted response, the log says nothing about it and
   it is reported as not excited (no limit in the robot file).
2. **Yaw.** The gyro yaw rate against the speed and the measured angle:
   ``tan(δ_m − offset) = L·ω/v + K·v·ω`` (a kinematic bicycle with the understeer gradient K
   [rad s²/m]). With one speed, K·v² cannot be told from L: the fit then gives the *effective*
   wheelbase L + K v² at that speed and says so; with speeds that differ enough, both.

Uncertainties are one standard deviation from the Jacobian at the optimum
(σ² (JᵀJ)⁻¹ with σ² the residual variance). ``docs/robots.md`` gives the models, and how to
drive to excite each parameter.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from hitchtrack.io.drive_log import DriveLog
from hitchtrack.models.actuator import actuator_response
from hitchtrack.params import MAX_DEAD_TIME, SteeringActuatorParams
from hitchtrack.robots import NOMINAL_ROBOT, Robot

__all__ = [
    "DEAD_TIME_GRID_STEP",
    "MIN_SPEED",
    "Identification",
    "identify",
    "identify_actuator",
    "identify_yaw",
]

#: Spacing of the dead-time search grid before refinement [s].
DEAD_TIME_GRID_STEP = 0.02
#: Ticks slower than this are left out of the yaw fit [m/s].
MIN_SPEED = 0.2
#: Smallest ratio of the fastest to the slowest speed (10th / 90th percentiles) for which the
#: yaw fit separates the wheelbase from the understeer.
SPEED_SPREAD = 1.3
#: Steering-command change below which the log does not excite the lag [rad].
MIN_COMMAND_SPAN = 0.02


@dataclass(frozen=True)
class Identification:
    """What :func:`identify` found.

    Attributes
    ----------
    robot : Robot
        The identified robot (parameters the log does not excite keep the base robot's).
    uncertainty : dict of str to float
        One standard deviation of each identified robot-file key (same units).
    excitation : dict of str to str
        For each parameter the log does not (or barely) excite, why, and how to drive to get
        it.
    notes : dict of str to Any
        What the fits saw: residual RMS of each fit [rad], [rad/s], the speeds, the sample
        counts, whether the wheelbase is effective.
    predicted_steering : ndarray
        The fitted actuator's measured angle at each tick [rad].
    predicted_yaw_rate : ndarray
        The fitted yaw model's yaw rate at each tick [rad/s] (NaN where not fitted).
    """

    robot: Robot
    uncertainty: dict[str, float]
    excitation: dict[str, str]
    notes: dict[str, Any]
    predicted_steering: np.ndarray
    predicted_yaw_rate: np.ndarray

    def format(self) -> str:
        """A table of the identified parameters, their uncertainty and what was not excited."""
        from hitchtrack.robots import robot_to_mapping

        units = {"steering_time_constant": "s", "steering_dead_time": "s",
                 "steering_deadband": "rad", "steering_offset": "rad",
                 "steering_max_rate": "rad/s", "wheelbase": "m"}
        values = robot_to_mapping(self.robot)
        lines = [f"{'parameter':<24} {'value':>10} {'± 1 sd':>10}  unit"]
        for name, unit in units.items():
            value = values[name]
            shown = "none" if value is None else f"{value:.5g}"
            std = self.uncertainty.get(name)
            spread = "-" if std is None else f"{std:.2g}"
            note = "  (not excited)" if name in self.excitation else ""
            lines.append(f"{name:<24} {shown:>10} {spread:>10}  {unit}{note}")
        if self.notes.get("wheelbase_effective"):
            lines.append(f"wheelbase is effective at {self.notes['wheelbase_speed']:.2f} m/s "
                         "(wheelbase plus understeer)")
        elif "understeer" in self.notes:
            lines.append(f"understeer gradient {self.notes['understeer']:.4g} rad s²/m")
        lines.append(f"residual RMS: steering {self.notes['steering_residual_rms']:.2g} rad"
                     + (f", yaw rate {self.notes['yaw_rate_residual_rms']:.2g} rad/s"
                        if "yaw_rate_residual_rms" in self.notes else ""))
        for name, why in self.excitation.items():
            lines.append(f"not excited: {name}: {why}")
        return "\n".join(lines)

    def robot_file(self) -> dict[str, Any]:
        """The robot file's content.

        The robot's keys, then ``uncertainty`` and ``identification`` (what was not
        excited, and the fits' notes).
        """
        from hitchtrack.robots import robot_to_mapping

        return {**robot_to_mapping(self.robot), "uncertainty": dict(self.uncertainty),
                "identification": {"not_excited": dict(self.excitation),
                                   **{key: _plain(value) for key, value in self.notes.items()}}}


def _plain(value: Any) -> Any:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _std(result: Any, count: int) -> np.ndarray:
    """One standard deviation of each parameter of a least-squares result."""
    jac = np.asarray(result.jac, dtype=float)
    dof = max(count - jac.shape[1], 1)
    variance = 2.0 * float(result.cost) / dof
    try:
        covariance = np.linalg.pinv(jac.T @ jac) * variance
    except np.linalg.LinAlgError:  # pragma: no cover - pinv converges for finite input
        return np.full(jac.shape[1], math.inf)
    return np.sqrt(np.maximum(np.diag(covariance), 0.0))


def identify_actuator(log: DriveLog, *, base: SteeringActuatorParams | None = None
                      ) -> tuple[SteeringActuatorParams, dict[str, float], dict[str, str],
                                 dict[str, Any], np.ndarray]:
    """Fit the steering actuator to the log's commands and measured angles.

    Parameters
    ----------
    log : DriveLog
        The drive (``time``, ``steering_command``, ``steering`` are used).
    base : SteeringActuatorParams, optional
        Saturation and sensor offset to keep (the nominal actuator by default).

    Returns
    -------
    actuator, uncertainty, excitation, notes, predicted
        The fitted actuator; one standard deviation per robot-file key; parameters not
        excited, with how to excite them; residual RMS [rad] and counts; the fitted measured
        angle at each tick [rad].
    """
    base = base or NOMINAL_ROBOT.actuator
    t = log.time
    u = log.steering_command
    m = log.steering
    initial = float(m[0])
    excitation: dict[str, str] = {}

    def response(tau: float, dead: float, band: float, rate: float) -> np.ndarray:
        params = dataclasses.replace(base, time_constant=tau, dead_time=dead, deadband=band,
                                     max_rate=rate if math.isfinite(rate) else None,
                                     sensor_offset=0.0)
        return actuator_response(t, u, params, initial=initial)

    span = float(np.ptp(u))
    if span < MIN_COMMAND_SPAN:
        excitation["steering_time_constant"] = (
            f"the steering command spans only {span:.4f} rad: drive curves or command steering "
            f"steps of at least {10 * MIN_COMMAND_SPAN:.1f} rad")

    # Dead time on a grid, the other parameters fitted at each point (no rate limit).
    def fit_lag(dead: float) -> Any:
        return least_squares(
            lambda p: response(p[0], dead, p[1], math.inf) - m, x0=[1.0, 0.001],
            bounds=([0.05, 0.0], [10.0, 0.1]), x_scale=[1.0, 0.01], xtol=1e-10, ftol=1e-12)

    grid = np.arange(0.0, MAX_DEAD_TIME + 1e-9, DEAD_TIME_GRID_STEP)
    trials = [fit_lag(float(dead)) for dead in grid]
    best = int(np.argmin([trial.cost for trial in trials]))
    start = [trials[best].x[0], float(grid[best]), trials[best].x[1]]

    # Everything together, without a rate limit and with one.
    free = least_squares(
        lambda p: response(p[0], p[1], p[2], math.inf) - m, x0=start,
        bounds=([0.05, 0.0, 0.0], [10.0, MAX_DEAD_TIME, 0.1]),
        x_scale=[1.0, 0.05, 0.01], xtol=1e-12, ftol=1e-14)
    fitted_free = response(free.x[0], free.x[1], free.x[2], math.inf)
    peak_rate = float(np.max(np.abs(np.diff(fitted_free) / np.diff(t))))
    limited = least_squares(
        lambda p: response(p[0], p[1], p[2], p[3]) - m,
        x0=[*free.x, min(max(0.8 * peak_rate, 2e-3), 9.0)],
        bounds=([0.05, 0.0, 0.0, 1e-3], [10.0, MAX_DEAD_TIME, 0.1, 10.0]),
        x_scale=[1.0, 0.05, 0.01, 0.1], xtol=1e-12, ftol=1e-14)
    # The limit is real when it improves the fit clearly and binds in the fitted response.
    fitted_limited = response(*limited.x)
    binds = float(np.max(np.abs(np.diff(fitted_limited) / np.diff(t)))) >= 0.99 * limited.x[3]
    improves = limited.cost < 0.8 * free.cost
    if binds and improves:
        result, rate = limited, float(limited.x[3])
        names: tuple[str, ...] = ("steering_time_constant", "steering_dead_time",
                                  "steering_deadband", "steering_max_rate")
        predicted = fitted_limited
    else:
        result, rate = free, math.inf
        names = ("steering_time_constant", "steering_dead_time", "steering_deadband")
        predicted = fitted_free
        excitation["steering_max_rate"] = (
            f"the steering rate never reached a limit (largest fitted rate {peak_rate:.3f} "
            "rad/s): command a steering step larger than the limit times the lag (e.g. "
            "0.4 rad) to see it; the robot file gets no rate limit")
    std = _std(result, len(t))
    uncertainty = {name: float(value) for name, value in zip(names, std)}
    band = float(result.x[2])
    if band < 2.0 * uncertainty["steering_deadband"]:
        excitation["steering_deadband"] = (
            f"the dead zone is within its uncertainty ({band:.5f} ± "
            f"{uncertainty['steering_deadband']:.5f} rad): small, slow steering corrections "
            "in both directions (a straight row with a gentle weave) show it")
    actuator = dataclasses.replace(base, time_constant=float(result.x[0]),
                                   dead_time=float(result.x[1]), deadband=band,
                                   max_rate=None if math.isinf(rate) else rate)
    residual = predicted - m
    notes = {"steering_residual_rms": float(np.sqrt(np.mean(residual ** 2))),
             "ticks": len(t), "rate_limited": not math.isinf(rate)}
    return actuator, uncertainty, excitation, notes, predicted


def identify_yaw(log: DriveLog) -> tuple[dict[str, float], dict[str, float], dict[str, str],
                                          dict[str, Any], np.ndarray]:
    """Fit the wheelbase, the understeer and the steering sensor offset to the yaw rate.

    Returns
    -------
    values, uncertainty, excitation, notes, predicted
        ``wheelbase`` [m] and ``steering_offset`` [rad] (and the ``understeer`` gradient
        [rad s²/m] in ``notes`` when the speeds differ enough); one standard deviation of
        each; what is not excited; notes; the fitted yaw rate at each tick [rad/s] (NaN where
        not used).

    Raises
    ------
    ValueError
        When the log has no gyro yaw rate or too few ticks above :data:`MIN_SPEED`.
    """
    used = np.isfinite(log.yaw_rate) & (log.speed > MIN_SPEED)
    if int(used.sum()) < 10:
        raise ValueError(f"{log.source}: the wheelbase and the steering offset need the gyro "
                         f"yaw rate at speeds above {MIN_SPEED} m/s; the log has "
                         f"{int(used.sum())} such ticks")
    v = log.speed[used]
    w = log.yaw_rate[used]
    m = log.steering[used]
    low, high = np.percentile(v, [10.0, 90.0])
    separate = high >= SPEED_SPREAD * low
    excitation: dict[str, str] = {}

    def residual(p: np.ndarray) -> np.ndarray:
        wheelbase, offset = p[0], p[1]
        understeer = p[2] if separate else 0.0
        # Yaw rate from the model: tan(δ) = ω (L/v + K v).
        return np.tan(m - offset) / (wheelbase / v + understeer * v) - w

    x0 = [NOMINAL_ROBOT.wheelbase, 0.0] + ([0.0] if separate else [])
    lower = [0.2, -0.1] + ([-1.0] if separate else [])
    upper = [20.0, 0.1] + ([1.0] if separate else [])
    result = least_squares(residual, x0=x0, bounds=(lower, upper),
                           x_scale=[1.0, 0.01] + ([0.01] if separate else []),
                           xtol=1e-12, ftol=1e-14)
    std = _std(result, len(v))
    values = {"wheelbase": float(result.x[0]), "steering_offset": float(result.x[1])}
    uncertainty = {"wheelbase": float(std[0]), "steering_offset": float(std[1])}
    notes: dict[str, Any] = {"yaw_ticks": int(used.sum()), "speed_min": float(low),
                             "speed_max": float(high), "wheelbase_effective": not separate}
    if separate:
        notes["understeer"] = float(result.x[2])
        notes["understeer_std"] = float(std[2])
    else:
        speed = float(np.median(v))
        notes["wheelbase_speed"] = speed
        excitation["wheelbase"] = (
            f"one speed only ({low:.2f}-{high:.2f} m/s): the value is the effective wheelbase "
            f"at {speed:.2f} m/s (wheelbase plus understeer); drive the same curves at two "
            f"speeds at least {SPEED_SPREAD:.1f}x apart (e.g. 0.7 and 1.5 m/s) to separate "
            "them")
    predicted = np.full(len(log), math.nan)
    predicted[used] = residual(result.x) + w
    notes["yaw_rate_residual_rms"] = float(np.sqrt(np.mean((predicted[used] - w) ** 2)))
    return values, uncertainty, excitation, notes, predicted


def identify(log: DriveLog, *, base: Robot = NOMINAL_ROBOT) -> Identification:
    """Identify the robot's steering actuator, sensor offset and wheelbase from a drive log.

    Parameters
    ----------
    log : DriveLog
        A drive with steering commands, measured steering angles, speeds and (for the
        wheelbase and the offset) gyro yaw rates.
    base : Robot
        Where the parameters the log does not give come from (mass, inertia, tyres, and any
        parameter not excited).

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        When the log has too few ticks to fit.
    """
    if len(log) < 20:
        raise ValueError(f"{log.source}: identification needs at least 20 ticks, found "
                         f"{len(log)}")
    actuator, uncertainty, excitation, notes, steering = identify_actuator(
        log, base=base.actuator)
    values: dict[str, float] = {"steering_time_constant": actuator.time_constant,
                                "steering_dead_time": actuator.dead_time,
                                "steering_deadband": actuator.deadband}
    robot = dataclasses.replace(base, steering_max_rate=actuator.max_rate, **values)
    yaw_rate = np.full(len(log), math.nan)
    if log.has_gyro or np.isfinite(log.yaw_rate).any():
        yaw_values, yaw_uncertainty, yaw_excitation, yaw_notes, yaw_rate = identify_yaw(log)
        robot = dataclasses.replace(robot, **yaw_values)
        uncertainty.update(yaw_uncertainty)
        excitation.update(yaw_excitation)
        notes.update(yaw_notes)
    else:
        for name in ("wheelbase", "steering_offset"):
            excitation[name] = ("the log has no gyro yaw rate: log the IMU's yaw rate to "
                                "identify it")
    return Identification(robot=robot, uncertainty=uncertainty, excitation=excitation,
                          notes=notes, predicted_steering=steering,
                          predicted_yaw_rate=yaw_rate)
