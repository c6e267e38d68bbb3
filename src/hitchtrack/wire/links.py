"""The robot's wires: URLs, GNSS inputs and outputs, the steering link, a lossy-wire model.

URLs (``docs/robot.md``):

* GNSS: ``udp://HOST:PORT`` (datagrams; ``drive`` listens there, ``robot-sim`` sends there),
  ``serial:///dev/ttyX?baud=115200`` (a serial port, read with pyserial) and
  ``file://LOG.nmea?speed=1`` (a recorded stream: ``drive`` replays it at its recorded pace,
  ``speed=0`` as fast as possible; ``robot-sim`` writes it).
* Steering: ``aog-udp://HOST:PORT`` (AgOpenGPS PGN 254 / 253) or ``udp-json://HOST:PORT``
  (JSON datagrams): the steering board's address; the board answers the sender.

Every read takes a timeout and every loop here is bounded; nothing blocks forever.
"""

from __future__ import annotations

import os
import select
import socket
import time
import urllib.parse
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.wire.gnss import GnssDecoder
from hitchtrack.wire.steering import (
    STEER_PROTOCOLS,
    SteerCommand,
    SteerReport,
    decode_commands,
    decode_reports,
    encode_command,
    encode_report,
)

__all__ = [
    "DEFAULT_BAUD",
    "GNSS_SCHEMES",
    "MAX_DATAGRAM",
    "MAX_DRAIN",
    "MAX_REPLAY_GAP",
    "Endpoint",
    "FileGnssInput",
    "FileGnssOutput",
    "Impairment",
    "SerialGnssInput",
    "SerialGnssOutput",
    "SteerClient",
    "SteerServer",
    "UdpGnssInput",
    "UdpGnssOutput",
    "open_gnss_input",
    "open_gnss_output",
    "parse_url",
]

#: GNSS URL schemes.
GNSS_SCHEMES = ("udp", "serial", "file")
#: Baud rate of a serial URL without ``?baud=``.
DEFAULT_BAUD = 115200
#: Largest datagram read [bytes].
MAX_DATAGRAM = 65535
#: Most datagrams read by one non-blocking drain (bounds every receive loop).
MAX_DRAIN = 1000
#: Largest gap between two recorded epochs kept in a replay [s]: a longer one, or a time that
#: goes back, is a jump in the recording, replayed at once.
MAX_REPLAY_GAP = 5.0
#: Most bytes read from a serial port or a file per call.
_MAX_READ = 65536


@dataclass(frozen=True)
class Endpoint:
    """A parsed URL.

    Attributes
    ----------
    scheme : str
        ``udp``, ``serial``, ``file``, ``aog-udp`` or ``udp-json``.
    host : str
        Host of a UDP URL (``127.0.0.1`` when omitted), ``""`` otherwise.
    port : int
        Port of a UDP URL, 0 otherwise.
    path : str
        Device or file of a serial or file URL.
    options : dict
        The query (``baud``, ``speed``).
    """

    scheme: str
    host: str = ""
    port: int = 0
    path: str = ""
    options: dict[str, str] = field(default_factory=dict)

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) of a UDP endpoint."""
        return self.host, self.port


def parse_url(text: str, schemes: tuple[str, ...]) -> Endpoint:
    """Parse a GNSS or steering URL, allowing ``schemes``.

    Raises
    ------
    ValueError
        For another scheme, a UDP URL without a port, or an unknown option.

    Examples
    --------
    >>> parse_url("udp://127.0.0.1:9999", GNSS_SCHEMES).address
    ('127.0.0.1', 9999)
    >>> parse_url("serial:///dev/ttyUSB0?baud=38400", GNSS_SCHEMES).options
    {'baud': '38400'}
    """
    if not isinstance(text, str) or "://" not in text:
        raise ValueError(f"expected a URL such as {schemes[0]}://..., got {text!r}")
    parsed = urllib.parse.urlsplit(text)
    scheme = parsed.scheme.lower()
    if scheme not in schemes:
        raise ValueError(f"{text!r}: the scheme must be one of {', '.join(schemes)}")
    query = dict(urllib.parse.parse_qsl(parsed.query, keep_blank_values=True))
    allowed = {"serial": {"baud"}, "file": {"speed"}, "aog-udp": {"listen"},
               "udp-json": {"listen"}}.get(scheme, set())
    unknown = sorted(set(query) - allowed)
    if unknown:
        raise ValueError(f"{text!r}: unknown option(s) {', '.join(unknown)}"
                         + (f"; allowed: {', '.join(sorted(allowed))}" if allowed else ""))
    if scheme in ("serial", "file"):
        path = urllib.parse.unquote(parsed.netloc + parsed.path)
        if not path:
            raise ValueError(f"{text!r}: no device or file")
        return Endpoint(scheme, path=path, options=query)
    try:
        port = parsed.port
    except ValueError:
        port = None
    if not port:
        raise ValueError(f"{text!r}: a UDP URL needs HOST:PORT with a port in 1-65535")
    return Endpoint(scheme, host=parsed.hostname or "127.0.0.1", port=port, options=query)


def _baud(endpoint: Endpoint) -> int:
    text = endpoint.options.get("baud", str(DEFAULT_BAUD))
    try:
        baud = int(text)
    except ValueError:
        raise ValueError(f"serial baud rate must be a whole number, got {text!r}") from None
    require_range("serial", "baud", baud, low=50, high=10_000_000)
    return baud


def _wait_readable(handle: Any, timeout: float) -> bool:
    try:
        readable, _, _ = select.select([handle], [], [], max(0.0, timeout))
    except (OSError, ValueError):
        return False
    return bool(readable)


# -- GNSS inputs (drive) ---------------------------------------------------------------------


class UdpGnssInput:
    """NMEA / UBX datagrams received on ``host:port`` (bound there)."""

    datagram = True

    def __init__(self, host: str, port: int) -> None:
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.socket.bind((host, port))
        self.socket.setblocking(False)
        self.finished = False

    def read(self, timeout: float) -> list[bytes]:
        """The datagrams received within ``timeout`` [s] (at most :data:`MAX_DRAIN`)."""
        chunks: list[bytes] = []
        if not _wait_readable(self.socket, timeout):
            return chunks
        for _ in range(MAX_DRAIN):
            try:
                chunks.append(self.socket.recv(MAX_DATAGRAM))
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. an ICMP error reported on the socket
                break
        return chunks

    def close(self) -> None:
        """Close the socket."""
        self.socket.close()


class SerialGnssInput:
    """A serial port read with pyserial (``serial:///dev/ttyX?baud=N``)."""

    datagram = False

    def __init__(self, device: str, baud: int = DEFAULT_BAUD) -> None:
        import serial

        self.port = serial.Serial(device, baud, timeout=0)
        self.finished = False

    def read(self, timeout: float) -> list[bytes]:
        """The bytes that arrived within ``timeout`` [s]."""
        if not _wait_readable(self.port, timeout):
            return []
        try:
            data = self.port.read(_MAX_READ)
        except Exception:  # pyserial's SerialException: the device went away
            self.finished = True
            return []
        return [data] if data else []

    def close(self) -> None:
        """Close the port."""
        self.port.close()


class FileGnssInput:
    """A recorded NMEA / UBX stream replayed at its recorded pace (``speed`` × real time).

    Parameters
    ----------
    path : str
        The file.
    speed : float
        Replay speed (1: as recorded; 0: as fast as possible), ≥ 0.
    """

    datagram = False

    def __init__(self, path: str, speed: float = 1.0) -> None:
        require_range("file", "speed", speed, low=0.0, high=1e6)
        with open(path, "rb") as stream:
            self._lines = stream.read().splitlines(keepends=True)
        self._speed = speed
        self._index = 0
        self._decoder = GnssDecoder()
        self._first: float | None = None
        self._offset = 0.0
        self._started = time.monotonic()
        self.finished = not self._lines

    def _due(self, line: bytes) -> float:
        """Wall time at which ``line`` is due (now for lines without a time)."""
        if self._speed == 0.0:
            return 0.0
        readings = self._decoder.feed(line, final=True)
        times = [reading.time for reading in readings if reading.time == reading.time]
        if not times:
            return 0.0
        offset = (times[0] - self._first) % 86400.0 if self._first is not None else 0.0
        if self._first is None or offset - self._offset > MAX_REPLAY_GAP or \
                offset < self._offset:
            # The first time, or a jump in the recording (a receiver restart, a time jump):
            # replay on from here.
            self._first = times[0]
            self._started = time.monotonic()
            offset = 0.0
        self._offset = offset
        return self._started + offset / self._speed

    def read(self, timeout: float) -> list[bytes]:
        """The next lines due within ``timeout`` [s] (sleeps until they are due)."""
        chunks: list[bytes] = []
        deadline = time.monotonic() + timeout
        while self._index < len(self._lines) and len(chunks) < MAX_DRAIN:
            line = self._lines[self._index]
            due = self._due(line)
            now = time.monotonic()
            if due > deadline:
                time.sleep(max(0.0, deadline - now))
                break
            if due > now:
                time.sleep(due - now)
            chunks.append(line)
            self._index += 1
        self.finished = self._index >= len(self._lines)
        return chunks

    def close(self) -> None:
        """Nothing to release."""


def open_gnss_input(url: str) -> UdpGnssInput | SerialGnssInput | FileGnssInput:
    """The GNSS input of a URL (:data:`GNSS_SCHEMES`), for ``drive``."""
    endpoint = parse_url(url, GNSS_SCHEMES)
    if endpoint.scheme == "udp":
        return UdpGnssInput(endpoint.host, endpoint.port)
    if endpoint.scheme == "serial":
        return SerialGnssInput(endpoint.path, _baud(endpoint))
    text = endpoint.options.get("speed", "1")
    try:
        speed = float(text)
    except ValueError:
        raise ValueError(f"file replay speed must be a number, got {text!r}") from None
    return FileGnssInput(endpoint.path, speed)


# -- GNSS outputs (robot-sim) ----------------------------------------------------------------


class UdpGnssOutput:
    """Send each epoch's sentences as one datagram to ``host:port``."""

    def __init__(self, host: str, port: int, impairment: Impairment | None = None) -> None:
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.address = (host, port)
        self.impairment = impairment

    def send(self, data: bytes) -> None:
        """Send one datagram (an unreachable receiver is not an error: UDP)."""
        for datagram in (self.impairment.apply(data) if self.impairment else (data,)):
            try:
                self.socket.sendto(datagram, self.address)
            except OSError:
                pass

    def close(self) -> None:
        """Close the socket."""
        self.socket.close()


class SerialGnssOutput:
    """Write the sentences to a serial port (pyserial) or to an open descriptor (a pty)."""

    def __init__(self, device: str | None = None, baud: int = DEFAULT_BAUD, *,
                 fd: int | None = None) -> None:
        self._fd = fd
        self.port = None
        if fd is None:
            import serial

            self.port = serial.Serial(device, baud, timeout=0, write_timeout=1.0)

    def send(self, data: bytes) -> None:
        """Write the bytes (a full or vanished port drops them)."""
        try:
            if self.port is not None:
                self.port.write(data)
            elif self._fd is not None:
                os.write(self._fd, data)
        except Exception:  # pyserial's timeouts, a closed pty
            pass

    def close(self) -> None:
        """Close the port (a descriptor given is left to its owner)."""
        if self.port is not None:
            self.port.close()


class FileGnssOutput:
    """Record the sentences to a file (a stream ``drive`` can replay with ``file://``)."""

    def __init__(self, path: str) -> None:
        self.stream = open(path, "wb")

    def send(self, data: bytes) -> None:
        """Append the bytes."""
        self.stream.write(data)

    def close(self) -> None:
        """Close the file."""
        self.stream.close()


def open_gnss_output(url: str) -> UdpGnssOutput | SerialGnssOutput | FileGnssOutput:
    """The GNSS output of a URL (:data:`GNSS_SCHEMES`), for ``robot-sim``."""
    endpoint = parse_url(url, GNSS_SCHEMES)
    if endpoint.scheme == "udp":
        return UdpGnssOutput(endpoint.host, endpoint.port)
    if endpoint.scheme == "serial":
        return SerialGnssOutput(endpoint.path, _baud(endpoint))
    if endpoint.options:
        raise ValueError(f"{url!r}: robot-sim writes the file; it takes no options")
    return FileGnssOutput(endpoint.path)


# -- the steering link -------------------------------------------------------------------------


class SteerClient:
    """The guidance computer's end of the steering link: commands out, reports in.

    Parameters
    ----------
    url : str
        ``aog-udp://HOST:PORT`` or ``udp-json://HOST:PORT``: the board's address. The reports
        are read on the port the commands leave from: an ephemeral one, or the one of
        ``?listen=PORT`` (a board that sends its reports to a fixed port, as AgOpenGPS boards
        send to 9999).
    """

    def __init__(self, url: str) -> None:
        endpoint = parse_url(url, STEER_PROTOCOLS)
        self.protocol = endpoint.scheme
        self.address = endpoint.address
        text = endpoint.options.get("listen", "0")
        try:
            listen = int(text)
        except ValueError:
            raise ValueError(f"{url!r}: listen must be a port number, got {text!r}") from None
        require_range("steering link", "listen", listen, low=0, high=65535)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if listen:
            self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        self.socket.bind(("127.0.0.1" if endpoint.host.startswith("127.") else "", listen))
        self.socket.setblocking(False)
        self.rejected = 0

    def send(self, command: SteerCommand) -> None:
        """Send one command datagram."""
        try:
            self.socket.sendto(encode_command(self.protocol, command), self.address)
        except OSError:
            pass

    def poll(self) -> list[SteerReport]:
        """Every report waiting (non-blocking, at most :data:`MAX_DRAIN` datagrams)."""
        reports: list[SteerReport] = []
        for _ in range(MAX_DRAIN):
            try:
                data = self.socket.recv(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ICMP port unreachable: the board is not there (yet)
                continue
            found = decode_reports(self.protocol, data)
            if not found:
                self.rejected += 1
            reports.extend(found)
        return reports

    def close(self) -> None:
        """Close the socket."""
        self.socket.close()


class SteerServer:
    """The steering board's end: listens on its address, answers the sender.

    Parameters
    ----------
    url : str
        ``aog-udp://HOST:PORT`` or ``udp-json://HOST:PORT``.
    impair_in, impair_out : Impairment, optional
        What the wire does to the commands received and to the reports sent.
    """

    def __init__(self, url: str, *, impair_in: Impairment | None = None,
                 impair_out: Impairment | None = None) -> None:
        endpoint = parse_url(url, STEER_PROTOCOLS)
        if endpoint.options:
            raise ValueError(f"{url!r}: the board's end takes no options")
        self.protocol = endpoint.scheme
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.socket.bind(endpoint.address)
        self.socket.setblocking(False)
        self.impair_in = impair_in
        self.impair_out = impair_out
        #: Where the last valid command came from (the guidance computer).
        self.peer: tuple[str, int] | None = None
        self.rejected = 0

    def receive(self, timeout: float) -> list[tuple[SteerCommand, float]]:
        """The commands received within ``timeout`` [s], with their arrival times.

        Returns as soon as at least one datagram arrived (then drains what is waiting).
        """
        commands: list[tuple[SteerCommand, float]] = []
        if not _wait_readable(self.socket, timeout):
            return commands
        for _ in range(MAX_DRAIN):
            try:
                data, sender = self.socket.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                continue
            arrived = time.perf_counter()
            for datagram in (self.impair_in.apply(data) if self.impair_in else (data,)):
                found = decode_commands(self.protocol, datagram)
                if not found:
                    self.rejected += 1
                    continue
                self.peer = sender
                commands.extend((command, arrived) for command in found)
        return commands

    def send_raw(self, data: bytes) -> None:
        """Send a datagram to the guidance computer (once it has been heard)."""
        if self.peer is None:
            return
        for datagram in (self.impair_out.apply(data) if self.impair_out else (data,)):
            try:
                self.socket.sendto(datagram, self.peer)
            except OSError:
                pass

    def report(self, report: SteerReport) -> bytes:
        """The datagram of ``report`` in this link's protocol."""
        return encode_report(self.protocol, report)

    def close(self) -> None:
        """Close the socket."""
        self.socket.close()


# -- a lossy wire ------------------------------------------------------------------------------


@dataclass
class Impairment:
    """What a bad wire does to datagrams: loss, duplication, reordering, corruption.

    Parameters
    ----------
    loss : float
        Probability that a datagram is lost, in [0, 1].
    duplicate : float
        Probability that it is sent twice.
    reorder : float
        Probability that it is held back and sent after the next one.
    truncate : float
        Probability that it is cut at a random length.
    corrupt : float
        Probability that one random byte is changed (a bad checksum).
    seed : int
        Seed of the draws.
    """

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    truncate: float = 0.0
    corrupt: float = 0.0
    seed: int = 0
    _held: bytes | None = None

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "reorder", "truncate", "corrupt"):
            require_range("Impairment", name, getattr(self, name), low=0.0, high=1.0)
        self._rng = np.random.default_rng(self.seed)

    def apply(self, datagram: bytes) -> list[bytes]:
        """The datagrams to send now in place of ``datagram`` (0, 1, 2 or 3)."""
        rng = self._rng
        out: list[bytes] = []
        if rng.random() >= self.loss:
            data = datagram
            if data and rng.random() < self.truncate:
                data = data[:int(rng.integers(0, len(data)))]
            if data and rng.random() < self.corrupt:
                index = int(rng.integers(0, len(data)))
                data = data[:index] + bytes([(data[index] + 1 + int(rng.integers(0, 255)))
                                             % 256]) + data[index + 1:]
            if self._held is None and rng.random() < self.reorder:
                self._held = data
            else:
                out.append(data)
                if rng.random() < self.duplicate:
                    out.append(data)
        if self._held is not None and out:
            out.append(self._held)
            self._held = None
        return out
