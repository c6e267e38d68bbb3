"""Fuzzing the wire: damaged GNSS messages and steering datagrams through the real loop.

:func:`fuzz_drive` runs :func:`hitchtrack.wire.loop.drive` on in-memory wires: a GNSS stream of
epochs of a robot driving the path, of which a fraction is damaged (bit flips, truncations,
fields deleted or replaced by NaN, huge or non-numeric values with a valid checksum, random
bytes, receiver restarts and time jumps; UBX NAV-PVT and NAV-RELPOSNED frames truncated,
flipped or reversed) and a board whose
reports are damaged the same way (AgOpenGPS frames or JSON). It counts what a robot must never
see: an exception, a command that is not finite or beyond the steering range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hitchtrack.runtime import Tracker
from hitchtrack.wire.gnss import GPS_UTC_LEAP_SECONDS, nmea_epoch
from hitchtrack.wire.loop import drive, robot_frame
from hitchtrack.wire.steering import (
    SteerCommand,
    SteerReport,
    decode_reports,
    encode_command,
    encode_report,
)

__all__ = ["FuzzResult", "damage", "fuzz_drive"]

_FIELD_VALUES = (b"", b"nan", b"NaN", b"inf", b"-inf", b"1e308", b"-1e400", b"99999999999",
                 b"x", b"-", b"4807.0.1", b"\xff\xfe")


@dataclass(frozen=True)
class FuzzResult:
    """What :func:`fuzz_drive` counted.

    Attributes
    ----------
    gnss_messages, steering_datagrams : int
        Messages fed (each possibly damaged).
    exceptions : int
        Exceptions out of the loop (0 expected).
    non_finite_commands : int
        Commands sent that were not finite (0 expected).
    out_of_range_commands : int
        Commands beyond the vehicle's steering range (0 expected).
    ticks : int
        Tracker steps run.
    statuses : dict
        Ticks per status.
    """

    gnss_messages: int
    steering_datagrams: int
    exceptions: int
    non_finite_commands: int
    out_of_range_commands: int
    ticks: int
    statuses: dict[str, int]


def _with_checksum(body: bytes) -> bytes:
    checksum = 0
    for byte in body:
        checksum ^= byte
    return b"$" + body + b"*" + f"{checksum:02X}".encode() + b"\r\n"


def damage(data: bytes, rng: np.random.Generator) -> bytes:
    """One random damage to a message (NMEA sentences keep a valid checksum half the time)."""
    kind = int(rng.integers(0, 8))
    if not data or kind == 0:
        return bytes(rng.integers(0, 256, int(rng.integers(0, 120)), dtype=np.uint8))
    if kind == 1:  # truncated
        return data[:int(rng.integers(0, len(data)))]
    if kind == 2:  # a flipped bit
        index = int(rng.integers(0, len(data)))
        return data[:index] + bytes([data[index] ^ (1 << int(rng.integers(0, 8)))]) + \
            data[index + 1:]
    if kind == 3:  # duplicated
        return data + data
    if data.startswith(b"$") and b"*" in data:
        sentences = data.split(b"\r\n")
        index = int(rng.integers(0, max(1, len(sentences) - 1)))
        body = sentences[index][1:].split(b"*")[0]
        fields = body.split(b",")
        position = int(rng.integers(1, len(fields))) if len(fields) > 1 else 0
        if kind == 4:  # a field replaced, the checksum recomputed
            fields[position] = _FIELD_VALUES[int(rng.integers(0, len(_FIELD_VALUES)))]
        elif kind == 5:  # fields missing
            fields = fields[:position]
        elif kind == 6:  # a time jump or a receiver restart (time back to 0)
            fields[1] = b"000000.00" if rng.random() < 0.5 else \
                f"{int(rng.integers(0, 24)):02d}{int(rng.integers(0, 60)):02d}00.00".encode()
        else:  # the checksum field wrong
            return b"$" + body + b"*ZZ\r\n"
        sentences[index] = _with_checksum(b",".join(fields))[:-2]
        return b"\r\n".join(sentences)
    return data[::-1] if kind % 2 else data[:len(data) // 2] + b"\x00" * 4


class _Stream:
    """GNSS input of datagrams held in memory."""

    datagram = True

    def __init__(self, chunks: list[bytes]) -> None:
        self._chunks = chunks
        self._index = 0
        self.finished = not chunks

    def read(self, timeout: float) -> list[bytes]:
        if self._index >= len(self._chunks):
            self.finished = True
            return []
        chunk = self._chunks[self._index]
        self._index += 1
        self.finished = self._index >= len(self._chunks)
        return [chunk]

    def close(self) -> None:
        """Nothing to release."""


class _Board:
    """Steering link whose reports are (damaged) datagrams; checks every command sent."""

    def __init__(self, protocol: str, datagrams: list[bytes], max_steering: float) -> None:
        self.protocol = protocol
        self._datagrams = datagrams
        self._index = 0
        self._limit = max_steering
        self.non_finite = 0
        self.out_of_range = 0
        self.sent = 0

    def send(self, command: SteerCommand) -> None:
        self.sent += 1
        if not math.isfinite(command.steering):
            self.non_finite += 1
        elif abs(command.steering) > self._limit + 1e-12:
            self.out_of_range += 1
        encode_command(self.protocol, command)

    def poll(self) -> list[SteerReport]:
        if self._index >= len(self._datagrams):
            return []
        data = self._datagrams[self._index]
        self._index += 1
        return decode_reports(self.protocol, data)


def _ubx_epoch(time: float, latitude: float, longitude: float, heading: float) -> bytes:
    """UBX NAV-PVT and NAV-RELPOSNED of one epoch (RTK fixed, 1 m/s), written by pyubx2."""
    from pyubx2 import GET, UBXMessage

    tow = round((time + GPS_UTC_LEAP_SECONDS) * 1000.0)
    pvt = UBXMessage("NAV", "NAV-PVT", GET, iTOW=tow, lat=latitude, lon=longitude, fixType=3,
                     gnssFixOk=1, carrSoln=2, hAcc=14, gSpeed=1000, headMot=heading)
    relative = UBXMessage("NAV", "NAV-RELPOSNED", GET, version=1, iTOW=tow,
                          relPosHeading=heading, relPosValid=1, relPosHeadingValid=1,
                          gnssFixOK=1, carrSoln=2)
    return pvt.serialize() + relative.serialize()


def fuzz_drive(tracker: Tracker, count: int, *, seed: int = 0, protocol: str = "aog-udp",
               damaged: float = 0.5) -> FuzzResult:
    """Feed ``count`` GNSS messages and ``count`` board datagrams, ``damaged`` of them damaged.

    Parameters
    ----------
    tracker : Tracker
        The loop's tracker.
    count : int
        Messages per input, ≥ 1.
    seed : int
        Seed of the damage.
    protocol : {"aog-udp", "udp-json"}
        The board's protocol.
    damaged : float
        Fraction of the messages damaged, in [0, 1].

    Returns
    -------
    FuzzResult
        The counts (exceptions, non-finite or out-of-range commands: 0 expected).
    """
    rng = np.random.default_rng(seed)
    path = tracker.path
    frame = robot_frame(path)
    kinds = (("PANDA",), ("GGA", "VTG", "HDT"), ("RMC", "THS"), ("PAOGI",))
    chunks: list[bytes] = []
    reports: list[bytes] = []
    # A robot driving the path at 1 m/s, 10 Hz, 5 cm off it (the compass heading ignores the
    # meridians' convergence: a fuzzer needs plausible values, not exact ones).
    s = (0.1 * np.arange(count)) % path.length
    x = np.array([path.position(value, float(rng.normal(0.0, 0.05))) for value in s])
    latitudes, longitudes = frame.to_geodetic(x[:, 0], x[:, 1])
    headings = (90.0 - np.degrees(np.asarray(path.heading_at(s), dtype=float))) % 360.0
    for k in range(count):
        latitude = float(np.atleast_1d(latitudes)[k])
        longitude = float(np.atleast_1d(longitudes)[k])
        if k % (len(kinds) + 1) == len(kinds):  # every fifth epoch from a u-blox receiver
            message = _ubx_epoch(43200.0 + 0.1 * k, latitude, longitude, float(headings[k]))
        else:
            message = nmea_epoch(kinds[k % (len(kinds) + 1)], 43200.0 + 0.1 * k, latitude,
                                 longitude, float(headings[k]), 1.0, 0.0,
                                 indicator=int(rng.choice([4, 4, 4, 5, 1, 0])))
        chunks.append(damage(message, rng) if rng.random() < damaged else message)
        report = encode_report(protocol, SteerReport(float(rng.uniform(-0.5, 0.5))))
        reports.append(damage(report, rng) if rng.random() < damaged else report)
    board = _Board(protocol, reports, tracker.vehicle.max_steering)
    exceptions = 0
    statuses: dict[str, int] = {}
    ticks = 0
    try:
        summary = drive(tracker, _Stream(chunks), board, frame=frame, handle_signals=False,
                        stop_at_end=False, max_time=max(60.0, 0.01 * count))
        ticks = summary.ticks
        statuses = dict(summary.statuses)
    except Exception:  # counted: the loop must never raise
        exceptions += 1
    return FuzzResult(count, count, exceptions, board.non_finite, board.out_of_range, ticks,
                      statuses)
