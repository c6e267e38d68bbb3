"""A robot as one description: steering actuator, geometry, inertia and tyres; files; populations.

The same :class:`Robot` describes the *plant* (the robot a simulation drives) and the *model*
(what a controller and its observer believe the robot is): a scenario may carry both, and they
may differ. A robot file is a JSON or TOML mapping with any of the keys below; a missing key
takes the nominal value (:data:`NOMINAL_ROBOT`, the paper's simulated robot) and an unknown
key is an error.

=============================  ========  ==================================================
key                            unit      meaning
=============================  ========  ==================================================
``steering_time_constant``     s         first-order lag of the steering actuator
``steering_dead_time``         s         transport delay of the steering command, [0, 0.5]
``steering_deadband``          rad       half-width of the actuator's dead zone
``steering_offset``            rad       steering-angle sensor error (δ_m = δ + offset)
``steering_max_rate``          rad/s     steering rate limit (absent, ``null`` or ``inf``:
                                         none)
``wheelbase``                  m         distance between the axles
``mass``                       kg        mass with the implement
``yaw_inertia``                kg m²     yaw moment of inertia about the centre of gravity
``cornering_stiffness_front``  N/rad     front axle's cornering stiffness (absent: the
                                         ground's)
``cornering_stiffness_rear``   N/rad     rear axle's cornering stiffness (absent: the
                                         ground's)
=============================  ========  ==================================================

A file written by ``hitchtrack identify`` has two more top-level keys, ``uncertainty`` and
``identification``, which :func:`load_robot` reads past (they describe the estimate, not the
robot). ``docs/robots.md`` gives the models and the population's ranges.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.params import (
    ALPO,
    FIRST_ORDER_1S,
    MAX_DEAD_TIME,
    WET_SOIL,
    SteeringActuatorParams,
    TerrainParams,
    VehicleParams,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[import-not-found, no-redef]

__all__ = [
    "DEFAULT_RANGES",
    "DESCRIPTION_KEYS",
    "NOMINAL_ROBOT",
    "SENSITIVITY_FACTORS",
    "Robot",
    "RobotRanges",
    "load_robot",
    "load_robots",
    "one_factor_robots",
    "require_robots",
    "robot_changes",
    "robot_from_mapping",
    "robot_to_mapping",
    "sample_robots",
    "save_robot",
]

#: Keys of a robot file besides the robot's own fields, read past by :func:`load_robot`.
DESCRIPTION_KEYS = ("uncertainty", "identification")


@dataclass(frozen=True)
class Robot:
    """One robot: steering actuator, geometry, inertia and (optionally) its tyres.

    Parameters
    ----------
    steering_time_constant : float
        First-order lag τ of the steering actuator [s], in (0, 10].
    steering_dead_time : float
        Transport delay T_d of the steering command [s], in [0, 0.5].
    steering_deadband : float
        Half-width of the actuator's dead zone [rad], in [0, 0.1].
    steering_offset : float
        Steering-angle sensor error [rad], in [−0.1, 0.1] (δ_m = δ + offset).
    steering_max_rate : float or None
        Steering rate limit [rad/s], > 0; ``None`` for none.
    wheelbase : float
        Distance L between the axles [m], > 0.
    mass : float
        Mass with the implement [kg], > 0.
    yaw_inertia : float
        Yaw moment of inertia about the centre of gravity [kg m²], > 0.
    cornering_stiffness_front, cornering_stiffness_rear : float or None
        Cornering stiffness of each axle [N/rad], > 0; ``None`` keeps the ground's
        (:class:`~hitchtrack.params.TerrainParams`).

    Notes
    -----
    The centre of gravity keeps the nominal robot's place as a fraction of the wheelbase
    (``cog_to_rear / wheelbase`` = 0.45), and the steering saturation is the nominal 0.73 rad.
    """

    steering_time_constant: float = FIRST_ORDER_1S.time_constant
    steering_dead_time: float = 0.0
    steering_deadband: float = 0.0
    steering_offset: float = 0.0
    steering_max_rate: float | None = None
    wheelbase: float = ALPO.wheelbase
    mass: float = ALPO.mass
    yaw_inertia: float = ALPO.yaw_inertia
    cornering_stiffness_front: float | None = None
    cornering_stiffness_rear: float | None = None

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "steering_time_constant", self.steering_time_constant, low=0.0,
                      high=10.0, low_inclusive=False, unit="s")
        for name in ("wheelbase", "mass", "yaw_inertia"):
            require_range(owner, name, getattr(self, name), low=0.0, low_inclusive=False)
        for name in ("cornering_stiffness_front", "cornering_stiffness_rear"):
            value = getattr(self, name)
            if value is not None:
                require_range(owner, name, value, low=0.0, low_inclusive=False, unit="N/rad")
        # The actuator's own checks (dead time, deadband, offset, rate) apply here too.
        _ = self.actuator

    @property
    def vehicle(self) -> VehicleParams:
        """Geometry and inertia as :class:`~hitchtrack.params.VehicleParams`."""
        share = ALPO.cog_to_rear / ALPO.wheelbase
        return VehicleParams(wheelbase=self.wheelbase, cog_to_rear=share * self.wheelbase,
                             mass=self.mass, yaw_inertia=self.yaw_inertia,
                             max_steering=ALPO.max_steering)

    @property
    def actuator(self) -> SteeringActuatorParams:
        """The steering actuator as :class:`~hitchtrack.params.SteeringActuatorParams`."""
        return SteeringActuatorParams(
            time_constant=self.steering_time_constant, max_angle=FIRST_ORDER_1S.max_angle,
            max_rate=self.steering_max_rate, dead_time=self.steering_dead_time,
            deadband=self.steering_deadband, sensor_offset=self.steering_offset)

    def terrain(self, ground: TerrainParams = WET_SOIL) -> TerrainParams:
        """``ground`` with this robot's cornering stiffnesses where it has its own."""
        front = self.cornering_stiffness_front
        rear = self.cornering_stiffness_rear
        return dataclasses.replace(
            ground,
            cornering_stiffness_front=ground.cornering_stiffness_front if front is None
            else front,
            cornering_stiffness_rear=ground.cornering_stiffness_rear if rear is None else rear)


#: The paper's simulated robot: 1 s first-order steering lag, no dead time, dead zone, sensor
#: offset or rate limit, the Alpo's geometry and inertia, the ground's tyres.
NOMINAL_ROBOT = Robot()

_FIELDS = tuple(field.name for field in dataclasses.fields(Robot))


def robot_from_mapping(data: Mapping[str, Any], *, base: Robot = NOMINAL_ROBOT) -> Robot:
    """A robot from a mapping of robot-file keys; missing keys take ``base``'s values.

    Parameters
    ----------
    data : Mapping
        Robot-file keys (module docstring); ``uncertainty`` and ``identification`` are read
        past. ``steering_max_rate`` may be ``None`` or ``inf`` for no rate limit.
    base : Robot
        Where the missing keys come from.

    Returns
    -------
    Robot

    Raises
    ------
    ValueError
        For an unknown key, a value that is not a number, or one out of its range.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"a robot description is a mapping of keys, not {type(data).__name__}")
    unknown = sorted(set(data) - set(_FIELDS) - set(DESCRIPTION_KEYS))
    if unknown:
        raise ValueError(f"unknown robot key(s) {unknown}; valid keys are {sorted(_FIELDS)}")
    values: dict[str, Any] = {}
    for name in _FIELDS:
        if name not in data:
            continue
        value = data[name]
        nullable = name in ("steering_max_rate", "cornering_stiffness_front",
                            "cornering_stiffness_rear")
        if value is None and nullable:
            values[name] = None
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"robot key {name!r} must be a number, got {value!r}")
        value = float(value)
        if name == "steering_max_rate" and value == math.inf:
            values[name] = None
            continue
        values[name] = value
    return dataclasses.replace(base, **values)


def robot_to_mapping(robot: Robot) -> dict[str, float | None]:
    """The robot-file keys of ``robot`` (``None`` for no rate limit or the ground's tyres)."""
    return {name: getattr(robot, name) for name in _FIELDS}


def load_robot(path: str | pathlib.Path, *, base: Robot = NOMINAL_ROBOT) -> Robot:
    """Read a robot file (JSON, or TOML for a ``.toml`` name).

    Raises
    ------
    ValueError
        For a file that does not parse, or a description :func:`robot_from_mapping` rejects;
        the message names the file.
    FileNotFoundError
        For a missing file.
    """
    path = pathlib.Path(path)
    raw = path.read_bytes()
    try:
        if path.suffix.lower() == ".toml":
            data = tomllib.loads(raw.decode("utf-8"))
        else:
            data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"{path}: not a robot file ({error})") from None
    try:
        return robot_from_mapping(data, base=base)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def load_robots(robot: str | pathlib.Path | None = None,
                model: str | pathlib.Path | None = None) -> tuple[Robot, Robot]:
    """The plant and the model of two optional robot files (``--robot`` and ``--model``).

    Parameters
    ----------
    robot : path-like, optional
        Robot file of the simulated robot, the plant; the nominal robot when absent.
    model : path-like, optional
        Robot file of what the controller and observer believe; the nominal robot when absent
        (whatever ``robot`` is: the controller does not know the plant).

    Returns
    -------
    tuple of (Robot, Robot)
        ``(plant, model)``.

    Raises
    ------
    ValueError, FileNotFoundError
        As :func:`load_robot`.
    """
    return (NOMINAL_ROBOT if robot is None else load_robot(robot),
            NOMINAL_ROBOT if model is None else load_robot(model))


def require_robots(owner: object, *names: str) -> None:
    """Raise ``TypeError`` unless every attribute ``names`` of ``owner`` is a :class:`Robot`."""
    for name in names:
        value = getattr(owner, name)
        if not isinstance(value, Robot):
            raise TypeError(f"{type(owner).__name__}.{name} must be a hitchtrack.robots.Robot, "
                            f"got {value!r}")


def robot_changes(robot: Robot, base: Robot = NOMINAL_ROBOT) -> dict[str, float | None]:
    """The robot-file keys where ``robot`` differs from ``base`` (empty for the same robot).

    Examples
    --------
    >>> robot_changes(Robot(steering_dead_time=0.1))
    {'steering_dead_time': 0.1}
    """
    return {name: getattr(robot, name) for name in _FIELDS
            if getattr(robot, name) != getattr(base, name)}


def save_robot(path: str | pathlib.Path, robot: Robot, *,
               extra: Mapping[str, Any] | None = None) -> pathlib.Path:
    """Write ``robot`` as a JSON robot file, with ``extra`` top-level keys (e.g. uncertainty).

    Returns the path written.
    """
    document: dict[str, Any] = dict(robot_to_mapping(robot))
    if extra:
        unknown = sorted(set(extra) - set(DESCRIPTION_KEYS))
        if unknown:
            raise ValueError(f"extra keys must be among {DESCRIPTION_KEYS}, got {unknown}")
        document.update(extra)
    path = pathlib.Path(path)
    path.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    return path


@dataclass(frozen=True)
class RobotRanges:
    """Ranges of a population of plausible robots around a nominal one (uniform draws).

    Parameters
    ----------
    steering_time_constant : tuple of float
        Lag τ [s] (absolute).
    steering_dead_time : tuple of float
        Dead time [s] (absolute).
    steering_deadband : tuple of float
        Dead zone half-width [rad] (absolute).
    steering_offset : tuple of float
        Sensor offset [rad] (absolute).
    wheelbase, mass, yaw_inertia : tuple of float
        Relative change from the nominal value (−0.02 is 2 % less).
    cornering_stiffness : tuple of float
        Factor on the ground's cornering stiffness, drawn log-uniformly, each axle on its own.
    """

    steering_time_constant: tuple[float, float] = (0.5, 2.0)
    steering_dead_time: tuple[float, float] = (0.0, 0.3)
    steering_deadband: tuple[float, float] = (0.0, math.radians(1.0))
    steering_offset: tuple[float, float] = (-math.radians(0.5), math.radians(0.5))
    wheelbase: tuple[float, float] = (-0.02, 0.02)
    mass: tuple[float, float] = (-0.3, 0.3)
    yaw_inertia: tuple[float, float] = (-0.3, 0.3)
    cornering_stiffness: tuple[float, float] = (0.5, 2.0)

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            low, high = getattr(self, field.name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError(f"RobotRanges.{field.name} must be a finite (low, high) with "
                                 f"low <= high, got {(low, high)}")
        if self.steering_time_constant[0] <= 0.0:
            raise ValueError("RobotRanges.steering_time_constant must stay > 0 s")
        if not 0.0 <= self.steering_dead_time[0] <= self.steering_dead_time[1] <= MAX_DEAD_TIME:
            raise ValueError(f"RobotRanges.steering_dead_time must be within [0, "
                             f"{MAX_DEAD_TIME}] s")
        if self.steering_deadband[0] < 0.0:
            raise ValueError("RobotRanges.steering_deadband must be >= 0 rad")
        for name in ("wheelbase", "mass", "yaw_inertia"):
            if getattr(self, name)[0] <= -1.0:
                raise ValueError(f"RobotRanges.{name} must stay above -1 (a positive value)")
        if self.cornering_stiffness[0] <= 0.0:
            raise ValueError("RobotRanges.cornering_stiffness factors must be > 0")


#: The default population: lag 0.5–2 s, dead time 0–0.3 s, dead zone 0–1°, sensor offset
#: ±0.5°, wheelbase ±2 %, mass and inertia ±30 %, cornering stiffness 0.5–2×.
DEFAULT_RANGES = RobotRanges()


def sample_robots(count: int, seed: int, *, nominal: Robot = NOMINAL_ROBOT,
                  ranges: RobotRanges = DEFAULT_RANGES,
                  ground: TerrainParams = WET_SOIL) -> list[Robot]:
    """``count`` plausible robots around ``nominal``, drawn from ``seed`` (reproducible).

    Parameters
    ----------
    count : int
        How many robots, >= 1.
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed gives the same robots, and the
        first k robots of a larger draw are the robots of a draw of k.
    nominal : Robot
        The robot the relative ranges are around (its rate limit is kept).
    ranges : RobotRanges
        Where each parameter is drawn.
    ground : TerrainParams
        Ground whose cornering stiffness the factors multiply (when ``nominal`` has none).

    Returns
    -------
    list of Robot
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an int >= 1, got {count!r}")
    rng = np.random.default_rng(seed)
    stiff = nominal.terrain(ground)
    robots = []
    log_low, log_high = (math.log(value) for value in ranges.cornering_stiffness)
    for _ in range(count):
        # A fixed number of draws per robot, in a fixed order: robot k does not depend on
        # how many robots follow it.
        u = rng.uniform(size=9)

        def within(bounds: tuple[float, float], draw: float) -> float:
            return bounds[0] + (bounds[1] - bounds[0]) * draw

        robots.append(dataclasses.replace(
            nominal,
            steering_time_constant=within(ranges.steering_time_constant, u[0]),
            steering_dead_time=within(ranges.steering_dead_time, u[1]),
            steering_deadband=within(ranges.steering_deadband, u[2]),
            steering_offset=within(ranges.steering_offset, u[3]),
            wheelbase=nominal.wheelbase * (1.0 + within(ranges.wheelbase, u[4])),
            mass=nominal.mass * (1.0 + within(ranges.mass, u[5])),
            yaw_inertia=nominal.yaw_inertia * (1.0 + within(ranges.yaw_inertia, u[6])),
            cornering_stiffness_front=stiff.cornering_stiffness_front
            * math.exp(within((log_low, log_high), u[7])),
            cornering_stiffness_rear=stiff.cornering_stiffness_rear
            * math.exp(within((log_low, log_high), u[8])),
        ))
    return robots


#: The factors :func:`one_factor_robots` varies, each over its :class:`RobotRanges` range:
#: lag [s], dead time [s], dead zone [rad], sensor offset [rad], wheelbase (relative change),
#: cornering stiffness (factor on both axles).
SENSITIVITY_FACTORS = ("steering_time_constant", "steering_dead_time", "steering_deadband",
                       "steering_offset", "wheelbase", "cornering_stiffness")


def one_factor_robots(factor: str, count: int, *, nominal: Robot = NOMINAL_ROBOT,
                      ranges: RobotRanges = DEFAULT_RANGES,
                      ground: TerrainParams = WET_SOIL) -> list[tuple[float, Robot]]:
    """``count`` robots that differ from ``nominal`` in ``factor`` alone, across its range.

    Parameters
    ----------
    factor : str
        One of :data:`SENSITIVITY_FACTORS`.
    count : int
        How many values, >= 2, evenly spaced from the low to the high end of the range
        (log-evenly for the cornering stiffness).
    nominal : Robot
        The robot every other parameter comes from.
    ranges : RobotRanges
        Where ``factor`` goes.
    ground : TerrainParams
        Ground whose cornering stiffness the factor multiplies (when ``nominal`` has none).

    Returns
    -------
    list of (float, Robot)
        The factor's value (in the unit of its range: an absolute value for the actuator, the
        relative change for the wheelbase, the factor for the stiffness) and the robot.
    """
    if factor not in SENSITIVITY_FACTORS:
        raise ValueError(f"unknown factor {factor!r}; choose one of {SENSITIVITY_FACTORS}")
    if isinstance(count, bool) or not isinstance(count, int) or count < 2:
        raise ValueError(f"count must be an int >= 2, got {count!r}")
    low, high = getattr(ranges, factor)
    if factor == "cornering_stiffness":
        values = np.exp(np.linspace(math.log(low), math.log(high), count))
    else:
        values = np.linspace(low, high, count)
    stiff = nominal.terrain(ground)
    robots = []
    for value in (float(item) for item in values):
        if factor == "wheelbase":
            robot = dataclasses.replace(nominal, wheelbase=nominal.wheelbase * (1.0 + value))
        elif factor == "cornering_stiffness":
            robot = dataclasses.replace(
                nominal, cornering_stiffness_front=stiff.cornering_stiffness_front * value,
                cornering_stiffness_rear=stiff.cornering_stiffness_rear * value)
        else:
            robot = dataclasses.replace(nominal, **{factor: value})
        robots.append((value, robot))
    return robots
