"""The tracker's safety supervisor: what it checks, what it says, what it does to the steering.

Every :meth:`hitchtrack.runtime.Tracker.step` ends with a status (:data:`TRACKER_STATUSES`:
``"ok"``, ``"degraded"`` or ``"stop"``) and the reasons behind it (:data:`REASONS`, most severe
first). The supervisor never raises and never lets a NaN out:

* a measurement that is not finite or out of its range is replaced (the pose by dead
  reckoning, the speed by its last good value, the steering angle by a model of the actuator)
  and the command is ``"degraded"``;
* a GNSS fix that is lost, stale or of poor quality (:class:`GnssFix`), or that jumps farther
  than :attr:`SupervisorParams.max_jump` from where the robot should be, is not used: the pose
  is dead-reckoned for up to :attr:`SupervisorParams.dead_reckoning_time`, then the tracker
  asks for a stop;
* the implement error above :attr:`SupervisorParams.max_implement_error` for longer than
  :attr:`SupervisorParams.implement_error_time`, hypothesis H5 broken under the robot, the
  robot farther than :attr:`SupervisorParams.max_path_distance` from the path, the implement
  more than :attr:`SupervisorParams.max_before_start` before its start or at its end, or the
  robot reversing (the laws assume forward motion) ask for a stop;
* in ``"stop"`` the steering ramps to 0 at :attr:`SupervisorParams.steering_rate`; when the
  law cannot run (no pose yet, the law failed) it is held; back to the law's command, it ramps
  again (bumpless transfer), and the status returns to ``"ok"`` once the measurements are good.

The thresholds and their defaults are listed in ``docs/runtime.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hitchtrack._validation import require_range

__all__ = [
    "DEGRADED_REASONS",
    "FIX_QUALITIES",
    "NMEA_FIX_QUALITIES",
    "REASONS",
    "STOP_REASONS",
    "TRACKER_STATUSES",
    "GnssFix",
    "Supervisor",
    "SupervisorParams",
]

#: What a :class:`~hitchtrack.runtime.TrackerCommand` can say, from good to bad: ``"ok"`` (the
#: law steers on good measurements), ``"degraded"`` (the robot is steered, but on a substitute
#: measurement, or with a warning), ``"stop"`` (the tracker asks the robot to stop).
TRACKER_STATUSES = ("ok", "degraded", "stop")

#: Reasons that make a command ``"stop"``, most severe first.
#:
#: * ``"internal-error"``: an unexpected exception inside the tracker (a bug: please report);
#: * ``"no-pose"``: no usable pose has been received yet;
#: * ``"localisation-lost"``: no usable pose for longer than the dead-reckoning time;
#: * ``"off-path"``: the robot is farther than the limit from the path (from its nearest point
#:   between the start and the end; the command then reports that point and that distance);
#: * ``"before-start"``: the implement is farther than the limit before the path's start
#:   (behind the start line, on the first tangent's extension);
#: * ``"reversing"``: the measured speed is backwards (the laws assume forward motion);
#: * ``"h5"``: hypothesis H5 is broken under the robot (the implement is farther from O than
#:   the radius of curvature): the law is undefined;
#: * ``"implement-error"``: |implement error| above the limit for longer than the allowed time;
#: * ``"end-of-path"``: the implement reached the end of the path.
STOP_REASONS = ("internal-error", "no-pose", "localisation-lost", "off-path", "before-start",
                "reversing", "h5", "implement-error", "end-of-path")

#: Reasons that make a command ``"degraded"`` (unless a stop reason is present too).
#:
#: * ``"pose-invalid"``: x, y or heading not finite or out of range (pose dead-reckoned);
#: * ``"gnss-lost"``: the fix says there is no position (``quality="none"``);
#: * ``"gnss-poor"``: fix quality below the minimum, or accuracy worse than the limit;
#: * ``"gnss-stale"``: fix older than the maximum age (or its time is unknown);
#: * ``"position-jump"``: the fix is farther than the jump threshold from the predicted pose
#:   (outlier rejected);
#: * ``"relocalised"``: a jump confirmed by consecutive fixes was accepted and the robot
#:   re-localised on the whole path;
#: * ``"speed-invalid"``, ``"steering-invalid"``, ``"yaw-rate-invalid"``: that measurement is
#:   not finite or out of range (the last good speed, the actuator model, no gyro are used);
#: * ``"steering-stuck"``: the steering angle has not moved for a while although the command
#:   differs from it (the actuator model is used instead);
#: * ``"time-invalid"``: the time is not finite or did not increase;
#: * ``"time-gap"``: longer than the maximum gap since the previous tick (observer restarted);
#: * ``"h5-ahead"``: hypothesis H5 breaks within the look-ahead distance;
#: * ``"implement-error"`` is a stop reason once it has lasted; before, the command is
#:   degraded with ``"implement-error-high"``;
#: * ``"law-singular"``, ``"law-non-finite"``: the law's own status (``Command.status``);
#: * ``"law-error"``: the controller raised (its last command is held).
DEGRADED_REASONS = ("pose-invalid", "gnss-lost", "gnss-poor", "gnss-stale", "position-jump",
                    "relocalised", "speed-invalid", "steering-invalid", "steering-stuck",
                    "yaw-rate-invalid", "time-invalid", "time-gap", "h5-ahead",
                    "implement-error-high", "law-singular", "law-non-finite", "law-error")

#: Every reason, most severe first (the order of :attr:`TrackerCommand.reasons`).
REASONS = STOP_REASONS + DEGRADED_REASONS
_STOP = frozenset(STOP_REASONS)
_RANK = {name: index for index, name in enumerate(REASONS)}

#: GNSS fix qualities, worst to best.
FIX_QUALITIES = ("none", "single", "dgps", "rtk-float", "rtk-fixed")
_QUALITY_RANK = {name: index for index, name in enumerate(FIX_QUALITIES)}

#: NMEA GGA fix-quality indicator → :data:`FIX_QUALITIES` name (3 = PPS counts as single;
#: 6 = the receiver's own dead reckoning, 7 = manual and 8 = simulation count as no fix).
NMEA_FIX_QUALITIES = {0: "none", 1: "single", 2: "dgps", 3: "single", 4: "rtk-fixed",
                      5: "rtk-float", 6: "none", 7: "none", 8: "none"}

#: Slack on the timer comparisons, so that summed tick periods (0.1 + 0.1 + …) do not move a
#: threshold by one tick [s].
TIME_SLACK = 1e-9


@dataclass(frozen=True, slots=True)
class GnssFix:
    """What the GNSS receiver says about the position given to the tracker.

    Parameters
    ----------
    time : float
        When the position was measured, on the tracker's clock (the ``t`` of
        :meth:`~hitchtrack.runtime.Tracker.step`) [s]. A NaN means unknown: the fix counts
        as stale.
    quality : str
        One of :data:`FIX_QUALITIES` (``"rtk-fixed"`` by default).
    accuracy : float or None
        Horizontal standard deviation reported by the receiver [m], if any.

    Examples
    --------
    >>> GnssFix.from_nmea(time=12.3, indicator=4)
    GnssFix(time=12.3, quality='rtk-fixed', accuracy=None)
    """

    time: float
    quality: str = "rtk-fixed"
    accuracy: float | None = None

    def __post_init__(self) -> None:
        if self.quality not in _QUALITY_RANK:
            raise ValueError(f"GnssFix.quality must be one of {FIX_QUALITIES}, "
                             f"got {self.quality!r}")
        if isinstance(self.time, bool) or not isinstance(self.time, (int, float)):
            raise TypeError(f"GnssFix.time must be a number [s], got {self.time!r}")

    @classmethod
    def from_nmea(cls, *, time: float, indicator: int, accuracy: float | None = None
                  ) -> GnssFix:
        """The fix of an NMEA GGA sentence's quality indicator (0–8); never raises.

        Parameters
        ----------
        time : float
            When the position was measured, on the tracker's clock [s]; NaN if unknown.
        indicator : int
            GGA fix-quality field (:data:`NMEA_FIX_QUALITIES`); another value means no fix.
        accuracy : float or None
            Horizontal standard deviation [m], if the receiver gives one.
        """
        try:
            number = float(time)
        except (TypeError, ValueError):
            number = math.nan
        return cls(number, NMEA_FIX_QUALITIES.get(indicator, "none"),
                   accuracy if isinstance(accuracy, (int, float)) else None)


@dataclass(frozen=True)
class SupervisorParams:
    """Thresholds of the tracker's supervisor (defaults in ``docs/runtime.md``).

    Parameters
    ----------
    max_fix_age : float
        A fix older than this at the tick is ``"gnss-stale"`` [s], > 0. Default 0.5 s (a
        200 ms latency passes, and is compensated, see ``compensate_latency``).
    min_fix_quality : str
        Worst :data:`FIX_QUALITIES` entry still used. Default ``"rtk-float"``.
    max_fix_accuracy : float
        A fix whose reported accuracy is worse than this is ``"gnss-poor"`` [m], > 0.
        Default 0.1 m.
    max_jump : float
        A position farther than this from the dead-reckoned one is an outlier
        (``"position-jump"``) [m], > 0. Default 0.5 m.
    jump_confirmations : int
        This many consecutive jumped fixes that agree with each other are accepted as the new
        position (``"relocalised"``), ≥ 1. Default 3.
    dead_reckoning_drift : float
        The jump threshold grows by this fraction of the distance dead-reckoned since the last
        accepted fix, ≥ 0 (dimensionless). Default 0.1.
    dead_reckoning_time : float
        Longest time the pose is dead-reckoned without a usable fix before the tracker asks
        for a stop (``"localisation-lost"``) [s], ≥ 0. Default 3 s.
    max_speed : float
        Largest |speed| accepted as a measurement [m/s], > 0. Default 10 m/s.
    max_yaw_rate : float
        Largest |yaw rate| accepted as a measurement [rad/s], > 0. Default 3 rad/s.
    steering_tolerance : float
        A measured steering angle beyond the vehicle's ``max_steering`` by more than this is
        ``"steering-invalid"`` [rad], ≥ 0. Default 0.05 rad.
    steering_time_constant : float
        Time constant of the first-order actuator model that replaces an invalid or stuck
        steering measurement [s], > 0. Default 1 s (the simulator's actuator).
    stuck_time : float
        The steering measurement is ``"steering-stuck"`` when it has not changed by more than
        ``stuck_tolerance`` for this long while the command differed from it by more than
        ``stuck_disagreement`` [s], > 0. Default 1 s.
    stuck_tolerance : float
        Largest change of a stuck measurement per tick [rad], ≥ 0. Default 1e-6 rad.
    stuck_disagreement : float
        See ``stuck_time`` [rad], > 0. Default 0.05 rad.
    max_implement_error : float
        Limit of |implement error| [m], > 0. Default 0.75 m (above the paper's transition
        peaks, 0.12–0.66 m, and the 0.58 m of the field path's bypass in the ``faults``
        study's fault-free run).
    implement_error_time : float
        Above the limit for this long, the tracker asks for a stop [s], ≥ 0. Default 3 s.
    steering_rate : float
        Rate of the steering ramps (to 0 in ``"stop"``, back to the law's command after a
        hold) [rad/s], > 0. Default 0.25 rad/s (about the Alpo robot's actuator limit).
    h5_lookahead : float
        ``"h5-ahead"`` when H5 breaks within this distance ahead of the robot [m], ≥ 0.
        Default 5 m.
    max_time_gap : float
        A longer time between two ticks restarts the sideslip observer and skips the jump
        test (``"time-gap"``) [s], > 0. Default 1 s.
    nominal_period : float
        Tick period assumed when the measured one is unusable (first tick, time not
        increasing) [s], > 0. Default 0.1 s.
    max_path_distance : float
        The robot (O) farther than this from the path's nearest point between its start and
        its end is ``"off-path"`` [m], > 0. Default 10 m (the ``implement-error`` stop comes
        3 s after 0.75 m anyway; this one is immediate, and says why).
    max_before_start : float
        The implement's abscissa below −``max_before_start`` (behind the start line, on the
        first tangent's extension) is ``"before-start"`` [m], ≥ 0. Default 5 m (a robot set
        down a few metres before the start is steered onto it).
    max_reverse_speed : float
        A measured speed below −``max_reverse_speed`` is ``"reversing"`` [m/s], ≥ 0. Default
        0.1 m/s (speed noise at a standstill passes).
    compensate_latency : bool
        Move a fix measured at ``fix.time`` < t forward to t along the robot's motion
        (dead reckoning over the fix's age). Default True.
    gnss_timeout : float
        Watchdog of a loop on the wire (:func:`hitchtrack.wire.drive`): no GNSS epoch for
        this long (wall clock) and it commands a stop with zero steering [s], > 0.
        Default 0.5 s (five missed fixes at 10 Hz).
    steering_timeout : float
        The same for the steering board's feedback: no measured wheel angle for this long
        and the loop commands a stop with zero steering [s], > 0. Default 0.5 s.
    """

    max_fix_age: float = 0.5
    min_fix_quality: str = "rtk-float"
    max_fix_accuracy: float = 0.1
    max_jump: float = 0.5
    jump_confirmations: int = 3
    dead_reckoning_drift: float = 0.1
    dead_reckoning_time: float = 3.0
    max_speed: float = 10.0
    max_yaw_rate: float = 3.0
    steering_tolerance: float = 0.05
    steering_time_constant: float = 1.0
    stuck_time: float = 1.0
    stuck_tolerance: float = 1e-6
    stuck_disagreement: float = 0.05
    max_implement_error: float = 0.75
    implement_error_time: float = 3.0
    steering_rate: float = 0.25
    h5_lookahead: float = 5.0
    max_time_gap: float = 1.0
    nominal_period: float = 0.1
    compensate_latency: bool = True
    max_path_distance: float = 10.0
    max_before_start: float = 5.0
    max_reverse_speed: float = 0.1
    gnss_timeout: float = 0.5
    steering_timeout: float = 0.5

    def __post_init__(self) -> None:
        owner = type(self).__name__
        positive = {"max_fix_age": "s", "max_fix_accuracy": "m", "max_jump": "m",
                    "max_speed": "m/s", "max_yaw_rate": "rad/s",
                    "steering_time_constant": "s", "stuck_time": "s",
                    "stuck_disagreement": "rad", "max_implement_error": "m",
                    "steering_rate": "rad/s", "max_time_gap": "s", "nominal_period": "s",
                    "max_path_distance": "m", "gnss_timeout": "s", "steering_timeout": "s"}
        for name, unit in positive.items():
            require_range(owner, name, getattr(self, name), low=0.0, high=1e6,
                          low_inclusive=False, unit=unit)
        non_negative = {"dead_reckoning_drift": "", "dead_reckoning_time": "s",
                        "steering_tolerance": "rad", "stuck_tolerance": "rad",
                        "implement_error_time": "s", "h5_lookahead": "m",
                        "max_before_start": "m", "max_reverse_speed": "m/s"}
        for name, unit in non_negative.items():
            require_range(owner, name, getattr(self, name), low=0.0, high=1e6, unit=unit)
        if self.min_fix_quality not in _QUALITY_RANK or self.min_fix_quality == "none":
            raise ValueError(f"{owner}.min_fix_quality must be one of {FIX_QUALITIES[1:]}, "
                             f"got {self.min_fix_quality!r}")
        if isinstance(self.jump_confirmations, bool) or not isinstance(
                self.jump_confirmations, int):
            raise TypeError(f"{owner}.jump_confirmations must be an int, "
                            f"got {self.jump_confirmations!r}")
        require_range(owner, "jump_confirmations", self.jump_confirmations, low=1, high=1000)
        if not isinstance(self.compensate_latency, bool):
            raise TypeError(f"{owner}.compensate_latency must be a bool, "
                            f"got {self.compensate_latency!r}")


def status_of(reasons: list[str]) -> tuple[str, str, tuple[str, ...]]:
    """(status, most severe reason, all reasons by severity) of a tick's reasons.

    Parameters
    ----------
    reasons : list of str
        Entries of :data:`REASONS` (duplicates allowed).

    Returns
    -------
    tuple
        ``("ok", "", ())`` when there is none.

    Examples
    --------
    >>> status_of(["h5-ahead", "end-of-path"])
    ('stop', 'end-of-path', ('end-of-path', 'h5-ahead'))
    """
    if not reasons:
        return "ok", "", ()
    ordered = tuple(sorted(set(reasons), key=_RANK.__getitem__))
    return ("stop" if ordered[0] in _STOP else "degraded"), ordered[0], ordered


class Supervisor:
    """The timers and the steering shaping of the tracker's supervisor.

    The :class:`~hitchtrack.runtime.Tracker` owns one and calls it every tick; it is public so
    that its rules can be tested and reused on their own.

    Parameters
    ----------
    params : SupervisorParams
        Thresholds.
    max_steering : float
        Steering range of the robot, ±max_steering [rad].
    """

    def __init__(self, params: SupervisorParams, max_steering: float) -> None:
        if not isinstance(params, SupervisorParams):
            raise TypeError(f"params must be a SupervisorParams, got {params!r}")
        self.params = params
        self.max_steering = float(max_steering)
        self._min_quality = _QUALITY_RANK[params.min_fix_quality]
        self.reset()

    def reset(self) -> None:
        """Forget every timer and the last output."""
        #: Last steering command sent [rad].
        self.output = 0.0
        self._ramping = False
        self._error_time = 0.0
        self._stuck_time = 0.0
        self._last_measured_steering = math.nan
        self._steering_model = 0.0
        self._has_model = False

    # -- measurements ----------------------------------------------------------------------

    def fix_fault(self, fix: object, t: float) -> str | None:
        """The reason a GNSS fix cannot be used at time ``t`` [s], or ``None``.

        ``None`` for ``fix=None`` (no receiver status given: the pose is trusted).
        """
        if fix is None:
            return None
        if not isinstance(fix, GnssFix):
            return "gnss-lost"
        rank = _QUALITY_RANK.get(fix.quality, 0)
        if rank == 0:
            return "gnss-lost"
        accuracy = fix.accuracy
        if rank < self._min_quality or (accuracy is not None and not (
                accuracy <= self.params.max_fix_accuracy)):
            return "gnss-poor"
        if not (t - fix.time <= self.params.max_fix_age):  # NaN: stale
            return "gnss-stale"
        return None

    def steering_angle(self, measured: float, dt: float, reasons: list[str]) -> float:
        """The steering angle the tick uses [rad]: the measurement, or the actuator model.

        The model is a first-order lag of time constant
        :attr:`SupervisorParams.steering_time_constant` from the last measured angle towards
        the commands sent since. Appends ``"steering-invalid"`` or ``"steering-stuck"`` to
        ``reasons`` when it replaces the measurement.
        """
        params = self.params
        if self._has_model:
            self._steering_model += (self.output - self._steering_model) * (
                1.0 - math.exp(-dt / params.steering_time_constant))
        valid = (isinstance(measured, float) and math.isfinite(measured)
                 and abs(measured) <= self.max_steering + params.steering_tolerance)
        if not valid:
            reasons.append("steering-invalid")
            self._stuck_time = 0.0
            self._last_measured_steering = math.nan
            return self._steering_model
        if (abs(measured - self._last_measured_steering) <= params.stuck_tolerance
                and abs(self.output - measured) > params.stuck_disagreement):
            self._stuck_time += dt
        else:
            self._stuck_time = 0.0
        self._last_measured_steering = measured
        if self._stuck_time >= params.stuck_time - TIME_SLACK:
            reasons.append("steering-stuck")
            return self._steering_model
        self._steering_model = measured
        self._has_model = True
        return measured

    def speed_check(self, speed: float, reasons: list[str]) -> None:
        """Append ``"reversing"`` when the speed [m/s] is below −``max_reverse_speed``."""
        if speed < -self.params.max_reverse_speed:
            reasons.append("reversing")

    def path_check(self, rear_distance: float, implement_abscissa: float, length: float,
                   reasons: list[str]) -> bool:
        """Where the robot is along the path; append the matching reason.

        Parameters
        ----------
        rear_distance : float
            Distance of O from its nearest point on the path between start and end [m].
        implement_abscissa : float
            Abscissa of the implement's match on the extended path [m].
        length : float
            Length of the path [m].
        reasons : list of str
            This tick's reasons, appended to.

        Returns
        -------
        bool
            Whether the robot is ``"off-path"`` (the other two checks are then skipped: the
            extended path's abscissa says nothing so far from it).
        """
        params = self.params
        if not abs(rear_distance) <= params.max_path_distance:
            reasons.append("off-path")
            return True
        if implement_abscissa >= length:
            reasons.append("end-of-path")
        elif implement_abscissa < -params.max_before_start:
            reasons.append("before-start")
        return False

    def implement_error_check(self, error: float, dt: float, reasons: list[str]) -> None:
        """Time |``error``| [m] above the limit; append the matching reason."""
        if abs(error) > self.params.max_implement_error:
            self._error_time += dt
            lasted = self._error_time >= self.params.implement_error_time - TIME_SLACK
            reasons.append("implement-error" if lasted else "implement-error-high")
        else:
            self._error_time = 0.0

    # -- output ----------------------------------------------------------------------------

    def shape(self, law_steering: float | None, status: str, dt: float) -> float:
        """The steering to send [rad], given the law's command (``None``: it did not run).

        ``"stop"``: ramp to 0. No law command: hold the last output. Otherwise the law's
        command, reached by a ramp after a stop or a hold. Always finite and within
        ±max_steering.
        """
        previous = self.output
        if status == "stop":
            target = 0.0
            self._ramping = True
        elif law_steering is None or not math.isfinite(law_steering):
            target = previous
            self._ramping = True
        else:
            target = law_steering
        if self._ramping:
            step = self.params.steering_rate * dt
            if target > previous + step:
                output = previous + step
            elif target < previous - step:
                output = previous - step
            else:
                output = target
                if status != "stop" and law_steering is not None:
                    self._ramping = False
        else:
            output = target
        limit = self.max_steering
        output = -limit if output < -limit else (limit if output > limit else output)
        if not math.isfinite(output):  # pragma: no cover - every branch above is finite
            output = 0.0
        self.output = output
        return output
