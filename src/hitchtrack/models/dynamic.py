"""Dynamic bicycle with linear tyres and a lagged steering actuator (the simulation plant).

The paper simulates "an Ackermann-steering vehicle ... with lateral tyre slip ... using the
linear Pacejka tyre model", C = 7500 N/rad, and a steering actuator with a 1 s response
(SIMULATIONS section). The model below is the standard single-track model (theory notes §6a)
at constant forward speed v_x:

* slip angles ``α_f = δ − atan((v_y + l_f r)/v_x)``, ``α_r = −atan((v_y − l_r r)/v_x)``;
* tyre forces ``F_yf = C_f α_f``, ``F_yr = C_r α_r`` (per axle);
* ``m (v̇_y + v_x r) = F_yf cos δ + F_yr``, ``I_z ṙ = l_f F_yf cos δ − l_r F_yr``;
* ``Ẋ = v_x cos ψ − v_y sin ψ``, ``Ẏ = v_x sin ψ + v_y cos ψ`` for the centre of gravity;
* ``δ̇`` from :func:`hitchtrack.models.actuator.actuator_rate_kernel` (lag, saturation, rate
  limit, dead zone, sensor offset; the loops delay the command by the dead time);
* external forces, when configured: gravity on a slope (``TerrainParams.slope``) as a side
  force at the centre of gravity, and the soil–tool interaction of a soil-engaging implement
  (:class:`hitchtrack.params.ToolParams`): draft and lateral resistance applied at the tool,
  with the yaw moments they create about the centre of gravity.

Its sideslip angles in the controllers' (Lenain) convention are ``β_R = −α_r`` and
``β_F = −α_f`` (``docs/conventions.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np

from hitchtrack._angles import poly_atan2, poly_sincos
from hitchtrack._compiled import jitable
from hitchtrack._validation import require_range
from hitchtrack.laws._numeric import kernel
from hitchtrack.models.actuator import actuator_rate_kernel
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

#: Standard gravity [m/s²].
GRAVITY = 9.80665

__all__ = [
    "ROW_FIELDS",
    "STATE_SIZE",
    "DynamicBicycle",
    "DynamicState",
    "dynamic_bicycle_derivative",
    "external_forces_kernel",
    "plant_actuator",
    "plant_derivative",
    "plant_derivative_lanes",
    "plant_derivative_shifted",
    "plant_initial",
    "plant_lanes_ready",
    "plant_outputs",
    "plant_row",
    "quasi_steady_sideslip_gains",
    "tool_multiplier_kernel",
]


class DynamicState(IntEnum):
    """Indices of the dynamic bicycle's state vector."""

    #: x of the centre of gravity in the world frame [m].
    X = 0
    #: y of the centre of gravity in the world frame [m].
    Y = 1
    #: Heading ψ [rad].
    HEADING = 2
    #: Lateral speed of the centre of gravity in the body frame v_y [m/s].
    LATERAL_SPEED = 3
    #: Yaw rate r [rad/s].
    YAW_RATE = 4
    #: Actual front steering angle δ [rad].
    STEERING = 5


@dataclass(frozen=True)
class DynamicBicycle:
    """Single-track plant with linear tyres, constant forward speed and a steering actuator.

    Parameters
    ----------
    speed : float
        Constant forward speed v_x of the body [m/s], > 0.
    vehicle : VehicleParams
        Geometry and inertia.
    terrain : TerrainParams
        Cornering stiffness per axle.
    actuator : SteeringActuatorParams
        Steering lag, saturation and rate limit.
    tool : ToolParams
        Soil–tool interaction (none by default).
    implement : ImplementPoint or None
        Where the tool forces act when ``tool.force_point`` is ``None``; required for an
        engaged tool without a force point.
    draft_profile : tuple of float
        Multipliers m(d) of the tool forces every ``draft_spacing`` metres of travel (see
        :func:`hitchtrack.models.soil.draft_multipliers`); empty means m = 1 everywhere.
    draft_spacing : float
        Spacing of ``draft_profile`` [m], > 0.
    """

    speed: float
    vehicle: VehicleParams = ALPO
    terrain: TerrainParams = WET_SOIL
    actuator: SteeringActuatorParams = FIRST_ORDER_1S
    tool: ToolParams = NO_TOOL
    implement: ImplementPoint | None = None
    draft_profile: tuple[float, ...] = ()
    draft_spacing: float = 1.0
    state_labels: tuple[str, ...] = field(
        default=("x", "y", "heading", "lateral_speed", "yaw_rate", "steering"), init=False
    )
    # Derived in __post_init__: the tool point relative to the centre of gravity, body frame
    # [m], and the slope's side force [N].
    _tool_arm: tuple[float, float] = field(default=(0.0, 0.0), init=False, repr=False,
                                           compare=False)
    _slope_force: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "speed", self.speed, low=0.0, high=30.0, low_inclusive=False,
                      unit="m/s")
        require_range(owner, "draft_spacing", self.draft_spacing, low=0.0, low_inclusive=False,
                      unit="m")
        if self.tool.engaged and self.tool.force_point is None and self.implement is None:
            raise ValueError(f"{owner}: an engaged tool needs tool.force_point or implement")
        point = self.tool.force_point
        if point is None and self.implement is not None:
            point = (self.implement.forward, self.implement.left)
        # Tool point relative to the centre of gravity, body frame [m].
        object.__setattr__(self, "_tool_arm", (
            (point[0] - self.vehicle.cog_to_rear, point[1]) if point is not None else (0.0, 0.0)
        ))
        slope_force = self.vehicle.mass * GRAVITY * math.sin(self.terrain.slope)
        object.__setattr__(self, "_slope_force", slope_force)

    @property
    def tool_arm(self) -> tuple[float, float]:
        """Where the tool forces act, from the centre of gravity in the body frame [m]."""
        return self._tool_arm

    @property
    def slope_force(self) -> float:
        """Gravity's pull along the slope, m g sin(slope) [N]."""
        return self._slope_force

    def tool_multiplier(self, t: float) -> float:
        """Multiplier m(d) of the tool forces after travelling d = v_x t metres (≥ 0)."""
        return tool_multiplier_kernel(t, self.speed, self.draft_profile, self.draft_spacing)

    def external_forces(self, t: float, x: list[float]) -> tuple[float, float]:
        """Lateral force [N] at the centre of gravity and yaw moment about it [N·m].

        Sum of the slope's side force and the tool's forces (draft moment and lateral
        resistance) for state ``x`` at time ``t`` [s].
        """
        arm_x, arm_y = self._tool_arm
        return external_forces_kernel(
            t, x[2], x[3], x[4], self.speed, self._slope_force, self.terrain.downhill_direction,
            self.tool.draft_force, self.tool.lateral_stiffness, arm_x, arm_y,
            self.draft_profile, self.draft_spacing)

    def derivative(self, t: float, x: list[float], u: float) -> list[float]:
        """State derivative at time ``t`` [s] for state ``x`` and steering command ``u`` [rad].

        Parameters
        ----------
        t : float
            Time [s] (the model is time invariant).
        x : list of float
            State, indexed by :class:`DynamicState`.
        u : float
            Commanded steering angle δ_c [rad].

        Returns
        -------
        list of float
            dx/dt in the same order (:func:`dynamic_bicycle_derivative`).
        """
        vehicle = self.vehicle
        terrain = self.terrain
        actuator = self.actuator
        lateral, moment = self.external_forces(t, x)
        max_rate = actuator.max_rate
        return list(dynamic_bicycle_derivative(
            x[2], x[3], x[4], x[5], u, self.speed, vehicle.cog_to_front, vehicle.cog_to_rear,
            vehicle.mass, vehicle.yaw_inertia, terrain.cornering_stiffness_front,
            terrain.cornering_stiffness_rear, lateral, moment, actuator.max_angle,
            actuator.time_constant, math.inf if max_rate is None else max_rate,
            actuator.deadband, actuator.sensor_offset))

    def initial_state(self, rear_axle_x: float, rear_axle_y: float, heading: float,
                      steering: float = 0.0) -> list[float]:
        """State at rest laterally (v_y = r = 0) with the rear-axle centre at the given pose.

        Parameters
        ----------
        rear_axle_x, rear_axle_y : float
            World position of O [m].
        heading : float
            ψ [rad].
        steering : float
            Initial wheel angle [rad].

        Returns
        -------
        list of float
            The state vector.
        """
        x, y = _centre_of_gravity(rear_axle_x, rear_axle_y, heading, self.vehicle.cog_to_rear)
        return [x, y, heading, 0.0, 0.0, steering]

    def rear_axle_pose(self, x: list[float]) -> tuple[float, float, float]:
        """World pose (x [m], y [m], heading [rad]) of the rear-axle centre O."""
        rear_x, rear_y = _rear_axle(x[0], x[1], x[2], self.vehicle.cog_to_rear)
        return rear_x, rear_y, x[2]

    def sideslip(self, x: list[float]) -> tuple[float, float]:
        """True sideslip angles (β_R, β_F) [rad] in the controllers' convention."""
        return _true_sideslip(x[3], x[4], x[5], self.speed, self.vehicle.cog_to_front,
                              self.vehicle.cog_to_rear)

    def steering(self, x: list[float]) -> float:
        """Actual wheel angle δ [rad]."""
        return x[5]

    def yaw_rate(self, x: list[float]) -> float:
        """Yaw rate ψ̇ [rad/s]."""
        return x[4]

    def stable_step(self) -> float:
        """Largest integration step [s] that keeps RK4 well inside its stability region.

        The lateral and yaw modes have eigenvalues of magnitude ≈ (C_f + C_r)/(m v_x) and
        ≈ (C_f l_f² + C_r l_r²)/(I_z v_x); they grow stiff at low speed. The simulator splits its
        step into sub-steps no longer than this.
        """
        terrain = self.terrain
        vehicle = self.vehicle
        v_x = self.speed
        lateral = (terrain.cornering_stiffness_front + terrain.cornering_stiffness_rear) / (
            vehicle.mass * v_x
        )
        yaw = (
            terrain.cornering_stiffness_front * vehicle.cog_to_front**2
            + terrain.cornering_stiffness_rear * vehicle.cog_to_rear**2
        ) / (vehicle.yaw_inertia * v_x)
        arm_x = self._tool_arm[0]
        lateral += self.tool.lateral_stiffness / (vehicle.mass * v_x)
        yaw += self.tool.lateral_stiffness * arm_x**2 / (vehicle.yaw_inertia * v_x)
        fastest = max(lateral + yaw, 1.0 / self.actuator.time_constant)
        return 1.0 / fastest


def quasi_steady_sideslip_gains(vehicle: VehicleParams, stiffness_front: float,
                                stiffness_rear: float) -> tuple[float, float, float, float]:
    """Sideslip of the single-track model driving a path of known curvature, per v².

    For the body following a path of curvature κ (rear-axle centre, 1/m) with slope dκ/ds
    (1/m²) at forward speed v, the yaw rate is r = v κ and its rate ṙ = v² dκ/ds; the force
    and moment balances of the model (module docstring), with β̇ and the small-angle terms
    left out and v̇_y = l_r ṙ, give the axle forces

        F_yr = (m l_f v r + (m l_f l_r − I_z) ṙ) / L,  F_yf = (m l_r v r + (m l_r² + I_z) ṙ) / L,

    and the sideslip angles (Lenain's convention, β = −α) β_R = −F_yr / C_r,
    β_F = −F_yf / C_f, i.e. β = v² (g_κ κ + g_κ' dκ/ds) per axle.

    Parameters
    ----------
    vehicle : VehicleParams
        Mass, yaw inertia and geometry.
    stiffness_front, stiffness_rear : float
        Cornering stiffness per axle C_f, C_r [N/rad], > 0.

    Returns
    -------
    tuple of float
        (g_Rκ [rad s²/m], g_Rκ' [rad s²], g_Fκ [rad s²/m], g_Fκ' [rad s²]).

    Examples
    --------
    The ALPO on wet soil (7500 N/rad) slips 7.3 mrad at the rear on a 8 m arc at 1 m/s:

    >>> from hitchtrack.params import ALPO
    >>> gains = quasi_steady_sideslip_gains(ALPO, 7500.0, 7500.0)
    >>> round(gains[0] * 1.0**2 / 8.0, 4)
    -0.0073
    """
    owner = "quasi_steady_sideslip_gains"
    require_range(owner, "stiffness_front", stiffness_front, low=0.0, low_inclusive=False,
                  unit="N/rad")
    require_range(owner, "stiffness_rear", stiffness_rear, low=0.0, low_inclusive=False,
                  unit="N/rad")
    mass = vehicle.mass
    inertia = vehicle.yaw_inertia
    l_f = vehicle.cog_to_front
    l_r = vehicle.cog_to_rear
    wheelbase = vehicle.wheelbase
    rear = wheelbase * stiffness_rear
    front = wheelbase * stiffness_front
    return (-mass * l_f / rear, -(mass * l_f * l_r - inertia) / rear,
            -mass * l_r / front, -(mass * l_r * l_r + inertia) / front)


@kernel
def tool_multiplier_kernel(time: float, speed: float, profile: Any, spacing: float) -> float:
    """Tool-force multiplier m(d) at d = v_x t [m].

    Linear interpolation of ``profile`` (samples every ``spacing`` metres); 1 for an empty
    profile, the last value past its end.
    """
    if len(profile) == 0:
        return 1.0
    position = speed * time / spacing
    index = int(position)
    if index >= len(profile) - 1:
        return profile[len(profile) - 1]
    fraction = position - index
    return profile[index] + fraction * (profile[index + 1] - profile[index])


@kernel
def external_forces_kernel(time: float, heading: float, lateral_speed: float,
                           yaw_rate: float, speed: float, slope_force: float,
                           downhill_direction: float, draft_force: float,
                           lateral_stiffness: float, arm_x: float, arm_y: float,
                           profile: Any, spacing: float) -> tuple[float, float]:
    """Lateral force [N] at the centre of gravity and yaw moment about it [N·m].

    Gravity on the slope, ``m g sin(slope) sin(downhill − ψ)`` sideways, plus the tool at
    (arm_x, arm_y) from the centre of gravity (body frame [m]): lateral resistance
    ``−C_I m(d) atan2(v_y + r arm_x, v_x)`` and draft ``F_d m(d)``, with the moments they
    create, ``arm_x · side + arm_y · draft``.
    """
    lateral = 0.0
    moment = 0.0
    if slope_force != 0.0:
        lateral += slope_force * poly_sincos(downhill_direction - heading)[0]
    if draft_force != 0.0 or lateral_stiffness != 0.0:
        scale = tool_multiplier_kernel(time, speed, profile, spacing)
        tool_lateral_speed = lateral_speed + yaw_rate * arm_x
        side = -lateral_stiffness * scale * poly_atan2(tool_lateral_speed, speed)
        draft = draft_force * scale
        lateral += side
        # Moment of (−draft, side) applied at (arm_x, arm_y): arm_x·side + arm_y·draft.
        moment += arm_x * side + arm_y * draft
    return lateral, moment


@kernel
def dynamic_bicycle_derivative(heading: float, lateral_speed: float, yaw_rate: float,
                               steering: float, command: float, speed: float,
                               cog_to_front: float, cog_to_rear: float, mass: float,
                               yaw_inertia: float, stiffness_front: float,
                               stiffness_rear: float, lateral_force: float, moment: float,
                               max_angle: float, time_constant: float, max_rate: float,
                               deadband: float, offset: float
                               ) -> tuple[float, float, float, float, float, float]:
    """dx/dt of the single-track model with linear tyres and a lagged actuator (module doc).

    Returns the derivatives of (X, Y, ψ, v_y, r, δ) [m/s, m/s, rad/s, m/s², rad/s², rad/s]
    for the state's heading ψ [rad], lateral speed v_y [m/s], yaw rate r [rad/s] and wheel
    angle δ [rad], the steering command [rad], the constant forward speed v_x [m/s], the
    geometry [m], mass [kg], yaw inertia [kg·m²], cornering stiffnesses [N/rad], external
    lateral force [N] and moment [N·m], and the actuator's saturation [rad], time constant
    [s], rate limit [rad/s] (inf for none), dead zone [rad] and sensor offset [rad]
    (:func:`~hitchtrack.models.actuator.actuator_rate_kernel`; ``command`` is the one reaching
    the actuator, after its dead time).
    """
    slip_front = steering - poly_atan2(lateral_speed + cog_to_front * yaw_rate, speed)
    slip_rear = -poly_atan2(lateral_speed - cog_to_rear * yaw_rate, speed)
    force_front = stiffness_front * slip_front
    force_rear = stiffness_rear * slip_rear
    cos_delta = poly_sincos(steering)[1]
    sin_h, cos_h = poly_sincos(heading)
    return (
        speed * cos_h - lateral_speed * sin_h,
        speed * sin_h + lateral_speed * cos_h,
        yaw_rate,
        (force_front * cos_delta + force_rear + lateral_force) / mass - speed * yaw_rate,
        (cog_to_front * force_front * cos_delta - cog_to_rear * force_rear + moment)
        / yaw_inertia,
        actuator_rate_kernel(steering, command, max_angle, time_constant, max_rate, deadband,
                             offset),
    )


# -- The plant on the compiled engines ----------------------------------------------------
#
# A plant module gives the compiled loop its state layout (STATE_SIZE entries, here
# DynamicState), a parameter row and a table (plant_row) and three kernels: the initial state,
# the outputs the loop reads (pose of O, steering, yaw rate, true sideslip) and the derivative
# (t, x, u, row, table, out), which writes dx/dt into ``out``, and plant_actuator (the dead
# time the loop delays the commands by, the steering sensor's offset). A plant with more
# states (a side-shift) grows STATE_SIZE and its row; the loop is unchanged.

#: Length of the state vector.
STATE_SIZE = len(DynamicState)
#: Entries of the parameter row, in order.
ROW_FIELDS = ("speed", "cog_to_front", "cog_to_rear", "mass", "yaw_inertia", "stiffness_front",
              "stiffness_rear", "max_angle", "time_constant", "max_rate", "slope_force",
              "downhill_direction", "draft_force", "lateral_stiffness", "arm_x", "arm_y",
              "draft_spacing", "dead_time", "deadband", "sensor_offset")
(_SPEED, _COG_TO_FRONT, _COG_TO_REAR, _MASS, _YAW_INERTIA, _STIFFNESS_FRONT, _STIFFNESS_REAR,
 _MAX_ANGLE, _TIME_CONSTANT, _MAX_RATE, _SLOPE_FORCE, _DOWNHILL_DIRECTION, _DRAFT_FORCE,
 _LATERAL_STIFFNESS, _ARM_X, _ARM_Y, _DRAFT_SPACING, _DEAD_TIME, _DEADBAND,
 _SENSOR_OFFSET) = range(len(ROW_FIELDS))


def plant_row(plant: DynamicBicycle) -> tuple[np.ndarray, np.ndarray]:
    """The parameter row (:data:`ROW_FIELDS`) and table (the draft profile) of ``plant``."""
    vehicle, terrain, actuator, tool = plant.vehicle, plant.terrain, plant.actuator, plant.tool
    arm_x, arm_y = plant.tool_arm
    values = {
        "speed": plant.speed, "cog_to_front": vehicle.cog_to_front,
        "cog_to_rear": vehicle.cog_to_rear, "mass": vehicle.mass,
        "yaw_inertia": vehicle.yaw_inertia,
        "stiffness_front": terrain.cornering_stiffness_front,
        "stiffness_rear": terrain.cornering_stiffness_rear, "max_angle": actuator.max_angle,
        "time_constant": actuator.time_constant,
        "max_rate": math.inf if actuator.max_rate is None else actuator.max_rate,
        "slope_force": plant.slope_force, "downhill_direction": terrain.downhill_direction,
        "draft_force": tool.draft_force, "lateral_stiffness": tool.lateral_stiffness,
        "arm_x": arm_x, "arm_y": arm_y, "draft_spacing": plant.draft_spacing,
        "dead_time": actuator.dead_time, "deadband": actuator.deadband,
        "sensor_offset": actuator.sensor_offset,
    }
    return (np.array([float(values[name]) for name in ROW_FIELDS]),
            np.array(plant.draft_profile, dtype=float))


def _centre_of_gravity(rear_x: float, rear_y: float, heading: float, cog_to_rear: float
                       ) -> tuple[float, float]:
    """World position of the centre of gravity [m] from that of O [m] and the heading [rad]."""
    return rear_x + cog_to_rear * math.cos(heading), rear_y + cog_to_rear * math.sin(heading)


def _rear_axle(x: float, y: float, heading: float, cog_to_rear: float) -> tuple[float, float]:
    """World position of O [m] from that of the centre of gravity [m] and the heading [rad]."""
    return x - cog_to_rear * math.cos(heading), y - cog_to_rear * math.sin(heading)


def _true_sideslip(lateral_speed: float, yaw_rate: float, steering: float, speed: float,
                   cog_to_front: float, cog_to_rear: float) -> tuple[float, float]:
    """β_R, β_F [rad] of the state (v_y [m/s], r [rad/s], δ [rad]) at forward speed [m/s]."""
    return (math.atan2(lateral_speed - cog_to_rear * yaw_rate, speed),
            math.atan2(lateral_speed + cog_to_front * yaw_rate, speed) - steering)


def plant_initial(rear_x: float, rear_y: float, heading: float, steering: float,
                  row: np.ndarray, x: np.ndarray) -> None:
    """Write the state at rest laterally, O at the given pose, into ``x`` (initial_state)."""
    x[0], x[1] = _centre_of_gravity(rear_x, rear_y, heading, row[_COG_TO_REAR])
    x[2] = heading
    x[3] = 0.0
    x[4] = 0.0
    x[5] = steering


def plant_outputs(x: np.ndarray, row: np.ndarray
                  ) -> tuple[float, float, float, float, float, float, float]:
    """Pose of O (x [m], y [m], ψ [rad]), wheel angle [rad], yaw rate [rad/s], true β_R, β_F."""
    rear_x, rear_y = _rear_axle(x[0], x[1], x[2], row[_COG_TO_REAR])
    beta_rear, beta_front = _true_sideslip(x[3], x[4], x[5], row[_SPEED], row[_COG_TO_FRONT],
                                           row[_COG_TO_REAR])
    return rear_x, rear_y, x[2], x[5], x[4], beta_rear, beta_front


def plant_derivative(t: float, x: np.ndarray, u: float, row: np.ndarray, table: np.ndarray,
                     out: np.ndarray) -> None:
    """dx/dt at time ``t`` [s], state ``x``, command ``u`` [rad] into ``out`` (derivative)."""
    plant_derivative_shifted(t, x, u, row, table, 0.0, 0.0, out)


def plant_derivative_shifted(t: float, x: np.ndarray, u: float, row: np.ndarray,
                             table: np.ndarray, tool_shift: float, tool_shift_rate: float,
                             out: np.ndarray) -> None:
    """:func:`plant_derivative` with the tool moved ``tool_shift`` [m] to the left.

    The tool's forces act at (arm_x, arm_y + tool_shift) from the centre of gravity, and the
    tool slides sideways through the soil at v_y + r arm_x + ``tool_shift_rate`` [m/s] (a
    side-shift frame carrying it, :mod:`hitchtrack.models.side_shift`). With both 0 it is
    :func:`plant_derivative`, to the bit.
    """
    speed = row[_SPEED]
    # The lateral speed enters the tool forces only through the tool's own lateral speed.
    lateral, moment = external_forces_kernel(
        t, x[2], x[3] + tool_shift_rate, x[4], speed, row[_SLOPE_FORCE],
        row[_DOWNHILL_DIRECTION], row[_DRAFT_FORCE], row[_LATERAL_STIFFNESS], row[_ARM_X],
        row[_ARM_Y] + tool_shift, table, row[_DRAFT_SPACING])
    (out[0], out[1], out[2], out[3], out[4], out[5]) = dynamic_bicycle_derivative(
        x[2], x[3], x[4], x[5], u, speed, row[_COG_TO_FRONT], row[_COG_TO_REAR], row[_MASS],
        row[_YAW_INERTIA], row[_STIFFNESS_FRONT], row[_STIFFNESS_REAR], lateral, moment,
        row[_MAX_ANGLE], row[_TIME_CONSTANT], row[_MAX_RATE], row[_DEADBAND],
        row[_SENSOR_OFFSET])


def plant_derivative_lanes(t: float, x: np.ndarray, lane: int, u: float, rows: np.ndarray,
                           out: np.ndarray) -> None:
    """:func:`plant_derivative` of column ``lane`` of states and rows laid out across runs.

    ``x`` and ``out`` are (STATE_SIZE, lanes), ``rows`` (ROW_FIELDS, lanes), for a row
    :func:`plant_lanes_ready` accepts (no slope, no tool: the external forces are 0, as
    :func:`external_forces_kernel` gives them then). The same arithmetic as
    :func:`plant_derivative` on that column, to the bit; scalar loads and stores only, so that
    a loop over the lanes vectorises (the batch engine's lanes,
    :func:`hitchtrack.simulation.step.lanes_rk4`).
    """
    (out[0, lane], out[1, lane], out[2, lane], out[3, lane], out[4, lane],
     out[5, lane]) = dynamic_bicycle_derivative(
        x[2, lane], x[3, lane], x[4, lane], x[5, lane], u, rows[_SPEED, lane],
        rows[_COG_TO_FRONT, lane], rows[_COG_TO_REAR, lane], rows[_MASS, lane],
        rows[_YAW_INERTIA, lane], rows[_STIFFNESS_FRONT, lane], rows[_STIFFNESS_REAR, lane],
        0.0, 0.0, rows[_MAX_ANGLE, lane], rows[_TIME_CONSTANT, lane], rows[_MAX_RATE, lane],
        rows[_DEADBAND, lane], rows[_SENSOR_OFFSET, lane])


def plant_lanes_ready(row: np.ndarray) -> bool:
    """Whether :func:`plant_derivative_lanes` integrates this row's plant.

    It does without dead time (the loop's commands then act at once), slope or tool.
    """
    return (row[_DEAD_TIME] == 0.0 and row[_SLOPE_FORCE] == 0.0 and row[_DRAFT_FORCE] == 0.0
            and row[_LATERAL_STIFFNESS] == 0.0)


def plant_actuator(row: np.ndarray) -> tuple[float, float]:
    """The actuator's dead time [s] and the steering sensor's offset [rad] of a plant row.

    The loop delays the commands by the dead time (a command sent at t is the derivative's
    ``u`` from t + dead time on) and reads the wheel angle through the sensor, δ + offset.
    """
    return row[_DEAD_TIME], row[_SENSOR_OFFSET]


# The polynomial atan2, sin and cos of hitchtrack._angles in the derivative (arithmetic and
# selects only): the batch engine's loop over its lanes vectorises with them (inlined there,
# hitchtrack.simulation.step.lanes_rk4), and every engine computes the same.
# The small kernels of every plant step are inlined into their callers (a call of a compiled
# kernel with array arguments costs atomic reference counts on each array).
for _kernel_function in (_centre_of_gravity, plant_initial, plant_derivative, plant_actuator,
                         plant_lanes_ready):
    jitable(_kernel_function)
for _inlined_function in (_rear_axle, _true_sideslip, plant_outputs, plant_derivative_shifted,
                          plant_derivative_lanes):
    jitable(_inlined_function, inline=True)
