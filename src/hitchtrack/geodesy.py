"""The local east-north frame of a field: WGS84 latitude/longitude to metres and back.

hitchtrack computes in a planar frame with x east and y north [m] (``docs/conventions.md``).
Field plans (GeoJSON, KML, lat/lon CSV) and GNSS receivers speak WGS84 latitude and longitude.
A :class:`LocalFrame` fixes the tangent plane's origin once; the path readers record it on the
:class:`~hitchtrack.paths.Path` they build (``path.frame``), and the tracker and the log
evaluation convert their fixes with the same frame, so that every position is in one frame.

The conversion is pymap3d's exact geodetic ↔ east-north-up transform on the WGS84 ellipsoid
(the ``geo`` extra, ``pip install hitchtrack[geo]``); the up component is dropped (a field is
planar within millimetres over a few kilometres, ``docs/geo.md``).

Headings: GNSS receivers give a course or heading in degrees clockwise from true north; the
local frame's heading is in radians counter-clockwise from east.
:meth:`LocalFrame.heading_from_north` converts one to the other, including the small convergence
between true north at the fix and the frame's y axis (about 1.6e-4 rad per kilometre east of the
origin at 45° latitude).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["GeodesyUnavailable", "LocalFrame"]

#: Step used to find the direction of true north at a fix [deg of latitude] (≈ 1.1 m).
_NORTH_STEP_DEG = 1e-5


class GeodesyUnavailable(ImportError):
    """Raised when a geodetic conversion is asked for without the ``geo`` extra installed."""


def _pymap3d() -> Any:
    try:
        import pymap3d
    except ImportError as error:  # pragma: no cover - the extra is installed in CI
        raise GeodesyUnavailable(
            "latitude/longitude conversion needs pymap3d: pip install 'hitchtrack[geo]'"
        ) from error
    return pymap3d


@dataclass(frozen=True)
class LocalFrame:
    """A local east-north tangent frame on the WGS84 ellipsoid.

    Parameters
    ----------
    latitude : float
        Geodetic latitude of the origin [deg], in [−90, 90].
    longitude : float
        Longitude of the origin [deg], in [−180, 180].
    altitude : float
        Ellipsoidal height of the origin [m] (0 by default; it shifts positions by less than
        a millimetre per 6 km of height difference).

    Examples
    --------
    >>> frame = LocalFrame(45.0, 3.0)
    >>> east, north = frame.to_local(45.0, 3.001)
    >>> round(float(east), 2), round(abs(float(north)), 3)
    (78.85, 0.0)
    >>> [round(float(v), 6) for v in frame.to_geodetic(east, north)]
    [45.0, 3.001]
    """

    latitude: float
    longitude: float
    altitude: float = 0.0

    def __post_init__(self) -> None:
        for name, low, high in (("latitude", -90.0, 90.0), ("longitude", -180.0, 180.0),
                                ("altitude", -1e5, 1e5)):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not low <= value <= high:
                raise ValueError(f"LocalFrame.{name} must be a finite number in "
                                 f"[{low:g}, {high:g}], got {value!r}")

    @classmethod
    def around(cls, latitude: ArrayLike, longitude: ArrayLike) -> LocalFrame:
        """The frame whose origin is the first of these points [deg].

        Parameters
        ----------
        latitude, longitude : array_like
            Points of the field [deg]; the first one becomes the origin.
        """
        lat = np.atleast_1d(np.asarray(latitude, dtype=float))
        lon = np.atleast_1d(np.asarray(longitude, dtype=float))
        if lat.size == 0 or lon.size == 0:
            raise ValueError("LocalFrame.around needs at least one point")
        return cls(float(lat[0]), float(lon[0]))

    def to_local(self, latitude: ArrayLike, longitude: ArrayLike,
                 altitude: ArrayLike | None = None) -> tuple[Any, Any]:
        """East and north of points in this frame [m].

        Parameters
        ----------
        latitude, longitude : array_like
            WGS84 geodetic coordinates [deg].
        altitude : array_like, optional
            Ellipsoidal heights [m]; the origin's height when omitted.

        Returns
        -------
        east, north : float or ndarray
            Local coordinates [m] (x and y of hitchtrack's planar frame).
        """
        height = self.altitude if altitude is None else altitude
        east, north, _ = _pymap3d().geodetic2enu(
            np.asarray(latitude, dtype=float), np.asarray(longitude, dtype=float),
            np.asarray(height, dtype=float), self.latitude, self.longitude, self.altitude)
        return _plain(east), _plain(north)

    def to_geodetic(self, east: ArrayLike, north: ArrayLike) -> tuple[Any, Any]:
        """Latitude and longitude of local points [deg], at the origin's plane (up = 0).

        Parameters
        ----------
        east, north : array_like
            Local coordinates [m].
        """
        lat, lon, _ = _pymap3d().enu2geodetic(
            np.asarray(east, dtype=float), np.asarray(north, dtype=float), 0.0,
            self.latitude, self.longitude, self.altitude)
        return _plain(lat), _plain(lon)

    def heading_from_north(self, latitude: float, longitude: float,
                           heading_deg: float) -> float:
        """The local-frame heading [rad] of a GNSS heading at a fix.

        Parameters
        ----------
        latitude, longitude : float
            Where the heading was measured [deg].
        heading_deg : float
            Heading or course over ground, clockwise from true north [deg].

        Returns
        -------
        float
            Heading counter-clockwise from the frame's x (east) axis [rad], wrapped to
            (−π, π].
        """
        x0, y0 = self.to_local(latitude, longitude)
        step = _NORTH_STEP_DEG if latitude < 90.0 - _NORTH_STEP_DEG else -_NORTH_STEP_DEG
        x1, y1 = self.to_local(latitude + step, longitude)
        north = math.atan2(float(y1) - float(y0), float(x1) - float(x0))
        if step < 0.0:
            north += math.pi
        heading = north - math.radians(heading_deg)
        wrapped = math.remainder(heading, 2.0 * math.pi)
        return math.pi if wrapped == -math.pi else wrapped

    def to_json(self) -> dict[str, float]:
        """``{"latitude", "longitude", "altitude"}``, for result files."""
        return {"latitude": self.latitude, "longitude": self.longitude,
                "altitude": self.altitude}


def _plain(value: Any) -> Any:
    array = np.asarray(value, dtype=float)
    return float(array) if array.ndim == 0 else array
