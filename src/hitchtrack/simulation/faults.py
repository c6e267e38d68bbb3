"""Sensor faults between the true plant and the tracker.

GNSS dropouts, outliers, a low or jittery update rate, latency, a heading bias, a stuck
steering sensor. A fault is a frozen dataclass of its parameters and of the time window
where it acts (``start`` [s], ``duration`` [s], ``None`` = until the end of the run).
:class:`FaultInjector` applies a list of them, in order, to each tick's :class:`Reading` (what
the GNSS receiver and the steering sensor say); :func:`parse_fault` reads the CLI's
``--fault NAME[:key=value,...]``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from hitchtrack._validation import from_mapping, require_range

__all__ = [
    "FAULTS",
    "Fault",
    "FaultInjector",
    "GnssDropout",
    "GnssLatency",
    "GnssOutliers",
    "GnssRate",
    "HeadingBias",
    "Reading",
    "StuckSteering",
    "parse_fault",
]


class Reading(NamedTuple):
    """What the sensors give the tracker at one tick.

    Attributes
    ----------
    x, y : float
        GNSS position of the rear-axle centre [m] (NaN when the receiver has none).
    heading : float
        GNSS heading [rad].
    steering : float
        Steering-angle sensor [rad].
    fix_time : float
        When the position was measured [s].
    quality : str
        Fix quality (:data:`hitchtrack.runtime.FIX_QUALITIES`).
    """

    x: float
    y: float
    heading: float
    steering: float
    fix_time: float
    quality: str


@dataclass(frozen=True, kw_only=True)
class _Window:
    """The time window of a fault."""

    start: float = 0.0
    duration: float | None = None

    def _check_window(self) -> None:
        owner = type(self).__name__
        require_range(owner, "start", self.start, low=0.0, high=1e6, unit="s")
        if self.duration is not None:
            require_range(owner, "duration", self.duration, low=0.0, high=1e6,
                          low_inclusive=False, unit="s")

    @property
    def end(self) -> float:
        """End of the window [s] (inf when it lasts until the end of the run)."""
        return math.inf if self.duration is None else self.start + self.duration

    def active(self, t: float) -> bool:
        """Whether the fault acts at time ``t`` [s]."""
        return self.start <= t < self.end

    def label(self) -> str:
        """A short description for tables, e.g. ``"dropout 2 s at 25 s"``."""
        raise NotImplementedError  # pragma: no cover - every fault defines it

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """The reading as the faulty sensor gives it at ``t`` [s] (``memory``: the run's state)."""
        raise NotImplementedError  # pragma: no cover - every fault defines it

    def _span(self) -> str:
        if self.duration is None:
            return f"from {self.start:g} s"
        return f"{self.start:g}-{self.end:g} s"


@dataclass(frozen=True, kw_only=True)
class GnssDropout(_Window):
    """No GNSS position (fix quality ``"none"``, NaN position and heading) during the window.

    Parameters
    ----------
    start : float
        Start of the dropout [s], ≥ 0.
    duration : float or None
        Length of the dropout [s], > 0 (2 s by default).
    """

    duration: float | None = 2.0

    def __post_init__(self) -> None:
        self._check_window()

    def label(self) -> str:
        """Short description."""
        return f"dropout {self._span()}"

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """No position during the window."""
        if not self.active(t):
            return reading
        return reading._replace(x=math.nan, y=math.nan, heading=math.nan, quality="none")


@dataclass(frozen=True, kw_only=True)
class GnssOutliers(_Window):
    """Position jumps of ``magnitude`` in a random direction, at ``rate`` per second.

    The receiver does not flag them (the fix quality stays good): the tracker must reject
    them by itself.

    Parameters
    ----------
    rate : float
        Mean number of outliers per second [1/s], > 0 (each tick is an outlier with
        probability rate × tick period).
    magnitude : float
        Size of each jump [m], > 0.
    start, duration : float, float or None
        The window [s].
    """

    rate: float = 0.5
    magnitude: float = 1.0

    def __post_init__(self) -> None:
        self._check_window()
        require_range(type(self).__name__, "rate", self.rate, low=0.0, high=1e3,
                      low_inclusive=False, unit="1/s")
        require_range(type(self).__name__, "magnitude", self.magnitude, low=0.0, high=1e4,
                      low_inclusive=False, unit="m")

    def label(self) -> str:
        """Short description."""
        return f"outliers {self.magnitude:g} m at {self.rate:g}/s {self._span()}"

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """Jump with probability rate × (time since the previous tick)."""
        previous = memory.get("outliers_t", t)
        memory["outliers_t"] = t
        if not self.active(t) or rng.random() >= self.rate * max(t - previous, 0.0):
            return reading
        angle = rng.uniform(-math.pi, math.pi)
        return reading._replace(x=reading.x + self.magnitude * math.cos(angle),
                                y=reading.y + self.magnitude * math.sin(angle))


@dataclass(frozen=True, kw_only=True)
class GnssRate(_Window):
    """Fixes at a lower, possibly jittery, rate: between two fixes the last one is repeated.

    Parameters
    ----------
    rate : float
        Fix rate [Hz], > 0 (below the control rate to matter).
    jitter : float
        Standard deviation of the interval between fixes [s], ≥ 0 (each interval is
        1/rate + N(0, jitter²), at least 10 ms).
    start, duration : float, float or None
        The window [s].
    """

    rate: float = 2.0
    jitter: float = 0.0

    def __post_init__(self) -> None:
        self._check_window()
        require_range(type(self).__name__, "rate", self.rate, low=0.0, high=1e3,
                      low_inclusive=False, unit="Hz")
        require_range(type(self).__name__, "jitter", self.jitter, low=0.0, high=10.0, unit="s")

    def label(self) -> str:
        """Short description."""
        jitter = f" ± {self.jitter:g} s" if self.jitter else ""
        return f"{self.rate:g} Hz fixes{jitter} {self._span()}"

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """The latest fix whose (jittered) arrival time has passed."""
        if not self.active(t):
            memory.pop("rate_last", None)
            return reading
        last = memory.get("rate_last")
        if last is None or t >= memory["rate_next"]:
            interval = 1.0 / self.rate + (self.jitter * rng.standard_normal()
                                          if self.jitter else 0.0)
            memory["rate_next"] = t + max(interval, 0.01)
            memory["rate_last"] = reading
            return reading
        return last._replace(steering=reading.steering)


@dataclass(frozen=True, kw_only=True)
class GnssLatency(_Window):
    """The position and heading arrive ``delay`` late (their fix time says when they were taken).

    Parameters
    ----------
    delay : float
        Latency [s], ≥ 0 (0.2 s by default).
    start, duration : float, float or None
        The window [s].
    """

    delay: float = 0.2

    def __post_init__(self) -> None:
        self._check_window()
        require_range(type(self).__name__, "delay", self.delay, low=0.0, high=10.0, unit="s")

    def label(self) -> str:
        """Short description."""
        return f"latency {self.delay * 1e3:g} ms {self._span()}"

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """The newest reading taken at least ``delay`` ago."""
        history: deque[tuple[float, Reading]] = memory.setdefault("latency", deque())
        history.append((t, reading))
        while len(history) > 1 and history[1][0] <= t - self.delay + 1e-9:
            history.popleft()
        if not self.active(t):
            return reading
        old = history[0][1]
        return old._replace(steering=reading.steering)


@dataclass(frozen=True, kw_only=True)
class HeadingBias(_Window):
    """A constant error on the GNSS heading (a misaligned dual antenna).

    Parameters
    ----------
    bias : float
        Added to the heading [rad], in [−0.5, 0.5] (0.02 rad ≈ 1.1° by default).
    start, duration : float, float or None
        The window [s].
    """

    bias: float = 0.02

    def __post_init__(self) -> None:
        self._check_window()
        require_range(type(self).__name__, "bias", self.bias, low=-0.5, high=0.5, unit="rad")

    def label(self) -> str:
        """Short description."""
        return f"heading bias {self.bias:g} rad {self._span()}"

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """Heading plus the bias during the window."""
        if not self.active(t):
            return reading
        return reading._replace(heading=reading.heading + self.bias)


@dataclass(frozen=True, kw_only=True)
class StuckSteering(_Window):
    """The steering-angle sensor keeps its value of the window's start.

    Parameters
    ----------
    start : float
        When the sensor sticks [s], ≥ 0.
    duration : float or None
        How long [s], > 0 (5 s by default).
    """

    duration: float | None = 5.0

    def __post_init__(self) -> None:
        self._check_window()

    def label(self) -> str:
        """Short description."""
        return f"stuck steering sensor {self._span()}"

    def apply(self, reading: Reading, t: float, rng: np.random.Generator,
              memory: dict[str, Any]) -> Reading:
        """The steering of the first tick of the window, during the window."""
        if not self.active(t):
            memory.pop("stuck", None)
            return reading
        stuck = memory.setdefault("stuck", reading.steering)
        return reading._replace(steering=stuck)


#: A sensor fault (any of the dataclasses above).
Fault = GnssDropout | GnssOutliers | GnssRate | GnssLatency | HeadingBias | StuckSteering

#: CLI names of the faults.
FAULTS: dict[str, type] = {
    "dropout": GnssDropout,
    "outliers": GnssOutliers,
    "rate": GnssRate,
    "latency": GnssLatency,
    "heading-bias": HeadingBias,
    "stuck-steering": StuckSteering,
}


class FaultInjector:
    """Applies faults, in order, to the readings of one run (holds the run's fault state).

    Parameters
    ----------
    faults : sequence of Fault
        The faults.
    seed : int
        Seed of the random faults (outliers, jitter).
    """

    def __init__(self, faults: tuple[Fault, ...] | list[Fault], seed: int = 0) -> None:
        for fault in faults:
            if not isinstance(fault, tuple(FAULTS.values())):
                raise TypeError(f"not a fault: {fault!r}; use one of "
                                f"{[kind.__name__ for kind in FAULTS.values()]}")
        self.faults = tuple(faults)
        self._rng = np.random.default_rng([seed, 2])
        self._memories: list[dict[str, Any]] = [{} for _ in self.faults]

    def apply(self, reading: Reading, t: float) -> Reading:
        """The reading after every fault, at time ``t`` [s]."""
        for fault, memory in zip(self.faults, self._memories):
            reading = fault.apply(reading, t, self._rng, memory)
        return reading

    def active(self, t: float) -> bool:
        """Whether any fault acts at ``t`` [s]."""
        return any(fault.active(t) for fault in self.faults)


def parse_fault(text: str) -> Fault:
    """A fault from ``NAME`` or ``NAME:key=value,key=value`` (the CLI's ``--fault``).

    Examples
    --------
    >>> parse_fault("dropout:start=30,duration=2")
    GnssDropout(start=30.0, duration=2.0)
    >>> parse_fault("latency")
    GnssLatency(start=0.0, duration=None, delay=0.2)

    Raises
    ------
    ValueError
        For an unknown fault or key, or a value that is not a number.
    """
    name, _, rest = text.partition(":")
    kind = FAULTS.get(name.strip())
    if kind is None:
        raise ValueError(f"unknown fault {name!r}; choose one of {sorted(FAULTS)}")
    values: dict[str, float | None] = {}
    for item in filter(None, (part.strip() for part in rest.split(","))):
        key, equals, value = item.partition("=")
        if not equals:
            raise ValueError(f"fault {text!r}: expected key=value, got {item!r}")
        try:
            values[key.strip()] = None if value.strip() == "none" else float(value)
        except ValueError:
            raise ValueError(f"fault {text!r}: {key.strip()} must be a number, "
                             f"got {value!r}") from None
    return from_mapping(kind, values)  # type: ignore[no-any-return]
