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

from hitchtrack._validation import from_mapping, require_range

__all__ = [
    "ALPO",
    "FIRST_ORDER_1S",
    "MOUNTS",
    "WET_SOIL",
    "ImplementPoint",
    "SteeringActuatorParams",
    "TerrainParams",
    "VehicleParams",
    "from_mapping",
    "mount",
]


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
    """

    time_constant: float = 1.0
    max_angle: float = 0.73
    max_rate: float | None = None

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


#: The paper's simulated actuator: 1 s first-order lag, 0.73 rad saturation, no rate limit.
FIRST_ORDER_1S = SteeringActuatorParams()


@dataclass(frozen=True)
class TerrainParams:
    """Ground the robot drives on, as seen by linear tyres.

    Parameters
    ----------
    cornering_stiffness_front : float
        Cornering stiffness of the front axle (both tyres together) [N/rad], > 0.
    cornering_stiffness_rear : float
        Cornering stiffness of the rear axle [N/rad], > 0.
    name : str
        A label for tables and plots.
    """

    cornering_stiffness_front: float = 7500.0
    cornering_stiffness_rear: float = 7500.0
    name: str = "wet-soil"

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(
            owner,
            "cornering_stiffness_front",
            self.cornering_stiffness_front,
            low=0.0,
            low_inclusive=False,
            unit="N/rad",
        )
        require_range(
            owner,
            "cornering_stiffness_rear",
            self.cornering_stiffness_rear,
            low=0.0,
            low_inclusive=False,
            unit="N/rad",
        )


#: The paper's simulation ground: C = 7500 N/rad per axle, "representative of wet agricultural
#: soil" (the paper's SIMULATIONS section).
WET_SOIL = TerrainParams()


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
    try:
        return MOUNTS[name.upper()]
    except KeyError:
        raise ValueError(f"unknown mount {name!r}; choose one of {sorted(MOUNTS)}") from None

