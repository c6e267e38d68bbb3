"""GNSS receiver messages in, one fix per epoch out; and NMEA out for the simulator.

Reading: :class:`GnssDecoder` splits a byte stream (a serial port, a file, datagrams) into NMEA
0183 sentences and UBX frames and parses them with pynmeagps and pyubx2 (the ``robot`` extra)
into :class:`GnssReading` records: GGA, RMC, VTG, HDT, THS, AgOpenGPS's PANDA and PAOGI, UBX
NAV-PVT and NAV-RELPOSNED. :class:`EpochAssembler` groups the readings of one receiver epoch
(same time of day) into a :class:`GnssEpoch`: position, quality, heading, speed, yaw rate. A
sentence with a bad checksum, missing fields or garbage is dropped, never raises.

Writing: :func:`nmea_epoch` builds the sentences of one epoch (PANDA, or GGA + VTG + HDT, …)
with pynmeagps, at 10⁻⁷ arc-minute resolution (≈ 0.2 mm).
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass, field

__all__ = [
    "EMITTED_SENTENCES",
    "GPS_UTC_LEAP_SECONDS",
    "MAX_BUFFER",
    "EpochAssembler",
    "GnssDecoder",
    "GnssEpoch",
    "GnssReading",
    "nmea_epoch",
]

#: Sentences :func:`nmea_epoch` can write.
EMITTED_SENTENCES = ("PANDA", "PAOGI", "GGA", "RMC", "VTG", "HDT", "THS")
#: GPS − UTC [s], used to put a UBX epoch's GPS time of week on the NMEA sentences' UTC clock.
GPS_UTC_LEAP_SECONDS = 18
#: Largest partial message kept between two reads of a stream [bytes]; beyond it the buffer is
#: dropped (a stream that is not NMEA or UBX).
MAX_BUFFER = 65536
_DAY = 86400.0
_KNOT = 1852.0 / 3600.0  # [m/s]
#: PANDA and PAOGI: GGA's first fields, then speed [kn], heading [deg], roll, pitch [deg] and
#: yaw rate [deg/s] (AgOpenGPS).
_AOG_SENTENCE = {"time": "TM", "lat": "LA", "NS": "LAD", "lon": "LN", "EW": "LND",
                 "quality": "IN", "numSV": "IN", "HDOP": "DE", "alt": "DE", "diffAge": "DE",
                 "sogn": "DE", "heading": "DE", "roll": "DE", "pitch": "DE", "yawRate": "DE"}
_USER_DEFINED = {"ANDA": _AOG_SENTENCE, "AOGI": _AOG_SENTENCE}
#: RMC / VTG / GNS positioning-mode letter → GGA quality indicator.
_MODE_INDICATOR = {"A": 1, "D": 2, "E": 6, "F": 5, "R": 4, "P": 2, "M": 7, "S": 8, "N": 0}
_POSITION_KINDS = frozenset({"GGA", "RMC", "PANDA", "PAOGI", "NAV-PVT"})
_HEADING_KINDS = ("PAOGI", "PANDA", "NAV-RELPOSNED", "HDT", "THS", "NAV-PVT")


@dataclass(frozen=True)
class GnssReading:
    """What one NMEA sentence or UBX frame says (NaN where it says nothing).

    Attributes
    ----------
    kind : str
        ``"GGA"``, ``"RMC"``, ``"VTG"``, ``"HDT"``, ``"THS"``, ``"PANDA"``, ``"PAOGI"``,
        ``"NAV-PVT"`` or ``"NAV-RELPOSNED"``.
    time : float
        UTC time of day of the epoch [s], NaN when the message has none.
    latitude, longitude : float
        WGS84 position [deg].
    indicator : int or None
        GGA fix-quality indicator (0–8; from RMC's mode or UBX's fix type for the others).
    accuracy : float
        Horizontal accuracy the receiver reports [m] (UBX hAcc).
    heading : float
        True heading of the robot, clockwise from north [deg] (dual antenna, IMU).
    course : float
        Course over ground, clockwise from north [deg] (the direction of motion).
    speed : float
        Speed over ground [m/s].
    yaw_rate : float
        Yaw rate, counter-clockwise positive [rad/s] (PANDA / PAOGI).
    """

    kind: str
    time: float = math.nan
    latitude: float = math.nan
    longitude: float = math.nan
    indicator: int | None = None
    accuracy: float = math.nan
    heading: float = math.nan
    course: float = math.nan
    speed: float = math.nan
    yaw_rate: float = math.nan


@dataclass(frozen=True)
class GnssEpoch:
    """One receiver epoch: the readings of one time of day, merged.

    Attributes
    ----------
    time : float
        UTC time of day [s] (+ 86 400 s per midnight crossed since the stream began).
    latitude, longitude : float
        WGS84 position [deg], NaN without a position.
    indicator : int or None
        GGA fix-quality indicator (None when no message gave one).
    accuracy : float or None
        Reported horizontal accuracy [m], if any.
    heading : float
        True heading [deg clockwise from north]; the course over ground when the stream has no
        heading sentence; NaN without either.
    speed : float
        Speed over ground [m/s], NaN if none.
    yaw_rate : float or None
        Yaw rate [rad/s], counter-clockwise +, if a PANDA / PAOGI gave one.
    kinds : tuple of str
        The messages merged.
    """

    time: float
    latitude: float
    longitude: float
    indicator: int | None
    accuracy: float | None
    heading: float
    speed: float
    yaw_rate: float | None
    kinds: tuple[str, ...]


def _float(message: object, name: str) -> float:
    value = getattr(message, name, None)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    number = float(value)
    return number if math.isfinite(number) else math.nan


def _seconds(value: object) -> float:
    if isinstance(value, datetime.time):
        return (value.hour * 3600.0 + value.minute * 60.0 + value.second
                + value.microsecond * 1e-6)
    return math.nan


def _indicator(value: object) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _nmea_reading(message: object) -> GnssReading | None:
    identity = getattr(message, "msgID", "")
    talker = getattr(message, "talker", "")
    kind = "P" + identity if talker == "P" else identity
    time = _seconds(getattr(message, "time", None))
    lat = _float(message, "lat")
    lon = _float(message, "lon")
    if kind in ("GGA", "PANDA", "PAOGI"):
        heading = _float(message, "heading") if kind != "GGA" else math.nan
        rate = _float(message, "yawRate")
        return GnssReading(kind, time, lat, lon, _indicator(getattr(message, "quality", None)),
                           heading=heading, speed=_float(message, "sogn") * _KNOT,
                           yaw_rate=-math.radians(rate) if math.isfinite(rate) else math.nan)
    if kind == "RMC":
        status = getattr(message, "status", "")
        mode = getattr(message, "posMode", "")
        indicator = _MODE_INDICATOR.get(mode, 1) if status == "A" else 0
        return GnssReading(kind, time, lat, lon, indicator, course=_float(message, "cog"),
                           speed=_float(message, "spd") * _KNOT)
    if kind == "VTG":
        speed = _float(message, "sogk") / 3.6
        if not math.isfinite(speed):
            speed = _float(message, "sogn") * _KNOT
        return GnssReading(kind, course=_float(message, "cogt"), speed=speed)
    if kind == "HDT":
        return GnssReading(kind, heading=_float(message, "headingT"))
    if kind == "THS":
        valid = getattr(message, "mi", "") in ("A", "E")
        return GnssReading(kind, heading=_float(message, "headt") if valid else math.nan)
    return None


def _ubx_reading(message: object) -> GnssReading | None:
    identity = getattr(message, "identity", "")
    tow = getattr(message, "iTOW", None)
    time = (math.fmod(tow / 1000.0 - GPS_UTC_LEAP_SECONDS, _DAY) % _DAY
            if isinstance(tow, int) else math.nan)
    if identity == "NAV-PVT":
        fix_type = getattr(message, "fixType", 0)
        if not getattr(message, "gnssFixOk", 0) or fix_type not in (2, 3, 4):
            indicator = 0
        else:
            indicator = {1: 5, 2: 4}.get(getattr(message, "carrSoln", 0),
                                         2 if getattr(message, "diffSoln", 0) else 1)
        heading = (_float(message, "headVeh") if getattr(message, "headVehValid", 0)
                   else math.nan)
        return GnssReading(identity, time, _float(message, "lat"), _float(message, "lon"),
                           indicator, accuracy=_float(message, "hAcc") / 1000.0,
                           heading=heading, course=_float(message, "headMot"),
                           speed=_float(message, "gSpeed") / 1000.0)
    if identity == "NAV-RELPOSNED":
        valid = (getattr(message, "relPosHeadingValid", 0) and getattr(message, "gnssFixOK", 0)
                 and getattr(message, "relPosValid", 0))
        return GnssReading(identity, time,
                           heading=_float(message, "relPosHeading") if valid else math.nan)
    return None


class GnssDecoder:
    r"""Split a byte stream into NMEA sentences and UBX frames and parse them; never raises.

    Feed it what the port, the file or a datagram gives (:meth:`feed`); it keeps a partial
    message for the next call (at most :data:`MAX_BUFFER` bytes).

    Attributes
    ----------
    parsed : int
        Messages parsed into readings.
    rejected : int
        Messages dropped (bad checksum, unknown, malformed).

    Examples
    --------
    >>> decoder = GnssDecoder()
    >>> [r.kind for r in decoder.feed(b"$GNHDT,78.5,T*11\r\n$GNHDT,1,T*00\r\n")]
    ['HDT']
    >>> decoder.parsed, decoder.rejected
    (1, 1)
    """

    def __init__(self) -> None:
        from pynmeagps import NMEAReader
        from pyubx2 import UBXReader

        self._nmea = NMEAReader.parse
        self._ubx = UBXReader.parse
        self._buffer = b""
        self.parsed = 0
        self.rejected = 0

    def feed(self, data: bytes, *, final: bool = False) -> list[GnssReading]:
        """The readings completed by ``data``; ``final`` drops what is left (a datagram's end)."""
        readings: list[GnssReading] = []
        buffer = self._buffer + bytes(data)
        while buffer:
            dollar = buffer.find(b"$")
            sync = buffer.find(b"\xb5\x62")
            starts = [index for index in (dollar, sync) if index >= 0]
            if not starts:
                buffer = b""
                break
            start = min(starts)
            if start == sync:
                if len(buffer) < start + 8:
                    buffer = buffer[start:]
                    break
                length = buffer[start + 4] | (buffer[start + 5] << 8)
                end = start + 8 + length
                if end > len(buffer):
                    buffer = buffer[start:]
                    break
                self._take(self._parse_ubx(buffer[start:end]), readings)
                buffer = buffer[end:]
                continue
            newline = buffer.find(b"\n", start)
            if newline < 0:
                buffer = buffer[start:]
                break
            self._take(self._parse_nmea(buffer[start:newline + 1]), readings)
            buffer = buffer[newline + 1:]
        if final:
            if buffer.startswith(b"$") and b"*" in buffer:  # a datagram without CR LF
                self._take(self._parse_nmea(buffer + b"\r\n"), readings)
            elif buffer:
                self.rejected += 1
            buffer = b""
        if len(buffer) > MAX_BUFFER:
            self.rejected += 1
            buffer = b""
        self._buffer = buffer
        return readings

    def _take(self, reading: GnssReading | None, readings: list[GnssReading]) -> None:
        if reading is None:
            self.rejected += 1
        else:
            self.parsed += 1
            readings.append(reading)

    def _parse_nmea(self, line: bytes) -> GnssReading | None:
        try:
            message = self._nmea(line, validate=1, userdefined=_USER_DEFINED)
            return _nmea_reading(message) if message is not None else None
        except Exception:  # the library's errors, and anything a fuzzed sentence provokes
            return None

    def _parse_ubx(self, frame: bytes) -> GnssReading | None:
        try:
            return _ubx_reading(self._ubx(frame, validate=1))
        except Exception:  # idem
            return None


@dataclass
class _Open:
    time: float
    readings: list[GnssReading] = field(default_factory=list)
    emitted: bool = False


class EpochAssembler:
    """Group readings by epoch (same time of day) and say when an epoch is complete.

    A position message (GGA, RMC, PANDA, PAOGI, NAV-PVT) with a new time opens an epoch; the
    messages without a time (VTG, HDT, THS) join the open one, and NAV-RELPOSNED joins the
    epoch of its time. An epoch is complete, and given out once, as soon as it holds every kind
    of message the previous epoch held (learned from the stream; at the start: a position, a
    true heading and a speed), or when the next epoch opens (a receiver that skipped a message).

    Times go forward on one timeline: a time of day more than 12 h before the previous one is
    taken as the next day. Readings without a position before any epoch are dropped.
    """

    def __init__(self) -> None:
        self._open: _Open | None = None
        self._expected: frozenset[str] | None = None
        self._day = 0.0
        self._last_time = math.nan

    def _timeline(self, time: float) -> float:
        if math.isfinite(self._last_time) and time + self._day < self._last_time - _DAY / 2:
            self._day += _DAY
        self._last_time = time + self._day
        return self._last_time

    def feed(self, reading: GnssReading) -> list[GnssEpoch]:
        """The epochs completed by ``reading`` (0, 1 or 2)."""
        done: list[GnssEpoch] = []
        current = self._open
        if reading.kind in _POSITION_KINDS:
            if not math.isfinite(reading.time):
                return done
            time = self._timeline(reading.time)
            if current is None or time != current.time:
                if current is not None:
                    self._close(current, done)
                current = self._open = _Open(time)
        elif current is None:
            return done
        elif reading.kind == "NAV-RELPOSNED" and math.isfinite(reading.time) and \
                abs(reading.time + self._day - current.time) > 1e-6:
            return done
        current.readings.append(reading)
        if not current.emitted and self._complete(current):
            current.emitted = True
            done.append(self._merge(current))
        return done

    def flush(self) -> list[GnssEpoch]:
        """The open epoch if it was not given out yet (the stream ended)."""
        done: list[GnssEpoch] = []
        if self._open is not None:
            self._close(self._open, done)
            self._open = None
        return done

    def _close(self, epoch: _Open, done: list[GnssEpoch]) -> None:
        kinds = frozenset(reading.kind for reading in epoch.readings)
        if any(kind in _POSITION_KINDS for kind in kinds):
            self._expected = kinds
        if not epoch.emitted:
            epoch.emitted = True
            done.append(self._merge(epoch))

    def _complete(self, epoch: _Open) -> bool:
        kinds = {reading.kind for reading in epoch.readings}
        if self._expected is not None:
            return kinds >= self._expected
        # Before the stream's set is known: a true heading (not only a course) and a speed.
        return (any(math.isfinite(reading.heading) for reading in epoch.readings)
                and any(math.isfinite(reading.speed) for reading in epoch.readings))

    @staticmethod
    def _merge(epoch: _Open) -> GnssEpoch:
        lat = lon = speed = course = math.nan
        indicator: int | None = None
        accuracy: float | None = None
        yaw_rate: float | None = None
        headings: dict[str, float] = {}
        for reading in epoch.readings:
            if math.isfinite(reading.latitude) and math.isfinite(reading.longitude) \
                    and not math.isfinite(lat):
                lat, lon = reading.latitude, reading.longitude
            if reading.indicator is not None and (indicator is None or reading.kind in (
                    "GGA", "PANDA", "PAOGI")):
                indicator = reading.indicator
            if math.isfinite(reading.accuracy):
                accuracy = reading.accuracy
            if math.isfinite(reading.heading):
                headings[reading.kind] = reading.heading
            if math.isfinite(reading.course) and not math.isfinite(course):
                course = reading.course
            if math.isfinite(reading.speed) and not math.isfinite(speed):
                speed = reading.speed
            if math.isfinite(reading.yaw_rate):
                yaw_rate = reading.yaw_rate
        heading = next((headings[kind] for kind in _HEADING_KINDS if kind in headings), course)
        return GnssEpoch(epoch.time, lat, lon, indicator, accuracy, heading, speed, yaw_rate,
                         tuple(reading.kind for reading in epoch.readings))


def nmea_epoch(kinds: tuple[str, ...], time: float, latitude: float, longitude: float,
               heading: float, speed: float, yaw_rate: float, indicator: int = 4, *,
               talker: str = "GN") -> bytes:
    r"""The NMEA sentences of one epoch, CR LF terminated, in the order of ``kinds``.

    Parameters
    ----------
    kinds : tuple of str
        Entries of :data:`EMITTED_SENTENCES`.
    time : float
        UTC time of day [s] (taken modulo one day; written to 0.01 s).
    latitude, longitude : float
        WGS84 position [deg].
    heading : float
        True heading, clockwise from north [deg] (also written as the course).
    speed : float
        Speed over ground [m/s].
    yaw_rate : float
        Yaw rate, counter-clockwise + [rad/s] (PANDA / PAOGI only).
    indicator : int
        GGA fix-quality indicator (4: RTK fixed; 0: no fix, the position fields empty).
    talker : str
        Talker of the standard sentences.

    Examples
    --------
    >>> nmea_epoch(("HDT",), 0.0, 45.0, 3.0, 78.25, 1.0, 0.0)
    b'$GNHDT,78.25,T*23\r\n'
    """
    from pynmeagps import NMEAMessage

    seconds = time % _DAY
    whole = int(seconds)
    hundredths = min(99, round((seconds - whole) * 100.0))
    clock = datetime.time(whole // 3600, (whole // 60) % 60, whole % 60, hundredths * 10000)
    valid = indicator != 0 and math.isfinite(latitude) and math.isfinite(longitude)
    position: dict[str, object] = {
        "time": clock, "lat": latitude if valid else "", "NS": "N" if latitude >= 0 else "S",
        "lon": longitude if valid else "", "EW": "E" if longitude >= 0 else "W"}
    if not valid:
        position.update(NS="", EW="")
    knots = speed / _KNOT
    course = heading % 360.0
    sentences = []
    for kind in kinds:
        if kind in ("PANDA", "PAOGI"):
            message = NMEAMessage(
                "P", kind[1:], 0, hpnmeamode=True, userdefined=_USER_DEFINED, **position,
                quality=indicator, numSV=12, HDOP=0.8, alt=0.0, diffAge=1.0, sogn=knots,
                heading=course, roll=0.0, pitch=0.0, yawRate=-math.degrees(yaw_rate))
        elif kind == "GGA":
            message = NMEAMessage(talker, "GGA", 0, hpnmeamode=True, **position,
                                  quality=indicator, numSV=12, HDOP=0.8, alt=0.0, altUnit="M",
                                  sep=0.0, sepUnit="M", diffAge=1.0, diffStation=0)
        elif kind == "RMC":
            mode = {4: "R", 5: "F", 2: "D", 1: "A"}.get(indicator, "N")
            message = NMEAMessage(talker, "RMC", 0, hpnmeamode=True, **position,
                                  status="A" if valid else "V", spd=knots, cog=course,
                                  date=datetime.date(2026, 1, 1), mv="", mvEW="",
                                  posMode=mode, navStatus="V")
        elif kind == "VTG":
            message = NMEAMessage(talker, "VTG", 0, cogt=course, cogtUnit="T", cogm="",
                                  cogmUnit="M", sogn=knots, sognUnit="N", sogk=speed * 3.6,
                                  sogkUnit="K", posMode="D")
        elif kind == "HDT":
            message = NMEAMessage(talker, "HDT", 0, headingT=course, headingTu="T")
        elif kind == "THS":
            message = NMEAMessage(talker, "THS", 0, headt=course, mi="A")
        else:
            raise ValueError(f"cannot write NMEA {kind!r}; choose among "
                             f"{', '.join(EMITTED_SENTENCES)}")
        sentences.append(message.serialize())
    return b"".join(sentences)

