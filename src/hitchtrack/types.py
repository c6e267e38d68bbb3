"""What a controller is given (:class:`Observation`) and what it returns (:class:`Command`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

__all__ = ["COMMAND_STATUSES", "Command", "Observation"]

#: What :attr:`Command.status` can say about a tick, from good to bad for a supervisor:
#:
#: * ``"ok"``: the law's steering, within the actuator's range;
#: * ``"saturated"``: the law asked for more than the range and was clipped to it;
#: * ``"singular"``: the robot points (nearly) across the path, |cos ψ̃| < 0.1, or O sits near
#:   or beyond the centre of curvature, 1 − c y < 0.1
#:   (:data:`hitchtrack.laws.commands.SINGULARITY_MARGIN`). The Frenet laws' steering goes to
#:   0 there whatever the error, so the command (≈ 0 rad) cannot bring the robot back: stop, or
#:   hand over to a manoeuvre that turns it towards the path;
#: * ``"non-finite"``: the law's output overflowed to NaN or ±inf for a finite observation;
#:   the steering is 0 rad (and ``saturated`` True) and must not be trusted.
COMMAND_STATUSES = ("ok", "saturated", "non-finite", "singular")


@dataclass(frozen=True, slots=True)
class Observation:
    """What the robot measures at one controller tick, in the path's Frenet frame.

    Parameters
    ----------
    lateral_error : float
        y, signed lateral deviation of the rear-axle centre O from the path [m], + left.
    heading_error : float
        ψ̃, robot heading minus path tangent at O's matched point [rad].
    curvature : float
        c(s_R), path curvature at O's matched point [1/m], + left turn.
    speed : float
        v, forward speed of O [m/s].
    steering : float
        δ, measured front steering angle [rad], + left.
    curvature_ahead : float or None
        Path curvature at ``preview_distance`` ahead of O's matched point, where the controller's
        ``preview_distance`` attribute says [1/m]. ``None`` is accepted only by a controller
        whose ``preview_distance`` is 0 (it then reads ``curvature``); the others raise
        ``ValueError`` naming this field and their preview distance.
    sideslip_rear : float
        β_R estimate [rad]; 0 when no observer runs.
    sideslip_front : float
        β_F estimate [rad]; 0 when no observer runs.
    yaw_rate : float or None
        Gyroscope yaw rate ψ̇ [rad/s], if the robot has one.
    arc_length : float or None
        s_R, abscissa of O's matched path point [m]. Controllers that read the path geometry
        themselves (pure pursuit, Stanley, MPC) need it; the Frenet laws do not.
    """

    lateral_error: float
    heading_error: float
    curvature: float
    speed: float
    steering: float
    curvature_ahead: float | None = None
    sideslip_rear: float = 0.0
    sideslip_front: float = 0.0
    yaw_rate: float | None = None
    arc_length: float | None = None

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first field that is not a finite number."""
        try:
            finite = (
                math.isfinite(self.lateral_error)
                and math.isfinite(self.heading_error)
                and math.isfinite(self.curvature)
                and math.isfinite(self.speed)
                and math.isfinite(self.steering)
                and math.isfinite(self.sideslip_rear)
                and math.isfinite(self.sideslip_front)
                and (self.curvature_ahead is None or math.isfinite(self.curvature_ahead))
                and (self.yaw_rate is None or math.isfinite(self.yaw_rate))
                and (self.arc_length is None or math.isfinite(self.arc_length))
            )
        except TypeError:
            finite = False
        if finite:
            return
        for item in fields(self):
            value = getattr(self, item.name)
            if value is None and item.name in ("curvature_ahead", "yaw_rate", "arc_length"):
                continue
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"Observation.{item.name} must be a finite number, got {value!r}")



@dataclass(frozen=True, slots=True)
class Command:
    """A controller's output for one tick.

    Parameters
    ----------
    steering : float
        Front steering angle to command [rad], already within the actuator's range. Never NaN.
    saturated : bool
        Whether the law asked for more than the range and was clipped (also True when its
        output was not finite).
    info : dict[str, float]
        Diagnostics of the law (e.g. ``implement_error`` [m], ``desired_heading_error`` [rad]),
        for logs and plots; never needed to drive the robot.
    status : str
        One of :data:`COMMAND_STATUSES`: ``"ok"``, ``"saturated"``, ``"singular"`` or
        ``"non-finite"``, for a supervisor to act on. Left at ``"ok"`` with ``saturated``
        True, it becomes ``"saturated"``.
    """

    steering: float
    saturated: bool = False
    info: dict[str, float] = field(default_factory=dict)
    status: str = "ok"

    def __post_init__(self) -> None:
        if self.status not in COMMAND_STATUSES:
            raise ValueError(f"Command.status must be one of {COMMAND_STATUSES}, "
                             f"got {self.status!r}")
        if self.saturated and self.status == "ok":
            object.__setattr__(self, "status", "saturated")
