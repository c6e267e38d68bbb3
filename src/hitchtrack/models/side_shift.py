"""Side-shift implement: a frame that moves the implement sideways, I_y(t) = I_y0 + q(t).

The implement sits on a frame that a hydraulic cylinder shifts along the robot's y axis (to
the left for q > 0), within ±stroke. The cylinder's position loop is a first-order lag with a
rate limit and a dead zone, the steering actuator's equation
(:func:`hitchtrack.models.actuator.actuator_rate_kernel`) with the stroke as its saturation::

    e = clip(q_c, ±stroke) − q
    dq/dt = clip(dz(e, b) / τ_q, ±max_rate),    dz(e, b) = sign(e) · max(|e| − b, 0)

so q never leaves ±stroke once inside it (the target is clipped to the stroke and q relaxes
monotonically towards it). A frame position sensor reads q_m = q + noise; an optional second
GNSS antenna on the implement reads the implement point itself, with its own noise.

The module is a plant-side module of the compiled engines, beside the robot's
(:mod:`hitchtrack.models.dynamic`): a state of :data:`SHIFT_STATE_SIZE` entries, a parameter
row (:data:`SHIFT_ROW_FIELDS`, :func:`side_shift_row`), the derivative
:func:`side_shift_derivative` ``(t, x, u, row, out)`` on the shift's own slice of the state,
its outputs :func:`side_shift_outputs`, and the coupled derivative
:func:`shifted_plant_derivative` of the dynamic bicycle carrying the shifted tool. Where the
implement is, with the shift, is :func:`shifted_implement_point` (through the one
implement-pose function, :func:`hitchtrack.models.frames.body_point`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from hitchtrack._compiled import jitable
from hitchtrack._validation import require_range
from hitchtrack.laws._numeric import kernel
from hitchtrack.models import kinematic
from hitchtrack.models.actuator import actuator_rate_kernel
from hitchtrack.models.dynamic import STATE_SIZE, plant_derivative_shifted
from hitchtrack.models.frames import body_point
from hitchtrack.params import _preset

__all__ = [
    "FRAME_STATE_SIZE",
    "SHIFTED_STATE_SIZE",
    "SHIFT_ROW_FIELDS",
    "SHIFT_STATE_SIZE",
    "SIDE_SHIFTS",
    "ShiftState",
    "SideShiftParams",
    "frame_derivative",
    "frame_hold",
    "frame_initial",
    "frame_state",
    "kinematic_shifted_derivative",
    "shift_measurement",
    "shift_rate",
    "shift_rate_kernel",
    "shifted_implement_point",
    "shifted_plant_derivative",
    "side_shift",
    "side_shift_derivative",
    "side_shift_from_values",
    "side_shift_initial",
    "side_shift_outputs",
    "side_shift_row",
]

#: Largest stroke a frame may have [m].
MAX_STROKE = 1.0


@dataclass(frozen=True)
class SideShiftParams:
    """A side-shift frame: its stroke, its cylinder's loop and its sensors.

    Parameters
    ----------
    stroke : float
        Half travel of the frame [m], in (0, 1]: q ∈ [−stroke, stroke], q > 0 to the left.
    time_constant : float
        τ_q, first-order time constant of the cylinder's position loop [s], in (0, 10].
    max_rate : float
        Largest shift speed |dq/dt| [m/s], in (0, 5].
    deadband : float
        Half-width of the cylinder's dead zone [m], in [0, 0.05]: the frame does not move
        while |clip(q_c) − q| ≤ deadband (a minimum valve opening), and settles within
        ±deadband of the command.
    sensor_noise : float
        Standard deviation of the frame position sensor's white noise [m], in [0, 0.05].
    antenna_noise : float or None
        Standard deviation of the horizontal position noise of a second GNSS antenna on the
        implement [m], in [0, 1]; ``None`` for no antenna (the implement point is then known
        from the robot's pose and the frame sensor).
    name : str
        A label.
    """

    stroke: float = 0.15
    time_constant: float = 0.2
    max_rate: float = 0.1
    deadband: float = 0.0
    sensor_noise: float = 0.0
    antenna_noise: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "stroke", self.stroke, low=0.0, high=MAX_STROKE,
                      low_inclusive=False, unit="m")
        require_range(owner, "time_constant", self.time_constant, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")
        require_range(owner, "max_rate", self.max_rate, low=0.0, high=5.0,
                      low_inclusive=False, unit="m/s")
        require_range(owner, "deadband", self.deadband, low=0.0, high=0.05, unit="m")
        require_range(owner, "sensor_noise", self.sensor_noise, low=0.0, high=0.05, unit="m")
        if self.antenna_noise is not None:
            require_range(owner, "antenna_noise", self.antenna_noise, low=0.0, high=1.0,
                          unit="m")

    @property
    def has_antenna(self) -> bool:
        """Whether a second GNSS antenna reads the implement point."""
        return self.antenna_noise is not None


#: Named frames. ``"default"``: ±0.15 m, 0.2 s, 0.1 m/s, ideal sensor;
#: ``"hoe"``: a GPS side-shift hoe, ±0.15 m with a 5 mm dead zone, a 2 mm frame sensor and an
#: RTK antenna on the tool (2 cm); ``"wide"``: ±0.3 m at 0.3 m/s (the top of the trade-off
#: study's range); ``"slow"``: ±0.05 m at 0.05 m/s (its bottom).
SIDE_SHIFTS: dict[str, SideShiftParams] = {
    "default": SideShiftParams(name="default"),
    "hoe": SideShiftParams(deadband=0.005, sensor_noise=0.002, antenna_noise=0.02, name="hoe"),
    "wide": SideShiftParams(stroke=0.3, max_rate=0.3, name="wide"),
    "slow": SideShiftParams(stroke=0.05, max_rate=0.05, name="slow"),
}


def side_shift(name: str) -> SideShiftParams:
    """The side-shift preset called ``name`` (``ValueError`` listing the choices otherwise)."""
    return _preset(SIDE_SHIFTS, name, "side shift")


def side_shift_from_values(values: Sequence[float]) -> SideShiftParams:
    """The frame of a ``--side-shift [STROKE RATE LAG]`` option.

    Parameters
    ----------
    values : sequence of float
        Empty for the default frame (:data:`SIDE_SHIFTS` ``"default"``), or the stroke [m],
        the rate limit [m/s] and the time constant [s], in that order.

    Returns
    -------
    SideShiftParams
        The frame (its other fields the defaults).

    Raises
    ------
    ValueError
        For another number of values, or values out of range.
    """
    if len(values) == 0:
        return SIDE_SHIFTS["default"]
    if len(values) != 3:
        raise ValueError(f"--side-shift takes no value or three (STROKE [m] RATE [m/s] LAG "
                         f"[s]), got {len(values)}")
    stroke, rate, lag = (float(value) for value in values)
    return SideShiftParams(stroke=stroke, max_rate=rate, time_constant=lag)


def shift_rate(shift: float, command: float, params: SideShiftParams) -> float:
    """dq/dt [m/s] of the frame at q = ``shift`` [m] under ``command`` [m] (module docstring).

    The Python-level twin of :func:`~hitchtrack.models.actuator.steering_rate`, for the
    scalar engine: ``rk4_step(lambda t, x, u: [shift_rate(x[0], u, params)], ...)``.
    """
    return shift_rate_kernel(shift, command, params.stroke, params.time_constant,
                             params.max_rate, params.deadband)


@kernel
def shift_rate_kernel(shift: float, command: float, stroke: float, time_constant: float,
                      max_rate: float, deadband: float) -> float:
    """dq/dt [m/s] of the frame at q [m] under the command q_c [m] (module docstring).

    The steering actuator's equation with the stroke as saturation and no sensor offset.
    """
    return actuator_rate_kernel(shift, command, stroke, time_constant, max_rate, deadband, 0.0)


@kernel
def shifted_implement_point(x: Any, y: Any, cos_heading: Any, sin_heading: Any,
                            forward: Any, left: Any, shift: Any) -> tuple[Any, Any]:
    """World position [m] of the implement (I_s, I_y0 + q) of a robot with O at (x, y).

    :func:`hitchtrack.models.frames.body_point` at the shifted lateral offset: the shift q
    [m] moves the implement by exactly q along the robot's y axis. Arithmetic only, like
    ``body_point``: floats, arrays and CasADi symbols alike.
    """
    return body_point(x, y, cos_heading, sin_heading, forward, left + shift)


# -- The shift on the compiled engines ------------------------------------------------------


class ShiftState(IntEnum):
    """Indices of the side shift's own state vector."""

    #: Frame position q [m], + left.
    SHIFT = 0


#: Length of the shift's state vector.
SHIFT_STATE_SIZE = len(ShiftState)
#: Length of the coupled state of :func:`shifted_plant_derivative`: the dynamic bicycle's
#: :data:`~hitchtrack.models.dynamic.STATE_SIZE` entries, then the shift's.
SHIFTED_STATE_SIZE = STATE_SIZE + SHIFT_STATE_SIZE
#: Entries of the shift's parameter row, in order. ``has_antenna`` is 1.0 or 0.0,
#: ``antenna_noise`` 0 without antenna; ``tool_on_frame`` is 1.0 when the robot's tool forces
#: act at the implement (they then move with the frame).
SHIFT_ROW_FIELDS = ("stroke", "time_constant", "max_rate", "deadband", "sensor_noise",
                    "has_antenna", "antenna_noise", "tool_on_frame")
(_STROKE, _TIME_CONSTANT, _MAX_RATE, _DEADBAND, _SENSOR_NOISE, _HAS_ANTENNA, _ANTENNA_NOISE,
 _TOOL_ON_FRAME) = range(len(SHIFT_ROW_FIELDS))


def side_shift_row(params: SideShiftParams, plant: object = None) -> np.ndarray:
    """The shift's parameter row (:data:`SHIFT_ROW_FIELDS`).

    Parameters
    ----------
    params : SideShiftParams
        The frame.
    plant : DynamicBicycle, optional
        The robot carrying it: its engaged tool moves with the frame when the tool's forces
        act at the implement (``tool.force_point`` is ``None``). ``None`` or a plant without
        a tool (the kinematic plant): no tool on the frame.

    Returns
    -------
    ndarray
        The row, floats.
    """
    if not isinstance(params, SideShiftParams):
        raise TypeError(f"params must be a SideShiftParams, got {params!r}")
    tool = getattr(plant, "tool", None)
    on_frame = tool is not None and tool.engaged and tool.force_point is None
    values = {"stroke": params.stroke, "time_constant": params.time_constant,
              "max_rate": params.max_rate, "deadband": params.deadband,
              "sensor_noise": params.sensor_noise, "has_antenna": float(params.has_antenna),
              "antenna_noise": params.antenna_noise or 0.0, "tool_on_frame": float(on_frame)}
    return np.array([float(values[name]) for name in SHIFT_ROW_FIELDS])


def side_shift_initial(shift: float, row: np.ndarray, x: np.ndarray) -> None:
    """Write the shift's initial state, q = clip(``shift``, ±stroke) [m], into ``x``."""
    stroke = row[_STROKE]
    x[0] = stroke if shift > stroke else -stroke if shift < -stroke else shift


def side_shift_derivative(t: float, x: np.ndarray, u: float, row: np.ndarray,
                          out: np.ndarray) -> None:
    """dq/dt [m/s] at time ``t`` [s], shift state ``x``, command ``u`` [m] into ``out``."""
    out[0] = shift_rate_kernel(x[0], u, row[_STROKE], row[_TIME_CONSTANT], row[_MAX_RATE],
                               row[_DEADBAND])


def side_shift_outputs(x: np.ndarray, row: np.ndarray) -> tuple[float, float, float]:
    """The frame's position q [m] and the standard deviations of its sensors [m].

    ``(q, frame sensor noise, antenna noise)``; the antenna's is NaN without antenna. The
    loop draws the noise: q_m = q + σ_q n₁, and the antenna reads the implement point plus
    σ_a (n₂, n₃).
    """
    antenna = row[_ANTENNA_NOISE] if row[_HAS_ANTENNA] != 0.0 else math.nan
    return x[0], row[_SENSOR_NOISE], antenna


@kernel
def shift_measurement(shift: float, noise: float, stroke: float) -> float:
    """The frame sensor's reading [m]: q + ``noise``, within the sensor's ±stroke range."""
    value = shift + noise
    return stroke if value > stroke else -stroke if value < -stroke else value


def shifted_plant_derivative(t: float, x: np.ndarray, u: float, shift_command: float,
                             row: np.ndarray, table: np.ndarray, shift_row: np.ndarray,
                             out: np.ndarray) -> None:
    """dx/dt of the dynamic bicycle carrying a side-shift frame, into ``out``.

    ``x`` has :data:`SHIFTED_STATE_SIZE` entries: the bicycle's state
    (:class:`~hitchtrack.models.dynamic.DynamicState`), then q [m]. ``u`` is the steering
    command [rad] and ``shift_command`` the shift's [m], both as they reach their actuators;
    ``row``, ``table`` the plant's (:func:`~hitchtrack.models.dynamic.plant_row`) and
    ``shift_row`` the shift's. When the tool rides the frame (``tool_on_frame``), its forces
    act q to the left of the fixed implement and it slides sideways at dq/dt too
    (:func:`~hitchtrack.models.dynamic.plant_derivative_shifted`); otherwise the robot does
    not feel the frame.
    """
    shift = x[STATE_SIZE]
    rate = shift_rate_kernel(shift, shift_command, shift_row[_STROKE],
                             shift_row[_TIME_CONSTANT], shift_row[_MAX_RATE],
                             shift_row[_DEADBAND])
    carried = shift_row[_TOOL_ON_FRAME]
    plant_derivative_shifted(t, x, u, row, table, carried * shift, carried * rate, out)
    out[STATE_SIZE] = rate


def kinematic_shifted_derivative(t: float, x: np.ndarray, u: float, shift_command: float,
                                 row: np.ndarray, table: np.ndarray, shift_row: np.ndarray,
                                 out: np.ndarray) -> None:
    """:func:`shifted_plant_derivative` of the kinematic bicycle: it does not feel the frame.

    ``x`` holds the kinematic state (:data:`hitchtrack.models.kinematic.STATE_SIZE` entries),
    then q [m].
    """
    kinematic.plant_derivative(t, x, u, row, table, out)
    size = kinematic.STATE_SIZE
    out[size] = shift_rate_kernel(x[size], shift_command, shift_row[_STROKE],
                                  shift_row[_TIME_CONSTANT], shift_row[_MAX_RATE],
                                  shift_row[_DEADBAND])


# -- A robot plant carrying a frame, as one plant of the step loop ---------------------------
#
# The loop (:mod:`hitchtrack.simulation.step`) runs a robot carrying a frame as one more plant
# (:data:`hitchtrack.models.plants.PLANTS`): its state is the robot's, then q [m] and the shift
# command q_c [m] the loop holds over the tick (dq_c/dt = 0, so RK4 keeps it exactly); its row
# is the robot's, then :data:`SHIFT_ROW_FIELDS`. The kernels below are written once and
# specialised to a robot module (``robot_initial``, ``robot_shifted_derivative`` rebound by
# :func:`hitchtrack.models.plants.framed_kernel`); the robot's own kernels read only their
# leading entries of the state and row.

#: Entries a frame adds to its robot's state: q [m] and the held shift command q_c [m].
FRAME_STATE_SIZE = 2


def robot_initial(rear_x: float, rear_y: float, heading: float, steering: float,
                  row: np.ndarray, x: np.ndarray) -> None:
    """Placeholder: :func:`~hitchtrack.models.plants.framed_kernel` binds a robot's here."""
    raise NotImplementedError("bound to a robot module's plant_initial")


def robot_shifted_derivative(t: float, x: np.ndarray, u: float, shift_command: float,
                             row: np.ndarray, table: np.ndarray, shift_row: np.ndarray,
                             out: np.ndarray) -> None:
    """Placeholder: :func:`~hitchtrack.models.plants.framed_kernel` binds a robot's here."""
    raise NotImplementedError("bound to shifted_plant_derivative or its kinematic twin")


def frame_initial(rear_x: float, rear_y: float, heading: float, steering: float,
                  row: np.ndarray, x: np.ndarray) -> None:
    """The robot at the pose of O, the frame centred and commanded to the centre."""
    robot_initial(rear_x, rear_y, heading, steering, row, x)
    size = x.shape[0] - FRAME_STATE_SIZE
    side_shift_initial(0.0, row[row.shape[0] - len(SHIFT_ROW_FIELDS):], x[size:])
    x[size + 1] = 0.0


def frame_derivative(t: float, x: np.ndarray, u: float, row: np.ndarray, table: np.ndarray,
                     out: np.ndarray) -> None:
    """dx/dt of the robot with its frame under the steering command ``u`` [rad]."""
    size = x.shape[0] - FRAME_STATE_SIZE
    robot_shifted_derivative(t, x, u, x[size + 1], row, table,
                             row[row.shape[0] - len(SHIFT_ROW_FIELDS):], out)
    out[size + 1] = 0.0


def frame_state(x: np.ndarray, row: np.ndarray) -> tuple[float, float, float, float]:
    """(q [m], stroke [m], frame sensor noise [m], antenna noise [m], NaN: no antenna)."""
    shift_row = row[row.shape[0] - len(SHIFT_ROW_FIELDS):]
    shift, sensor, antenna = side_shift_outputs(x[x.shape[0] - FRAME_STATE_SIZE:], shift_row)
    return shift, shift_row[_STROKE], sensor, antenna


def frame_hold(x: np.ndarray, command: float) -> None:
    """Hold the shift command ``command`` [m] over the coming tick (no dead time)."""
    x[x.shape[0] - 1] = command


for _kernel_function in (side_shift_initial, side_shift_derivative, side_shift_outputs,
                         shifted_plant_derivative, kinematic_shifted_derivative,
                         robot_initial, robot_shifted_derivative, frame_initial,
                         frame_derivative, frame_state, frame_hold):
    jitable(_kernel_function)
