"""The steering board's wire formats: AgOpenGPS PGN 254 / 253 frames and a JSON datagram.

Pure encoding and decoding (no sockets): :func:`encode_command` / :func:`decode_commands` for
what the guidance computer sends, :func:`encode_report` / :func:`decode_reports` for what the
board answers. Decoders never raise: a datagram that is truncated, has a bad checksum or is
random bytes yields nothing, and a value that is not finite is never produced. The byte layout
is in ``docs/robot.md``.

AgOpenGPS frame: ``0x80 0x81 SOURCE PGN LENGTH PAYLOAD… CHECKSUM``, the checksum being the low
byte of the sum of the bytes from SOURCE through the last payload byte.
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass

__all__ = [
    "AOG_HEADER",
    "NO_IMU_HEADING",
    "NO_IMU_ROLL",
    "PGN_STEER_DATA",
    "PGN_STEER_REPORT",
    "SOURCE_BOARD",
    "SOURCE_GUIDANCE",
    "STEER_PROTOCOLS",
    "SteerCommand",
    "SteerReport",
    "aog_checksum",
    "aog_frame",
    "aog_frames",
    "decode_commands",
    "decode_reports",
    "encode_command",
    "encode_report",
]

#: The two header bytes of every AgOpenGPS frame.
AOG_HEADER = b"\x80\x81"
#: Source byte of frames sent by the guidance computer (AgOpenGPS / AgIO: 0x7F).
SOURCE_GUIDANCE = 0x7F
#: Source byte of frames sent by the steering board (AgOpenGPS's autosteer module: 0x7E).
SOURCE_BOARD = 0x7E
#: PGN 254 (0xFE), "steer data": speed, status, steer-angle set-point, cross-track error,
#: sections; guidance computer → board.
PGN_STEER_DATA = 0xFE
#: PGN 253 (0xFD), "from autosteer": measured wheel angle, IMU heading and roll, switches,
#: PWM; board → guidance computer.
PGN_STEER_REPORT = 0xFD
#: IMU heading value meaning "no IMU" in PGN 253 (AgOpenGPS's 9999).
NO_IMU_HEADING = 9999
#: IMU roll value meaning "no IMU" in PGN 253 (AgOpenGPS's 8888).
NO_IMU_ROLL = 8888
#: Wire protocols of the steering link: AgOpenGPS frames over UDP, or JSON datagrams.
STEER_PROTOCOLS = ("aog-udp", "udp-json")

_PAYLOAD_LENGTH = 8
_FRAME_LENGTH = 5 + _PAYLOAD_LENGTH + 1
_INT16 = 32767
_JSON_VERSION = 1
#: Largest JSON datagram read [bytes] (a longer one is not a steering message).
_MAX_JSON = 4096


@dataclass(frozen=True)
class SteerCommand:
    """What the guidance computer sends the steering board every tick (PGN 254).

    Parameters
    ----------
    steering : float
        Steer-angle set-point [rad], + left (the wire carries degrees × 100, + left too).
    engaged : bool
        Steering engaged (status 1); ``False`` (status 0) asks the board to release the
        steering and the robot to stop.
    speed : float
        Measured forward speed [m/s], ≥ 0 on the AgOpenGPS wire (km/h × 10).
    cross_track : float
        Cross-track error shown by the board [m], + left (the wire carries whole
        centimetres, clamped to ±127 cm).
    sections : int
        Section-control bits 1–16 (0 by default).
    seq : int
        Sequence number (JSON only; 0 on the AgOpenGPS wire).
    """

    steering: float
    engaged: bool = True
    speed: float = 0.0
    cross_track: float = 0.0
    sections: int = 0
    seq: int = 0

    def __post_init__(self) -> None:
        for name in ("steering", "speed", "cross_track"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f"SteerCommand.{name} must be a finite number, got {value!r}")
        if not 0 <= self.sections <= 0xFFFF:
            raise ValueError(f"SteerCommand.sections must be in [0, 65535], got {self.sections}")


@dataclass(frozen=True)
class SteerReport:
    """What the steering board answers (PGN 253).

    Parameters
    ----------
    steering : float
        Measured wheel angle [rad], + left.
    switches : int
        Switch byte (bit 0 work switch, bit 1 steer switch, as the board sends it).
    pwm : int
        Motor PWM shown by the board, 0–255.
    imu_heading : float or None
        IMU heading [deg clockwise from north], ``None`` when the board has no IMU.
    imu_roll : float or None
        IMU roll [deg], ``None`` when the board has no IMU.
    seq : int
        Sequence number (JSON only).
    """

    steering: float
    switches: int = 0
    pwm: int = 0
    imu_heading: float | None = None
    imu_roll: float | None = None
    seq: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.steering, bool) or not isinstance(self.steering, (int, float)) \
                or not math.isfinite(self.steering):
            raise ValueError(f"SteerReport.steering must be a finite number, "
                             f"got {self.steering!r}")


# -- AgOpenGPS framing ---------------------------------------------------------------------


def aog_checksum(body: bytes) -> int:
    """Low byte of the sum of ``body`` (the bytes from SOURCE through the payload).

    Examples
    --------
    >>> aog_checksum(bytes([0x7F, 0xFE, 8, 10, 0, 1, 0, 0, 0, 0, 0]))
    144
    """
    return sum(body) & 0xFF


def aog_frame(source: int, pgn: int, payload: bytes) -> bytes:
    """One AgOpenGPS frame: header, source, PGN, length, payload, checksum.

    Examples
    --------
    >>> aog_frame(0x7F, 0xFE, bytes(8)).hex(" ")
    '80 81 7f fe 08 00 00 00 00 00 00 00 00 85'
    """
    if not (0 <= source <= 255 and 0 <= pgn <= 255 and len(payload) <= 255):
        raise ValueError("source, PGN and payload length must each fit in a byte")
    body = bytes([source, pgn, len(payload)]) + payload
    return AOG_HEADER + body + bytes([aog_checksum(body)])


def aog_frames(data: bytes) -> list[tuple[int, int, bytes]]:
    """The valid frames in ``data`` as (source, PGN, payload); never raises.

    Scans for the header, checks the length and the checksum; bytes that do not form a valid
    frame are skipped (so a datagram holding several frames, or garbage around one, is read).
    """
    frames: list[tuple[int, int, bytes]] = []
    if not isinstance(data, (bytes, bytearray, memoryview)):
        return frames
    data = bytes(data)
    start = data.find(AOG_HEADER)
    while 0 <= start and start + 6 <= len(data):
        length = data[start + 4]
        end = start + 5 + length
        if end < len(data):
            body = data[start + 2:end]
            if data[end] == aog_checksum(body):
                frames.append((data[start + 2], data[start + 3], data[start + 5:end]))
                start = data.find(AOG_HEADER, end + 1)
                continue
        start = data.find(AOG_HEADER, start + 1)
    return frames


def _clamped(value: float, low: int, high: int) -> int:
    """``value`` rounded into [low, high] (clamped first: a huge float must not overflow)."""
    return round(max(float(low), min(float(high), value)))


def _int16(value: float) -> int:
    return _clamped(value, -_INT16, _INT16)


def _aog_command(command: SteerCommand) -> bytes:
    speed = _clamped(abs(command.speed) * 36.0, 0, 0xFFFF)
    angle = _int16(math.degrees(command.steering) * 100.0) if command.engaged else 0
    xte = _clamped(command.cross_track * 100.0, -127, 127)
    payload = struct.pack("<HBhbBB", speed, 1 if command.engaged else 0, angle, xte,
                          command.sections & 0xFF, command.sections >> 8)
    return aog_frame(SOURCE_GUIDANCE, PGN_STEER_DATA, payload)


def _aog_report(report: SteerReport) -> bytes:
    heading = (NO_IMU_HEADING if report.imu_heading is None or not math.isfinite(
        report.imu_heading) else _clamped((report.imu_heading % 360.0) * 10.0, 0, 3599))
    roll = (NO_IMU_ROLL if report.imu_roll is None or not math.isfinite(report.imu_roll)
            else _int16(report.imu_roll * 10.0))
    payload = struct.pack("<hHhBB", _int16(math.degrees(report.steering) * 100.0), heading,
                          roll, report.switches & 0xFF, _clamped(report.pwm, 0, 255))
    return aog_frame(SOURCE_BOARD, PGN_STEER_REPORT, payload)


# -- JSON datagrams ------------------------------------------------------------------------


def _json_bytes(message: dict[str, object]) -> bytes:
    return json.dumps(message, allow_nan=False, separators=(",", ":")).encode()


def _json_message(data: bytes, kind: str) -> dict[str, object] | None:
    if not isinstance(data, (bytes, bytearray)) or len(data) > _MAX_JSON:
        return None
    try:
        message = json.loads(bytes(data).decode("utf-8"),
                             parse_constant=lambda name: math.nan)
    except (ValueError, UnicodeDecodeError, RecursionError):
        return None
    if not isinstance(message, dict) or message.get("type") != kind:
        return None
    return message


def _finite(message: dict[str, object], key: str, default: float | None = None) -> float | None:
    value = message.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    try:
        number = float(value)
    except OverflowError:  # a huge JSON integer
        return math.nan
    return number if math.isfinite(number) else math.nan


def _integer(message: dict[str, object], key: str, low: int, high: int) -> int:
    value = message.get(key, 0)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        return 0
    return value


# -- the public codecs ---------------------------------------------------------------------


def _check_protocol(protocol: str) -> None:
    if protocol not in STEER_PROTOCOLS:
        raise ValueError(f"unknown steering protocol {protocol!r}; choose one of "
                         f"{', '.join(STEER_PROTOCOLS)}")


def encode_command(protocol: str, command: SteerCommand) -> bytes:
    """The datagram of ``command`` in ``protocol`` (:data:`STEER_PROTOCOLS`).

    Examples
    --------
    >>> encode_command("aog-udp", SteerCommand(math.radians(-1.5), speed=1.0)).hex(" ")
    '80 81 7f fe 08 24 00 01 6a ff 00 00 00 13'
    >>> encode_command("udp-json", SteerCommand(0.01, seq=3))
    b'{"type":"steer","v":1,"seq":3,"steering":0.01,"engaged":true,"speed":0.0,\
"cross_track":0.0,"sections":0}'
    """
    _check_protocol(protocol)
    if protocol == "aog-udp":
        return _aog_command(command)
    return _json_bytes({"type": "steer", "v": _JSON_VERSION, "seq": command.seq,
                        "steering": float(command.steering), "engaged": command.engaged,
                        "speed": float(command.speed),
                        "cross_track": float(command.cross_track),
                        "sections": command.sections})


def encode_report(protocol: str, report: SteerReport) -> bytes:
    """The datagram of ``report`` in ``protocol`` (:data:`STEER_PROTOCOLS`).

    Examples
    --------
    >>> encode_report("aog-udp", SteerReport(math.radians(2.0), switches=2)).hex(" ")
    '80 81 7e fd 08 c8 00 0f 27 b8 22 02 00 5d'
    """
    _check_protocol(protocol)
    if protocol == "aog-udp":
        return _aog_report(report)
    message: dict[str, object] = {"type": "report", "v": _JSON_VERSION, "seq": report.seq,
                                  "steering": float(report.steering),
                                  "switches": report.switches, "pwm": report.pwm}
    if report.imu_heading is not None and math.isfinite(report.imu_heading):
        message["imu_heading"] = float(report.imu_heading)
    if report.imu_roll is not None and math.isfinite(report.imu_roll):
        message["imu_roll"] = float(report.imu_roll)
    return _json_bytes(message)


def decode_commands(protocol: str, data: bytes) -> list[SteerCommand]:
    """The steering commands in one datagram (none if it is not valid); never raises."""
    _check_protocol(protocol)
    commands: list[SteerCommand] = []
    if protocol == "aog-udp":
        for _source, pgn, payload in aog_frames(data):
            if pgn != PGN_STEER_DATA or len(payload) != _PAYLOAD_LENGTH:
                continue
            speed, status, angle, xte, low, high = struct.unpack("<HBhbBB", payload)
            commands.append(SteerCommand(math.radians(angle / 100.0), engaged=status == 1,
                                         speed=speed / 36.0, cross_track=xte / 100.0,
                                         sections=low | (high << 8)))
        return commands
    message = _json_message(data, "steer")
    if message is None:
        return commands
    values = [_finite(message, key, 0.0) for key in ("steering", "speed", "cross_track")]
    engaged = message.get("engaged")
    if not isinstance(engaged, bool) or not all(
            value is not None and math.isfinite(value) for value in values):
        return commands
    steering, speed, cross_track = (float(value) for value in values)  # type: ignore[arg-type]
    commands.append(SteerCommand(steering, engaged=engaged, speed=speed,
                                 cross_track=cross_track,
                                 sections=_integer(message, "sections", 0, 0xFFFF),
                                 seq=_integer(message, "seq", 0, 2 ** 63)))
    return commands


def decode_reports(protocol: str, data: bytes) -> list[SteerReport]:
    """The board reports in one datagram (none if it is not valid); never raises."""
    _check_protocol(protocol)
    reports: list[SteerReport] = []
    if protocol == "aog-udp":
        for _source, pgn, payload in aog_frames(data):
            if pgn != PGN_STEER_REPORT or len(payload) != _PAYLOAD_LENGTH:
                continue
            angle, heading, roll, switches, pwm = struct.unpack("<hHhBB", payload)
            reports.append(SteerReport(
                math.radians(angle / 100.0), switches=switches, pwm=pwm,
                imu_heading=None if heading == NO_IMU_HEADING or heading > 3599
                else heading / 10.0,
                imu_roll=None if roll == NO_IMU_ROLL else roll / 10.0))
        return reports
    message = _json_message(data, "report")
    if message is None:
        return reports
    steering = _finite(message, "steering")
    if steering is None or not math.isfinite(steering):
        return reports
    heading = _finite(message, "imu_heading")
    roll = _finite(message, "imu_roll")
    reports.append(SteerReport(
        steering, switches=_integer(message, "switches", 0, 255),
        pwm=_integer(message, "pwm", 0, 255),
        imu_heading=heading if heading is not None and math.isfinite(heading) else None,
        imu_roll=roll if roll is not None and math.isfinite(roll) else None,
        seq=_integer(message, "seq", 0, 2 ** 63)))
    return reports
