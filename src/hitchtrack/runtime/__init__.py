"""On the robot: the pose-in tracker and its safety supervisor (``docs/runtime.md``).

``Tracker(path, controller).step(x, y, heading, speed, steering, t)`` returns a
:class:`TrackerCommand` (steering never NaN, status ``"ok"``, ``"degraded"`` or ``"stop"``
with its reasons, where the implement is). :meth:`Tracker.from_geo` takes a WGS84 fix.
"""

from hitchtrack.runtime.localisation import Localisation, localise
from hitchtrack.runtime.supervisor import (
    DEGRADED_REASONS,
    FIX_QUALITIES,
    NMEA_FIX_QUALITIES,
    REASONS,
    STOP_REASONS,
    TRACKER_STATUSES,
    GnssFix,
    Supervisor,
    SupervisorParams,
)
from hitchtrack.runtime.tracker import Tracker, TrackerCommand

__all__ = [
    "DEGRADED_REASONS",
    "FIX_QUALITIES",
    "NMEA_FIX_QUALITIES",
    "REASONS",
    "STOP_REASONS",
    "TRACKER_STATUSES",
    "GnssFix",
    "Localisation",
    "Supervisor",
    "SupervisorParams",
    "Tracker",
    "TrackerCommand",
    "localise",
]
