"""A simulation scenario: the path, the implement, the robot, the ground and the clock."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.models import DynamicBicycle, KinematicBicycle, Plant, body_point
from hitchtrack.models.plants import FRAMED_SUFFIX
from hitchtrack.models.plants import PLANTS as PLANT_KERNELS
from hitchtrack.models.side_shift import SideShiftParams
from hitchtrack.models.soil import draft_multipliers
from hitchtrack.params import (
    ALPO,
    FIRST_ORDER_1S,
    NO_TOOL,
    WET_SOIL,
    ImplementPoint,
    SteeringActuatorParams,
    TerrainParams,
    ToolParams,
    VehicleParams,
)
from hitchtrack.paths import Path
from hitchtrack.robots import NOMINAL_ROBOT, Robot
from hitchtrack.simulation.sensors import PoseSensor

__all__ = ["MAX_SUBSTEPS", "MIN_SPEED", "PLANTS", "Scenario", "StartPose", "robot_options"]

#: Plant models a scenario can use (the names of :data:`hitchtrack.models.plants.PLANTS`):
#: ``"dynamic"`` (single track, linear tyres, the paper's simulator) or ``"kinematic"`` (no
#: tyre slip; for closed-form checks).
PLANTS = tuple(name for name, kernel in PLANT_KERNELS.items() if not kernel.framed)
#: Slowest speed a scenario runs at [m/s]. Below it the run's cost grows as 1/v² (the time
#: limit as 1/v, and the integration sub-steps too, the tyre modes stiffening), from seconds
#: at 1 m/s to hours at 0.01 m/s; the gyro-based γ is unusable there as well
#: (:data:`hitchtrack.laws.commands.GYRO_MIN_SPEED`).
MIN_SPEED = 0.1
#: Most RK4 sub-steps a run may take (time limit / dt × sub-steps per step): about 20 minutes of
#: computing at the scalar engine's ~25 µs per sub-step. A longer run raises ``ValueError``.
MAX_SUBSTEPS = 50_000_000


class StartPose(NamedTuple):
    """Where a run starts (see :meth:`Scenario.start_pose`).

    Attributes
    ----------
    rear_x, rear_y : float
        World position of the rear-axle centre O [m].
    heading : float
        Robot heading ψ [rad].
    steering : float
        Initial wheel angle [rad]: the steady angle arctan(L c) of the curvature under O.
    rear_hint : float
        First guess of O's abscissa [m] (the implement's minus I_s).
    """

    rear_x: float
    rear_y: float
    heading: float
    steering: float
    rear_hint: float


@dataclass(frozen=True)
class Scenario:
    """Everything a closed-loop run needs besides the controller and the sideslip source.

    Parameters
    ----------
    path : Path
        Reference path for the implement point.
    implement : ImplementPoint
        The controlled point I.
    speed : float
        Constant forward speed [m/s], in [:data:`MIN_SPEED`, 10] = [0.1, 10].
    vehicle : VehicleParams
        Robot geometry and inertia.
    terrain : TerrainParams
        Tyre cornering stiffness and slope (used by the dynamic plant).
    actuator : SteeringActuatorParams
        The plant's steering actuator: lag, saturation, rate limit, dead time, dead zone and
        sensor offset (the controller reads δ + offset).
    plant : {"dynamic", "kinematic"}
        Plant model, see :data:`PLANTS`.
    dt : float
        Plant integration step [s], in (0, 0.01] (100 Hz or finer). The step is split further
        when the tyre dynamics are stiff (low speed).
    control_period : float
        Controller period [s]; an integer multiple of ``dt`` (otherwise ``ValueError``).
    sensor : PoseSensor
        Measurement of the rear-axle pose (perfect by default).
    seed : int
        Seed of the sensor noise.
    start : float
        Abscissa where the implement point starts [m]; with the defaults below it starts on
        the path and aligned with it.
    start_offset : float
        Lateral offset of the implement point from the path at the start [m], + left.
    start_heading_error : float
        Heading error ψ̃ of the robot at the start [rad], in (−π/2, π/2).
    divergence_threshold : float
        The run stops as ``"diverged"`` once the true implement error exceeds this [m].
    time_limit : float or None
        The run stops as ``"timeout"`` after this time [s]; ``None`` means three times the time
        the path takes at ``speed`` plus 30 s. The time limit, ``dt`` and the sub-steps
        together may not ask for more than :data:`MAX_SUBSTEPS` integration sub-steps
        (:func:`~hitchtrack.simulation.simulate` raises ``ValueError`` otherwise).
    tool : ToolParams
        Soil–tool interaction of the implement (dynamic plant only); none by default. Its
        soil variability is drawn from ``seed``.
    model : Robot or None
        What the controller and the observer believe the robot is (:attr:`model_vehicle`,
        :attr:`model_actuator`); ``None`` means the plant's own ``vehicle`` and ``actuator``.
        ``vehicle``, ``terrain`` and ``actuator`` are always the plant, the true robot
        (:meth:`from_robot` builds them from a :class:`~hitchtrack.robots.Robot`).
    side_shift : SideShiftParams or None
        A side-shift frame carrying the implement (:mod:`hitchtrack.models.side_shift`): the
        implement is then (I_s, I_y0 + q), ``implement`` its centred point; ``None``: a
        fixed implement.
    """

    path: Path
    implement: ImplementPoint
    speed: float = 1.0
    vehicle: VehicleParams = ALPO
    terrain: TerrainParams = WET_SOIL
    actuator: SteeringActuatorParams = FIRST_ORDER_1S
    plant: str = "dynamic"
    dt: float = 0.01
    control_period: float = 0.1
    sensor: PoseSensor = field(default_factory=PoseSensor)
    seed: int = 0
    start: float = 0.0
    start_offset: float = 0.0
    start_heading_error: float = 0.0
    divergence_threshold: float = 5.0
    time_limit: float | None = None
    tool: ToolParams = NO_TOOL
    model: Robot | None = None
    side_shift: SideShiftParams | None = None

    def __post_init__(self) -> None:
        owner = type(self).__name__
        if self.side_shift is not None and not isinstance(self.side_shift, SideShiftParams):
            raise TypeError(f"{owner}.side_shift must be a SideShiftParams or None, got "
                            f"{self.side_shift!r}")
        if self.model is not None and not isinstance(self.model, Robot):
            raise TypeError(f"{owner}.model must be a hitchtrack.robots.Robot or None, got "
                            f"{self.model!r}")
        if not isinstance(self.path, Path):
            raise TypeError(f"{owner}.path must be a hitchtrack.paths.Path, got {self.path!r}")
        if not isinstance(self.implement, ImplementPoint):
            raise TypeError(f"{owner}.implement must be an ImplementPoint, got {self.implement!r}")
        require_range(owner, "speed", self.speed, low=0.0, high=10.0, low_inclusive=False,
                      unit="m/s")
        if self.speed < MIN_SPEED:
            raise ValueError(
                f"{owner}.speed = {self.speed:g} m/s is below the minimum {MIN_SPEED:g} m/s: "
                "the run's cost grows as 1/v² (hours at 0.01 m/s); simulate at 0.1 m/s or more"
            )
        if self.plant not in PLANTS:
            raise ValueError(f"{owner}.plant must be one of {PLANTS}, got {self.plant!r}")
        require_range(owner, "dt", self.dt, low=0.0, high=0.01, low_inclusive=False, unit="s")
        require_range(owner, "control_period", self.control_period, low=self.dt, high=10.0,
                      unit="s")
        ratio = self.control_period / self.dt
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise ValueError(
                f"{owner}.control_period ({self.control_period} s) must be an integer multiple "
                f"of dt ({self.dt} s); the ratio is {ratio:.6g}"
            )
        require_range(owner, "start", self.start, low=0.0, high=self.path.length, unit="m")
        require_range(owner, "start_offset", self.start_offset, low=-20.0, high=20.0, unit="m")
        require_range(owner, "start_heading_error", self.start_heading_error,
                      low=-math.pi / 2, high=math.pi / 2, low_inclusive=False,
                      high_inclusive=False, unit="rad")
        require_range(owner, "divergence_threshold", self.divergence_threshold, low=0.0,
                      low_inclusive=False, unit="m")
        if self.time_limit is not None:
            require_range(owner, "time_limit", self.time_limit, low=0.0, low_inclusive=False,
                          unit="s")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise TypeError(f"{owner}.seed must be an int, got {self.seed!r}")
        self._check_feasible()

    def _check_feasible(self) -> None:
        curvature = self.path.max_abs_curvature
        limit = self.vehicle.max_curvature
        if curvature > limit:
            raise ValueError(
                f"the path's sharpest curvature {curvature:.4g} 1/m (radius "
                f"{1.0 / curvature:.3g} m) is sharper than the robot can steer: max "
                f"{limit:.4g} 1/m (radius {1.0 / limit:.3g} m, steering "
                f"{self.vehicle.max_steering:.3g} rad, wheelbase {self.vehicle.wheelbase} m)"
            )
        if curvature * self.implement.lever_arm >= 1.0:
            raise ValueError(
                "hypothesis H5 violated: the implement lever arm "
                f"{self.implement.lever_arm:.3g} m is not shorter than the path's smallest "
                f"radius of curvature {1.0 / curvature:.3g} m"
            )

    @classmethod
    def from_robot(cls, path: Path, implement: ImplementPoint, robot: Robot, *,
                   ground: TerrainParams = WET_SOIL, model: Robot | None = None,
                   **options: Any) -> Scenario:
        """A scenario whose plant is ``robot`` on ``ground``, steered with ``model``.

        Parameters
        ----------
        path : Path
            Reference path of the implement.
        implement : ImplementPoint
            The controlled point.
        robot : Robot
            The true robot: its vehicle, actuator and tyres (``robot.terrain(ground)``).
        ground : TerrainParams
            The ground (slope, and the tyres the robot does not set).
        model : Robot or None
            What the controller believes; ``None`` for ``robot`` itself.
        **options
            Any other :class:`Scenario` field.

        Returns
        -------
        Scenario
            The scenario.
        """
        return cls(path=path, implement=implement, **robot_options(robot, model, ground=ground),
                   **options)

    @property
    def model_vehicle(self) -> VehicleParams:
        """The vehicle the controller and the observer are built with (the model's)."""
        return self.vehicle if self.model is None else self.model.vehicle

    @property
    def model_actuator(self) -> SteeringActuatorParams:
        """The actuator the controller believes in (the model's; its lag τ [s] is theirs)."""
        return self.actuator if self.model is None else self.model.actuator

    def start_pose(self) -> StartPose:
        """The initial pose of a run.

        The implement at ``start`` (offset sideways by ``start_offset``), the robot heading
        along the tangent there plus ``start_heading_error``, the wheels at the steady angle
        of the curvature under the rear axle.
        """
        path = self.path
        heading = float(path.heading_at(self.start)) + self.start_heading_error
        anchor = path.position(self.start, self.start_offset)
        rear_x, rear_y = body_point(float(anchor[0]), float(anchor[1]), math.cos(heading),
                                    math.sin(heading), -self.implement.forward,
                                    -self.implement.left)
        rear_hint = self.start - self.implement.forward
        steering = math.atan(self.vehicle.wheelbase * float(path.curvature_at(rear_hint)))
        return StartPose(rear_x, rear_y, heading, steering, rear_hint)

    @property
    def plant_kernel_name(self) -> str:
        """The loop's plant, a key of :data:`hitchtrack.models.plants.PLANTS`.

        The robot's, with the frame's suffix when a side-shift carries the implement.
        """
        return self.plant + (FRAMED_SUFFIX if self.side_shift is not None else "")

    @property
    def control_ratio(self) -> int:
        """Plant steps per controller tick."""
        return round(self.control_period / self.dt)

    @property
    def duration_limit(self) -> float:
        """Time after which the run is stopped as ``"timeout"`` [s]."""
        if self.time_limit is not None:
            return self.time_limit
        return 3.0 * (self.path.length - self.start) / self.speed + 30.0

    def build_plant(self) -> Plant:
        """Return the plant model of this scenario."""
        if self.plant == "kinematic":
            if self.tool.engaged or self.terrain.slope:
                raise ValueError("tool forces and slopes need the dynamic plant")
            return KinematicBicycle(speed=self.speed, vehicle=self.vehicle,
                                    actuator=self.actuator)
        # The soil draws from its own stream so that sensor noise and soil stay independent.
        profile, spacing = draft_multipliers(
            self.tool, self.speed * self.duration_limit + 10.0,
            np.random.default_rng([self.seed, 1]))
        return DynamicBicycle(speed=self.speed, vehicle=self.vehicle, terrain=self.terrain,
                              actuator=self.actuator, tool=self.tool, implement=self.implement,
                              draft_profile=profile, draft_spacing=spacing)

    def substeps(self, plant: Plant) -> int:
        """Number of integration sub-steps per plant step ``dt`` (≥ 1)."""
        return max(1, math.ceil(self.dt / plant.stable_step() - 1e-12))

    def check_work(self, plant: Plant) -> None:
        """Raise ``ValueError`` when a run could take more than :data:`MAX_SUBSTEPS` sub-steps.

        The bound is the time limit over ``dt`` times :meth:`substeps`, so a run that ends
        early costs less; the message gives the three numbers.
        """
        per_step = self.substeps(plant)
        total = self.duration_limit / self.dt * per_step
        if total > MAX_SUBSTEPS:
            raise ValueError(
                f"this run could take {total:.3g} integration sub-steps (time limit "
                f"{self.duration_limit:.6g} s at dt = {self.dt:g} s, {per_step} sub-steps per "
                f"step), more than {MAX_SUBSTEPS:.3g}: shorten time_limit or the path, or "
                "raise the speed"
            )


def robot_options(robot: Robot | None = None, model: Robot | None = NOMINAL_ROBOT, *,
                  ground: TerrainParams = WET_SOIL) -> dict[str, Any]:
    """The :class:`Scenario` fields of a plant ``robot`` on ``ground`` steered with ``model``.

    Parameters
    ----------
    robot : Robot or None
        The true robot; the nominal one (:data:`~hitchtrack.robots.NOMINAL_ROBOT`) for None.
    model : Robot or None
        What the controller believes: the nominal robot by default (the controller does not
        know the plant), None for ``robot`` itself.
    ground : TerrainParams
        The ground (slope, and the tyres the robot does not set).

    Returns
    -------
    dict
        ``vehicle``, ``terrain``, ``actuator`` and ``model``.
    """
    plant = NOMINAL_ROBOT if robot is None else robot
    return {"vehicle": plant.vehicle, "terrain": plant.terrain(ground),
            "actuator": plant.actuator, "model": model}
