"""Frozen parameter sets of the robot, its steering actuator, the ground and the implement point.

All values are SI (see ``docs/conventions.md``). Every dataclass checks its ranges in
``__post_init__`` and can be built from a mapping with :func:`hitchtrack.params.from_mapping`,
which rejects unknown keys.

The default robot, :data:`ALPO`, follows the SABI AGRI implement carrier the paper's experiments
used (theory notes §6a): wheelbase 2.0 m, 800 kg, centre of gravity 0.1 m behind mid-wheelbase,
steering limited to 0.73 rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

from hitchtrack._validation import from_mapping, require_range

T = TypeVar("T")

#: Longest steering dead time an actuator may have [s].
MAX_DEAD_TIME = 0.5

__all__ = [
    "ALPO",
    "ALPO_ACTUATOR",
    "FIRST_ORDER_1S",
    "MAX_DEAD_TIME",
    "MOUNTS",
    "NO_TOOL",
    "TERRAINS",
    "TOOLS",
    "WET_SOIL",
    "ImplementPoint",
    "SteeringActuatorParams",
    "TerrainParams",
    "ToolParams",
    "VehicleParams",
    "from_mapping",
    "mount",
    "terrain",
    "tool",
]


def _preset(table: dict[str, T], name: str, kind: str) -> T:
    """``table[name]``, or a ``ValueError`` naming ``kind`` and listing the valid names."""
    try:
        return table[name]
    except KeyError:
        raise ValueError(f"unknown {kind} {name!r}; choose one of {sorted(table)}") from None


@dataclass(frozen=True)
class VehicleParams:
    """Geometry and inertia of a front-steered (Ackermann / bicycle) robot.

    Parameters
    ----------
    wheelbase : float
        Distance L between the rear and the front axle [m], > 0.
    cog_to_rear : float
        Distance l_r from the centre of the rear axle O forward to the centre of gravity [m],
        strictly between 0 and ``wheelbase``.
    mass : float
        Mass of the robot and its implement [kg], > 0.
    yaw_inertia : float
        Yaw moment of inertia about the centre of gravity [kg·m²], > 0.
    max_steering : float
        Largest front steering angle magnitude [rad], in (0, π/2).
    """

    wheelbase: float = 2.0
    cog_to_rear: float = 0.9
    mass: float = 800.0
    yaw_inertia: float = 650.0
    max_steering: float = 0.73

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "wheelbase", self.wheelbase, low=0.0, low_inclusive=False, unit="m")
        require_range(
            owner,
            "cog_to_rear",
            self.cog_to_rear,
            low=0.0,
            high=self.wheelbase,
            low_inclusive=False,
            high_inclusive=False,
            unit="m",
        )
        require_range(owner, "mass", self.mass, low=0.0, low_inclusive=False, unit="kg")
        require_range(
            owner, "yaw_inertia", self.yaw_inertia, low=0.0, low_inclusive=False, unit="kg m^2"
        )
        require_range(
            owner,
            "max_steering",
            self.max_steering,
            low=0.0,
            high=math.pi / 2,
            low_inclusive=False,
            high_inclusive=False,
            unit="rad",
        )

    @property
    def cog_to_front(self) -> float:
        """Distance l_f from the centre of gravity forward to the front axle [m]."""
        return self.wheelbase - self.cog_to_rear

    @property
    def max_curvature(self) -> float:
        """Curvature of the tightest turn the steering allows, tan(δ_max)/L [1/m]."""
        return math.tan(self.max_steering) / self.wheelbase


#: The paper's robot (SABI AGRI "Alpo"-like carrier; theory notes §6a). The yaw inertia is a
#: box estimate m(ℓ² + w²)/12 for a 2.6 m × 1.72 m body.
ALPO = VehicleParams()


@dataclass(frozen=True)
class SteeringActuatorParams:
    """Steering actuator: first-order lag, saturation and an optional rate limit.

    The actual wheel angle δ follows the command δ_c through
    ``dδ/dt = clip((δ_c − δ) / time_constant, −max_rate, max_rate)``, with δ_c first clipped to
    ``±max_angle``. The paper's "response time of 1 s" is read as ``time_constant = 1 s``
    (63 % at 1 s, 86 % at 2 s; theory notes §6b, ``docs/choices.md``).

    Parameters
    ----------
    time_constant : float
        First-order time constant τ [s], > 0.
    max_angle : float
        Saturation of the commanded and actual steering angle [rad], in (0, π/2).
    max_rate : float or None
        Largest steering rate [rad/s], > 0, or ``None`` for no rate limit. The Alpo robot's
        actuator is limited to 0.2433 rad/s.
    dead_time : float
        Transport delay between a command and the actuator acting on it [s], in [0, 0.5]: a
        command sent at t is held and reaches the actuator at t + dead_time, exactly.
    deadband : float
        Half-width of the actuator's dead zone [rad], in [0, 0.1]: the wheel does not move
        while |δ_c − δ_m| ≤ deadband, and beyond it the actuator acts on the error less the
        deadband (a continuous dead zone), so it settles within ±deadband of the command.
    sensor_offset : float
        Error of the steering-angle sensor [rad], in [−0.1, 0.1]: the measured angle is
        δ_m = δ + sensor_offset, and the actuator closes its loop on δ_m (a mis-zeroed
        wheel-angle sensor), so the wheel settles at δ_c − sensor_offset.

    With ``dead_time = deadband = sensor_offset = 0`` (the defaults) the actuator is the
    paper's first-order lag. ``docs/robots.md`` describes the model.
    """

    time_constant: float = 1.0
    max_angle: float = 0.73
    max_rate: float | None = None
    dead_time: float = 0.0
    deadband: float = 0.0
    sensor_offset: float = 0.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(
            owner, "time_constant", self.time_constant, low=0.0, low_inclusive=False, unit="s"
        )
        require_range(
            owner,
            "max_angle",
            self.max_angle,
            low=0.0,
            high=math.pi / 2,
            low_inclusive=False,
            high_inclusive=False,
            unit="rad",
        )
        if self.max_rate is not None:
            require_range(
                owner, "max_rate", self.max_rate, low=0.0, low_inclusive=False, unit="rad/s"
            )
        require_range(owner, "dead_time", self.dead_time, low=0.0, high=MAX_DEAD_TIME, unit="s")
        require_range(owner, "deadband", self.deadband, low=0.0, high=0.1, unit="rad")
        require_range(owner, "sensor_offset", self.sensor_offset, low=-0.1, high=0.1,
                      unit="rad")

    @property
    def rate_limit(self) -> float:
        """The rate limit as a number [rad/s]: ``max_rate``, or ``inf`` when there is none."""
        return math.inf if self.max_rate is None else self.max_rate


#: The paper's simulated actuator: 1 s first-order lag, 0.73 rad saturation, no rate limit.
FIRST_ORDER_1S = SteeringActuatorParams()
#: The Alpo robot's actuator (theory notes §6a): the same 1 s lag and 0.73 rad saturation, and
#: its steering rate limit of 0.2433 rad/s (≈ 14°/s). The default of ``hitchtrack bound``.
ALPO_ACTUATOR = SteeringActuatorParams(max_rate=0.2433)


@dataclass(frozen=True)
class TerrainParams:
    """Ground the robot drives on: tyre grip (linear tyres) and slope.

    Parameters
    ----------
    cornering_stiffness_front : float
        Cornering stiffness of the front axle (both tyres together) [N/rad], > 0.
    cornering_stiffness_rear : float
        Cornering stiffness of the rear axle [N/rad], > 0.
    name : str
        A label for tables and plots.
    slope : float
        Inclination of the field plane [rad], in [0, 0.35] (0.35 rad ≈ 20°). Gravity then pulls
        the robot with m g sin(slope) towards ``downhill_direction``; its lateral component is a
        side force on the robot (a bank angle when the slope is across the row).
    downhill_direction : float
        World azimuth of the steepest descent [rad], counter-clockwise from the x axis. The
        default −π/2 (towards −y) is a bank to the right of a robot driving along +x.
    """

    cornering_stiffness_front: float = 7500.0
    cornering_stiffness_rear: float = 7500.0
    name: str = "wet-soil"
    slope: float = 0.0
    downhill_direction: float = -math.pi / 2

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name in ("cornering_stiffness_front", "cornering_stiffness_rear"):
            require_range(owner, name, getattr(self, name), low=0.0, low_inclusive=False,
                          unit="N/rad")
        require_range(owner, "slope", self.slope, low=0.0, high=0.35, unit="rad")
        require_range(owner, "downhill_direction", self.downhill_direction, low=-2 * math.pi,
                      high=2 * math.pi, unit="rad")


#: The paper's simulation ground: C = 7500 N/rad per axle, "representative of wet agricultural
#: soil" (the paper's SIMULATIONS section).
WET_SOIL = TerrainParams()

#: Named grounds (cornering stiffness per axle). Sources and reasoning in ``docs/terrain.md``:
#: ``"wet-soil"`` is the paper's value; ``"dry-grass"`` the initial cornering stiffness of the
#: research group's dynamic observer configuration (15 000 N/rad); ``"damp-grass"`` (the
#: validation experiments: "damp grass after a light rainfall") and ``"tilled-soil"`` (the
#: agricultural scenario, cultivated soil) are hitchtrack's calibrations so that the sideslip
#: observer's effect in arcs has the size the paper reports. ``"damp-grass-slope"`` adds a
#: 5° bank to the right of the first straight.
TERRAINS: dict[str, TerrainParams] = {
    "dry-grass": TerrainParams(15000.0, 15000.0, "dry-grass"),
    "wet-soil": WET_SOIL,
    "damp-grass": TerrainParams(3000.0, 3000.0, "damp-grass"),
    "tilled-soil": TerrainParams(4000.0, 4000.0, "tilled-soil"),
    "damp-grass-slope": TerrainParams(3000.0, 3000.0, "damp-grass-slope",
                                      slope=math.radians(5.0)),
}


def terrain(name: str) -> TerrainParams:
    """Return the terrain preset called ``name`` (``ValueError`` listing the choices otherwise)."""
    return _preset(TERRAINS, name, "terrain")


@dataclass(frozen=True)
class ToolParams:
    """Soil–implement interaction of a soil-engaging tool, acting at the implement.

    The tool pulls back with a draft force and resists sideways motion like a tyre:
    ``F_x = −F_d · m(d)`` and ``F_y = −C_I · m(d) · atan(v_y,I / v_x)`` in the body frame, applied
    at ``force_point`` (the controlled implement point by default), where v_y,I is the lateral
    speed of that point and m(d) ≥ 0 a multiplier that varies along the travelled distance d
    (soil heterogeneity: mean 1, relative standard deviation ``draft_variation``, correlation
    length ``variation_length``). The draft at a lateral offset turns the robot towards the
    implement's side; both forces add sideslip.

    Parameters
    ----------
    name : str
        Label (``"weeder"``, ``"cultivator"``, …).
    draft_force : float
        Mean draft F_d [N], ≥ 0.
    lateral_stiffness : float
        C_I, resistance to sideways motion [N/rad], ≥ 0.
    draft_variation : float
        Relative standard deviation of the multiplier, in [0, 1].
    variation_length : float
        Correlation length of the multiplier along the path [m], > 0.
    force_point : tuple of float or None
        (forward [m], left [m]) of the point where the forces act, in the robot frame; ``None``
        for the controlled implement point.
    """

    name: str = "none"
    draft_force: float = 0.0
    lateral_stiffness: float = 0.0
    draft_variation: float = 0.0
    variation_length: float = 3.0
    force_point: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "draft_force", self.draft_force, low=0.0, high=50000.0, unit="N")
        require_range(owner, "lateral_stiffness", self.lateral_stiffness, low=0.0,
                      high=500000.0, unit="N/rad")
        require_range(owner, "draft_variation", self.draft_variation, low=0.0, high=1.0)
        require_range(owner, "variation_length", self.variation_length, low=0.0,
                      low_inclusive=False, unit="m")
        if self.force_point is not None:
            if len(self.force_point) != 2:
                raise ValueError(f"{owner}.force_point must be (forward, left), got "
                                 f"{self.force_point!r}")
            for value in self.force_point:
                require_range(owner, "force_point", value, low=-50.0, high=50.0, unit="m")

    @property
    def engaged(self) -> bool:
        """Whether the tool exerts any force."""
        return self.draft_force > 0.0 or self.lateral_stiffness > 0.0


#: No tool in the soil (implement raised, as in the paper's validation experiments).
NO_TOOL = ToolParams()

#: The paper's two implements (agricultural scenario), both soil-engaging at the rear. Orders
#: of magnitude in ``docs/terrain.md``: the weeder works at the surface (300 N of draft), the
#: spring-tine cultivator deeper and "subjected to greater forces" (900 N, more variable soil
#: resistance). Their lateral resistance is small (a tenth of the draft per radian): a stiffer
#: "keel" at the rear damps the yaw motion and would make the deeper tool track *better*.
TOOLS: dict[str, ToolParams] = {
    "none": NO_TOOL,
    "weeder": ToolParams("weeder", draft_force=300.0, lateral_stiffness=30.0,
                         draft_variation=0.15, variation_length=3.0),
    "cultivator": ToolParams("cultivator", draft_force=900.0, lateral_stiffness=90.0,
                             draft_variation=0.35, variation_length=3.0),
}


def tool(name: str) -> ToolParams:
    """Return the tool preset called ``name`` (``ValueError`` listing the choices otherwise)."""
    return _preset(TOOLS, name, "tool")


@dataclass(frozen=True)
class ImplementPoint:
    """The controlled point I of a rigidly mounted implement, in the robot frame.

    Parameters
    ----------
    forward : float
        I_s, longitudinal offset from the rear-axle centre O [m]; > 0 front-mounted,
        < 0 rear-mounted.
    left : float
        I_y, lateral offset [m]; > 0 to the left of the robot.
    name : str
        A label such as ``"FL"``.
    """

    forward: float
    left: float
    name: str = ""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "forward", self.forward, low=-50.0, high=50.0, unit="m")
        require_range(owner, "left", self.left, low=-50.0, high=50.0, unit="m")

    @property
    def lever_arm(self) -> float:
        """Distance |OI| from the rear-axle centre to the implement point [m]."""
        return math.hypot(self.forward, self.left)

    @property
    def is_front(self) -> bool:
        """Whether the implement point is ahead of the rear axle (I_s ≥ 0)."""
        return self.forward >= 0.0

    def label(self) -> str:
        """Return the name, or the offsets when the point is unnamed."""
        return self.name or f"({self.forward:g}, {self.left:g})"


#: The four mounts of the paper (Table "parameters_expe2"): front/rear 2 m, left/right 0.5 m.
MOUNTS: dict[str, ImplementPoint] = {
    "FL": ImplementPoint(2.0, 0.5, "FL"),
    "FR": ImplementPoint(2.0, -0.5, "FR"),
    "RL": ImplementPoint(-2.0, 0.5, "RL"),
    "RR": ImplementPoint(-2.0, -0.5, "RR"),
}


def mount(name: str) -> ImplementPoint:
    """Return the paper's mount called ``name`` (``"FL"``, ``"FR"``, ``"RL"`` or ``"RR"``).

    Raises
    ------
    ValueError
        For any other name.
    """
    return _preset(MOUNTS, name.upper(), "mount")

