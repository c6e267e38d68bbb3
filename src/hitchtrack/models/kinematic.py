"""Extended kinematic bicycle with imposed sideslip angles (Lenain's model, theory notes §0).

``Ẋ_O = v cos(ψ + β_R)``, ``Ẏ_O = v sin(ψ + β_R)``,
``ψ̇ = v cos β_R (tan(δ + β_F) − tan β_R) / L``, with v the speed of the rear-axle centre O and
the steering angle δ following the actuator. With β_R = β_F = 0 it is the classic kinematic
bicycle. It is the plant for closed-form checks (no tyre dynamics) and for imposing known
sideslip angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np

from hitchtrack._compiled import jitable
from hitchtrack._validation import require_range
from hitchtrack.laws._numeric import kernel
from hitchtrack.models.actuator import actuator_rate_kernel
from hitchtrack.params import ALPO, FIRST_ORDER_1S, SteeringActuatorParams, VehicleParams

__all__ = ["ROW_FIELDS", "STATE_SIZE", "KinematicBicycle", "KinematicState",
           "kinematic_yaw_rate", "no_slip_pose_rates", "plant_actuator", "plant_derivative",
           "plant_initial", "plant_outputs", "plant_row"]


class KinematicState(IntEnum):
    """Indices of the kinematic bicycle's state vector."""

    #: x of the rear-axle centre O [m].
    X = 0
    #: y of O [m].
    Y = 1
    #: Heading ψ [rad].
    HEADING = 2
    #: Actual front steering angle δ [rad].
    STEERING = 3


@dataclass(frozen=True)
class KinematicBicycle:
    """Kinematic plant of the rear-axle centre, optionally with constant sideslip angles.

    Parameters
    ----------
    speed : float
        Speed of O [m/s], > 0.
    vehicle : VehicleParams
        Only the wheelbase is used.
    actuator : SteeringActuatorParams
        Steering lag, saturation and rate limit.
    sideslip_rear : float
        Imposed β_R [rad], |β_R| < π/4.
    sideslip_front : float
        Imposed β_F [rad], |β_F| < π/4.
    """

    speed: float
    vehicle: VehicleParams = ALPO
    actuator: SteeringActuatorParams = FIRST_ORDER_1S
    sideslip_rear: float = 0.0
    sideslip_front: float = 0.0
    state_labels: tuple[str, ...] = field(default=("x", "y", "heading", "steering"), init=False)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "speed", self.speed, low=0.0, high=30.0, low_inclusive=False,
                      unit="m/s")
        quarter = math.pi / 4
        require_range(owner, "sideslip_rear", self.sideslip_rear, low=-quarter, high=quarter,
                      unit="rad")
        require_range(owner, "sideslip_front", self.sideslip_front, low=-quarter, high=quarter,
                      unit="rad")

    def derivative(self, t: float, x: list[float], u: float) -> list[float]:
        """State derivative for state ``x`` (:class:`KinematicState`) and command ``u`` [rad]."""
        row, _ = plant_row(self)
        out = np.empty(STATE_SIZE)
        plant_derivative(t, np.asarray(x, dtype=float), u, row, _NO_TABLE, out)
        return [float(value) for value in out]

    def initial_state(self, rear_axle_x: float, rear_axle_y: float, heading: float,
                      steering: float = 0.0) -> list[float]:
        """State with O at the given pose [m, m, rad] and the wheels at ``steering`` [rad]."""
        return [rear_axle_x, rear_axle_y, heading, steering]

    def rear_axle_pose(self, x: list[float]) -> tuple[float, float, float]:
        """World pose (x [m], y [m], heading [rad]) of O."""
        return x[0], x[1], x[2]

    def sideslip(self, x: list[float]) -> tuple[float, float]:
        """The imposed sideslip angles (β_R, β_F) [rad]."""
        return self.sideslip_rear, self.sideslip_front

    def steering(self, x: list[float]) -> float:
        """Actual wheel angle δ [rad]."""
        return x[3]

    def yaw_rate(self, x: list[float]) -> float:
        """Yaw rate ψ̇ [rad/s]."""
        return kinematic_yaw_rate(self.speed, x[3], self.sideslip_rear, self.sideslip_front,
                                  self.vehicle.wheelbase)

    def stable_step(self) -> float:
        """Largest safe integration step [s]; only the actuator lag limits it here."""
        return self.actuator.time_constant


# The compiled loop's view of this plant (see hitchtrack.models.plants): state layout
# KinematicState, a parameter row (speed first) and the kernels the loop calls.

#: Length of the state vector.
STATE_SIZE = len(KinematicState)
#: Entries of the parameter row, in order (speed first, as every plant row).
ROW_FIELDS = ("speed", "wheelbase", "sideslip_rear", "sideslip_front", "max_angle",
              "time_constant", "max_rate", "dead_time", "deadband", "sensor_offset")
(_SPEED, _WHEELBASE, _SIDESLIP_REAR, _SIDESLIP_FRONT, _MAX_ANGLE, _TIME_CONSTANT, _MAX_RATE,
 _DEAD_TIME, _DEADBAND, _SENSOR_OFFSET) = range(len(ROW_FIELDS))
_NO_TABLE = np.zeros(1)


def plant_row(plant: KinematicBicycle) -> tuple[np.ndarray, np.ndarray]:
    """The parameter row (:data:`ROW_FIELDS`) and table (unused: one zero) of ``plant``."""
    actuator = plant.actuator
    values = {
        "speed": plant.speed, "wheelbase": plant.vehicle.wheelbase,
        "sideslip_rear": plant.sideslip_rear, "sideslip_front": plant.sideslip_front,
        "max_angle": actuator.max_angle, "time_constant": actuator.time_constant,
        "max_rate": actuator.rate_limit, "dead_time": actuator.dead_time,
        "deadband": actuator.deadband, "sensor_offset": actuator.sensor_offset,
    }
    return np.array([float(values[name]) for name in ROW_FIELDS]), _NO_TABLE.copy()


@kernel
def kinematic_yaw_rate(speed: float, steering: float, sideslip_rear: float,
                       sideslip_front: float, wheelbase: float) -> float:
    """ψ̇ [rad/s] of the extended kinematic bicycle: v cos β_R (tan(δ + β_F) − tan β_R) / L.

    For the speed v of O [m/s], wheel angle δ, sideslip angles β_R, β_F [rad] and wheelbase
    L [m].
    """
    return (speed * math.cos(sideslip_rear)
            * (math.tan(steering + sideslip_front) - math.tan(sideslip_rear)) / wheelbase)


def plant_initial(rear_x: float, rear_y: float, heading: float, steering: float,
                  row: np.ndarray, x: np.ndarray) -> None:
    """Write the state with O at the given pose and the wheels at ``steering`` into ``x``."""
    x[0] = rear_x
    x[1] = rear_y
    x[2] = heading
    x[3] = steering


def plant_outputs(x: np.ndarray, row: np.ndarray
                  ) -> tuple[float, float, float, float, float, float, float]:
    """Pose of O (x [m], y [m], ψ [rad]), wheel angle [rad], yaw rate [rad/s], β_R, β_F."""
    return (x[0], x[1], x[2], x[3],
            kinematic_yaw_rate(row[_SPEED], x[3], row[_SIDESLIP_REAR], row[_SIDESLIP_FRONT],
                               row[_WHEELBASE]),
            row[_SIDESLIP_REAR], row[_SIDESLIP_FRONT])


def plant_derivative(t: float, x: np.ndarray, u: float, row: np.ndarray, table: np.ndarray,
                     out: np.ndarray) -> None:
    """dx/dt at time ``t`` [s], state ``x``, command ``u`` [rad] into ``out``."""
    speed = row[_SPEED]
    beta_rear = row[_SIDESLIP_REAR]
    out[0] = speed * math.cos(x[2] + beta_rear)
    out[1] = speed * math.sin(x[2] + beta_rear)
    out[2] = kinematic_yaw_rate(speed, x[3], beta_rear, row[_SIDESLIP_FRONT], row[_WHEELBASE])
    out[3] = actuator_rate_kernel(x[3], u, row[_MAX_ANGLE], row[_TIME_CONSTANT],
                                  row[_MAX_RATE], row[_DEADBAND], row[_SENSOR_OFFSET])


def plant_actuator(row: np.ndarray) -> tuple[float, float]:
    """The actuator's dead time [s] and the steering sensor's offset [rad] of a plant row."""
    return row[_DEAD_TIME], row[_SENSOR_OFFSET]


for _kernel_function in (plant_initial, plant_outputs, plant_derivative,
                         plant_actuator):
    jitable(_kernel_function)


def no_slip_pose_rates(casadi: Any, heading: Any, steering: Any, *, speed: Any,
                       wheelbase: float) -> tuple[Any, Any, Any]:
    """Rates of the rear-axle pose of the no-slip kinematic bicycle, for CasADi models.

    ``(v cos ψ, v sin ψ, v tan δ / L)``: ẋ_O, ẏ_O [m/s] and ψ̇ [rad/s], the kinematic plant
    (:class:`hitchtrack.models.KinematicBicycle`) with β_R = β_F = 0. The one copy of the
    bicycle in the CasADi models (:class:`hitchtrack.controllers.mpc.MPC` and
    :func:`hitchtrack.experiments.analyses.bound.tracking_bound`). CasADi is not imported here:
    the caller passes the module (the optional ``mpc`` extra).

    Parameters
    ----------
    casadi : module
        The ``casadi`` module (its ``cos``, ``sin``, ``tan`` also take floats).
    heading : SX, MX or float
        ψ [rad].
    steering : SX, MX or float
        Front wheel angle δ acting over the step [rad].
    speed : SX, MX or float
        v, speed of O [m/s].
    wheelbase : float
        L [m].

    Returns
    -------
    tuple
        (ẋ_O [m/s], ẏ_O [m/s], ψ̇ [rad/s]).
    """
    return (speed * casadi.cos(heading), speed * casadi.sin(heading),
            speed * casadi.tan(steering) / wheelbase)
