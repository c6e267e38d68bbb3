"""The pose-in tracker: a GNSS pose in, a supervised steering command out, every tick.

:class:`Tracker` does what a robot integrator would otherwise write around
``controller.step``: it turns the measured pose of the rear-axle centre O into the controller's
Frenet observation (projection on the path, warm-started, with a global re-localisation when
the warm start fails or the robot jumps; curvature under O and at the controller's preview
distance), updates the sideslip observer with the measured time step, runs the law, reports
where the implement is, and lets the :class:`~hitchtrack.runtime.supervisor.Supervisor` decide
the status and shape the steering. It never raises inside :meth:`Tracker.step` and never
returns NaN.
"""

from __future__ import annotations

import bisect
import copy
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack.controllers import Controller
from hitchtrack.controllers.kernel import KernelController
from hitchtrack.controllers.side_shift import ShiftController
from hitchtrack.geodesy import LocalFrame
from hitchtrack.laws import H5Error, h5_holds
from hitchtrack.laws.offset import h5_ratio, heading_rate_ratio_kernel
from hitchtrack.models import body_point
from hitchtrack.observers import SideslipEstimator, SideslipObserver
from hitchtrack.params import ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.paths.path import MAX_COORDINATE
from hitchtrack.paths.projection import MATCH_WINDOW
from hitchtrack.runtime.localisation import Localisation, localise
from hitchtrack.runtime.supervisor import (
    TIME_SLACK,
    GnssFix,
    Supervisor,
    SupervisorParams,
    status_of,
)
from hitchtrack.types import Command, Observation

__all__ = ["H5_SAMPLE_SPACING", "IMPLEMENT_FIX_TIMEOUT", "MATCH_WINDOW", "MAX_HEADING",
           "MAX_LATITUDE", "MAX_LONGITUDE", "Tracker", "TrackerCommand"]

#: Largest |heading| accepted as a measurement [rad] (headings may come unwrapped).
MAX_HEADING = 1e4
#: Largest |latitude| and |longitude| accepted by :meth:`Tracker.from_geo` [deg]: beyond, the
#: fix is an invalid measurement (``"pose-invalid"``).
MAX_LATITUDE = 90.0
MAX_LONGITUDE = 180.0
#: Default age [s] beyond which the implement antenna's fix is stale: the shift controller then
#: places the implement from the robot's pose and the frame sensor instead.
IMPLEMENT_FIX_TIMEOUT = 0.3
#: Spacing of the samples where H5 is checked along the path at construction [m].
H5_SAMPLE_SPACING = 0.05
_ZERO_SLIP = (0.0, 0.0)
#: The ``law_info`` of a tick whose law did not run.
_NO_INFO: Mapping[str, float] = MappingProxyType({})


class TrackerCommand(NamedTuple):
    """The tracker's output for one tick.

    An immutable named tuple (cheap to build at every tick).

    Attributes
    ----------
    steering : float
        Front steering angle to send to the actuator [rad], within ±max_steering, never NaN.
    status : str
        ``"ok"``, ``"degraded"`` or ``"stop"`` (:data:`~hitchtrack.runtime.TRACKER_STATUSES`).
    reason : str
        The most severe of ``reasons``; ``""`` when the status is ``"ok"``.
    reasons : tuple of str
        Every reason of this tick, most severe first (:data:`~hitchtrack.runtime.REASONS`).
    stop_requested : bool
        Whether the robot should stop (status ``"stop"``).
    law_status : str
        The law's ``Command.status`` (``"ok"``, ``"saturated"``, ``"singular"``,
        ``"non-finite"``), or ``"not-run"`` when the law did not run this tick.
    localised : bool
        Whether the tracker knows where the robot is (from a fix or by dead reckoning). When
        False, the abscissae and errors below are the last known ones (0 before any).
    rear_abscissa : float
        s_R, abscissa of the rear-axle centre's matched point [m].
    lateral_error : float
        y, signed distance of O from the path [m], + left.
    heading_error : float
        ψ̃, heading minus path tangent at s_R [rad].
    implement_abscissa : float
        Abscissa of the implement point's matched point [m].
    implement_error : float
        Signed distance of the implement point from the path [m], + left (from the pose the
        tracker used: measured, or dead-reckoned). With the reason ``"off-path"`` the
        abscissae and the errors are those of the nearest points of the path between its
        start and its end, and the errors the true distances from them.
    sideslip_rear, sideslip_front : float
        The sideslip estimates given to the law [rad].
    law_info : mapping of str to float
        The law's ``Command.info`` of this tick (empty when it did not run), e.g. the preview
        controller's ``lag_estimate`` and ``dead_time_estimate`` [s].
    shift_command : float
        With a shift controller: the side-shift frame's command q_c [m], within ±stroke,
        never NaN (held while the tracker is not localised, stops or the controller fails);
        0 without one.
    """

    steering: float
    status: str
    reason: str
    reasons: tuple[str, ...]
    stop_requested: bool
    law_status: str
    localised: bool
    rear_abscissa: float
    lateral_error: float
    heading_error: float
    implement_abscissa: float
    implement_error: float
    sideslip_rear: float
    sideslip_front: float
    law_info: Mapping[str, float] = _NO_INFO
    shift_command: float = 0.0


def _number(value: object) -> float:
    """``value`` as a float, NaN when it is not a real number (never raises)."""
    if type(value) is float:
        return value  # type: ignore[return-value]
    if isinstance(value, bool):
        return math.nan
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return math.nan


class Tracker:
    """Steer the implement along ``path`` from measured poses: ``step(pose...) -> TrackerCommand``.

    The pose point is the **rear-axle centre O** (``docs/conventions.md``): ``step`` takes its
    world position and the robot heading, in the path's frame. A GNSS antenna mounted
    elsewhere is given by ``antenna`` (its position in the robot frame); the tracker then
    moves the measured position back to O.

    Parameters
    ----------
    path : Path
        The reference path of the implement.
    controller : Controller
        Any hitchtrack controller (``reset()``, ``step(Observation)``, ``preview_distance``).
    implement : ImplementPoint, optional
        The implement point; by default the controller's. If given, it must equal it.
    vehicle : VehicleParams, optional
        The robot; by default the controller's (its steering range bounds the output).
    sideslip : SideslipEstimator, optional
        Source of the sideslip estimates, updated every tick with the measured time step;
        by default a :class:`~hitchtrack.observers.SideslipObserver` of ``vehicle``. Pass
        :class:`~hitchtrack.observers.NoSideslip` to run without. (The simulator's
        :class:`~hitchtrack.observers.OracleSideslip` has nothing to read here: the tracker
        gives every estimator (0, 0) as the "true" sideslip.)
    supervisor : SupervisorParams, optional
        Thresholds of the supervisor (defaults in ``docs/runtime.md``).
    antenna : tuple of float
        Position of the GNSS antenna in the robot frame (forward, left) [m]; (0, 0) when the
        pose given to ``step`` is already that of O.
    frame : LocalFrame, optional
        Geodetic frame of the path for :meth:`from_geo`; by default ``path.frame``.
    match_window : float
        Half-width of the warm-started projection window [m], > 0.
    shift : ShiftController, optional
        A side-shift frame's controller
        (:class:`~hitchtrack.controllers.side_shift.ShiftController`), ticked after the
        robot's law with the pose the tracker holds and the frame sensor's reading (``step``'s
        ``shift``); its command is :attr:`TrackerCommand.shift_command`.
    implement_antenna : tuple of float
        Where a second GNSS antenna on the implement sits relative to the implement point
        (I_s, I_y0 + q), in the robot frame (forward, left) [m]: it rides the frame. (0, 0)
        when it is on the implement point. Its fixes are ``step``'s ``implement_position``.
    implement_timeout : float
        Age beyond which an implement antenna fix is stale [s], > 0 (``implement_time``).

    Examples
    --------
    >>> from hitchtrack.controllers import Predictive
    >>> from hitchtrack.params import mount
    >>> from hitchtrack.paths import Path, Straight
    >>> from hitchtrack.runtime import Tracker
    >>> tracker = Tracker(Path.from_segments([Straight(50.0)]), Predictive(implement=mount("RR")))
    >>> command = tracker.step(x=5.0, y=0.3, heading=0.0, speed=1.0, steering=0.0, t=0.0)
    >>> command.status, round(command.implement_error, 6), round(command.implement_abscissa, 6)
    ('ok', -0.2, 3.0)
    """

    def __init__(
        self,
        path: Path,
        controller: Controller,
        implement: ImplementPoint | None = None,
        vehicle: VehicleParams | None = None,
        *,
        sideslip: SideslipEstimator | None = None,
        supervisor: SupervisorParams | None = None,
        antenna: tuple[float, float] = (0.0, 0.0),
        frame: LocalFrame | None = None,
        match_window: float = MATCH_WINDOW,
        shift: ShiftController | None = None,
        implement_antenna: tuple[float, float] = (0.0, 0.0),
        implement_timeout: float = IMPLEMENT_FIX_TIMEOUT,
    ) -> None:
        if not isinstance(path, Path):
            raise TypeError(f"path must be a hitchtrack.paths.Path, got {path!r}")
        for member in ("step", "reset", "preview_distance", "implement", "vehicle"):
            if not hasattr(controller, member):
                raise TypeError(f"controller must follow the Controller contract: it has no "
                                f"{member!r}")
        if implement is None:
            implement = controller.implement
        if not isinstance(implement, ImplementPoint):
            raise TypeError(f"implement must be an ImplementPoint, got {implement!r}")
        if implement != controller.implement:
            raise ValueError(f"implement {implement} differs from the controller's "
                             f"{controller.implement}")
        if vehicle is None:
            vehicle = controller.vehicle
        if not isinstance(vehicle, VehicleParams):
            raise TypeError(f"vehicle must be a VehicleParams, got {vehicle!r}")
        if sideslip is None:
            sideslip = SideslipObserver(vehicle=vehicle)
        if not isinstance(sideslip, SideslipEstimator):
            raise TypeError(f"sideslip must be a SideslipEstimator, got {sideslip!r}")
        params = supervisor if supervisor is not None else SupervisorParams()
        if len(antenna) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                        for v in antenna):
            raise ValueError(f"antenna must be (forward, left) finite numbers [m], "
                             f"got {antenna!r}")
        if len(implement_antenna) != 2 or not all(
                isinstance(v, (int, float)) and math.isfinite(v) for v in implement_antenna):
            raise ValueError(f"implement_antenna must be (forward, left) finite numbers [m], "
                             f"got {implement_antenna!r}")
        if not (isinstance(implement_timeout, (int, float)) and 0.0 < implement_timeout < 1e6):
            raise ValueError(f"implement_timeout must be > 0 [s], got {implement_timeout!r}")
        if frame is not None and not isinstance(frame, LocalFrame):
            raise TypeError(f"frame must be a LocalFrame, got {frame!r}")
        if not (isinstance(match_window, (int, float)) and 0.0 < match_window < 1e6):
            raise ValueError(f"match_window must be > 0 [m], got {match_window!r}")
        self.path = path
        self.controller = controller
        self.implement = implement
        self.vehicle = vehicle
        self.sideslip = sideslip
        self.supervisor = Supervisor(params, vehicle.max_steering)
        self.antenna = (float(antenna[0]), float(antenna[1]))
        self.implement_antenna = (float(implement_antenna[0]), float(implement_antenna[1]))
        self.implement_timeout = float(implement_timeout)
        self.frame = frame if frame is not None else path.frame
        self.match_window = float(match_window)
        if shift is not None and not isinstance(shift, ShiftController):
            raise TypeError(f"shift must be a ShiftController, got {shift!r}")
        self.shift = shift
        self._preview = float(controller.preview_distance)
        # The observer's unchecked update (every value given to it here is finite).
        self._fast_observer = (sideslip.update_measured if type(sideslip) is SideslipObserver
                               else None)
        self._h5_breaks = self._h5_intervals()
        self._warm_up()
        self.reset()

    # -- construction helpers --------------------------------------------------------------

    def _h5_intervals(self) -> tuple[list[float], list[float]]:
        """Starts and ends [m] of the stretches of the path where H5 fails for the implement."""
        samples = self.path.sample(H5_SAMPLE_SPACING)
        holds = np.asarray(h5_holds(curvature=samples.curvature,
                                    implement_forward=self.implement.forward,
                                    implement_left=self.implement.left), dtype=bool)
        starts: list[float] = []
        ends: list[float] = []
        broken = np.flatnonzero(~holds)
        if broken.size:
            cuts = np.flatnonzero(np.diff(broken) > 1)
            first = np.concatenate(([0], cuts + 1))
            last = np.concatenate((cuts, [broken.size - 1]))
            step = samples.s[1] - samples.s[0] if samples.s.size > 1 else 0.0
            for a, b in zip(first, last):
                starts.append(max(0.0, float(samples.s[broken[a]]) - step))
                ends.append(float(samples.s[broken[b]]) + step)
        return starts, ends

    def _warm_up(self) -> None:
        """Run one tick on the path's start pose, so that the first real tick is fast.

        The compiled kernels (projection, observer, law) load from numba's cache or compile on
        their first call, which costs 0.5–1 s in a fresh process: a 10 Hz loop would miss its
        first ticks. With a geodetic frame the tick goes through :meth:`from_geo`. It runs on
        copies of the controller and of the sideslip estimator, so that they see nothing of
        it; the caller resets the tracker's own state afterwards.
        """
        saved = self.controller, self.sideslip, self._fast_observer
        try:
            controller = copy.deepcopy(self.controller)
            sideslip = copy.deepcopy(self.sideslip)
        except Exception:  # not copyable: no warm-up (the first tick pays)
            return
        self.controller, self.sideslip = controller, sideslip
        self._fast_observer = (sideslip.update_measured if type(sideslip) is SideslipObserver
                               else None)
        try:
            self.reset()
            x, y = (float(v) for v in self.path.position(0.0))
            heading = float(self.path.heading_at(0.0))
            if self.frame is None:
                self.step(x, y, heading, 1.0, 0.0, 0.0, 0.0)
            else:  # the geodetic conversion's first call is slow too
                latitude, longitude = self.frame.to_geodetic(x, y)
                self.from_geo(float(latitude), float(longitude),
                              90.0 - math.degrees(heading), 1.0, 0.0, 0.0, 0.0)
        except Exception:  # a warm-up that fails costs only the first tick's time
            pass
        finally:
            self.controller, self.sideslip, self._fast_observer = saved

    def _h5_breaks_within(self, start: float, stop: float) -> bool:
        starts, ends = self._h5_breaks
        if not starts:
            return False
        index = bisect.bisect_right(starts, stop) - 1
        return index >= 0 and ends[index] >= start

    # -- state -----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget everything (controller, observer, supervisor, matches, timers)."""
        self.controller.reset()
        self.sideslip.reset()
        self.supervisor.reset()
        self._last_time = math.nan
        self._observer_time = math.nan
        self._speed = 0.0
        # Pose estimate of O (x, y, heading) and how long it has been dead-reckoned.
        self._has_pose = False
        self._x = self._y = self._heading = 0.0
        self._since_fix = 0.0
        self._travelled = 0.0
        self._rear_hint: float | None = None
        self._implement_hint: float | None = None
        self._jumps = 0
        self._jump_x = self._jump_y = 0.0
        self._beta = _ZERO_SLIP
        self._report = (0.0, 0.0, 0.0, 0.0, 0.0)
        self._shift_command = 0.0
        if self.shift is not None:
            self.shift.reset()

    # -- the loop --------------------------------------------------------------------------

    def step(
        self,
        x: float,
        y: float,
        heading: float,
        speed: float,
        steering: float,
        t: float,
        yaw_rate: float | None = None,
        fix: object = None,
        shift: float | None = None,
        implement_position: tuple[float, float] | None = None,
        implement_time: float | None = None,
    ) -> TrackerCommand:
        """One tick: the measured pose in, the supervised command out. Never raises.

        Parameters
        ----------
        x, y : float
            Measured position of the rear-axle centre O (or of the antenna, see ``antenna``)
            in the path's frame [m].
        heading : float
            Robot heading, counter-clockwise from the x axis [rad].
        speed : float
            Forward speed of O [m/s].
        steering : float
            Measured front steering angle [rad], + left.
        t : float
            Time of this tick [s], increasing (the time step given to the observer is the
            difference with the previous tick).
        yaw_rate : float, optional
            Gyro yaw rate [rad/s], for the controllers that use it and for dead reckoning.
        fix : GnssFix, optional
            Age and quality of the position (:class:`~hitchtrack.runtime.GnssFix`); without
            it, every finite pose is taken as a fresh, good fix.
        shift : float, optional
            The side-shift frame sensor's reading q_m [m], for the shift controller.
        implement_position : tuple of float, optional
            The implement antenna's fix (x, y) in the path's frame [m] (``implement_antenna``
            says where it sits), for the shift controller: with it, the controller steers the
            frame on where the implement is measured to be. Without it, or when it is not
            finite, or older than ``implement_timeout``, the controller places the implement
            from the robot's pose and ``shift`` (the antenna has gone quiet: no error).
        implement_time : float, optional
            Time of that fix on the clock of ``t`` [s]; without it the fix is this tick's.

        Returns
        -------
        TrackerCommand
            Steering [rad] (never NaN), status, reasons, where the implement is.
        """
        try:
            if type(x) is not float:
                x = _number(x)
            if type(y) is not float:
                y = _number(y)
            if type(heading) is not float:
                heading = _number(heading)
            if type(speed) is not float:
                speed = _number(speed)
            if type(steering) is not float:
                steering = _number(steering)
            if type(t) is not float:
                t = _number(t)
            command = self._step(x, y, heading, speed, steering, t, yaw_rate, fix)
            if self.shift is not None:
                command = command._replace(shift_command=self._shift_tick(
                    command, speed, steering, yaw_rate, shift,
                    self._implement_point(implement_position, implement_time, t)))
            return command
        except Exception:  # the loop must go on; the status says it
            return self._fallback()

    def from_geo(
        self,
        latitude: float,
        longitude: float,
        heading: float,
        speed: float,
        steering: float,
        t: float,
        yaw_rate: float | None = None,
        fix: object = None,
    ) -> TrackerCommand:
        """:meth:`step` with a WGS84 fix: latitude, longitude and heading from north.

        The position is converted to the path's local frame (``frame``, by default
        ``path.frame``, :class:`~hitchtrack.geodesy.LocalFrame`), the heading from degrees
        clockwise from true north to radians counter-clockwise from east. Never raises once
        the tracker has a frame.

        Parameters
        ----------
        latitude, longitude : float
            Position of O (or of the antenna) [deg]. A latitude beyond ±90°, a longitude
            beyond ±180° or a value that is not finite is an invalid measurement
            (``"pose-invalid"``: the pose is dead-reckoned), not an error.
        heading : float
            Heading, clockwise from true north [deg].
        speed, steering, t, yaw_rate, fix
            As in :meth:`step` ([m/s], [rad], [s], [rad/s]).

        Raises
        ------
        ValueError
            When the tracker has no geodetic frame (a path read from metric coordinates,
            and no ``frame`` given): a configuration error, raised on the first call.
        """
        frame = self.frame
        if frame is None:
            raise ValueError("Tracker.from_geo needs the path's geodetic frame: read the path "
                             "from a lat/lon file or pass frame=LocalFrame(...)")
        try:
            lat = _number(latitude)
            lon = _number(longitude)
            if abs(lat) <= MAX_LATITUDE and abs(lon) <= MAX_LONGITUDE:  # NaN fails too
                east, north = frame.to_local(lat, lon)
                local_heading = frame.heading_from_north(lat, lon, _number(heading))
            else:
                east = north = local_heading = math.nan
        except Exception:  # a bad fix is the supervisor's business
            east = north = local_heading = math.nan
        return self.step(east, north, local_heading, speed, steering, t, yaw_rate, fix)

    def _fallback(self) -> TrackerCommand:
        """The command of a tick that failed unexpectedly: stop, ramping the steering to 0."""
        supervisor = self.supervisor
        try:
            steering = supervisor.shape(None, "stop", supervisor.params.nominal_period)
        except Exception:  # pragma: no cover - shape is arithmetic only
            steering = 0.0
        s_rear, lateral, heading_error, s_implement, error = self._report
        return TrackerCommand(steering, "stop", "internal-error", ("internal-error",), True,
                              "not-run", False, s_rear, lateral, heading_error, s_implement,
                              error, self._beta[0], self._beta[1],
                              shift_command=self._shift_command)

    def _step(self, x: float, y: float, heading: float, speed: float, steering: float,
              t: float, yaw_rate: object, fix: object) -> TrackerCommand:
        supervisor = self.supervisor
        params = supervisor.params
        reasons: list[str] = []

        # 1. Time.
        dt = t - self._last_time
        observer_restart = False
        if not math.isfinite(t):
            reasons.append("time-invalid")
            dt = params.nominal_period
            fresh_time = False
        elif not math.isfinite(self._last_time):  # first tick
            dt = params.nominal_period
            fresh_time = True
            observer_restart = True
        elif dt < -params.max_time_gap:  # the clock was reset: start a new timeline
            reasons.append("time-gap")
            dt = params.nominal_period
            fresh_time = True
            observer_restart = True
        elif not dt > 0.0:
            reasons.append("time-invalid")
            dt = params.nominal_period
            fresh_time = False
        else:
            fresh_time = True
            if dt > params.max_time_gap:
                reasons.append("time-gap")
                observer_restart = True
        if fresh_time:
            self._last_time = t

        # 2. Speed, steering, yaw rate.
        if math.isfinite(speed) and abs(speed) <= params.max_speed:
            self._speed = speed
        else:
            reasons.append("speed-invalid")
            speed = self._speed
        supervisor.speed_check(speed, reasons)
        steering = supervisor.steering_angle(steering, dt, reasons)
        gyro: float | None = None
        if yaw_rate is not None:
            gyro = _number(yaw_rate)
            if not abs(gyro) <= params.max_yaw_rate:  # NaN too
                reasons.append("yaw-rate-invalid")
                gyro = None

        # 3. Pose: measured, or dead-reckoned.
        predicted = self._dead_reckoned(speed, steering, gyro, min(dt, params.max_time_gap))
        jump_test = (fresh_time and "time-gap" not in reasons
                     and self._since_fix <= params.dead_reckoning_time + TIME_SLACK)
        accepted, relocalise = self._measured_pose(x, y, heading, speed, steering, t, gyro,
                                                   fix, predicted, reasons, jump_test)
        if accepted:
            self._since_fix = 0.0
            self._travelled = 0.0
        elif predicted is not None:
            self._x, self._y, self._heading = predicted
            self._since_fix += dt
            self._travelled += abs(speed) * min(dt, params.max_time_gap)
        localised = self._has_pose and self._since_fix <= params.dead_reckoning_time + TIME_SLACK
        if not self._has_pose:
            reasons.append("no-pose")
        elif not localised:
            reasons.append("localisation-lost")

        # 4. Where O and I are on the path.
        law_steering: float | None = None
        law_status = "not-run"
        law_info = _NO_INFO
        if self._has_pose:
            found = self._localise(relocalise)
            rear_s = found.rear_abscissa
            heading_error = found.heading_error
            self._report = (rear_s, found.lateral_error, heading_error,
                            found.implement_abscissa, found.implement_error)
            # 5. Sideslip observer, with the real time step (not on dead-reckoned poses).
            if accepted and fresh_time:
                self._update_observer(found, heading_error, speed, steering, gyro, t,
                                      observer_restart)
            beta_rear, beta_front = self._beta
            # 6. Checks on the path: H5 here and ahead, end of path, implement error.
            implement = self.implement
            if h5_ratio(found.curvature, implement.forward, implement.left) >= 1.0:
                reasons.append("h5")
            elif self._h5_breaks_within(rear_s, rear_s + params.h5_lookahead):
                reasons.append("h5-ahead")
            if supervisor.path_check(found.rear_distance, found.implement_abscissa,
                                     self.path.length, reasons):
                # Report the nearest points of the path itself and the true distances.
                self._report = (found.rear_proper_abscissa, found.rear_distance, heading_error,
                                found.implement_proper_abscissa, found.implement_distance)
            if localised:
                supervisor.implement_error_check(found.implement_error, dt, reasons)
            # 7. The law.
            if localised and "h5" not in reasons:
                observation = Observation(found.lateral_error, heading_error, found.curvature,
                                          speed, steering, found.curvature_ahead, beta_rear,
                                          beta_front, gyro, rear_s)
                try:
                    command = self._control(observation)
                except H5Error:
                    reasons.append("h5")
                except Exception:  # hold the last command
                    reasons.append("law-error")
                else:
                    law_status = command.status
                    law_info = command.info
                    if law_status == "non-finite" or not math.isfinite(command.steering):
                        reasons.append("law-non-finite")
                    else:
                        if law_status == "singular":
                            reasons.append("law-singular")
                        law_steering = command.steering

        # 8. Status and steering.
        status, reason, ordered = status_of(reasons)
        output = supervisor.shape(law_steering, status, dt)
        s_rear, lateral, heading_error, s_implement, error = self._report
        return TrackerCommand(output, status, reason, ordered, status == "stop", law_status,
                              localised, s_rear, lateral, heading_error, s_implement, error,
                              self._beta[0], self._beta[1], law_info)

    def _implement_point(self, position: object, fix_time: object, t: float
                         ) -> tuple[float, float]:
        """The implement point from the implement antenna's fix; (NaN, NaN) when unusable.

        Unusable: none given, not two finite coordinates within the path's range, or a fix
        time that is not finite, in the future or older than ``implement_timeout``.
        """
        if position is None:
            return math.nan, math.nan
        try:
            x, y = (_number(value) for value in position)  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            return math.nan, math.nan
        if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE):  # NaN fails too
            return math.nan, math.nan
        if fix_time is not None:
            age = t - _number(fix_time)
            if not -TIME_SLACK <= age <= self.implement_timeout + TIME_SLACK:
                return math.nan, math.nan
        forward, left = self.implement_antenna
        if forward != 0.0 or left != 0.0:
            x, y = body_point(x, y, math.cos(self._heading), math.sin(self._heading),
                              -forward, -left)
        return x, y

    def _shift_tick(self, command: TrackerCommand, speed: float, steering: float,
                    yaw_rate: object, reading: object, point: tuple[float, float]) -> float:
        """The frame's command this tick: the shift controller's, or the last one held.

        ``point`` is the implement point from its antenna (NaN: none this tick). Held while
        the tracker is not localised or stops (the controller then sees a non-finite tick:
        it holds, and its filter starts afresh at the next fix), and when the controller
        fails or returns a non-finite value (the last command is always finite).
        """
        assert self.shift is not None
        running = command.localised and command.status != "stop"
        gyro = _number(yaw_rate) if yaw_rate is not None else math.nan
        measured = math.isfinite(gyro)
        nan = math.nan
        observation = ((self._x, self._y, self._heading) if running else (nan, nan, nan)) + (
            _number(speed), _number(steering), gyro if measured else 0.0,
            1.0 if measured else 0.0, command.sideslip_rear, command.sideslip_front,
            _number(reading) if reading is not None else 0.0, point[0], point[1],
            command.rear_abscissa)
        try:
            value = self.shift.step(observation)[0]
        except Exception:  # hold the last command
            value = math.nan
        if running and math.isfinite(value):
            self._shift_command = value
        return self._shift_command

    def _control(self, observation: Observation) -> Command:
        """The controller's command for ``observation`` (made at the pose of O held now).

        A kernel controller's tick reads that pose, as in the simulation step.
        """
        controller = self.controller
        if isinstance(controller, KernelController):
            return controller.step_at(observation, (self._x, self._y, self._heading))
        return controller.step(observation)

    def _turn(self, speed: float, steering: float, gyro: float | None,
              duration: float) -> float:
        """Heading change over ``duration`` [s]: gyro, or the kinematic model with sideslip."""
        if gyro is not None:
            return gyro * duration
        beta_rear, beta_front = self._beta
        return speed * duration * heading_rate_ratio_kernel(
            steering, beta_rear, beta_front, self.vehicle.wheelbase, 0.0, 0.0, 0.0)

    def _dead_reckoned(self, speed: float, steering: float, gyro: float | None,
                       dt: float) -> tuple[float, float, float] | None:
        """The pose of O predicted ``dt`` [s] after the last estimate (None before any)."""
        if not self._has_pose:
            return None
        turn = self._turn(speed, steering, gyro, dt)
        course = self._heading + self._beta[0] + 0.5 * turn
        distance = speed * dt
        x = self._x + distance * math.cos(course)
        y = self._y + distance * math.sin(course)
        if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE
                and math.isfinite(turn)):  # pragma: no cover - speed, dt and turn are bounded
            self._has_pose = False
            return None
        return x, y, wrap_angle(self._heading + turn)

    def _measured_pose(self, x: float, y: float, heading: float, speed: float,
                       steering: float, t: float, gyro: float | None, fix: object,
                       predicted: tuple[float, float, float] | None, reasons: list[str],
                       jump_test: bool) -> tuple[bool, bool]:
        """Take the measured pose if it is usable; return (accepted, re-localise globally)."""
        supervisor = self.supervisor
        params = supervisor.params
        fault = supervisor.fix_fault(fix, t)
        if fault is not None:
            reasons.append(fault)
            return False, False
        if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE
                and abs(heading) <= MAX_HEADING):  # NaN fails too
            reasons.append("pose-invalid")
            return False, False
        if params.compensate_latency and isinstance(fix, GnssFix) and t > fix.time:
            age = t - fix.time
            turn = self._turn(speed, steering, gyro, age)
            course = heading + self._beta[0] + 0.5 * turn
            x += speed * age * math.cos(course)
            y += speed * age * math.sin(course)
            heading += turn
        a_forward, a_left = self.antenna
        if a_forward != 0.0 or a_left != 0.0:
            x, y = body_point(x, y, math.cos(heading), math.sin(heading), -a_forward, -a_left)
        relocalise = predicted is None
        if predicted is not None and jump_test:
            limit = params.max_jump + params.dead_reckoning_drift * self._travelled
            if math.hypot(x - predicted[0], y - predicted[1]) > limit:
                # An outlier, unless the last few fixes jumped to the same place.
                shift_x = predicted[0] - self._x
                shift_y = predicted[1] - self._y
                if self._jumps and math.hypot(x - self._jump_x - shift_x,
                                              y - self._jump_y - shift_y) <= params.max_jump:
                    self._jumps += 1
                else:
                    self._jumps = 1
                self._jump_x, self._jump_y = x, y
                if self._jumps < params.jump_confirmations:
                    reasons.append("position-jump")
                    return False, False
                reasons.append("relocalised")
                relocalise = True
        self._jumps = 0
        self._x, self._y, self._heading = x, y, wrap_angle(heading)
        self._has_pose = True
        return True, relocalise

    def _localise(self, relocalise: bool) -> Localisation:
        """O and I on the path: warm-started, globally when asked or when the warm start fails."""
        cos_h = math.cos(self._heading)
        sin_h = math.sin(self._heading)
        implement = self.implement
        implement_x, implement_y = body_point(self._x, self._y, cos_h, sin_h,
                                              implement.forward, implement.left)
        preview = self._preview
        found = None
        if not relocalise and self._rear_hint is not None:
            found = localise(self.path, self._x, self._y, implement_x, implement_y,
                             rear_hint=self._rear_hint, implement_hint=self._implement_hint,
                             window=self.match_window, preview=preview, heading=self._heading)
            if found.rear_on_bound:
                found = None
        if found is None:
            found = localise(self.path, self._x, self._y, implement_x, implement_y,
                             rear_hint=None, implement_hint=None, window=self.match_window,
                             preview=preview, heading=self._heading)
        self._rear_hint = found.rear_abscissa
        self._implement_hint = found.implement_abscissa
        return found

    def _update_observer(self, found: Localisation, heading_error: float, speed: float,
                         steering: float, gyro: float | None, t: float, restart: bool) -> None:
        """Feed the sideslip estimator with the time since its last update."""
        params = self.supervisor.params
        dt = t - self._observer_time
        if restart or not (0.0 < dt <= params.max_time_gap):
            self.sideslip.reset()
            dt = params.nominal_period
        try:
            if self._fast_observer is not None:
                beta = self._fast_observer(found.lateral_error, heading_error, found.curvature,
                                           speed, steering, found.rear_abscissa, dt)
            else:
                beta = self.sideslip.update(
                    Observation(found.lateral_error, heading_error, found.curvature, speed,
                                steering, found.curvature_ahead, 0.0, 0.0, gyro,
                                found.rear_abscissa), dt, _ZERO_SLIP)
            if math.isfinite(beta[0]) and math.isfinite(beta[1]):
                self._beta = (float(beta[0]), float(beta[1]))
        except Exception:  # keep the last estimates
            self.sideslip.reset()
        self._observer_time = t
